"""Per-joint weight statistics as a sortable table; clicking a row selects the joint."""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets

from app.model.state import ViewerState
from skeleton_core.weights.statistics import JointStatistics

COLUMNS = ("joint", "name", "w > ε", "total", "largest", "influences")
ROLE = QtCore.Qt.ItemDataRole.UserRole


class _NumberItem(QtWidgets.QTableWidgetItem):
    """A cell that sorts by its number, shown formatted."""

    def __init__(self, value: float, text: str) -> None:
        super().__init__(text)
        self.value = value
        align = QtCore.Qt.AlignmentFlag
        self.setTextAlignment(align.AlignRight | align.AlignVCenter)

    def __lt__(self, other: QtWidgets.QTableWidgetItem) -> bool:
        if isinstance(other, _NumberItem):
            return self.value < other.value
        return super().__lt__(other)


class JointStatisticsTable(QtWidgets.QTableWidget):
    """One row per joint: index, name, vertex count (w > ε), total weight, largest
    weight and influence count (w > 0). The selected joint's row is selected."""

    def __init__(self, state: ViewerState, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(0, len(COLUMNS), parent)
        self.setObjectName("jointStatistics")
        self.state = state
        self.setHorizontalHeaderLabels(COLUMNS)
        self.setToolTip(
            "w > ε: vertices weighted more than ε; total: the joint's weights summed; "
            "influences: vertices with any weight on the joint (each costs that vertex an "
            "influence). Click a header to sort, a row to select the joint."
        )
        self.verticalHeader().hide()
        self.verticalHeader().setDefaultSectionSize(self.fontMetrics().height() + 6)
        self.setSelectionBehavior(QtWidgets.QAbstractItemView.SelectionBehavior.SelectRows)
        self.setSelectionMode(QtWidgets.QAbstractItemView.SelectionMode.SingleSelection)
        self.setEditTriggers(QtWidgets.QAbstractItemView.EditTrigger.NoEditTriggers)
        self.horizontalHeader().setSectionResizeMode(
            QtWidgets.QHeaderView.ResizeMode.ResizeToContents
        )
        self.horizontalHeader().setStretchLastSection(True)
        self.itemSelectionChanged.connect(self._row_selected)
        state.events.selected_joint.connect(self.show_selected)

    def show_statistics(self, statistics: JointStatistics, names: tuple[str, ...]) -> None:
        """Fill the rows from ``statistics``; a column the user sorted by stays sorted."""
        self.setSortingEnabled(False)  # or rows would move while being filled
        self.blockSignals(True)
        self.setRowCount(statistics.num_joints)
        for joint in range(statistics.num_joints):
            count = int(statistics.vertex_count[joint])
            total = float(statistics.total_weight[joint])
            largest = float(statistics.largest_weight[joint])
            influences = int(statistics.influence_count[joint])
            cells = (
                _NumberItem(joint, str(joint)),
                QtWidgets.QTableWidgetItem(names[joint]),
                _NumberItem(count, f"{count:,}"),
                _NumberItem(total, f"{total:.4g}"),
                _NumberItem(largest, f"{largest:.4g}"),
                _NumberItem(influences, f"{influences:,}"),
            )
            for column, cell in enumerate(cells):
                cell.setData(ROLE, joint)
                self.setItem(joint, column, cell)
        self.horizontalHeaderItem(2).setText(f"w > {statistics.epsilon:g}")
        self.blockSignals(False)
        self.setSortingEnabled(True)
        self.show_selected(self.state.selected_joint)

    def row_of(self, joint: int) -> int:
        """The table row showing ``joint`` (rows move when sorted)."""
        for row in range(self.rowCount()):
            if self.item(row, 0).data(ROLE) == joint:
                return row
        raise KeyError(joint)

    def show_selected(self, joint: int) -> None:
        if not 0 <= joint < self.rowCount():
            return
        self.blockSignals(True)
        self.selectRow(self.row_of(joint))
        self.blockSignals(False)

    def _row_selected(self) -> None:
        items = self.selectedItems()
        if items and self.state.rig is not None:
            self.state.select_joint(int(items[0].data(ROLE)))
