"""write_usd: rigs of every format as UsdSkel assets, held to Pixar's own tools.

- The validators ``usdchecker`` runs (``UsdValidation``: usd-core 26 replaced the Python
  ``UsdUtils.ComplianceChecker`` with them) find no error in any file written.
- ``UsdSkel.BakeSkinning`` of the file (on a copy, in memory: usd_reference) gives our
  ``rig.skin`` to 1e-6 of the bounding-box diagonal, at rest, posed and at the clip's
  time samples. UsdSkel keeps an animation's scales as half floats: the reference
  rounds the scales of the nodes the file's SkelAnimation names to float16, as the
  format defines (a no-op for scales of 1; the nodes left out keep their
  restTransforms, in doubles); ``test_a_moved_scale_is_held_to_half_precision`` bounds
  what that costs.
- Our own reader reads the file back to the same names, weights and posed points.
"""

from __future__ import annotations

import numpy as np
import pytest
from exporter_fixtures import mixamo_character, rigid_parts
from fbx_reference import DATA as FBX_DATA
from pxr import Gf, Sdf, Usd, UsdGeom, UsdSkel, UsdUtils
from scipy.spatial.transform import Rotation
from usd_reference import (
    TOLERANCE,
    animation,
    author,
    baked_frames,
    chain_spec,
    validation_errors,
)

from skeleton_core import Clip, Pose, Track, load_animations, load_rig
from skeleton_core.io import read_usd, read_usd_animations, write_usd
from skeleton_core.model.transforms import trs_matrices

# Every FBX file of tests/data/fbx: Blender's fixtures and the benchmark's Model1-sized rig.
FBX_FIXTURES = ("mixamo.fbx", "chain.fbx", "prop.fbx", "model_sized.fbx")
DEFAULT = Usd.TimeCode.Default()
HALF_EPSILON = 2.0**-11  # a half float's relative rounding, at most


# --- Pixar's tools ---------------------------------------------------------------------


def animation_prim(stage) -> UsdSkel.Animation:
    (prim,) = [p for p in stage.Traverse() if p.IsA(UsdSkel.Animation)]
    return UsdSkel.Animation(prim)


def skeleton_prim(stage) -> UsdSkel.Skeleton:
    (prim,) = [p for p in stage.Traverse() if p.IsA(UsdSkel.Skeleton)]
    return UsdSkel.Skeleton(prim)


def animated_nodes(rig, path) -> np.ndarray:
    """The rig's nodes the file's SkelAnimation names (by the Skeleton's jointNames)."""
    stage = Usd.Stage.Open(str(path))
    skeleton = skeleton_prim(stage)
    names = dict(
        zip(skeleton.GetJointsAttr().Get(), skeleton.GetJointNamesAttr().Get(), strict=True)
    )
    joints = animation_prim(stage).GetJointsAttr().Get()
    return np.array([rig.skeleton.names.index(names[j]) for j in joints], dtype=int)


def held(rig, pose, nodes: np.ndarray) -> Pose:
    """``pose`` (a Pose, (J, 3) Euler radians or None) as UsdSkel holds it: the scales
    of ``nodes`` rounded to half floats."""
    skeleton = rig.skeleton
    if pose is None:
        pose = skeleton.rest_pose()
    elif not isinstance(pose, Pose):
        pose = skeleton.pose_from_euler(pose)
    translations = skeleton.offsets if pose.translations is None else pose.translations
    scales = np.array(skeleton.rest_scales if pose.scales is None else pose.scales)
    scales[nodes] = scales[nodes].astype(np.float16)
    return Pose(pose.rotations, translations, scales)


def relative_error(ours: np.ndarray, expected: np.ndarray) -> float:
    diagonal = np.linalg.norm(np.ptp(expected, axis=0))
    return float(np.max(np.linalg.norm(ours - expected, axis=1)) / diagonal)


