"""The pose-editing actions the window calls: each pushes one command onto the undo stack."""

from __future__ import annotations

import numpy as np
from PySide6.QtCore import QObject
from PySide6.QtGui import QUndoStack

from app.document.commands import SetAxisCommand, SetPoseCommand
from app.model.state import ViewerState


class PoseEditing(QObject):
    """The editing actions (edit an axis, end a gesture, reset a joint, reset the pose),
    each one step on ``undo_stack``. With no rig shown they do nothing.

    A QObject so that, as a child of the window, it stops receiving the editor's
    signals when the window goes (the spin boxes may still report as they are deleted).
    """

    def __init__(
        self, state: ViewerState, undo_stack: QUndoStack, parent: QObject | None = None
    ) -> None:
        super().__init__(parent)
        self.state = state
        self.undo_stack = undo_stack

    def edit_axis(self, joint: int, axis: int, degrees: float) -> None:
        """One angle typed or dragged; merges with the gesture's earlier steps."""
        if self.state.rig is not None:
            self.undo_stack.push(SetAxisCommand(self.state, joint, axis, degrees))

    def end_gesture(self) -> None:
        """The user finished an edit: the next step starts a new undo entry."""
        index = self.undo_stack.index() - 1
        command = self.undo_stack.command(index) if index >= 0 else None
        if isinstance(command, SetAxisCommand):
            command.close()

    def reset_joint(self, joint: int | None = None) -> None:
        """Zero ``joint`` (the selected one by default), if it is not zero already."""
        state = self.state
        if state.rig is None:
            return
        joint = state.selected_joint if joint is None else joint
        pose = state.pose.copy()
        if np.any(pose[joint]):
            pose[joint] = 0.0
            name = state.rig.skeleton.names[joint]
            self.undo_stack.push(SetPoseCommand(state, pose, f"Reset {name}"))

    def reset_pose(self) -> None:
        """Back to the bind pose, if the pose is not there already."""
        if self.state.rig is not None and np.any(self.state.pose):
            self.undo_stack.push(
                SetPoseCommand(self.state, np.zeros_like(self.state.pose), "Reset pose")
            )
