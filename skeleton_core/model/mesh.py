"""The skin mesh: vertices in file order and triangles."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .. import native


@dataclass(frozen=True)
class MeshPart:
    """A run of the mesh that came from one source primitive (a glTF primitive), so an
    export can write it back: vertices [vertex_start, vertex_stop), faces likewise."""

    name: str
    vertex_start: int
    vertex_stop: int
    face_start: int
    face_stop: int


class Mesh:
    """A triangle mesh. vertices: (N, 3) float64; faces: (F, 3) int64, 0-based.

    parts: the MeshParts it was merged from, in order, covering every vertex and face;
    by default one part holding everything. The arrays are copied unless ``copy`` is
    False.
    """

    def __init__(
        self,
        vertices: np.ndarray,
        faces: np.ndarray,
        parts: Sequence[MeshPart] | None = None,
        *,
        copy: bool = True,
    ) -> None:
        # copy=False: a reader hands over arrays it made and drops (no second copy of a
        # million-vertex mesh); they become read-only here.
        take = np.array if copy else np.asarray
        vertices = take(vertices, dtype=np.float64)
        faces = take(faces, dtype=np.int64)
        if faces.size == 0:
            faces = faces.reshape(0, 3)
        if vertices.ndim != 2 or vertices.shape[1] != 3:
            raise ValueError(f"vertices must have shape (N, 3), got {vertices.shape}")
        if faces.ndim != 2 or faces.shape[1] != 3:
            raise ValueError(f"faces must have shape (F, 3), got {faces.shape}")
        if not native.floats_within(vertices, np.finfo(np.float64).max):
            raise ValueError("vertices must be finite")
        lowest, highest = native.integer_range(faces)  # vacuous when there are none
        if lowest < 0 or highest >= len(vertices):
            raise ValueError(f"face indices must lie in 0..{len(vertices) - 1}")
        vertices.flags.writeable = False
        faces.flags.writeable = False
        self.vertices = vertices
        self.faces = faces
        if parts is None:
            parts = [MeshPart("mesh", 0, len(vertices), 0, len(faces))]
        self.parts = tuple(parts)
        _check_parts(self.parts, len(vertices), len(faces))

    @property
    def num_vertices(self) -> int:
        return len(self.vertices)

    def __repr__(self) -> str:
        return f"Mesh({len(self.vertices)} vertices, {len(self.faces)} faces)"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Mesh):
            return NotImplemented
        return np.array_equal(self.vertices, other.vertices) and np.array_equal(
            self.faces, other.faces
        )

    __hash__ = None  # type: ignore[assignment]


def _check_parts(parts: tuple[MeshPart, ...], vertices: int, faces: int) -> None:
    """Parts must tile the vertices and faces, in order."""
    vertex_end = face_end = 0
    for part in parts:
        if (part.vertex_start, part.face_start) != (vertex_end, face_end) or (
            part.vertex_stop < part.vertex_start or part.face_stop < part.face_start
        ):
            raise ValueError(f"mesh part {part.name!r} does not follow the one before it")
        vertex_end, face_end = part.vertex_stop, part.face_stop
    if (vertex_end, face_end) != (vertices, faces):
        raise ValueError(f"mesh parts cover {vertex_end} vertices and {face_end} faces")
