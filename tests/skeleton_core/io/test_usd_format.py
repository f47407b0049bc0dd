"""USD rigs against Pixar's own skinning: stages authored here with pxr, baked by
``UsdSkel.BakeSkinning`` on a copy, and our ``rig.skin`` compared with the baked points
(in the world: the baked mesh's points through its own baked transform)."""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field, replace

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom, UsdSkel, Vt  # usd-core, a dependency: never skipped
from scipy.spatial.transform import Rotation

from skeleton_core import Pose, RigFormatError, load_rig
from skeleton_core.io.usd_format import read_usd

# Our skin against BakeSkinning's, relative to the skin's bounding-box diagonal.
TOLERANCE = 1e-6


@dataclass
class MeshSpec:
    """One skinned mesh: (n, 3) points, polygon counts and indices, (n*k,) or (k,)
    influences of elementSize k, the mesh's own joint list, its geomBindTransform."""

    name: str
    points: np.ndarray
    counts: list[int]
    indices: list[int]
    joint_indices: np.ndarray
    joint_weights: np.ndarray
    element_size: int
    interpolation: str = "vertex"
    joints: list[str] | None = None
    geom_bind: np.ndarray | None = None  # (4, 4) column-vector matrix


@dataclass
class RigSpec:
    """A Skeleton: joint paths, (J, 4, 4) column-vector local rest and skeleton-space
    bind transforms; its meshes; the SkelRoot's scale; animation samples
    {time: (J, 4) quaternions (x, y, z, w)} rotating the rest translations."""

    joints: list[str]
    rest: np.ndarray
    bind: np.ndarray
    meshes: list[MeshSpec]
    root_scale: float = 1.0
    up_axis: str = "Y"
    animation: dict[float, np.ndarray] = field(default_factory=dict)


def row_matrices(columns: np.ndarray) -> Vt.Matrix4dArray:
    return Vt.Matrix4dArray([Gf.Matrix4d(m.T.tolist()) for m in columns])


def author(path, spec: RigSpec) -> None:
    """Write ``spec`` as a stage: /Root (SkelRoot) > Skel (Skeleton), meshes."""
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, spec.up_axis)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    root = UsdSkel.Root.Define(stage, "/Root")
    if spec.root_scale != 1.0:
        UsdGeom.Xformable(root).AddScaleOp().Set(Gf.Vec3f(spec.root_scale))
    skel = UsdSkel.Skeleton.Define(stage, "/Root/Skel")
    skel.CreateJointsAttr(spec.joints)
    skel.CreateRestTransformsAttr(row_matrices(spec.rest))
    skel.CreateBindTransformsAttr(row_matrices(spec.bind))
    if spec.animation:
        author_animation(stage, skel, spec)
    for mesh_spec in spec.meshes:
        mesh = UsdGeom.Mesh.Define(stage, f"/Root/{mesh_spec.name}")
        mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(mesh_spec.points.astype(np.float32)))
        mesh.CreateFaceVertexCountsAttr(mesh_spec.counts)
        mesh.CreateFaceVertexIndicesAttr(mesh_spec.indices)
        UsdGeom.Xformable(mesh).AddTranslateOp().Set(Gf.Vec3d(5, 0, 0))  # ignored by UsdSkel
        binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
        binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
        size, interpolation = mesh_spec.element_size, mesh_spec.interpolation
        binding.CreateJointIndicesPrimvar(interpolation == "constant", size).Set(
            Vt.IntArray([int(i) for i in mesh_spec.joint_indices])
        )
        binding.CreateJointWeightsPrimvar(interpolation == "constant", size).Set(
            Vt.FloatArray([float(w) for w in mesh_spec.joint_weights])
        )
        if mesh_spec.joints is not None:
            binding.CreateJointsAttr(mesh_spec.joints)
        if mesh_spec.geom_bind is not None:
            binding.CreateGeomBindTransformAttr(Gf.Matrix4d(mesh_spec.geom_bind.T.tolist()))
    stage.GetRootLayer().Save()


def author_animation(stage, skel, spec: RigSpec) -> None:
    animation = UsdSkel.Animation.Define(stage, "/Root/Skel/Anim")
    animation.CreateJointsAttr(spec.joints)
    translations = Vt.Vec3fArray.FromNumpy(spec.rest[:, :3, 3].astype(np.float32))
    animation.CreateTranslationsAttr().Set(translations)
    animation.CreateScalesAttr().Set(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * len(spec.joints)))
    rotations = animation.CreateRotationsAttr()
    for time, quaternions in spec.animation.items():
        rotations.Set(
            Vt.QuatfArray([Gf.Quatf(float(q[3]), *map(float, q[:3])) for q in quaternions]),
            time,
        )
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets(
        [animation.GetPath()]
    )


def baked_world_points(path, tmp_path, time) -> np.ndarray:
    """BakeSkinning on a copy of ``path``: every mesh's points at ``time`` in the world,
    (N, 3), meshes in stage order."""
    copy = tmp_path / f"baked_{path.name}"
    shutil.copy(path, copy)
    stage = Usd.Stage.Open(str(copy))
    assert UsdSkel.BakeSkinning(stage.Traverse())
    out = []
    for prim in stage.Traverse():
        if prim.IsA(UsdGeom.Mesh):
            points = np.array(UsdGeom.Mesh(prim).GetPointsAttr().Get(time), dtype=np.float64)
            to_world = np.array(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(time))
            out.append(points @ to_world[:3, :3] + to_world[3, :3])
    return np.concatenate(out)


