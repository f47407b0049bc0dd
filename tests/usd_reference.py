"""USD stages authored with pxr for the USD reader's tests, and Pixar's skinning of
them: specs of a Skeleton and its meshes, ``author`` to write one, ``baked_world_points``
and ``baked_points`` / ``baked_frames`` for what ``UsdSkel.BakeSkinning`` makes of it (or
of any stage), ``validation_errors`` for what Pixar's validators say of a file, and a
small joint chain inside a tube."""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field

import numpy as np
from pxr import Gf, Usd, UsdGeom, UsdSkel, UsdValidation, Vt  # usd-core: never skipped
from scipy.spatial.transform import Rotation

from skeleton_core import Pose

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
    # (name, (k, 3) offsets, (k,) point indices or None for every point)
    blend_shapes: list[tuple[str, np.ndarray, np.ndarray | None]] = field(default_factory=list)
    skinning_method: str | None = None  # skel:skinningMethod, unauthored if None


@dataclass
class RigSpec:
    """A Skeleton: joint paths, (J, 4, 4) column-vector local rest and skeleton-space
    bind transforms; its meshes; the SkelRoot's scale; animation samples
    {time: (J, 4) quaternions (x, y, z, w)} rotating the rest translations of the
    joints ``animated`` lists."""

    joints: list[str]
    rest: np.ndarray
    bind: np.ndarray
    meshes: list[MeshSpec]
    root_scale: float = 1.0
    up_axis: str = "Y"
    animation: dict[float, np.ndarray] = field(default_factory=dict)
    animated: list[int] | None = None  # the joints the animation names; default all
    # the animation's blendShapes names and {time: (B,) blendShapeWeights}
    shape_names: list[str] = field(default_factory=list)
    shape_weights: dict[float, np.ndarray] = field(default_factory=dict)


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
        if mesh_spec.blend_shapes:
            author_blend_shapes(stage, binding, mesh, mesh_spec)
        if mesh_spec.skinning_method is not None:
            binding.CreateSkinningMethodAttr(mesh_spec.skinning_method)
    stage.GetRootLayer().Save()


def author_blend_shapes(stage, binding, mesh, spec: MeshSpec) -> None:
    """BlendShape prims under the mesh, named and targeted in ``spec``'s order."""
    paths = []
    for name, offsets, indices in spec.blend_shapes:
        shape = UsdSkel.BlendShape.Define(stage, mesh.GetPath().AppendChild(name))
        shape.CreateOffsetsAttr(Vt.Vec3fArray.FromNumpy(offsets.astype(np.float32)))
        if indices is not None:
            shape.CreatePointIndicesAttr(Vt.IntArray([int(i) for i in indices]))
        paths.append(shape.GetPath())
    binding.CreateBlendShapesAttr([name for name, _, _ in spec.blend_shapes])
    binding.CreateBlendShapeTargetsRel().SetTargets(paths)


def author_animation(stage, skel, spec: RigSpec) -> None:
    """/Root/Skel/Anim: the joints ``spec.animated`` names (in that order), their rest
    translations, unit scales and ``spec.animation``'s rotations at its times."""
    animated = spec.animated if spec.animated is not None else list(range(len(spec.joints)))
    animation = UsdSkel.Animation.Define(stage, "/Root/Skel/Anim")
    animation.CreateJointsAttr([spec.joints[j] for j in animated])
    translations = Vt.Vec3fArray.FromNumpy(spec.rest[animated, :3, 3].astype(np.float32))
    animation.CreateTranslationsAttr().Set(translations)
    animation.CreateScalesAttr().Set(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * len(animated)))
    rotations = animation.CreateRotationsAttr()
    for time, quaternions in spec.animation.items():
        rotations.Set(
            Vt.QuatfArray(
                [Gf.Quatf(float(q[3]), *map(float, q[:3])) for q in quaternions[animated]]
            ),
            time,
        )
    if spec.shape_names:
        animation.CreateBlendShapesAttr(spec.shape_names)
        weights = animation.CreateBlendShapeWeightsAttr()
        for time, values in spec.shape_weights.items():
            weights.Set(Vt.FloatArray([float(w) for w in values]), time)
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets(
        [animation.GetPath()]
    )


