"""Keyframes of the user's own: whole poses at times, on any rig (6.837 ones included).

A KeyedClip is immutable, so an undo step is a before and an after. Between keys every
joint's rotation is slerped and its translation interpolated linearly, LINEAR as glTF
defines it, so the clip plays the same here and in any glTF player.
"""

from __future__ import annotations

import numpy as np

from ..model.pose import Pose
from ..model.skeleton import Skeleton
from .clip import Clip, Track

# Keys closer than this (seconds) are the same key: setting one replaces the other.
KEY_TOLERANCE = 1e-6


class KeyedClip:
    """Named keys: times (K,) increasing, rotations (K, J, 4) quaternions (x, y, z, w),
    translations (K, J, 3) or None (the skeleton's rest translations)."""

    def __init__(
        self,
        name: str,
        times: np.ndarray,
        rotations: np.ndarray,
        translations: np.ndarray | None = None,
    ) -> None:
        times = np.array(times, dtype=np.float64).reshape(-1)
        rotations = np.array(rotations, dtype=np.float64)
        if rotations.ndim != 3 or rotations.shape[0] != len(times) or rotations.shape[2] != 4:
            raise ValueError(f"rotations must be ({len(times)}, J, 4), got {rotations.shape}")
        if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
            raise ValueError("key times must be finite and increase strictly")
        if translations is not None:
            translations = np.array(translations, dtype=np.float64)
            if translations.shape != (*rotations.shape[:2], 3):
                raise ValueError(
                    f"translations must be {(*rotations.shape[:2], 3)}, got {translations.shape}"
                )
        for key in range(len(times)):  # each key is a valid Pose
            Pose(rotations[key], None if translations is None else translations[key])
        for array in (times, rotations, translations):
            if array is not None:
                array.flags.writeable = False
        self.name = name
        self.times = times
        self.rotations = rotations
        self.translations = translations

    @classmethod
    def empty(cls, name: str, num_joints: int) -> KeyedClip:
        return cls(name, np.zeros(0), np.zeros((0, num_joints, 4)))

    def __len__(self) -> int:
        return len(self.times)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, KeyedClip):
            return NotImplemented
        same_translations = (self.translations is None) == (other.translations is None) and (
            self.translations is None or np.array_equal(self.translations, other.translations)
        )
        return (
            self.name == other.name
            and np.array_equal(self.times, other.times)
            and np.array_equal(self.rotations, other.rotations)
            and same_translations
        )

    __hash__ = None  # type: ignore[assignment]

    def key_at(self, time: float) -> int | None:
        """The index of the key at ``time`` (within KEY_TOLERANCE), or None."""
        near = np.flatnonzero(np.abs(self.times - time) <= KEY_TOLERANCE)
        return int(near[0]) if len(near) else None

    def set_key(self, time: float, pose: Pose) -> KeyedClip:
        """A copy with ``pose`` keyed at ``time`` (replacing a key already there)."""
        if not np.isfinite(time):
            raise ValueError("a key's time must be finite")
        keep = np.abs(self.times - time) > KEY_TOLERANCE
        times = np.append(self.times[keep], time)
        rotations = np.concatenate([self.rotations[keep], pose.rotations[None]])
        translations = None
        if keep.any() and (self.translations is None) != (pose.translations is None):
            raise ValueError("keys must all carry translations, or none of them")
        if pose.translations is not None:
            earlier = (
                self.translations[keep] if keep.any() else np.zeros((0, *pose.translations.shape))
            )
            translations = np.concatenate([earlier, pose.translations[None]])
        order = np.argsort(times, kind="stable")
        return KeyedClip(
            self.name,
            times[order],
            rotations[order],
            None if translations is None else translations[order],
        )

    def delete_key(self, time: float) -> KeyedClip:
        """A copy without the key at ``time``; KeyError if there is none."""
        index = self.key_at(time)
        if index is None:
            raise KeyError(f"no key at {time:g} s")
        keep = np.arange(len(self.times)) != index
        translations = None if self.translations is None else self.translations[keep]
        return KeyedClip(self.name, self.times[keep], self.rotations[keep], translations)

    def to_clip(self, skeleton: Skeleton) -> Clip:
        """The clip these keys play: per joint, LINEAR rotation (and translation) tracks."""
        num_joints = skeleton.num_joints
        if self.rotations.shape[1] != num_joints:
            raise ValueError(f"keys of {self.rotations.shape[1]} joints for {num_joints}")
        rest = (skeleton.offsets, skeleton.rest_rotations, skeleton.rest_scales)
        tracks = []
        if len(self.times):
            for joint in range(num_joints):
                tracks.append(
                    Track(joint, "rotation", "LINEAR", self.times, self.rotations[:, joint])
                )
                if self.translations is not None:
                    tracks.append(
                        Track(
                            joint, "translation", "LINEAR", self.times, self.translations[:, joint]
                        )
                    )
        return Clip(self.name, rest, tracks)
