"""Pose: per-joint TRS, immutable and validated; Euler poses and back."""

from __future__ import annotations

import math

import numpy as np
import pytest
import reference as ref
from general_rigs import general_skeleton, general_trees
from hypothesis import given
from hypothesis import strategies as st

from skeleton_core import Pose, Skeleton


def test_a_pose_is_immutable():
    pose = Pose(np.tile([0.0, 0.0, 0.0, 1.0], (2, 1)), translations=np.zeros((2, 3)))
    with pytest.raises(AttributeError):
        pose.rotations = np.zeros((2, 4))
    with pytest.raises(ValueError, match="read-only"):
        pose.rotations[0, 0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        pose.translations[0, 0] = 1.0


def test_a_pose_copies_its_input():
    rotations = np.tile([0.0, 0.0, 0.0, 1.0], (2, 1))
    pose = Pose(rotations)
    rotations[0] = [1.0, 0.0, 0.0, 0.0]
    np.testing.assert_array_equal(pose.rotations[0], [0.0, 0.0, 0.0, 1.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"rotations": np.zeros((2, 4))}, "joint 0.*unit quaternion"),
        ({"rotations": [[0, 0, 0, 1], [0, 0, 0, 1.01]]}, "joint 1.*unit quaternion"),
        ({"rotations": [[0, 0, 0, 1], [0, 0, np.nan, 1]]}, "joint 1.*finite"),
        ({"rotations": np.zeros((2, 3))}, r"shape \(J, 4\)"),
        ({"rotations": [[0, 0, 0, 1]], "translations": np.zeros((2, 3))}, "2 translations"),
        ({"rotations": [[0, 0, 0, 1]], "scales": [[1, np.inf, 1]]}, "joint 0.*finite"),
    ],
)
def test_bad_poses_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Pose(**kwargs)


def test_poses_compare_by_value():
    identity = np.tile([0.0, 0.0, 0.0, 1.0], (3, 1))
    assert Pose(identity) == Pose(identity.copy())
    assert Pose(identity) != Pose(identity, translations=np.zeros((3, 3)))
    assert Pose(identity, scales=np.ones((3, 3))) == Pose(identity, scales=np.ones((3, 3)))


@given(general_trees())
def test_the_euler_pose_of_zeros_is_the_rest_pose(tree):
    skeleton = general_skeleton(tree)
    zero = skeleton.pose_from_euler(np.zeros((skeleton.num_joints, 3)))
    np.testing.assert_array_equal(zero.rotations, skeleton.rest_pose().rotations)
    assert zero == skeleton.rest_pose()


@given(general_trees())
def test_an_euler_pose_rotates_after_the_rest_rotation(tree):
    skeleton = general_skeleton(tree)
    pose = skeleton.pose_from_euler(tree["angles"])
    assert pose.translations is None and pose.scales is None  # rest translation and scale
    expected = ref.euler_pose_rotations(tree["rest_rotations"], tree["angles"])
    for quaternion, matrix in zip(pose.rotations, expected, strict=True):
        np.testing.assert_allclose(ref.quaternion_rotation(quaternion), matrix, atol=1e-12)


@given(general_trees(), st.data())
def test_to_euler_inverts_pose_from_euler_away_from_gimbal_lock(tree, data):
    skeleton = general_skeleton(tree)
    count = skeleton.num_joints
    angle = st.floats(-math.pi + 1e-3, math.pi - 1e-3)
    pitch = st.floats(-math.pi / 2 + 0.05, math.pi / 2 - 0.05)
    angles = np.array(
        data.draw(st.lists(st.tuples(angle, pitch, angle), min_size=count, max_size=count))
    )
    recovered = skeleton.pose_from_euler(angles).to_euler(skeleton)
    np.testing.assert_allclose(recovered, angles, atol=1e-9)


def test_to_euler_at_gimbal_lock_gives_the_same_rotation():
    skeleton = Skeleton(np.zeros((1, 3)), [-1])
    angles = np.array([[0.4, math.pi / 2, -0.3]])
    recovered = skeleton.pose_from_euler(angles).to_euler(skeleton)
    np.testing.assert_allclose(ref.euler_xyz(*recovered[0]), ref.euler_xyz(*angles[0]), atol=1e-9)


def test_to_euler_of_a_rest_pose_is_zero():
    rest = np.array([[0.0, 0.0, math.sin(0.6), math.cos(0.6)], [0.5, 0.5, 0.5, 0.5]])
    skeleton = Skeleton(np.zeros((2, 3)), [-1, 0], rest_rotations=rest)
    np.testing.assert_allclose(skeleton.rest_pose().to_euler(skeleton), 0.0, atol=1e-12)


def test_to_euler_needs_a_pose_of_the_skeletons_size():
    skeleton = Skeleton(np.zeros((2, 3)), [-1, 0])
    with pytest.raises(ValueError, match="3-joint pose for 2 joints"):
        Pose(np.tile([0.0, 0.0, 0.0, 1.0], (3, 1))).to_euler(skeleton)
