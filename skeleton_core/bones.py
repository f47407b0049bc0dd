"""Bone geometry for drawing: a box from each parent joint to each child.

A bone from parent p to child c is rigid in the parent's frame, so its world
rotation is R_p(world) times a fixed rotation taking +x onto the offset t_c.
"""

from __future__ import annotations

import numpy as np

from .skeleton import Skeleton

# Offsets shorter than this (relative to the skeleton's size) are zero-length bones.
_ZERO_LENGTH = 1e-9


def _align_x_to(directions: np.ndarray) -> np.ndarray:
    """Rotations taking +x onto each unit direction, (B, 3) -> (B, 3, 3).

    The minimal rotation (about x cross d); for d = -x, a half turn about z.
    """
    x = np.array([1.0, 0.0, 0.0])
    axis = np.cross(x, directions)  # (B, 3), |axis| = sin(angle)
    cos = directions @ x  # (B,)
    skew = np.zeros((len(directions), 3, 3))
    skew[:, 0, 1], skew[:, 0, 2] = -axis[:, 2], axis[:, 1]
    skew[:, 1, 0], skew[:, 1, 2] = axis[:, 2], -axis[:, 0]
    skew[:, 2, 0], skew[:, 2, 1] = -axis[:, 1], axis[:, 0]
    # Rodrigues with (1 - cos) / sin^2 = 1 / (1 + cos), valid away from d = -x.
    opposite = cos < -1 + 1e-12
    factor = np.where(opposite, 0.0, 1.0 / np.where(opposite, 1.0, 1.0 + cos))
    rot = np.eye(3) + skew + factor[:, None, None] * (skew @ skew)
    rot[opposite] = np.diag([-1.0, -1.0, 1.0])
    return rot


class Bones:
    """The drawable bones of a skeleton: parent-child pairs of non-zero length.

    ``parents``, ``children``: (B,) joint indices; ``lengths``: (B,).
    """

    def __init__(self, skeleton: Skeleton) -> None:
        pairs = skeleton.bones
        offsets = skeleton.offsets[pairs[:, 1]]
        lengths = np.linalg.norm(offsets, axis=1)
        size = max(float(np.ptp(skeleton.bind_transforms[:, :3, 3], axis=0).max()), 1.0)
        keep = lengths > _ZERO_LENGTH * size
        self.parents = pairs[keep, 0]
        self.children = pairs[keep, 1]
        self.lengths = lengths[keep]
        self._align = _align_x_to(offsets[keep] / self.lengths[:, None])

    def __len__(self) -> int:
        return len(self.lengths)

    def frames(self, world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bone centres (B, 3) and orientations (B, 4) as unit quaternions (w, x, y, z),
        each taking +x along its bone.

        world: (J, 4, 4) world transforms of the current pose.
        """
        start = world[self.parents, :3, 3]
        end = world[self.children, :3, 3]
        rotations = world[self.parents, :3, :3] @ self._align
        if len(rotations) == 0:
            return (start + end) / 2, np.zeros((0, 4))
        return (start + end) / 2, rotation_quaternions(rotations)


def rotation_quaternions(rotations: np.ndarray) -> np.ndarray:
    """Unit quaternions (w, x, y, z) of rotation matrices, (B, 3, 3) -> (B, 4).

    A = 4 q q^T is built from the matrix entries; its row with the largest diagonal
    gives q without cancellation (Shepperd's method). Written here rather than taken
    from scipy.spatial, whose import alone costs a fifth of a second at start-up.
    """
    m = rotations
    trace = np.einsum("bii->b", m)
    a = np.empty((len(m), 4, 4))
    a[:, 0, 0] = 1 + trace
    a[:, 1, 1] = 1 + 2 * m[:, 0, 0] - trace
    a[:, 2, 2] = 1 + 2 * m[:, 1, 1] - trace
    a[:, 3, 3] = 1 + 2 * m[:, 2, 2] - trace
    a[:, 0, 1] = a[:, 1, 0] = m[:, 2, 1] - m[:, 1, 2]
    a[:, 0, 2] = a[:, 2, 0] = m[:, 0, 2] - m[:, 2, 0]
    a[:, 0, 3] = a[:, 3, 0] = m[:, 1, 0] - m[:, 0, 1]
    a[:, 1, 2] = a[:, 2, 1] = m[:, 0, 1] + m[:, 1, 0]
    a[:, 1, 3] = a[:, 3, 1] = m[:, 0, 2] + m[:, 2, 0]
    a[:, 2, 3] = a[:, 3, 2] = m[:, 1, 2] + m[:, 2, 1]
    k = np.argmax(np.einsum("bii->bi", a), axis=1)
    rows = a[np.arange(len(m)), k]  # 4 q_k q
    q = rows / (2 * np.sqrt(rows[np.arange(len(m)), k]))[:, None]
    return q * np.where(q[:, :1] < 0, -1.0, 1.0)  # w >= 0, one of the two equal answers
