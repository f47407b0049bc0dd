"""``rigscope RIG --report``: what each skinning method does to the skin, in numbers.

For each method (LBS, DQS, CoR) at a pose, or over a clip's frames:

- the volume ratio, posed over bind (undefined for an open mesh);
- the 5th, 50th and 95th percentiles of the per-vertex area change, log2 of posed over
  bind area (over the vertices on at least one non-degenerate triangle);
- the largest difference from LBS, in % of the model's size (bounding-box diagonal);
- the five joints whose dominant regions (the vertices each joint has the largest
  weight on) change area most, by the mean |log2 area change| over those vertices.

Over a clip, each method is reported at its worst frame: the one whose mean |log2 area
change| over the skin is largest (the first, on a tie). The JSON holds, besides, each
frame's volume ratio, mean |log2 area change| and largest difference from LBS.

No Qt and no VTK: the core's measures only.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from app.model.state import METHOD_NAMES, ShownPose, clip_frame, method_label
from skeleton_core import DEFORMERS, Pose, Rig
from skeleton_core.deform.distortion import Closedness, SkinMeasures, region_area_change
from skeleton_core.io.files import atomic_write_text

REPORT_METHODS = ("lbs", "dqs", "cor")
PERCENTILES = (5, 50, 95)
TOP_JOINTS = 5
RULE = "each method at its worst frame: the largest mean |log2 area change| over the skin"

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class MethodReport:
    """One method's numbers (at its worst frame, over a clip).

    ``area_percentiles``: log2 area change at PERCENTILES; ``max_difference``: as a
    fraction of the model's size; ``top_joints``: (joint, mean |log2 area change| over
    its dominant vertices, their count), largest first; ``per_frame``: for a clip, each
    frame's "volume_ratio", "mean_abs_area_change" and "max_difference".
    """

    method: str
    volume_ratio: float | None
    area_percentiles: tuple[float, ...]
    max_difference: float
    top_joints: tuple[tuple[int, float, int], ...]
    frame: int | None = None
    time: float | None = None
    per_frame: dict[str, list] = field(default_factory=dict)


@dataclass(frozen=True)
class SkinReport:
    rig: Rig
    closedness: Closedness
    source: str  # "the bind pose", "pose wave.json", "clip 'walk': 61 frames at 30 fps"
    times: tuple[float, ...] | None  # the clip's frame times, None for one pose
    methods: tuple[MethodReport, ...]


def available_methods(methods: Sequence[str] = REPORT_METHODS) -> tuple[str, ...]:
    """Those of ``methods`` this build registers, LBS first (the others' reference)."""
    return tuple(m for m in dict.fromkeys(("lbs", *methods)) if m in DEFORMERS)


def measure(
    rig: Rig,
    poses: Sequence[ShownPose | Pose | np.ndarray],
    methods: Sequence[str] = REPORT_METHODS,
    times: Sequence[float] | None = None,
    progress: Progress | None = None,
    cancelled: Callable[[], bool] | None = None,
    measures: SkinMeasures | None = None,
) -> tuple[MethodReport, ...]:
    """The numbers of each of ``methods`` for one pose (``poses`` of one) or a clip's
    frames (``times`` their times), each a ShownPose (with its morph weights: the skin
    measured is the one drawn) or a bare pose (the rig's default morph weights).
    ``progress(done, len(poses))`` after each frame; Cancelled when ``cancelled()``
    turns true. ``measures``: the rig's, if made."""
    from skeleton_core.errors import Cancelled

    methods = available_methods(methods)
    measures = measures or SkinMeasures(rig.rest_points, rig.mesh.faces)
    on_face = measures.on_valid_face
    lbs = np.empty((rig.num_vertices, 3), dtype=np.float32)
    points = np.empty_like(lbs)
    series = {
        m: {"volume_ratio": [], "mean_abs_area_change": [], "max_difference": []} for m in methods
    }
    worst: dict[str, tuple[float, int, np.ndarray, float, float | None]] = {}
    for k, pose in enumerate(poses):
        if cancelled is not None and cancelled():
            raise Cancelled("cancelled")
        shown = pose if isinstance(pose, ShownPose) else ShownPose(pose)
        shown.skin(rig, "lbs", out=lbs)
        for method in methods:
            posed = lbs if method == "lbs" else shown.skin(rig, method, out=points)
            change = measures.area_change(posed)
            mean_abs = float(np.abs(change[on_face]).mean()) if on_face.any() else 0.0
            difference = float(measures.difference(posed, lbs).max(initial=0.0))
            volume = measures.volume_ratio(posed)
            frame = series[method]
            frame["volume_ratio"].append(volume)
            frame["mean_abs_area_change"].append(mean_abs)
            frame["max_difference"].append(difference)
            if method not in worst or mean_abs > worst[method][0]:
                worst[method] = (mean_abs, k, change, difference, volume)
        if progress is not None:
            progress(k + 1, len(poses))
    return tuple(
        _method_report(rig, method, worst[method], series[method], on_face, times)
        for method in methods
    )


def _method_report(
    rig: Rig,
    method: str,
    worst: tuple[float, int, np.ndarray, float, float | None],
    series: dict[str, list[float]],
    on_face: np.ndarray,
    times: Sequence[float] | None,
) -> MethodReport:
    """``method``'s report at its worst frame ``worst`` = (mean |area change|, frame,
    area change per vertex (N,), max difference, volume ratio); ``on_face`` (N,) bool,
    the vertices on a valid face."""
    _, k, change, difference, volume = worst
    means, counts = region_area_change(change, rig.dominant_joints, rig.num_joints)
    ranked = [j for j in np.argsort(-means, kind="stable") if counts[j] > 0][:TOP_JOINTS]
    values = change[on_face] if on_face.any() else np.zeros(1)
    return MethodReport(
        method=method,
        volume_ratio=volume,
        area_percentiles=tuple(float(v) for v in np.percentile(values, PERCENTILES)),
        max_difference=difference,
        top_joints=tuple((int(j), float(means[j]), int(counts[j])) for j in ranked),
        frame=k if times is not None else None,
        time=float(times[k]) if times is not None else None,
        per_frame=series if times is not None else {},
    )


def format_report(report: SkinReport) -> str:
    """The report as printed: a header saying what the numbers are, then one block per
    method."""
    rig = report.rig
    names = rig.skeleton.names
    lines = [
        f"{rig.name}: {rig.num_vertices} vertices, {len(rig.mesh.faces)} triangles; "
        f"skin {report.closedness}",
        f"at {report.source}" + (f";\n{RULE}" if report.times is not None else ""),
        "area change: log2(posed / bind area) per vertex, -1 half, +1 double;",
        "joints: the 5 whose regions (the vertices each dominates) change area most,",
        "by mean |log2 area change| over the region",
    ]
    for entry in report.methods:
        label = method_label(entry.method)
        where = ""
        if entry.frame is not None:
            where = f"  [frame {entry.frame + 1}, t = {entry.time:.3f} s]"
        volume = (
            f"{entry.volume_ratio:.4f}x bind"
            if entry.volume_ratio is not None
            else "undefined (the skin is open)"
        )
        p5, p50, p95 = entry.area_percentiles
        joints = ", ".join(f"{names[j]} {value:.3f}" for j, value, _ in entry.top_joints)
        lines += [
            "",
            f"{label} ({METHOD_NAMES.get(entry.method, entry.method)}){where}",
            f"  volume        {volume}",
            f"  area change   p5 {p5:+.4f}  p50 {p50:+.4f}  p95 {p95:+.4f}",
            f"  from LBS      largest difference {100 * entry.max_difference:.3f}% of the "
            "model's size",
            f"  joints        {joints or 'none'}",
        ]
    return "\n".join(lines)


def report_json(report: SkinReport) -> dict:
    """The report as a JSON object ("rigscope-report", version 1)."""
    rig, check = report.rig, report.closedness
    names = rig.skeleton.names

    def method_entry(entry: MethodReport) -> dict:
        return {
            "volume_ratio": entry.volume_ratio,
            "area_change_log2": {
                f"p{p}": v for p, v in zip(PERCENTILES, entry.area_percentiles, strict=True)
            },
            "max_difference_from_lbs": entry.max_difference,
            "max_difference_from_lbs_percent": 100 * entry.max_difference,
            "top_joints": [
                {"joint": names[j], "index": j, "mean_abs_log2_area_change": v, "vertices": n}
                for j, v, n in entry.top_joints
            ],
            "frame": entry.frame,
            "time": entry.time,
            "per_frame": entry.per_frame or None,
        }

    return {
        "format": "rigscope-report",
        "version": 1,
        "rig": rig.name,
        "vertices": rig.num_vertices,
        "triangles": len(rig.mesh.faces),
        "closed": check.closed,
        "edges": {
            "total": check.num_edges,
            "boundary": check.boundary_edges,
            "nonmanifold": check.nonmanifold_edges,
            "misoriented": check.misoriented_edges,
        },
        "source": report.source,
        "times": list(report.times) if report.times is not None else None,
        "rule": RULE if report.times is not None else None,
        "joint_regions": "mean |log2 area change| over the vertices each joint dominates",
        "methods": {entry.method: method_entry(entry) for entry in report.methods},
    }


def write_json(report: SkinReport, path: str | os.PathLike) -> None:
    """The JSON report, written atomically (an existing file survives any failure)."""
    text = json.dumps(report_json(report), indent=1, allow_nan=False)
    atomic_write_text(path, text + "\n")


def prepare_methods(
    rig: Rig,
    methods: Sequence[str],
    cache_dir: str | os.PathLike,
    make_progress: Callable[[str], object] | None = None,
) -> None:
    """Bind ``rig``'s deformer for each of ``methods`` now, with its precomputation
    (CoR's) reported through ``make_progress(label)``: a callable progress(done, total)
    with a ``finish()``, or None for silence."""
    for method in dict.fromkeys(methods):
        progress = make_progress(f"{method_label(method)}: preparing") if make_progress else None
        try:
            rig.deformer(method, progress=progress, cache_dir=cache_dir)
        finally:
            if progress is not None:
                progress.finish()


def run(
    state,
    clip=None,
    fps: float = 30.0,
    pose_path: str | None = None,
    json_path: str | os.PathLike | None = None,
    progress: Progress | None = None,
    stream=None,
) -> SkinReport:
    """``--report``: measure the state's rig at its pose, or at ``clip``'s frames at
    ``fps``; print the report on ``stream`` (stdout) and write ``json_path`` if given."""
    import sys

    from app.render.offscreen import frame_times

    rig = state.rig
    if clip is None:
        poses, times = [state.shown()], None
        source = f"pose {os.path.basename(pose_path)}" if pose_path else "the bind pose"
    else:
        times = frame_times(clip, fps)
        sampled = clip.sample_many(times)
        poses = [clip_frame(sampled, k) for k in range(len(sampled))]
        source = f"clip {clip.name!r}: {len(times)} frames at {fps:g} fps"
    measures = SkinMeasures(rig.rest_points, rig.mesh.faces)
    progress = progress if clip is not None else None  # one pose needs no progress line
    methods = measure(rig, poses, REPORT_METHODS, times, progress=progress, measures=measures)
    if progress is not None and hasattr(progress, "finish"):
        progress.finish()
    frame_list = tuple(map(float, times)) if times is not None else None
    report = SkinReport(rig, measures.closedness, source, frame_list, methods)
    print(format_report(report), file=stream or sys.stdout)
    if json_path:
        write_json(report, json_path)
    return report
