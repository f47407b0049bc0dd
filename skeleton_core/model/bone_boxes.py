"""Bone boxes for drawing: a box from each parent joint to each child.

A bone from parent p to child c is rigid in the parent's frame, so its world
rotation is R_p(world) times a fixed rotation taking +x onto the offset t_c.
(Joints with non-unit scale would need the scale taken out of R_p first.)
"""

from __future__ import annotations

import numpy as np

from .skeleton import Skeleton
from .transforms import matrix_to_quaternion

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


class BoneBoxes:
    """The drawable bones of a skeleton: parent-child pairs of non-zero length whose
    parent is a joint (a non-joint node, ``is_joint`` False, only carries its children).

    ``parents``, ``children``: (B,) joint indices; ``lengths``: (B,).
    """

    def __init__(self, skeleton: Skeleton) -> None:
        pairs = skeleton.bone_pairs
        offsets = skeleton.offsets[pairs[:, 1]]
        lengths = np.linalg.norm(offsets, axis=1)
        size = max(float(np.ptp(skeleton.rest_world_transforms[:, :3, 3], axis=0).max()), 1.0)
        keep = (lengths > _ZERO_LENGTH * size) & skeleton.is_joint[pairs[:, 0]]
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
        return (start + end) / 2, matrix_to_quaternion(rotations)[:, [3, 0, 1, 2]]