def clip_frames(path, clip: Clip, most: int = 6) -> list[tuple]:
    """(time code, pose, morph weights) at up to ``most`` of the file's time samples,
    first and last included: the clip sampled at code / timeCodesPerSecond."""
    stage = Usd.Stage.Open(str(path))
    animation_ = animation_prim(stage)
    attributes = (
        animation_.GetTranslationsAttr(),
        animation_.GetRotationsAttr(),
        animation_.GetBlendShapeWeightsAttr(),
    )
    codes = sorted({code for a in attributes for code in a.GetTimeSamples()})
    assert codes, "the clip wrote no time samples"
    rate = stage.GetTimeCodesPerSecond()
    picked = np.unique(np.linspace(0, len(codes) - 1, most).round().astype(int))
    return [
        (codes[k], clip.sample(codes[k] / rate), clip.sample_morph_weights(codes[k] / rate))
        for k in picked
    ]


def assert_bakes_as_skin(path, rig, frames, tmp_path) -> float:
    """BakeSkinning of ``path`` at each (time code, pose, morph weights) of ``frames``
    against ``rig.skin`` of the pose as the file holds it; the worst error."""
    nodes = animated_nodes(rig, path)
    baked = baked_frames(path, tmp_path, [code for code, _, _ in frames])
    worst = 0.0
    for (code, pose, morph), points in zip(frames, baked, strict=True):
        expected = rig.skin(held(rig, pose, nodes), morph_weights=morph).astype(np.float64)
        error = relative_error(points, expected)
        assert error <= TOLERANCE, (path.name, code, error)
        worst = max(worst, error)
    return worst


def assert_exports_bake(rig, tmp_path, pose=None, clip=None, morph_weights=None, suffix=".usda"):
    """Write ``rig`` (at ``pose``, with ``clip``); it passes the validators and bakes as
    our skin: at the default time without a clip, at its time samples with one."""
    path = tmp_path / f"{rig.name}-{'clip' if clip else 'pose'}{suffix}"
    write_usd(path, rig, pose, clip=clip, morph_weights=morph_weights)
    assert validation_errors(path) == []
    frames = clip_frames(path, clip) if clip else [(DEFAULT, pose, morph_weights or {})]
    assert_bakes_as_skin(path, rig, frames, tmp_path)
    return path


def joint_pose(rig, seed: int = 5, scale: float = 0.4) -> np.ndarray:
    """(J, 3) Euler radians turning every joint (``is_joint``) at random."""
    rng = np.random.default_rng(seed)
    return rng.normal(scale=scale, size=(rig.num_joints, 3)) * rig.skeleton.is_joint[:, None]


def mixed_clip(rig) -> Clip:
    """LINEAR, STEP and CUBICSPLINE tracks on three of the rig's joints."""
    skeleton = rig.skeleton
    rng = np.random.default_rng(11)
    times = np.array([0.0, 0.4, 1.0])
    turns = Rotation.from_rotvec(rng.normal(scale=0.5, size=(3, 3))).as_quat()
    joints = np.flatnonzero(skeleton.is_joint)[1:4]
    cubic = np.stack([rng.normal(0, 0.3, (3, 4)), turns, rng.normal(0, 0.3, (3, 4))], axis=1)
    lifted = skeleton.offsets[joints[2]] + rng.normal(0, 0.05, (3, 3))
    tracks = [
        Track(int(joints[0]), "rotation", "LINEAR", times, turns),
        Track(int(joints[1]), "rotation", "CUBICSPLINE", times, cubic),
        Track(int(joints[2]), "rotation", "STEP", times, turns[::-1].copy()),
        Track(int(joints[2]), "translation", "LINEAR", times, lifted),
    ]
    rest = (skeleton.offsets, skeleton.rest_rotations, skeleton.rest_scales)
    return Clip("mixed", rest, tracks)


@pytest.fixture(scope="module")
def model1(models_dir):
    return load_rig(models_dir / "Model1")


