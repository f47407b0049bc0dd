"""The rotation editor on its own: degrees in the boxes, radians in the state, sliders in sync."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PySide6 import QtCore, QtWidgets
from real_rigs import cached_rig

from app.model.state import ViewerState
from app.widgets.rotation_editor import RotationEditor
from skeleton_core import Rig

Qt = QtCore.Qt
AXES = "XYZ"


class Editor:
    """A RotationEditor wired as the window wires it (edits go straight into the state)."""

    def __init__(self, qtbot, rig: Rig | None) -> None:
        self.state = ViewerState()
        self.widget = RotationEditor(self.state)
        qtbot.addWidget(self.widget)
        self.edits: list[tuple[int, int, float]] = []
        self.finished = 0
        self.resets: list[int] = []
        self.widget.rotation_edited.connect(self._apply)
        self.widget.editing_finished.connect(self._finish)
        self.widget.reset_requested.connect(self.resets.append)
        if rig is not None:
            self.state.set_rig(rig)
        self.widget.show()
        qtbot.waitExposed(self.widget)

    def _apply(self, joint: int, axis: int, degrees: float) -> None:
        self.edits.append((joint, axis, degrees))
        rotation = self.state.rotation_degrees(joint)
        rotation[axis] = degrees
        self.state.set_rotation_degrees(joint, rotation)

    def _finish(self) -> None:
        self.finished += 1

    def spin(self, axis: int) -> QtWidgets.QDoubleSpinBox:
        return self.widget.findChild(QtWidgets.QDoubleSpinBox, f"rotation{AXES[axis]}")

    def slider(self, axis: int) -> QtWidgets.QSlider:
        return self.widget.findChild(QtWidgets.QSlider, f"rotation{AXES[axis]}Slider")

    def shown(self) -> np.ndarray:
        return np.array([self.spin(axis).value() for axis in range(3)])


@pytest.fixture
def editor(qtbot, models_dir: Path) -> Editor:
    return Editor(qtbot, cached_rig(str(models_dir / "Model1")))


def test_three_wrapping_degree_boxes(editor):
    for axis in range(3):
        spin = editor.spin(axis)
        assert spin is not None, f"no QDoubleSpinBox named rotation{AXES[axis]}"
        assert (spin.minimum(), spin.maximum()) == (-180.0, 180.0)
        assert spin.wrapping()
        assert spin.keyboardTracking(), "the model follows while typing"
        assert spin.decimals() >= 1
        assert "°" in spin.suffix() or "deg" in spin.suffix().lower()
        slider = editor.slider(axis)
        assert (slider.minimum(), slider.maximum()) == (-180, 180)


def test_disabled_until_a_rig_is_loaded(qtbot, models_dir):
    empty = Editor(qtbot, None)
    assert not empty.widget.isEnabled()
    empty.state.set_rig(cached_rig(str(models_dir / "Model2")))
    assert empty.widget.isEnabled()
    np.testing.assert_array_equal(empty.shown(), [0.0, 0.0, 0.0])


def test_boxes_show_the_selected_joints_angles(editor):
    state = editor.state
    state.set_rotation_degrees(13, [10.0, -20.0, 30.0])
    state.set_rotation_degrees(16, [-45.0, 5.5, 170.0])
    assert editor.edits == [], "showing the state is not an edit"
    for joint in (13, 16, 13, 2):
        state.select_joint(joint)
        np.testing.assert_allclose(editor.shown(), state.rotation_degrees(joint), atol=0.005)
        sliders = [editor.slider(axis).value() for axis in range(3)]
        assert sliders == [round(v) for v in state.rotation_degrees(joint)]
        assert state.rig.skeleton.names[joint] in editor.widget.title.text()
    assert editor.edits == []


def test_a_box_edit_rotates_the_selected_joint_in_radians(editor):
    state = editor.state
    state.select_joint(13)
    editor.spin(2).setValue(-40.0)
    assert editor.edits == [(13, 2, -40.0)]
    np.testing.assert_allclose(state.pose[13], [0.0, 0.0, np.radians(-40.0)])
    assert np.count_nonzero(state.pose) == 1
    assert editor.slider(2).value() == -40
    editor.spin(0).setValue(12.5)
    np.testing.assert_allclose(state.pose[13], np.radians([12.5, 0.0, -40.0]))


def test_typing_updates_the_pose_before_enter(qtbot, editor):
    state = editor.state
    state.select_joint(16)
    spin = editor.spin(1)
    spin.setFocus()
    spin.lineEdit().selectAll()
    qtbot.keyClicks(spin, "-3")
    np.testing.assert_allclose(state.pose[16], np.radians([0.0, -3.0, 0.0]))
    qtbot.keyClicks(spin, "5")
    np.testing.assert_allclose(state.pose[16], np.radians([0.0, -35.0, 0.0]))
    assert editor.finished == 0
    qtbot.keyClick(spin, Qt.Key.Key_Return)
    assert editor.finished >= 1
    np.testing.assert_allclose(state.pose[16], np.radians([0.0, -35.0, 0.0]))


def test_stepping_past_180_wraps_to_minus_180(qtbot, editor):
    state = editor.state
    state.select_joint(13)
    spin = editor.spin(0)
    spin.setValue(179.5)
    spin.stepUp()
    spin.stepUp()
    assert spin.value() == -180.0
    np.testing.assert_allclose(state.pose[13, 0], -np.pi)
    spin.stepDown()
    assert spin.value() == 180.0
    np.testing.assert_allclose(state.pose[13, 0], np.pi)


def test_angles_beyond_180_are_shown_wrapped(editor):
    """A pose (from a file, or radians from code) may hold 270°: the box must show the same
    rotation (-90°), not a clamped 180°."""
    state = editor.state
    state.select_joint(13)
    state.set_rotation_degrees(13, [270.0, -200.0, 540.0])
    shown = editor.shown()
    wrapped = (state.rotation_degrees(13) + 180.0) % 360.0 - 180.0
    assert editor.edits == []
    np.testing.assert_allclose(np.cos(np.radians(shown)), np.cos(np.radians(wrapped)), atol=1e-6)
    np.testing.assert_allclose(np.sin(np.radians(shown)), np.sin(np.radians(wrapped)), atol=1e-6)


def test_the_slider_drives_the_box_and_the_pose(qtbot, editor):
    state = editor.state
    state.select_joint(5)
    editor.slider(1).setValue(77)
    assert editor.spin(1).value() == 77.0
    np.testing.assert_allclose(state.pose[5], np.radians([0.0, 77.0, 0.0]))
    editor.slider(1).setValue(-180)
    assert editor.spin(1).value() == -180.0
    np.testing.assert_allclose(state.pose[5, 1], -np.pi)


def test_state_changes_move_boxes_and_sliders_without_edits(editor):
    state = editor.state
    state.select_joint(7)
    state.set_rotation(7, np.radians([33.3, -66.6, 99.9]))
    np.testing.assert_allclose(editor.shown(), [33.3, -66.6, 99.9], atol=0.005)
    assert [editor.slider(axis).value() for axis in range(3)] == [33, -67, 100]
    assert editor.edits == []


def test_reset_button_asks_to_reset_the_selected_joint(qtbot, editor):
    editor.state.select_joint(11)
    button = editor.widget.findChild(QtWidgets.QPushButton, "resetJoint")
    qtbot.mouseClick(button, Qt.MouseButton.LeftButton)
    assert editor.resets == [11]
