"""The window's Skinning selector, the difference and area-change maps and the volume
readout, as a user drives them: what is on screen is held to the core's output for the
current frame (``rig.skin(method)``, ``SkinMeasures``), and CoR's precompute runs off the
GUI thread behind a progress dialog whose Cancel keeps the method."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PySide6 import QtCore, QtWidgets

from app.model.state import PREVIOUS_WEIGHTS, DisplayMode
from app.render import offscreen
from app.render.skin_maps import DIFFERENCE_STEPS
from app.window.actions import group_actions
from app.window.skinning_selector import cache_folder, volume_text
from skeleton_core.deform.distortion import SkinMeasures

Qt = QtCore.Qt
METHODS = ("lbs", "dqs", "cor")
ELBOW = 14


pytestmark = pytest.mark.usefixtures("dialogs")


def model1_window(make_window, models_dir, tmp_path):
    """Model1 in a small window whose CoR cache starts empty. (A helper, not a fixture:
    a fixture's value would outlive the window's teardown.)"""
    window = make_window(models_dir / "Model1")
    window.skinning.cache_dir = tmp_path / "cache"
    return window


def bend(state, degrees: float = -110.0) -> None:
    state.set_rotation(ELBOW, [0.0, 0.0, math.radians(degrees)])


def shown_points(window) -> np.ndarray:
    return np.asarray(window.viewport.mesh.points)


def scalars(window, name: str) -> np.ndarray:
    return np.asarray(window.viewport.mesh.point_data[name])


def wait_drawn(qtbot, window) -> None:
    before = window.viewport.renders
    qtbot.waitUntil(lambda: window.viewport.renders > before, timeout=3000)


# --- the selector -------------------------------------------------------------------------


def test_a_file_that_asks_for_dual_quaternions_opens_in_dqs(qtbot, make_window):
    """dqs.fbx's Skin says SkinningType "DualQuaternion": the window starts it in DQS and
    says why; chain.fbx (Linear) then goes back to LBS, as the file switched it. Chosen
    by the user, a method stays when an LBS file opens."""
    from fbx_reference import DATA

    window = make_window(DATA / "dqs.fbx")
    state, combo = window.state, window.findChild(QtWidgets.QComboBox, "skinningMethod")
    message = window.statusBar().currentMessage()
    assert "the file asks for dual quaternions (DQS): skinned by DQS" in message
    assert state.skinning_method == "dqs" and combo.currentText() == "DQS"
    assert group_actions(window.menu_actions, "skinning")["dqs"].isChecked()
    state.set_rotation(2, [0.9, 0.2, 1.4])
    window.viewport.render_now()
    np.testing.assert_array_equal(shown_points(window), state.rig.skin(state.pose, method="dqs"))
    assert window.open_rig(DATA / "chain.fbx")
    assert state.skinning_method == "lbs" and combo.currentText() == "LBS"
    assert "asks" not in window.statusBar().currentMessage()
    assert window.open_rig(DATA / "dqs.fbx") and state.skinning_method == "dqs"
    window.skinning.choose_method("lbs")
    window.skinning.choose_method("dqs")  # the user's own choice now
    assert window.open_rig(DATA / "chain.fbx") and state.skinning_method == "dqs"


def test_a_linear_file_opens_in_lbs(qtbot, make_window):
    from fbx_reference import DATA

    window = make_window(DATA / "chain.fbx")
    assert window.state.skinning_method == "lbs"
    assert window.findChild(QtWidgets.QComboBox, "skinningMethod").currentText() == "LBS"
    assert "asks" not in window.statusBar().currentMessage()


def test_the_selector_switches_the_skin_on_screen(qtbot, make_window, models_dir, tmp_path):
    window = model1_window(make_window, models_dir, tmp_path)
    state, rig = window.state, window.state.rig
    bend(state)
    combo = window.findChild(QtWidgets.QComboBox, "skinningMethod")
    assert [combo.itemText(i) for i in range(combo.count())] == ["LBS", "DQS", "CoR"]
    menu = group_actions(window.menu_actions, "skinning")
    assert list(menu) == list(METHODS)
    seen = {}
    for index, method in enumerate(METHODS):
        combo.setCurrentIndex(index)
        assert state.skinning_method == method
        assert window.viewport.scene.method == method
        np.testing.assert_array_equal(shown_points(window), rig.skin(state.pose, method=method))
        assert [a.isChecked() for a in menu.values()] == [m == method for m in METHODS]
        seen[method] = shown_points(window).copy()
    assert not np.allclose(seen["lbs"], seen["dqs"], atol=1e-4), "the methods differ when bent"
    assert not np.allclose(seen["lbs"], seen["cor"], atol=1e-4)
    menu["dqs"].trigger()
    assert state.skinning_method == "dqs" and combo.currentText() == "DQS"
    np.testing.assert_array_equal(shown_points(window), rig.skin(state.pose, method="dqs"))


def test_ctrl_digits_pick_the_method(qtbot, make_window, models_dir, tmp_path):
    window = model1_window(make_window, models_dir, tmp_path)
    window.activateWindow()
    qtbot.waitUntil(lambda: QtWidgets.QApplication.activeWindow() is window, timeout=2000)
    for key, method in ((Qt.Key.Key_2, "dqs"), (Qt.Key.Key_1, "lbs"), (Qt.Key.Key_3, "cor")):
        qtbot.keyClick(window, key, Qt.KeyboardModifier.ControlModifier)
        qtbot.waitUntil(lambda method=method: window.state.skinning_method == method, timeout=20000)


def test_pose_edits_and_playback_repose_by_the_chosen_method(
    qtbot, make_window, models_dir, tmp_path
):
    window = model1_window(make_window, models_dir, tmp_path)
    state, rig = window.state, window.state.rig
    window.skinning.choose_method("dqs")
    state.select_joint(ELBOW)
    window.rotation_editor.spin_boxes[2].setValue(-80.0)
    np.testing.assert_array_equal(shown_points(window), rig.skin(state.pose, method="dqs"))
    # Playback: a sampled pose is drawn by the same method.
    window.clips.set_key()
    window.playback.set_time(1.0)
    state.set_rotation(ELBOW, [0.0, 0.0, math.radians(-120)])
    window.clips.set_key()
    window.playback.set_time(0.5)
    shown = state.shown_pose()
    np.testing.assert_array_equal(shown_points(window), rig.skin(shown, method="dqs"))


# --- the maps -----------------------------------------------------------------------------


def test_difference_scalars_are_the_core_difference_of_the_frame(
    qtbot, make_window, models_dir, tmp_path
):
    window = model1_window(make_window, models_dir, tmp_path)
    state, rig = window.state, window.state.rig
    window.skinning.choose_method("dqs")
    state.set_display_mode(DisplayMode.DIFFERENCE)
    measures = SkinMeasures(rig.rest_points, rig.mesh.faces)
    for degrees in (-40.0, -110.0):
        bend(state, degrees)
        wait_drawn(qtbot, window)
        expected = 100 * measures.difference(
            rig.skin(state.pose, method="dqs"), rig.skin(state.pose, method="lbs")
        )
        np.testing.assert_allclose(scalars(window, "difference"), expected, rtol=1e-12, atol=1e-12)
        scene = window.viewport.scene
        mapper = scene.mesh_actor.mapper
        assert mapper.GetArrayName() == "difference" and mapper.GetScalarVisibility()
        top = mapper.GetLookupTable().GetRange()[1]
        assert top in DIFFERENCE_STEPS and top >= expected.max()
        assert scene.scalar_bar.GetLookupTable() is mapper.GetLookupTable()
        assert "DQS - LBS" in scene.scalar_bar.GetTitle()
        assert "% of size" in scene.scalar_bar.GetTitle()
    assert expected.max() > 0.5, "bent 110 degrees, DQS and LBS differ by over 0.5% of the size"
    # The reference is selectable: CoR against DQS.
    window.skinning.choose_reference("cor")
    wait_drawn(qtbot, window)
    expected = 100 * measures.difference(
        rig.skin(state.pose, method="dqs"), rig.skin(state.pose, method="cor")
    )
    np.testing.assert_allclose(scalars(window, "difference"), expected, rtol=1e-12, atol=1e-12)
    assert "DQS - CoR" in window.viewport.scene.scalar_bar.GetTitle()
    reference = window.findChild(QtWidgets.QComboBox, "referenceMethod")
    assert reference.currentText() == "CoR"
    assert group_actions(window.menu_actions, "reference")["cor"].isChecked()


def plain_difference(rig_now, rig_before, pose, method: str) -> np.ndarray:
    """100 |skin(now) - skin(before)| / the rest box's diagonal, per vertex."""
    rest = np.asarray(rig_now.mesh.vertices, dtype=np.float64)
    size = np.linalg.norm(rest.max(axis=0) - rest.min(axis=0))
    now = rig_now.skin(pose, method=method).astype(np.float64)
    before = rig_before.skin(pose, method=method).astype(np.float64)
    return 100.0 * np.sqrt(((now - before) ** 2).sum(axis=1)) / size


