"""Weight painting: one brush stroke's change to one joint's weights, as Blender's
Weight Paint mode makes it (Auto Normalize on, Accumulate off).

``paint_stroke(rig, joint, dabs, radius=..., strength=..., mode=...)`` returns a
``PaintResult``: the new (N, J) weights, the rows that changed and a one-line report.
The new weights are ``EditedWeights``: the matrix painted on, shared, with the changed
rows' new entries; the work is in the rows within reach of the dabs (compiled passes
over their entries), not in N, and the whole new matrix is built only when asked for
(``PaintResult.weights``). ``rig.with_weights(result.edited, changed_rows=
result.changed)`` binds and skins the changed rows only.

- A vertex at distance d from the nearest of the stroke's (D, 3) dabs (measured on
  ``points``, the rest skin by default) takes the falloff f = F(d / radius), F being
  ``smooth`` 1 - 3t² + 2t³, ``linear`` 1 - t or ``constant`` 1, and 0 from t >= 1: per
  vertex the largest falloff over the dabs, in one pass.
- With w the joint's weight, s the strength: ``add`` w + s f (at most 1), ``subtract``
  w - s f (at least 0), ``replace`` w + f (s - w), ``smooth`` w + s f (mean of the
  mesh neighbours' w - w) (the neighbours of ``mesh_adjacency``, the diagnostics' own,
  their weights as before the stroke).
- Normalisation of each row the brush changed: ``locked`` joints keep their weights and
  the joint's new weight is at most 1 minus theirs (a rise limited so, down to no
  change); the other unlocked joints share
  what is left in proportion to their weights (Blender's Auto Normalize). When they hold
  no weight, what is left goes to the unlocked joint (a true joint, not the painted one)
  whose bone (``bone_segments`` at ``bind_positions``) is nearest the vertex at rest.
  When there is none, the joint's weight is set to what keeps the sum at 1 (so a
  normalised row does not change). Painting a locked joint changes nothing.
- ``mirror="x"``: each dab is applied again at its reflection through the plane
  x = the rest mesh's bounding-box centre, to the mirrored joint (``mirrored_joints``).
  The reflection is taken in the space of ``points``: on a posed skin, mirror painting
  is for symmetric poses.

Rows outside every dab are untouched, bit for bit. Spatial queries use a
``scipy.spatial.cKDTree``, built once per rest mesh (kept while the mesh lives) or
once per stroke over the given ``points``.
"""

from __future__ import annotations

import re
import weakref
from dataclasses import dataclass

import numpy as np
import scipy.sparse
from scipy.spatial import cKDTree

from .. import native
from ..model.edited_weights import EditedWeights, sorted_union
from ..model.rig import Rig
from ._common import as_csr, number, plural
from .adjacency import mesh_adjacency
from .diagnostics import bind_positions, bone_distances, bone_segments, joint_label

MODES = ("add", "subtract", "replace", "smooth")
FALLOFFS = ("smooth", "linear", "constant")
MIRRORS = (None, "x")
# Joints pair by position when their reflected bind positions lie this close, relative
# to the skeleton's size (its bind positions' bounding-box diagonal).
MIRROR_TOLERANCE = 0.01


@dataclass(frozen=True, eq=False)
class PaintResult:
    """What a stroke made.

    edited:  the (N, J) weights after it, as EditedWeights: the matrix painted on
             (shared, never written) with the changed rows' new entries.
    changed: (K,) int64, sorted, read-only: the rows that differ from the input's.
    title:   e.g. "Paint add joint 5" (an undo command's name).
    report:  one line, e.g. "Paint add joint 5: 212 vertices changed; largest weight
             change 0.31".
    """

    edited: EditedWeights
    changed: np.ndarray
    title: str
    report: str

    @property
    def weights(self) -> scipy.sparse.csr_array:
        """The (N, J) weights after the stroke as one scipy.sparse.csr_array float64,
        canonical, new (sharing no array with the input): built on first use, kept."""
        return self.edited.to_csr()


