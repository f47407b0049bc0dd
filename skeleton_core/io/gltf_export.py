"""Rigs as skinned binary glTF 2.0 (.glb), laid out as the specification asks.

- Nodes 0..J-1 are the skeleton's nodes in index order, each with its local TRS: the
  rest TRS, or the pose's when one is given. Node J is the mesh node, with "mesh" and
  "skin" and no transform (a skinned mesh's own transform is ignored, spec 3.7.3). The
  one scene's roots are the skeleton root and the mesh node.
- The skin's joints are the ``is_joint`` nodes and the nodes carrying weight (a glTF
  rigid part's node, a binding node) in index order; any other node (an ancestor that
  only carries joints) is a plain node. Weight column j of a joint becomes
  its position in ``skin.joints``. ``skeleton`` is the root; the inverse bind matrices
  are the joints' own, column-major float MAT4.
- One primitive per mesh part, triangles with uint32 indices re-based to the part's
  vertex range: POSITION (with min and max; the rest points, or, given ``morph_weights``,
  the rest points morphed by them: the morph targets themselves are not written),
  NORMAL (those points', unit; +z where no face gives one), and JOINTS_n / WEIGHTS_n in
  as many sets of four as the part's most influenced vertex needs, largest weight
  first, padded with joint 0 and weight 0.
  Every non-zero weight is written (as float32, what the skinning kernels use).
- glTF requires each vertex's weights to sum to 1 (the Khronos validator's
  ACCESSOR_WEIGHTS_NON_NORMALIZED error, within 2e-7 per weight), so ``write_glb``
  normalises the rows as it writes them (the 6.837 rows drift from 1 by up to 4e-4);
  ``normalize_weights=False`` writes them exactly as the rig has them.
- Every accessor has its own buffer view, 4-byte aligned, in the GLB's one BIN chunk.
- A ``clip`` becomes the file's one animation, named as the clip: one sampler per track
  with the track's interpolation, its input the key times (float SCALAR, with the min
  and max the spec requires of animation inputs), its output the values (float VEC3 or
  VEC4; CUBICSPLINE keys as in-tangent, value, out-tangent triplets), and one channel
  per track targeting the track's joint, node j being joint j. Joints and paths the clip
  does not drive keep their node's TRS (the rest pose, or ``pose``) while it plays; a
  clip of no tracks writes no animation (glTF wants at least one channel).

Skinning the file as the spec says, ``sum_j w_j * G_joint_j * IBM_j * v``, gives
``rig.skin(pose, morph_weights=morph_weights)``.
"""

from __future__ import annotations

import json
import os
import struct
from collections.abc import Mapping

import numpy as np

from ..animation.clip import Clip
from ..model.mesh import MeshPart
from ..model.pose import Pose
from ..model.rig import Rig
from ..model.skeleton import Skeleton
from ..sparse import csr_parts
from .files import atomic_write_bytes

GLB_MAGIC = b"glTF"
GLB_VERSION = 2
JSON_CHUNK = b"JSON"
BIN_CHUNK = b"BIN\x00"

ARRAY_BUFFER = 34962  # bufferView.target of vertex attributes
ELEMENT_ARRAY_BUFFER = 34963  # ... and of indices
UNSIGNED_BYTE, UNSIGNED_SHORT, UNSIGNED_INT, FLOAT = 5121, 5123, 5125, 5126
COMPONENT_TYPES = {
    np.dtype("u1"): UNSIGNED_BYTE,
    np.dtype("<u2"): UNSIGNED_SHORT,
    np.dtype("<u4"): UNSIGNED_INT,
    np.dtype("<f4"): FLOAT,
}
ACCESSOR_TYPES = {1: "SCALAR", 3: "VEC3", 4: "VEC4", 16: "MAT4"}
POINTS, TRIANGLES = 0, 4
INFLUENCES_PER_SET = 4
MAX_UNSIGNED_BYTE_JOINTS = 256
MAX_UNSIGNED_SHORT_JOINTS = 65536


def write_glb(
    path: str | os.PathLike,
    rig: Rig,
    pose: Pose | np.ndarray | None = None,
    normalize_weights: bool = True,
    clip: Clip | None = None,
    morph_weights: Mapping[int, np.ndarray] | None = None,
) -> None:
    """Write ``rig`` as a skinned .glb, its nodes at ``pose`` (a Pose, (J, 3) Euler
    radians, or None for the rest pose), its weight rows normalised to sum to 1 as glTF
    requires (unless ``normalize_weights`` is False), and ``clip``, if given, as its one
    animation. ``morph_weights`` (as ``Rig.skin`` takes them) are applied to the
    vertices written.

    The write is atomic: a failure leaves an existing file at ``path`` untouched.
    ValueError if the rig cannot be expressed in glTF (weight on a non-joint node, no
    joints, more than 65,536 of them, a mesh part whose faces leave its vertex range) or
    the clip cannot (another skeleton's, two tracks of one joint's path, key times that
    float32 cannot tell apart).
    """
    if normalize_weights:
        rig = rig.normalized()
    atomic_write_bytes(path, glb_bytes(rig, pose, clip, morph_weights))


