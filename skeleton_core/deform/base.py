"""The deformer seam: what every skinning method provides.

A deformer is bound once to a rig (its rest points, faces and weights), where it
may prepare per-rig data, then poses those points for (J, 4, 4) skinning matrices
M_j = W_j(pose) IBM_j, for all vertices or only some rows.

Long preparations report ``progress(done, total)``, stop with
``skeleton_core.errors.Cancelled`` when ``cancelled()`` turns true, and may keep their
results in the caller's ``cache_dir``; methods with nothing to prepare ignore all three.
"""

from __future__ import annotations

import os
from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np

from ..model.skin_weights import SkinWeights
from .buffers import check_points

Progress = Callable[[int, int], None]
CancelCheck = Callable[[], bool]


class Deformer(ABC):
    """One skinning method bound to one rig.

    rest_points: (N, 3) float32, read-only; faces: (F, 3) int; weights: the rig's
    SkinWeights. Subclasses keep what they prepare; ``deform`` allocates nothing of
    size N.
    """

    #: The name ``Rig.skin(method=...)`` knows it by.
    name: str = ""
    #: Whether a vertex's posed point depends on its own weight row only (LBS, DQS); not
    #: so for CoR, whose centres weigh every triangle: new weights there move every vertex.
    per_row: bool = False

    def __init__(
        self,
        rest_points: np.ndarray,
        faces: np.ndarray,
        weights: SkinWeights,
        *,
        progress: Progress | None = None,
        cancelled: CancelCheck | None = None,
        cache_dir: str | os.PathLike | None = None,
    ) -> None:
        self.rest_points = rest_points
        self.faces = faces
        self.weights = weights

    def check_arguments(self, skinning_matrices: np.ndarray, out: np.ndarray) -> None:
        """Refuse a rest or ``out`` buffer not (N, 3) float32, or matrices not (J, 4, 4):
        the kernels index J joints' blocks."""
        count, joints = self.weights.shape
        check_points("rest", self.rest_points, count)
        check_points("out", out, count, writable=True)
        if np.shape(skinning_matrices) != (joints, 4, 4):
            raise ValueError(
                f"skinning matrices must be ({joints}, 4, 4), got {np.shape(skinning_matrices)}"
            )

    @abstractmethod
    def deform(
        self, skinning_matrices: np.ndarray, out: np.ndarray, rows: np.ndarray | None = None
    ) -> None:
        """Write posed points for (J, 4, 4) ``skinning_matrices`` into (N, 3) float32
        ``out``; only the vertices listed in ``rows`` (int64) when given."""

    def rebound(
        self, rest_points: np.ndarray, weights: SkinWeights, changed_rows: np.ndarray
    ) -> Deformer | None:
        """This method bound to other ``weights`` whose (K,) ``changed_rows`` differ from
        this one's (the same rest points and faces), reusing what it prepared for the
        other rows; None when it cannot (its preparation depends on every row), and the
        rig binds it afresh when asked. Methods that prepare nothing per rig (LBS)
        cost nothing here."""
        return None

    def rows_moved_by(self, joints: np.ndarray) -> np.ndarray:
        """(N,) bool: the vertices whose position can change when the (J,) bool ``joints``
        move. For methods that blend per vertex, those with weight on any of them."""
        return self.weights.rows_using(joints)
