"""load_rig picks the loader by suffix from one registry."""

from __future__ import annotations

import pytest

from skeleton_core import RigFormatError, load_rig
from skeleton_core.io import rig_files


def test_a_registered_suffix_is_loaded_by_its_entry(monkeypatch, tmp_path, models_dir):
    wanted = load_rig(models_dir / "Model1")
    calls = []

    def read_fake(path, skin=None):
        calls.append((path, skin))
        return wanted

    monkeypatch.setitem(rig_files.RIG_LOADERS, ".fake", read_fake)
    path = tmp_path / "rig.FAKE"  # suffixes match in any case
    assert load_rig(path, 2) is wanted
    assert calls == [(path, 2)]


def test_the_loaders_hold_the_6837_gltf_fbx_and_usd_suffixes():
    assert set(rig_files.RIG_LOADERS) == {
        ".skel",
        ".obj",
        ".attach",
        ".gltf",
        ".glb",
        ".fbx",
        ".usd",
        ".usda",
        ".usdc",
        ".usdz",
    }


def test_an_unregistered_suffix_is_read_as_a_6837_base_path(tmp_path):
    # as before the registry: no loader of its own, so the 6.837 rig's siblings are sought
    with pytest.raises(RigFormatError, match=r"rig\.dae\.skel.*a 6\.837 rig is"):
        load_rig(tmp_path / "rig.dae")
