"""Joint hierarchy and forward kinematics.

Joint j has a rest translation t_j (its offset from its parent), a rest rotation
q_j and a rest scale s_j, and a parent index p_j, -1 for the one root. A pose
gives each joint a local TRS (see ``Pose``):

    L_j = T(t_j) R(q_j) S(s_j)        W_j = W_parent(j) L_j,   W_root = L_root

An Euler pose (rx, ry, rz) per joint, the spin boxes' edit, means rotation
R_rest_j Rx(rx) Ry(ry) Rz(rz) with rest translation and scale. 6.837 rigs have
R_rest = I and s = 1: their definition exactly.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property

import numpy as np

from .. import native
from .pose import UNIT_TOLERANCE, Pose
from .transforms import (
    IDENTITY_QUATERNION,
    euler_xyz_to_quaternion,
    quaternion_multiply,
    trs_matrices,
)


class SkeletonError(ValueError):
    """An invalid joint tree. ``joint`` is the offending joint's index, if one is."""

    def __init__(self, message: str, joint: int | None = None) -> None:
        super().__init__(message)
        self.joint = joint


def _validate_tree(parents: np.ndarray) -> tuple[np.ndarray, list[list[int]]]:
    """Check that ``parents`` is one tree; return each joint's depth (J,) and children."""
    count = len(parents)
    for joint, parent in enumerate(parents):
        if parent == joint:
            raise SkeletonError(f"joint {joint} is its own parent", joint)
        if parent < -1 or parent >= count:
            raise SkeletonError(
                f"joint {joint} has parent {parent}, outside -1..{count - 1}", joint
            )
    roots = np.flatnonzero(parents == -1)
    if len(roots) == 0:
        raise SkeletonError("no root joint (a joint with parent -1)")
    if len(roots) > 1:
        raise SkeletonError(
            f"more than one root: joints {', '.join(map(str, roots))} have parent -1",
            int(roots[1]),
        )

    depth = np.full(count, -1, dtype=np.intp)
    depth[roots[0]] = 0
    children = _children_lists(parents)
    frontier = [int(roots[0])]
    while frontier:
        nxt = [c for j in frontier for c in children[j]]
        for c in nxt:
            depth[c] = depth[parents[c]] + 1
        frontier = nxt
    unreached = np.flatnonzero(depth < 0)
    if len(unreached):
        # Every unreached joint leads up into a cycle; walk up to a joint on it.
        seen: set[int] = set()
        joint = int(unreached[0])
        while joint not in seen:
            seen.add(joint)
            joint = int(parents[joint])
        raise SkeletonError(f"joint {joint} is part of a parent cycle", joint)
    return depth, children


def _children_lists(parents: np.ndarray) -> list[list[int]]:
    children: list[list[int]] = [[] for _ in range(len(parents))]
    for joint, parent in enumerate(parents):
        if parent >= 0:
            children[parent].append(joint)
    return children


