"""What is wrong with a rig's skin weights: structured findings, each pointing at vertices.

``diagnose(rig)`` returns a list of ``Finding``: a kind, a severity, the joint (if one
is at fault), the vertices involved and a one-line message. A kind with nothing to
report gives no finding, and no two findings are alike. Severities: "error" (skinning
goes wrong: lint exits 1), "warning" (a rigger would fix it), "info" (worth knowing, as
common in sound professional rigs: left out of lint's exit status).

A vertex weighted 1 to a node that is not a joint (``is_joint`` False: a rigid mesh
moving with its glTF node) is a sound rigid part, judged as any other. The kinds, in the
order they are reported:

- ``row-sum`` (error): rows whose weights sum to more than ``row_tolerance`` away from 1,
  or hold a weight that is not finite or is negative (its own finding). Unweighted rows
  are left to ``unweighted``. One finding for all such vertices.
- ``unweighted`` (error): vertices with no weight at all (skinning sends them to the
  origin). One finding.
- ``too-many-influences`` (warning): vertices with more than ``max_influences``
  non-zero weights (glTF players and game engines drop the rest). One finding.
- ``torn-seam`` (warning): vertices at the very position of another (a surface point
  that the exporter split at a UV or normal seam) whose weights differ from the other's
  by more than ``seam_tolerance`` for some joint: posed, the surface opens there. One
  finding.
- ``islands`` (warning): within each connected part of the mesh (``MeshAdjacency``:
  triangle edges, and vertices at the very same position, as glTF splits a mesh at its
  seams), each joint's vertices with w > epsilon split into connected regions. The
  region with the most weight is the joint's main one in that part; every other region
  whose largest weight reaches ``island_weight`` is cut off from it. A separate part
  (a joint cap, a rigid piece) is judged alone, so needing its own weighting is no
  island. One finding per joint, holding all its islands.
- ``distant-influence`` (warning): a vertex weighted to a joint (w > epsilon) lying
  farther from that joint's bones than ``distance_factor`` times the joint's median over
  all its weighted vertices, with w times that distance at least ``min_pull`` of the
  mesh's bounding-box diagonal (below, the pull is too weak to see). The bones are the
  segments parent -> joint and joint -> each child in the bind pose (the rest pose of a
  6.837 rig), the distance that to the nearest of them; a joint with no child has its
  parent's bone continue past it, as far again (``bone_segments``, ``bone_distances``).
  A node that is not a joint has no bone: it is not checked. One finding per joint.
- ``abrupt-gradient`` (info): mesh edges across which one joint's weight changes by
  more than ``gradient_threshold``. Low-poly and hard-surface rigs are weighted so on
  purpose; on a dense organic mesh it marks a crease. One finding per joint, holding
  both ends of every such edge.
- ``negligible-weights`` (info): vertices holding a weight w with 0 < w < epsilon, which
  costs an influence and moves the vertex by next to nothing. One finding.
- ``root-weight`` (info): vertices with weight on the root when it is a joint of the
  skin: normal in glTF, but a 6.837 ``.attach`` has no root column, so such weights
  save as ``.glb`` only. One finding, joint = root.

Findings come sorted by kind (as above), then by joint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse

from .. import native
from ..model.rig import Rig
from ..model.skeleton import Skeleton
from ..model.skin_weights import rows_off_one
from ._common import as_csr, count, entry_rows, number, plural, span, vertex_array
from .adjacency import MeshAdjacency, mesh_adjacency

KINDS = (
    "row-sum",
    "unweighted",
    "too-many-influences",
    "torn-seam",
    "islands",
    "distant-influence",
    "abrupt-gradient",
    "negligible-weights",
    "root-weight",
)
SEVERITIES = ("error", "warning", "info")
SEVERITY = {
    "row-sum": "error",
    "unweighted": "error",
    "too-many-influences": "warning",
    "torn-seam": "warning",
    "islands": "warning",
    "distant-influence": "warning",
    "abrupt-gradient": "info",
    "negligible-weights": "info",
    "root-weight": "info",
}
ERROR_KINDS = frozenset(kind for kind, severity in SEVERITY.items() if severity == "error")

# Distances below this fraction of the mesh's bounding-box diagonal count as zero when
# taking a joint's median (a median of 0 would flag every vertex off the bone).
DISTANCE_FLOOR = 1e-6


@dataclass(frozen=True, eq=False)
class Finding:
    """One problem found in the weights.

    kind:     one of KINDS.
    severity: "error", "warning" or "info" (SEVERITY[kind]).
    joint:    the joint at fault, or None when the finding is about rows.
    vertices: (K,) int64, sorted, read-only: every vertex involved.
    message:  one line for people, e.g. "joint l_elbow: 1 island of 37 vertices ...".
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