# --- the validators --------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".usda", ".usdc", ".usdz"])
def test_every_kind_of_file_passes_the_validators(model1, tmp_path, suffix):
    path = tmp_path / f"model1{suffix}"
    write_usd(path, model1, joint_pose(model1), clip=mixed_clip(model1))
    assert validation_errors(path) == []
    robot = load_rig(rigid_parts(tmp_path / "robot.glb"))
    nod = load_animations(tmp_path / "robot.glb", robot)[0]
    write_usd(path, robot, clip=nod)
    assert validation_errors(path) == []


def test_the_validators_find_what_a_stage_lacks(tmp_path):
    """The check is not vacuous: a bare mesh without stage metadata fails it."""
    path = tmp_path / "bare.usda"
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.Mesh.Define(stage, "/Mesh")
    stage.Save()
    errors = " ".join(validation_errors(path))
    assert "metersPerUnit" in errors and "upAxis" in errors and "defaultPrim" in errors


# --- BakeSkinning of the file is our skin ------------------------------------------


@pytest.mark.parametrize("suffix", [".usda", ".usdc", ".usdz"])
def test_model1_bakes_as_our_skin_at_rest_and_posed(model1, tmp_path, suffix):
    assert_exports_bake(model1, tmp_path, suffix=suffix)
    assert_exports_bake(model1, tmp_path, joint_pose(model1), suffix=suffix)


def test_model1_bakes_as_our_skin_through_a_mixed_clip(model1, tmp_path):
    """LINEAR keys as they are; STEP keys held up to just before the next key; CUBIC
    tracks sampled every frame: exact at every time sample."""
    clip = mixed_clip(model1)
    path = assert_exports_bake(model1, tmp_path, clip=clip)
    frames = clip_frames(path, clip, most=1000)
    assert len(frames) > 24  # a cubic track's frames at 24 per second, and the STEP leads
    assert_bakes_as_skin(path, model1, frames, tmp_path)


def test_the_pose_holds_the_paths_the_clip_does_not_drive(model1, tmp_path):
    clip = mixed_clip(model1)
    euler = np.zeros((model1.num_joints, 3))
    euler[13] = (0.0, 0.0, 1.1)  # a joint the clip leaves alone
    path = tmp_path / "both.usda"
    write_usd(path, model1, euler, clip=clip)
    turned = model1.skeleton.pose_from_euler(euler).rotations[13]
    frames = []
    for code, pose, morph in clip_frames(path, clip):
        rotations = pose.rotations.copy()
        rotations[13] = turned
        frames.append((code, Pose(rotations, pose.translations, pose.scales), morph))
    assert_bakes_as_skin(path, model1, frames, tmp_path)
    # At the default time (which BakeSkinning does not bake beside samples), the pose.
    stage = Usd.Stage.Open(str(path))
    query = UsdSkel.Cache().GetSkelQuery(skeleton_prim(stage))
    local = np.array(query.ComputeJointLocalTransforms(DEFAULT)).transpose(0, 2, 1)
    expected = model1.skeleton.local_transforms(euler)
    np.testing.assert_allclose(local, expected, atol=1e-6)


def test_gltf_rigs_bake_as_our_skin(gltf_dir, tmp_path):
    figure = load_rig(gltf_dir / "RiggedFigure.gltf")
    (walk,) = load_animations(gltf_dir / "RiggedFigure.gltf", figure)
    assert_exports_bake(figure, tmp_path, joint_pose(figure))
    assert_exports_bake(figure, tmp_path, clip=walk)
    mixamo = load_rig(mixamo_character(tmp_path))  # a 0.01-scaled, turned armature node
    assert not mixamo.skeleton.is_joint[mixamo.skeleton.names.index("Armature")]
    assert_exports_bake(mixamo, tmp_path)
    assert_exports_bake(mixamo, tmp_path, joint_pose(mixamo))


