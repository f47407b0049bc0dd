"""F and Shift+F in paint mode, Blender's way: the mouse sizes the brush circle or sets
the strength, a click or Enter keeps the value, Esc or a right click puts it back; off
the view they focus the Paint tab's sliders. And Shift while dragging smooths."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6 import QtCore, QtGui, QtWidgets
from window_paint import FOREARM_JOINT, drag, forearm_screen_points, send

from skeleton_core.weights.paint import paint_stroke

Qt = QtCore.Qt
Type = QtCore.QEvent.Type
NO_BUTTON = Qt.MouseButton.NoButton


@pytest.fixture
def painting(make_window, models_dir):
    """Makes a Model1 window in paint mode with the cursor over the forearm at (x, y),
    returning (window, (x, y)) (a maker, not the window: a fixture's value lives until
    after the render-leak check)."""

    def make():
        window = make_window(models_dir / "Model1")
        window.toggle_paint()
        settings = window.weights.paint
        settings.radius_px, settings.strength = 20, 0.5
        x, y = forearm_screen_points(window)[2]
        send(window.viewport, Type.MouseMove, x, y, NO_BUTTON)
        return window, (x, y)

    return make


def screen_radius(viewport, polydata, centre) -> np.ndarray:
    """The (SEGMENTS,) display distances of a circle's points from display ``centre``."""
    renderer = viewport.plotter.renderer
    ends = np.array([viewport._to_display(renderer, p)[:2] for p in polydata.points])
    return np.hypot(*(ends - centre).T)


def click(viewport, x, y, button=Qt.MouseButton.LeftButton) -> None:
    position = viewport.widget_position(x, y)
    for kind, buttons in ((Type.MouseButtonPress, button), (Type.MouseButtonRelease, NO_BUTTON)):
        event = QtGui.QMouseEvent(
            kind,
            position,
            viewport.plotter.mapToGlobal(position),
            button,
            buttons,
            Qt.KeyboardModifier.NoModifier,
        )
        QtWidgets.QApplication.sendEvent(viewport.plotter, event)


def test_f_then_the_mouse_sizes_the_circle_and_a_click_keeps_it(painting, qtbot):
    window, (x, y) = painting()
    viewport, settings, state = window.viewport, window.weights.paint, window.state
    rig, joint = state.rig, state.selected_joint
    qtbot.keyClick(viewport.plotter, Qt.Key.Key_F)
    assert window.paint_tool.resize is not None
    send(viewport, Type.MouseMove, x + 15, y, NO_BUTTON)  # the cursor starts on the rim
    assert settings.radius_px == 35
    cursor = viewport.brush_cursor
    assert cursor.visible and not cursor.inner_actor.visibility
    radii = screen_radius(viewport, cursor.circle, (x - 20, y))  # the centre stays
    np.testing.assert_allclose(radii, 35, rtol=0.05)
    send(viewport, Type.MouseMove, x - 10, y + 40, NO_BUTTON)
    assert settings.radius_px == round(np.hypot(10, 40))
    click(viewport, x - 10, y + 40)
    assert window.paint_tool.resize is None and settings.radius_px == round(np.hypot(10, 40))
    # The click only kept the radius: no stroke, no pick.
    assert state.rig is rig and window.undo_stack.count() == 0 and state.selected_joint == joint
    assert window.diagnostics_dock.isHidden()  # not the slider's way
    assert window.statusBar().currentMessage() == "Brush radius 41 px"


@pytest.mark.parametrize("how", ["escape", "right click"])
def test_esc_or_a_right_click_puts_the_radius_back(painting, qtbot, how):
    window, (x, y) = painting()
    viewport, settings = window.viewport, window.weights.paint
    qtbot.keyClick(viewport.plotter, Qt.Key.Key_F)
    send(viewport, Type.MouseMove, x + 60, y, NO_BUTTON)
    assert settings.radius_px == 80
    if how == "escape":
        qtbot.keyClick(viewport.plotter, Qt.Key.Key_Escape)
    else:
        click(viewport, x + 60, y, Qt.MouseButton.RightButton)
    assert window.paint_tool.resize is None and settings.radius_px == 20
    assert window.undo_stack.count() == 0
    send(viewport, Type.MouseMove, x, y, NO_BUTTON)  # the circle follows the cursor again
    assert viewport.brush_cursor.center is not None