def to_json(
    rig_name: str | None, findings: list[Finding], skeleton: Skeleton | None = None
) -> dict:
    """The lint document: {"rig": name, "summary": {severity: count}, "findings": [each
    Finding's to_json(), with "joint_name" (None for no joint) when ``skeleton`` is
    given]}."""
    documents = []
    for finding in findings:
        document = finding.to_json()
        if skeleton is not None:
            joint = finding.joint
            document["joint_name"] = None if joint is None else skeleton.names[joint]
        documents.append(document)
    return {"rig": rig_name, "summary": severity_counts(findings), "findings": documents}


def severity_counts(findings: list[Finding]) -> dict[str, int]:
    """{"error": n, "warning": n, "info": n}."""
    return {severity: sum(f.severity == severity for f in findings) for severity in SEVERITIES}


def summary_text(findings: list[Finding]) -> str:
    """ "1 error, 3 warnings, 2 info"."""
    counts = severity_counts(findings)
    errors, warnings = counts["error"], counts["warning"]
    return (
        f"{errors} error{'' if errors == 1 else 's'}, "
        f"{warnings} warning{'' if warnings == 1 else 's'}, {counts['info']} info"
    )


def has_errors(findings: list[Finding]) -> bool:
    return any(finding.severity == "error" for finding in findings)


def _finding(kind: str, joint: int | None, vertices: np.ndarray, message: str) -> Finding:
    return Finding(kind, SEVERITY[kind], joint, vertex_array(vertices), message)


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
    min_pull: float = 0.01,
    gradient_threshold: float = 0.5,
    island_weight: float = 0.05,
    seam_tolerance: float = 0.01,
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
    if not (gradient_threshold > 0 and min_pull >= 0 and seam_tolerance >= 0):
        raise ValueError("gradient_threshold must be > 0, min_pull and seam_tolerance >= 0")
    if not island_weight >= 0:
        raise ValueError("island_weight must be >= 0")
    matrix = as_csr(rig.weights if weights is None else weights)
    if matrix.shape != (rig.num_vertices, rig.num_joints):
        raise ValueError(f"weights must have shape {(rig.num_vertices, rig.num_joints)}")
    if adjacency is None:
        adjacency = mesh_adjacency(rig.mesh)
    rows = entry_rows(matrix)
    findings = _row_findings(matrix, rows, max_influences, row_tolerance)
    # The geometric kinds look at sound weights only.
    sound = np.isfinite(matrix.data) & (matrix.data > 0)
    columns = _Columns(matrix, sound)
    findings += _seam_findings(columns, adjacency, seam_tolerance)
    findings += _island_findings(rig.skeleton, columns, adjacency, epsilon, island_weight)
    findings += _distance_findings(rig, columns, epsilon, distance_factor, min_pull)
    findings += _gradient_findings(rig.skeleton, columns, adjacency, gradient_threshold)
    findings += _negligible_findings(matrix, rows, epsilon)
    findings += _root_findings(rig.skeleton, matrix)
    return findings


# --- rows -----------------------------------------------------------------------


def _row_findings(matrix, rows, max_influences, row_tolerance) -> list[Finding]:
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
    off = rows_off_one(sums, row_tolerance) & (influences > 0) & ~bad_rows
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
    return findings


def _negligible_findings(matrix, rows, epsilon) -> list[Finding]:
    small = (matrix.data > 0) & (matrix.data < epsilon)
    if not small.any():
        return []
    vertices = np.zeros(matrix.shape[0], dtype=bool)
    vertices[rows[small]] = True
    message = (
        f"{plural(vertices.sum(), 'vertex', 'vertices')} "
        f"{'carries' if vertices.sum() == 1 else 'carry'} "
        f"{plural(small.sum(), 'weight')} below {number(epsilon)} that still "
        f"{'costs' if small.sum() == 1 else 'cost'} an influence"
    )
    return [_finding("negligible-weights", None, vertices, message)]


