"""Paint mode in the window: a drag across Model1's left forearm paints the selected
joint there and nowhere else, live on the posed skin, and one undo puts back the rig
before the stroke exactly. Mouse events go through the viewport's own picking."""

from __future__ import annotations

import numpy as np
from PySide6 import QtCore, QtGui, QtWidgets

from app.model.state import DisplayMode

Qt = QtCore.Qt
JOINT = 13  # Model1's left upper arm: painted onto the forearm (joint 14's)


def send(viewport, kind, x: float, y: float, buttons, modifiers=Qt.KeyboardModifier.NoModifier):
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
    viewport = window.viewport
    rig = window.state.rig
    from skeleton_core.weights import bind_positions

    elbow = bind_positions(rig)[14]
    hand = rig.mesh.vertices[np.argmin(rig.mesh.vertices[:, 0])]
    found = []
    for t in np.linspace(0.15, 0.85, count):
        x, y, _ = viewport._to_display(viewport.plotter.renderer, elbow + t * (hand - elbow))
        assert viewport.surface_at(x, y) is not None
        found.append((x, y))
    return found


def drag(viewport, points, modifiers=Qt.KeyboardModifier.NoModifier, before_release=None):
    types, left = QtCore.QEvent.Type, Qt.MouseButton.LeftButton
    send(viewport, types.MouseButtonPress, *points[0], left, modifiers)
    for point in points[1:]:
        send(viewport, types.MouseMove, *point, left, modifiers)
    if before_release is not None:
        before_release()
    send(viewport, types.MouseButtonRelease, *points[-1], Qt.MouseButton.NoButton, modifiers)


def test_a_stroke_paints_the_forearm_live_and_undoes_exactly(make_window, models_dir, qtbot):
    window = make_window(models_dir / "Model1")
    viewport, state = window.viewport, window.state
    state.select_joint(JOINT)
    settings = window.weights.paint
    settings.radius_px, settings.strength = 12, 0.5
    window.paint_action.trigger()  # the toolbar's toggle
    assert settings.active and viewport.tool is window.paint_tool
    assert state.display_mode is DisplayMode.WEIGHTS
    viewport.render_now()
    before = state.rig
    old_weights = np.asarray(before.weights).copy()
    old_layout = [
        a.copy() for a in (before.skin_weights.weights, before.skin_weights.table_offsets)
    ]
    old_skin = np.array(viewport.mesh.points)
    points = forearm_screen_points(window)
    live = []
    drag(viewport, points, before_release=lambda: live.append(state.rig))
    assert live[0] is not before  # shown while dragging
    after = state.rig
    assert after is not before and window.undo_stack.count() == 1
    new = after.weights.toarray()
    column_before, column_after = old_weights[:, JOINT], new[:, JOINT]
    changed = np.flatnonzero(np.any(new != old_weights, axis=1))
    assert len(changed) > 20
    assert np.all(column_after[changed] > column_before[changed])  # it rose there...
    assert np.array_equal(
        new[np.setdiff1d(np.arange(len(new)), changed)],
        old_weights[np.setdiff1d(np.arange(len(new)), changed)],
    )
    # ... and only on the forearm, between the elbow and the hand (at rest: posed = rest).
    hand_side = after.mesh.vertices[changed, 0] < 0.36
    assert hand_side.all()
    np.testing.assert_allclose(new[changed].sum(axis=1), 1.0, atol=1e-12)
    window.undo_stack.undo()
    assert state.rig is before
    assert np.array_equal(np.asarray(state.rig.weights), old_weights)
    layout = state.rig.skin_weights
    assert np.array_equal(layout.weights, old_layout[0])
    assert np.array_equal(layout.table_offsets, old_layout[1])
    assert np.array_equal(np.array(viewport.mesh.points), old_skin)
    window.undo_stack.redo()
    assert state.rig is after


def test_ctrl_click_picks_the_dominant_joint_and_ctrl_drag_subtracts(make_window, models_dir):
    window = make_window(models_dir / "Model1")
    viewport, state = window.viewport, window.state
    window.toggle_paint()
    points = forearm_screen_points(window)
    state.select_joint(3)
    vertex = viewport.vertex_at(*points[2])
    control = Qt.KeyboardModifier.ControlModifier
    drag(viewport, [points[2]], control)
    assert state.selected_joint == state.rig.dominant_joints[vertex] == 14
    assert window.undo_stack.count() == 0
    window.weights.paint.radius_px = 12
    drag(viewport, points, control)  # add turned round: joint 14's weight falls
    before = window.undo_stack.command(0).before
    fell = np.asarray(before.weights)[:, 14] - state.rig.weights.toarray()[:, 14]
    assert fell.max() > 0 and fell.min() >= 0


def test_the_cursor_is_a_circle_of_the_brush_radius(make_window, models_dir):
    window = make_window(models_dir / "Model1")
    viewport = window.viewport
    window.toggle_paint()
    x, y = forearm_screen_points(window)[2]
    window.weights.paint.radius_px = 20
    send(viewport, QtCore.QEvent.Type.MouseMove, x, y, Qt.MouseButton.NoButton)
    cursor = viewport.brush_cursor
    assert cursor.visible
    ends = [viewport._to_display(viewport.plotter.renderer, p)[:2] for p in cursor.circle.points]
    radii = np.hypot(*(np.array(ends) - [x, y]).T)
    np.testing.assert_allclose(radii, 20, rtol=0.1)  # on screen, the radius asked for
    window.toggle_paint()
    assert not cursor.visible and viewport.tool is None
