"""The weight brush's cursor: a circle of the brush's radius on the skin, facing the
camera, drawn over the scene; while the strength is set (Shift+F), an inner circle of
the radius times the strength."""

from __future__ import annotations

import numpy as np
import pyvista as pv

SEGMENTS = 64
COLOUR = "#ff3860"  # red: apart from every colour map's hues and the grey skin


class BrushCursor:
    """A circle drawn in ``plotter``; ``place`` moves it, ``hide`` hides it."""

    def __init__(self, plotter: pv.BasePlotter) -> None:
        self.plotter = plotter
        self.circle, self.actor = self._loop("brush_cursor", 2)
        self.inner, self.inner_actor = self._loop("brush_cursor_inner", 1)
        self.center: np.ndarray | None = None
        self.radius = 0.0
        self._ring = np.zeros((SEGMENTS, 3))  # the unit circle facing the camera

    def _loop(self, name: str, width: int) -> tuple[pv.PolyData, object]:
        """A hidden closed line of SEGMENTS points and its actor."""
        loop = pv.PolyData(np.zeros((SEGMENTS, 3)), lines=_loop(SEGMENTS))
        actor = self.plotter.add_mesh(
            loop,
            color=COLOUR,
            line_width=width,
            pickable=False,
            reset_camera=False,
            render=False,
            name=name,
            lighting=False,
        )
        actor.visibility = False
        return loop, actor

    def place(self, center: np.ndarray, radius: float) -> None:
        """A circle of ``radius`` (world units) about the (3,) ``center``, in the plane
        facing the camera."""
        camera = self.plotter.renderer.camera
        normal = np.array(camera.direction, dtype=np.float64)
        up = np.array(camera.up, dtype=np.float64)
        up -= normal * (up @ normal)
        up /= np.linalg.norm(up) or 1.0
        side = np.cross(normal, up)
        angles = np.linspace(0.0, 2 * np.pi, SEGMENTS, endpoint=False)
        ring = np.cos(angles)[:, None] * side + np.sin(angles)[:, None] * up
        self._ring = ring
        self.circle.points = np.asarray(center) + radius * ring
        self.center, self.radius = np.asarray(center, dtype=np.float64), float(radius)
        self.actor.visibility = True

    def place_inner(self, radius: float) -> None:
        """The inner circle, of ``radius`` (world units), about the placed centre."""
        if self.center is None:
            return
        self.inner.points = self.center + radius * self._ring
        self.inner_actor.visibility = True

    def hide_inner(self) -> None:
        self.inner_actor.visibility = False

    def hide(self) -> None:
        self.actor.visibility = False
        self.inner_actor.visibility = False
        self.center = None

    @property
    def visible(self) -> bool:
        return bool(self.actor.visibility)

    def remove(self) -> None:
        for actor in (self.actor, self.inner_actor):
            self.plotter.remove_actor(actor, render=False)


def _loop(count: int) -> np.ndarray:
    """VTK's line cells of a closed polyline through ``count`` points."""
    return np.concatenate([[count + 1], np.arange(count), [0]])
