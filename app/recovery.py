"""Crash recovery: the pose in progress, written in the background at most every 2 s."""

from __future__ import annotations

import hashlib
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
from PySide6 import QtCore

from app.rig_source import is_gltf
from skeleton_core import Skeleton, write_pose

DEBOUNCE_MS = 2000


def default_directory() -> Path:
    """recovery/ under the application's data folder (QStandardPaths.AppDataLocation)."""
    location = QtCore.QStandardPaths.writableLocation(
        QtCore.QStandardPaths.StandardLocation.AppDataLocation
    )
    return Path(location or Path.home() / ".local" / "share" / "Rigscope") / "recovery"


class Recovery:
    """One recovery file per model, named by a hash of the model's absolute path.

    ``schedule`` keeps only the latest pose and writes it when the debounce timer
    fires; writes and removals run in order on one worker thread, off the GUI's path.
    """

    def __init__(self, directory: Path | None = None, interval_ms: int = DEBOUNCE_MS) -> None:
        self.directory = directory or default_directory()
        self._worker = ThreadPoolExecutor(max_workers=1, thread_name_prefix="recovery")
        self._pending: tuple[Path, Skeleton, np.ndarray] | None = None
        self._timer = QtCore.QTimer()
        self._timer.setSingleShot(True)
        self._timer.setInterval(interval_ms)
        self._timer.timeout.connect(self._write_pending)

    def path_for(self, model: str | os.PathLike, skin: int | None = None) -> Path:
        """The recovery file of a rig: a 6.837 rig by its base path (any of its three
        files names it), a .gltf / .glb file by its whole path, and ``skin`` when the
        file holds several."""
        model = Path(model).resolve()
        key = str(model if is_gltf(model) else model.with_suffix(""))
        if skin is not None:
            key += f"#skin{skin}"
        digest = hashlib.sha1(key.encode("utf-8")).hexdigest()[:16]
        return self.directory / f"{model.stem}-{digest}.pose.json"

    def find(self, model: str | os.PathLike, skin: int | None = None) -> Path | None:
        path = self.path_for(model, skin)
        return path if path.is_file() else None

    def schedule(
        self,
        model: str | os.PathLike,
        skeleton: Skeleton,
        degrees: np.ndarray,
        skin: int | None = None,
    ) -> None:
        """Remember this pose; write it within DEBOUNCE_MS unless a newer one replaces it."""
        self._pending = (self.path_for(model, skin), skeleton, np.array(degrees, dtype=np.float64))
        if not self._timer.isActive():
            self._timer.start()

    def _write_pending(self) -> None:
        if self._pending is not None:
            path, skeleton, degrees = self._pending
            self._pending = None
            self._worker.submit(_write, path, skeleton, degrees)

    def discard(self, model: str | os.PathLike, skin: int | None = None) -> None:
        """Forget any pending write and remove the model's recovery file."""
        self._timer.stop()
        self._pending = None
        self._worker.submit(_remove, self.path_for(model, skin))

    def wait(self) -> None:
        """Block until queued writes and removals are done (for tests and shutdown)."""
        self._worker.submit(lambda: None).result()

    def close(self) -> None:
        self._timer.stop()
        self._worker.shutdown(wait=True)


def _write(path: Path, skeleton: Skeleton, degrees: np.ndarray) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_pose(path, skeleton, degrees)
    except OSError:
        pass  # recovery is best effort: never disturb the user over it


def _remove(path: Path) -> None:
    try:
        path.unlink(missing_ok=True)
    except OSError:
        pass
