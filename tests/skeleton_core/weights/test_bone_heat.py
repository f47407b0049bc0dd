"""Automatic weights by bone heat: the Laplacian and the visibility test against plain
references written from their formulas, and the weights on the real rigs against the
course's (which Pinocchio's bone heat made)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse
from real_rigs import cached_rig
from weight_rigs import blender_character, flat_box, mixamo_robot, tube

from skeleton_core import Mesh, Rig, Skeleton, load_rig
from skeleton_core.errors import Cancelled
from skeleton_core.weights import (
    SegmentVisibility,
    auto_weights,
    bone_heat,
    cotangent_laplacian,
    diagnose,
    heat_bones,
)
from skeleton_core.weights._common import as_csr

# Blender 5.0.1's own automatic weights (parent_set ARMATURE_AUTO over the same bone
# segments), mean total-variation distance per vertex to the course's weights, measured
# by scripts/blender_bone_heat.py: the target is to be no farther.
BLENDER_TV = {"Model1": 0.0621, "Model2": 0.0582, "Model3": 0.0591, "Model4": 0.0439}


# --- plain references -------------------------------------------------------------


def reference_laplacian(points, faces) -> tuple[np.ndarray, np.ndarray]:
    """C (dense) and the vertex areas, triangle by triangle: for each corner k, the
    opposite edge (i, j) gains ½ cot of the angle at k; C_ii = −Σ_j C_ij; A_i sums the
    areas of the triangles having i."""
    n = len(points)
    matrix, areas = np.zeros((n, n)), np.zeros(n)
    for triangle in faces:
        for k in range(3):
            corner, i, j = triangle[k], triangle[(k + 1) % 3], triangle[(k + 2) % 3]
            u, v = points[i] - points[corner], points[j] - points[corner]
            cot = float(u @ v) / float(np.linalg.norm(np.cross(u, v)))
            matrix[i, j] += cot / 2
            matrix[j, i] += cot / 2
        a, b, c = (points[t] for t in triangle)
        area = float(np.linalg.norm(np.cross(b - a, c - a))) / 2
        for t in triangle:
            areas[t] += area
    matrix[np.diag_indices(n)] = -matrix.sum(axis=1)
    return matrix, areas


def reference_blocked(points, faces, start, end, skip, tmin=1e-7) -> bool:
    """Whether segment start -> end crosses a triangle (Möller–Trumbore), one by one."""
    direction = end - start
    for triangle in faces:
        if skip in triangle:
            continue
        v0, v1, v2 = (points[t] for t in triangle)
        e1, e2 = v1 - v0, v2 - v0
        p = np.cross(direction, e2)
        det = float(e1 @ p)
        if det == 0:
            continue
        s = start - v0
        u = float(s @ p) / det
        q = np.cross(s, e1)
        v = float(direction @ q) / det
        t = float(e2 @ q) / det
        if u >= 0 and v >= 0 and u + v <= 1 and tmin < t <= 1:
            return True
    return False


def jittered_grid(rows: int, columns: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A bumpy triangulated sheet: (rows * columns, 3) points and their triangles."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(columns, dtype=float), np.arange(rows, dtype=float))
    points = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    points += rng.uniform(-0.25, 0.25, points.shape)
    faces = []
    for r in range(rows - 1):
        for c in range(columns - 1):
            a = r * columns + c
            faces += [(a, a + 1, a + columns + 1), (a, a + columns + 1, a + columns)]
    return points, np.array(faces)


def mean_tv(weights, reference) -> float:
    """Mean over vertices of ½ Σ_j |w_ij − r_ij|, the reference rows normalised."""
    reference = as_csr(reference).toarray()
    reference /= reference.sum(axis=1, keepdims=True)
    return float(0.5 * np.abs(as_csr(weights).toarray() - reference).sum(axis=1).mean())


# --- the Laplacian ----------------------------------------------------------------


@pytest.mark.parametrize("seed", range(3))
def test_the_cotangent_matrix_is_the_per_triangle_formula(seed):
    points, faces = jittered_grid(5, 6, seed)
    matrix, areas = cotangent_laplacian(points, faces)
    expected, expected_areas = reference_laplacian(points, faces)
    np.testing.assert_allclose(matrix.toarray(), expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(areas, expected_areas, rtol=1e-12)
    assert abs(matrix - matrix.T).max() == 0  # symmetric, exactly
    np.testing.assert_allclose(matrix @ np.ones(len(points)), 0.0, atol=1e-12)  # L 1 = 0


def test_the_laplacian_of_a_closed_box_is_symmetric_and_kills_constants():
    points, faces = flat_box((0, 0, 0), 2.0)
    closed = np.unique(points.round(9), axis=0, return_inverse=True)
    matrix, areas = cotangent_laplacian(closed[0], closed[1].ravel()[faces])
    expected, expected_areas = reference_laplacian(closed[0], closed[1].ravel()[faces])
    np.testing.assert_allclose(matrix.toarray(), expected, atol=1e-12)
    np.testing.assert_allclose(areas, expected_areas)
    np.testing.assert_allclose(areas.sum(), 3 * 24.0)  # each triangle counted 3 times
    np.testing.assert_allclose(matrix @ np.ones(8), 0.0, atol=1e-12)


# --- the solve --------------------------------------------------------------------


def heat_system(seed: int, pieces: int = 1) -> scipy.sparse.csr_array:
    """(−C + diag(A h)), h > 0 random: the kind of SPD system bone heat solves, over
    ``pieces`` jittered sheets that share no vertex."""
    rng = np.random.default_rng(seed)
    blocks = []
    for piece in range(pieces):
        points, faces = jittered_grid(9, 11, seed + piece)
        matrix, areas = cotangent_laplacian(points, faces)
        heat = rng.uniform(1.0, 5.0, len(points))
        blocks.append(scipy.sparse.diags_array(areas * heat) - matrix)
    return scipy.sparse.csr_array(scipy.sparse.block_diag(blocks))


@pytest.mark.parametrize(
    ("backend", "ordered"),
    [("cholmod", True), ("superlu", True), ("superlu", False)],
    ids=["cholmod", "superlu-metis", "superlu-mmd"],
)
@pytest.mark.parametrize("pieces", [1, 3])
def test_the_factor_solves_every_column_as_a_dense_solve_does(
    monkeypatch, backend, ordered, pieces
):
    from skeleton_core.weights import cholesky

    system = heat_system(pieces, pieces)
    if not ordered:  # as without pymetis
        monkeypatch.setattr(cholesky, "fill_reducing_order", lambda matrix: None)
    rhs = np.random.default_rng(pieces).normal(size=(system.shape[0], 5))
    factor = cholesky.SymmetricFactor(system, backend=backend)
    assert factor.backend == backend
    solved = factor.solve(rhs)
    expected = np.linalg.solve(system.toarray(), rhs)
    np.testing.assert_allclose(solved, expected, rtol=1e-9, atol=1e-11)


def test_cholmod_is_the_default_factor_where_scikit_sparse_is_installed():
    # make test installs scikit-sparse (and SuiteSparse): a missing one fails here.
    import sksparse.cholmod  # noqa: F401

    from skeleton_core.weights.cholesky import SymmetricFactor, default_backend

    assert default_backend() == "cholmod"
    assert SymmetricFactor(heat_system(1, 1)).backend == "cholmod"


def test_a_system_cholmod_finds_indefinite_goes_to_superlu():
    from skeleton_core.weights.cholesky import SymmetricFactor

    system = heat_system(1, 1).toarray()
    system[0, 0] = -system[0, 0]  # symmetric, not positive definite, still invertible
    factor = SymmetricFactor(scipy.sparse.csr_array(system), backend="cholmod")
    assert factor.backend == "superlu"
    rhs = np.random.default_rng(3).normal(size=(len(system), 2))
    np.testing.assert_allclose(factor.solve(rhs), np.linalg.solve(system, rhs), rtol=1e-8)


def test_an_unknown_factor_backend_is_refused():
    from skeleton_core.weights.cholesky import SymmetricFactor

    with pytest.raises(ValueError, match="backend must be one of"):
        SymmetricFactor(heat_system(1, 1), backend="umfpack")


def test_the_fill_reducing_order_is_a_permutation_of_every_row():
    from skeleton_core.weights.cholesky import fill_reducing_order

    system = heat_system(5, pieces=2)
    order = fill_reducing_order(system)
    assert sorted(order.tolist()) == list(range(system.shape[0]))
    lonely = scipy.sparse.csr_array(np.eye(3))  # rows sharing no entry: any order
    assert sorted(fill_reducing_order(lonely).tolist()) == [0, 1, 2]
    path = scipy.sparse.diags_array([-1.0, 2.0, -1.0], offsets=[-1, 0, 1], shape=(4, 4))
    mixed = scipy.sparse.csr_array(scipy.sparse.block_diag([path, np.eye(2)]))  # + 2 alone
    assert sorted(fill_reducing_order(mixed).tolist()) == list(range(6))


# --- visibility -------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(3))
def test_the_grid_walk_finds_the_crossings_a_plain_loop_finds(seed):
    rng = np.random.default_rng(seed)
    points, faces = jittered_grid(7, 7, seed)
    points[:, 2] = rng.uniform(-1, 1, len(points))  # a crumpled sheet
    soup = rng.uniform(0, 6, (30, 3, 3))  # and loose triangles
    points = np.concatenate([points, soup.reshape(-1, 3)])
    faces = np.concatenate([faces, 49 + np.arange(90).reshape(30, 3)])
    visibility = SegmentVisibility(points, faces)
    count = 300
    skip = rng.integers(-1, len(points), count)
    starts = np.where(
        skip[:, None] >= 0, points[np.maximum(skip, 0)], rng.uniform(0, 6, (count, 3))
    )
    ends = rng.uniform(-1, 7, (count, 3))
    found = visibility.blocked(starts, ends, skip)
    expected = [
        reference_blocked(points, faces, a, b, s)
        for a, b, s in zip(starts, ends, skip, strict=True)
    ]
    assert found.tolist() == expected
    assert 0.2 < np.mean(expected) < 0.9  # both kinds well represented


def test_a_tube_hides_the_outside_from_its_axis_but_not_its_own_wall():
    points, faces = tube((0, 0, 0), (0, 0, 4), 1.0, 12, 9)
    visibility = SegmentVisibility(points, faces)
    inside = np.array([[0.0, 0.0, 2.0]] * 2)
    # From a wall vertex to the axis: clear (its own triangles do not count).
    wall = 4 * 13 + 3
    assert not visibility.blocked(points[[wall]], inside[:1], [wall])[0]
    # From outside the tube to the axis: through the wall.
    assert visibility.blocked(np.array([[3.0, 0.0, 2.0]]), inside[:1], [-1])[0]


# --- bones ------------------------------------------------------------------------


def test_a_6837_rig_has_no_root_bone_and_each_column_runs_to_its_children(models_dir):
    rig = cached_rig(str(models_dir / "Model1"))
    bones = heat_bones(rig)
    skeleton = rig.skeleton
    assert 0 not in bones.columns
    assert set(bones.columns.tolist()) == set(range(1, skeleton.num_joints))
    positions = np.linalg.inv(rig.inverse_bind_matrices)[:, :3, 3]
    for start, end, joint in zip(bones.starts, bones.ends, bones.columns, strict=True):
        np.testing.assert_allclose(start, positions[joint])
        children = skeleton.children[joint]
        if children:
            assert any(np.allclose(end, positions[c]) for c in children)
        else:  # a leaf: away from its parent
            assert np.linalg.norm(end - start) > 0


def leg_rig(with_foot: bool = True) -> Rig:
    """A leg as a course rig places it: hip (root), knee, and the leaf at the ankle, the
    shin a tube down to it and the foot a box reaching forward (+z) from below it."""
    skeleton = Skeleton([(0, 2, 0), (0, -1, 0), (0, -0.9, 0)], [-1, 0, 1])
    shin, shin_faces = tube((0, 2, 0), (0, 0.15, 0), 0.12, 10, 12)
    pieces, faces = [shin], [shin_faces]
    if with_foot:
        foot, foot_faces = flat_box((0, 0.05, 0.25), 0.1)
        foot[:, 2] = np.where(foot[:, 2] > 0.25, 0.6, -0.05)  # a box from z -0.05 to 0.6
        pieces.append(foot)
        faces.append(foot_faces + len(shin))
    points = np.concatenate(pieces)
    weights = np.zeros((len(points), 3))
    weights[:, 1] = 1.0
    return Rig(skeleton, Mesh(points, np.concatenate(faces)), weights)


def reference_leaf_end(points, joints, leaf, parent) -> np.ndarray:
    """The leaf's bone end by its rule, point by point: of the points nearest the leaf
    (over every joint) and past it along its parent bone, toward their mean, as far as
    the farthest."""
    along = joints[leaf] - joints[parent]
    past = []
    for point in points:
        nearest = int(np.argmin([np.linalg.norm(point - joint) for joint in joints]))
        if nearest == leaf and (point - joints[leaf]) @ along > 0:
            past.append(point - joints[leaf])
    toward = np.mean(past, axis=0)
    toward /= np.linalg.norm(toward)
    return joints[leaf] + toward * max(float(p @ toward) for p in past)


def test_a_leaf_bone_runs_into_the_skin_past_it():
    rig = leg_rig()
    joints = np.array([[0, 2, 0], [0, 1, 0], [0, 0.1, 0]], dtype=float)
    bones = heat_bones(rig)
    end = bones.ends[bones.columns == 2][0]
    np.testing.assert_allclose(end, reference_leaf_end(rig.mesh.vertices, joints, 2, 1))
    # Into the foot, forward and down from the ankle, to near its toe (z = 0.6).
    direction = (end - joints[2]) / np.linalg.norm(end - joints[2])
    assert direction[2] > 0.9 and direction[1] < 0 and end[2] > 0.5


def test_a_leaf_with_no_skin_past_it_continues_its_parent_for_half_its_length():
    rig = leg_rig(with_foot=False)  # the shin stops above the ankle
    bones = heat_bones(rig)
    np.testing.assert_allclose(bones.ends[bones.columns == 2][0], [0, 0.1 - 0.45, 0])


def test_the_course_head_sitting_on_the_root_runs_up_into_the_head(models_dir):
    rig = cached_rig(str(models_dir / "Model1"))
    bones = heat_bones(rig)
    positions = np.linalg.inv(rig.inverse_bind_matrices)[:, :3, 3]
    head = bones.ends[bones.columns == 3][0] - positions[3]
    up = np.ptp(rig.mesh.vertices[:, 1])
    # Up (y) into the head, about as far as the head reaches above the shoulders.
    top = rig.mesh.vertices[:, 1].max() - positions[3, 1]
    assert head[1] / np.linalg.norm(head) > 0.8
    assert 0.5 * top < head[1] < 1.1 * top and top < 0.25 * up


def test_a_gltf_rigs_joints_are_bones_and_its_carrier_nodes_get_no_weight():
    rig = blender_character()
    bones = heat_bones(rig, root_bone=True)
    joints = np.flatnonzero(rig.skeleton.is_joint)
    assert set(bones.columns.tolist()) <= set(joints.tolist())
    weights = bone_heat(rig, root_bone=True)
    carriers = np.flatnonzero(~rig.skeleton.is_joint)
    # The hat, bound to its own node, keeps it; no other vertex gets a carrier's weight.
    hat = next(p for p in rig.mesh.parts if p.name == "Hat")
    rows = slice(hat.vertex_start, hat.vertex_stop)
    assert (weights[rows] != as_csr(rig)[rows]).nnz == 0
    assert (
        weights[:, carriers].nnz
        == weights[rows][:, carriers].nnz
        == hat.vertex_stop - hat.vertex_start
    )


def test_rigid_parts_of_nodes_keep_them_and_the_skin_stays_in_place(gltf_dir):
    # RobotExpressive: 19 meshes; its hands are skinned in a bind space 100 times the
    # world's, the rest rigid parts of nodes that are not joints, in the world's.
    rig = load_rig(Path(gltf_dir) / "RobotExpressive.glb")
    result = auto_weights(rig)
    rigid = np.diff(as_csr(rig)[:, np.flatnonzero(~rig.skeleton.is_joint)].indptr) > 0
    assert 0 < rigid.sum() < rig.num_vertices
    before, after = as_csr(rig), as_csr(result.weights)
    assert (after[np.flatnonzero(rigid)] != before[np.flatnonzero(rigid)]).nnz == 0
    assert not np.isin(result.changed, np.flatnonzero(rigid)).any()
    assert f"{int(rigid.sum()):,} vertices of rigid parts keep their nodes" in result.report
    pose = np.zeros((rig.num_joints, 3))
    moved = np.linalg.norm(rig.with_weights(after).skin(pose) - rig.skin(pose), axis=1)
    diagonal = float(np.linalg.norm(np.ptp(rig.mesh.vertices, axis=0)))
    assert moved[rigid].max() == 0.0
    # The hands' rest pose is not their bind pose, so new weights move them a little.
    assert moved.max() < 0.05 * diagonal


def test_bone_heat_with_only_rigid_parts_chosen_says_so(gltf_dir):
    rig = load_rig(Path(gltf_dir) / "RobotExpressive.glb")
    rigid = np.diff(as_csr(rig)[:, np.flatnonzero(~rig.skeleton.is_joint)].indptr) > 0
    with pytest.raises(ValueError, match="rigid parts"):
        bone_heat(rig, vertices=np.flatnonzero(rigid)[:10])


# --- the weights ------------------------------------------------------------------


def every_row_sums_to_one(weights, max_influences=4) -> None:
    weights = as_csr(weights)
    counts = np.diff(weights.indptr)
    assert counts.min() >= 1 and counts.max() <= max_influences
    np.testing.assert_allclose(np.asarray(weights.sum(axis=1)).ravel(), 1.0, atol=1e-12)
    assert weights.data.min() > 0


@pytest.mark.parametrize("name", sorted(BLENDER_TV))
def test_the_course_weights_are_no_farther_than_blenders(models_dir, name):
    rig = cached_rig(str(models_dir / name))
    # All influences kept, as Blender keeps them: the methods compared, not the limit.
    untrimmed = bone_heat(rig, max_influences=rig.num_joints)
    distance = mean_tv(untrimmed, rig.weights)
    print(f"{name}: mean TV {distance:.4f} (Blender {BLENDER_TV[name]:.4f})")
    assert distance <= BLENDER_TV[name]
    limited = bone_heat(rig)
    every_row_sums_to_one(limited)
    print(f"{name}: mean TV, 4 influences, {mean_tv(limited, rig.weights):.4f}")
    assert mean_tv(limited, rig.weights) <= BLENDER_TV[name]


def posed_error(rig: Rig, weights, poses: int = 8, seed: int = 7) -> float:
    """Mean over random ±0.6 rad poses and vertices of |ours − course's| / diagonal."""
    ours = rig.with_weights(weights)
    diagonal = float(np.linalg.norm(np.ptp(rig.mesh.vertices, axis=0)))
    rng = np.random.default_rng(seed)
    errors = []
    for _ in range(poses):
        pose = rng.uniform(-0.6, 0.6, (rig.num_joints, 3))
        course, mine = rig.skin(pose).astype(float), ours.skin(pose).astype(float)
        errors.append(np.linalg.norm(course - mine, axis=1).mean() / diagonal)
    return float(np.mean(errors))


