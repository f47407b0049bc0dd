"""Rotations and rigid transforms, vectorised over joints.

Quaternions are (x, y, z, w), the order of glTF and scipy. Written here rather than
taken from scipy.spatial.transform, whose import alone costs a fifth of a second at
start-up; the tests hold these to scipy.
"""

from __future__ import annotations

import numpy as np

IDENTITY_QUATERNION = np.array([0.0, 0.0, 0.0, 1.0])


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


def matrix_to_euler_xyz(rotations: np.ndarray) -> np.ndarray:
    """Angles (rx, ry, rz) with Rx Ry Rz = R, the inverse of ``euler_xyz_to_matrix``.

    rotations: (..., 3, 3). Returns (..., 3) radians, ry in [-pi/2, pi/2]. At gimbal
    lock (ry = +-pi/2) only rx +- rz is defined; rz is then 0.
    """
    r = np.asarray(rotations, dtype=np.float64)
    sy = np.clip(r[..., 0, 2], -1.0, 1.0)
    ry = np.arcsin(sy)
    locked = np.abs(sy) > 1.0 - 1e-12
    # Away from the lock: R[1,2] = -sx cy, R[2,2] = cx cy, R[0,1] = -cy sz, R[0,0] = cy cz.
    rx = np.where(
        locked, np.arctan2(r[..., 2, 1], r[..., 1, 1]), np.arctan2(-r[..., 1, 2], r[..., 2, 2])
    )
    rz = np.where(locked, 0.0, np.arctan2(-r[..., 0, 1], r[..., 0, 0]))
    return np.stack([rx, ry, rz], axis=-1)


def quaternion_to_matrix(quaternions: np.ndarray) -> np.ndarray:
    """Rotation matrices of unit quaternions (x, y, z, w): (..., 4) -> (..., 3, 3)."""
    q = np.asarray(quaternions, dtype=np.float64)
    x, y, z, w = np.moveaxis(q, -1, 0)
    rot = np.empty((*q.shape[:-1], 3, 3))
    rot[..., 0, 0] = 1 - 2 * (y * y + z * z)
    rot[..., 0, 1] = 2 * (x * y - z * w)
    rot[..., 0, 2] = 2 * (x * z + y * w)
    rot[..., 1, 0] = 2 * (x * y + z * w)
    rot[..., 1, 1] = 1 - 2 * (x * x + z * z)
    rot[..., 1, 2] = 2 * (y * z - x * w)
    rot[..., 2, 0] = 2 * (x * z - y * w)
    rot[..., 2, 1] = 2 * (y * z + x * w)
    rot[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return rot


def matrix_to_quaternion(rotations: np.ndarray) -> np.ndarray:
    """Unit quaternions (x, y, z, w), w >= 0, of rotation matrices: (B, 3, 3) -> (B, 4).

    A = 4 q q^T is built from the matrix entries; its row with the largest diagonal
    gives q without cancellation (Shepperd's method).
    """
    m = np.asarray(rotations, dtype=np.float64)
    trace = np.einsum("bii->b", m)
    a = np.empty((len(m), 4, 4))  # in (w, x, y, z) order
    a[:, 0, 0] = 1 + trace
    a[:, 1, 1] = 1 + 2 * m[:, 0, 0] - trace
    a[:, 2, 2] = 1 + 2 * m[:, 1, 1] - trace
    a[:, 3, 3] = 1 + 2 * m[:, 2, 2] - trace
    a[:, 0, 1] = a[:, 1, 0] = m[:, 2, 1] - m[:, 1, 2]
    a[:, 0, 2] = a[:, 2, 0] = m[:, 0, 2] - m[:, 2, 0]
    a[:, 0, 3] = a[:, 3, 0] = m[:, 1, 0] - m[:, 0, 1]
    a[:, 1, 2] = a[:, 2, 1] = m[:, 0, 1] + m[:, 1, 0]
    a[:, 1, 3] = a[:, 3, 1] = m[:, 0, 2] + m[:, 2, 0]
    a[:, 2, 3] = a[:, 3, 2] = m[:, 1, 2] + m[:, 2, 1]
    k = np.argmax(np.einsum("bii->bi", a), axis=1)
    rows = a[np.arange(len(m)), k]  # 4 q_k q
    wxyz = rows / (2 * np.sqrt(rows[np.arange(len(m)), k]))[:, None]
    wxyz *= np.where(wxyz[:, :1] < 0, -1.0, 1.0)  # w >= 0, one of the two equal answers
    return wxyz[:, [1, 2, 3, 0]]


def quaternion_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products a b of quaternions (x, y, z, w): R(a b) = R(a) R(b). (..., 4)."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def euler_xyz_to_quaternion(angles: np.ndarray) -> np.ndarray:
    """Quaternions (x, y, z, w) of Rx(rx) Ry(ry) Rz(rz): (..., 3) radians -> (..., 4)."""
    half = np.asarray(angles, dtype=np.float64) / 2
    c, s = np.cos(half), np.sin(half)
    zero = np.zeros(half.shape[:-1])
    qx = np.stack([s[..., 0], zero, zero, c[..., 0]], axis=-1)
    qy = np.stack([zero, s[..., 1], zero, c[..., 1]], axis=-1)
    qz = np.stack([zero, zero, s[..., 2], c[..., 2]], axis=-1)
    return quaternion_multiply(quaternion_multiply(qx, qy), qz)


def trs_matrices(translations: np.ndarray, rotations: np.ndarray, scales: np.ndarray) -> np.ndarray:
    """T(t) R(q) S(s) as (..., 4, 4) from (..., 3), (..., 4) quaternions and (..., 3)."""
    translations = np.asarray(translations, dtype=np.float64)
    out = np.zeros((*translations.shape[:-1], 4, 4))
    out[..., :3, :3] = quaternion_to_matrix(rotations) * np.asarray(scales)[..., None, :]
    out[..., :3, 3] = translations
    out[..., 3, 3] = 1.0
    return out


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
