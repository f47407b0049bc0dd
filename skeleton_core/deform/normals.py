"""Area-weighted vertex normals of a deforming triangle mesh."""

from __future__ import annotations

import numpy as np

from .. import native
from .buffers import check_points


class VertexNormals:
    """Per-vertex normals: the normalised sum of the adjacent faces' area-weighted normals.

    The vertex-to-face adjacency and the face buffer are built once per mesh,
    so each ``compute`` call allocates nothing when given ``out``.

    faces: (F, 3) int vertex indices; num_vertices: N.
    """

    def __init__(self, faces: np.ndarray, num_vertices: int) -> None:
        # Unsigned indices spare the kernels numpy's negative-index wraparound checks.
        faces = np.asarray(faces).reshape(-1, 3)
        # The kernels trust these indices (checked here once, not on every pose).
        if faces.size and (faces.min() < 0 or faces.max() >= num_vertices):
            raise ValueError(f"faces must index the {num_vertices} vertices")
        faces = np.ascontiguousarray(faces, dtype=np.uint32)
        faces.flags.writeable = False
        corners = faces.ravel()
        self._faces = faces
        self._incident_faces = (np.argsort(corners, kind="stable") // 3).astype(np.uint32)
        counts = np.bincount(corners, minlength=num_vertices)
        self._indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.uint32)
        self._face_normals = np.empty((len(faces), 3), dtype=np.float32)
        self.num_vertices = num_vertices

    def compute(
        self,
        points: np.ndarray,
        out: np.ndarray | None = None,
        face_normals: np.ndarray | None = None,
    ) -> np.ndarray:
        """Unit normals for (N, 3) float32 ``points``; writes (N, 3) float32 into ``out``.

        A vertex on no face, or only on degenerate ones, gets (0, 0, 0).
        ``face_normals``: an (F, 3) float32 scratch buffer of the caller's (for
        ``update`` later); by default one shared by all callers.
        """
        if out is None:
            out = np.empty((self.num_vertices, 3), dtype=np.float32)
        face_normals = self._face_normals if face_normals is None else face_normals
        check_points("points", points, self.num_vertices)
        check_points("out", out, self.num_vertices, writable=True)
        native.face_area_normals(points, self._faces, face_normals)
        native.sum_and_normalize(face_normals, self._indptr, self._incident_faces, out)
        return out

    def update(
        self,
        points: np.ndarray,
        out: np.ndarray,
        face_normals: np.ndarray,
        faces: np.ndarray,
        vertices: np.ndarray,
    ) -> None:
        """Recompute the area normals of ``faces`` and the unit normals of ``vertices``
        (int64 indices) only; the rest of ``face_normals`` and ``out`` must be current."""
        check_points("points", points, self.num_vertices)
        check_points("out", out, self.num_vertices, writable=True)
        native.face_area_normals(points, self._faces, face_normals, faces)
        native.sum_and_normalize(face_normals, self._indptr, self._incident_faces, out, vertices)

    def region(self, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What ``update`` recomputes after the (K,) int ``vertices`` moved: (the faces
        touching them, those faces' corners), int64, each once, in no set order. Work in
        the vertices' faces, not in N or F."""
        return native.faces_around(self._indptr, self._incident_faces, self._faces, vertices)

    def faces_around(self, vertices: np.ndarray) -> np.ndarray:
        """Indices (int64) of the faces that touch any vertex of the (N,) bool mask."""
        # Through the vertices' incident faces: work in their number, not in F.
        chosen = np.flatnonzero(vertices)
        starts = self._indptr[chosen].astype(np.int64)
        counts = self._indptr[chosen + 1].astype(np.int64) - starts
        within = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        touched = np.zeros(len(self._faces), dtype=bool)
        touched[self._incident_faces[np.repeat(starts, counts) + within]] = True
        return np.flatnonzero(touched)

    def corners_of(self, faces: np.ndarray) -> np.ndarray:
        """Indices (int64) of the vertices of ``faces``, each once, ascending."""
        used = np.zeros(self.num_vertices, dtype=bool)
        used[self._faces[faces].ravel()] = True
        return np.flatnonzero(used)
