"""Linear blend skinning against the slow reference, for both kernel layouts."""

from __future__ import annotations

import math

import numpy as np
import pytest
import reference as ref
import scipy.sparse
from general_rigs import general_skeleton, general_trees, random_affine, shuffled_trees
from hypothesis import given
from hypothesis import strategies as st

from skeleton_core import Mesh, Rig, Skeleton, load_rig
from skeleton_core.model.skin_weights import FIXED_WIDTH

SPARSE_KINDS = ["dense", "csr_array", "csc_array", "coo_array", "csr_matrix", "lil_matrix"]


def as_kind(weights: np.ndarray, kind: str):
    return weights if kind == "dense" else getattr(scipy.sparse, kind)(weights)


@st.composite
def rigs(draw, max_influences: int | None = None, min_influences: int = 0):
    """(Rig, dense weights, pose): a shuffled tree, a point cloud, unnormalised weights.

    Each vertex gets between min_influences and max_influences nonzero weights.
    """
    offsets, parents, angles = draw(shuffled_trees(min_joints=max(1, min_influences)))
    joints = len(parents)
    count = draw(st.integers(1, 25))
    coordinate = st.floats(-3, 3, allow_nan=False)
    vertices = np.array(
        draw(
            st.lists(st.tuples(coordinate, coordinate, coordinate), min_size=count, max_size=count)
        )
    ).reshape(count, 3)
    top = joints if max_influences is None else min(max_influences, joints)
    weights = np.zeros((count, joints))
    for i in range(count):
        chosen = draw(
            st.lists(
                st.integers(0, joints - 1),
                min_size=min(min_influences, top),
                max_size=top,
                unique=True,
            )
        )
        for j in chosen:
            weights[i, j] = draw(st.floats(1e-3, 2.0))  # unnormalised on purpose
    kind = draw(st.sampled_from(SPARSE_KINDS))
    rig = Rig(
        Skeleton(offsets, parents), Mesh(vertices, np.zeros((0, 3), int)), as_kind(weights, kind)
    )
    return rig, weights, angles


def assert_matches_reference(rig: Rig, weights: np.ndarray, angles: np.ndarray) -> None:
    got = rig.skin(angles)
    assert got.shape == (rig.mesh.vertices.shape[0], 3)
    assert got.dtype == np.float32
    skel = rig.skeleton
    expected = ref.skin(rig.mesh.vertices, weights, skel.offsets, skel.parents, angles)
    # float32 storage of positions, weights and output: relative error ~1e-7 per term.
    scale = 1.0 + np.abs(weights).sum(axis=1, keepdims=True) * (
        1.0 + np.abs(rig.mesh.vertices).max() + np.abs(skel.offsets).sum()
    )
    assert np.all(np.abs(got - expected) <= 2e-6 * scale)


@given(rigs())
def test_skin_matches_reference_any_influence_count(case):
    assert_matches_reference(*case)


@given(rigs(max_influences=FIXED_WIDTH))
def test_skin_matches_reference_at_most_four_influences(case):
    rig, weights, angles = case
    assert rig.skin_weights.layout == "fixed4"  # the padded kernel is the one under test
    assert_matches_reference(rig, weights, angles)


@given(rigs(min_influences=FIXED_WIDTH + 1))
def test_skin_matches_reference_more_than_four_influences(case):
    rig, weights, angles = case
    assert rig.skin_weights.layout == "csr"
    assert_matches_reference(rig, weights, angles)


