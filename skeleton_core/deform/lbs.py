"""Linear blend skinning: p_i' = sum_j w_ij M_j p_i, M_j = W_j(pose) IBM_j."""

from __future__ import annotations

import numpy as np

from .. import native
from ..model.skin_weights import SkinWeights
from .base import Deformer
from .buffers import check_points


class LinearBlendSkinning(Deformer):
    """The weighted sum of the joints' skinning matrices, in one fused compiled pass."""

    name = "lbs"
    per_row = True

    def rebound(
        self, rest_points: np.ndarray, weights: SkinWeights, changed_rows: np.ndarray
    ) -> LinearBlendSkinning:
        """Nothing is prepared per rig: the same method over the new weights."""
        return LinearBlendSkinning(rest_points, self.faces, weights)

    def deform(
        self, skinning_matrices: np.ndarray, out: np.ndarray, rows: np.ndarray | None = None
    ) -> None:
        w = self.weights
        check_points("rest", self.rest_points, w.shape[0])
        check_points("out", out, w.shape[0], writable=True)
        if np.shape(skinning_matrices) != (w.shape[1], 4, 4):  # offsets address J blocks
            raise ValueError(
                f"skinning matrices must be ({w.shape[1]}, 4, 4), got {np.shape(skinning_matrices)}"
            )
        table = np.ascontiguousarray(np.swapaxes(skinning_matrices, 1, 2), dtype=np.float64)
        if w.patch is not None and rows is None:
            w.lay_out()  # a pass over every row is worth one layout in full
        patch = w.patch
        if patch is None:
            _skin(w, self.rest_points, table, out, rows)
            return
        # Rows rebound apart (a brush stroke's): the others from the layout they were
        # rebound in, those from their own, through (K, 3) copies of their points.
        outside, inside = w.split_rows(rows)
        _skin(patch.base, self.rest_points, table, out, outside)
        if len(inside):
            rest = self.rest_points.take(patch.rows, axis=0)
            posed = np.empty_like(rest)
            _skin(patch.part, rest, table, posed, inside)
            # Each point as one 12-byte item: one copy each, not three.
            points = np.dtype((np.void, 12))
            np.put(out.view(points).ravel(), patch.rows[inside], posed.view(points).ravel()[inside])


def _skin(w: SkinWeights, rest: np.ndarray, table: np.ndarray, out: np.ndarray, rows) -> None:
    """The kernel of ``w``'s layout over (n, 3) ``rest`` into ``out``, ``rows`` or all."""
    if w.layout == "fixed4":
        native.skin_fixed4(rest, w.table_offsets, w.weights, table, out, rows)
    else:
        native.skin_csr(rest, w.indptr, w.table_offsets, w.weights, table, out, rows)
