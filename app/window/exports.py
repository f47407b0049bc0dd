"""File → Export Posed Mesh, Save Image and Export Movie: what is on screen, written to a
file."""

from __future__ import annotations

import os
import re
from pathlib import Path

from PySide6 import QtCore, QtWidgets

from app.document.document import RigDocument
from app.model.state import ViewerState
from app.render import offscreen
from app.render.mesh_formats import MESH_FORMATS, holds_rig
from app.widgets import movie_dialog
from app.widgets.image_dialog import ImageOptionsDialog
from app.widgets.viewport import Viewport

# One filter a format of the export registry, in its order (OBJ first, the default).
MESH_FILTER = ";;".join(f"{f.label} (*{suffix})" for suffix, f in MESH_FORMATS.items())


def with_filter_suffix(path: str, chosen_filter: str) -> str:
    """``path``, given the chosen filter's suffix if it was typed without one
    ("posed" with "Binary glTF (*.glb)" is "posed.glb")."""
    found = re.search(r"\(\*(\.\w+)", chosen_filter or "")
    if Path(path).suffix or not found:
        return path
    return path + found.group(1)


class Exports(QtCore.QObject):
    """Writes the posed mesh, or an image of the view as shown, asking where first
    (``choose_*``) or not (``export_mesh``, ``save_image``). Errors are shown in a
    message box over ``window``; successes in ``status_message``."""

    status_message = QtCore.Signal(str)

    def __init__(
        self,
        state: ViewerState,
        viewport: Viewport,
        document: RigDocument,
        window: QtWidgets.QWidget,
    ) -> None:
        super().__init__(window)
        self.state = state
        self.viewport = viewport
        self.document = document  # where files go by default: beside the pose or the rig
        self.window = window

    def choose_export(self) -> None:
        if self.state.rig is None:
            return
        suggested = str(Path(self.document.folder()) / f"{self.state.rig.name}-posed.obj")
        path, chosen = QtWidgets.QFileDialog.getSaveFileName(
            self.window, "Export Posed Mesh", suggested, MESH_FILTER
        )
        if path:
            self.export_mesh(with_filter_suffix(path, chosen))

    def export_mesh(self, path: str | os.PathLike) -> bool:
        """The posed skin; as .glb or USD, the whole rig with the timeline's clip, if it
        has keys."""
        clip = None
        playback = getattr(self.window, "playback", None)
        if holds_rig(path) and playback is not None:
            clip = playback.clip() if playback.clip().tracks else None
        try:
            offscreen.export_posed_mesh(self.state, path, clip)
        except (OSError, ValueError) as error:
            QtWidgets.QMessageBox.critical(self.window, "Cannot export", f"{path}: {error}")
            return False
        if holds_rig(path) and any(part.name == "weights" for part in self.document.parts):
            # The .glb or USD file holds the rig's weights: a place they are saved (a
            # glTF rig's cannot go into a 6.837 .attach, whose root is joint 0 with no
            # weight).
            self.document.mark_saved("weights")
        self.status_message.emit(f"Exported {path}")
        return True

    def choose_movie(self) -> None:
        """The active clip of the timeline, as a movie of the view's size and direction,
        under a progress dialog with Cancel."""
        playback = getattr(self.window, "playback", None)
        if self.state.rig is None or playback is None:
            return
        clip = playback.clip()
        if not clip.tracks:
            self.status_message.emit("The clip has no keys: nothing to export")
            return
        suggested = str(Path(self.document.folder()) / f"{self.state.rig.name}-{clip.name}.gif")
        path = movie_dialog.ask_movie_path(self.window, suggested)
        if not path:
            return
        view = self.viewport.plotter
        size = (max(view.width() // 2 * 2, 16), max(view.height() // 2 * 2, 16))
        try:
            written = movie_dialog.export_movie(self.window, self.state, clip, path, size=size)
        except (OSError, ValueError) as error:
            QtWidgets.QMessageBox.critical(self.window, "Cannot export movie", f"{path}: {error}")
            return
        self.status_message.emit(f"Saved {path}" if written else "Movie export cancelled")

    def choose_image(self) -> None:
        if self.state.rig is None:
            return
        view = self.viewport.plotter
        dialog = ImageOptionsDialog((view.width(), view.height()), self.window)
        if dialog.exec() != QtWidgets.QDialog.DialogCode.Accepted:
            return
        suggested = str(Path(self.document.folder()) / f"{self.state.rig.name}.png")
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            self.window, "Save Image", suggested, "PNG (*.png)"
        )
        if path:
            self.save_image(path, dialog.image_size(), dialog.transparent.isChecked())

    def save_image(self, path: str | os.PathLike, size: tuple[int, int], transparent: bool) -> bool:
        """The view as shown (same camera, mode and pose) as a PNG of ``size``."""
        try:
            view = self.viewport.plotter
            offscreen.render_screenshot(
                self.state,
                path,
                size,
                transparent,
                camera=view.camera,
                camera_aspect=view.width() / max(view.height(), 1),
            )
        except (OSError, ValueError) as error:
            QtWidgets.QMessageBox.critical(self.window, "Cannot save image", f"{path}: {error}")
            return False
        self.status_message.emit(f"Saved {path}")
        return True
