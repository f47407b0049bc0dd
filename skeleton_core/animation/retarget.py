"""A clip of one skeleton played on another whose joints carry the same names (a
Mixamo animation "without skin" on the Mixamo character it was made for).

Joints match by name: exactly, else with a namespace prefix stripped (``mixamorig:Hips``
matches ``Hips``). Only the target's joints take part (not the nodes that merely carry
them, ``is_joint`` False). Per matched joint j, at every key:

- rotation:    q_t = r_t(j) r_s(j)^-1 q_s, the clip's rotation relative to its own rest
               applied to the target's rest (r_s, r_t the rest rotations);
- scale:       s_t = rs_t(j) * s_s / rs_s(j), componentwise, relative to rest likewise;
- translation: only the root-most matched joint's is driven (a walk's travel, a jump's
               height): t_t = o_t + k (t_s - o_s), o the rest offsets and k the target's
               size over the source's (see ``skeleton_size``), the delta taken in the
               joint's parent space as is. Every other joint keeps the target's rest
               offset: bone lengths are the target's.

Each of these maps is linear in a key's value (affine for the translation, whose
tangents take only the scale k), so it commutes with STEP, LINEAR (slerp included:
a constant left product keeps the angle between keys) and CUBICSPLINE sampling: the
keys are mapped, not resampled. Unmatched target joints stay at the target's rest;
morph tracks are dropped (they address the source's meshes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.skeleton import Skeleton
from ..model.transforms import quaternion_multiply
from .clip import Clip, Track

NAMESPACE_SEPARATORS = (":", "|")
TINY_SIZE = 1e-12


@dataclass(frozen=True)
class MatchReport:
    """How a clip's joints met a skeleton's: (source index, target index) pairs, and the
    names left over on each side."""

    pairs: tuple[tuple[int, int], ...]
    unmatched_source: tuple[str, ...]
    unmatched_target: tuple[str, ...]

    @property
    def matched(self) -> int:
        return len(self.pairs)

    def line(self) -> str:
        """One line: ``matched 18 of 19 joints; unmatched in the clip: a, b``."""
        total = self.matched + len(self.unmatched_target)
        text = f"matched {self.matched} of {total} joints"
        if self.unmatched_source:
            text += f"; unmatched in the clip: {', '.join(self.unmatched_source)}"
        return text


def bare_name(name: str) -> str:
    """``name`` without a namespace prefix: ``mixamorig:Hips`` -> ``Hips``."""
    for separator in NAMESPACE_SEPARATORS:
        name = name.rsplit(separator, 1)[-1]
    return name


def match_joints(source: Skeleton, target: Skeleton) -> MatchReport:
    """Pair the target's joints with the source's of the same name, else of the same
    bare name (each source joint used once; an ambiguous bare name matches nothing)."""
    wanted = [j for j in range(target.num_joints) if target.is_joint[j]]
    exact = {name: j for j, name in enumerate(source.names)}
    bare: dict[str, list[int]] = {}
    for j, name in enumerate(source.names):
        bare.setdefault(bare_name(name), []).append(j)
    pairs, used = [], set()
    for t in wanted:
        name = target.names[t]
        s = exact.get(name)
        if s is None:
            found = bare.get(bare_name(name), [])
            s = found[0] if len(found) == 1 else None
        if s is not None and s not in used:
            pairs.append((s, t))
            used.add(s)
    matched_targets = {t for _, t in pairs}
    return MatchReport(
        tuple(pairs),
        tuple(n for s, n in enumerate(source.names) if s not in used and source.is_joint[s]),
        tuple(target.names[t] for t in wanted if t not in matched_targets),
    )


def skeleton_size(skeleton: Skeleton, joints: list[int], frame_joint: int) -> float:
    """The diagonal of the bounding box of ``joints``' rest positions, in the space of
    ``frame_joint``'s parent (where its translation lives; the world when it is the
    root), so that a file's armature scale (Mixamo's 0.01) does not count."""
    world = skeleton.rest_world_transforms
    points = world[joints, :3, 3]  # (M, 3)
    parent = skeleton.parents[frame_joint]
    if parent >= 0:
        inverse = np.linalg.inv(world[parent])
        points = points @ inverse[:3, :3].T + inverse[:3, 3]
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


def retarget(
    clip: Clip, source: Skeleton, target: Skeleton, name: str | None = None
) -> tuple[Clip, MatchReport]:
    """``clip`` (of ``source``) as a clip of ``target`` named ``name`` (default the
    clip's), and how the joints matched (see the module's notes). The result's rest is
    the target's."""
    if clip.num_joints != source.num_joints:
        raise ValueError(f"a clip of {clip.num_joints} joints for {source.num_joints}")
    report = match_joints(source, target)
    to_target = dict(report.pairs)
    root = min((t for _, t in report.pairs), key=lambda t: (target.depth[t], t), default=None)
    ratio = 1.0
    if root is not None:
        sources = [s for s, _ in report.pairs]
        root_source = next(s for s, t in report.pairs if t == root)
        size = skeleton_size(source, sources, root_source)
        if size > TINY_SIZE:
            ratio = skeleton_size(target, [t for _, t in report.pairs], root) / size
    tracks = []
    for track in clip.tracks:
        t = to_target.get(track.joint)
        if t is None or (track.path == "translation" and t != root):
            continue
        values = _mapped(track, source, target, t, ratio)
        tracks.append(Track(t, track.path, track.interpolation, track.times, values))
    rest = (target.offsets, target.rest_rotations, target.rest_scales)
    return Clip(clip.name if name is None else name, rest, tracks), report


def _mapped(track: Track, source: Skeleton, target: Skeleton, t: int, ratio: float):
    """A track's values (K, W) or (K, 3, W) mapped onto target joint ``t``."""
    s, values = track.joint, track.values
    cubic = track.interpolation == "CUBICSPLINE"
    if track.path == "rotation":
        inverse = source.rest_rotations[s] * np.array([-1.0, -1.0, -1.0, 1.0])
        return quaternion_multiply(quaternion_multiply(target.rest_rotations[t], inverse), values)
    if track.path == "scale":
        return values * (target.rest_scales[t] / source.rest_scales[s])
    # translation: an affine map of the values, its linear part alone on the tangents
    moved = target.offsets[t] + ratio * (values - source.offsets[s])
    if cubic:
        moved[:, 0] = ratio * values[:, 0]
        moved[:, 2] = ratio * values[:, 2]
    return moved
