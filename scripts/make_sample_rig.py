"""Generate Rigscope's bundled sample rig: a smooth humanoid on a 23-joint skeleton.

    python scripts/make_sample_rig.py [OUTDIR]      # default: the repository's resources/

writes ``sample.skel``, ``sample.obj`` and ``sample.attach``. Running it again reproduces
the committed files byte for byte (tests/test_sample_rig.py checks): nothing is random,
and every number is rounded before it is written, so a last-bit difference between numpy
builds cannot reach the text. Only numpy, scipy and skeleton_core are used (no VTK).

How the rig is built:

1. Skeleton. Bind-pose joint positions (Y up, facing +Z, the character's left on +X,
   standing on y = 0, 1.8 tall, arms in an A-pose, legs apart). The .skel stores offsets.
2. Shape. A signed-distance field: a smooth union of round cones and ellipsoids, each
   primitive belonging to the joint whose bone it wraps (the thigh to the hip joint, ...).
3. Mesh. Naive surface nets on a regular grid (one vertex per grid cell the surface
   crosses, one quad per grid edge it crosses), split into triangles, relaxed by Taubin
   smoothing and projected back onto the field's zero level.
4. Weights. A soft minimum over the distances from each vertex to each joint's primitives,
   at a scale set by the local thickness of the body, diffused over the mesh graph, cut to
   the 4 largest and quantised to 1e-4 so that every row sums to exactly 1. Skin along a
   bone follows the bone's parent joint (the LBS convention), so the root (0) and the end
   joints carry no weight.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph

from skeleton_core import Skeleton

REPO = Path(__file__).resolve().parent.parent
DEFAULT_OUTDIR = REPO / "resources"
BASENAME = "sample"

GRID_STEP = 0.0155  # metres per grid cell: sets the vertex count (about area / step^2)
WEIGHT_QUANTUM = 10_000  # weights are written with 4 decimals
MAX_INFLUENCES = 4

# --- skeleton ---------------------------------------------------------------------------

_ARM_DOWN = np.radians(40.0)  # A-pose: arms 40 degrees below the horizontal
_ARM = np.array([np.cos(_ARM_DOWN), -np.sin(_ARM_DOWN), 0.0])


def _joint_table() -> list[tuple[str, str | None, np.ndarray]]:
    """(name, parent name, bind-pose world position) for every joint, parents first.

    Order: trunk, left arm, right arm, left leg, right leg. The right limbs mirror the
    left ones in x.
    """
    trunk = [
        # The placement joint sits at the pelvis, as in the 6.837 rigs: it carries no
        # weight, and a bone from the floor would only clutter the skeleton view.
        ("root", None, (0.0, 0.94, 0.0)),
        ("pelvis", "root", (0.0, 0.94, 0.0)),
        ("spine", "pelvis", (0.0, 1.05, 0.0)),
        ("chest", "spine", (0.0, 1.21, 0.0)),
        ("neck", "chest", (0.0, 1.48, 0.0)),
        ("head", "neck", (0.0, 1.585, 0.0)),
        ("head_end", "head", (0.0, 1.795, 0.0)),
    ]
    shoulder = np.array([0.19, 1.44, 0.0])
    elbow = shoulder + 0.29 * _ARM
    wrist = elbow + 0.26 * _ARM
    arm = [
        ("shoulder", "chest", shoulder),
        ("elbow", "shoulder", elbow),
        ("wrist", "elbow", wrist),
        ("hand_end", "wrist", wrist + 0.18 * _ARM),
    ]
    leg = [
        ("hip", "pelvis", (0.09, 0.89, 0.0)),
        ("knee", "hip", (0.12, 0.49, 0.01)),  # legs a little apart, so thighs stay apart
        ("ankle", "knee", (0.14, 0.085, -0.01)),
        ("toe_end", "ankle", (0.15, 0.025, 0.165)),
    ]
    table = [(name, parent, np.array(p, dtype=np.float64)) for name, parent, p in trunk]
    for limb in (arm, leg):
        own = {name for name, _, _ in limb}
        for side, mirror in (("l", 1.0), ("r", -1.0)):
            table += [
                (
                    f"{side}_{name}",
                    f"{side}_{parent}" if parent in own else parent,
                    np.asarray(p, dtype=np.float64) * [mirror, 1.0, 1.0],
                )
                for name, parent, p in limb
            ]
    return table


def build_skeleton() -> Skeleton:
    """The sample skeleton; offsets rounded to 5 decimals, as written to the .skel."""
    table = _joint_table()
    index = {name: j for j, (name, _, _) in enumerate(table)}
    parents = np.array([-1 if parent is None else index[parent] for _, parent, _ in table])
    positions = np.array([position for _, _, position in table])
    offsets = positions - np.where(parents[:, None] >= 0, positions[parents], 0.0)
    offsets = np.round(offsets, 5) + 0.0  # + 0.0 turns -0.0 into 0.0
    return Skeleton(offsets, parents, [name for name, _, _ in table])


def joint_positions(skeleton: Skeleton) -> dict[str, np.ndarray]:
    """Bind-pose world position (3,) of every joint, by name."""
    origins = skeleton.rest_world_transforms[:, :3, 3]
    return {name: origins[j].copy() for j, name in enumerate(skeleton.names)}


# --- signed-distance primitives (negative inside) --------------------------------------


def sd_round_cone(p: np.ndarray, a, b, ra: float, rb: float) -> np.ndarray:
    """Exact distance from (M, 3) points to the hull of spheres (a, ra) and (b, rb): (M,).

    Inigo Quilez's closed form: the cone's side, or one of its two end caps.
    """
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    ba = b - a
    l2 = ba @ ba
    rr = ra - rb
    a2 = l2 - rr * rr
    pa = p - a
    y = pa @ ba
    z = y - l2
    x2 = np.sum((pa * l2 - y[:, None] * ba) ** 2, axis=1)
    y2, z2 = y * y * l2, z * z * l2
    k = np.sign(rr) * rr * rr * x2
    side = (np.sqrt(x2 * a2 / l2) + y * rr) / l2 - ra
    cap_b = np.sqrt(x2 + z2) / l2 - rb
    cap_a = np.sqrt(x2 + y2) / l2 - ra
    return np.where(
        np.sign(z) * a2 * z2 > k, cap_b, np.where(np.sign(y) * a2 * y2 < k, cap_a, side)
    )


def sd_ellipsoid(p: np.ndarray, center, axes, radii) -> np.ndarray:
    """Approximate distance from (M, 3) points to an ellipsoid: (M,). Exact on the surface.

    axes: (3, 3) orthonormal rows, the directions of the three radii.
    """
    q = (p - np.asarray(center)) @ np.asarray(axes, dtype=np.float64).T
    r = np.asarray(radii, dtype=np.float64)
    k0 = np.linalg.norm(q / r, axis=1)
    k1 = np.maximum(np.linalg.norm(q / (r * r), axis=1), 1e-12)
    return k0 * (k0 - 1.0) / k1


def sd_round_box(p: np.ndarray, center, axes, half_size, rounding: float) -> np.ndarray:
    """Exact distance from (M, 3) points to a box rounded by ``rounding``: (M,).

    axes: (3, 3) orthonormal rows; half_size: (3,) half extents before the rounding.
    """
    q = np.abs((p - np.asarray(center)) @ np.asarray(axes, dtype=np.float64).T) - half_size
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    return outside + np.minimum(q.max(axis=1), 0.0) - rounding


def smooth_min(a: np.ndarray, b: np.ndarray, width: float) -> np.ndarray:
    """C2 smooth minimum: min(a, b) where they differ by more than ``width``."""
    h = np.maximum(width - np.abs(a - b), 0.0) / width
    return np.minimum(a, b) - h**3 * width / 6.0


AXES = np.eye(3)


@dataclass(frozen=True)
class Part:
    """One primitive of the body: it moves with ``joint`` and is blended in over ``blend``."""

    joint: str
    kind: str  # "cone", "ellipsoid" or "box": params are those of sd_round_cone, ...
    params: tuple
    blend: float

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance from (M, 3) points: (M,)."""
        if self.kind == "cone":
            return sd_round_cone(points, *self.params)
        if self.kind == "box":
            return sd_round_box(points, *self.params)
        return sd_ellipsoid(points, *self.params)


