"""Driving paint mode in a window as a user does: mouse events at display positions sent
to the viewport's plotter widget (through its own picking), and the display positions
along Model1's left forearm. Shared by the window's paint tests and their child
processes (tests/app/weights/test_paint_document.py)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from PySide6 import QtCore, QtGui, QtWidgets

Qt = QtCore.Qt
NO_MODIFIER = Qt.KeyboardModifier.NoModifier
FOREARM_JOINT = 13  # Model1's left upper arm: painted onto the forearm (joint 14's)


def send(viewport, kind, x: float, y: float, buttons, modifiers=NO_MODIFIER) -> None:
    """A mouse event at VTK display position (x, y) to the plotter widget."""
    position = viewport.widget_position(x, y)
    button = (
        Qt.MouseButton.LeftButton
        if kind != QtCore.QEvent.Type.MouseMove
        else Qt.MouseButton.NoButton
    )
    event = QtGui.QMouseEvent(
        kind, position, viewport.plotter.mapToGlobal(position), button, buttons, modifiers
    )
    QtWidgets.QApplication.sendEvent(viewport.plotter, event)


def forearm_screen_points(window, count: int = 6) -> list[tuple[float, float]]:
    """Display positions along the left forearm's skin (elbow to wrist) that are on the
    skin as drawn."""
    from skeleton_core.weights import bind_positions

    viewport = window.viewport
    rig = window.state.rig
    elbow = bind_positions(rig)[14]
    hand = rig.mesh.vertices[np.argmin(rig.mesh.vertices[:, 0])]
    found = []
    for t in np.linspace(0.15, 0.85, count):
        x, y, _ = viewport._to_display(viewport.plotter.renderer, elbow + t * (hand - elbow))
        assert viewport.surface_at(x, y) is not None
        found.append((x, y))
    return found


def drag(
    viewport,
    points,
    modifiers=NO_MODIFIER,
    before_release: Callable[[], object] | None = None,
) -> None:
    """Press at the first point, move through the others with the left button held,
    (call ``before_release``) and release at the last."""
    types, left = QtCore.QEvent.Type, Qt.MouseButton.LeftButton
    send(viewport, types.MouseButtonPress, *points[0], left, modifiers)
    for point in points[1:]:
        send(viewport, types.MouseMove, *point, left, modifiers)
    if before_release is not None:
        before_release()
    send(viewport, types.MouseButtonRelease, *points[-1], Qt.MouseButton.NoButton, modifiers)


def paint_forearm(window, radius_px: int = 12, strength: float = 0.5) -> None:
    """In paint mode, one `add` stroke of FOREARM_JOINT along the left forearm."""
    window.state.select_joint(FOREARM_JOINT)
    settings = window.weights.paint
    settings.radius_px, settings.strength, settings.mode = radius_px, strength, "add"
    if not settings.active:
        window.paint_action.trigger()
    window.viewport.render_now()
    drag(window.viewport, forearm_screen_points(window))
