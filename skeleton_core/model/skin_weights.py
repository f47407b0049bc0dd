"""Skin weights laid out for the kernels: one (table offset, weight) pair per influence."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import native
from ..sparse import csr_parts

# Rigs with at most this many influences per vertex (the glTF / game-engine
# convention) get the padded fixed-width layout and its faster kernel.
FIXED_WIDTH = 4

# The kernels' table holds each skinning matrix transposed, 16 doubles per joint.
TABLE_STRIDE = 16

# native.bind_fixed4's problems, as SkinWeights reports them.
_PROBLEMS = {
    "weight": "weights must be finite and non-negative",
    "float32": "weights must lie within float32 range (|w| < 3.4e38)",
    "joint": "influence joints must lie in 0..{last}",
}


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
