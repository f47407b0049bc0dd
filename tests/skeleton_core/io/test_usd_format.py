"""USD rigs against Pixar's own skinning: stages authored with pxr (usd_reference),
baked by ``UsdSkel.BakeSkinning`` on a copy, and our ``rig.skin`` compared with the baked
points (in the world: the baked mesh's points through its own baked transform). Also
the stages Blender wrote (tests/data/usd/, scripts/make_blender_fixtures.py), against
BakeSkinning and against Blender's own deformation of the same characters."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from fbx_reference import TOLERANCE as BLENDER_TOLERANCE
from fbx_reference import (
    USD_DATA,
    USD_FILES,
    blender,
    relative_error,
    usd_blender_points,
    weighted,
)
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel  # usd-core, a dependency: never skipped
from scipy.spatial.transform import Rotation
from usd_reference import (
    CHAIN,
    TOLERANCE,
    MeshSpec,
    RigSpec,
    animation,
    author,
    baked_points,
    baked_world_points,
    chain_rest,
    chain_spec,
    skel_space,
    translation,
    tube,
    usd_pose,
)

from skeleton_core import RigFormatError, load_rig
from skeleton_core.io.usd_format import read_usd


def assert_matches_bake(
    spec: RigSpec, tmp_path, suffix: str = ".usda", method: str = "lbs"
) -> float:
    """Our skin (by ``method``) against BakeSkinning's: ``spec`` without animation at
    rest (the default time), then with its animation (else a random one) at the three
    sampled times, where BakeSkinning skins (between samples it interpolates points).
    The largest error relative to the bounding-box diagonal."""
    posed = spec.animation or animation(len(spec.joints))
    worst = 0.0
    for label, samples in (("rest", {}), ("posed", posed)):
        path = tmp_path / f"{label}{suffix}"
        author(path, replace(spec, animation=samples))
        rig = read_usd(path)
        for time in sorted(samples) or [Usd.TimeCode.Default()]:
            expected = baked_world_points(path, tmp_path, time)
            ours = rig.skin(usd_pose(rig, path, time), method=method).astype(np.float64)
            diagonal = np.linalg.norm(np.ptp(expected, axis=0))
            error = np.max(np.linalg.norm(ours - expected, axis=1)) / diagonal
            assert error <= TOLERANCE, (label, time, error)
            worst = max(worst, error)
    return worst


# --- exactness against BakeSkinning ---------------------------------------------------------------


@pytest.mark.parametrize("size", [2, 4])
def test_a_chain_skins_as_bake_skinning_at_rest_and_posed(tmp_path, size):
    assert_matches_bake(chain_spec(size), tmp_path)


def test_a_root_scaled_like_mixamos_skins_as_bake_skinning(tmp_path):
    spec = chain_spec(root_scale=0.01)
    assert_matches_bake(spec, tmp_path, ".usdc")
    rig = read_usd(tmp_path / "rest.usdc")
    assert np.allclose(rig.skeleton.rest_scales[0], 0.01)


def test_a_mesh_with_its_own_joint_order_skins_as_bake_skinning(tmp_path):
    spec = chain_spec()
    mesh = spec.meshes[0]
    mesh.joints = [CHAIN[2], CHAIN[0], CHAIN[1]]  # skeleton joint j is the mesh's (j + 1) % 3
    mesh.joint_indices = (mesh.joint_indices + 1) % 3
    assert_matches_bake(spec, tmp_path)


def test_constant_interpolation_moves_the_mesh_rigidly_as_bake_skinning(tmp_path):
    spec = chain_spec()
    mesh = spec.meshes[0]
    mesh.interpolation, mesh.element_size = "constant", 2
    mesh.joint_indices, mesh.joint_weights = np.array([1, 2]), np.array([0.7, 0.3])
    assert_matches_bake(spec, tmp_path)


def test_a_geom_bind_transform_skins_as_bake_skinning(tmp_path):
    spec = chain_spec()
    geom_bind = translation(0.2, -0.5, 0.1)
    geom_bind[:3, :3] = Rotation.from_euler("xyz", [0.2, -0.4, 0.1]).as_matrix() * 1.5
    spec.meshes[0].geom_bind = geom_bind
    assert_matches_bake(spec, tmp_path)


def test_two_meshes_merge_into_one_rig_as_bake_skinning(tmp_path):
    spec = chain_spec()
    points, counts, indices = tube(rings=3, around=5)
    points[:, 0] += 1.5
    second = MeshSpec(
        "Ribbon", points, counts, indices, np.array([2]), np.array([1.0]), 1, "constant"
    )
    spec.meshes.append(second)
    assert_matches_bake(spec, tmp_path)
    rig = read_usd(tmp_path / "rest.usda")
    assert [part.name for part in rig.mesh.parts] == ["/Root/Tube", "/Root/Ribbon"]
    assert rig.num_vertices == 7 * 6 + 3 * 5


def dual_quaternion_chain(change: str) -> RigSpec:
    """The chain's mesh with ``skel:skinningMethod = dualQuaternion``; "root": under a
    0.01 SkelRoot scale, elementSize 4; "scaled": its middle joint's rest (and bind)
    scaled unevenly, so that the posed skinning matrices S inv(B) carry scale."""
    spec = chain_spec(4, root_scale=0.01) if change == "root" else chain_spec()
    if change == "scaled":
        spec.rest[1, :3, :3] = spec.rest[1, :3, :3] @ np.diag([1.5, 0.8, 1.2])
        spec.bind = skel_space(spec.rest)
    spec.meshes[0].skinning_method = "dualQuaternion"
    return spec


@pytest.mark.parametrize("change", ["plain", "root", "scaled"])
def test_a_dual_quaternion_mesh_asks_for_dqs_and_skins_as_bake_skinning(tmp_path, change):
    spec = dual_quaternion_chain(change)
    assert_matches_bake(spec, tmp_path, method="dqs")
    rig = read_usd(tmp_path / "posed.usda")
    assert rig.skinning_method == "dqs"
    # the bake is DQS's, not LBS's: the same pose skinned linearly is far from it
    expected = baked_world_points(tmp_path / "posed.usda", tmp_path, 3.0)
    linear = rig.skin(usd_pose(rig, tmp_path / "posed.usda", 3.0)).astype(np.float64)
    assert np.abs(linear - expected).max() > 1e3 * TOLERANCE * np.ptp(expected, axis=0).max()


def test_the_skinning_method_is_the_meshes(tmp_path):
    path = tmp_path / "rig.usda"
    spec = chain_spec()
    author(path, spec)
    assert read_usd(path).skinning_method == "lbs"  # unauthored: classicLinear
    points, counts, indices = tube(rings=3, around=5)
    second = MeshSpec("Ribbon", points, counts, indices, np.array([2]), np.array([1.0]), 1)
    second.interpolation, second.skinning_method = "constant", "dualQuaternion"
    spec.meshes.append(second)
    author(tmp_path / "two.usda", spec)
    assert read_usd(tmp_path / "two.usda").skinning_method == "mixed"
    spec.meshes[0].skinning_method = "dualQuaternion"
    author(tmp_path / "both.usda", spec)
    assert read_usd(tmp_path / "both.usda").skinning_method == "dqs"


def test_two_skel_roots_hang_under_one_stage_node_and_skin_as_bake_skinning(tmp_path):
    path = tmp_path / "two_roots.usda"
    author(path, chain_spec())
    stage = Usd.Stage.Open(str(path))
    layer = stage.GetRootLayer()
    assert Sdf.CopySpec(layer, "/Root", layer, "/Other")
    other = stage.GetPrimAtPath("/Other")
    UsdSkel.BindingAPI(other.GetChild("Tube")).GetSkeletonRel().SetTargets(["/Other/Skel"])
    UsdGeom.Xformable(other).AddTranslateOp().Set(Gf.Vec3d(3, 0, 1))
    layer.Save()
    rig = read_usd(path)
    assert rig.skeleton.names[:2] == ("stage", "Skel")
    assert rig.skeleton.names[5] == "Skel (2)"
    assert list(rig.skeleton.parents) == [-1, 0, 1, 2, 3, 0, 5, 6, 7]
    expected = baked_world_points(path, tmp_path, Usd.TimeCode.Default())
    ours = rig.skin(np.zeros((rig.num_joints, 3))).astype(np.float64)
    diagonal = np.linalg.norm(np.ptp(expected, axis=0))
    assert np.max(np.linalg.norm(ours - expected, axis=1)) <= TOLERANCE * diagonal
    assert read_usd(path, skin=1).skeleton.names == ("Skel", "hip", "knee", "ankle")
    with pytest.raises(RigFormatError, match=r"two_roots\.usda: there is no skeleton 2"):
        read_usd(path, skin=2)


def test_the_real_model1_written_to_usd_skins_as_bake_skinning(tmp_path, models_dir):
    source = load_rig(models_dir / "Model1")
    skeleton = source.skeleton
    paths: list[str] = []
    for joint, parent in enumerate(skeleton.parents):
        assert parent < joint  # USD lists a parent before its children
        paths.append(f"j{joint}" if parent < 0 else f"{paths[parent]}/j{joint}")
    rest = np.stack([translation(*offset) for offset in skeleton.offsets])
    weights = np.asarray(
        source.weights.toarray() if hasattr(source.weights, "toarray") else source.weights
    )
    size = int(np.max(np.count_nonzero(weights, axis=1)))
    order = np.argsort(-weights, axis=1, kind="stable")[:, :size]
    influences = np.take_along_axis(weights, order, axis=1)
    mesh = MeshSpec(
        "Model1",
        source.mesh.vertices,
        [3] * len(source.mesh.faces),
        source.mesh.faces.ravel().tolist(),
        order.ravel(),
        influences.ravel(),
        size,
    )
    bind = skeleton.rest_world_transforms
    spec = RigSpec(paths, rest, bind, [mesh], animation=animation(len(paths), seed=3))
    assert_matches_bake(spec, tmp_path, ".usdc")
    rig = read_usd(tmp_path / "rest.usdc")
    assert np.array_equal(rig.mesh.faces, source.mesh.faces)
    assert np.allclose(rig.rest_points, source.rest_points, atol=1e-5)


def test_a_transform_with_only_time_samples_is_read_at_its_first(tmp_path):
    # as Blender writes the SkelRoot's: at the default time it would be the identity
    path = tmp_path / "sampled.usda"
    author(path, chain_spec())
    stage = Usd.Stage.Open(str(path))
    scale = UsdGeom.Xformable(stage.GetPrimAtPath("/Root")).AddScaleOp()
    scale.Set(Gf.Vec3f(0.01), 1.0)
    scale.Set(Gf.Vec3f(0.02), 5.0)
    stage.GetRootLayer().Save()
    rig = read_usd(path)
    np.testing.assert_allclose(rig.skeleton.rest_scales[0], 0.01, rtol=1e-6)
    expected = baked_world_points(path, tmp_path, 1.0)
    ours = rig.skin(rig.skeleton.rest_pose()).astype(np.float64)
    diagonal = np.linalg.norm(np.ptp(expected, axis=0))
    assert np.max(np.linalg.norm(ours - expected, axis=1)) <= TOLERANCE * diagonal


# --- Blender's files -----------------------------------------------------------------------------


@pytest.mark.parametrize("name", USD_FILES)
def test_blenders_stage_at_rest_skins_as_bake_skinning_and_as_blender(tmp_path, name):
    path = USD_DATA / USD_FILES[name]
    rig = read_usd(path)
    ours = rig.skin(rig.skeleton.rest_pose()).astype(np.float64)
    (baked,) = baked_points(path, tmp_path, [Usd.TimeCode.EarliestTime()], animated=False)
    assert set(baked) == {part.name for part in rig.mesh.parts}  # every mesh of the stage
    expected = np.concatenate([baked[part.name] for part in rig.mesh.parts])
    diagonal = np.linalg.norm(np.ptp(expected, axis=0))
    assert np.max(np.linalg.norm(ours - expected, axis=1)) <= TOLERANCE * diagonal
    theirs, kept = usd_blender_points(rig, blender(name, USD_DATA), "rest"), weighted(rig, name)
    assert relative_error(ours[kept], theirs[kept]) <= BLENDER_TOLERANCE


def test_blenders_props_are_rigid_nodes_under_the_stage():
    rig = read_usd(USD_DATA / "prop.usda")
    skeleton = rig.skeleton
    parent = {
        n: skeleton.names[p] if p >= 0 else None
        for n, p in zip(skeleton.names, skeleton.parents, strict=True)
    }
    expected = {"Rig": "stage", "b0": "Rig", "b1": "b0", "b2": "b1", "Prop": "stage"}
    assert parent == {**expected, "Base": "stage", "stage": None}
    joints = {n for n, j in zip(skeleton.names, skeleton.is_joint, strict=True) if j}
    assert joints == {"b0", "b1", "b2"}
    weights = rig.weights.toarray()
    names = {part.name.rsplit("/", 2)[-2]: part for part in rig.mesh.parts}
    prim_paths = [part.name for part in rig.mesh.parts]  # Blender's: Rig/<object>/<mesh>
    assert prim_paths[0].endswith("Rig/Ribbon/Ribbon")  # the skinned, then the rigid
    assert {p.removeprefix("/root") for p in prim_paths} == {
        f"/Rig/{n}/{n}" for n in ("Ribbon", "Prop", "Base")
    }
    for node in ("Prop", "Base"):
        part = names[node]
        rows = weights[part.vertex_start : part.vertex_stop]
        assert part.vertex_stop - part.vertex_start == 8
        np.testing.assert_array_equal(rows[:, skeleton.names.index(node)], 1.0)
        assert np.count_nonzero(rows) == 8


def test_blenders_mixamo_stage_is_y_up_in_centimetres():
    rig = read_usd(USD_DATA / "mixamo.usda")
    assert (rig.up_axis, rig.meters_per_unit) == ("y", 0.01)
    joints = [n for n, j in zip(rig.skeleton.names, rig.skeleton.is_joint, strict=True) if j]
    assert joints == ["mixamorig_Hips", "mixamorig_Spine", "mixamorig_Head"]  # ':' is no USD name
    size = np.ptp(rig.rest_points, axis=0)
    assert size[1] == pytest.approx(80.0, rel=1e-5)  # the 0.8 m body, upright


# --- what the reader keeps, and refuses ---------------------------------------------------------


def test_the_skeleton_is_the_skel_prim_above_the_joint_tree(tmp_path):
    path = tmp_path / "chain.usda"
    author(path, chain_spec())
    rig = load_rig(path)  # the registry picks the USD reader
    assert rig.skeleton.names == ("Skel", "hip", "knee", "ankle")
    assert list(rig.skeleton.parents) == [-1, 0, 1, 2]
    assert list(rig.skeleton.is_joint) == [False, True, True, True]
    assert rig.up_axis == "y" and rig.meters_per_unit == 0.01
    quads = 6 * 6
    assert rig.mesh.faces.shape == (2 * quads, 3)  # each quad a fan of two triangles


def test_the_up_axis_is_the_stages(tmp_path):
    path = tmp_path / "z_up.usda"
    author(path, chain_spec(up_axis="Z"))
    assert read_usd(path).up_axis == "z"


def test_polygons_become_triangle_fans(tmp_path):
    points = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0.5, 1.5, 0], [0, 1, 0.0]])
    mesh = MeshSpec(
        "Pentagon", points, [5], [0, 1, 2, 3, 4], np.array([0]), np.array([1.0]), 1, "constant"
    )
    rest = chain_rest()
    path = tmp_path / "fan.usda"
    author(path, RigSpec(CHAIN, rest, skel_space(rest), [mesh]))
    assert read_usd(path).mesh.faces.tolist() == [[0, 1, 2], [0, 2, 3], [0, 3, 4]]


def test_a_stage_without_a_skel_root_is_refused_by_name(tmp_path):
    path = tmp_path / "plain.usda"
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.Mesh.Define(stage, "/Mesh")
    stage.GetRootLayer().Save()
    with pytest.raises(RigFormatError, match=r"plain\.usda: the stage has no SkelRoot"):
        load_rig(path)


def test_a_file_that_is_not_usd_is_refused_by_name(tmp_path):
    path = tmp_path / "broken.usda"
    path.write_text('#usda 1.0\ndef Xform "A" {\n  this is not usd\n')
    with pytest.raises(
        RigFormatError, match=r"broken\.usda:3: not a USD file.*Expected \}"
    ) as error:
        read_usd(path)
    assert error.value.line == 3


@pytest.mark.parametrize(
    ("suffix", "data"),
    [(".usdc", bytes(range(256)) * 2), (".usda", b""), (".usdz", b"PK\x03\x04garbage")],
)
def test_bytes_that_are_not_usd_are_refused_by_name(tmp_path, suffix, data):
    path = tmp_path / f"noise{suffix}"
    path.write_bytes(data)
    with pytest.raises(RigFormatError, match=rf"noise\{suffix}: not a USD file USD can open"):
        read_usd(path)


MESH_DAMAGE = {
    "short influences": lambda m: replace(
        m, joint_indices=m.joint_indices[:-3], joint_weights=m.joint_weights[:-3]
    ),
    "a face beyond the points": lambda m: replace(m, indices=[999, *m.indices[1:]]),
    "counts short of the indices": lambda m: replace(m, counts=m.counts[:-1]),
    "skel:joints naming no joint": lambda m: replace(m, joints=["x", "y", "z"]),
    "non-finite points": lambda m: replace(m, points=m.points * np.nan),
}


@pytest.mark.parametrize("damage", MESH_DAMAGE)
def test_a_damaged_mesh_is_refused_by_name(tmp_path, damage):
    spec = chain_spec()
    spec.meshes = [MESH_DAMAGE[damage](spec.meshes[0])]
    path = tmp_path / "damaged.usda"
    author(path, spec)
    with pytest.raises(RigFormatError, match=r"damaged\.usda: "):
        read_usd(path)


def test_skeleton_transforms_that_do_not_fit_are_refused_by_name(tmp_path):
    spec = chain_spec()
    path = tmp_path / "few_binds.usda"
    author(path, replace(spec, bind=spec.bind[:2]))
    with pytest.raises(RigFormatError, match=r"few_binds\.usda: .*bindTransforms"):
        read_usd(path)
    sheared = spec.rest.copy()
    sheared[1, 0, 1] = 0.5
    path = tmp_path / "shear.usda"
    author(path, replace(spec, rest=sheared))
    with pytest.raises(RigFormatError, match=r"shear\.usda: knee's transform has shear"):
        read_usd(path)


def test_rest_transforms_composed_in_float32_are_read_and_skin_as_bake_skinning(tmp_path):
    # Blender's USD export: a rotation whose axes are off square by float32 rounding
    # (~1e-5 after a chain of products), as in its RobotExpressive. Pixar skins the matrices.
    spec = chain_spec()
    rest = spec.rest.copy()
    angle = 0.3
    turn = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    rest[1, :2, :2] = turn + np.array([[8e-6, 0.0], [-3e-6, 6e-6]])
    assert_matches_bake(replace(spec, rest=rest, bind=skel_space(rest)), tmp_path)


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(RigFormatError, match=r"absent\.usd: cannot read file \(no such file\)"):
        load_rig(tmp_path / "absent.usd")


def test_joint_indices_beyond_the_joints_are_refused(tmp_path):
    spec = chain_spec()
    spec.meshes[0].joint_indices = spec.meshes[0].joint_indices * 0 + 5
    path = tmp_path / "beyond.usda"
    author(path, spec)
    with pytest.raises(RigFormatError, match=r"beyond\.usda: .*"):
        read_usd(path)


def test_pxr_is_not_imported_by_skeleton_core():
    import subprocess
    import sys

    code = "import skeleton_core, sys; print('pxr' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.stdout.strip() == "False", result.stderr
