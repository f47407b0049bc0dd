"""glTF 2.0 animations as Clips of a rig read from the same file.

Channels on nodes the rig holds (its joints and their non-joint ancestors, which move
them) become tracks; channels on other nodes are ignored. ``weights`` channels (morph
targets) are not applied yet: the rig bakes its default morph weights at load.
"""

from __future__ import annotations

import os

import numpy as np

from ..animation.clip import INTERPOLATIONS, WIDTHS, Clip, Track
from ..model.rig import Rig
from .gltf_container import GltfDocument


def load_animations(path: str | os.PathLike, rig: Rig) -> list[Clip]:
    """Every animation of the .gltf or .glb at ``path`` as a Clip of ``rig``, which must
    have been read from that file. Raises RigFormatError naming the JSON location."""
    doc = GltfDocument(path)
    nodes = getattr(rig, "source_nodes", None)
    if nodes is None or len(nodes) != rig.num_joints:
        raise doc.error(None, "the rig was not read from a glTF file")
    joint_of_node = {node: joint for joint, node in enumerate(nodes)}
    skeleton = rig.skeleton
    rest = (skeleton.offsets, skeleton.rest_rotations, skeleton.rest_scales)
    clips = []
    for index, animation in enumerate(doc.items("animations")):
        where = f"animations[{index}]"
        name = doc.get(animation, "name", str, where, f"animation {index}")
        tracks = _tracks(doc, animation, where, joint_of_node)
        clips.append(Clip(name, rest, tracks))
    return clips


def _tracks(doc: GltfDocument, animation: dict, where: str, joint_of_node: dict) -> list[Track]:
    samplers = doc.get(animation, "samplers", list, where)
    channels = doc.get(animation, "channels", list, where)
    tracks, seen = [], set()
    for k, channel in enumerate(channels):
        at = f"{where}.channels[{k}]"
        if not isinstance(channel, dict):
            raise doc.error(at, "expected an object")
        target = doc.get(channel, "target", dict, at)
        path = doc.get(target, "path", str, f"{at}.target")
        node = doc.get(target, "node", int, f"{at}.target", None)
        if node is None or node not in joint_of_node or path not in WIDTHS:
            continue  # another node's, or morph weights
        if (node, path) in seen:
            raise doc.error(at, f"a second channel for node {node}'s {path}")
        seen.add((node, path))
        sampler_index = doc.get(channel, "sampler", int, at)
        if not 0 <= sampler_index < len(samplers) or not isinstance(samplers[sampler_index], dict):
            raise doc.error(f"{at}.sampler", f"{sampler_index} is not a sampler of the animation")
        tracks.append(
            _track(
                doc,
                samplers[sampler_index],
                f"{where}.samplers[{sampler_index}]",
                joint_of_node[node],
                path,
            )
        )
    return tracks


def _track(doc: GltfDocument, sampler: dict, where: str, joint: int, path: str) -> Track:
    interpolation = doc.get(sampler, "interpolation", str, where, "LINEAR")
    if interpolation not in INTERPOLATIONS:
        raise doc.error(f"{where}.interpolation", f"{interpolation!r} is not a glTF interpolation")
    times = doc.accessor(doc.index(sampler, "input", "accessors", where))
    if times.shape[1:] != (1,):
        raise doc.error(f"{where}.input", "key times must be SCALAR")
    times = times.ravel()
    if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0):
        raise doc.error(f"{where}.input", "key times must be finite and increase strictly")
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
