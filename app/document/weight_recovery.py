"""The weights' crash-recovery file: the (N, J) weights as CSR arrays in a numpy .npz.

Written with ``numpy.savez`` (atomically) and read back with ``allow_pickle=False``.
A recovery file is read on the next start, so whatever it holds is checked before
use, sizes first (from the archive's directory, before anything is allocated): a
corrupt or hostile file is refused and the rig keeps its weights.
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from skeleton_core.io.files import atomic_write_bytes
from skeleton_core.sparse import csr_parts

if TYPE_CHECKING:
    import scipy.sparse

WEIGHTS_SUFFIX = "weights.npz"
KEYS = ("indptr", "indices", "data", "shape")
HEADER_BYTES = 4096  # room for an .npy header, beyond its array's bytes
FLOAT32_MAX = float(np.finfo(np.float32).max)


class BadRecoveryFile(ValueError):
    """The file is not weights this rig can take (why, in the message)."""


def write_weights(path: str | Path, weights) -> None:
    """Save (N, J) weights (dense or scipy.sparse) as int64 indptr, int64 indices,
    float64 data and the shape."""
    indptr, indices, data, shape = csr_parts(weights)
    buffer = io.BytesIO()
    np.savez(
        buffer,
        indptr=indptr.astype(np.int64),
        indices=indices.astype(np.int64),
        data=data.astype(np.float64),
        shape=np.array(shape, dtype=np.int64),
    )
    atomic_write_bytes(path, buffer.getvalue())


def read_weights(path: str | Path, shape: tuple[int, int]) -> scipy.sparse.csr_array:
    """The weights saved at ``path`` for a rig of ``shape`` (vertices, joints), as a
    csr_array. BadRecoveryFile unless every array is as ``write_weights`` makes them:
    shapes and dtypes, finite non-negative float32-range weights, indptr running from
    0 to nnz without decreasing, column indices in range and increasing within a row."""
    num_vertices, num_joints = shape
    try:
        _check_sizes(path, num_vertices, num_joints)
        with np.load(path, allow_pickle=False) as archive:
            if sorted(archive.files) != sorted(KEYS):
                raise BadRecoveryFile(f"arrays {sorted(archive.files)}, not {sorted(KEYS)}")
            arrays = {key: archive[key] for key in KEYS}
    except (OSError, EOFError, zipfile.BadZipFile, ValueError) as error:
        if isinstance(error, BadRecoveryFile):
            raise
        raise BadRecoveryFile(f"unreadable: {error}") from None
    return _checked_matrix(arrays, num_vertices, num_joints)


def _check_sizes(path: str | Path, num_vertices: int, num_joints: int) -> None:
    """Refuse members larger than the largest arrays a rig of this size needs."""
    most_entries = num_vertices * num_joints
    limits = {
        "indptr.npy": 8 * (num_vertices + 1),
        "indices.npy": 8 * most_entries,
        "data.npy": 8 * most_entries,
        "shape.npy": 8 * 2,
    }
    with zipfile.ZipFile(path) as archive:
        for info in archive.infolist():
            limit = limits.get(info.filename)
            if limit is None:
                raise BadRecoveryFile(f"unexpected member {info.filename!r}")
            if info.file_size > limit + HEADER_BYTES:
                raise BadRecoveryFile(f"{info.filename} is larger than this rig's weights")


def _checked_matrix(arrays: dict, num_vertices: int, num_joints: int) -> scipy.sparse.csr_array:
    indptr, indices, data, stored = (arrays[key] for key in KEYS)
    if stored.dtype.kind not in "iu" or stored.shape != (2,):
        raise BadRecoveryFile("shape must be two integers")
    if tuple(int(n) for n in stored) != (num_vertices, num_joints):
        raise BadRecoveryFile(
            f"weights for {tuple(stored.tolist())}, the rig is {(num_vertices, num_joints)}"
        )
    for name, array in (("indptr", indptr), ("indices", indices)):
        if array.dtype.kind not in "iu" or array.ndim != 1:
            raise BadRecoveryFile(f"{name} must be a 1-d integer array")
    if data.dtype.kind != "f" or data.ndim != 1:
        raise BadRecoveryFile("data must be a 1-d float array")
    nnz = len(data)
    if len(indptr) != num_vertices + 1 or len(indices) != nnz:
        raise BadRecoveryFile("indptr, indices and data do not fit together")
    if indptr[0] != 0 or indptr[-1] != nnz or np.any(np.diff(indptr) < 0):
        raise BadRecoveryFile("indptr must run from 0 to nnz without decreasing")
    if nnz and (indices.min() < 0 or indices.max() >= num_joints):
        raise BadRecoveryFile(f"joint indices must lie in 0..{num_joints - 1}")
    row_starts = np.zeros(nnz, dtype=bool)
    row_starts[indptr[:-1][indptr[:-1] < nnz]] = True
    if np.any((np.diff(indices.astype(np.int64)) <= 0) & ~row_starts[1:]):
        raise BadRecoveryFile("joint indices must increase within each row")
    if not np.all(np.isfinite(data)) or np.any(data < 0) or np.any(data > FLOAT32_MAX):
        raise BadRecoveryFile("weights must be finite, non-negative and within float32 range")
    import scipy.sparse

    return scipy.sparse.csr_array(
        (data.astype(np.float64), indices.astype(np.int64), indptr.astype(np.int64)),
        shape=(num_vertices, num_joints),
    )
