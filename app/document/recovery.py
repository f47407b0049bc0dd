"""Crash recovery: the unsaved parts of a rig's document (pose, keys...), written in the
background at most every 2 s."""

from __future__ import annotations

import glob
import hashlib
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from PySide6 import QtCore

from app.document.parts import RecoveryWriter
from app.model.rig_source import is_gltf

DEBOUNCE_MS = 2000
POSE_SUFFIX = "pose.json"


def default_directory() -> Path:
    """recovery/ under the application's data folder (QStandardPaths.AppDataLocation)."""
    location = QtCore.QStandardPaths.writableLocation(
        QtCore.QStandardPaths.StandardLocation.AppDataLocation
    )
    return Path(location or Path.home() / ".local" / "share" / "Rigscope") / "recovery"


class Recovery:
    """The recovery files of each rig: one per modified document part (the pose, the
    keys...), named by a hash of the rig's absolute path and the part's suffix.

    ``schedule`` keeps only the latest snapshot and writes it when the debounce timer
    fires; writes and removals run in order on one worker thread, off the GUI's path.
    """

    def __init__(self, directory: Path | None = None, interval_ms: int = DEBOUNCE_MS) -> None:
        self.directory = directory or default_directory()
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="recovery")
        self._pending: tuple[str, dict[str, RecoveryWriter]] | None = None
        self._timer = QtCore.QTimer()
        self._timer.setSingleShot(True)
        self._timer.setInterval(interval_ms)
        self._timer.timeout.connect(self._write_pending)

    def _prefix(self, model: str | os.PathLike, skin: int | None) -> str:
        """A 6.837 rig by its base path (any of its three files names it), a .gltf /
        .glb file by its whole path, and ``skin`` when the file holds several."""
        model = Path(model).resolve()
        key = str(model if is_gltf(model) else model.with_suffix(""))
        if skin is not None:
            key += f"#skin{skin}"
        digest = hashlib.sha1(key.encode("utf-8")).hexdigest()[:16]
        return f"{model.stem}-{digest}"

    def path_for(
        self, model: str | os.PathLike, skin: int | None = None, suffix: str = POSE_SUFFIX
    ) -> Path:
        """The recovery file of one part (by default the pose) of a rig."""
        return self.directory / f"{self._prefix(model, skin)}.{suffix}"

    def find(self, model: str | os.PathLike, skin: int | None = None) -> dict[str, Path]:
        """The rig's recovery files, by suffix."""
        prefix = self._prefix(model, skin) + "."
        try:
            return {
                path.name[len(prefix) :]: path
                for path in self.directory.iterdir()
                if path.name.startswith(prefix) and path.is_file()
            }
        except OSError:  # no folder, or one we may not list: nothing to offer
            return {}

    def schedule(
        self,
        model: str | os.PathLike,
        writers: dict[str, RecoveryWriter],
        skin: int | None = None,
    ) -> None:
        """Remember these parts' snapshots (suffix -> writer); within DEBOUNCE_MS write
        them and remove the rig's other recovery files, unless a newer call replaces them."""
        self._pending = (self._prefix(model, skin), dict(writers))
        if not self._timer.isActive():
            self._timer.start()

    def _write_pending(self) -> None:
        if self._pending is not None:
            prefix, writers = self._pending
            self._pending = None
            self._worker.submit(_write, self.directory, prefix, writers)

    def discard(self, model: str | os.PathLike, skin: int | None = None) -> None:
        """Forget any pending write and remove the rig's recovery files."""
        self._timer.stop()
        self._pending = None
        self._worker.submit(_write, self.directory, self._prefix(model, skin), {})

    def wait(self) -> None:
        """Block until queued writes and removals are done (for tests and shutdown)."""
        self._worker.submit(lambda: None).result()

    def close(self) -> None:
        self._timer.stop()
        self._worker.shutdown(wait=True)


def _write(directory: Path, prefix: str, writers: dict[str, RecoveryWriter]) -> None:
    """Write each part's file and remove the prefix's others. Best effort: recovery
    never disturbs the user."""
    try:
        if writers:
            directory.mkdir(parents=True, exist_ok=True)
        for suffix, write in writers.items():
            write(directory / f"{prefix}.{suffix}")
        if directory.is_dir():
            for path in directory.glob(f"{glob.escape(prefix)}.*"):
                if path.name[len(prefix) + 1 :] not in writers:
                    path.unlink(missing_ok=True)
    except (OSError, ValueError):
        pass
