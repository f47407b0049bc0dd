"""A rig: skeleton, skin mesh, the weights binding them, and the bind matrices."""

from __future__ import annotations

import copy
import os
import weakref
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .. import native
from ..deform import Deformer, VertexNormals, deformer_class
from ..sparse import csr_parts, issparse, row_argmax
from .edited_weights import EditedWeights
from .mesh import Mesh
from .morph import MorphTargets, morphed_points
from .pose import Pose
from .skeleton import Skeleton
from .skin_weights import (
    TABLE_STRIDE,
    Influences,
    SkinWeights,
    row_divisors,
    rows_of,
    rows_off_one,
)
from .transforms import rigid_inverse

# What a reader records of its file on the rig, shared by a rig with other weights.
_FILE_FACTS = (
    "source_nodes",
    "morph_targets",
    "skinning_method",
    "up_axis",
    "meters_per_unit",
    "source_joints",
)


def file_skinning_method(asked: Iterable[str | None]) -> str | None:
    """A rig's ``skinning_method`` of its meshes' ("lbs", "dqs", "blended"; None: a mesh
    that asks nothing, a rigid one): the one they all ask for, "mixed" if they differ,
    None if none asks."""
    methods = set(asked) - {None}
    return methods.pop() if len(methods) == 1 else ("mixed" if methods else None)


@dataclass(frozen=True)
class WeightsReport:
    """How far the weight rows are from summing to 1."""

    num_vertices: int
    rows_off: int  # rows with |sum - 1| > tolerance
    max_deviation: float
    unweighted: int  # rows with no weight at all: those vertices collapse to the origin
    tolerance: float = 1e-3

    @property
    def ok(self) -> bool:
        return self.rows_off == 0

    def __str__(self) -> str:
        if self.ok:
            text = f"all {self.num_vertices} weight rows sum to 1"
        else:
            text = f"{self.rows_off} of {self.num_vertices} weight rows do not sum to 1"
        text += f" (largest deviation {self.max_deviation:.2g})"
        if self.unweighted:
            text += f"; {self.unweighted} vertices have no weight"
        return text


