"""A small strip rig with clean weights for the weight tools' tests (and its 6.837 files),
faults to plant in it, and plain references of the diagnostics and repairs, written from
their definitions (per-vertex and per-edge Python loops; nothing here imports
skeleton_core.weights)."""

from __future__ import annotations

import math
from collections import deque
from pathlib import Path

import numpy as np

from skeleton_core import Mesh, Rig, Skeleton, write_attach, write_obj, write_skel
from skeleton_core.model.mesh import MeshPart

COLUMNS, ROWS = 4, 12  # vertex (row r, column c) sits at (c, r, 0)

# Each row's weights on (hip, knee, ankle): steps of 0.25, so no edge jumps by 0.5.
ROW_WEIGHTS = [
    (1, 0, 0),
    (1, 0, 0),
    (1, 0, 0),
    (1, 0, 0),
    (0.75, 0.25, 0),
    (0.5, 0.5, 0),
    (0.25, 0.75, 0),
    (0, 1, 0),
    (0, 1, 0),
    (0, 0.75, 0.25),
    (0, 0.5, 0.5),
    (0, 0.25, 0.75),
]
ROOT, HIP, KNEE, ANKLE = 0, 1, 2, 3


def vertex(row: int, column: int) -> int:
    return row * COLUMNS + column


def strip_rig(weights: np.ndarray | None = None) -> Rig:
    """A 4 x 12 grid of vertices in the z = 0 plane (x = column, y = row), two triangles
    per quad split along (r, c)-(r+1, c+1), bound to root (y = -1) > hip (y = 0) > knee
    (y = 6) > ankle (y = 11), all at x = 1.5. ``weights`` (48, 4) default to ROW_WEIGHTS,
    whose diagnosis finds nothing."""
    vertices = np.array([(c, r, 0.0) for r in range(ROWS) for c in range(COLUMNS)], dtype=float)
    faces = []
    for r in range(ROWS - 1):
        for c in range(COLUMNS - 1):
            a, b = vertex(r, c), vertex(r, c + 1)
            d, e = vertex(r + 1, c), vertex(r + 1, c + 1)
            faces += [(a, b, e), (a, e, d)]
    skeleton = Skeleton(
        [[1.5, -1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 6.0, 0.0], [0.0, 5.0, 0.0]],
        [-1, 0, 1, 2],
        ["root", "hip", "knee", "ankle"],
    )
    if weights is None:
        weights = clean_weights()
    return Rig(skeleton, Mesh(vertices, faces), weights, name="Strip")


def write_rig(folder: Path, rig, name: str = "Strip") -> Path:
    """``rig`` as a 6.837 rig's three files in ``folder``; its base path."""
    folder.mkdir(parents=True, exist_ok=True)
    base = folder / name
    write_skel(f"{base}.skel", rig.skeleton)
    write_obj(f"{base}.obj", rig.mesh)
    write_attach(f"{base}.attach", rig)
    return base


def clean_weights() -> np.ndarray:
    """(48, 4) ROW_WEIGHTS, root column zero."""
    weights = np.zeros((ROWS * COLUMNS, 4))
    for r, row in enumerate(ROW_WEIGHTS):
        for c in range(COLUMNS):
            weights[vertex(r, c), 1:] = row
    return weights


# --- references: diagnostics -------------------------------------------------------


def first_copies(positions, groups=None) -> dict[int, int]:
    """Each vertex at the very position of a lower-index one (of the same group, when
    ``groups`` is given): {vertex: the lowest-index vertex there}."""
    first: dict[tuple, int] = {}
    copies = {}
    for i, point in enumerate(np.asarray(positions, dtype=float).tolist()):
        key = (*(x + 0.0 for x in point), None if groups is None else int(groups[i]))
        if key in first:
            copies[i] = first[key]
        else:
            first[key] = i
    return copies


