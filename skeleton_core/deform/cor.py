"""Skinning with optimized centres of rotation: Le and Hodgins, "Real-time Skeletal Skinning
with Optimized Centers of Rotation", ACM TOG 35(4), 2016.

p_i' = R(q_i)(p_i - p*_i) + sum_j w_ij M_j p*_i: the vertex turns rigidly about its centre
p*_i (see ``centres``), which moves as linear blend skinning moves it. q_i is the
normalised weighted sum of the joints' rotation quaternions (of the rigid parts of
M_j = W_j(pose) IBM_j), each flipped into the hemisphere of the vertex's largest-weight
joint. A vertex with no weight ends at the origin.

As in the paper, only the rigid parts rotate the offset p_i - p*_i: a joint's scale or
shear moves the centre (through LBS) but does not stretch the offset. Morphed rest
points (a clip's morph weights) keep the centres of the unmorphed rest shape.
"""

from __future__ import annotations

import os

import numpy as np

from .. import native
from ..model.skin_weights import SkinWeights
from .base import CancelCheck, Deformer, Progress
from .centres import SIGMA, cached_centres
from .rigid_parts import blend_pairs, joint_dual_quaternions


class CentresOfRotationSkinning(Deformer):
    """Binding computes each vertex's centre of rotation (seconds for a 13k-vertex rig,
    reporting ``progress``, stopping with Cancelled on ``cancelled()``), or reads it from
    ``cache_dir``; each pose is then one compiled pass.

    centres: (N, 3) float32, read-only; from_cache: whether they were read from the cache.
    """

    name = "cor"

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
        super().__init__(rest_points, faces, weights)
        centres, self.from_cache = cached_centres(
            rest_points,
            faces,
            weights,
            sigma=SIGMA,
            progress=progress,
            cancelled=cancelled,
            cache_dir=cache_dir,
        )
        self.centres = np.ascontiguousarray(centres, dtype=np.float32)
        self.centres.flags.writeable = False
        self.pair_index, self.pairs = blend_pairs(weights)

    def deform(
        self, skinning_matrices: np.ndarray, out: np.ndarray, rows: np.ndarray | None = None
    ) -> None:
        self.check_arguments(skinning_matrices, out)
        table = np.ascontiguousarray(np.swapaxes(skinning_matrices, 1, 2), dtype=np.float64)
        dual_quaternions, _ = joint_dual_quaternions(skinning_matrices)  # rotations only
        w = self.weights
        blend = native.Blend(self.pair_index, w.table_offsets, w.weights, self.pairs)
        move = {"table": table, "dual_quaternions": dual_quaternions, "out": out}
        if w.layout == "fixed4":
            native.skin_cor_fixed4(self.rest_points, self.centres, blend, **move, rows=rows)
        else:
            native.skin_cor_csr(self.rest_points, self.centres, w.indptr, blend, **move, rows=rows)
