"""A rig's skin kept posed: points and normals recomputed only where a pose change moved them."""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING

import numpy as np

from .buffers import check_points

if TYPE_CHECKING:
    from ..model.rig import Rig

# Past this share of moved vertices one full pass beats gathering the rows.
FULL_PASS_FRACTION = 0.5


class PosedMesh:
    """Writes a rig's skinned points and normals into caller-owned buffers, pose after pose.

    ``update(world)`` compares the (J, 4, 4) world transforms with the last ones. Only
    vertices weighted to a joint that moved are skinned again, then only the faces
    around them and those faces' vertex normals: editing a wrist leaves the rest of
    a million-vertex body untouched. The region for a set of moved joints is kept, as
    the next edit (holding an arrow key) usually moves the same joints.

    points, normals: (N, 3) float32 C-contiguous buffers (the arrays on screen).
    method: the skinning method, a name ``Rig.skin`` knows.
    """

    def __init__(
        self, rig: Rig, points: np.ndarray, normals: np.ndarray, method: str = "lbs"
    ) -> None:
        check_points("points", points, rig.num_vertices, writable=True)
        check_points("normals", normals, rig.num_vertices, writable=True)
        self.rig = rig
        self.deformer = rig.deformer(method)
        self._method = method
        self.points = points
        self.normals = normals
        self._normals_of = rig.vertex_normals
        self._face_normals = np.empty((len(rig.mesh.faces), 3), dtype=np.float32)
        self._world: np.ndarray | None = None
        self._region_key: bytes | None = None
        self._region: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def set_rest_points(self, rest_points: np.ndarray | None) -> None:
        """Skin from other (N, 3) float32 rest points from now on (the rig's, morphed),
        or from the rig's own again for None. The next ``update`` is a full pass."""
        deformer = self.rig.deformer(self._method)
        if rest_points is not None:
            check_points("rest", rest_points, self.rig.num_vertices)
            deformer = copy.copy(deformer)  # the same bound method, other rest points
            deformer.rest_points = rest_points
        self.deformer = deformer
        self._world = None

    def set_rig(self, rig: Rig, changed_rows: np.ndarray | None = None) -> int:
        """Skin by ``rig`` from now on: this rig's skeleton and mesh with other weights
        (a repair, its undo), ``changed_rows`` the (K,) vertices whose weights differ
        (``rig.changed_rows(old rig)``; None: any may). For the pose shown, only those
        rows are skinned again, then the faces around them and their normals; the
        other points stay as they are, their weights being the same (for a method whose
        points depend on every row, ``Deformer.per_row`` False, all are). Rest points set by
        ``set_rest_points`` stay. Returns how many vertices were skinned."""
        if rig.skeleton is not self.rig.skeleton or rig.mesh is not self.rig.mesh:
            raise ValueError("new weights must bind the same skeleton and mesh")
        rest_points = (
            None
            if self.deformer.rest_points is self.rig.rest_points
            else (self.deformer.rest_points)
        )
        world = self._world
        self.rig = rig
        self._normals_of = rig.vertex_normals
        self.set_rest_points(rest_points)  # the new rig's deformer; next update: all rows
        self._region_key, self._region = None, None
        if world is None:
            return 0
        if changed_rows is None or not self.deformer.per_row:
            return self.update(world)
        vertices = np.asarray(changed_rows, dtype=np.int64)
        if len(vertices) > FULL_PASS_FRACTION * rig.num_vertices:
            return self.update(world)
        self.deformer.deform(rig.skinning_matrices(world), self.points, rows=vertices)
        faces, shaded = self._normals_of.region(vertices)
        self._normals_of.update(self.points, self.normals, self._face_normals, faces, shaded)
        self._world = world
        return len(vertices)

    def update(self, world: np.ndarray) -> int:
        """Pose the skin for (J, 4, 4) ``world``; returns how many vertices were skinned."""
        world = np.array(world, dtype=np.float64)
        moved = None if self._world is None else np.any(world != self._world, axis=(1, 2))
        if moved is not None and not moved.any():
            return 0
        region = None if moved is None else self._region_for(moved)
        matrices = self.rig.skinning_matrices(world)
        normals_of = self._normals_of
        if region is None:
            self.deformer.deform(matrices, self.points)
            normals_of.compute(self.points, self.normals, self._face_normals)
            skinned = self.rig.num_vertices
        else:
            vertices, faces, shaded = region
            self.deformer.deform(matrices, self.points, rows=vertices)
            normals_of.update(self.points, self.normals, self._face_normals, faces, shaded)
            skinned = len(vertices)
        self._world = world
        return skinned

    def _region_for(self, moved: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(vertices to skin, faces to re-normal, vertices to re-shade) for the (J,) bool
        ``moved`` joints, or None when a full pass is cheaper."""
        key = moved.tobytes()
        if key != self._region_key:
            weighted = self.deformer.rows_moved_by(moved)
            if weighted.sum() > FULL_PASS_FRACTION * self.rig.num_vertices:
                self._region = None
            else:
                faces = self._normals_of.faces_around(weighted)
                self._region = (
                    np.flatnonzero(weighted),
                    faces,
                    self._normals_of.corners_of(faces),
                )
            self._region_key = key
        return self._region
