"""The undo commands: every change to the document is one of these on its undo stack.

A pose edit (one angle, merging through a gesture; a whole pose), the user's keys, and
the weights (a repaired rig on screen in place of the one before).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from PySide6.QtGui import QUndoCommand

from app.document.parts import PartCommand
from app.model.playback import Playback
from app.model.state import ViewerState, to_radians
from skeleton_core import KeyedClip, Rig

KEYS_PART = "keys"
WEIGHTS_PART = "weights"
_AXIS_EDIT_ID = 1


class SetAxisCommand(PartCommand):
    """One angle of one joint. Consecutive edits of the same joint and axis merge into
    one step (holding an arrow key is one undo), until ``close()`` ends the gesture."""

    part = "pose"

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
        self.merged()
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


class SetPoseCommand(PartCommand):
    """Replace the whole pose (reset pose, reset joint, load a pose file)."""

    part = "pose"

    def __init__(self, state: ViewerState, pose: np.ndarray, text: str) -> None:
        super().__init__(text)
        self.state = state
        self.before = state.pose.copy()
        self.after = np.array(pose, dtype=np.float64)

    def redo(self) -> None:
        self.state.set_pose(self.after)

    def undo(self) -> None:
        self.state.set_pose(self.before)


class SetKeysCommand(PartCommand):
    """Replace the user's keys (set a key, delete one, open a clip file)."""

    part = KEYS_PART

    def __init__(self, playback: Playback, keys: KeyedClip, text: str) -> None:
        super().__init__(text)
        self.playback = playback
        self.before, self.after = playback.keys, keys

    def redo(self) -> None:
        self.playback.set_keys(self.after)

    def undo(self) -> None:
        self.playback.set_keys(self.before)


class SetWeightsCommand(PartCommand):
    """Show ``rig`` (the rig on screen with other weights) instead of the rig on screen.

    ``prepare(rig)`` binds the skinning methods in use to a rig before it is shown
    (the centres of rotation take seconds: off the GUI thread, behind a dialog), on
    undo and redo alike, except a first redo of a rig its caller bound (``prepared``).
    The rig it replaces becomes the state's ``previous_rig`` (undo's is ``rig``)."""

    part = WEIGHTS_PART

    def __init__(
        self,
        state: ViewerState,
        rig: Rig,
        text: str,
        prepare: Callable[[Rig], object] | None = None,
    ) -> None:
        super().__init__(text)
        self.state = state
        self.before, self.after = state.rig, rig
        self.prepare = prepare
        # True when the caller bound ``rig`` already: the first redo (the push) skips it.
        self.prepared = False

    def _show(self, rig: Rig, replaced: Rig) -> None:
        if self.prepared:
            self.prepared = False
        elif self.prepare is not None:
            self.prepare(rig)  # cancelled there: that method falls back to LBS
        # ``replaced`` is what the difference map's "weights before" compares with.
        self.state.set_weights_rig(rig, previous=replaced)

    def redo(self) -> None:
        self._show(self.after, self.before)

    def undo(self) -> None:
        self._show(self.before, self.after)


class PaintStrokeCommand(SetWeightsCommand):
    """One brush stroke: the rig before the stroke (``before``, no longer the rig on
    screen, which showed the stroke live) and after it. Undo shows ``before`` again,
    the very rig (weights and kernels' arrays bit for bit)."""

    def __init__(self, state: ViewerState, before: Rig, after: Rig, text: str, prepare=None):
        super().__init__(state, after, text, prepare)
        self.before = before
