"""Animation clips: per-joint keyframe tracks of translation, rotation and scale, sampled
as glTF 2.0 defines (specification 3.11 and Appendix A).

- STEP holds a key's value until the next key.
- LINEAR interpolates translations and scales linearly, and rotations by slerp on the
  shorter arc.
- CUBICSPLINE is the cubic Hermite spline through each key's value, with in- and
  out-tangents scaled by the key interval; rotations are renormalised.
- Before the first key and after the last, a track holds its end value.

Sampling is vectorised over all tracks of a kind at once: the keys of every track sit
in one sorted array, each track shifted past the one before, so one ``searchsorted``
finds every track's segment.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.pose import Pose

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
class Poses:
    """Sampled poses, T at once: rotations (T, J, 4), translations and scales (T, J, 3)."""

    rotations: np.ndarray
    translations: np.ndarray
    scales: np.ndarray

    def __len__(self) -> int:
        return len(self.rotations)

    def pose(self, k: int) -> Pose:
        return Pose(self.rotations[k], self.translations[k], self.scales[k])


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
    ) -> None:
        self.name = name
        self.rest = tuple(np.array(r, dtype=np.float64) for r in rest)
        self.num_joints = len(self.rest[0])
        self.tracks = tuple(tracks)
        for track in self.tracks:
            _check_track(track, self.num_joints)
        times = [t.times for t in self.tracks]
        self.start = float(min(t[0] for t in times)) if times else 0.0
        self.end = float(max(t[-1] for t in times)) if times else 0.0
        kinds: dict[tuple[str, str], list[Track]] = {}
        for track in self.tracks:
            kinds.setdefault((track.path, track.interpolation), []).append(track)
        self._groups = [_Group(path, kind, group) for (path, kind), group in kinds.items()]

    @property
    def duration(self) -> float:
        return self.end - self.start

    def __repr__(self) -> str:
        return f"Clip({self.name!r}, {len(self.tracks)} tracks, {self.start:g}..{self.end:g} s)"

    def sample(self, time: float) -> Pose:
        """The pose at ``time`` seconds (clamped to the keys of each track)."""
        return self.sample_many(np.array([time], dtype=np.float64)).pose(0)

    def sample_many(self, times: np.ndarray) -> Poses:
        """The poses at (T,) ``times``, in one vectorised pass."""
        times = np.asarray(times, dtype=np.float64).reshape(-1)
        count = len(times)
        translations = np.broadcast_to(self.rest[0], (count, self.num_joints, 3)).copy()
        rotations = np.broadcast_to(self.rest[1], (count, self.num_joints, 4)).copy()
        scales = np.broadcast_to(self.rest[2], (count, self.num_joints, 3)).copy()
        out = {"translation": translations, "rotation": rotations, "scale": scales}
        for group in self._groups:
            out[group.path][:, group.joints] = group.sample(times)
        return Poses(rotations, translations, scales)


class _Group:
    """All tracks of one path and interpolation, packed for batched lookup."""

    def __init__(self, path: str, interpolation: str, tracks: list[Track]) -> None:
        self.path, self.interpolation = path, interpolation
        self.joints = np.array([t.joint for t in tracks])
        self.counts = np.array([len(t.times) for t in tracks])
        self.starts = np.concatenate([[0], np.cumsum(self.counts)[:-1]])
        self.times = np.concatenate([t.times for t in tracks])
        self.values = np.concatenate([t.values for t in tracks])
        self.first = self.times[self.starts]
        self.last = self.times[self.starts + self.counts - 1]
        # Track c's keys shifted by c * stride: one sorted array for all tracks.
        low = self.times.min()
        self.stride = float(self.times.max() - low) + 1.0
        self.low = low
        self.keys = (self.times - low) + np.repeat(
            np.arange(len(tracks)) * self.stride, self.counts
        )

    def sample(self, times: np.ndarray) -> np.ndarray:
        """Values (T, C, W) of the C tracks at (T,) times."""
        clamped = np.clip(times[:, None], self.first, self.last)  # (T, C)
        shifted = (clamped - self.low) + np.arange(len(self.counts)) * self.stride
        found = np.searchsorted(self.keys, shifted, side="right") - 1 - self.starts  # key <= t
        if self.interpolation == "STEP":
            index = self.starts + np.clip(found, 0, self.counts - 1)
            return self._key_values(index)
        segment = np.clip(found, 0, np.maximum(self.counts - 2, 0))
        index = self.starts + segment
        following = np.minimum(index + 1, self.starts + self.counts - 1)
        span = self.times[following] - self.times[index]
        s = np.divide(clamped - self.times[index], span, out=np.zeros_like(span), where=span > 0)
        if self.interpolation == "LINEAR":
            a, b = self.values[index], self.values[following]
            if self.path == "rotation":
                return slerp(a, b, s)
            return a + s[..., None] * (b - a)
        return self._hermite(index, following, s, span)

    def _key_values(self, index: np.ndarray) -> np.ndarray:
        values = self.values[index]
        return values[..., 1, :] if self.interpolation == "CUBICSPLINE" else values

    def _hermite(self, index, following, s, span) -> np.ndarray:
        """Spec Appendix A: p(s) = (2s^3 - 3s^2 + 1) v_k + t_d (s^3 - 2s^2 + s) b_k
        + (-2s^3 + 3s^2) v_k+1 + t_d (s^3 - s^2) a_k+1."""
        s2, s3 = s * s, s * s * s
        v0, b0 = self.values[index, 1], self.values[index, 2]
        a1, v1 = self.values[following, 0], self.values[following, 1]
        span = span[..., None]
        value = (
            (2 * s3 - 3 * s2 + 1)[..., None] * v0
            + span * (s3 - 2 * s2 + s)[..., None] * b0
            + (-2 * s3 + 3 * s2)[..., None] * v1
            + span * (s3 - s2)[..., None] * a1
        )
        if self.path == "rotation":
            norms = np.linalg.norm(value, axis=-1, keepdims=True)
            value = np.divide(value, norms, out=np.zeros_like(value), where=norms > 0)
            value[(norms == 0)[..., 0]] = [0.0, 0.0, 0.0, 1.0]
        return value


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
