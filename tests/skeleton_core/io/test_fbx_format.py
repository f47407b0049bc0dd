"""FBX rigs against Blender's own deformation of the meshes it exported.

tests/data/fbx/NAME.fbx were written by scripts/make_blender_fixtures.py (Blender 5.0.1),
with NAME.npz beside them: Blender's evaluated (armature-deformed) world vertices of
each mesh object at rest and posed, its bones' world matrices at rest and posed, and
C, the exporter's map of Blender world space to the file's coordinates.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fbx_reference import DATA, FIXTURES, TOLERANCE, blender, in_file_space, relative_error
from scipy.spatial.transform import Rotation

from skeleton_core import Pose, RigFormatError, load_rig


def blender_points(rig, ref: dict, state: str) -> np.ndarray:
    """Blender's deformed points of the rig's mesh parts (named after their objects),
    in the rig's vertex order and the file's coordinates."""
    points = np.concatenate([ref[f"{state}/{part.name}"] for part in rig.mesh.parts])
    return in_file_space(points, ref["C"])


def blender_pose(rig, ref: dict) -> Pose:
    """The pose Blender's posed bones give: each node moved in the file's world space
    as the nearest Blender bone at or above it moved, W' = C Bp inv(Br) inv(C) W, and
    split into local TRS."""
    skeleton, c = rig.skeleton, ref["C"]
    rest = skeleton.rest_world_transforms
    posed = rest.copy()
    for k in skeleton.order:
        node = int(k)
        while node != -1 and f"bone_rest/{skeleton.names[node]}" not in ref:
            node = int(skeleton.parents[node])
        if node != -1:
            name = skeleton.names[node]
            move = c @ ref[f"bone_posed/{name}"] @ np.linalg.inv(ref[f"bone_rest/{name}"])
            posed[k] = move @ np.linalg.inv(c) @ rest[k]
    local = [
        w if p == -1 else np.linalg.solve(posed[p], w)
        for w, p in zip(posed, skeleton.parents, strict=True)
    ]
    scales = np.array([np.linalg.norm(m[:3, :3], axis=0) for m in local])
    rotations = Rotation.from_matrix(np.array([m[:3, :3] for m in local]) / scales[:, None, :])
    translations = np.array([m[:3, 3] for m in local])
    pose = Pose(rotations.as_quat(), translations, scales)
    # Blender's float32 matrices are orthonormal to ~1e-7
    np.testing.assert_allclose(skeleton.world_transforms(pose), posed, atol=1e-6)
    return pose


@pytest.mark.parametrize("name", FIXTURES)
def test_the_rest_skin_is_blenders_mesh(name):
    rig, ref = load_rig(DATA / f"{name}.fbx"), blender(name)
    expected = blender_points(rig, ref, "rest")
    assert relative_error(rig.skin(rig.skeleton.rest_pose()), expected) <= TOLERANCE


@pytest.mark.parametrize("name", FIXTURES)
def test_a_posed_skin_is_blenders_deformed_mesh(name):
    rig, ref = load_rig(DATA / f"{name}.fbx"), blender(name)
    expected = blender_points(rig, ref, "posed")
    rest = blender_points(rig, ref, "rest")
    assert np.abs(expected - rest).max() > 0.05 * np.linalg.norm(np.ptp(rest, axis=0))
    assert relative_error(rig.skin(blender_pose(rig, ref)), expected) <= TOLERANCE


def test_a_file_written_while_posed_rests_as_blender_with_its_prop_on_its_bone():
    # posed_prop.fbx was written while posed, as Blender writes a character it imported
    # from glTF: the file's bind pose lists the bone-parented cube at its posed world
    # (RobotExpressive's head came out 2.3 m above its neck from that entry): a mesh
    # with shape keys under an empty under a bone.
    rig, ref = load_rig(DATA / "posed_prop.fbx"), blender("posed_prop")
    expected = blender_points(rig, ref, "rest")
    posed = blender_points(rig, ref, "posed")
    cube = next(p for p in rig.mesh.parts if p.name == "Prop")
    on_cube = slice(cube.vertex_start, cube.vertex_stop)
    size = np.linalg.norm(np.ptp(expected, axis=0))
    assert np.abs(posed[on_cube] - expected[on_cube]).max() > 0.1 * size  # the pose moved it
    assert relative_error(rig.skin(rig.skeleton.rest_pose()), expected) <= TOLERANCE


@pytest.mark.parametrize(("name", "up"), [("chain", "y"), ("mixamo", "y"), ("z_up", "z")])
def test_the_up_axis_is_the_files_axis_setting(name, up):
    # Blender's default FBX converts to y-up; z_up.fbx keeps Blender's own z-up axes.
    rig = load_rig(DATA / f"{name}.fbx")
    assert rig.up_axis == up and rig.meters_per_unit == 1.0
    if name == "z_up":  # its numbers stay the file's: Blender's world, unconverted
        ref = blender(name)
        np.testing.assert_allclose(ref["C"], np.eye(4), atol=1e-12)
        expected = blender_points(rig, ref, "rest")
        assert relative_error(rig.skin(rig.skeleton.rest_pose()), expected) <= TOLERANCE
        assert np.ptp(expected[:, 2]) > 5 * np.ptp(expected[:, 1])  # tall in z


def test_blend_shapes_are_morph_targets_with_the_files_default_weights():
    """shapes.fbx: "Bulge" at 0.4 and "Wave" at 0 (scripts/make_blender_fixtures.py); the
    rest skin above (Blender's mesh with its keys applied) holds them to Blender's."""
    rig = load_rig(DATA / "shapes.fbx")
    (targets,) = rig.morph_targets
    (part,) = rig.mesh.parts
    assert (targets.node, targets.start, targets.stop) == (0, 0, part.vertex_stop)
    np.testing.assert_allclose(targets.default_weights, [0.4, 0.0], atol=1e-7)
    # Bulge's vertex group: the bottom row (weight 0) does not move, the top does
    bottom = rig.mesh.vertices[:, 1] < 1e-9
    assert bottom.sum() == 2 and not targets.deltas[0, bottom].any()
    assert np.abs(targets.deltas[:, ~bottom]).max() > 0.05
    base = rig.morphed_rest_points({0: np.zeros(2)})
    np.testing.assert_allclose(
        base + 0.4 * targets.deltas[0], rig.rest_points, atol=1e-6 * np.ptp(base).max()
    )


def test_a_dual_quaternion_skin_asks_for_dqs_and_skins_as_blenders():
    """dqs.fbx's Skin says SkinningType "DualQuaternion"; Blender deformed it with
    "Preserve Volume" (its DQS). LBS is far from that pose's skin, DQS within tolerance."""
    rig, ref = load_rig(DATA / "dqs.fbx"), blender("dqs")
    assert rig.skinning_method == "dqs"
    assert rig.normalized().skinning_method == "dqs"  # a repair keeps what the file asks
    expected, pose = blender_points(rig, ref, "posed"), blender_pose(rig, ref)
    assert relative_error(rig.skin(pose, method="dqs"), expected) <= TOLERANCE
    assert relative_error(rig.skin(pose), expected) > 100 * TOLERANCE


@pytest.mark.parametrize("name", FIXTURES)
def test_a_linear_skin_asks_for_lbs(name):
    assert load_rig(DATA / f"{name}.fbx").skinning_method == "lbs"


def test_the_bones_and_their_ancestors_make_the_skeleton():
    rig = load_rig(DATA / "prop.fbx")
    names = rig.skeleton.names
    joints = {n for n, j in zip(names, rig.skeleton.is_joint, strict=True) if j}
    assert joints == {"b0", "b1", "b2"}
    parent = {
        n: names[p] if p != -1 else None for n, p in zip(names, rig.skeleton.parents, strict=True)
    }
    # The ribbon's node holds its unweighted top row; Blender writes it beside the
    # armature's node, so one node of ours joins the two roots.
    expected = {"b0": "Rig", "b1": "b0", "b2": "b1", "Prop": "b2", "Base": "Rig", "Rig": "scene"}
    assert parent == {**expected, "Ribbon": "scene", "scene": None}
    weights = rig.weights.toarray()
    assert {part.name for part in rig.mesh.parts} == {"Ribbon", "Prop", "Base"}
    for part in rig.mesh.parts:
        rows = weights[part.vertex_start : part.vertex_stop]
        if part.name in ("Prop", "Base"):  # rigid, with their nodes
            np.testing.assert_array_equal(rows[:, names.index(part.name)], 1.0)
        else:  # the ribbon's points above z = 2.9 (the file's y) have no cluster weight
            top = rig.mesh.vertices[part.vertex_start : part.vertex_stop, 1] > 2.9
            assert top.sum() == 2
            np.testing.assert_array_equal(rows[top, names.index("Ribbon")], 1.0)
            assert not rows[~top, names.index("Ribbon")].any()


def test_a_centimetre_armature_scaled_001_has_bones_of_the_meshs_size():
    rig, ref = load_rig(DATA / "mixamo.fbx"), blender("mixamo")
    world = rig.skeleton.rest_world_transforms[:, :3, 3]
    names = rig.skeleton.names
    heads = {n[len("bone_rest/") :]: m[:3, 3] for n, m in ref.items() if n.startswith("bone_rest/")}
    size = np.linalg.norm(np.ptp(blender_points(rig, ref, "rest"), axis=0))
    hips, spine, head = (f"mixamorig:{n}" for n in ("Hips", "Spine", "Head"))  # Mixamo's names
    for child, parent in ((spine, hips), (head, spine)):
        ours = np.linalg.norm(world[names.index(child)] - world[names.index(parent)])
        theirs = np.linalg.norm(heads[child] - heads[parent])  # metres in Blender's world
        assert ours == pytest.approx(theirs, rel=1e-6)
        assert 0.1 * size < ours < size
    armature = names.index("Armature")
    np.testing.assert_allclose(rig.skeleton.rest_scales[armature], 0.01, rtol=1e-6)


def test_several_files_load_one_after_another():
    for name in (*FIXTURES, "chain", "mixamo"):
        rig = load_rig(DATA / f"{name}.fbx")
        ref = blender(name)
        assert rig.num_vertices == sum(len(ref[f"rest/{p.name}"]) for p in rig.mesh.parts)


def test_a_process_that_loads_an_fbx_exits_cleanly():
    root = Path(__file__).parents[3]
    script = (
        "import sys; from skeleton_core import load_rig; rig = load_rig(sys.argv[1]); print(rig)"
    )
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")]),
    }
    done = subprocess.run(
        [sys.executable, "-c", script, str(DATA / "prop.fbx")],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert "Rig('prop', 8 joints" in done.stdout


@pytest.mark.parametrize("fraction", [0.0, 0.01, 0.3, 0.6, 0.95])
def test_a_truncated_file_is_a_format_error(tmp_path, fraction):
    data = (DATA / "chain.fbx").read_bytes()
    path = tmp_path / "cut.fbx"
    path.write_bytes(data[: int(len(data) * fraction)])
    with pytest.raises(RigFormatError) as error:
        load_rig(path)
    assert error.value.path == os.fspath(path) and error.value.line is None


def test_garbage_and_missing_files_are_format_errors(tmp_path):
    path = tmp_path / "noise.fbx"
    path.write_bytes(np.random.default_rng(0).bytes(5000))
    with pytest.raises(RigFormatError):
        load_rig(path)
    with pytest.raises(RigFormatError, match="no such file"):
        load_rig(tmp_path / "absent.fbx")


@pytest.mark.parametrize("name", ["prop", "shapes"])  # shapes: the blend shapes' reading too
def test_corrupt_bytes_give_a_rig_or_a_format_error(tmp_path, name):
    data = bytearray((DATA / f"{name}.fbx").read_bytes())
    rng = np.random.default_rng(1)
    for trial in range(20):
        spoiled = bytearray(data)
        for at in rng.integers(0, len(data), 8):
            spoiled[at] = int(rng.integers(0, 256))
        path = tmp_path / f"spoiled{trial}.fbx"
        path.write_bytes(bytes(spoiled))
        try:
            rig = load_rig(path)
        except RigFormatError:
            continue
        assert rig.num_vertices > 0
