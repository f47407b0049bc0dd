"""Undoable pose edits: every change to the pose goes through one of these commands."""

from __future__ import annotations

import numpy as np
from PySide6.QtGui import QUndoCommand

from app.state import ViewerState, to_radians

_AXIS_EDIT_ID = 1


class SetAxisCommand(QUndoCommand):
    """One angle of one joint. Consecutive edits of the same joint and axis merge into
    one step (holding an arrow key is one undo), until ``close()`` ends the gesture."""

    def __init__(self, state: ViewerState, joint: int, axis: int, degrees: float) -> None:
        super().__init__(f"Rotate {state.rig.skeleton.names[joint]} {'XYZ'[axis]}")
        self.state = state
        self.joint, self.axis = joint, axis
        self.before = float(state.pose[joint, axis])  # radians, exactly as they were
        self.after = float(to_radians(degrees))
        self.closed = False

    def id(self) -> int:
        return _AXIS_EDIT_ID

    def mergeWith(self, other: QUndoCommand) -> bool:
        if (
            self.closed
            or not isinstance(other, SetAxisCommand)
            or (other.joint, other.axis) != (self.joint, self.axis)
        ):
            return False
        self.after = other.after
        return True

    def close(self) -> None:
        self.closed = True

    def _apply(self, radians: float) -> None:
        rotation = self.state.pose[self.joint].copy()
        rotation[self.axis] = radians
        self.state.set_rotation(self.joint, rotation)

    def redo(self) -> None:
        self._apply(self.after)

    def undo(self) -> None:
        self._apply(self.before)


class SetPoseCommand(QUndoCommand):
    """Replace the whole pose (reset pose, reset joint, load a pose file)."""

    def __init__(self, state: ViewerState, pose: np.ndarray, text: str) -> None:
        super().__init__(text)
        self.state = state
        self.before = state.pose.copy()
        self.after = np.array(pose, dtype=np.float64)

    def redo(self) -> None:
        self.state.set_pose(self.after)

    def undo(self) -> None:
        self.state.set_pose(self.before)
