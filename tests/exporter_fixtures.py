"""Small glTF files shaped as real exporters write them, built with gltf_reference.Builder.

Each builder writes one file under the folder it is given and returns its path. Nothing
here imports skeleton_core: the files are made from the specification's terms (nodes,
TRS, skins, inverse bind matrices), so the tests can hold the readers to them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from gltf_reference import Builder
from scipy.spatial.transform import Rotation

FLOAT, UNSIGNED_SHORT, UNSIGNED_INT = 5126, 5123, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963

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


def _box(start: np.ndarray, end: np.ndarray, width: float, depth: float) -> np.ndarray:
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
        corners = _box(positions[parent], positions[child], *sizes[child])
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