def author_skeleton_only(
    path,
    joints: list[str],
    rest: np.ndarray,
    samples: dict[float, tuple[np.ndarray, np.ndarray]],
    skel_root: bool = False,
    bind: bool = True,
) -> None:
    """A stage of one Skeleton and its bound SkelAnimation, no mesh (a clip "without
    skin"): at /Skel, or /Root/Skel under a SkelRoot; ``rest`` (J, 4, 4) column-vector
    local rest transforms (and their skeleton-space bindTransforms if ``bind``);
    ``samples`` {time: ((J, 3) translations, (J, 4) rotations (x, y, z, w))}, unit
    scales, 24 time codes per second."""
    stage = Usd.Stage.CreateNew(str(path))
    stage.SetTimeCodesPerSecond(24)
    if skel_root:
        UsdSkel.Root.Define(stage, "/Root")
    skel = UsdSkel.Skeleton.Define(stage, "/Root/Skel" if skel_root else "/Skel")
    skel.CreateJointsAttr(joints)
    skel.CreateRestTransformsAttr(row_matrices(rest))
    if bind:
        world = rest.copy()
        topology = UsdSkel.Topology(joints)
        for j, parent in enumerate(topology.GetParentIndices()):
            if parent >= 0:
                world[j] = world[parent] @ rest[j]
        skel.CreateBindTransformsAttr(row_matrices(world))
    animation = UsdSkel.Animation.Define(stage, skel.GetPath().AppendChild("Anim"))
    animation.CreateJointsAttr(joints)
    animation.CreateScalesAttr().Set(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * len(joints)))
    translations, rotations = animation.CreateTranslationsAttr(), animation.CreateRotationsAttr()
    for time, (moved, turned) in samples.items():
        translations.Set(Vt.Vec3fArray.FromNumpy(moved.astype(np.float32)), time)
        quats = [Gf.Quatf(float(q[3]), *map(float, q[:3])) for q in turned]
        rotations.Set(Vt.QuatfArray(quats), time)
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets(
        [animation.GetPath()]
    )
    stage.GetRootLayer().Save()


def baked_world_points(path, tmp_path, time) -> np.ndarray:
    """BakeSkinning on a copy of ``path``: every mesh's points at ``time`` in the world,
    (N, 3), meshes in stage order."""
    return np.concatenate(list(baked_points(path, tmp_path, [time])[0].values()))


def baked_points(path, tmp_path, times, animated: bool = True) -> list[dict[str, np.ndarray]]:
    """BakeSkinning on a copy of ``path`` (without its Skeletons' animation sources
    unless ``animated``): at each of ``times``, prim path -> (n, 3) points of each mesh in
    the world (its baked points through its own transform), in stage order."""
    copy = tmp_path / f"baked_{path.name}"
    shutil.copy(path, copy)
    stage = Usd.Stage.Open(str(copy))
    if not animated:
        for prim in stage.Traverse():
            if prim.IsA(UsdSkel.Skeleton):
                UsdSkel.BindingAPI(prim).GetAnimationSourceRel().ClearTargets(True)
    assert UsdSkel.BakeSkinning(stage.Traverse())
    meshes = [UsdGeom.Mesh(prim) for prim in stage.Traverse() if prim.IsA(UsdGeom.Mesh)]
    out = []
    for time in times:
        found = {}
        for mesh in meshes:
            points = np.array(mesh.GetPointsAttr().Get(time), dtype=np.float64)
            to_world = np.array(mesh.ComputeLocalToWorldTransform(time))
            found[str(mesh.GetPath())] = points @ to_world[:3, :3] + to_world[3, :3]
        out.append(found)
    return out


def baked_frames(path, tmp_path, times) -> list[np.ndarray]:
    """BakeSkinning once on a copy of ``path`` (a .usda, .usdc or .usdz): every mesh's
    points in the world, (N, 3), meshes in stage order, at each of ``times``."""
    return [np.concatenate(list(found.values())) for found in baked_points(path, tmp_path, times)]


