"""(N, J) weights with some rows replaced, kept without copying the others: what a
brush stroke makes of a big matrix.

``EditedWeights(base, rows, indptr, indices, data)``: a canonical float64 CSR ``base``
whose (K,) increasing ``rows`` hold other entries, given as CSR parts. Reading rows,
a column or the rows that differ from other weights costs in those rows' entries
(the compiled kernels of ``skeleton_core.native``); ``to_csr()`` builds the one matrix
when something needs all of it. ``spliced_entries`` lays out CSR entries with some
rows replaced, for it and for ``SkinWeights``.
"""

from __future__ import annotations

import itertools
import weakref
from typing import TYPE_CHECKING

import numpy as np

from .. import native

if TYPE_CHECKING:  # scipy.sparse is imported on demand (see skeleton_core.sparse)
    import scipy.sparse

# Past this many runs of changed and unchanged rows, splicing gathers instead of slicing.
_SLICED_RUNS = 4096
# Index arrays are int32 while they can be (half the bytes to copy).
_INT32_LIMIT = np.iinfo(np.int32).max


class EditedWeights:
    """(N, J) weights: the canonical float64 CSR ``base`` with the (K,) increasing int64
    ``rows`` holding the entries of the CSR parts ``indptr`` (K+1,) int64, ``indices``
    (E,) int32 (increasing within a row) and ``data`` (E,) float64 (no zeros) instead.

    The base is shared, never written; the arrays are read-only. Each row's entries are
    the base's own bit for bit unless it is one of ``rows``.
    """

    def __init__(
        self,
        base: scipy.sparse.csr_array,
        rows: np.ndarray | None = None,
        indptr: np.ndarray | None = None,
        indices: np.ndarray | None = None,
        data: np.ndarray | None = None,
    ) -> None:
        if rows is None:
            rows, indptr = np.zeros(0, np.int64), np.zeros(1, np.int64)
            indices, data = np.zeros(0, np.int32), np.zeros(0)
        self.base = base
        self.rows = np.asarray(rows, dtype=np.int64)
        self.indptr = np.asarray(indptr, dtype=np.int64)
        self.indices = np.asarray(indices, dtype=np.int32)
        self.data = np.asarray(data, dtype=np.float64)
        if len(self.indptr) != len(self.rows) + 1 or len(self.indices) != len(self.data):
            raise ValueError("an edit needs K rows, K + 1 row pointers and as many indices as data")
        for array in (self.rows, self.indptr, self.indices, self.data):
            array.flags.writeable = False
        self._csr: scipy.sparse.csr_array | None = None

    @property
    def shape(self) -> tuple[int, int]:
        return self.base.shape

    @property
    def nnz(self) -> int:
        base = self.base.indptr
        replaced = int(np.sum(base[self.rows + 1] - base[self.rows]))
        return self.base.nnz - replaced + len(self.data)

    def buffers(self) -> native.EditedBuffers:
        """The seven arrays the kernels read (``skeleton_core.native``)."""
        base = self.base
        patch = (self.rows, self.indptr, self.indices, self.data)
        return (base.indptr, base.indices, base.data, *patch)

    def to_csr(self) -> scipy.sparse.csr_array:
        """The (N, J) matrix, canonical, built on first use (then kept): new arrays,
        sharing none with the base."""
        if self._csr is None:
            self._csr = _spliced(self.base, self.rows, self.indptr, self.indices, self.data)
        return self._csr

    def rows_of(self, rows: np.ndarray) -> scipy.sparse.csr_array:
        """The (K, J) canonical CSR of the (K,) ``rows`` (any order), read-only: the
        replaced rows' own arrays when ``rows`` are those, else new ones."""
        import scipy.sparse

        rows = np.asarray(rows, dtype=np.int64)
        if np.array_equal(rows, self.rows):  # the rows a stroke just painted
            indptr, indices, data = self.indptr, self.indices, self.data
        else:
            indptr, indices, data = native.edited_rows(self.buffers(), rows)
        if indptr[-1] <= _INT32_LIMIT:  # scipy would widen the indices to the pointers'
            indptr = indptr.astype(np.int32)
        shape = (len(rows), self.shape[1])
        return scipy.sparse.csr_array((data, indices, indptr), shape=shape)

    def column(self, joint: int) -> np.ndarray:
        """Joint ``joint``'s weight on every row, (N,) float64 (a new array)."""
        column = base_column(self.base, joint).copy()
        if len(self.rows):
            locks = np.zeros(self.shape[1], dtype=bool)
            column[self.rows] = native.paint_sums(joint, locks, self.buffers(), self.rows)[0][:, 0]
        return column

    def replaced(self, rows, indptr, indices, data) -> EditedWeights:
        """These weights with the (K,) increasing ``rows`` holding the entries of the
        CSR parts ``indptr``, ``indices``, ``data`` instead: on the same base."""
        rows = np.asarray(rows, dtype=np.int64)
        if not len(self.rows):
            return EditedWeights(self.base, rows, indptr, indices, data)
        if not len(rows):
            return self
        at = np.minimum(np.searchsorted(rows, self.rows), len(rows) - 1)
        kept = rows[at] != self.rows  # the rows replaced before and not now
        counts = np.concatenate([np.diff(self.indptr)[kept], np.diff(indptr)])
        every = np.concatenate([self.rows[kept], rows])
        order = np.argsort(every, kind="stable")
        # Each row's entries in the two parts laid one after the other, then gathered
        # in row order.
        starts = np.concatenate([self.indptr[:-1][kept], len(self.data) + np.asarray(indptr[:-1])])
        counts, starts = counts[order], starts[order]
        new_indptr = np.concatenate([[0], np.cumsum(counts)])
        positions = np.arange(new_indptr[-1], dtype=np.int64) + np.repeat(
            starts - new_indptr[:-1], counts
        )
        all_indices = np.concatenate([self.indices, np.asarray(indices, np.int32)])
        all_data = np.concatenate([self.data, np.asarray(data, np.float64)])
        return EditedWeights(
            self.base, every[order], new_indptr, all_indices[positions], all_data[positions]
        )


