"""Skin weights laid out for the kernels: one (table offset, weight) pair per influence."""

from __future__ import annotations

import copy
import itertools
from dataclasses import dataclass

import numpy as np

from .. import native
from ..sparse import csr_parts, issparse

# Rigs with at most this many influences per vertex (the glTF / game-engine
# convention) get the padded fixed-width layout and its faster kernel.
FIXED_WIDTH = 4

# Past this many runs of changed and unchanged rows, splicing gathers instead of slicing.
_SLICED_RUNS = 4096

# The kernels' table holds each skinning matrix transposed, 16 doubles per joint.
TABLE_STRIDE = 16

# native.bind_fixed4's problems, as SkinWeights reports them.
_PROBLEMS = {
    "weight": "weights must be finite and non-negative",
    "float32": "weights must lie within float32 range (|w| < 3.4e38)",
    "joint": "influence joints must lie in 0..{last}",
}


def row_divisors(sums: np.ndarray, selected: np.ndarray | None = None) -> np.ndarray:
    """What normalising divides each weight row by, from the (N,) row sums: its sum where
    the row is selected ((N,) bool, default all) and holds weight, else 1. A row with no
    weight stays empty (there is nothing to scale), and dividing by 1 leaves a row's
    bits as they were. The one rule of ``Rig.normalized`` and the Normalize repair."""
    keep = sums > 0 if selected is None else selected & (sums > 0)
    return np.where(keep, sums, 1.0)


def rows_off_one(sums: np.ndarray, tolerance: float) -> np.ndarray:
    """(N,) bool: the weight rows whose (N,) sums are off 1 by more than ``tolerance``.
    The one row-sum check of ``Rig.weights_report`` and the row-sum finding."""
    return np.abs(sums - 1.0) > tolerance


@dataclass(frozen=True)
class Influences:
    """Per-vertex influence lists, as glTF stores them: ``joints`` (N, K) int and
    ``weights`` (N, K) float, zero weights being padding, for ``num_joints`` joints.

    Equivalent to the (N, J) matrix with w_ij summed over i's entries for joint j, and
    bound without building it.
    """

    joints: np.ndarray
    weights: np.ndarray
    num_joints: int

    @property
    def shape(self) -> tuple[int, int]:
        return (len(self.joints), self.num_joints)

    def to_csr(self):
        """The (N, J) scipy.sparse.csr_array: repeated joints summed, zeros (padding,
        whatever joint they name) dropped."""
        import scipy.sparse

        weights = np.asarray(self.weights).ravel()
        used = weights != 0
        rows = np.repeat(np.arange(len(self.joints)), self.joints.shape[1])[used]
        matrix = scipy.sparse.csr_array(
            (weights[used].astype(np.float64), (rows, np.asarray(self.joints).ravel()[used])),
            shape=self.shape,
        )
        matrix.sum_duplicates()
        matrix.eliminate_zeros()
        return matrix