def test_the_difference_map_compares_the_weights_before_a_repair(
    qtbot, make_window, models_dir, tmp_path
):
    window = model1_window(make_window, models_dir, tmp_path)
    state, original = window.state, window.state.rig
    bend(state)
    window.weights.limit_total(1)
    repaired = state.rig
    assert state.previous_rig is original
    reference = window.findChild(QtWidgets.QComboBox, "referenceMethod")
    reference.setCurrentIndex(reference.findData(PREVIOUS_WEIGHTS))
    assert state.reference_method == PREVIOUS_WEIGHTS
    assert group_actions(window.menu_actions, "reference")[PREVIOUS_WEIGHTS].isChecked()
    state.set_display_mode(DisplayMode.DIFFERENCE)
    wait_drawn(qtbot, window)
    expected = plain_difference(repaired, original, state.pose, "lbs")
    assert expected.max() > 0.5
    np.testing.assert_allclose(scalars(window, "difference"), expected, rtol=1e-5, atol=1e-5)
    assert "LBS: now - before" in window.viewport.scene.scalar_bar.GetTitle()
    # Under CoR: both rigs are bound (off the GUI thread) and posed by it.
    assert window.skinning.choose_method("cor")
    assert original.is_bound("cor") and repaired.is_bound("cor")
    wait_drawn(qtbot, window)
    expected = plain_difference(repaired, original, state.pose, "cor")
    np.testing.assert_allclose(scalars(window, "difference"), expected, rtol=1e-5, atol=1e-5)
    window.undo_stack.undo()  # the rig before, against the weights undone
    assert state.rig is original and state.previous_rig is repaired
    wait_drawn(qtbot, window)
    np.testing.assert_allclose(scalars(window, "difference"), expected, rtol=1e-5, atol=1e-5)


