"""Skinned USD rigs (.usd, .usda, .usdc, .usdz) as Rigs, as UsdSkel defines them.

- Every ``Skeleton`` bound under a ``SkelRoot`` (``UsdSkel.Cache.ComputeSkelBindings``)
  with the meshes it skins; ``skin=K`` reads only the K-th skeleton's meshes. Several
  meshes merge into one Mesh whose ``parts`` are named by their prim paths.
- The Rig's skeleton: one node per Skeleton prim (not a joint) carrying the prim's
  local-to-world transform, its joints below it (the roots of the joint paths as its
  children), and a node "stage" above several top nodes. A joint's name is its
  ``jointNames`` entry where the Skeleton has one per joint, else the last name of its
  path.
- Every other visible Mesh of the stage (not skinned, e.g. Blender's bone-parented
  props) is a rigid part on a node of its own carrying its local-to-world transform.
- Values are read at the earliest time code: a value's first time sample where it has
  some, else its default (Blender writes animated prims' xformOps as time samples
  only, whose value at the default time is the identity: its 0.01-scaled armatures).
- UsdSkel skins in skeleton space, then the Skeleton prim's transform places the
  points (the mesh's own transform is ignored, as BakeSkinning's result shows):

      p_world = X_skel * sum_j w_j * S_j * inv(B_j) * G * p

  with S_j the joint's skeleton-space transform, B_j its ``bindTransforms`` entry and G
  the mesh's ``primvars:skel:geomBindTransform``. The Rig's points are X_skel G p (the
  bind pose in the world) and its inverse bind matrices inv(X_skel B_j), so that
  ``W_j IBM_j`` is the same product.
- ``primvars:skel:jointIndices`` / ``jointWeights`` of any elementSize, constant
  (rigid: every point takes the one list) or vertex interpolation; indices name the
  mesh's own ``skel:joints`` when it has them. Weights are used as authored.
- Polygons become triangle fans; faces of fewer than three points add none. A
  ``leftHanded`` mesh's triangles are reversed.
- ``rig.up_axis`` ("y" or "z", the app's default view when the user chose none) and
  ``rig.meters_per_unit`` are the stage's; the points keep the file's numbers.
- ``rig.source_joints`` names each node's Skeleton prim and joint path, for
  ``usd_animation.read_usd_animations``.
- Blend shapes become ``rig.morph_targets`` (one set per mesh, in its
  ``skel:blendShapes`` order, default weights 0: UsdSkel's weights come only from an
  animation), their offsets moved by X_skel G's linear part; a shape with inbetweens
  is left out (zero offsets), normal offsets are not read.
- ``rig.skinning_method`` is the meshes' ``skel:skinningMethod``: "lbs" for
  ``classicLinear`` (the fallback), "dqs" for ``dualQuaternion``, "mixed" if they differ.
- Not read: skinned prims that are not meshes. Animated prim transforms are
  ``usd_animation``'s.

``pxr`` (the usd-core package) is imported when a file is read, not before.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import RigFormatError
from ..model.mesh import Mesh, MeshPart
from ..model.morph import MorphTargets
from ..model.rig import Rig, file_skinning_method
from ..model.skeleton import Skeleton, SkeletonError
from ..model.skin_weights import Influences
from ..model.transforms import matrix_to_quaternion
from .files import UnreadableFile
from .gltf_scene import _unique, joined, padded

USD_SUFFIXES = (".usd", ".usda", ".usdc", ".usdz")
# ``skel:skinningMethod`` tokens as ``Rig.skinning_method`` names.
_SKINNING_METHODS = {"classicLinear": "lbs", "dualQuaternion": "dqs"}


def read_usd(path: str | os.PathLike, skin: int | None = None) -> Rig:
    """The rig of every skinned mesh of the stage's SkelRoots, or of skeleton ``skin``'s
    (in the order the stage lists them). See the module's notes.

    Raises RigFormatError naming the file for anything it cannot read.
    """
    pxr = _import_pxr(path)
    stage = _open_stage(pxr, path)
    return _UsdReader(pxr, path, stage).rig(skin)


def reading_time(pxr, stage):
    """The time code the rig is read at: the earliest, which is each value's first time
    sample where it has some, else its default."""
    return pxr.Usd.TimeCode.EarliestTime()


def read_usd_skeleton(
    path: str | os.PathLike,
) -> tuple[Skeleton, tuple[tuple[str, str], ...]] | None:
    """The skeleton of a stage whose SkelRoots hold no mesh (a Skeleton and its
    SkelAnimation, a clip "without skin"), with or without a SkelRoot above it, and its
    nodes' (Skeleton prim, joint) paths as ``rig.source_joints`` holds them; None for a
    stage with a mesh under a SkelRoot (``read_usd`` reads it). The nodes are as
    ``read_usd`` makes them (a node per Skeleton prim, "stage" above several).
    ``bindTransforms`` are not needed. Raises RigFormatError."""
    pxr = _import_pxr(path)
    return _UsdReader(pxr, path, _open_stage(pxr, path)).skeleton_only()


def _import_pxr(path: str | os.PathLike):
    try:
        # The submodules are used through ``pxr`` (pxr.Usd.Stage, ...).
        import pxr.Usd
        import pxr.UsdGeom
        import pxr.UsdSkel
    except ImportError:
        raise RigFormatError(
            path, None, "reading USD needs the usd-core package (pip install usd-core)"
        ) from None
    return pxr


def _open_stage(pxr, path: str | os.PathLike):
    target = Path(path)
    if not target.is_file():
        raise UnreadableFile(path, "a folder, not a file" if target.is_dir() else "no such file")
    try:
        stage = pxr.Usd.Stage.Open(os.fspath(path))
    except Exception as error:  # pxr.Tf.ErrorException: the layer's complaints
        line, reason = _complaint(str(error))
        raise RigFormatError(path, line, f"not a USD file USD can open: {reason}") from None
    if stage is None:
        raise RigFormatError(path, None, "not a USD file USD can open")
    return stage


# pxr's "Error in 'function' at line N in file F : 'what'"; the text parser's "what"
# begins "path:line:column: ".
_ERROR = re.compile(
    r"Error in '[^']*' at line \d+ in file .*? : '(.*?)'\s*(?=\n\s*Error in|\Z)", re.S
)
_WHERE = re.compile(r"^.*?:(\d+):\d+: (.*)$", re.S)


def _complaint(text: str) -> tuple[int | None, str]:
    """The first (most specific) complaint of a pxr error text: (line or None, what)."""
    found = [m.group(1).strip() for m in _ERROR.finditer(text)]
    if not found:
        lines = [line.strip() for line in text.splitlines() if line.strip()]
        return None, lines[-1] if lines else "unknown error"
    where = _WHERE.match(found[0])
    return (int(where.group(1)), where.group(2)) if where else (None, found[0])


def _columns(matrices) -> np.ndarray:
    """(K, 4, 4) column-vector matrices of USD's row-vector ones (p' = p M)."""
    return np.array(matrices, dtype=np.float64).reshape(-1, 4, 4).transpose(0, 2, 1)


def _trs(path, matrices: np.ndarray, names: list[str]) -> tuple[np.ndarray, ...]:
    """(J, 3) translations, (J, 4) (x, y, z, w) rotations and (J, 3) scales of (J, 4, 4)
    column-vector matrices T R S, all at once; RigFormatError naming the first (of
    ``names``) with shear or a zero or non-finite scale."""
    linear = matrices[:, :3, :3]
    scale = np.linalg.norm(linear, axis=1)
    scale[:, 0] *= np.where(np.linalg.det(linear) < 0, -1.0, 1.0)
    bad = ~(np.all(np.abs(scale) > 0, axis=1) & np.all(np.isfinite(matrices), axis=(1, 2)))
    with np.errstate(divide="ignore", invalid="ignore"):  # the bad ones are refused below
        rotation = linear / scale[:, None, :]
        gram = rotation.transpose(0, 2, 1) @ rotation
    # Blender composes rest transforms in float32: their axes are off square by ~1e-5.
    sheared = ~np.all(np.isclose(gram, np.eye(3), atol=1e-4), axis=(1, 2))
    if np.any(bad | sheared):
        first = int(np.argmax(bad | sheared))
        what = "has a zero or non-finite scale" if bad[first] else "has shear: it is not a TRS"
        raise RigFormatError(path, None, f"{names[first]}'s transform {what}")
    return matrices[:, :3, 3].copy(), matrix_to_quaternion(rotation), scale


class _Nodes:
    """The Rig's skeleton being built: names, parents, local TRS, joint marks, and each
    node's world transform at bind (the inverse bind matrices' inverses)."""

    def __init__(self, path) -> None:
        self.path = path
        self.names: list[str] = []
        self.parents: list[int] = []
        self.local: list[np.ndarray] = []  # (4, 4) each, checked by settle()
        self.trs: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # (J, 3), (J, 4), (J, 3)
        self.is_joint: list[bool] = []
        self.bind: list[np.ndarray] = []
        self.sources: list[tuple[str, str]] = []

    def add(
        self,
        name: str,
        parent: int,
        local: np.ndarray,
        bind: np.ndarray,
        source: tuple[str, str] = ("", ""),
    ) -> int:
        """A node; ``source``: its (Skeleton prim path, joint path), a joint if both."""
        joint = bool(source[1])
        self.sources.append(source)
        self.names.append(name)
        self.parents.append(parent)
        self.local.append(local)
        self.is_joint.append(joint)
        self.bind.append(bind)
        return len(self.names) - 1

    def settle(self) -> None:
        """Decompose the nodes added since the last call (RigFormatError if one is no TRS)."""
        done = sum(len(t) for t, _, _ in self.trs)
        if done < len(self.local):
            self.trs.append(_trs(self.path, np.stack(self.local[done:]), self.names[done:]))

    def skeleton(self) -> Skeleton:
        self.settle()
        translations, rotations, scales = (np.concatenate(v) for v in zip(*self.trs, strict=True))
        try:
            return Skeleton(
                translations,
                self.parents,
                _unique(self.names),
                rest_rotations=rotations,
                rest_scales=scales,
                is_joint=self.is_joint,
            )
        except (SkeletonError, ValueError) as error:
            raise RigFormatError(self.path, None, f"the skeleton: {error}") from None


class _UsdReader:
    """A stage's skeletons and the meshes they skin, and the rig of one or all."""

    def __init__(self, pxr, path, stage) -> None:
        self.pxr, self.path, self.stage = pxr, path, stage
        self.default = reading_time(pxr, stage)

    def error(self, message: str) -> RigFormatError:
        return RigFormatError(self.path, None, message)

    def rigid_meshes(self, skinned: set[str]) -> list:
        """Every visible, non-guide Mesh prim of the stage not in ``skinned`` (paths)."""
        UsdGeom = self.pxr.UsdGeom
        found = []
        for prim in self.stage.Traverse(self.pxr.Usd.TraverseInstanceProxies()):
            if not prim.IsA(UsdGeom.Mesh) or str(prim.GetPath()) in skinned:
                continue
            imageable = UsdGeom.Imageable(prim)
            if imageable.ComputeVisibility(self.default) == UsdGeom.Tokens.invisible:
                continue
            if imageable.ComputePurpose() == UsdGeom.Tokens.guide:
                continue
            found.append(prim)
        return found

    def bindings(self) -> list[tuple[object, list]]:
        """(skeleton query, skinning queries of its meshes) for each bound skeleton."""
        Usd, UsdGeom, UsdSkel = self.pxr.Usd, self.pxr.UsdGeom, self.pxr.UsdSkel
        predicate = Usd.TraverseInstanceProxies()
        roots = [p for p in self.stage.Traverse(predicate) if p.IsA(UsdSkel.Root)]
        if not roots:
            raise self.error("the stage has no SkelRoot prim: there is no skinned rig to show")
        cache, out = UsdSkel.Cache(), []
        for root in roots:
            skel_root = UsdSkel.Root(root)
            cache.Populate(skel_root, predicate)
            for binding in cache.ComputeSkelBindings(skel_root, predicate):
                query = cache.GetSkelQuery(binding.GetSkeleton())
                if not query or not query.HasBindPose():
                    name = binding.GetSkeleton().GetPrim().GetPath()
                    raise self.error(f"the Skeleton {name} has no valid bindTransforms")
                meshes = [
                    target
                    for target in binding.GetSkinningTargets()
                    if target.GetPrim().IsA(UsdGeom.Mesh) and target.HasJointInfluences()
                ]
                if meshes:
                    out.append((query, meshes))
        if not out:
            raise self.error("no SkelRoot holds a mesh skinned to a Skeleton")
        return out

    def skeleton_only(self) -> tuple[Skeleton, tuple[tuple[str, str], ...]] | None:
        Usd, UsdGeom, UsdSkel = self.pxr.Usd, self.pxr.UsdGeom, self.pxr.UsdSkel
        prims = list(self.stage.Traverse(Usd.TraverseInstanceProxies()))
        for prim in prims:
            if prim.IsA(UsdGeom.Mesh) and UsdSkel.Root.Find(prim):
                return None
        skeletons = [prim for prim in prims if prim.IsA(UsdSkel.Skeleton)]
        if not skeletons:
            raise self.error("the stage has no Skeleton prim: there is no skeleton")
        nodes, cache = _Nodes(self.path), UsdSkel.Cache()
        above = nodes.add("stage", -1, np.eye(4), np.eye(4)) if len(skeletons) > 1 else -1
        for prim in skeletons:
            self._add_skeleton(nodes, cache.GetSkelQuery(UsdSkel.Skeleton(prim)), above, False)
        return nodes.skeleton(), tuple(nodes.sources)

    def rig(self, skin: int | None) -> Rig:
        bindings = self.bindings()
        if skin is not None:
            if not 0 <= skin < len(bindings):
                raise self.error(f"there is no skeleton {skin}: the file has {len(bindings)}")
            bindings = [bindings[skin]]
        rigid = []
        if skin is None:
            skinned = {str(t.GetPrim().GetPath()) for _, meshes in bindings for t in meshes}
            rigid = self.rigid_meshes(skinned)
        nodes = _Nodes(self.path)
        above = -1
        if len(bindings) + len(rigid) > 1:  # one root above the top nodes
            above = nodes.add("stage", -1, np.eye(4), np.eye(4))
        parts = []
        for query, meshes in bindings:
            first, skel_world = self._add_skeleton(nodes, query, above)
            order = {str(name): k for k, name in enumerate(query.GetJointOrder())}
            for target in meshes:
                parts.append(self._read_mesh(target, order, first, skel_world))
        parts += [self._read_rigid_mesh(nodes, prim, above) for prim in rigid]
        skeleton = nodes.skeleton()
        ibms = np.linalg.inv(np.array(nodes.bind))
        ibms[:, 3] = [0.0, 0.0, 0.0, 1.0]
        try:
            mesh, influences, morphs = _merged(parts, skeleton.num_joints)
            rig = Rig(skeleton, mesh, influences, Path(self.path).stem, inverse_bind_matrices=ibms)
        except ValueError as error:
            raise self.error(str(error)) from None
        UsdGeom = self.pxr.UsdGeom
        rig.up_axis = str(UsdGeom.GetStageUpAxis(self.stage)).lower()
        rig.meters_per_unit = float(UsdGeom.GetStageMetersPerUnit(self.stage))
        rig.source_joints = tuple(nodes.sources)
        rig.morph_targets = morphs
        rig.skinning_method = file_skinning_method(part.skinning for part in parts)
        return rig

    def _add_skeleton(
        self, nodes: _Nodes, query, above: int, bound: bool = True
    ) -> tuple[int, np.ndarray]:
        """The Skeleton prim's node and its joints; (index of its first joint, X_skel).
        Not ``bound`` (no mesh to bind), missing bindTransforms are the rest's."""
        prim = query.GetPrim()
        world = self.world(prim)
        # Its local transform is its world one: the node "stage" above is the identity.
        skel_path = str(prim.GetPath())
        skel_node = nodes.add(prim.GetName(), above, world, world, (skel_path, ""))
        joints = [str(name) for name in query.GetJointOrder()]
        parents = list(query.GetTopology().GetParentIndices())
        valid, why = query.GetTopology().Validate()
        if not valid:
            raise self.error(f"the Skeleton {prim.GetPath()}'s joints: {why}")
        rest = _columns(query.ComputeJointLocalTransforms(self.default, True))
        bind = _columns(query.GetJointWorldBindTransforms())
        if not bound and not len(bind):
            bind = _columns(query.ComputeJointSkelTransforms(self.default, True))
        if len(rest) != len(joints) or len(bind) != len(joints):
            raise self.error(
                f"the Skeleton {prim.GetPath()} has {len(joints)} joints but "
                f"{len(rest)} rest and {len(bind)} bind transforms"
            )
        first = len(nodes.names)
        names = [str(name) for name in query.GetSkeleton().GetJointNamesAttr().Get() or []]
        if len(names) != len(joints):  # none, or not one a joint: the paths' last names
            names = [joint.rsplit("/", 1)[-1] for joint in joints]
        for k, joint in enumerate(joints):
            parent = skel_node if parents[k] < 0 else first + parents[k]
            nodes.add(names[k], parent, rest[k], world @ bind[k], (skel_path, joint))
        nodes.settle()  # a joint that is no TRS is refused before its meshes are read
        return first, world

    def _read_mesh(
        self, target, order: dict[str, int], first: int, skel_world: np.ndarray
    ) -> _Part:
        """One skinned mesh, its points at bind in the world."""
        prim = target.GetPrim()
        name = str(prim.GetPath())
        mesh = self.pxr.UsdGeom.Mesh(prim)
        points = np.array(mesh.GetPointsAttr().Get(self.default), dtype=np.float64)
        points = points.reshape(-1, 3)
        faces = self._faces(mesh, name, len(points))
        found = target.ComputeVaryingJointInfluences(len(points), self.default)
        if not found or found[0] is None:
            raise self.error(f"{name}: its skel:jointIndices / jointWeights cannot be read")
        indices, weights = found
        width = target.GetNumInfluencesPerComponent()
        indices = np.array(indices, dtype=np.int64).reshape(len(points), width)
        weights = np.array(weights, dtype=np.float64).reshape(len(points), width)
        own = target.GetJointOrder()
        if own:  # the mesh's own joint list: its indices name those
            missing = [str(j) for j in own if str(j) not in order]
            if missing:
                raise self.error(f"{name}: skel:joints names {missing[0]}, not a joint")
            columns = np.array([order[str(j)] for j in own], dtype=np.int64)
        else:
            columns = np.arange(len(order), dtype=np.int64)
        if indices.size and (indices.min() < 0 or indices.max() >= len(columns)):
            raise self.error(
                f"{name}: skel:jointIndices go beyond its {len(columns)} joints "
                f"({indices.min()}..{indices.max()})"
            )
        geom_bind = _columns(target.GetGeomBindTransform(self.default))[0]
        placed = skel_world @ geom_bind
        deltas = _blend_shapes(self, target, name, len(points))
        if deltas is not None:  # offsets in the mesh's space: only the linear part moves them
            deltas = (deltas @ placed[:3, :3].T).astype(np.float32)
        points = points @ placed[:3, :3].T + placed[:3, 3]
        method = self.pxr.UsdSkel.BindingAPI(prim).GetSkinningMethodAttr().Get()
        skinning = _SKINNING_METHODS.get(str(method), "lbs")  # UsdSkel's fallback: linear
        return _Part(name, points, faces, columns[indices] + first, weights, deltas, skinning)

    def _read_rigid_mesh(self, nodes: _Nodes, prim, above: int) -> _Part:
        """A mesh no skeleton skins: its points in the world on a node of its own."""
        name = str(prim.GetPath())
        world = self.world(prim)
        node = nodes.add(prim.GetName(), above, world, world, (name, ""))
        nodes.settle()  # a node that is no TRS is refused by its name
        mesh = self.pxr.UsdGeom.Mesh(prim)
        points = np.array(mesh.GetPointsAttr().Get(self.default) or [], dtype=np.float64)
        points = points.reshape(-1, 3) @ world[:3, :3].T + world[:3, 3]
        faces = self._faces(mesh, name, len(points))
        columns = np.full((len(points), 1), node, dtype=np.int64)
        return _Part(name, points, faces, columns, np.ones((len(points), 1)), None)

    def world(self, prim) -> np.ndarray:
        """(4, 4) column-vector local-to-world transform of ``prim`` at the reading time."""
        xform = self.pxr.UsdGeom.Xformable(prim)
        return _columns(xform.ComputeLocalToWorldTransform(self.default))[0]

    def _faces(self, mesh, name: str, count: int) -> np.ndarray:
        """(T, 3) triangle fans of the mesh's polygons."""
        counts = np.array(mesh.GetFaceVertexCountsAttr().Get(self.default) or [], np.int64)
        indices = np.array(mesh.GetFaceVertexIndicesAttr().Get(self.default) or [], np.int64)
        if counts.sum() != len(indices) or np.any(counts < 0):
            raise self.error(
                f"{name}: faceVertexCounts sum to {counts.sum()}, "
                f"but there are {len(indices)} faceVertexIndices"
            )
        if len(indices) and (indices.min() < 0 or indices.max() >= count):
            raise self.error(f"{name}: faceVertexIndices go beyond its {count} points")
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
        fans = np.maximum(counts - 2, 0)
        base = np.repeat(starts, fans)
        step = np.arange(fans.sum()) - np.repeat(np.cumsum(fans) - fans, fans) + 1
        faces = np.stack([indices[base], indices[base + step], indices[base + step + 1]], 1)
        orientation = mesh.GetOrientationAttr().Get(self.default)
        if str(orientation) == self.pxr.UsdGeom.Tokens.leftHanded:
            faces = faces[:, ::-1]
        return np.ascontiguousarray(faces.reshape(-1, 3))


