"""The viewer's state, free of Qt and VTK: the rig, the pose, the selection, the mode.

Widgets and the viewport observe it through psygnal signals, as napari's layer
models are observed; nothing here knows who is listening.
"""

from __future__ import annotations

from enum import Enum

import numpy as np
from psygnal import Signal

from skeleton_core import Rig


class DisplayMode(Enum):
    SKELETON = "skeleton"
    MESH = "mesh"
    BOTH = "both"
    WEIGHTS = "weights"
    DOMINANT = "dominant"

    @property
    def label(self) -> str:
        return _LABELS[self]

    @property
    def shows_skeleton(self) -> bool:
        return self in (DisplayMode.SKELETON, DisplayMode.BOTH)

    @property
    def shows_mesh(self) -> bool:
        return self is not DisplayMode.SKELETON


_LABELS = {
    DisplayMode.SKELETON: "Skeleton",
    DisplayMode.MESH: "Mesh",
    DisplayMode.BOTH: "Mesh + skeleton",
    DisplayMode.WEIGHTS: "Weights",
    DisplayMode.DOMINANT: "Dominant joint",
}

COLORMAPS = ("viridis", "magma", "cividis", "plasma", "turbo")


def to_radians(degrees) -> np.ndarray:
    """Degrees (spin boxes, pose files) to the core's radians: the one conversion."""
    return np.radians(np.asarray(degrees, dtype=np.float64))


def to_degrees(radians) -> np.ndarray:
    return np.degrees(np.asarray(radians, dtype=np.float64))


class ViewerState:
    """What is shown: one rig, its pose ((J, 3) radians), a selected joint, a display mode.

    Degrees exist only at the edges (spin boxes, pose files); ``to_radians`` and
    ``to_degrees`` are the one place they are converted.
    """

    rig_changed = Signal()
    pose_changed = Signal()
    selection_changed = Signal(int)
    display_mode_changed = Signal(object)
    colormap_changed = Signal(str)

    def __init__(self) -> None:
        self.rig: Rig | None = None
        self._pose = np.zeros((0, 3))
        self.selected_joint = 0
        self.display_mode = DisplayMode.BOTH
        self.colormap = COLORMAPS[0]

    # --- rig -----------------------------------------------------------------

    def set_rig(self, rig: Rig) -> None:
        """Show ``rig`` in its bind pose with its first non-root joint selected."""
        self.rig = rig
        self._pose = np.zeros((rig.num_joints, 3))
        skeleton = rig.skeleton
        self.selected_joint = (
            skeleton.children[skeleton.root][0]
            if skeleton.children[skeleton.root]
            else skeleton.root
        )
        self.rig_changed.emit()
        self.selection_changed.emit(self.selected_joint)

    @property
    def num_joints(self) -> int:
        return len(self._pose)

    # --- pose ----------------------------------------------------------------

    @property
    def pose(self) -> np.ndarray:
        """The current pose, (J, 3) radians, read-only."""
        view = self._pose.view()
        view.flags.writeable = False
        return view

    def set_pose(self, angles: np.ndarray) -> None:
        """Replace the whole pose, (J, 3) radians."""
        angles = np.asarray(angles, dtype=np.float64)
        if angles.shape != self._pose.shape:
            raise ValueError(f"pose must have shape {self._pose.shape}, got {angles.shape}")
        if not np.all(np.isfinite(angles)):
            raise ValueError("pose angles must be finite")
        if np.array_equal(angles, self._pose):
            return
        self._pose = angles.copy()
        self.pose_changed.emit()

    def set_rotation(self, joint: int, radians: np.ndarray) -> None:
        """Set one joint's (rx, ry, rz) in radians."""
        radians = np.asarray(radians, dtype=np.float64)
        if np.array_equal(self._pose[joint], radians):
            return
        if not np.all(np.isfinite(radians)):
            raise ValueError("rotation angles must be finite")
        self._pose = self._pose.copy()  # views handed out earlier keep the old pose
        self._pose[joint] = radians
        self.pose_changed.emit()

    def rotation_degrees(self, joint: int) -> np.ndarray:
        """One joint's (rx, ry, rz) in degrees."""
        return to_degrees(self._pose[joint])

    def set_rotation_degrees(self, joint: int, degrees: np.ndarray) -> None:
        self.set_rotation(joint, to_radians(degrees))

    def pose_degrees(self) -> np.ndarray:
        """The whole pose in degrees, (J, 3)."""
        return to_degrees(self._pose)

    # --- selection and display -----------------------------------------------

    def select_joint(self, joint: int) -> None:
        if not 0 <= joint < self.num_joints:
            raise IndexError(f"joint {joint} outside 0..{self.num_joints - 1}")
        if joint != self.selected_joint:
            self.selected_joint = joint
            self.selection_changed.emit(joint)

    def set_display_mode(self, mode: DisplayMode) -> None:
        mode = DisplayMode(mode)
        if mode is not self.display_mode:
            self.display_mode = mode
            self.display_mode_changed.emit(mode)

    def set_colormap(self, name: str) -> None:
        if name not in COLORMAPS:
            raise ValueError(f"unknown colour map {name!r}; choose from {', '.join(COLORMAPS)}")
        if name != self.colormap:
            self.colormap = name
            self.colormap_changed.emit(name)