@pytest.mark.parametrize("influences", [0, 1, FIXED_WIDTH - 1, FIXED_WIDTH, FIXED_WIDTH + 1, 9])
@pytest.mark.parametrize("kind", ["dense", "csr_array"])
def test_layout_boundary(influences, kind):
    rng = np.random.default_rng(influences)
    joints = 10
    skel = Skeleton(rng.normal(size=(joints, 3)), [-1, 0, 1, 2, 0, 4, 5, 0, 7, 8])
    vertices = rng.normal(size=(50, 3))
    weights = np.zeros((50, joints))
    for i in range(50):
        # Half the vertices have exactly `influences` joints, the rest fewer.
        width = influences if i % 2 == 0 else rng.integers(0, influences + 1)
        weights[i, rng.choice(joints, width, replace=False)] = rng.uniform(0.1, 1.0, width)
    rig = Rig(skel, Mesh(vertices, np.zeros((0, 3), int)), as_kind(weights, kind))
    angles = rng.uniform(-math.pi, math.pi, size=(joints, 3))
    assert_matches_reference(rig, weights, angles)


def test_unweighted_vertices_collapse_to_the_origin():
    skel = Skeleton([[0, 0, 0], [1, 0, 0]], [-1, 0])
    rig = Rig(skel, Mesh([[1, 2, 3], [4, 5, 6]], np.zeros((0, 3), int)), [[0, 0], [0, 1]])
    got = rig.skin(np.full((2, 3), 0.4))
    np.testing.assert_array_equal(got[0], [0, 0, 0])


def test_duplicate_sparse_entries_add_up():
    # A COO matrix with two entries for the same (vertex, joint): the weight is their sum.
    skel = Skeleton([[0, 0, 0], [0, 1, 0]], [-1, 0])
    mesh = Mesh([[1.0, 0.0, 0.0]], np.zeros((0, 3), int))
    coo = scipy.sparse.coo_array(([0.25, 0.5], ([0, 0], [1, 1])), shape=(1, 2))
    angles = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, math.pi / 2]])
    got = Rig(skel, mesh, coo).skin(angles)
    expected = ref.skin(mesh.vertices, [[0.0, 0.75]], skel.offsets, skel.parents, angles)
    np.testing.assert_allclose(got, expected, atol=1e-6)


def test_a_hand_computed_pose():
    # Root at the origin, child at (0, 1, 0) rotated 90 degrees about z.
    # A point at (1, 1, 0) bound to the child sits at (1, 0, 0) in its frame -> (0, 1, 0)
    # rotated by 90 about z -> (0, 1, 0) + (0, 1, 0) = (0, 2, 0).
    skel = Skeleton([[0, 0, 0], [0, 1, 0]], [-1, 0])
    mesh = Mesh([[1.0, 1.0, 0.0]], np.zeros((0, 3), int))
    angles = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, math.pi / 2]])
    np.testing.assert_allclose(Rig(skel, mesh, [[0, 1.0]]).skin(angles), [[0, 2, 0]], atol=1e-6)
    # Half the weight on the root (which stays put): the average of (1,1,0) and (0,2,0).
    half = Rig(skel, mesh, [[0.5, 0.5]]).skin(angles)
    np.testing.assert_allclose(half, [[0.5, 1.5, 0]], atol=1e-6)


# --- the output buffer and argument checks ------------------------------------


def small_rig() -> Rig:
    skel = Skeleton([[0, 0, 0], [1, 0, 0]], [-1, 0])
    mesh = Mesh([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]])
    return Rig(skel, mesh, [[0, 1], [0.5, 0.5], [0, 1]])


def test_out_buffer_is_filled_and_returned():
    rig = small_rig()
    angles = np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    buffer = np.full((3, 3), np.nan, dtype=np.float32)
    result = rig.skin(angles, out=buffer)
    assert result is buffer
    np.testing.assert_allclose(buffer, rig.skin(angles), rtol=0, atol=0)
    expected = ref.skin(
        rig.mesh.vertices, rig.weights, rig.skeleton.offsets, rig.skeleton.parents, angles
    )
    np.testing.assert_allclose(buffer, expected, atol=1e-6)
    rig.skin(np.zeros((2, 3)), out=buffer)  # reused: overwritten, not accumulated
    np.testing.assert_allclose(buffer, rig.mesh.vertices, atol=1e-7)


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros((3, 3)),  # float64
        np.zeros((3, 3), np.float16),
        np.zeros((3, 3), np.int32),
        np.zeros((2, 3), np.float32),
        np.zeros((4, 3), np.float32),
        np.zeros((3, 4), np.float32),
        np.zeros(9, np.float32),
        np.zeros((3, 3), np.float32, order="F"),
        np.zeros((3, 6), np.float32)[:, ::2],
        [[0.0] * 3] * 3,
    ],
)
def test_out_buffer_of_the_wrong_shape_or_type_is_rejected(bad):
    with pytest.raises(ValueError):
        small_rig().skin(np.zeros((2, 3)), out=bad)