def _root_findings(skeleton: Skeleton, matrix) -> list[Finding]:
    root = skeleton.root
    if not skeleton.is_joint[root]:  # a carrier node's rigid parts are sound
        return []
    column = matrix[:, [root]].tocoo()
    weighted = column.row[column.data > 0]
    if len(weighted) == 0:
        return []
    largest = number(column.data.max())
    message = (
        f"root {joint_label(skeleton, root)} has weight on "
        f"{plural(len(weighted), 'vertex', 'vertices')} (up to {largest}): a 6.837 "
        ".attach has no root column, so these weights save as .glb only"
    )
    return [_finding("root-weight", root, weighted, message)]


# --- per joint ------------------------------------------------------------------


class _Columns:
    """The weights joint by joint: ``vertices(j)`` and ``values(j)`` are joint j's
    weighted vertices (ascending) and their weights, sound entries only (``by_vertex``
    the same as CSR); ``weight``
    is a (N,) float64 scratch column, zero between uses."""

    def __init__(self, matrix, sound: np.ndarray) -> None:
        self.num_vertices, self.num_joints = matrix.shape
        if not sound.all():  # a Rig's weights always are
            kept = np.concatenate([[0], np.cumsum(sound)])[matrix.indptr]
            matrix = scipy.sparse.csr_array(
                (matrix.data[sound], matrix.indices[sound], kept), shape=matrix.shape
            )
        self.by_vertex = matrix
        by_joint = matrix.tocsc()  # a linear pass; rows stay ascending within each column
        self._vertices = by_joint.indices  # int32 or int64, as scipy chose
        self._values = by_joint.data
        self._starts = by_joint.indptr
        self.weight = np.zeros(self.num_vertices)

    def vertices(self, joint: int) -> np.ndarray:
        return self._vertices[self._starts[joint] : self._starts[joint + 1]]

    def values(self, joint: int) -> np.ndarray:
        return self._values[self._starts[joint] : self._starts[joint + 1]]


def _island_findings(skeleton, columns: _Columns, adjacency, epsilon, island_weight):
    """Connected components of one graph whose nodes are the (vertex, joint) pairs with
    w > epsilon, two nodes joined when they share the joint and a mesh edge: each
    component is one island of one joint, inside one connected part of the mesh. In each
    (joint, part) the island with the most weight is the joint's main region there; the
    others whose largest weight reaches ``island_weight`` are strays: one finding per
    joint holds them all."""
    edge_counts, targets, node_joints, node_weights, node_vertices = [], [], [], [], []
    index = np.int64  # the union-find kernel's node numbers
    node = np.full(columns.num_vertices, -1, dtype=index)  # vertex -> node, per joint
    num_nodes = 0
    for joint in range(columns.num_joints):
        weighted = columns.values(joint) > epsilon
        vertices = columns.vertices(joint)[weighted]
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
        node_vertices.append(vertices)
        node_weights.append(columns.values(joint)[weighted])
        node_joints.append(joint)
        num_nodes += len(vertices)
    if num_nodes == 0:
        return []
    targets = np.concatenate(targets)
    indptr = np.concatenate([[0], np.cumsum(np.concatenate(edge_counts))])
    # Union-find (compiled): csgraph's undirected search would first transpose the
    # graph, the dearest step at a million vertices.
    num_islands, labels = native.graph_components(indptr, targets)
    # A joint's nodes are one run, and labels follow their lowest node: its islands are
    # the run's labels, from its first node's on. Most joints have one.
    run_starts = np.cumsum([0] + [len(v) for v in node_vertices])
    first_labels = np.append(labels[run_starts[:-1]], num_islands)
    findings = []
    for k in np.flatnonzero(np.diff(first_labels) > 1):
        local = labels[run_starts[k] : run_starts[k + 1]] - first_labels[k]
        finding = _joint_islands(
            skeleton, node_joints[k], node_vertices[k], node_weights[k], local,
            adjacency.parts, island_weight,
        )  # fmt: skip
        if finding is not None:
            findings.append(finding)
    return findings


