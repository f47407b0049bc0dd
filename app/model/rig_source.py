"""Where a rig comes from: a file (or 6.837 base path) and, in a glTF file, its whole
scene (the default) or one of its skins.

No Qt here: the window asks the user which skin, the command line reads ``--skin``,
and both load through ``load``.
"""

from __future__ import annotations

import os

from skeleton_core import Rig, RigFormatError, load_rig
from skeleton_core.io import gltf_skins, is_gltf


def skins(path: str | os.PathLike) -> list:
    """What a .gltf / .glb file offers (``GltfSkin``: index, name, num_joints,
    num_vertices): first the whole scene (index None), then each skin; [] for a 6.837
    rig. Raises RigFormatError on a bad glTF file."""
    return list(gltf_skins(path)) if is_gltf(path) else []


def skin_label(skin) -> str:
    """What the skin chooser lists: "Armature — 19 joints, 370 vertices"."""
    name = skin.name or f"skin {skin.index}"
    return f"{name} — {skin.num_joints} joints, {skin.num_vertices} vertices"


def file_skins(found: list) -> list:
    """The file's own skins among ``found`` (the whole scene left out)."""
    return [skin for skin in found if skin.index is not None]


def asks_for_a_skin(found: list) -> bool:
    """Whether to offer a choice: the file's skins bind more than one skeleton (skins
    sharing joints, as three.js writes one per mesh, are one character)."""
    skins = file_skins(found)
    return len({s.index if s.skeleton is None else s.skeleton for s in skins}) > 1


def skin_labels(found: list) -> list[str]:
    """One label per skin, in order; a label shared by two skins gets its index too."""
    labels = [skin_label(skin) for skin in found]
    return [
        f"{label} [{skin.index}]" if labels.count(label) > 1 else label
        for label, skin in zip(labels, found, strict=True)
    ]


def default_skin(found: list) -> int:
    """Position in ``found`` of what the reader opens by default: the whole scene, else
    the skin with the most skinned vertices (the first of equals)."""
    for position, skin in enumerate(found):
        if skin.index is None:
            return position
    counts = [skin.num_vertices for skin in found]
    return counts.index(max(counts)) if counts else 0


def check_skin(path: str | os.PathLike, skin: int, found: list) -> None:
    """Raise RigFormatError unless ``skin`` is the index of one of ``found`` (a 6.837
    rig, like a glTF file of one skin, has the one skin 0)."""
    indices = [s.index for s in file_skins(found)] or [0]
    if skin not in indices:
        if len(indices) == 1:
            has = f"the file has 1 skin (index {indices[0]})"
        else:
            has = f"the file has {len(indices)} skins (indices {min(indices)}..{max(indices)})"
        raise RigFormatError(path, None, f"no skin {skin}: {has}")


def load(path: str | os.PathLike, skin: int | None = None) -> Rig:
    """The rig at ``path``: skin ``skin`` of a glTF file (None: the reader's default, the
    whole scene). Raises RigFormatError."""
    return load_rig(path, skin=skin)