def test_area_change_scalars_follow_pose_edits_and_playback(
    qtbot, make_window, models_dir, tmp_path
):
    window = model1_window(make_window, models_dir, tmp_path)
    state, rig = window.state, window.state.rig
    state.set_display_mode(DisplayMode.AREA_CHANGE)
    measures = SkinMeasures(rig.rest_points, rig.mesh.faces)
    bend(state)
    wait_drawn(qtbot, window)
    expected = measures.area_change(rig.skin(state.pose))
    np.testing.assert_allclose(scalars(window, "area_change"), expected, rtol=1e-12, atol=1e-12)
    assert expected.min() < -0.5, "the inside of the bent elbow shrinks"
    scene = window.viewport.scene
    table = scene.mesh_actor.mapper.GetLookupTable()
    assert tuple(table.GetRange()) == (-1.0, 1.0)
    blue, red = [0.0] * 3, [0.0] * 3
    table.GetColor(-1.0, blue)
    table.GetColor(1.0, red)
    assert blue[2] > blue[0] + 0.3 and red[0] > red[2] + 0.3, "blue shrinks, red stretches"
    title = scene.scalar_bar.GetTitle()
    assert "red: stretch" in title and "blue: shrink" in title
    # Playback draws a sampled pose; the map follows it.
    window.clips.set_key()
    window.playback.set_time(1.0)
    state.set_rotation(ELBOW, [0.0, 0.0, math.radians(-30)])
    window.clips.set_key()
    window.playback.set_time(0.4)
    wait_drawn(qtbot, window)
    expected = measures.area_change(rig.skin(state.shown_pose()))
    np.testing.assert_allclose(scalars(window, "area_change"), expected, rtol=1e-12, atol=1e-12)
    # Another method: the map is of the skin on screen.
    window.skinning.choose_method("cor")
    wait_drawn(qtbot, window)
    expected = measures.area_change(rig.skin(state.shown_pose(), method="cor"))
    np.testing.assert_allclose(scalars(window, "area_change"), expected, rtol=1e-12, atol=1e-12)