def mesh_edges(faces, positions=None, groups=None) -> set[tuple[int, int]]:
    """Every edge once as (a, b), a < b; a degenerate triangle's repeat adds none. With
    (N, 3) ``positions``, each vertex at the very position of a lower-index one (of the
    same group, with ``groups``) is also joined to the lowest of them."""
    edges = set()
    for face in np.asarray(faces).tolist():
        for k in range(3):
            a, b = face[k], face[(k + 1) % 3]
            if a != b:
                edges.add((min(a, b), max(a, b)))
    if positions is not None:
        for i, first in first_copies(positions, groups).items():
            edges.add((first, i))
    return edges


def neighbour_lists(faces, num_vertices: int, positions=None, groups=None) -> list[list[int]]:
    neighbours: list[set[int]] = [set() for _ in range(num_vertices)]
    for a, b in mesh_edges(faces, positions, groups):
        neighbours[a].add(b)
        neighbours[b].add(a)
    return [sorted(n) for n in neighbours]


def part_groups(mesh: Mesh) -> np.ndarray | None:
    """(N,) each vertex's mesh part, or None for a mesh of one part."""
    if len(mesh.parts) == 1:
        return None
    return np.concatenate(
        [np.full(p.vertex_stop - p.vertex_start, k) for k, p in enumerate(mesh.parts)]
    )


def regions(inside: set[int], neighbours) -> list[list[int]]:
    """The connected regions of the vertex set ``inside`` (breadth-first), each sorted,
    in the order of their lowest vertex."""
    seen: set[int] = set()
    found = []
    for start in sorted(inside):
        if start in seen:
            continue
        seen.add(start)
        queue, region = deque([start]), []
        while queue:
            v = queue.popleft()
            region.append(v)
            for n in neighbours[v]:
                if n in inside and n not in seen:
                    seen.add(n)
                    queue.append(n)
        found.append(sorted(region))
    return found


def reference_row_kinds(weights, max_influences=4, epsilon=1e-3, tolerance=1e-3) -> dict:
    """Vertex sets of the per-vertex kinds, one vertex at a time."""
    weights = np.asarray(weights, dtype=float)
    found = {k: [] for k in ("row-sum", "unweighted", "too-many-influences", "negligible")}
    for i, row in enumerate(weights.tolist()):
        nonzero = [w for w in row if w != 0]
        if not nonzero:
            found["unweighted"].append(i)
            continue
        if abs(sum(nonzero) - 1) > tolerance:
            found["row-sum"].append(i)
        if len(nonzero) > max_influences:
            found["too-many-influences"].append(i)
        if any(0 < w < epsilon for w in nonzero):
            found["negligible"].append(i)
    return found


def reference_islands(
    weights, faces, epsilon=1e-3, positions=None, groups=None, island_weight=0.05
) -> dict[int, list[int]]:
    """Each joint's islands: its regions of w > epsilon (breadth-first over mesh edges),
    judged within each connected mesh part: there, the region with the most weight (then
    the lowest vertex) is the main one, every other holding a weight of at least
    ``island_weight`` an island. {joint: every island vertex, sorted}."""
    weights = np.asarray(weights, dtype=float)
    neighbours = neighbour_lists(faces, len(weights), positions, groups)
    part_of = {}
    for k, part in enumerate(regions(set(range(len(weights))), neighbours)):
        part_of.update(dict.fromkeys(part, k))
    islands = {}
    for joint in range(weights.shape[1]):
        inside = {i for i in range(len(weights)) if weights[i, joint] > epsilon}
        by_part: dict[int, list[list[int]]] = {}
        for region in regions(inside, neighbours):
            by_part.setdefault(part_of[region[0]], []).append(region)
        stray = []
        for found in by_part.values():
            found.sort(key=lambda r: (-sum(weights[v, joint] for v in r), r[0]))
            for region in found[1:]:
                if max(weights[v, joint] for v in region) >= island_weight:
                    stray += region
        if stray:
            islands[joint] = sorted(stray)
    return islands


