"""Where a rig comes from: a file, and which of its skins (no Qt)."""

from __future__ import annotations

import pytest
from handmade_rigs import write_two_skin_gltf

from app.model import rig_source
from skeleton_core import RigFormatError
from skeleton_core.io import GltfSkin


def test_only_gltf_files_list_skins(models_dir, gltf_dir, tmp_path):
    assert rig_source.skins(models_dir / "Model1") == []
    assert rig_source.skins(models_dir / "Model1.obj") == []
    found = rig_source.skins(gltf_dir / "RiggedFigure.gltf")
    assert [(s.index, s.name) for s in found] == [(None, "the whole scene"), (0, "Armature")]
    twins = write_two_skin_gltf(tmp_path / "Twins.GLTF")  # suffixes in any case
    assert [(s.index, s.name, s.num_vertices) for s in rig_source.skins(twins)] == [
        (None, "the whole scene", 10),
        (0, "Left", 4),
        (1, "Right", 6),
    ]
    (tmp_path / "Broken.glb").write_bytes(b"glTF nonsense")
    with pytest.raises(RigFormatError, match=r"Broken\.glb"):
        rig_source.skins(tmp_path / "Broken.glb")


def test_labels_name_each_skin_and_tell_equal_ones_apart():
    skins = [
        GltfSkin(0, "Body", 19, 370),
        GltfSkin(1, "", 2, 10),
        GltfSkin(2, "Body", 19, 370),
    ]
    assert rig_source.skin_labels(skins) == [
        "Body — 19 joints, 370 vertices [0]",
        "skin 1 — 2 joints, 10 vertices",
        "Body — 19 joints, 370 vertices [2]",
    ]


def test_the_default_is_the_first_skin_with_the_most_vertices():
    skins = [GltfSkin(0, "a", 2, 10), GltfSkin(1, "b", 3, 40), GltfSkin(2, "c", 9, 40)]
    assert rig_source.default_skin(skins) == 1
    assert rig_source.default_skin([]) == 0
    whole = GltfSkin(None, "the whole scene", 9, 50)
    assert rig_source.default_skin([whole, *skins]) == 0, "the whole scene comes first"
    assert rig_source.file_skins([whole, *skins]) == skins


def test_check_skin_names_the_file_and_the_choices(tmp_path):
    skins = [GltfSkin(0, "a", 2, 10), GltfSkin(1, "b", 3, 40)]
    rig_source.check_skin(
        tmp_path / "x.gltf", 1, [GltfSkin(None, "the whole scene", 5, 50), *skins]
    )
    with pytest.raises(RigFormatError, match=r"x\.gltf: no skin 2: .* 2 skins \(indices 0\.\.1\)"):
        rig_source.check_skin(tmp_path / "x.gltf", 2, skins)
    rig_source.check_skin(tmp_path / "Model1", 0, [])  # a 6.837 rig has the one skin 0
    with pytest.raises(RigFormatError, match=r"1 skin \(index 0\)"):
        rig_source.check_skin(tmp_path / "Model1", 1, [])


def test_load_takes_the_skin_asked_for(tmp_path, models_dir):
    twins = write_two_skin_gltf(tmp_path / "Twins.gltf")
    assert rig_source.load(twins).num_vertices == 10, "the whole scene: both skins"
    assert rig_source.load(twins, 0).num_vertices == 4
    assert rig_source.load(models_dir / "Model1", 0).num_joints == 18


def test_skins_of_one_skeleton_open_whole_without_asking(tmp_path, gltf_dir):
    from exporter_fixtures import threejs_skins

    for path in (threejs_skins(tmp_path / "three.glb"), gltf_dir / "RobotExpressive.glb"):
        found = rig_source.skins(path)
        assert len(rig_source.file_skins(found)) >= 3
        assert {s.skeleton for s in rig_source.file_skins(found)} == {0}
        assert not rig_source.asks_for_a_skin(found)
    twins = rig_source.skins(write_two_skin_gltf(tmp_path / "Twins.gltf"))
    assert [s.skeleton for s in twins] == [None, 0, 1], "no joint in common"
    assert rig_source.asks_for_a_skin(twins)
    # Skins linked through a third share one skeleton.
    linked = [GltfSkin(0, "a", 2, 1, 0), GltfSkin(1, "b", 2, 1, 1), GltfSkin(2, "c", 2, 1, 0)]
    assert rig_source.asks_for_a_skin(linked)
    assert not rig_source.asks_for_a_skin([GltfSkin(0, "a", 2, 1, 0), GltfSkin(2, "c", 2, 1, 0)])
