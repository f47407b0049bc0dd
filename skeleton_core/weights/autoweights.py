"""Automatic weights by bone heat (Baran and Popović, "Automatic Rigging and Animation
of 3D Characters", SIGGRAPH 2007: Pinocchio, and Blender's "With Automatic Weights").

Each bone j's weights w_j over the mesh solve

    (−L + H) w_j = H p_j

- L, the cotangent Laplacian with area weighting: (L f)_i = 1 / (2 A_i) Σ_j (cot α_ij +
  cot β_ij) (f_j − f_i), A_i the area of the triangles around vertex i (as Pinocchio
  weighs it; ``cotangent_laplacian``).
- H, diagonal: H_ii = c / d_i², d_i the distance from vertex i to the nearest bone
  *visible* from it (the segment from the vertex to its closest point on the bone
  crosses no triangle; ``SegmentVisibility``), c = 1 as in Pinocchio. Where no bone is
  visible, the nearest one.
- p_j(i) = 1 where bone j is that bone; bones equally near share it (1 / k each).

Multiplied by diag(A) the system is symmetric positive definite, (−C + A H) w = A H p
with C the cotangent matrix: it is factored once (``cholesky.SymmetricFactor``: CHOLMOD,
else SuperLU) and every bone solved against it. The
mesh's connected pieces share no edge, so each is solved on its own within that one
system, with the bones visible from it. Vertices at the very same position (a glTF seam)
are solved as one. Then each vertex keeps its ``max_influences`` largest weights, drops
those below 1e-3 of its row and is normalised: every vertex ends weighted.

Bones (``heat_bones``): joint j's bone runs from it to each child, all in column j. A
leaf's bone runs into the skin past it (``_SkinNearJoints.leaf_end``): a hand's into the
hand, a foot's along the foot, whichever way its parent bone points. (The issue asked
for the parent's direction continued for half its length; into the skin, the distance
to the course's weights falls by a third to a half on every model, Model3's posed error
from 0.39% to 0.15% of the diagonal. With no skin past the leaf, that half length.)
For a 6.837 rig the root has no column (the ``.attach`` format has none): the course's
column k (joint k + 1) covers the segments from joint k + 1 to its children, which is
what Pinocchio's weights match. For glTF, FBX and USD rigs every skin joint is a bone
(the root too), and a node that is not a joint never gets weight. Vertices bound to
such a node (a glTF rigid part, a binding node) are in that node's space, not the
skeleton's bind space: they keep their weights and take no part (``skinned_vertices``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse
from scipy.spatial import cKDTree

from .. import native
from ..errors import Cancelled
from ..model.rig import Rig
from ._common import as_csr, number, plural, selection_mask
from .adjacency import mesh_adjacency
from .cholesky import SymmetricFactor
from .diagnostics import bind_positions

HEAT_CONSTANT = 1.0  # c in H_ii = c / d_i², Pinocchio's
DROP_BELOW = 1e-3  # weights below this fraction of their row are dropped
TIE_TOLERANCE = 1e-5  # bones within this relative distance of the nearest share it
_CHUNK = 16384  # vertices per block of the (n, B) distance arrays


@dataclass(frozen=True)
class HeatBones:
    """The segments heat flows from: starts, ends (B, 3) float64 in the mesh's space, and
    columns (B,) int64, each segment's weight column (joint)."""

    starts: np.ndarray
    ends: np.ndarray
    columns: np.ndarray

    def __len__(self) -> int:
        return len(self.columns)