class Rig:
    """A skeleton, a skin mesh, (N, J) weights (root column included) and the
    (J, 4, 4) inverse bind matrices: skinning matrices are M_j = W_j(pose) IBM_j.

    ``weights`` is kept as given (dense ndarray or scipy.sparse); per-vertex
    ``Influences`` are kept only in the kernels' float32 layout, from which
    ``rig.weights`` builds a sparse matrix on first use, and ``EditedWeights`` (a brush
    stroke's) as they are until ``rig.weights`` builds their matrix. The kernels
    use their own compact copy, ``skin_weights``. Weights are used as loaded: see
    ``normalized``. ``inverse_bind_matrices`` are general affine; by default the
    inverse of the rest pose's world transforms, so the rest pose leaves the skin
    where the mesh has it.
    """

    def __init__(
        self,
        skeleton: Skeleton,
        mesh: Mesh,
        weights,
        name: str | None = None,
        *,
        inverse_bind_matrices: np.ndarray | None = None,
        _rest_points: np.ndarray | None = None,
    ) -> None:
        # _rest_points: another rig's of this mesh (``with_weights``), checked already.
        if not (issparse(weights) or isinstance(weights, (Influences, SkinWeights, EditedWeights))):
            weights = np.asarray(weights, dtype=np.float64)
        shape = (mesh.num_vertices, skeleton.num_joints)
        if weights.shape != shape:
            raise ValueError(
                f"weights must have shape {shape} (vertices, joints), got {weights.shape}"
            )
        self.skeleton = skeleton
        self.mesh = mesh
        # Influences (glTF's per-vertex lists, often views of a whole file's bytes) are
        # kept only as bound: rig.weights rebuilds the matrix from the kernels' float32
        # layout, and the file can be freed.
        self._weights = None if isinstance(weights, (Influences, SkinWeights)) else weights
        self.name = name
        # A SkinWeights given is bound already (``with_weights``).
        self.skin_weights = weights if isinstance(weights, SkinWeights) else SkinWeights(weights)
        rest_points = _rest_points
        if rest_points is None:
            rest_points = np.empty(mesh.vertices.shape, dtype=np.float32)
            if not native.floats_within(mesh.vertices, np.finfo(np.float32).max, rest_points):
                raise ValueError("vertex coordinates must lie within float32 range (|x| < 3.4e38)")
            rest_points.flags.writeable = False
        self.rest_points = rest_points
        self.inverse_bind_matrices = _inverse_bind_matrices(skeleton, inverse_bind_matrices)
        self._deformers: dict[str, Deformer] = {}
        # For a rig read from glTF or FBX, the file's node index of each skeleton joint (the
        # reader sets it; animations of the same file find their joints through it).
        self.source_nodes: tuple[int, ...] | None = None
        # A glTF, FBX or USD rig's morph targets, their default weights already in rest_points.
        self.morph_targets: tuple[MorphTargets, ...] = ()
        # The skinning the file asks for, where its format says (FBX, USD): "lbs", "dqs"
        # (deformer names), "blended" (FBX's per-point mix of the two), "mixed" (meshes
        # asking differently); None: the file says nothing (the deformers are ours to pick).
        self.skinning_method: str | None = None
        # The file's up axis ("y", "z") and metres per unit, when its format says (USD).
        self.up_axis: str | None = None
        self.meters_per_unit: float | None = None
        # For a rig read from USD, each node's (Skeleton prim path, joint path); the
        # joint path is "" for the Skeleton prim's node and nodes of ours.
        self.source_joints: tuple[tuple[str, str], ...] | None = None
        # (the rig these weights were made from, the rows that differ): see changed_rows.
        self._derived: tuple[weakref.ref, np.ndarray] | None = None

    def __repr__(self) -> str:
        return f"Rig({self.name!r}, {self.skeleton.num_joints} joints, {self.mesh!r})"

    @property
    def weights(self):
        """The (N, J) weights: as given, or a scipy.sparse matrix of given Influences or
        EditedWeights (built on first use)."""
        if self._weights is None:
            self._weights = self.skin_weights.to_csr()
        elif isinstance(self._weights, EditedWeights):
            self._weights = self._weights.to_csr()
        return self._weights

    @property
    def edited_weights(self) -> EditedWeights | None:
        """The EditedWeights these weights were given as (another rig's matrix with some
        rows replaced: a brush stroke's), while ``weights`` has not built their matrix;
        else None. Reading their rows costs in those rows only."""
        return self._weights if isinstance(self._weights, EditedWeights) else None

    @property
    def num_vertices(self) -> int:
        return self.mesh.num_vertices

    @property
    def num_joints(self) -> int:
        return self.skeleton.num_joints

    def skinning_matrices(self, world: np.ndarray) -> np.ndarray:
        """M_j = W_j IBM_j for (J, 4, 4) world transforms: (J, 4, 4) float64."""
        return world @ self.inverse_bind_matrices

    def deformer(
        self,
        method: str = "lbs",
        *,
        progress: Callable[[int, int], None] | None = None,
        cancelled: Callable[[], bool] | None = None,
        cache_dir: str | os.PathLike | None = None,
    ) -> Deformer:
        """This rig's deformer for ``method`` (see ``deform.DEFORMERS``), bound once and
        kept. ValueError names the known methods.

        Binding may take long (the centres of rotation, "cor"): it reports
        ``progress(done, total)``, raises ``skeleton_core.errors.Cancelled`` (keeping
        nothing) once ``cancelled()`` is true, and may cache its work under ``cache_dir``.
        Those given are passed to the deformer's constructor; an already bound deformer
        is returned as it is.
        """
        if method not in self._deformers:
            cls = deformer_class(method)
            given = {"progress": progress, "cancelled": cancelled, "cache_dir": cache_dir}
            options = {name: value for name, value in given.items() if value is not None}
            deformer = cls(self.rest_points, self.mesh.faces, self.skin_weights, **options)
            self._deformers[method] = deformer
        return self._deformers[method]

    def is_bound(self, method: str) -> bool:
        """Whether ``deformer(method)`` is bound already (returns at once)."""
        return method in self._deformers

    def skin(
        self,
        pose: Pose | np.ndarray,
        out: np.ndarray | None = None,
        method: str = "lbs",
        morph_weights: Mapping[int, np.ndarray] | None = None,
    ) -> np.ndarray:
        """Skinned vertices for a Pose or a (J, 3) Euler pose in radians: (N, 3) float32.

        Writes into ``out`` (C-contiguous (N, 3) float32) when given, allocating
        nothing of size N. ``method`` names a deformer; ValueError lists the known ones.
        ``morph_weights`` (index into ``morph_targets`` -> (M,) weights, as a clip
        samples them) replace those sets' default weights before skinning.
        """
        deformer = self.deformer(method)
        if out is None:
            out = np.empty((self.num_vertices, 3), dtype=np.float32)
        world = self.skeleton.world_transforms(pose)
        if morph_weights:
            deformer = copy.copy(deformer)  # the same method, from the morphed rest points
            deformer.rest_points = self.morphed_rest_points(morph_weights)
        deformer.deform(self.skinning_matrices(world), out)
        return out

    def morphed_rest_points(self, morph_weights: Mapping[int, np.ndarray]) -> np.ndarray:
        """The rest points, (N, 3) float32, with ``morph_weights`` in place of the
        defaults (see ``skeleton_core.model.morph``)."""
        out = np.empty_like(self.rest_points)
        return morphed_points(self.rest_points, self.morph_targets, morph_weights, out)

    @cached_property
    def vertex_normals(self) -> VertexNormals:
        """Normals for this rig's faces: ``rig.vertex_normals.compute(points, out)``."""
        return VertexNormals(self.mesh.faces, self.num_vertices)

    def weight_column(self, joint: int) -> np.ndarray:
        """Joint ``joint``'s weight on every vertex, (N,) float64."""
        if self.edited_weights is not None:  # without building the matrix
            return self.edited_weights.column(joint)
        if issparse(self.weights):
            return self.weights[:, [joint]].toarray().ravel().astype(np.float64)
        return np.asarray(self.weights[:, joint], dtype=np.float64)

    @cached_property
    def dominant_joints(self) -> np.ndarray:
        """Each vertex's largest-weight joint, (N,) int; ties go to the lower index."""
        return _dominant(self.weights)

    @cached_property
    def weighted_joints(self) -> np.ndarray:
        """(J,) bool, read-only: whether any vertex has weight on each joint (a glTF
        rigid part's node does, though ``is_joint`` is False there). Read from the
        kernels' layout: no (N, J) matrix is built for it."""
        layout = self.skin_weights
        used = np.zeros(self.num_joints, bool)
        used[layout.table_offsets[layout.weights != 0] // TABLE_STRIDE] = True
        used.flags.writeable = False
        return used

    def weight_row(self, vertex: int) -> np.ndarray:
        """Every joint's weight on vertex ``vertex``, (J,) float64."""
        if self.edited_weights is not None:  # without building the matrix
            return self.edited_weights.rows_of(np.array([vertex])).toarray().ravel()
        if issparse(self.weights):
            return self.weights[[vertex]].toarray().ravel().astype(np.float64)
        return np.asarray(self.weights[vertex], dtype=np.float64)

    def top_weights(self, vertex: int, count: int = 4) -> list[tuple[int, float]]:
        """The vertex's largest weights as (joint, weight), largest first, zeros left out."""
        row = self.weight_row(vertex)
        joints = np.flatnonzero(row)
        joints = joints[np.argsort(-row[joints], kind="stable")[:count]]
        return [(int(j), float(row[j])) for j in joints]

    def weights_report(self, tolerance: float = 1e-3) -> WeightsReport:
        sums = self.skin_weights.row_sums
        deviation = np.abs(sums - 1.0)
        return WeightsReport(
            num_vertices=self.num_vertices,
            rows_off=int(np.count_nonzero(rows_off_one(sums, tolerance))),
            max_deviation=float(deviation.max()) if len(deviation) else 0.0,
            unweighted=int(np.count_nonzero(sums == 0)),
            tolerance=tolerance,
        )

    def normalized(self) -> Rig:
        """A copy whose weight rows sum to 1 (rows with no weight stay empty)."""
        divisors = row_divisors(self.skin_weights.row_sums)
        if issparse(self.weights):
            import scipy.sparse

            weights = scipy.sparse.csr_array(self.weights, dtype=np.float64, copy=True)
            weights.data /= np.repeat(divisors, np.diff(weights.indptr))
        else:
            weights = np.asarray(self.weights, dtype=np.float64) / divisors[:, None]
        return self.with_weights(weights)

    def with_weights(self, weights, changed_rows: np.ndarray | None = None) -> Rig:
        """A new rig with (N, J) ``weights`` (dense, scipy.sparse, Influences or
        EditedWeights, root column included) in place of this one's, and all else
        shared: skeleton, mesh, name, inverse bind matrices, rest points, what the
        reader recorded of the file (source nodes, morph targets, skinning method, up
        axis, units).
        ValueError for weights of another shape or that the kernels cannot bind.

        ``changed_rows``: the (K,) sorted vertices whose rows differ from this rig's (a
        ``RepairResult.changed``), all others equal bit for bit. Then only those rows
        are bound (``SkinWeights.with_rows``), the deformers bound here that can be are
        carried over (``Deformer.rebound``), and ``changed_rows(this rig)`` gives them,
        so a posed skin re-skins those rows only. With EditedWeights too, the work is
        in those rows (and the rows their layouts keep apart, see
        ``SkinWeights.with_rows``), not in N: the matrix is built when ``weights`` is
        asked for."""
        if changed_rows is None:
            layout = weights
        else:
            changed_rows = np.asarray(changed_rows, dtype=np.int64)
            layout = self.skin_weights.with_rows(weights, changed_rows)
        rig = Rig(
            self.skeleton,
            self.mesh,
            layout,
            self.name,
            inverse_bind_matrices=self.inverse_bind_matrices,
            _rest_points=self.rest_points,  # as a reader left them (morph defaults in)
        )
        if layout is not weights and not isinstance(weights, Influences):
            kept = issparse(weights) or isinstance(weights, EditedWeights)
            rig._weights = weights if kept else np.asarray(weights, np.float64)
        for attribute in _FILE_FACTS:
            setattr(rig, attribute, getattr(self, attribute))
        if "vertex_normals" in self.__dict__:  # the same mesh: its normals' index sets
            rig.vertex_normals = self.vertex_normals
        if changed_rows is not None:
            changed_rows.flags.writeable = False
            rig._derived = (weakref.ref(self), changed_rows)
            for method, deformer in self._deformers.items():
                carried = deformer.rebound(rig.rest_points, rig.skin_weights, changed_rows)
                if carried is not None:
                    rig._deformers[method] = carried
            if "dominant_joints" in self.__dict__:
                dominant = self.dominant_joints.copy()
                dominant[changed_rows] = _dominant(rows_of(weights, changed_rows))
                rig.dominant_joints = dominant
        return rig

    def changed_rows(self, other: Rig) -> np.ndarray | None:
        """The (K,) vertices whose weights differ between this rig and ``other`` when one
        was made from the other by ``with_weights(..., changed_rows)`` (a repair, its
        undo), else None (not known: treat every row as changed)."""
        for rig, base in ((self, other), (other, self)):
            if rig._derived is not None and rig._derived[0]() is base:
                return rig._derived[1]
        return None


def _dominant(weights) -> np.ndarray:
    """Each row's largest-weight column, (N,) int; ties go to the lower index."""
    if issparse(weights) or isinstance(weights, Influences):
        if isinstance(weights, Influences):
            weights = weights.to_csr()
        indptr, indices, data, _ = csr_parts(weights)
        return row_argmax(indptr, indices.astype(np.int64), data)
    return np.argmax(np.asarray(weights), axis=1)


def _inverse_bind_matrices(skeleton: Skeleton, given: np.ndarray | None) -> np.ndarray:
    """Checked read-only (J, 4, 4) IBMs; by default the inverse of the rest pose's world
    transforms (rigid when no joint is scaled, exact for pure translations)."""
    if given is None:
        rest = skeleton.rest_world_transforms
        rigid = np.all(skeleton.rest_scales == 1.0)
        inverse = rigid_inverse(rest) if rigid else np.linalg.inv(rest)
    else:
        inverse = np.array(given, dtype=np.float64)
        shape = (skeleton.num_joints, 4, 4)
        if inverse.shape != shape:
            raise ValueError(f"inverse_bind_matrices must have shape {shape}, got {inverse.shape}")
        bad = np.flatnonzero(~np.all(np.isfinite(inverse), axis=(1, 2)))
        if len(bad):
            raise ValueError(f"joint {bad[0]}: inverse bind matrix must be finite")
        affine = np.all(inverse[:, 3] == [0.0, 0.0, 0.0, 1.0], axis=1)
        if not affine.all():
            joint = int(np.flatnonzero(~affine)[0])
            raise ValueError(f"joint {joint}: inverse bind matrix's last row must be 0 0 0 1")
    inverse.flags.writeable = False
    return inverse
