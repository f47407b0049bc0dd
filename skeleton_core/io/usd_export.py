"""Rigs as UsdSkel assets (.usda, .usdc, .usdz): skeleton, skin, weights, blend shapes,
the pose and a clip, as ``UsdSkel.BakeSkinning`` skins them back into ``rig.skin``.

- The stage: ``upAxis`` the rig's (``rig.up_axis``; "Y" when the file said none: 6.837,
  glTF and the app's own world are y-up), ``metersPerUnit`` the rig's (1 where unknown:
  glTF's metres; a 6.837 or FBX rig's numbers are kept as they are), and one ``SkelRoot``
  named after the rig, the default prim, holding a ``Skeleton`` and the meshes. No prim
  has a transform of its own: skeleton space is the rig's world.
- The Skeleton: every node of the rig is a USD joint, the non-joint nodes (``is_joint``
  False: an armature, a rigid part's node, the Skeleton node of a USD rig) included, since
  UsdSkel has no other way to carry a node between joints; they keep zero weight.
  ``joints`` are the paths of the tree (each node's name made a valid prim name, numbered
  where siblings clash), parents first; ``jointNames`` the rig's own names.
  ``restTransforms`` are the local rest TRS, ``bindTransforms`` the world bind matrices,
  the inverses of the inverse bind matrices (a glTF rig's rest may differ from its bind:
  both are kept).
- One ``Mesh`` per mesh part with vertices, named after it ("Body/0" is "Body_0";
  triangles, ``subdivisionScheme`` none, its extent), with ``primvars:skel:jointIndices``
  / ``jointWeights`` of vertex interpolation, elementSize the most influences any vertex
  of the rig has (largest weight first, padded with joint 0 and weight 0; float32, as the
  kernels skin), and an identity ``geomBindTransform``. Weights are written as the rig
  has them (UsdSkel skins them as authored): ``rig.normalized()`` first for rows that sum
  to 1. Normals are not written.
- Morph targets become ``BlendShape`` prims under each mesh they move ("morph{set}_{k}",
  ``pointIndices`` where a set covers only part of the mesh); the mesh's points are the
  base shape (the rest points less the default weights' offsets), and the weights come
  from the animation: UsdSkel has no default weights.
- The pose is a ``SkelAnimation`` (named after the clip if there is one) bound as the
  Skeleton's ``skel:animationSource``, at the default time: the translations (float3),
  rotations (quatf) and scales (half3, as UsdSkel types them) of the nodes the pose or
  the clip moves away from their rest, and ``blendShapeWeights`` (the current weights:
  ``morph_weights`` or the defaults). The others are left out: they take their
  ``restTransforms``, exact in double precision, where half floats would round a 0.01
  armature scale. A moved node's scale is rounded to half precision (1 part in 2048):
  exact for the usual 1, not for a 0.01 or 1.3 that the pose or clip moves.
- A ``clip`` becomes time samples of the same animation at its keys, ``timeCodesPerSecond``
  the first of 24, 25, 30, 48, 50, 60 and 120 that makes every key a whole frame (else 24),
  with the stage's start and end time codes. Paths the clip does not drive keep the
  pose's values, as in a .glb. USD interpolates every sample linearly (slerp for
  rotations), so a STEP track gets its held value once more just before each key
  (1/1000 of a frame), and a CUBICSPLINE track a sample at every frame: exact at the
  keys and frames, linear between frames.
- Every write is atomic: the file is written in a temporary folder beside ``path`` (a
  .usdz packs a .usdc written there, by ``UsdUtils.CreateNewUsdzPackage``) and renamed
  over ``path`` at the end; a failure leaves an existing file untouched and nothing
  behind.

``pxr`` (the usd-core package) is imported when a file is written, not before.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..animation.clip import Clip
from ..model.pose import Pose
from ..model.rig import Rig
from ..model.skeleton import Skeleton
from ..model.transforms import trs_matrices
from .gltf_export import _influence_table, _pose_trs

USD_EXPORT_SUFFIXES = (".usda", ".usdc", ".usdz")
FRAME_RATES = (24.0, 25.0, 30.0, 48.0, 50.0, 60.0, 120.0)
WHOLE_FRAME = 1e-6  # frames: a key this close to a whole frame is on it
STEP_LEAD = 1e-3  # frames before a STEP key where the held value is written again
# A node whose local matrix stays this close (relative) to its rest is not animated.
SAME_TRANSFORM = 1e-9
SKELETON = "Skel"  # the Skeleton prim's name, beside the meshes in the SkelRoot


def write_usd(
    path: str | os.PathLike,
    rig: Rig,
    pose: Pose | np.ndarray | None = None,
    clip: Clip | None = None,
    morph_weights: Mapping[int, np.ndarray] | None = None,
) -> None:
    """Write ``rig`` as a UsdSkel asset (.usda, .usdc or .usdz by ``path``'s suffix) at
    ``pose`` (a Pose, (J, 3) Euler radians, or None for the rest pose) with the morph
    weights ``morph_weights`` (as ``Rig.skin`` takes them) and ``clip``, if given, as
    time samples. See the module's notes.

    The write is atomic. ValueError for another suffix, a pose or clip of another
    skeleton, a mesh part whose faces leave its vertex range, or no usd-core.
    """
    target = Path(path)
    suffix = target.suffix.lower()
    if suffix not in USD_EXPORT_SUFFIXES:
        raise ValueError(f"cannot write {target.name} as USD: use {', '.join(USD_EXPORT_SUFFIXES)}")
    pxr = _import_pxr()
    stage = usd_stage(rig, pose, clip, morph_weights)
    folder = tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        inner = Path(folder) / f"{target.stem}{'.usdc' if suffix == '.usdz' else suffix}"
        if not stage.GetRootLayer().Export(os.fspath(inner)):
            raise OSError(f"USD could not write {inner.name}")
        written = inner
        if suffix == ".usdz":
            written = Path(folder) / target.name
            if not pxr.UsdUtils.CreateNewUsdzPackage(os.fspath(inner), os.fspath(written)):
                raise OSError(f"USD could not pack {target.name}")
        os.replace(written, target)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def usd_stage(
    rig: Rig,
    pose: Pose | np.ndarray | None = None,
    clip: Clip | None = None,
    morph_weights: Mapping[int, np.ndarray] | None = None,
):
    """The in-memory ``Usd.Stage`` that ``write_usd`` writes."""
    writer = _StageWriter(_import_pxr(), rig)
    writer.write_skeleton()
    writer.write_meshes()
    writer.write_animation(pose, clip, dict(morph_weights or {}))
    return writer.stage


def _import_pxr():
    try:
        # The submodules are used through ``pxr`` (pxr.Usd.Stage, ...).
        import pxr.Usd
        import pxr.UsdGeom
        import pxr.UsdSkel
        import pxr.UsdUtils
    except ImportError:
        raise ValueError("writing USD needs the usd-core package (pip install usd-core)") from None
    return pxr


class _StageWriter:
    """One rig's stage, written part by part: the skeleton, the meshes, the animation."""

    def __init__(self, pxr, rig: Rig) -> None:
        self.pxr, self.rig = pxr, rig
        Usd, UsdGeom, UsdSkel = pxr.Usd, pxr.UsdGeom, pxr.UsdSkel
        self.stage = Usd.Stage.CreateInMemory()
        UsdGeom.SetStageUpAxis(self.stage, (rig.up_axis or "y").upper())
        UsdGeom.SetStageMetersPerUnit(self.stage, rig.meters_per_unit or 1.0)
        name = _prim_names([rig.name or "Rig"])[0]
        self.root = UsdSkel.Root.Define(self.stage, f"/{name}")
        self.stage.SetDefaultPrim(self.root.GetPrim())
        self.order, paths = _joint_paths(rig.skeleton)
        self.joints = [paths[j] for j in self.order]
        # Node j is joint index position[j] of the USD Skeleton.
        self.position = np.empty(len(self.order), dtype=np.int64)
        self.position[self.order] = np.arange(len(self.order))
        self.skeleton = UsdSkel.Skeleton.Define(
            self.stage, self.root.GetPath().AppendChild(SKELETON)
        )
        self.shapes: list[str] = []  # the blend shape names, in (set, target) order

    def write_skeleton(self) -> None:
        """joints, jointNames, restTransforms (local) and bindTransforms (world)."""
        Vt, skeleton = self.pxr.Vt, self.rig.skeleton
        self.skeleton.CreateJointsAttr(self.joints)
        self.skeleton.CreateJointNamesAttr([skeleton.names[j] for j in self.order])
        rest = trs_matrices(skeleton.offsets, skeleton.rest_rotations, skeleton.rest_scales)
        bind = np.linalg.inv(self.rig.inverse_bind_matrices)
        self.skeleton.CreateRestTransformsAttr(_row_matrices(Vt, rest[self.order]))
        self.skeleton.CreateBindTransformsAttr(_row_matrices(Vt, bind[self.order]))

    def write_meshes(self) -> None:
        """One Mesh per part with vertices, its influences and blend shapes."""
        rig = self.rig
        table, weights, counts = _influence_table(rig, self.position, np.dtype(np.int32))
        width = max(1, int(counts.max(initial=0)))
        table, weights = table[:, :width], weights[:, :width]
        base = _base_points(rig)
        parts = [part for part in rig.mesh.parts if part.vertex_stop > part.vertex_start]
        if not parts:
            raise ValueError("the mesh has no vertices")
        # "Body/0" (a glTF mesh's primitive) is "Body_0", "/Root/Body" (USD's) "Root_Body".
        names = _prim_names(
            [part.name.strip("/").replace("/", "_") for part in parts], taken={SKELETON}
        )
        self.shapes = [
            f"morph{s}_{k}" for s, targets in enumerate(rig.morph_targets)
            for k in range(targets.num_targets)
        ]  # fmt: skip
        for part, name in zip(parts, names, strict=True):
            mesh = self._write_mesh(part, name, base)
            binding = self.pxr.UsdSkel.BindingAPI.Apply(mesh.GetPrim())
            binding.CreateSkeletonRel().SetTargets([self.skeleton.GetPath()])
            rows = slice(part.vertex_start, part.vertex_stop)
            Vt = self.pxr.Vt
            binding.CreateJointIndicesPrimvar(False, width).Set(
                Vt.IntArray.FromNumpy(np.ascontiguousarray(table[rows]).ravel())
            )
            binding.CreateJointWeightsPrimvar(False, width).Set(
                Vt.FloatArray.FromNumpy(np.ascontiguousarray(weights[rows]).ravel())
            )
            binding.CreateGeomBindTransformAttr(self.pxr.Gf.Matrix4d(1.0))
            self._write_blend_shapes(mesh, binding, part)

    def _write_mesh(self, part, name: str, base: np.ndarray):
        """The Mesh prim of one part: its base points and its triangles."""
        UsdGeom, Vt = self.pxr.UsdGeom, self.pxr.Vt
        start, stop = part.vertex_start, part.vertex_stop
        faces = self.rig.mesh.faces[part.face_start : part.face_stop] - start
        if faces.size and (faces.min() < 0 or faces.max() >= stop - start):
            raise ValueError(
                f"mesh part {part.name!r}: its faces index vertices outside its own range "
                f"{start}..{stop - 1}"
            )
        mesh = UsdGeom.Mesh.Define(self.stage, self.root.GetPath().AppendChild(name))
        points = Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(base[start:stop], np.float32))
        mesh.CreatePointsAttr(points)
        mesh.CreateExtentAttr(UsdGeom.PointBased.ComputeExtent(points))
        mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(faces), 3, np.int32)))
        mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(faces.astype(np.int32).ravel()))
        mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
        return mesh

    def _write_blend_shapes(self, mesh, binding, part) -> None:
        """A BlendShape under ``mesh`` for each morph target moving its vertices."""
        UsdSkel, Vt = self.pxr.UsdSkel, self.pxr.Vt
        names, targets = [], []
        for s, morph in enumerate(self.rig.morph_targets):
            start = max(morph.start, part.vertex_start)
            stop = min(morph.stop, part.vertex_stop)
            if start >= stop:
                continue
            points = np.arange(start, stop)
            for k in range(morph.num_targets):
                name = f"morph{s}_{k}"
                shape = UsdSkel.BlendShape.Define(self.stage, mesh.GetPath().AppendChild(name))
                offsets = np.ascontiguousarray(morph.deltas[k, points - morph.start], np.float32)
                shape.CreateOffsetsAttr(Vt.Vec3fArray.FromNumpy(offsets))
                if stop - start != part.vertex_stop - part.vertex_start:
                    indices = (points - part.vertex_start).astype(np.int32)
                    shape.CreatePointIndicesAttr(Vt.IntArray.FromNumpy(indices))
                names.append(name)
                targets.append(shape.GetPath())
        if names:
            binding.CreateBlendShapesAttr(names)
            binding.CreateBlendShapeTargetsRel().SetTargets(targets)

    def write_animation(
        self, pose: Pose | np.ndarray | None, clip: Clip | None, morph_weights: dict
    ) -> None:
        """The SkelAnimation: the pose at the default time, the clip's samples at its
        times, of the nodes either moves; the blend shape weights likewise."""
        skeleton = self.rig.skeleton
        still = tuple(v[None] for v in _pose_trs(skeleton, pose))  # (1, J, ...) each
        current = [
            np.asarray(morph_weights.get(s, targets.default_weights), dtype=np.float64)
            for s, targets in enumerate(self.rig.morph_targets)
        ]
        samples = None
        if clip is not None:
            samples = _clip_samples(clip, skeleton, still, current, len(self.rig.morph_targets))
        moved = _moved(skeleton, still)
        if samples is not None:
            moved |= _moved(skeleton, samples[1])
        joints = self.order[moved[self.order]]  # the moved nodes, in the USD joints' order
        _check_half_scales(skeleton, [still[2]] + ([samples[1][2]] if samples else []), joints)
        UsdSkel = self.pxr.UsdSkel
        name = _prim_names([clip.name or "Animation"])[0] if clip is not None else "Animation"
        path = self.skeleton.GetPath().AppendChild(name)
        animation = UsdSkel.Animation.Define(self.stage, path)
        animation.CreateJointsAttr([self.joints[self.position[j]] for j in joints])
        attributes = (
            animation.CreateTranslationsAttr(),
            animation.CreateRotationsAttr(),
            animation.CreateScalesAttr(),
        )
        weights = animation.CreateBlendShapeWeightsAttr() if self.shapes else None
        if self.shapes:
            animation.CreateBlendShapesAttr(self.shapes)
        default = self.pxr.Usd.TimeCode.Default()
        self._set_sample(attributes, weights, still, current, joints, 0, default)
        if samples is not None:
            self._set_time_samples(attributes, weights, samples, joints)
        binding = UsdSkel.BindingAPI.Apply(self.skeleton.GetPrim())
        binding.CreateAnimationSourceRel().SetTargets([path])

    def _set_time_samples(self, attributes, weights, samples, joints: np.ndarray) -> None:
        """The clip's samples, at time codes of the rate its keys fall on."""
        times, trs, morphs, rate = samples
        self.stage.SetTimeCodesPerSecond(rate)
        self.stage.SetFramesPerSecond(rate)
        codes = times * rate
        on_frames = np.abs(codes - np.round(codes)) <= WHOLE_FRAME
        codes[on_frames] = np.round(codes[on_frames])  # whole frames, as DCCs key them
        self.stage.SetStartTimeCode(float(codes[0]))
        self.stage.SetEndTimeCode(float(codes[-1]))
        for k, code in enumerate(codes):
            code = self.pxr.Usd.TimeCode(float(code))
            self._set_sample(attributes, weights, trs, [m[k] for m in morphs], joints, k, code)

    def _set_sample(self, attributes, weights, trs, morphs, joints, k: int, time) -> None:
        """Sample ``k`` of (T, J, ...) translations, rotations and scales of ``joints``,
        and the (M,) weights of each morph target set, at ``time``."""
        Vt = self.pxr.Vt
        translations, rotations, scales = (np.ascontiguousarray(v[k, joints]) for v in trs)
        attributes[0].Set(Vt.Vec3fArray.FromNumpy(translations.astype(np.float32)), time)
        # GfQuatf is laid out (i, j, k, real): our (x, y, z, w).
        attributes[1].Set(Vt.QuatfArray.FromNumpy(rotations.astype(np.float32)), time)
        attributes[2].Set(Vt.Vec3hArray.FromNumpy(scales.astype(np.float16)), time)
        if weights is not None:
            flat = np.concatenate(morphs) if morphs else np.zeros(0)
            weights.Set(Vt.FloatArray.FromNumpy(flat.astype(np.float32)), time)


