"""Small glTF files written the way real exporters write them (tests/gltf_reference's
Builder), each reproducing a case that real files show."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from gltf_reference import Builder
from scipy.spatial.transform import Rotation

FLOAT, UNSIGNED_BYTE, UNSIGNED_SHORT = 5126, 5121, 5123

# --- scenes


def _trs(translation=(0, 0, 0), rotation=(0, 0, 0, 1), scale=(1, 1, 1)) -> np.ndarray:
    """The 4x4 matrix T R S of a node (rotation a quaternion x, y, z, w)."""
    out = np.eye(4)
    out[:3, :3] = Rotation.from_quat(rotation).as_matrix() @ np.diag(scale)
    out[:3, 3] = translation
    return out


def _turn(axis: str, degrees: float) -> list[float]:
    return Rotation.from_euler(axis, degrees, degrees=True).as_quat().tolist()


def _column(x: float, height: float = 2.0, rings: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """A square tube from y = 0 to ``height`` at x: (4 rings, 3) points and triangles."""
    ys = np.linspace(0.0, height, rings)
    square = np.array([[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]])
    points = np.array([[x + a, y, b] for y in ys for a, b in square])
    faces = []
    for r in range(rings - 1):
        for k in range(4):
            a, b = 4 * r + k, 4 * r + (k + 1) % 4
            faces += [[a, b, b + 4], [a, b + 4, a + 4]]
    return points, np.array(faces)


def _box(size: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """A cube of side ``size`` about the origin: (8, 3) points, (12, 3) triangles."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    faces = [
        [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
        [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],
    ]  # fmt: skip
    return corners * size / 2, np.array(faces)


