"""Skinned FBX rigs (.fbx, binary or ASCII) as Rigs, read with the ufbx loader.

- The skeleton holds the skin clusters' bone nodes (in the order the file lists its
  clusters), the rigid meshes' nodes, then every ancestor up to the scene root (ufbx's
  root node itself, an identity, is left out; several top nodes get one node of ours
  above them, "scene"). All but the bones are ``is_joint = False``; a rigid mesh's
  node carries its part's weight, as in glTF.
- Rest pose: a bone's bind matrix (its cluster's ``bind_to_world``, else the file's
  bind pose), else its parent's rest times its default local transform. The file's
  units and axes are kept: a Mixamo armature scaled 0.01 stays so. ``rig.up_axis`` is
  "y" or "z" when the file's axis settings put +Y or +Z up (the views' default), and
  ``rig.meters_per_unit`` its unit scale.
- Skinning is ufbx's: ``world = sum_j w_j W_j geometry_to_bone_j v`` for geometry
  points v. The mesh's points are its bind-time world points ``G v`` (G: its first
  cluster's ``geometry_to_world``, which includes the node's geometry transform), so
  ``IBM_j = geometry_to_bone_j inv(G)``. A rigid mesh is ``W_node geometry_to_node v``.
- Blend shapes become ``rig.morph_targets``: one set per mesh that has any, ``node`` its
  part's index, one target per shape of each channel (in the file's order), its offsets
  (times the shape's per-point weights) moved by the mesh's to-world linear part. The
  default weights are ufbx's effective weights at each channel's DeformPercent (a
  channel's in-between shapes included), and are in the rest points.
- ``rig.skinning_method`` is what the skin deformers ask for (FBX's SkinningType:
  "Linear" and "Rigid" are "lbs", "DualQuaternion" "dqs", "Blend" (a per-point mix of
  the two, not read) "blended"); None for a file of rigid meshes only.
- ``rig.source_nodes`` holds each skeleton node's index in ufbx's ``scene.nodes``
  (-1: "scene"), by which ``fbx_animation`` finds the nodes its stacks move.
- ufbx runs in a child process (``fbx_process``: its 0.0.5 bindings corrupt the heap
  when a scene is freed); the child copies every value into numpy, keeping every
  wrapper it touches alive, and the values come back as arrays.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import RigFormatError
from ..model.mesh import Mesh, MeshPart
from ..model.morph import MorphTargets
from ..model.rig import Rig, file_skinning_method
from ..model.skeleton import Skeleton
from ..model.transforms import matrix_to_quaternion
from .fbx_process import read_scene
from .files import UnreadableFile
from .gltf_scene import _unique

FBX_SUFFIXES = (".fbx",)


@dataclass
class FbxNode:
    """One file node: its name, parent (index into the file's nodes, -1: none) and
    (4, 4) default transforms; ``geometry`` (4, 4): geometry to node; whether it is a
    bone (a LimbNode)."""

    name: str
    parent: int
    to_parent: np.ndarray
    to_world: np.ndarray
    geometry: np.ndarray
    is_bone: bool = False


@dataclass
class FbxCluster:
    """One skin cluster: its bone's node index, (k,) vertices and weights, (4, 4)
    geometry_to_bone, bind_to_world and geometry_to_world."""

    bone: int
    vertices: np.ndarray
    weights: np.ndarray
    geometry_to_bone: np.ndarray
    bind_to_world: np.ndarray
    geometry_to_world: np.ndarray


@dataclass
class FbxShape:
    """One blend shape, a keyframe of a blend channel: (n, 3) offsets of the mesh's
    geometry points (its per-point weights applied; zero where it moves none), its
    default weight (ufbx's effective weight at the channel's DeformPercent), and whether
    it is one of several shapes of its channel (in-betweens)."""

    offsets: np.ndarray
    default: float
    in_between: bool


@dataclass
class FbxMesh:
    """One mesh node: (n, 3) geometry points, (T, 3) triangles, its clusters (none:
    rigid), its blend shapes and its skin deformers' method (None: no skin)."""

    node: int
    points: np.ndarray
    triangles: np.ndarray
    clusters: list[FbxCluster]
    shapes: list[FbxShape] = field(default_factory=list)
    skinning: str | None = None

    def rest_geometry(self) -> np.ndarray:
        """(n, 3) geometry points with the default blend shape weights applied."""
        points = self.points
        for shape in self.shapes:
            if shape.default != 0:
                points = points + shape.default * shape.offsets
        return points

    def unweighted(self) -> np.ndarray:
        """(n,) bool: the points no cluster weights, which stay with the mesh's node (as
        ufbx and Blender leave them); all of a rigid mesh's."""
        weighted = np.zeros(len(self.points), bool)
        for cluster in self.clusters:
            vertices, weights = cluster.vertices, cluster.weights
            if len(vertices) == len(weights):  # else the rig refuses the cluster
                named = (vertices >= 0) & (vertices < len(weighted)) & (weights != 0)
                weighted[vertices[named]] = True
        return ~weighted


@dataclass
class FbxScene:
    """Everything the rig needs of a file, as plain numpy values."""

    nodes: list[FbxNode] = field(default_factory=list)
    meshes: list[FbxMesh] = field(default_factory=list)
    bind_pose: dict[int, np.ndarray] = field(default_factory=dict)  # node -> (4, 4) world
    up_axis: str | None = None  # "y" or "z" where the file's axes say +Y or +Z is up
    meters_per_unit: float | None = None


def read_fbx(path: str | os.PathLike, skin: int | None = None) -> Rig:
    """The rig of every mesh of an FBX file, skinned or rigid (see the module's notes);
    ``skin`` can only be None or 0. Raises RigFormatError."""
    if skin not in (None, 0):
        raise RigFormatError(path, None, f"an FBX file is read as one rig, not skin {skin}")
    path = Path(path)
    if not path.is_file():
        raise UnreadableFile(path, "a folder, not a file" if path.is_dir() else "no such file")
    scene = _extract(path)
    if not scene.meshes:
        raise RigFormatError(path, None, "the file has no mesh: there is nothing to show")
    try:
        return _Builder(scene).rig(path.stem)
    except ValueError as error:  # values the float32 kernels or the skeleton refuse
        raise RigFormatError(path, None, str(error)) from None


def read_fbx_skeleton(path: str | os.PathLike) -> tuple[Skeleton, tuple[int, ...]] | None:
    """The skeleton of an FBX file without meshes (a Mixamo animation "without skin")
    and each of its nodes' index in the file's nodes (-1: "scene", ours), as
    ``rig.source_nodes`` holds them; None for a file with meshes (``read_fbx`` reads
    it). The joints are the file's bones, else (no bone) every node; their ancestors
    join as non-joints. The rest is the file's bind pose where it has one, else the
    nodes' default transforms. Raises RigFormatError."""
    path = Path(path)
    if not path.is_file():
        raise UnreadableFile(path, "a folder, not a file" if path.is_dir() else "no such file")
    scene = _extract(path)
    if scene.meshes:
        return None
    if len(scene.nodes) < 2:  # ufbx's root alone
        raise RigFormatError(path, None, "the file has no nodes: there is no skeleton")
    try:
        return _Builder(scene).skeleton_only()
    except ValueError as error:
        raise RigFormatError(path, None, str(error)) from None


def _matrix(m) -> np.ndarray:
    """A ufbx Matrix (four column Vec3s) as a (4, 4) float64 array."""
    out = np.eye(4)
    out[:3, :4] = np.array(m, dtype=np.float64).T
    return out


def _extract(path: Path) -> FbxScene:
    """The file's nodes, meshes and bind pose, copied out of ufbx."""
    return read_scene(path, _copy_scene)


# ufbx.CoordinateAxis values of +Y and +Z: the up axes the views know.
_UP_AXES = {2: "y", 4: "z"}


def _copy_scene(scene, keep: list) -> FbxScene:
    import ufbx

    out = FbxScene()
    settings = scene.settings
    axes = settings.axes
    keep.extend((settings, axes))
    out.up_axis = _UP_AXES.get(int(axes.up))
    out.meters_per_unit = float(settings.unit_meters)
    nodes = list(scene.nodes)
    keep.extend(nodes)
    index = {node.typed_id: k for k, node in enumerate(nodes)}
    for node in nodes:
        parent = node.parent
        keep.append(parent)
        out.nodes.append(
            FbxNode(
                node.name,
                -1 if parent is None else index[parent.typed_id],
                _matrix(node.node_to_parent),
                _matrix(node.node_to_world),
                _matrix(node.geometry_to_node),
                node.attrib_type == ufbx.ElementType.BONE,
            )
        )
    for pose in list(scene.poses):
        keep.append(pose)
        if not pose.is_bind_pose:
            continue
        for bone_pose in list(pose.bone_poses):
            bone = bone_pose.bone_node
            keep.extend((bone_pose, bone))
            out.bind_pose.setdefault(index[bone.typed_id], _matrix(bone_pose.bone_to_world))
    for k, node in enumerate(nodes):
        mesh = node.mesh
        keep.append(mesh)
        if mesh is not None:
            out.meshes.append(_copy_mesh(k, mesh, index, keep))
    return out


def _array(values, dtype: type, keep: list) -> np.ndarray:
    """A numpy copy of a ufbx list (kept in ``keep``): through its buffer where it has
    one (Vec3List, FaceList, RealList: one memcpy), else element by element
    (Uint32List); a Python object per element costs ten times the whole file's parse."""
    keep.append(values)
    try:
        with memoryview(values) as view:
            return np.array(view, dtype=dtype)
    except TypeError:  # no buffer protocol
        return np.fromiter(values, dtype=dtype, count=len(values))


# ufbx's skinning methods (``ufbx.SkinningMethod``, by value) as ``Rig.skinning_method``
# names: FBX's "Rigid" is linear blending of one bone per point, which LBS is.
SKINNING_METHODS = {0: "lbs", 1: "lbs", 2: "dqs", 3: "blended"}


def _copy_mesh(node: int, mesh, index: dict[int, int], keep: list) -> FbxMesh:
    points = _array(mesh.vertices, np.float64, keep).reshape(-1, 3)
    corners = _array(mesh.vertex_indices, np.int64, keep)
    faces = _array(mesh.faces, np.int64, keep).reshape(-1, 2)
    clusters = []
    deformers = list(mesh.skin_deformers)
    keep.extend(deformers)
    methods = [SKINNING_METHODS.get(int(d.skinning_method), "lbs") for d in deformers]
    for deformer in deformers:
        found = list(deformer.clusters)
        keep.extend(found)
        for cluster in found:
            bone = cluster.bone_node
            keep.append(bone)
            if bone is None:
                continue  # a cluster without a bone moves nothing
            clusters.append(
                FbxCluster(
                    index[bone.typed_id],
                    _array(cluster.vertices, np.int64, keep),
                    _array(cluster.weights, np.float64, keep),
                    _matrix(cluster.geometry_to_bone),
                    _matrix(cluster.bind_to_world),
                    _matrix(cluster.geometry_to_world),
                )
            )
    shapes = _copy_shapes(mesh, len(points), keep)
    triangles = _triangles(corners, faces, len(points))
    method = file_skinning_method(methods) if clusters else None
    return FbxMesh(node, points, triangles, clusters, shapes, method)


def blend_channels(mesh, keep: list) -> list:
    """The mesh's blend channels, in the order its blend deformers list them."""
    channels = []
    deformers = list(mesh.blend_deformers)
    keep.extend(deformers)
    for deformer in deformers:
        found = list(deformer.channels)
        keep.extend(found)
        channels.extend(found)
    return channels


def _copy_shapes(mesh, count: int, keep: list) -> list[FbxShape]:
    """Every shape of every blend channel of ``mesh`` (``count`` points)."""
    out = []
    for channel in blend_channels(mesh, keep):
        keyframes = list(channel.keyframes)
        keep.extend(keyframes)
        for keyframe in keyframes:
            shape = keyframe.shape
            keep.append(shape)
            offsets = np.zeros((count, 3))
            vertices = _array(shape.offset_vertices, np.int64, keep)
            moved = _array(shape.position_offsets, np.float64, keep).reshape(-1, 3)
            weights = _array(shape.offset_weights, np.float64, keep)
            if len(weights) == len(moved):  # per-point weights (a Blender key's group)
                moved = moved * weights[:, None]
            if (
                len(vertices) != len(moved)
                or len(weights) not in (0, len(moved))
                or (len(vertices) and (vertices.min() < 0 or vertices.max() >= count))
            ):
                raise ValueError(f"the blend shape {shape.name!r} names a vertex the mesh lacks")
            offsets[vertices] = moved
            out.append(FbxShape(offsets, float(keyframe.effective_weight), len(keyframes) > 1))
    return out


def _triangles(corners: np.ndarray, faces: np.ndarray, count: int) -> np.ndarray:
    """(T, 3) fan triangles of polygons ``faces`` (F, 2) (first corner, corner count)
    over ``corners`` (vertex of each corner); points and lines give none."""
    faces = faces[faces[:, 1] >= 3]
    fans = faces[:, 1] - 2
    first = np.repeat(faces[:, 0], fans)
    step = np.arange(len(first)) - np.repeat(np.cumsum(fans) - fans, fans) + 1
    triangles = corners[np.stack([first, first + step, first + step + 1], axis=1)]
    if triangles.size and (triangles.min() < 0 or triangles.max() >= count):
        raise ValueError("a face names a vertex the mesh does not have")
    return triangles.reshape(-1, 3)


def _decompose(matrices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(J, 3) translations, (J, 4) (x, y, z, w) rotations and (J, 3) scales of (J, 4, 4)
    TRS matrices, all at once (shear, which FBX's scale inheritance can make, is dropped:
    the rotation is the nearest)."""
    linear = matrices[:, :3, :3]
    scale = np.linalg.norm(linear, axis=1)
    scale[:, 0] *= np.where(np.linalg.det(linear) < 0, -1.0, 1.0)
    if not np.all(scale != 0):
        raise ValueError("a node has a zero scale")
    u, _, vt = np.linalg.svd(linear / scale[:, None, :])
    return matrices[:, :3, 3].copy(), matrix_to_quaternion(u @ vt), scale


class _Builder:
    """The Rig of an FbxScene: skeleton nodes, their rest, the mesh and its weights."""

    def __init__(self, scene: FbxScene) -> None:
        self.scene = scene
        self.order: list[int] = []  # file nodes of the skeleton
        self.position: dict[int, int] = {}
        self.joints: set[int] = set()
        self._set_ibms: set[int] = set()  # skeleton columns whose IBM a cluster gave

    def _add(self, node: int) -> None:
        if node not in self.position:
            self.position[node] = len(self.order)
            self.order.append(node)

    def _collect(self) -> None:
        nodes = self.scene.nodes
        for mesh in self.scene.meshes:
            for cluster in mesh.clusters:
                self._add(cluster.bone)
        self.joints = set(self.order)
        for mesh in self.scene.meshes:
            if mesh.unweighted().any():
                self._add(mesh.node)
        for node in list(self.order):
            parent = nodes[node].parent
            while parent != -1 and nodes[parent].parent != -1 and parent not in self.position:
                self._add(parent)
                parent = nodes[parent].parent

    def _rest_world(self) -> np.ndarray:
        """(J, 4, 4) rest world transforms of the skeleton's nodes, parents first."""
        nodes = self.scene.nodes
        # Only the bones and their ancestors take the bind pose: Blender also lists a
        # bone-parented mesh there, at its world in the pose of the export, not at rest.
        armature = set()
        for joint in self.joints:
            while joint != -1 and joint not in armature:
                armature.add(joint)
                joint = nodes[joint].parent
        bind = {node: m for node, m in self.scene.bind_pose.items() if node in armature}
        for mesh in reversed(self.scene.meshes):  # the first cluster of a bone wins
            for cluster in reversed(mesh.clusters):
                bind[cluster.bone] = cluster.bind_to_world
        world: dict[int, np.ndarray] = {}

        def rest(node: int) -> np.ndarray:
            if node not in world:
                parent = nodes[node].parent
                if node in bind:
                    world[node] = bind[node]
                elif parent == -1 or nodes[parent].parent == -1:
                    world[node] = nodes[node].to_world
                else:
                    world[node] = rest(parent) @ nodes[node].to_parent
            return world[node]

        return np.stack([rest(node) for node in self.order])

    def _skeleton(self, world: np.ndarray) -> Skeleton:
        nodes = self.scene.nodes
        parents = [self.position.get(nodes[n].parent, -1) for n in self.order]
        names = [nodes[n].name or f"node {n}" for n in self.order]
        is_joint = [n in self.joints for n in self.order]
        if parents.count(-1) > 1:  # a static mesh beside the armature: one root above
            parents = [len(parents) if p == -1 else p for p in parents] + [-1]
            names.append("scene")
            is_joint.append(False)
            world = np.concatenate([world, np.eye(4)[None]])
        local = [
            w if p == -1 else np.linalg.solve(world[p], w)
            for w, p in zip(world, parents, strict=True)
        ]
        offsets, rotations, scales = _decompose(np.stack(local))
        return Skeleton(
            offsets,
            parents,
            _unique(names),
            rest_rotations=rotations,
            rest_scales=scales,
            is_joint=is_joint,
        )

    def skeleton_only(self) -> tuple[Skeleton, tuple[int, ...]]:
        """The skeleton of a scene without meshes and its nodes' file indices."""
        nodes = self.scene.nodes
        bones = [k for k, node in enumerate(nodes) if node.is_bone]
        for node in bones or [k for k, node in enumerate(nodes) if node.parent != -1]:
            self._add(node)
        self._collect()  # the ancestors
        skeleton = self._skeleton(self._rest_world())
        return skeleton, self._sources(skeleton)

    def _sources(self, skeleton: Skeleton) -> tuple[int, ...]:
        """The file node of each skeleton node (-1: "scene", ours), for its animations."""
        return (*self.order, *[-1] * (skeleton.num_joints - len(self.order)))

    def rig(self, name: str) -> Rig:
        self._collect()
        world = self._rest_world()
        skeleton = self._skeleton(world)
        ibms = np.linalg.inv(skeleton.rest_world_transforms)
        points, faces, parts, rows, columns, values, morphs = [], [], [], [], [], [], []
        start = face_start = 0
        for index, mesh in enumerate(self.scene.meshes):
            to_world = self._mesh_to_world(mesh, world)
            geometry = mesh.rest_geometry()
            self._bind_mesh(mesh, ibms, to_world, rows, columns, values, start)
            points.append(geometry @ to_world[:3, :3].T + to_world[:3, 3])
            faces.append(mesh.triangles + start)
            count, triangles = len(geometry), len(mesh.triangles)
            node_name = self.scene.nodes[mesh.node].name or f"node {mesh.node}"
            parts.append(
                MeshPart(node_name, start, start + count, face_start, face_start + triangles)
            )
            if mesh.shapes:
                morphs.append(_morph_targets(mesh.shapes, index, start, to_world))
            start, face_start = start + count, face_start + triangles
        import scipy.sparse  # here, not at import: start-up does without it

        weights = scipy.sparse.csr_matrix(
            (np.concatenate(values), (np.concatenate(rows), np.concatenate(columns))),
            shape=(start, skeleton.num_joints),
        )
        mesh = Mesh(np.concatenate(points), np.concatenate(faces), parts, copy=False)
        rig = Rig(skeleton, mesh, weights, name, inverse_bind_matrices=ibms)
        rig.source_nodes = self._sources(skeleton)
        rig.morph_targets = tuple(morphs)
        rig.skinning_method = file_skinning_method(mesh.skinning for mesh in self.scene.meshes)
        rig.up_axis, rig.meters_per_unit = self.scene.up_axis, self.scene.meters_per_unit
        return rig

    def _mesh_to_world(self, mesh: FbxMesh, world: np.ndarray) -> np.ndarray:
        """(4, 4): the mesh's geometry points to its rest points in the world."""
        if mesh.clusters:
            return mesh.clusters[0].geometry_to_world
        return world[self.position[mesh.node]] @ self.scene.nodes[mesh.node].geometry

    def _bind_mesh(self, mesh: FbxMesh, ibms, to_world, rows, columns, values, start: int):
        """Append the mesh's weights (rows offset by ``start``) and set its bones' IBMs
        (the first mesh's, for a bone several weight)."""
        geometry = mesh.points
        if not mesh.clusters:
            rows.append(start + np.arange(len(geometry)))
            columns.append(np.full(len(geometry), self.position[mesh.node]))
            values.append(np.ones(len(geometry)))
            return
        from_world = np.linalg.inv(to_world)
        unweighted = np.flatnonzero(mesh.unweighted())
        if len(unweighted):  # on the mesh's node, whose IBM is its rest's inverse
            rows.append(start + unweighted)
            columns.append(np.full(len(unweighted), self.position[mesh.node]))
            values.append(np.ones(len(unweighted)))
        for cluster in mesh.clusters:
            column = self.position[cluster.bone]
            if column not in self._set_ibms:
                ibms[column] = cluster.geometry_to_bone @ from_world
                self._set_ibms.add(column)
            if len(cluster.vertices) != len(cluster.weights) or (
                len(cluster.vertices) and cluster.vertices.max() >= len(geometry)
            ):
                bone = self.scene.nodes[cluster.bone].name
                raise ValueError(f"the skin cluster of {bone!r} names a vertex the mesh lacks")
            rows.append(start + cluster.vertices)
            columns.append(np.full(len(cluster.vertices), column))
            values.append(cluster.weights)


def _morph_targets(shapes: list[FbxShape], part: int, start: int, to_world) -> MorphTargets:
    """The morph targets of one mesh's shapes, vertices from ``start``, offsets moved by
    ``to_world``'s (4, 4) linear part."""
    deltas = np.stack([shape.offsets for shape in shapes]) @ to_world[:3, :3].T
    count = deltas.shape[1]
    defaults = np.array([shape.default for shape in shapes])
    return MorphTargets(part, start, start + count, deltas.astype(np.float32), defaults)


# This module's entries of the rig loaders (``rig_files.RIG_LOADERS``), by suffix.
RIG_LOADERS = dict.fromkeys(FBX_SUFFIXES, read_fbx)
