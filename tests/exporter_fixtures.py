"""Small glTF files shaped as real exporters write them, built with gltf_reference.Builder.

Each builder writes one file under the folder it is given and returns its path. Nothing
here imports skeleton_core: the files are made from the specification's terms (nodes,
TRS, skins, inverse bind matrices), so the tests can hold the readers to them.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from gltf_reference import Builder
from scipy.spatial.transform import Rotation

FLOAT, UNSIGNED_BYTE, UNSIGNED_SHORT, UNSIGNED_INT = 5126, 5121, 5123, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963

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


# --- armatures
#
# Blender writes an armature as a node (often scaled: a Mixamo FBX imported at 0.01,
# the Fox at 0.025) over the joints, each joint's frame turned so that its +y runs
# along its bone towards its first child, and each child's translation in its
# parent's frame (so in the armature's units: centimetres for Mixamo). The skinned
# mesh node is a child of the armature node; its vertices are in world units and each
# inverse bind matrix is the inverse of its joint's world matrix at bind, armature
# scale included.


def _joint_frames(positions: np.ndarray, parents: list[int]) -> np.ndarray:
    """Blender-style bone frames (J, 3, 3): +y towards the joint's first child (a leaf
    keeps its parent's frame), the roll the least turn from the armature's own axes."""
    count = len(parents)
    frames = np.tile(np.eye(3), (count, 1, 1))
    children = [[c for c in range(count) if parents[c] == j] for j in range(count)]
    for joint in range(count):  # parents come first in every table below
        if not children[joint]:
            frames[joint] = frames[parents[joint]] if parents[joint] >= 0 else np.eye(3)
            continue
        direction = positions[children[joint][0]] - positions[joint]
        direction /= np.linalg.norm(direction)
        turn, _ = Rotation.align_vectors([direction], [[0.0, 1.0, 0.0]])
        frames[joint] = turn.as_matrix()
    return frames


def _bone_box(start: np.ndarray, end: np.ndarray, width: float, depth: float) -> np.ndarray:
    """The 8 corners of a box around the segment start -> end, reaching half its width
    past each end so that both joints lie inside it: (8, 3)."""
    axis = end - start
    length = np.linalg.norm(axis)
    axis /= length
    helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    side = np.cross(axis, helper)
    side /= np.linalg.norm(side)
    up = np.cross(side, axis)
    reach = 0.5 * min(width, depth)
    a, b = start - reach * axis, end + reach * axis
    corners = []
    for point in (a, b):
        for u, v in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            corners.append(point + 0.5 * width * u * side + 0.5 * depth * v * up)
    return np.array(corners)


# Outward-facing triangles of a _box: bottom square 0-3 at the start, top 4-7 at the end.
_BOX_FACES = np.array(
    [
        [0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7],
        [0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5],
        [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7],
    ]
)  # fmt: skip


def _orient_outward(corners: np.ndarray) -> np.ndarray:
    """_BOX_FACES, flipped if the box's frame is left-handed (so normals point out)."""
    centre = corners.mean(axis=0)
    a, b, c = corners[_BOX_FACES[0]]
    outward = np.dot(np.cross(b - a, c - a), a - centre) > 0
    return _BOX_FACES if outward else _BOX_FACES[:, ::-1]


