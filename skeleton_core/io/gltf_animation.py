"""glTF 2.0 animations as Clips of a rig read from the same file.

Channels on nodes the rig holds (its joints, its rigid parts' nodes and their
ancestors, which move them) become tracks; ``weights`` channels on the rig's mesh nodes
drive their morph targets (``MorphTrack``); channels on other nodes are ignored (nodes
of the reader's own, ``source_nodes`` -1, have none).
"""

from __future__ import annotations

import os

import numpy as np

from ..animation.clip import INTERPOLATIONS, WIDTHS, Clip, MorphTrack, Track
from ..model.rig import Rig
from .gltf_container import GltfDocument


def load_animations(path: str | os.PathLike, rig: Rig) -> list[Clip]:
    """Every animation of the .gltf or .glb at ``path`` as a Clip of ``rig``, which must
    have been read from that file. Raises RigFormatError naming the JSON location."""
    doc = GltfDocument(path)
    nodes = getattr(rig, "source_nodes", None)
    if nodes is None or len(nodes) != rig.num_joints:
        raise doc.error(None, "the rig was not read from a glTF file")
    # -1: a node of ours (a binding node, the scene root), which no channel addresses.
    joint_of_node = {node: joint for joint, node in enumerate(nodes) if node >= 0}
    skeleton = rig.skeleton
    rest = (skeleton.offsets, skeleton.rest_rotations, skeleton.rest_scales)
    clips = []
    for index, animation in enumerate(doc.items("animations")):
        where = f"animations[{index}]"
        name = doc.get(animation, "name", str, where, f"animation {index}")
        tracks, morph_tracks = _tracks(doc, animation, where, joint_of_node, rig.morph_targets)
        clips.append(Clip(name, rest, tracks, morph_tracks))
    return clips


def _tracks(
    doc: GltfDocument, animation: dict, where: str, joint_of_node: dict, morph_targets: tuple
) -> tuple[list[Track], list[MorphTrack]]:
    samplers = doc.get(animation, "samplers", list, where)
    channels = doc.get(animation, "channels", list, where)
    target_of_node = {targets.node: k for k, targets in enumerate(morph_targets)}
    tracks, morph_tracks, seen = [], [], set()
    for k, channel in enumerate(channels):
        at = f"{where}.channels[{k}]"
        if not isinstance(channel, dict):
            raise doc.error(at, "expected an object")
        target = doc.get(channel, "target", dict, at)
        path = doc.get(target, "path", str, f"{at}.target")
        node = doc.get(target, "node", int, f"{at}.target", None)
        morphs = path == "weights" and node in target_of_node
        if node is None or not (morphs or (node in joint_of_node and path in WIDTHS)):
            continue  # another node's
        if (node, path) in seen:
            raise doc.error(at, f"a second channel for node {node}'s {path}")
        seen.add((node, path))
        sampler_index = doc.get(channel, "sampler", int, at)
        if not 0 <= sampler_index < len(samplers) or not isinstance(samplers[sampler_index], dict):
            raise doc.error(f"{at}.sampler", f"{sampler_index} is not a sampler of the animation")
        if morphs:
            target = target_of_node[node]
            morph_tracks.append(
                _morph_track(
                    doc,
                    samplers[sampler_index],
                    f"{where}.samplers[{sampler_index}]",
                    target,
                    morph_targets[target].num_targets,
                )
            )
            continue
        tracks.append(
            _track(
                doc,
                samplers[sampler_index],
                f"{where}.samplers[{sampler_index}]",
                joint_of_node[node],
                path,
            )
        )
    return tracks, morph_tracks


def _times_and_interpolation(doc: GltfDocument, sampler: dict, where: str):
    interpolation = doc.get(sampler, "interpolation", str, where, "LINEAR")
    if interpolation not in INTERPOLATIONS:
        raise doc.error(f"{where}.interpolation", f"{interpolation!r} is not a glTF interpolation")
    times = doc.accessor(doc.index(sampler, "input", "accessors", where))
    if times.shape[1:] != (1,):
        raise doc.error(f"{where}.input", "key times must be SCALAR")
    times = times.ravel()
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
        raise doc.error(f"{where}.input", "key times must be finite and increase strictly")
    return times, interpolation


def _morph_track(
    doc: GltfDocument, sampler: dict, where: str, target: int, count: int
) -> MorphTrack:
    """A ``weights`` sampler: SCALAR outputs, ``count`` per key (times 3 for CUBICSPLINE)."""
    times, interpolation = _times_and_interpolation(doc, sampler, where)
    values = doc.accessor(doc.index(sampler, "output", "accessors", where))
    per_key = 3 if interpolation == "CUBICSPLINE" else 1
    if values.shape != (per_key * len(times) * count, 1):
        raise doc.error(
            f"{where}.output",
            f"morph weights of {count} targets with {len(times)} {interpolation} keys need "
            f"{per_key * len(times) * count} SCALAR, got {values.shape}",
        )
    if not np.all(np.isfinite(values)):
        raise doc.error(f"{where}.output", "values must be finite")
    shape = (len(times), 3, count) if per_key == 3 else (len(times), count)
    return MorphTrack(target, interpolation, times, values.reshape(shape))


def _track(doc: GltfDocument, sampler: dict, where: str, joint: int, path: str) -> Track:
    times, interpolation = _times_and_interpolation(doc, sampler, where)
    values = doc.accessor(doc.index(sampler, "output", "accessors", where))
    width = WIDTHS[path]
    per_key = 3 if interpolation == "CUBICSPLINE" else 1
    if values.ndim != 2 or values.shape != (per_key * len(times), width):
        raise doc.error(
            f"{where}.output",
            f"{path} with {len(times)} {interpolation} keys needs {per_key * len(times)} "
            f"VEC{width}, got {values.shape}",
        )
    if not np.all(np.isfinite(values)):
        raise doc.error(f"{where}.output", "values must be finite")
    if per_key == 3:
        values = values.reshape(len(times), 3, width)
    if path == "rotation":
        values = _unit_quaternions(doc, values, f"{where}.output")
    return Track(joint, path, interpolation, times, values)


def _unit_quaternions(doc: GltfDocument, values: np.ndarray, where: str) -> np.ndarray:
    """Key rotations renormalised (exporters write float32 or quantised ones); zero ones
    are refused. CUBICSPLINE tangents are left as they are."""
    keys = values[:, 1] if values.ndim == 3 else values
    norms = np.linalg.norm(keys, axis=-1, keepdims=True)
    if np.any(norms < 0.5):
        raise doc.error(where, "a key rotation is not a unit quaternion")
    if values.ndim == 3:
        values = values.copy()
        values[:, 1] = keys / norms
        return values
    return keys / norms
