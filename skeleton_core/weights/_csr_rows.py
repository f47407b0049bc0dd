"""Some rows of a big CSR weight matrix, read and written as flat entry arrays: what a
brush stroke touches, without scipy's per-call overheads or a copy of the whole matrix
beyond the one new matrix it makes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse

from ..model.skin_weights import spliced_entries

# Splicing rows copies runs of unchanged rows as slices while each run spans this many
# entries on average, else gathers (a slice costs about as much as this many entries).
_ENTRIES_PER_RUN = 2000
# Index arrays are int32 while they can be (half the bytes to copy per stroke).
_INT32_LIMIT = np.iinfo(np.int32).max


@dataclass
class RowEntries:
    """The entries of (K,) sorted ``rows`` of a CSR matrix, row after row.

    counts:    (K,) int64, each row's number of entries.
    entry:     (E,) int64, each entry's row among the K (0..K-1).
    indices:   (E,) its column; data: (E,) float64 its value.
    positions: (E,) int64, where each entry sits in the matrix's storage.
    """

    rows: np.ndarray
    counts: np.ndarray
    entry: np.ndarray
    indices: np.ndarray
    data: np.ndarray
    positions: np.ndarray

    def subset(self, keep: np.ndarray) -> RowEntries:
        """The rows where the (K,) bool ``keep`` holds."""
        kept = keep[self.entry]
        renumbered = np.cumsum(keep) - 1
        return RowEntries(
            self.rows[keep],
            self.counts[keep],
            renumbered[self.entry[kept]],
            self.indices[kept],
            self.data[kept],
            self.positions[kept],
        )

    def column(self, joint: int) -> np.ndarray:
        """(K,) each row's value in column ``joint`` (0 where it has no entry)."""
        values = np.zeros(len(self.rows))
        is_joint = self.indices == joint
        values[self.entry[is_joint]] = self.data[is_joint]
        return values


def row_entries(matrix: scipy.sparse.csr_array, rows: np.ndarray) -> RowEntries:
    """The entries of the (K,) sorted ``rows`` of a canonical CSR ``matrix``."""
    indptr = matrix.indptr
    starts = indptr[rows].astype(np.int64)
    counts = indptr[rows + 1].astype(np.int64) - starts
    entry = np.repeat(np.arange(len(rows), dtype=np.int64), counts)
    positions = np.arange(len(entry), dtype=np.int64) + np.repeat(
        starts - (np.cumsum(counts) - counts), counts
    )
    return RowEntries(
        rows, counts, entry, matrix.indices[positions], matrix.data[positions], positions
    )


def spliced(
    before: scipy.sparse.csr_array, old: RowEntries, counts, indices, data
) -> scipy.sparse.csr_array:
    """A new CSR matrix: ``before`` with the rows of ``old`` holding, row after row, the
    entries (``indices``, ``data``) of the (K,) ``counts``; int32 indices while they fit."""
    nnz = before.nnz + int(counts.sum() - old.counts.sum())
    dtype = np.int32 if max(nnz, *before.shape) <= _INT32_LIMIT else np.int64
    if np.array_equal(counts, old.counts):
        # Each row keeps its number of entries (the usual stroke): copy, then overwrite.
        new_data, new_indices = before.data.copy(), before.indices.astype(dtype)
        new_data[old.positions], new_indices[old.positions] = data, indices
        indptr = before.indptr.astype(dtype)
        return scipy.sparse.csr_array((new_data, new_indices, indptr), shape=before.shape)
    row_counts = np.diff(before.indptr)
    row_counts[old.rows] = counts
    indptr = np.empty(len(row_counts) + 1, dtype=dtype)
    indptr[0] = 0
    np.cumsum(row_counts, out=indptr[1:])
    runs = 1 + 2 * int(np.count_nonzero(np.diff(old.rows) > 1))
    parts = {"data": data, "indices": indices.astype(dtype)}
    if runs * _ENTRIES_PER_RUN < before.nnz:  # a few long runs: copied as slices
        arrays = spliced_entries(before, indptr, old.rows, parts)
        new_data, new_indices = arrays["data"], arrays["indices"]
    else:  # rows scattered through the matrix: one gather
        kept_before = np.ones(before.nnz, dtype=bool)
        kept_before[old.positions] = False
        changed = np.zeros(before.shape[0], dtype=bool)
        changed[old.rows] = True
        kept_after = np.repeat(~changed, row_counts)
        new_data = np.empty(nnz)
        new_indices = np.empty(nnz, dtype=dtype)
        new_data[kept_after], new_data[~kept_after] = before.data[kept_before], data
        new_indices[kept_after] = before.indices[kept_before]
        new_indices[~kept_after] = parts["indices"]
    return scipy.sparse.csr_array((new_data, new_indices, indptr), shape=before.shape)
