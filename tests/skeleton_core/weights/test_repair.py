"""The weight repairs equal plain per-row references, change only the selected rows, say
which rows changed, and leave their input untouched."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse
from reference import bits
from weight_rigs import (
    clean_weights,
    reference_clean,
    reference_limit,
    reference_normalize,
    reference_smooth,
    split_at_row,
    strip_rig,
    vertex,
)

from skeleton_core import Rig, load_rig
from skeleton_core.weights import (
    MeshAdjacency,
    clean,
    limit_total,
    mesh_adjacency,
    normalize,
    smooth,
)


def random_weights(seed: int, count: int = 60, joints: int = 7) -> np.ndarray:
    """Sparse random rows: unnormalised, some empty, some all tiny, some with ties."""
    rng = np.random.default_rng(seed)
    weights = rng.random((count, joints))
    weights[rng.random(weights.shape) < 0.4] = 0
    weights[rng.random(weights.shape) < 0.2] *= 1e-3
    weights[rng.random(count) < 0.1] = 0
    weights[rng.random(count) < 0.1] *= 1e-4
    ties = rng.random(count) < 0.15
    weights[ties, 1:4] = 0.25
    return weights


def selections(count: int, seed: int):
    rng = np.random.default_rng(seed)
    mask = rng.random(count) < 0.5
    return [
        (None, np.ones(count, bool)),
        (mask, mask),
        (np.flatnonzero(mask)[::-1], mask),  # indices, any order
    ]


def check_result(result, before: np.ndarray, expected: np.ndarray, selected, exact=True):
    after = result.weights
    assert isinstance(after, scipy.sparse.csr_array) and after.dtype == np.float64
    assert after.has_canonical_format and np.all(after.data != 0)
    if exact:
        np.testing.assert_array_equal(bits(after.toarray()), bits(expected))
    else:
        np.testing.assert_allclose(after.toarray(), expected, rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(after.toarray() != 0, expected != 0)
    unselected = ~selected
    np.testing.assert_array_equal(bits(after.toarray()[unselected]), bits(before[unselected]))
    differs = np.any(bits(after.toarray()) != bits(before), axis=1)
    assert result.changed.tolist() == np.flatnonzero(differs).tolist()
    assert result.report.startswith(result.title + ": ") and "\n" not in result.report


@pytest.mark.parametrize("seed", range(6))
def test_normalize_equals_the_reference(seed):
    weights = random_weights(seed)
    for given, selected in selections(len(weights), seed):
        frozen = weights.copy()
        result = normalize(weights, vertices=given)
        np.testing.assert_array_equal(bits(weights), bits(frozen))  # input untouched
        check_result(result, weights, reference_normalize(weights, selected), selected)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("epsilon", [1e-3, 0.05, 0.3])
def test_clean_equals_the_reference(seed, epsilon):
    weights = random_weights(seed)
    for given, selected in selections(len(weights), seed):
        result = clean(scipy.sparse.csr_array(weights), epsilon, vertices=given)
        check_result(result, weights, reference_clean(weights, epsilon, selected), selected)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("k", [1, 2, 4])
def test_limit_total_equals_the_reference(seed, k):
    weights = random_weights(seed)
    for given, selected in selections(len(weights), seed):
        result = limit_total(weights, k, vertices=given)
        check_result(result, weights, reference_limit(weights, k, selected), selected)


@pytest.mark.parametrize("joint", [None, 2])
@pytest.mark.parametrize("iterations", [1, 3])
def test_smooth_equals_the_reference(joint, iterations):
    weights = clean_weights()
    weights[vertex(5, 0), 1:] = [1.0, 0.0, 0.0]  # a step to smooth
    weights[vertex(1, 1), 1:] = [0.5, 0.5, 0.0]
    rig = strip_rig(weights)
    for given, selected in selections(len(weights), 4):
        result = smooth(weights, rig, iterations, joint=joint, vertices=given)
        expected = reference_smooth(weights, rig.mesh.faces, iterations, joint, selected)
        check_result(result, weights, expected, selected, exact=False)


def test_smooth_reaches_across_a_seam_of_coincident_vertices():
    rig = strip_rig()
    mesh, source = split_at_row(rig, 5)
    weights = clean_weights()[source]
    weights[-1, 1:] = [0.0, 0.0, 1.0]  # a copy torn from its original
    split = Rig(rig.skeleton, mesh, weights)
    everything = np.ones(len(weights), bool)
    result = smooth(weights, split, 2)
    expected = reference_smooth(weights, mesh.faces, 2, None, everything, positions=mesh.vertices)
    check_result(result, weights, expected, everything, exact=False)


def test_smooth_leaves_isolated_vertices_and_empty_rows_alone():
    weights = np.array([[0.0, 1.0], [0.0, 0.0], [0.0, 0.5]])
    adjacency = MeshAdjacency(np.array([[0, 1, 1]]), 3)  # edge 0-1; vertex 2 alone
    result = smooth(weights, adjacency, 1)
    # Vertex 0 moves half way to its neighbour's 0; vertex 1 half way to 1; vertex 2
    # has no neighbours: only normalised.
    np.testing.assert_array_equal(result.weights.toarray(), [[0, 1], [0, 1], [0, 1]])
    assert result.changed.tolist() == [1, 2]


def test_clean_keeps_the_largest_of_a_row_all_below_epsilon():
    weights = np.array([[0.0, 0.25, 0.25, 0.25, 0.25], [0.0, 0.5, 0.4999, 1e-4, 0.0]])
    result = clean(weights, 0.3)
    np.testing.assert_array_equal(result.weights.toarray()[0], [0, 1, 0, 0, 0])
    assert result.report == (
        "Clean 0.3: removed 4 weights from 2 vertices; largest removed weight 0.25; "
        "1 vertex with every weight below 0.3 kept only its largest"
    )


@pytest.mark.parametrize("epsilon", [1e-3, 0.05])
def test_no_weight_below_epsilon_survives_clean(models_dir, epsilon):
    # Model1's rows sum to up to 1.0004: a weight of 0.001 there is 0.0009996 once
    # normalised, so it goes.
    rig = load_rig(models_dir / "Model1")
    assert clean(rig, epsilon).weights.data.min() >= epsilon
    weights = random_weights(3) * 1.7
    assert clean(weights, epsilon).weights.data.min() >= epsilon
    row = np.array([[0.0, 1e-3, 1.0]])  # sums to 1.001
    np.testing.assert_array_equal(clean(row, 1e-3).weights.toarray(), [[0, 0, 1]])


def test_limit_total_reports_the_influences_lost():
    weights = np.zeros((3, 6))
    weights[0, 1:] = [0.4, 0.3, 0.2, 0.06, 0.04]  # loses 2 of 5 at k = 3
    weights[1, 1:4] = [0.5, 0.3, 0.2]  # fits
    weights[2, 1:] = [0.2] * 5  # ties: keeps joints 1..3
    result = limit_total(weights, 3)
    assert result.report == (
        "Limit total 3: 2 vertices lost 2 influences; largest removed weight 0.2"
    )
    np.testing.assert_allclose(result.weights.toarray()[2], [0, 1 / 3, 1 / 3, 1 / 3, 0, 0])
    assert result.changed.tolist() == [0, 2]


def test_normalize_reports_and_leaves_empty_rows_empty():
    weights = np.array([[0.0, 0.5, 0.25], [0.0, 0.0, 0.0], [0.0, 0.5, 0.5]])
    result = normalize(weights)
    assert result.report == (
        "Normalize: rescaled 1 row, whose sums were off 1 by up to 0.25; "
        "1 vertex with no weight stays empty"
    )
    assert result.changed.tolist() == [0]
    assert normalize(result.weights).report == (
        "Normalize: every selected weight row already sums to 1"
    )
    assert len(normalize(result.weights).changed) == 0


def test_repairs_refuse_bad_parameters():
    weights = clean_weights()
    rig = strip_rig()
    with pytest.raises(ValueError, match="whole number"):
        limit_total(weights, 0)
    with pytest.raises(ValueError, match="epsilon"):
        clean(weights, -1)
    with pytest.raises(ValueError, match="iterations"):
        smooth(weights, rig, 0)
    with pytest.raises(ValueError, match="joint 9"):
        smooth(weights, rig, 1, joint=9)
    with pytest.raises(ValueError, match="vertex indices"):
        normalize(weights, vertices=[48])
    with pytest.raises(ValueError, match="mask"):
        normalize(weights, vertices=np.ones(3, bool))


def test_model1_repairs_match_the_references_and_report(models_dir):
    rig = load_rig(models_dir / "Model1")
    weights = np.asarray(rig.weights)
    everything = np.ones(len(weights), bool)
    cleaned = clean(rig, 1e-3)
    check_result(cleaned, weights, reference_clean(weights, 1e-3, everything), everything)
    limited = limit_total(cleaned.weights, 4)
    before = cleaned.weights.toarray()
    check_result(limited, before, reference_limit(before, 4, everything), everything)
    lost = (np.count_nonzero(before, axis=1) - 4).clip(0)
    assert limited.report.startswith(
        f"Limit total 4: {np.count_nonzero(lost):,} vertices lost {lost[lost > 0].min()}–"
        f"{lost.max()} influences"
    )
    assert mesh_adjacency(rig.mesh) is mesh_adjacency(rig.mesh)  # built once


def test_with_weights_keeps_all_but_the_weights():
    from handmade_rigs import carrier_rig

    from skeleton_core import Rig

    rig = carrier_rig()  # given inverse bind matrices, carrier nodes
    rig.source_nodes = (5, 6, 7, 8)
    old = np.asarray(rig.weights).copy()
    weights = np.zeros_like(old)
    weights[:, 3] = 1.0  # all on the knee
    new = rig.with_weights(scipy.sparse.csr_array(weights))
    assert new.skeleton is rig.skeleton and new.mesh is rig.mesh and new.name == rig.name
    assert new.rest_points is rig.rest_points and new.morph_targets is rig.morph_targets
    assert new.source_nodes == (5, 6, 7, 8)
    np.testing.assert_array_equal(new.inverse_bind_matrices, rig.inverse_bind_matrices)
    np.testing.assert_array_equal(new.weights.toarray(), weights)
    np.testing.assert_array_equal(np.asarray(rig.weights), old)  # the old rig keeps its own
    pose = np.random.default_rng(1).uniform(-1, 1, size=(rig.num_joints, 3))
    fresh = Rig(rig.skeleton, rig.mesh, weights, inverse_bind_matrices=rig.inverse_bind_matrices)
    np.testing.assert_array_equal(new.skin(pose), fresh.skin(pose))
    with pytest.raises(ValueError, match="shape"):
        rig.with_weights(weights[:, :2])