def falloff_curve(t: np.ndarray, falloff: str = "smooth") -> np.ndarray:
    """The brush's falloff F(t) at (n,) distances t = d / radius: ``smooth``
    1 - 3t² + 2t³, ``linear`` 1 - t, ``constant`` 1; 0 for t >= 1. (n,) float64."""
    t = np.asarray(t, dtype=np.float64)
    if falloff == "smooth":
        values = 1.0 - t * t * (3.0 - 2.0 * t)
    elif falloff == "linear":
        values = 1.0 - t
    elif falloff == "constant":
        values = np.ones_like(t)
    else:
        raise ValueError(f"falloff must be one of {', '.join(FALLOFFS)}, not {falloff!r}")
    return np.where(t < 1.0, values, 0.0)


def paint_stroke(
    rig_or_weights,
    joint: int,
    dabs,
    *,
    radius: float,
    strength: float,
    mode: str,
    falloff: str = "smooth",
    locked=(),
    mirror: str | None = None,
    points: np.ndarray | None = None,
) -> PaintResult:
    """One stroke of the brush over the (D, 3) ``dabs`` on joint ``joint``'s weights.

    rig_or_weights: a Rig (its weights painted), or (N, J) weights alone: then
        ``points`` is needed, and there is no ``smooth`` mode, mirror or nearest bone.
    radius > 0, strength in [0, 1], mode in MODES, falloff in FALLOFFS.
    locked: joint indices (or a (J,) bool mask) whose weights never change.
    mirror: None or "x". points: (N, 3) skin positions to measure on (the posed skin),
        default the rig's rest positions; the weights stay the rest mesh's.
    """
    rig = rig_or_weights if isinstance(rig_or_weights, Rig) else None
    before = _edited_of(rig_or_weights)
    num_vertices, num_joints = before.shape
    dabs = _checked(rig, before.shape, joint, dabs, radius, strength, mode, falloff, mirror)
    locks = _lock_mask(locked, num_joints)
    tree, measured = _spatial(rig, points, num_vertices)
    passes = [(int(joint), dabs)]
    if mirror == "x":
        other = int(mirrored_joints(rig)[joint])
        reflected = reflect_x(dabs, mirror_plane(rig))
        if other == joint:
            passes = [(joint, np.concatenate([dabs, reflected]))]
        else:
            passes.append((other, reflected))
    context = _Context(rig, tree, measured, radius, falloff, locks)
    after, changed, largest = before, np.zeros(0, dtype=np.int64), 0.0
    for painted, centres in passes:
        if locks[painted]:
            continue
        after, rows, change = _paint_pass(context, after, painted, centres, strength, mode)
        changed = sorted_union(changed, rows)
        largest = max(largest, change)
    if after is before:  # a new object: its matrix, when built, is new as promised
        after = EditedWeights(before.base, before.rows, before.indptr, before.indices, before.data)
    title = f"Paint {mode} {joint_label(rig.skeleton, joint) if rig else f'joint {joint}'}"
    return _result(after, changed, largest, title, locks, passes)


def mirrored_joints(rig: Rig) -> np.ndarray:
    """Each joint's mirror image across x, (J,) int64: paired by name (``l_``/``r_``,
    ``Left``/``Right``, ``.L``/``.R``, ``_L``/``_R``, any case), else by the nearest
    reflected bind position within MIRROR_TOLERANCE of the skeleton's size, else itself.
    Both joints of a pair are true joints (``Skeleton.is_joint``)."""
    skeleton = rig.skeleton
    result = np.arange(skeleton.num_joints, dtype=np.int64)
    lower = {name.lower(): j for j, name in enumerate(skeleton.names) if skeleton.is_joint[j]}
    positions = bind_positions(rig)
    reflected = reflect_x(positions, mirror_plane(rig))
    true_joints = np.flatnonzero(skeleton.is_joint)
    span = positions[true_joints].max(axis=0) - positions[true_joints].min(axis=0)
    tolerance = MIRROR_TOLERANCE * float(np.linalg.norm(span))
    for j in true_joints:
        named = _name_pair(skeleton.names[j], lower)
        if named is not None:
            result[j] = named
            continue
        distances = np.linalg.norm(positions[true_joints] - reflected[j], axis=1)
        nearest = int(np.argmin(distances))
        own = int(np.searchsorted(true_joints, j))
        if distances[nearest] <= tolerance and distances[own] > distances[nearest]:
            result[j] = true_joints[nearest]  # itself, among joints at one place
    return result


def mirror_plane(rig: Rig) -> float:
    """The x of the mirror plane: the centre of the rest mesh's bounding box in x."""
    x = rig.mesh.vertices[:, 0]
    return 0.5 * (float(x.min()) + float(x.max())) if len(x) else 0.0


