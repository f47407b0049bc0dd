"""The dock's repair section: the Weights menu's tools with their parameters, what they
apply to, the last repair's report and the influences histogram."""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

from app.model.state import ViewerState
from app.weights.influence_plot import InfluencePlot
from app.weights.weight_editing import WeightEditing


class RepairPanel(QtWidgets.QWidget):
    """Normalize, Clean, Limit Total and Smooth buttons over ``weights``' settings (the
    same the menu's dialogs start from), and "only the highlighted vertices": when it is
    on and a finding is highlighted, the tools repair those vertices only."""

    def __init__(
        self,
        state: ViewerState,
        weights: WeightEditing,
        parent: QtWidgets.QWidget | None = None,
    ) -> None:
        super().__init__(parent)
        self.state, self.weights = state, weights
        settings = weights.settings

        self.only_highlighted = QtWidgets.QCheckBox()
        self.only_highlighted.setObjectName("onlyHighlighted")
        self.only_highlighted.setToolTip(
            "Repair only the vertices of the finding selected in Findings (drawn in "
            "magenta); off, or with nothing highlighted, every vertex."
        )
        self.epsilon = QtWidgets.QDoubleSpinBox()
        self.epsilon.setObjectName("cleanEpsilon")
        self.epsilon.setDecimals(6)
        self.epsilon.setRange(0.0, 1.0)
        self.epsilon.setSingleStep(1e-4)
        self.max_influences = QtWidgets.QSpinBox()
        self.max_influences.setObjectName("limitTotal")
        self.max_influences.setRange(1, 64)
        self.iterations = QtWidgets.QSpinBox()
        self.iterations.setObjectName("smoothIterations")
        self.iterations.setRange(1, 1000)
        self.scope = QtWidgets.QComboBox()
        self.scope.setObjectName("smoothScope")
        self.scope.addItems(["all joints", "the selected joint"])

        buttons = {}
        for name, text, slot in (
            ("normalize", "Normalize", weights.normalize),
            ("clean", "Clean", weights.clean),
            ("limit_total", "Limit Total", weights.limit_total),
            ("smooth", "Smooth", weights.smooth),
        ):
            button = QtWidgets.QPushButton(text)
            button.setObjectName(f"repair_{name}")
            button.clicked.connect(lambda *_, slot=slot: slot())
            buttons[name] = button
        self.buttons = buttons

        self._lay_out()

        self.epsilon.valueChanged.connect(lambda v: self._set("epsilon", float(v)))
        self.max_influences.valueChanged.connect(lambda v: self._set("max_influences", int(v)))
        self.iterations.valueChanged.connect(lambda v: self._set("iterations", int(v)))
        self.scope.currentIndexChanged.connect(lambda i: self._set("all_joints", i == 0))
        self.only_highlighted.toggled.connect(lambda on: self._set("only_highlighted", on))
        settings.listeners.append(self.show_settings)
        weights.repaired.connect(self._show_repair)
        state.events.highlighted_vertices.connect(self.show_highlighted)
        self.show_settings()
        self.show_highlighted()
        if weights.last is not None:  # built after a repair (the dock is built when shown)
            self._show_repair(weights.last)

    def _lay_out(self) -> None:
        """Each tool's button beside its parameters; the report and histogram below."""
        self.report = QtWidgets.QLabel("No repair yet.")
        self.report.setObjectName("repairReport")
        self.report.setWordWrap(True)
        self.report.setTextInteractionFlags(QtCore.Qt.TextInteractionFlag.TextSelectableByMouse)
        self.plot = InfluencePlot(self)
        buttons = self.buttons
        form = QtWidgets.QGridLayout()
        form.addWidget(self.only_highlighted, 0, 0, 1, 3)
        form.addWidget(buttons["normalize"], 1, 0)
        form.addWidget(QtWidgets.QLabel("rows sum to 1"), 1, 1, 1, 2)
        form.addWidget(buttons["clean"], 2, 0)
        form.addWidget(QtWidgets.QLabel("drop below ε"), 2, 1)
        form.addWidget(self.epsilon, 2, 2)
        form.addWidget(buttons["limit_total"], 3, 0)
        form.addWidget(QtWidgets.QLabel("keep K largest"), 3, 1)
        form.addWidget(self.max_influences, 3, 2)
        form.addWidget(buttons["smooth"], 4, 0)
        form.addWidget(self.iterations, 4, 1)
        form.addWidget(self.scope, 4, 2)
        layout = QtWidgets.QVBoxLayout(self)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addLayout(form)
        layout.addWidget(self.report)
        layout.addWidget(self.plot, stretch=1)

    def _set(self, name: str, value) -> None:
        if getattr(self.weights.settings, name) != value:
            setattr(self.weights.settings, name, value)
            self.weights.settings.changed()

    def show_settings(self) -> None:
        """The editors show the settings (the menu's dialogs may have changed them)."""
        settings = self.weights.settings
        for editor, value in (
            (self.epsilon, settings.epsilon),
            (self.max_influences, settings.max_influences),
            (self.iterations, settings.iterations),
        ):
            if editor.value() != value:
                editor.blockSignals(True)
                editor.setValue(value)
                editor.blockSignals(False)
        self.scope.blockSignals(True)
        self.scope.setCurrentIndex(0 if settings.all_joints else 1)
        self.scope.blockSignals(False)
        self.only_highlighted.blockSignals(True)
        self.only_highlighted.setChecked(settings.only_highlighted)
        self.only_highlighted.blockSignals(False)

    def show_highlighted(self) -> None:
        """The checkbox says how many vertices are highlighted."""
        count = len(self.state.highlighted_vertices)
        self.only_highlighted.setText(
            f"Only the highlighted vertices ({count:,})"
            if count
            else "Only the highlighted vertices (none: select a finding)"
        )

    def _show_repair(self, repaired) -> None:
        self.report.setText(repaired.report)