def _limb_parts(side: str, at: dict[str, np.ndarray]) -> list[Part]:
    """The arm and leg of one side ("l" or "r"); ``at`` gives joint positions."""
    mirror = 1.0 if side == "l" else -1.0
    j = {name: at[f"{side}_{name}"] for name in ("shoulder", "elbow", "wrist", "hand_end")}
    j.update({name: at[f"{side}_{name}"] for name in ("hip", "knee", "ankle", "toe_end")})
    arm = (j["hand_end"] - j["shoulder"]) / np.linalg.norm(j["hand_end"] - j["shoulder"])
    # The palm faces the thigh: the hand is flat across the arm's bending plane (XY).
    hand_axes = np.stack([arm, AXES[2], np.cross(arm, AXES[2])])
    thumb_base = j["wrist"] + 0.035 * arm + 0.03 * AXES[2]
    shin = j["ankle"] - j["knee"]
    foot = j["toe_end"] - j["ankle"]
    forward = np.array([0.05 * mirror, 0.0, 1.0]) / np.hypot(0.05, 1.0)  # toes out a little
    foot_axes = np.stack([np.cross(AXES[1], forward), AXES[1], forward])  # (side, up, forward)
    return [
        Part(f"{side}_shoulder", "cone", (j["shoulder"], j["elbow"], 0.056, 0.043), 0.08),
        Part(f"{side}_elbow", "cone", (j["elbow"], j["wrist"], 0.043, 0.031), 0.02),
        Part(
            f"{side}_wrist",
            "box",  # a mitten: rounded, so no edge is thinner than the grid can resolve
            (j["wrist"] + 0.088 * arm, hand_axes, (0.066, 0.026, 0.003), 0.02),
            0.03,
        ),
        Part(
            f"{side}_wrist",
            "cone",
            (thumb_base, thumb_base + 0.05 * arm + 0.03 * AXES[2], 0.017, 0.014),
            0.035,
        ),
        Part(f"{side}_hip", "cone", (j["hip"], j["knee"], 0.088, 0.056), 0.07),
        Part(f"{side}_knee", "cone", (j["knee"], j["ankle"], 0.056, 0.039), 0.02),
        Part(  # calf muscle, behind the upper shin
            f"{side}_knee",
            "ellipsoid",
            (j["knee"] + 0.32 * shin + [0, 0, -0.018], AXES, (0.05, 0.12, 0.048)),
            0.05,
        ),
        Part(
            f"{side}_ankle",
            "ellipsoid",
            (
                np.array([j["ankle"][0] + 0.004 * mirror, 0.035, j["ankle"][2] + 0.055]),
                foot_axes,
                (0.05, 0.046, 0.128),
            ),
            0.04,
        ),
        Part(f"{side}_ankle", "cone", (j["ankle"], j["ankle"] + 0.3 * foot, 0.04, 0.042), 0.03),
    ]


