"""Bone boxes for drawing: a box from each parent joint to each child.

A bone from parent p to child c runs from the parent's world position to the child's.
Its box turns with the parent: its world rotation is R_p (the rotation of the parent's
world transform, any scale taken out) times the minimal rotation taking +x onto the
bone's direction in that frame, which is the rest offset t_c until a pose moves the
child (a clip's translations) or stretches the parent (its scales).
"""

from __future__ import annotations

import numpy as np

from .skeleton import Skeleton
from .transforms import matrix_to_quaternion

# Offsets shorter than this (relative to the skeleton's size) are zero-length bones.
_ZERO_LENGTH = 1e-9
# Unit directions this close are one: a pose of rotations alone keeps the rest direction.
_SAME_DIRECTION = 1e-12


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
        self._shortest = _ZERO_LENGTH * size
        keep = (lengths > self._shortest) & skeleton.is_joint[pairs[:, 0]]
        self.parents = pairs[keep, 0]
        self.children = pairs[keep, 1]
        self.lengths = lengths[keep]
        self._directions = offsets[keep] / self.lengths[:, None]
        self._align = _align_x_to(self._directions)

    def __len__(self) -> int:
        return len(self.lengths)

    def frames(self, world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bone centres (B, 3) and orientations (B, 4) as unit quaternions (w, x, y, z),
        each taking +x from the parent's world position towards the child's (see
        ``lengths_at`` for how far).

        world: (J, 4, 4) world transforms of the current pose.
        """
        start = world[self.parents, :3, 3]
        end = world[self.children, :3, 3]
        if len(start) == 0:
            return (start + end) / 2, np.zeros((0, 4))
        turn = _rotation_part(world[self.parents, :3, :3])
        local = np.einsum("bji,bj->bi", turn, end - start)  # R_p^T (end - start)
        length = np.linalg.norm(local, axis=1)
        direction = local / np.maximum(length, self._shortest)[:, None]
        # Turned only where the child moved in its parent's frame (a clip's translations
        # and scales); a bone shrunk to nothing keeps its rest direction.
        moved = (length > self._shortest) & (
            np.abs(direction - self._directions).max(axis=1) > _SAME_DIRECTION
        )
        align = self._align
        if moved.any():
            align = align.copy()
            align[moved] = _align_x_to(direction[moved])
        return (start + end) / 2, matrix_to_quaternion(turn @ align)[:, [3, 0, 1, 2]]

    def lengths_at(self, world: np.ndarray) -> np.ndarray:
        """(B,) each bone's length at the pose of (J, 4, 4) ``world``."""
        return np.linalg.norm(world[self.children, :3, 3] - world[self.parents, :3, 3], axis=1)


def _rotation_part(linear: np.ndarray) -> np.ndarray:
    """(B, 3, 3) the rotations of (B, 3, 3) linear maps (their polar factors): the maps
    themselves when they hold no scale, as most poses' joints do."""
    gram = np.swapaxes(linear, 1, 2) @ linear
    scaled = np.flatnonzero(np.abs(gram - np.eye(3)).max(axis=(1, 2)) > 1e-9)
    if len(scaled) == 0:
        return linear
    out = linear.copy()
    u, _, vt = np.linalg.svd(linear[scaled])
    flip = np.linalg.det(u @ vt) < 0  # a mirroring scale: keep a proper rotation
    u[flip, :, -1] *= -1
    out[scaled] = u @ vt
    return out
