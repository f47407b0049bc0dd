"""The Diagnostics dock: what is wrong with the weights on screen, where, and the tools
that repair it.

Three tabs: Findings (the diagnosis, grouped by kind; selecting a row highlights its
vertices in the viewport and selects its joint), Repair (the Weights menu's tools, the
last report and the influences histogram) and Joints (per-joint statistics). The
diagnosis is computed when what it depends on changes (another rig, new weights, a
parameter) and only while the dock is shown; hidden, it waits until shown.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from PySide6 import QtGui, QtWidgets

from app.model.state import ViewerState
from app.weights.findings_view import FindingsTree
from app.weights.joint_statistics_table import JointStatisticsTable
from app.weights.paint_panel import PaintPanel
from app.weights.repair_panel import RepairPanel
from app.weights.weight_editing import Repaired, WeightEditing
from app.widgets.progress import run_with_progress
from skeleton_core.errors import Cancelled
from skeleton_core.weights.diagnostics import Finding, diagnose, has_errors, summary_text
from skeleton_core.weights.statistics import influences_per_vertex, joint_statistics

# From this many vertices the diagnosis (about 2 s at a million) runs off the GUI thread.
BACKGROUND_VERTICES = 200_000


class DiagnosticsPanel(QtWidgets.QWidget):
    """The dock's widget. ``findings`` is the last diagnosis of the rig on screen;
    ``highlighted`` the findings whose vertices the viewport highlights."""

    def __init__(
        self,
        state: ViewerState,
        weights: WeightEditing,
        frame_highlighted: Callable[[], bool],
        parent: QtWidgets.QWidget | None = None,
    ) -> None:
        super().__init__(parent)
        self.state, self.weights = state, weights
        self._frame = frame_highlighted  # fits the camera to the highlighted vertices
        self.findings: list[Finding] = []
        self.highlighted: list[Finding] = []
        self._stale = True
        self._used: dict = {}  # the parameters of the last diagnosis
        # Whether a brush stroke is under way (the window sets it; then no diagnosis).
        self.painting: Callable[[], bool] | None = None

        self._build_parameters()
        self.rerun = QtWidgets.QPushButton("Re-run")
        self.rerun.setObjectName("rerunDiagnosis")
        self.frame = QtWidgets.QPushButton("Frame")
        self.frame.setObjectName("frameFinding")
        self.frame.setToolTip("Fit the camera to the highlighted vertices")
        self.frame.setEnabled(False)
        self.summary = QtWidgets.QLabel()
        self.summary.setObjectName("diagnosisSummary")
        self.summary.setWordWrap(True)
        self.tree = FindingsTree()

        findings_tab = self._findings_tab()
        self.repair = RepairPanel(state, weights)
        self.statistics = JointStatisticsTable(state)
        self.tabs = QtWidgets.QTabWidget()
        self.tabs.addTab(findings_tab, "Findings")
        self.tabs.addTab(self.repair, "Repair")
        self.tabs.addTab(self.statistics, "Joints")
        self.paint = PaintPanel(state, weights.paint)
        self.tabs.addTab(self.paint, "Paint")
        outer = QtWidgets.QVBoxLayout(self)
        outer.setContentsMargins(0, 0, 0, 0)
        outer.addWidget(self.tabs)

        self.rerun.clicked.connect(self.refresh)
        self.frame.clicked.connect(self.frame_highlighted)
        self.tree.findings_selected.connect(self.highlight)
        for editor in (self.max_influences, self.epsilon, self.distance_factor, self.gradient):
            editor.editingFinished.connect(self._parameters_changed)
        weights.repaired.connect(self._show_repair)
        state.events.rig.connect(self._rig_changed)
        state.events.weights.connect(self._weights_changed)
        state.events.highlighted_vertices.connect(self._show_highlight)
        self._show_highlight()

    def _findings_tab(self) -> QtWidgets.QWidget:
        """The thresholds, the summary, the findings and their buttons."""
        findings_tab = QtWidgets.QWidget()
        form = QtWidgets.QFormLayout()
        form.addRow("Max influences K", self.max_influences)
        form.addRow("Negligible below ε", self.epsilon)
        form.addRow("Distance factor", self.distance_factor)
        form.addRow("Gradient threshold", self.gradient)
        buttons = QtWidgets.QHBoxLayout()
        buttons.addWidget(self.rerun)
        buttons.addWidget(self.frame)
        layout = QtWidgets.QVBoxLayout(findings_tab)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addLayout(form)
        layout.addWidget(self.summary)
        layout.addWidget(self.tree, stretch=1)
        layout.addLayout(buttons)
        return findings_tab

    def _build_parameters(self) -> None:
        """The editors of the diagnosis' thresholds."""
        # The diagnosis' own thresholds: the Repair tab's ε and K are the tools', so
        # trying a Clean threshold does not re-diagnose (and drop the highlight).
        self.max_influences = QtWidgets.QSpinBox()
        self.max_influences.setObjectName("maxInfluences")
        self.max_influences.setRange(1, 64)
        self.max_influences.setValue(4)
        self.max_influences.setToolTip("too many influences: more than this per vertex")
        self.epsilon = QtWidgets.QDoubleSpinBox()
        self.epsilon.setObjectName("diagnosisEpsilon")
        self.epsilon.setDecimals(6)
        self.epsilon.setRange(0.0, 1.0)
        self.epsilon.setSingleStep(1e-4)
        self.epsilon.setValue(1e-3)
        self.epsilon.setToolTip(
            "negligible weights are below ε; islands, distances and the table's vertex "
            "counts take weights above it"
        )
        self.distance_factor = QtWidgets.QDoubleSpinBox()
        self.distance_factor.setObjectName("distanceFactor")
        self.distance_factor.setRange(1.0, 100.0)
        self.distance_factor.setValue(3.0)
        self.distance_factor.setToolTip("distant influence: farther than this × the joint's median")
        self.gradient = QtWidgets.QDoubleSpinBox()
        self.gradient.setObjectName("gradientThreshold")
        self.gradient.setRange(0.01, 1.0)
        self.gradient.setSingleStep(0.05)
        self.gradient.setValue(0.5)
        self.gradient.setToolTip("abrupt gradient: a weight jump across an edge above this")

    # --- when to diagnose ----------------------------------------------------------

    def invalidate(self) -> None:
        """What the diagnosis depends on changed: diagnose now if shown, else when shown."""
        self._stale = True
        if self.isVisible():
            self.refresh()

    def _weights_changed(self) -> None:
        """New weights: diagnose again, but not while a brush stroke is shown live
        (``painting``): once it ends."""
        if self.painting is not None and self.painting():
            self._stale = True
            return
        self.invalidate()

    def _rig_changed(self) -> None:
        self.highlighted = []
        self.invalidate()

    def _parameters_changed(self) -> None:
        if self._parameters != self._used:
            self.invalidate()

    @property
    def _parameters(self) -> dict:
        return {
            "max_influences": self.max_influences.value(),
            "epsilon": self.epsilon.value(),
            "distance_factor": self.distance_factor.value(),
            "gradient_threshold": self.gradient.value(),
        }

    def showEvent(self, event: QtGui.QShowEvent) -> None:
        super().showEvent(event)
        if self._stale:
            self.refresh()

    def refresh(self) -> None:
        """Diagnose the rig on screen now and show the findings, the statistics and the
        histogram. A finding equal to the highlighted one stays highlighted."""
        rig = self.state.rig
        self._stale = False
        if rig is None:
            return
        parameters = self._parameters

        def work(progress=None, cancelled=None):
            findings = diagnose(rig, **parameters)
            return findings, joint_statistics(rig, epsilon=parameters["epsilon"])

        try:
            if rig.num_vertices < BACKGROUND_VERTICES:  # tens of milliseconds: no dialog
                self.findings, statistics = work()
            else:  # seconds: off the GUI thread, with Cancel
                self.findings, statistics = run_with_progress(
                    self.window(), "Diagnostics", f"Diagnosing the weights of {rig.name}…", work
                )
        except Cancelled:
            self._stale = True  # Re-run, or the next change, diagnoses again
            self.summary.setText(f"{rig.name}: diagnosis cancelled")
            return
        except Exception as error:  # shown, never a traceback; the old findings stay
            self._stale = True
            QtWidgets.QMessageBox.critical(
                self, "Cannot diagnose the weights", f"{rig.name}: {type(error).__name__}: {error}"
            )
            return
        self._used = parameters
        before = [(f.kind, f.joint, f.vertices.tobytes()) for f in self.highlighted]
        self.tree.show_findings(self.findings)
        self.statistics.show_statistics(statistics, rig.skeleton.names)
        self._show_summary()
        self._show_histogram()
        self._reselect(before)

    def _show_summary(self) -> None:
        if not self.findings:
            self.summary.setText(f"{self.state.rig.name}: no findings")
            return
        self.summary.setText(
            f"{self.state.rig.name}: {summary_text(self.findings)}"
            + (" (lint would fail)" if has_errors(self.findings) else "")
        )

    def _show_histogram(self) -> None:
        rig, last = self.state.rig, self.weights.last
        before = None
        if last is not None and last.after is rig:
            before = influences_per_vertex(last.before)
        self.repair.plot.show_counts(
            influences_per_vertex(rig), before, limit=self.max_influences.value()
        )

    def _show_repair(self, repaired: Repaired) -> None:
        # The diagnosis follows events.weights; the histogram's "before" comes now.
        if not self.isVisible():
            return
        self._show_histogram()

    # --- highlighting ------------------------------------------------------------------

    def highlight(self, findings: list[Finding]) -> None:
        """Draw the vertices of ``findings`` over the skin, and select their joint (when
        they name one joint)."""
        self.highlighted = list(findings)
        vertices = [f.vertices for f in findings]
        self.state.highlighted_vertices = np.concatenate(vertices) if vertices else []
        joints = {f.joint for f in findings}
        if len(joints) == 1 and None not in joints:
            self.state.select_joint(joints.pop())

    def _show_highlight(self) -> None:
        self.frame.setEnabled(bool(len(self.state.highlighted_vertices)))

    def _reselect(self, before: list[tuple]) -> None:
        """After a new diagnosis, select again what was highlighted if the same findings
        are found (same kind, joint and vertices): the one finding, or the kind's whole
        group if it holds exactly the same ones. Else nothing is highlighted."""
        key = lambda f: (f.kind, f.joint, f.vertices.tobytes())  # noqa: E731
        again = [f for f in self.findings if key(f) in before]
        item = None
        if len(before) == 1 and len(again) == 1:
            item = self.tree.item_of(again[0])
        elif len(before) > 1 and again:
            group = [f for f in self.findings if f.kind == again[0].kind]
            if [key(f) for f in group] == before:
                item = self.tree.kind_item(group[0].kind)
        if item is None:
            self.tree.clearSelection()
            self.highlight([])
        else:
            item.setSelected(True)  # highlights again through findings_selected

    def select_finding(self, finding: Finding) -> None:
        """Select ``finding``'s row (one of ``findings``), as a click would."""
        self.tree.clearSelection()
        self.tree.item_of(finding).setSelected(True)

    def frame_highlighted(self) -> None:
        self._frame()
