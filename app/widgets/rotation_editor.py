"""Spin boxes (and sliders) for the selected joint's Euler angles, in degrees."""

from __future__ import annotations

import numpy as np
from PySide6 import QtCore, QtWidgets

from app.model.state import ViewerState

AXES = ("X", "Y", "Z")
DECIMALS = 2


class RotationEditor(QtWidgets.QWidget):
    """Shows the selected joint's (rx, ry, rz) and reports the user's edits.

    It does not change the pose itself: ``rotation_edited(joint, axis, degrees)``
    goes to whoever owns editing (the window's undo stack).
    """

    rotation_edited = QtCore.Signal(int, int, float)
    editing_finished = QtCore.Signal()  # the end of one gesture: Enter, focus out, slider release
    reset_requested = QtCore.Signal(int)

    def __init__(self, state: ViewerState, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        self.state = state
        self.title = QtWidgets.QLabel("No joint")
        self.title.setObjectName("rotationTitle")
        font = self.title.font()
        font.setBold(True)
        self.title.setFont(font)

        grid = QtWidgets.QGridLayout(self)
        grid.setContentsMargins(4, 4, 4, 4)
        grid.addWidget(self.title, 0, 0, 1, 3)
        self.spin_boxes: list[QtWidgets.QDoubleSpinBox] = []
        self.sliders: list[QtWidgets.QSlider] = []
        for axis, name in enumerate(AXES):
            spin = QtWidgets.QDoubleSpinBox()
            spin.setObjectName(f"rotation{name}")
            spin.setRange(-180.0, 180.0)
            spin.setWrapping(True)
            spin.setDecimals(DECIMALS)
            spin.setSingleStep(1.0)
            spin.setSuffix("°")
            spin.setKeyboardTracking(True)  # the model follows while typing
            spin.setAccelerated(True)
            spin.setToolTip(f"Rotation about the joint's {name} axis, in degrees")
            slider = QtWidgets.QSlider(QtCore.Qt.Orientation.Horizontal)
            slider.setObjectName(f"rotation{name}Slider")
            slider.setRange(-180, 180)
            slider.setFocusPolicy(QtCore.Qt.FocusPolicy.NoFocus)
            spin.valueChanged.connect(lambda value, axis=axis: self._on_spin(axis, value))
            slider.valueChanged.connect(lambda value, axis=axis: self._on_slider(axis, value))
            spin.editingFinished.connect(self.editing_finished)
            slider.sliderReleased.connect(self.editing_finished)
            grid.addWidget(QtWidgets.QLabel(name), axis + 1, 0)
            grid.addWidget(spin, axis + 1, 1)
            grid.addWidget(slider, axis + 1, 2)
            self.spin_boxes.append(spin)
            self.sliders.append(slider)
        self.reset_button = QtWidgets.QPushButton("Reset joint")
        self.reset_button.setObjectName("resetJoint")
        self.reset_button.clicked.connect(lambda: self.reset_requested.emit(state.selected_joint))
        grid.addWidget(self.reset_button, 4, 1, 1, 2)
        grid.setColumnStretch(2, 1)
        self.setEnabled(False)

        state.events.rig.connect(self._refresh)
        state.events.selected_joint.connect(self._refresh)
        state.events.pose.connect(self._refresh)

    def _refresh(self, *_) -> None:
        state = self.state
        if state.rig is None:
            return
        self.setEnabled(True)
        joint = state.selected_joint
        self.title.setText(f"{state.rig.skeleton.names[joint]}  (joint {joint})")
        # Shown in -180..180 like the boxes' range: a pose file may hold 270 (= -90).
        degrees = state.rotation_degrees(joint)
        shown = np.where(np.abs(degrees) <= 180.0, degrees, (degrees + 180.0) % 360.0 - 180.0)
        for spin, slider, value in zip(self.spin_boxes, self.sliders, shown, strict=True):
            # Leave a box alone if it already shows this angle: rewriting it
            # would disturb the text the user is typing.
            if round(spin.value(), DECIMALS) != round(value, DECIMALS):
                spin.blockSignals(True)
                spin.setValue(value)
                spin.blockSignals(False)
            slider.blockSignals(True)
            slider.setValue(round(value))
            slider.blockSignals(False)

    def _on_spin(self, axis: int, degrees: float) -> None:
        slider = self.sliders[axis]
        slider.blockSignals(True)
        slider.setValue(round(degrees))
        slider.blockSignals(False)
        self.rotation_edited.emit(self.state.selected_joint, axis, degrees)

    def _on_slider(self, axis: int, degrees: int) -> None:
        self.spin_boxes[axis].setValue(float(degrees))  # emits through _on_spin