def reflect_x(points: np.ndarray, plane: float) -> np.ndarray:
    """(n, 3) ``points`` reflected through the plane x = ``plane``: (n, 3) float64."""
    reflected = np.array(points, dtype=np.float64).reshape(-1, 3)
    reflected[:, 0] = 2.0 * plane - reflected[:, 0]
    return reflected


# --- joint names ---------------------------------------------------------------

# Each side marker (a regex of the name, its group the side letters) and the swap.
_SIDES = (
    re.compile(r"^([lr])(_)", re.IGNORECASE),
    re.compile(r"(left|right)", re.IGNORECASE),
    re.compile(r"(\.)([lr])$", re.IGNORECASE),
    re.compile(r"(_)([lr])$", re.IGNORECASE),
)
_SWAP = {"l": "r", "r": "l", "left": "right", "right": "left"}


def _swapped_side(side: str) -> str:
    """``side``'s other side in its case: L -> R, left -> right, Left -> Right."""
    other = _SWAP[side.lower()]
    if side.isupper():
        return other.upper()
    return other.capitalize() if side[0].isupper() else other


def _name_pair(name: str, lower: dict[str, int]) -> int | None:
    """The joint whose name is ``name`` with its side swapped (any case), if any."""
    for pattern in _SIDES:
        match = pattern.search(name)
        if match is None:
            continue
        group = 1 if pattern.groups == 1 or match.group(1) not in "._" else 2
        start, end = match.span(group)
        other = name[:start] + _swapped_side(name[start:end]) + name[end:]
        found = lower.get(other.lower())
        if found is not None:
            return found
    return None


# --- one pass ----------------------------------------------------------------------


@dataclass(frozen=True)
class _Context:
    rig: Rig | None
    tree: cKDTree
    points: np.ndarray  # (N, 3) float64, what the tree holds
    radius: float
    falloff: str
    locks: np.ndarray  # (J,) bool


def _paint_pass(context: _Context, before: EditedWeights, joint: int, dabs, strength, mode):
    """One joint's paint over ``dabs``: (the new weights, the (K,) changed rows, the
    largest weight change)."""
    unchanged = (before, np.zeros(0, dtype=np.int64), 0.0)
    rows, falloffs = _falloffs(context, dabs)
    if not len(rows):
        return unchanged
    buffers = before.buffers()
    sums, counts = native.paint_sums(joint, context.locks, buffers, rows)
    weight = sums[:, 0]
    if mode == "add":
        painted = np.minimum(weight + strength * falloffs, 1.0)
    elif mode == "subtract":
        painted = np.maximum(weight - strength * falloffs, 0.0)
    elif mode == "replace":
        painted = weight + falloffs * (strength - weight)
    else:
        means = _neighbour_means(context, buffers, joint, rows, weight)
        painted = weight + strength * falloffs * (means - weight)
    moved = painted != weight
    if not moved.any():
        return unchanged
    if not moved.all():
        rows, weight, painted = rows[moved], weight[moved], painted[moved]
        sums, counts = sums[moved], counts[moved]
    brush = _normalised(context, rows, joint, painted, weight, sums)
    room = int(counts.sum()) + 2 * len(rows)  # each row gains at most the joint and an heir
    differs, counts, indices, data, largest = native.paint_rows(
        joint, context.locks, buffers, rows, brush, room
    )
    if not differs.any():
        return unchanged
    rows, counts = rows[differs], counts[differs]
    indptr = np.concatenate([[0], np.cumsum(counts)])
    return before.replaced(rows, indptr, indices, data), rows, largest