def reference_torn(weights, positions, groups=None, tolerance=0.01) -> list[int]:
    """Every vertex whose weights differ, for some joint by more than ``tolerance``, from
    those of the lowest-index vertex at its position (of its group), and that vertex."""
    weights = np.asarray(weights, dtype=float)
    torn = set()
    for i, first in first_copies(positions, groups).items():
        if max(abs(a - b) for a, b in zip(weights[i], weights[first], strict=True)) > tolerance:
            torn.update((i, first))
    return sorted(torn)


def point_segment_distance(p, a, b) -> float:
    """Euclidean distance from point p to the segment a-b (a point if a == b)."""
    ab = [b[k] - a[k] for k in range(3)]
    ap = [p[k] - a[k] for k in range(3)]
    length2 = sum(x * x for x in ab)
    t = 0.0 if length2 == 0 else max(0.0, min(1.0, sum(ap[k] * ab[k] for k in range(3)) / length2))
    return math.dist(p, [a[k] + t * ab[k] for k in range(3)])


def reference_distant(
    rig: Rig, weights, epsilon=1e-3, factor=3.0, min_pull=0.01
) -> dict[int, list[int]]:
    """Per joint, its weighted vertices (w > epsilon) farther from its bones (parent ->
    joint, joint -> each child, at the rest pose; a childless joint's bone continues past
    it as far again) than factor times the median of those distances and than factor
    times their distance to the nearest bone of any joint, with w times the distance at
    least min_pull of the mesh's bounding-box diagonal. Bones join true joints
    (``is_joint``) only; a node that is not one is not checked. The bind pose must be
    the rest pose."""
    weights = np.asarray(weights, dtype=float)
    skeleton = rig.skeleton
    at = skeleton.rest_world_transforms[:, :3, 3].tolist()
    points = rig.mesh.vertices.tolist()
    diagonal = float(np.linalg.norm(np.ptp(rig.mesh.vertices, axis=0)))
    is_joint = skeleton.is_joint.tolist()
    bones_of = []
    for joint in range(skeleton.num_joints):
        # Bones join two true joints; a node that is not one has none.
        parent = int(skeleton.parents[joint])
        parent = parent if parent >= 0 and is_joint[parent] else -1
        children = [c for c in skeleton.children[joint] if is_joint[c]]
        bones = [(at[parent], at[joint])] if parent >= 0 else []
        bones += [(at[joint], at[child]) for child in children]
        if parent >= 0 and not children:
            bones.append((at[joint], [2 * at[joint][k] - at[parent][k] for k in range(3)]))
        bones_of.append((bones or [(at[joint], at[joint])]) if is_joint[joint] else [])
    every = [bone for bones in bones_of for bone in bones]
    found = {}
    for joint in range(skeleton.num_joints):
        weighted = [i for i in range(len(points)) if weights[i, joint] > epsilon]
        if not is_joint[joint]:  # a rigid part's node: not checked
            continue
        distances = [
            min(point_segment_distance(points[i], a, b) for a, b in bones_of[joint])
            for i in weighted
        ]
        if not distances:
            continue
        median = float(np.median(distances))
        far = []
        for i, d in zip(weighted, distances, strict=True):
            nearest = min(point_segment_distance(points[i], a, b) for a, b in every)
            pull = weights[i, joint] * d
            if d > factor * median and d > factor * nearest and pull >= min_pull * diagonal:
                far.append(i)
        if far:
            found[joint] = far
    return found


def reference_gradient(weights, faces, threshold=0.5, positions=None, groups=None) -> dict:
    """Per joint, both ends of every edge across which its weight changes by more than
    ``threshold``, sorted: {joint: vertices}."""
    weights = np.asarray(weights, dtype=float)
    found: dict[int, set[int]] = {}
    for a, b in mesh_edges(faces, positions, groups):
        for joint in range(weights.shape[1]):
            if abs(weights[a, joint] - weights[b, joint]) > threshold:
                found.setdefault(joint, set()).update((a, b))
    return {joint: sorted(vertices) for joint, vertices in found.items()}


# --- references: repairs -----------------------------------------------------------


def normalized_row(row: list[float]) -> list[float]:
    total = 0.0
    for w in row:  # left to right, as a sum of the row's entries
        if w != 0:
            total += w
    return [w / total for w in row] if total > 0 else row


