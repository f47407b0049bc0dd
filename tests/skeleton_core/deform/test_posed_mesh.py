"""PosedMesh: incremental skinning must equal a full recomputation, and touch only what moved."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse
from hypothesis import given, settings
from hypothesis import strategies as st
from tube_rigs import RIGS

from skeleton_core import PosedMesh, Rig, VertexNormals, load_rig


def _buffers(rig: Rig) -> tuple[np.ndarray, np.ndarray]:
    return (
        np.empty((rig.num_vertices, 3), dtype=np.float32),
        np.empty((rig.num_vertices, 3), dtype=np.float32),
    )


def _reference(rig: Rig, pose: np.ndarray, method: str = "lbs") -> tuple[np.ndarray, np.ndarray]:
    """A full, fresh skin and normals: what every incremental update must reproduce."""
    points = rig.skin(pose, method=method)
    return points, VertexNormals(rig.mesh.faces, rig.num_vertices).compute(points)


@pytest.mark.parametrize("method", ["lbs", "dqs", "cor"])
@pytest.mark.parametrize("layout", sorted(RIGS))
@settings(max_examples=15, deadline=None)
@given(
    edits=st.lists(
        st.tuples(st.integers(0, 11), st.integers(0, 2), st.floats(-3.0, 3.0)),
        min_size=1,
        max_size=8,
    )
)
def test_any_edit_sequence_matches_a_full_recomputation(method, layout, edits):
    rig = RIGS[layout]
    assert rig.skin_weights.layout == layout
    points, normals = _buffers(rig)
    posed = PosedMesh(rig, points, normals, method=method)
    pose = np.zeros((rig.num_joints, 3))
    posed.update(rig.skeleton.world_transforms(pose))
    for joint, axis, angle in edits:
        pose[joint, axis] = angle
        posed.update(rig.skeleton.world_transforms(pose))
        expected_points, expected_normals = _reference(rig, pose, method)
        np.testing.assert_array_equal(points, expected_points)
        np.testing.assert_array_equal(normals, expected_normals)


@pytest.mark.parametrize("poisoned", ["points", "normals"])
def test_a_leaf_edit_writes_only_the_vertices_and_normals_it_moves(models_dir, poisoned):
    rig = load_rig(models_dir / "Model1")
    points, normals = _buffers(rig)
    posed = PosedMesh(rig, points, normals)
    pose = np.zeros((18, 3))
    posed.update(rig.skeleton.world_transforms(pose))
    leaf = 14  # a hand: no children
    assert rig.skeleton.children[leaf] == ()
    weighted = rig.weight_column(leaf) > 0
    faces_around = np.flatnonzero(weighted[rig.mesh.faces].any(axis=1))
    shaded = np.zeros(rig.num_vertices, dtype=bool)
    shaded[rig.mesh.faces[faces_around].ravel()] = True
    assert 0 < weighted.sum() < rig.num_vertices // 4  # the test means something

    # Poison what the edit must not touch (one buffer at a time: faces read the
    # unmoved corners' points, so poisoned points would spread into normals).
    untouched = {"points": (points, ~weighted), "normals": (normals, ~shaded)}[poisoned]
    untouched[0][untouched[1]] = np.nan
    pose[leaf] = [0.4, -0.3, 0.8]
    assert posed.update(rig.skeleton.world_transforms(pose)) == weighted.sum()
    expected_points, expected_normals = _reference(rig, pose)
    if poisoned == "points":
        np.testing.assert_array_equal(points[weighted], expected_points[weighted])
    else:
        np.testing.assert_array_equal(points, expected_points)
        np.testing.assert_array_equal(normals[shaded], expected_normals[shaded])
    assert np.isnan(untouched[0][untouched[1]]).all()


def test_an_unchanged_pose_writes_nothing(models_dir):
    rig = load_rig(models_dir / "Model3")
    points, normals = _buffers(rig)
    posed = PosedMesh(rig, points, normals)
    world = rig.skeleton.world_transforms(np.zeros((18, 3)))
    assert posed.update(world) == rig.num_vertices
    points[:] = np.nan
    assert posed.update(world.copy()) == 0
    assert np.isnan(points).all()


def test_moving_the_root_is_one_full_pass(models_dir):
    rig = load_rig(models_dir / "Model2")
    points, normals = _buffers(rig)
    posed = PosedMesh(rig, points, normals)
    pose = np.zeros((18, 3))
    posed.update(rig.skeleton.world_transforms(pose))
    pose[rig.skeleton.root] = [0.1, 0.2, 0.3]
    assert posed.update(rig.skeleton.world_transforms(pose)) == rig.num_vertices
    expected_points, expected_normals = _reference(rig, pose)
    np.testing.assert_array_equal(points, expected_points)
    np.testing.assert_array_equal(normals, expected_normals)


def test_wrong_buffers_are_refused(models_dir):
    rig = load_rig(models_dir / "Model1")
    good = np.empty((rig.num_vertices, 3), dtype=np.float32)
    with pytest.raises(ValueError):
        PosedMesh(rig, np.empty((rig.num_vertices, 3)), good)  # float64
    with pytest.raises(ValueError):
        PosedMesh(rig, good, np.empty((rig.num_vertices - 1, 3), dtype=np.float32))


def test_other_rest_points_skin_in_full_and_then_incrementally(models_dir):
    rig = load_rig(models_dir / "Model1")
    points = np.empty((rig.num_vertices, 3), dtype=np.float32)
    normals = np.empty_like(points)
    posed = PosedMesh(rig, points, normals)
    pose = np.zeros((rig.num_joints, 3))
    posed.update(rig.skeleton.world_transforms(pose))
    shifted = rig.rest_points + np.float32(0.01) * np.arange(3, dtype=np.float32)
    posed.set_rest_points(shifted)
    pose[14] = [0.4, 0.0, 0.2]
    assert posed.update(rig.skeleton.world_transforms(pose)) == rig.num_vertices

    def reference(angles):
        # The same LBS from the shifted rest points, written out: sum_j w_ij M_j p_i.
        matrices = rig.skinning_matrices(rig.skeleton.world_transforms(angles))
        weights = rig.weights.toarray() if scipy.sparse.issparse(rig.weights) else rig.weights
        homogeneous = np.c_[shifted.astype(np.float64), np.ones(rig.num_vertices)]
        blended = np.einsum("nj,jab->nab", weights, matrices)
        return np.einsum("nab,nb->na", blended, homogeneous)[:, :3]

    np.testing.assert_allclose(points, reference(pose), atol=2e-5)
    pose[16] = [0.0, 0.3, 0.0]
    assert 0 < posed.update(rig.skeleton.world_transforms(pose)) < rig.num_vertices
    np.testing.assert_allclose(points, reference(pose), atol=2e-5)
    posed.set_rest_points(None)
    posed.update(rig.skeleton.world_transforms(pose))
    np.testing.assert_array_equal(points, rig.skin(pose))
