"""Small rigs made by hand for the app's tests: glTF-like skeletons with non-joint
ancestors, and a .gltf file holding two skins."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from gltf_reference import Builder

from skeleton_core import Mesh, Rig, Skeleton

FLOAT, UNSIGNED_BYTE, UNSIGNED_SHORT = 5126, 5121, 5123

# -90 degrees about x, as a quaternion (x, y, z, w): a Z_UP node turns +z into +y.
Z_UP_ROTATION = (-np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5))


def carrier_rig(corrected: bool = True) -> Rig:
    """Z_UP (not a joint) > Armature (not a joint) > hip > knee, a two-bone strip of skin
    2 units tall, modelled z-up. Only hip and knee carry weights.

    ``corrected``: as the glTF samples have it, the inverse bind matrices are the joints'
    bind transforms without the Z_UP node, whose rotation then stands the skin up (+y)
    in the world. Otherwise the default inverse bind matrices leave the skin z-up, as
    a z-up file with no correcting node shows it.
    """
    skeleton = Skeleton(
        [[0, 0, 0], [0, 0, 0], [0, 0, 0.2], [0, 0, 1.0]],
        [-1, 0, 1, 2],
        ["Z_UP", "Armature", "hip", "knee"],
        rest_rotations=np.array([Z_UP_ROTATION, (0, 0, 0, 1), (0, 0, 0, 1), (0, 0, 0, 1)]),
        is_joint=[False, False, True, True],
    )
    heights = np.linspace(0.0, 2.0, 9)
    vertices = np.array([(x, 0.0, z) for z in heights for x in (-0.15, 0.15)])
    faces = []
    for row in range(len(heights) - 1):
        a, b, c, d = 2 * row, 2 * row + 1, 2 * row + 2, 2 * row + 3
        faces += [(a, b, d), (a, d, c)]
    knee = np.clip((vertices[:, 2] - 0.8) / 0.8, 0.0, 1.0)
    weights = np.zeros((len(vertices), 4))
    weights[:, 2], weights[:, 3] = 1.0 - knee, knee
    ibms = None
    if corrected:
        ibms = np.tile(np.eye(4), (4, 1, 1))
        ibms[2, 2, 3], ibms[3, 2, 3] = -0.2, -1.2  # hip at z 0.2, knee at 1.2, unturned
    return Rig(skeleton, Mesh(vertices, faces), weights, name="Carrier", inverse_bind_matrices=ibms)


def write_two_skin_gltf(path: Path) -> Path:
    """A .gltf with two skins under one Root node: "Left" (2 joints, 4 vertices) and
    "Right" (3 joints, 6 vertices, so the reader's default)."""
    builder = Builder()
    doc = builder.doc
    doc.update(
        scene=0,
        scenes=[{"nodes": [0]}],
        nodes=[
            {"name": "Root", "children": [1, 3, 5, 6]},
            {"name": "left_hip", "translation": [-1.0, 0.0, 0.0], "children": [2]},
            {"name": "left_knee", "translation": [0.0, 1.0, 0.0]},
            {"name": "right_hip", "translation": [1.0, 0.0, 0.0], "children": [4]},
            {"name": "right_knee", "translation": [0.0, 1.0, 0.0], "children": [7]},
            {"name": "left_skin", "mesh": 0, "skin": 0},
            {"name": "right_skin", "mesh": 1, "skin": 1},
            {"name": "right_foot", "translation": [0.0, 1.0, 0.0]},
        ],
        skins=[{"name": "Left", "joints": [1, 2]}, {"name": "Right", "joints": [3, 4, 7]}],
        meshes=[],
    )
    for skin, (x, rows) in enumerate(((-1.0, 2), (1.0, 3))):
        # A strip of quads, each row of two vertices bound wholly to one joint.
        ys = np.linspace(0.0, rows - 0.5, rows)
        positions = [(x + dx, y, 0.0) for y in ys for dx in (-0.2, 0.2)]
        indices = []
        for row in range(rows - 1):
            a = 2 * row
            indices += [a, a + 1, a + 3, a, a + 3, a + 2]
        joints = np.zeros((len(positions), 4))
        joints[:, 0] = np.repeat(np.arange(rows), 2)
        weights = np.zeros((len(positions), 4))
        weights[:, 0] = 1.0
        ibms = np.tile(np.eye(4), (rows, 1, 1))
        ibms[:, 3, :3] = [(-x, -float(j), 0.0) for j in range(rows)]  # column-major
        attributes = {
            "POSITION": builder.accessor(positions, FLOAT, "VEC3"),
            "JOINTS_0": builder.accessor(joints, UNSIGNED_BYTE, "VEC4"),
            "WEIGHTS_0": builder.accessor(weights, FLOAT, "VEC4"),
        }
        primitive = {
            "attributes": attributes,
            "indices": builder.accessor(indices, UNSIGNED_SHORT, "SCALAR"),
        }
        doc["meshes"].append({"primitives": [primitive]})
        doc["skins"][skin]["inverseBindMatrices"] = builder.accessor(ibms, FLOAT, "MAT4")
    return builder.write(path)
