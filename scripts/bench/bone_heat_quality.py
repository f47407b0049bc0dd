"""How near automatic weights come to the course's on a 6.837 rig: the measures that
scripts/blender_bone_heat.py and the bench (scripts/bench/weights_bench.py) report."""

from __future__ import annotations

import numpy as np

from skeleton_core import Rig
from skeleton_core.weights._common import as_csr


def mean_tv(weights, reference) -> float:
    """Mean over vertices of ½ Σ_j |w_ij − r_ij| of (N, J) ``weights`` (dense or sparse)
    against ``reference``, whose rows are normalised first."""
    ours, theirs = as_csr(weights).toarray(), as_csr(reference).toarray()
    theirs /= theirs.sum(axis=1, keepdims=True)
    return float(0.5 * np.abs(ours - theirs).sum(axis=1).mean())


def posed_error(rig: Rig, weights, poses: int = 8, seed: int = 7) -> float:
    """Mean over random ±0.6 rad poses and vertices of |skin by ``weights`` − skin by
    the rig's own| / the mesh's diagonal."""
    ours = rig.with_weights(weights)
    diagonal = float(np.linalg.norm(np.ptp(rig.mesh.vertices, axis=0)))
    rng = np.random.default_rng(seed)
    errors = []
    for _ in range(poses):
        pose = rng.uniform(-0.6, 0.6, (rig.num_joints, 3))
        difference = rig.skin(pose).astype(float) - ours.skin(pose).astype(float)
        errors.append(np.linalg.norm(difference, axis=1).mean() / diagonal)
    return float(np.mean(errors))
