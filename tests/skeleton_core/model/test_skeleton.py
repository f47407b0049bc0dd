"""Skeleton: tree validation, attributes, the Euler convention and forward kinematics."""

from __future__ import annotations

import math

import numpy as np
import pytest
import reference as ref
from general_rigs import general_skeleton, general_trees, shuffled_trees
from hypothesis import given
from hypothesis import strategies as st

from skeleton_core import Pose, Skeleton, SkeletonError

# --- construction and attributes --------------------------------------------


def test_attributes_of_a_tree_listed_child_first():
    # Joint 2 is the root; joint 0's parent (3) is listed after it.
    offsets = np.arange(12, dtype=float).reshape(4, 3)
    parents = [3, 2, -1, 2]
    skel = Skeleton(offsets, parents, names=["a", "b", "c", "d"])
    assert skel.root == 2
    np.testing.assert_array_equal(skel.offsets, offsets)
    np.testing.assert_array_equal(skel.parents, parents)
    assert skel.names == ("a", "b", "c", "d")
    assert isinstance(skel.children, tuple)
    assert all(isinstance(c, tuple) for c in skel.children)
    assert [sorted(c) for c in skel.children] == [[], [], [1, 3], [0]]


def test_default_names_are_joint_index():
    skel = Skeleton(np.zeros((3, 3)), [-1, 0, 1])
    assert tuple(skel.names) == ("joint 0", "joint 1", "joint 2")


@given(shuffled_trees())
def test_children_are_the_inverse_of_parents(tree):
    offsets, parents, _ = tree
    skel = Skeleton(offsets, parents)
    assert skel.root == parents.index(-1)
    assert len(skel.children) == len(parents)
    for joint, kids in enumerate(skel.children):
        assert sorted(kids) == [k for k, p in enumerate(parents) if p == joint]


@pytest.mark.parametrize(
    ("parents", "case"),
    [
        ([0], "own parent (single joint)"),
        ([1, 2, 0], "no root: a 3-cycle"),
        ([1, 0], "no root: a 2-cycle"),
        ([-1, -1, 0], "two roots"),
        ([-1, 0, -1, 2], "two roots, two trees"),
        ([-1, 2, 3, 1], "a cycle beside the root"),
        ([-1, 0, 2], "joint 2 is its own parent"),
        ([-1, 0, 3], "parent index == J"),
        ([-1, 0, 7], "parent index > J"),
        ([-1, -2, 0], "parent index < -1"),
        ([-1, 0, 10**20], "parent index beyond int64"),
        ([-1, 0, 2**63], "parent index 2**63"),
    ],
)
def test_invalid_trees_are_rejected(parents, case):
    with pytest.raises(ValueError):
        Skeleton(np.zeros((len(parents), 3)), parents)


def test_fractional_parent_is_rejected():
    with pytest.raises(ValueError):
        Skeleton(np.zeros((2, 3)), np.array([-1.0, 0.5]))


@given(shuffled_trees(min_joints=2), st.data())
def test_a_parent_pointing_into_its_own_subtree_is_rejected(tree, data):
    offsets, parents, _ = tree
    joint = data.draw(st.sampled_from([j for j, p in enumerate(parents) if p != -1]))
    # Every descendant of `joint` (itself included) would close a cycle.
    descendants = {joint}
    changed = True
    while changed:
        changed = False
        for j, p in enumerate(parents):
            if p in descendants and j not in descendants:
                descendants.add(j)
                changed = True
    broken = list(parents)
    broken[joint] = data.draw(st.sampled_from(sorted(descendants)))
    with pytest.raises(ValueError):
        Skeleton(offsets, broken)


@given(shuffled_trees(min_joints=2), st.data())
def test_a_second_root_is_rejected(tree, data):
    offsets, parents, _ = tree
    joint = data.draw(st.sampled_from([j for j, p in enumerate(parents) if p != -1]))
    broken = list(parents)
    broken[joint] = -1
    with pytest.raises(ValueError):
        Skeleton(offsets, broken)


# --- the Euler convention ---------------------------------------------------