def test_a_burst_of_edits_computes_the_map_once(
    qtbot, monkeypatch, make_window, models_dir, tmp_path
):
    window = model1_window(make_window, models_dir, tmp_path)
    state = window.state
    state.set_display_mode(DisplayMode.AREA_CHANGE)
    window.viewport.render_now()
    measures = window.viewport.scene.measures
    calls = []
    original = measures.area_change
    monkeypatch.setattr(
        measures, "area_change", lambda *a, **k: calls.append(1) or original(*a, **k)
    )
    before = window.viewport.renders
    for degrees in range(-10, -100, -3):
        bend(state, degrees)
    assert calls == [], "nothing is computed before the frame is drawn"
    qtbot.waitUntil(lambda: window.viewport.renders > before, timeout=3000)
    qtbot.wait(30)
    assert len(calls) == window.viewport.renders - before <= 2


def test_d_and_a_toggle_the_maps(qtbot, make_window, models_dir, tmp_path):
    window = model1_window(make_window, models_dir, tmp_path)
    window.activateWindow()
    qtbot.waitUntil(lambda: QtWidgets.QApplication.activeWindow() is window, timeout=2000)
    state = window.state
    state.set_display_mode(DisplayMode.MESH)
    for key, mode in (
        (Qt.Key.Key_D, DisplayMode.DIFFERENCE),
        (Qt.Key.Key_A, DisplayMode.AREA_CHANGE),
        (Qt.Key.Key_A, DisplayMode.MESH),
        (Qt.Key.Key_D, DisplayMode.DIFFERENCE),
        (Qt.Key.Key_D, DisplayMode.MESH),
    ):
        qtbot.keyClick(window, key)
        assert state.display_mode is mode


# --- CoR's precompute -------------------------------------------------------------------------


def test_cancelling_the_cor_dialog_keeps_the_method(qtbot, make_window, models_dir, tmp_path):
    window = model1_window(make_window, models_dir, tmp_path)
    state = window.state
    window.skinning.choose_method("dqs")
    ticks, cancels = [], []
    timer = QtCore.QTimer()
    timer.timeout.connect(lambda: ticks.append(1))
    timer.start(10)

    def cancel():  # as the user does: the dialog's Cancel button, once it shows
        dialog = window.skinning.dialog
        assert dialog is not None, "the precompute is still running"
        assert dialog.isVisible()
        dialog.findChild(QtWidgets.QPushButton).click()
        cancels.append(dialog.value())

    QtCore.QTimer.singleShot(600, cancel)
    assert window.skinning.choose_method("cor") is False
    timer.stop()
    assert len(ticks) >= 5, "the event loop ran while CoR was being prepared"
    assert state.skinning_method == "dqs"
    assert window.findChild(QtWidgets.QComboBox, "skinningMethod").currentText() == "DQS"
    menu = group_actions(window.menu_actions, "skinning")
    assert [a.isChecked() for a in menu.values()] == [False, True, False]
    assert "cancelled" in window.statusBar().currentMessage()
    assert window.skinning.dialog is None
    np.testing.assert_array_equal(shown_points(window), state.rig.skin(state.pose, method="dqs"))
    # The same through the menu: its check goes back too.
    QtCore.QTimer.singleShot(600, cancel)
    menu["cor"].trigger()
    assert state.skinning_method == "dqs" and menu["dqs"].isChecked()
    # Cancelled as the reference, the reference stays.
    QtCore.QTimer.singleShot(600, cancel)
    assert window.skinning.choose_reference("cor") is False
    assert state.reference_method == "lbs"
    assert len(cancels) == 3


def test_cor_is_prepared_with_progress_then_shown(qtbot, make_window, models_dir, tmp_path):
    window = model1_window(make_window, models_dir, tmp_path)
    state, rig = window.state, window.state.rig
    bend(state)
    seen = []

    def watch():
        dialog = window.skinning.dialog
        if dialog is not None:
            seen.append((dialog.value(), dialog.maximum(), dialog.isVisible()))

    timer = QtCore.QTimer()
    timer.timeout.connect(watch)
    timer.start(50)
    assert window.skinning.choose_method("cor") is True
    timer.stop()
    assert state.skinning_method == "cor"
    assert any(maximum > 0 and visible for _, maximum, visible in seen), seen
    assert [v for v, _, _ in seen] == sorted(v for v, _, _ in seen), "progress only grows"
    np.testing.assert_array_equal(shown_points(window), rig.skin(state.pose, method="cor"))
    assert any((window.skinning.cache_dir).rglob("*")), "CoR's work is cached"