def heat_bones(rig: Rig, root_bone: bool | None = None) -> HeatBones:
    """The bone segments of ``rig`` at its bind positions (see the module docstring).

    root_bone: whether the root joint has a bone; None: not for a 6.837 rig (one read
               from no glTF, FBX or USD file), else yes."""
    skeleton = rig.skeleton
    if root_bone is None:
        root_bone = rig.source_nodes is not None or rig.source_joints is not None
    positions = bind_positions(rig)
    is_joint = skeleton.is_joint
    bones = [j for j in range(skeleton.num_joints) if is_joint[j]]
    if not root_bone:
        bones = [j for j in bones if j != skeleton.root]
    skin = _SkinNearJoints(rig.mesh.vertices[skinned_vertices(rig)], positions, is_joint)
    starts, ends, columns = [], [], []
    for joint in bones:
        children = [c for c in skeleton.children[joint] if is_joint[c]]
        targets = [positions[c] for c in children] or [skin.leaf_end(skeleton, positions, joint)]
        for target in targets:
            starts.append(positions[joint])
            ends.append(target)
            columns.append(joint)
    shape = (len(columns), 3)
    return HeatBones(
        np.array(starts, dtype=np.float64).reshape(shape),
        np.array(ends, dtype=np.float64).reshape(shape),
        np.array(columns, dtype=np.int64),
    )


class _SkinNearJoints:
    """Which joint position each of the (N, 3) skin ``points`` is nearest, over the
    joints' (J, 3) ``positions`` (``is_joint`` (J,) bool), found once when a leaf asks."""

    def __init__(self, points: np.ndarray, positions: np.ndarray, is_joint: np.ndarray):
        self.points = np.asarray(points, dtype=np.float64)
        self.joints = positions[is_joint]
        self._nearest: np.ndarray | None = None

    def at(self, position: np.ndarray) -> np.ndarray:
        """(K, 3) the points whose nearest joint lies at ``position`` (3,)."""
        if self._nearest is None:
            _, index = cKDTree(self.joints).query(self.points)
            self._nearest = self.joints[index]
        return self.points[np.all(self._nearest == position, axis=1)]

    def leaf_end(self, skeleton, positions: np.ndarray, joint: int) -> np.ndarray:
        """Where a leaf's bone ends: into the skin past it, as a hand's bone runs into
        the hand and a foot's along the foot, however its joint was placed. The skin
        past it is the points nearest the leaf (or a joint at its position) on the far
        side from its parent (``_leaf_direction``); the bone runs toward their mean,
        as far as the farthest of them. With no such point, the parent's direction
        continued for half the parent bone's length."""
        here = positions[joint]
        direction = _leaf_direction(skeleton, positions, joint)
        if not np.any(direction):
            return here
        near = self.at(here) - here if len(self.points) else np.zeros((0, 3))
        past = near[near @ direction > 0]
        mean = past.mean(axis=0) if len(past) else np.zeros(3)
        size = float(np.linalg.norm(mean))
        if size == 0.0:
            return here + 0.5 * direction
        toward = mean / size
        return here + toward * float(np.max(past @ toward))


def _leaf_direction(skeleton, positions: np.ndarray, joint: int) -> np.ndarray:
    """(3,) a leaf's direction, as long as its parent bone: the parent's direction
    continued. A leaf at its parent's very position (the 6.837 head sits on the root,
    the parent bone of no length) points away from its siblings' bones instead, as long
    as their mean; with neither, zero."""
    here = positions[joint]
    parent = skeleton.parents[joint]
    if parent < 0 or not skeleton.is_joint[parent]:
        return np.zeros(3)
    along = here - positions[parent]
    if np.any(along):
        return along
    directions = [
        positions[child] - positions[sibling]
        for sibling in skeleton.children[parent]
        if sibling != joint
        for child in skeleton.children[sibling]
    ]
    directions = [d for d in directions if np.any(d)]
    if not directions:
        return np.zeros(3)
    lengths = np.linalg.norm(directions, axis=1)
    away = -np.sum(np.asarray(directions) / lengths[:, None], axis=0)
    size = np.linalg.norm(away)
    return away / size * lengths.mean() if size > 0 else np.zeros(3)


