"""The skin mesh's vertex adjacency: its edges, as the weight tools walk them."""

from __future__ import annotations

import weakref
from functools import cached_property

import numpy as np
import scipy.sparse

from .. import native
from ..model.mesh import Mesh


class MeshAdjacency:
    """The undirected edges of a triangle mesh over ``num_vertices`` vertices.

    Two vertices are neighbours when a triangle has them both; each edge counts once
    however many triangles share it, and a degenerate triangle's repeated vertex adds no
    edge to itself. With ``positions`` ((N, 3)), vertices at exactly the same position
    are neighbours too, each joined to the lowest-index one of its group: a glTF mesh is
    split into such copies wherever its UVs or normals change, yet each group is one
    point of the surface (whose copies must move together, or the seam opens). With
    ``groups`` ((N,) int: each vertex's source primitive, ``Mesh.parts``), only copies
    in the same group are joined: two meshes that touch are two objects, not a seam. A
    vertex in no triangle and alone at its position has no neighbours.

    edges:     (E, 2) int64, each edge once as (a, b) with a < b, sorted.
    indptr, neighbours: CSR lists, (N + 1,) and (2E,) int64: vertex i's neighbours are
               ``neighbours[indptr[i]:indptr[i + 1]]``, ascending.
    degree:    (N,) int64 neighbour counts.
    coincident: (first, other) (K,) int64 pairs joining each vertex at the position of a
               lower-index one to the lowest of them (``coincident_pairs``); empty
               without ``positions``.
    parts:     (N,) int64 connected part of each vertex over these edges, numbered in
               the order of their lowest vertex (a vertex alone is a part of its own).
    """

    def __init__(
        self,
        faces: np.ndarray,
        num_vertices: int,
        positions: np.ndarray | None = None,
        groups: np.ndarray | None = None,
    ) -> None:
        faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        a, b, c = faces.T
        pieces = [(np.minimum(a, b), np.maximum(a, b)), (np.minimum(b, c), np.maximum(b, c))]
        pieces.append((np.minimum(c, a), np.maximum(c, a)))
        self.coincident = (np.zeros(0, dtype=np.int64),) * 2
        if positions is not None:
            self.coincident = coincident_pairs(positions, groups)
            pieces.append(self.coincident)
        low = np.concatenate([low for low, _ in pieces])
        high = np.concatenate([high for _, high in pieces])
        # One int64 key per edge, (low << shift) | high: sorting keys is far faster than
        # np.unique on pairs, and shifts beat division when splitting them again.
        shift = max(int(num_vertices - 1).bit_length(), 1)
        mask = (1 << shift) - 1
        keys = np.sort((low << shift) | high)
        if len(keys):
            keys = keys[np.concatenate([[True], keys[1:] != keys[:-1]])]
        low, high = keys >> shift, keys & mask
        proper = low != high  # a degenerate triangle's repeated vertex is no edge
        if not proper.all():
            keys, low, high = keys[proper], low[proper], high[proper]
        self.num_vertices = num_vertices
        self._keys, self._shift = keys, shift
        # Both directions, sorted by (vertex, neighbour): the CSR neighbour lists.
        both = np.sort(np.concatenate([keys, (high << shift) | low]))
        self.neighbours = both & mask
        self.degree = np.bincount(both >> shift, minlength=num_vertices)
        self.indptr = np.concatenate([[0], np.cumsum(self.degree)])
        for array in (self._keys, self.neighbours, self.degree, self.indptr):
            array.flags.writeable = False

    @property
    def num_edges(self) -> int:
        return len(self._keys)

    @cached_property
    def edges(self) -> np.ndarray:
        """(E, 2) int64, each edge once as (a, b) with a < b, sorted."""
        edges = np.stack([self._keys >> self._shift, self._higher], axis=1)
        edges.flags.writeable = False
        return edges

    @cached_property
    def matrix(self) -> scipy.sparse.csr_array:
        """The symmetric (N, N) adjacency matrix, 1.0 per neighbour pair, canonical CSR."""
        return scipy.sparse.csr_array(
            (np.ones(len(self.neighbours)), self.neighbours, self.indptr),
            shape=(self.num_vertices, self.num_vertices),
        )

    def neighbours_of(
        self, vertices: np.ndarray, higher: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """Every (vertex, neighbour) pair of the (K,) ``vertices``, or with ``higher``
        only those whose neighbour has the higher index (each edge once among them): two
        (pairs,) arrays (vertices of the given dtype, neighbours int64), vertex by vertex
        in the given order, neighbours ascending."""
        counts, neighbours = self.neighbour_runs(vertices, higher)
        return np.repeat(vertices, counts), neighbours

    def neighbour_runs(
        self, vertices: np.ndarray, higher: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """(K,) neighbour counts of the (K,) ``vertices`` and their neighbours, run after
        run (int64), as ``neighbours_of`` pairs them; ``higher`` as there."""
        vertices = np.asarray(vertices)
        if higher:
            indptr, neighbours = self._higher_indptr, self._higher
        else:
            indptr, neighbours = self.indptr, self.neighbours
        firsts = indptr[vertices]
        counts = indptr[vertices + 1] - firsts
        # Each vertex's run of the neighbour list, gathered in one pass.
        run_starts = np.cumsum(counts) - counts
        positions = np.arange(int(counts.sum()), dtype=np.int64) + np.repeat(
            firsts - run_starts, counts
        )
        return counts, neighbours[positions]

    @cached_property
    def parts(self) -> np.ndarray:
        """(N,) int64 connected part of each vertex, in the order of their lowest vertex."""
        _, labels = native.graph_components(self._higher_indptr, self._higher)
        labels.flags.writeable = False
        return labels

    @cached_property
    def _higher(self) -> np.ndarray:
        """Each edge's higher end, edge by edge: the higher neighbour lists."""
        return self._keys & ((1 << self._shift) - 1)

    @cached_property
    def _higher_indptr(self) -> np.ndarray:
        counts = np.bincount(self._keys >> self._shift, minlength=self.num_vertices)
        return np.concatenate([[0], np.cumsum(counts)])


def coincident_pairs(
    positions: np.ndarray, groups: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(first, other) (K,) int64 index pairs joining each vertex that shares its exact
    position with others to the lowest-index one of them; (N, 3) ``positions``. With
    (N,) int ``groups``, only vertices of the same group share a position."""
    points = np.ascontiguousarray(positions, dtype=np.float64) + 0.0  # -0.0 is 0.0
    if groups is not None:  # the group as a fourth coordinate
        points = np.column_stack([points, np.asarray(groups, dtype=np.float64)])
    # A hash of the coordinates' bits finds the candidates in one sort; an exact sort of
    # the candidates alone then groups them (hash collisions fall apart there).
    bits = points.view(np.uint64)
    hashed = bits[:, 0] * np.uint64(0x9E3779B97F4A7C15)
    hashed ^= bits[:, 1] * np.uint64(0xC2B2AE3D27D4EB4F)
    hashed ^= bits[:, 2] * np.uint64(0x165667B19E3779F9)
    if groups is not None:
        hashed ^= bits[:, 3] * np.uint64(0x27D4EB2F165667C5)
    order = np.argsort(hashed)
    equal = hashed[order[1:]] == hashed[order[:-1]]
    if not equal.any():
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    candidate = np.zeros(len(points), dtype=bool)
    candidate[order[1:][equal]] = candidate[order[:-1][equal]] = True
    vertices = np.flatnonzero(candidate)
    found = points[vertices]
    vertices = vertices[np.lexsort((vertices, *found.T[::-1]))]
    found = points[vertices]
    starts = np.concatenate([[True], np.any(found[1:] != found[:-1], axis=1)])
    firsts = vertices[starts][np.cumsum(starts) - 1]
    return firsts[~starts], vertices[~starts]


# The last few meshes' adjacency, found again by the identity of their (read-only)
# faces and vertices arrays: diagnosing after every repair must not rebuild it.
_CACHE: list[tuple[weakref.ref, weakref.ref, MeshAdjacency]] = []
_CACHE_SIZE = 4


def mesh_adjacency(mesh: Mesh) -> MeshAdjacency:
    """``mesh``'s adjacency (its coincident vertices joined within each of its parts),
    built once and kept while the mesh's arrays live (a Mesh's arrays are read-only:
    they cannot change under it)."""
    for faces, vertices, adjacency in _CACHE:
        if faces() is mesh.faces and vertices() is mesh.vertices:
            return adjacency
    groups = None
    if len(mesh.parts) > 1:  # each vertex's source primitive
        sizes = [part.vertex_stop - part.vertex_start for part in mesh.parts]
        groups = np.repeat(np.arange(len(sizes)), sizes)
    adjacency = MeshAdjacency(mesh.faces, mesh.num_vertices, mesh.vertices, groups)
    _CACHE[:] = [entry for entry in _CACHE if entry[0]() is not None][-(_CACHE_SIZE - 1) :]
    _CACHE.append((weakref.ref(mesh.faces), weakref.ref(mesh.vertices), adjacency))
    return adjacency


def clear_adjacency_cache() -> None:
    """Forget every kept adjacency (for benchmarks that time a cold start)."""
    _CACHE.clear()
