"""Rotation and rigid-transform helpers, vectorised over joints."""

from __future__ import annotations

import numpy as np


def euler_xyz_to_matrix(angles: np.ndarray) -> np.ndarray:
    """Rotation matrices R = Rx(rx) @ Ry(ry) @ Rz(rz) for column vectors.

    angles: (..., 3) radians. Returns (..., 3, 3) float64.
    """
    angles = np.asarray(angles, dtype=np.float64)
    cx, cy, cz = np.moveaxis(np.cos(angles), -1, 0)
    sx, sy, sz = np.moveaxis(np.sin(angles), -1, 0)
    rot = np.empty((*angles.shape[:-1], 3, 3))
    # Rx @ Ry @ Rz expanded; tests check it against the explicit product.
    rot[..., 0, 0] = cy * cz
    rot[..., 0, 1] = -cy * sz
    rot[..., 0, 2] = sy
    rot[..., 1, 0] = sx * sy * cz + cx * sz
    rot[..., 1, 1] = cx * cz - sx * sy * sz
    rot[..., 1, 2] = -sx * cy
    rot[..., 2, 0] = sx * sz - cx * sy * cz
    rot[..., 2, 1] = cx * sy * sz + sx * cz
    rot[..., 2, 2] = cx * cy
    return rot


def rigid_inverse(transforms: np.ndarray) -> np.ndarray:
    """Inverse of rigid 4x4 transforms [R t; 0 1] as [R^T -R^T t; 0 1].

    transforms: (..., 4, 4). Exact for pure translations, unlike a general inverse.
    """
    rot_t = np.swapaxes(transforms[..., :3, :3], -1, -2)
    inverse = np.zeros_like(transforms, dtype=np.float64)
    inverse[..., :3, :3] = rot_t
    inverse[..., :3, 3] = -np.einsum("...ij,...j->...i", rot_t, transforms[..., :3, 3])
    inverse[..., 3, 3] = 1.0
    return inverse