def glb_bytes(
    rig: Rig,
    pose: Pose | np.ndarray | None = None,
    clip: Clip | None = None,
    morph_weights: Mapping[int, np.ndarray] | None = None,
) -> bytes:
    """The .glb file ``write_glb`` writes, as bytes."""
    document, blob = gltf_document(rig, pose, clip, morph_weights)
    return pack_glb(document, blob)


def pack_glb(document: dict, blob: bytes) -> bytes:
    """A GLB container: the 12-byte header, the JSON chunk (padded with spaces), the BIN
    chunk (padded with zeros), each chunk a multiple of 4 bytes long."""
    text = json.dumps(document, separators=(",", ":"), ensure_ascii=False, allow_nan=False)
    json_chunk = _padded(text.encode("utf-8"), b" ")
    bin_chunk = _padded(blob, b"\x00")
    length = 12 + 8 + len(json_chunk) + (8 + len(bin_chunk) if bin_chunk else 0)
    parts = [
        struct.pack("<4sII", GLB_MAGIC, GLB_VERSION, length),
        struct.pack("<I4s", len(json_chunk), JSON_CHUNK),
        json_chunk,
    ]
    if bin_chunk:
        parts += [struct.pack("<I4s", len(bin_chunk), BIN_CHUNK), bin_chunk]
    return b"".join(parts)


def gltf_document(
    rig: Rig,
    pose: Pose | np.ndarray | None = None,
    clip: Clip | None = None,
    morph_weights: Mapping[int, np.ndarray] | None = None,
) -> tuple[dict, bytes]:
    """(glTF JSON document, binary buffer) of ``rig`` at ``pose``, its vertices morphed
    by ``morph_weights``, with ``clip`` as its animation."""
    skeleton = rig.skeleton
    translations, rotations, scales = _pose_trs(skeleton, pose)
    joints = _skin_joints(rig)
    buffer = _BufferBuilder()
    nodes = [
        _node(skeleton.names[j], skeleton.children[j], translations[j], rotations[j], scales[j])
        for j in range(skeleton.num_joints)
    ]
    mesh_node = len(nodes)
    name = rig.name or "skin"
    nodes.append({"name": name, "mesh": 0, "skin": 0})
    ibms = np.asarray(rig.inverse_bind_matrices)[joints]
    skin = {
        "name": name,
        "joints": joints.tolist(),
        "skeleton": skeleton.root,
        # glTF matrices are column-major: the transpose's rows, in order.
        "inverseBindMatrices": buffer.accessor(
            np.swapaxes(ibms, 1, 2).reshape(-1, 16).astype("<f4")
        ),
    }
    primitives = _primitives(rig, joints, morph_weights, buffer)
    document = {
        "asset": {"version": "2.0", "generator": "Rigscope"},
        "scene": 0,
        "scenes": [{"name": name, "nodes": [skeleton.root, mesh_node]}],
        "nodes": nodes,
        "meshes": [{"name": name, "primitives": primitives}],
        "skins": [skin],
    }
    if clip is not None:
        if clip.num_joints != skeleton.num_joints:
            raise ValueError(
                f"clip {clip.name!r} animates {clip.num_joints} joints, the skeleton has "
                f"{skeleton.num_joints}"
            )
        if clip.tracks:  # glTF animations need at least one channel: none at all instead
            document["animations"] = [_animation(clip, skeleton, buffer)]
    document["accessors"] = buffer.accessors
    document["bufferViews"] = buffer.views
    document["buffers"] = [{"byteLength": buffer.length}]
    return document, buffer.blob()


def _skin_joints(rig: Rig) -> np.ndarray:
    """The skin's joints (K,): the skeleton's joints and every node with weight, in
    skeleton order; ValueError when there are none or more than glTF indices hold."""
    joints = np.flatnonzero(rig.skeleton.is_joint | rig.weighted_joints)
    if len(joints) == 0:
        raise ValueError("the skeleton has no joints and no weights: nothing to skin")
    if len(joints) > MAX_UNSIGNED_SHORT_JOINTS:
        raise ValueError(
            f"{len(joints)} joints: glTF joint indices hold at most {MAX_UNSIGNED_SHORT_JOINTS}"
        )
    return joints