class Skeleton:
    """A validated joint tree. Indices stay in file order; parents may come after children.

    offsets:        (J, 3) float64 rest translations relative to the parent.
    parents:        (J,) int parent indices, -1 for the root.
    names:          J strings, default ``"joint <index>"``.
    rest_rotations: (J, 4) unit quaternions (x, y, z, w), default identity.
    rest_scales:    (J, 3), default ones.
    is_joint:       (J,) bool, default all True. False marks a node that only carries
                    its children (a glTF ancestor outside the skin's joints): it moves
                    them, but no vertex is weighted to it.
    """

    def __init__(
        self,
        offsets: np.ndarray,
        parents: Sequence[int] | np.ndarray,
        names: Sequence[str] | None = None,
        *,
        rest_rotations: np.ndarray | None = None,
        rest_scales: np.ndarray | None = None,
        is_joint: Sequence[bool] | np.ndarray | None = None,
    ) -> None:
        offsets = np.array(offsets, dtype=np.float64)
        parents_in = np.asarray(parents)
        if offsets.ndim != 2 or offsets.shape[1] != 3:
            raise ValueError(f"offsets must have shape (J, 3), got {offsets.shape}")
        if parents_in.shape != (len(offsets),):
            raise ValueError(f"parents must have shape ({len(offsets)},), got {parents_in.shape}")
        if len(offsets) == 0:
            raise SkeletonError("a skeleton needs at least one joint")
        if not np.all(np.isfinite(offsets)):
            raise ValueError("offsets must be finite")
        if parents_in.dtype.kind not in "iu":
            if not np.all(np.equal(np.mod(parents_in, 1), 0)):
                raise ValueError("parent indices must be integers")
        # Range-check before the cast: a huge index would wrap or overflow in it.
        out_of_range = np.flatnonzero((parents_in < -1) | (parents_in >= len(offsets)))
        if len(out_of_range):
            joint = int(out_of_range[0])
            raise SkeletonError(
                f"joint {joint} has parent {parents_in[joint]}, outside -1..{len(offsets) - 1}",
                joint,
            )
        parents_arr = parents_in.astype(np.intp)
        depth, children = _validate_tree(parents_arr)

        if names is None:
            names = [f"joint {j}" for j in range(len(offsets))]
        names = tuple(str(n) for n in names)
        if len(names) != len(offsets):
            raise ValueError(f"{len(names)} names for {len(offsets)} joints")

        rest_rotations, rest_scales = _rest_values(len(offsets), rest_rotations, rest_scales)
        is_joint = np.ones(len(offsets), bool) if is_joint is None else np.array(is_joint, bool)
        if is_joint.shape != (len(offsets),):
            raise ValueError(f"is_joint must have shape ({len(offsets)},), got {is_joint.shape}")
        self.is_joint = is_joint
        for array in (offsets, parents_arr, rest_rotations, rest_scales, is_joint):
            array.flags.writeable = False
        self.offsets = offsets
        self.rest_rotations = rest_rotations
        self.rest_scales = rest_scales
        self.parents = parents_arr
        self.names = names
        self.root = int(np.flatnonzero(parents_arr == -1)[0])
        self.depth = depth
        self.children: tuple[tuple[int, ...], ...] = tuple(tuple(c) for c in children)
        # Parents before children, whatever the file order.
        self.order = np.argsort(depth, kind="stable")
        self.order.flags.writeable = False

    def __len__(self) -> int:
        return len(self.offsets)

    @property
    def num_joints(self) -> int:
        return len(self.offsets)

    def __repr__(self) -> str:
        return f"Skeleton({self.num_joints} joints, root {self.root} {self.names[self.root]!r})"

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Skeleton):
            return NotImplemented
        return (
            np.array_equal(self.offsets, other.offsets)
            and np.array_equal(self.parents, other.parents)
            and np.array_equal(self.rest_rotations, other.rest_rotations)
            and np.array_equal(self.rest_scales, other.rest_scales)
            and np.array_equal(self.is_joint, other.is_joint)
            and self.names == other.names
        )

    __hash__ = None  # type: ignore[assignment]

    # --- poses ------------------------------------------------------------------

    def rest_pose(self) -> Pose:
        """The rest pose: every joint at its rest rotation, translation and scale."""
        return Pose(self.rest_rotations)

    def pose_from_euler(self, angles: np.ndarray) -> Pose:
        """The pose of (J, 3) Euler angles in radians: R_j = R_rest_j Rx Ry Rz, with rest
        translation and scale (the rotation spin boxes' edit, as in Blender's pose mode)."""
        angles = self._check_euler(angles)
        return Pose(quaternion_multiply(self.rest_rotations, euler_xyz_to_quaternion(angles)))

    def local_transforms(self, pose: Pose | np.ndarray) -> np.ndarray:
        """L_j = T(t_j) R(q_j) S(s_j) for a Pose or (J, 3) Euler radians. Returns (J, 4, 4)."""
        if not isinstance(pose, Pose):
            pose = self.pose_from_euler(pose)
        translations, rotations, scales = self._trs(pose)
        return trs_matrices(translations, rotations, scales)

    def world_transforms(
        self, pose: Pose | np.ndarray, out: np.ndarray | None = None
    ) -> np.ndarray:
        """W_j = W_parent L_j for a Pose or (J, 3) Euler radians. Returns (J, 4, 4) float64.

        A compiled loop in parents-first order: numpy's per-call overhead would
        cost more than the arithmetic for a few dozen joints.
        """
        if out is None:
            out = np.empty((self.num_joints, 4, 4))
        elif not (
            isinstance(out, np.ndarray)
            and out.shape == (self.num_joints, 4, 4)
            and out.dtype == np.float64
            and out.flags.writeable
        ):
            # The kernel writes without bounds checks: a wrong buffer would corrupt memory.
            raise ValueError(f"out must be a writable ({self.num_joints}, 4, 4) float64 array")
        if isinstance(pose, Pose):
            translations, rotations, scales = self._trs(pose)
            native.forward_kinematics(
                translations, rotations, scales, self.parents, self.order, out
            )
        else:
            native.forward_kinematics(
                self.offsets,
                self.rest_rotations,
                self.rest_scales,
                self.parents,
                self.order,
                out,
                euler=self._check_euler(pose),
            )
        return out

    @cached_property
    def rest_world_transforms(self) -> np.ndarray:
        """World transforms of the rest pose, (J, 4, 4), read-only."""
        rest = self.world_transforms(self.rest_pose())
        rest.flags.writeable = False
        return rest

    @cached_property
    def bone_pairs(self) -> np.ndarray:
        """(parent, child) index pairs for every non-root joint, (J-1, 2) int."""
        children = np.flatnonzero(self.parents >= 0)
        return np.stack([self.parents[children], children], axis=1)

    def joint_index(self, name_or_index: str | int) -> int:
        """Resolve a joint name or index (as int or digit string); raises KeyError."""
        if isinstance(name_or_index, str) and name_or_index in self.names:
            return self.names.index(name_or_index)
        try:
            index = int(name_or_index)
        except (TypeError, ValueError):
            raise KeyError(f"no joint named {name_or_index!r}") from None
        if not 0 <= index < self.num_joints:
            raise KeyError(f"joint index {index} outside 0..{self.num_joints - 1}")
        return index

    def _check_euler(self, angles: np.ndarray) -> np.ndarray:
        angles = np.asarray(angles, dtype=np.float64)
        if angles.shape != (self.num_joints, 3):
            raise ValueError(f"pose must have shape ({self.num_joints}, 3), got {angles.shape}")
        return angles

    def _trs(self, pose: Pose) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The pose's (translations, rotations, scales), rest values where it has none."""
        if pose.num_joints != self.num_joints:
            raise ValueError(f"a {pose.num_joints}-joint pose for {self.num_joints} joints")
        translations = self.offsets if pose.translations is None else pose.translations
        scales = self.rest_scales if pose.scales is None else pose.scales
        return translations, pose.rotations, scales


