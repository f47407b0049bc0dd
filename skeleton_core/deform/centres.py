"""The optimized centres of rotation of Le and Hodgins, "Real-time Skeletal Skinning with
Optimized Centers of Rotation", ACM TOG 35(4), 2016: each vertex's centre, and its cache.

p*_i = sum_t s(w_i, w_t) a_t c_t / sum_t s(w_i, w_t) a_t over the triangles t (centroid
c_t, area a_t, weights w_t the mean of its corners'), with the paper's similarity
s(w_p, w_v) = sum_{j != k} w_pj w_pk w_vj w_vk exp(-(w_pj w_vk - w_pk w_vj)^2 / sigma^2).

The formula is evaluated exactly, but not as an O(N F J^2) loop: a term is non-zero only
where vertex and triangle both weigh joints j and k, so the sum is taken one unordered
joint pair at a time, each vertex weighing both meeting each triangle weighing both (for
Model1, 2e9 terms instead of 1.2e11), in a compiled parallel kernel. The paper's further
step, subdividing the mesh until neighbouring weights differ by less than 0.1, is not
taken: the sum runs over the rig's own triangles.

A vertex whose sum is zero (one influence, or no triangle) keeps its rest point as its
centre, where skinning with it gives what linear blend skinning gives.
"""

from __future__ import annotations

import hashlib
import io
import os
from pathlib import Path

import numpy as np

from .. import native
from ..errors import Cancelled
from ..io.files import atomic_write_bytes
from ..model.skin_weights import SkinWeights
from .base import CancelCheck, Progress

SIGMA = 0.1  # the paper's width of the similarity's exponential kernel
# The work is cut into about this many kernel calls, between which progress is reported
# and cancellation checked.
STEPS = 200
_CACHE_VERSION = b"rigscope optimized centres of rotation, v2"  # v2: sealed entries


def rotation_centres(
    rest_points: np.ndarray,
    faces: np.ndarray,
    weights: SkinWeights,
    sigma: float = SIGMA,
    progress: Progress | None = None,
    cancelled: CancelCheck | None = None,
) -> np.ndarray:
    """The (N, 3) float64 centres p*_i of the (N, 3) rest points, (F, 3) faces and weights
    (as the kernels hold them, float32). Raises Cancelled when ``cancelled()`` is true
    before a step; ``progress(done, total)`` after each."""
    points = np.asarray(rest_points, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    vertex_weights = weights.to_csr()
    vertex_weights.sort_indices()
    corners = points[faces]
    moments = np.empty((len(faces), 4))
    moments[:, 3] = 0.5 * np.linalg.norm(
        np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1
    )
    moments[:, :3] = moments[:, 3:] * corners.mean(axis=1)

    num_joints = weights.shape[1]
    vertex_pairs = _pair_entries(vertex_weights, num_joints)
    triangle_pairs = _pair_entries(_triangle_weights(faces, vertex_weights), num_joints)
    steps = _steps(vertex_pairs, triangle_pairs)
    sums = np.zeros((len(points), 4))
    for done, (v_slice, t_slice) in enumerate(steps):
        if cancelled is not None and cancelled():
            raise Cancelled("cancelled")
        native.cor_accumulate(
            sigma,
            vertex_pairs.values[v_slice],
            vertex_pairs.rows[v_slice],
            triangle_pairs.values[t_slice],
            triangle_pairs.rows[t_slice],
            moments,
            sums,
        )
        if progress is not None:
            progress(done + 1, len(steps))
    with np.errstate(divide="ignore", invalid="ignore"):
        centres = sums[:, :3] / sums[:, 3:]
    keep = (sums[:, 3] > 0) & np.all(np.isfinite(centres), axis=1)
    return np.where(keep[:, None], centres, points)


class _PairEntries:
    """Each row's unordered joint pairs j < k, sorted by pair: ``codes`` (E,) j J + k,
    ``rows`` (E,) int64, ``values`` (E, 2) float64 (w_rj, w_rk)."""

    def __init__(self, codes: np.ndarray, rows: np.ndarray, values: np.ndarray) -> None:
        order = np.argsort(codes, kind="stable")
        self.codes = codes[order]
        self.rows = np.ascontiguousarray(rows[order])
        self.values = np.ascontiguousarray(values[order])

    def spans(self) -> dict[int, tuple[int, int]]:
        """pair code -> [start, stop) of its entries."""
        codes, starts = np.unique(self.codes, return_index=True)
        stops = np.append(starts[1:], len(self.codes))[: len(starts)]  # none for none
        spans = zip(starts.tolist(), stops.tolist(), strict=True)
        return dict(zip(codes.tolist(), spans, strict=True))


def _pair_entries(matrix, num_joints: int) -> _PairEntries:
    """The pair entries of an (R, J) scipy.sparse CSR matrix with sorted indices."""
    indptr, indices, data = matrix.indptr, matrix.indices, matrix.data
    counts = np.diff(indptr)
    codes, rows, values = [np.zeros(0, np.int64)], [np.zeros(0, np.int64)], [np.zeros((0, 2))]
    for count in np.unique(counts[counts >= 2]).tolist():
        chosen = np.flatnonzero(counts == count)
        at = indptr[chosen][:, None] + np.arange(count)
        first, second = np.triu_indices(count, 1)  # column positions, sorted: j < k
        joints, weights = indices[at].astype(np.int64), data[at]
        codes.append((joints[:, first] * num_joints + joints[:, second]).ravel())
        rows.append(np.repeat(chosen.astype(np.int64), len(first)))
        values.append(np.stack([weights[:, first].ravel(), weights[:, second].ravel()], axis=1))
    return _PairEntries(np.concatenate(codes), np.concatenate(rows), np.concatenate(values))


def _triangle_weights(faces: np.ndarray, vertex_weights):
    """(F, J) CSR: each triangle's mean of its three corners' weight rows."""
    import scipy.sparse

    count = len(faces)
    corners = scipy.sparse.csr_array(
        (np.full(3 * count, 1.0 / 3.0), (np.repeat(np.arange(count), 3), faces.ravel())),
        shape=(count, vertex_weights.shape[0]),
    )
    triangle = scipy.sparse.csr_array(corners @ vertex_weights)
    triangle.sum_duplicates()
    triangle.eliminate_zeros()
    triangle.sort_indices()
    return triangle


def _steps(vertex_pairs: _PairEntries, triangle_pairs: _PairEntries) -> list[tuple[slice, slice]]:
    """(vertex entries, triangle entries) of each kernel call: every joint pair that both
    lists hold, its vertices cut into runs of about 1 / STEPS of the whole work."""
    triangle_spans = triangle_pairs.spans()
    pairs = []
    for code, (v_start, v_stop) in vertex_pairs.spans().items():
        if code in triangle_spans:
            pairs.append(((v_start, v_stop), triangle_spans[code]))
    work = sum((v1 - v0) * (t1 - t0) for (v0, v1), (t0, t1) in pairs)
    share = max(work / STEPS, 1.0)
    steps = []
    for (v_start, v_stop), (t_start, t_stop) in pairs:
        per_step = max(1, int(share / (t_stop - t_start)))
        for start in range(v_start, v_stop, per_step):
            steps.append((slice(start, min(start + per_step, v_stop)), slice(t_start, t_stop)))
    return steps


# --- the cache --------------------------------------------------------------------


def cache_key(
    rest_points: np.ndarray, faces: np.ndarray, weights: SkinWeights, sigma: float = SIGMA
) -> str:
    """A SHA-256 hex digest of everything the centres depend on: the rest points, the
    faces, the weights as the kernels hold them, and sigma."""
    digest = hashlib.sha256(_CACHE_VERSION)
    csr = weights.to_csr()
    parts = (
        np.ascontiguousarray(rest_points, dtype=np.float32),
        np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3),
        np.asarray(csr.indptr, dtype=np.int64),
        np.asarray(csr.indices, dtype=np.int64),
        np.asarray(csr.data, dtype=np.float64),
        np.array([*csr.shape, len(rest_points)], dtype=np.int64),
        np.array([sigma], dtype=np.float64),
    )
    for part in parts:
        digest.update(np.array(part.shape, dtype=np.int64).tobytes())
        digest.update(part.tobytes())
    return digest.hexdigest()


