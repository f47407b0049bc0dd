"""A plain, slow glTF reading written from the specification, and a builder of small files.

Nothing here imports skeleton_core. The reader decodes accessors one element at a
time with ``struct`` and walks the node tree recursively; skinning is the spec's
``sum_j w_j * G_j * IBM_j * v`` for every vertex of every skinned primitive, in order.
"""

from __future__ import annotations

import base64
import itertools
import json
import math
import struct
import urllib.parse
from pathlib import Path

import numpy as np

FORMATS = {5120: "b", 5121: "B", 5122: "h", 5123: "H", 5125: "I", 5126: "f"}
SIZES = {5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4}
COMPONENTS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
DIVISORS = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0}
FLOAT, UBYTE, USHORT = 5126, 5121, 5123  # the componentType codes the small files use


def load(path: Path) -> tuple[dict, list[bytes]]:
    """(JSON document, buffers) of a .gltf with data URIs or external files, or a .glb."""
    data = Path(path).read_bytes()
    binary = None
    if data[:4] == b"glTF":
        json_length = struct.unpack_from("<I", data, 12)[0]
        document = json.loads(data[20 : 20 + json_length])
        rest = 20 + json_length
        if rest < len(data):
            bin_length = struct.unpack_from("<I", data, rest)[0]
            binary = data[rest + 8 : rest + 8 + bin_length]
    else:
        document = json.loads(data)
    buffers = []
    for spec in document.get("buffers", []):
        uri = spec.get("uri")
        if uri is None:
            buffers.append(binary)
        elif uri.startswith("data:"):
            buffers.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            buffers.append((Path(path).parent / urllib.parse.unquote(uri)).read_bytes())
    return document, buffers


def accessor(document: dict, buffers: list[bytes], index: int) -> list[list[float]]:
    """Accessor ``index`` element by element, normalised integers decoded, sparse applied."""
    spec = document["accessors"][index]
    kind, count = spec["componentType"], spec["count"]
    width = COMPONENTS[spec["type"]]
    values = [[0.0] * width for _ in range(count)]
    if "bufferView" in spec:
        view = document["bufferViews"][spec["bufferView"]]
        buffer = buffers[view["buffer"]]
        start = view.get("byteOffset", 0) + spec.get("byteOffset", 0)
        stride = view.get("byteStride", SIZES[kind] * width)
        for i in range(count):
            for c in range(width):
                offset = start + i * stride + c * SIZES[kind]
                values[i][c] = struct.unpack_from("<" + FORMATS[kind], buffer, offset)[0]
    if "sparse" in spec:
        sparse = spec["sparse"]
        indices = _packed(document, buffers, sparse["indices"], sparse["count"], 1)
        replacements = _packed(
            document, buffers, {**sparse["values"], "componentType": kind}, sparse["count"], width
        )
        for k, i in enumerate(indices):
            values[int(i[0])] = list(replacements[k])
    if spec.get("normalized"):
        values = [[max(c / DIVISORS[kind], -1.0) for c in row] for row in values]
    return values


def _packed(document, buffers, spec, count, width) -> list[list[float]]:
    view = document["bufferViews"][spec["bufferView"]]
    buffer = buffers[view["buffer"]]
    kind = spec["componentType"]
    start = view.get("byteOffset", 0) + spec.get("byteOffset", 0)
    fmt = "<" + FORMATS[kind] * width
    size = SIZES[kind] * width
    return [list(struct.unpack_from(fmt, buffer, start + i * size)) for i in range(count)]


def quaternion_matrix(q) -> np.ndarray:
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def local_matrix(node: dict, rotation_override: np.ndarray | None = None) -> np.ndarray:
    """The node's local matrix: ``matrix`` (column-major), else T R S. With
    ``rotation_override`` (3, 3), T R' S instead (a posed node)."""
    if "matrix" in node and rotation_override is None:
        return np.array(node["matrix"], dtype=float).reshape(4, 4).T
    if "matrix" in node:
        m = np.array(node["matrix"], dtype=float).reshape(4, 4).T
        t, scale = m[:3, 3], np.linalg.norm(m[:3, :3], axis=0)
    else:
        t = np.array(node.get("translation", [0, 0, 0]), dtype=float)
        scale = np.array(node.get("scale", [1, 1, 1]), dtype=float)
    rotation = (
        quaternion_matrix(node.get("rotation", [0, 0, 0, 1]))
        if rotation_override is None
        else rotation_override
    )
    out = np.eye(4)
    out[:3, :3] = rotation @ np.diag(scale)
    out[:3, 3] = t
    return out