def _armature_file(
    path: Path,
    names: list[str],
    parents: list[int],
    positions: np.ndarray,
    sizes: dict[int, tuple[float, float]],
    armature: dict,
) -> Path:
    """A skinned character: an ``armature`` node (its TRS) over joints at world
    ``positions`` (J, 3), metres, and a mesh of one box per bone, each ``sizes[joint]``
    (width, depth), weighted fully to the bone's parent joint."""
    rotation = Rotation.from_quat(armature.get("rotation", [0, 0, 0, 1])).as_matrix()
    scale = np.array(armature.get("scale", [1.0, 1.0, 1.0]))
    armature_world = np.eye(4)
    armature_world[:3, :3] = rotation @ np.diag(scale)
    armature_world[:3, 3] = armature.get("translation", [0.0, 0.0, 0.0])
    # The joints' positions in the armature's own units and axes.
    inverse = np.linalg.inv(armature_world)
    local_positions = positions @ inverse[:3, :3].T + inverse[:3, 3]
    frames = _joint_frames(local_positions, parents)

    nodes: list[dict] = [{"name": "Armature", **armature, "children": []}]
    joint_nodes = []
    for joint, name in enumerate(names):
        parent = parents[joint]
        above = frames[parent] if parent >= 0 else np.eye(3)
        origin = local_positions[parent] if parent >= 0 else np.zeros(3)
        node = {
            "name": name,
            "translation": (above.T @ (local_positions[joint] - origin)).tolist(),
            "rotation": Rotation.from_matrix(above.T @ frames[joint]).as_quat().tolist(),
        }
        joint_nodes.append(len(nodes))
        nodes.append(node)
        owner = nodes[joint_nodes[parent]] if parent >= 0 else nodes[0]
        owner.setdefault("children", []).append(joint_nodes[joint])

    # World bind matrices as the spec composes them, then their inverses (Blender's IBMs).
    worlds = []
    for joint in range(len(names)):
        local = np.eye(4)
        parent = parents[joint]
        above = frames[parent] if parent >= 0 else np.eye(3)
        local[:3, :3] = above.T @ frames[joint]
        origin = local_positions[parent] if parent >= 0 else np.zeros(3)
        local[:3, 3] = above.T @ (local_positions[joint] - origin)
        worlds.append((worlds[parent] if parent >= 0 else armature_world) @ local)
    ibms = np.array([np.linalg.inv(w).T.reshape(16) for w in worlds])

    points, faces, joints = [], [], []
    for child, parent in enumerate(parents):
        if parent < 0 or child not in sizes:
            continue
        corners = _bone_box(positions[parent], positions[child], *sizes[child])
        faces.append(_orient_outward(corners) + 8 * len(points))
        points.append(corners)
        joints.append(np.full(8, parent))
    points = np.vstack(points)
    faces = np.vstack(faces)
    joints = np.concatenate(joints)
    joint_sets = np.zeros((len(points), 4), dtype=np.uint16)
    joint_sets[:, 0] = joints
    weight_sets = np.zeros((len(points), 4), dtype=np.float32)
    weight_sets[:, 0] = 1.0

    builder = Builder()
    attributes = {
        "POSITION": builder.accessor(points, FLOAT, "VEC3"),
        "JOINTS_0": builder.accessor(joint_sets, UNSIGNED_SHORT, "VEC4"),
        "WEIGHTS_0": builder.accessor(weight_sets, FLOAT, "VEC4"),
    }
    indices = builder.accessor(faces.reshape(-1), UNSIGNED_INT, "SCALAR")
    builder.doc["meshes"] = [
        {"name": "Body", "primitives": [{"attributes": attributes, "indices": indices}]}
    ]
    nodes.append({"name": "Body", "mesh": 0, "skin": 0})
    nodes[0]["children"].append(len(nodes) - 1)
    builder.doc["nodes"] = nodes
    builder.doc["skins"] = [
        {
            "name": "Armature",
            "joints": joint_nodes,
            "inverseBindMatrices": builder.accessor(ibms, FLOAT, "MAT4"),
        }
    ]
    builder.doc["scenes"] = [{"name": "Scene", "nodes": [0]}]
    builder.doc["scene"] = 0
    return builder.write(path, glb=path.suffix == ".glb")


def _mirrored(side: list[tuple[str, str, tuple[float, float, float]]]):
    """The Left rows of a limb table and their Right mirror images (x negated)."""
    right = [
        (name.replace("Left", "Right"), parent.replace("Left", "Right"), (-x, y, z))
        for name, parent, (x, y, z) in side
    ]
    return side + right


# A Mixamo rig (y-up, facing +z, metres), as (name, parent, world position): twelve
# levels from the hips to the tip of an index finger.
_MIXAMO_SPINE = [
    ("Hips", "", (0.0, 1.00, 0.0)),
    ("Spine", "Hips", (0.0, 1.10, 0.01)),
    ("Spine1", "Spine", (0.0, 1.22, 0.01)),
    ("Spine2", "Spine1", (0.0, 1.35, 0.0)),
    ("Neck", "Spine2", (0.0, 1.50, 0.0)),
    ("Head", "Neck", (0.0, 1.58, 0.02)),
    ("HeadTop_End", "Head", (0.0, 1.78, 0.02)),
]
_MIXAMO_ARM = [
    ("LeftShoulder", "Spine2", (0.06, 1.45, 0.0)),
    ("LeftArm", "LeftShoulder", (0.17, 1.45, -0.01)),
    ("LeftForeArm", "LeftArm", (0.45, 1.45, -0.02)),
    ("LeftHand", "LeftForeArm", (0.71, 1.45, 0.0)),
    ("LeftHandIndex1", "LeftHand", (0.80, 1.45, 0.03)),
    ("LeftHandIndex2", "LeftHandIndex1", (0.84, 1.45, 0.03)),
    ("LeftHandIndex3", "LeftHandIndex2", (0.87, 1.45, 0.03)),
    ("LeftHandIndex4", "LeftHandIndex3", (0.895, 1.45, 0.03)),
    ("LeftHandThumb1", "LeftHand", (0.74, 1.43, 0.05)),
    ("LeftHandThumb2", "LeftHandThumb1", (0.77, 1.42, 0.07)),
    ("LeftHandThumb3", "LeftHandThumb2", (0.80, 1.41, 0.08)),
    ("LeftHandThumb4", "LeftHandThumb3", (0.82, 1.40, 0.09)),
]
_MIXAMO_LEG = [
    ("LeftUpLeg", "Hips", (0.09, 0.95, 0.0)),
    ("LeftLeg", "LeftUpLeg", (0.09, 0.52, 0.0)),
    ("LeftFoot", "LeftLeg", (0.09, 0.09, -0.02)),
    ("LeftToeBase", "LeftFoot", (0.09, 0.02, 0.12)),
    ("LeftToe_End", "LeftToeBase", (0.09, 0.02, 0.20)),
]
# Each bone's box (width, depth), metres, by the name of its child joint's role.
_MIXAMO_SIZES = {
    "Spine": (0.30, 0.20), "Spine1": (0.30, 0.20), "Spine2": (0.32, 0.20),
    "Neck": (0.24, 0.16), "Head": (0.10, 0.10), "HeadTop_End": (0.22, 0.22),
    "Shoulder": (0.10, 0.10), "Arm": (0.12, 0.12), "ForeArm": (0.11, 0.11),
    "Hand": (0.09, 0.09), "Index": (0.07, 0.04), "Thumb": (0.05, 0.05),
    "UpLeg": (0.12, 0.12), "Leg": (0.16, 0.16), "Foot": (0.12, 0.12),
    "ToeBase": (0.10, 0.08), "Toe_End": (0.09, 0.06),
}  # fmt: skip