def cache_path(cache_dir: str | os.PathLike, key: str) -> Path:
    return Path(cache_dir) / f"cor-centres-{key}.npy"


def _seal(body: bytes, key: str) -> bytes:
    """The 32-byte SHA-256 of an entry's .npy bytes and its key, stored after them: an
    entry whose bytes changed in any way (a flipped bit too) no longer matches."""
    return hashlib.sha256(body + key.encode("ascii")).digest()


def load_cached(path: Path, count: int, key: str) -> np.ndarray | None:
    """The (count, 3) float64 finite centres stored at ``path`` under ``key``, or None
    when the entry is missing, unreadable, truncated, altered (its seal does not match),
    of another shape or type, or not finite."""
    try:
        data = path.read_bytes()
    except OSError:
        return None
    body, seal = data[:-32], data[-32:]
    if len(data) <= 32 or seal != _seal(body, key):
        return None
    try:
        centres = np.load(io.BytesIO(body), allow_pickle=False)
    except (OSError, ValueError, EOFError):
        return None
    if (
        not isinstance(centres, np.ndarray)
        or centres.dtype != np.float64
        or centres.shape != (count, 3)
        or not np.all(np.isfinite(centres))
    ):
        return None
    return centres


def store(path: Path, centres: np.ndarray, key: str) -> None:
    """Write the centres as .npy bytes and their seal, atomically. A cache that cannot
    be written is only a missed saving: OSError is ignored."""
    buffer = io.BytesIO()
    np.save(buffer, np.ascontiguousarray(centres, dtype=np.float64), allow_pickle=False)
    body = buffer.getvalue()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, body + _seal(body, key))
    except OSError:
        pass


def cached_centres(
    rest_points: np.ndarray,
    faces: np.ndarray,
    weights: SkinWeights,
    *,
    sigma: float = SIGMA,
    progress: Progress | None = None,
    cancelled: CancelCheck | None = None,
    cache_dir: str | os.PathLike | None = None,
) -> tuple[np.ndarray, bool]:
    """(centres (N, 3) float64, whether they came from the cache): read from ``cache_dir``
    when a sound entry is there, else computed (see ``rotation_centres``) and stored."""
    path = None
    if cache_dir is not None:
        key = cache_key(rest_points, faces, weights, sigma)
        path = cache_path(cache_dir, key)
        centres = load_cached(path, len(rest_points), key)
        if centres is not None:
            return centres, True
    centres = rotation_centres(rest_points, faces, weights, sigma, progress, cancelled)
    if path is not None:
        store(path, centres, key)
    return centres, False