def reference_normalize(weights, selected) -> np.ndarray:
    out = np.array(weights, dtype=float)
    for i in range(len(out)):
        if selected[i]:
            out[i] = normalized_row(out[i].tolist())
    return out


def reference_clean(weights, epsilon, selected) -> np.ndarray:
    out = np.array(weights, dtype=float)
    for i in range(len(out)):
        if not selected[i]:
            continue
        row = out[i].tolist()
        nonzero = [j for j, w in enumerate(row) if w != 0]
        total = 0.0
        for j in nonzero:  # left to right
            total += row[j]
        keep = [j for j in nonzero if row[j] >= epsilon * total]
        if nonzero and not keep:  # all small: the largest stays (the first of equals)
            keep = [max(nonzero, key=lambda j: (row[j], -j))]
        out[i] = normalized_row([row[j] if j in keep else 0.0 for j in range(len(row))])
    return out


def reference_limit(weights, k, selected) -> np.ndarray:
    out = np.array(weights, dtype=float)
    for i in range(len(out)):
        if not selected[i]:
            continue
        row = out[i].tolist()
        nonzero = [j for j, w in enumerate(row) if w != 0]
        keep = sorted(nonzero, key=lambda j: (-row[j], j))[:k]
        out[i] = normalized_row([row[j] if j in keep else 0.0 for j in range(len(row))])
    return out


def reference_smooth(
    weights, faces, iterations, joint, selected, factor=0.5, positions=None
) -> np.ndarray:
    """Jacobi steps w_ij += factor (mean of the neighbours' w_nj - w_ij) for selected
    vertices with neighbours, for ``joint`` or every joint; then the selected rows are
    normalised."""
    current = np.array(weights, dtype=float)
    neighbours = neighbour_lists(faces, len(current), positions)
    joints = range(current.shape[1]) if joint is None else [joint]
    for _ in range(iterations):
        previous = current.copy()
        for i in range(len(current)):
            if not selected[i] or not neighbours[i]:
                continue
            for j in joints:
                mean = sum(previous[n, j] for n in neighbours[i]) / len(neighbours[i])
                current[i, j] = previous[i, j] + factor * (mean - previous[i, j])
    return reference_normalize(current, selected)


