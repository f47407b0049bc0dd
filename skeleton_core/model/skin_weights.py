"""Skin weights laid out for the kernels: one (table offset, weight) pair per influence."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .. import native
from ..sparse import csr_parts, issparse
from .edited_weights import EditedWeights, row_positions, sorted_union, spliced_entries

# Rigs with at most this many influences per vertex (the glTF / game-engine
# convention) get the padded fixed-width layout and its faster kernel.
FIXED_WIDTH = 4

# A layout with rows rebound (``with_rows``) keeps them apart while they are at most this
# share of the rows; past it, it is laid out in full at once.
PATCH_FRACTION = 0.25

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

    weights: (N, J) dense ndarray or scipy.sparse, Influences or EditedWeights.

    ``patch``: None, or for a layout made by ``with_rows`` and not laid out yet, the
    layout it was made from and the rebound rows (see ``with_rows``).
    """

    patch: RowPatch | None = None

    def __init__(self, weights) -> None:
        if isinstance(weights, EditedWeights):
            weights = weights.to_csr()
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
        table_offsets = indices.astype(np.uint32)  # < 16 J: checked by csr_parts
        table_offsets *= np.uint32(TABLE_STRIDE)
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
        ``weights`` (dense, scipy.sparse, Influences or EditedWeights), whose other rows
        must equal this layout's: only the K rows are checked and converted to float32.
        The layout is the one a full bind of ``weights`` picks, bit for bit.

        Work in the K rows only: the layout returned keeps this one and the K rows'
        apart (``patch``; rows rebound again join them) and lays its arrays out in
        full on their first use (the per-row skinning reads the two parts as they
        are), or at once past PATCH_FRACTION of the rows."""
        rows = np.asarray(rows, dtype=np.int64)
        base = self
        if self.patch is not None:  # on the layout this one was made from
            every = sorted_union(self.patch.rows, rows)
            if len(every) <= PATCH_FRACTION * self.shape[0]:
                base, rows = self.patch.base, every
        part = SkinWeights(rows_of(weights, rows))
        if base._layout_changes(rows, part):
            return SkinWeights(weights)  # the layout changes: bind afresh
        patched = PatchedSkinWeights(base, rows, part)
        if len(rows) > PATCH_FRACTION * self.shape[0]:
            patched.lay_out()
        return patched

    def _layout_changes(self, rows: np.ndarray, part: SkinWeights) -> bool:
        """Whether this layout with ``rows`` rebound as ``part`` binds to the other
        layout: a fixed one gets a row of more than FIXED_WIDTH influences, or every row
        of a CSR one with more is among ``rows`` and ``part`` has none."""
        if self.layout == "fixed4":
            return part.max_influences > FIXED_WIDTH
        if part.max_influences > FIXED_WIDTH:
            return False
        wide = self.__dict__.get("_wide_rows")
        if wide is None:  # once per layout
            wide = int(np.count_nonzero(self.row_counts() > FIXED_WIDTH))
            self.__dict__["_wide_rows"] = wide
        return int(np.count_nonzero(self.counts_of(rows) > FIXED_WIDTH)) == wide

    def counts_of(self, rows: np.ndarray) -> np.ndarray:
        """(K,) int64: the number of influences of each of the (K,) ``rows``."""
        if self.layout == "fixed4":
            return np.count_nonzero(self.weights[rows], axis=1).astype(np.int64)
        return self.indptr[rows + 1] - self.indptr[rows]

    def split_rows(self, rows: np.ndarray | None) -> tuple[np.ndarray | None, np.ndarray]:
        """For a layout with a ``patch``: (the (k,) ``rows`` outside the patch's, None
        for every row when ``rows`` is None; the positions among the patch's rows of
        those inside). The skinning kernels read the first from the patch's base, the
        second from its part."""
        patched = self.patch.rows
        if rows is None:
            return None, np.arange(len(patched), dtype=np.int64)
        rows = np.asarray(rows, dtype=np.int64)
        if np.array_equal(rows, patched):  # the rows just rebound (re-skinning them)
            return rows[:0], np.arange(len(patched), dtype=np.int64)
        at = np.minimum(np.searchsorted(patched, rows), max(len(patched) - 1, 0))
        inside = patched[at] == rows if len(patched) else np.zeros(len(rows), dtype=bool)
        return rows[~inside], at[inside]

    def row_counts(self) -> np.ndarray:
        """(N,) int64: each row's number of influences (non-zero weights)."""
        if self.patch is not None:
            counts = self.patch.base.row_counts().copy()
            counts[self.patch.rows] = self.patch.part.row_counts()
            return counts
        if self.layout == "fixed4":
            return np.count_nonzero(self.weights, axis=1).astype(np.int64)
        return np.diff(self.indptr)

    def rows_using(self, joints: np.ndarray) -> np.ndarray:
        """(N,) bool: the vertices with non-zero weight on any of the (J,) bool ``joints``."""
        if self.patch is not None:
            used = self.patch.base.rows_using(joints).copy()
            used[self.patch.rows] = self.patch.part.rows_using(joints)
            return used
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


