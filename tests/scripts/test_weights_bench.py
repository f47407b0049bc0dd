"""The weight tools' bench rig (scripts/bench/weights_bench.py): a tube bound by smooth
falloffs, normalised, with a Model1-like number of influences and no faults but those."""

from __future__ import annotations

import numpy as np
from bench_scripts import bench_module

from skeleton_core.weights import diagnose, influences_per_vertex

weights_bench = bench_module("weights_bench")


def test_tube_rig_is_a_smooth_normalised_skin():
    rig = weights_bench.tube_rig(20_000, num_joints=12)
    assert rig.num_vertices == 20_000 and rig.num_joints == 12
    weights = rig.weights
    np.testing.assert_allclose(weights.sum(axis=1), 1.0, rtol=1e-12)
    assert weights[:, [0]].nnz == 0  # nothing on the root
    counts = influences_per_vertex(rig)
    assert 4 < counts.mean() < 8
    # Every edge joins neighbours on the tube: no longer than a quad's diagonal.
    rings = 20_000 // weights_bench.TUBE_AROUND
    step = weights_bench.TUBE_LENGTH / (rings - 1)
    chord = 2 * weights_bench.TUBE_RADIUS * np.sin(np.pi / weights_bench.TUBE_AROUND)
    points = rig.mesh.vertices[rig.mesh.faces]
    edges = np.linalg.norm(points - np.roll(points, 1, axis=1), axis=2)
    assert edges.max() <= np.hypot(step, chord) * (1 + 1e-9)
    kinds = {f.kind for f in diagnose(rig)}
    assert not kinds & {"row-sum", "unweighted", "root-weight", "islands", "abrupt-gradient"}
    assert {"too-many-influences", "negligible-weights"} <= kinds
