"""The key actions: set and delete a key (each one undo step), and clip files
(File → Open Clip…, Save Clip, Save Clip As…, rigscope-clip JSON). The keys are a part
of the rig's document: unsaved keys join its prompt and its crash recovery."""

from __future__ import annotations

import os
from pathlib import Path

from PySide6 import QtCore, QtWidgets

from app.document.commands import KEYS_PART, SetKeysCommand
from app.document.document import RigDocument
from app.document.parts import DocumentPart
from app.model.playback import USER_CLIP, Playback
from skeleton_core import RigFormatError, read_clip, write_clip
from skeleton_core.animation import retarget
from skeleton_core.io import holds_animations, load_skeleton_and_clips

CLIP_FILTER = "Rigscope clips (*.json);;All files (*)"
# Open Clip… also takes another file's animations, retargeted onto the rig by joint name.
OPEN_CLIP_FILTER = (
    "Clips (*.json *.gltf *.glb *.fbx *.usd *.usda *.usdc *.usdz);;"
    "Rigscope clips (*.json);;glTF, FBX or USD animations (*.gltf *.glb *.fbx *.usd *.usda "
    "*.usdc *.usdz);;All files (*)"
)


class ClipEditing(QtCore.QObject):
    """Key actions and clip files, each change one step on the document's undo stack.
    With no rig shown they do nothing. ``clip_path`` is the clip file last opened or
    saved. Dialogs open over ``window``."""

    status_message = QtCore.Signal(str)

    def __init__(
        self, playback: Playback, document: RigDocument, window: QtWidgets.QWidget
    ) -> None:
        super().__init__(window)
        self.playback = playback
        self.state = playback.state
        self.document = document
        self.undo_stack = document.undo_stack
        self.window = window
        self.clip_path: Path | None = None
        self.state.events.rig.connect(self._forget_path)
        document.add_part(
            DocumentPart(KEYS_PART, "clip.json", self.save_clip, self._snapshot, self._restore)
        )

    def _forget_path(self) -> None:
        self.clip_path = None

    def set_key(self) -> None:
        """K: key the pose on screen at the current time into the user's clip."""
        if self.state.rig is None:
            return
        time = self.playback.time
        keys = self.playback.keys_with(time, self.playback.key_pose())
        if keys != self.playback.keys:
            self.undo_stack.push(SetKeysCommand(self.playback, keys, f"Set key at {time:.3f} s"))
        self.status_message.emit(f"Key set at {time:.3f} s")

    def delete_key(self) -> None:
        """Shift+K: remove the user's key at the current time, if there is one."""
        if self.state.rig is None:
            return
        time = self.playback.time
        try:
            keys = self.playback.keys.delete_key(time)
        except KeyError:
            self.status_message.emit(f"No key at {time:.3f} s")
            return
        self.undo_stack.push(SetKeysCommand(self.playback, keys, f"Delete key at {time:.3f} s"))

    # --- clip files ------------------------------------------------------------------

    def _folder(self) -> str:
        return str(self.clip_path.parent) if self.clip_path else ""

    def choose_clip(self) -> None:
        if self.state.rig is None:
            return
        path, _ = QtWidgets.QFileDialog.getOpenFileName(
            self.window, "Open Clip", self._folder(), OPEN_CLIP_FILTER
        )
        if path:
            self.open_clip(path)

    def open_clip(self, path: str | os.PathLike) -> bool:
        """Make a clip file's keys the user's clip (one undo step) and show it; on error
        say why, naming the file, and change nothing."""
        if self.state.rig is None:
            return False
        if holds_animations(path):
            return self.open_animations(path)
        try:
            keys = read_clip(path, self.state.rig.skeleton)
        except RigFormatError as error:
            QtWidgets.QMessageBox.critical(self.window, "Cannot open clip", str(error))
            return False
        except OSError as error:
            QtWidgets.QMessageBox.critical(
                self.window, "Cannot open clip", f"{path}: {error.strerror or error}"
            )
            return False
        self.undo_stack.push(SetKeysCommand(self.playback, keys, f"Load {Path(path).name}"))
        self.clip_path = Path(path)
        self.document.mark_saved(KEYS_PART)
        self.playback.set_active(USER_CLIP)
        self.playback.show_sample()
        self.status_message.emit(f"Opened {path}: {len(keys)} keys")
        return True

    def open_animations(self, path: str | os.PathLike) -> bool:
        """Add another file's animations, retargeted onto the rig by joint name, to the
        rig's own clips (the file's clips: not keys, not undone) and show the first;
        the status line says how the joints matched. On error say why, change nothing."""
        name = Path(path).name
        try:
            source, clips = load_skeleton_and_clips(path)
        except (RigFormatError, OSError) as error:
            QtWidgets.QMessageBox.critical(self.window, "Cannot open clip", str(error))
            return False
        skeleton = self.state.rig.skeleton
        made = [retarget(c, source, skeleton, f"{c.name} ({name})") for c in clips]
        if not made or not made[0][1].pairs:
            reason = "has no animations" if not made else "has no joint named as the rig's"
            QtWidgets.QMessageBox.critical(self.window, "Cannot open clip", f"{name} {reason}")
            return False
        added = [clip for clip, _ in made]
        first = len(self.playback.file_clips) + 1
        self.playback.set_file_clips([*self.playback.file_clips, *added])
        self.playback.set_active(first)
        self.playback.show_sample()
        self.status_message.emit(f"Opened {name}: {len(added)} clips; {made[0][1].line()}")
        return True

    def save_clip(self) -> bool:
        """Write the keys to their clip file (asking for one the first time)."""
        if self.clip_path is None:
            return self.save_clip_as()
        return self.state.rig is not None and self.write_clip_file(self.clip_path)

    def save_clip_as(self) -> bool:
        if self.state.rig is None:
            return False
        suggested = self.clip_path or Path(self._folder()) / f"{self.state.rig.name}-clip.json"
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            self.window, "Save Clip", str(suggested), CLIP_FILTER
        )
        return bool(path) and self.write_clip_file(Path(path))

    def write_clip_file(self, path: str | os.PathLike) -> bool:
        """Save the user's keys atomically; a failed save leaves any existing file."""
        path = Path(path)
        try:
            write_clip(path, self.state.rig.skeleton, self.playback.keys)
        except OSError as error:
            QtWidgets.QMessageBox.critical(
                self.window, "Cannot save clip", f"{path}: {error.strerror or error}"
            )
            return False
        self.clip_path = path
        self.document.mark_saved(KEYS_PART)
        self.status_message.emit(f"Saved {path}")
        return True

    # --- crash recovery ----------------------------------------------------------------

    def _snapshot(self):
        skeleton, keys = self.state.rig.skeleton, self.playback.keys  # KeyedClip: immutable
        return lambda path: write_clip(path, skeleton, keys)

    def _restore(self, path: Path) -> SetKeysCommand | None:
        try:
            keys = read_clip(path, self.state.rig.skeleton)
        except (RigFormatError, OSError):
            return None
        return SetKeysCommand(self.playback, keys, "Restore keys")
