"""The playback model (no Qt): clips, time, sampling into the state, keys."""

from __future__ import annotations

import numpy as np
import pytest

from app.model.playback import FPS, USER_CLIP, USER_CLIP_MIN_LENGTH, Playback
from app.model.state import ViewerState
from skeleton_core import KeyedClip, Pose, load_animations, load_rig


@pytest.fixture(scope="module")
def figure(gltf_dir):
    path = gltf_dir / "RiggedFigure.gltf"
    rig = load_rig(path)
    return rig, load_animations(path, rig)


@pytest.fixture
def playback(figure):
    rig, clips = figure
    state = ViewerState()
    state.set_rig(rig)
    playback = Playback(state)
    playback._on_rig_changed()  # connected after set_rig: reset as the window's would be
    playback.set_file_clips(clips)
    return playback


def test_a_file_opens_on_its_own_clip_in_its_bind_pose(playback, figure):
    """The file's first clip is active at its start, so Play plays it; nothing is
    sampled until the time moves: the rig stays in its bind pose."""
    _, (clip,) = figure
    assert playback.active == 1 and playback.time == clip.start
    assert playback.names[0].startswith("My keys (0 keys)")
    assert playback.names[1:] == [clip.name for clip in figure[1]]
    assert (playback.start, playback.end) == (clip.start, clip.end)
    assert playback.state.base_pose is None and not np.any(playback.state.pose)
    playback.step(1)
    assert playback.state.base_pose == clip.sample(clip.start + 1 / FPS)


def test_a_rig_without_clips_starts_on_the_users_empty_clip(playback, figure):
    playback.set_file_clips([])
    assert playback.active == USER_CLIP
    assert playback.names == ["My keys (0 keys)"]
    assert (playback.start, playback.end) == (0.0, USER_CLIP_MIN_LENGTH)
    playback.set_time(1.0)  # no keys: the pose on screen stays
    assert playback.state.base_pose is None
    assert not np.any(playback.state.pose)
    playback.set_playing(True)
    assert not playback.playing, "a clip without keys does not play"


def test_time_samples_the_active_clip_into_the_state(playback, figure):
    rig, (clip,) = figure
    state = playback.state
    playback.set_active(1)
    assert playback.time == clip.start
    for time in (0.0, 0.41, clip.end, clip.end + 3.0):
        playback.set_time(time)
        expected = clip.sample(min(time, clip.end))
        assert state.base_pose == expected
        assert state.shown_pose() == expected  # the sampled quaternions exactly
        np.testing.assert_allclose(state.pose, expected.to_euler(rig.skeleton))
    assert playback.time == clip.end, "the time is clamped to the clip"
    assert playback.num_frames == int(clip.end * FPS) + 1


def test_editing_a_joint_while_paused_changes_the_pose_shown(playback, figure):
    rig, (clip,) = figure
    state = playback.state
    playback.set_active(1)
    playback.set_time(0.5)
    sampled = clip.sample(0.5)
    joint = 7
    angles = state.pose[joint] + [0.3, 0.0, 0.0]
    state.set_rotation(joint, angles)
    shown = state.shown_pose()
    assert isinstance(shown, Pose)
    np.testing.assert_array_equal(shown.translations, sampled.translations)
    np.testing.assert_array_equal(shown.scales, sampled.scales)
    others = np.arange(rig.num_joints) != joint
    np.testing.assert_array_equal(shown.rotations[others], sampled.rotations[others])
    np.testing.assert_allclose(shown.to_euler(rig.skeleton)[joint], angles, atol=1e-12)
    assert not np.allclose(shown.rotations[joint], sampled.rotations[joint])


def test_signals_fire_once_per_change_and_not_for_the_same_value(playback):
    seen = []
    playback.time_changed.connect(seen.append)
    playback.state.events.pose.connect(lambda: seen.append("pose"))
    playback.set_active(1)
    seen.clear()
    playback.set_time(0.25)
    assert seen == ["pose", 0.25]
    playback.set_time(0.25)
    assert seen == ["pose", 0.25]
    speeds = []
    playback.speed_changed.connect(speeds.append)
    playback.set_speed(2)
    playback.set_speed(2.0)
    assert speeds == [2.0]
    with pytest.raises(ValueError):
        playback.set_speed(3)
    with pytest.raises(IndexError):
        playback.set_active(5)


def test_advance_loops_or_stops_at_the_end(playback, figure):
    _rig, (clip,) = figure
    playback.set_active(1)
    playback.set_playing(True)
    playback.advance_to(clip.end + 0.5)
    assert playback.playing and playback.time == pytest.approx(0.5)
    playback.set_loop(False)
    playback.advance_to(clip.end + 0.5)
    assert not playback.playing and playback.time == clip.end
    playback.set_playing(True)  # at the end, not looping: starts over
    assert playback.playing and playback.time == clip.start


def test_frame_steps_go_by_30_fps_frames(playback):
    playback.set_active(1)
    playback.set_time(0.51)  # frame 15.3: on frame 15
    playback.step(1)
    assert playback.time == pytest.approx(16 / FPS)
    playback.step(-2)
    assert playback.time == pytest.approx(14 / FPS) and playback.frame == 14
    playback.set_time(0.0)
    playback.step(-1)
    assert playback.time == 0.0


def test_keys_play_as_their_linear_clip(playback, figure):
    rig = figure[0]
    state = playback.state
    rest = rig.skeleton.rest_pose()
    keys = playback.keys_with(0.0, Pose(rest.rotations))
    bent = np.zeros((rig.num_joints, 3))
    bent[7] = [0.0, 0.0, 1.0]
    keys = KeyedClip(keys.name, keys.times, keys.rotations).set_key(
        1.0, rig.skeleton.pose_from_euler(bent)
    )
    playback.set_keys(keys)
    assert playback.names[0] == "My keys (2 keys)"
    playback.set_active(USER_CLIP)
    playback.set_time(0.5)
    np.testing.assert_allclose(state.pose[7], [0.0, 0.0, 0.5], atol=1e-9)


def test_keys_carry_translations_all_or_none(playback, figure):
    rig = figure[0]
    playback.set_active(USER_CLIP)
    euler_key = playback.key_pose()  # the bind pose: Euler angles, no translations
    assert euler_key.translations is None
    keys = playback.keys_with(0.0, euler_key)
    playback.set_keys(keys)
    playback.set_active(1)
    playback.set_time(0.5)
    sampled = playback.key_pose()
    assert sampled.translations is not None and sampled.scales is None
    keys = playback.keys_with(0.5, sampled)
    assert keys.translations is not None
    np.testing.assert_array_equal(keys.translations[0], rig.skeleton.offsets)
    np.testing.assert_array_equal(keys.translations[1], sampled.translations)
    playback.set_keys(keys)
    again = playback.keys_with(1.0, euler_key)  # rest translations for a key without
    np.testing.assert_array_equal(again.translations[2], rig.skeleton.offsets)
