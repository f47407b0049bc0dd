"""Paint mode in the window: a drag across Model1's left forearm paints the selected
joint there and nowhere else, live on the posed skin, and one undo puts back the rig
before the stroke exactly. Mouse events go through the viewport's own picking."""

from __future__ import annotations

import numpy as np
from PySide6 import QtCore
from window_paint import FOREARM_JOINT, drag, forearm_screen_points, send

from app.model.state import DisplayMode
from skeleton_core import Rig
from skeleton_core.weights import paint_stroke

Qt = QtCore.Qt
JOINT = FOREARM_JOINT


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


def test_a_joint_locked_in_the_joint_tree_keeps_its_weights(make_window, models_dir):
    from app.widgets.joint_tree import LOCK_COLUMN

    window = make_window(models_dir / "Model1")
    tree, settings = window.joint_tree, window.weights.paint
    assert tree.isColumnHidden(LOCK_COLUMN)
    window.toggle_paint()
    assert not tree.isColumnHidden(LOCK_COLUMN)  # shown in paint mode
    tree.item_for_joint(14).setCheckState(LOCK_COLUMN, Qt.CheckState.Checked)
    assert settings.locked == (14,)
    assert window.diagnostics.paint.locks.text() == "Locked (1): joint 14"  # the Paint tab
    before = np.asarray(window.state.rig.weights).copy()
    window.state.select_joint(JOINT)
    settings.radius_px, settings.strength = 12, 0.5
    drag(window.viewport, forearm_screen_points(window))
    after = window.state.rig.weights.toarray()
    changed = np.flatnonzero(np.any(after != before, axis=1))
    assert len(changed) > 0
    assert np.array_equal(after[:, 14], before[:, 14])  # the locked forearm, bit for bit
    rose = after[changed, JOINT] > before[changed, JOINT]
    assert rose.sum() > 10
    # The others: rows of Model1 summing to 1.0001, which 13 cannot rise in beside the
    # locked 14 but which the brush normalises (another joint gives up the 0.0001).
    assert np.all(after[changed[~rose], JOINT] == before[changed[~rose], JOINT])
    assert np.all(np.abs(before[changed[~rose]].sum(axis=1) - 1.0) > 1e-6)
    np.testing.assert_allclose(after[changed].sum(axis=1), 1.0, atol=1e-12)


def test_a_quick_drag_lays_dabs_a_quarter_radius_apart_but_not_off_the_skin(
    make_window, models_dir
):
    from app.weights.paint_tool import DAB_SPACING

    window = make_window(models_dir / "Model1")
    viewport, tool = window.viewport, window.paint_tool
    window.toggle_paint()
    window.weights.paint.radius_px = 6
    first, *_, last = forearm_screen_points(window)
    strokes = []
    drag(viewport, [first, last], before_release=lambda: strokes.append(tool.stroke))
    stroke = strokes[0]
    dabs = np.array(stroke.dabs)
    ends = [viewport.surface_at(*point)[0] for point in (first, last)]
    assert len(dabs) > 4
    np.testing.assert_allclose(dabs[[0, -1]], ends)
    steps = np.linalg.norm(np.diff(dabs, axis=0), axis=1)
    assert steps.max() <= DAB_SPACING * stroke.radius * (1 + 1e-9)
    np.testing.assert_allclose(steps, steps[0])  # evenly, along the straight line
    direction = (ends[1] - ends[0]) / np.linalg.norm(ends[1] - ends[0])
    offsets = dabs - ends[0]
    np.testing.assert_allclose(offsets - np.outer(offsets @ direction, direction), 0, atol=1e-9)
    # Off the skin between two events: the two ends only, no bridge across the gap.
    off = (first[0], viewport.plotter.height() - 2)  # the top edge: the background
    assert viewport.surface_at(*off) is None
    window.undo_stack.undo()
    drag(viewport, [first, off, last], before_release=lambda: strokes.append(tool.stroke))
    np.testing.assert_allclose(np.array(strokes[1].dabs), ends)


def _stored(rig) -> list[bytes]:
    """The bytes of a rig's weights and of its kernels' arrays."""
    layout = rig.skin_weights
    arrays = [layout.table_offsets, layout.weights, layout.indptr, layout.row_sums]
    weights = rig.weights
    stored = [weights.indptr, weights.indices, weights.data] if hasattr(weights, "indptr") else []
    return [np.asarray(a).tobytes() for a in [*arrays, *stored, np.asarray(weights)]]


def test_strokes_are_the_brush_on_plain_copies_and_undo_back_bit_for_bit(make_window, models_dir):
    """Two strokes, the second over the first (painted on weights the window keeps as
    the first stroke's rows over the matrix before): each rig shown is ``paint_stroke``
    of the stroke's dabs on a plain copy of the weights before it, bit for bit; two
    undos show the rig before them, its weights, kernels' arrays and skin as they were."""
    window = make_window(models_dir / "Model1")
    viewport, state, tool = window.viewport, window.state, window.paint_tool
    state.select_joint(JOINT)
    settings = window.weights.paint
    settings.radius_px, settings.strength = 12, 0.5
    window.paint_action.trigger()
    viewport.render_now()
    first = state.rig
    stored, skin = _stored(first), np.array(viewport.mesh.points)
    weights = first.weights.toarray() if hasattr(first.weights, "toarray") else first.weights
    points = forearm_screen_points(window)
    strokes = []
    for path, strength in ((points, 0.5), (points[::-1][1:], 0.3)):
        settings.strength = strength
        plain = Rig(first.skeleton, first.mesh, np.array(weights))
        drag(viewport, path, before_release=lambda: strokes.append(tool.stroke))
        stroke = strokes[-1]
        expected = paint_stroke(
            plain,
            stroke.joint,
            np.array(stroke.dabs),
            radius=stroke.radius,
            strength=strength,
            mode=stroke.mode,
            falloff=settings.falloff,
            points=stroke.points,
        )
        shown = state.rig.weights
        assert len(expected.changed) > 20
        for name in ("indptr", "indices", "data"):
            assert getattr(shown, name).tobytes() == getattr(expected.weights, name).tobytes()
        weights = expected.weights.toarray()
    assert window.undo_stack.count() == 2
    window.undo_stack.undo()
    window.undo_stack.undo()
    assert state.rig is first
    assert _stored(first) == stored
    assert np.array(viewport.mesh.points).tobytes() == skin.tobytes()