def test_a_failing_method_shows_why_and_keeps_the_method(
    qtbot, dialogs, monkeypatch, make_window, models_dir, tmp_path
):
    window = model1_window(make_window, models_dir, tmp_path)
    rig = window.state.rig

    def broken(method, **_):
        raise RuntimeError("out of memory")

    monkeypatch.setattr(rig, "deformer", broken)
    assert window.skinning.choose_method("dqs") is False
    assert window.state.skinning_method == "lbs"
    kind, title, text = dialogs.pop()
    assert kind == "critical" and title == "Cannot use DQS"
    assert "out of memory" in text and "Traceback" not in text


def test_opening_a_rig_prepares_the_method_in_use(qtbot, models_dir, make_window, tmp_path):
    window = model1_window(make_window, models_dir, tmp_path)
    window.skinning.choose_method("cor")
    assert window.open_rig(models_dir / "Model2")
    rig = window.state.rig
    assert rig.name == "Model2" and window.state.skinning_method == "cor"
    bend(window.state)
    np.testing.assert_array_equal(shown_points(window), rig.skin(window.state.pose, method="cor"))


def test_the_window_and_batch_share_one_cache_folder(qapp):
    assert cache_folder() == offscreen.cache_folder()
    # the folder Qt names for the application, as the window's own was
    qt_folder = QtCore.QStandardPaths.writableLocation(
        QtCore.QStandardPaths.StandardLocation.CacheLocation
    )
    assert offscreen.cache_folder() == Path(qt_folder)


# --- volume -------------------------------------------------------------------------------------


def test_the_status_bar_shows_the_volume_ratio(qtbot, make_window, models_dir, tmp_path):
    window = model1_window(make_window, models_dir, tmp_path)
    state, rig = window.state, window.state.rig
    label = window.volume_label
    bend(state)
    wait_drawn(qtbot, window)
    measures = SkinMeasures(rig.rest_points, rig.mesh.faces)
    ratio = measures.volume(rig.skin(state.pose)) / measures.volume(rig.rest_points)
    assert label.text() == f"volume {ratio:.3f}× bind (LBS)"
    assert ratio < 0.999, "bent, LBS loses volume"
    window.skinning.choose_method("dqs")
    wait_drawn(qtbot, window)
    ratio = measures.volume(rig.skin(state.pose, method="dqs")) / measures.volume(rig.rest_points)
    assert label.text() == f"volume {ratio:.3f}× bind (DQS)"


def test_an_open_skin_says_its_volume_is_undefined(qtbot, make_window, gltf_dir):
    window = make_window(gltf_dir / "RiggedSimple.gltf")
    window.viewport.render_now()
    assert window.volume_label.text().startswith("volume undefined: the skin is open:")
    assert "boundary edges" in window.volume_label.text()


def test_volume_text_names_the_method():
    from skeleton_core.deform.distortion import Closedness

    closed = Closedness(12, 0, 0, 0)
    assert volume_text(0.9312, closed, "cor") == "volume 0.931× bind (CoR)"
    assert volume_text(None, closed, "lbs") == "volume undefined: the skin encloses none at rest"
    assert volume_text(1.0, Closedness(5, 3, 0, 0), "lbs") == (
        "volume undefined: the skin is open: 3 boundary edges"
    )


# --- a look ----------------------------------------------------------------------------------


def test_the_window_shows_the_selector(qtbot, make_window, models_dir, shot):
    window = make_window(models_dir / "Model1", size=(900, 640))
    window.skinning.choose_method("dqs")
    bend(window.state)
    window.state.set_display_mode(DisplayMode.DIFFERENCE)
    window.viewport.render_now()
    qtbot.wait(50)
    path = shot("skinning-window.png")
    assert window.grab().save(str(path))
    box = window.findChild(QtWidgets.QComboBox, "skinningMethod")
    assert box.isVisible() and box.currentText() == "DQS"
    assert window.volume_label.isVisible() and "(DQS)" in window.volume_label.text()