def _check_half_scales(skeleton: Skeleton, scales: list[np.ndarray], joints: np.ndarray) -> None:
    """ValueError naming the first of ``joints`` whose scale in the (T, J, 3) ``scales``
    a half float cannot hold (beyond 65504, or so small it becomes 0)."""
    for values in scales:
        given = values[:, joints]
        with np.errstate(over="ignore"):  # the overflow is what is looked for
            half = given.astype(np.float16)
        bad = ~np.isfinite(half) | ((half == 0) & (given != 0))
        if np.any(bad):
            joint = joints[np.flatnonzero(np.any(bad, axis=(0, 2)))[0]]
            raise ValueError(
                f"{skeleton.names[joint]!r} is scaled by {given[bad][0]:g}: UsdSkel keeps "
                "an animation's scales as half floats, which cannot hold it"
            )


def _joint_paths(skeleton: Skeleton) -> tuple[np.ndarray, list[str]]:
    """(the (J,) nodes parents first: in index order where that is so, each node's
    joint path): names made valid prim names, numbered where siblings would share a
    path."""
    indices = np.arange(skeleton.num_joints)
    in_order = bool(np.all(skeleton.parents < indices))
    paths = [""] * skeleton.num_joints
    for parent in [-1, *skeleton.order]:
        children = [skeleton.root] if parent < 0 else list(skeleton.children[parent])
        names = _prim_names([skeleton.names[c] for c in children])
        for child, name in zip(children, names, strict=True):
            paths[child] = name if parent < 0 else f"{paths[parent]}/{name}"
    return (indices if in_order else np.asarray(skeleton.order, dtype=np.int64)), paths


