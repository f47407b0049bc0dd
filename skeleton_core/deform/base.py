"""The deformer seam: what every skinning method provides.

A deformer is bound once to a rig (its rest points, faces and weights), where it
may prepare per-rig data, then poses those points for (J, 4, 4) skinning matrices
M_j = W_j(pose) IBM_j, for all vertices or only some rows.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from .skin_weights import SkinWeights


class Deformer(ABC):
    """One skinning method bound to one rig.

    rest_points: (N, 3) float32, read-only; faces: (F, 3) int; weights: the rig's
    SkinWeights. Subclasses keep what they prepare; ``deform`` allocates nothing of
    size N.
    """

    #: The name ``Rig.skin(method=...)`` knows it by.
    name: str = ""

    def __init__(self, rest_points: np.ndarray, faces: np.ndarray, weights: SkinWeights) -> None:
        self.rest_points = rest_points
        self.faces = faces
        self.weights = weights

    @abstractmethod
    def deform(
        self, skinning_matrices: np.ndarray, out: np.ndarray, rows: np.ndarray | None = None
    ) -> None:
        """Write posed points for (J, 4, 4) ``skinning_matrices`` into (N, 3) float32
        ``out``; only the vertices listed in ``rows`` (int64) when given."""

    def rows_moved_by(self, joints: np.ndarray) -> np.ndarray:
        """(N,) bool: the vertices whose position can change when the (J,) bool ``joints``
        move. For methods that blend per vertex, those with weight on any of them."""
        return self.weights.rows_using(joints)
