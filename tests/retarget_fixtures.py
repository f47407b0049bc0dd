"""glTF files for retargeting: a skinned character (Hips, Spine, Head, Hat) and a
Mixamo-style animation "without skin" (no mesh, no skin) whose joints are named
``mixamorig:Hips`` ... ``mixamorig:Tail``, with other rest rotations and offsets twice
as long."""

from __future__ import annotations

import math
from pathlib import Path

from tests.exporter_fixtures import _animation
from tests.gltf_reference import Builder, chain_document, strip_mesh

CHARACTER_JOINTS = ("Hips", "Spine", "Head", "Hat")
CLIP_JOINTS = ("mixamorig:Hips", "mixamorig:Spine", "mixamorig:Head", "mixamorig:Tail")
TIMES = [0.0, 0.5, 1.0]


def _quat(axis: tuple[float, float, float], degrees: float) -> list[float]:
    half = math.radians(degrees) / 2
    return [*(math.sin(half) * a for a in axis), math.cos(half)]


def character(path: Path) -> Path:
    """A 4-joint chain up +y (joint 1 turned at rest), a ribbon skinned to joints 0..2."""
    builder = Builder()
    chain_document(builder, joints=4)
    strip_mesh(builder)
    for k, name in enumerate(CHARACTER_JOINTS):
        builder.doc["nodes"][k + 1]["name"] = name
    builder.doc["nodes"][3]["rotation"] = _quat((1.0, 0.0, 0.0), 20.0)
    return builder.write(path, glb=path.suffix == ".glb")


def animation_only(path: Path) -> Path:
    """Nodes and one animation, no mesh: Hips (root) > Spine > Head, Hips > Tail. Rest
    rotations differ from the character's, offsets are twice as long; Hips moves and
    turns, Spine turns and scales, Head turns, Tail turns."""
    builder = Builder()
    builder.doc["nodes"] = [
        {"name": CLIP_JOINTS[0], "translation": [0.0, 2.0, 0.0], "children": [1, 3]},
        {
            "name": CLIP_JOINTS[1],
            "translation": [0.0, 2.0, 0.0],
            "rotation": _quat((0.0, 1.0, 0.0), 30.0),
            "scale": [1.0, 2.0, 1.0],
            "children": [2],
        },
        {"name": CLIP_JOINTS[2], "translation": [0.0, 2.0, 0.0], "rotation": _quat((1, 0, 0), -40)},
        {"name": CLIP_JOINTS[3], "translation": [0.0, -1.0, 0.0]},
    ]
    builder.doc["scenes"] = [{"nodes": [0]}]
    builder.doc["scene"] = 0
    z = (0.0, 0.0, 1.0)
    _animation(
        builder,
        "walk",
        [
            (0, "translation", TIMES, [[0.0, 2.0, 0.0], [1.0, 2.5, 0.0], [2.0, 2.0, 0.5]]),
            (0, "rotation", TIMES, [_quat(z, 0), _quat(z, 40), _quat((0, 1, 0), 60)]),
            (1, "rotation", TIMES, [_quat((0, 1, 0), 30), _quat(z, 50), _quat((1, 0, 0), 80)]),
            (1, "scale", TIMES, [[1.0, 2.0, 1.0], [1.5, 2.0, 1.0], [1.0, 3.0, 1.0]]),
            (2, "rotation", TIMES, [_quat((1, 0, 0), -40), _quat(z, 90), _quat(z, -30)]),
            (3, "rotation", TIMES, [_quat(z, 0), _quat(z, 70), _quat(z, 10)]),
        ],
    )
    return builder.write(path, glb=path.suffix == ".glb")