def _prim_names(names: list[str], taken: set[str] = frozenset()) -> list[str]:
    """Valid, distinct prim names of ``names`` ("mixamorig:Hips" is "mixamorig_Hips", a
    repeat "Bone_2"), none of them one of ``taken``."""
    from pxr import Tf

    out, taken = [], set(taken)
    for name in names:
        candidate = base = Tf.MakeValidIdentifier(name or "_")
        number = 1
        while candidate in taken:
            number += 1
            candidate = f"{base}_{number}"
        taken.add(candidate)
        out.append(candidate)
    return out


def _row_matrices(Vt, matrices: np.ndarray):
    """A Vt.Matrix4dArray of (K, 4, 4) column-vector matrices (USD's are row-vector)."""
    return Vt.Matrix4dArray.FromNumpy(np.ascontiguousarray(np.swapaxes(matrices, 1, 2)))


def _base_points(rig: Rig) -> np.ndarray:
    """(N, 3) float64: the rest points less the morph targets' default offsets."""
    base = np.asarray(rig.rest_points, dtype=np.float64).copy()
    for targets in rig.morph_targets:
        if np.any(targets.default_weights):
            offset = np.tensordot(targets.default_weights, targets.deltas, axes=1)
            base[targets.start : targets.stop] -= offset
    return base


