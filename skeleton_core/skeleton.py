"""Joint hierarchy and forward kinematics (the 6.837 definition).

Joint j has an offset t_j (translation relative to its parent) and a parent
index p_j, -1 for the one root. For a pose of Euler angles (rx, ry, rz):

    R_j = Rx(rx) Ry(ry) Rz(rz)        L_j = Translate(t_j) R_j
    W_j = W_parent(j) L_j             W_root = L_root
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property

import numpy as np

from . import _kernels
from .transforms import euler_xyz_to_matrix, rigid_inverse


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

    offsets: (J, 3) float64 translations relative to the parent.
    parents: (J,) int parent indices, -1 for the root.
    names:   J strings, default ``"joint <index>"``.
    """

    def __init__(
        self,
        offsets: np.ndarray,
        parents: Sequence[int] | np.ndarray,
        names: Sequence[str] | None = None,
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

        offsets.flags.writeable = False
        parents_arr.flags.writeable = False
        self.offsets = offsets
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
            and self.names == other.names
        )

    __hash__ = None  # type: ignore[assignment]

    def local_transforms(self, angles: np.ndarray) -> np.ndarray:
        """L_j = Translate(t_j) R_j for a (J, 3) pose in radians. Returns (J, 4, 4)."""
        angles = self._check_pose(angles)
        local = np.zeros((self.num_joints, 4, 4))
        local[:, :3, :3] = euler_xyz_to_matrix(angles)
        local[:, :3, 3] = self.offsets
        local[:, 3, 3] = 1.0
        return local

    def world_transforms(self, angles: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """W_j = W_parent L_j for a (J, 3) pose in radians. Returns (J, 4, 4) float64.

        A compiled loop in parents-first order: numpy's per-call overhead would
        cost more than the arithmetic for a few dozen joints.
        """
        angles = self._check_pose(angles)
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
        _kernels.forward_kinematics(self.offsets, self.parents, self.order, angles, out)
        return out

    @cached_property
    def bind_transforms(self) -> np.ndarray:
        """B_j: the world transforms of the all-zero pose, (J, 4, 4), read-only."""
        bind = self.world_transforms(np.zeros((self.num_joints, 3)))
        bind.flags.writeable = False
        return bind

    @cached_property
    def inverse_bind_transforms(self) -> np.ndarray:
        """B_j^-1, computed once, (J, 4, 4), read-only."""
        inverse = rigid_inverse(self.bind_transforms)
        inverse.flags.writeable = False
        return inverse

    @cached_property
    def bones(self) -> np.ndarray:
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

    def _check_pose(self, angles: np.ndarray) -> np.ndarray:
        angles = np.asarray(angles, dtype=np.float64)
        if angles.shape != (self.num_joints, 3):
            raise ValueError(f"pose must have shape ({self.num_joints}, 3), got {angles.shape}")
        return angles
