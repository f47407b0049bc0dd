"""Skinned glTF 2.0 rigs (.gltf and .glb) as Rigs, as the specification defines them.

- By default the rig is the whole scene (``scene``, else scene 0, else every root):
  every mesh node, skinned by its own skin or, without one, rigidly with its node
  (weight 1 on that node: world = G_node v). ``skin=K`` reads only skin K's meshes.
- The skeleton holds the skins' joints, the first skin's in its order (so weight
  column j is ``skins[K].joints[j]`` when one skin is read), the rigid parts' nodes,
  then every ancestor up to the scene root: the joints' world transforms include
  them (glTF issue #1784). All but the skins' joints are marked ``is_joint = False``
  (a rigid part's node carries the part's weight). Several roots (a static mesh
  beside the armature) get one node of ours above them, "scene".
- Each skin keeps its own inverse bind matrices: ``gltf_scene.bind`` moves a skin's
  points where its matrices differ from the rig's by one offset, or gives it binding
  nodes (children of the joints, named "j1 (skin 2)") where they differ joint by joint.
  ``rig.source_nodes`` is -1 for those nodes of ours.
- The skinned mesh node's own transform is ignored (spec 3.7.3); every mesh node and
  each of its primitives is merged into one Mesh whose ``parts`` remember them.
  Strips and fans become triangles; points and lines add their vertices (skinned and
  coloured like any) but no faces.
- Default morph weights (the node's, else the mesh's) are applied before skinning; the
  targets' offsets stay on the rig (``rig.morph_targets``) for animated weights.
- Skinning is ``sum_j w_j * G_joint_j * IBM_j * v``: G from the node graph, the IBMs from
  the file (identity when absent).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from .. import native
from ..model.morph import MorphTargets
from ..model.rig import Rig
from ..model.transforms import matrix_to_quaternion
from .gltf_container import GltfDocument
from .gltf_scene import ReadPart, SceneRig, joined, padded

GLTF_SUFFIXES = (".gltf", ".glb")
SUPPORTED_REQUIRED_EXTENSIONS = {"KHR_mesh_quantization"}
TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN = 4, 5, 6
POINTS_AND_LINES = (0, 1, 2, 3)  # their vertices are skinned, but they make no faces
# Quaternions this far from unit length are renormalised (float32 exporters); further
# off, the file is wrong.
QUATERNION_TOLERANCE = 1e-3
FLOAT32_MAX = float(np.finfo(np.float32).max)
JSON_NUMBERS = {int, float}


@dataclass(frozen=True)
class GltfSkin:
    """One skin of a file: its index (None: the whole scene), name, joint count and
    skinned vertex count; ``skeleton``: the lowest index of the skins it shares joints
    with, directly or through others (skins of one skeleton), None for the scene."""

    index: int | None
    name: str
    num_joints: int
    num_vertices: int
    skeleton: int | None = None


def gltf_skins(path: str | os.PathLike) -> list[GltfSkin]:
    """What a .gltf or .glb offers to open: first the whole scene (index None: every
    mesh node, its joints and rigid parts' nodes counted), then each skin. Raises
    RigFormatError."""
    return _Reader(GltfDocument(path)).skins()


def read_gltf(path: str | os.PathLike, skin: int | None = None) -> Rig:
    """The rig of skin ``skin``'s meshes, or by default of the whole scene: every mesh
    node, skinned or rigid (see the module's notes).

    Raises RigFormatError naming the file and the JSON location at fault.
    """
    return _Reader(GltfDocument(path)).rig(skin)


@dataclass
class _Node:
    """A node's rest TRS and parent, checked."""

    translation: np.ndarray
    rotation: np.ndarray
    scale: np.ndarray
    parent: int


class _Reader:
    def __init__(self, doc: GltfDocument) -> None:
        self.doc = doc
        required = doc.get(doc.json, "extensionsRequired", list, "", [])
        for k, name in enumerate(required):
            if name not in SUPPORTED_REQUIRED_EXTENSIONS:
                raise doc.error(
                    f"extensionsRequired[{k}]", f"the extension {name!r} is not supported"
                )
        self.quantized = "KHR_mesh_quantization" in required
        self.nodes = self._nodes()
        self.node_specs = doc.items("nodes")
        self._joint_lists: dict[int, list[int]] = {}
        self._skin_ibms: dict[int, np.ndarray] = {}
        self._mesh_node_list: list[tuple[int, int, int | None]] | None = None

    # --- the node graph ---------------------------------------------------------------

    def _nodes(self) -> list[_Node]:
        doc = self.doc
        specs = doc.items("nodes")
        parents = [-1] * len(specs)
        for index, spec in enumerate(specs):
            where = f"nodes[{index}]"
            children = doc.get(spec, "children", list, where, [])
            for k, child in enumerate(children):
                if isinstance(child, bool) or not isinstance(child, int):
                    raise doc.error(f"{where}.children[{k}]", f"{child!r:.40} is not an index")
                if not 0 <= child < len(specs):
                    raise doc.error(f"{where}.children[{k}]", f"{child} is not a node index")
                if child == index:
                    raise doc.error(f"{where}.children[{k}]", "a node cannot be its own child")
                if parents[child] != -1:
                    raise doc.error(
                        f"{where}.children[{k}]",
                        f"node {child} already has parent {parents[child]}",
                    )
                parents[child] = index
        # A cycle has no root above it. Each walk up stops at a node already known to
        # reach a root, so a deep chain costs its length once, not once per node.
        rooted = [False] * len(specs)
        for index in range(len(specs)):
            seen, current = set(), index
            while current != -1 and not rooted[current]:
                if current in seen:
                    raise doc.error(f"nodes[{index}]", "the node hierarchy has a cycle")
                seen.add(current)
                current = parents[current]
            for node in seen:
                rooted[node] = True
        return [self._node(index, spec, parents[index]) for index, spec in enumerate(specs)]

    def _node(self, index: int, spec: dict, parent: int) -> _Node:
        doc, where = self.doc, f"nodes[{index}]"
        if "matrix" in spec:
            matrix = self._numbers(spec, "matrix", 16, where).reshape(4, 4).T  # column-major
            translation, rotation, scale = self._decompose(matrix, f"{where}.matrix")
        else:
            translation = self._numbers(spec, "translation", 3, where, [0.0, 0.0, 0.0])
            rotation = self._numbers(spec, "rotation", 4, where, [0.0, 0.0, 0.0, 1.0])
            scale = self._numbers(spec, "scale", 3, where, [1.0, 1.0, 1.0])
            norm = math.sqrt(rotation @ rotation)  # np.linalg.norm's sum, without its overhead
            if abs(norm - 1.0) > QUATERNION_TOLERANCE:
                raise doc.error(f"{where}.rotation", f"{rotation} is not a unit quaternion")
            rotation = rotation / norm
        if not scale.all():
            raise doc.error(where, f"scale {scale} has a zero: it collapses its subtree")
        return _Node(translation, rotation, scale, parent)

    def _numbers(self, spec, key, count, where, default=None) -> np.ndarray:
        if default is not None and key not in spec:  # ours: no need to check it
            return np.array(default, dtype=np.float64)
        values = self.doc.get(spec, key, list, where, default)
        # glTF numbers are float32 (spec 3.3): larger ones are a broken file. Checked in
        # Python (JSON gives exact ints and floats; not bools), before numpy sees them;
        # by type, then size (NaN is never within), each in one C-level pass.
        if (
            len(values) != count
            or not set(map(type, values)) <= JSON_NUMBERS
            or not all(map(FLOAT32_MAX.__ge__, map(abs, values)))
        ):
            raise self.doc.error(f"{where}.{key}", f"expected {count} finite float32 numbers")
        return np.array(values, dtype=np.float64)

    def _decompose(self, matrix: np.ndarray, where: str):
        """TRS of a node matrix, which the spec requires to be decomposable."""
        if not np.allclose(matrix[3], [0.0, 0.0, 0.0, 1.0]):
            raise self.doc.error(where, "the last row must be 0 0 0 1")
        linear = matrix[:3, :3]
        scale = np.linalg.norm(linear, axis=0)
        if np.linalg.det(linear) < 0:
            scale[0] = -scale[0]
        if not np.all(scale != 0):
            raise self.doc.error(where, "the matrix has a zero scale")
        rotation = linear / scale
        if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-4):
            raise self.doc.error(where, "the matrix has shear: it is not a TRS")
        return matrix[:3, 3].copy(), matrix_to_quaternion(rotation[None])[0], scale

    # --- skins and meshes ------------------------------------------------------------

    def skins(self) -> list[GltfSkin]:
        """The whole scene (index None), then every skin of the file. Linear in nodes,
        meshes and primitives."""
        doc = self.doc
        by_skin: dict[int | None, list[int]] = {}
        for _node, mesh, skin in self._mesh_nodes():
            by_skin.setdefault(skin, []).append(mesh)
        scene = self._scene_parts()
        if not scene:
            raise doc.error(None, "the scene has no mesh node: there is nothing to show")
        scene_joints = {n for _, _, skin in scene if skin is not None for n in self.joints(skin)}
        scene_joints.update(node for node, _, skin in scene if skin is None)
        out = [
            GltfSkin(
                None,
                "the whole scene",
                len(scene_joints),
                sum(self._vertex_count(mesh) for _, mesh, _ in scene),
            )
        ]
        skins = doc.items("skins")
        groups = self._skeletons(len(skins))
        for index, spec in enumerate(skins):
            name = doc.get(spec, "name", str, f"skins[{index}]", f"skin {index}")
            vertices = sum(self._vertex_count(mesh) for mesh in by_skin.get(index, []))
            out.append(GltfSkin(index, name, len(self.joints(index)), vertices, groups[index]))
        return out

    def _skeletons(self, count: int) -> list[int]:
        """Each skin's skeleton: the lowest skin index it shares joints with, directly or
        through other skins (a union-find over the joints, linear in them)."""
        group = list(range(count))

        def find(skin: int) -> int:
            while group[skin] != skin:
                group[skin] = group[group[skin]]
                skin = group[skin]
            return skin

        owner: dict[int, int] = {}
        for skin in range(count):
            for joint in self.joints(skin):
                other = owner.setdefault(joint, skin)
                a, b = find(skin), find(other)
                group[max(a, b)] = min(a, b)
        return [find(skin) for skin in range(count)]

    def joints(self, skin: int) -> list[int]:
        if skin in self._joint_lists:
            return self._joint_lists[skin]
        doc, where = self.doc, f"skins[{skin}]"
        joints = doc.get(doc.items("skins")[skin], "joints", list, where)
        if not joints:
            raise doc.error(f"{where}.joints", "a skin needs at least one joint")
        for k, joint in enumerate(joints):
            if isinstance(joint, bool) or not isinstance(joint, int):
                raise doc.error(f"{where}.joints[{k}]", f"{joint!r:.40} is not a node index")
            if not 0 <= joint < len(self.nodes):
                raise doc.error(f"{where}.joints[{k}]", f"{joint} is not a node index")
        if len(set(joints)) != len(joints):
            raise doc.error(f"{where}.joints", "a node is listed twice")
        self._joint_lists[skin] = joints
        return joints

    def _mesh_nodes(self) -> list[tuple[int, int, int | None]]:
        """(node, mesh, skin or None) of every node that draws a mesh, in node order:
        one pass over the nodes, kept."""
        if self._mesh_node_list is None:
            doc, found = self.doc, []
            for index, spec in enumerate(self.node_specs):
                where = f"nodes[{index}]"
                skin = doc.index(spec, "skin", "skins", where, None)
                if "mesh" in spec:
                    found.append((index, doc.index(spec, "mesh", "meshes", where), skin))
            self._mesh_node_list = found
        return self._mesh_node_list

    def _scene_parts(self) -> list[tuple[int, int, int | None]]:
        """The mesh nodes of the scene shown: ``scene``, else scene 0, else every root's
        tree (spec 3.5.1), in node order."""
        doc = self.doc
        scenes = doc.items("scenes")
        if scenes:
            scene = doc.index(doc.json, "scene", "scenes", "", 0)
            where = f"scenes[{scene}]"
            roots = doc.get(scenes[scene], "nodes", list, where, [])
            for k, root in enumerate(roots):
                if isinstance(root, bool) or not isinstance(root, int):
                    raise doc.error(f"{where}.nodes[{k}]", f"{root!r:.40} is not a node index")
                if not 0 <= root < len(self.nodes):
                    raise doc.error(f"{where}.nodes[{k}]", f"{root} is not a node index")
        else:
            roots = [n for n, node in enumerate(self.nodes) if node.parent == -1]
        children: list[list[int]] = [[] for _ in self.nodes]
        for n, node in enumerate(self.nodes):
            if node.parent != -1:
                children[node.parent].append(n)
        shown = np.zeros(len(self.nodes), bool)
        stack = list(roots)
        while stack:
            n = stack.pop()
            if not shown[n]:
                shown[n] = True
                stack.extend(children[n])
        return [part for part in self._mesh_nodes() if shown[part[0]]]

    def _primitives(self, mesh: int) -> list[dict]:
        where = f"meshes[{mesh}]"
        primitives = self.doc.get(self.doc.items("meshes")[mesh], "primitives", list, where)
        for k, primitive in enumerate(primitives):
            if not isinstance(primitive, dict):
                raise self.doc.error(f"{where}.primitives[{k}]", "expected an object")
        return primitives

    def _vertex_count(self, mesh: int) -> int:
        total = 0
        for k, primitive in enumerate(self._primitives(mesh)):
            where = f"meshes[{mesh}].primitives[{k}]"
            attributes = self.doc.get(primitive, "attributes", dict, where)
            position = self.doc.index(attributes, "POSITION", "accessors", f"{where}.attributes")
            total += self.doc.get(self.doc.items("accessors")[position], "count", int, "")
        return total

    def rig(self, skin: int | None) -> Rig:
        """Skin ``skin``'s mesh nodes, or (None) every mesh node of the scene."""
        doc = self.doc
        if skin is None:
            parts = self._scene_parts()
            if not parts:
                raise doc.error(None, "the scene has no mesh node: there is nothing to show")
        else:
            count = len(doc.items("skins"))
            if not 0 <= skin < count:
                raise doc.error(None, f"there is no skin {skin}: the file has {count}")
            parts = [part for part in self._mesh_nodes() if part[2] == skin]
            if not parts:
                raise doc.error(f"skins[{skin}]", "no mesh node uses this skin")
        read = [self._part(node, mesh, skin) for node, mesh, skin in parts]
        return SceneRig(self, read).rig()

    def _part(self, node: int, mesh: int, skin: int | None) -> ReadPart:
        """One mesh node's primitives merged: points (default morph weights in), local
        faces, primitive runs, per-vertex influences and morph offsets."""
        mesh_spec = self.doc.items("meshes")[mesh]
        mesh_name = mesh_spec.get("name") if isinstance(mesh_spec.get("name"), str) else None
        num_joints = len(self.joints(skin)) if skin is not None else 1
        points, faces, runs, joint_lists, weight_lists, node_deltas = [], [], [], [], [], []
        vertex_count = face_count = 0
        for k, primitive in enumerate(self._primitives(mesh)):
            where = f"meshes[{mesh}].primitives[{k}]"
            position, deltas = self._positions(primitive, where, node, mesh)
            if k and len(deltas) != len(node_deltas[0][1]):
                raise self.doc.error(
                    f"{where}.targets", "every primitive of a mesh needs the same targets"
                )
            node_deltas.append((len(position), deltas))
            triangles = self._triangles(primitive, where, len(position))
            if skin is None:
                joints = np.zeros((len(position), 1), np.uint8)
                weights = np.ones((len(position), 1), np.float32)
            else:
                joints, weights = self._influences(primitive, where, len(position), num_joints)
            points.append(position)
            faces.append(triangles + vertex_count if vertex_count else triangles)
            joint_lists.append(joints)
            weight_lists.append(weights)
            runs.append((f"{mesh_name or f'mesh {mesh}'}/{k}", len(position), len(triangles)))
            vertex_count += len(position)
            face_count += len(triangles)
        width = max(j.shape[1] for j in joint_lists)  # primitives may have fewer sets
        return ReadPart(
            node,
            skin,
            joined(points),
            joined(faces),
            runs,
            joined([padded(j, width) for j in joint_lists]),
            joined([padded(w, width) for w in weight_lists]),
            self._morph_targets(node, mesh, 0, node_deltas),
        )

    def _positions(
        self, primitive: dict, where: str, node: int, mesh: int
    ) -> tuple[np.ndarray, list[np.ndarray | None]]:
        """The primitive's positions with the default morph weights applied, and each
        morph target's (n, 3) float32 POSITION offsets (None where it has none)."""
        doc = self.doc
        attributes = doc.get(primitive, "attributes", dict, where)
        accessor = doc.index(attributes, "POSITION", "accessors", f"{where}.attributes")
        positions, finite = self._attribute(accessor, 3, f"{where}.attributes.POSITION")
        targets = doc.get(primitive, "targets", list, where, [])
        deltas: list[np.ndarray | None] = []
        if targets:
            morph = self._morph_weights(node, mesh, len(targets))
            for t, target in enumerate(targets):
                at = f"{where}.targets[{t}]"
                if not isinstance(target, dict):
                    raise doc.error(at, "expected an object")
                if "POSITION" not in target:
                    deltas.append(None)
                    continue
                delta, delta_finite = self._attribute(
                    doc.index(target, "POSITION", "accessors", at), 3, f"{at}.POSITION"
                )
                if len(delta) != len(positions):
                    raise doc.error(at, "has another vertex count")
                if not delta_finite or np.any(np.abs(delta) > FLOAT32_MAX):
                    raise doc.error(f"{at}.POSITION", "offsets must be finite float32 values")
                if morph[t] != 0.0:
                    positions += morph[t] * delta  # positions: a fresh array of ours
                deltas.append(delta.astype(np.float32))
            finite = native.floats_within(positions, np.finfo(np.float64).max)
        if not finite:
            raise doc.error(f"{where}.attributes.POSITION", "positions must be finite")
        return positions, deltas

    def _morph_targets(
        self, node: int, mesh: int, start: int, primitives: list[tuple[int, list]]
    ) -> MorphTargets | None:
        """One node's targets over all its primitives' vertices (zero offsets where a
        primitive's target moves no position), or None if none moves any."""
        count = len(primitives[0][1]) if primitives else 0
        if not any(d is not None for _, deltas in primitives for d in deltas):
            return None
        total = sum(n for n, _ in primitives)
        self.doc.charge(12 * count * total, f"meshes[{mesh}].primitives[0].targets")
        stacked = np.zeros((count, total, 3), dtype=np.float32)
        offset = 0
        for n, deltas in primitives:
            for t, delta in enumerate(deltas):
                if delta is not None:
                    stacked[t, offset : offset + n] = delta
            offset += n
        defaults = self._morph_weights(node, mesh, count)
        return MorphTargets(node, start, start + total, stacked, defaults)

    def _morph_weights(self, node: int, mesh: int, count: int) -> np.ndarray:
        for spec, where in (
            (self.node_specs[node], f"nodes[{node}]"),
            (self.doc.items("meshes")[mesh], f"meshes[{mesh}]"),
        ):
            if "weights" in spec:
                return self._numbers(spec, "weights", count, where)
        return np.zeros(count)

    def _attribute(self, accessor: int, width: int, where: str) -> tuple[np.ndarray, bool]:
        """(the VEC``width`` float64 values of ``accessor``, whether all are finite)."""
        values, finite = self.doc.float_accessor(accessor)
        if values.ndim != 2 or values.shape[1] != width:
            raise self.doc.error(where, f"expected VEC{width}, got shape {values.shape[1:]}")
        spec = self.doc.items("accessors")[accessor]
        if spec["componentType"] != 5126 and not self.quantized:
            raise self.doc.error(
                where, "integer vertex data needs the KHR_mesh_quantization extension"
            )
        return values, finite

    def _triangles(self, primitive: dict, where: str, vertices: int) -> np.ndarray:
        doc = self.doc
        mode = doc.get(primitive, "mode", int, where, TRIANGLES)
        if mode in POINTS_AND_LINES:
            return np.zeros((0, 3), dtype=np.int64)
        if mode not in (TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN):
            raise doc.error(f"{where}.mode", f"mode {mode} is not a glTF primitive mode (0 to 6)")
        if "indices" in primitive:
            accessor = doc.index(primitive, "indices", "accessors", where)
            stored = doc.accessor(accessor, as_float=False)
            if stored.shape[1:] != (1,):
                raise doc.error(f"{where}.indices", "indices must be SCALAR")
            indices = np.empty(len(stored), dtype=np.int64)
            lowest, highest = native.integer_range(stored, indices)
            if highest >= vertices:
                raise doc.error(
                    f"{where}.indices", f"index {highest} beyond its {vertices} vertices"
                )
            if lowest < 0:  # signed component types
                raise doc.error(f"{where}.indices", f"index {lowest} is negative")
        else:
            indices = np.arange(vertices)
        if mode == TRIANGLES and len(indices) % 3:
            raise doc.error(where, f"{len(indices)} indices do not make whole triangles")
        return triangulate(indices, mode)

    def _influences(self, primitive: dict, where: str, vertices: int, num_joints: int):
        """(joints, weights) of every JOINTS_n / WEIGHTS_n set side by side: (N, 4 S)."""
        doc = self.doc
        attributes = doc.get(primitive, "attributes", dict, where)
        joints, weights = [], []
        while f"JOINTS_{len(joints)}" in attributes:
            n = len(joints)
            for key in (f"JOINTS_{n}", f"WEIGHTS_{n}"):
                if key not in attributes:
                    raise doc.error(f"{where}.attributes", f"{key} is missing beside its pair")
            joint_set = doc.accessor(
                doc.index(attributes, f"JOINTS_{n}", "accessors", f"{where}.attributes"),
                as_float=False,
            )
            weight_set = doc.accessor(
                doc.index(attributes, f"WEIGHTS_{n}", "accessors", f"{where}.attributes"),
                float_dtype=np.float32,  # what the kernels use
                copy=False,  # SkinWeights copies them, checked, into its own layout
            )
            for key, values in ((f"JOINTS_{n}", joint_set), (f"WEIGHTS_{n}", weight_set)):
                if values.shape != (vertices, 4):
                    raise doc.error(
                        f"{where}.attributes.{key}",
                        f"expected {vertices} VEC4 values, got {values.shape}",
                    )
            joints.append(joint_set)
            weights.append(weight_set)
        if not joints:
            raise doc.error(f"{where}.attributes", "a skinned primitive needs JOINTS_0/WEIGHTS_0")
        # Checked here to name the primitive, set by set (four columns take the kernel's
        # fast loop); a zero weight is padding, whatever joint it names (Influences and
        # SkinWeights ignore it). A bad weight is reported before a bad joint.
        found = [
            native.bind_fixed4(num_joints, j, w)[:2] for j, w in zip(joints, weights, strict=True)
        ]
        if any(problem not in (None, "joint") for problem, _ in found):
            raise doc.error(f"{where}.attributes", "weights must be finite and non-negative")
        bad = [(at // 4, n, at % 4) for n, (problem, at) in enumerate(found) if problem]
        if bad:
            row, n, column = min(bad)  # the first in the sets side by side
            raise doc.error(
                f"{where}.attributes",
                f"joint index {int(joints[n][row, column])} is beyond the skin's "
                f"{num_joints} joints",
            )
        if len(joints) == 1:
            return joints[0], weights[0]
        return _side_by_side(joints), _side_by_side(weights)

    def skin_ibms(self, skin: int) -> np.ndarray:
        """Skin ``skin``'s (K, 4, 4) inverse bind matrices (identity when absent), read
        and checked once: every mesh node of the skin asks (three.js writes hundreds)."""
        if skin not in self._skin_ibms:
            ibms = self._read_skin_ibms(skin)
            ibms.flags.writeable = False  # shared by the skin's parts
            self._skin_ibms[skin] = ibms
        return self._skin_ibms[skin]

    def _read_skin_ibms(self, skin: int) -> np.ndarray:
        doc, where = self.doc, f"skins[{skin}]"
        spec = doc.items("skins")[skin]
        count = len(self.joints(skin))
        if "inverseBindMatrices" not in spec:
            return np.repeat(np.eye(4)[None], count, axis=0)  # the spec's default
        accessor = doc.index(spec, "inverseBindMatrices", "accessors", where)
        given = doc.accessor(accessor)
        if given.shape[1:] != (4, 4) or len(given) < count:
            raise doc.error(
                f"{where}.inverseBindMatrices",
                f"expected {count} MAT4, got {len(given)} of shape {given.shape[1:]}",
            )
        ibms = np.array(given[:count], dtype=np.float64)
        if not np.allclose(ibms[:, 3], [0.0, 0.0, 0.0, 1.0], atol=1e-6):
            raise doc.error(f"{where}.inverseBindMatrices", "last rows must be 0 0 0 1")
        ibms[:, 3] = [0.0, 0.0, 0.0, 1.0]
        if not np.all(np.isfinite(ibms)):
            raise doc.error(f"{where}.inverseBindMatrices", "must be finite")
        if np.any(np.abs(np.linalg.det(ibms[:, :3, :3])) < 1e-30):
            raise doc.error(f"{where}.inverseBindMatrices", "a matrix is singular")
        return ibms

    def node_name(self, node: int) -> str:
        name = self.node_specs[node].get("name")
        return name if isinstance(name, str) and name else f"node {node}"


def _side_by_side(sets: list[np.ndarray]) -> np.ndarray:
    """(N, 4) influence sets as one (N, 4 S) array, as ``np.hstack`` makes it; each set's
    row copied as one item when they share a dtype (numpy copies four narrow columns
    several times slower)."""
    first = sets[0]
    if any(s.dtype != first.dtype or s.strides[1] != s.itemsize for s in sets):
        return np.hstack(sets)
    out = np.empty((len(first), 4 * len(sets)), dtype=first.dtype)
    row = np.dtype((np.void, 4 * first.itemsize))
    rows = out.view(row)  # (N, S)
    for k, values in enumerate(sets):
        rows[:, k] = values.view(row)[:, 0]
    return out


def triangulate(indices: np.ndarray, mode: int) -> np.ndarray:
    """(T, 3) triangles of an index list in glTF ``mode`` 4, 5 (strip) or 6 (fan)."""
    indices = np.asarray(indices, dtype=np.int64)
    if mode == TRIANGLES:
        return indices.reshape(-1, 3)
    count = max(len(indices) - 2, 0)
    i = np.arange(count)
    if mode == TRIANGLE_STRIP:  # spec 3.7.2.1: p_i, p_{i+(1+i%2)}, p_{i+(2-i%2)}
        return np.column_stack([indices[i], indices[i + 1 + i % 2], indices[i + 2 - i % 2]])
    return np.column_stack([indices[i + 1], indices[i + 2], np.full(count, indices[0])])


# This module's entries of the rig loaders (``rig_files.RIG_LOADERS``), by suffix.
RIG_LOADERS = dict.fromkeys(GLTF_SUFFIXES, read_gltf)


def is_gltf(path: str | os.PathLike) -> bool:
    """Whether ``path`` names a .gltf or .glb file (by its suffix, any case)."""
    return os.fspath(path).lower().endswith(GLTF_SUFFIXES)
