"""The Diagnostics dock's Paint tab: the brush's mode, falloff, radius, strength, mirror
and the locked joints, two-way bound to ``PaintSettings``."""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

from app.model.paint import RADIUS_RANGE_PX, PaintSettings
from app.model.state import ViewerState
from skeleton_core.weights.paint import FALLOFFS, MODES

STRENGTH_STEPS = 100  # the strength slider's ticks over [0, 1]


class PaintPanel(QtWidgets.QWidget):
    """Paint mode on / off and the brush's settings; a lock column of the joints."""

    def __init__(self, state: ViewerState, settings: PaintSettings, parent=None) -> None:
        super().__init__(parent)
        self.state, self.settings = state, settings
        self.active = QtWidgets.QCheckBox("Paint mode (left drag paints the selected joint)")
        self.active.setObjectName("paintActive")
        self.mode = QtWidgets.QComboBox()
        self.mode.addItems(MODES)
        self.falloff = QtWidgets.QComboBox()
        self.falloff.addItems(FALLOFFS)
        self.radius = QtWidgets.QSlider(QtCore.Qt.Orientation.Horizontal)
        self.radius.setObjectName("paintRadius")
        self.radius.setRange(*RADIUS_RANGE_PX)
        self.strength = QtWidgets.QSlider(QtCore.Qt.Orientation.Horizontal)
        self.strength.setObjectName("paintStrength")
        self.strength.setRange(0, STRENGTH_STEPS)
        self.mirror = QtWidgets.QCheckBox("Mirror across x")
        self.locks = QtWidgets.QTreeWidget()
        self.locks.setHeaderLabels(["Joint", "Locked"])
        self.locks.setRootIsDecorated(False)
        form = QtWidgets.QFormLayout()
        form.addRow(self.active)
        form.addRow("Mode", self.mode)
        form.addRow("Falloff", self.falloff)
        form.addRow("Radius (px, F)", self.radius)
        form.addRow("Strength (Shift+F)", self.strength)
        form.addRow(self.mirror)
        layout = QtWidgets.QVBoxLayout(self)
        layout.addLayout(form)
        layout.addWidget(QtWidgets.QLabel("Locked joints keep their weights:"))
        layout.addWidget(self.locks, stretch=1)
        self._show_all()
        self.active.toggled.connect(lambda on: setattr(settings, "active", on))
        self.mode.currentTextChanged.connect(lambda text: setattr(settings, "mode", text))
        self.falloff.currentTextChanged.connect(lambda text: setattr(settings, "falloff", text))
        self.radius.valueChanged.connect(lambda value: setattr(settings, "radius_px", value))
        self.strength.valueChanged.connect(
            lambda value: setattr(settings, "strength", value / STRENGTH_STEPS)
        )
        self.mirror.toggled.connect(lambda on: setattr(settings, "mirror", on))
        self.locks.itemChanged.connect(self._lock_edited)
        settings.events.connect(self._show_all)
        state.events.rig.connect(self._fill_locks)
        self._fill_locks()

    def _show_all(self, *_) -> None:
        settings = self.settings
        for widget, value in (
            (self.active, settings.active),
            (self.mirror, settings.mirror),
        ):
            widget.blockSignals(True)
            widget.setChecked(value)
            widget.blockSignals(False)
        for box, text in ((self.mode, settings.mode), (self.falloff, settings.falloff)):
            box.blockSignals(True)
            box.setCurrentText(text)
            box.blockSignals(False)
        for slider, value in (
            (self.radius, settings.radius_px),
            (self.strength, round(settings.strength * STRENGTH_STEPS)),
        ):
            slider.blockSignals(True)
            slider.setValue(value)
            slider.blockSignals(False)
        self._show_locks()

    def _fill_locks(self, *_) -> None:
        self.locks.blockSignals(True)
        self.locks.clear()
        rig = self.state.rig
        if rig is not None:
            for joint, name in enumerate(rig.skeleton.names):
                item = QtWidgets.QTreeWidgetItem([f"{joint}: {name}", ""])
                item.setFlags(item.flags() | QtCore.Qt.ItemFlag.ItemIsUserCheckable)
                item.setCheckState(1, QtCore.Qt.CheckState.Unchecked)
                self.locks.addTopLevelItem(item)
        self.locks.blockSignals(False)
        self._show_locks()

    def _show_locks(self) -> None:
        self.locks.blockSignals(True)
        locked = set(self.settings.locked)
        for joint in range(self.locks.topLevelItemCount()):
            state = (
                QtCore.Qt.CheckState.Checked if joint in locked else QtCore.Qt.CheckState.Unchecked
            )
            self.locks.topLevelItem(joint).setCheckState(1, state)
        self.locks.blockSignals(False)

    def _lock_edited(self, item: QtWidgets.QTreeWidgetItem, column: int) -> None:
        if column != 1:
            return
        joint = self.locks.indexOfTopLevelItem(item)
        checked = item.checkState(1) == QtCore.Qt.CheckState.Checked
        if checked != (joint in self.settings.locked):
            self.settings.toggle_lock(joint)
