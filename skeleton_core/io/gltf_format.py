"""Skinned glTF 2.0 rigs (.gltf and .glb) as Rigs, as the specification defines them.

- The skeleton holds the skin's joints, in the skin's order (so weight column j is
  ``skin.joints[j]``), then every non-joint ancestor up to the scene root: the joints'
  world transforms include them (glTF issue #1784). Those carry no weight and are
  marked ``is_joint = False``.
- The skinned mesh node's own transform is ignored (spec 3.7.3); every mesh node
  bound to the skin, and each of its primitives, is merged into one Mesh whose
  ``parts`` remember them. Strips and fans become triangles; points and lines add
  their vertices (skinned and coloured like any) but no faces.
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
from ..deform.skin_weights import Influences
from ..model.mesh import Mesh, MeshPart
from ..model.morph import MorphTargets
from ..model.rig import Rig
from ..model.skeleton import Skeleton
from ..model.transforms import matrix_to_quaternion, rigid_inverse
from .gltf_container import GltfDocument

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
    """One skin of a file: its index, name, joint count and skinned vertex count."""

    index: int
    name: str
    num_joints: int
    num_vertices: int


def gltf_skins(path: str | os.PathLike) -> list[GltfSkin]:
    """The skins in a .gltf or .glb, for choosing one. Raises RigFormatError."""
    return _Reader(GltfDocument(path)).skins()


def read_gltf(path: str | os.PathLike, skin: int | None = None) -> Rig:
    """The rig of skin ``skin`` (default: the one with the most skinned vertices).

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
        doc = self.doc
        skins = doc.items("skins")
        if not skins:
            raise doc.error(None, "the file has no skin: there is nothing to bind a mesh to")
        out = []
        for index, spec in enumerate(skins):
            joints = self._joints(index)
            vertices = sum(self._vertex_count(mesh) for _node, mesh in self._skinned_meshes(index))
            name = doc.get(spec, "name", str, f"skins[{index}]", f"skin {index}")
            out.append(GltfSkin(index, name, len(joints), vertices))
        return out

    def _joints(self, skin: int) -> list[int]:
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
        return joints

    def _skinned_meshes(self, skin: int) -> list[tuple[int, int]]:
        """(node, mesh) of every node that draws a mesh with this skin."""
        doc, found = self.doc, []
        for index, spec in enumerate(doc.items("nodes")):
            where = f"nodes[{index}]"
            if doc.index(spec, "skin", "skins", where, None) == skin and "mesh" in spec:
                found.append((index, doc.index(spec, "mesh", "meshes", where)))
        return found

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
        doc = self.doc
        skins = self.skins()
        if skin is None:
            skin = max(skins, key=lambda s: s.num_vertices).index  # the first of equals
        elif not 0 <= skin < len(skins):
            raise doc.error(None, f"there is no skin {skin}: the file has {len(skins)}")
        meshes = self._skinned_meshes(skin)
        if not meshes:
            raise doc.error(f"skins[{skin}]", "no mesh node uses this skin")
        joints = self._joints(skin)
        skeleton, nodes = self._skeleton(joints, skin)
        mesh, weights = self._mesh(meshes, len(joints), len(nodes))
        ibms = self._inverse_bind_matrices(skin, joints, skeleton)
        name = doc.path.stem
        try:
            rig = Rig(skeleton, mesh, weights, name, inverse_bind_matrices=ibms)
        except ValueError as error:
            raise doc.error(f"skins[{skin}]", str(error)) from None
        rig.source_nodes = tuple(nodes)
        rig.morph_targets = self.morph_targets
        return rig

    def _skeleton(self, joints: list[int], skin: int) -> tuple[Skeleton, list[int]]:
        """The skin's joints, then their non-joint ancestors; and the node of each."""
        nodes = list(joints)
        included = set(nodes)
        for joint in joints:
            parent = self.nodes[joint].parent
            while parent != -1 and parent not in included:
                nodes.append(parent)
                included.add(parent)
                parent = self.nodes[parent].parent
        roots = [n for n in nodes if self.nodes[n].parent == -1]
        if len(roots) > 1:
            raise self.doc.error(
                f"skins[{skin}].joints", f"the joints have no common root (nodes {roots})"
            )
        position = {node: k for k, node in enumerate(nodes)}
        parents = [position.get(self.nodes[n].parent, -1) for n in nodes]
        specs = self.doc.items("nodes")
        names = []
        for node in nodes:
            name = specs[node].get("name")
            names.append(name if isinstance(name, str) and name else f"node {node}")
        skeleton = Skeleton(
            np.array([self.nodes[n].translation for n in nodes]),
            parents,
            _unique(names),
            rest_rotations=np.array([self.nodes[n].rotation for n in nodes]),
            rest_scales=np.array([self.nodes[n].scale for n in nodes]),
            is_joint=[k < len(joints) for k in range(len(nodes))],
        )
        return skeleton, nodes

    def _mesh(self, meshes: list[tuple[int, int]], num_joints: int, num_columns: int):
        points, faces, parts, joint_lists, weight_lists = [], [], [], [], []
        morphs: list[MorphTargets] = []
        vertex_count = face_count = 0
        for node, mesh in meshes:
            mesh_spec = self.doc.items("meshes")[mesh]
            mesh_name = mesh_spec.get("name") if isinstance(mesh_spec.get("name"), str) else None
            node_start, node_deltas = vertex_count, []
            for k, primitive in enumerate(self._primitives(mesh)):
                where = f"meshes[{mesh}].primitives[{k}]"
                position, deltas = self._positions(primitive, where, node, mesh)
                if k and len(deltas) != len(node_deltas[0][1]):
                    raise self.doc.error(
                        f"{where}.targets", "every primitive of a mesh needs the same targets"
                    )
                node_deltas.append((len(position), deltas))
                triangles = self._triangles(primitive, where, len(position))
                joints, weights = self._influences(primitive, where, len(position), num_joints)
                points.append(position)
                faces.append(triangles + vertex_count if vertex_count else triangles)
                joint_lists.append(joints)
                weight_lists.append(weights)
                name = f"{mesh_name or f'mesh {mesh}'}/{k}"
                parts.append(
                    MeshPart(
                        name,
                        vertex_count,
                        vertex_count + len(position),
                        face_count,
                        face_count + len(triangles),
                    )
                )
                vertex_count += len(position)
                face_count += len(triangles)
            morph = self._morph_targets(node, mesh, node_start, node_deltas)
            if morph is not None:
                morphs.append(morph)
        self.morph_targets = tuple(morphs)
        width = max(j.shape[1] for j in joint_lists)  # primitives may have fewer sets
        influences = Influences(
            _joined([_padded(j, width) for j in joint_lists]),
            _joined([_padded(w, width) for w in weight_lists]),
            num_columns,
        )
        # Fresh arrays of ours (decoded, offset or joined): the Mesh may keep them.
        return Mesh(_joined(points), _joined(faces), parts, copy=False), influences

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
            (self.doc.items("nodes")[node], f"nodes[{node}]"),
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

    def _inverse_bind_matrices(self, skin: int, joints: list[int], skeleton: Skeleton):
        doc, where = self.doc, f"skins[{skin}]"
        spec = doc.items("skins")[skin]
        # Non-joint ancestors carry no weight: the inverse of their rest transform keeps
        # them at rest, as for any rig without given bind matrices.
        rest = skeleton.rest_world_transforms
        ibms = np.linalg.inv(rest) if np.any(skeleton.rest_scales != 1) else rigid_inverse(rest)
        if "inverseBindMatrices" in spec:
            accessor = doc.index(spec, "inverseBindMatrices", "accessors", where)
            given = doc.accessor(accessor)
            if given.shape[1:] != (4, 4) or len(given) < len(joints):
                raise doc.error(
                    f"{where}.inverseBindMatrices",
                    f"expected {len(joints)} MAT4, got {len(given)} of shape {given.shape[1:]}",
                )
            ibms[: len(joints)] = given[: len(joints)]
            bottom = ibms[: len(joints), 3]
            if not np.allclose(bottom, [0.0, 0.0, 0.0, 1.0], atol=1e-6):
                raise doc.error(f"{where}.inverseBindMatrices", "last rows must be 0 0 0 1")
            ibms[: len(joints), 3] = [0.0, 0.0, 0.0, 1.0]
        else:
            ibms[: len(joints)] = np.eye(4)  # the spec's default
        if not np.all(np.isfinite(ibms)):
            raise doc.error(f"{where}.inverseBindMatrices", "must be finite")
        return ibms


def _joined(arrays: list[np.ndarray]) -> np.ndarray:
    """The arrays one after another (the one array itself when alone: no copy)."""
    return arrays[0] if len(arrays) == 1 else np.concatenate(arrays)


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


def _padded(values: np.ndarray, width: int) -> np.ndarray:
    """(N, K) values widened with zero columns to (N, width)."""
    if values.shape[1] == width:
        return values
    return np.hstack([values, np.zeros((len(values), width - values.shape[1]), values.dtype)])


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


def _unique(names: list[str]) -> list[str]:
    """Names made unique by numbering repeats ("Bone", "Bone (2)"), so poses match by name."""
    seen: dict[str, int] = {}
    taken = set(names)
    out = []
    for name in names:
        if name not in seen:
            seen[name] = 1
            out.append(name)
            continue
        while True:
            seen[name] += 1
            candidate = f"{name} ({seen[name]})"
            if candidate not in taken:
                break
        taken.add(candidate)
        out.append(candidate)
    return out


def is_gltf(path: str | os.PathLike) -> bool:
    """Whether ``path`` names a .gltf or .glb file (by its suffix, any case)."""
    return os.fspath(path).lower().endswith(GLTF_SUFFIXES)