def body_parts(skeleton: Skeleton) -> list[Part]:
    """Every primitive of the body, in the (fixed) order they are blended."""
    at = joint_positions(skeleton)
    parts = [
        Part("pelvis", "ellipsoid", ((0.0, 0.93, -0.005), AXES, (0.16, 0.12, 0.11)), 0.0),
        Part("spine", "ellipsoid", ((0.0, 1.09, 0.0), AXES, (0.135, 0.13, 0.095)), 0.12),
        Part("chest", "ellipsoid", ((0.0, 1.30, 0.005), AXES, (0.165, 0.165, 0.11)), 0.12),
        Part("chest", "cone", ((-0.15, 1.405, -0.01), (0.15, 1.405, -0.01), 0.062, 0.062), 0.12),
        Part("neck", "cone", ((0.0, 1.44, -0.012), (0.0, 1.63, 0.0), 0.054, 0.048), 0.05),
        Part("head", "ellipsoid", ((0.0, 1.685, 0.01), AXES, (0.086, 0.11, 0.10)), 0.04),
        Part("head", "ellipsoid", ((0.0, 1.622, 0.04), AXES, (0.062, 0.055, 0.066)), 0.05),
        Part("head", "ellipsoid", ((0.0, 1.668, 0.105), AXES, (0.017, 0.03, 0.027)), 0.02),
    ]
    return parts + _limb_parts("l", at) + _limb_parts("r", at)


SOLE_BLEND = 0.015


