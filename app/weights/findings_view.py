"""The findings of a weight diagnosis as a tree: one row per kind with its count, the
findings below it. Selecting a row says which findings it stands for."""

from __future__ import annotations

import numpy as np
from PySide6 import QtCore, QtGui, QtWidgets

from skeleton_core.weights.diagnostics import KINDS, Finding

KIND_LABELS = {
    "row-sum": "row sums",
    "unweighted": "unweighted vertices",
    "too-many-influences": "too many influences",
    "torn-seam": "torn seams",
    "negligible-weights": "negligible weights",
    "root-weight": "root weight",
    "islands": "islands",
    "distant-influence": "distant influences",
    "abrupt-gradient": "abrupt gradients",
}
ERROR_COLOR = QtGui.QColor("#e05a4f")
WARNING_COLOR = QtGui.QColor("#e0a030")
INFO_COLOR = QtGui.QColor("#8a9bb0")  # worth knowing, not a fault: muted
SEVERITY_COLORS = {"error": ERROR_COLOR, "warning": WARNING_COLOR, "info": INFO_COLOR}
ROLE = QtCore.Qt.ItemDataRole.UserRole


def kind_label(kind: str) -> str:
    return KIND_LABELS.get(kind, kind)


class FindingsTree(QtWidgets.QTreeWidget):
    """``show_findings(findings)`` fills it; ``findings_selected`` carries the findings of
    the selected row (one finding, or a kind's all), empty when nothing is selected."""

    findings_selected = QtCore.Signal(list)

    def __init__(self, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("findings")
        self.setColumnCount(2)
        self.setHeaderLabels(["finding", "vertices"])
        self.setRootIsDecorated(True)
        self.setUniformRowHeights(True)
        self.setWordWrap(False)
        header = self.header()
        header.setStretchLastSection(False)
        header.setSectionResizeMode(0, QtWidgets.QHeaderView.ResizeMode.Stretch)
        header.setSectionResizeMode(1, QtWidgets.QHeaderView.ResizeMode.ResizeToContents)
        self.findings: list[Finding] = []
        self.itemSelectionChanged.connect(self._selection_changed)

    def show_findings(self, findings: list[Finding]) -> None:
        """Replace the rows: kinds in diagnosis order, each with its findings."""
        self.blockSignals(True)
        self.clear()
        self.findings = list(findings)
        for kind in KINDS:
            members = [i for i, f in enumerate(self.findings) if f.kind == kind]
            if not members:
                continue
            first = self.findings[members[0]]
            group = QtWidgets.QTreeWidgetItem(
                [f"{kind_label(kind)} ({len(members)})", f"{self._total(members):,}"]
            )
            group.setData(0, ROLE, ("kind", kind))
            group.setForeground(0, SEVERITY_COLORS.get(first.severity, WARNING_COLOR))
            group.setToolTip(0, f"{first.severity}: {kind} ({len(members)} findings)")
            for index in members:
                finding = self.findings[index]
                item = QtWidgets.QTreeWidgetItem([finding.message, f"{finding.num_vertices:,}"])
                item.setData(0, ROLE, ("finding", index))
                item.setToolTip(0, finding.message)
                group.addChild(item)
            self.addTopLevelItem(group)
            group.setExpanded(len(members) <= 8)
        self.blockSignals(False)
        self.findings_selected.emit([])

    def _total(self, members: list[int]) -> int:
        """Vertices a kind involves, each counted once."""
        return len(np.unique(np.concatenate([self.findings[i].vertices for i in members])))

    def item_of(self, finding: Finding) -> QtWidgets.QTreeWidgetItem | None:
        """The row of ``finding`` (one of ``findings``), if shown."""
        for item in self._items():
            if item.data(0, ROLE) == ("finding", self.findings.index(finding)):
                return item
        return None

    def kind_item(self, kind: str) -> QtWidgets.QTreeWidgetItem | None:
        for row in range(self.topLevelItemCount()):
            item = self.topLevelItem(row)
            if item.data(0, ROLE) == ("kind", kind):
                return item
        return None

    def _items(self):
        for row in range(self.topLevelItemCount()):
            group = self.topLevelItem(row)
            yield group
            for child in range(group.childCount()):
                yield group.child(child)

    def selected_findings(self) -> list[Finding]:
        items = self.selectedItems()
        if not items:
            return []
        what, value = items[0].data(0, ROLE)
        if what == "kind":
            return [f for f in self.findings if f.kind == value]
        return [self.findings[value]]

    def _selection_changed(self) -> None:
        self.findings_selected.emit(self.selected_findings())