def _moved(skeleton: Skeleton, trs: tuple[np.ndarray, ...]) -> np.ndarray:
    """(J,) bool: the nodes whose local transform at any of the (T, J, ...) samples
    ``trs`` differs from their rest."""
    rest = trs_matrices(skeleton.offsets, skeleton.rest_rotations, skeleton.rest_scales)
    local = trs_matrices(*trs)
    scale = 1.0 + np.max(np.abs(rest), axis=(1, 2))
    difference = np.max(np.abs(local - rest[None]), axis=(2, 3))  # (T, J)
    return np.any(difference > SAME_TRANSFORM * scale[None], axis=0)


def _clip_samples(clip: Clip, skeleton: Skeleton, still, current, sets: int):
    """(times (T,), (T, J, ...) translations, rotations, scales, [(T, M) weights per
    morph target set], time codes per second) of ``clip``, its undriven paths the pose's
    (``still``) and its undriven morph weights ``current``."""
    if clip.num_joints != skeleton.num_joints:
        raise ValueError(
            f"clip {clip.name!r} animates {clip.num_joints} joints, the skeleton has "
            f"{skeleton.num_joints}"
        )
    if not clip.tracks and not clip.morph_tracks:
        return None
    keys = np.unique(np.concatenate([t.times for t in (*clip.tracks, *clip.morph_tracks)]))
    rate = _frame_rate(keys)
    times = _sample_times(clip, keys, rate)
    poses = clip.sample_many(times)
    trs = [np.repeat(v, len(times), axis=0) for v in still]
    for track in clip.tracks:
        path = ("translation", "rotation", "scale").index(track.path)
        source = (poses.translations, poses.rotations, poses.scales)[path]
        trs[path][:, track.joint] = source[:, track.joint]
    trs[1] = _continuous(trs[1])
    morphs = [
        poses.morph_weights.get(s, np.repeat(current[s][None], len(times), axis=0))
        for s in range(sets)
    ]
    return times, tuple(trs), morphs, rate


