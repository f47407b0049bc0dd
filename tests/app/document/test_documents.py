"""Poses as documents: saving, the unsaved-changes prompt, and crash recovery."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from PySide6 import QtWidgets

from skeleton_core import load_rig, read_clip, read_pose, write_pose

Button = QtWidgets.QMessageBox.StandardButton


def _spin(window, axis: str) -> QtWidgets.QDoubleSpinBox:
    return window.findChild(QtWidgets.QDoubleSpinBox, f"rotation{axis}")


@pytest.fixture
def answer(monkeypatch):
    """Patch the Save/Discard/Cancel (and restore) questions; records what was asked."""
    asked = []

    def set_answer(button):
        def question(parent, title, text, *args, **kwargs):
            asked.append(title)
            return button

        monkeypatch.setattr(QtWidgets.QMessageBox, "question", question)
        return asked

    return set_answer


def test_title_marks_unsaved_edits_and_saving_clears_it(make_window, models_dir, tmp_path):
    window = make_window(models_dir / "Model1")
    assert window.windowTitle().startswith("Model1") and "*" not in window.windowTitle()
    window.select_joint(13)
    _spin(window, "X").setValue(30)
    assert "*" in window.windowTitle()
    path = tmp_path / "arm.json"
    assert window.write_pose_file(path)
    assert "*" not in window.windowTitle() and "arm.json" in window.windowTitle()
    np.testing.assert_allclose(read_pose(path, window.state.rig.skeleton)[13], [30, 0, 0])
    window.undo_stack.undo()
    assert "*" in window.windowTitle()


def test_save_pose_writes_to_the_opened_pose_file(make_window, models_dir, tmp_path):
    window = make_window(models_dir / "Model1")
    path = tmp_path / "p.json"
    write_pose(path, window.state.rig.skeleton, np.zeros((18, 3)))
    assert window.open_pose(path)
    window.select_joint(6)
    _spin(window, "X").setValue(-45)
    assert window.save_pose()
    np.testing.assert_allclose(read_pose(path, window.state.rig.skeleton)[6], [-45, 0, 0])


def test_close_with_unsaved_edits_cancel_keeps_the_window(make_window, models_dir, answer):
    window = make_window(models_dir / "Model1")
    window.ask_before_discarding = True
    window.select_joint(13)
    _spin(window, "Z").setValue(15)
    asked = answer(Button.Cancel)
    window.close()
    assert asked == ["Unsaved pose"]
    assert window.isVisible()
    assert window.state.pose[13, 2] == np.radians(15)


def test_close_with_unsaved_edits_discard_closes(make_window, models_dir, answer):
    window = make_window(models_dir / "Model1")
    window.ask_before_discarding = True
    window.select_joint(13)
    _spin(window, "Z").setValue(15)
    asked = answer(Button.Discard)
    window.close()
    assert asked == ["Unsaved pose"] and not window.isVisible()


def test_close_with_unsaved_edits_save_writes_the_pose(make_window, models_dir, answer, tmp_path):
    window = make_window(models_dir / "Model1")
    window.ask_before_discarding = True
    path = tmp_path / "p.json"
    write_pose(path, window.state.rig.skeleton, np.zeros((18, 3)))
    window.open_pose(path)
    window.select_joint(13)
    _spin(window, "Z").setValue(15)
    answer(Button.Save)
    window.close()
    assert not window.isVisible()
    np.testing.assert_allclose(read_pose(path, window.state.rig.skeleton)[13], [0, 0, 15])


def test_no_prompt_without_edits(make_window, models_dir, answer):
    window = make_window(models_dir / "Model1")
    window.ask_before_discarding = True
    asked = answer(Button.Cancel)
    assert window.open_rig(models_dir / "Model2")
    assert asked == []


def test_opening_another_model_asks_first_and_cancel_keeps_everything(
    make_window, models_dir, answer
):
    window = make_window(models_dir / "Model1")
    window.ask_before_discarding = True
    rig = window.state.rig
    window.select_joint(13)
    _spin(window, "Z").setValue(15)
    asked = answer(Button.Cancel)
    assert not window.open_rig(models_dir / "Model2")
    assert asked == ["Unsaved pose"]
    assert window.state.rig is rig and window.state.pose[13, 2] == np.radians(15)


def test_recovery_file_follows_edits_and_a_clean_save_removes_it(
    make_window, models_dir, tmp_path, qtbot
):
    window = make_window(models_dir / "Model1")
    window.select_joint(13)
    _spin(window, "X").setValue(20)
    recovery = window.recovery
    path = recovery.path_for(window.rig_path)
    # Debounced: nothing is written at once...
    recovery.wait()
    assert not path.exists()
    # ...but within the 2 s interval it is.
    qtbot.waitUntil(lambda: (recovery.wait(), path.exists())[1], timeout=5000)
    np.testing.assert_allclose(read_pose(path, window.state.rig.skeleton)[13], [20, 0, 0])
    assert window.write_pose_file(tmp_path / "saved.json")
    recovery.wait()
    assert not path.exists()


def test_recovery_files_name_a_gltf_file_by_its_whole_path_and_skin(tmp_path):
    from app.document.recovery import Recovery

    recovery = Recovery(tmp_path / "recovery")
    base = tmp_path / "Figure"
    try:
        six_837 = {recovery.path_for(f"{base}{suffix}") for suffix in ("", ".skel", ".obj")}
        assert len(six_837) == 1, "a 6.837 rig is one document whichever file names it"
        gltf, glb = recovery.path_for(f"{base}.gltf"), recovery.path_for(f"{base}.glb")
        skin_0, skin_1 = (recovery.path_for(f"{base}.gltf", skin) for skin in (0, 1))
        assert len({*six_837, gltf, glb, skin_0, skin_1}) == 5
        assert gltf.name.startswith("Figure-") and gltf.parent == tmp_path / "recovery"
    finally:
        recovery.close()


def _leave_recovery_file(window, rig_path, skin=None, joint=1) -> np.ndarray:
    """What a crash leaves: the recovery file of ``rig_path`` (and ``skin``) in the
    window's recovery folder. Returns the pose written, in degrees."""
    from skeleton_core import load_rig

    skeleton = load_rig(rig_path, skin=skin).skeleton
    degrees = np.zeros((skeleton.num_joints, 3))
    degrees[joint] = [0.0, 15.0, -40.0]
    path = window.recovery.path_for(rig_path, skin)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_pose(path, skeleton, degrees)
    return degrees


