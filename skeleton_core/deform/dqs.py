"""Dual quaternion skinning: Kavan, Collins, Žára and O'Sullivan, "Geometric Skinning with
Approximate Dual Quaternion Blending", ACM TOG 27(4), 2008 (DLB, Algorithm 1).

Per vertex, b = sum_j w_ij sign_ij q_j over the joints' unit dual quaternions q_j of the
rigid parts of M_j = W_j(pose) IBM_j, each sign putting q_j in the hemisphere of the
vertex's largest-weight joint; p' is p moved by b / |b_0|. Matrices with scale or shear
take the paper's two-phase path: M_j = [R_j t_j; 0 1] [S_j 0; 0 1], the S_j blended
linearly first (p' = sum w S_j p / sum w), then the rigid parts as dual quaternions.

The blend normalises: weights act through their ratios (a row's sum does not scale the
point as it does under linear blend skinning). A vertex with no weight ends at the origin.
"""

from __future__ import annotations

import os

import numpy as np

from .. import native
from ..model.skin_weights import SkinWeights
from .base import CancelCheck, Deformer, Progress
from .rigid_parts import blend_pairs, joint_dual_quaternions


class DualQuaternionSkinning(Deformer):
    """Dual quaternion linear blending, in one compiled pass (the per-joint conversion,
    J small, in C, with numpy's SVD for matrices that are not rigid). Binding finds each
    influence's (pivot, joint) pair (see ``rigid_parts.blend_pairs``)."""

    name = "dqs"
    per_row = True

    def __init__(
        self,
        rest_points: np.ndarray,
        faces: np.ndarray,
        weights: SkinWeights,
        *,
        progress: Progress | None = None,
        cancelled: CancelCheck | None = None,
        cache_dir: str | os.PathLike | None = None,
    ) -> None:
        super().__init__(rest_points, faces, weights)  # nothing long to report or cache
        self.pair_index, self.pairs = blend_pairs(weights)

    def rebound(
        self, rest_points: np.ndarray, weights: SkinWeights, changed_rows: np.ndarray
    ) -> DualQuaternionSkinning:
        """The blend pairs are found again (one pass over the influences, no wait)."""
        return DualQuaternionSkinning(rest_points, self.faces, weights)

    def deform(
        self, skinning_matrices: np.ndarray, out: np.ndarray, rows: np.ndarray | None = None
    ) -> None:
        self.check_arguments(skinning_matrices, out)
        dual_quaternions, stretch = joint_dual_quaternions(skinning_matrices)
        w = self.weights
        blend = native.Blend(self.pair_index, w.table_offsets, w.weights, self.pairs)
        move = {"dual_quaternions": dual_quaternions, "stretch": stretch, "out": out}
        if w.layout == "fixed4":
            native.skin_dq_fixed4(self.rest_points, blend, **move, rows=rows)
        else:
            native.skin_dq_csr(self.rest_points, w.indptr, blend, **move, rows=rows)
