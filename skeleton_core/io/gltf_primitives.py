"""A glTF mesh node's primitives read into one part of the rig: positions with the
default morph weights applied, triangles, influences and morph targets, each checked
where the file says it (``meshes[2].primitives[0].attributes.JOINTS_1``)."""

from __future__ import annotations

import numpy as np

from .. import native
from ..model.morph import MorphTargets
from .gltf_container import GltfDocument
from .gltf_nodes import FLOAT32_MAX, numbers
from .gltf_scene import ReadPart, joined, padded

TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN = 4, 5, 6
POINTS_AND_LINES = (0, 1, 2, 3)  # their vertices are skinned, but they make no faces


class MeshReader:
    """Reads ``doc``'s meshes; ``quantized``: whether the file requires
    KHR_mesh_quantization (integer vertex data); ``node_specs``: the JSON of its nodes,
    whose morph weights come first."""

    def __init__(self, doc: GltfDocument, quantized: bool, node_specs: list[dict]) -> None:
        self.doc = doc
        self.quantized = quantized
        self.node_specs = node_specs

    def primitives(self, mesh: int) -> list[dict]:
        where = f"meshes[{mesh}]"
        primitives = self.doc.get(self.doc.items("meshes")[mesh], "primitives", list, where)
        for k, primitive in enumerate(primitives):
            if not isinstance(primitive, dict):
                raise self.doc.error(f"{where}.primitives[{k}]", "expected an object")
        return primitives

    def vertex_count(self, mesh: int) -> int:
        total = 0
        for k, primitive in enumerate(self.primitives(mesh)):
            where = f"meshes[{mesh}].primitives[{k}]"
            attributes = self.doc.get(primitive, "attributes", dict, where)
            position = self.doc.index(attributes, "POSITION", "accessors", f"{where}.attributes")
            total += self.doc.get(self.doc.items("accessors")[position], "count", int, "")
        return total

    def part(self, node: int, mesh: int, skin: int | None, num_joints: int) -> ReadPart:
        """One mesh node's primitives merged: points (default morph weights in), local
        faces, primitive runs, per-vertex influences (into ``num_joints`` joints of
        ``skin``; None: rigid, weight 1 on the node) and morph offsets."""
        mesh_spec = self.doc.items("meshes")[mesh]
        mesh_name = mesh_spec.get("name") if isinstance(mesh_spec.get("name"), str) else None
        points, faces, runs, joint_lists, weight_lists, node_deltas = [], [], [], [], [], []
        vertex_count = face_count = 0
        for k, primitive in enumerate(self.primitives(mesh)):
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
                return numbers(self.doc, spec, "weights", count, where)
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

    def _influences(
        self, primitive: dict, where: str, vertices: int, num_joints: int
    ) -> tuple[np.ndarray, np.ndarray]:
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