def validation_errors(path) -> list[str]:
    """Every error that all the registered validators report of the file, as
    ``usdchecker`` runs them (usd-core 26 replaced the Python ``UsdUtils.ComplianceChecker``
    with the ``UsdValidation`` framework)."""
    registry = UsdValidation.ValidationRegistry()
    context = UsdValidation.ValidationContext(registry.GetOrLoadAllValidators())
    errors = context.Validate(Usd.Stage.Open(str(path)))
    return [
        error.GetErrorAsString()
        for error in errors
        if error.GetType() == UsdValidation.ValidationErrorType.Error
    ]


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


# --- a joint chain in a tube ---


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


# --- what Blender's USD export writes ---


def author_blender_layout(path) -> None:
    """A stage laid out as Blender 5.0's ``wm.usd_export`` writes an animated character
    (seen in its export of RobotExpressive): a time code range; the SkelRoot's xformOps
    (a 100 scale, a turn, a move) as time samples only, no default value; the chain
    skinned under it and animated; a bone-parented prop as a plain Mesh under an Xform
    whose ops are time-sampled; a second Skeleton of one joint (Blender gives one to a
    mesh with shape keys) with an animation of its own; a static mesh outside the
    SkelRoot and an invisible one, which is not shown."""
    author(path, chain_spec(animation=animation(3)))
    stage = Usd.Stage.Open(str(path))
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(3)
    root = UsdGeom.Xformable(stage.GetPrimAtPath("/Root"))
    move, turn, scale = root.AddTranslateOp(), root.AddRotateXYZOp(), root.AddScaleOp()
    for time in (1.0, 2.0, 3.0):
        move.Set(Gf.Vec3d(0.1 * time, 0.0, -0.2), time)
        turn.Set(Gf.Vec3f(90.0, 10.0 * time, 0.0), time)
        scale.Set(Gf.Vec3f(100.0, 100.0, 100.0 + time), time)
    holder = UsdGeom.Xform.Define(stage, "/Root/Prop_1")
    hold_move, hold_turn = holder.AddTranslateOp(), holder.AddRotateXYZOp()
    for time in (1.0, 2.5, 3.0):
        hold_move.Set(Gf.Vec3d(0.5, 4.0 + time, 0.0), time)
        hold_turn.Set(Gf.Vec3f(0.0, 0.0, 30.0 * time), time)
    cube(stage, "/Root/Prop_1/Mesh", 0.2)
    UsdGeom.Xform.Define(stage, "/Root/Head")
    lone = cube(stage, "/Root/Head/Mesh", 0.3)
    skel = UsdSkel.Skeleton.Define(stage, "/Root/Head/Skel")
    skel.CreateJointsAttr(["joint1"])
    skel.CreateRestTransformsAttr(row_matrices(translation(0, 5, 0)[None]))
    skel.CreateBindTransformsAttr(row_matrices(translation(0, 5, 0)[None]))
    binding = UsdSkel.BindingAPI.Apply(lone.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
    binding.CreateJointIndicesPrimvar(True, 1).Set(Vt.IntArray([0]))
    binding.CreateJointWeightsPrimvar(True, 1).Set(Vt.FloatArray([1.0]))
    head = UsdSkel.Animation.Define(stage, "/Root/Head/Skel/Anim")
    head.CreateJointsAttr(["joint1"])
    head.CreateTranslationsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(0, 5, 0)]))
    head.CreateScalesAttr().Set(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)]))
    spin = head.CreateRotationsAttr()
    for time in (1.0, 3.0):
        spin.Set(
            Vt.QuatfArray([Gf.Quatf(float(np.cos(time / 4)), 0, float(np.sin(time / 4)), 0)]), time
        )
    UsdSkel.BindingAPI.Apply(skel.GetPrim()).CreateAnimationSourceRel().SetTargets([head.GetPath()])
    floor = cube(stage, "/Floor", 3.0)
    floor.AddTranslateOp().Set(Gf.Vec3d(0.0, -1.0, 0.0))
    UsdGeom.Imageable(cube(stage, "/Hidden", 1.0)).MakeInvisible()
    stage.GetRootLayer().Save()


