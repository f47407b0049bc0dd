"""Bone boxes: one per parent-child pair of length, none from a non-joint node."""

from __future__ import annotations

import numpy as np
import pytest
import reference as ref

from skeleton_core import BoneBoxes, Pose, Skeleton


def carrier_skeleton() -> Skeleton:
    # 0 carries 1 (a glTF "Armature" node above the hip); 1 -> 2 -> 3 are joints.
    offsets = [[0, 0, 0], [0, 1, 0], [0, 1, 0], [1, 0, 0]]
    return Skeleton(offsets, [-1, 0, 1, 2], is_joint=[False, True, True, True])


def test_no_bone_is_drawn_from_a_non_joint_node():
    bones = BoneBoxes(carrier_skeleton())
    assert list(zip(bones.parents, bones.children, strict=True)) == [(1, 2), (2, 3)]
    np.testing.assert_allclose(bones.lengths, [1.0, 1.0])


def test_bone_frames_point_from_parent_to_child():
    skeleton = carrier_skeleton()
    angles = np.random.default_rng(2).uniform(-1, 1, size=(4, 3))
    world = skeleton.world_transforms(angles)
    centres, quaternions, _ = BoneBoxes(skeleton).frames(world)
    for (parent, child), centre, (w, x, y, z) in zip(
        [(1, 2), (2, 3)], centres, quaternions, strict=True
    ):
        start, end = world[parent, :3, 3], world[child, :3, 3]
        np.testing.assert_allclose(centre, (start + end) / 2, atol=1e-12)
        along = ref.quaternion_rotation([x, y, z, w]) @ [1.0, 0.0, 0.0]
        np.testing.assert_allclose(along, (end - start) / np.linalg.norm(end - start), atol=1e-9)


# --- bones from the pose, whatever the scales above them ---------------------------

# Scales on the two ancestors (a glTF "Armature" node and the hip) of a branching chain.
ANCESTOR_SCALES = {
    "uniform": ([0.01, 0.01, 0.01], [1.0, 1.0, 1.0]),
    "non-uniform": ([1.0, 3.0, 0.5], [2.0, 0.4, 1.0]),
    "mirrored": ([-1.0, 1.0, 1.0], [1.0, 1.0, 1.0]),
    "mirrored and stretched": ([0.02, -0.05, 0.02], [1.0, -1.5, 0.7]),
}


def scaled_skeleton(armature_scale, hip_scale) -> Skeleton:
    """Armature (not a joint, scaled, turned +90 degrees about x) > hip (scaled) > spine
    > neck, with a leg from the hip and an arm from the spine; offsets in centimetres."""
    offsets = [[0, 0, 0], [0, 95, 3], [0, 12, -1], [0, 40, 2], [-9, -8, 0], [18, 5, -3]]
    parents = [-1, 0, 1, 2, 1, 3]
    half = np.sqrt(0.5)
    rotations = np.tile([0.0, 0.0, 0.0, 1.0], (6, 1))
    rotations[0] = (half, 0.0, 0.0, half)
    rotations[4] = (0.0, 0.0, np.sin(0.3), np.cos(0.3))
    scales = np.ones((6, 3))
    scales[0], scales[1] = armature_scale, hip_scale
    return Skeleton(
        offsets,
        parents,
        ["Armature", "hip", "spine", "neck", "leg", "arm"],
        rest_rotations=rotations,
        rest_scales=scales,
        is_joint=[False, True, True, True, True, True],
    )


def random_pose(skeleton: Skeleton, seed: int) -> Pose:
    """Random rotations, translations near the rest ones, and scales (negative too)."""
    rng = np.random.default_rng(seed)
    count = skeleton.num_joints
    rotations = rng.normal(size=(count, 4))
    rotations /= np.linalg.norm(rotations, axis=1, keepdims=True)
    translations = skeleton.offsets * rng.uniform(0.5, 1.5, size=(count, 1))
    scales = skeleton.rest_scales * rng.uniform(0.5, 2.0, size=(count, 3))
    scales[2] *= (1.0, -1.0, 1.0)  # the spine mirrored too
    return Pose(rotations, translations, scales)


