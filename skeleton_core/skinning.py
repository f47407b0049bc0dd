"""Linear blend skinning: p_i' = sum_j w_ij W_j(pose) B_j^-1 p_i."""

from __future__ import annotations

import numpy as np

from . import _kernels
from ._sparse import csr_parts
from .normals import _check_buffer
from .skeleton import Skeleton

# Rigs with at most this many influences per vertex (the glTF / game-engine
# convention) get the padded fixed-width layout and its faster kernel.
FIXED_WIDTH = 4


# The kernel's table holds each M_j transposed, one 16-double block per joint.
TABLE_STRIDE = 16


def world_to_skinning(skeleton: Skeleton, world: np.ndarray) -> np.ndarray:
    """(J, 4, 4) world transforms W_j -> (J, 4, 4) skinning matrices M_j = W_j B_j^-1."""
    return world @ skeleton.inverse_bind_transforms


class SkinWeights:
    """(N, J) weights laid out for the kernel, zeros dropped.

    Each influence is a (table offset, weight) pair, the offset being
    TABLE_STRIDE * joint.
    With at most FIXED_WIDTH influences per vertex the pairs sit in (N, 4)
    arrays padded with zero weights; otherwise in CSR rows.

    weights: (N, J) dense ndarray or scipy.sparse.
    """

    def __init__(self, weights) -> None:
        indptr, indices, data, shape = csr_parts(weights)
        # Checked in float64, before the float32 copy could turn -1e-50 into -0.0.
        if not np.all(np.isfinite(data)) or np.any(data < 0):
            raise ValueError("weights must be finite and non-negative")
        if np.any(data > np.finfo(np.float32).max):
            # The kernel reads float32 weights: these would become infinite.
            raise ValueError("weights must lie within float32 range (|w| < 3.4e38)")
        self.shape: tuple[int, int] = shape
        self.nnz = len(data)
        counts = np.diff(indptr)
        rows = np.repeat(np.arange(shape[0]), counts)
        self.max_influences = int(counts.max()) if len(counts) else 0
        self.row_sums = np.bincount(rows, weights=data, minlength=shape[0])
        offsets = (indices * TABLE_STRIDE).astype(np.uint32)
        if self.max_influences <= FIXED_WIDTH:
            self.layout = "fixed"
            slot = np.arange(self.nnz) - np.repeat(indptr[:-1], counts)
            self.offsets = np.zeros((shape[0], FIXED_WIDTH), dtype=np.uint32)
            self.weights = np.zeros((shape[0], FIXED_WIDTH), dtype=np.float32)
            self.offsets[rows, slot] = offsets
            self.weights[rows, slot] = data
            self.indptr = None
        else:
            self.layout = "csr"
            self.indptr = indptr.astype(np.int64)
            self.offsets = offsets
            self.weights = data.astype(np.float32)
        # The kernel trusts these indices (csr_parts' come checked, offsets < 16 J),
        # so nothing may change them afterwards.
        for array in (self.offsets, self.weights, self.indptr):
            if array is not None:
                array.flags.writeable = False

    def rows_using(self, joints: np.ndarray) -> np.ndarray:
        """(N,) bool: the vertices with non-zero weight on any of the (J,) bool ``joints``."""
        used = joints[self.offsets // TABLE_STRIDE] & (self.weights > 0)
        if self.layout == "fixed":
            return used.any(axis=1)
        rows = np.repeat(np.arange(self.shape[0]), np.diff(self.indptr))
        return np.bincount(rows[used], minlength=self.shape[0]) > 0

    @property
    def nbytes(self) -> int:
        """Bytes of weights the kernel reads per pose: offsets, weights, row pointers."""
        extra = self.indptr.nbytes if self.indptr is not None else 0
        return self.offsets.nbytes + self.weights.nbytes + extra


def skin(
    rest: np.ndarray,
    weights: SkinWeights,
    transforms: np.ndarray,
    out: np.ndarray,
    rows: np.ndarray | None = None,
) -> np.ndarray:
    """Blend (J, 4, 4) skinning matrices ``transforms`` over (N, 3) float32 ``rest`` into
    (N, 3) float32 ``out``; only the vertices listed in ``rows`` (int64) when given."""
    w = weights
    _check_buffer("rest", rest, w.shape[0])
    _check_buffer("out", out, w.shape[0], writable=True)
    if np.shape(transforms) != (w.shape[1], 4, 4):  # the offsets address J table blocks
        raise ValueError(f"transforms must be ({w.shape[1]}, 4, 4), got {np.shape(transforms)}")
    table = np.ascontiguousarray(np.swapaxes(transforms, 1, 2), dtype=np.float64)
    if w.layout == "fixed":
        _kernels.skin_ell4(rest, w.offsets, w.weights, table, out, rows)
    else:
        _kernels.skin_csr(rest, w.indptr, w.offsets, w.weights, table, out, rows)
    return out
