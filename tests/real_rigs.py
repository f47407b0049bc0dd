"""The real rigs, read once per test run: ``cached_rig(path)`` is ``load_rig(path)``
remembered by path. Tests must not change what it returns (copy before editing)."""

from __future__ import annotations

import functools

from skeleton_core import Rig, load_rig


@functools.cache
def cached_rig(path: str) -> Rig:
    return load_rig(path)