def test_read_only_out_buffer_is_rejected():
    buffer = np.zeros((3, 3), np.float32)
    buffer.flags.writeable = False
    with pytest.raises(ValueError):
        small_rig().skin(np.zeros((2, 3)), out=buffer)


@pytest.mark.parametrize("shape", [(2,), (3, 3), (1, 3), (2, 2), (2, 3, 1)])
def test_skin_rejects_a_wrongly_shaped_pose(shape):
    with pytest.raises(ValueError):
        small_rig().skin(np.zeros(shape))


# --- the 6.837 rigs -----------------------------------------------------------


@pytest.fixture(scope="module")
def real_rigs(models_dir):
    return {name: load_rig(models_dir / name) for name in ("Model1", "Model2", "Model3", "Model4")}


def bbox_diagonal(points) -> float:
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


def test_zero_pose_with_normalised_weights_gives_the_bind_pose(real_rigs, model_base):
    rig = real_rigs[model_base.name].normalized()
    got = rig.skin(np.zeros((18, 3)))
    rest = rig.mesh.vertices
    # float32 output of coordinates of order 1: a few ulps.
    np.testing.assert_allclose(got, rest, rtol=0, atol=4 * np.finfo(np.float32).eps)


def test_zero_pose_with_loaded_weights_scales_by_the_row_sum(real_rigs, model_base):
    rig = real_rigs[model_base.name]
    dense = np.asarray(
        rig.weights.toarray() if scipy.sparse.issparse(rig.weights) else rig.weights, dtype=float
    )
    row_sums = np.array([math.fsum(row) for row in dense])
    assert np.abs(row_sums - 1).max() > 1e-5  # the loaded rows really are off by a little
    got = rig.skin(np.zeros((18, 3)))
    expected = row_sums[:, None] * rig.mesh.vertices
    tolerance = 4 * np.finfo(np.float32).eps
    np.testing.assert_allclose(got, expected, rtol=0, atol=tolerance)
    # ...which is not the bind pose: the weights were not renormalised behind our back.
    assert np.abs(got - rig.mesh.vertices).max() > 100 * tolerance


def test_random_pose_matches_the_reference(real_rigs, model_base):
    rig = real_rigs[model_base.name]
    rng = np.random.default_rng(sum(map(ord, model_base.name)))
    angles = rng.uniform(-math.pi / 2, math.pi / 2, size=(18, 3))
    dense = rig.weights.toarray() if scipy.sparse.issparse(rig.weights) else rig.weights
    expected = ref.skin_by_joint(
        rig.mesh.vertices, dense, rig.skeleton.offsets, rig.skeleton.parents, angles
    )
    got = rig.skin(angles)
    diagonal = bbox_diagonal(rig.mesh.vertices)
    assert np.abs(got - expected).max() <= 1e-6 * diagonal
    assert np.abs(expected - rig.mesh.vertices).max() > 0.05 * diagonal  # the pose moved it


def test_most_influenced_real_vertices_match_the_per_vertex_loop(real_rigs, model_base):
    rig = real_rigs[model_base.name]
    assert rig.skin_weights.layout == "csr"  # up to 13 influences per vertex (README)
    angles = np.random.default_rng(7).uniform(-1, 1, size=(18, 3))
    dense = rig.weights.toarray() if scipy.sparse.issparse(rig.weights) else rig.weights
    picks = np.argsort(-np.count_nonzero(dense, axis=1))[:5]  # the most-influenced vertices
    expected = ref.skin(
        rig.mesh.vertices[picks], dense[picks], rig.skeleton.offsets, rig.skeleton.parents, angles
    )
    np.testing.assert_allclose(rig.skin(angles)[picks], expected, rtol=0, atol=1e-6)


