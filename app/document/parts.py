"""The parts of a rig's document (the pose, the user's keys, the weights) on one undo stack.

One history serves them all, so Ctrl+Z undoes the last edit whatever it touched, but
each part is saved to its own file: saving the pose must not make unsaved keys look
saved. So each command names its ``part``, and a part is modified when the last
command of that part below the stack's index is not the one it was saved at (a
command that merged a later step counts as another).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from PySide6.QtGui import QUndoCommand, QUndoStack

# A recovery writer: called on the worker thread with the file to write.
RecoveryWriter = Callable[[Path], None]


class PartCommand(QUndoCommand):
    """An undoable edit of one document part. Subclasses set ``part`` and call
    ``merged()`` from ``mergeWith`` when they absorb another step."""

    part: str = ""

    def __init__(self, text: str) -> None:
        super().__init__(text)
        self.revision = 0

    def merged(self) -> None:
        self.revision += 1


@dataclass
class DocumentPart:
    """What the document needs of one part.

    name: how prompts call it ("pose", "keys"); it is also the ``part`` of its
    commands. suffix: its recovery file's ending, e.g. "pose.json". save(): write it to
    its file (asking for one if needed), True when saved. snapshot(): a writer of its
    current content, taken now and run later off the GUI thread. restore(path): the
    command that applies a recovery file, or None when the file is unreadable.
    """

    name: str
    suffix: str
    save: Callable[[], bool]
    snapshot: Callable[[], RecoveryWriter]
    restore: Callable[[Path], QUndoCommand | None]


class CompositeCommand(QUndoCommand):
    """Several part commands as one undo step (restoring a crash's pose and keys).
    Not a Qt macro: the stack must hand back this same object to be compared."""

    def __init__(self, text: str, commands: list[QUndoCommand]) -> None:
        super().__init__(text)
        self.commands = commands
        self.parts = set().union(*(_parts_of(command) for command in commands))

    def redo(self) -> None:
        for command in self.commands:
            command.redo()

    def undo(self) -> None:
        for command in reversed(self.commands):
            command.undo()


def _parts_of(command: QUndoCommand) -> set[str]:
    """The parts a command edits."""
    if isinstance(command, PartCommand):
        return {command.part}
    return set(getattr(command, "parts", ()))


class SavedMarks:
    """Where each part was last saved on ``undo_stack``, and which parts differ from it."""

    def __init__(self, undo_stack: QUndoStack) -> None:
        self.undo_stack = undo_stack
        self._saved: dict[str, tuple[QUndoCommand | None, int]] = {}

    def _mark(self, part: str) -> tuple[QUndoCommand | None, int]:
        """The last command of ``part`` below the index, with its revision."""
        stack = self.undo_stack
        for index in range(stack.index() - 1, -1, -1):
            command = stack.command(index)
            if part in _parts_of(command):
                return command, getattr(command, "revision", 0)
        return None, 0

    def mark_saved(self, part: str) -> None:
        self._saved[part] = self._mark(part)

    def clear(self) -> None:
        """A new document: every part is as it was opened."""
        self._saved.clear()

    def is_modified(self, part: str) -> bool:
        command, revision = self._saved.get(part, (None, 0))
        current, current_revision = self._mark(part)
        return current is not command or current_revision != revision
