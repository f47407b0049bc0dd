"""Animation clips: per-joint keyframe tracks of translation, rotation and scale, sampled
as glTF 2.0 defines (specification 3.11 and Appendix A).

- STEP holds a key's value until the next key.
- LINEAR interpolates translations and scales linearly, and rotations by slerp on the
  shorter arc.
- CUBICSPLINE is the cubic Hermite spline through each key's value, with in- and
  out-tangents scaled by the key interval; rotations are renormalised.
- Before the first key and after the last, a track holds its end value.
- Morph weights (``MorphTrack``) are scalars per target, interpolated the same way
  (no slerp), in numpy: a rig has few.

Sampling is compiled (``skeleton_core.native.sample_tracks``): the clip packs every
track into flat arrays once, and one C call then samples them all at a time, or at many.
``slerp`` stays here as the plain numpy form of the same slerp.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import native
from ..model.pose import UNIT_TOLERANCE, Pose

PATHS = ("translation", "rotation", "scale")
INTERPOLATIONS = ("STEP", "LINEAR", "CUBICSPLINE")
WIDTHS = {"translation": 3, "rotation": 4, "scale": 3}
# Below this angle between two keys, slerp's sin(theta) loses digits: lerp and normalise.
SLERP_LINEAR_DOT = 1.0 - 1e-9


@dataclass(frozen=True)
class Track:
    """One joint's keys for one path.

    times:  (K,) strictly increasing seconds.
    values: (K, W) for STEP and LINEAR; (K, 3, W) for CUBICSPLINE, each key holding
            (in-tangent, value, out-tangent). W is 3, or 4 for rotations (x, y, z, w).
    """

    joint: int
    path: str
    interpolation: str
    times: np.ndarray
    values: np.ndarray


@dataclass(frozen=True)
class MorphTrack:
    """One mesh node's morph weights over time (glTF's ``weights`` path).

    target: index into the rig's ``morph_targets``. times: (K,) strictly increasing
    seconds. values: (K, M) for STEP and LINEAR; (K, 3, M) for CUBICSPLINE, each key
    holding (in-tangent, value, out-tangent).
    """

    target: int
    interpolation: str
    times: np.ndarray
    values: np.ndarray

    def sample_many(self, times: np.ndarray) -> np.ndarray:
        """The weights at (T,) ``times``: (T, M), clamped to the first and last keys."""
        keys, values = self.times, self.values
        cubic = self.interpolation == "CUBICSPLINE"
        points = values[:, 1] if cubic else values
        times = np.clip(np.asarray(times, dtype=np.float64), keys[0], keys[-1])
        if len(keys) == 1:
            return np.repeat(points[:1], len(times), axis=0)
        if self.interpolation == "STEP":
            return points[np.searchsorted(keys, times, side="right") - 1]
        k = np.clip(np.searchsorted(keys, times, side="right") - 1, 0, len(keys) - 2)
        interval = keys[k + 1] - keys[k]
        s = ((times - keys[k]) / interval)[:, None]
        if not cubic:
            return (1.0 - s) * points[k] + s * points[k + 1]
        s2, s3 = s * s, s * s * s
        return (
            (2 * s3 - 3 * s2 + 1) * points[k]
            + (s3 - 2 * s2 + s) * interval[:, None] * values[k, 2]
            + (-2 * s3 + 3 * s2) * points[k + 1]
            + (s3 - s2) * interval[:, None] * values[k + 1, 0]
        )


@dataclass(frozen=True)
class Poses:
    """Sampled poses, T at once: rotations (T, J, 4), translations and scales (T, J, 3),
    and morph weights (target-set index -> (T, M)) where the clip drives them."""

    rotations: np.ndarray
    translations: np.ndarray
    scales: np.ndarray
    morph_weights: dict[int, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.rotations)

    def pose(self, k: int) -> Pose:
        return Pose(self.rotations[k], self.translations[k], self.scales[k])

    def morph(self, k: int) -> dict[int, np.ndarray]:
        """Frame k's morph weights, as ``Rig.skin(morph_weights=...)`` takes them."""
        return {target: weights[k] for target, weights in self.morph_weights.items()}


