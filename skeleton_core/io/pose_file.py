"""Pose files: JSON documents of per-joint Euler angles in degrees.

    {"format": "rigscope-pose", "version": 1,
     "joint_names": ["...", ...], "rotations_deg": [[rx, ry, rz], ...]}

Only ``rotations_deg`` is required. Rotations map to joints by name when
``joint_names`` matches the skeleton's names as a set, otherwise by index.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np

from ..errors import RigFormatError
from ..model.skeleton import Skeleton
from .files import atomic_write_text, read_json_object

POSE_FORMAT = "rigscope-pose"
POSE_VERSION = 1


def read_pose(path: str | os.PathLike, skeleton: Skeleton) -> np.ndarray:
    """The pose in ``path`` for ``skeleton`` as (J, 3) degrees. Raises RigFormatError."""
    document = read_json_object(path, "pose")
    if document.get("format", POSE_FORMAT) != POSE_FORMAT:
        raise RigFormatError(path, None, f"'format' is {document['format']!r}, not {POSE_FORMAT!r}")
    version = document.get("version", POSE_VERSION)
    if version != POSE_VERSION:
        raise RigFormatError(path, None, f"pose file version {version!r} is not supported")

    rotations = _rotations(path, document.get("rotations_deg"))
    names = document.get("joint_names")
    J = skeleton.num_joints
    if (
        isinstance(names, list)
        and len(names) == len(rotations)
        and all(isinstance(n, str) for n in names)
        and len(set(names)) == len(names)
        and len(set(skeleton.names)) == J
        and set(names) == set(skeleton.names)
    ):
        pose = np.zeros((J, 3))
        index = {name: j for j, name in enumerate(skeleton.names)}
        for name, rotation in zip(names, rotations, strict=True):
            pose[index[name]] = rotation
        return pose
    if len(rotations) != J:
        raise RigFormatError(path, None, f"{len(rotations)} rotations for a skeleton of {J} joints")
    return rotations


def _rotations(path, value) -> np.ndarray:
    if value is None:
        raise RigFormatError(path, None, "no 'rotations_deg' list")
    if not isinstance(value, list):
        raise RigFormatError(path, None, "'rotations_deg' must be a list of [rx, ry, rz]")
    for index, rotation in enumerate(value):
        if not (
            isinstance(rotation, list)
            and len(rotation) == 3
            and all(
                isinstance(a, int | float) and not isinstance(a, bool) and math.isfinite(a)
                for a in rotation
            )
        ):
            raise RigFormatError(
                path, None, f"rotation {index} is {rotation!r}, not three finite numbers"
            )
    return np.array(value, dtype=np.float64).reshape(-1, 3)


def write_pose(path: str | os.PathLike, skeleton: Skeleton, degrees: np.ndarray) -> None:
    """Write (J, 3) ``degrees`` atomically: an existing file survives a failed write."""
    degrees = np.asarray(degrees, dtype=np.float64)
    if degrees.shape != (skeleton.num_joints, 3):
        raise ValueError(f"pose must have shape ({skeleton.num_joints}, 3), got {degrees.shape}")
    document = {
        "format": POSE_FORMAT,
        "version": POSE_VERSION,
        "joint_names": list(skeleton.names),
        "rotations_deg": degrees.tolist(),
    }
    atomic_write_text(path, json.dumps(document, indent=1) + "\n")
