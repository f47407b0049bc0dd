"""A USD rig's SkelAnimations as Clips: one Clip per SkelAnimation prim bound to a
Skeleton of the rig (``skel:animationSource``), named after the prim.

Each joint the animation names gets translation, rotation and scale tracks keyed at
the animation's time samples (``UsdSkelAnimQuery.GetJointTransformTimeSamples``), in
seconds (time codes / ``timeCodesPerSecond``). USD interpolates translations and
scales linearly and rotations by slerp between samples, as a LINEAR Clip does; a stage
whose interpolation is "held" gives STEP tracks. Joints it does not name stay at rest.
Blend shape weights (``blendShapeWeights``, by the animation's ``blendShapes`` names)
become morph tracks of the rig's meshes that name those shapes; a shape the animation
does not name keeps weight 0.

A rigid mesh's node (``usd_format``: a mesh under a SkelRoot that no Skeleton skins)
whose local-to-world transform has time samples (its own xformOps' or an ancestor's)
gets tracks keyed at their union, that transform relative to its parent node's rest;
they join every clip (the stage has one timeline). USD interpolates each xformOp
(Euler angles too) between samples; the tracks slerp: equal at the samples.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..animation.clip import Clip, MorphTrack, Track
from ..errors import RigFormatError
from ..model.rig import Rig
from .usd_format import USD_SUFFIXES, _columns, _import_pxr, _open_stage, _trs


def read_usd_animations(path: str | os.PathLike, rig: Rig) -> list[Clip]:
    """Every SkelAnimation bound to a Skeleton of ``rig`` (read from ``path`` by
    ``read_usd``) as a Clip of ``rig``. Raises RigFormatError naming the file."""
    sources = rig.source_joints
    if sources is None or len(sources) != rig.num_joints:
        raise RigFormatError(path, None, "the rig was not read from a USD file")
    pxr = _import_pxr(path)
    stage = _open_stage(pxr, path)
    column = {source: k for k, source in enumerate(sources) if source[1]}
    seconds = stage.GetTimeCodesPerSecond() or 24.0
    held = stage.GetInterpolationType() == pxr.Usd.InterpolationTypeHeld
    interpolation = "STEP" if held else "LINEAR"
    cache, by_animation, animations = pxr.UsdSkel.Cache(), {}, {}
    for skel_path in dict.fromkeys(skel for skel, joint in sources if joint):
        skeleton = pxr.UsdSkel.Skeleton(stage.GetPrimAtPath(skel_path))
        if not skeleton:
            raise RigFormatError(path, None, f"{skel_path} is not a Skeleton of this file")
        animation = cache.GetSkelQuery(skeleton).GetAnimQuery()
        if not animation:
            continue
        name = str(animation.GetPrim().GetPath())
        animations[skel_path] = animation
        tracks = by_animation.setdefault(name, [])
        for joint, paths in _samples(path, animation, seconds).items():
            if (skel_path, joint) in column:
                times, values = paths
                for key, value in zip(("translation", "rotation", "scale"), values, strict=True):
                    tracks.append(Track(column[skel_path, joint], key, interpolation, times, value))
    morphs: dict[str, list[MorphTrack]] = {}
    for animation, track in _morph_tracks(pxr, stage, rig, animations, seconds, interpolation):
        morphs.setdefault(str(animation.GetPrim().GetPath()), []).append(track)
    skeleton = rig.skeleton
    rest = (skeleton.offsets, skeleton.rest_rotations, skeleton.rest_scales)
    rigid = _rigid_tracks(pxr, path, stage, rig, seconds, interpolation) if by_animation else []
    return [
        Clip(Path(name).name, rest, [*tracks, *rigid], morphs.get(name, []))
        for name, tracks in by_animation.items()
    ]


def _rigid_tracks(pxr, path, stage, rig: Rig, seconds: float, interpolation: str) -> list[Track]:
    """Translation, rotation and scale tracks of the rigid meshes' nodes whose world
    transform has several time samples (see the module's notes)."""
    UsdGeom, tracks = pxr.UsdGeom, []
    rest_world = rig.skeleton.rest_world_transforms
    for node, (source, joint) in enumerate(rig.source_joints):
        prim = stage.GetPrimAtPath(source) if source and not joint else None
        if not prim or not prim.IsA(UsdGeom.Mesh):
            continue
        times = _xform_times(UsdGeom, prim)
        if len(times) < 2:
            continue
        xformable = UsdGeom.Xformable(prim)
        world = np.stack(
            [_columns(xformable.ComputeLocalToWorldTransform(code))[0] for code in times]
        )
        parent = int(rig.skeleton.parents[node])
        local = world if parent < 0 else np.linalg.inv(rest_world[parent]) @ world
        values = _trs(path, local, [source] * len(times))
        stamps = np.array(times, dtype=np.float64) / seconds
        for key, value in zip(("translation", "rotation", "scale"), values, strict=True):
            tracks.append(Track(node, key, interpolation, stamps, value))
    return tracks


def _xform_times(UsdGeom, prim) -> list[float]:
    """The time samples of the xformOps of ``prim`` and its ancestors, in order."""
    codes: set[float] = set()
    while prim and not prim.IsPseudoRoot():
        if prim.IsA(UsdGeom.Xformable):
            codes.update(UsdGeom.Xformable(prim).GetTimeSamples())
        prim = prim.GetParent()
    return sorted(codes)


def _morph_tracks(pxr, stage, rig: Rig, animations: dict, seconds: float, interpolation: str):
    """(animation, MorphTrack) for each morph target set whose mesh's Skeleton has an
    animation with blend shape weights."""
    for index, targets in enumerate(rig.morph_targets):
        part = rig.mesh.parts[targets.node]  # the reader numbers sets by their part
        binding = pxr.UsdSkel.BindingAPI(stage.GetPrimAtPath(part.name))
        skeleton = binding.GetInheritedSkeleton()
        animation = animations.get(str(skeleton.GetPrim().GetPath())) if skeleton else None
        if animation is None or not animation.GetBlendShapeOrder():
            continue
        order = {str(shape): k for k, shape in enumerate(animation.GetBlendShapeOrder())}
        names = [str(shape) for shape in binding.GetBlendShapesAttr().Get() or []]
        codes = list(animation.GetBlendShapeWeightTimeSamples())
        times = [pxr.Usd.TimeCode(code) for code in codes] or [pxr.Usd.TimeCode.Default()]
        values = np.zeros((len(times), targets.num_targets))
        for k, time in enumerate(times):
            weights = np.array(animation.ComputeBlendShapeWeights(time), dtype=np.float64)
            for m, shape in enumerate(names):
                if shape in order and order[shape] < len(weights):
                    values[k, m] = weights[order[shape]]
        stamps = np.array(codes or [0.0], dtype=np.float64) / seconds
        yield animation, MorphTrack(index, interpolation, stamps, values)


def _samples(path, animation, seconds: float) -> dict[str, tuple[np.ndarray, tuple]]:
    """Joint path -> ((K,) seconds, ((K, 3) translations, (K, 4) rotations (x, y, z, w),
    (K, 3) scales)) of one animation; {} when it has no transforms."""
    import pxr.Usd

    codes = list(animation.GetJointTransformTimeSamples())
    times = [pxr.Usd.TimeCode(code) for code in codes] or [pxr.Usd.TimeCode.Default()]
    keys = []
    for time in times:
        found = animation.ComputeJointLocalTransformComponents(time)
        if not found or found[0] is None:
            if len(times) == 1:  # no transforms at all: nothing to animate
                return {}
            where = animation.GetPrim().GetPath()
            raise RigFormatError(path, None, f"{where}: no joint transforms at time {time}")
        keys.append([np.array(values, dtype=np.float64) for values in found])
    translations, rotations, scales = (np.stack(parts) for parts in zip(*keys, strict=True))
    rotations /= np.linalg.norm(rotations, axis=2, keepdims=True)  # float32 quaternions
    stamps = np.array(codes or [0.0], dtype=np.float64) / seconds
    joints = [str(joint) for joint in animation.GetJointOrder()]
    if translations.shape[1] != len(joints):
        where = animation.GetPrim().GetPath()
        raise RigFormatError(path, None, f"{where}: its transforms do not match its joints")
    return {
        joint: (stamps, (translations[:, k], rotations[:, k], scales[:, k]))
        for k, joint in enumerate(joints)
    }


# This module's entries of the clip loaders (``animation_files.ANIMATION_LOADERS``).
ANIMATION_LOADERS = dict.fromkeys(USD_SUFFIXES, read_usd_animations)