def _joint_islands(skeleton, joint, vertices, weights, local, parts, island_weight):
    """The islands finding of one joint whose (K,) ascending ``vertices`` with their
    ``weights`` fall in islands 0..I-1 (``local`` (K,), numbered by lowest vertex), or
    None: per mesh part, every island but the one with the most weight (then the lowest
    vertex) whose largest weight reaches ``island_weight``."""
    num_islands = int(local.max()) + 1
    lowest = np.full(num_islands, len(vertices), dtype=np.int64)
    np.minimum.at(lowest, local, np.arange(len(vertices)))
    lowest = np.asarray(vertices, dtype=np.int64)[lowest]
    island_parts = parts[lowest]
    totals = np.bincount(local, weights=weights, minlength=num_islands)
    peaks = np.zeros(num_islands)
    np.maximum.at(peaks, local, weights)
    # The main island of each part: the most weight, then the lowest vertex.
    order = np.lexsort((lowest, -totals, island_parts))
    stray = np.zeros(num_islands, dtype=bool)
    stray[order[1:][island_parts[order[1:]] == island_parts[order[:-1]]]] = True
    stray &= peaks >= island_weight
    if not stray.any():
        return None
    sizes = np.bincount(local, minlength=num_islands)[stray]
    members = vertices[stray[local]]
    largest = sizes.max()
    sized = f"{span(sizes.min(), largest)} {'vertex' if largest == 1 else 'vertices'}"
    if len(sizes) > 1:
        sized += f" ({count(len(members))} in all)"
    message = (
        f"{joint_label(skeleton, joint)}: {plural(len(sizes), 'island')} of {sized}, "
        f"weighted up to {number(peaks[stray].max())}, cut off from its main region within "
        f"{'its' if len(sizes) == 1 else 'their'} mesh part"
    )
    return _finding("islands", joint, members, message)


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


def _distance_findings(rig: Rig, columns: _Columns, epsilon, distance_factor, min_pull):
    skeleton = rig.skeleton
    vertices = rig.mesh.vertices
    if len(vertices) == 0:
        return []
    diagonal = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    floor = DISTANCE_FLOOR * diagonal
    if not skeleton.is_joint.any():  # rigid parts only (a glTF file with no skin)
        return []
    bones = bone_segments(skeleton, bind_positions(rig))
    # Every true joint's bones: the bone a vertex lies by, whichever joint's it is.
    every = np.concatenate([bones[j] for j in np.flatnonzero(skeleton.is_joint)])
    findings = []
    for joint, segments in enumerate(bones):
        if not skeleton.is_joint[joint]:  # no bone: a rigid part's node
            continue
        values = columns.values(joint)
        weighted = values > epsilon
        if not weighted.any():
            continue
        values, weighted = values[weighted], columns.vertices(joint)[weighted]
        distances = bone_distances(vertices[weighted], segments[:, 0], segments[:, 1])
        median = max(float(np.median(distances)), floor)
        far = np.flatnonzero(
            (distances > distance_factor * median) & (values * distances >= min_pull * diagonal)
        )
        if len(far):  # far from its own bones, and as far from them than from another's
            nearest = bone_distances(vertices[weighted[far]], every[:, 0], every[:, 1])
            far = far[distances[far] > distance_factor * np.maximum(nearest, floor)]
        if not len(far):
            continue
        message = (
            f"{joint_label(skeleton, joint)}: {plural(len(far), 'vertex', 'vertices')} "
            f"more than {number(distance_factor)} × as far from its bones as its median vertex "
            f"({number(median)}) and as from the nearest bone, weighted up to "
            f"{number(values[far].max())}; the farthest at {number(distances[far].max())}"
        )
        findings.append(_finding("distant-influence", joint, weighted[far], message))
    return findings


def _seam_findings(columns: _Columns, adjacency, tolerance) -> list[Finding]:
    """Coincident vertex pairs (``adjacency.coincident``) whose weights differ by more
    than ``tolerance`` for some joint: both ends of each, one finding."""
    first, other = adjacency.coincident
    if len(first) == 0:
        return []
    difference = (columns.by_vertex[first] - columns.by_vertex[other]).tocsr()
    difference.data = np.abs(difference.data)
    largest = np.zeros(len(first))
    rows = entry_rows(difference)
    np.maximum.at(largest, rows, difference.data)
    torn = largest > tolerance
    if not torn.any():
        return []
    ends = vertex_array(np.concatenate([first[torn], other[torn]]))
    message = (
        f"{plural(len(ends), 'vertex', 'vertices')} on seams whose weights differ from "
        f"another vertex's at the same position (by up to {number(largest[torn].max())}): "
        "posed, the surface opens there"
    )
    return [_finding("torn-seam", None, ends, message)]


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
