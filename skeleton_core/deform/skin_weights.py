"""Skin weights laid out for the kernels: one (table offset, weight) pair per influence."""

from __future__ import annotations

import numpy as np

from ..sparse import csr_parts

# Rigs with at most this many influences per vertex (the glTF / game-engine
# convention) get the padded fixed-width layout and its faster kernel.
FIXED_WIDTH = 4

# The kernels' table holds each skinning matrix transposed, 16 doubles per joint.
TABLE_STRIDE = 16


class SkinWeights:
    """(N, J) weights laid out for the kernel, zeros dropped.

    Each influence is a (table offset, weight) pair, the offset being
    TABLE_STRIDE * joint into the kernels' table of skinning matrices.
    With at most FIXED_WIDTH influences per vertex (layout "fixed4") the pairs sit
    in (N, 4) arrays padded with zero weights; otherwise (layout "csr") in CSR rows.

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
        table_offsets = (indices * TABLE_STRIDE).astype(np.uint32)
        if self.max_influences <= FIXED_WIDTH:
            self.layout = "fixed4"
            slot = np.arange(self.nnz) - np.repeat(indptr[:-1], counts)
            self.table_offsets = np.zeros((shape[0], FIXED_WIDTH), dtype=np.uint32)
            self.weights = np.zeros((shape[0], FIXED_WIDTH), dtype=np.float32)
            self.table_offsets[rows, slot] = table_offsets
            self.weights[rows, slot] = data
            self.indptr = None
        else:
            self.layout = "csr"
            self.indptr = indptr.astype(np.int64)
            self.table_offsets = table_offsets
            self.weights = data.astype(np.float32)
        # The kernel trusts these indices (csr_parts' come checked, offsets < 16 J),
        # so nothing may change them afterwards.
        for array in (self.table_offsets, self.weights, self.indptr):
            if array is not None:
                array.flags.writeable = False

    def rows_using(self, joints: np.ndarray) -> np.ndarray:
        """(N,) bool: the vertices with non-zero weight on any of the (J,) bool ``joints``."""
        used = joints[self.table_offsets // TABLE_STRIDE] & (self.weights > 0)
        if self.layout == "fixed4":
            return used.any(axis=1)
        rows = np.repeat(np.arange(self.shape[0]), np.diff(self.indptr))
        return np.bincount(rows[used], minlength=self.shape[0]) > 0

    @property
    def nbytes(self) -> int:
        """Bytes of weights the kernel reads per pose: offsets, weights, row pointers."""
        extra = self.indptr.nbytes if self.indptr is not None else 0
        return self.table_offsets.nbytes + self.weights.nbytes + extra