@dataclass
class _Part:
    """One mesh as read: (n, 3) points, (T, 3) faces, (n, K) joint columns and weights,
    (M, n, 3) blend shape offsets or None, the skinning it asks for."""

    name: str
    points: np.ndarray
    faces: np.ndarray
    columns: np.ndarray
    weights: np.ndarray
    deltas: np.ndarray | None
    skinning: str = "lbs"


def _blend_shapes(reader: _UsdReader, target, name: str, count: int) -> np.ndarray | None:
    """(M, n, 3) offsets of the mesh's ``skel:blendShapes`` in its own space, in the
    order it names them (None without any); sparse ones (``pointIndices``) scattered.
    A shape with inbetweens is left out: its offsets stay zero."""
    if not target.HasBlendShapes():
        return None
    UsdSkel = reader.pxr.UsdSkel
    binding = UsdSkel.BindingAPI(target.GetPrim())
    names = list(binding.GetBlendShapesAttr().Get() or [])
    paths = binding.GetBlendShapeTargetsRel().GetTargets()
    if len(names) != len(paths):
        raise reader.error(f"{name}: {len(names)} skel:blendShapes, {len(paths)} targets")
    deltas = np.zeros((len(names), count, 3))
    for k, path in enumerate(paths):
        shape = UsdSkel.BlendShape(reader.stage.GetPrimAtPath(path))
        if not shape:
            raise reader.error(f"{name}: its blend shape target {path} is not a BlendShape")
        if shape.GetInbetweens():
            continue
        offsets = np.array(shape.GetOffsetsAttr().Get() or [], dtype=np.float64).reshape(-1, 3)
        indices_attr = shape.GetPointIndicesAttr()
        if indices_attr.HasAuthoredValue():
            indices = np.array(indices_attr.Get(), dtype=np.int64)
        else:
            indices = np.arange(count)
        if len(indices) != len(offsets) or np.any((indices < 0) | (indices >= count)):
            raise reader.error(f"{path}: its offsets do not fit the mesh's {count} points")
        deltas[k, indices] = offsets
    return deltas