class Clip:
    """A named animation of a skeleton's joints.

    rest: (translations (J, 3), rotations (J, 4), scales (J, 3)), the values of the joints
    and paths no track drives. ``start`` and ``end`` are the first and last key times in
    the clip's own seconds (a clip may start after 0).
    """

    def __init__(
        self,
        name: str,
        rest: tuple[np.ndarray, np.ndarray, np.ndarray],
        tracks: list[Track],
        morph_tracks: list[MorphTrack] = (),
    ) -> None:
        self.name = name
        self.rest = tuple(np.array(r, dtype=np.float64) for r in rest)
        self.num_joints = len(self.rest[0])
        self.tracks = tuple(tracks)
        for track in self.tracks:
            _check_track(track, self.num_joints)
        self.morph_tracks = tuple(morph_tracks)
        for track in self.morph_tracks:
            _check_morph_track(track)
        times = [t.times for t in (*self.tracks, *self.morph_tracks)]
        self.start = float(min(t[0] for t in times)) if times else 0.0
        self.end = float(max(t[-1] for t in times)) if times else 0.0
        self._packed = _pack(self.tracks)

    @property
    def duration(self) -> float:
        return self.end - self.start

    def __repr__(self) -> str:
        return f"Clip({self.name!r}, {len(self.tracks)} tracks, {self.start:g}..{self.end:g} s)"

    def sample(self, time: float) -> Pose:
        """The pose at ``time`` seconds (clamped to the keys of each track)."""
        j = self.num_joints
        translations, rotations, scales = np.empty((j, 3)), np.empty((j, 4)), np.empty((j, 3))
        valid = self._sample(np.full(1, time, dtype=np.float64), translations, rotations, scales)
        if valid:  # finite, unit rotations: what Pose(...) would check, with margin
            return Pose.from_checked(rotations, translations, scales)
        return Pose(rotations, translations, scales)  # raises, as it always did

    def sample_many(self, times: np.ndarray) -> Poses:
        """The poses at (T,) ``times``, in one compiled pass."""
        times = np.asarray(times, dtype=np.float64).reshape(-1)
        count, j = len(times), self.num_joints
        translations = np.empty((count, j, 3))
        rotations = np.empty((count, j, 4))
        scales = np.empty((count, j, 3))
        self._sample(times, translations, rotations, scales)
        morph = {track.target: track.sample_many(times) for track in self.morph_tracks}
        return Poses(rotations, translations, scales, morph)

    def sample_morph_weights(self, time: float) -> dict[int, np.ndarray]:
        """The morph weights at ``time``: target-set index -> (M,), for ``Rig.skin``."""
        return {t.target: t.sample_many(np.full(1, time))[0] for t in self.morph_tracks}

    def _sample(self, times, translations, rotations, scales) -> bool:
        tracks, keys, values = self._packed
        # A margin under Pose's tolerance: whatever passes here passes Pose's own check.
        return native.sample_tracks(
            tracks,
            keys,
            values,
            self.rest,
            times,
            out=(translations, rotations, scales),
            tolerance=UNIT_TOLERANCE * (1 - 1e-6),
        )


def _pack(tracks: tuple[Track, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The tracks as ``native.sample_tracks`` reads them: (C, TRACK_FIELDS) int64 rows,
    all key times, all values flat."""
    rows = np.zeros((len(tracks), native.TRACK_FIELDS), dtype=np.int64)
    key_offset = value_offset = 0
    for row, track in zip(rows, tracks, strict=True):
        count = len(track.times)
        row[:] = (
            track.joint,
            native.TRACK_PATHS.index(track.path),
            native.TRACK_INTERPOLATIONS.index(track.interpolation),
            key_offset,
            count,
            value_offset,
        )
        key_offset += count
        value_offset += track.values.size
    keys = np.concatenate([t.times for t in tracks]) if tracks else np.zeros(0)
    values = np.concatenate([t.values.ravel() for t in tracks]) if tracks else np.zeros(0)
    return rows, np.ascontiguousarray(keys, np.float64), np.ascontiguousarray(values, np.float64)


def slerp(a: np.ndarray, b: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Spherical interpolation of unit quaternions (..., 4) on the shorter arc, at (...) s."""
    dot = np.sum(a * b, axis=-1)
    b = np.where((dot < 0)[..., None], -b, b)
    dot = np.abs(dot)
    close = dot > SLERP_LINEAR_DOT
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin_theta = np.where(close, 1.0, np.sin(theta))
    wa = np.where(close, 1.0 - s, np.sin((1.0 - s) * theta) / sin_theta)
    wb = np.where(close, s, np.sin(s * theta) / sin_theta)
    out = wa[..., None] * a + wb[..., None] * b
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def _check_morph_track(track: MorphTrack) -> None:
    times, values = track.times, track.values
    if track.interpolation not in INTERPOLATIONS:
        raise ValueError(f"unknown interpolation {track.interpolation!r}")
    if times.ndim != 1 or len(times) == 0 or not np.all(np.isfinite(times)):
        raise ValueError("morph weight times must be finite, at least one")
    if np.any(np.diff(times) <= 0):
        raise ValueError("morph weight times must increase strictly")
    per_key = (len(times), 3) if track.interpolation == "CUBICSPLINE" else (len(times),)
    if values.shape[:-1] != per_key or values.ndim != len(per_key) + 1:
        raise ValueError(f"morph weights must have shape {per_key} + (M,), got {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ValueError("morph weights must be finite")


def _check_track(track: Track, num_joints: int) -> None:
    if not 0 <= track.joint < num_joints:
        raise ValueError(f"track of joint {track.joint}: the skeleton has {num_joints} joints")
    if track.path not in PATHS or track.interpolation not in INTERPOLATIONS:
        raise ValueError(f"unknown track kind {track.path!r} / {track.interpolation!r}")
    times = track.times
    if times.ndim != 1 or len(times) == 0 or not np.all(np.isfinite(times)):
        raise ValueError(f"track of joint {track.joint}: times must be finite, at least one")
    if np.any(np.diff(times) <= 0):
        raise ValueError(f"track of joint {track.joint}: times must increase strictly")
    width = WIDTHS[track.path]
    shape = (len(times), 3, width) if track.interpolation == "CUBICSPLINE" else (len(times), width)
    if track.values.shape != shape or not np.all(np.isfinite(track.values)):
        raise ValueError(
            f"track of joint {track.joint}: values must be finite, shape {shape}, "
            f"got {track.values.shape}"
        )