@given(st.tuples(*[st.floats(-7, 7, allow_nan=False)] * 3))
def test_rotation_is_rx_ry_rz_on_column_vectors(angles):
    skel = Skeleton(np.zeros((1, 3)), [-1])
    world = skel.world_transforms(np.array([angles]))
    expected = ref.rot_x(angles[0]) @ ref.rot_y(angles[1]) @ ref.rot_z(angles[2])
    np.testing.assert_allclose(world[0, :3, :3], expected, atol=1e-12)
    np.testing.assert_array_equal(world[0, 3], [0, 0, 0, 1])
    np.testing.assert_array_equal(world[0, :3, 3], [0, 0, 0])


def test_rotation_about_z_moves_x_toward_plus_y():
    skel = Skeleton(np.zeros((1, 3)), [-1])
    theta = 0.3
    moved = skel.world_transforms(np.array([[0.0, 0.0, theta]]))[0] @ [1.0, 0.0, 0.0, 1.0]
    np.testing.assert_allclose(moved, [math.cos(theta), math.sin(theta), 0.0, 1.0], atol=1e-15)
    assert moved[1] > 0


def test_rotations_about_x_and_y_are_right_handed():
    skel = Skeleton(np.zeros((1, 3)), [-1])
    about_x = skel.world_transforms(np.array([[math.pi / 2, 0.0, 0.0]]))[0]
    np.testing.assert_allclose(about_x @ [0, 1, 0, 1], [0, 0, 1, 1], atol=1e-15)  # y -> z
    about_y = skel.world_transforms(np.array([[0.0, math.pi / 2, 0.0]]))[0]
    np.testing.assert_allclose(about_y @ [0, 0, 1, 1], [1, 0, 0, 1], atol=1e-15)  # z -> x


def test_rz_is_applied_first():
    skel = Skeleton(np.zeros((1, 3)), [-1])
    half = math.pi / 2
    world = skel.world_transforms(np.array([[half, half, half]]))[0]
    x_axis = np.array([1.0, 0, 0, 1])
    # Rz: x -> y; Ry: y -> y; Rx: y -> z.
    np.testing.assert_allclose(world @ x_axis, [0, 0, 1, 1], atol=1e-15)
    # The reverse order Rz Ry Rx sends x to -z instead.
    reverse = ref.rot_z(half) @ ref.rot_y(half) @ ref.rot_x(half)
    assert not np.allclose(world[:3, :3], reverse)


def test_translation_comes_after_rotation_in_the_local_transform():
    # L = T R: the joint's own rotation does not move its own origin.
    skel = Skeleton(np.array([[1.0, 2.0, 3.0], [1.0, 0.0, 0.0]]), [-1, 0])
    world = skel.world_transforms(np.array([[0.0, 0.0, math.pi / 2], [0.0, 0.0, 0.0]]))
    np.testing.assert_allclose(world[0, :3, 3], [1, 2, 3], atol=1e-15)
    # The child's offset (1, 0, 0) is rotated by the parent's rotation: it lands on +y.
    np.testing.assert_allclose(world[1, :3, 3], [1, 3, 3], atol=1e-15)


# --- forward kinematics -----------------------------------------------------


@given(shuffled_trees())
def test_world_transforms_match_the_reference(tree):
    offsets, parents, angles = tree
    world = Skeleton(offsets, parents).world_transforms(angles)
    assert world.shape == (len(parents), 4, 4)
    assert world.dtype == np.float64
    np.testing.assert_allclose(world, ref.world_transforms(offsets, parents, angles), atol=1e-10)


@given(shuffled_trees())
def test_zero_pose_world_transforms_are_pure_translations(tree):
    offsets, parents, _ = tree
    skel = Skeleton(offsets, parents)
    world = skel.world_transforms(np.zeros((len(parents), 3)))
    for joint in range(len(parents)):
        expected = np.zeros(3)
        current = joint
        while current != -1:
            expected += offsets[current]
            current = parents[current]
        np.testing.assert_allclose(world[joint, :3, 3], expected, atol=1e-12)
        np.testing.assert_array_equal(world[joint, :3, :3], np.eye(3))