def _frame_rate(keys: np.ndarray) -> float:
    """The first of FRAME_RATES on whose frames every key (seconds) falls, else 24."""
    for rate in FRAME_RATES:
        frames = keys * rate
        if np.all(np.abs(frames - np.round(frames)) <= WHOLE_FRAME):
            return rate
    return FRAME_RATES[0]


def _sample_times(clip: Clip, keys: np.ndarray, rate: float) -> np.ndarray:
    """(T,) seconds: the keys, a time just before each STEP key (its held value), and
    every frame a CUBICSPLINE track spans."""
    extra = []
    for track in (*clip.tracks, *clip.morph_tracks):
        if track.interpolation == "STEP":
            extra.append(track.times[1:] - STEP_LEAD / rate)
        elif track.interpolation == "CUBICSPLINE":
            first, last = np.ceil(track.times[0] * rate), np.floor(track.times[-1] * rate)
            extra.append(np.arange(first, last + 1) / rate)
    times = np.unique(np.concatenate([keys, *extra]))
    # Drop a time within a thousandth of a lead of the one before it (a frame on a key).
    apart = np.concatenate([[True], np.diff(times) > 1e-3 * STEP_LEAD / rate])
    return times[apart]


def _continuous(rotations: np.ndarray) -> np.ndarray:
    """(T, J, 4) quaternions, each sample's sign flipped to the previous one's side."""
    out = rotations.copy()
    for k in range(1, len(out)):
        flip = np.sum(out[k] * out[k - 1], axis=1) < 0
        out[k, flip] *= -1
    return out
