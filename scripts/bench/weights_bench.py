"""Section (g): the weight tools (skeleton_core.weights), diagnosing and repairing.

- ``diagnose`` of Model1 (target ≤ 50 ms) and of a 1,000,000-vertex, 64-joint tube rig
  (≤ 2 s), each with the mesh adjacency built afresh (as on a rig's first diagnosis;
  later ones find it kept); and of core_bench's synthetic 1,000,000-vertex rig, whose
  random triangles and random weights make every joint a cloud of islands: the worst
  case, with no target;
- each repair (normalize, clean 1e-3, limit total 4, smooth once over all joints) of
  Model1 (≤ 20 ms) and of the tube rig (≤ 1 s), the adjacency already kept;
- automatic weights by bone heat (``bone_heat``) of Model1, against Blender's recorded
  time on the same machine, and of the tube rig;
- applying a repair to the posed tube rig and skinning it again (what the window does
  after Smooth of 100,000 highlighted vertices): ``with_weights(new, changed_rows)``
  and ``PosedMesh.set_rig``, which bind and skin only the changed rows, against the
  full path of commit 3d6c426 (bind every row, skin every vertex), measured in the
  same run (target ≥ 2×);
- weight painting (``paint_stroke``): a 20-dab stroke down Model1's left arm (target
  ≤ 5 ms), and one dab of radius 5% of the diagonal on the posed tube rig, applied and
  skinned again, only the changed rows (``with_weights(result.edited, changed_rows)``
  and ``PosedMesh.set_rig``, what the window does per drag step; target ≤ 30 ms).

The tube rig is what a real skin looks like to these tools: a grid of 1,000 rings of
1,000 vertices, bound to a chain of joints along its axis by smooth falloffs with long
tails, about 6 influences per vertex (Model1 has 5.6), some below 0.001. There is no
other library doing this to compare against: the rows have targets, no baseline.

Uses skeleton_core's public names only, and never imports Qt, VTK or pyvista.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import scipy.sparse
from bone_heat_quality import mean_tv, posed_error
from common import BenchConfig, Row, median_times

from skeleton_core import Mesh, PosedMesh, Rig, Skeleton, load_rig
from skeleton_core.weights import (
    bind_positions,
    bone_heat,
    clean,
    clear_adjacency_cache,
    diagnose,
    limit_total,
    mesh_adjacency,
    normalize,
    paint_stroke,
    smooth,
)
from skeleton_core.weights.cholesky import default_backend

SECTION = "(g) weights"
TUBE_AROUND = 1_000  # vertices per ring of the tube rig
TUBE_JOINTS = 64
TUBE_LENGTH = 20.0
TUBE_RADIUS = 0.5
FALLOFF = 0.6  # each joint's weight falls off as a Gaussian of this many joint spacings
TAIL = 1e-5  # weights below this (relative to a ring's largest) are not bound


def tube_rig(num_vertices: int, num_joints: int = TUBE_JOINTS, seed: int = 0) -> Rig:
    """A tube along y of ``num_vertices`` // TUBE_AROUND rings, two triangles per quad,
    bound to a root and a chain of ``num_joints`` - 1 joints evenly along its axis.

    Ring y's weight on joint j is exp(-d^2 / 2) with d its distance along the axis in
    units of FALLOFF joint spacings, tails below TAIL dropped; each vertex's row is
    jittered by 5% and normalised. Weights are (N, J) scipy.sparse CSR.
    """
    rng = np.random.default_rng(seed)
    rings = num_vertices // TUBE_AROUND
    heights = np.linspace(0.0, TUBE_LENGTH, rings)
    angles = np.linspace(0.0, 2 * np.pi, TUBE_AROUND, endpoint=False)
    vertices = np.column_stack(
        [
            np.tile(TUBE_RADIUS * np.cos(angles), rings),
            np.repeat(heights, TUBE_AROUND),
            np.tile(TUBE_RADIUS * np.sin(angles), rings),
        ]
    )
    ring = np.arange(rings - 1)[:, None] * TUBE_AROUND
    k = np.arange(TUBE_AROUND)[None, :]
    a, b = ring + k, ring + (k + 1) % TUBE_AROUND
    c, d = a + TUBE_AROUND, b + TUBE_AROUND
    faces = np.stack([np.stack([a, b, d], -1), np.stack([a, d, c], -1)], axis=2).reshape(-1, 3)

    spacing = TUBE_LENGTH / (num_joints - 2)
    offsets = np.zeros((num_joints, 3))
    offsets[2:, 1] = spacing  # joint 1 at the tube's foot, the root on it
    skeleton = Skeleton(offsets, [-1, *range(num_joints - 1)])
    joint_heights = (np.arange(1, num_joints) - 1) * spacing
    ring_weights = np.exp(-0.5 * ((heights[:, None] - joint_heights) / (FALLOFF * spacing)) ** 2)
    ring_weights[ring_weights < TAIL * ring_weights.max(axis=1, keepdims=True)] = 0
    ring_rows, ring_joints = np.nonzero(ring_weights)
    counts = np.bincount(ring_rows, minlength=rings)
    # Every vertex of a ring gets the ring's joints; a jitter makes the rows differ.
    starts = np.concatenate([[0], np.cumsum(counts)])
    per_vertex = np.repeat(counts, TUBE_AROUND)
    entry = np.repeat(np.repeat(starts[:-1], TUBE_AROUND), per_vertex) + (
        np.arange(per_vertex.sum()) - np.repeat(np.cumsum(per_vertex) - per_vertex, per_vertex)
    )
    data = ring_weights[ring_rows, ring_joints][entry] * rng.uniform(0.95, 1.05, len(entry))
    indptr = np.concatenate([[0], np.cumsum(per_vertex)])
    weights = scipy.sparse.csr_array(
        (data, ring_joints[entry] + 1, indptr), shape=(len(vertices), num_joints)
    )
    sums = np.add.reduceat(data, indptr[:-1])
    weights.data /= np.repeat(sums, per_vertex)
    return Rig(skeleton, Mesh(vertices, faces), weights, name="tube")


def _median(fn: Callable[[], object], rounds: int, block: int = 1) -> float:
    return median_times({"f": fn}, rounds, block, warmup=1)["f"]


def _cold(rig: Rig) -> Callable[[], object]:
    def run() -> object:
        clear_adjacency_cache()
        return diagnose(rig)

    return run


def diagnose_rows(model: Rig, tube: Rig, synthetic: Rig, config: BenchConfig) -> list[Row]:
    found = []
    for rig, label, target, rounds in (
        (model, "Model1", 50e-3, config.rounds_small),
        (tube, f"tube rig, {tube.num_vertices:,} vertices", 2.0, config.rounds_large),
    ):
        seconds = _median(_cold(rig), rounds)
        adjacency = _median(lambda rig=rig: mesh_adjacency_cold(rig), rounds)
        kinds = sorted({f.kind for f in diagnose(rig)})
        found.append(
            Row(
                SECTION,
                f"diagnose {label}",
                seconds,
                None,
                f"≤ {target * 1e3:g} ms" if target < 1 else f"≤ {target:g} s",
                seconds <= target,
                f"mesh adjacency built afresh ({adjacency * 1e3:.0f} ms of it); finds "
                f"{', '.join(kinds) or 'nothing'}",
            )
        )
    seconds = _median(_cold(synthetic), max(3, config.rounds_large // 3))
    islands = sum(f.kind == "islands" for f in diagnose(synthetic))
    found.append(
        Row(
            SECTION,
            f"diagnose synthetic rig, {synthetic.num_vertices:,} vertices",
            seconds,
            None,
            "",
            None,
            f"worst case: random triangles and weights, {islands:,} island findings "
            "(one a joint, all its islands)",
        )
    )
    return found


def mesh_adjacency_cold(rig: Rig) -> object:
    clear_adjacency_cache()
    return mesh_adjacency(rig.mesh)


def repair_rows(model: Rig, tube: Rig, config: BenchConfig) -> list[Row]:
    found = []
    for rig, label, target, rounds in (
        (model, "Model1", 20e-3, config.rounds_small),
        (tube, "tube rig", 1.0, config.rounds_large),
    ):
        weights = rig.weights
        mesh_adjacency(rig.mesh)  # kept, as after a diagnosis
        repairs = {
            "normalize": lambda weights=weights: normalize(weights),
            "clean 1e-3": lambda weights=weights: clean(weights, 1e-3),
            "limit total 4": lambda weights=weights: limit_total(weights, 4),
            "smooth ×1": lambda weights=weights, rig=rig: smooth(weights, rig, 1),
        }
        times = median_times(repairs, rounds, warmup=1)
        for name, seconds in times.items():
            report = repairs[name]().report
            found.append(
                Row(
                    SECTION,
                    f"{name}, {label}",
                    seconds,
                    None,
                    f"≤ {target * 1e3:g} ms" if target < 1 else f"≤ {target:g} s",
                    seconds <= target,
                    report.split(": ", 1)[1],
                )
            )
    return found


def reskin_row(tube: Rig, config: BenchConfig) -> Row:
    """Apply + re-skin of Smooth ×1 over a band of a tenth of the tube's vertices, posed."""
    middle, tenth = tube.num_vertices // 2, tube.num_vertices // 10
    result = smooth(
        tube.weights, tube, 1, vertices=np.arange(middle - tenth // 2, middle + tenth // 2)
    )
    pose = np.zeros((tube.num_joints, 3))
    pose[tube.num_joints // 2] = [0.0, 0.0, 0.6]  # the band bends
    world = tube.skeleton.world_transforms(pose)
    points = np.empty((tube.num_vertices, 3), dtype=np.float32)
    normals = np.empty_like(points)
    posed = PosedMesh(tube, points, normals)
    posed.update(world)

    def full() -> None:  # as at 3d6c426: every row bound, every vertex skinned
        PosedMesh(tube.with_weights(result.weights), points, normals).update(world)

    def rows_only() -> None:
        after = tube.with_weights(result.weights, changed_rows=result.changed)
        posed.set_rig(after, after.changed_rows(tube))

    times = median_times({"full": full, "rows": rows_only}, config.rounds_large, warmup=1)
    ratio = times["full"] / times["rows"]
    return Row(
        SECTION,
        f"repair on {tube.num_vertices:,}-vertex rig: apply + re-skin",
        times["rows"],
        times["full"],
        "≥ 2×",
        ratio >= 2,
        f"smooth ×1 of {len(result.changed):,} changed rows; baseline: bind and skin "
        "every row (the path before)",
    )


def paint_rows(model: Rig, tube: Rig, config: BenchConfig) -> list[Row]:
    """A 20-dab stroke on Model1; one large dab on the posed tube rig, applied and
    skinned again."""
    start = bind_positions(model)[13]  # the left shoulder, down to the hand
    dabs = np.linspace(start, model.mesh.vertices[np.argmin(model.mesh.vertices[:, 0])], 20)
    model = model.with_weights(scipy.sparse.csr_array(model.weights))  # as after a stroke

    def stroke():
        return paint_stroke(model, 13, dabs, radius=0.04, strength=0.5, mode="add")

    seconds = median_times({"f": stroke}, config.rounds_small, config.block_small)["f"]
    found = [
        Row(
            SECTION,
            "paint a 20-dab stroke, Model1",
            seconds,
            None,
            "≤ 5 ms",
            seconds <= 5e-3,
            stroke().report.split(": ", 1)[1] + "; radius 0.04 (3% of the diagonal)",
        )
    ]
    lows, highs = tube.mesh.vertices.min(axis=0), tube.mesh.vertices.max(axis=0)
    radius = 0.05 * float(np.linalg.norm(highs - lows))
    dab = tube.mesh.vertices[[tube.num_vertices // 2]]
    pose = np.zeros((tube.num_joints, 3))
    pose[tube.num_joints // 2] = [0.0, 0.0, 0.6]
    points = np.empty((tube.num_vertices, 3), dtype=np.float32)
    posed = PosedMesh(tube, points, np.empty_like(points))
    posed.update(tube.skeleton.world_transforms(pose))
    joint = tube.num_joints // 2

    def dab_applied():
        result = paint_stroke(tube, joint, dab, radius=radius, strength=0.5, mode="add")
        after = tube.with_weights(result.edited, changed_rows=result.changed)
        posed.set_rig(after, after.changed_rows(tube))
        return result

    def dab_only():
        return paint_stroke(tube, joint, dab, radius=radius, strength=0.5, mode="add")

    times = median_times({"all": dab_applied, "paint": dab_only}, config.rounds_large, warmup=1)
    found.append(
        Row(
            SECTION,
            f"paint one dab on {tube.num_vertices:,}-vertex rig: apply + re-skin",
            times["all"],
            None,
            "≤ 30 ms",
            times["all"] <= 30e-3,
            f"{dab_only().report.split(': ', 1)[1]}; radius 5% of the diagonal; the "
            f"stroke alone {times['paint'] * 1e3:.0f} ms",
        )
    )
    return found


# Blender 5.0.1's "With Automatic Weights" over the same bone segments, as
# scripts/blender_bone_heat.py measured it on this machine (its parent_set call; bpy is
# no dependency of the bench): Model1's time to beat, and each model's mean TV
# distance to the course's weights (all of Blender's influences kept).
BLENDER_BONE_HEAT_SECONDS = 0.71
BLENDER_TV = {"Model1": 0.0621, "Model2": 0.0582, "Model3": 0.0591, "Model4": 0.0439}
POSED_TARGET = 0.003  # of the diagonal, the issue's
FACTORS = {"cholmod": "CHOLMOD (AMD order)", "superlu": "SuperLU (METIS order)"}


def bone_heat_quality_rows(models: Path) -> list[Row]:
    """Bone heat's weights (4 influences) of the four 6.837 models against the
    course's: their TV distance beside Blender's, and the posed skin's error."""
    names = sorted(BLENDER_TV)
    rigs = {name: load_rig(models / name) for name in names}
    weights = {name: bone_heat(rig) for name, rig in rigs.items()}
    tv = {name: mean_tv(weights[name], rigs[name].weights) for name in names}
    posed = {name: posed_error(rigs[name], weights[name]) for name in names}
    span = f"{names[0]}–{names[-1][-1]}"
    return [
        Row(
            SECTION,
            f"bone heat quality, {span}: mean TV to the course's weights",
            None,
            " / ".join(f"{BLENDER_TV[n]:.3f}" for n in names),
            "≤ Blender's",
            all(tv[n] <= BLENDER_TV[n] for n in names),
            "ours, 4 influences: "
            + " / ".join(f"{tv[n]:.3f}" for n in names)
            + "; baseline: Blender 5.0.1 on the same segments, all influences",
        ),
        Row(
            SECTION,
            f"bone heat quality, {span}: posed skin against the course's",
            None,
            None,
            "≤ 0.3% of the diagonal",
            all(posed[n] <= POSED_TARGET for n in names),
            "mean over 8 random ±0.6 rad poses: "
            + " / ".join(f"{100 * posed[n]:.2f}%" for n in names),
        ),
    ]


def bone_heat_rows(model: Rig, tube: Rig, config: BenchConfig) -> list[Row]:
    """Automatic weights (bone heat) of Model1 against Blender's recorded time, and of
    the tube rig (no target below a million vertices; 30 s at one)."""
    seconds = _median(lambda: bone_heat(model), config.rounds_large)
    found = [
        Row(
            SECTION,
            "bone heat, Model1",
            seconds,
            BLENDER_BONE_HEAT_SECONDS,
            "faster than Blender",
            seconds < BLENDER_BONE_HEAT_SECONDS,
            "baseline: Blender 5.0.1's automatic weights, recorded by "
            "scripts/blender_bone_heat.py; 18 bones, 4 influences kept",
        )
    ]
    big = tube.num_vertices >= 1_000_000
    seconds = median_times({"f": lambda: bone_heat(tube)}, 1, warmup=0)["f"]  # once: slow
    found.append(
        Row(
            SECTION,
            f"bone heat, tube rig, {tube.num_vertices:,} vertices",
            seconds,
            None,
            "≤ 30 s" if big else "",
            seconds <= 30 if big else None,
            f"{tube.num_joints - 1} bones; {FACTORS[default_backend()]}: one factorisation, "
            "every bone solved against it",
        )
    )
    return found


def rows(base: Path, config: BenchConfig) -> list[Row]:
    """Section (g) for the rig at ``base`` (Model1), in table order."""
    import core_bench  # the synthetic rig

    model = load_rig(base)
    tube = tube_rig(config.synthetic_vertices)
    synthetic = core_bench.synthetic_rig(config.synthetic_vertices, faces=True)
    found = diagnose_rows(model, tube, synthetic, config)
    found += repair_rows(model, tube, config)
    found.append(reskin_row(tube, config))
    found += paint_rows(model, tube, config)
    found += bone_heat_rows(model, tube, config)
    found += bone_heat_quality_rows(base.parent)
    return found


if __name__ == "__main__":
    import sys

    from common import markdown_table, models_dir

    quick = "--quick" in sys.argv[1:]
    config = BenchConfig.make(quick=quick, torch=False)
    print(markdown_table(rows(models_dir() / "Model1", config)))
