"""File → Export Movie…: a clip rendered to a GIF or mp4 under a progress dialog with
Cancel, through ``offscreen.write_movie`` (the same frames as ``rigscope --movie``).

Rendering runs on the GUI thread (VTK draws there), with the event loop pumped between
frames so the dialog repaints and its Cancel button works. A cancelled or failed export
leaves no file (``write_movie`` writes beside the target and renames at the end).
"""

from __future__ import annotations

import os

from PySide6 import QtCore, QtWidgets

from app.model.state import ViewerState
from app.render import offscreen
from skeleton_core import Clip

MOVIE_FILTER = "GIF animation (*.gif);;MPEG-4 video (*.mp4)"


def ask_movie_path(parent: QtWidgets.QWidget | None, suggested: str = "clip.gif") -> str | None:
    """A .gif or .mp4 path chosen by the user (".gif" added if neither), or None."""
    path, chosen = QtWidgets.QFileDialog.getSaveFileName(
        parent, "Export Movie", suggested, MOVIE_FILTER
    )
    if not path:
        return None
    if os.path.splitext(path)[1].lower() not in offscreen.MOVIE_SUFFIXES:
        path += ".mp4" if "mp4" in chosen else ".gif"
    return path


def export_movie(
    parent: QtWidgets.QWidget | None,
    state: ViewerState,
    clip: Clip,
    path: str | os.PathLike,
    fps: float = 30.0,
    size: tuple[int, int] = (640, 480),
    view: str = "front",
) -> bool:
    """Render ``clip`` to ``path`` under a modal progress dialog. True if written; False
    if cancelled. Errors (OSError, ValueError) propagate for the caller to show."""
    total = len(offscreen.frame_times(clip, fps))
    dialog = QtWidgets.QProgressDialog("Rendering frames…", "Cancel", 0, total, parent)
    dialog.setWindowTitle("Export Movie")
    dialog.setWindowModality(QtCore.Qt.WindowModality.WindowModal)
    dialog.setMinimumDuration(0)
    dialog.setValue(0)

    def progress(done: int, count: int) -> None:
        dialog.setValue(done)
        dialog.setLabelText(f"Rendering frame {done} of {count}…")
        QtWidgets.QApplication.processEvents()

    def cancelled() -> bool:
        QtWidgets.QApplication.processEvents()
        return dialog.wasCanceled()

    try:
        offscreen.write_movie(
            state, clip, path, fps, size, view, progress=progress, cancelled=cancelled
        )
    except offscreen.Cancelled:
        return False
    finally:
        dialog.close()
        dialog.deleteLater()
    return True