def _falloffs(context: _Context, dabs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The (K,) sorted vertices within reach of any dab and their (K,) falloffs (> 0),
    the largest over the dabs: that of the nearest dab, F being decreasing."""
    # Every (dab, vertex) pair within the radius and its distance, in one query of the
    # dabs' tree against the mesh's.
    pairs = cKDTree(dabs).sparse_distance_matrix(
        context.tree, context.radius, output_type="ndarray"
    )
    vertices, distances = pairs["j"], pairs["v"]
    # The vertices sorted through a bit each (a scan of N / 8 bytes, far cheaper than
    # sorting them); the nearest distances in a scratch array only they touch.
    within = np.zeros(len(context.points), dtype=bool)
    within[vertices] = True
    rows = np.flatnonzero(within)
    nearest = np.empty(len(context.points))
    nearest[vertices] = np.inf
    np.minimum.at(nearest, vertices, distances)
    falloffs = falloff_curve(nearest[rows] / context.radius, context.falloff)
    reached = falloffs > 0
    return rows[reached], falloffs[reached]


def _neighbour_means(context: _Context, buffers, joint: int, rows, weight) -> np.ndarray:
    """(K,) mean over each row's mesh neighbours of the joint's weight before the pass;
    a vertex with no neighbours gets its own ``weight`` (it does not move)."""
    adjacency = mesh_adjacency(context.rig.mesh)
    counts, neighbours = adjacency.neighbour_runs(rows)
    values = native.paint_sums(joint, context.locks, buffers, neighbours)[0][:, 0]
    runs = np.repeat(np.arange(len(rows)), counts)
    sums = np.bincount(runs, values, minlength=len(rows))
    return np.where(counts > 0, sums / np.maximum(counts, 1), weight)


def _normalised(context: _Context, rows, joint: int, painted, weight, sums) -> native.BrushRows:
    """The (K,) rows with the joint at ``painted`` (``weight`` before; ``sums`` (K, 3)
    their weights on it, on locked joints and on the others) normalised as the module
    says: the joint's new weight, the others' scale, and the heirs taking what is left
    where the others hold nothing."""
    lock_sum, other_sum = sums[:, 1], sums[:, 2]
    # What keeps the sum at 1 limits a rise (never turning it into a fall by rounding).
    capped = np.minimum(painted, np.maximum(1.0 - lock_sum, 0.0))
    painted = np.where(painted > weight, np.maximum(capped, weight), capped)
    rest = np.maximum(1.0 - lock_sum - painted, 0.0)
    scale = np.where(other_sum > 0, rest / np.where(other_sum > 0, other_sum, 1.0), 0.0)
    # Nothing to share the rest: the nearest unlocked bone takes it, or the joint.
    orphans = np.flatnonzero((other_sum == 0) & (rest > 0))
    heirs = _nearest_unlocked(context, rows[orphans], joint, len(context.locks))
    keep = heirs < 0
    painted[orphans[keep]] += rest[orphans[keep]]
    orphans, heirs = orphans[~keep], heirs[~keep]
    heir_of = np.full(len(rows), -1, dtype=np.int64)
    heir_values = np.zeros(len(rows))
    heir_of[orphans], heir_values[orphans] = heirs, rest[orphans]
    return native.BrushRows(painted, scale, heir_of, heir_values)


def _nearest_unlocked(context: _Context, rows, joint: int, num_joints: int) -> np.ndarray:
    """(K,) for each vertex of ``rows`` the unlocked true joint other than ``joint``
    whose bone is nearest it at rest; -1 where there is none (or no rig)."""
    heirs = np.full(len(rows), -1, dtype=np.int64)
    rig = context.rig
    if rig is None or not len(rows):
        return heirs
    candidates = rig.skeleton.is_joint & ~context.locks
    candidates[joint] = False
    if not candidates.any():
        return heirs
    segments = bone_segments(rig.skeleton, bind_positions(rig))
    at_rest = rig.mesh.vertices[rows]
    nearest = np.full(len(rows), np.inf)
    for candidate in np.flatnonzero(candidates):
        starts, ends = segments[candidate][:, 0], segments[candidate][:, 1]
        distances = bone_distances(at_rest, starts, ends)
        closer = distances < nearest
        heirs[closer], nearest[closer] = candidate, distances[closer]
    return heirs


# --- arguments, structures, the report ------------------------------------------------


# The CSR form of the last weights painted that were not CSR (a loaded rig's dense
# array), found again by identity: each stroke must not convert them again.
_CONVERTED: list = [None, None]


def _edited_of(weights) -> EditedWeights:
    """The weights painted on: a Rig's own EditedWeights or canonical float64 CSR (never
    changed here), else those of a CSR copy, kept for the next stroke while the weights
    live."""
    if isinstance(weights, Rig) and weights.edited_weights is not None:
        return weights.edited_weights
    matrix = weights.weights if isinstance(weights, Rig) else weights
    return matrix if isinstance(matrix, EditedWeights) else EditedWeights(_csr_of(matrix))


def _csr_of(matrix) -> scipy.sparse.csr_array:
    """``matrix`` as canonical float64 CSR: itself when it is, else a copy, kept for the
    next stroke while the matrix lives."""
    if (
        isinstance(matrix, scipy.sparse.csr_array)
        and matrix.dtype == np.float64
        and matrix.has_canonical_format
    ):
        return matrix
    held, converted = _CONVERTED
    if held is not None and held() is matrix:
        return converted
    converted = as_csr(matrix)
    try:
        _CONVERTED[:] = [weakref.ref(matrix), converted]
    except TypeError:  # an object without weak references: not kept
        pass
    return converted


def _checked(rig, shape, joint, dabs, radius, strength, mode, falloff, mirror) -> np.ndarray:
    """The arguments checked (ValueError says which is wrong); the (D, 3) float64 dabs."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(MODES)}, not {mode!r}")
    if falloff not in FALLOFFS:
        raise ValueError(f"falloff must be one of {', '.join(FALLOFFS)}, not {falloff!r}")
    if mirror not in MIRRORS:
        raise ValueError(f"mirror must be None or 'x', not {mirror!r}")
    if not radius > 0 or not 0 <= strength <= 1:
        raise ValueError(f"radius must be > 0 and strength in [0, 1], not {radius}, {strength}")
    if int(joint) != joint or not 0 <= joint < shape[1]:
        raise ValueError(f"joint {joint} outside 0..{shape[1] - 1}")
    if rig is None and (mode == "smooth" or mirror is not None):
        raise ValueError("smoothing and mirror painting need a rig (its mesh and skeleton)")
    dabs = np.asarray(dabs, dtype=np.float64).reshape(-1, 3)
    if not np.all(np.isfinite(dabs)):
        raise ValueError("dab positions must be finite")
    return dabs