def test_a_gltf_rig_offers_its_recovered_pose(make_window, gltf_dir, answer):
    window = make_window()
    figure = gltf_dir / "RiggedFigure.gltf"
    degrees = _leave_recovery_file(window, figure, joint=7)
    asked = answer(Button.Yes)
    assert window.open_rig(figure)
    assert asked == ["Restore pose?"]
    np.testing.assert_allclose(window.state.pose_degrees(), degrees, atol=1e-9)
    assert "*" in window.windowTitle()


def test_each_skin_of_a_file_has_its_own_recovery(make_window, tmp_path, answer):
    from handmade_rigs import write_two_skin_gltf

    window = make_window()
    twins = write_two_skin_gltf(tmp_path / "Twins.gltf")
    degrees = _leave_recovery_file(window, twins, skin=1)
    asked = answer(Button.Yes)
    assert window.open_rig(twins, skin=0)
    assert asked == [] and not window.state.pose.any()
    assert window.open_rig(twins, skin=1)
    assert asked == ["Restore pose?"]
    np.testing.assert_allclose(window.state.pose_degrees(), degrees, atol=1e-9)


CHILD = textwrap.dedent(
    """
    import json, sys
    from PySide6 import QtCore, QtWidgets
    app = QtWidgets.QApplication([])
    from app.window.main_window import MainWindow
    restore = sys.argv[2] == "restore"
    if restore:
        QtWidgets.QMessageBox.question = staticmethod(
            lambda *a, **k: QtWidgets.QMessageBox.StandardButton.Yes)
    window = MainWindow(open_sample=False)
    window.resize(400, 300)
    window.show()
    assert window.open_rig(sys.argv[1])
    if restore:
        print(json.dumps(window.state.pose_degrees().tolist()), flush=True)
        sys.exit(0)
    window.select_joint(5)
    for name, value in (("X", 33.0), ("Z", -12.5)):
        window.findChild(QtWidgets.QDoubleSpinBox, "rotation" + name).setValue(value)
    print("edited", flush=True)
    app.exec()  # until killed
    """
)


