"""Persistent preferences (QSettings), read defensively: a corrupt file means defaults."""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

from app.state import COLORMAPS, DisplayMode

MAX_RECENT = 10


class Preferences:
    """Recent models, window layout, last display mode and colour map, kept in QSettings."""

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

    def restore_window(self, window: QtWidgets.QMainWindow) -> None:
        geometry, layout = self._get("window/geometry"), self._get("window/state")
        if isinstance(geometry, QtCore.QByteArray):
            window.restoreGeometry(geometry)
        if isinstance(layout, QtCore.QByteArray):
            window.restoreState(layout)

    def save_window(self, window: QtWidgets.QMainWindow) -> None:
        self._store.setValue("window/geometry", window.saveGeometry())
        self._store.setValue("window/state", window.saveState())