def _rest_values(
    count: int, rotations: np.ndarray | None, scales: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """Checked (J, 4) rest rotations and (J, 3) rest scales, defaults filled in."""
    if rotations is None:
        rotations = np.tile(IDENTITY_QUATERNION, (count, 1))
    rotations = np.array(rotations, dtype=np.float64)
    if rotations.shape != (count, 4):
        raise ValueError(f"rest_rotations must have shape ({count}, 4), got {rotations.shape}")
    finite = np.all(np.isfinite(rotations), axis=1)
    unit = np.abs(np.linalg.norm(np.where(finite[:, None], rotations, 0), axis=1) - 1)
    bad = np.flatnonzero(~finite | ~(unit <= UNIT_TOLERANCE))
    if len(bad):
        joint = int(bad[0])
        raise SkeletonError(
            f"joint {joint}: rest rotation {rotations[joint]} is not a finite unit quaternion",
            joint,
        )
    if scales is None:
        scales = np.ones((count, 3))
    scales = np.array(scales, dtype=np.float64)
    if scales.shape != (count, 3):
        raise ValueError(f"rest_scales must have shape ({count}, 3), got {scales.shape}")
    bad = np.flatnonzero(~np.all(np.isfinite(scales) & (scales != 0), axis=1))
    if len(bad):
        joint = int(bad[0])
        raise SkeletonError(
            f"joint {joint}: rest scale {scales[joint]} must be finite and non-zero", joint
        )
    return rotations, scales
