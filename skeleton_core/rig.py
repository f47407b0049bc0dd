"""A rig: skeleton, skin mesh and the weights binding them; and loading one from disk."""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from ._sparse import issparse
from .attach_format import read_attach
from .errors import RigFormatError
from .mesh import Mesh
from .normals import VertexNormals
from .obj_format import read_obj
from .skel_format import read_skel
from .skeleton import Skeleton
from .skinning import SkinWeights, skin, world_to_skinning

RIG_SUFFIXES = (".skel", ".obj", ".attach")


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
    """A skeleton, a skin mesh and (N, J) weights, with the root column included.

    ``weights`` is kept as given (dense ndarray or scipy.sparse); the kernel
    uses its own compact copy. Weights are used as loaded: see ``normalized``.
    """

    def __init__(self, skeleton: Skeleton, mesh: Mesh, weights, name: str | None = None) -> None:
        if not issparse(weights):
            weights = np.asarray(weights, dtype=np.float64)
        shape = (mesh.num_vertices, skeleton.num_joints)
        if weights.shape != shape:
            raise ValueError(
                f"weights must have shape {shape} (vertices, joints), got {weights.shape}"
            )
        self.skeleton = skeleton
        self.mesh = mesh
        self.weights = weights
        self.name = name
        self._skin_weights = SkinWeights(weights)
        if np.any(np.abs(mesh.vertices) > np.finfo(np.float32).max):
            raise ValueError("vertex coordinates must lie within float32 range (|x| < 3.4e38)")
        self._rest = np.ascontiguousarray(mesh.vertices, dtype=np.float32)

    def __repr__(self) -> str:
        return f"Rig({self.name!r}, {self.skeleton.num_joints} joints, {self.mesh!r})"

    @property
    def num_vertices(self) -> int:
        return self.mesh.num_vertices

    @property
    def num_joints(self) -> int:
        return self.skeleton.num_joints

    def skin(self, angles: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Skinned vertices for a (J, 3) pose in radians: (N, 3) float32.

        Writes into ``out`` (C-contiguous (N, 3) float32) when given, allocating
        nothing of size N.
        """
        if out is None:
            out = np.empty((self.num_vertices, 3), dtype=np.float32)
        world = self.skeleton.world_transforms(angles)
        return skin(self._rest, self._skin_weights, world_to_skinning(self.skeleton, world), out)

    @cached_property
    def vertex_normals(self) -> VertexNormals:
        """Normals for this rig's faces: ``rig.vertex_normals.compute(points, out)``."""
        return VertexNormals(self.mesh.faces, self.num_vertices)

    def weight_column(self, joint: int) -> np.ndarray:
        """Joint ``joint``'s weight on every vertex, (N,) float64."""
        if issparse(self.weights):
            return self.weights[:, [joint]].toarray().ravel().astype(np.float64)
        return np.asarray(self.weights[:, joint], dtype=np.float64)

    @cached_property
    def dominant_joints(self) -> np.ndarray:
        """Each vertex's largest-weight joint, (N,) int; ties go to the lower index."""
        if issparse(self.weights):
            import scipy.sparse

            return np.asarray(scipy.sparse.csr_array(self.weights).argmax(axis=1)).ravel()
        return np.argmax(np.asarray(self.weights), axis=1)

    def weight_row(self, vertex: int) -> np.ndarray:
        """Every joint's weight on vertex ``vertex``, (J,) float64."""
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
        sums = self._skin_weights.row_sums
        deviation = np.abs(sums - 1.0)
        return WeightsReport(
            num_vertices=self.num_vertices,
            rows_off=int(np.count_nonzero(deviation > tolerance)),
            max_deviation=float(deviation.max()) if len(deviation) else 0.0,
            unweighted=int(np.count_nonzero(sums == 0)),
            tolerance=tolerance,
        )

    def normalized(self) -> Rig:
        """A copy whose weight rows sum to 1 (rows with no weight stay empty)."""
        sums = self._skin_weights.row_sums
        scale = np.divide(1.0, sums, out=np.zeros_like(sums), where=sums > 0)
        if issparse(self.weights):
            import scipy.sparse

            weights = scipy.sparse.csr_array(scipy.sparse.diags_array(scale) @ self.weights)
        else:
            weights = np.asarray(self.weights, dtype=np.float64) * scale[:, None]
        return Rig(self.skeleton, self.mesh, weights, self.name)


def rig_paths(path: str | os.PathLike) -> tuple[Path, Path, Path]:
    """The .skel, .obj and .attach paths for a base path, one of the three files, or a folder
    holding exactly one .skel."""
    path = Path(path)
    if path.is_dir():
        skels = sorted(path.glob("*.skel"))
        if len(skels) != 1:
            found = "no .skel file" if not skels else f"{len(skels)} .skel files"
            raise RigFormatError(path, None, f"the folder holds {found}; open one of its files")
        path = skels[0]
    base = path.with_suffix("") if path.suffix.lower() in RIG_SUFFIXES else path
    skel, obj, attach = (_sibling(base, suffix) for suffix in RIG_SUFFIXES)
    return skel, obj, attach


def _sibling(base: Path, suffix: str) -> Path:
    """``base`` + ``suffix``, or the one file beside it that matches ignoring case
    (``Model1.OBJ``): rigs come from systems where case does not matter."""
    exact = Path(f"{base}{suffix}")
    if exact.is_file() or not base.parent.is_dir():
        return exact
    wanted = exact.name.lower()
    matches = [p for p in base.parent.iterdir() if p.name.lower() == wanted and p.is_file()]
    return matches[0] if len(matches) == 1 else exact


def load_rig(path: str | os.PathLike) -> Rig:
    """Load a rig from its base path (``path/Model1``), any one of its three files, or a
    folder with one rig. Raises RigFormatError naming the file (and line) at fault."""
    paths = rig_paths(path)
    for sibling in paths:
        if not sibling.is_file():
            raise RigFormatError(
                sibling, None, "file not found (a rig needs .skel, .obj and .attach)"
            )
    skel_path, obj_path, attach_path = paths
    skeleton = read_skel(skel_path)
    mesh = read_obj(obj_path)
    weights = read_attach(attach_path, skeleton.num_joints, mesh.num_vertices)
    try:
        return Rig(skeleton, mesh, weights, name=skel_path.stem)
    except ValueError as error:  # values the float32 kernels cannot hold
        where = obj_path if "vertex" in str(error) else attach_path
        raise RigFormatError(where, None, str(error)) from None
