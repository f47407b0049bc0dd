"""The Timeline dock in the window: scrubbing and playing drive the mesh, keys of your
own (set, delete, undo), clip files, and playback on a clock of the test's own."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from PySide6 import QtCore, QtWidgets

from app.model.playback import FPS, USER_CLIP, Playback
from app.model.state import DisplayMode, ViewerState
from app.widgets.timeline import PENDING_FRAME_MS, SLIDER_STEPS_PER_SECOND, TICK_MS, PlaybackClock
from skeleton_core import KeyedClip, load_rig, read_clip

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
    window.pose_editing.end_gesture()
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


class FakeWall:
    """A clock for playback that moves only when the test says: ``advance(seconds)``;
    with ``per_read``, also that much each time it is read (time passing between looks)."""

    def __init__(self, per_read: float = 0.0) -> None:
        self.seconds = 100.0
        self.per_read = per_read

    def __call__(self) -> float:
        seconds = self.seconds
        self.seconds += self.per_read
        return seconds

    def advance(self, seconds: float) -> None:
        self.seconds += seconds


def one_second_keys(rig) -> KeyedClip:
    """The rest pose at 0 s, joint 2 bent 1 rad about x at 1 s."""
    bent = np.zeros((rig.num_joints, 3))
    bent[2] = [1.0, 0.0, 0.0]
    keys = KeyedClip.empty("one second", rig.num_joints)
    return keys.set_key(0.0, rig.skeleton.rest_pose()).set_key(
        1.0, rig.skeleton.pose_from_euler(bent)
    )


def play_by(playback, wall: FakeWall, latency: float, cost: float, until: float) -> dict:
    """Play ``playback`` as the event loop would, on ``wall`` alone: the clock ticks every
    TICK_MS; a new sample is drawn ``latency`` s later and drawing takes ``cost`` s
    (no tick meanwhile), then the clock looks at once (``frame_drawn``). Stops when
    playback stops or after ``until`` s. Returns the samples taken, as (wall seconds,
    clip time, frames drawn before it), the frames drawn, and the clock."""
    record = {"samples": [], "drawn": 0, "due": None}
    clock = PlaybackClock(playback, lambda: record["drawn"], now=wall)

    def sampled() -> None:
        record["samples"].append((wall.seconds, playback.time, record["drawn"]))
        record["due"] = wall.seconds + latency

    playback.state.events.pose.connect(sampled)
    began = wall.seconds
    playback.set_playing(True)
    try:
        while playback.playing and wall.seconds - began < until:
            if record["due"] is not None and wall.seconds >= record["due"]:
                wall.advance(cost)
                record["drawn"] += 1
                record["due"] = None
            else:
                wall.advance(TICK_MS / 1000)
            clock.tick()
    finally:
        playback.set_playing(False)
        playback.state.events.pose.disconnect(sampled)
    record.update(began=began, clock=clock)
    return record


@pytest.fixture
def sample_playback(qapp, sample_base):
    state = ViewerState()
    playback = Playback(state)
    state.set_rig(load_rig(sample_base))
    playback.set_keys(one_second_keys(state.rig))
    playback.set_loop(False)
    return playback


@pytest.mark.parametrize(
    "latency, cost, speed",
    [(0.0, 0.1, 1.0), (0.06, 0.04, 1.0), (0.03, 0.07, 2.0), (0.0, 0.001, 0.5)],
    ids=["100 ms draws", "60 ms wait 40 ms draw", "twice as fast", "fast draws, half speed"],
)
def test_playback_follows_its_clock_and_drops_frames(sample_playback, latency, cost, speed):
    playback = sample_playback
    playback.set_speed(speed)
    wall = FakeWall()
    record = play_by(playback, wall, latency, cost, until=10.0)
    samples, began = record["samples"], record["began"]
    frame = latency + cost  # wall seconds from one sample to the next when none waits
    assert playback.time == playback.end == 1.0 and not playback.playing
    np.testing.assert_allclose(playback.state.pose[2], [1.0, 0.0, 0.0], atol=1e-9)
    # Each sample is the clip where the clock says, and the clip ends on time by it.
    for seconds, clip_time, _ in samples:
        assert clip_time == pytest.approx(min((seconds - began) * speed, 1.0), abs=1e-9)
    ended = samples[-1][0] - began
    assert 1.0 / speed <= ended < 1.0 / speed + frame + 2 * TICK_MS / 1000 + 1e-9
    assert samples[-2][1] < 1.0, "the clip stops at its first sample past the end"
    # No sample while the last one waits to be drawn: each comes after a frame more.
    drawn = [d for _, _, d in samples]
    assert drawn == list(range(len(samples)))
    assert record["drawn"] == len(samples) - 1  # the last is drawn after playing stops
    # Slower than FPS, frames are dropped: a sample a frame's time apart, never queued.
    steps = np.diff([t for _, t, _ in samples[:-1]])
    assert np.all(steps >= frame * speed - 1e-9)
    assert np.all(steps < (frame + 2 * TICK_MS / 1000) * speed + 1e-9)
    expected = math.ceil(1.0 / speed / frame)  # samples until the clock passes the end
    assert expected - 1 <= len(samples) <= expected + 1
    if frame * speed > 1 / FPS:
        assert len(samples) < playback.num_frames, "frames were dropped"
    if latency > 0:
        assert record["clock"].ticks > 2 * len(samples), "the clock looked while frames waited"


def test_a_frame_never_drawn_is_sampled_again_after_a_while(sample_playback):
    """A window that draws nothing (hidden) still plays, by the clock: one sample every
    PENDING_FRAME_MS, not one every tick."""
    playback = sample_playback
    wall = FakeWall()
    record = play_by(playback, wall, latency=float("inf"), cost=0.0, until=10.0)
    samples = record["samples"]
    assert not playback.playing and playback.time == 1.0
    assert record["drawn"] == 0
    gaps = np.diff([seconds for seconds, _, _ in samples])
    pending = PENDING_FRAME_MS / 1000
    assert np.all(gaps >= pending - 1e-9) and np.all(gaps < pending + 2 * TICK_MS / 1000)
    assert len(samples) == pytest.approx(1.0 / pending, abs=1)


def test_a_looping_clip_wraps_around_on_its_clock(sample_playback):
    playback = sample_playback
    playback.set_loop(True)
    wall = FakeWall()
    record = play_by(playback, wall, latency=0.0, cost=0.07, until=3.5)
    samples, began = record["samples"], record["began"]
    times = [t for _, t, _ in samples]
    for seconds, clip_time, _ in samples:
        assert clip_time == pytest.approx((seconds - began) % 1.0, abs=1e-9)
    assert sum(np.diff(times) < 0) == 3, "three times round"
    assert len(samples) == pytest.approx(3.5 / 0.07, abs=2)


def test_playback_in_the_window_follows_its_clock_and_drops_frames(
    qtbot, make_window, monkeypatch, sample_base
):
    """The window's own clock, timer and viewport, on a fake wall where every frame
    takes 100 ms to draw and each look at the clock 1 ms."""
    window = make_window(sample_base)
    rig, playback, viewport = window.state.rig, window.playback, window.viewport
    playback.set_keys(one_second_keys(rig))
    playback.set_loop(False)
    playback.set_time(0.0)
    viewport.render_now()
    wall = FakeWall(per_read=0.001)
    window.clock.now = wall
    cls = type(viewport.plotter)  # patched on the class: an instance attribute would
    render = cls.render  # keep the plotter alive

    def slow_render(self, *args, **kwargs):
        wall.advance(0.1)
        return render(self, *args, **kwargs)

    monkeypatch.setattr(cls, "render", slow_render)
    samples = []
    playback.time_changed.connect(lambda t: samples.append((wall.seconds, t, viewport.renders)))
    drawn, began = viewport.renders, wall.seconds
    playback.set_playing(True)
    qtbot.waitUntil(lambda: not playback.playing, timeout=20000)
    frames = viewport.renders - drawn
    ended = samples[-1][0] - began
    assert 1.0 <= ended < 1.0 + 0.1 + 0.05, f"the 1 s clip ended at {ended:.3f} s"
    assert 8 <= frames <= 12, f"{frames} frames drawn at 100 ms a frame"
    renders = [r for _, _, r in samples]
    assert renders == sorted(set(renders)), "a sample was taken while one waited"
    steps = np.diff([t for _, t, _ in samples[:-1]])  # the last is the end, clamped
    assert np.all(steps >= 0.1 - 1e-9), "frames were queued"
    assert playback.time == 1.0
    np.testing.assert_allclose(window.state.pose[2], [1.0, 0.0, 0.0], atol=1e-9)
    qtbot.waitUntil(lambda: viewport.renders > renders[-1], timeout=5000)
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
    from gltf_reference import morph_file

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


def test_an_fbx_files_stack_is_a_clip_to_scrub(make_window):
    from fbx_reference import DATA

    window = make_window(DATA / "chain.fbx")
    assert "1 animation" in window.statusBar().currentMessage()
    (clip,) = window.playback.file_clips
    assert clip.name == "Scene"
    choose_clip(window, 1)
    timeline = window.timeline
    assert timeline.slider.maximum() == round(clip.end * SLIDER_STEPS_PER_SECOND)
    timeline.slider.setValue(round(0.3 * SLIDER_STEPS_PER_SECOND))
    assert_mesh_shows(window, clip.sample(window.playback.time))


@pytest.mark.parametrize("clip_file", ["mixamo_clip.fbx", "walk.usda"])
def test_a_clip_without_skin_from_fbx_or_usd_joins_an_fbx_rigs_clips(
    make_window, tmp_path, clip_file
):
    """Open Clip… on Blender's FBX armature without a mesh, or a USD Skeleton and
    SkelAnimation without a SkelRoot: retargeted by name onto the mixamo character."""
    from fbx_reference import DATA
    from usd_reference import write_walk

    from skeleton_core.animation import retarget
    from skeleton_core.io import load_skeleton_and_clips

    window = make_window(DATA / "mixamo.fbx")
    path = DATA / clip_file if clip_file.endswith(".fbx") else tmp_path / clip_file
    if path.suffix == ".usda":
        write_walk(path)
    assert window.clips.open_clip(path)
    playback = window.playback
    name = "Scene" if path.suffix == ".fbx" else "Anim"
    assert playback.names[1:] == ["Scene", f"{name} ({clip_file})"] and playback.active == 2
    unmatched = "mixamorig:Tail" if path.suffix == ".fbx" else "Tail"
    message = window.statusBar().currentMessage()
    assert (
        f"Opened {clip_file}: 1 clips; matched 3 of 3 joints; unmatched in the clip: {unmatched}"
        in message
    )
    source, (original,) = load_skeleton_and_clips(path)
    expected, _ = retarget(original, source, window.state.rig.skeleton)
    for t in (playback.start, 0.3):
        playback.set_time(t)
        assert_mesh_shows(window, expected.sample(t))


def test_a_clip_from_another_file_joins_the_rigs_clips(make_window, tmp_path):
    """Open Clip… on a glTF animation without skin: retargeted by joint name, it becomes
    the active clip, shown at its start; the status line carries the match report."""
    from skeleton_core.animation import retarget
    from skeleton_core.io import load_skeleton_and_clips
    from tests.retarget_fixtures import animation_only, character

    window = make_window(character(tmp_path / "character.glb"))
    walk = animation_only(tmp_path / "walk.gltf")
    keys = window.playback.keys
    assert window.clips.open_clip(walk)
    playback = window.playback
    assert playback.names[1:] == ["walk (walk.gltf)"] and playback.active == 1
    assert playback.keys is keys
    message = window.statusBar().currentMessage()
    assert "matched 3 of 4 joints; unmatched in the clip: mixamorig:Tail" in message
    source, (original,) = load_skeleton_and_clips(walk)
    expected, _ = retarget(original, source, window.state.rig.skeleton)
    assert_mesh_shows(window, expected.sample(playback.start))
    playback.set_time(0.5)
    assert_mesh_shows(window, expected.sample(0.5))