def reference_world(skeleton: Skeleton, pose: Pose | None) -> np.ndarray:
    """W_j = W_parent T R S from the pose's (or the rest) values, by the plain formula."""
    rotations = skeleton.rest_rotations if pose is None else pose.rotations
    translations = skeleton.offsets if pose is None else pose.translations
    scales = skeleton.rest_scales if pose is None else pose.scales
    matrices = [ref.quaternion_rotation(q) for q in rotations]
    return ref.trs_world_transforms(translations, matrices, scales, skeleton.parents)


def box_ends(centres, quaternions, lengths) -> tuple[np.ndarray, np.ndarray]:
    """Each box's two ends: its centre -/+ half its length along its +x."""
    along = np.array([ref.quaternion_rotation([x, y, z, w])[:, 0] for w, x, y, z in quaternions])
    return centres - 0.5 * lengths[:, None] * along, centres + 0.5 * lengths[:, None] * along


@pytest.mark.parametrize("scales", ANCESTOR_SCALES.values(), ids=ANCESTOR_SCALES.keys())
@pytest.mark.parametrize("seed", [None, 1, 2, 3])
def test_box_ends_are_the_joints_world_positions(scales, seed):
    skeleton = scaled_skeleton(*scales)
    pose = None if seed is None else random_pose(skeleton, seed)
    expected = reference_world(skeleton, pose)[:, :3, 3]
    size = np.ptp(expected, axis=0).max()
    bones = BoneBoxes(skeleton)
    assert list(zip(bones.parents, bones.children, strict=True)) == [
        (1, 2),
        (2, 3),
        (1, 4),
        (3, 5),
    ]
    world = skeleton.world_transforms(skeleton.rest_pose() if pose is None else pose)
    centres, quaternions, lengths = bones.frames(world)
    np.testing.assert_allclose(np.linalg.norm(quaternions, axis=1), 1.0, atol=1e-12)
    start, end = box_ends(centres, quaternions, lengths)
    np.testing.assert_allclose(start, expected[bones.parents], atol=1e-6 * size, rtol=0)
    np.testing.assert_allclose(end, expected[bones.children], atol=1e-6 * size, rtol=0)


@pytest.mark.parametrize("scales", ANCESTOR_SCALES.values(), ids=ANCESTOR_SCALES.keys())
@pytest.mark.parametrize("seed", [None, 7])
def test_a_box_keeps_its_parents_rotation_without_the_scale(scales, seed):
    """The box frame B is R_p A, R_p the rotation of W_p's polar decomposition and A the
    least rotation taking +x onto the bone (its axis is perpendicular to x, so A has no
    twist about x: no x component in its quaternion)."""
    skeleton = scaled_skeleton(*scales)
    pose = None if seed is None else random_pose(skeleton, seed)
    world = reference_world(skeleton, pose)
    bones = BoneBoxes(skeleton)
    _, quaternions, _ = bones.frames(
        skeleton.world_transforms(skeleton.rest_pose() if pose is None else pose)
    )
    for parent, (w, x, y, z) in zip(bones.parents, quaternions, strict=True):
        rotation, _ = ref.rotation_and_stretch(world[parent, :3, :3])
        twist = ref.rotation_to_quaternion(rotation.T @ ref.quaternion_rotation([x, y, z, w]))
        assert abs(twist[0]) < 1e-9


def test_a_uniform_scale_above_changes_lengths_not_orientations():
    pose_seed = np.random.default_rng(5).uniform(-1, 1, size=(6, 3))
    plain = scaled_skeleton([1.0, 1.0, 1.0], [1.0, 1.0, 1.0])
    shrunk = scaled_skeleton([0.01, 0.01, 0.01], [1.0, 1.0, 1.0])
    _, plain_quaternions, plain_lengths = BoneBoxes(plain).frames(plain.world_transforms(pose_seed))
    _, quaternions, lengths = BoneBoxes(shrunk).frames(shrunk.world_transforms(pose_seed))
    np.testing.assert_allclose(quaternions, plain_quaternions, atol=1e-12)
    np.testing.assert_allclose(lengths, 0.01 * plain_lengths, rtol=1e-12)
    np.testing.assert_allclose(BoneBoxes(shrunk).lengths, 0.01 * BoneBoxes(plain).lengths)


