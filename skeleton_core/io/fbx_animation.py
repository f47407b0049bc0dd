"""FBX animations: each anim stack as a Clip of a rig read from the same file.

- A stack is baked by ufbx (``bake_anim``): for every node it animates, keys of the
  node's local translation, rotation (quaternion) and scale, each key ufbx's own
  evaluation of the stack at that time (the file's keyframes, and ufbx's resampling of
  the curves it cannot represent linearly). ufbx means them to be interpolated
  linearly, so they become LINEAR tracks: the clip equals ufbx's evaluation at every
  key, and between keys interpolates linearly (slerp for rotations).
- The local TRS is the node's transform relative to its file parent, the convention of
  the rig's rest (``fbx_format``: a top node's local is its world, ufbx's root being an
  identity). Nodes the stack does not animate, and "scene", stay at rest.
- Times are seconds from the stack's start.
- A blend channel's baked DeformPercent becomes a LINEAR morph track of its mesh's
  morph targets (``fbx_format``): its one shape's weight is the channel's weight over
  the shape's target weight, as ufbx's effective weight is. A channel with in-between
  shapes (ufbx's weights are piecewise linear in the channel's, not one target's) keeps
  its default weights, as do the channels the stack does not animate.
- As in ``fbx_format``, ufbx runs in a child process (``fbx_process``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..animation.clip import Clip, MorphTrack, Track
from ..errors import RigFormatError
from ..model.rig import Rig
from .fbx_format import FBX_SUFFIXES, blend_channels
from .fbx_process import read_scene
from .files import UnreadableFile

# ufbx's key paths and their track path and width.
_PATHS = (
    ("translation_keys", "translation"),
    ("rotation_keys", "rotation"),
    ("scale_keys", "scale"),
)
# A constant-interpolation step becomes a ramp this long (seconds): the clip's key times
# must increase strictly, which ufbx's default (adjacent doubles) may not once shifted.
STEP_SECONDS = 1e-6


def load_fbx_animations(path: str | os.PathLike, rig: Rig) -> list[Clip]:
    """Every anim stack of the .fbx at ``path`` as a Clip of ``rig``, which must have
    been read from that file (see the module's notes). Raises RigFormatError."""
    path = Path(path)
    if not path.is_file():
        raise UnreadableFile(path, "a folder, not a file" if path.is_dir() else "no such file")
    nodes = getattr(rig, "source_nodes", None)
    if nodes is None or len(nodes) != rig.num_joints:
        raise RigFormatError(path, None, "the rig was not read from an FBX file")
    joint_of_node = {node: joint for joint, node in enumerate(nodes) if node >= 0}
    names, stacks = read_scene(path, _copy_stacks, joint_of_node)
    set_of_part = {targets.node: k for k, targets in enumerate(rig.morph_targets)}
    for node, joint in joint_of_node.items():
        if node >= len(names) or not rig.skeleton.names[joint].startswith(names[node]):
            raise RigFormatError(path, None, "the rig was not read from this FBX file")
    skeleton = rig.skeleton
    rest = (skeleton.offsets, skeleton.rest_rotations, skeleton.rest_scales)
    clips = []
    for name, begin, keys, channels in stacks:
        tracks = [
            Track(joint_of_node[node], track_path, "LINEAR", *_increasing(times - begin, values))
            for node, paths in keys
            for track_path, (times, values) in paths.items()
        ]
        morphs = [
            _morph_track(set_of_part[mesh], rig.morph_targets[set_of_part[mesh]], found, begin)
            for mesh, found in channels
            if mesh in set_of_part and found
        ]
        try:
            clips.append(Clip(name, rest, tracks, morphs))
        except ValueError as error:  # values the clip refuses (not finite, ...)
            raise RigFormatError(path, None, f"anim stack {name!r}: {error}") from None
    return clips


def _increasing(times: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The keys with strictly increasing times: of keys at one time, the last."""
    last = np.append(np.diff(times) > 0, True)
    return times[last], values[last]


def _morph_track(index: int, targets, channels: list, begin: float) -> MorphTrack:
    """Morph track ``index`` (of ``targets``) from its mesh's animated channels (column,
    target weight, (K,) times, (K,) weights): keyed at every channel's keys, a channel
    linear between its own (as the track is), the others at their defaults."""
    shifted = [
        (column, target, *_increasing(times - begin, values))
        for column, target, times, values in channels
    ]
    times = np.unique(np.concatenate([times for _, _, times, _ in shifted]))
    values = np.tile(targets.default_weights, (len(times), 1))
    for column, target, keys, weights in shifted:
        values[:, column] = np.interp(times, keys, weights) / target
    return MorphTrack(index, "LINEAR", times, values)


# One stack: its name, start (seconds), per animated node path -> (times, values), and
# per mesh (its index among the file's meshes) its animated channels (see _morph_track).
Stack = tuple[
    str,
    float,
    list[tuple[int, dict[str, tuple[np.ndarray, np.ndarray]]]],
    list[tuple[int, list[tuple[int, float, np.ndarray, np.ndarray]]]],
]


def _copy_stacks(scene, keep: list, joint_of_node: dict[int, int]) -> tuple[list[str], list[Stack]]:
    """Every node's name, and every stack's keys of the nodes in ``joint_of_node``."""
    import ufbx

    nodes = list(scene.nodes)
    keep.extend(nodes)
    names = [node.name or f"node {k}" for k, node in enumerate(nodes)]
    index = {node.typed_id: k for k, node in enumerate(nodes)}
    channels = _channel_columns(nodes, keep)
    stacks = list(scene.anim_stacks)
    keep.extend(stacks)
    out = []
    for stack in stacks:
        anim = stack.anim
        keep.append(anim)
        bake = ufbx.bake_anim(
            scene,
            anim,
            step_handling=ufbx.BakeStepHandling.CUSTOM_DURATION,
            step_custom_duration=STEP_SECONDS,
        )
        keep.append(bake)  # not freed: the child process ends instead (fbx_process)
        moved = _copy_bake(bake, keep, index, joint_of_node)
        weights = _copy_weights(bake, keep, channels)
        out.append((stack.name, stack.time_begin, moved, weights))
    return names, out


def _copy_bake(bake, keep: list, index: dict[int, int], joint_of_node: dict[int, int]) -> list:
    baked = list(bake.nodes)
    keep.extend(baked)
    out = []
    for node in baked:
        file_node = index.get(node.typed_id, -1)
        if file_node not in joint_of_node:
            continue  # a node the rig does not hold (a camera, a light, ...)
        paths = {}
        for attribute, track_path in _PATHS:
            keys = list(getattr(node, attribute))
            keep.extend(keys)
            values = [key.value for key in keys]
            keep.extend(values)
            times = np.array([key.time for key in keys], dtype=np.float64)
            paths[track_path] = (times, np.array(values, dtype=np.float64).reshape(len(keys), -1))
        out.append((file_node, paths))
    return out


def _channel_columns(nodes: list, keep: list) -> list[list[tuple[int, int, float | None]]]:
    """Per mesh (in the file's node order, as ``fbx_format`` numbers its parts): per
    blend channel, (its element id, its first morph target column, its one shape's
    target weight or None: in-betweens)."""
    out = []
    for node in nodes:
        mesh = node.mesh
        keep.append(mesh)
        if mesh is None:
            continue
        column, found = 0, []
        for channel in blend_channels(mesh, keep):
            keyframes = list(channel.keyframes)
            keep.extend(keyframes)
            target = keyframes[0].target_weight if len(keyframes) == 1 else None
            found.append((channel.element_id, column, target))
            column += len(keyframes)
        out.append(found)
    return out


def _copy_weights(bake, keep: list, channels: list) -> list:
    """Per mesh, its channels' baked weights: (column, target weight, (K,) times, (K,)
    weights, DeformPercent / 100)."""
    elements = list(bake.elements)
    keep.extend(elements)
    by_id = {element.element_id: element for element in elements}
    out = []
    for mesh, found in enumerate(channels):
        animated = []
        for element_id, column, target in found:
            element = by_id.get(element_id)
            if element is None or not target:
                continue  # not animated, or in-betweens (see the notes)
            props = list(element.props)
            keep.extend(props)
            for prop in props:
                if prop.name == "DeformPercent":
                    keys = list(prop.keys)
                    keep.extend(keys)
                    times = np.array([key.time for key in keys], dtype=np.float64)
                    values = [key.value for key in keys]
                    keep.extend(values)
                    weights = np.array([value.x for value in values], dtype=np.float64) / 100
                    animated.append((column, target, times, weights))
        out.append((mesh, animated))
    return out


# This module's entries of the animation loaders (``animation_files``), by suffix.
ANIMATION_LOADERS = dict.fromkeys(FBX_SUFFIXES, load_fbx_animations)