@pytest.mark.parametrize("name", sorted(BLENDER_TV))
def test_the_posed_skin_stays_near_the_courses(models_dir, name):
    rig = cached_rig(str(models_dir / name))
    error = posed_error(rig, bone_heat(rig))
    print(f"{name}: posed error {100 * error:.3f}% of the diagonal")
    assert error <= 0.003  # the target: 0.3% of the diagonal


def test_every_vertex_of_the_gltf_samples_is_weighted(gltf_dir):
    for path in sorted(Path(gltf_dir).glob("*.gl*")):
        rig = load_rig(path)
        every_row_sums_to_one(bone_heat(rig))


def test_every_vertex_of_a_mesh_in_pieces_is_weighted():
    # A limb tube with its bones inside, a box far from any bone (no bone is visible
    # from it: the nearest heats it), and a lone vertex in no triangle.
    limb, limb_faces = tube((0, 0, 0), (0, 4, 0), 0.5, 10, 12)
    box, box_faces = flat_box((5, 2, 0), 1.0)
    points = np.concatenate([limb, box, [[9.0, 9.0, 9.0]]])
    faces = np.concatenate([limb_faces, box_faces + len(limb)])
    skeleton = Skeleton([(0, -1, 0), (0, 1, 0), (0, 2, 0), (0, 2, 0)], [-1, 0, 1, 2])
    weights = np.zeros((len(points), 4))
    weights[:, 1] = 1.0
    rig = Rig(skeleton, Mesh(points, faces), weights)
    result = bone_heat(rig)
    every_row_sums_to_one(result)
    # Along the tube, the lower bone rules the bottom ring, the upper ones the top ring
    # (where joint 2's bone meets joint 3's, which continues it: they share).
    dense = result.toarray()
    top = slice(len(limb) - 11, len(limb))
    assert dense[:11, 1].min() > 0.9 and (dense[top, 2] + dense[top, 3]).min() > 0.9
    assert [f.kind for f in diagnose(rig, weights=result) if f.kind == "unweighted"] == []


