"""scipy.sparse on demand: most rigs are dense, and its import costs start-up time."""

from __future__ import annotations

import sys

import numpy as np


def issparse(weights) -> bool:
    """True for scipy.sparse input; if scipy.sparse was never imported, nothing can be."""
    sparse = sys.modules.get("scipy.sparse")
    return sparse is not None and sparse.issparse(weights)


def csr_parts(weights) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[int, int]]:
    """(indptr (N+1,), indices (nnz,), data (nnz,) float64, shape) of (N, J) weights,
    without explicit zeros, columns sorted within each row. Never shares the input."""
    if issparse(weights):
        import scipy.sparse

        if weights.format == "csr" and weights.has_sorted_indices:
            # Already sorted: three plain copies (scipy's own copy costs several times
            # more), zeros dropped only if there are any.
            data = weights.data.astype(np.float64)
            if np.all(data != 0):
                return weights.indptr.copy(), weights.indices.copy(), data, weights.shape
        csr = scipy.sparse.csr_array(weights, dtype=np.float64, copy=True)
        csr.eliminate_zeros()
        csr.sort_indices()
        return csr.indptr, csr.indices, csr.data, csr.shape
    dense = np.asarray(weights, dtype=np.float64)
    rows, columns = np.nonzero(dense)  # row-major: sorted by row, then column
    counts = np.bincount(rows, minlength=dense.shape[0])
    indptr = np.concatenate([[0], np.cumsum(counts)])
    return indptr, columns, dense[rows, columns], dense.shape


def row_argmax(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray) -> np.ndarray:
    """Each CSR row's column of largest value, (N,) int64, columns sorted within rows:
    ties go to the lower column, an empty row gives 0 (as ``np.argmax`` of its dense
    row of non-negative values would). One pass over the entries, no Python loop."""
    count = len(indptr) - 1
    best_columns = np.zeros(count, dtype=np.int64)
    sizes = np.diff(indptr)
    filled = sizes > 0
    if filled.any():
        starts = indptr[:-1][filled]
        best = np.zeros(count, dtype=data.dtype)
        best[filled] = np.maximum.reduceat(data, starts)
        rows = np.repeat(np.arange(count), sizes)
        candidates = np.where(data == best[rows], indices, np.iinfo(np.int64).max)
        best_columns[filled] = np.minimum.reduceat(candidates, starts)
    return best_columns
