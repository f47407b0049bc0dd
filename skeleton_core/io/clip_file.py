"""Clip files: JSON documents of the user's keys.

    {"format": "rigscope-clip", "version": 1, "name": "wave",
     "joint_names": ["...", ...], "times": [t0, t1, ...],
     "rotations": [[[x, y, z, w], ...per joint], ...per key],
     "translations": [[[x, y, z], ...], ...]}            (optional)

Keys map to joints by name when ``joint_names`` matches the skeleton's names as a set,
otherwise by index, as pose files do. Saves are atomic.
"""

from __future__ import annotations

import json
import os

import numpy as np

from ..animation.keys import KeyedClip
from ..errors import RigFormatError
from ..model.skeleton import Skeleton
from .files import atomic_write_text, read_json_object

CLIP_FORMAT = "rigscope-clip"
CLIP_VERSION = 1


def read_clip(path: str | os.PathLike, skeleton: Skeleton) -> KeyedClip:
    """The keys in ``path`` for ``skeleton``. Raises RigFormatError naming the file."""
    document = read_json_object(path, "clip")
    if document.get("format") != CLIP_FORMAT:
        raise RigFormatError(path, None, f"'format' must be {CLIP_FORMAT!r}")
    if document.get("version", CLIP_VERSION) != CLIP_VERSION:
        raise RigFormatError(
            path, None, f"clip version {document.get('version')!r} is not supported"
        )
    times = _numbers(path, document.get("times"), "times", ())
    name = document.get("name") if isinstance(document.get("name"), str) else "clip"
    if len(times) == 0:
        return KeyedClip.empty(name, skeleton.num_joints)
    rotations = _numbers(path, document.get("rotations"), "rotations", (len(times), None, 4))
    translations = document.get("translations")
    if translations is not None:
        translations = _numbers(
            path, translations, "translations", (len(times), rotations.shape[1], 3)
        )
    order = _joint_order(path, document.get("joint_names"), rotations.shape[1], skeleton)
    try:
        return KeyedClip(
            name,
            times,
            rotations[:, order],
            None if translations is None else translations[:, order],
        )
    except ValueError as error:
        raise RigFormatError(path, None, str(error)) from None


def write_clip(path: str | os.PathLike, skeleton: Skeleton, clip: KeyedClip) -> None:
    """Write ``clip`` atomically: an existing file survives a failed write."""
    if clip.rotations.shape[1] != skeleton.num_joints:
        raise ValueError(f"keys of {clip.rotations.shape[1]} joints for {skeleton.num_joints}")
    document = {
        "format": CLIP_FORMAT,
        "version": CLIP_VERSION,
        "name": clip.name,
        "joint_names": list(skeleton.names),
        "times": clip.times.tolist(),
        "rotations": clip.rotations.tolist(),
    }
    if clip.translations is not None:
        document["translations"] = clip.translations.tolist()
    atomic_write_text(path, json.dumps(document) + "\n")


def _numbers(path, value, key: str, shape: tuple) -> np.ndarray:
    """``value`` as a float64 array of ``shape`` (None: any size), every entry finite."""
    if value is None:
        raise RigFormatError(path, None, f"no {key!r} list")
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise RigFormatError(path, None, f"{key!r} must be a regular array of numbers") from None
    if key == "times":
        array = array.reshape(-1) if array.ndim == 1 else array
        ok = array.ndim == 1
    else:
        ok = array.ndim == len(shape) and all(
            want is None or have == want for have, want in zip(array.shape, shape, strict=True)
        )
    if not ok:
        raise RigFormatError(path, None, f"{key!r} has shape {array.shape}, expected {shape}")
    if not np.all(np.isfinite(array)) or _has_booleans(value):
        raise RigFormatError(path, None, f"{key!r} must hold finite numbers only")
    return array


def _has_booleans(value) -> bool:
    if isinstance(value, bool):
        return True
    return isinstance(value, list) and any(_has_booleans(v) for v in value)


def _joint_order(path, names, count: int, skeleton: Skeleton) -> np.ndarray:
    """Column j of the file -> which column is skeleton joint j: by name when the names
    match the skeleton's as a set, else by index (the counts must agree)."""
    if (
        isinstance(names, list)
        and len(names) == count
        and all(isinstance(n, str) for n in names)
        and len(set(names)) == count == skeleton.num_joints
        and set(names) == set(skeleton.names)
    ):
        column = {name: k for k, name in enumerate(names)}
        return np.array([column[name] for name in skeleton.names])
    if count != skeleton.num_joints:
        raise RigFormatError(
            path, None, f"keys of {count} joints for a skeleton of {skeleton.num_joints}"
        )
    return np.arange(count)


__all__ = ["CLIP_FORMAT", "read_clip", "write_clip"]
