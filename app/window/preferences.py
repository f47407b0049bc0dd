"""Persistent preferences (QSettings), read defensively: a corrupt file means defaults."""

from __future__ import annotations

import json
import os
from pathlib import Path

from PySide6 import QtCore, QtWidgets

from app.model.rig_source import is_gltf
from app.model.state import COLORMAPS, UP_AXES, DisplayMode

MAX_RECENT = 10
MAX_UP_AXES = 200  # rigs whose up axis is remembered; the oldest choice goes first


def rig_key(path: str | os.PathLike) -> str:
    """One name per rig file: a glTF file by its whole resolved path, a 6.837 rig by its
    base path (any of its three files names it)."""
    resolved = Path(path).resolve()
    return str(resolved if is_gltf(resolved) else resolved.with_suffix(""))


class Preferences:
    """Recent models, window layout, last display mode and colour map, and each rig's
    up axis, kept in QSettings."""

    def __init__(self, store: QtCore.QSettings | None = None) -> None:
        self._store = store or QtCore.QSettings("Rigscope", "Rigscope")

    def _get(self, key: str, default=None):
        try:
            return self._store.value(key, default)
        except Exception:  # an unreadable value is as good as none
            return default

    def recent_models(self) -> list[str]:
        value = self._get("recent_models", [])
        if isinstance(value, str):  # QSettings returns a one-element list as a str
            value = [value]
        if not isinstance(value, list):
            return []
        return [v for v in value if isinstance(v, str) and v][:MAX_RECENT]

    def add_recent_model(self, path: str) -> None:
        recent = [p for p in self.recent_models() if p != path]
        self._store.setValue("recent_models", [path, *recent][:MAX_RECENT])

    def display_mode(self, default: DisplayMode) -> DisplayMode:
        try:
            return DisplayMode(self._get("display_mode", default.value))
        except ValueError:
            return default

    def set_display_mode(self, mode: DisplayMode) -> None:
        self._store.setValue("display_mode", mode.value)

    def colormap(self, default: str) -> str:
        value = self._get("colormap", default)
        return value if value in COLORMAPS else default

    def set_colormap(self, name: str) -> None:
        self._store.setValue("colormap", name)

    def _up_axes(self) -> dict[str, str]:
        try:
            value = json.loads(self._get("up_axes", "{}"))
        except (TypeError, ValueError):
            return {}
        if not isinstance(value, dict):
            return {}
        return {k: v for k, v in value.items() if isinstance(k, str) and v in UP_AXES}

    def up_axis(self, rig_path: str | os.PathLike, default: str = "y") -> str:
        """The up axis last chosen for the rig at ``rig_path``, else ``default``."""
        return self._up_axes().get(rig_key(rig_path), default)

    def set_up_axis(self, rig_path: str | os.PathLike, axis: str) -> None:
        """Remember ``axis`` for the rig at ``rig_path`` (y, the default, is forgotten)."""
        chosen = self._up_axes()
        key = rig_key(rig_path)
        chosen.pop(key, None)
        if axis != "y":
            chosen[key] = axis
        kept = dict(list(chosen.items())[-MAX_UP_AXES:])
        self._store.setValue("up_axes", json.dumps(kept))

    def restore_window(self, window: QtWidgets.QMainWindow) -> None:
        geometry, layout = self._get("window/geometry"), self._get("window/state")
        if isinstance(geometry, QtCore.QByteArray):
            window.restoreGeometry(geometry)
        if isinstance(layout, QtCore.QByteArray):
            window.restoreState(layout)

    def save_window(self, window: QtWidgets.QMainWindow) -> None:
        self._store.setValue("window/geometry", window.saveGeometry())
        self._store.setValue("window/state", window.saveState())
