"""Animations of a rig's file, whatever its format: a suffix -> loader registry, as
``rig_files.RIG_LOADERS`` is for rigs. Each format module declares its entries."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..animation.clip import Clip
from ..errors import RigFormatError
from ..model.rig import Rig
from ..model.skeleton import Skeleton
from . import fbx_animation, fbx_format, gltf_animation, usd_animation, usd_format
from .gltf_container import GltfDocument
from .gltf_format import GLTF_SUFFIXES, is_gltf
from .gltf_nodes import read_nodes
from .rig_files import load_rig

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


@dataclass(frozen=True)
class _NodeSkeleton:
    """What the animation loaders read of a rig, for a file with no mesh: its skeleton
    and each joint's node (glTF, FBX: -1 for a root of ours) or (Skeleton prim, joint)
    paths (USD)."""

    skeleton: Skeleton
    source_nodes: tuple[int, ...] | None = None
    source_joints: tuple[tuple[str, str], ...] | None = None
    morph_targets: tuple = ()

    @property
    def num_joints(self) -> int:
        return self.skeleton.num_joints


def load_skeleton_and_clips(path: str | os.PathLike) -> tuple[Skeleton, list[Clip]]:
    """The skeleton of the file at ``path`` and its animations as Clips of it: any rig
    ``load_rig`` reads, or a file of a skeleton and animations with no mesh (a Mixamo
    animation "without skin"): glTF (every node a joint), FBX (``read_fbx_skeleton``)
    or USD (``read_usd_skeleton``). Raises RigFormatError (the rig reader's own, for a
    file that is neither)."""
    try:
        rig = load_rig(path)
    except RigFormatError:
        rig = _skeleton_only(path)
        if rig is None:
            raise
    return rig.skeleton, load_animations(path, rig)


def _skeleton_only(path: str | os.PathLike) -> _NodeSkeleton | None:
    """The skeleton of a file with no mesh, or None if it is not one such."""
    name = os.fspath(path).lower()
    if name.endswith(fbx_format.FBX_SUFFIXES):
        found = fbx_format.read_fbx_skeleton(path)
        return None if found is None else _NodeSkeleton(found[0], source_nodes=found[1])
    if name.endswith(usd_format.USD_SUFFIXES):
        found = usd_format.read_usd_skeleton(path)
        return None if found is None else _NodeSkeleton(found[0], source_joints=found[1])
    if is_gltf(path) and not _has_mesh_node(GltfDocument(path)):
        return _node_skeleton(GltfDocument(path))
    return None


def _has_mesh_node(doc: GltfDocument) -> bool:
    return any(isinstance(spec, dict) and "mesh" in spec for spec in doc.items("nodes"))


def _node_skeleton(doc: GltfDocument) -> _NodeSkeleton:
    """Every node of ``doc`` as a joint, under one root of ours when there are several."""
    nodes = read_nodes(doc)
    if not nodes:
        raise doc.error(None, "the file has no nodes: there is no skeleton")
    names = [
        spec.get("name") if isinstance(spec.get("name"), str) else f"node {k}"
        for k, spec in enumerate(doc.items("nodes"))
    ]
    parents = [node.parent for node in nodes]
    offsets = [node.translation for node in nodes]
    rotations = [node.rotation for node in nodes]
    scales = [node.scale for node in nodes]
    sources = list(range(len(nodes)))
    if parents.count(-1) > 1:
        parents = [len(nodes) if p == -1 else p for p in parents] + [-1]
        names.append("scene")
        offsets.append(np.zeros(3))
        rotations.append(np.array([0.0, 0.0, 0.0, 1.0]))
        scales.append(np.ones(3))
        sources.append(-1)
    is_joint = [s >= 0 for s in sources]
    skeleton = Skeleton(
        np.array(offsets),
        parents,
        names,
        rest_rotations=np.array(rotations),
        rest_scales=np.array(scales),
        is_joint=is_joint,
    )
    return _NodeSkeleton(skeleton, source_nodes=tuple(sources))
