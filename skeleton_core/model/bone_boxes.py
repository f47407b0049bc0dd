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
    """The least rotations taking +x onto each unit direction, (B, 3) -> (B, 3, 3):
    Rodrigues' formula about x cross d, with (1 - cos) / sin^2 = 1 / (1 + cos); for
    d = -x (to rounding), where the axis is not defined, a half turn about z."""
    x, y, z = directions.T
    rotations = np.empty((len(directions), 3, 3))
    opposite = 1.0 + x < 1e-12
    factor = 1.0 / np.where(opposite, 1.0, 1.0 + x)
    # K = [x cross d]_x with x cross d = (0, -z, y); R = I + K + factor K^2.
    rotations[:, 0, 0] = x
    rotations[:, 0, 1] = -y
    rotations[:, 0, 2] = -z
    rotations[:, 1, 0] = y
    rotations[:, 1, 1] = 1.0 - factor * y * y
    rotations[:, 1, 2] = -factor * y * z
    rotations[:, 2, 0] = z
    rotations[:, 2, 1] = -factor * y * z
    rotations[:, 2, 2] = 1.0 - factor * z * z
    rotations[opposite] = np.diag([-1.0, -1.0, 1.0])
    return rotations


def _rotations(linear: np.ndarray) -> np.ndarray:
    """The rotations R of linear = R S (polar decomposition, S symmetric, R a rotation
    even where det < 0), (B, 3, 3); NaN where the matrix is not finite.

    A rotation times a uniform scale s (negative for a mirror) is R = A / s, read from
    A^T A = s^2 I without an SVD: glTF rigs are nearly always so.
    """
    gram = np.swapaxes(linear, 1, 2) @ linear
    squared = np.einsum("bii->b", gram) / 3
    spread = np.abs(gram - squared[:, None, None] * np.eye(3)).max(axis=(1, 2))
    if np.all(spread <= 1e-10 * squared) and np.all(squared > 0):
        scale = np.sign(np.linalg.det(linear)) * np.sqrt(squared)
        return linear / scale[:, None, None]
    rotations, _ = polar_parts(linear)
    return rotations


def _unit(vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unit vectors, lengths) of (B, 3) vectors; zero vectors stay zero."""
    lengths = np.linalg.norm(vectors, axis=1)
    safe = np.where(lengths > 0, lengths, 1.0)
    return vectors / safe[:, None], lengths


def _subtree_any(skeleton: Skeleton, flags: np.ndarray) -> np.ndarray:
    """(J,) bool: whether each node or any node below it has the flag."""
    out = np.array(flags, dtype=bool)
    parents = np.asarray(skeleton.parents)
    for joint in reversed(skeleton.order):  # children before their parents
        if parents[joint] >= 0 and out[joint]:
            out[parents[joint]] = True
    return out


def _drawn_bones(skeleton: Skeleton, weighted: np.ndarray | None, pairs: np.ndarray):
    """(B,) bool for the (B, 2) parent-child ``pairs``: the child leads to a joint (a
    node holding only a rigid mesh is no bone), and, with ``weighted``, the bone deforms:
    the child's subtree carries weight, or the child is a leaf of a weighted parent."""
    parent, child = pairs[:, 0], pairs[:, 1]
    keep = _subtree_any(skeleton, skeleton.is_joint)[child]
    if weighted is not None and np.any(weighted):
        weighted = np.asarray(weighted, bool)
        parents = np.asarray(skeleton.parents)
        leaf = np.bincount(parents[parents >= 0], minlength=len(parents)) == 0
        keep &= _subtree_any(skeleton, weighted)[child] | (leaf[child] & weighted[parent])
    return keep


class BoneBoxes:
    """The drawable bones of a skeleton: parent-child pairs of non-zero rest length
    whose parent is a joint (a non-joint node, ``is_joint`` False, only carries its
    children).

    ``parents``, ``children``: (B,) joint indices; ``lengths``: (B,) world lengths at
    rest; ``size``: the rest skeleton's largest extent in world units (1 for a point).
    """

    def __init__(self, skeleton: Skeleton, weighted: np.ndarray | None = None) -> None:
        """``weighted``: (J,) bool, the nodes that carry weight (``Rig.weighted_joints``).
        Given, a bone is drawn only where it deforms: its child's subtree carries
        weight, or the child is a leaf of a weighted parent (an end bone). Control
        bones (Blender's IK and pole targets under the root) weight nothing and sit
        outside the body: they keep their joint sphere but get no box. A node that
        only holds a rigid mesh (no joint below it) is no bone either: its origin is
        the mesh's pivot, wherever the modeller put it."""
        pairs = skeleton.bone_pairs
        rest = skeleton.rest_world_transforms
        positions = rest[:, :3, 3]
        lengths = np.linalg.norm(positions[pairs[:, 1]] - positions[pairs[:, 0]], axis=1)
        extent = float(np.ptp(positions, axis=0).max()) if len(positions) else 0.0
        self.size = extent if extent > 0 else 1.0
        keep = (lengths > _ZERO_LENGTH * self.size) & skeleton.is_joint[pairs[:, 0]]
        keep &= _drawn_bones(skeleton, weighted, pairs)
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
        rotations = _rotations(world[self.parents, :3, :3])
        no_rotation = ~np.all(np.isfinite(rotations), axis=(1, 2))
        rotations[no_rotation] = np.eye(3)
        # The bone's direction seen in its parent's rotated frame (rest offset if none).
        local = np.einsum("bji,bj->bi", rotations, directions)
        flat = lengths <= _ZERO_LENGTH * self.size
        local[flat] = self._rest_local[flat]
        boxes = matrix_to_quaternion(rotations @ _align_x_to(local))  # one conversion, w >= 0
        return (start + end) / 2, boxes[:, [3, 0, 1, 2]], lengths
