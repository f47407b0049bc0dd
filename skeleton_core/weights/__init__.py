"""Skin weights: what is wrong with them, how to repair them, and their statistics.

Needs scipy (sparse matrices, graph components), so ``import skeleton_core`` does not
load it: ``from skeleton_core.weights import diagnose``.

- ``diagnose(rig) -> list[Finding]``: row sums, unweighted vertices, too many
  influences, torn seams, islands, distant influence, abrupt gradients, negligible
  weights, root weight (``diagnostics``); ``to_json`` for the lint document.
- ``normalize``, ``clean``, ``limit_total``, ``smooth``: repairs returning a
  ``RepairResult`` (new weights, changed vertices, a report line) (``repair``).
- ``joint_statistics``, ``influences_per_vertex``: for the statistics table and the
  histogram (``statistics``).
- ``MeshAdjacency`` / ``mesh_adjacency(mesh)``: the mesh's edges, built once per mesh.

Weights are (N, J), root column included, as ``Rig.weights``; results are canonical
float64 scipy.sparse.csr_array. ``Rig.with_weights`` binds repaired weights to a rig.
"""

from .adjacency import MeshAdjacency, clear_adjacency_cache, mesh_adjacency
from .diagnostics import (
    ERROR_KINDS,
    KINDS,
    SEVERITIES,
    SEVERITY,
    Finding,
    bind_positions,
    bone_distances,
    bone_segments,
    diagnose,
    has_errors,
    joint_label,
    severity_counts,
    summary_text,
    to_json,
)
from .repair import SMOOTH_FACTOR, RepairResult, clean, limit_total, normalize, smooth
from .statistics import (
    JointStatistics,
    influence_histogram,
    influences_per_vertex,
    joint_statistics,
)

__all__ = [
    "ERROR_KINDS",
    "KINDS",
    "SEVERITIES",
    "SEVERITY",
    "SMOOTH_FACTOR",
    "Finding",
    "JointStatistics",
    "MeshAdjacency",
    "RepairResult",
    "bind_positions",
    "bone_distances",
    "bone_segments",
    "clean",
    "clear_adjacency_cache",
    "diagnose",
    "has_errors",
    "influence_histogram",
    "influences_per_vertex",
    "joint_label",
    "joint_statistics",
    "limit_total",
    "mesh_adjacency",
    "normalize",
    "severity_counts",
    "smooth",
    "summary_text",
    "to_json",
]