def global_matrices(
    document: dict, rotations: dict[int, np.ndarray] | None = None, locals_: dict | None = None
) -> list:
    """G of every node, recursively from the roots; ``rotations`` overrides nodes' R,
    ``locals_`` their whole local matrix."""
    nodes = document["nodes"]
    rotations = rotations or {}
    locals_ = locals_ or {}
    parent = {c: i for i, n in enumerate(nodes) for c in n.get("children", [])}
    out: list = [None] * len(nodes)

    def visit(i: int, above: np.ndarray) -> None:
        local = locals_[i] if i in locals_ else local_matrix(nodes[i], rotations.get(i))
        out[i] = above @ local
        for child in nodes[i].get("children", []):
            visit(child, out[i])

    for i in range(len(nodes)):
        if i not in parent:
            visit(i, np.eye(4))
    return out


def skinned_positions(
    document: dict, buffers: list[bytes], skin: int, rotations=None, locals_=None, morph=None
) -> np.ndarray:
    """sum_j w_j G_j IBM_j v for every vertex of every primitive of the nodes using
    ``skin``, in node and primitive order; morph weights applied first: ``morph[node]``
    when given, else the node's default, else the mesh's."""
    spec = document["skins"][skin]
    joints = spec["joints"]
    if "inverseBindMatrices" in spec:
        flat = accessor(document, buffers, spec["inverseBindMatrices"])
        ibms = [np.array(m).reshape(4, 4).T for m in flat]
    else:
        ibms = [np.eye(4)] * len(joints)
    globals_ = global_matrices(document, rotations, locals_)
    matrices = [globals_[j] @ ibms[k] for k, j in enumerate(joints)]
    out = []
    for index, node in enumerate(document["nodes"]):
        if node.get("skin") != skin or "mesh" not in node:
            continue
        mesh = document["meshes"][node["mesh"]]
        for primitive in mesh["primitives"]:
            attributes = primitive["attributes"]
            positions = np.array(accessor(document, buffers, attributes["POSITION"]))
            targets = primitive.get("targets", [])
            default = node.get("weights", mesh.get("weights", [0.0] * len(targets)))
            weights_now = (morph or {}).get(index, default)
            for t, target in enumerate(targets):
                if "POSITION" in target:  # a target may move only normals
                    delta = np.array(accessor(document, buffers, target["POSITION"]))
                    positions += weights_now[t] * delta
            sets = 0
            while f"JOINTS_{sets}" in attributes:
                sets += 1
            joint_sets = [
                accessor(document, buffers, attributes[f"JOINTS_{s}"]) for s in range(sets)
            ]
            weight_sets = [
                accessor(document, buffers, attributes[f"WEIGHTS_{s}"]) for s in range(sets)
            ]
            for i, v in enumerate(positions):
                total = np.zeros(4)
                for s in range(sets):
                    for c in range(4):
                        w = weight_sets[s][i][c]
                        if w:
                            total += w * (matrices[int(joint_sets[s][i][c])] @ np.append(v, 1.0))
                out.append(total[:3])
    return np.array(out)


# --- building small files -----------------------------------------------------------


class Builder:
    """Assemble a glTF document and one binary buffer from numpy arrays."""

    def __init__(self) -> None:
        self.doc: dict = {"asset": {"version": "2.0"}, "buffers": [], "bufferViews": []}
        self.doc["accessors"] = []
        self.blob = bytearray()

    def view(self, data: bytes, stride: int | None = None, target: int | None = None) -> int:
        while len(self.blob) % 4:
            self.blob.append(0)
        spec = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if stride:
            spec["byteStride"] = stride
        if target:
            spec["target"] = target
        self.blob.extend(data)
        self.doc["bufferViews"].append(spec)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, array, kind: int, type_: str, normalized: bool = False, **extra) -> int:
        array = np.asarray(array)
        dtype = {5120: "<i1", 5121: "<u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}[kind]
        data = np.ascontiguousarray(array, dtype=dtype)
        spec = {
            "bufferView": self.view(data.tobytes()),
            "componentType": kind,
            "count": len(array),
            "type": type_,
            **extra,
        }
        if normalized:
            spec["normalized"] = True
        if type_ == "VEC3" and kind == 5126:
            spec["min"] = data.min(axis=0).tolist()
            spec["max"] = data.max(axis=0).tolist()
        self.doc["accessors"].append(spec)
        return len(self.doc["accessors"]) - 1

    def write(self, path: Path, glb: bool = False) -> Path:
        self.doc["buffers"] = [{"byteLength": len(self.blob)}]
        if glb:
            text = json.dumps(self.doc).encode()
            text += b" " * (-len(text) % 4)
            blob = bytes(self.blob) + b"\0" * (-len(self.blob) % 4)
            body = struct.pack("<II", len(text), 0x4E4F534A) + text
            body += struct.pack("<II", len(blob), 0x004E4942) + blob
            path.write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body)
        else:
            encoded = base64.b64encode(bytes(self.blob)).decode()
            self.doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + encoded
            path.write_text(json.dumps(self.doc))
        return path