def body_field(parts: list[Part], points: np.ndarray) -> np.ndarray:
    """The body's signed distance at (M, 3) points: (M,). Soles are cut flat at y = 0."""
    field = parts[0].distance(points)
    for part in parts[1:]:
        field = smooth_min(field, part.distance(points), part.blend)
    return -smooth_min(-field, points[:, 1], SOLE_BLEND)  # smooth max with the half-space y>=0


# --- meshing: naive surface nets ---------------------------------------------------------


def _grid(step: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample coordinates along x, y, z: symmetric in x, enclosing the body with a margin."""
    half = int(np.ceil(0.82 / step))
    xs = np.arange(-half, half + 1) * step
    ys = -0.03 + np.arange(int(np.ceil(1.87 / step)) + 1) * step
    zs = -0.19 + np.arange(int(np.ceil(0.45 / step)) + 1) * step
    return xs, ys, zs


def surface_nets(values: np.ndarray, xs, ys, zs) -> tuple[np.ndarray, np.ndarray]:
    """Mesh the zero level of a sampled field (negative inside).

    values: (nx, ny, nz) at the points (xs[i], ys[j], zs[k]); it must be positive on the
    border. Returns vertices (N, 3), one per cell with a sign change (at the mean of its
    edge crossings), and triangles (F, 3), two per crossed grid edge, facing outward.
    """
    coords = (np.asarray(xs), np.asarray(ys), np.asarray(zs))
    inside = values < 0
    shape = np.array(values.shape)
    cells = tuple(shape - 1)
    active, cell_id = _active_cells(inside)

    # Crossing points of every grid edge, summed into the (up to 4) cells that share it.
    crossing_sum = np.zeros((*cells, 3))
    crossing_count = np.zeros(cells)
    quads = []
    grid = np.stack(np.meshgrid(*coords, indexing="ij"), axis=-1)
    for axis in range(3):
        lo = [slice(None)] * 3
        hi = [slice(None)] * 3
        lo[axis], hi[axis] = slice(0, -1), slice(1, None)
        f0, f1 = values[tuple(lo)], values[tuple(hi)]
        crossed = inside[tuple(lo)] != inside[tuple(hi)]
        t = np.where(crossed, f0 / np.where(crossed, f0 - f1, 1.0), 0.0)
        point = grid[tuple(lo)] * (1 - t[..., None]) + grid[tuple(hi)] * t[..., None]
        point *= crossed[..., None]
        # The cells around an edge along `axis` are offset by 0/-1 along the other two.
        u, v = [a for a in range(3) if a != axis]
        for du in (0, 1):
            for dv in (0, 1):
                src = [slice(None)] * 3
                dst = [slice(None)] * 3
                src[u] = slice(du, du + cells[u])
                src[v] = slice(dv, dv + cells[v])
                crossing_sum[tuple(dst)] += point[tuple(src)]
                crossing_count[tuple(dst)] += crossed[tuple(src)]
        quads.append(_edge_quads(crossed, inside, cell_id, axis))
    quads = np.concatenate(quads)
    vertices = crossing_sum[active] / crossing_count[active][:, None]
    triangles = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    return vertices, triangles


def _active_cells(inside: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cells (nx-1, ny-1, nz-1) whose corners are some inside, some outside, and
    each cell's vertex index (-1 where inactive), for ``inside`` (nx, ny, nz) bool."""
    cells = tuple(np.array(inside.shape) - 1)
    corner_sum = np.zeros(cells, dtype=np.int64)
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                corner_sum += inside[dx : cells[0] + dx, dy : cells[1] + dy, dz : cells[2] + dz]
    active = (corner_sum > 0) & (corner_sum < 8)
    cell_id = np.full(cells, -1, dtype=np.int64)
    cell_id[active] = np.arange(np.count_nonzero(active))
    return active, cell_id


def _edge_quads(
    crossed: np.ndarray, inside: np.ndarray, cell_id: np.ndarray, axis: int
) -> np.ndarray:
    """One quad (Q, 4) of cell vertex indices per crossed interior edge along ``axis``
    (``crossed`` marks them, indexed by the edge's low end), around it counter-clockwise
    seen from +axis, turned to face outward."""
    shape = np.array(inside.shape)
    u, v = [a for a in range(3) if a != axis]
    e = np.argwhere(crossed)
    e = e[(e[:, u] > 0) & (e[:, u] < shape[u] - 1) & (e[:, v] > 0) & (e[:, v] < shape[v] - 1)]
    ring = []
    for du, dv in ((-1, -1), (0, -1), (0, 0), (-1, 0)):
        c = e.copy()
        c[:, u] += du
        c[:, v] += dv
        ring.append(cell_id[c[:, 0], c[:, 1], c[:, 2]])
    ring = np.stack(ring, axis=1)
    # The ring faces +axis, as the surface must where the edge's low end is inside;
    # except for axis y, where (u, v) = (x, z) and x cross z = -y.
    flip = ~inside[e[:, 0], e[:, 1], e[:, 2]]
    if axis == 1:
        flip = ~flip
    ring[flip] = ring[flip][:, ::-1]
    return ring


# --- mesh helpers ------------------------------------------------------------------------


def unique_edges(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Undirected edges (E, 2) sorted, and how many triangle sides use each: (E,)."""
    sides = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    return np.unique(sides, axis=0, return_counts=True)


def adjacency(faces: np.ndarray, num_vertices: int) -> scipy.sparse.csr_array:
    """Symmetric (N, N) vertex adjacency with ones on mesh edges."""
    edges, _ = unique_edges(faces)
    n = num_vertices
    ones = np.ones(len(edges))
    a = scipy.sparse.coo_array((ones, (edges[:, 0], edges[:, 1])), shape=(n, n))
    return scipy.sparse.csr_array(a + a.T)


def averaging_operator(faces: np.ndarray, num_vertices: int) -> scipy.sparse.csr_array:
    """(N, N) operator replacing each vertex value by the mean over its neighbours."""
    a = adjacency(faces, num_vertices)
    degree = np.asarray(a.sum(axis=1)).ravel()
    return scipy.sparse.csr_array(scipy.sparse.diags_array(1.0 / degree) @ a)


def taubin_smooth(
    vertices: np.ndarray, mean: scipy.sparse.csr_array, iterations: int
) -> np.ndarray:
    """Taubin's lambda|mu smoothing: Laplacian steps that do not shrink the shape."""
    v = vertices.copy()
    for _ in range(iterations):
        v += 0.5 * (mean @ v - v)
        v -= 0.53 * (mean @ v - v)
    return v


def project_to_surface(parts: list[Part], vertices: np.ndarray, steps: int = 3) -> np.ndarray:
    """Newton steps p -= f(p) grad f / |grad f|^2 onto the field's zero level."""
    eps = 1e-5
    v = vertices.copy()
    for _ in range(steps):
        f = body_field(parts, v)
        grad = np.stack(
            [
                (body_field(parts, v + eps * e) - body_field(parts, v - eps * e)) / (2 * eps)
                for e in AXES
            ],
            axis=1,
        )
        v -= (f / np.maximum(np.sum(grad * grad, axis=1), 1e-12))[:, None] * grad
    return v


def check_closed_surface(vertices: np.ndarray, faces: np.ndarray) -> None:
    """Raise RuntimeError unless the mesh is a closed, outward, sphere-like 2-manifold."""
    n = len(vertices)
    _, counts = unique_edges(faces)
    if np.any(counts != 2):
        raise RuntimeError(f"{np.count_nonzero(counts != 2)} edges not shared by 2 triangles")
    # Around each vertex the triangles must form one fan: link the corners (face, vertex)
    # across each shared edge and count the groups per vertex.
    corner = np.arange(3 * len(faces)).reshape(-1, 3)
    sides = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    side_corners = np.concatenate([corner[:, [0, 1]], corner[:, [1, 2]], corner[:, [2, 0]]])
    key = np.sort(sides, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    first, second = order[0::2], order[1::2]  # the two sides of each edge
    if not np.array_equal(sides[first, 0], sides[second, 1]):
        raise RuntimeError("inconsistently oriented triangles")
    if len(np.unique(faces)) != n:
        raise RuntimeError("vertices on no triangle")
    # Side (a, b) of one face meets side (b, a) of the other: corner a with corner a.
    links = np.concatenate(
        [
            np.stack([side_corners[first, 0], side_corners[second, 1]], axis=1),
            np.stack([side_corners[first, 1], side_corners[second, 0]], axis=1),
        ]
    )
    graph = scipy.sparse.coo_array(
        (np.ones(len(links)), (links[:, 0], links[:, 1])), shape=(corner.size, corner.size)
    )
    fans, _ = scipy.sparse.csgraph.connected_components(graph, directed=False)
    if fans != n:  # links only join corners of one vertex: one group each means one fan each
        raise RuntimeError(f"{fans - n} vertices where the surface pinches")
    pieces, _ = scipy.sparse.csgraph.connected_components(adjacency(faces, n), directed=False)
    euler = n - len(counts) + len(faces)
    if pieces != 1 or euler != 2:
        raise RuntimeError(f"{pieces} pieces, Euler characteristic {euler}: not one sphere")
    if signed_volume(vertices, faces) <= 0:
        raise RuntimeError("the triangles face inward")


def signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Volume enclosed by a closed mesh; positive when its triangles face outward."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return float(np.sum(a * np.cross(b, c)) / 6.0)


def build_mesh(parts: list[Part], step: float = GRID_STEP) -> tuple[np.ndarray, np.ndarray]:
    """The skin: vertices (N, 3) rounded to 5 decimals and triangles (F, 3)."""
    xs, ys, zs = _grid(step)
    points = np.stack(np.meshgrid(xs, ys, zs, indexing="ij"), axis=-1).reshape(-1, 3)
    values = body_field(parts, points).reshape(len(xs), len(ys), len(zs))
    border = np.concatenate(
        [values[[0, -1]].ravel(), values[:, [0, -1]].ravel(), values[..., [0, -1]].ravel()]
    )
    if np.any(border <= 0):
        raise RuntimeError("the body reaches the grid's border")
    # Nudge exact zeros so every sign change lies strictly inside an edge.
    values = np.where(values == 0.0, 1e-12, values)
    vertices, faces = surface_nets(values, xs, ys, zs)
    mean = averaging_operator(faces, len(vertices))
    for _ in range(3):  # relax the staircase, then pull back onto the true surface
        vertices = project_to_surface(parts, taubin_smooth(vertices, mean, 4))
    vertices = np.round(vertices, 5) + 0.0
    check_closed_surface(vertices, faces)
    return vertices, faces


# --- weights -----------------------------------------------------------------------------

SOFTMIN_SCALE = 0.25  # blend width across a joint, as a fraction of the local thickness
DIFFUSION_STEPS = 16


def part_distances(skeleton: Skeleton, parts: list[Part], vertices: np.ndarray) -> np.ndarray:
    """(N, J) distance from each vertex to each joint's nearest primitive; inf if none."""
    d = np.full((len(vertices), skeleton.num_joints), np.inf)
    for part in parts:
        j = skeleton.names.index(part.joint)
        d[:, j] = np.minimum(d[:, j], part.distance(vertices))
    return d


def bone_distance(skeleton: Skeleton, points: np.ndarray) -> np.ndarray:
    """(M,) distance from each point to the nearest bone segment (root's bone excluded)."""
    origins = skeleton.rest_world_transforms[:, :3, 3]
    best = np.full(len(points), np.inf)
    for parent, child in skeleton.bone_pairs.tolist():
        if parent == skeleton.root:
            continue
        a, b = origins[parent], origins[child]
        t = np.clip((points - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(points - a - t[:, None] * (b - a), axis=1))
    return best


def compute_weights(
    skeleton: Skeleton, parts: list[Part], vertices: np.ndarray, faces: np.ndarray
) -> np.ndarray:
    """Smooth skinning weights (N, J), at most 4 per row, as integers summing to 10000.

    Each vertex follows the joints whose primitives it lies on: a soft minimum of the
    distances, whose scale is the body's local thickness (so the torso blends over a
    wider band than a wrist), then averaged over the mesh graph (so weights never jump
    across a gap between body parts) and cut to the 4 largest.
    """
    d = part_distances(skeleton, parts, vertices)
    scale = SOFTMIN_SCALE * bone_distance(skeleton, vertices)
    w = np.exp(-(d - d.min(axis=1, keepdims=True)) / scale[:, None])
    w /= w.sum(axis=1, keepdims=True)
    mean = averaging_operator(faces, len(vertices))
    for _ in range(DIFFUSION_STEPS):
        w = 0.5 * (w + mean @ w)
    return quantize_weights(w)


def quantize_weights(w: np.ndarray, min_weight: float = 0.01) -> np.ndarray:
    """Keep each row's 4 largest weights above ``min_weight``; integers summing to 10000.

    w: (N, J) non-negative, rows summing to 1. Returns (N, J) int64.
    """
    n = len(w)
    rank = np.argsort(-w, axis=1, kind="stable")
    kept = np.zeros_like(w)
    rows = np.arange(n)[:, None]
    top = rank[:, :MAX_INFLUENCES]
    kept[rows, top] = w[rows, top]
    kept[kept < min_weight] = 0.0
    kept /= kept.sum(axis=1, keepdims=True)
    q = np.rint(kept * WEIGHT_QUANTUM).astype(np.int64)
    # Rounding may leave a row a few units off: the largest weight absorbs the difference.
    q[np.arange(n), rank[:, 0]] += WEIGHT_QUANTUM - q.sum(axis=1)
    return q


# --- the rig and its files ---------------------------------------------------------------


@dataclass(frozen=True)
class SampleRig:
    """The generated rig, exactly as written to the three files."""

    skeleton: Skeleton
    vertices: np.ndarray  # (N, 3) float64, rounded to 5 decimals
    faces: np.ndarray  # (F, 3) int64, 0-based
    weight_units: np.ndarray  # (N, J) int64, weights in 1e-4, rows sum to 10000

    @property
    def weights(self) -> np.ndarray:
        """(N, J) float64 weights, root column 0."""
        return self.weight_units / WEIGHT_QUANTUM


def build_sample_rig() -> SampleRig:
    """Build the skeleton, the skin mesh and the weights (a few seconds)."""
    skeleton = build_skeleton()
    parts = body_parts(skeleton)
    vertices, faces = build_mesh(parts)
    units = compute_weights(skeleton, parts, vertices, faces)
    if np.any(units[:, 0]):
        raise RuntimeError("the root joint must carry no weight")
    return SampleRig(skeleton, vertices, faces, units)


def _number(x: float, decimals: int = 5) -> str:
    """Fixed-point text without trailing zeros: 0.95, -0.19, 0."""
    text = f"{x:.{decimals}f}".rstrip("0").rstrip(".")
    return "0" if text in ("", "-0") else text


def _weight(units: int) -> str:
    """A weight given in 1e-4 units as short text: 0, 1, 0.25, 0.0125."""
    if units == 0:
        return "0"
    if units == WEIGHT_QUANTUM:
        return "1"
    return "0." + f"{units:04d}".rstrip("0")


def rig_texts(rig: SampleRig) -> dict[str, str]:
    """The .skel, .obj and .attach file contents, by suffix."""
    s = rig.skeleton
    skel = "".join(
        f"{_number(x)} {_number(y)} {_number(z)} {parent} # {name}\n"
        for (x, y, z), parent, name in zip(
            s.offsets.tolist(), s.parents.tolist(), s.names, strict=True
        )
    )
    obj = "".join(
        f"v {_number(x)} {_number(y)} {_number(z)}\n" for x, y, z in rig.vertices.tolist()
    )
    obj += "".join(f"f {a} {b} {c}\n" for a, b, c in (rig.faces + 1).tolist())
    attach = "".join(" ".join(map(_weight, row)) + "\n" for row in rig.weight_units[:, 1:].tolist())
    return {".skel": skel, ".obj": obj, ".attach": attach}


def write_sample_rig(outdir: str | Path = DEFAULT_OUTDIR) -> list[Path]:
    """Generate the rig and write sample.skel, sample.obj, sample.attach into ``outdir``."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = []
    for suffix, text in rig_texts(build_sample_rig()).items():
        path = outdir / f"{BASENAME}{suffix}"
        with open(path, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
        paths.append(path)
    return paths


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Generate the bundled sample rig.")
    parser.add_argument(
        "outdir", nargs="?", type=Path, default=DEFAULT_OUTDIR, help="default: resources/"
    )
    args = parser.parse_args(argv)
    for path in write_sample_rig(args.outdir):
        print(f"wrote {path} ({path.stat().st_size:,} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
