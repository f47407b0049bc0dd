"""A USD stage's animation as a Clip of its rig: the SkelAnimations bound to its
Skeletons (``skel:animationSource``) and the time samples of its prims' transforms,
all on the stage's one timeline, so one Clip named after the first SkelAnimation
(else the file). Blender, for one, writes a bone-parented prop's motion as time
samples of its xformOps, and a mesh with shape keys gets a Skeleton of its own.

Each joint the animation names gets translation, rotation and scale tracks keyed at
the animation's time samples (``UsdSkelAnimQuery.GetJointTransformTimeSamples``), in
seconds (time codes / ``timeCodesPerSecond``). USD interpolates translations and
scales linearly and rotations by slerp between samples, as a LINEAR Clip does; a stage
whose interpolation is "held" gives STEP tracks. Joints it does not name stay at rest.
A Skeleton or rigid mesh node whose prim (or an ancestor) has time-sampled xformOps
gets tracks of its local-to-world transform at those samples, decomposed (USD
interpolates the ops themselves: the same at the samples, close between them).
Blend shape weights (``blendShapeWeights``, by the animation's ``blendShapes`` names)
become morph tracks of the rig's meshes that name those shapes; a shape the animation
does not name keeps weight 0.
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
    xform_tracks = list(_xform_tracks(pxr, path, stage, rig, seconds, interpolation))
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
    tracks = [track for found in by_animation.values() for track in found] + xform_tracks
    morph_tracks = [track for found in morphs.values() for track in found]
    if not tracks and not morph_tracks:
        return []
    named = [name for name, found in by_animation.items() if found] or list(by_animation)
    skeleton = rig.skeleton
    rest = (skeleton.offsets, skeleton.rest_rotations, skeleton.rest_scales)
    return [Clip(Path(named[0] if named else path).stem, rest, tracks, morph_tracks)]


def _xform_tracks(pxr, path, stage, rig: Rig, seconds: float, interpolation: str):
    """Tracks of each node read from a prim (a Skeleton's, a rigid mesh's) whose world
    transform has time samples: its local-to-world transform, decomposed, at them."""
    parents = rig.skeleton.parents
    for node, (prim_path, joint) in enumerate(rig.source_joints):
        prim = stage.GetPrimAtPath(prim_path) if prim_path and not joint else None
        if not prim or (parents[node] >= 0 and rig.source_joints[parents[node]][0]):
            continue  # not a prim's node, or one below another (not read so)
        codes = _world_time_samples(pxr, prim)
        if len(codes) < 2:
            continue  # still: the rig was read at its one sample
        xform = pxr.UsdGeom.Xformable(prim)
        worlds = np.stack(
            [_columns(xform.ComputeLocalToWorldTransform(pxr.Usd.TimeCode(c)))[0] for c in codes]
        )
        translations, rotations, scales = _trs(path, worlds, [prim_path] * len(codes))
        # One hemisphere, so that each slerp takes the short way.
        turns = np.where(np.sum(rotations[1:] * rotations[:-1], axis=1) < 0, -1.0, 1.0)
        rotations[1:] *= np.cumprod(turns)[:, None]
        times = np.array(codes, dtype=np.float64) / seconds
        for key, values in zip(
            ("translation", "rotation", "scale"), (translations, rotations, scales), strict=True
        ):
            yield Track(node, key, interpolation, times, values)


def _world_time_samples(pxr, prim) -> list[float]:
    """The time codes at which any xformOp of ``prim`` or of an ancestor is sampled."""
    codes: set[float] = set()
    while prim and not prim.IsPseudoRoot():
        xform = pxr.UsdGeom.Xformable(prim)
        if xform:
            codes.update(xform.GetTimeSamples())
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
