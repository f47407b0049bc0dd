"""What the weight tools share: one canonical CSR form of (N, J) weights, vertex
selections, and the numbers their messages print."""

from __future__ import annotations

import numpy as np
import scipy.sparse

from ..sparse import csr_parts


def as_csr(weights) -> scipy.sparse.csr_array:
    """(N, J) weights (dense ndarray, any scipy.sparse, a Rig, Influences or
    EditedWeights) as a fresh float64 csr_array: columns sorted within each row, no
    explicit zeros, nothing shared with the input."""
    from ..model.edited_weights import EditedWeights
    from ..model.rig import Rig
    from ..model.skin_weights import Influences

    if isinstance(weights, Rig):
        weights = weights.weights
    if isinstance(weights, Influences):
        return weights.to_csr()
    if isinstance(weights, EditedWeights):
        weights = weights.to_csr()  # copied below
    indptr, indices, data, shape = csr_parts(weights)
    return scipy.sparse.csr_array((data, indices, indptr), shape=shape)


def entry_rows(matrix: scipy.sparse.csr_array) -> np.ndarray:
    """The row of every stored entry of a CSR matrix, (nnz,) int64, in storage order."""
    return np.repeat(np.arange(matrix.shape[0], dtype=np.int64), np.diff(matrix.indptr))


def selection_mask(vertices, num_vertices: int) -> np.ndarray:
    """(N,) bool of a vertex selection: None (every vertex), (K,) vertex indices, or an
    (N,) bool mask. ValueError for indices outside 0..N-1 or a mask of another length."""
    if vertices is None:
        return np.ones(num_vertices, dtype=bool)
    vertices = np.asarray(vertices)
    if vertices.dtype == bool:
        if vertices.shape != (num_vertices,):
            raise ValueError(
                f"a vertex mask must have shape ({num_vertices},), got {vertices.shape}"
            )
        return vertices.copy()
    if vertices.size and vertices.dtype.kind not in "iu":
        raise ValueError("vertices must be integer indices or a bool mask")
    vertices = vertices.astype(np.int64).ravel()
    if len(vertices) and (vertices.min() < 0 or vertices.max() >= num_vertices):
        raise ValueError(f"vertex indices must lie in 0..{num_vertices - 1}")
    mask = np.zeros(num_vertices, dtype=bool)
    mask[vertices] = True
    return mask


def vertex_array(mask_or_indices: np.ndarray) -> np.ndarray:
    """Sorted unique (K,) int64 vertex indices, read-only, from a bool mask or indices."""
    array = np.asarray(mask_or_indices)
    if array.dtype == bool:
        indices = np.flatnonzero(array).astype(np.int64)
    else:
        indices = array.astype(np.int64).ravel()  # a copy
        if len(indices) > 1 and not np.all(indices[1:] > indices[:-1]):
            indices.sort()
            indices = indices[np.concatenate([[True], indices[1:] != indices[:-1]])]
    indices.flags.writeable = False
    return indices


def count(value: int) -> str:
    """An integer with thousands separators: 1,204."""
    return f"{int(value):,}"


def plural(value: int, word: str, words: str | None = None) -> str:
    """ "1 vertex", "1,204 vertices"."""
    return f"{count(value)} {word if value == 1 else words or word + 's'}"


def number(value: float) -> str:
    """A weight or distance in messages: two significant digits (0.083, 1.4e-05)."""
    return f"{value:.2g}"


def span(low: float, high: float) -> str:
    """ "3" or "1–9" for a range of counts."""
    return count(low) if low == high else f"{count(low)}–{count(high)}"
