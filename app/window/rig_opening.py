"""File → Open Rig and Open Recent: load a rig, ask which skin where a file has several,
and show it, keeping the current rig whenever anything fails."""

from __future__ import annotations

import os
from pathlib import Path

from PySide6 import QtCore, QtWidgets

from app.document.document import RigDocument
from app.model import rig_source
from app.model.playback import Playback
from app.model.state import ViewerState
from app.window.preferences import Preferences
from app.window.skinning_selector import SkinningSelector
from skeleton_core import RigFormatError, load_animations
from skeleton_core.io import holds_animations

RIG_FILTER = (
    "Rigs (*.skel *.obj *.attach *.gltf *.glb *.fbx *.usd *.usda *.usdc *.usdz);;"
    "6.837 rigs (*.skel *.obj *.attach);;glTF (*.gltf *.glb);;FBX (*.fbx);;"
    "USD (*.usd *.usda *.usdc *.usdz);;All files (*)"
)


class RigOpening(QtCore.QObject):
    """Opens rigs into ``state`` and begins their document. Errors are shown in a
    message box over ``window``; ``opened`` fires once a rig is shown, then what was
    opened goes to ``status_message``."""

    opened = QtCore.Signal()
    status_message = QtCore.Signal(str)

    def __init__(
        self,
        state: ViewerState,
        document: RigDocument,
        skinning: SkinningSelector,
        playback: Playback,
        preferences: Preferences,
        window: QtWidgets.QWidget,
    ) -> None:
        super().__init__(window)
        self.state = state
        self.document = document
        self.skinning = skinning
        self.playback = playback
        self.preferences = preferences
        self.window = window

    def choose_rig(self) -> None:
        rig_path = self.document.rig_path
        start = str(rig_path.parent) if rig_path else ""
        path, _ = QtWidgets.QFileDialog.getOpenFileName(self.window, "Open Rig", start, RIG_FILTER)
        if path:
            self.open_rig(path)

    def open_rig(self, path: str | os.PathLike, skin: int | None = None) -> bool:
        """Load and show a rig: a base path or any of a 6.837 rig's three files, or a
        .gltf / .glb file. ``skin`` picks one of a glTF file's skins by index; left None,
        a file whose skins bind several skeletons asks: the whole scene or which skin
        (cancelling keeps the current rig); otherwise the whole scene opens.

        On failure, show why in a message box and keep the current rig unchanged.
        """
        loaded = self._load(path, skin)
        if loaded is None:
            return False
        rig, skin, found = loaded
        # Asked only now: a file that fails to load loses nothing.
        if not self.document.maybe_keep_changes():
            return False
        self.skinning.prepare_rig(rig)  # e.g. CoR's precompute, under a progress dialog
        if not self._show(path, rig):
            return False
        # The skin is part of the document's name only where the file has several (the
        # whole scene is None), so a one-skin file is one document however it was opened.
        self.document.begin(Path(path), skin if len(rig_source.file_skins(found)) > 1 else None)
        self.preferences.add_recent_model(str(path))
        self.opened.emit()
        opened = f"Opened {rig.name}: {rig.num_joints} joints, {rig.num_vertices} vertices"
        asked = self.skinning.follow_file(rig)  # e.g. a file that asks for DQS
        opened += f"; {asked}" if asked else ""
        self.status_message.emit(f"{opened}{self._load_animations(path, rig)}")
        self.document.offer_recovery()
        return True

    def _load(self, path: str | os.PathLike, skin: int | None):
        """``(rig, skin, found)`` read from ``path``, the skin asked for where the file
        has several; None if cancelled or unreadable (the message box said why)."""
        try:
            found = rig_source.skins(path)
            several = rig_source.asks_for_a_skin(found)
            if skin is None and several:
                chosen = self.choose_skin(path, found)
                if chosen is None:
                    return None
                skin = chosen.index  # None: the whole scene
            elif skin is not None:
                rig_source.check_skin(path, skin, found)
            return rig_source.load(path, skin), skin, found
        except RigFormatError as error:
            QtWidgets.QMessageBox.critical(self.window, "Cannot open rig", str(error))
        except Exception as error:  # never let a traceback reach the user
            QtWidgets.QMessageBox.critical(
                self.window, "Cannot open rig", f"{path}: unexpected error: {error}"
            )
        return None

    def _show(self, path: str | os.PathLike, rig) -> bool:
        """Put ``rig`` on screen with the up axis remembered for ``path``, else the
        file's own (USD says), else y; if that fails, put back what was shown and say
        why."""
        state = self.state
        previous = (state.rig, state.pose.copy(), state.selected_joint, state.up_axis)
        try:
            state.set_up_axis(self.preferences.up_axis(path, rig.up_axis or "y"))
            state.set_rig(rig)
        except Exception as error:  # e.g. the scene could not be built: put back what was
            if previous[0] is not None:
                state.set_up_axis(previous[3])
                state.set_rig(previous[0])
                state.set_pose(previous[1])
                state.select_joint(previous[2])
            QtWidgets.QMessageBox.critical(self.window, "Cannot show rig", f"{path}: {error}")
            return False
        return True

    def _load_animations(self, path: str | os.PathLike, rig) -> str:
        """Put a glTF, FBX or USD rig's animations in the clip selector; what to add to
        the status line (a bad animation is reported there and the rig stays open)."""
        if not holds_animations(path):
            return ""
        try:
            clips = load_animations(path, rig)
            self.playback.set_file_clips(clips)
        except (RigFormatError, ValueError) as error:
            return f"; animations not read: {error}"
        except Exception as error:  # never let a traceback reach the user
            return f"; animations not read: {path}: unexpected error: {error}"
        if not clips:
            return ""
        return f"; {len(clips)} animation{'s' if len(clips) != 1 else ''}"

    def choose_skin(self, path: str | os.PathLike, found: list):
        """Ask what of a file to open: the whole scene or one of its skins. The chosen
        ``GltfSkin`` (index None: the whole scene), or None if cancelled."""
        labels = rig_source.skin_labels(found)
        count = len(rig_source.file_skins(found))
        text, ok = QtWidgets.QInputDialog.getItem(
            self.window,
            "Choose a skin",
            f"{Path(path).name} holds {count} skins. Open the whole scene or one skin?",
            labels,
            rig_source.default_skin(found),
            False,
        )
        if not ok or text not in labels:
            return None
        return found[labels.index(text)]

    def fill_recent_menu(self, menu: QtWidgets.QMenu) -> None:
        """File → Open Recent, filled as it opens."""
        menu.clear()
        for path in self.preferences.recent_models():
            menu.addAction(path, lambda p=path: self.open_rig(p))
        if menu.isEmpty():
            menu.addAction("(none)").setEnabled(False)
