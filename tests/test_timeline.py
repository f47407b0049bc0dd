"""The Timeline dock in the window: scrubbing and playing drive the mesh, keys of your
own (set, delete, undo), clip files, and playback on the wall clock."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from PySide6 import QtCore, QtWidgets

from app.playback import FPS, USER_CLIP
from app.state import DisplayMode
from app.timeline import SLIDER_STEPS_PER_SECOND
from skeleton_core import KeyedClip, read_clip

Qt = QtCore.Qt
pytestmark = pytest.mark.usefixtures("dialogs")


def activate(qtbot, window) -> None:
    window.activateWindow()
    window.raise_()
    qtbot.waitUntil(lambda: QtWidgets.QApplication.activeWindow() is window, timeout=2000)


def figure_window(make_window, gltf_dir):
    window = make_window(gltf_dir / "RiggedFigure.gltf")
    assert "1 animation" in window.statusBar().currentMessage()
    return window


def choose_clip(window, index: int) -> None:
    selector = window.timeline.clip_selector
    selector.setCurrentIndex(index)
    selector.activated.emit(index)


def assert_mesh_shows(window, pose) -> None:
    rig = window.state.rig
    np.testing.assert_array_equal(window.viewport.mesh.points, rig.skin(pose))
    world = rig.skeleton.world_transforms(pose)
    np.testing.assert_allclose(window.viewport.joints.points, world[:, :3, 3], atol=1e-12)


def test_opening_a_gltf_rig_lists_its_animations(make_window, gltf_dir):
    window = figure_window(make_window, gltf_dir)
    selector = window.timeline.clip_selector
    assert [selector.itemText(i) for i in range(selector.count())] == [
        "My keys (0 keys)",
        "animation 0",
    ]
    assert selector.currentIndex() == 1, "the file's own clip, not My keys"
    assert window.state.base_pose is None, "a rig opens in its bind pose"
    assert window.timeline_dock.isVisible()
    assert window.dockWidgetArea(window.timeline_dock) == Qt.DockWidgetArea.BottomDockWidgetArea


@pytest.mark.parametrize(
    "mode", [DisplayMode.MESH, DisplayMode.WEIGHTS, DisplayMode.DOMINANT, DisplayMode.BOTH]
)
def test_scrubbing_drives_the_mesh_in_every_mode(make_window, gltf_dir, mode, shot):
    window = figure_window(make_window, gltf_dir)
    window.state.set_display_mode(mode)
    rig, (clip,) = window.state.rig, window.playback.file_clips
    choose_clip(window, 1)
    timeline = window.timeline
    assert timeline.slider.maximum() == round(clip.end * SLIDER_STEPS_PER_SECOND)
    for seconds in (0.0, 0.3, 0.75, clip.end):
        timeline.slider.setValue(round(seconds * SLIDER_STEPS_PER_SECOND))
        shown = round(seconds * SLIDER_STEPS_PER_SECOND) / SLIDER_STEPS_PER_SECOND
        assert window.playback.time == pytest.approx(shown)
        assert timeline.time_box.value() == pytest.approx(shown, abs=5e-4)
        assert_mesh_shows(window, clip.sample(window.playback.time))
        # The spin boxes show the sampled pose's angles about the rest pose.
        joint = window.state.selected_joint
        boxes = [window.rotation_editor.spin_boxes[a].value() for a in range(3)]
        euler = np.degrees(clip.sample(window.playback.time).to_euler(rig.skeleton)[joint])
        np.testing.assert_allclose(boxes, (euler + 180) % 360 - 180, atol=0.006)
    if mode is DisplayMode.WEIGHTS:
        weights = window.viewport.mesh.point_data["weight"]
        np.testing.assert_array_equal(weights, rig.weight_column(window.state.selected_joint))
        assert window.viewport.mesh.point_data.active_scalars_name == "weight"
    if mode is DisplayMode.DOMINANT:
        assert window.viewport.mesh.point_data.active_scalars_name == "dominant"
    timeline.time_box.setValue(0.5)
    assert_mesh_shows(window, clip.sample(0.5))
    assert timeline.frame_label.text() == f"frame 15 / {int(clip.end * FPS)}"
    window.viewport.render_now()
    assert window.grab().save(str(shot(f"timeline_{mode.value}.png")))


def test_editing_a_joint_while_paused_changes_the_pose_shown(make_window, gltf_dir):
    window = figure_window(make_window, gltf_dir)
    choose_clip(window, 1)
    window.playback.set_time(0.5)
    before = np.array(window.viewport.mesh.points)
    window.select_joint(7)
    box = window.rotation_editor.spin_boxes[2]
    box.setValue(box.value() + 40.0)
    shown = window.state.shown_pose()
    assert_mesh_shows(window, shown)
    assert not np.array_equal(window.viewport.mesh.points, before)
    window.undo_stack.undo()
    np.testing.assert_allclose(window.viewport.mesh.points, before, atol=1e-5)


def test_set_key_delete_key_and_undo_by_shortcut(qtbot, make_window, sample_base):
    window = make_window(sample_base)
    activate(qtbot, window)
    playback, slider = window.playback, window.timeline.slider
    qtbot.keyClick(window, Qt.Key.Key_K)
    assert list(playback.keys.times) == [0.0]
    window.timeline.time_box.setValue(1.0)
    window.select_joint(2)
    window.rotation_editor.spin_boxes[0].setValue(45.0)
    window.commands.end_gesture()
    qtbot.keyClick(window, Qt.Key.Key_K)
    assert list(playback.keys.times) == [0.0, 1.0]
    assert slider.key_values == [0, 1000]
    assert window.timeline.clip_selector.itemText(0) == "My keys (2 keys)"
    # The keys play: halfway, half the angle.
    playback.set_time(0.5)
    np.testing.assert_allclose(np.degrees(window.state.pose[2]), [22.5, 0, 0], atol=1e-9)
    assert_mesh_shows(window, window.state.shown_pose())
    playback.set_time(1.0)
    qtbot.keyClick(window, Qt.Key.Key_K, Qt.KeyboardModifier.ShiftModifier)
    assert list(playback.keys.times) == [0.0]
    assert slider.key_values == [0]
    assert window.undo_stack.undoText() == "Delete key at 1.000 s"
    qtbot.keyClick(window, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert list(playback.keys.times) == [0.0, 1.0]
    qtbot.keyClick(window, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert list(playback.keys.times) == [0.0]
    window.undo_stack.redo()
    assert list(playback.keys.times) == [0.0, 1.0]
    playback.set_time(0.3)
    qtbot.keyClick(window, Qt.Key.Key_K, Qt.KeyboardModifier.ShiftModifier)  # none there
    assert list(playback.keys.times) == [0.0, 1.0]
    assert "No key at 0.300 s" in window.statusBar().currentMessage()


def test_space_plays_and_comma_and_period_step(qtbot, make_window, gltf_dir):
    window = figure_window(make_window, gltf_dir)
    activate(qtbot, window)
    choose_clip(window, 1)
    playback = window.playback
    qtbot.keyClick(window, Qt.Key.Key_Period)
    qtbot.keyClick(window, Qt.Key.Key_Period)
    assert playback.time == pytest.approx(2 / FPS)
    qtbot.keyClick(window, Qt.Key.Key_Comma)
    assert playback.time == pytest.approx(1 / FPS)
    qtbot.keyClick(window, Qt.Key.Key_Space)
    assert playback.playing
    qtbot.waitUntil(lambda: playback.time > 0.2, timeout=3000)
    qtbot.waitUntil(lambda: window.timeline.fps_label.text().endswith("fps"), timeout=3000)
    window.joint_tree.setFocus()  # Space is the window's, wherever the focus is
    qtbot.keyClick(window.joint_tree, Qt.Key.Key_Space)
    assert not playback.playing
    stopped = playback.time
    qtbot.wait(50)
    assert playback.time == stopped
    assert_mesh_shows(window, playback.clip().sample(stopped))
    assert window.timeline.fps_label.text() == ""


def test_speed_and_loop_controls(make_window, gltf_dir):
    window = figure_window(make_window, gltf_dir)
    timeline = window.timeline
    assert [timeline.speed_box.itemData(i) for i in range(timeline.speed_box.count())] == [
        0.25,
        0.5,
        1.0,
        2.0,
        4.0,
    ]
    timeline.speed_box.setCurrentIndex(4)
    assert window.playback.speed == 4.0
    timeline.loop_box.setChecked(False)
    assert not window.playback.loop
    window.playback.set_loop(True)
    assert timeline.loop_box.isChecked()


def slow_renders(monkeypatch, window, seconds: float) -> None:
    """Every frame of the window's plotter takes ``seconds`` longer to draw. Patched on
    the class, not the instance: an instance attribute would keep the plotter alive."""
    cls = type(window.viewport.plotter)
    render = cls.render

    def slow_render(self, *args, **kwargs):
        time.sleep(seconds)
        return render(self, *args, **kwargs)

    monkeypatch.setattr(cls, "render", slow_render)


def test_playback_follows_the_wall_clock_and_drops_frames(
    qtbot, make_window, monkeypatch, sample_base
):
    window = make_window(sample_base)
    rig = window.state.rig
    bent = np.zeros((rig.num_joints, 3))
    bent[2] = [1.0, 0.0, 0.0]
    keys = KeyedClip.empty("one second", rig.num_joints)
    keys = keys.set_key(0.0, rig.skeleton.rest_pose()).set_key(
        1.0, rig.skeleton.pose_from_euler(bent)
    )
    window.playback.set_keys(keys)
    window.playback.set_loop(False)
    window.playback.set_time(0.0)
    window.viewport.render_now()
    slow_renders(monkeypatch, window, 0.1)
    drawn = window.viewport.renders
    began = time.perf_counter()
    window.playback.set_playing(True)
    qtbot.waitUntil(lambda: not window.playback.playing, timeout=5000)
    took = time.perf_counter() - began
    frames = window.viewport.renders - drawn
    assert took < 1.3, f"a 1 s clip took {took:.2f} s at 100 ms a frame"
    assert took >= 0.95
    assert 2 <= frames < 20, f"{frames} frames drawn"
    assert window.playback.time == 1.0
    np.testing.assert_allclose(window.state.pose[2], [1.0, 0.0, 0.0], atol=1e-9)
    qtbot.wait(150)
    assert_mesh_shows(window, window.state.shown_pose())


def test_clip_files_round_trip(make_window, sample_base, tmp_path):
    window = make_window(sample_base)
    playback, clips = window.playback, window.clips
    window.select_joint(2)
    window.rotation_editor.spin_boxes[1].setValue(30.0)
    clips.set_key()
    playback.set_time(0.75)
    window.rotation_editor.spin_boxes[1].setValue(-10.0)
    clips.set_key()
    saved = playback.keys
    path = tmp_path / "wave.json"
    assert clips.write_clip_file(path)
    assert json.loads(path.read_text())["format"] == "rigscope-clip"
    assert read_clip(path, window.state.rig.skeleton) == saved
    clips.delete_key()
    assert len(playback.keys) == 1
    assert clips.open_clip(path)
    assert playback.keys == saved and playback.active == USER_CLIP
    assert window.undo_stack.undoText() == "Load wave.json"
    window.undo_stack.undo()
    assert len(playback.keys) == 1


def test_a_bad_clip_file_is_refused_and_the_clip_stays(make_window, sample_base, tmp_path, dialogs):
    window = make_window(sample_base)
    window.clips.set_key()
    keys = window.playback.keys
    for name, text in (
        ("broken.json", "{not json"),
        ("wrong.json", json.dumps({"format": "rigscope-clip", "times": [0], "rotations": [1]})),
    ):
        path = tmp_path / name
        path.write_text(text)
        assert not window.clips.open_clip(path)
        assert [(kind, title) for kind, title, _ in dialogs] == [("critical", "Cannot open clip")]
        assert name in dialogs.pop()[2]
        assert window.playback.keys is keys
    assert window.undo_stack.undoText().startswith("Set key")


def test_a_bad_animation_does_not_stop_the_rig_opening(make_window, gltf_dir, tmp_path):
    document = json.loads((gltf_dir / "RiggedFigure.gltf").read_text())
    document["animations"][0]["samplers"][0]["input"] = 999
    path = tmp_path / "BadAnimation.gltf"
    path.write_text(json.dumps(document))
    window = make_window(path)
    assert window.state.rig is not None and window.state.rig.num_joints == 21
    message = window.statusBar().currentMessage()
    assert "Opened BadAnimation" in message and "animations not read" in message
    assert "animations[0]" in message
    assert window.timeline.clip_selector.count() == 1


def test_a_6837_rig_has_only_its_keys(make_window, models_dir):
    window = make_window(models_dir / "Model1")
    selector = window.timeline.clip_selector
    assert selector.count() == 1
    assert not window.timeline.play_button.isEnabled()
    window.clips.set_key()
    assert window.timeline.play_button.isEnabled()
    assert window.playback.keys.translations is None


def test_closing_the_window_while_playing_stops_the_clock(qtbot, make_window, gltf_dir):
    window = figure_window(make_window, gltf_dir)
    choose_clip(window, 1)
    window.playback.set_playing(True)
    qtbot.wait(50)
    window.close()
    assert not window.playback.playing
    qtbot.wait(50)


@pytest.mark.parametrize("mode", [DisplayMode.MESH, DisplayMode.DIFFERENCE])
def test_a_clip_s_morph_weights_move_the_skin_on_screen(make_window, tmp_path, mode):
    from test_gltf_animation import morph_file

    path, _, _ = morph_file(tmp_path, "CUBICSPLINE")
    window = make_window(path)
    window.state.set_display_mode(mode)
    rig, playback = window.state.rig, window.playback
    playback.set_active(1)
    clip = playback.clip()
    for t in (0.3, 1.2, 0.3):
        playback.set_time(t)
        window.viewport.render_now()
        weights = clip.sample_morph_weights(t)
        expected = rig.skin(clip.sample(t), morph_weights=weights)
        np.testing.assert_array_equal(window.viewport.mesh.points, expected)
        assert not np.array_equal(expected, rig.skin(clip.sample(t)))  # the morph shows
    if mode is DisplayMode.DIFFERENCE:  # LBS against LBS, both from the morphed shape
        np.testing.assert_array_equal(window.viewport.mesh.point_data["difference"], 0.0)
    playback.set_active(0)  # My keys: no morph weights; the rig's defaults come back
    window.state.set_base_pose(None)
    window.state.set_pose(np.zeros((rig.num_joints, 3)))
    window.viewport.render_now()
    np.testing.assert_array_equal(window.viewport.mesh.points, rig.skin(rig.skeleton.rest_pose()))