def cotangent_laplacian(
    points: np.ndarray, faces: np.ndarray
) -> tuple[scipy.sparse.csr_array, np.ndarray]:
    """The cotangent matrix C (N, N) of the (N, 3) ``points`` and (F, 3) ``faces``, and
    the (N,) vertex areas A: L = diag(1 / A) C is the area-weighted Laplacian.

    C_ij = ½ (cot α_ij + cot β_ij) over the angles opposite edge ij (one per triangle
    having it), C_ii = −Σ_j C_ij (so C 1 = 0, and C is symmetric); A_i is the area of
    the triangles around vertex i. A triangle's cotangents share its doubled area
    |e1 × e2| as denominator, floored at 1e-12 of its squared edge lengths' sum (a
    degenerate triangle then adds a huge but still positive semidefinite term)."""
    points = np.asarray(points, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    n = len(points)
    a, b, c = (points[faces[:, k]] for k in range(3))  # (F, 3) corners
    edges = (b - a, c - b, a - c)  # edge k runs from corner k to corner k + 1
    twice_area = np.linalg.norm(np.cross(edges[0], -edges[2]), axis=1)
    squares = sum(np.einsum("fc,fc->f", edge, edge) for edge in edges)
    denominator = np.maximum(twice_area, 1e-12 * squares)
    # Corner k's angle lies between edge k and edge k + 2 reversed; its cotangent goes
    # to the opposite edge, corners (k + 1, k + 2).
    half = np.empty((len(faces), 3))
    for k in range(3):
        half[:, k] = np.einsum("fc,fc->f", edges[k], edges[(k + 2) % 3])
    half *= -0.5 / denominator[:, None]
    half = half.ravel()
    i = faces[:, [1, 2, 0]].ravel()
    j = faces[:, [2, 0, 1]].ravel()
    sums = np.bincount(i, half, minlength=n) + np.bincount(j, half, minlength=n)
    every = np.arange(n)
    matrix = scipy.sparse.coo_array(
        (
            np.concatenate([half, half, -sums]),
            (np.concatenate([i, j, every]), np.concatenate([j, i, every])),
        ),
        shape=(n, n),
    ).tocsr()
    matrix.sum_duplicates()
    matrix.eliminate_zeros()  # right angles' cotangents
    matrix = scipy.sparse.csr_array(matrix)
    areas = np.bincount(faces.ravel(), weights=np.repeat(0.5 * twice_area, 3), minlength=n)
    return matrix, areas


class SegmentVisibility:
    """Whether segments cross the triangles of a mesh: (N, 3) ``points``, (F, 3)
    ``faces``. The triangles are binned once into a uniform grid of about
    ``cells_per_triangle`` cells each (a triangle in every cell its bounding box, padded
    by 1e-9 of the mesh's diagonal, meets); each query walks the cells a segment passes
    (``native.segments_blocked``)."""

    TMIN = 1e-7  # hits this close to a segment's start are its own surface's

    def __init__(self, points: np.ndarray, faces: np.ndarray, cells_per_triangle: float = 2.0):
        self.points = np.ascontiguousarray(points, dtype=np.float64)
        self.faces = np.ascontiguousarray(np.asarray(faces, dtype=np.int64).reshape(-1, 3))
        low = self.points.min(axis=0) if len(self.points) else np.zeros(3)
        high = self.points.max(axis=0) if len(self.points) else np.ones(3)
        diagonal = float(np.linalg.norm(high - low)) or 1.0
        pad = 1e-9 * diagonal
        low, high = low - 2 * pad, high + 2 * pad
        extent = np.maximum(high - low, 1e-3 * diagonal)
        target = max(cells_per_triangle * len(self.faces), 1.0)
        cell = float(np.cbrt(np.prod(extent) / target))
        dims = np.clip(np.ceil(extent / cell), 1, 1024).astype(np.int64)
        cell = float(np.max(extent / dims))  # the clip may have made cells bigger
        self.dims, self.cell = dims, cell
        self.grid = np.array([*low, cell, self.TMIN])
        self.indptr, self.triangles = self._bin(low, pad)

    def _bin(self, low: np.ndarray, pad: float) -> tuple[np.ndarray, np.ndarray]:
        """Each cell's triangles as CSR (indptr (cells + 1,), triangles), x-major cells."""
        a, b, c = (self.points[self.faces[:, k]] for k in range(3))  # (F, 3) corners
        lowest = np.minimum(np.minimum(a, b), c)  # a reduction over axis 1 of (F, 3, 3)
        highest = np.maximum(np.maximum(a, b), c)  # is five times slower
        first = np.floor((lowest - pad - low) / self.cell).astype(np.int64)
        last = np.floor((highest + pad - low) / self.cell).astype(np.int64)
        first = np.clip(first, 0, self.dims - 1)
        last = np.clip(last, 0, self.dims - 1)
        sizes = last - first + 1  # (F, 3) cells per axis of each triangle's box
        counts = np.prod(sizes, axis=1)
        triangle = np.repeat(np.arange(len(self.faces)), counts)
        local = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
        size_y, size_z = sizes[triangle, 1], sizes[triangle, 2]
        x = first[triangle, 0] + local // (size_y * size_z)
        y = first[triangle, 1] + (local // size_z) % size_y
        z = first[triangle, 2] + local % size_z
        cell = (x * self.dims[1] + y) * self.dims[2] + z
        order = np.argsort(cell, kind="stable")
        per_cell = np.bincount(cell, minlength=int(np.prod(self.dims)))
        return np.concatenate([[0], np.cumsum(per_cell)]), triangle[order]

    def blocked(self, starts: np.ndarray, ends: np.ndarray, skip: np.ndarray) -> np.ndarray:
        """(S,) bool: whether each segment (S, 3) ``starts`` -> ``ends`` crosses a
        triangle, not counting those having vertex ``skip`` ((S,) int, -1: none) or a
        hit within TMIN of the segment's length from its start."""
        return native.segments_blocked(
            self.grid,
            starts,
            ends,
            skip,
            self.points,
            self.faces,
            self.dims,
            self.indptr,
            self.triangles,
        )


def closest_on_segments(
    points: np.ndarray, starts: np.ndarray, ends: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Each of the (n, 3) ``points``' closest point on each of the B segments (B, 3)
    ``starts`` -> ``ends``: (n, B, 3), and the distances to them, (n, B)."""
    direction = ends - starts  # (B, 3)
    length2 = np.einsum("bc,bc->b", direction, direction)
    offset = points[:, None, :] - starts[None, :, :]  # (n, B, 3)
    along = np.einsum("nbc,bc->nb", offset, direction)
    t = np.clip(np.divide(along, length2, out=np.zeros_like(along), where=length2 > 0), 0, 1)
    closest = starts[None, :, :] + t[..., None] * direction[None, :, :]
    return closest, np.linalg.norm(points[:, None, :] - closest, axis=2)


@dataclass(frozen=True)
class NearestBones:
    """Each vertex's nearest bones: distance (n,) float64 to the nearest; the bones as
    near (within TIE_TOLERANCE) and visible, as (K,) vertex, segment arrays; and hidden
    (n,) bool, whether none of them is visible."""

    distance: np.ndarray
    vertex: np.ndarray
    segment: np.ndarray
    hidden: np.ndarray


def nearest_visible_bones(
    points: np.ndarray,
    bones: HeatBones,
    visibility: SegmentVisibility,
    skip: np.ndarray | None = None,
    cancelled: Callable[[], bool] | None = None,
) -> NearestBones:
    """For each of the (n, 3) ``points`` (mesh vertices ``skip`` (n,), whose own
    triangles do not block; default: none), its nearest ``bones`` (those within
    TIE_TOLERANCE of the nearest distance), keeping those visible from it. In blocks of
    _CHUNK points."""
    skip = np.full(len(points), -1, dtype=np.int64) if skip is None else np.asarray(skip)
    parts = []
    for start in range(0, len(points), _CHUNK):
        if cancelled is not None and cancelled():
            raise Cancelled("cancelled")
        block = slice(start, start + _CHUNK)
        parts.append(_nearest_block(points[block], bones, visibility, skip[block]))
        parts[-1][1][:] += start
    distance, vertex, segment, hidden = (
        np.concatenate([part[k] for part in parts]) if parts else np.zeros(0) for k in range(4)
    )
    return NearestBones(distance, vertex.astype(np.int64), segment.astype(np.int64), hidden > 0)


def _nearest_block(points, bones: HeatBones, visibility, skip):
    """``nearest_visible_bones`` for one block: (distance, vertex, segment, hidden)."""
    best, indptr, segment = native.nearest_segments(points, bones.starts, bones.ends, TIE_TOLERANCE)
    vertex = np.repeat(np.arange(len(points)), np.diff(indptr))
    closest = _closest_points(points[vertex], bones.starts[segment], bones.ends[segment])
    seen = ~visibility.blocked(points[vertex], closest, skip[vertex])
    hidden = np.bincount(vertex[seen], minlength=len(points)) == 0
    return best, vertex[seen], segment[seen], hidden


def _closest_points(points: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """(K, 3): each of the (K, 3) ``points``' closest point on its own segment, the
    (K, 3) ``starts`` -> ``ends`` (``closest_on_segments`` pair by pair)."""
    direction = ends - starts
    length2 = np.einsum("kc,kc->k", direction, direction)
    along = np.einsum("kc,kc->k", points - starts, direction)
    t = np.clip(np.divide(along, length2, out=np.zeros_like(along), where=length2 > 0), 0, 1)
    return starts + t[:, None] * direction


@dataclass(frozen=True, eq=False)
class HeatResult:
    """What ``heat_weights`` made: weights (N, J) canonical float64 csr_array; solved
    (K,) int64, the vertices re-solved; bones, the segments; pieces, the mesh's connected
    pieces; hidden, how many solved vertices saw none of their nearest bones (heated by
    their neighbours alone); kept, how many of the vertices asked for are rigid parts'
    (``skinned_vertices``), left as they were."""

    weights: scipy.sparse.csr_array
    solved: np.ndarray
    bones: HeatBones
    pieces: int
    hidden: int
    kept: int = 0


Progress = Callable[[float], None]


def bone_heat(
    rig: Rig,
    vertices=None,
    max_influences: int = 4,
    *,
    root_bone: bool | None = None,
    progress: Progress | None = None,
    cancelled: Callable[[], bool] | None = None,
) -> scipy.sparse.csr_array:
    """Bone heat weights of ``rig``'s mesh and skeleton: (N, J) canonical float64 CSR,
    every row summing to 1 with at most ``max_influences`` weights (see the module).

    vertices: None (every vertex), (K,) indices or an (N,) bool mask: only those rows
              are solved, the others' current weights (the rig's) held fixed as
              boundary values, so the result joins them smoothly; those rows come back
              bit for bit as they were.
    root_bone: see ``heat_bones``.
    progress:  called with the fraction done, 0 to 1.
    cancelled: checked between steps; True raises ``skeleton_core.errors.Cancelled``.
    """
    return heat_weights(
        rig,
        vertices,
        max_influences,
        root_bone=root_bone,
        progress=progress,
        cancelled=cancelled,
    ).weights


def heat_weights(
    rig: Rig,
    vertices=None,
    max_influences: int = 4,
    *,
    root_bone: bool | None = None,
    progress: Progress | None = None,
    cancelled: Callable[[], bool] | None = None,
) -> HeatResult:
    """``bone_heat`` with what it did (a HeatResult), for a report line."""
    if int(max_influences) != max_influences or max_influences < 1:
        raise ValueError(f"max_influences must be a whole number >= 1, not {max_influences}")
    report = _Steps(progress, cancelled)
    bones = heat_bones(rig, root_bone)
    if not len(bones):
        raise ValueError("the skeleton has no bone to weight the skin to")
    skinned = skinned_vertices(rig)
    selected = selection_mask(vertices, rig.num_vertices) & skinned
    if not selected.any():
        raise ValueError(
            "no vertex to weight: those chosen are rigid parts of nodes that are not "
            "joints, which keep their nodes"
        )
    faces = np.asarray(rig.mesh.faces, dtype=np.int64).reshape(-1, 3)
    faces = faces[skinned[faces].all(axis=1)]
    welded = _Welded(rig, selected, faces)
    visibility = SegmentVisibility(rig.mesh.vertices, faces)
    report(0.05)
    moving = np.flatnonzero(welded.free)
    nearest = nearest_visible_bones(
        welded.points[moving], bones, visibility, welded.first[moving], report.cancelled
    )
    report(0.45)
    columns, column_of = np.unique(bones.columns, return_inverse=True)
    heat, targets, unheated = _heat(welded, moving, nearest, bones, column_of, len(columns))
    solution = _solve(welded, heat, targets, welded.fixed_values(columns), report)
    rows = _trimmed(solution, targets, max_influences)[welded.node]
    weights = _assembled(rig, rows, columns, selected)
    report(1.0)
    changed = np.flatnonzero(selected).astype(np.int64)
    kept = int(np.count_nonzero(~skinned & selection_mask(vertices, rig.num_vertices)))
    return HeatResult(weights, changed, bones, welded.pieces, unheated, kept)


def _heat(welded: _Welded, moving, nearest: NearestBones, bones: HeatBones, column_of, count):
    """H (M,) and the (M, m) targets p (CSR): a moving vertex whose k nearest bones are
    visible has H = k c / d² and p = 1 / k on each (Blender's form of the tie); one
    that sees none of them gets no heat (Pinocchio's and Blender's rule), unless its
    whole piece sees nothing: then each of its vertices takes its nearest bones."""
    hidden = nearest.hidden.copy()
    piece = welded.piece[moving]
    lit = np.bincount(piece[~hidden], minlength=welded.pieces) > 0
    dark = ~lit[piece]
    vertex, segment = nearest.vertex, nearest.segment
    if dark.any():  # these take every nearest bone, seen or not
        _, near = closest_on_segments(welded.points[moving[dark]], bones.starts, bones.ends)
        rows, extra = np.nonzero(near <= near.min(axis=1, keepdims=True) * (1 + TIE_TOLERANCE))
        keep = ~dark[vertex]
        vertex = np.concatenate([vertex[keep], np.flatnonzero(dark)[rows]])
        segment = np.concatenate([segment[keep], extra])
    ties = np.bincount(vertex, minlength=len(moving))
    floor = 1e-6 * (float(np.linalg.norm(np.ptp(welded.points, axis=0))) or 1.0)
    heat = np.zeros(len(welded.points))
    heat[moving] = ties * HEAT_CONSTANT / np.maximum(nearest.distance, floor) ** 2
    targets = scipy.sparse.csr_array(  # duplicates (two segments of a column) add up
        (1.0 / ties[vertex], (moving[vertex], column_of[segment])),
        shape=(len(welded.points), count),
    )
    return heat, targets, int(np.count_nonzero(ties == 0))


def skinned_vertices(rig: Rig) -> np.ndarray:
    """(N,) bool: the vertices bone heat may weight, those with no weight on a node that
    is not a joint. A glTF rigid part's points are in its node's rest space (identity
    bind) and a binding node's in its part's, not in the skeleton's bind space, where
    the bones are: weighted to bones they would fly off (RobotExpressive's, 100×). They
    keep their nodes."""
    others = np.flatnonzero(~rig.skeleton.is_joint)
    if not len(others):
        return np.ones(rig.num_vertices, dtype=bool)
    return np.diff(as_csr(rig)[:, others].indptr) == 0


class _Steps:
    """Progress and cancellation: ``steps(fraction)`` reports, after checking."""

    def __init__(self, progress: Progress | None, cancelled: Callable[[], bool] | None):
        self.progress, self._cancelled = progress, cancelled

    def cancelled(self) -> bool:
        return self._cancelled is not None and bool(self._cancelled())

    def __call__(self, fraction: float) -> None:
        if self.cancelled():
            raise Cancelled("cancelled")
        if self.progress is not None:
            self.progress(float(fraction))


class _Welded:
    """The mesh with the vertices at one position (a glTF seam, ``mesh_adjacency``'s
    coincident pairs) as one node: node (N,) each vertex's node; first (M,) each node's
    lowest vertex; points (M, 3); faces (F', 3) without those a weld collapsed; free (M,)
    whether a node is solved (all its vertices selected), else it holds the current
    weights of its lowest unselected vertex (``held``); pieces, the connected pieces
    having a solved node. Only the ``faces`` (F, 3) given count (the skinned ones)."""

    def __init__(self, rig: Rig, selected: np.ndarray, faces: np.ndarray):
        mesh = rig.mesh
        self.rig = rig
        first, other = mesh_adjacency(mesh).coincident
        lowest = np.arange(mesh.num_vertices)
        lowest[other] = first
        self.first, self.node = np.unique(lowest, return_inverse=True)
        self.points = np.asarray(mesh.vertices, dtype=np.float64)[self.first]
        faces = self.node[faces]
        proper = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2])
        self.faces = faces[proper & (faces[:, 2] != faces[:, 0])]
        unselected = np.flatnonzero(~selected)
        self.free = np.ones(len(self.first), dtype=bool)
        self.free[self.node[unselected]] = False
        # Each held node's lowest unselected vertex (reversed, so the lowest writes last).
        self.held = np.full(len(self.first), -1)
        self.held[self.node[unselected[::-1]]] = unselected[::-1]
        _, self.piece = scipy.sparse.csgraph.connected_components(
            scipy.sparse.coo_array(
                (
                    np.ones(len(self.faces) * 3),
                    (self.faces.ravel(), self.faces[:, [1, 2, 0]].ravel()),
                ),
                shape=(len(self.first),) * 2,
            ),
            directed=False,
        )
        self.pieces = len(np.unique(self.piece[self.free]))

    def fixed_values(self, columns: np.ndarray) -> np.ndarray:
        """(H, m) the held nodes' current weights in ``columns``, in node order."""
        held = np.flatnonzero(~self.free)
        if not len(held):
            return np.zeros((0, len(columns)))
        return as_csr(self.rig)[self.held[held]][:, columns].toarray()


_BLOCK = 64  # bones solved per sweep of L between progress reports


def _solve(welded: _Welded, heat, targets, fixed, report: _Steps) -> np.ndarray:
    """(M, m) heat solution of every node, Fortran-ordered (a column per bone, as the
    factor solves them): the free nodes solve (−C + A H) w = A H p (one factorisation,
    every column against it), the held ones keep their ``fixed`` (H, m) weights."""
    laplacian, areas = cotangent_laplacian(welded.points, welded.faces)
    positive = areas[areas > 0]
    # A vertex in no triangle has no area: a sliver of it makes its row w = p.
    areas = np.maximum(areas, 1e-12 * (positive.mean() if len(positive) else 1.0))
    diagonal = areas * heat
    matrix = scipy.sparse.csr_array(scipy.sparse.diags_array(diagonal) - laplacian)
    free = welded.free
    count = targets.shape[1]
    solution = np.zeros((len(free), count), order="F")
    held = np.flatnonzero(~free)
    solution[held] = fixed
    if not free.any():
        return solution
    if free.all():  # no copies of the (M, m) arrays
        rhs, system, free_rows = targets.toarray(order="F"), matrix, slice(None)
        rhs *= diagonal[:, None]
    else:  # the held rows' weights as boundary values
        rhs = np.asfortranarray(
            diagonal[free, None] * targets[free].toarray() - matrix[free][:, held] @ fixed
        )
        system, free_rows = matrix[free][:, free], np.flatnonzero(free)
    report(0.5)
    factor = SymmetricFactor(system, progress=lambda done: report(0.5 + 0.1 * done))
    report(0.6)
    for start in range(0, count, _BLOCK):
        block = slice(start, min(start + _BLOCK, count))
        solution[free_rows, block] = factor.solve(rhs[:, block])
        report(0.6 + 0.35 * min(start + _BLOCK, count) / count)
    return solution


def _trimmed(values: np.ndarray, targets, max_influences: int) -> scipy.sparse.csr_array:
    """(n, m) CSR rows of the (n, m) heat ``values``: negatives (a cotangent Laplacian's
    obtuse triangles can make some) are 0, each row keeps its ``max_influences``
    largest, drops those below DROP_BELOW of what is left, and is normalised
    (``native.largest_weights``). A row left empty takes its ``targets`` (CSR) row, its
    nearest bones."""
    values = np.asfortranarray(values)
    indptr, indices, data = native.largest_weights(values.T, max_influences, DROP_BELOW)
    rows = scipy.sparse.csr_array((data, indices, indptr), shape=values.shape)
    empty = np.diff(indptr) == 0
    if empty.any():
        kept, fallback = rows.tocoo(), scipy.sparse.csr_array(targets).tocoo()
        pick = empty[fallback.row]
        sums = np.bincount(fallback.row, weights=fallback.data, minlength=len(empty))
        rows = scipy.sparse.coo_array(
            (
                np.concatenate([kept.data, fallback.data[pick] / sums[fallback.row[pick]]]),
                (
                    np.concatenate([kept.row, fallback.row[pick]]),
                    np.concatenate([kept.col, fallback.col[pick]]),
                ),
            ),
            shape=values.shape,
        ).tocsr()
        rows.sort_indices()
    return rows


def _assembled(rig: Rig, rows: scipy.sparse.csr_array, columns: np.ndarray, selected):
    """(N, J) canonical CSR: the (N, m) CSR ``rows`` in ``columns`` for the selected
    vertices, the rig's own rows, untouched, for the others."""
    new = rows.tocoo()
    pick = selected[new.row]
    before = as_csr(rig).tocoo()
    keep = ~selected[before.row]
    after = scipy.sparse.coo_array(
        (
            np.concatenate([before.data[keep], new.data[pick]]),
            (
                np.concatenate([before.row[keep], new.row[pick]]),
                np.concatenate([before.col[keep], columns[new.col[pick]]]),
            ),
        ),
        shape=(rig.num_vertices, rig.num_joints),
    ).tocsr()
    after.sort_indices()
    return scipy.sparse.csr_array(after)


def auto_weights(
    rig: Rig,
    vertices=None,
    max_influences: int = 4,
    *,
    root_bone: bool | None = None,
    progress: Progress | None = None,
    cancelled: Callable[[], bool] | None = None,
):
    """``bone_heat`` as a repair: a ``RepairResult`` (new weights, the rows that differ
    from the rig's, a report line), as the Weights menu and ``--auto-weights`` use it."""
    from .repair import _changed_rows, _result

    result = heat_weights(
        rig,
        vertices,
        max_influences,
        root_bone=root_bone,
        progress=progress,
        cancelled=cancelled,
    )
    changed = _changed_rows(result.weights - as_csr(rig))
    joints = len(np.unique(result.bones.columns))
    report = (
        f"bone heat from {plural(len(result.bones), 'bone')} of "
        f"{plural(joints, 'joint')} over {plural(len(result.solved), 'vertex', 'vertices')}"
        f" in {plural(result.pieces, 'piece')}; {plural(len(changed), 'row')} changed"
    )
    if result.hidden:
        hidden = plural(result.hidden, "vertex", "vertices")
        report += f"; {hidden} see none of their nearest bones (heated by their neighbours)"
    if result.kept:
        kept = plural(result.kept, "vertex", "vertices")
        report += f"; {kept} of rigid parts keep their nodes"
    title = f"Automatic weights {number(max_influences)}"
    return _result(result.weights, changed, title, report)
