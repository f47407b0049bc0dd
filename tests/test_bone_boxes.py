"""Bone boxes: one per parent-child pair of length, none from a non-joint node."""

from __future__ import annotations

import numpy as np
import reference as ref
import scipy.linalg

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
    centres, quaternions = BoneBoxes(skeleton).frames(world)
    for (parent, child), centre, (w, x, y, z) in zip(
        [(1, 2), (2, 3)], centres, quaternions, strict=True
    ):
        start, end = world[parent, :3, 3], world[child, :3, 3]
        np.testing.assert_allclose(centre, (start + end) / 2, atol=1e-12)
        along = ref.quaternion_rotation([x, y, z, w]) @ [1.0, 0.0, 0.0]
        np.testing.assert_allclose(along, (end - start) / np.linalg.norm(end - start), atol=1e-9)


def test_bones_follow_a_poses_translations_and_scales():
    """A clip moves children and stretches parents: each box runs from the parent's world
    position to the child's, as long as the bone is, and turns with the parent."""
    skeleton = carrier_skeleton()
    rng = np.random.default_rng(4)
    angles = rng.uniform(-1, 1, size=(4, 3))
    rotations = skeleton.pose_from_euler(angles).rotations
    translations = skeleton.offsets + rng.uniform(-0.4, 0.4, size=(4, 3))
    scales = rng.uniform(0.5, 1.6, size=(4, 3))  # not uniform
    pose = Pose(rotations, translations, scales)
    world = skeleton.world_transforms(pose)
    bones = BoneBoxes(skeleton)
    centres, quaternions = bones.frames(world)
    lengths = bones.lengths_at(world)
    for k, (parent, child) in enumerate([(1, 2), (2, 3)]):
        start, end = world[parent, :3, 3], world[child, :3, 3]
        np.testing.assert_allclose(centres[k], (start + end) / 2, atol=1e-12)
        assert lengths[k] == np.linalg.norm(end - start)
        w, x, y, z = quaternions[k]
        turn = ref.quaternion_rotation([x, y, z, w])
        np.testing.assert_allclose(turn @ [1.0, 0.0, 0.0], (end - start) / lengths[k], atol=1e-9)
        # The box's roll is the parent's: its rotation differs from the parent's
        # (scale taken out) by a turn about the axis at right angles to both x's.
        parent_turn, _ = scipy.linalg.polar(world[parent, :3, :3])
        relative = parent_turn.T @ turn
        local = relative @ [1.0, 0.0, 0.0]
        axis = np.cross([1.0, 0.0, 0.0], local)
        np.testing.assert_allclose(relative @ axis, axis, atol=1e-9)


def test_at_the_rest_pose_bones_keep_their_rest_lengths():
    skeleton = carrier_skeleton()
    bones = BoneBoxes(skeleton)
    world = skeleton.world_transforms(np.zeros((4, 3)))
    np.testing.assert_allclose(bones.lengths_at(world), bones.lengths, atol=1e-12)
