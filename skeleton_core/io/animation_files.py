"""Animations of a rig's file, whatever its format: a suffix -> loader registry, as
``rig_files.RIG_LOADERS`` is for rigs. Each format module declares its entries."""

from __future__ import annotations

import os
from collections.abc import Callable

from ..animation.clip import Clip
from ..model.rig import Rig
from . import fbx_animation, gltf_animation, usd_animation
from .gltf_format import GLTF_SUFFIXES

AnimationLoader = Callable[[str | os.PathLike, Rig], list[Clip]]
# Suffix (lower case) -> loader. Any other path goes to the glTF loader, whose errors
# (a 6.837 rig has no glTF clips) are as they always were.
ANIMATION_LOADERS: dict[str, AnimationLoader] = {
    **dict.fromkeys(GLTF_SUFFIXES, gltf_animation.load_animations),
    **fbx_animation.ANIMATION_LOADERS,
    **usd_animation.ANIMATION_LOADERS,
}


def holds_animations(path: str | os.PathLike) -> bool:
    """Whether ``path``'s format can hold animations (by its suffix)."""
    return os.fspath(path).lower().endswith(tuple(ANIMATION_LOADERS))


def load_animations(path: str | os.PathLike, rig: Rig) -> list[Clip]:
    """Every animation of the file at ``path`` (glTF, FBX, USD) as a Clip of ``rig``, which
    must have been read from that file. Raises RigFormatError."""
    name = os.fspath(path).lower()
    loader = next(
        (f for s, f in ANIMATION_LOADERS.items() if name.endswith(s)),
        gltf_animation.load_animations,
    )
    return loader(path, rig)
