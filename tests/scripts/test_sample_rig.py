"""The bundled sample rig (resources/sample.*): reproducible, well-formed, and it poses well."""

from __future__ import annotations

import importlib.util
import itertools
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
import scipy.sparse
import scipy.sparse.csgraph

from skeleton_core import Rig, load_rig, rig_paths

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "make_sample_rig.py"

BEND_DEGREES = 60.0  # every weighted joint, both ways
DEEP_BEND_DEGREES = 90.0  # limb joints, the way they bend
LIMB_JOINTS = ("shoulder", "elbow", "wrist", "hip", "knee")
MAX_STRETCH = 3.0  # posed / rest length of any edge
MAX_FLIPPED_FRACTION = 0.005  # of all triangles
FAR_FROM_BONES = 0.25  # metres: skin this far from the bent bones must not move


@pytest.fixture(scope="module")
def generator() -> ModuleType:
    """scripts/make_sample_rig.py, imported by path (scripts/ is not a package)."""
    spec = importlib.util.spec_from_file_location("make_sample_rig", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while being built
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def rig(sample_base: Path) -> Rig:
    return load_rig(sample_base)


def joint_positions(rig: Rig) -> np.ndarray:
    """Bind-pose joint positions, (J, 3)."""
    return rig.skeleton.rest_world_transforms[:, :3, 3]


def height(rig: Rig) -> float:
    return float(np.ptp(rig.mesh.vertices[:, 1]))


def weighted_joints(rig: Rig) -> list[int]:
    return [j for j in range(rig.num_joints) if np.any(rig.weight_column(j) > 0)]


def subtree(rig: Rig, joint: int) -> list[int]:
    """``joint`` and all its descendants."""
    out, stack = [], [joint]
    while stack:
        j = stack.pop()
        out.append(j)
        stack.extend(rig.skeleton.children[j])
    return sorted(out)


def segment_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(M,) distance from (M, 3) points to the segment a-b."""
    ab = b - a
    t = np.clip((points - a) @ ab / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(points - a - t[:, None] * ab, axis=1)


def bone_distance(rig: Rig, points: np.ndarray, bones) -> np.ndarray:
    """(M,) distance from points to the nearest of the (parent, child) bones."""
    pos = joint_positions(rig)
    best = np.full(len(points), np.inf)
    for parent, child in bones:
        best = np.minimum(best, segment_distance(points, pos[parent], pos[child]))
    return best


def body_bones(rig: Rig) -> list[tuple[int, int]]:
    """Bones inside the body: all but the root's (a zero-length placement bone)."""
    root = rig.skeleton.root
    return [(p, c) for p, c in rig.skeleton.bone_pairs.tolist() if p != root]


def face_normals(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted (F, 3) normals."""
    a, b, c = (points[faces[:, k]] for k in range(3))
    return np.cross(b - a, c - a)


def edges_with_counts(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    sides = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    return np.unique(sides, axis=0, return_counts=True)


def winding_numbers(vertices: np.ndarray, faces: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """Generalised winding number of a closed mesh at (Q, 3) points: 1 inside, 0 outside.

    The sum of the triangles' signed solid angles (Van Oosterom and Strackee) over 4 pi.
    """
    out = np.empty(len(queries))
    for i, q in enumerate(queries):
        a, b, c = (vertices[faces[:, k]] - q for k in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
        det = np.sum(a * np.cross(b, c), axis=1)
        div = (
            la * lb * lc
            + np.sum(a * b, axis=1) * lc
            + np.sum(b * c, axis=1) * la
            + np.sum(c * a, axis=1) * lb
        )
        out[i] = np.sum(2.0 * np.arctan2(det, div)) / (4.0 * np.pi)
    return out


# --- the files -------------------------------------------------------------------------


def test_regenerating_reproduces_the_committed_files(generator, sample_base, tmp_path):
    written = generator.write_sample_rig(tmp_path)
    assert sorted(p.name for p in written) == ["sample.attach", "sample.obj", "sample.skel"]
    for committed in rig_paths(sample_base):
        fresh = tmp_path / committed.name
        assert fresh.read_bytes() == committed.read_bytes(), f"{committed.name} differs"


def test_sample_loads_and_is_big_enough_but_small(rig, sample_base):
    assert rig.num_joints >= 15
    assert rig.num_vertices >= 5000
    assert sum(p.stat().st_size for p in rig_paths(sample_base)) < 2 * 1024 * 1024
    names = rig.skeleton.names
    assert len(set(names)) == len(names)
    assert not any(n.startswith("joint ") for n in names), "every .skel line names its joint"
    assert rig.weights_report(tolerance=1e-9).ok


# --- the skeleton ----------------------------------------------------------------------


def test_skeleton_is_an_upright_humanoid_facing_z(rig):
    s = rig.skeleton
    pos = dict(zip(s.names, joint_positions(rig), strict=True))
    assert s.root == 0 and s.names[0] == "root"
    chain = ["pelvis", "spine", "chest", "neck", "head", "head_end"]
    assert all(pos[a][1] < pos[b][1] for a, b in itertools.pairwise(chain))
    for side in "lr":
        leg = [f"{side}_hip", f"{side}_knee", f"{side}_ankle"]
        assert all(pos[a][1] > pos[b][1] for a, b in itertools.pairwise(leg))
        assert pos[f"{side}_toe_end"][2] > pos[f"{side}_ankle"][2] + 0.1  # toes point at +Z
        arm = [f"{side}_shoulder", f"{side}_elbow", f"{side}_wrist", f"{side}_hand_end"]
        away = [abs(pos[j][0]) for j in arm]
        assert away == sorted(away), "arms reach away from the body"
    for name in s.names:
        if name.startswith("l_"):  # the character's left is +X, the right its mirror image
            assert pos[name][0] > 0
            assert np.allclose(pos["r_" + name[2:]], pos[name] * [-1, 1, 1], atol=1e-9)
    low, high = rig.mesh.vertices[:, 1].min(), rig.mesh.vertices[:, 1].max()
    assert abs(low) < 0.005, "the feet stand on y = 0"
    assert 1.6 < high < 2.0
    assert abs(high - pos["head_end"][1]) < 0.05


def test_bones_lie_inside_the_skin(rig):
    pos = joint_positions(rig)
    fractions = np.array([0.2, 0.5, 0.8])
    queries = np.concatenate(
        [pos[p] + fractions[:, None] * (pos[c] - pos[p]) for p, c in body_bones(rig)]
    )
    winding = winding_numbers(rig.mesh.vertices, rig.mesh.faces, queries)
    assert np.allclose(winding, 1.0, atol=1e-6)
    # And the test would notice a point outside: one on the floor between the feet.
    outside = winding_numbers(rig.mesh.vertices, rig.mesh.faces, np.array([[0.0, 0.05, 0.0]]))
    assert np.allclose(outside, 0.0, atol=1e-6)


# --- the mesh --------------------------------------------------------------------------


def test_mesh_is_a_closed_consistently_oriented_sphere(rig):
    v, f = rig.mesh.vertices, rig.mesh.faces
    edges, counts = edges_with_counts(f)
    assert np.all(counts == 2), "every edge joins exactly two triangles"
    directed = f[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    assert len(np.unique(directed, axis=0)) == len(directed), "neighbours agree on orientation"
    # One fan of triangles around each vertex (no pinches): corners (vertex, next) and
    # (vertex, previous) of one triangle chain the vertex's neighbours into one cycle.
    n = len(v)
    links = np.concatenate([f[:, [0, 1, 2]], f[:, [1, 2, 0]], f[:, [2, 0, 1]]])
    start = links[:, 0] * n + links[:, 1]
    end = links[:, 0] * n + links[:, 2]
    keys, inverse = np.unique(np.concatenate([start, end]), return_inverse=True)
    m = len(links)
    graph = scipy.sparse.coo_array(
        (np.ones(m), (inverse[:m], inverse[m:])), shape=(len(keys), len(keys))
    )
    fans, _ = scipy.sparse.csgraph.connected_components(graph, directed=False)
    assert fans == n
    adjacency = scipy.sparse.coo_array(
        (np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n)
    )
    pieces, _ = scipy.sparse.csgraph.connected_components(adjacency, directed=False)
    assert pieces == 1
    assert n - len(edges) + len(f) == 2, "genus 0: arms and legs make no loops"


def test_mesh_faces_outward_with_a_human_volume(rig):
    v, f = rig.mesh.vertices, rig.mesh.faces
    volume = np.sum(v[f[:, 0]] * np.cross(v[f[:, 1]], v[f[:, 2]])) / 6.0
    # 40 to 120 kg at about the density of water.
    assert 0.04 < volume < 0.12


def test_mesh_has_no_degenerate_or_needle_triangles(rig):
    v, f = rig.mesh.vertices, rig.mesh.faces
    edges, _ = edges_with_counts(f)
    lengths = np.linalg.norm(v[edges[:, 0]] - v[edges[:, 1]], axis=1)
    area = 0.5 * np.linalg.norm(face_normals(v, f), axis=1)
    assert area.min() > 0.01 * np.mean(lengths) ** 2
    a, b, c = (v[f[:, k]] for k in range(3))
    for p, q, r in ((a, b, c), (b, c, a), (c, a, b)):
        u, w = q - p, r - p
        cos = np.sum(u * w, axis=1) / np.linalg.norm(u, axis=1) / np.linalg.norm(w, axis=1)
        assert np.degrees(np.arccos(np.clip(cos, -1, 1))).min() > 5.0


# --- the weights -----------------------------------------------------------------------


def test_weights_form_a_partition_of_unity(rig, sample_base):
    w = rig.weights
    attach = rig_paths(sample_base)[2].read_text().splitlines()
    assert {len(line.split()) for line in attach} == {rig.num_joints - 1}
    assert np.all(w[:, rig.skeleton.root] == 0)
    assert np.all((w >= 0) & (w <= 1))
    assert np.allclose(w.sum(axis=1), 1.0, rtol=0, atol=1e-9)
    assert np.count_nonzero(w, axis=1).max() <= 4


def test_joints_without_children_carry_no_weight(rig):
    # LBS convention: skin along a bone follows the bone's parent joint, so a joint with
    # no bone of its own (an end joint) moves nothing.
    for j, children in enumerate(rig.skeleton.children):
        if not children:
            assert not np.any(rig.weight_column(j)), rig.skeleton.names[j]


def test_each_vertex_mostly_follows_a_bone_it_lies_on(rig):
    v, w = rig.mesh.vertices, rig.weights
    bones = body_bones(rig)
    nearest = bone_distance(rig, v, bones)
    dominant = np.argmax(w, axis=1)
    for j in np.unique(dominant):
        own = [(p, c) for p, c in bones if p == j]  # the bones that joint j moves
        rows = dominant == j
        gap = bone_distance(rig, v[rows], own) - nearest[rows]
        assert gap.max() < 0.08, f"{rig.skeleton.names[j]} drives skin far from its bones"


def test_skin_blends_across_every_interior_joint(rig):
    pos, w = joint_positions(rig), rig.weights
    weighted = set(weighted_joints(rig))
    interior = [j for j in weighted if rig.skeleton.parents[j] in weighted]
    assert len(interior) >= 10
    for j in interior:
        parent = rig.skeleton.parents[j]
        d = np.linalg.norm(rig.mesh.vertices - pos[j], axis=1)
        ring = w[d < 1.5 * d.min()]  # the skin around the joint, about one thickness wide
        influences = np.count_nonzero(ring, axis=1)
        name = rig.skeleton.names[j]
        assert np.mean((influences >= 2) & (influences <= 4)) > 0.5, name
        assert np.mean((ring[:, j] > 0) & (ring[:, parent] > 0)) > 0.5, name


# --- posing ----------------------------------------------------------------------------


def bend_axis(rig: Rig, joint: int) -> int:
    """Arms bend in the A-pose's plane (about Z); the trunk and legs bend forward (about X)."""
    name = rig.skeleton.names[joint]
    return 2 if any(part in name for part in ("shoulder", "elbow", "wrist")) else 0


def natural_sign(rig: Rig, joint: int) -> float:
    """The direction a limb joint flexes: arms up, knees back, hips forward."""
    name = rig.skeleton.names[joint]
    if "hip" in name:
        return -1.0
    if name.startswith("r_") and bend_axis(rig, joint) == 2:
        return -1.0
    return 1.0


def bend_problems(rig: Rig, joint: int, degrees: float) -> list[str]:
    """What goes wrong when only ``joint`` bends by ``degrees`` about its bend axis."""
    s = rig.skeleton
    v, f, w = rig.mesh.vertices, rig.mesh.faces, rig.weights
    angles = np.zeros((s.num_joints, 3))
    angles[joint, bend_axis(rig, joint)] = np.radians(degrees)
    posed = rig.skin(angles).astype(np.float64)
    moved = np.linalg.norm(posed - v, axis=1)
    transforms = rig.skinning_matrices(s.world_transforms(angles))  # M_j, (J, 4, 4)
    rigid = v @ transforms[joint, :3, :3].T + transforms[joint, :3, 3]  # p moved with joint
    problems = []

    if moved.max() < 0.03 * height(rig):
        problems.append(f"moves the skin only {moved.max():.3f}")
    # The skin around the far end of the bone is carried along rigidly.
    pos = joint_positions(rig)
    tip = s.children[joint][0] if s.children[joint] else joint
    around_tip = np.argsort(np.linalg.norm(v - pos[tip], axis=1), kind="stable")[:30]
    lag = np.linalg.norm(posed[around_tip] - rigid[around_tip], axis=1)
    if np.any(lag > 0.2 * np.linalg.norm(rigid[around_tip] - v[around_tip], axis=1)):
        problems.append(f"skin around {s.names[tip]} does not follow")
    # Skin far from every bent bone stays where it was.
    below = subtree(rig, joint)
    bones = [(p, c) for p, c in body_bones(rig) if c in below]
    far = bone_distance(rig, v, bones) > FAR_FROM_BONES
    if far.any() and moved[far].max() > 1e-5:
        problems.append(f"drags skin {FAR_FROM_BONES} m away by {moved[far].max():.3f}")
    # The skin stays in one piece: no edge torn long, few triangles turned over. A
    # triangle's expected normal turns with the blend of its corners' joint rotations.
    edges, _ = edges_with_counts(f)
    stretch = np.linalg.norm(posed[edges[:, 0]] - posed[edges[:, 1]], axis=1) / np.linalg.norm(
        v[edges[:, 0]] - v[edges[:, 1]], axis=1
    )
    if stretch.max() > MAX_STRETCH:
        problems.append(f"stretches an edge {stretch.max():.1f}x")
    blended = np.einsum("fj,jab->fab", w[f].mean(axis=1), transforms[:, :3, :3])
    expected = np.einsum("fab,fb->fa", blended, face_normals(v, f))
    flipped = np.count_nonzero(np.sum(expected * face_normals(posed, f), axis=1) < 0)
    if flipped > MAX_FLIPPED_FRACTION * len(f):
        problems.append(f"turns {flipped} triangles over")
    return problems


def test_bending_any_weighted_joint_deforms_the_skin_cleanly(rig):
    joints = [j for j in weighted_joints(rig) if j != rig.skeleton.root]
    assert len(joints) >= 15
    report = {}
    for j in joints:
        bends = [BEND_DEGREES, -BEND_DEGREES]
        if any(part in rig.skeleton.names[j] for part in LIMB_JOINTS):
            bends.append(natural_sign(rig, j) * DEEP_BEND_DEGREES)
        for degrees in bends:
            problems = bend_problems(rig, j, degrees)
            if problems:
                report[f"{rig.skeleton.names[j]} {degrees:+.0f}°"] = problems
    assert not report, report


def test_the_pose_checks_catch_broken_weights(rig):
    """Guard the guard: random weights, or weights on the mirror-image joints, must fail."""
    rng = np.random.default_rng(0)
    w = rng.random(rig.weights.shape) * (rig.weights.sum(axis=0) > 0)
    keep = np.argsort(-w, axis=1)[:, :4]
    random = np.zeros_like(w)
    np.put_along_axis(random, keep, np.take_along_axis(w, keep, axis=1), axis=1)
    random /= random.sum(axis=1, keepdims=True)
    names = rig.skeleton.names
    mirror = [
        names.index({"l": "r", "r": "l"}[n[0]] + n[1:]) if n[:2] in ("l_", "r_") else j
        for j, n in enumerate(names)
    ]
    swapped = rig.weights[:, mirror]
    elbow = names.index("l_elbow")
    for weights in (random, swapped):
        broken = Rig(rig.skeleton, rig.mesh, weights)
        assert bend_problems(broken, elbow, BEND_DEGREES)