def test_world_transforms_accepts_a_nested_list_pose():
    skel = Skeleton([[0, 0, 0], [1, 0, 0]], [-1, 0])
    world = skel.world_transforms([[0, 0, 0], [0, 0, 0]])
    np.testing.assert_allclose(world[1, :3, 3], [1, 0, 0])


@pytest.mark.parametrize("shape", [(3,), (2, 3), (4, 3), (3, 2), (3, 4), (3, 3, 1), (1, 3, 3)])
def test_world_transforms_rejects_a_wrongly_shaped_pose(shape):
    skel = Skeleton(np.zeros((3, 3)), [-1, 0, 1])
    with pytest.raises(ValueError):
        skel.world_transforms(np.zeros(shape))


def test_world_transforms_is_deterministic_and_does_not_change_its_input():
    skel = Skeleton(np.ones((3, 3)), [1, -1, 1])
    angles = np.full((3, 3), 0.25)
    before = angles.copy()
    first = skel.world_transforms(angles)
    second = skel.world_transforms(angles)
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(angles, before)
    assert first is not second


def test_world_transforms_out_buffer_is_filled_and_checked():
    skel = Skeleton(np.ones((3, 3)), [-1, 0, 1])
    angles = np.full((3, 3), 0.5)
    out = np.full((3, 4, 4), np.nan)
    assert skel.world_transforms(angles, out=out) is out
    np.testing.assert_allclose(out, ref.world_transforms(skel.offsets, [-1, 0, 1], angles))
    read_only = np.zeros((3, 4, 4))
    read_only.flags.writeable = False
    for bad in (np.zeros((2, 4, 4)), np.zeros((3, 4, 4), np.float32), read_only, [[0.0]]):
        with pytest.raises(ValueError):
            skel.world_transforms(angles, out=bad)


@given(shuffled_trees())
def test_vectorised_local_transforms_match_the_plain_formula(tree):
    """Skeleton.local_transforms and euler_xyz_to_matrix: the numpy statement of L_j."""
    from skeleton_core import euler_xyz_to_matrix

    offsets, parents, angles = tree
    local = Skeleton(offsets, parents).local_transforms(angles)
    rotations = euler_xyz_to_matrix(angles)
    for j in range(len(offsets)):
        np.testing.assert_allclose(local[j], ref.local_transform(offsets[j], angles[j]), atol=1e-12)
        np.testing.assert_allclose(rotations[j], ref.euler_xyz(*angles[j]), atol=1e-12)


# --- rest rotations and scales (general rigs) -----------------------------------


@given(general_trees())
def test_general_world_transforms_of_an_euler_pose_match_the_reference(tree):
    skeleton = general_skeleton(tree)
    rotations = ref.euler_pose_rotations(tree["rest_rotations"], tree["angles"])
    expected = ref.trs_world_transforms(
        tree["offsets"], rotations, tree["rest_scales"], tree["parents"]
    )
    np.testing.assert_allclose(skeleton.world_transforms(tree["angles"]), expected, atol=1e-9)
    pose = skeleton.pose_from_euler(tree["angles"])
    np.testing.assert_allclose(skeleton.world_transforms(pose), expected, atol=1e-9)


@given(general_trees())
def test_world_transforms_of_a_full_trs_pose_match_the_reference(tree):
    skeleton = general_skeleton(tree)
    rng = np.random.default_rng(tree["seed"])
    count = skeleton.num_joints
    rotations = rng.normal(size=(count, 4))
    rotations /= np.linalg.norm(rotations, axis=1, keepdims=True)
    translations = rng.uniform(-2, 2, size=(count, 3))
    scales = rng.uniform(0.2, 3, size=(count, 3))
    pose = Pose(rotations, translations, scales)
    expected = ref.trs_world_transforms(
        translations, [ref.quaternion_rotation(q) for q in rotations], scales, tree["parents"]
    )
    np.testing.assert_allclose(skeleton.world_transforms(pose), expected, atol=1e-9)
    local = skeleton.local_transforms(pose)
    for joint in range(count):
        np.testing.assert_allclose(
            local[joint],
            ref.trs_transform(
                translations[joint], ref.quaternion_rotation(rotations[joint]), scales[joint]
            ),
            atol=1e-12,
        )