def test_shift_f_sets_the_strength_by_the_distance_over_the_radius(painting, qtbot):
    window, (x, y) = painting()
    viewport, settings = window.viewport, window.weights.paint
    qtbot.keyClick(viewport.plotter, Qt.Key.Key_F, Qt.KeyboardModifier.ShiftModifier)
    resize = window.paint_tool.resize
    assert resize is not None and resize.which == "strength"
    centre = (x - 10, y)  # the cursor starts on the inner circle: 0.5 of 20 px
    send(viewport, Type.MouseMove, centre[0] + 5, y, NO_BUTTON)
    assert settings.strength == pytest.approx(0.25) and settings.radius_px == 20
    cursor = viewport.brush_cursor
    assert cursor.inner_actor.visibility
    np.testing.assert_allclose(screen_radius(viewport, cursor.inner, centre), 5, rtol=0.05)
    np.testing.assert_allclose(screen_radius(viewport, cursor.circle, centre), 20, rtol=0.05)
    send(viewport, Type.MouseMove, centre[0] + 90, y, NO_BUTTON)
    assert settings.strength == 1.0  # at most 1
    qtbot.keyClick(viewport.plotter, Qt.Key.Key_Return)
    assert window.paint_tool.resize is None and settings.strength == 1.0
    assert not cursor.inner_actor.visibility


def test_f_off_the_view_focuses_the_radius_slider(make_window, models_dir, qtbot):
    window = make_window(models_dir / "Model1")
    window.toggle_paint()
    viewport = window.viewport
    send(viewport, Type.MouseMove, *forearm_screen_points(window)[2], NO_BUTTON)
    assert viewport.brush_cursor.visible
    QtWidgets.QApplication.sendEvent(viewport.plotter, QtCore.QEvent(Type.Leave))
    assert not viewport.brush_cursor.visible  # the cursor is elsewhere: no circle
    qtbot.keyClick(window, Qt.Key.Key_F)
    panel = window.diagnostics.paint
    assert window.paint_tool.resize is None
    assert window.diagnostics_dock.isVisible() and window.diagnostics.tabs.currentWidget() is panel
    qtbot.waitUntil(panel.radius.hasFocus, timeout=2000)
    qtbot.keyClick(window, Qt.Key.Key_F, Qt.KeyboardModifier.ShiftModifier)
    qtbot.waitUntil(panel.strength.hasFocus, timeout=2000)


def test_shift_drag_smooths_the_selected_joint(make_window, models_dir):
    window = make_window(models_dir / "Model1")
    state, tool = window.state, window.paint_tool
    state.select_joint(FOREARM_JOINT)
    settings = window.weights.paint
    settings.radius_px, settings.strength, settings.mode = 12, 0.8, "add"
    window.toggle_paint()
    before = state.rig
    strokes = []
    points = forearm_screen_points(window)
    drag(
        window.viewport,
        points,
        Qt.KeyboardModifier.ShiftModifier,
        lambda: strokes.append(tool.stroke),
    )
    stroke = strokes[0]
    assert stroke.mode == "smooth"
    assert window.undo_stack.undoText() == f"Paint smooth joint {FOREARM_JOINT}"
    expected = paint_stroke(
        before,
        FOREARM_JOINT,
        np.array(stroke.dabs),
        radius=stroke.radius,
        strength=0.8,
        mode="smooth",
        points=stroke.points,
    )
    after = state.rig.weights
    assert len(expected.changed) > 20
    for name in ("indptr", "indices", "data"):
        assert np.array_equal(getattr(after, name), getattr(expected.weights, name))
