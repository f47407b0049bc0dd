"""A glTF file's node graph, checked: each node's rest TRS and parent (spec 3.5)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.transforms import matrix_to_quaternion
from .gltf_container import GltfDocument

# Quaternions this far from unit length are renormalised (float32 exporters); further
# off, the file is wrong.
QUATERNION_TOLERANCE = 1e-3
FLOAT32_MAX = float(np.finfo(np.float32).max)
JSON_NUMBERS = {int, float}


@dataclass
class Node:
    """A node's rest TRS and parent, checked."""

    translation: np.ndarray
    rotation: np.ndarray
    scale: np.ndarray
    parent: int


def read_nodes(doc: GltfDocument) -> list[Node]:
    """Every node of ``doc``, in file order; RigFormatError at the first broken one (a
    child listed twice, a cycle, a TRS that is not one)."""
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
    return [_node(doc, index, spec, parents[index]) for index, spec in enumerate(specs)]


def _node(doc: GltfDocument, index: int, spec: dict, parent: int) -> Node:
    where = f"nodes[{index}]"
    if "matrix" in spec:
        matrix = numbers(doc, spec, "matrix", 16, where).reshape(4, 4).T  # column-major
        translation, rotation, scale = _decompose(doc, matrix, f"{where}.matrix")
    else:
        translation = numbers(doc, spec, "translation", 3, where, [0.0, 0.0, 0.0])
        rotation = numbers(doc, spec, "rotation", 4, where, [0.0, 0.0, 0.0, 1.0])
        scale = numbers(doc, spec, "scale", 3, where, [1.0, 1.0, 1.0])
        norm = math.sqrt(rotation @ rotation)  # np.linalg.norm's sum, without its overhead
        if abs(norm - 1.0) > QUATERNION_TOLERANCE:
            raise doc.error(f"{where}.rotation", f"{rotation} is not a unit quaternion")
        rotation = rotation / norm
    if not scale.all():
        raise doc.error(where, f"scale {scale} has a zero: it collapses its subtree")
    return Node(translation, rotation, scale, parent)


def numbers(
    doc: GltfDocument,
    spec: dict,
    key: str,
    count: int,
    where: str,
    default: list[float] | None = None,
) -> np.ndarray:
    """``spec[key]``: (count,) float64 of ``count`` finite float32 JSON numbers, else
    ``default`` when it is absent; RigFormatError at ``where.key`` otherwise."""
    if default is not None and key not in spec:  # ours: no need to check it
        return np.array(default, dtype=np.float64)
    values = doc.get(spec, key, list, where, default)
    # glTF numbers are float32 (spec 3.3): larger ones are a broken file. Checked in
    # Python (JSON gives exact ints and floats; not bools), before numpy sees them;
    # by type, then size (NaN is never within), each in one C-level pass.
    if (
        len(values) != count
        or not set(map(type, values)) <= JSON_NUMBERS
        or not all(map(FLOAT32_MAX.__ge__, map(abs, values)))
    ):
        raise doc.error(f"{where}.{key}", f"expected {count} finite float32 numbers")
    return np.array(values, dtype=np.float64)


def _decompose(
    doc: GltfDocument, matrix: np.ndarray, where: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """TRS of a (4, 4) node matrix, which the spec requires to be decomposable."""
    if not np.allclose(matrix[3], [0.0, 0.0, 0.0, 1.0]):
        raise doc.error(where, "the last row must be 0 0 0 1")
    linear = matrix[:3, :3]
    scale = np.linalg.norm(linear, axis=0)
    if np.linalg.det(linear) < 0:
        scale[0] = -scale[0]
    if not np.all(scale != 0):
        raise doc.error(where, "the matrix has a zero scale")
    rotation = linear / scale
    if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-4):
        raise doc.error(where, "the matrix has shear: it is not a TRS")
    return matrix[:3, 3].copy(), matrix_to_quaternion(rotation[None])[0], scale