@given(general_trees())
def test_a_pose_without_translations_or_scales_keeps_the_rest_ones(tree):
    skeleton = general_skeleton(tree)
    rest = ref.trs_world_transforms(
        tree["offsets"],
        [ref.quaternion_rotation(q) for q in tree["rest_rotations"]],
        tree["rest_scales"],
        tree["parents"],
    )
    np.testing.assert_allclose(skeleton.rest_world_transforms, rest, atol=1e-9)
    np.testing.assert_allclose(skeleton.world_transforms(skeleton.rest_pose()), rest, atol=1e-9)


def test_the_6837_euler_path_is_unchanged_by_identity_rest_values():
    """Identity rest rotations and unit scales are skipped, not multiplied in: 6.837 rigs
    get exactly the Euler-only matrices, bit for bit."""
    rng = np.random.default_rng(5)
    parents = [-1, 0, 1, 1, 3]
    offsets, angles = rng.normal(size=(5, 3)), rng.uniform(-3, 3, size=(5, 3))
    world = Skeleton(offsets, parents).world_transforms(angles)
    expected = np.empty_like(world)
    local = np.zeros((5, 4, 4))
    local[:, :3, :3] = [_euler_entries(*a) for a in angles]
    local[:, :3, 3] = offsets
    local[:, 3, 3] = 1.0
    for joint in range(5):  # parents are listed first here
        parent = parents[joint]
        expected[joint] = (
            local[joint] if parent < 0 else _kernel_product(expected[parent], local[joint])
        )
    np.testing.assert_array_equal(ref.bits(world), ref.bits(expected))


def _euler_entries(rx: float, ry: float, rz: float) -> list[list[float]]:
    """Rx Ry Rz expanded, with the C library's sin and cos (numpy's may differ by an ulp)."""
    cx, cy, cz = math.cos(rx), math.cos(ry), math.cos(rz)
    sx, sy, sz = math.sin(rx), math.sin(ry), math.sin(rz)
    return [
        [cy * cz, -cy * sz, sy],
        [sx * sy * cz + cx * sz, cx * cz - sx * sy * sz, -sx * cy],
        [sx * sz - cx * sy * cz, cx * sy * sz + sx * cz, cx * cy],
    ]


def _kernel_product(parent: np.ndarray, local: np.ndarray) -> np.ndarray:
    """parent @ local summed in the kernel's order (three products, then translation)."""
    out = np.zeros((4, 4))
    for row in range(3):
        for column in range(4):
            value = (
                parent[row, 0] * local[0, column]
                + parent[row, 1] * local[1, column]
                + parent[row, 2] * local[2, column]
            )
            out[row, column] = value + parent[row, 3] if column == 3 else value
    out[3, 3] = 1.0
    return out


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"rest_rotations": [[0, 0, 0, 1], [0, 0, 0, 2]]}, "joint 1: rest rotation"),
        ({"rest_rotations": [[0, 0, 0, 1], [np.nan, 0, 0, 1]]}, "joint 1: rest rotation"),
        ({"rest_scales": [[1, 1, 1], [1, 0, 1]]}, "joint 1: rest scale"),
        ({"rest_scales": [[1, np.inf, 1], [1, 1, 1]]}, "joint 0: rest scale"),
    ],
)
def test_bad_rest_values_name_the_joint(kwargs, match):
    with pytest.raises(SkeletonError, match=match) as error:
        Skeleton(np.zeros((2, 3)), [-1, 0], **kwargs)
    assert error.value.joint == int(match.split()[1].rstrip(":"))


def test_a_pose_of_the_wrong_size_is_refused():
    skeleton = Skeleton(np.zeros((2, 3)), [-1, 0])
    with pytest.raises(ValueError, match="3-joint pose for 2 joints"):
        skeleton.world_transforms(Pose(np.tile([0.0, 0.0, 0.0, 1.0], (3, 1))))