def _primitives(
    rig: Rig,
    joints: np.ndarray,
    morph_weights: Mapping[int, np.ndarray] | None,
    buffer: _BufferBuilder,
) -> list[dict]:
    """One glTF primitive a mesh part with vertices, its accessors added to ``buffer``;
    ``joints`` (K,): the skin's joints, as ``_skin_joints`` gives them."""
    joint_dtype = np.dtype("u1" if len(joints) <= MAX_UNSIGNED_BYTE_JOINTS else "<u2")
    # Weight column -> position in skin.joints; -1 for the non-joint nodes.
    skin_index = np.full(rig.skeleton.num_joints, -1, dtype=np.int64)
    skin_index[joints] = np.arange(len(joints))
    rest = rig.morphed_rest_points(morph_weights) if morph_weights else rig.rest_points
    points = np.asarray(rest, dtype="<f4")
    # A scratch buffer of our own: the shared default may be in use on another thread.
    scratch = np.empty((len(rig.mesh.faces), 3), dtype=np.float32)
    normals = rig.vertex_normals.compute(rest, face_normals=scratch)
    normals[~np.any(normals != 0, axis=1)] = (0.0, 0.0, 1.0)  # the spec wants unit normals
    influence_joints, influence_weights, counts = _influence_table(rig, skin_index, joint_dtype)
    primitives = []
    for part in rig.mesh.parts:
        start, stop = part.vertex_start, part.vertex_stop
        if stop == start:
            continue
        attributes = {
            "POSITION": buffer.accessor(points[start:stop], ARRAY_BUFFER, bounds=True),
            "NORMAL": buffer.accessor(normals[start:stop], ARRAY_BUFFER),
        }
        sets = max(1, -(-int(counts[start:stop].max()) // INFLUENCES_PER_SET))
        for s in range(sets):
            columns = slice(INFLUENCES_PER_SET * s, INFLUENCES_PER_SET * (s + 1))
            attributes[f"JOINTS_{s}"] = buffer.accessor(
                influence_joints[start:stop, columns], ARRAY_BUFFER
            )
            attributes[f"WEIGHTS_{s}"] = buffer.accessor(
                influence_weights[start:stop, columns], ARRAY_BUFFER
            )
        primitive: dict = {"attributes": attributes, "extras": {"name": part.name}}
        primitive.update(_faces(rig.mesh.faces, part, buffer))
        primitives.append(primitive)
    if not primitives:
        raise ValueError("the mesh has no vertices")
    return primitives


def _faces(faces: np.ndarray, part: MeshPart, buffer: _BufferBuilder) -> dict:
    """A part's "indices" and "mode": its (F, 3) ``faces`` as triangles, numbered from
    its first vertex, or, with none, its vertices as points."""
    start, stop = part.vertex_start, part.vertex_stop
    faces = faces[part.face_start : part.face_stop] - start
    if faces.size and (faces.min() < 0 or faces.max() >= stop - start):
        raise ValueError(
            f"mesh part {part.name!r}: its faces index vertices outside its own range "
            f"{start}..{stop - 1}"
        )
    if not len(faces):  # vertices on no face: keep them, as points
        return {"mode": POINTS}
    indices = buffer.accessor(faces.reshape(-1).astype("<u4"), ELEMENT_ARRAY_BUFFER)
    return {"indices": indices, "mode": TRIANGLES}


def _animation(clip: Clip, skeleton: Skeleton, buffer: _BufferBuilder) -> dict:
    """The glTF animation of ``clip``: a sampler and a channel per track, node j being
    joint j."""
    samplers, channels, targets = [], [], set()
    for track in clip.tracks:
        where = f"clip {clip.name!r}: {skeleton.names[track.joint]!r} {track.path}"
        if (track.joint, track.path) in targets:
            raise ValueError(f"{where}: two tracks (glTF allows one channel per target)")
        targets.add((track.joint, track.path))
        times = np.asarray(track.times, dtype="<f4")
        if np.any(np.diff(times) <= 0):
            raise ValueError(f"{where}: key times too close for float32 to keep them apart")
        values = np.array(track.values, dtype=np.float64)
        if track.path == "rotation":  # unit key rotations; CUBICSPLINE tangents as they are
            keys = values[:, 1] if values.ndim == 3 else values
            keys /= np.linalg.norm(keys, axis=-1, keepdims=True)
        values = values.reshape(-1, values.shape[-1]).astype("<f4")
        samplers.append(
            {
                "input": buffer.accessor(times, bounds=True),
                "interpolation": track.interpolation,
                "output": buffer.accessor(values),
            }
        )
        channels.append(
            {"sampler": len(samplers) - 1, "target": {"node": track.joint, "path": track.path}}
        )
    return {"name": clip.name, "samplers": samplers, "channels": channels}


def _pose_trs(
    skeleton: Skeleton, pose: Pose | np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each node's local (translations, rotations, scales) at ``pose``."""
    if pose is None:
        pose = skeleton.rest_pose()
    elif not isinstance(pose, Pose):
        pose = skeleton.pose_from_euler(pose)
    if pose.num_joints != skeleton.num_joints:
        raise ValueError(f"a {pose.num_joints}-joint pose for {skeleton.num_joints} joints")
    translations = skeleton.offsets if pose.translations is None else pose.translations
    scales = skeleton.rest_scales if pose.scales is None else pose.scales
    return translations, pose.rotations, scales


def _node(name: str, children, translation, rotation, scale) -> dict:
    """A node; TRS properties at their defaults are left out, as the spec allows."""
    node: dict = {"name": name}
    if children:
        node["children"] = [int(c) for c in children]
    if np.any(translation != 0):
        node["translation"] = [float(v) for v in translation]
    if np.any(rotation != (0.0, 0.0, 0.0, 1.0)):
        node["rotation"] = [float(v) for v in rotation]
    if np.any(scale != 1):
        node["scale"] = [float(v) for v in scale]
    return node


def _influence_table(
    rig: Rig, skin_index: np.ndarray, joint_dtype: np.dtype
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(N, 4 S) skin joint indices, (N, 4 S) float32 weights and (N,) influence counts:
    every vertex's non-zero weights, largest first, then zeros (joint 0, weight 0)."""
    indptr, columns, data, (num_vertices, _) = csr_parts(rig.weights)
    data = data.astype(np.float32)  # what the kernels skin with
    kept = data != 0  # a weight too small for float32 is zero there
    counts = np.diff(indptr)
    rows = np.repeat(np.arange(num_vertices), counts)[kept]
    columns, data = columns[kept], data[kept]
    stray = np.flatnonzero(skin_index[columns] < 0)
    if len(stray):
        k = stray[0]
        raise ValueError(
            f"vertex {rows[k]} has weight {data[k]} on {rig.skeleton.names[columns[k]]!r}, "
            "a node that is not a joint (is_joint False): a glTF skin cannot hold it"
        )
    order = np.lexsort((-data, rows))  # by vertex, largest weight first
    rows, columns, data = rows[order], columns[order], data[order]
    counts = np.bincount(rows, minlength=num_vertices)
    firsts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slots = np.arange(len(rows)) - firsts[rows]
    width = INFLUENCES_PER_SET * max(1, -(-int(counts.max(initial=0)) // INFLUENCES_PER_SET))
    joints = np.zeros((num_vertices, width), dtype=joint_dtype)
    weights = np.zeros((num_vertices, width), dtype="<f4")
    joints[rows, slots] = skin_index[columns]
    weights[rows, slots] = data
    return joints, weights, counts


def _padded(data: bytes, fill: bytes) -> bytes:
    return data + fill * (-len(data) % 4)


class _BufferBuilder:
    """One binary buffer of 4-byte-aligned buffer views, one per accessor."""

    def __init__(self) -> None:
        self._chunks: list[bytes] = []
        self.length = 0
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def accessor(self, array: np.ndarray, target: int | None = None, bounds: bool = False) -> int:
        """Add ``array`` ((count,) or (count, components)) as an accessor; its index."""
        array = np.ascontiguousarray(array)
        components = 1 if array.ndim == 1 else array.shape[1]
        data = array.tobytes()
        pad = -self.length % 4
        self._chunks.append(b"\x00" * pad + data)
        view: dict = {"buffer": 0, "byteOffset": self.length + pad, "byteLength": len(data)}
        if target is not None:
            view["target"] = target
        self.length += pad + len(data)
        self.views.append(view)
        spec: dict = {
            "bufferView": len(self.views) - 1,
            "componentType": COMPONENT_TYPES[array.dtype],
            "count": len(array),
            "type": ACCESSOR_TYPES[components],
        }
        if bounds:
            spec["min"] = [float(v) for v in np.atleast_1d(array.min(axis=0))]
            spec["max"] = [float(v) for v in np.atleast_1d(array.max(axis=0))]
        self.accessors.append(spec)
        return len(self.accessors) - 1

    def blob(self) -> bytes:
        return b"".join(self._chunks)
