"""Plain references of the skin-distortion measures, one face or vertex at a time:
triangle areas, the enclosed volume and the per-vertex log2 area change, with the
engine's documented thresholds (degenerate triangles skipped, the ratio clamped)."""

from __future__ import annotations

import math

import numpy as np

from skeleton_core.deform.distortion import DEGENERATE_AREA, LOG2_LIMIT


def loop_area(p, face) -> float:
    a, b, c = (np.asarray(p[k], dtype=float) for k in face)
    u, v = b - a, c - a
    cross = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
    return 0.5 * math.sqrt(sum(x * x for x in cross))


def loop_volume(p, faces) -> float:
    total = 0.0
    for a, b, c in faces:
        pa, pb, pc = (np.asarray(p[k], dtype=float) for k in (a, b, c))
        cross = (
            pb[1] * pc[2] - pb[2] * pc[1],
            pb[2] * pc[0] - pb[0] * pc[2],
            pb[0] * pc[1] - pb[1] * pc[0],
        )
        total += pa[0] * cross[0] + pa[1] * cross[1] + pa[2] * cross[2]
    return total / 6.0


def loop_area_change(bind, posed_points, faces, size) -> np.ndarray:
    """Mean over each vertex's non-degenerate triangles of log2(posed / bind area)."""
    faces_of: dict[int, list[int]] = {}
    for f, face in enumerate(faces):
        for corner in face:
            faces_of.setdefault(int(corner), []).append(f)
    out = np.zeros(len(bind))
    for vertex, incident in faces_of.items():
        logs = []
        for f in incident:
            before = loop_area(bind, faces[f])
            if before <= DEGENERATE_AREA * size * size:
                continue
            after = loop_area(posed_points, faces[f])
            ratio = math.log2(after / before) if after > 0 else -math.inf
            logs.append(min(max(ratio, -LOG2_LIMIT), LOG2_LIMIT))
        out[vertex] = sum(logs) / len(logs) if logs else 0.0
    return out