def test_the_weights_are_whole_for_a_rigid_robot():
    rig = mixamo_robot()
    weights = bone_heat(rig)
    every_row_sums_to_one(weights)
    assert weights[:, np.flatnonzero(~rig.skeleton.is_joint)].nnz == 0


# --- re-weighting a selection -----------------------------------------------------


def planted_island(rig: Rig) -> tuple[scipy.sparse.csr_array, np.ndarray]:
    """The course's weights with a patch of the left shin weighted to the head."""
    weights = as_csr(rig).tolil()
    shin = np.flatnonzero(rig.dominant_joints == 6)
    seed = shin[len(shin) // 2]
    distance = np.linalg.norm(rig.mesh.vertices - rig.mesh.vertices[seed], axis=1)
    patch = np.flatnonzero(distance < 0.02)
    for vertex in patch:
        weights[vertex, :] = 0.0
        weights[vertex, 3] = 1.0
    return scipy.sparse.csr_array(weights), patch


def test_re_weighting_a_planted_island_removes_it_and_leaves_the_rest(models_dir):
    course = cached_rig(str(models_dir / "Model1"))
    weights, patch = planted_island(course)
    rig = course.with_weights(weights)
    islands = [f for f in diagnose(rig) if f.kind == "islands" and f.joint == 3]
    assert len(islands) == 1 and set(patch) <= set(islands[0].vertices.tolist())
    result = auto_weights(rig, vertices=islands[0].vertices)
    after = [f for f in diagnose(rig.with_weights(result.weights)) if f.kind == "islands"]
    assert [f for f in after if f.joint == 3] == []
    others = np.setdiff1d(np.arange(rig.num_vertices), islands[0].vertices)
    before, new = as_csr(rig), result.weights
    for name in ("indptr",):
        assert np.array_equal(
            np.diff(getattr(before[others], name)), np.diff(getattr(new[others], name))
        )
    assert np.array_equal(before[others].indices, new[others].indices)
    assert before[others].data.tobytes() == new[others].data.tobytes()  # bit for bit
    assert set(result.changed.tolist()) <= set(islands[0].vertices.tolist())
    every_row_sums_to_one(new[islands[0].vertices])


def test_progress_rises_to_one_and_cancel_stops(models_dir):
    rig = cached_rig(str(models_dir / "Model1"))
    seen = []
    bone_heat(rig, progress=seen.append)
    assert seen == sorted(seen) and seen[-1] == 1.0 and len(seen) > 3
    # Between the factor's ordering and its numeric factorisation too: a chance to cancel.
    assert {0.5, 0.55, 0.6} <= set(seen)
    calls = []

    def cancel_after_two() -> bool:
        calls.append(1)
        return len(calls) > 2

    with pytest.raises(Cancelled):
        bone_heat(rig, cancelled=cancel_after_two)


def test_the_report_says_what_bone_heat_did(models_dir):
    rig = cached_rig(str(models_dir / "Model1"))
    result = auto_weights(rig)
    assert result.title == "Automatic weights 4"
    assert result.report.startswith(
        "Automatic weights 4: bone heat from 18 bones of 17 joints over 13,336 vertices in 1 piece"
    )
    assert math.isclose(float(result.weights.sum()), rig.num_vertices)
