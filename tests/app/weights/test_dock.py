"""The Diagnostics dock: findings grouped by kind, the highlighted vertices in the viewport,
the joint statistics table and the influences histogram."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6 import QtCore, QtWidgets
from window_weight_rigs import STRAY_JOINT, dense, write_stray_rig

from app.model.state import DisplayMode
from app.render.highlight import HIGHLIGHT_RGB
from app.weights import dock
from skeleton_core import load_rig
from skeleton_core.weights.diagnostics import diagnose

pytestmark = pytest.mark.usefixtures("dialogs")


@pytest.fixture
def stray(models_dir, tmp_path):
    """(base path, stray vertex) of Model1 with one stray weight of joint STRAY_JOINT."""
    return write_stray_rig(models_dir, tmp_path / "rig")


def open_dock(make_window, model, size=(900, 520)):
    window = make_window(model, size=size)
    window.diagnostics_dock.show()
    window.viewport.render_now()
    return window, window.diagnostics


def island(panel):
    return next(f for f in panel.findings if f.kind == "islands")


def test_findings_are_grouped_by_kind_with_counts(make_window, models_dir):
    window, panel = open_dock(make_window, models_dir / "Model1")
    expected = diagnose(window.state.rig)
    assert [(f.kind, f.joint, f.message) for f in panel.findings] == [
        (f.kind, f.joint, f.message) for f in expected
    ]
    tree = panel.tree
    groups = [tree.topLevelItem(row) for row in range(tree.topLevelItemCount())]
    kinds = list(dict.fromkeys(f.kind for f in expected))
    assert [group.data(0, QtCore.Qt.ItemDataRole.UserRole) for group in groups] == [
        ("kind", kind) for kind in kinds
    ]
    for group, kind in zip(groups, kinds, strict=True):
        members = [f for f in expected if f.kind == kind]
        assert group.text(0).endswith(f"({len(members)})")
        assert group.childCount() == len(members)
        union = set().union(*(set(f.vertices.tolist()) for f in members))
        assert group.text(1) == f"{len(union):,}"
    # Model1: 6,466 vertices with more than 4 influences, counted plainly.
    weights = dense(window.state.rig.weights)
    many = int(np.sum(np.count_nonzero(weights, axis=1) > 4))
    assert groups[0].text(0) == "too many influences (1)" and groups[0].text(1) == f"{many:,}"


def test_selecting_an_island_highlights_exactly_its_vertices_and_selects_its_joint(
    make_window, stray
):
    base, vertex = stray
    window, panel = open_dock(make_window, base)
    window.select_joint(2)
    found = island(panel)
    assert found.joint == STRAY_JOINT and found.vertices.tolist() == [vertex]
    panel.select_finding(found)
    overlay = window.highlight
    assert window.state.highlighted_vertices.tolist() == [vertex]
    assert window.state.selected_joint == STRAY_JOINT
    assert overlay.actor.visibility and panel.frame.isEnabled()
    window.viewport.render_now()
    np.testing.assert_array_equal(overlay.points.points, window.viewport.mesh.points[[vertex]])
    assert "(1)" in panel.repair.only_highlighted.text()


def test_the_highlight_follows_the_posed_skin(make_window, stray):
    base, vertex = stray
    window, panel = open_dock(make_window, base)
    panel.select_finding(island(panel))
    window.viewport.render_now()
    at_rest = np.array(window.highlight.points.points)
    pose = np.zeros((window.state.num_joints, 3))
    pose[STRAY_JOINT - 1] = [0.0, 0.0, 1.2]
    pose[STRAY_JOINT] = [0.9, 0.0, 0.0]
    window.state.set_pose(pose)
    window.viewport.render_now()
    posed = window.state.rig.skin(pose)[[vertex]]
    assert np.linalg.norm(posed - at_rest) > 0.01  # it moved...
    np.testing.assert_allclose(window.highlight.points.points, posed, atol=1e-6)  # ...with it


def _frame(window) -> np.ndarray:
    plotter = window.viewport.plotter
    plotter.render()
    return plotter.screenshot().astype(int)


def _magenta(image: np.ndarray) -> np.ndarray:
    target = np.array(HIGHLIGHT_RGB) * 255
    return np.abs(image[..., :3] - target).sum(axis=2) < 60


def test_the_overlay_is_drawn_on_top_without_hiding_the_colouring(make_window, stray, shot):
    base, _ = stray
    window, panel = open_dock(make_window, base)
    window.state.set_display_mode(DisplayMode.WEIGHTS)
    window.select_joint(STRAY_JOINT)
    without = _frame(window)
    assert not _magenta(without).any()
    panel.select_finding(island(panel))
    window.diagnostics.frame_highlighted()
    window.viewport.render_now()
    framed = _frame(window)
    window.state.highlighted_vertices = []
    plain = _frame(window)
    with_overlay = _magenta(framed)
    assert 10 < with_overlay.sum() < 400, "a few pixels of highlight, not a flood"
    # Away from the highlight the picture is the same: the colouring is not hidden.
    rows, columns = np.nonzero(with_overlay)
    far = np.ones(with_overlay.shape, dtype=bool)
    far[max(rows.min() - 6, 0) : rows.max() + 7, max(columns.min() - 6, 0) : columns.max() + 7] = 0
    np.testing.assert_array_equal(framed[far], plain[far])
    assert len(np.unique(plain[far].reshape(-1, 3), axis=0)) > 30  # a coloured skin
    window.grab().save(str(shot("dock_island.png")))


def test_frame_fits_the_camera_to_the_highlighted_vertices(make_window, stray, qtbot):
    base, _ = stray
    window, panel = open_dock(make_window, base)
    finding = next(f for f in panel.findings if f.num_vertices > 20)
    panel.select_finding(finding)
    qtbot.mouseClick(panel.frame, QtCore.Qt.MouseButton.LeftButton)
    points = window.viewport.mesh.points[finding.vertices]
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    camera = window.viewport.plotter.renderer.camera
    np.testing.assert_allclose(camera.focal_point, centre, atol=1e-5)
    # Every highlighted vertex is in view.
    renderer = window.viewport.plotter.renderer
    width, height = window.viewport.plotter.ren_win.GetSize()
    for point in points:
        renderer.SetWorldPoint(*point, 1.0)
        renderer.WorldToDisplay()
        x, y, _ = renderer.GetDisplayPoint()
        assert 0 <= x <= width and 0 <= y <= height


def plain_statistics(weights: np.ndarray, epsilon: float) -> list[tuple]:
    """Per joint (vertices with w > epsilon, total, largest, vertices with w > 0), by loops."""
    rows = []
    for joint in range(weights.shape[1]):
        column = [float(w) for w in weights[:, joint]]
        rows.append(
            (
                sum(1 for w in column if w > epsilon),
                sum(column),
                max(column),
                sum(1 for w in column if w > 0),
            )
        )
    return rows


def test_the_statistics_table_holds_plain_counts_and_selects_joints(make_window, models_dir, qtbot):
    window, panel = open_dock(make_window, models_dir / "Model1")
    table = panel.statistics
    weights = dense(window.state.rig.weights)
    expected = plain_statistics(weights, 1e-3)
    assert table.rowCount() == weights.shape[1]
    for joint, (count, total, largest, influences) in enumerate(expected):
        row = table.row_of(joint)
        assert table.item(row, 1).text() == window.state.rig.skeleton.names[joint]
        assert table.item(row, 2).value == count
        assert table.item(row, 3).value == pytest.approx(total, rel=1e-12)
        assert table.item(row, 4).value == largest
        assert table.item(row, 5).value == influences
    table.sortItems(3, QtCore.Qt.SortOrder.DescendingOrder)
    heaviest = int(np.argmax([total for _, total, _, _ in expected]))
    assert table.row_of(heaviest) == 0
    panel.tabs.setCurrentWidget(table)
    target = table.row_of(7)
    rect = table.visualItemRect(table.item(target, 1))
    qtbot.mouseClick(table.viewport(), QtCore.Qt.MouseButton.LeftButton, pos=rect.center())
    assert window.state.selected_joint == 7
    window.select_joint(12)  # and the table follows the selection made elsewhere
    assert table.selectedItems()[0].row() == table.row_of(12)


def test_the_histogram_shows_influences_before_and_after_the_last_repair(make_window, models_dir):
    window, panel = open_dock(make_window, models_dir / "Model1")
    original = dense(window.state.rig.weights)
    plot = panel.repair.plot
    np.testing.assert_array_equal(plot.bars["after"], np.bincount(np.count_nonzero(original, 1)))
    assert "before" not in plot.bars
    window.weights.limit_total(4)
    now = dense(window.state.rig.weights)
    length = np.count_nonzero(original, 1).max() + 1
    np.testing.assert_array_equal(
        plot.bars["before"], np.bincount(np.count_nonzero(original, 1), minlength=length)
    )
    np.testing.assert_array_equal(
        plot.bars["after"], np.bincount(np.count_nonzero(now, 1), minlength=length)
    )
    assert plot.bars["after"][5:].sum() == 0
    window.undo_stack.undo()
    assert "before" not in plot.bars  # the weights shown are not the repair's any more


def test_a_repair_updates_the_findings_at_once(make_window, models_dir):
    window, panel = open_dock(make_window, models_dir / "Model1")
    assert panel.tree.kind_item("too-many-influences") is not None
    window.weights.limit_total(4)
    assert panel.tree.kind_item("too-many-influences") is None
    assert not any(f.kind == "too-many-influences" for f in panel.findings)
    window.undo_stack.undo()
    assert panel.tree.kind_item("too-many-influences") is not None


def test_cleaning_the_highlighted_island_removes_only_it(make_window, stray):
    base, vertex = stray
    window, panel = open_dock(make_window, base)
    panel.select_finding(island(panel))
    panel.repair.only_highlighted.setChecked(True)
    panel.repair.epsilon.setValue(0.25)  # above the stray 0.3 / 1.3
    panel.repair.buttons["clean"].click()
    assert window.weights.last.changed_vertices.tolist() == [vertex]
    assert dense(window.state.rig.weights)[vertex, STRAY_JOINT] == 0.0
    assert not any(f.kind == "islands" and f.joint == STRAY_JOINT for f in panel.findings)
    assert len(window.state.highlighted_vertices) == 0  # that finding is gone


def test_the_diagnosis_runs_only_on_change_and_while_shown(make_window, models_dir, monkeypatch):
    calls = []

    def counted(rig, **parameters):
        calls.append(parameters)
        return diagnose(rig, **parameters)

    monkeypatch.setattr(dock, "diagnose", counted)
    window = make_window(models_dir / "Model1")
    assert calls == []  # hidden: nothing computed
    window.weights.normalize()
    assert calls == []
    window.diagnostics_dock.show()
    assert len(calls) == 1
    window.select_joint(5)
    window.state.set_display_mode(DisplayMode.DOMINANT)
    window.diagnostics.repair.iterations.setValue(5)  # not a diagnosis parameter
    assert len(calls) == 1
    window.diagnostics.repair.max_influences.setValue(6)  # nor is the tools' K
    assert len(calls) == 1
    window.diagnostics.max_influences.setValue(13)
    window.diagnostics.max_influences.editingFinished.emit()  # as leaving the box does
    assert len(calls) == 2 and calls[-1]["max_influences"] == 13
    assert window.diagnostics.tree.kind_item("too-many-influences") is None  # Model1: <= 13
    window.diagnostics.rerun.click()
    assert len(calls) == 3


def test_the_dock_is_in_the_weights_menu(make_window, models_dir):
    window = make_window(models_dir / "Model1")
    menu = next(a.menu() for a in window.menuBar().actions() if a.text() == "&Weights")
    texts = [action.text() for action in menu.actions() if not action.isSeparator()]
    assert texts == [
        "&Normalize",
        "&Clean…",
        "&Limit Total…",
        "S&mooth…",
        "&Automatic Weights",
        "Automatic Weights on &Highlighted Vertices",
        "&Paint",
        "Brush &Radius",
        "Brush S&trength",
        "&Save Weights As…",
        "Diagnostics",
    ]
    assert not window.diagnostics_dock.isVisible()
    menu.actions()[-1].trigger()
    assert window.diagnostics_dock.isVisible() and window.diagnostics.findings


def test_opening_another_rig_drops_the_highlight(make_window, stray, models_dir):
    base, _ = stray
    window, panel = open_dock(make_window, base)
    panel.select_finding(island(panel))
    assert window.open_rig(models_dir / "Model2")
    assert len(window.state.highlighted_vertices) == 0 and not window.highlight.actor.visibility
    expected = diagnose(load_rig(models_dir / "Model2"))
    assert [f.message for f in panel.findings] == [f.message for f in expected]


def test_the_panel_is_built_when_the_dock_is_first_shown(make_window, models_dir):
    window = make_window(models_dir / "Model1")
    assert window.diagnostics_dock.widget() is None  # start-up does without it
    window.diagnostics_dock.show()
    panel = window.diagnostics_dock.widget()
    assert panel is window.diagnostics and panel.findings  # built and diagnosing


def test_a_large_rig_is_diagnosed_off_the_gui_thread_and_cancel_keeps_the_findings(
    make_window, models_dir, monkeypatch, qtbot
):
    from app.weights import dock

    window = make_window(models_dir / "Model1")
    window.diagnostics_dock.show()
    panel = window.diagnostics
    before = panel.findings
    monkeypatch.setattr(dock, "BACKGROUND_VERTICES", 0)  # Model1 counts as large
    threads = []
    real = dock.diagnose

    def diagnose(rig, **parameters):
        import threading

        threads.append(threading.current_thread() is threading.main_thread())
        return real(rig, **parameters)

    monkeypatch.setattr(dock, "diagnose", diagnose)
    panel.max_influences.setValue(6)
    panel.refresh()
    assert threads == [False]  # a worker diagnosed
    expected = real(window.state.rig, **panel._parameters)
    assert [(f.kind, f.joint, f.vertices.tolist()) for f in panel.findings] == [
        (f.kind, f.joint, f.vertices.tolist()) for f in expected
    ]
    assert panel.findings != before

    # Cancel as soon as the dialog is up: the findings shown stay, and are stale.
    shown = panel.findings
    QtCore.QTimer.singleShot(
        0,
        lambda: next(
            d
            for d in QtWidgets.QApplication.topLevelWidgets()
            + window.findChildren(QtWidgets.QProgressDialog)
            if isinstance(d, QtWidgets.QProgressDialog)
        ).cancel(),
    )
    panel.max_influences.setValue(5)
    panel.refresh()
    assert panel.findings is shown and panel._stale
    assert "cancelled" in panel.summary.text()