def test_non_joint_nodes_rigid_parts_and_morph_weights_bake_as_our_skin(tmp_path):
    """The robot: an armature node scaled 0.5, rigid parts on non-joint nodes (turned
    here too), a head with morph targets; its clip turns a joint and animates them."""
    path = rigid_parts(tmp_path / "robot.glb")
    robot = load_rig(path)
    nod, _ = load_animations(path, robot)
    rigid = robot.weighted_joints & ~robot.skeleton.is_joint
    assert rigid.sum() >= 4 and robot.morph_targets
    euler = joint_pose(robot)
    shoulder = robot.skeleton.names.index("Shoulder")  # a rigid part's node, unit scale
    euler[shoulder] = (0.3, -0.2, 0.5)
    weights = {0: np.array([0.7, 0.4])}
    assert_exports_bake(robot, tmp_path, euler, morph_weights=weights)
    assert_exports_bake(robot, tmp_path, clip=nod)
    assert nod.morph_tracks


def test_a_real_files_morph_targets_bake_with_their_current_weights(gltf_dir, tmp_path):
    robot = load_rig(gltf_dir / "RobotExpressive.glb")
    assert robot.morph_targets
    weights = {
        s: np.linspace(0.2, 0.9, targets.num_targets)
        for s, targets in enumerate(robot.morph_targets)
    }
    assert_exports_bake(robot, tmp_path, joint_pose(robot, scale=0.2), morph_weights=weights)


@pytest.mark.parametrize("name", FBX_FIXTURES)
def test_fbx_fixtures_bake_as_our_skin(tmp_path, name):
    source = FBX_DATA / name
    rig = load_rig(source)
    assert_exports_bake(rig, tmp_path)
    assert_exports_bake(rig, tmp_path, joint_pose(rig))
    for clip in load_animations(source, rig):  # mixamo's and chain's
        assert_exports_bake(rig, tmp_path, clip=clip)


def test_the_mixamo_fbx_armature_keeps_its_exact_scale(tmp_path):
    """The 0.01 armature node the clip does not move is left to restTransforms."""
    source = FBX_DATA / "mixamo.fbx"
    rig = load_rig(source)
    (clip,) = load_animations(source, rig)
    path = assert_exports_bake(rig, tmp_path, clip=clip)
    armature = rig.skeleton.names.index("Armature")
    assert np.allclose(rig.skeleton.rest_scales[armature], 0.01)
    assert armature not in animated_nodes(rig, path)


def test_a_usd_rig_round_trips_and_bakes_as_our_skin(tmp_path):
    source = tmp_path / "chain.usda"
    author(source, chain_spec(root_scale=0.01, animation=animation(3)))
    rig = read_usd(source)
    (clip,) = read_usd_animations(source, rig)
    assert_exports_bake(rig, tmp_path)
    assert_exports_bake(rig, tmp_path, joint_pose(rig))
    assert_exports_bake(rig, tmp_path, clip=clip, suffix=".usdc")


def test_a_usd_rigs_blend_shapes_round_trip(tmp_path):
    spec = chain_spec()
    count = len(spec.meshes[0].points)
    rng = np.random.default_rng(2)
    spec.meshes[0].blend_shapes = [
        ("bulge", rng.normal(0, 0.1, (count, 3)), None),
        ("dent", rng.normal(0, 0.1, (5, 3)), np.arange(5) * 3),
    ]
    spec.shape_names = ["bulge", "dent"]
    spec.shape_weights = {1.0: np.array([0.5, 0.0]), 3.0: np.array([0.2, 1.0])}
    spec.animation = animation(3)
    source = tmp_path / "shapes.usda"
    author(source, spec)
    rig = read_usd(source)
    (clip,) = read_usd_animations(source, rig)
    assert clip.morph_tracks
    assert_exports_bake(rig, tmp_path, clip=clip)
    assert_exports_bake(rig, tmp_path, morph_weights={0: np.array([0.3, 0.8])})


