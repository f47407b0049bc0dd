"""The rig's document: the pose and its file (Save / Save As), the parts other modules
add (the user's keys), the unsaved-changes prompt, the title's ``*``, and the
crash-recovery files kept while parts have unsaved edits."""

from __future__ import annotations

import os
from pathlib import Path

from PySide6 import QtCore, QtGui, QtWidgets

from app.document.commands import SetPoseCommand
from app.document.parts import CompositeCommand, DocumentPart, SavedMarks
from app.document.recovery import POSE_SUFFIX, Recovery
from app.model.state import ViewerState, to_radians
from skeleton_core import RigFormatError, read_pose, write_pose

POSE_FILTER = "Rigscope poses (*.json);;All files (*)"
Button = QtWidgets.QMessageBox.StandardButton


class RigDocument(QtCore.QObject):
    """The open rig's pose and the file it is saved to, and the document's other parts.

    The document owns the undo stack that every part's edits go on. A part is modified
    when edits since its last save (or since the rig opened) are on the stack:
    ``modified_parts()``; ``add_part`` registers one. ``rig_path`` is the rig's file
    (``rig_skin`` the skin chosen from it, when it holds several), ``pose_path`` the pose
    file "Save" writes to (None until one is opened or saved). Dialogs open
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
        self.saved = SavedMarks(self.undo_stack)
        self.parts: list[DocumentPart] = []
        self.add_part(
            DocumentPart(
                "pose", POSE_SUFFIX, self.save_pose, self._pose_snapshot, self._restore_pose
            )
        )
        state.events.rig.connect(self._update_title)
        self.undo_stack.indexChanged.connect(self._update_title)
        self.undo_stack.indexChanged.connect(self._keep_recovery)

    def add_part(self, part: DocumentPart) -> None:
        """Another part of the document, saved and recovered with the pose."""
        self.parts.append(part)

    def modified_parts(self) -> list[DocumentPart]:
        return [part for part in self.parts if self.saved.is_modified(part.name)]

    def mark_saved(self, part: str) -> None:
        """``part`` now equals its file: it stops counting as unsaved."""
        self.saved.mark_saved(part)
        self._update_title()
        self._keep_recovery()

    # --- the title ---------------------------------------------------------------

    def title(self) -> str:
        """The window title, e.g. "Model1 · arm.json* — Rigscope" (``*``: unsaved edits)."""
        name = self.state.rig.name if self.state.rig else "no rig"
        if self.pose_path is not None:
            name += f" · {self.pose_path.name}"
        dirty = "*" if self.modified_parts() else ""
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
        self.saved.clear()
        self._update_title()

    def leave(self) -> None:
        """The current rig's edits are saved or discarded: drop its recovery file."""
        if self.rig_path is not None:
            self.recovery.discard(self.rig_path, self.rig_skin)
        self.pose_path = None

    def maybe_keep_changes(self) -> bool:
        """Before unsaved edits would be lost: Save / Discard / Cancel. True to go on;
        Save saves each modified part in turn and stops at the first not saved."""
        modified = self.modified_parts()
        if not modified or not self.ask_before_discarding:
            return True
        names = _listed([part.name for part in modified])
        answer = QtWidgets.QMessageBox.question(
            self.window,
            "Unsaved pose" if names == "pose" else "Unsaved changes",
            f"There are unsaved changes to the {names}. Save them first?",
            Button.Save | Button.Discard | Button.Cancel,
            Button.Save,
        )
        if answer == Button.Save:
            return all(part.save() for part in modified)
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
        self.mark_saved("pose")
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
        self.mark_saved("pose")
        self.status_message.emit(f"Saved {path}")
        return True

    # --- crash recovery ------------------------------------------------------------------

    def _keep_recovery(self, *_) -> None:
        if self.state.rig is None or self.rig_path is None:
            return
        writers = {part.suffix: part.snapshot() for part in self.modified_parts()}
        if writers:
            self.recovery.schedule(self.rig_path, writers, self.rig_skin)
        else:
            self.recovery.discard(self.rig_path, self.rig_skin)

    def _pose_snapshot(self):
        skeleton, degrees = self.state.rig.skeleton, self.state.pose_degrees()
        return lambda path: write_pose(path, skeleton, degrees)

    def _restore_pose(self, path: Path) -> QtGui.QUndoCommand | None:
        try:
            degrees = read_pose(path, self.state.rig.skeleton)
        except RigFormatError:
            return None
        return SetPoseCommand(self.state, to_radians(degrees), "Restore pose")

    def offer_recovery(self) -> None:
        """If a crash left unsaved parts for this rig, offer to restore them (one undo
        step). Unreadable files are dropped without asking."""
        found = self.recovery.find(self.rig_path, self.rig_skin)
        restored = []
        for part in self.parts:
            if part.suffix in found:
                command = part.restore(found[part.suffix])
                if command is not None:
                    restored.append((part, found[part.suffix], command))
        if not restored:
            if found:
                self.recovery.discard(self.rig_path, self.rig_skin)
            return
        names = _listed([part.name for part, _, _ in restored])
        try:
            newest = max(path.stat().st_mtime for _, path, _ in restored)
            when = f" from {QtCore.QDateTime.fromSecsSinceEpoch(int(newest)).toString()}"
        except OSError:  # removed since it was read: its content is in hand
            when = ""
        answer = QtWidgets.QMessageBox.question(
            self.window,
            f"Restore {names}?",
            f"Rigscope found an unsaved {names} for {self.state.rig.name}{when}, "
            "probably left by a crash. Restore it?",
            Button.Yes | Button.No,
            Button.Yes,
        )
        if answer != Button.Yes:
            self.recovery.discard(self.rig_path, self.rig_skin)
        elif len(restored) == 1:
            self.undo_stack.push(restored[0][2])
        else:
            commands = [command for _, _, command in restored]
            self.undo_stack.push(CompositeCommand(f"Restore {names}", commands))


def _listed(names: list[str]) -> str:
    """ "pose", "pose and keys", "pose, keys and weights"."""
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