def usd_pose(rig, path, time) -> Pose:
    """The Skeleton's local joint transforms at ``time`` (pxr's own), as a Pose of the
    rig: node 0 is the Skeleton prim's, at rest; joints follow in order."""
    stage = Usd.Stage.Open(str(path))
    cache = UsdSkel.Cache()
    query = cache.GetSkelQuery(UsdSkel.Skeleton(stage.GetPrimAtPath("/Root/Skel")))
    local = np.array(query.ComputeJointLocalTransforms(time)).transpose(0, 2, 1)
    skeleton = rig.skeleton
    scales = np.linalg.norm(local[:, :3, :3], axis=1)
    rotations = Rotation.from_matrix(local[:, :3, :3] / scales[:, None, :]).as_quat()
    return Pose(
        np.vstack([skeleton.rest_rotations[:1], rotations]),
        np.vstack([skeleton.offsets[:1], local[:, :3, 3]]),
        np.vstack([skeleton.rest_scales[:1], scales]),
    )


def assert_matches_bake(spec: RigSpec, tmp_path, suffix: str = ".usda") -> float:
    """Our skin against BakeSkinning's: ``spec`` without animation at rest (the default
    time), then with its animation (else a random one) at the three sampled times,
    where BakeSkinning skins (between samples it interpolates points). The largest
    error relative to the bounding-box diagonal."""
    posed = spec.animation or animation(len(spec.joints))
    worst = 0.0
    for label, samples in (("rest", {}), ("posed", posed)):
        path = tmp_path / f"{label}{suffix}"
        author(path, replace(spec, animation=samples))
        rig = read_usd(path)
        for time in sorted(samples) or [Usd.TimeCode.Default()]:
            expected = baked_world_points(path, tmp_path, time)
            ours = rig.skin(usd_pose(rig, path, time)).astype(np.float64)
            diagonal = np.linalg.norm(np.ptp(expected, axis=0))
            error = np.max(np.linalg.norm(ours - expected, axis=1)) / diagonal
            assert error <= TOLERANCE, (label, time, error)
            worst = max(worst, error)
    return worst


# --- the stages ---------------------------------------------------------------------------------


def translation(x: float, y: float, z: float) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, 3] = (x, y, z)
    return matrix


CHAIN = ["hip", "hip/knee", "hip/knee/ankle"]
LENGTH = 2.0


def chain_rest() -> np.ndarray:
    """(3, 4, 4): the root lifted, each next joint LENGTH up, the last turned a little."""
    rest = np.stack(
        [translation(0.5, 1.0, 0), translation(0, LENGTH, 0), translation(0, LENGTH, 0)]
    )
    rest[2, :3, :3] = Rotation.from_euler("z", 0.3).as_matrix()
    return rest


def skel_space(rest: np.ndarray) -> np.ndarray:
    out = rest.copy()
    out[1] = out[0] @ rest[1]
    out[2] = out[1] @ rest[2]
    return out


def tube(rings: int = 7, around: int = 6) -> tuple[np.ndarray, list[int], list[int]]:
    """A tube along +y from y = 1 to 1 + 2 LENGTH: (rings*around, 3) points and quads."""
    heights = np.linspace(1.0, 1.0 + 2 * LENGTH, rings)
    angles = np.linspace(0, 2 * np.pi, around, endpoint=False)
    points = np.array(
        [[0.5 + 0.3 * np.cos(a), y, 0.3 * np.sin(a)] for y in heights for a in angles]
    )
    counts, indices = [], []
    for r in range(rings - 1):
        for a in range(around):
            b = (a + 1) % around
            counts.append(4)
            indices += [r * around + a, r * around + b, (r + 1) * around + b, (r + 1) * around + a]
    return points, counts, indices


def chain_weights(points: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """Influences of elementSize ``size``: the two joints nearest along y blended (then
    zero-weight padding naming joint 0)."""
    t = np.clip((points[:, 1] - 1.0) / LENGTH, 0, 2 - 1e-9)
    lower = np.floor(t).astype(int)
    upper_weight = t - lower
    indices = np.zeros((len(points), size), dtype=int)
    weights = np.zeros((len(points), size))
    indices[:, 0], indices[:, 1] = lower, lower + 1
    weights[:, 0], weights[:, 1] = 1 - upper_weight, upper_weight
    if size == 4:  # the weight spread over more entries, one joint twice
        indices[:, 2], weights[:, 2] = lower, 0.25 * weights[:, 0]
        weights[:, 0] *= 0.75
    return indices.ravel(), weights.ravel()


def chain_spec(size: int = 2, **changes) -> RigSpec:
    points, counts, indices = tube()
    joint_indices, joint_weights = chain_weights(points, size)
    mesh = MeshSpec("Tube", points, counts, indices, joint_indices, joint_weights, size)
    rest = chain_rest()
    spec = RigSpec(CHAIN, rest, skel_space(rest), [mesh])
    for name, value in changes.items():
        setattr(spec, name, value)
    return spec


def animation(count: int, seed: int = 7) -> dict[float, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {
        float(time): Rotation.from_rotvec(rng.normal(scale=0.6, size=(count, 3))).as_quat()
        for time in (1, 2, 3)
    }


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
    with pytest.raises(RigFormatError, match=r"broken\.usda: not a USD file"):
        read_usd(path)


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