def test_a_moved_scale_is_held_to_half_precision(tmp_path):
    """The robot's pedestal (scale 1.5, 0.2, 1.5) slides: its scale goes into the
    animation as half floats, which the file bakes exactly; our unrounded skin is
    within a half float's rounding of it, over the pedestal's size."""
    path = rigid_parts(tmp_path / "robot.glb")
    robot = load_rig(path)
    _, slide = load_animations(path, robot)
    out = assert_exports_bake(robot, tmp_path, clip=slide)
    pedestal = robot.skeleton.names.index("Pedestal")
    assert pedestal in animated_nodes(robot, out)
    frames = clip_frames(out, slide)
    baked = baked_frames(out, tmp_path, [code for code, _, _ in frames])
    for (_, pose, _), points in zip(frames, baked, strict=True):
        exact = robot.skin(pose).astype(np.float64)
        part = next(p for p in robot.mesh.parts if p.name.startswith("Pedestal"))
        rows = slice(part.vertex_start, part.vertex_stop)
        size = np.max(np.abs(exact[rows] - exact[rows].mean(axis=0)))
        assert 0 < np.max(np.abs(points - exact)) <= 2 * HALF_EPSILON * size


# --- what the file holds -------------------------------------------------------------------


def test_the_stage_and_skeleton_are_the_rigs(model1, tmp_path):
    path = tmp_path / "model1.usda"
    write_usd(path, model1)
    stage = Usd.Stage.Open(str(path))
    assert UsdGeom.GetStageUpAxis(stage) == "Y"  # 6.837 rigs are y-up
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    root = stage.GetDefaultPrim()
    assert root.IsA(UsdSkel.Root) and root.GetName() == "Model1"
    skeleton = skeleton_prim(stage)
    joints = [str(j) for j in skeleton.GetJointsAttr().Get()]
    names = list(skeleton.GetJointNamesAttr().Get())
    assert names == list(model1.skeleton.names)
    for joint, parent in enumerate(model1.skeleton.parents):
        path_ = Sdf.Path(joints[joint])
        if parent < 0:
            assert path_.pathElementCount == 1
        else:
            assert path_.GetParentPath() == Sdf.Path(joints[parent])
    rest = np.array(skeleton.GetRestTransformsAttr().Get()).transpose(0, 2, 1)
    bind = np.array(skeleton.GetBindTransformsAttr().Get()).transpose(0, 2, 1)
    s = model1.skeleton
    np.testing.assert_allclose(rest, trs_matrices(s.offsets, s.rest_rotations, s.rest_scales))
    np.testing.assert_allclose(
        bind @ model1.inverse_bind_matrices, np.tile(np.eye(4), (18, 1, 1)), atol=1e-12
    )


def test_the_meshes_hold_every_weight_at_the_rigs_widest_vertex(model1, tmp_path):
    path = tmp_path / "model1.usdc"
    write_usd(path, model1)
    stage = Usd.Stage.Open(str(path))
    (mesh,) = [p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)]
    binding = UsdSkel.BindingAPI(mesh)
    indices, weights = binding.GetJointIndicesPrimvar(), binding.GetJointWeightsPrimvar()
    dense = model1.weights.toarray() if hasattr(model1.weights, "toarray") else model1.weights
    width = int(np.max(np.count_nonzero(dense, axis=1)))
    for primvar in (indices, weights):
        assert primvar.GetInterpolation() == UsdGeom.Tokens.vertex
        assert primvar.GetElementSize() == width
    table = np.array(indices.Get()).reshape(-1, width)
    values = np.array(weights.Get()).reshape(-1, width)
    rebuilt = np.zeros_like(dense)
    np.add.at(rebuilt, (np.arange(len(table))[:, None], table), values)
    np.testing.assert_array_equal(rebuilt, np.asarray(dense, np.float32))
    assert np.all(np.diff(values, axis=1) <= 0)  # largest first, zeros after
    assert binding.GetGeomBindTransformAttr().Get() == Gf.Matrix4d(1.0)
    faces = np.array(UsdGeom.Mesh(mesh).GetFaceVertexIndicesAttr().Get()).reshape(-1, 3)
    assert np.array_equal(faces, model1.mesh.faces)