def split_at_row(rig: Rig, row: int) -> tuple[Mesh, np.ndarray]:
    """The strip's mesh cut along ``row``: the faces above it use copies of its vertices
    (appended after the others, at the same positions), as a glTF file splits a mesh at
    a UV seam. Returns the mesh and (N + COLUMNS,) the original vertex of each."""
    source = np.concatenate([np.arange(rig.num_vertices), [vertex(row, c) for c in range(COLUMNS)]])
    copies = {vertex(row, c): rig.num_vertices + c for c in range(COLUMNS)}
    faces = []
    for face in rig.mesh.faces.tolist():
        above = max(v // COLUMNS for v in face) > row
        faces.append([copies.get(v, v) if above else v for v in face])
    return Mesh(rig.mesh.vertices[source], np.array(faces)), source


# --- real-world rigs -----------------------------------------------------------------


def whole_scene_rig(path) -> Rig:
    """A glTF file's default scene as one rig, read with the plain reference reader
    (tests/gltf_reference.py), as the spec's node hierarchy poses it: every node a node
    of the skeleton (``is_joint`` where some skin binds it), every mesh node's triangles
    in the mesh, at the rest pose. A skinned vertex keeps its skin's weights (on nodes);
    every other mesh node's vertices are weighted 1 to that node, which moves them
    rigidly. The bind pose is the rest pose (inverse bind matrices: the inverse rest
    world transforms), so a skinned vertex sits at sum_j w_j G_j IBM_j v."""
    import gltf_reference as ref

    document, buffers = ref.load(path)
    nodes = document["nodes"]
    scene = document["scenes"][document.get("scene", 0)]
    order: list[int] = []

    def visit(node: int) -> None:
        order.append(node)
        for child in nodes[node].get("children", []):
            visit(child)

    for root in scene["nodes"]:
        visit(root)
    # A single root: the scene itself when it has several.
    several = len(scene["nodes"]) > 1
    index = {node: k + several for k, node in enumerate(order)}
    parent_of = {c: i for i, n in enumerate(nodes) for c in n.get("children", [])}
    parents = [-1] * several + [index.get(parent_of.get(n), 0 if several else -1) for n in order]
    joints = {j for skin in document.get("skins", []) for j in skin["joints"]}
    globals_ = ref.global_matrices(document)
    offsets = [[0.0, 0.0, 0.0]] * several + [list(globals_[n][:3, 3]) for n in order]
    # Offsets only name where nodes are; the inverse bind matrices carry the transforms.
    for k, node in enumerate(order):
        above = parent_of.get(node)
        if above is not None:
            offsets[k + several] = list(globals_[node][:3, 3] - globals_[above][:3, 3])
    num_nodes = len(order) + several
    names = ["scene"] * several + [nodes[n].get("name", f"node {n}") for n in order]
    is_joint = [False] * several + [n in joints for n in order]
    skeleton = Skeleton(offsets, parents, names, is_joint=is_joint)
    inverse_binds = np.stack([np.eye(4)] * several + [np.linalg.inv(globals_[n]) for n in order])
    positions, faces, rows = [], [], []
    for node in order:
        spec = nodes[node]
        if "mesh" not in spec:
            continue
        for primitive in document["meshes"][spec["mesh"]]["primitives"]:
            attributes = primitive["attributes"]
            points = np.array(ref.accessor(document, buffers, attributes["POSITION"]))
            start = sum(len(p) for p in positions)
            if "indices" in primitive:
                flat = [int(i[0]) for i in ref.accessor(document, buffers, primitive["indices"])]
            else:
                flat = list(range(len(points)))
            faces.append(np.array(flat).reshape(-1, 3) + start)
            weights = np.zeros((len(points), num_nodes))
            if "skin" in spec:
                skin = document["skins"][spec["skin"]]
                binds = [np.eye(4)] * len(skin["joints"])
                if "inverseBindMatrices" in skin:
                    flat_binds = ref.accessor(document, buffers, skin["inverseBindMatrices"])
                    binds = [np.array(m).reshape(4, 4).T for m in flat_binds]
                sets = 0
                while f"JOINTS_{sets}" in attributes:
                    sets += 1
                skinned = np.zeros((len(points), 4))
                for s in range(sets):
                    js = ref.accessor(document, buffers, attributes[f"JOINTS_{s}"])
                    ws = ref.accessor(document, buffers, attributes[f"WEIGHTS_{s}"])
                    for i in range(len(points)):
                        for c in range(4):
                            if ws[i][c]:
                                joint = skin["joints"][int(js[i][c])]
                                weights[i, index[joint]] += ws[i][c]
                                matrix = globals_[joint] @ binds[int(js[i][c])]
                                skinned[i] += ws[i][c] * (matrix @ np.append(points[i], 1.0))
                points = skinned[:, :3]
            else:
                weights[:, index[node]] = 1.0
                points = (globals_[node] @ np.column_stack([points, np.ones(len(points))]).T).T[
                    :, :3
                ]
            positions.append(points)
            rows.append(weights)
    vertex_ends = np.cumsum([0] + [len(p) for p in positions])
    face_ends = np.cumsum([0] + [len(f) for f in faces])
    parts = [
        MeshPart(
            f"primitive {k}", vertex_ends[k], vertex_ends[k + 1], face_ends[k], face_ends[k + 1]
        )
        for k in range(len(positions))
    ]
    mesh = Mesh(np.concatenate(positions), np.concatenate(faces), parts)
    name = str(path).rsplit("/", 1)[-1].rsplit(".", 1)[0]
    return Rig(skeleton, mesh, np.concatenate(rows), name=name, inverse_bind_matrices=inverse_binds)


# --- fixtures shaped as exporters write them -------------------------------------------
# Each builds its pieces in world space (y up, metres) around the rest pose of its
# skeleton, whose default inverse bind matrices are the inverse rest world transforms.


def tube(start, end, radius: float, around: int, rings: int) -> tuple[np.ndarray, np.ndarray]:
    """An open tube from ``start`` to ``end``: (rings * (around + 1), 3) vertices and its
    triangles. Each ring's first vertex has a copy at the end of the ring, as an exporter
    splits a tube at its UV seam (the last quads use the copies)."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    axis = (end - start) / np.linalg.norm(end - start)
    side = np.cross(axis, [0.0, 0.0, 1.0] if abs(axis[2]) < 0.9 else [1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    other = np.cross(axis, side)
    angles = 2 * np.pi * np.arange(around + 1) / around
    angles[-1] = 0.0  # the seam copy sits exactly on the first vertex
    ring = radius * (np.cos(angles)[:, None] * side + np.sin(angles)[:, None] * other)
    heights = np.linspace(0.0, 1.0, rings)[:, None, None]
    vertices = (start + heights * (end - start) + ring[None]).reshape(-1, 3)
    faces = []
    width = around + 1
    for r in range(rings - 1):
        for c in range(around):
            a, b = r * width + c, r * width + c + 1
            faces += [(a, b, b + width), (a, b + width, a + width)]
    return vertices, np.array(faces)


def flat_box(center, size: float) -> tuple[np.ndarray, np.ndarray]:
    """A cube, flat-shaded as exported: each of its 6 faces has its own 4 vertices (24,
    three copies of each corner) and 2 triangles."""
    center = np.asarray(center, float)
    vertices, faces = [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, v = [k for k in range(3) if k != axis]
            base = len(vertices)
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                corner = np.zeros(3)
                corner[axis], corner[u], corner[v] = sign, du, dv
                vertices.append(center + 0.5 * size * corner)
            faces += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return np.array(vertices), np.array(faces)


def envelope_weights(points, bones, num_joints: int, reach: float, limit: int = 4):
    """(n, J) weights by each bone's envelope, as Blender's and Mixamo's automatic
    weights fall off: w = (1 - d / reach)^2 within ``reach`` of the joint's segment
    ((joint, start, end) in ``bones``), the ``limit`` largest kept, rows normalised."""
    points = np.asarray(points, float)
    weights = np.zeros((len(points), num_joints))
    for joint, start, end in bones:
        start, end = np.asarray(start, float), np.asarray(end, float)
        d = end - start
        t = np.clip((points - start) @ d / (d @ d), 0.0, 1.0)
        distance = np.linalg.norm(points - (start + t[:, None] * d), axis=1)
        weights[:, joint] += np.clip(1.0 - distance / reach, 0.0, None) ** 2
    weaker = np.argsort(-weights, axis=1, kind="stable")[:, limit:]
    np.put_along_axis(weights, weaker, 0.0, axis=1)
    return weights / weights.sum(axis=1, keepdims=True)


def _assemble(skeleton, pieces, name, num_joints) -> Rig:
    """A rig of (part name, vertices, faces, weights) pieces, each its own mesh part."""
    vertices, faces, weights, parts = [], [], [], []
    vertex_count = face_count = 0
    for part, points, triangles, rows in pieces:
        vertices.append(points)
        faces.append(triangles + vertex_count)
        weights.append(rows)
        parts.append(
            MeshPart(
                part,
                vertex_count,
                vertex_count + len(points),
                face_count,
                face_count + len(triangles),
            )
        )
        vertex_count += len(points)
        face_count += len(triangles)
    mesh = Mesh(np.concatenate(vertices), np.concatenate(faces), parts)
    return Rig(skeleton, mesh, np.concatenate(weights), name=name)


def _rigid(points, node: int, num_joints: int) -> np.ndarray:
    rows = np.zeros((len(points), num_joints))
    rows[:, node] = 1.0
    return rows


# Blender: the "Armature" object is a node (not a joint), here scaled 0.01 (a rig built
# in centimetres); the bones are joints; a rigid hat hangs under the head as its own
# node, weighted 1 to it.
BLENDER_NAMES = ["Armature", "Hips", "Spine", "Head", "Thigh.L", "Shin.L", "Foot.L", "Hat"]
BLENDER_PARENTS = [-1, 0, 1, 2, 1, 4, 5, 3]
BLENDER_OFFSETS = [(0, 0, 0), (0, 100, 0), (0, 30, 0), (0, 30, 0),
                   (10, -5, 0), (0, -45, 0), (0, -45, 0), (0, 25, 0)]  # fmt: skip


def blender_character() -> Rig:
    """What Blender's glTF exporter writes for a simple character: a body tube over
    Hips > Spine > Head and a separate leg tube over Thigh > Shin > Foot (one object
    each, one primitive each, split at their UV seams), weighted by envelopes with 4
    influences normalised; rigid caps (a knee pad, a collar) as separate flat-shaded
    pieces weighted 1 to their bone; and a hat weighted 1 to the Hat node, which is not
    a joint. Sound: nothing a rigger must fix."""
    count = len(BLENDER_NAMES)
    skeleton = Skeleton(
        BLENDER_OFFSETS,
        BLENDER_PARENTS,
        BLENDER_NAMES,
        rest_scales=[(0.01,) * 3] + [(1.0,) * 3] * (count - 1),
        is_joint=[name not in ("Armature", "Hat") for name in BLENDER_NAMES],
    )
    at = skeleton.rest_world_transforms[:, :3, 3]
    hips, spine, head, thigh, shin, foot, hat = range(1, 8)
    bones = [
        (hips, at[hips], at[spine]),
        (spine, at[spine], at[head]),
        (head, at[head], at[head] + (0, 0.2, 0)),
        (thigh, at[thigh], at[shin]),
        (shin, at[shin], at[foot]),
        (foot, at[foot], at[foot] + (0, 0, 0.15)),
    ]
    body, body_faces = tube(at[hips] - (0, 0.05, 0), at[head] + (0, 0.15, 0), 0.15, 12, 17)
    leg, leg_faces = tube(at[thigh], at[foot], 0.06, 8, 19)
    pad, pad_faces = flat_box(at[shin] + (0, 0, 0.07), 0.06)
    collar, collar_faces = flat_box(at[head] + (0, -0.02, 0.16), 0.05)
    cap, cap_faces = flat_box(at[hat], 0.2)
    pieces = [
        ("Body", body, body_faces, envelope_weights(body, bones, count, 0.3)),
        ("Leg", leg, leg_faces, envelope_weights(leg, bones, count, 0.2)),
        ("KneePad", pad, pad_faces, _rigid(pad, shin, count)),
        ("Collar", collar, collar_faces, _rigid(collar, head, count)),
        ("Hat", cap, cap_faces, _rigid(cap, hat, count)),
    ]
    return _assemble(skeleton, pieces, "BlenderCharacter", count)


MIXAMO_NAMES = ["Armature", "mixamorig:Hips", "mixamorig:Spine", "mixamorig:Neck",
                "mixamorig:Head", "mixamorig:LeftArm", "mixamorig:LeftForeArm",
                "mixamorig:LeftHand", "mixamorig:RightArm", "mixamorig:RightForeArm",
                "mixamorig:RightHand"]  # fmt: skip
MIXAMO_PARENTS = [-1, 0, 1, 2, 3, 2, 5, 6, 2, 8, 9]
MIXAMO_OFFSETS = [(0, 0, 0), (0, 100, 0), (0, 25, 0), (0, 25, 0), (0, 10, 0),
                  (15, 20, 0), (25, 0, 0), (25, 0, 0), (-15, 20, 0), (-25, 0, 0),
                  (-25, 0, 0)]  # fmt: skip


def mixamo_robot() -> Rig:
    """A Mixamo robot as Blender re-exports it: one mesh, one primitive, of many
    separate pieces (a tube per bone, a flat-shaded cap at every joint), under an
    Armature node scaled 0.01, weighted by Mixamo's smooth falloff across each joint
    (4 influences, normalised): so one joint's weight covers its tube, its cap and the
    next tube, three separate pieces. Sound: nothing a rigger must fix."""
    count = len(MIXAMO_NAMES)
    skeleton = Skeleton(
        MIXAMO_OFFSETS,
        MIXAMO_PARENTS,
        MIXAMO_NAMES,
        rest_scales=[(0.01,) * 3] + [(1.0,) * 3] * (count - 1),
        is_joint=[False] + [True] * (count - 1),
    )
    at = skeleton.rest_world_transforms[:, :3, 3]
    bones = []
    for joint in range(1, count):
        children = skeleton.children[joint]
        ends = [at[c] for c in children] or [2 * at[joint] - at[skeleton.parents[joint]]]
        bones += [(joint, at[joint], end) for end in ends]
    points, faces = [], []
    for _, start, end in bones:
        direction = (end - start) / np.linalg.norm(end - start)
        length = np.linalg.norm(end - start)
        gap = 0.04  # the tube stops short of the caps: separate pieces
        piece = tube(start + gap * direction, end - gap * direction, 0.04, 8, 6)
        if length > 3 * gap:
            points.append(piece[0])
            faces.append(piece[1])
        points.append(flat_box(start, 0.06)[0])
        faces.append(flat_box(start, 0.06)[1])
    offsets = np.cumsum([0] + [len(p) for p in points])
    vertices = np.concatenate(points)
    triangles = np.concatenate([f + o for f, o in zip(faces, offsets, strict=False)])
    weights = envelope_weights(vertices, bones, count, 0.12)
    return _assemble(
        skeleton, [("Alpha_Surface", vertices, triangles, weights)], "MixamoRobot", count
    )


UNITY_NAMES = ["Hips", "Spine", "Head", "UpperLeg", "LowerLeg"]
UNITY_PARENTS = [-1, 0, 1, 0, 3]
UNITY_OFFSETS = [(0, 1.0, 0), (0, 0.3, 0), (0, 0.3, 0), (0.1, -0.05, 0), (0, -0.45, 0)]


def flat_shaded(vertices, faces) -> tuple[np.ndarray, np.ndarray]:
    """Every triangle with its own three vertices, as Unity writes a flat-shaded mesh:
    the surface holds together only through vertices at the same position."""
    return vertices[faces.ravel()], np.arange(3 * len(faces)).reshape(-1, 3)


def unity_character() -> Rig:
    """A low-poly flat-shaded character as UnityGLTF exports it: the root bone (Hips) is
    the skin's root joint and carries weight; one body mesh whose triangles each have
    their own vertices; hard weights (each ring follows one bone: low-poly rigs bend at
    an edge loop). Sound, though info findings tell of its root weight and hard edges."""
    count = len(UNITY_NAMES)
    skeleton = Skeleton(UNITY_OFFSETS, UNITY_PARENTS, UNITY_NAMES)
    at = skeleton.rest_world_transforms[:, :3, 3]
    pieces = []
    for part, (start, end), joints in (
        ("Body", (at[0] - (0, 0.1, 0), at[2] + (0, 0.2, 0)), (0, 1, 2)),
        ("Leg", (at[3], at[4] - (0, 0.45, 0)), (3, 4)),
    ):
        points, faces = tube(start, end, 0.1, 6, 7)
        points, faces = flat_shaded(points, faces)
        rows = np.zeros((len(points), count))
        # Each vertex follows the last joint of the chain that it lies past.
        axis = (end - start) / np.linalg.norm(end - start)
        along = (points - start) @ axis
        past = np.array([(at[j] - start) @ axis for j in joints])
        owner = np.array(joints)[np.clip(np.searchsorted(past, along, side="right") - 1, 0, None)]
        rows[np.arange(len(points)), owner] = 1.0
        pieces.append((part, points, faces, rows))
    return _assemble(skeleton, pieces, "UnityCharacter", count)
