"""Area-weighted vertex normals of the deformed mesh, into the caller's buffer."""

from __future__ import annotations

import math

import numpy as np
import pytest
import reference as ref
from hypothesis import given
from hypothesis import strategies as st

from skeleton_core import Mesh, Rig, Skeleton, VertexNormals, load_rig


def normals_of(points, faces) -> np.ndarray:
    points = np.ascontiguousarray(points, dtype=np.float32)
    return VertexNormals(np.asarray(faces), len(points)).compute(points)


def test_a_counter_clockwise_triangle_faces_plus_z():
    points = [[0, 0, 0], [2, 0, 0], [0, 3, 0]]
    np.testing.assert_allclose(normals_of(points, [[0, 1, 2]]), [[0, 0, 1]] * 3, atol=1e-7)
    np.testing.assert_allclose(normals_of(points, [[0, 2, 1]]), [[0, 0, -1]] * 3, atol=1e-7)


def test_shared_vertex_weights_faces_by_area():
    # Vertex 0 is on a big face in the xy plane (area 8, normal +z) and a small one in
    # the xz plane (area 0.5; (0,0,1) x (1,0,0) = +y). Area weighting: (0, 0.5, 8) up to
    # scale, i.e. (0, 1, 16) / sqrt(257); an unweighted average would be (0, 1, 1) / sqrt(2).
    points = [[0, 0, 0], [4, 0, 0], [0, 4, 0], [0, 0, 1], [1, 0, 0]]
    faces = [[0, 1, 2], [0, 3, 4]]
    got = normals_of(points, faces)
    np.testing.assert_allclose(got[0], np.array([0, 1, 16]) / math.sqrt(257), atol=1e-6)
    np.testing.assert_allclose(got[1], [0, 0, 1], atol=1e-7)
    np.testing.assert_allclose(got[3], [0, 1, 0], atol=1e-7)


def test_opposite_faces_cancel_to_a_finite_result():
    # The same triangle listed both ways round: the sum vanishes. No NaN may come out.
    got = normals_of([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 1]])
    assert np.all(np.isfinite(got))


def test_an_isolated_vertex_gets_a_finite_normal():
    got = normals_of([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]], [[0, 1, 2]])
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got[:3], [[0, 0, 1]] * 3, atol=1e-7)


@st.composite
def meshes(draw):
    count = draw(st.integers(3, 20))
    coordinate = st.floats(-5, 5, allow_nan=False)
    points = np.array(
        draw(
            st.lists(st.tuples(coordinate, coordinate, coordinate), min_size=count, max_size=count)
        ),
        dtype=np.float32,
    )
    corner = st.integers(0, count - 1)
    faces = draw(
        st.lists(
            st.tuples(corner, corner, corner).filter(lambda f: len(set(f)) == 3),
            min_size=1,
            max_size=40,
        )
    )
    return points.reshape(count, 3), np.array(faces).reshape(-1, 3)


@given(meshes())
def test_normals_match_the_reference(mesh):
    points, faces = mesh
    got = normals_of(points, faces)
    expected, lengths = ref.vertex_normals(points, faces)
    assert got.shape == points.shape and got.dtype == np.float32
    # Where the summed normal is well above float32 cancellation noise, directions agree.
    scale = np.abs(points).max() ** 2 + 1e-30
    for sums_length, a, b in zip(lengths, got, expected, strict=True):
        if sums_length > 1e-3 * scale:
            np.testing.assert_allclose(a, b, atol=1e-3)
            assert abs(np.linalg.norm(a) - 1) < 1e-5
    assert np.all(np.isfinite(got))  # vertices on no face, or cancelling faces, too


def test_out_buffer_is_filled_and_returned():
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    normals = VertexNormals(np.array([[0, 1, 2]]), 3)
    buffer = np.full((3, 3), np.nan, np.float32)
    assert normals.compute(points, out=buffer) is buffer
    np.testing.assert_allclose(buffer, [[0, 0, 1]] * 3, atol=1e-7)
    # The same object again, for another shape of the mesh: overwritten.
    moved = np.array([[0, 0, 0], [0, 1, 0], [1, 0, 0]], np.float32)
    normals.compute(moved, out=buffer)
    np.testing.assert_allclose(buffer, [[0, 0, -1]] * 3, atol=1e-7)


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros((3, 3)),
        np.zeros((2, 3), np.float32),
        np.zeros((3, 3), np.float32, order="F"),
        np.zeros((3, 6), np.float32)[:, ::2],
        [[0.0] * 3] * 3,
    ],
)
def test_wrong_buffers_are_rejected(bad):
    normals = VertexNormals(np.array([[0, 1, 2]]), 3)
    good = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    with pytest.raises(ValueError):
        normals.compute(good, out=bad)
    with pytest.raises(ValueError):
        normals.compute(bad)


def test_read_only_out_is_rejected_but_read_only_points_are_fine():
    normals = VertexNormals(np.array([[0, 1, 2]]), 3)
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], np.float32)
    points.flags.writeable = False
    np.testing.assert_allclose(normals.compute(points), [[0, 0, 1]] * 3, atol=1e-7)
    out = np.zeros((3, 3), np.float32)
    out.flags.writeable = False
    with pytest.raises(ValueError):
        normals.compute(points, out=out)


def test_normals_follow_the_deformed_mesh():
    # A flat quad bound to a joint that turns 90 degrees about x: the normal turns with it.
    skel = Skeleton([[0, 0, 0], [0, 0, 0]], [-1, 0])
    mesh = Mesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]])
    rig = Rig(skel, mesh, [[0, 1]] * 4)
    np.testing.assert_allclose(
        rig.vertex_normals.compute(rig.skin(np.zeros((2, 3)))), [[0, 0, 1]] * 4, atol=1e-6
    )
    posed = rig.skin(np.array([[0, 0, 0], [math.pi / 2, 0, 0]]))
    np.testing.assert_allclose(rig.vertex_normals.compute(posed), [[0, -1, 0]] * 4, atol=1e-6)


def test_a_posed_real_rig_matches_the_reference(models_dir):
    rig = load_rig(models_dir / "Model1")
    angles = np.random.default_rng(3).uniform(-0.8, 0.8, size=(18, 3))
    posed = rig.skin(angles)
    buffer = np.empty_like(posed)
    assert rig.vertex_normals.compute(posed, out=buffer) is buffer
    expected, lengths = ref.vertex_normals(posed, rig.mesh.faces)
    well_defined = lengths > 1e-3 * np.median(lengths)
    assert well_defined.mean() > 0.99
    assert np.abs(buffer[well_defined] - expected[well_defined]).max() < 1e-3
    np.testing.assert_allclose(np.linalg.norm(buffer[well_defined], axis=1), 1, atol=1e-5)


def test_the_region_of_moved_vertices_is_their_faces_and_those_faces_corners():
    """``region`` against the plain definition: every face with a corner among the
    vertices, every corner of those faces, each once."""
    rng = np.random.default_rng(3)
    faces = rng.integers(0, 200, (500, 3))
    normals = VertexNormals(faces, 200)
    for vertices in (np.array([], dtype=np.int64), np.array([7]), rng.choice(200, 40)):
        found_faces, corners = normals.region(vertices)
        expected = np.flatnonzero(np.isin(faces, vertices).any(axis=1))
        assert np.array_equal(np.sort(found_faces), expected)
        assert len(set(found_faces.tolist())) == len(found_faces)
        assert np.array_equal(np.sort(corners), np.unique(faces[expected]))
