"""Surface measures of a posed skin, held to plain loops written from the formulas and to
analytic cases: a cube's volume, a uniformly scaled mesh, open and misoriented meshes."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from distortion_reference import loop_area, loop_area_change, loop_volume

from skeleton_core import load_rig
from skeleton_core.deform.distortion import (
    LOG2_LIMIT,
    SkinMeasures,
    bbox_diagonal,
    closedness,
    region_area_change,
    signed_volume,
    triangle_areas,
)

# Unit cube corners: index x + 2y + 4z. Each side as a quad, counter-clockwise seen
# from outside, split into two triangles.
CUBE_POINTS = np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], dtype=float)
CUBE_QUADS = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
CUBE_FACES = np.array([t for a, b, c, d in CUBE_QUADS for t in ((a, b, c), (a, c, d))])


@functools.cache
def model1():
    from conftest import real_models_dir

    return load_rig(real_models_dir() / "Model1")


@pytest.fixture
def rig(models_dir):
    return model1()


def posed(rig, seed: int = 3, spread: float = 0.8) -> np.ndarray:
    pose = np.random.default_rng(seed).uniform(-spread, spread, (rig.num_joints, 3))
    return rig.skin(pose)


# --- closedness ---------------------------------------------------------------------------


def test_the_cube_is_closed_and_its_volume_is_its_side_cubed():
    check = closedness(CUBE_FACES)
    assert check.closed
    assert check.num_edges == 18  # 12 sides + 6 diagonals
    for side, shift in ((1.0, (0, 0, 0)), (2.5, (10.0, -3.0, 7.0))):
        points = CUBE_POINTS * side + shift
        assert signed_volume(points, CUBE_FACES) == pytest.approx(side**3, rel=1e-12)
        assert loop_volume(points, CUBE_FACES) == pytest.approx(side**3, rel=1e-12)


def test_a_cube_without_one_side_is_open_along_that_sides_rim():
    check = closedness(CUBE_FACES[2:])
    assert not check.closed
    assert (check.boundary_edges, check.nonmanifold_edges, check.misoriented_edges) == (4, 0, 0)
    assert str(check) == "open: 4 boundary edges"
    measures = SkinMeasures(CUBE_POINTS, CUBE_FACES[2:])
    assert measures.volume_ratio(CUBE_POINTS * 2) is None


def test_a_flipped_face_makes_its_three_edges_misoriented():
    faces = CUBE_FACES.copy()
    faces[5] = faces[5, ::-1]
    check = closedness(faces)
    assert (check.boundary_edges, check.nonmanifold_edges, check.misoriented_edges) == (0, 0, 3)
    assert not check.closed


def test_a_fin_on_an_edge_makes_it_non_manifold():
    points = np.vstack([CUBE_POINTS, [[0.5, 0.5, 2.0]]])
    faces = np.vstack([CUBE_FACES, [[4, 5, 8]]])
    check = closedness(faces)
    assert (check.boundary_edges, check.nonmanifold_edges, check.misoriented_edges) == (2, 1, 0)
    assert "non-manifold" in str(check)
    assert SkinMeasures(points, faces).volume_ratio(points) is None


def test_faces_with_a_repeated_corner_are_left_out_of_the_check():
    faces = np.vstack([CUBE_FACES, [[0, 0, 7], [3, 5, 3]]])
    assert closedness(faces).closed
    assert signed_volume(CUBE_POINTS, faces) == pytest.approx(1.0)


def test_the_6837_rigs_are_closed(rig):
    check = SkinMeasures(rig.rest_points, rig.mesh.faces).closedness
    assert check.closed, str(check)
    assert check.num_edges == 3 * len(rig.mesh.faces) // 2


# --- volume ---------------------------------------------------------------------------------


def test_a_tetrahedron_has_volume_one_sixth():
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    assert closedness(faces).closed
    assert signed_volume(points, faces) == pytest.approx(1 / 6)
    assert signed_volume(points, faces[:, ::-1]) == pytest.approx(-1 / 6)


def test_posed_volume_matches_the_plain_sum(rig):
    points = posed(rig)
    measures = SkinMeasures(rig.rest_points, rig.mesh.faces)
    expected = loop_volume(points, rig.mesh.faces)
    assert measures.volume(points) == pytest.approx(expected, rel=1e-9)
    bind = loop_volume(rig.rest_points, rig.mesh.faces)
    assert measures.bind_volume == pytest.approx(bind, rel=1e-9)
    assert measures.volume_ratio(points) == pytest.approx(expected / bind, rel=1e-9)
    assert measures.volume_ratio(rig.rest_points) == pytest.approx(1.0, abs=1e-12)


def test_scaling_scales_the_volume_by_the_cube():
    measures = SkinMeasures(CUBE_POINTS, CUBE_FACES)
    assert measures.volume_ratio(CUBE_POINTS * 1.5 + 4.0) == pytest.approx(1.5**3)


# --- area change ------------------------------------------------------------------------------


def test_triangle_areas_match_the_plain_formula(rig):
    points = posed(rig)
    faces = rig.mesh.faces
    areas = triangle_areas(points, faces)
    picked = np.random.default_rng(0).choice(len(faces), 300, replace=False)
    expected = [loop_area(points, faces[f]) for f in picked]
    np.testing.assert_allclose(areas[picked], expected, rtol=1e-9)


@pytest.mark.parametrize("scale", [0.5, 1.0, 2.0, 3.7])
def test_a_uniformly_scaled_mesh_changes_area_by_log2_s_squared(rig, scale):
    measures = SkinMeasures(rig.rest_points, rig.mesh.faces)
    shift = np.array([0.3, -1.0, 2.0])
    change = measures.area_change(rig.rest_points.astype(np.float64) * scale + shift)
    np.testing.assert_allclose(change, np.log2(scale**2), atol=1e-9)


def test_area_change_matches_the_plain_loop(rig):
    points = posed(rig, seed=5)
    measures = SkinMeasures(rig.rest_points, rig.mesh.faces)
    expected = loop_area_change(rig.rest_points, points, rig.mesh.faces, measures.size)
    change = measures.area_change(points)
    assert change.shape == (rig.num_vertices,) and change.dtype == np.float64
    np.testing.assert_allclose(change, expected, atol=1e-9)
    assert np.abs(change).max() > 0.1, "the pose must stretch something"
    out = np.full(rig.num_vertices, np.nan)
    assert measures.area_change(points, out=out) is out
    np.testing.assert_array_equal(out, change)


def test_degenerate_bind_triangles_give_finite_values_by_the_documented_rule():
    # A square of two triangles, and a third triangle of zero area at rest (0, 1, 4
    # collinear), whose corner 4 lies on it alone.
    bind = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0]], dtype=float)
    faces = np.array([[0, 1, 2], [0, 2, 3], [0, 1, 4]])
    measures = SkinMeasures(bind, faces)
    np.testing.assert_array_equal(measures.valid_faces, [True, True, False])
    stretched = bind.copy()
    stretched[4] = [2, 5, 0]  # the degenerate triangle gains area: still left out
    stretched[2] = [2, 2, 0]
    change = measures.area_change(stretched)
    assert np.all(np.isfinite(change))
    expected = loop_area_change(bind, stretched, faces, measures.size)
    np.testing.assert_allclose(change, expected, atol=1e-12)
    assert change[4] == 0.0, "a vertex on degenerate triangles only is 'unchanged'"
    np.testing.assert_allclose(change[3], math.log2(loop_area(stretched, faces[1]) / 0.5))
    flat = bind.copy()
    flat[2] = flat[0]  # triangle 0 collapses to a segment; triangle 1 too
    change = measures.area_change(flat)
    assert np.all(np.isfinite(change))
    np.testing.assert_allclose(change[[0, 2, 3]], -LOG2_LIMIT)
    np.testing.assert_allclose(change[1], -LOG2_LIMIT)


# --- difference -------------------------------------------------------------------------------


def test_difference_is_distance_over_the_rest_diagonal(rig):
    a, b = posed(rig, seed=1), posed(rig, seed=2)
    measures = SkinMeasures(rig.rest_points, rig.mesh.faces)
    low = [min(float(p[k]) for p in rig.rest_points) for k in range(3)]
    high = [max(float(p[k]) for p in rig.rest_points) for k in range(3)]
    size = math.dist(low, high)
    assert measures.size == pytest.approx(size, rel=1e-12)
    assert bbox_diagonal(rig.rest_points) == pytest.approx(size, rel=1e-12)
    difference = measures.difference(a, b)
    for vertex in np.random.default_rng(0).choice(rig.num_vertices, 200, replace=False):
        distance = math.dist(map(float, a[vertex]), map(float, b[vertex]))
        assert difference[vertex] == pytest.approx(distance / size, rel=1e-9, abs=1e-15)
    np.testing.assert_array_equal(measures.difference(a, a), 0.0)


# --- per joint --------------------------------------------------------------------------------


def test_region_area_change_is_the_mean_absolute_change_per_dominant_joint(rig):
    measures = SkinMeasures(rig.rest_points, rig.mesh.faces)
    change = measures.area_change(posed(rig, seed=9))
    means, counts = region_area_change(change, rig.dominant_joints, rig.num_joints)
    for joint in range(rig.num_joints):
        mine = [abs(c) for c, d in zip(change, rig.dominant_joints, strict=True) if d == joint]
        assert counts[joint] == len(mine)
        assert means[joint] == pytest.approx(sum(mine) / len(mine) if mine else 0.0, abs=1e-12)
    assert counts[0] == 0 and means[0] == 0.0  # Model1's root dominates no vertex
