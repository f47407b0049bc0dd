"""Per-joint weight statistics and influence counts against plain loops."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse
from weight_rigs import strip_rig

from skeleton_core import Influences, load_rig
from skeleton_core.weights import influence_histogram, influences_per_vertex, joint_statistics


def reference_statistics(weights: np.ndarray, epsilon: float):
    rows = weights.tolist()
    joints = range(weights.shape[1])
    column = [[row[j] for row in rows] for j in joints]
    return (
        [sum(1 for w in c if w > epsilon) for c in column],
        [sum(c) for c in column],
        [max(c) if any(c) else 0.0 for c in column],
        [sum(1 for w in c if w > 0) for c in column],
    )


@pytest.mark.parametrize("seed", range(5))
def test_joint_statistics_match_a_plain_count(seed):
    rng = np.random.default_rng(seed)
    weights = rng.random((80, 9))
    weights[rng.random(weights.shape) < 0.5] = 0
    weights[rng.random(weights.shape) < 0.2] *= 1e-3
    weights[:, 4] = 0  # an unused joint
    for given in (weights, scipy.sparse.csr_array(weights), scipy.sparse.coo_array(weights)):
        stats = joint_statistics(given, epsilon=1e-3)
        counts, totals, largest, influences = reference_statistics(weights, 1e-3)
        assert stats.vertex_count.tolist() == counts
        np.testing.assert_allclose(stats.total_weight, totals, rtol=1e-13)
        assert stats.largest_weight.tolist() == largest
        assert stats.influence_count.tolist() == influences
        assert stats.num_joints == 9 and stats.epsilon == 1e-3


def test_statistics_of_a_rig_and_of_influences():
    rig = strip_rig()
    stats = joint_statistics(rig)
    assert stats.vertex_count.tolist() == [0, 28, 32, 12]  # rows 0-6, 4-11, 9-11
    assert stats.influence_count.tolist() == [0, 28, 32, 12]
    assert stats.largest_weight.tolist() == [0, 1, 1, 0.75]
    influences = Influences(np.array([[1, 2], [2, 2]]), np.array([[0.5, 0.5], [0.3, 0.7]]), 3)
    stats = joint_statistics(influences)
    assert stats.influence_count.tolist() == [0, 1, 2]
    np.testing.assert_allclose(stats.total_weight, [0, 0.5, 1.5])


def test_influences_per_vertex_counts_non_zero_weights(models_dir):
    rig = load_rig(models_dir / "Model1")
    weights = np.asarray(rig.weights)
    expected = [sum(1 for w in row if w != 0) for row in weights.tolist()]
    counts = influences_per_vertex(rig)
    assert counts.dtype == np.int64 and counts.tolist() == expected
    histogram = influence_histogram(rig)
    assert histogram.tolist() == [expected.count(k) for k in range(max(expected) + 1)]
    assert int((counts > 4).sum()) == 6_466  # the count for Model1