def _lock_mask(locked, num_joints: int) -> np.ndarray:
    """(J,) bool of the locked joints, from indices or a (J,) bool mask."""
    locked = np.asarray(locked)
    if locked.dtype == bool:
        if locked.shape != (num_joints,):
            raise ValueError(f"a lock mask must have shape ({num_joints},)")
        return locked.copy()
    mask = np.zeros(num_joints, dtype=bool)
    indices = locked.astype(np.int64).ravel()
    if len(indices) and (indices.min() < 0 or indices.max() >= num_joints):
        raise ValueError(f"locked joints must lie in 0..{num_joints - 1}")
    mask[indices] = True
    return mask


# The last few trees, found again by the identity of the read-only positions they were
# built over (a rest mesh's vertices, a stroke's posed skin): not rebuilt per stroke.
_TREES: list[tuple[weakref.ref, cKDTree]] = []
_TREES_SIZE = 4


def _spatial(rig: Rig | None, points, num_vertices: int) -> tuple[cKDTree, np.ndarray]:
    """The tree over the measured positions and those (N, 3) float64 positions."""
    if points is None and rig is None:
        raise ValueError("painting weights without a rig needs the points to measure on")
    # A read-only array given again (a stroke repainted as it grows) finds its tree.
    vertices = rig.mesh.vertices if points is None else points
    if points is not None and (not isinstance(points, np.ndarray) or points.flags.writeable):
        vertices = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if len(vertices) != num_vertices:
            raise ValueError(f"{len(vertices)} points for {num_vertices} vertices")
        return cKDTree(vertices), vertices
    if len(vertices) != num_vertices:
        raise ValueError(f"{len(vertices)} points for {num_vertices} vertices")
    for held, tree in _TREES:
        if held() is vertices:
            return tree, tree.data
    tree = cKDTree(np.asarray(vertices, dtype=np.float64).reshape(-1, 3))
    _TREES.insert(0, (weakref.ref(vertices), tree))
    del _TREES[_TREES_SIZE:]
    return tree, tree.data


def _result(after, changed, largest, title, locks, passes) -> PaintResult:
    changed = np.asarray(changed, dtype=np.int64)
    changed.flags.writeable = False
    painted = [joint for joint, _ in passes]
    if all(locks[joint] for joint in painted):
        report = "the joint is locked: nothing painted"
    elif not len(changed):
        report = "nothing changed"
    else:
        report = (
            f"{plural(len(changed), 'vertex', 'vertices')} changed; largest weight change "
            f"{number(largest)}"
        )
        if len(set(painted)) > 1:
            report += f"; mirrored onto joint {painted[1]}"
    return PaintResult(after, changed, title, f"{title}: {report}")