def chain_document(builder: Builder, joints: int = 3, carrier: bool = False) -> dict:
    """Nodes for a chain of ``joints`` joints along +y (each 1 unit), a quarter turn of
    rest rotation on joint 1, optionally a non-joint node between joints 0 and 1."""
    turn = [0.0, 0.0, math.sin(math.pi / 8), math.cos(math.pi / 8)]
    nodes = [{"name": "mesh", "mesh": 0, "skin": 0}]
    chain = []
    for k in range(joints):
        node = {"name": f"j{k}", "translation": [0.0, 1.0 if k else 0.0, 0.0]}
        if k == 1:
            node["rotation"] = turn
        chain.append(len(nodes))
        nodes.append(node)
    if carrier:
        nodes.append({"name": "carrier", "translation": [0.5, 0.0, 0.0], "scale": [1, 2, 1]})
        carrier_index = len(nodes) - 1
        nodes[chain[0]]["children"] = [carrier_index]
        nodes[carrier_index]["children"] = [chain[1]]
        for a, b in itertools.pairwise(chain[1:]):
            nodes[a]["children"] = [b]
    else:
        for a, b in itertools.pairwise(chain):
            nodes[a]["children"] = [b]
    builder.doc["nodes"] = nodes
    builder.doc["scenes"] = [{"nodes": [0, chain[0]]}]
    builder.doc["scene"] = 0
    builder.doc["skins"] = [{"joints": chain}]
    return builder.doc


def strip_mesh(builder: Builder, **position_options) -> dict:
    """A 2-wide ribbon of 8 vertices up the y axis, weighted between joints 0..2."""
    y = np.repeat(np.arange(4.0), 2)
    positions = np.column_stack([np.tile([-0.5, 0.5], 4), y, np.zeros(8)])
    weights = np.zeros((8, 4))
    weights[:, 0] = np.clip(1 - y / 2, 0, 1)
    weights[:, 1] = 1 - weights[:, 0]
    joints = np.tile([0, 1, 2, 0], (8, 1))
    joints[y >= 2, :2] = [1, 2]
    weights[y >= 2, :2] = np.column_stack([1 - (y[y >= 2] - 2) / 2, (y[y >= 2] - 2) / 2])
    faces = np.array([[0, 1, 3], [0, 3, 2], [2, 3, 5], [2, 5, 4], [4, 5, 7], [4, 7, 6]])
    attributes = {
        "POSITION": builder.accessor(positions, FLOAT, "VEC3", **position_options),
        "JOINTS_0": builder.accessor(joints, UBYTE, "VEC4"),
        "WEIGHTS_0": builder.accessor(weights, FLOAT, "VEC4"),
    }
    indices = builder.accessor(faces.ravel(), USHORT, "SCALAR")
    builder.doc["meshes"] = [
        {"name": "ribbon", "primitives": [{"attributes": attributes, "indices": indices}]}
    ]
    return builder.doc


def write(tmp_path: Path, builder: Builder, name: str = "rig.gltf", glb: bool = False) -> Path:
    """``builder``'s file written as ``tmp_path / name`` (binary with ``glb``)."""
    return builder.write(tmp_path / name, glb=glb)


