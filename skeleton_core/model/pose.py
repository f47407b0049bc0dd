"""A pose: each joint's local translation, rotation and scale (glTF's TRS)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .transforms import matrix_to_euler_xyz, quaternion_to_matrix

if TYPE_CHECKING:
    from .skeleton import Skeleton

# Quaternions further than this from unit length are refused, not renormalised:
# they are a caller's mistake, not rounding.
UNIT_TOLERANCE = 1e-6


class Pose:
    """Per-joint local TRS, immutable: L_j = T(t_j) R(q_j) S(s_j).

    rotations:    (J, 4) unit quaternions (x, y, z, w).
    translations: (J, 3), or None for the skeleton's rest translations.
    scales:       (J, 3), or None for the skeleton's rest scales.
    """

    __slots__ = ("rotations", "scales", "translations")

    def __init__(
        self,
        rotations: np.ndarray,
        translations: np.ndarray | None = None,
        scales: np.ndarray | None = None,
    ) -> None:
        rotations = _frozen(rotations, "rotations", 4)
        count = len(rotations)
        norms = np.linalg.norm(rotations, axis=1)
        bad = np.flatnonzero(~(np.abs(norms - 1.0) <= UNIT_TOLERANCE))
        if len(bad):
            raise ValueError(
                f"joint {bad[0]}: rotation {rotations[bad[0]]} is not a unit quaternion"
            )
        translations = None if translations is None else _frozen(translations, "translations", 3)
        scales = None if scales is None else _frozen(scales, "scales", 3)
        for name, array in (("translations", translations), ("scales", scales)):
            if array is not None and len(array) != count:
                raise ValueError(f"{len(array)} {name} for {count} rotations")
        object.__setattr__(self, "rotations", rotations)
        object.__setattr__(self, "translations", translations)
        object.__setattr__(self, "scales", scales)

    @classmethod
    def from_checked(
        cls, rotations: np.ndarray, translations: np.ndarray, scales: np.ndarray
    ) -> Pose:
        """The fast path for producers that guarantee what ``Pose(...)`` checks:
        C-contiguous float64 (J, 4) rotations of unit length and (J, 3) translations
        and scales, all finite, that the caller owns and hands over (they are made
        read-only here, not copied). Clip.sample uses it for the compiled sampler's
        output; anything else should call ``Pose(...)``, which validates and copies."""
        pose = object.__new__(cls)
        for name, array in (
            ("rotations", rotations),
            ("translations", translations),
            ("scales", scales),
        ):
            array.flags.writeable = False
            object.__setattr__(pose, name, array)
        return pose

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("a Pose is immutable; make a new one")

    @property
    def num_joints(self) -> int:
        return len(self.rotations)

    def __len__(self) -> int:
        return len(self.rotations)

    def __repr__(self) -> str:
        moved = [name for name in ("translations", "scales") if getattr(self, name) is not None]
        return f"Pose({self.num_joints} joints, rotations{''.join(', ' + m for m in moved)})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Pose):
            return NotImplemented
        return all(
            (a is None and b is None) or (a is not None and b is not None and np.array_equal(a, b))
            for a, b in (
                (self.rotations, other.rotations),
                (self.translations, other.translations),
                (self.scales, other.scales),
            )
        )

    __hash__ = None  # type: ignore[assignment]

    def to_euler(self, skeleton: Skeleton) -> np.ndarray:
        """The spin boxes' angles: (J, 3) radians (rx, ry, rz) with
        R(q_j) = R_rest_j Rx Ry Rz, the inverse of ``skeleton.pose_from_euler``."""
        if self.num_joints != skeleton.num_joints:
            raise ValueError(f"a {self.num_joints}-joint pose for {skeleton.num_joints} joints")
        rest = quaternion_to_matrix(skeleton.rest_rotations)
        relative = np.swapaxes(rest, 1, 2) @ quaternion_to_matrix(self.rotations)
        return matrix_to_euler_xyz(relative)


def _frozen(values: np.ndarray, name: str, width: int) -> np.ndarray:
    """A read-only float64 (J, width) copy; finite values only."""
    array = np.array(values, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != width:
        raise ValueError(f"{name} must have shape (J, {width}), got {array.shape}")
    bad = np.flatnonzero(~np.all(np.isfinite(array), axis=1))
    if len(bad):
        raise ValueError(f"joint {bad[0]}: {name} must be finite, got {array[bad[0]]}")
    array.flags.writeable = False
    return array
