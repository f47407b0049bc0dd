"""The dock's repair section: the Weights menu's tools with their parameters, what they
apply to, the last repair's report and the influences histogram."""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

from app.model.state import ViewerState
from app.weights.influence_plot import InfluencePlot
from app.weights.weight_editing import WeightEditing
from skeleton_core.weights import REPAIRS, Parameter

# The editors' object names (tests and style sheets find them by these).
_EDITOR_NAMES = {
    "epsilon": "cleanEpsilon",
    "max_influences": "limitTotal",
    "iterations": "smoothIterations",
    "all_joints": "smoothScope",
}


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
        # One editor per repair parameter (the registry's), under its old object name.
        self.editors = {p.name: _editor(p) for repair in REPAIRS for p in repair.parameters}
        self.epsilon = self.editors["epsilon"]
        self.max_influences = self.editors["max_influences"]
        self.iterations = self.editors["iterations"]
        self.scope = self.editors["all_joints"]

        buttons = {}
        for repair in REPAIRS:
            button = QtWidgets.QPushButton(repair.title)
            button.setObjectName(f"repair_{repair.name}")
            button.clicked.connect(lambda *_, name=repair.name: weights.run_repair(name))
            buttons[repair.name] = button
        self.buttons = buttons

        self.report = QtWidgets.QLabel("No repair yet.")
        self.report.setObjectName("repairReport")
        self.report.setWordWrap(True)
        self.report.setTextInteractionFlags(QtCore.Qt.TextInteractionFlag.TextSelectableByMouse)
        self.plot = InfluencePlot(self)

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
        """One row per repair: its button, its summary and its parameters' editors."""
        form = QtWidgets.QGridLayout()
        form.addWidget(self.only_highlighted, 0, 0, 1, 3)
        for row, repair in enumerate(REPAIRS, start=1):
            form.addWidget(self.buttons[repair.name], row, 0)
            cells = [QtWidgets.QLabel(repair.summary)] if repair.summary else []
            cells += [self.editors[p.name] for p in repair.parameters]
            for column, cell in enumerate(cells, start=1):
                form.addWidget(cell, row, column, 1, 3 - len(cells))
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


def _editor(parameter: Parameter) -> QtWidgets.QWidget:
    """A spin box over the parameter's bounds, or a choice of its two captions."""
    if parameter.choices is not None:
        editor = QtWidgets.QComboBox()
        editor.addItems(list(parameter.choices))
    elif parameter.kind is float:
        editor = QtWidgets.QDoubleSpinBox()
        editor.setDecimals(6)
        editor.setSingleStep(1e-4)
        editor.setRange(parameter.minimum, parameter.maximum)
    else:
        editor = QtWidgets.QSpinBox()
        editor.setRange(int(parameter.minimum), int(parameter.maximum))
    editor.setObjectName(_EDITOR_NAMES.get(parameter.name, parameter.name))
    return editor
