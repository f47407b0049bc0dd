"""Bone boxes for drawing: a box from each parent joint's world position to its child's.

Everything comes from the pose's world transforms, whatever the scales on the way (a
Blender armature node scaled 0.01 over joints in centimetres, a mirrored limb):

- the box's length is the world distance from parent to child, per pose;
- its +x runs along that segment; its roll is the parent's world rotation with the
  scale taken out (the rotation of the polar decomposition W_p = R_p S_p): +x is turned
  onto the bone by the least rotation from the direction R_p x. A parent whose matrix
  gives no rotation (not finite) takes the least rotation from world +x.

A bone of zero length in some pose keeps the orientation it would have along its rest
offset, so every quaternion stays finite.
"""

from __future__ import annotations

import numpy as np

from ..deform.rigid_parts import polar_parts
from .skeleton import Skeleton
from .transforms import matrix_to_quaternion

# Bones shorter than this (relative to the skeleton's size) are zero-length bones.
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


def _unit(vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unit vectors, lengths) of (B, 3) vectors; zero vectors stay zero."""
    lengths = np.linalg.norm(vectors, axis=1)
    safe = np.where(lengths > 0, lengths, 1.0)
    return vectors / safe[:, None], lengths


class BoneBoxes:
    """The drawable bones of a skeleton: parent-child pairs of non-zero rest length
    whose parent is a joint (a non-joint node, ``is_joint`` False, only carries its
    children).

    ``parents``, ``children``: (B,) joint indices; ``lengths``: (B,) world lengths at
    rest; ``size``: the rest skeleton's largest extent in world units (1 for a point).
    """

    def __init__(self, skeleton: Skeleton) -> None:
        pairs = skeleton.bone_pairs
        rest = skeleton.rest_world_transforms
        positions = rest[:, :3, 3]
        lengths = np.linalg.norm(positions[pairs[:, 1]] - positions[pairs[:, 0]], axis=1)
        extent = float(np.ptp(positions, axis=0).max()) if len(positions) else 0.0
        self.size = extent if extent > 0 else 1.0
        keep = (lengths > _ZERO_LENGTH * self.size) & skeleton.is_joint[pairs[:, 0]]
        self.parents = pairs[keep, 0]
        self.children = pairs[keep, 1]
        self.lengths = lengths[keep]
        # The bone's direction in its parent's frame, for a pose that shrinks it to nothing.
        self._rest_local, _ = _unit(skeleton.offsets[self.children])

    def __len__(self) -> int:
        return len(self.lengths)

    def frames(self, world: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Bone centres (B, 3), orientations (B, 4) as unit quaternions (w, x, y, z), each
        taking +x from the parent joint towards the child, and lengths (B,), the world
        distances between them.

        world: (J, 4, 4) world transforms of the current pose.
        """
        start = world[self.parents, :3, 3]
        end = world[self.children, :3, 3]
        directions, lengths = _unit(end - start)
        if len(lengths) == 0:
            return (start + end) / 2, np.zeros((0, 4)), lengths
        rotations, _ = polar_parts(world[self.parents, :3, :3])
        no_rotation = ~np.all(np.isfinite(rotations), axis=(1, 2))
        rotations[no_rotation] = np.eye(3)
        # The bone's direction seen in its parent's rotated frame (rest offset if none).
        local = np.einsum("bji,bj->bi", rotations, directions)
        flat = lengths <= _ZERO_LENGTH * self.size
        local[flat] = self._rest_local[flat]
        boxes = rotations @ _align_x_to(local)
        return (start + end) / 2, matrix_to_quaternion(boxes)[:, [3, 0, 1, 2]], lengths
