"""Wavefront .obj, as far as a skin mesh needs: ``v`` and ``f`` statements.

Vertex order and count stay exactly as in the file (.attach rows refer to them).
Faces may be ``i``, ``i/t``, ``i//n`` or ``i/t/n``, negative indices count back
from the last vertex so far, and polygons become triangle fans. Every other
statement is ignored.
"""

from __future__ import annotations

import os

import numpy as np

from .. import native
from ..errors import RigFormatError
from ..model.mesh import Mesh
from .files import atomic_write_text, finite_float, read_bytes, shown


def read_obj(path: str | os.PathLike) -> Mesh:
    """Read an .obj file. Raises RigFormatError with the file and line."""
    data = read_bytes(path).removeprefix(b"\xef\xbb\xbf")  # a UTF-8 BOM
    vertices, triangles, ok = native.parse_obj(np.frombuffer(data, dtype=np.uint8))
    if not ok:  # unusual syntax or an error: the plain reader decides which
        vertices, triangles = read_obj_plain(path, data)
    if len(vertices) == 0:
        raise RigFormatError(path, None, "no vertices ('v' lines)")
    return Mesh(vertices, triangles)


def _face_index(path, lineno: int, token: bytes, vertices_so_far: int) -> int:
    parts = token.split(b"/")
    try:
        if len(parts) > 3:
            raise ValueError
        index = int(parts[0])
        for part in parts[1:]:
            if part:
                int(part)
    except ValueError:
        raise RigFormatError(
            path, lineno, f"face corner {shown(token)} is not of the form i, i/t, i//n or i/t/n"
        ) from None
    if index == 0:
        raise RigFormatError(path, lineno, "face index 0: .obj indices start at 1")
    if index < 0:
        if vertices_so_far + index < 0:
            raise RigFormatError(
                path,
                lineno,
                f"relative face index {index} reaches before the first vertex "
                f"({vertices_so_far} defined so far)",
            )
        return vertices_so_far + index
    return index - 1


def read_obj_plain(path, data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """The reference reader: plain Python, exact error locations."""
    vertices: list[list[float]] = []
    triangles: list[tuple[int, int, int]] = []
    highest: list[tuple[int, int]] = []  # (1-based highest positive index, line) per face
    for lineno, raw in enumerate(data.split(b"\n"), start=1):
        tokens = raw.split(b"#", 1)[0].split()
        if not tokens:
            continue
        keyword = tokens[0]
        if keyword == b"v":
            if len(tokens) < 4:
                raise RigFormatError(
                    path, lineno, f"a vertex needs x y z, got {len(tokens) - 1} numbers"
                )
            coords = []
            for token in tokens[1:]:
                coords.append(finite_float(token, f"coordinate {shown(token)}", path, lineno))
            vertices.append(coords[:3])
        elif keyword == b"f":
            corners = tokens[1:]
            if len(corners) < 3:
                raise RigFormatError(
                    path, lineno, f"a face needs at least 3 vertices, got {len(corners)}"
                )
            indices = [_face_index(path, lineno, c, len(vertices)) for c in corners]
            triangles.extend(
                (indices[0], indices[k], indices[k + 1]) for k in range(1, len(indices) - 1)
            )
            highest.append((max(indices) + 1, lineno))
    for index, lineno in highest:
        if index > len(vertices):
            raise RigFormatError(
                path, lineno, f"face index {index} is outside the {len(vertices)} vertices"
            )
    return (
        np.array(vertices, dtype=np.float64).reshape(-1, 3),
        np.array(triangles, dtype=np.int64).reshape(-1, 3),
    )


def write_obj(path: str | os.PathLike, mesh: Mesh) -> None:
    """Write ``mesh`` as ``v`` and ``f`` lines, in its vertex order."""
    lines = [f"v {x!r} {y!r} {z!r}\n" for x, y, z in mesh.vertices.tolist()]
    lines += [f"f {a} {b} {c}\n" for a, b, c in (mesh.faces + 1).tolist()]
    atomic_write_text(path, "".join(lines))