def sorted_union(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """The union of two increasing int64 row lists, increasing: one merge of the two
    runs (numpy's union1d hashes, several times slower on a stroke's rows)."""
    if not len(first) or np.array_equal(first, second):
        return second
    if not len(second):
        return first
    merged = np.concatenate([first, second])
    merged.sort(kind="stable")  # two sorted runs: merged, not sorted afresh
    keep = np.empty(len(merged), dtype=bool)
    keep[0] = True
    np.not_equal(merged[1:], merged[:-1], out=keep[1:])
    return merged[keep]


def differing_rows(first, second, rows: np.ndarray) -> np.ndarray:
    """The (K,) ``rows`` (increasing) whose entries differ between two (N, J) weights,
    each an EditedWeights or a canonical CSR matrix: in their count, columns or values."""
    rows = np.asarray(rows, dtype=np.int64)
    if not len(rows):
        return rows
    differ = native.edited_differ(edited(first).buffers(), edited(second).buffers(), rows)
    return rows[differ]


def edited(weights) -> EditedWeights:
    """``weights`` as an EditedWeights: itself, or a canonical float64 CSR matrix with no
    rows replaced."""
    return weights if isinstance(weights, EditedWeights) else EditedWeights(weights)


# The last column read from a base matrix, found again while that matrix lives: a
# stroke shows the painted joint's column at every step, over the same base.
_COLUMN: list = [None, -1, None]


def base_column(matrix: scipy.sparse.csr_array, joint: int) -> np.ndarray:
    """Column ``joint`` of a canonical CSR ``matrix``, (N,) float64, read-only: its
    entries found by one scan, their rows by the row pointers; kept for the next call."""
    held, held_joint, column = _COLUMN
    if held is not None and held() is matrix and held_joint == joint:
        return column
    column = np.zeros(matrix.shape[0])
    positions = np.flatnonzero(matrix.indices == joint)
    column[np.searchsorted(matrix.indptr, positions, side="right") - 1] = matrix.data[positions]
    column.flags.writeable = False
    _COLUMN[:] = [weakref.ref(matrix), joint, column]
    return column


def _spliced(before: scipy.sparse.csr_array, rows, indptr, indices, data) -> scipy.sparse.csr_array:
    """A new CSR matrix: ``before`` with the (K,) ``rows`` holding, row after row, the
    entries of the CSR parts (``indptr``, ``indices``, ``data``); int32 indices while
    they fit."""
    import scipy.sparse

    counts = np.diff(indptr)
    old_counts = (before.indptr[rows + 1] - before.indptr[rows]).astype(np.int64)
    nnz = before.nnz + int(counts.sum() - old_counts.sum())
    dtype = np.int32 if max(nnz, *before.shape) <= _INT32_LIMIT else np.int64
    if np.array_equal(counts, old_counts):
        # Each row keeps its number of entries (the usual stroke): copy, then overwrite.
        positions = row_positions(before.indptr, rows, old_counts)
        new_data, new_indices = before.data.copy(), before.indices.astype(dtype)
        new_data[positions], new_indices[positions] = data, indices
        new_indptr = before.indptr.astype(dtype)
        return scipy.sparse.csr_array((new_data, new_indices, new_indptr), shape=before.shape)
    row_counts = np.diff(before.indptr)
    row_counts[rows] = counts
    new_indptr = np.empty(len(row_counts) + 1, dtype=dtype)
    new_indptr[0] = 0
    np.cumsum(row_counts, out=new_indptr[1:])
    parts = {"data": np.asarray(data), "indices": np.asarray(indices).astype(dtype)}
    arrays = spliced_entries(before, new_indptr, rows, parts)
    return scipy.sparse.csr_array(
        (arrays["data"], arrays["indices"], new_indptr), shape=before.shape
    )


def row_positions(indptr: np.ndarray, rows: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """The storage positions of the entries of (K,) ``rows`` holding (K,) ``counts``
    entries each, row after row: (sum counts,) int64."""
    starts = np.cumsum(counts) - counts
    return np.arange(int(counts.sum()), dtype=np.int64) + np.repeat(indptr[rows] - starts, counts)


def spliced_entries(old, indptr: np.ndarray, rows: np.ndarray, parts: dict):
    """The CSR entry arrays of ``old`` (a CSR SkinWeights, or a CSR matrix: its
    ``indptr`` and the arrays ``parts`` names) with ``rows``' entries replaced by
    ``parts`` (name -> the K rows' entries in row order, of the dtype wanted), laid out
    by the new ``indptr``. Runs of rows
    alike (all changed, or none) are copied as slices: a band of changed rows costs a
    few copies; many scattered runs take one gather instead."""
    changed = np.zeros(len(indptr) - 1, dtype=bool)
    changed[rows] = True
    bounds = np.concatenate([[0], np.flatnonzero(changed[1:] != changed[:-1]) + 1, [len(changed)]])
    arrays = {name: np.empty(indptr[-1], dtype=parts[name].dtype) for name in parts}
    if len(bounds) > _SLICED_RUNS:
        kept_before = np.repeat(~changed, np.diff(old.indptr))
        kept_after = np.repeat(~changed, np.diff(indptr))
        for name, array in arrays.items():
            array[kept_after] = getattr(old, name)[kept_before]
            array[~kept_after] = parts[name]
        return arrays
    taken = 0  # entries of ``parts`` used so far
    for start, stop in itertools.pairwise(bounds):
        begin, end = indptr[start], indptr[stop]
        for name, array in arrays.items():
            if changed[start]:
                array[begin:end] = parts[name][taken : taken + end - begin]
            else:
                array[begin:end] = getattr(old, name)[old.indptr[start] : old.indptr[stop]]
        if changed[start]:
            taken += end - begin
    return arrays