def test_pose_survives_sigkill(models_dir, tmp_path):
    env = dict(
        os.environ, XDG_DATA_HOME=str(tmp_path / "data"), XDG_CONFIG_HOME=str(tmp_path / "config")
    )
    model = str(models_dir / "Model1")
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, model, "edit"],
        env=env,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout.readline().strip() == "edited"
        recovery_dir = tmp_path / "data" / "Rigscope" / "Rigscope" / "recovery"
        for _ in range(150):  # wait up to 15 s for the child's first recovery file
            if list(recovery_dir.glob("*.json")):
                break
            time.sleep(0.1)
        time.sleep(0.2)  # let an in-flight atomic rename finish
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=10)
    assert child.returncode == -signal.SIGKILL
    assert list(recovery_dir.glob("*.json")), "no recovery file was written"

    restored = subprocess.run(
        [sys.executable, "-c", CHILD, model, "restore"],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert restored.returncode == 0, restored.stderr
    pose = np.array(json.loads(restored.stdout.strip().splitlines()[-1]))
    expected = np.zeros((18, 3))
    expected[5] = [33.0, 0.0, -12.5]
    np.testing.assert_allclose(pose, expected, atol=1e-9)


def test_corrupt_preferences_fall_back_to_defaults(make_window, models_dir, tmp_path):
    from PySide6 import QtCore

    from app.model.state import DisplayMode
    from app.window.preferences import Preferences

    path = tmp_path / "corrupt.conf"
    path.write_bytes(
        b"\\x00\\xff[General]\\nrecent_models=@Invalid(\\x01)\\ndisplay_mode=12\\n" * 5
    )
    preferences = Preferences(QtCore.QSettings(str(path), QtCore.QSettings.Format.IniFormat))
    assert preferences.display_mode(DisplayMode.MESH) is DisplayMode.MESH
    assert preferences.colormap("viridis") == "viridis"
    assert isinstance(preferences.recent_models(), list)
    preferences.add_recent_model("/a/b")  # still writable
    assert preferences.recent_models()[0] == "/a/b"


@pytest.mark.parametrize(
    "text", ["not json", '{"rotations_deg": [[0, 0, 0]]}', '{"rotations_deg": [[NaN, 0, 0]]}']
)
def test_a_bad_pose_file_leaves_the_pose_untouched(
    make_window, models_dir, tmp_path, dialogs, text
):
    window = make_window(models_dir / "Model1")
    window.select_joint(13)
    _spin(window, "X").setValue(12)
    before, steps = window.state.pose.copy(), window.undo_stack.count()
    path = tmp_path / "bad.json"
    path.write_text(text)
    assert not window.open_pose(path)
    assert [kind for kind, _, message in dialogs] == ["critical"]
    assert str(path) in dialogs[0][2]
    dialogs.clear()
    np.testing.assert_array_equal(window.state.pose, before)
    assert window.undo_stack.count() == steps
    np.testing.assert_array_equal(window.viewport.mesh.points, window.state.rig.skin(before))


# --- the keys: a second part of the document ----------------------------------------


def _key_at(window, time: float, joint: int = 13, degrees: float = 25.0) -> None:
    """Key joint ``joint`` bent by ``degrees`` about X at ``time`` into My keys."""
    window.playback.set_time(time)
    window.select_joint(joint)
    _spin(window, "X").setValue(degrees)
    window.clips.set_key()


def test_saving_the_pose_leaves_unsaved_keys_unsaved(make_window, models_dir, tmp_path, answer):
    window = make_window(models_dir / "Model1")
    window.ask_before_discarding = True
    _key_at(window, 0.5)
    assert window.write_pose_file(tmp_path / "pose.json")
    assert "*" in window.windowTitle()
    assert [part.name for part in window.document.modified_parts()] == ["keys"]
    asked = answer(Button.Cancel)
    assert not window.open_rig(models_dir / "Model2")
    assert asked == ["Unsaved changes"]
    # Save Clip asks for a file the first time, then writes there.
    clip = tmp_path / "keys.json"
    assert window.clips.write_clip_file(clip)
    assert "*" not in window.windowTitle() and not window.document.modified_parts()
    _key_at(window, 1.0, degrees=-10.0)
    assert window.clips.save_clip()  # no dialog: the file is known
    assert len(read_clip(clip, window.state.rig.skeleton)) == 2
    # The key's spin-box edit is a pose edit: only the pose is left unsaved.
    assert [part.name for part in window.document.modified_parts()] == ["pose"]
    window.ask_before_discarding = False


def test_a_merged_step_after_a_save_counts_as_unsaved(make_window, models_dir, tmp_path):
    window = make_window(models_dir / "Model1")
    window.select_joint(13)
    _spin(window, "X").setValue(10)
    assert window.write_pose_file(tmp_path / "pose.json")
    _spin(window, "X").setValue(11)  # same joint and axis: merges into the saved step
    assert window.undo_stack.count() == 1
    assert [part.name for part in window.document.modified_parts()] == ["pose"]


def test_save_in_the_prompt_saves_every_unsaved_part(make_window, models_dir, tmp_path, answer):
    window = make_window(models_dir / "Model1")
    window.ask_before_discarding = True
    pose_file, clip_file = tmp_path / "pose.json", tmp_path / "keys.json"
    assert window.write_pose_file(pose_file) and window.clips.write_clip_file(clip_file)
    _key_at(window, 0.5, degrees=40.0)
    asked = answer(Button.Save)
    assert window.open_rig(models_dir / "Model2")
    assert asked == ["Unsaved changes"]
    skeleton = load_rig(models_dir / "Model1").skeleton
    assert read_pose(pose_file, skeleton)[13, 0] == pytest.approx(40.0)
    keys = read_clip(clip_file, skeleton)
    assert len(keys) == 1 and keys.times[0] == 0.5


def test_unsaved_keys_are_recovered_with_the_pose_as_one_step(
    make_window, models_dir, qtbot, answer
):
    window = make_window(models_dir / "Model1")
    _key_at(window, 0.5, degrees=30.0)
    recovery = window.recovery
    keys_file = recovery.path_for(window.rig_path, suffix="clip.json")
    pose_file = recovery.path_for(window.rig_path)
    qtbot.waitUntil(
        lambda: (recovery.wait(), keys_file.exists() and pose_file.exists())[1], timeout=5000
    )
    keys, degrees = window.playback.keys, window.state.pose_degrees()

    # What a crash leaves is offered by the next window on the same rig.
    other = make_window()
    other.recovery.directory = recovery.directory
    asked = answer(Button.Yes)
    assert other.open_rig(models_dir / "Model1")
    assert asked == ["Restore pose and keys?"]
    assert other.playback.keys == keys
    np.testing.assert_allclose(other.state.pose_degrees(), degrees, atol=1e-9)
    assert {part.name for part in other.document.modified_parts()} == {"pose", "keys"}
    other.undo_stack.undo()  # one step restored both
    assert len(other.playback.keys) == 0 and not other.state.pose.any()


def test_recovery_keeps_only_the_unsaved_parts(make_window, models_dir, tmp_path, qtbot):
    window = make_window(models_dir / "Model1")
    _key_at(window, 0.5)
    recovery = window.recovery
    keys_file = recovery.path_for(window.rig_path, suffix="clip.json")
    pose_file = recovery.path_for(window.rig_path)
    qtbot.waitUntil(lambda: (recovery.wait(), keys_file.exists())[1], timeout=5000)
    assert window.write_pose_file(tmp_path / "pose.json")
    qtbot.waitUntil(
        lambda: (recovery.wait(), keys_file.exists() and not pose_file.exists())[1],
        timeout=5000,
    )
    assert window.clips.write_clip_file(tmp_path / "keys.json")
    recovery.wait()
    assert not recovery.find(window.rig_path)
