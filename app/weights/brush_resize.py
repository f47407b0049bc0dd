"""F and Shift+F in paint mode, Blender's way: the brush circle stays where the cursor
put it, moving the mouse sets the radius (the cursor's distance from the circle's
centre, in screen pixels) or the strength (that distance over the radius, drawn as an
inner circle); a left click or Enter keeps the new value, Esc or a right click puts
back the one before.

The circle starts with the cursor on its rim (radius) or on the inner circle
(strength), so the value does not jump; it is drawn at the depth of the skin under the
cursor (else of the camera's focal point), facing the camera.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from PySide6 import QtCore, QtWidgets

from app.model.paint import RADIUS_RANGE_PX, PaintSettings
from app.widgets.viewport import Viewport

STRENGTH_STEP = 0.01  # the Paint tab's strength slider's step
WHICH = ("radius", "strength")

Type = QtCore.QEvent.Type
ACCEPT_KEYS = (QtCore.Qt.Key.Key_Return, QtCore.Qt.Key.Key_Enter)


class BrushResize(QtCore.QObject):
    """One F / Shift+F gesture, started at display position (x, y). ``move(x, y)``
    follows the cursor over the viewport; ``done(kept)`` is called once it ends.
    While it lasts it watches the whole application's clicks and keys."""

    def __init__(
        self,
        viewport: Viewport,
        settings: PaintSettings,
        which: str,
        position: tuple[float, float],
        done: Callable[[bool], object],
    ) -> None:
        super().__init__(viewport)
        if which not in WHICH:
            raise ValueError(f"which must be one of {WHICH}, not {which!r}")
        self.viewport, self.settings, self.which = viewport, settings, which
        self.before = settings.radius_px if which == "radius" else settings.strength
        self._done = done
        x, y = position
        offset = settings.radius_px * (1.0 if which == "radius" else settings.strength)
        self.centre = (x - offset, y)  # display coordinates: the cursor on the rim
        self._world_centre = self._centre_in_world(x, y)
        self._swallow_release = False
        QtWidgets.QApplication.instance().installEventFilter(self)
        self._show()

    @property
    def value(self) -> float:
        return self.settings.radius_px if self.which == "radius" else self.settings.strength

    def move(self, x: float, y: float) -> None:
        """The cursor at display (x, y): the value its distance from the centre gives."""
        distance = float(np.hypot(x - self.centre[0], y - self.centre[1]))
        if self.which == "radius":
            low, high = RADIUS_RANGE_PX
            self.settings.radius_px = int(np.clip(round(distance), low, high))
        else:
            ratio = distance / max(self.settings.radius_px, 1)
            steps = round(min(ratio, 1.0) / STRENGTH_STEP)
            self.settings.strength = steps * STRENGTH_STEP
        self._show()

    def finish(self, keep: bool) -> None:
        """Keep the value (a click, Enter) or put back the one before (Esc)."""
        if self._done is None:
            return
        if not self._swallow_release:  # else once the click's release is taken
            QtWidgets.QApplication.instance().removeEventFilter(self)
        if not keep:
            if self.which == "radius":
                self.settings.radius_px = self.before
            else:
                self.settings.strength = self.before
        done, self._done = self._done, None
        self.viewport.brush_cursor.hide()  # until the next hover places it
        self.viewport.request_render()
        done(keep)

    def eventFilter(self, watched: QtCore.QObject, event: QtCore.QEvent) -> bool:
        """A left click keeps, a right click cancels (both taken from the widget
        under them, their release too); Enter keeps, Esc cancels."""
        kind = event.type()
        if kind == Type.MouseButtonRelease and self._swallow_release:
            self._swallow_release = False
            QtWidgets.QApplication.instance().removeEventFilter(self)
            return True
        if self._done is None:
            return False
        if kind == Type.MouseButtonPress:
            self._swallow_release = True
            self.finish(event.button() == QtCore.Qt.MouseButton.LeftButton)
            return True
        if kind == Type.KeyPress and event.key() in (QtCore.Qt.Key.Key_Escape, *ACCEPT_KEYS):
            self.finish(event.key() != QtCore.Qt.Key.Key_Escape)
            return True
        return False

    # --- drawing ---------------------------------------------------------------

    def _centre_in_world(self, x: float, y: float) -> np.ndarray:
        """The world point shown at the centre, at the depth of the skin under (x, y)
        or else of the focal point."""
        renderer = self.viewport.plotter.renderer
        found = self.viewport.surface_at(x, y)
        anchor = found[0] if found is not None else renderer.camera.focal_point
        depth = self.viewport._to_display(renderer, anchor)[2]
        renderer.SetDisplayPoint(*self.centre, depth)
        renderer.DisplayToWorld()
        world = np.array(renderer.GetWorldPoint())
        return world[:3] / (world[3] or 1.0)

    def _show(self) -> None:
        cursor = self.viewport.brush_cursor
        radius = self.viewport.world_size(self._world_centre, self.settings.radius_px)
        cursor.place(self._world_centre, radius)
        if self.which == "strength":
            cursor.place_inner(radius * self.settings.strength)
        self.viewport.request_render()
