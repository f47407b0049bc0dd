"""Rotation helpers, held to scipy.spatial.transform as an independent oracle."""

from __future__ import annotations

import numpy as np
import reference as ref
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from skeleton_core.model.transforms import (
    euler_xyz_to_matrix,
    euler_xyz_to_quaternion,
    matrix_to_euler_xyz,
    matrix_to_quaternion,
    quaternion_multiply,
    quaternion_to_matrix,
    trs_matrices,
)

seeds = st.integers(0, 2**32 - 2)


def random_rotations(seed: int, count: int = 16) -> Rotation:
    return Rotation.random(count, random_state=seed)


@given(seeds)
def test_quaternion_to_matrix_matches_scipy(seed):
    rotations = random_rotations(seed)
    np.testing.assert_allclose(
        quaternion_to_matrix(rotations.as_quat()), rotations.as_matrix(), atol=1e-12
    )


@given(seeds)
def test_matrix_to_quaternion_matches_scipy_up_to_sign(seed):
    rotations = random_rotations(seed)
    ours = matrix_to_quaternion(rotations.as_matrix())
    theirs = rotations.as_quat()
    theirs *= np.sign(theirs[:, 3:4])
    np.testing.assert_allclose(ours, theirs, atol=1e-12)
    assert np.all(ours[:, 3] >= 0)


def test_matrix_to_quaternion_of_half_turns():
    half_turns = Rotation.from_rotvec(np.pi * np.eye(3))
    ours = matrix_to_quaternion(half_turns.as_matrix())
    np.testing.assert_allclose(np.abs(ours), np.abs(half_turns.as_quat()), atol=1e-12)


@given(seeds)
def test_quaternion_multiply_composes_rotations(seed):
    a, b = random_rotations(seed), random_rotations(seed + 1)
    product = quaternion_multiply(a.as_quat(), b.as_quat())
    np.testing.assert_allclose(quaternion_to_matrix(product), (a * b).as_matrix(), atol=1e-12)


@given(seeds)
def test_euler_quaternion_is_intrinsic_xyz(seed):
    angles = np.random.default_rng(seed).uniform(-np.pi, np.pi, size=(16, 3))
    # Rx Ry Rz on column vectors is scipy's intrinsic "XYZ".
    expected = Rotation.from_euler("XYZ", angles).as_matrix()
    np.testing.assert_allclose(
        quaternion_to_matrix(euler_xyz_to_quaternion(angles)), expected, atol=1e-12
    )
    np.testing.assert_allclose(euler_xyz_to_matrix(angles), expected, atol=1e-12)


@given(seeds)
def test_matrix_to_euler_xyz_matches_scipy(seed):
    rng = np.random.default_rng(seed)
    angles = np.column_stack(
        [
            rng.uniform(-3.1, 3.1, 16),
            rng.uniform(-1.5, 1.5, 16),
            rng.uniform(-3.1, 3.1, 16),
        ]
    )
    matrices = Rotation.from_euler("XYZ", angles).as_matrix()
    np.testing.assert_allclose(matrix_to_euler_xyz(matrices), angles, atol=1e-9)


@given(seeds)
def test_trs_matrices_are_translate_rotate_scale(seed):
    rng = np.random.default_rng(seed)
    rotations = random_rotations(seed, 4)
    t, s = rng.normal(size=(4, 3)), rng.uniform(-2, 2, size=(4, 3))
    ours = trs_matrices(t, rotations.as_quat(), s)
    for k in range(4):
        expected = ref.trs_transform(t[k], rotations[k].as_matrix(), s[k])
        np.testing.assert_allclose(ours[k], expected, atol=1e-12)