# --- general rigs: rest TRS and given inverse bind matrices ----------------------


@given(general_trees(max_joints=8))
def test_skinning_with_affine_inverse_bind_matrices_matches_the_reference(tree):
    rng = np.random.default_rng(tree["seed"])
    skeleton = general_skeleton(tree)
    count = skeleton.num_joints
    vertices = rng.uniform(-2, 2, size=(40, 3))
    weights = rng.random((40, count)) * (rng.random((40, count)) < 0.6)
    ibms = random_affine(rng, count)
    rig = Rig(skeleton, Mesh(vertices, np.zeros((0, 3))), weights, inverse_bind_matrices=ibms)

    rotations = ref.euler_pose_rotations(tree["rest_rotations"], tree["angles"])
    world = ref.trs_world_transforms(
        tree["offsets"], rotations, tree["rest_scales"], tree["parents"]
    )
    expected = ref.skin_with_matrices(
        vertices, weights, [w @ b for w, b in zip(world, ibms, strict=True)]
    )
    scale = max(1.0, float(np.abs(expected).max()))
    np.testing.assert_allclose(rig.skin(tree["angles"]), expected, atol=2e-5 * scale)
    pose = skeleton.pose_from_euler(tree["angles"])
    np.testing.assert_allclose(rig.skin(pose), expected, atol=2e-5 * scale)


@given(general_trees(max_joints=8))
def test_the_rest_pose_with_default_bind_matrices_leaves_the_mesh_as_it_is(tree):
    rng = np.random.default_rng(tree["seed"])
    skeleton = general_skeleton(tree)
    count = skeleton.num_joints
    vertices = rng.uniform(-2, 2, size=(40, 3))
    weights = rng.random((40, count)) + 0.01
    weights /= weights.sum(axis=1, keepdims=True)
    rig = Rig(skeleton, Mesh(vertices, np.zeros((0, 3))), weights)
    np.testing.assert_allclose(
        rig.skin(skeleton.rest_pose()), vertices.astype(np.float32), rtol=1e-5, atol=1e-5
    )
    np.testing.assert_allclose(
        rig.skin(np.zeros((count, 3))), vertices.astype(np.float32), rtol=1e-5, atol=1e-5
    )


@pytest.mark.parametrize(
    ("ibms", "match"),
    [
        (np.zeros((2, 4, 3)), "shape"),
        (np.full((2, 4, 4), np.nan), "joint 0.*finite"),
        (np.stack([np.eye(4), np.ones((4, 4))]), "joint 1.*last row"),
    ],
)
def test_bad_inverse_bind_matrices_are_refused(ibms, match):
    skeleton = Skeleton(np.zeros((2, 3)), [-1, 0])
    with pytest.raises(ValueError, match=match):
        Rig(
            skeleton,
            Mesh(np.zeros((1, 3)), np.zeros((0, 3))),
            [[1.0, 0.0]],
            inverse_bind_matrices=ibms,
        )


def test_inverse_bind_matrices_survive_normalisation():
    skeleton = Skeleton(np.zeros((2, 3)), [-1, 0])
    ibms = np.stack([np.eye(4), np.diag([2.0, 2.0, 2.0, 1.0])])
    rig = Rig(
        skeleton, Mesh(np.ones((1, 3)), np.zeros((0, 3))), [[0.0, 2.0]], inverse_bind_matrices=ibms
    )
    np.testing.assert_array_equal(rig.normalized().inverse_bind_matrices, ibms)
    np.testing.assert_allclose(rig.normalized().skin(np.zeros((2, 3))), [[2.0, 2.0, 2.0]])
