"""What is wrong with a rig's skin weights: structured findings, each pointing at vertices.

``diagnose(rig)`` returns a list of ``Finding``: a kind, a severity, the joint (if one
is at fault), the vertices involved and a one-line message. A kind with nothing to
report gives no finding. The kinds, in the order they are reported:

- ``row-sum`` (error): rows whose weights sum to more than ``row_tolerance`` away from 1,
  or hold a weight that is not finite or is negative (its own finding). Unweighted rows
  are left to ``unweighted``. One finding for all such vertices.
- ``unweighted`` (error): vertices with no weight at all (skinning sends them to the
  origin). One finding.
- ``too-many-influences`` (warning): vertices with more than ``max_influences``
  non-zero weights. One finding.
- ``negligible-weights`` (warning): vertices holding a weight w with 0 < w < epsilon, which
  costs an influence and moves the vertex by next to nothing. One finding.
- ``root-weight`` (warning): vertices with weight on the root joint, which the 6.837
  format expects to be 0 (``.attach`` has no root column). One finding, joint = root;
  none when the root is not a joint (``is_joint`` False: a glTF rigid part's node).
- ``islands`` (warning): for each joint, its vertices with w > epsilon are split into
  connected components over the mesh's edges (``MeshAdjacency``: triangle edges, and
  vertices at the very same position, as glTF splits a mesh at its seams). Every
  component but the largest (ties: the one holding the lowest vertex index) is one
  finding, largest first. Past ``max_islands`` of them for one joint, the rest share one
  last finding, so a badly broken rig cannot bury the list under millions of findings.
- ``distant-influence`` (warning): a vertex weighted to a joint (w > epsilon) lying
  farther from that joint's bones than ``distance_factor`` times the joint's median over
  all its weighted vertices. The bones are the segments parent -> joint and joint -> each
  child in the bind pose (the rest pose of a 6.837 rig), the distance that to the
  nearest of them; a joint with no child has its parent's bone continue past it, as far
  again (``bone_segments``, ``bone_distances``). One finding per joint; none for a node
  that is not a joint (a glTF rigid part's node, weighted 1 over its part by design).
- ``abrupt-gradient`` (warning): mesh edges across which one joint's weight changes by
  more than ``gradient_threshold`` (a seam's coincident copies with different weights
  among them: posed, the seam opens). One finding per joint, holding both ends of every
  such edge.

Findings come sorted by kind (as above), then by joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse

from .. import native
from ..model.rig import Rig
from ..model.skeleton import Skeleton
from ._common import as_csr, count, entry_rows, number, plural, vertex_array
from .adjacency import MeshAdjacency, mesh_adjacency

KINDS = (
    "row-sum",
    "unweighted",
    "too-many-influences",
    "negligible-weights",
    "root-weight",
    "islands",
    "distant-influence",
    "abrupt-gradient",
)
ERROR_KINDS = frozenset({"row-sum", "unweighted"})

# Distances below this fraction of the mesh's bounding-box diagonal count as zero when
# taking a joint's median (a median of 0 would flag every vertex off the bone).
DISTANCE_FLOOR = 1e-6


@dataclass(frozen=True, eq=False)
class Finding:
    """One problem found in the weights.

    kind:     one of KINDS.
    severity: "error" (row-sum, unweighted) or "warning".
    joint:    the joint at fault, or None when the finding is about rows.
    vertices: (K,) int64, sorted, read-only: every vertex involved.
    message:  one line for people, e.g. "joint l_elbow: 37 vertices in an island ...".
    """

    kind: str
    severity: str
    joint: int | None
    vertices: np.ndarray
    message: str

    @property
    def num_vertices(self) -> int:
        return len(self.vertices)

    def to_json(self) -> dict:
        """{"kind", "severity", "joint", "vertices": [...], "message"}."""
        return {
            "kind": self.kind,
            "severity": self.severity,
            "joint": self.joint,
            "vertices": self.vertices.tolist(),
            "message": self.message,
        }


def to_json(rig_name: str | None, findings: list[Finding]) -> dict:
    """The lint document: {"rig": name, "findings": [each Finding's to_json()]}."""
    return {"rig": rig_name, "findings": [finding.to_json() for finding in findings]}


def has_errors(findings: list[Finding]) -> bool:
    return any(finding.severity == "error" for finding in findings)


def _finding(kind: str, joint: int | None, vertices: np.ndarray, message: str) -> Finding:
    severity = "error" if kind in ERROR_KINDS else "warning"
    return Finding(kind, severity, joint, vertex_array(vertices), message)


def joint_label(skeleton: Skeleton, joint: int) -> str:
    """ "joint l_elbow", or "joint 3" for a joint whose name is its default "joint 3"."""
    name = skeleton.names[joint]
    return name if name == f"joint {joint}" else f"joint {name}"


def diagnose(
    rig: Rig,
    *,
    max_influences: int = 4,
    epsilon: float = 1e-3,
    row_tolerance: float = 1e-3,
    distance_factor: float = 3.0,
    gradient_threshold: float = 0.5,
    max_islands: int = 100,
    weights=None,
    adjacency: MeshAdjacency | None = None,
) -> list[Finding]:
    """Every finding (see the module's docstring) for the rig's (N, J) weights, or for
    ``weights`` given instead (same shape: weights not yet bound to a Rig; these may hold
    NaN or negative values, which a Rig refuses). ``adjacency`` defaults to the rig
    mesh's, built once per mesh and kept."""
    if max_influences < 1:
        raise ValueError(f"max_influences must be at least 1, not {max_influences}")
    if not (epsilon >= 0 and row_tolerance >= 0 and distance_factor > 0):
        raise ValueError("epsilon and row_tolerance must be >= 0, distance_factor > 0")
    if not gradient_threshold > 0 or max_islands < 1:
        raise ValueError("gradient_threshold must be > 0 and max_islands at least 1")
    matrix = as_csr(rig.weights if weights is None else weights)
    if matrix.shape != (rig.num_vertices, rig.num_joints):
        raise ValueError(f"weights must have shape {(rig.num_vertices, rig.num_joints)}")
    if adjacency is None:
        adjacency = mesh_adjacency(rig.mesh)
    rows = entry_rows(matrix)
    findings = _row_findings(matrix, rows, max_influences, epsilon, row_tolerance)
    findings += _root_findings(rig.skeleton, matrix)
    # The geometric kinds look at sound weights only.
    sound = np.isfinite(matrix.data) & (matrix.data > 0)
    columns = _Columns(matrix, sound)
    findings += _island_findings(rig.skeleton, columns, adjacency, epsilon, max_islands)
    findings += _distance_findings(rig, columns, epsilon, distance_factor)
    findings += _gradient_findings(rig.skeleton, columns, adjacency, gradient_threshold)
    return findings


# --- rows -----------------------------------------------------------------------


def _row_findings(matrix, rows, max_influences, epsilon, row_tolerance) -> list[Finding]:
    num_vertices = matrix.shape[0]
    data = matrix.data
    influences = np.diff(matrix.indptr)
    findings = []
    unsound = ~(np.isfinite(data) & (data >= 0))
    bad_rows = np.zeros(num_vertices, dtype=bool)
    bad_rows[rows[unsound]] = True
    if bad_rows.any():
        findings.append(
            _finding(
                "row-sum",
                None,
                bad_rows,
                f"{plural(bad_rows.sum(), 'vertex', 'vertices')} "
                f"{'holds' if bad_rows.sum() == 1 else 'hold'} weights that are not finite "
                "or are negative",
            )
        )
    if bad_rows.any():
        sums = np.bincount(rows[~unsound], weights=data[~unsound], minlength=num_vertices)
    else:  # as a Rig's weights always are: no copies of the sound ones
        sums = np.bincount(rows, weights=data, minlength=num_vertices)
    off = (np.abs(sums - 1.0) > row_tolerance) & (influences > 0) & ~bad_rows
    if off.any():
        findings.append(
            _finding(
                "row-sum",
                None,
                off,
                f"{plural(off.sum(), 'vertex', 'vertices')} whose weights do not sum to 1 "
                f"(within {number(row_tolerance)}): sums from {number(sums[off].min())} "
                f"to {number(sums[off].max())}",
            )
        )
    unweighted = influences == 0
    if unweighted.any():
        findings.append(
            _finding(
                "unweighted",
                None,
                unweighted,
                f"{plural(unweighted.sum(), 'vertex', 'vertices')} with no weight at all "
                "(skinning sends them to the origin)",
            )
        )
    many = influences > max_influences
    if many.any():
        findings.append(
            _finding(
                "too-many-influences",
                None,
                many,
                f"{plural(many.sum(), 'vertex', 'vertices')} with more than "
                f"{max_influences} influences (up to {influences.max()})",
            )
        )
    small = (data > 0) & (data < epsilon)
    if small.any():
        vertices = np.zeros(num_vertices, dtype=bool)
        vertices[rows[small]] = True
        findings.append(
            _finding(
                "negligible-weights",
                None,
                vertices,
                f"{plural(vertices.sum(), 'vertex', 'vertices')} "
                f"{'carries' if vertices.sum() == 1 else 'carry'} "
                f"{plural(small.sum(), 'weight')} below {number(epsilon)} that still "
                f"{'costs' if small.sum() == 1 else 'cost'} an influence",
            )
        )
    return findings


def _root_findings(skeleton: Skeleton, matrix) -> list[Finding]:
    root = skeleton.root
    if not skeleton.is_joint[root]:
        return []  # a glTF node, not a joint: a rigid part's weight 1 on it is the file's
    column = matrix[:, [root]].tocoo()
    weighted = column.row[column.data > 0]
    if len(weighted) == 0:
        return []
    largest = number(column.data.max())
    message = (
        f"root {joint_label(skeleton, root)} has weight on "
        f"{plural(len(weighted), 'vertex', 'vertices')} (up to {largest}); the 6.837 "
        "format expects none (.attach has no root column)"
    )
    return [_finding("root-weight", root, weighted, message)]


# --- per joint ------------------------------------------------------------------


class _Columns:
    """The weights joint by joint: ``vertices(j)`` and ``values(j)`` are joint j's
    weighted vertices (ascending) and their weights, sound entries only; ``weight``
    is a (N,) float64 scratch column, zero between uses."""

    def __init__(self, matrix, sound: np.ndarray) -> None:
        self.num_vertices, self.num_joints = matrix.shape
        if not sound.all():  # a Rig's weights always are
            kept = np.concatenate([[0], np.cumsum(sound)])[matrix.indptr]
            matrix = scipy.sparse.csr_array(
                (matrix.data[sound], matrix.indices[sound], kept), shape=matrix.shape
            )
        by_joint = matrix.tocsc()  # a linear pass; rows stay ascending within each column
        self._vertices = by_joint.indices  # int32 or int64, as scipy chose
        self._values = by_joint.data
        self._starts = by_joint.indptr
        self.weight = np.zeros(self.num_vertices)

    def vertices(self, joint: int) -> np.ndarray:
        return self._vertices[self._starts[joint] : self._starts[joint + 1]]

    def values(self, joint: int) -> np.ndarray:
        return self._values[self._starts[joint] : self._starts[joint + 1]]


def _island_findings(skeleton, columns: _Columns, adjacency, epsilon, max_islands):
    """Connected components of one graph whose nodes are the (vertex, joint) pairs with
    w > epsilon, two nodes joined when they share the joint and a mesh edge: each
    component is one island of one joint."""
    edge_counts, targets, node_joints = [], [], []
    node_vertices: dict[int, np.ndarray] = {}  # joint -> its nodes' vertices, ascending
    first_node: dict[int, int] = {}
    index = np.int64  # the union-find kernel's node numbers
    node = np.full(columns.num_vertices, -1, dtype=index)  # vertex -> node, per joint
    num_nodes = 0
    for joint in range(columns.num_joints):
        vertices = columns.vertices(joint)[columns.values(joint) > epsilon]
        if len(vertices) < 2:
            continue
        node[vertices] = np.arange(num_nodes, num_nodes + len(vertices), dtype=index)
        # Each edge once (the components need no more): towards the higher vertex. The
        # nodes ascend with their vertices, so these are the graph's CSR rows in order.
        counts, neighbour = adjacency.neighbour_runs(vertices, higher=True)
        neighbour = node[neighbour]
        inside = neighbour >= 0
        kept = np.concatenate([[0], np.cumsum(inside)])
        run_ends = np.cumsum(counts)
        edge_counts.append(kept[run_ends] - kept[run_ends - counts])
        targets.append(neighbour[inside])
        node[vertices] = -1
        node_vertices[joint], first_node[joint] = vertices, num_nodes
        node_joints.append(np.full(len(vertices), joint))
        num_nodes += len(vertices)
    if num_nodes == 0:
        return []
    targets = np.concatenate(targets)
    indptr = np.concatenate([[0], np.cumsum(np.concatenate(edge_counts))])
    # Union-find (compiled): csgraph's undirected search would first transpose the
    # graph, the dearest step at a million vertices.
    num_islands, labels = native.graph_components(indptr, targets)
    island_joints = np.empty(num_islands, dtype=np.int64)
    island_joints[labels] = np.concatenate(node_joints)  # one joint per island
    per_joint = np.bincount(island_joints, minlength=columns.num_joints)
    findings = []
    for joint in np.flatnonzero(per_joint > 1):
        # The joint's nodes are one run: its islands are the labels in that run.
        first, vertices = first_node[joint], node_vertices[joint]
        local = labels[first : first + len(vertices)]
        members = np.argsort(local, kind="stable")  # island by island, vertices ascending
        grouped = local[members]
        starts = np.flatnonzero(np.concatenate([[True], grouped[1:] != grouped[:-1]]))
        sizes = np.diff(np.append(starts, len(grouped)))
        islands = grouped[starts]
        # Largest first; among equals, the one holding the lowest vertex.
        ranked = np.lexsort((vertices[members[starts]], -sizes))
        label = joint_label(skeleton, int(joint))
        summary = (
            f"{count(len(islands))} separate islands; the largest holds {count(sizes[ranked[0]])}"
        )
        for island in ranked[1 : max_islands + 1]:
            message = (
                f"{label}: {plural(sizes[island], 'vertex', 'vertices')} in an island apart "
                f"from the rest ({summary})"
            )
            island_vertices = vertices[members[starts[island] : starts[island] + sizes[island]]]
            findings.append(_finding("islands", int(joint), island_vertices, message))
        rest = ranked[max_islands + 1 :]
        if len(rest):
            in_rest = np.zeros(num_islands, dtype=bool)
            in_rest[islands[rest]] = True
            mask = in_rest[local]
            message = (
                f"{label}: {plural(mask.sum(), 'more vertex', 'more vertices')} in "
                f"{plural(len(rest), 'further island')} of at most "
                f"{plural(sizes[rest].max(), 'vertex', 'vertices')} ({summary})"
            )
            findings.append(_finding("islands", int(joint), vertices[mask], message))
    return findings


def bind_positions(rig: Rig) -> np.ndarray:
    """Where each joint sits in the mesh's space: the translation of the inverse of its
    inverse bind matrix, (J, 3) float64 (the rest pose's joint positions for a rig with
    the default bind matrices, as every 6.837 rig has)."""
    return np.linalg.inv(rig.inverse_bind_matrices)[:, :3, 3]


def bone_segments(skeleton: Skeleton, positions: np.ndarray) -> list[np.ndarray]:
    """Each joint's bones as (K, 2, 3) segments (start, end) at the (J, 3) joint
    ``positions``: parent -> joint and joint -> each child, only between two true joints
    (``is_joint``; a glTF carrier node has no bone in the skin's space). A joint with no
    child continues its parent's bone past itself, as far again (a 6.837 arm ends at the
    elbow, the forearm hanging off it). A joint with no bone at all gets its point."""
    pairs = skeleton.bone_pairs
    pairs = pairs[skeleton.is_joint[pairs[:, 0]] & skeleton.is_joint[pairs[:, 1]]]
    segments = []
    for joint in range(skeleton.num_joints):
        own = pairs[(pairs[:, 0] == joint) | (pairs[:, 1] == joint)]
        found = [positions[own[:, 0]], positions[own[:, 1]]]
        from_parent = own[own[:, 1] == joint]
        if len(from_parent) and len(own) == 1:  # a leaf: its bone runs on
            parent = positions[from_parent[0, 0]]
            found = [
                np.concatenate([found[0], positions[[joint]]]),
                np.concatenate([found[1], [2 * positions[joint] - parent]]),
            ]
        if not len(own):
            found = [positions[[joint]], positions[[joint]]]
        segments.append(np.stack(found, axis=1))
    return segments


def bone_distances(points: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """Distance from each of (n, 3) ``points`` to the nearest of K segments from (K, 3)
    ``starts`` to (K, 3) ``ends``: (n,) float64. A segment may be a single point.

    A vertex's distance to its joint's bone is this, over the segments of
    ``bone_segments`` at ``bind_positions``: the rest pose, for 6.837 rigs. Accurate to
    about 1e-9 of the bones' size (plenty to compare distances with their median).
    """
    # Per segment a + t d: with o = p - a, the nearest point has t = clip(o.d / d.d, 0, 1)
    # and |o - t d|^2 = o.o - 2 t o.d + t^2 d.d; o.o and o.d come from dot products of p,
    # so no (n, 3) array is made per segment. Measured from the first start, so that the
    # cancellation in o.o - ... is relative to the bones' size, not the file's origin.
    origin = starts[0]
    points, starts, ends = points - origin, starts - origin, ends - origin
    squared = np.einsum("nc,nc->n", points, points)
    nearest2 = np.full(len(points), np.inf)
    for start, end in zip(starts, ends, strict=True):
        direction = end - start
        length2 = float(direction @ direction)
        offset2 = squared - 2.0 * (points @ start) + float(start @ start)
        if length2 > 0:
            along = points @ direction - float(start @ direction)
            t = np.clip(along / length2, 0.0, 1.0)
            offset2 += t * (t * length2 - 2.0 * along)
        np.minimum(nearest2, offset2, out=nearest2)
    return np.sqrt(np.maximum(nearest2, 0.0))


def _distance_findings(rig: Rig, columns: _Columns, epsilon, distance_factor):
    skeleton = rig.skeleton
    vertices = rig.mesh.vertices
    if len(vertices) == 0:
        return []
    floor = DISTANCE_FLOOR * float(np.linalg.norm(np.ptp(vertices, axis=0)))
    findings = []
    for joint, segments in enumerate(bone_segments(skeleton, bind_positions(rig))):
        if not skeleton.is_joint[joint]:
            continue  # a glTF rigid part's node: weight 1 on the part by construction
        weighted = columns.vertices(joint)[columns.values(joint) > epsilon]
        if len(weighted) == 0:
            continue
        distances = bone_distances(vertices[weighted], segments[:, 0], segments[:, 1])
        median = max(float(np.median(distances)), floor)
        far = distances > distance_factor * median
        if not far.any():
            continue
        message = (
            f"{joint_label(skeleton, joint)}: {plural(far.sum(), 'vertex', 'vertices')} "
            f"farther from its bone than {number(distance_factor)} × its median distance "
            f"({number(median)}); the farthest at {number(distances.max())}"
        )
        findings.append(_finding("distant-influence", joint, weighted[far], message))
    return findings


def _gradient_findings(skeleton, columns: _Columns, adjacency, threshold):
    """A jump of more than ``threshold`` >= 0 has its larger end above it: each joint's
    weights above the threshold are checked against their neighbours'."""
    findings = []
    weight = columns.weight
    for joint in range(columns.num_joints):
        vertices, values = columns.vertices(joint), columns.values(joint)
        high = vertices[values > threshold]
        if len(high) == 0:
            continue
        weight[vertices] = values
        source, neighbour = adjacency.neighbours_of(high)
        jumps = weight[source] - weight[neighbour]
        steep = jumps > threshold  # each steep edge once, from its larger end
        weight[vertices] = 0.0
        if not steep.any():
            continue
        ends = vertex_array(np.concatenate([source[steep], neighbour[steep]]))
        message = (
            f"{joint_label(skeleton, joint)}: weight jumps by more than {number(threshold)} "
            f"across {plural(steep.sum(), 'edge')} (up to {number(jumps[steep].max())}), "
            f"at {plural(len(ends), 'vertex', 'vertices')}"
        )
        findings.append(_finding("abrupt-gradient", joint, ends, message))
    return findings