def _size_of(name: str, sizes: dict[str, tuple[float, float]]) -> tuple[float, float]:
    role = name.removeprefix("Left").removeprefix("Right").rstrip("1234")
    return sizes[role if role in sizes else role.removeprefix("Hand")]


def mixamo_character(folder: Path, name: str = "mixamo.glb") -> Path:
    """A Mixamo character as Blender exports it: an ``Armature`` node turned +90 degrees
    about x and scaled 0.01 over 41 joints ``mixamorig:Hips`` ... in centimetres, twelve
    levels deep, and one skinned mesh (a box per bone) under the armature node."""
    table = _MIXAMO_SPINE + _mirrored(_MIXAMO_ARM) + _mirrored(_MIXAMO_LEG)
    names = [row[0] for row in table]
    parents = [names.index(parent) if parent else -1 for _, parent, _ in table]
    positions = np.array([row[2] for row in table])
    sizes = {j: _size_of(n, _MIXAMO_SIZES) for j, n in enumerate(names) if parents[j] >= 0}
    half = float(np.sqrt(0.5))
    armature = {"rotation": [half, 0.0, 0.0, half], "scale": [0.01, 0.01, 0.01]}
    prefixed = [f"mixamorig:{n}" for n in names]
    return _armature_file(folder / name, prefixed, parents, positions, sizes, armature)


# A four-legged animal, y-up as glTF says, facing +z and longer along z (1.6) than it is
# tall (0.7): (name, parent, world position) in metres.
_QUADRUPED = [
    ("root", "", (0.0, 0.45, 0.0)),
    ("hips", "root", (0.0, 0.46, -0.35)),
    ("tail1", "hips", (0.0, 0.48, -0.45)),
    ("tail2", "tail1", (0.0, 0.44, -0.68)),
    ("tail3", "tail2", (0.0, 0.38, -0.90)),
    ("spine", "root", (0.0, 0.47, 0.05)),
    ("chest", "spine", (0.0, 0.48, 0.30)),
    ("neck", "chest", (0.0, 0.56, 0.40)),
    ("head", "neck", (0.0, 0.63, 0.52)),
    ("nose", "head", (0.0, 0.58, 0.68)),
]
_QUADRUPED_LEGS = [
    ("b_thigh_left", "hips", (0.10, 0.42, -0.35)),
    ("b_shin_left", "b_thigh_left", (0.10, 0.22, -0.39)),
    ("b_paw_left", "b_shin_left", (0.10, 0.02, -0.36)),
    ("f_upper_left", "chest", (0.10, 0.42, 0.30)),
    ("f_lower_left", "f_upper_left", (0.10, 0.22, 0.31)),
    ("f_paw_left", "f_lower_left", (0.10, 0.02, 0.34)),
]
_QUADRUPED_SIZES = {
    "hips": (0.22, 0.24), "spine": (0.22, 0.24), "chest": (0.22, 0.26),
    "tail1": (0.08, 0.08), "tail2": (0.07, 0.07), "tail3": (0.05, 0.05),
    "neck": (0.12, 0.12), "head": (0.14, 0.14), "nose": (0.08, 0.08),
    "thigh": (0.08, 0.08), "shin": (0.06, 0.06), "paw": (0.06, 0.06),
    "upper": (0.08, 0.08), "lower": (0.06, 0.06),
}  # fmt: skip


def z_long_quadruped(folder: Path, name: str = "quadruped.glb") -> Path:
    """A y-up quadruped 1.6 long in z and 0.7 tall, four legs and a tail, under a root
    node scaled 0.025 as the Fox is (joints in its units, 40 to the metre)."""
    right = [
        (n.replace("_left", "_right"), p.replace("_left", "_right"), (-x, y, z))
        for n, p, (x, y, z) in _QUADRUPED_LEGS
    ]
    table = _QUADRUPED + _QUADRUPED_LEGS + right
    names = [row[0] for row in table]
    parents = [names.index(parent) if parent else -1 for _, parent, _ in table]
    positions = np.array([row[2] for row in table])
    role = {n: n.split("_")[1] if "_" in n else n for n in names}
    sizes = {j: _QUADRUPED_SIZES[role[n]] for j, n in enumerate(names) if parents[j] >= 0}
    armature = {"scale": [0.025, 0.025, 0.025]}
    return _armature_file(folder / name, names, parents, positions, sizes, armature)
