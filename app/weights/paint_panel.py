"""The Diagnostics dock's Paint tab: the brush's mode, falloff, radius, strength and
mirror, two-way bound to ``PaintSettings``. The locks are the joint tree's Lock column
(shown in paint mode); this tab names the locked joints and unlocks them all."""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

from app.model.paint import RADIUS_RANGE_PX, PaintSettings
from app.model.state import ViewerState
from skeleton_core.weights.paint import FALLOFFS, MODES

STRENGTH_STEPS = 100  # the strength slider's ticks over [0, 1]


class PaintPanel(QtWidgets.QWidget):
    """Paint mode on / off and the brush's settings; which joints are locked."""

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
        self.locks = QtWidgets.QLabel()
        self.locks.setObjectName("paintLocks")
        self.locks.setWordWrap(True)
        self.unlock_all = QtWidgets.QPushButton("Unlock all")
        self.unlock_all.setObjectName("paintUnlockAll")
        form = QtWidgets.QFormLayout()
        form.addRow(self.active)
        form.addRow("Mode", self.mode)
        form.addRow("Falloff", self.falloff)
        form.addRow("Radius (px, F)", self.radius)
        form.addRow("Strength (Shift+F)", self.strength)
        form.addRow(self.mirror)
        layout = QtWidgets.QVBoxLayout(self)
        layout.addLayout(form)
        layout.addWidget(self.locks)
        layout.addWidget(self.unlock_all, alignment=QtCore.Qt.AlignmentFlag.AlignLeft)
        layout.addStretch(1)
        self._show_all()
        self.active.toggled.connect(lambda on: setattr(settings, "active", on))
        self.mode.currentTextChanged.connect(lambda text: setattr(settings, "mode", text))
        self.falloff.currentTextChanged.connect(lambda text: setattr(settings, "falloff", text))
        self.radius.valueChanged.connect(lambda value: setattr(settings, "radius_px", value))
        self.strength.valueChanged.connect(
            lambda value: setattr(settings, "strength", value / STRENGTH_STEPS)
        )
        self.mirror.toggled.connect(lambda on: setattr(settings, "mirror", on))
        self.unlock_all.clicked.connect(lambda: setattr(settings, "locked", ()))
        settings.events.connect(self._show_all)
        state.events.rig.connect(self._show_locks)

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

    def _show_locks(self, *_) -> None:
        rig, locked = self.state.rig, self.settings.locked
        known = rig.skeleton.names if rig is not None else []
        names = [known[joint] for joint in locked if joint < len(known)]
        self.locks.setText(
            f"Locked ({len(locked)}): {', '.join(names)}"
            if locked
            else "Locked: none (tick joints in the joint tree's Lock column)"
        )
        self.unlock_all.setEnabled(bool(locked))