def test_a_bone_squashed_to_nothing_stays_finite():
    skeleton = scaled_skeleton([1.0, 1.0, 1.0], [1.0, 1.0, 1.0])
    scales = np.ones((6, 3))
    scales[2] = 0.0  # the spine's children collapse onto it
    pose = Pose(skeleton.rest_rotations, skeleton.offsets, scales)
    centres, quaternions, lengths = BoneBoxes(skeleton).frames(skeleton.world_transforms(pose))
    assert np.all(np.isfinite(quaternions)) and np.all(np.isfinite(centres))
    np.testing.assert_allclose(np.linalg.norm(quaternions, axis=1), 1.0)
    assert np.all(lengths[[1, 3]] == 0.0) and np.all(lengths[[0, 2]] > 0)


# --- which bones are drawn: the ones that deform -------------------------------------


def control_rig_skeleton() -> Skeleton:
    """Blender's layout: a root joint (0) holding a pole target (1, a leaf weighting
    nothing) and a hip (2) -> knee (3) -> foot (4) chain; a rigid shin mesh node (5,
    not a joint) under the knee; a carrier node (6) between the foot and a toe (7)."""
    offsets = [[0, 0, 0], [0.5, 1, 2], [0, 1, 0], [0, -0.5, 0], [0, -0.5, 0], [0.1, -0.2, 0]]
    offsets += [[0, 0, 0.1], [0, 0, 0.1]]
    parents = [-1, 0, 0, 2, 3, 3, 4, 6]
    return Skeleton(offsets, parents, is_joint=[True] * 5 + [False, False, True])


def drawn(bones: BoneBoxes) -> set[tuple[int, int]]:
    return set(zip(bones.parents.tolist(), bones.children.tolist(), strict=True))


def test_a_leaf_node_holding_a_rigid_mesh_is_no_bone_but_a_carrier_above_a_joint_is():
    # Bones start at joints only, so the carrier 6 draws no box of its own (6 -> 7).
    assert drawn(BoneBoxes(control_rig_skeleton())) == {(0, 1), (0, 2), (2, 3), (3, 4), (4, 6)}


def test_with_weights_a_control_bone_is_not_drawn_and_an_end_bone_is():
    skeleton = control_rig_skeleton()
    # The knee (3) and the shin mesh (5) carry weight; the foot (4) and toe (7) do not.
    weighted = np.array([False, False, False, True, False, True, False, False])
    # 0 -> 1 weights nothing below it: a pole target, gone. 3 -> 4 leads to no weight
    # either, and 4 is no leaf: gone. 0 -> 2 and 2 -> 3 lead to the knee's weight.
    assert drawn(BoneBoxes(skeleton, weighted)) == {(0, 2), (2, 3)}
    weighted[4] = True  # a weighted foot: its bone deforms, and 4 -> 6 leads to the toe
    weighted[7] = True
    assert drawn(BoneBoxes(skeleton, weighted)) == {(0, 2), (2, 3), (3, 4), (4, 6)}
    # An end bone: a leaf weighting nothing under a weighted parent is drawn.
    end = Skeleton([[0, 0, 0], [0, 1, 0], [0, 1, 0]], [-1, 0, 1])
    assert drawn(BoneBoxes(end, np.array([True, True, False]))) == {(0, 1), (1, 2)}
    assert drawn(BoneBoxes(end, np.zeros(3, bool))) == {(0, 1), (1, 2)}, "no weights: all"


def test_robot_expressive_draws_no_pole_target_and_no_mesh_pivot(gltf_dir):
    from skeleton_core.io.gltf_format import read_gltf

    rig = read_gltf(gltf_dir / "RobotExpressive.glb")
    names = rig.skeleton.names
    bones = BoneBoxes(rig.skeleton, rig.weighted_joints)
    children = {names[c] for c in bones.children}
    assert not children & {"PoleTargetL", "PoleTargetR"}
    assert all(rig.skeleton.is_joint[bones.children]), "every box ends at a joint here"
    assert {"UpperArmL", "LowerArmL", "Palm2L", "Head", "LowerLegR"} <= children
