"""`rigscope RIG --export OUT.usda|.usdc|.usdz`: the whole rig as a UsdSkel asset that
Pixar's validators pass, with the clip of ``--clip`` or ``--animation`` as its time
samples; a suffix no format writes is a usage error."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from exporter_fixtures import rigid_parts
from pxr import Usd
from usd_reference import TOLERANCE, validation_errors

from app.cli.main import main
from skeleton_core import KeyedClip, load_animations, load_rig, read_clip, write_clip
from skeleton_core.io import read_usd, read_usd_animations


def run(capsys, *args) -> tuple[int, str]:
    code = main([str(a) for a in args])
    return code, capsys.readouterr().err


def relative_error(ours: np.ndarray, expected: np.ndarray) -> float:
    diagonal = np.linalg.norm(np.ptp(expected, axis=0))
    return float(np.max(np.linalg.norm(ours - expected, axis=1)) / diagonal)


def assert_holds_the_clip(path: Path, rig, clip, name: str) -> None:
    """The file's animation, read back by our reader, is ``clip``: the same skin at
    every time sample (in seconds: time code / timeCodesPerSecond)."""
    back = read_usd(path)
    (read,) = read_usd_animations(path, back)
    assert read.name == name
    assert (read.start, read.end) == pytest.approx((clip.start, clip.end))
    for t in np.unique(np.concatenate([track.times for track in clip.tracks])):
        expected = rig.skin(clip.sample(t), morph_weights=clip.sample_morph_weights(t))
        got = back.skin(read.sample(t), morph_weights=read.sample_morph_weights(t))
        assert relative_error(got, expected) <= TOLERANCE, t


@pytest.mark.parametrize("suffix", [".usda", ".usdc", ".usdz"])
def test_export_writes_a_usd_file_the_validators_pass(capsys, models_dir, tmp_path, suffix):
    out = tmp_path / f"model1{suffix}"
    assert run(capsys, models_dir / "Model1", "--export", out) == (0, "")
    assert validation_errors(out) == []
    rig = load_rig(models_dir / "Model1")
    back = read_usd(out)
    assert back.skeleton.names[1:] == rig.skeleton.names
    assert relative_error(back.rest_points, rig.rest_points) <= TOLERANCE
    assert Usd.Stage.Open(str(out)).GetDefaultPrim().GetName() == "Model1"


def test_a_keyed_clip_goes_into_the_usd_file(capsys, models_dir, tmp_path):
    rig = load_rig(models_dir / "Model1")
    skeleton = rig.skeleton
    times = (0.0, 0.25, 0.5)
    angles = np.zeros((3, skeleton.num_joints, 3))
    angles[1, 13], angles[2, 13] = (0, 0, 1.2), (0, 0, -0.6)
    angles[1:, 4] = (0.8, 0, 0)
    rotations = np.stack([skeleton.pose_from_euler(a).rotations for a in angles])
    keys = tmp_path / "keys.json"
    write_clip(keys, skeleton, KeyedClip("bend", times, rotations))
    out = tmp_path / "bend.usdc"
    assert run(capsys, models_dir / "Model1", "--clip", keys, "--export", out) == (0, "")
    assert validation_errors(out) == []
    clip = read_clip(keys, skeleton).to_clip(skeleton)
    assert_holds_the_clip(out, rig, clip, "bend")


def test_a_files_animation_goes_into_the_usd_package(capsys, tmp_path):
    """The robot's "Nod": a joint turned and the head's morph weights."""
    source = rigid_parts(tmp_path / "robot.glb")
    out = tmp_path / "nod.usdz"
    assert run(capsys, source, "--animation", "Nod", "--export", out) == (0, "")
    assert validation_errors(out) == []
    rig = load_rig(source)
    nod = next(clip for clip in load_animations(source, rig) if clip.name == "Nod")
    assert nod.morph_tracks
    assert_holds_the_clip(out, rig, nod, "Nod")


@pytest.mark.parametrize("name", ["x.fbx", "x.usd", "x.txt"])
def test_a_suffix_no_format_writes_is_a_usage_error(capsys, models_dir, tmp_path, name):
    code, err = run(capsys, models_dir / "Model1", "--export", tmp_path / name)
    assert code == 2
    assert err.strip().endswith(
        "--export: use one of .obj, .ply, .stl, .vtp, .glb, .usda, .usdc, .usdz"
    )
    assert err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []
