"""The pose as a document: its file, Save / Save As, the unsaved-changes prompt, the
title's ``*``, and the crash-recovery file kept while it has unsaved edits."""

from __future__ import annotations

import os
from pathlib import Path

from PySide6 import QtCore, QtGui, QtWidgets

from app.pose_commands import SetPoseCommand
from app.recovery import Recovery
from app.state import ViewerState, to_radians
from skeleton_core import RigFormatError, read_pose, write_pose

POSE_FILTER = "Rigscope poses (*.json);;All files (*)"
Button = QtWidgets.QMessageBox.StandardButton


class PoseDocument(QtCore.QObject):
    """The open rig's pose and the file it is saved to.

    The document owns the undo stack, and the stack's clean state is the document's:
    clean means saved (or never edited). ``rig_path`` is the rig's file (``rig_skin`` the
    skin chosen from it, when it holds several), ``pose_path`` the pose file "Save"
    writes to (None until one is opened or saved). Dialogs open
    over ``window``; the window shows ``title_changed`` and ``status_message``.
    """

    title_changed = QtCore.Signal(str)
    status_message = QtCore.Signal(str)

    def __init__(self, state: ViewerState, recovery: Recovery, window: QtWidgets.QWidget) -> None:
        super().__init__(window)
        self.state = state
        # A child of the document, so it goes after the document's connections: the
        # stack's last signals (it clears itself as it is deleted) reach no one.
        self.undo_stack = QtGui.QUndoStack(self)
        self.recovery = recovery
        self.window = window
        self.rig_path: Path | None = None
        self.rig_skin: int | None = None
        self.pose_path: Path | None = None
        self.ask_before_discarding = True  # tests switch the Save/Discard/Cancel prompt off
        state.rig_changed.connect(self._update_title)
        self.undo_stack.cleanChanged.connect(self._update_title)
        self.undo_stack.indexChanged.connect(self._keep_recovery)
        self.undo_stack.cleanChanged.connect(self._keep_recovery)

    # --- the title ---------------------------------------------------------------

    def title(self) -> str:
        """The window title, e.g. "Model1 · arm.json* — Rigscope" (``*``: unsaved edits)."""
        name = self.state.rig.name if self.state.rig else "no rig"
        if self.pose_path is not None:
            name += f" · {self.pose_path.name}"
        dirty = "" if self.undo_stack.isClean() else "*"
        return f"{name}{dirty} — Rigscope"

    def _update_title(self, *_) -> None:
        self.title_changed.emit(self.title())

    def folder(self) -> str:
        """Where file dialogs start: beside the pose file, else the rig, else nowhere."""
        for path in (self.pose_path, self.rig_path):
            if path is not None:
                return str(path.parent)
        return ""

    # --- a rig opens, a rig closes ---------------------------------------------------

    def begin(self, rig_path: str | os.PathLike, skin: int | None = None) -> None:
        """A new rig is shown: the old one's document ends, the new one starts clean.
        ``skin``: which of the file's skins, if it holds several (part of the document's
        identity: each skin has its own recovery file)."""
        self.leave()
        self.rig_path = Path(rig_path)
        self.rig_skin = skin
        self.undo_stack.clear()
        self._update_title()

    def leave(self) -> None:
        """The current rig's edits are saved or discarded: drop its recovery file."""
        if self.rig_path is not None:
            self.recovery.discard(self.rig_path, self.rig_skin)
        self.pose_path = None

    def maybe_keep_changes(self) -> bool:
        """Before unsaved edits would be lost: Save / Discard / Cancel. True to go on."""
        if self.undo_stack.isClean() or not self.ask_before_discarding:
            return True
        answer = QtWidgets.QMessageBox.question(
            self.window,
            "Unsaved pose",
            "The pose has unsaved changes. Save them first?",
            Button.Save | Button.Discard | Button.Cancel,
            Button.Save,
        )
        if answer == Button.Save:
            return self.save_pose()
        return answer == Button.Discard

    # --- opening and saving ------------------------------------------------------------

    def choose_pose(self) -> None:
        if self.state.rig is None:
            return
        path, _ = QtWidgets.QFileDialog.getOpenFileName(
            self.window, "Open Pose", self.folder(), POSE_FILTER
        )
        if path:
            self.open_pose(path)

    def open_pose(self, path: str | os.PathLike) -> bool:
        """Apply a pose file as one undoable step; on error show why and change nothing."""
        if self.state.rig is None:
            return False
        try:
            degrees = read_pose(path, self.state.rig.skeleton)
        except RigFormatError as error:
            QtWidgets.QMessageBox.critical(self.window, "Cannot open pose", str(error))
            return False
        self.undo_stack.push(
            SetPoseCommand(self.state, to_radians(degrees), f"Load {Path(path).name}")
        )
        self.pose_path = Path(path)
        self.undo_stack.setClean()
        self._update_title()
        return True

    def save_pose(self) -> bool:
        """Write the pose to its file (asking for one the first time). True when saved."""
        if self.pose_path is None:
            return self.save_pose_as()
        return self.write_pose_file(self.pose_path)

    def save_pose_as(self) -> bool:
        if self.state.rig is None:
            return False
        suggested = str(Path(self.folder()) / f"{self.state.rig.name}-pose.json")
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            self.window, "Save Pose", suggested, POSE_FILTER
        )
        return bool(path) and self.write_pose_file(Path(path))

    def write_pose_file(self, path: Path) -> bool:
        """Save atomically; a failed save leaves any existing file as it was."""
        try:
            write_pose(path, self.state.rig.skeleton, self.state.pose_degrees())
        except OSError as error:
            QtWidgets.QMessageBox.critical(
                self.window, "Cannot save pose", f"{path}: {error.strerror or error}"
            )
            return False
        self.pose_path = path
        self.undo_stack.setClean()
        self._update_title()
        self.status_message.emit(f"Saved {path}")
        return True

    # --- crash recovery ------------------------------------------------------------------

    def _keep_recovery(self, *_) -> None:
        if self.state.rig is None or self.rig_path is None:
            return
        if self.undo_stack.isClean():
            self.recovery.discard(self.rig_path, self.rig_skin)
        else:
            self.recovery.schedule(
                self.rig_path, self.state.rig.skeleton, self.state.pose_degrees(), self.rig_skin
            )

    def offer_recovery(self) -> None:
        """If a crash left an unsaved pose for this rig, offer to restore it."""
        found = self.recovery.find(self.rig_path, self.rig_skin)
        if found is None:
            return
        try:
            degrees = read_pose(found, self.state.rig.skeleton)
        except RigFormatError:
            self.recovery.discard(self.rig_path, self.rig_skin)  # unreadable: nothing to offer
            return
        stamp = QtCore.QDateTime.fromSecsSinceEpoch(int(found.stat().st_mtime)).toString()
        answer = QtWidgets.QMessageBox.question(
            self.window,
            "Restore pose?",
            f"Rigscope found an unsaved pose for {self.state.rig.name} from {stamp}, "
            "probably left by a crash. Restore it?",
            Button.Yes | Button.No,
            Button.Yes,
        )
        if answer == Button.Yes:
            self.undo_stack.push(SetPoseCommand(self.state, to_radians(degrees), "Restore pose"))
        else:
            self.recovery.discard(self.rig_path, self.rig_skin)