class RowPatch(NamedTuple):
    """Rows rebound apart from a layout: ``base`` the layout they were rebound in (laid
    out), ``rows`` (K,) increasing int64, ``part`` their own layout (of K rows)."""

    base: SkinWeights
    rows: np.ndarray
    part: SkinWeights


# What a patched layout lays out on first use.
_LAID_OUT = ("table_offsets", "weights", "indptr", "row_sums", "max_influences")


class PatchedSkinWeights(SkinWeights):
    """``SkinWeights.with_rows``'s layout: ``base`` with ``rows`` rebound as ``part``
    (``patch``). Its shape, layout and nnz are known at once; its arrays, row sums and
    largest row are laid out on first use, as a full bind would lay them out, and the
    patch let go (``lay_out``)."""

    def __init__(self, base: SkinWeights, rows: np.ndarray, part: SkinWeights) -> None:
        # No SkinWeights.__init__: nothing is bound here but the part.
        self.shape, self.layout = base.shape, base.layout
        self.nnz = base.nnz - int(base.counts_of(rows).sum()) + part.nnz
        self.patch = RowPatch(base, rows, part)

    def __getattr__(self, name: str):
        # Called only for attributes not set yet: those laid out on first use.
        patch = self.__dict__.get("patch")
        if patch is None or name not in _LAID_OUT:
            raise AttributeError(name)
        if name == "row_sums":  # a copy of the base's, O(N), without the arrays
            self.row_sums = patch.base.row_sums.copy()
            self.row_sums[patch.rows] = patch.part.row_sums
        elif name == "max_influences":
            counts = self.row_counts()
            self.max_influences = int(counts.max()) if len(counts) else 0
        else:
            self.lay_out()
        return self.__dict__[name]

    def lay_out(self) -> None:
        """Lay the arrays out in full and let the patch go. What the rebound rows leave
        as it was is the base's own read-only array, shared."""
        patch = self.__dict__.get("patch")
        if patch is None:
            return
        base, rows, part = patch
        for name in ("row_sums", "max_influences"):  # from the patch, while it holds
            getattr(self, name)
        self.indptr = base.indptr
        if self.layout == "fixed4":
            self.table_offsets = base.table_offsets
            if not np.array_equal(base.table_offsets[rows], part.table_offsets):
                self.table_offsets = _replaced(base.table_offsets, rows, part.table_offsets)
            self.weights = _replaced(base.weights, rows, part.weights)
        else:
            self._lay_out_csr(base, rows, part)
        self.patch = None

    def _lay_out_csr(self, base: SkinWeights, rows: np.ndarray, part: SkinWeights) -> None:
        if part.layout == "fixed4":  # the K rows' entries, in CSR order
            used = part.weights != 0
            part_offsets, part_weights = part.table_offsets[used], part.weights[used]
        else:
            part_offsets, part_weights = part.table_offsets, part.weights
        old_counts, counts = base.counts_of(rows), part.row_counts()
        if np.array_equal(counts, old_counts):  # each row keeps its entries' places
            positions = row_positions(base.indptr, rows, old_counts)
            self.table_offsets = base.table_offsets
            if not np.array_equal(base.table_offsets[positions], part_offsets):
                self.table_offsets = _replaced(base.table_offsets, positions, part_offsets)
            self.weights = _replaced(base.weights, positions, part_weights)
            return
        row_counts = base.row_counts()
        row_counts[rows] = counts
        self.indptr = np.empty(len(row_counts) + 1, dtype=np.int64)
        self.indptr[0] = 0
        np.cumsum(row_counts, out=self.indptr[1:])
        parts = {"table_offsets": part_offsets, "weights": part_weights}
        for name, array in spliced_entries(base, self.indptr, rows, parts).items():
            array.flags.writeable = False
            setattr(self, name, array)
        self.indptr.flags.writeable = False


def rows_of(weights, rows: np.ndarray):
    """The (K, J) weights of ``rows`` of (N, J) dense, scipy.sparse, Influences or
    EditedWeights weights."""
    if isinstance(weights, EditedWeights):
        return weights.rows_of(rows)
    if isinstance(weights, Influences):
        return Influences(
            np.asarray(weights.joints)[rows], np.asarray(weights.weights)[rows], weights.num_joints
        )
    if issparse(weights):
        import scipy.sparse

        return scipy.sparse.csr_array(weights)[rows]
    return np.asarray(weights)[rows]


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