def test_the_up_axis_and_units_are_the_rigs(tmp_path):
    source = tmp_path / "z.usda"
    author(source, chain_spec(up_axis="Z"))  # usd_reference writes 0.01 metres per unit
    path = tmp_path / "back.usda"
    write_usd(path, read_usd(source))
    stage = Usd.Stage.Open(str(path))
    assert UsdGeom.GetStageUpAxis(stage) == "Z"
    assert UsdGeom.GetStageMetersPerUnit(stage) == pytest.approx(0.01)


def test_the_clip_keys_fall_on_frames(model1, tmp_path):
    skeleton = model1.skeleton
    times = np.array([0.2, 0.5, 1.0])  # whole frames at 30 per second, not at 24 or 25
    turns = Rotation.from_euler("z", np.array([[0.1], [0.6], [-0.3]])).as_quat()
    rest = (skeleton.offsets, skeleton.rest_rotations, skeleton.rest_scales)
    clip = Clip("Wave", rest, [Track(4, "rotation", "LINEAR", times, turns)])
    path = tmp_path / "wave.usda"
    write_usd(path, model1, clip=clip)
    stage = Usd.Stage.Open(str(path))
    assert stage.GetTimeCodesPerSecond() == 30
    assert (stage.GetStartTimeCode(), stage.GetEndTimeCode()) == (6, 30)
    animation_ = animation_prim(stage)
    assert animation_.GetPrim().GetName() == "Wave"
    assert animation_.GetRotationsAttr().GetTimeSamples() == [6, 15, 30]
    assert [str(j).rsplit("/", 1)[-1] for j in animation_.GetJointsAttr().Get()] == ["joint_4"]


# --- our reader reads it back --------------------------------------------------------------


def assert_reads_back(rig, path, frames) -> None:
    """read_usd of ``path``: the rig's names (below the Skeleton prim's node), its
    weights, and at each (time, pose, morph weights) of ``frames`` the skin of the
    file's own clip."""
    back = read_usd(path)
    assert back.skeleton.names[0] == "Skel" and not back.skeleton.is_joint[0]
    assert sorted(back.skeleton.names[1:]) == sorted(rig.skeleton.names)
    columns = [back.skeleton.names.index(name) for name in rig.skeleton.names]
    ours = rig.weights.toarray() if hasattr(rig.weights, "toarray") else rig.weights
    theirs = back.weights.toarray()[:, columns]
    np.testing.assert_allclose(theirs, np.asarray(ours, np.float32), rtol=1e-7, atol=1e-9)
    (clip,) = read_usd_animations(path, back)
    nodes = animated_nodes(rig, path)
    for time, pose, morph in frames:
        expected = rig.skin(held(rig, pose, nodes), morph_weights=morph)
        got = back.skin(clip.sample(time), morph_weights=clip.sample_morph_weights(time))
        assert relative_error(got.astype(np.float64), expected.astype(np.float64)) <= TOLERANCE


def test_our_reader_reads_a_posed_6837_rig_back(model1, tmp_path):
    path = tmp_path / "posed.usdz"
    euler = joint_pose(model1)
    write_usd(path, model1, euler)
    assert_reads_back(model1, path, [(0.0, euler, {})])
    assert read_usd(path).skeleton.names[1:] == model1.skeleton.names