def _chain_weights(points_y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joints 0..2 along y = 0, 1, 2: each vertex between two, weighted by distance."""
    position = np.clip(points_y, 0.0, 1.999)
    lower = np.floor(position).astype(int)
    upper_weight = position - lower
    joints = np.zeros((len(points_y), 4), np.uint8)
    weights = np.zeros((len(points_y), 4), np.float32)
    joints[:, 0], joints[:, 1] = lower, lower + 1
    weights[:, 0], weights[:, 1] = 1 - upper_weight, upper_weight
    return joints, weights


def _mesh(builder: Builder, name: str, points, faces, skin=None, targets=(), weights=None):
    """A one-primitive mesh: its index. ``skin``: (joints, weights) per vertex."""
    attributes = {"POSITION": builder.accessor(points, FLOAT, "VEC3")}
    if skin is not None:
        attributes["JOINTS_0"] = builder.accessor(skin[0], UNSIGNED_BYTE, "VEC4")
        attributes["WEIGHTS_0"] = builder.accessor(skin[1], FLOAT, "VEC4")
    primitive = {
        "attributes": attributes,
        "indices": builder.accessor(np.asarray(faces).ravel(), UNSIGNED_SHORT, "SCALAR"),
    }
    if targets:
        primitive["targets"] = [
            {"POSITION": builder.accessor(delta, FLOAT, "VEC3")} for delta in targets
        ]
    mesh = {"name": name, "primitives": [primitive]}
    if weights is not None:
        mesh["weights"] = list(weights)
    builder.doc.setdefault("meshes", []).append(mesh)
    return len(builder.doc["meshes"]) - 1


def _armature(builder: Builder) -> list[int]:
    """Nodes Armature (scaled 0.5) -> j0 -> j1 (turned) -> j2 at 0, 1, 2 along y of the
    armature's space: [armature, j0, j1, j2]."""
    builder.doc["nodes"] = [
        {"name": "Armature", "scale": [0.5, 0.5, 0.5], "children": [1]},
        {"name": "j0", "children": [2]},
        {"name": "j1", "translation": [0, 1, 0], "rotation": _turn("z", 20), "children": [3]},
        {"name": "j2", "translation": [0, 1, 0], "rotation": _turn("z", -20)},
    ]
    return [0, 1, 2, 3]


def _world(builder: Builder) -> list[np.ndarray]:
    """Rest world matrix of every node so far (parents before children)."""
    nodes = builder.doc["nodes"]
    parent = {c: i for i, n in enumerate(nodes) for c in n.get("children", [])}
    out: list = [None] * len(nodes)

    def world(i: int) -> np.ndarray:
        if out[i] is None:
            node = nodes[i]
            local = _trs(
                node.get("translation", (0, 0, 0)),
                node.get("rotation", (0, 0, 0, 1)),
                node.get("scale", (1, 1, 1)),
            )
            out[i] = (world(parent[i]) if i in parent else np.eye(4)) @ local
        return out[i]

    return [world(i) for i in range(len(nodes))]


def _node(builder: Builder, spec: dict, parent: int | None = None) -> int:
    builder.doc["nodes"].append(spec)
    index = len(builder.doc["nodes"]) - 1
    if parent is not None:
        builder.doc["nodes"][parent].setdefault("children", []).append(index)
    return index


def _animation(builder: Builder, name: str, channels: list[tuple[int, str, list, list]]):
    """One animation; channels (node, path, times, values) sampled LINEAR."""
    samplers, out = [], []
    for k, (node, path, times, values) in enumerate(channels):
        values = np.asarray(values, dtype=np.float64)
        type_ = "SCALAR" if path == "weights" else f"VEC{values.shape[-1]}"
        flat = values.reshape(-1) if path == "weights" else values
        samplers.append(
            {
                "input": builder.accessor(
                    np.asarray(times), FLOAT, "SCALAR", min=[min(times)], max=[max(times)]
                ),
                "output": builder.accessor(flat, FLOAT, type_),
                "interpolation": "LINEAR",
            }
        )
        out.append({"sampler": k, "target": {"node": node, "path": path}})
    builder.doc.setdefault("animations", []).append(
        {"name": name, "samplers": samplers, "channels": out}
    )


def _skinned_column_meshes(builder: Builder, chain: list[int], count: int, per_joint: bool):
    """``count`` skinned column meshes over the chain's joints, each with its own skin,
    as three.js writes them: IBM_sj = boneInverse_j @ bindMatrix_s, the mesh's points in
    its own space (bindMatrix_s v at bind). ``per_joint``: the last skin's bind matrix
    differs per joint (an exporter baking something into each), no common offset."""
    world = _world(builder)
    bone_inverses = [np.linalg.inv(world[j]) for j in chain]
    for s in range(count):
        bind = _trs((0.3 * s, 0.1 * s, -0.2 * s), _turn("y", 25 * s), (1 + 0.25 * s,) * 3)
        # In the armature's space (scaled 0.5), the column's world points.
        points, faces = _column(0.6 * s - 0.6)
        points = points * 0.5
        local = (np.linalg.inv(bind) @ np.c_[points, np.ones(len(points))].T).T[:, :3]
        joints, weights = _chain_weights(points[:, 1] / 0.5)
        binds = [bind] * len(chain)
        if per_joint and s == count - 1:
            binds = [bind @ _trs((0.05 * k, 0, 0.02 * k), _turn("x", 7 * k)) for k in range(3)]
        ibms = np.array([b_inv @ b for b_inv, b in zip(bone_inverses, binds, strict=True)])
        skins = builder.doc.setdefault("skins", [])
        skins.append(
            {
                "name": f"skin{s}",
                "joints": chain,
                "skeleton": chain[0],
                "inverseBindMatrices": builder.accessor(
                    ibms.transpose(0, 2, 1).reshape(-1, 16), FLOAT, "MAT4"
                ),
            }
        )
        mesh = _mesh(builder, f"Column{s}", local, faces, skin=(joints, weights))
        # three.js writes the mesh node's own transform too; the spec ignores it.
        _node(
            builder,
            {"name": f"Column{s}", "mesh": mesh, "skin": len(skins) - 1, "translation": [5, 0, 0]},
        )


def threejs_skins(path: Path, count: int = 3, per_joint: bool = False) -> Path:
    """One skin per mesh over the same joints (three.js' GLTFExporter, BrainStem), each
    with its own inverse bind matrices, and a clip bending j1 and moving j0.
    ``per_joint``: one skin's matrices differ from the others' joint by joint (the
    binding-node path)."""
    builder = Builder()
    chain = _armature(builder)[1:]
    _skinned_column_meshes(builder, chain, count, per_joint)
    roots = [0] + [n for n in range(len(builder.doc["nodes"])) if n > 3]
    builder.doc["scenes"] = [{"nodes": roots}]
    builder.doc["scene"] = 0
    _animation(
        builder,
        "Bend",
        [
            (2, "rotation", [0.0, 0.5, 1.0], [_turn("z", 20), _turn("z", 80), _turn("x", 40)]),
            (1, "translation", [0.0, 1.0], [[0, 0, 0], [0.3, 0.2, 0]]),
        ],
    )
    return builder.write(path, glb=path.suffix == ".glb")


def rigid_parts(path: Path) -> Path:
    """A robot as RobotExpressive is made: one skinned column, rigid parts as children
    of joint nodes (a head with morph targets under j2, a shoulder under j1, a part
    under the armature), a static pedestal beside the armature (another root), and a
    mesh node left out of the scene. Two clips: one turns j2 (the head follows) and
    animates the head's morph weights; one moves the pedestal."""
    builder = Builder()
    _armature(builder)
    chain = [1, 2, 3]
    _skinned_column_meshes(builder, chain, 1, False)
    column = len(builder.doc["nodes"]) - 1
    points, faces = _box(0.4)
    smile = np.zeros_like(points)
    smile[:, 1] = 0.3 * points[:, 0]  # a shear
    grow = 0.5 * points  # swells by half
    head_mesh = _mesh(builder, "Head", points, faces, targets=[smile, grow], weights=[0.25, 0.0])
    head = _node(
        builder,
        {"name": "Head", "mesh": head_mesh, "translation": [0, 0.4, 0.1], "scale": [1, 1.2, 0.8]},
        parent=3,
    )
    shoulder_mesh = _mesh(builder, "Shoulder", *_box(0.3))
    _node(
        builder,
        {"name": "Shoulder", "mesh": shoulder_mesh, "rotation": _turn("y", 30),
         "translation": [0.5, 0.2, 0]},
        parent=2,
    )  # fmt: skip
    _node(builder, {"name": "Belt", "mesh": _mesh(builder, "Belt", *_box(0.6))}, parent=0)
    pedestal = _node(
        builder,
        {"name": "Pedestal", "mesh": _mesh(builder, "Pedestal", *_box(1.0)),
         "translation": [0, -0.6, 0], "scale": [1.5, 0.2, 1.5]},
    )  # fmt: skip
    _node(builder, {"name": "Hidden", "mesh": _mesh(builder, "Hidden", *_box(5.0))})
    builder.doc["scenes"] = [{"nodes": [0, column, pedestal]}]
    builder.doc["scene"] = 0
    _animation(
        builder,
        "Nod",
        [
            (3, "rotation", [0.0, 0.5, 1.0], [_turn("z", -20), _turn("x", 60), _turn("z", 45)]),
            (head, "weights", [0.0, 1.0], [[0.25, 0.0], [0.0, 1.0]]),
        ],
    )
    _animation(
        builder,
        "Slide",
        [(pedestal, "translation", [0.0, 2.0], [[0, -0.6, 0], [1, -0.6, math.pi / 4]])],
    )
    return builder.write(path, glb=path.suffix == ".glb")