class SkinWeights:
    """(N, J) weights laid out for the kernel, zeros dropped.

    Each influence is a (table offset, weight) pair, the offset being
    TABLE_STRIDE * joint into the kernels' table of skinning matrices.
    With at most FIXED_WIDTH influences per vertex (layout "fixed4") the pairs sit
    in (N, 4) arrays padded with zero weights; otherwise (layout "csr") in CSR rows.

    weights: (N, J) dense ndarray or scipy.sparse, or Influences.
    """

    def __init__(self, weights) -> None:
        if isinstance(weights, Influences) and weights.joints.shape[1] <= FIXED_WIDTH:
            self._fixed_from_influences(weights)
            return
        if isinstance(weights, Influences) and self._compact_from_influences(weights):
            return
        if isinstance(weights, Influences):
            indptr, indices, data, shape = _influence_parts(weights)
        else:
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

    def _fixed_from_influences(self, influences: Influences) -> None:
        """Up to 4 influences per vertex are already the fixed layout: one kernel pass
        checks them and lays them out (no CSR detour)."""
        joints = np.asarray(influences.joints)
        weights = np.asarray(influences.weights)
        if joints.shape != weights.shape or joints.ndim != 2:
            raise ValueError(f"influence joints {joints.shape} and weights {weights.shape} differ")
        count = len(joints)
        self.shape = influences.shape
        self.layout = "fixed4"
        self.indptr = None
        self.table_offsets = np.empty((count, FIXED_WIDTH), dtype=np.uint32)
        self.weights = np.empty((count, FIXED_WIDTH), dtype=np.float32)
        self.row_sums = np.empty(count)
        problem, _, self.nnz, self.max_influences = native.bind_fixed4(
            influences.num_joints, joints, weights, self.table_offsets, self.weights, self.row_sums
        )
        if problem is not None:
            raise ValueError(_PROBLEMS[problem].format(last=influences.num_joints - 1))
        for array in (self.table_offsets, self.weights):
            array.flags.writeable = False

    def _compact_from_influences(self, influences: Influences) -> bool:
        """Several sets (more than 4 columns) of sound integer joints and float weights:
        one pass checks and counts them, a second lays them out, bit for bit as the
        general path would. False, having set nothing, for the general path to report
        what is wrong (in its order) or to take other types."""
        joints = np.asarray(influences.joints)
        weights = np.asarray(influences.weights)
        if joints.shape != weights.shape or joints.ndim != 2:
            raise ValueError(f"influence joints {joints.shape} and weights {weights.shape} differ")
        if joints.dtype.kind not in "iu" or weights.dtype.kind != "f":
            return False
        count, num_joints = len(joints), influences.num_joints
        indptr = np.empty(count + 1, dtype=np.int64)
        problem, nnz, most = native.bind_counts(num_joints, joints, weights, indptr)
        if problem is not None:
            return False
        fixed = most <= FIXED_WIDTH
        shape = (count, FIXED_WIDTH) if fixed else (nnz,)
        self.shape, self.nnz, self.max_influences = influences.shape, nnz, most
        self.layout, self.indptr = ("fixed4", None) if fixed else ("csr", indptr)
        self.table_offsets = np.empty(shape, dtype=np.uint32)
        self.weights = np.empty(shape, dtype=np.float32)
        self.row_sums = np.empty(count)
        native.bind_compact(
            num_joints,
            fixed,
            joints,
            weights,
            indptr,
            self.table_offsets,
            self.weights,
            self.row_sums,
        )
        for array in (self.table_offsets, self.weights, self.indptr):
            if array is not None:
                array.flags.writeable = False
        return True

    def to_csr(self):
        """The (N, J) weights as a scipy.sparse.csr_array (float64 of the float32 weights
        bound): repeated joints summed, padding dropped."""
        width = self.table_offsets.shape[1] if self.layout == "fixed4" else None
        if width is not None:
            joints = (self.table_offsets // TABLE_STRIDE).astype(np.int64)
            return Influences(joints, self.weights, self.shape[1]).to_csr()
        import scipy.sparse

        matrix = scipy.sparse.csr_array(
            (
                self.weights.astype(np.float64),
                (self.table_offsets // TABLE_STRIDE).astype(np.int64),
                self.indptr.copy(),  # scipy sorts in place; ours is read-only
            ),
            shape=self.shape,
        )
        matrix.sum_duplicates()
        matrix.eliminate_zeros()
        return matrix

    def with_rows(self, weights, rows: np.ndarray) -> SkinWeights:
        """This layout with the (K,) sorted unique ``rows`` rebound from the (N, J)
        ``weights`` (dense, scipy.sparse or Influences), whose other rows must equal
        this layout's: only the K rows are checked and converted to float32, the rest
        are copied as bound (an array the K rows leave as it was is shared: they are
        read-only). The layout is the one a full bind of ``weights`` picks."""
        rows = np.asarray(rows, dtype=np.int64)
        part = SkinWeights(rows_of(weights, rows))
        counts = self.row_counts()
        old_counts = counts[rows]
        counts[rows] = part.row_counts()
        most = int(counts.max()) if len(counts) else 0
        if (most <= FIXED_WIDTH) != (self.layout == "fixed4"):
            return SkinWeights(weights)  # the layout changes: bind afresh
        spliced = copy.copy(self)
        spliced.nnz, spliced.max_influences = int(counts.sum()), most
        spliced.row_sums = self.row_sums.copy()
        spliced.row_sums[rows] = part.row_sums
        # The arrays are read-only: what the new rows leave as it was is shared.
        if self.layout == "fixed4":
            if not np.array_equal(self.table_offsets[rows], part.table_offsets):
                spliced.table_offsets = _replaced(self.table_offsets, rows, part.table_offsets)
            spliced.weights = _replaced(self.weights, rows, part.weights)
            return spliced
        if part.layout == "fixed4":  # the K rows' entries, in CSR order
            used = part.weights != 0
            part_offsets, part_weights = part.table_offsets[used], part.weights[used]
        else:
            part_offsets, part_weights = part.table_offsets, part.weights
        if np.array_equal(counts[rows], old_counts):  # each row keeps its entries' places
            positions = _positions(self.indptr, rows, old_counts)
            if not np.array_equal(self.table_offsets[positions], part_offsets):
                spliced.table_offsets = _replaced(self.table_offsets, positions, part_offsets)
            spliced.weights = _replaced(self.weights, positions, part_weights)
            return spliced
        spliced.indptr = np.empty(len(counts) + 1, dtype=np.int64)
        spliced.indptr[0] = 0
        np.cumsum(counts, out=spliced.indptr[1:])
        parts = {"table_offsets": part_offsets, "weights": part_weights}
        for name, array in spliced_entries(self, spliced.indptr, rows, parts).items():
            array.flags.writeable = False
            setattr(spliced, name, array)
        spliced.indptr.flags.writeable = False
        return spliced

    def row_counts(self) -> np.ndarray:
        """(N,) int64: each row's number of influences (non-zero weights)."""
        if self.layout == "fixed4":
            return np.count_nonzero(self.weights, axis=1).astype(np.int64)
        return np.diff(self.indptr)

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


def rows_of(weights, rows: np.ndarray):
    """The (K, J) weights of ``rows`` of (N, J) dense, scipy.sparse or Influences weights."""
    if isinstance(weights, Influences):
        return Influences(
            np.asarray(weights.joints)[rows], np.asarray(weights.weights)[rows], weights.num_joints
        )
    if issparse(weights):
        import scipy.sparse

        return scipy.sparse.csr_array(weights)[rows]
    return np.asarray(weights)[rows]


def _positions(indptr: np.ndarray, rows: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """The storage positions of the entries of (K,) ``rows`` holding (K,) ``counts``
    entries each, row after row: (sum counts,) int64."""
    starts = np.cumsum(counts) - counts
    return np.arange(int(counts.sum()), dtype=np.int64) + np.repeat(indptr[rows] - starts, counts)


def _replaced(array: np.ndarray, rows: np.ndarray, values: np.ndarray) -> np.ndarray:
    """A read-only copy of ``array`` with ``rows`` set to ``values``."""
    result = array.copy()
    result[rows] = values
    result.flags.writeable = False
    return result


def _influence_parts(influences: Influences):
    """CSR parts (indptr, indices, data, shape) of influence lists, zeros dropped and
    repeated joints kept (the kernels add them up)."""
    joints = np.asarray(influences.joints)
    weights = np.asarray(influences.weights, dtype=np.float64)
    if joints.shape != weights.shape or joints.ndim != 2:
        raise ValueError(f"influence joints {joints.shape} and weights {weights.shape} differ")
    used = weights != 0
    if np.any(used & ((joints < 0) | (joints >= influences.num_joints))):
        raise ValueError(f"influence joints must lie in 0..{influences.num_joints - 1}")
    counts = used.sum(axis=1)
    indptr = np.concatenate([[0], np.cumsum(counts)])
    return indptr, joints[used].astype(np.int64), weights[used], influences.shape