def test_our_reader_reads_clips_and_blend_shapes_back(tmp_path):
    path = rigid_parts(tmp_path / "robot.glb")
    robot = load_rig(path)
    nod, _ = load_animations(path, robot)
    out = tmp_path / "robot.usda"
    write_usd(out, robot, clip=nod)
    rate = Usd.Stage.Open(str(out)).GetTimeCodesPerSecond()
    frames = [
        (code / rate, nod.sample(code / rate), nod.sample_morph_weights(code / rate))
        for code, _, _ in clip_frames(out, nod)
    ]
    assert_reads_back(robot, out, frames)
    source = FBX_DATA / "mixamo.fbx"
    mixamo = load_rig(source)
    (walk,) = load_animations(source, mixamo)
    out = tmp_path / "mixamo.usdc"
    write_usd(out, mixamo, clip=walk)
    times = np.linspace(walk.start, walk.end, 5)
    assert_reads_back(mixamo, out, [(t, walk.sample(t), {}) for t in times])
    character = load_rig(mixamo_character(tmp_path))  # "mixamorig:Hips": no prim name
    out = tmp_path / "character.usda"
    write_usd(out, character, joint_pose(character))
    assert_reads_back(character, out, [(0.0, joint_pose(character), {})])
    assert "mixamorig:Hips" in read_usd(out).skeleton.names


# --- refusals and atomic writes --------------------------------------------------------


def test_another_suffix_or_skeleton_is_refused_and_writes_nothing(model1, tmp_path):
    with pytest.raises(ValueError, match=r"use \.usda, \.usdc, \.usdz"):
        write_usd(tmp_path / "rig.usd", model1)
    skeleton = model1.skeleton
    rest = (skeleton.offsets[:3], skeleton.rest_rotations[:3], skeleton.rest_scales[:3])
    other = Clip("other", rest, [Track(1, "rotation", "LINEAR", np.zeros(1), np.eye(4)[3:])])
    with pytest.raises(ValueError, match="animates 3 joints, the skeleton has 18"):
        write_usd(tmp_path / "rig.usda", model1, clip=other)
    scales = np.ones((skeleton.num_joints, 3))
    scales[3] = 1e5  # beyond a half float's 65504
    huge = Pose(skeleton.rest_rotations, skeleton.offsets, scales)
    with pytest.raises(ValueError, match=r"'joint 3' is scaled by 100000: .* half floats"):
        write_usd(tmp_path / "rig.usdz", model1, huge)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("suffix", [".usda", ".usdc", ".usdz"])
def test_a_failed_write_leaves_the_old_file_and_nothing_else(model1, tmp_path, monkeypatch, suffix):
    path = tmp_path / f"rig{suffix}"
    path.write_bytes(b"old")

    def fail(*args):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("os.replace", fail)
    with pytest.raises(OSError, match="No space"):
        write_usd(path, model1)
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == [path.name]


def test_an_interrupted_package_leaves_nothing(model1, tmp_path, monkeypatch):
    def interrupt(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(UsdUtils, "CreateNewUsdzPackage", interrupt)
    with pytest.raises(KeyboardInterrupt):
        write_usd(tmp_path / "rig.usdz", model1)
    assert list(tmp_path.iterdir()) == []


def test_morph_targets_become_blend_shapes_on_the_base_points(tmp_path):
    """The head's default weights (0.25, 0) are in the rig's rest points; the file's
    points are the base shape, its weights in the animation."""
    path = rigid_parts(tmp_path / "robot.glb")
    robot = load_rig(path)
    (targets,) = robot.morph_targets
    out = tmp_path / "robot.usda"
    write_usd(out, robot)
    stage = Usd.Stage.Open(str(out))
    animation_ = animation_prim(stage)
    assert list(animation_.GetBlendShapesAttr().Get()) == ["morph0_0", "morph0_1"]
    assert list(animation_.GetBlendShapeWeightsAttr().Get()) == [0.25, 0.0]
    head = next(p for p in stage.Traverse() if p.IsA(UsdGeom.Mesh) and p.GetName() == "Head_0")
    points = np.array(UsdGeom.Mesh(head).GetPointsAttr().Get())
    rest = robot.rest_points[targets.start : targets.stop]
    np.testing.assert_allclose(points, rest - 0.25 * targets.deltas[0], atol=1e-6)
    shape = UsdSkel.BlendShape(head.GetChild("morph0_0"))
    np.testing.assert_array_equal(np.array(shape.GetOffsetsAttr().Get()), targets.deltas[0])