def cube(stage, path: str, size: float) -> UsdGeom.Mesh:
    """A cube of edge ``size`` about the prim's origin, as six quads."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * size / 2
    quads = [0, 1, 3, 2, 4, 6, 7, 5, 0, 4, 5, 1, 2, 3, 7, 6, 0, 2, 6, 4, 1, 5, 7, 3]
    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(corners.astype(np.float32)))
    mesh.CreateFaceVertexCountsAttr([4] * 6)
    mesh.CreateFaceVertexIndicesAttr(quads)
    return mesh


def pxr_skinned_points(path, mesh_path: str, skel_path: str, time) -> np.ndarray:
    """A skinned mesh's world points at any ``time`` by UsdSkel's formula from pxr's own
    transforms: X_skel(t) sum_j w_j S_j(t) inv(B_j) G p (``ComputeSkinningTransforms``
    gives S_j inv(B_j)), for times BakeSkinning does not bake (it bakes time codes)."""
    stage = Usd.Stage.Open(str(path))
    skeleton = UsdSkel.Skeleton(stage.GetPrimAtPath(skel_path))
    query = UsdSkel.Cache().GetSkelQuery(skeleton)
    skinning = np.array(query.ComputeSkinningTransforms(time)).transpose(0, 2, 1)
    to_world = np.array(UsdGeom.Xformable(skeleton).ComputeLocalToWorldTransform(time)).T
    mesh = stage.GetPrimAtPath(mesh_path)
    binding = UsdSkel.BindingAPI(mesh)
    points = np.array(UsdGeom.Mesh(mesh).GetPointsAttr().Get(), dtype=np.float64)
    geom_bind = np.array(binding.GetGeomBindTransformAttr().Get() or Gf.Matrix4d(1)).T
    homogeneous = np.c_[points, np.ones(len(points))] @ geom_bind.T
    size = binding.GetJointIndicesPrimvar().GetElementSize()
    indices = np.array(binding.GetJointIndicesPrimvar().Get()).reshape(-1, size)
    weights = np.array(binding.GetJointWeightsPrimvar().Get(), dtype=np.float64).reshape(-1, size)
    indices, weights = (np.broadcast_to(a, (len(points), size)) for a in (indices, weights))
    blended = np.einsum("nk,nkij,nj->ni", weights, skinning[indices], homogeneous)
    return (blended @ to_world.T)[:, :3]


# --- a clip "without skin": a Skeleton and its SkelAnimation, no mesh ---

WALK_JOINTS = ["Hips", "Hips/Spine", "Hips/Spine/Head", "Hips/Spine/Head/Tail"]
WALK_CODES = (0.0, 12.0, 24.0)  # time codes of the samples, 24 per second


def walk_rest() -> np.ndarray:
    """(4, 4, 4) local rests in metres: Hips 0.95 up, each next joint 0.3 up, Spine bent
    10 degrees about x, Head turned -15 about z, Tail back."""
    rest = np.tile(np.eye(4), (4, 1, 1))
    rest[:, :3, 3] = [(0, 0.95, 0), (0, 0.3, 0), (0, 0.3, 0), (0, 0.0, -0.2)]
    rest[1, :3, :3] = Rotation.from_euler("x", 10, degrees=True).as_matrix()
    rest[2, :3, :3] = Rotation.from_euler("z", -15, degrees=True).as_matrix()
    return rest


def walk_samples(rest: np.ndarray) -> dict[float, tuple[np.ndarray, np.ndarray]]:
    """Hips travels and every joint turns at each sample; the others keep their rest
    offsets."""
    rng = np.random.default_rng(3)
    samples = {}
    for k, code in enumerate(WALK_CODES):
        translations = rest[:, :3, 3].copy()
        translations[0] += (0.2 * k, 0.05 * k, -0.1 * k)
        turned = Rotation.from_matrix(rest[:, :3, :3]) * Rotation.from_rotvec(
            rng.normal(scale=0.4, size=(4, 3))
        )
        samples[code] = (translations, turned.as_quat())
    return samples


def write_walk(path, skel_root: bool = False, bind: bool = True) -> None:
    """The walk (``walk_rest``, ``walk_samples``) as a stage at ``path`` (see
    ``author_skeleton_only``)."""
    author_skeleton_only(path, WALK_JOINTS, walk_rest(), walk_samples(walk_rest()), skel_root, bind)
