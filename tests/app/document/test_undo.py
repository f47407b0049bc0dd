"""Undo and redo of pose edits through the window's QUndoStack."""

from __future__ import annotations

import numpy as np
from PySide6 import QtWidgets


def _spin(window, axis: str) -> QtWidgets.QDoubleSpinBox:
    return window.findChild(QtWidgets.QDoubleSpinBox, f"rotation{axis}")


def _assert_mesh_follows(window) -> None:
    rig = window.state.rig
    np.testing.assert_array_equal(window.viewport.mesh.points, rig.skin(window.state.pose))


def test_held_arrow_key_steps_merge_into_one_undo_step(make_window, models_dir):
    window = make_window(models_dir / "Model1")
    window.select_joint(13)
    spin = _spin(window, "X")
    for _ in range(12):
        spin.stepBy(1)  # what each auto-repeated Up arrow does
    assert window.undo_stack.count() == 1
    assert window.state.pose[13, 0] == np.radians(12.0)
    window.undo_stack.undo()
    np.testing.assert_array_equal(window.state.pose, np.zeros((18, 3)))
    assert spin.value() == 0.0
    _assert_mesh_follows(window)
    window.undo_stack.redo()
    assert window.state.pose[13, 0] == np.radians(12.0)
    _assert_mesh_follows(window)


def test_other_axis_other_joint_and_finished_edits_are_separate_steps(make_window, models_dir):
    window = make_window(models_dir / "Model1")
    window.select_joint(13)
    _spin(window, "X").setValue(10)
    _spin(window, "X").setValue(20)  # merges with the first
    _spin(window, "Y").setValue(5)  # another axis
    window.select_joint(16)
    _spin(window, "Y").setValue(7)  # another joint
    _spin(window, "Y").editingFinished.emit()  # Enter / focus out ends the gesture
    _spin(window, "Y").setValue(9)
    assert window.undo_stack.count() == 4
    expected = np.zeros((18, 3))
    expected[13] = np.radians([20, 5, 0])
    expected[16, 1] = np.radians(9)
    np.testing.assert_array_equal(window.state.pose, expected)
    window.undo_stack.undo()
    assert window.state.pose[16, 1] == np.radians(7)
    window.undo_stack.undo()
    window.undo_stack.undo()
    assert window.state.pose[13, 1] == 0.0 and window.state.pose[13, 0] == np.radians(20)
    window.undo_stack.undo()
    np.testing.assert_array_equal(window.state.pose, np.zeros((18, 3)))


def test_undo_restores_the_exact_previous_angles(make_window, models_dir):
    window = make_window(models_dir / "Model1")
    angles = np.random.default_rng(0).uniform(-np.pi, np.pi, (18, 3))
    window.state.set_pose(angles)  # e.g. a pose loaded earlier, radians not round in degrees
    window.select_joint(5)
    _spin(window, "Z").setValue(33.3)
    window.undo_stack.undo()
    np.testing.assert_array_equal(window.state.pose, angles)  # bit for bit, no degree trip


def test_reset_joint_and_reset_pose_are_undoable(make_window, models_dir):
    window = make_window(models_dir / "Model1")
    window.select_joint(9)
    _spin(window, "X").setValue(45)
    _spin(window, "Z").setValue(-30)
    window.select_joint(13)
    _spin(window, "Y").setValue(60)
    posed = window.state.pose.copy()

    window.reset_joint(9)
    assert not np.any(window.state.pose[9]) and window.state.pose[13, 1] == np.radians(60)
    window.undo_stack.undo()
    np.testing.assert_array_equal(window.state.pose, posed)

    window.reset_pose()
    np.testing.assert_array_equal(window.state.pose, np.zeros((18, 3)))
    _assert_mesh_follows(window)
    window.undo_stack.undo()
    np.testing.assert_array_equal(window.state.pose, posed)
    _assert_mesh_follows(window)


def test_loading_a_pose_is_undoable(make_window, models_dir, tmp_path):
    from skeleton_core import write_pose

    window = make_window(models_dir / "Model1")
    degrees = np.zeros((18, 3))
    degrees[6] = [-50, 0, 10]
    path = tmp_path / "pose.json"
    write_pose(path, window.state.rig.skeleton, degrees)
    assert window.open_pose(path)
    np.testing.assert_allclose(window.state.pose_degrees(), degrees)
    window.undo_stack.undo()
    np.testing.assert_array_equal(window.state.pose, np.zeros((18, 3)))


def test_undo_and_redo_shortcuts(make_window, models_dir, qtbot):
    from PySide6 import QtCore

    window = make_window(models_dir / "Model1")
    window.select_joint(13)
    _spin(window, "X").setValue(25)
    window.viewport.plotter.setFocus()
    qtbot.keyClick(window, QtCore.Qt.Key.Key_Z, QtCore.Qt.KeyboardModifier.ControlModifier)
    assert window.state.pose[13, 0] == 0.0
    qtbot.keyClick(window, QtCore.Qt.Key.Key_Y, QtCore.Qt.KeyboardModifier.ControlModifier)
    assert window.state.pose[13, 0] == np.radians(25)
    qtbot.keyClick(window, QtCore.Qt.Key.Key_Z, QtCore.Qt.KeyboardModifier.ControlModifier)
    shift_ctrl = (
        QtCore.Qt.KeyboardModifier.ControlModifier | QtCore.Qt.KeyboardModifier.ShiftModifier
    )
    qtbot.keyClick(window, QtCore.Qt.Key.Key_Z, shift_ctrl)
    assert window.state.pose[13, 0] == np.radians(25)
