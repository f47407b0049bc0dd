"""Each joint's skinning matrix split into a rigid part and a stretch, as dual quaternions.

M_j = [R_j t_j; 0 1] [S_j 0; 0 1] with R_j a rotation and S_j symmetric: the polar
decomposition of M_j's upper 3x3 A_j = R_j S_j (Kavan et al. 2008, section 5, "two-phase
skinning"). The rigid parts become unit dual quaternions for the blending kernels.
"""

from __future__ import annotations

import numpy as np

from .. import native
from ..model.skin_weights import TABLE_STRIDE, SkinWeights
from ..sparse import row_argmax

# |A^T A - I| entrywise up to this (and det A > 0) counts as a rotation: FK's products of
# rotations are orthonormal to ~1e-15, float32 rotations to ~1e-7.
RIGID_TOLERANCE = 1e-6


def polar_parts(linear: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, S) with linear = R S, R a rotation (det +1) and S symmetric, for (J, 3, 3).

    By the SVD A = U diag(s) V^T: R = U V^T, S = V diag(s) V^T; where det A < 0 both
    change sign (R = -U V^T, S = -V diag(s) V^T), so R stays a rotation. Matrices that
    are not finite give NaN parts.
    """
    rotations = np.full(linear.shape, np.nan)
    stretches = np.full(linear.shape, np.nan)
    finite = np.all(np.isfinite(linear), axis=(1, 2))
    u, s, vt = np.linalg.svd(linear[finite])
    r = u @ vt
    stretch = np.swapaxes(vt, 1, 2) @ (s[:, :, None] * vt)
    flip = np.where(np.linalg.det(r) < 0, -1.0, 1.0)[:, None, None]
    rotations[finite] = flip * r
    stretches[finite] = flip * stretch
    return rotations, stretches


def joint_dual_quaternions(matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Dual quaternions (J, 8) of the (J, 4, 4) matrices' rigid parts and, unless every
    matrix is rigid within RIGID_TOLERANCE, the stretch table: (J, 4, 4) float64
    [S_j 0; 0 1] transposed, as the kernels read matrices."""
    matrices = np.ascontiguousarray(matrices, dtype=np.float64)
    dual_quaternions = np.empty((len(matrices), 8))
    if native.joint_dual_quaternions(matrices, dual_quaternions, RIGID_TOLERANCE):
        return dual_quaternions, None
    rotations, stretches = polar_parts(matrices[:, :3, :3])
    rigid = matrices.copy()
    rigid[:, :3, :3] = rotations
    native.joint_dual_quaternions(rigid, dual_quaternions, RIGID_TOLERANCE)
    table = np.zeros_like(matrices)
    table[:, :3, :3] = np.swapaxes(stretches, 1, 2)
    table[:, 3, 3] = 1.0
    return dual_quaternions, table


# Up to this many (pivot, joint) codes, pairs are numbered by a lookup table, not a sort.
_LOOKUP_CODES = 1 << 24


def blend_pairs(weights: SkinWeights) -> tuple[np.ndarray, np.ndarray]:
    """Each influence's (pivot, joint) pair, the pivot being its vertex's largest-weight
    joint (weights summed per joint; ties: the lower joint; joint 0 for no weight).

    Returns (pair_index, pairs): pair_index uint32 in the layout of
    ``weights.table_offsets``, each < P, read-only; pairs (P, 2) uint32 (pivot, joint).
    """
    joints = weights.shape[1]
    csr = weights.to_csr()
    csr.sort_indices()
    pivots = row_argmax(csr.indptr, csr.indices.astype(np.int64), csr.data)
    influence_joints = (weights.table_offsets // TABLE_STRIDE).astype(np.int64)
    if weights.layout == "fixed4":
        influence_pivots = np.broadcast_to(pivots[:, None], influence_joints.shape)
    else:
        influence_pivots = np.repeat(pivots, np.diff(weights.indptr))
    codes = influence_pivots * joints + influence_joints
    if joints * joints <= _LOOKUP_CODES:
        used = np.zeros(joints * joints, dtype=bool)
        used[codes] = True
        numbers = np.cumsum(used) - 1
        unique, pair_index = np.flatnonzero(used), numbers[codes]
    else:
        unique, pair_index = np.unique(codes, return_inverse=True)
    pair_index = np.ascontiguousarray(pair_index.reshape(codes.shape), dtype=np.uint32)
    pair_index.flags.writeable = False
    pairs = np.stack([unique // joints, unique % joints], axis=1).astype(np.uint32)
    return pair_index, pairs