def _merged(parts: list[_Part], num_columns: int) -> tuple[Mesh, Influences, tuple]:
    """One Mesh of the parts (one MeshPart each), their Influences and morph targets
    (one set per part with blend shapes, ``node`` its part's index, default weights 0)."""
    width = max(part.columns.shape[1] for part in parts)
    runs, offset, face_offset, faces, morphs = [], 0, 0, [], []
    for index, part in enumerate(parts):
        count, triangles = len(part.points), len(part.faces)
        runs.append(
            MeshPart(part.name, offset, offset + count, face_offset, face_offset + triangles)
        )
        faces.append(part.faces + offset)
        if part.deltas is not None:
            weights = np.zeros(len(part.deltas))
            morphs.append(MorphTargets(index, offset, offset + count, part.deltas, weights))
        offset, face_offset = offset + count, face_offset + triangles
    influences = Influences(
        joined([padded(part.columns, width) for part in parts]),
        joined([padded(part.weights, width) for part in parts]),
        num_columns,
    )
    mesh = Mesh(joined([part.points for part in parts]), joined(faces), runs, copy=False)
    return mesh, influences, tuple(morphs)


def is_usd(path: str | os.PathLike) -> bool:
    """Whether ``path`` names a USD file (by its suffix, any case)."""
    return os.fspath(path).lower().endswith(USD_SUFFIXES)


# This module's entries of the rig loaders (``rig_files.RIG_LOADERS``), by suffix.
RIG_LOADERS = dict.fromkeys(USD_SUFFIXES, read_usd)
