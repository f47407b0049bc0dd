"""Bone boxes: one per parent-child pair of length, none from a non-joint node."""

from __future__ import annotations

import numpy as np
import reference as ref

from skeleton_core import BoneBoxes, Skeleton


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