def morph_file(tmp_path, interpolation: str, second_primitive: bool = False):
    """The ribbon with two morph targets (default weights 0.25, 0) and a clip whose
    ``weights`` channel drives them, beside a rotation of joint 1."""
    builder = Builder()
    doc = chain_document(builder, joints=3)
    strip_mesh(builder)
    rng = np.random.default_rng(3)
    primitive = doc["meshes"][0]["primitives"][0]
    deltas = rng.normal(scale=0.2, size=(2, 8, 3))
    primitive["targets"] = [{"POSITION": builder.accessor(delta, 5126, "VEC3")} for delta in deltas]
    doc["meshes"][0]["weights"] = [0.25, 0.0]
    if second_primitive:  # a second primitive whose first target moves nothing
        other = json.loads(json.dumps(primitive))
        other["targets"] = [{}, {"POSITION": builder.accessor(deltas[0], 5126, "VEC3")}]
        doc["meshes"][0]["primitives"].append(other)
    times = np.array([0.0, 0.5, 1.5])
    per_key = 3 if interpolation == "CUBICSPLINE" else 1
    weights = rng.uniform(-0.5, 1.5, size=(len(times), per_key, 2))
    half_turn = [0.0, 0.0, math.sin(math.pi / 6), math.cos(math.pi / 6)]
    doc["animations"] = [
        {
            "name": "breathe",
            "samplers": [
                {
                    "input": builder.accessor(times, 5126, "SCALAR"),
                    "output": builder.accessor(weights.reshape(-1), 5126, "SCALAR"),
                    "interpolation": interpolation,
                },
                {
                    "input": builder.accessor([0.0, 1.5], 5126, "SCALAR"),
                    "output": builder.accessor([[0, 0, 0, 1.0], half_turn], 5126, "VEC4"),
                },
            ],
            "channels": [
                {"sampler": 0, "target": {"node": 0, "path": "weights"}},
                {"sampler": 1, "target": {"node": 2, "path": "rotation"}},
            ],
        }
    ]
    return write(tmp_path, builder), times, weights.astype(np.float32).astype(np.float64)


# --- the whole scene ----------------------------------------------------------------


