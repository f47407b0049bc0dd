"""Repairs of (N, J) skin weights, Blender's weight tools as pure functions.

Each takes the weights (dense ndarray, scipy.sparse, or a Rig's), optionally a vertex
selection ``vertices`` ((K,) indices or an (N,) bool mask; only those rows change), and
returns a ``RepairResult``: the new weights, the vertices whose rows changed and a
one-line report. Nothing is modified in place, so an undo keeps the previous weights.

- ``normalize``: each selected row is divided by its sum. A row with no weight stays
  empty: there is nothing to scale, and inventing a joint would be a guess.
- ``clean(epsilon)``: weights below epsilon times their row's sum (below epsilon once the
  row is normalised) are dropped, then the selected rows are normalised: so no weight
  left is below epsilon, even in a row that summed to more than 1. A row whose weights
  all lie below that keeps its largest one (as Blender's Clean with "Keep Single"), so
  no vertex is left unweighted.
- ``limit_total(k)``: each selected row keeps its k largest weights (among equals, the
  lower joint index), then the selected rows are normalised.
- ``smooth(iterations)``: uniform Laplacian smoothing over the mesh's edges, then the
  selected rows are normalised; see ``smooth``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse

from ..model.rig import Rig
from ..model.skin_weights import row_divisors
from ._common import as_csr, entry_rows, number, plural, selection_mask, span
from .adjacency import MeshAdjacency, mesh_adjacency

# Smoothing's step: w <- w + SMOOTH_FACTOR (mean of the neighbours' w - w). 0.5 moves
# each weight half way to its neighbours' mean per iteration: smooth without
# overshooting (any factor in (0, 1] is stable for the uniform Laplacian).
SMOOTH_FACTOR = 0.5


@dataclass(frozen=True, eq=False)
class RepairResult:
    """What a repair made.

    weights: (N, J) scipy.sparse.csr_array float64, canonical (columns sorted, no
             explicit zeros), new (sharing nothing with the input).
    changed: (K,) int64, sorted, read-only: the vertices whose row differs from the
             input's in any bit.
    title:   the repair and its parameters, e.g. "Limit total 4" (an undo command's name).
    report:  one line, e.g. "Limit total 4: 6,211 vertices lost 1–9 influences; largest
             removed weight 0.083".
    """

    weights: scipy.sparse.csr_array
    changed: np.ndarray
    title: str
    report: str


def normalize(weights, vertices=None) -> RepairResult:
    """Rows sum to 1: each selected row w_i <- w_i / sum(w_i); empty rows stay empty."""
    before = as_csr(weights)
    selected = selection_mask(vertices, before.shape[0])
    rows = entry_rows(before)
    sums = np.bincount(rows, weights=before.data, minlength=before.shape[0])
    after = _normalized(before.copy(), rows, selected)
    changed = _changed_rows(after - before)
    title = "Normalize"
    if len(changed) == 0:
        return _result(after, changed, title, "every selected weight row already sums to 1")
    empty = int(np.count_nonzero(selected & (sums == 0)))
    off = float(np.abs(sums[changed] - 1.0).max())
    report = f"rescaled {plural(len(changed), 'row')}, whose sums were off 1 by up to {number(off)}"
    if empty:
        stay = "stays" if empty == 1 else "stay"
        report += f"; {plural(empty, 'vertex', 'vertices')} with no weight {stay} empty"
    return _result(after, changed, title, report)


def clean(weights, epsilon: float = 1e-3, vertices=None) -> RepairResult:
    """Drop the selected rows' weights w_ij < epsilon * sum_j w_ij (a row keeps its
    largest if all are), then normalise the selected rows."""
    if not epsilon >= 0:
        raise ValueError(f"epsilon must be >= 0, not {epsilon}")
    before = as_csr(weights)
    selected = selection_mask(vertices, before.shape[0])
    rows = entry_rows(before)
    sums = np.bincount(rows, weights=before.data, minlength=before.shape[0])
    small = selected[rows] & (before.data < epsilon * sums[rows])
    # Rows where every weight is small keep their largest (the first of equals).
    kept = np.bincount(rows[~small], minlength=before.shape[0])
    all_small = np.flatnonzero((kept == 0) & (np.diff(before.indptr) > 0) & selected)
    if len(all_small):
        keep = before.indptr[all_small] + _row_argmax(before, all_small)
        small[keep] = False
    removed = before.data[small]
    after = _normalized(_without(before, small), None, selected)
    changed = _changed_rows(after - before)
    title = f"Clean {number(epsilon)}"
    if not small.any():
        report = f"no selected weight below {number(epsilon)}"
        if len(changed):
            report += f"; normalised {plural(len(changed), 'row')}"
        return _result(after, changed, title, report)
    losers = np.flatnonzero(np.bincount(rows[small], minlength=before.shape[0]))
    report = (
        f"removed {plural(len(removed), 'weight')} from "
        f"{plural(len(losers), 'vertex', 'vertices')}; largest removed weight "
        f"{number(removed.max())}"
    )
    if len(all_small):
        its = "its" if len(all_small) == 1 else "their"
        report += (
            f"; {plural(len(all_small), 'vertex', 'vertices')} with every weight below "
            f"{number(epsilon)} kept only {its} largest"
        )
    return _result(after, changed, title, report)


def limit_total(weights, k: int = 4, vertices=None) -> RepairResult:
    """Keep each selected row's ``k`` largest weights (ties: the lower joint), then
    normalise the selected rows."""
    if int(k) != k or k < 1:
        raise ValueError(f"the influence limit must be a whole number >= 1, not {k}")
    k = int(k)
    before = as_csr(weights)
    selected = selection_mask(vertices, before.shape[0])
    counts = np.diff(before.indptr)
    over = np.flatnonzero(selected & (counts > k))
    drop = np.zeros(before.nnz, dtype=bool)
    if len(over):
        # The over-full rows side by side, padded with -inf: a stable sort of the
        # negated weights ranks each row's entries, equals in joint order.
        width = int(counts[over].max())
        slot = np.arange(width)
        present = slot[None, :] < counts[over][:, None]
        positions = before.indptr[over][:, None] + slot[None, :]
        padded = np.where(present, before.data[np.where(present, positions, 0)], -np.inf)
        ranked = np.argsort(-padded, axis=1, kind="stable")
        dropped_slots = ranked[:, k:]
        dropped = np.take_along_axis(present, dropped_slots, axis=1)
        drop[np.take_along_axis(positions, dropped_slots, axis=1)[dropped]] = True
    removed = before.data[drop]
    after = _normalized(_without(before, drop), None, selected)
    changed = _changed_rows(after - before)
    title = f"Limit total {k}"
    if len(over) == 0:
        report = f"no selected vertex has more than {k} influences"
        if len(changed):
            report += f"; normalised {plural(len(changed), 'row')}"
        return _result(after, changed, title, report)
    lost = counts[over] - k
    report = (
        f"{plural(len(over), 'vertex', 'vertices')} lost {span(lost.min(), lost.max())} "
        f"influence{'' if lost.max() == 1 else 's'}; largest removed weight "
        f"{number(removed.max())}"
    )
    return _result(after, changed, title, report)


def smooth(
    weights,
    adjacency: MeshAdjacency | Rig,
    iterations: int = 1,
    joint: int | None = None,
    vertices=None,
    factor: float = SMOOTH_FACTOR,
) -> RepairResult:
    """Uniform Laplacian smoothing of the weights over the mesh's edges, then normalise.

    One iteration updates every selected vertex i that has neighbours N(i) at once
    (Jacobi), from the previous iteration's weights:

        w_ij <- w_ij + factor * (mean over n in N(i) of w_nj - w_ij)

    for every joint j, or only for ``joint``: then the other joints' weights stay as they
    were until the row is normalised. Unselected vertices keep their weights but count as
    neighbours (the selection's border holds still), and a vertex with no neighbours
    keeps its weights. After ``iterations`` steps the selected rows are normalised (a
    row of zeros stays empty). Weights spread by one ring of neighbours per iteration.

    adjacency: a MeshAdjacency, or a Rig whose mesh's adjacency is used (``mesh_adjacency``:
               a seam's coincident copies count as neighbours, so smoothing closes it).
    factor:    the step λ in (0, 1]; 1 replaces each weight by its neighbours' mean.
    """
    before = as_csr(weights)
    adjacency = _smoothing_adjacency(adjacency, before.shape, iterations, joint, factor)
    selected = selection_mask(vertices, before.shape[0])
    step = _smoothing_step(adjacency, selected & (adjacency.degree > 0), factor)
    if joint is None:
        smoothed = before
        for _ in range(int(iterations)):
            smoothed = scipy.sparse.csr_array(step @ smoothed)
    else:
        column = before[:, [joint]].toarray().ravel()
        for _ in range(int(iterations)):
            column = step @ column
        smoothed = _with_column(before, joint, column)
    smoothed.eliminate_zeros()
    smoothed.sort_indices()
    after = _normalized(smoothed, None, selected)
    difference = after - before
    changed = _changed_rows(difference)
    which = "all joints" if joint is None else f"joint {joint}"
    title = f"Smooth {which} × {int(iterations)}"
    if len(changed) == 0:
        return _result(after, changed, title, "nothing changed")
    report = (
        f"{plural(len(changed), 'vertex', 'vertices')} changed; largest weight change "
        f"{number(np.abs(difference.data).max())}"
    )
    return _result(after, changed, title, report)


# --- helpers --------------------------------------------------------------------


def _result(weights, changed, title: str, report: str) -> RepairResult:
    changed = np.asarray(changed, dtype=np.int64)
    changed.flags.writeable = False
    return RepairResult(weights, changed, title, f"{title}: {report}")


def _normalized(matrix, rows, selected: np.ndarray) -> scipy.sparse.csr_array:
    """``matrix`` (canonical CSR, not shared) with its selected rows divided by their sums,
    in place; empty rows stay empty. ``rows``: its entries' rows, if at hand."""
    if rows is None:
        rows = entry_rows(matrix)
    sums = np.bincount(rows, weights=matrix.data, minlength=matrix.shape[0])
    matrix.data /= row_divisors(sums, selected)[rows]
    return matrix


def _without(matrix, drop: np.ndarray) -> scipy.sparse.csr_array:
    """A new canonical CSR matrix without the (nnz,) bool ``drop`` entries."""
    kept = np.concatenate([[0], np.cumsum(~drop)])[matrix.indptr]
    return scipy.sparse.csr_array(
        (matrix.data[~drop], matrix.indices[~drop], kept), shape=matrix.shape
    )


def _row_argmax(matrix, rows: np.ndarray) -> np.ndarray:
    """Position within each of the (K,) non-empty ``rows`` of its largest entry (the
    first of equals): (K,) int64."""
    counts = np.diff(matrix.indptr)[rows]
    width = int(counts.max())
    slot = np.arange(width)
    present = slot[None, :] < counts[:, None]
    positions = np.where(present, matrix.indptr[rows][:, None] + slot[None, :], 0)
    return np.argmax(np.where(present, matrix.data[positions], -np.inf), axis=1)


def _changed_rows(difference) -> np.ndarray:
    """The rows whose entries (joints or bits of weights) differ, from the sparse
    ``after - before``: (K,) int64 sorted.

    For finite floats x - y == 0 exactly when x == y, and a sparse difference stores no
    zeros: the rows of the difference holding anything are the changed ones."""
    return np.flatnonzero(np.diff(difference.indptr)).astype(np.int64)


def _smoothing_adjacency(adjacency, shape, iterations, joint, factor) -> MeshAdjacency:
    """``smooth``'s arguments checked (ValueError says which is wrong) for (N, J)
    weights of ``shape``; the MeshAdjacency (a Rig's mesh's, if a Rig is given)."""
    if int(iterations) != iterations or iterations < 1:
        raise ValueError(f"iterations must be a whole number >= 1, not {iterations}")
    if not 0 < factor <= 1:
        raise ValueError(f"the smoothing factor must lie in (0, 1], not {factor}")
    if isinstance(adjacency, Rig):
        adjacency = mesh_adjacency(adjacency.mesh)
    if adjacency.num_vertices != shape[0]:
        raise ValueError(f"the mesh has {adjacency.num_vertices} vertices, the weights {shape[0]}")
    if joint is not None and not 0 <= joint < shape[1]:
        raise ValueError(f"joint {joint} outside 0..{shape[1] - 1}")
    return adjacency


def _smoothing_step(adjacency: MeshAdjacency, moving: np.ndarray, factor: float):
    """The (N, N) CSR operator S of one smoothing iteration, w <- S w: for a moving vertex
    i, S_ii = 1 - factor and S_in = factor / deg(i) per neighbour n; other rows are the
    identity's. Built in place: each row its diagonal, then its neighbours."""
    num_vertices = adjacency.num_vertices
    degree = np.where(moving, adjacency.degree, 0)
    indptr = np.concatenate([[0], np.cumsum(degree + 1)])
    indices = np.empty(indptr[-1], dtype=np.int64)
    data = np.empty(indptr[-1])
    diagonal = np.zeros(indptr[-1], dtype=bool)
    diagonal[indptr[:-1]] = True
    indices[diagonal] = np.arange(num_vertices)
    data[diagonal] = np.where(moving, 1.0 - factor, 1.0)
    moves = np.repeat(moving, adjacency.degree)  # over the adjacency's neighbour lists
    indices[~diagonal] = adjacency.neighbours[moves]
    data[~diagonal] = np.repeat(factor / np.maximum(degree[moving], 1), degree[moving])
    return scipy.sparse.csr_array((data, indices, indptr), shape=(num_vertices, num_vertices))


def _with_column(matrix, joint: int, column: np.ndarray) -> scipy.sparse.csr_array:
    """``matrix`` with column ``joint`` replaced by the (N,) dense ``column``."""
    others = matrix.indices != joint
    rows = entry_rows(matrix)
    new_rows = np.flatnonzero(column)
    return scipy.sparse.csr_array(
        (
            np.concatenate([matrix.data[others], column[new_rows]]),
            (
                np.concatenate([rows[others], new_rows]),
                np.concatenate([matrix.indices[others], np.full(len(new_rows), joint)]),
            ),
        ),
        shape=matrix.shape,
    )
