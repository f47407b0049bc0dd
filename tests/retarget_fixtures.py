"""glTF files for retargeting: a skinned character (Hips, Spine, Head, Hat) and a
Mixamo-style animation "without skin" (no mesh, no skin) whose joints are named
``mixamorig:Hips`` ... ``mixamorig:Tail``, with other rest rotations and offsets twice
as long. And the retargeted pose a clip should give, joint by joint from the formula
(``reference``), with scipy's Rotation:

    q_t = r_t r_s^-1 q_s,  s_t = rs_t s_s / rs_s,  t_root = o_t + k (t_s - o_s)

k the ratio of the matched joints' rest bounding-box diagonals (target over source),
each measured in its root-most matched joint's parent's space."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from skeleton_core import Clip, Skeleton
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


def rest_world(skeleton: Skeleton) -> np.ndarray:
    """(J, 4, 4) rest world transforms, composed joint by joint as T R S."""
    world = [None] * skeleton.num_joints
    for j in skeleton.order:
        local = np.eye(4)
        local[:3, :3] = Rotation.from_quat(skeleton.rest_rotations[j]).as_matrix() @ np.diag(
            skeleton.rest_scales[j]
        )
        local[:3, 3] = skeleton.offsets[j]
        parent = skeleton.parents[j]
        world[j] = local if parent < 0 else world[parent] @ local
    return np.array(world)


def diagonal(points: np.ndarray) -> float:
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


def size_below(skeleton: Skeleton, joints: list[int], root: int) -> float:
    """The rest bounding-box diagonal of ``joints`` in the space of ``root``'s parent."""
    world = rest_world(skeleton)
    points = world[joints, :3, 3]
    parent = skeleton.parents[root]
    if parent >= 0:
        inverse = np.linalg.inv(world[parent])
        points = points @ inverse[:3, :3].T + inverse[:3, 3]
    return diagonal(points)


def reference(clip: Clip, source: Skeleton, target: Skeleton, pairs, t: float):
    """The target's (rotations, translations, scales) at ``t``, joint by joint."""
    pose = clip.sample(t)
    rotations = target.rest_rotations.copy()
    translations = target.offsets.copy()
    scales = target.rest_scales.copy()
    root = min((tj for _, tj in pairs), key=lambda j: target.depth[j])
    root_source = next(s for s, tj in pairs if tj == root)
    k = size_below(target, [tj for _, tj in pairs], root) / size_below(
        source, [s for s, _ in pairs], root_source
    )
    for s, tj in pairs:
        relative = Rotation.from_quat(source.rest_rotations[s]).inv() * Rotation.from_quat(
            pose.rotations[s]
        )
        rotations[tj] = (Rotation.from_quat(target.rest_rotations[tj]) * relative).as_quat()
        scales[tj] = target.rest_scales[tj] * pose.scales[s] / source.rest_scales[s]
        if tj == root:
            translations[tj] = target.offsets[tj] + k * (pose.translations[s] - source.offsets[s])
    return rotations, translations, scales


def assert_same_rotations(a: np.ndarray, b: np.ndarray) -> None:
    np.testing.assert_allclose(
        Rotation.from_quat(a).as_matrix(), Rotation.from_quat(b).as_matrix(), atol=1e-9
    )


def assert_pose_is(pose, expected) -> None:
    rotations, translations, scales = expected
    assert_same_rotations(pose.rotations, rotations)
    np.testing.assert_allclose(pose.translations, translations, atol=1e-9)
    np.testing.assert_allclose(pose.scales, scales, atol=1e-9)
