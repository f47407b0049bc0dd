"""Skin weights: what is wrong with them, how to repair them, and their statistics.

Needs scipy (sparse matrices, graph components), so ``import skeleton_core`` does not
load it: ``from skeleton_core.weights import diagnose``. Each name below is imported on
first use, so ``REPAIRS`` (the list of repairs a menu shows) loads no scipy.

- ``diagnose(rig) -> list[Finding]``: row sums, unweighted vertices, too many
  influences, torn seams, islands, distant influence, abrupt gradients, negligible
  weights, root weight (``diagnostics``); ``to_json`` for the lint document.
- ``normalize``, ``clean``, ``limit_total``, ``smooth``: repairs returning a
  ``RepairResult`` (new weights, changed vertices, a report line) (``repair``);
  ``REPAIRS``: each with its title and parameters, the one list the Weights menu, the
  repair panel and the command line offer (``registry``).
- ``joint_statistics``, ``influences_per_vertex``: for the statistics table and the
  histogram (``statistics``).
- ``paint_stroke``: one stroke of the weight brush (add, subtract, replace, smooth;
  normalised with locks; mirrored across x), a ``PaintResult`` (``paint``).
- ``MeshAdjacency`` / ``mesh_adjacency(mesh)``: the mesh's edges, built once per mesh.
- ``bone_heat(rig, vertices=None, max_influences=4)``: automatic weights by bone heat
  (Baran and Popović 2007), of the whole skin or re-solving only ``vertices``;
  ``auto_weights`` gives them as a ``RepairResult`` (``autoweights``).

Weights are (N, J), root column included, as ``Rig.weights``; results are canonical
float64 scipy.sparse.csr_array. ``Rig.with_weights`` binds repaired weights to a rig.
"""

import importlib

# name -> the module defining it, imported on first use (PEP 562).
_HOMES = {
    **dict.fromkeys(("MeshAdjacency", "clear_adjacency_cache", "mesh_adjacency"), "adjacency"),
    **dict.fromkeys(
        (
            "HeatBones",
            "HeatResult",
            "NearestBones",
            "SegmentVisibility",
            "auto_weights",
            "bone_heat",
            "closest_on_segments",
            "cotangent_laplacian",
            "heat_bones",
            "heat_weights",
            "nearest_visible_bones",
        ),
        "autoweights",  # not "bone_heat": importing it would shadow the function
    ),
    **dict.fromkeys(
        (
            "ERROR_KINDS",
            "KINDS",
            "SEVERITIES",
            "SEVERITY",
            "Finding",
            "bind_positions",
            "bone_distances",
            "bone_segments",
            "diagnose",
            "has_errors",
            "joint_label",
            "severity_counts",
            "summary_text",
            "to_json",
        ),
        "diagnostics",
    ),
    **dict.fromkeys(
        ("SMOOTH_FACTOR", "RepairResult", "clean", "limit_total", "normalize", "smooth"),
        "repair",
    ),
    **dict.fromkeys(
        (
            "FALLOFFS",
            "MODES",
            "PaintResult",
            "falloff_curve",
            "mirror_plane",
            "mirrored_joints",
            "paint_stroke",
            "reflect_x",
        ),
        "paint",
    ),
    **dict.fromkeys(("REPAIRS", "Parameter", "Repair", "repair_named"), "registry"),
    **dict.fromkeys(
        ("JointStatistics", "influence_histogram", "influences_per_vertex", "joint_statistics"),
        "statistics",
    ),
}


def __getattr__(name: str):
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_HOMES[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_HOMES])


__all__ = sorted(_HOMES)