class SceneReference:
    """Every mesh node of a file's scene as the spec places it, at rest or at time t of
    an animation: a skinned node by its own skin (sum_j w_j G_j IBM_j v, the node's own
    transform ignored, spec 3.7.3), any other by its node (G_node v); morph weights
    from the animation's ``weights`` channel, else the node's, else the mesh's. Nodes in
    index order, primitives in order. Accessors are decoded once."""

    def __init__(self, path: Path) -> None:
        self.document, self.buffers = load(path)
        self._decoded: dict[int, np.ndarray] = {}

    def values(self, index: int) -> np.ndarray:
        if index not in self._decoded:
            self._decoded[index] = np.array(accessor(self.document, self.buffers, index))
        return self._decoded[index]

    def mesh_nodes(self) -> list[int]:
        """The scene's mesh nodes: scene ``scene``, else 0, else every root (spec 3.5.1)."""
        document = self.document
        nodes = document["nodes"]
        if document.get("scenes"):
            roots = document["scenes"][document.get("scene", 0)].get("nodes", [])
        else:
            children = {c for n in nodes for c in n.get("children", [])}
            roots = [i for i in range(len(nodes)) if i not in children]
        found: list[int] = []

        def visit(i: int) -> None:
            found.append(i)
            for child in nodes[i].get("children", []):
                visit(child)

        for root in roots:
            visit(root)
        return sorted(i for i in found if "mesh" in nodes[i])

    def animation_state(self, animation: int, t: float) -> tuple[dict, dict]:
        """(node -> local matrix, node -> morph weights) at time t of ``animation``."""
        document = self.document
        spec = document["animations"][animation]
        trs: dict[int, dict] = {}
        morph: dict[int, np.ndarray] = {}
        for channel in spec["channels"]:
            node, path = channel["target"].get("node"), channel["target"]["path"]
            if node is None:
                continue
            sampler = spec["samplers"][channel["sampler"]]
            value = self._sample(sampler, path, t)
            if path == "weights":
                morph[node] = value
                continue
            local = trs.setdefault(
                node,
                {
                    key: document["nodes"][node].get(key, default)
                    for key, default in (
                        ("translation", [0, 0, 0]),
                        ("rotation", [0, 0, 0, 1]),
                        ("scale", [1, 1, 1]),
                    )
                },
            )
            local[path] = value
        return {node: local_matrix(values) for node, values in trs.items()}, morph

    def _sample(self, sampler: dict, path: str, t: float) -> np.ndarray:
        """The spec's interpolation (Appendix C) of one sampler at time t, clamped."""
        times = self.values(sampler["input"])[:, 0]
        output = self.values(sampler["output"]).reshape(-1)
        kind = sampler.get("interpolation", "LINEAR")
        per_key = 3 if kind == "CUBICSPLINE" else 1
        keys = output.reshape(len(times), per_key, -1)
        if path == "rotation" and kind != "CUBICSPLINE":  # unit quaternions, as the
            keys = keys / np.linalg.norm(keys, axis=-1, keepdims=True)  # spec says
        t = min(max(t, times[0]), times[-1])
        k = max(i for i in range(len(times)) if times[i] <= t)
        if kind == "STEP" or k == len(times) - 1:
            value = keys[k, per_key // 2]
        else:
            dt = times[k + 1] - times[k]
            s = (t - times[k]) / dt
            if kind == "CUBICSPLINE":
                p0, m0 = keys[k, 1], dt * keys[k, 2]
                p1, m1 = keys[k + 1, 1], dt * keys[k + 1, 0]
                value = (
                    (2 * s**3 - 3 * s**2 + 1) * p0
                    + (s**3 - 2 * s**2 + s) * m0
                    + (-2 * s**3 + 3 * s**2) * p1
                    + (s**3 - s**2) * m1
                )
            elif path == "rotation":
                value = _slerp(keys[k, 0], keys[k + 1, 0], s)
            else:
                value = (1 - s) * keys[k, 0] + s * keys[k + 1, 0]
        if path == "rotation":
            value = value / np.linalg.norm(value)
        return value

    def positions(self, animation: int | None = None, t: float = 0.0) -> np.ndarray:
        """(N, 3) world positions of every vertex of the scene's mesh nodes."""
        document = self.document
        locals_, morph = ({}, {}) if animation is None else self.animation_state(animation, t)
        globals_ = global_matrices(document, locals_=locals_)
        out = []
        for index in self.mesh_nodes():
            node = document["nodes"][index]
            mesh = document["meshes"][node["mesh"]]
            if "skin" in node:
                skin = document["skins"][node["skin"]]
                if "inverseBindMatrices" in skin:
                    flat = self.values(skin["inverseBindMatrices"])
                    ibms = [np.array(m).reshape(4, 4).T for m in flat]
                else:
                    ibms = [np.eye(4)] * len(skin["joints"])
                matrices = [globals_[j] @ ibms[k] for k, j in enumerate(skin["joints"])]
            for primitive in mesh["primitives"]:
                attributes = primitive["attributes"]
                points = self.values(attributes["POSITION"]).copy()
                targets = primitive.get("targets", [])
                default = node.get("weights", mesh.get("weights", [0.0] * len(targets)))
                weights_now = morph.get(index, default)
                for k, target in enumerate(targets):
                    if "POSITION" in target:
                        points += weights_now[k] * self.values(target["POSITION"])
                if "skin" not in node:
                    for v in points:
                        out.append((globals_[index] @ np.append(v, 1.0))[:3])
                    continue
                sets = 0
                while f"JOINTS_{sets}" in attributes:
                    sets += 1
                joints = [self.values(attributes[f"JOINTS_{s}"]) for s in range(sets)]
                weights = [self.values(attributes[f"WEIGHTS_{s}"]) for s in range(sets)]
                for i, v in enumerate(points):
                    total = np.zeros(4)
                    for s in range(sets):
                        for c in range(4):
                            if weights[s][i][c]:
                                matrix = matrices[int(joints[s][i][c])]
                                total += weights[s][i][c] * (matrix @ np.append(v, 1.0))
                    out.append(total[:3])
        return np.array(out)


def _slerp(a: np.ndarray, b: np.ndarray, s: float) -> np.ndarray:
    """Spherical interpolation of unit quaternions along the shorter arc."""
    dot = float(np.dot(a, b))
    if dot < 0:
        b, dot = -b, -dot
    angle = math.acos(min(dot, 1.0))
    if math.sin(angle) < 1e-9:  # the same rotation
        return a
    return (math.sin((1 - s) * angle) * a + math.sin(s * angle) * b) / math.sin(angle)


def hermite(times, keys, t):
    """Spec Appendix A, one value at a time: keys (K, 3, W) of (in, value, out)."""
    if t <= times[0]:
        return keys[0, 1]
    if t >= times[-1]:
        return keys[-1, 1]
    k = max(i for i in range(len(times)) if times[i] <= t)
    k = min(k, len(times) - 2)
    td = times[k + 1] - times[k]
    s = (t - times[k]) / td
    return (
        (2 * s**3 - 3 * s**2 + 1) * keys[k, 1]
        + td * (s**3 - 2 * s**2 + s) * keys[k, 2]
        + (-2 * s**3 + 3 * s**2) * keys[k + 1, 1]
        + td * (s**3 - s**2) * keys[k + 1, 0]
    )
