"""The joint hierarchy as a tree: one row per joint, showing its name and index.

Nodes that are not joints of the skin (``skeleton.is_joint`` False: a glTF ancestor
such as a Z_UP or Armature node) are greyed, with a tooltip saying why, but stay
selectable and editable: rotating one moves every joint below it.
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from app.state import ViewerState

JOINT_ROLE = QtCore.Qt.ItemDataRole.UserRole
NOT_A_JOINT_TIP = "not a joint of the skin: moves its children, has no weights"
# A non-joint node with weight: a glTF mesh node whose part moves rigidly with it, or a
# binding node of ours ("j1 (skin 2)") holding one skin's own bind matrix of its parent.
RIGID_PART_TIP = "not a joint of a skin: a mesh part moves rigidly with it (weight 1)"
BINDING_TIP = (
    "not a file node: moves exactly with its parent joint, binding one skin's vertices "
    "with that skin's own bind matrix"
)


class JointTree(QtWidgets.QTreeWidget):
    """Mirrors the skeleton of ``state.rig``; the current row is the selected joint."""

    def __init__(self, state: ViewerState, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        self.state = state
        self.setObjectName("jointTree")
        self.setHeaderLabels(["Joint", "Index"])
        self.setSelectionMode(QtWidgets.QAbstractItemView.SelectionMode.SingleSelection)
        self.setUniformRowHeights(True)
        self.setAlternatingRowColors(True)
        header = self.header()
        header.setStretchLastSection(False)
        header.setSectionResizeMode(0, QtWidgets.QHeaderView.ResizeMode.Stretch)
        header.setSectionResizeMode(1, QtWidgets.QHeaderView.ResizeMode.ResizeToContents)
        self._items: list[QtWidgets.QTreeWidgetItem] = []
        self.currentItemChanged.connect(self._on_current_item_changed)
        state.rig_changed.connect(self._rebuild)
        state.selection_changed.connect(self._show_selection)

    def item_for_joint(self, joint: int) -> QtWidgets.QTreeWidgetItem:
        return self._items[joint]

    def _rebuild(self) -> None:
        skeleton = self.state.rig.skeleton
        self.blockSignals(True)
        self.clear()
        self._items = [None] * skeleton.num_joints  # type: ignore[list-item]
        greyed = self.palette().brush(
            QtGui.QPalette.ColorGroup.Disabled, QtGui.QPalette.ColorRole.Text
        )
        for joint in skeleton.order:  # parents first, so every parent item exists
            parent = skeleton.parents[joint]
            owner = self._items[parent] if parent >= 0 else self.invisibleRootItem()
            item = QtWidgets.QTreeWidgetItem(owner, [skeleton.names[joint], str(joint)])
            item.setData(0, JOINT_ROLE, int(joint))
            item.setTextAlignment(1, QtCore.Qt.AlignmentFlag.AlignRight)
            if not skeleton.is_joint[joint]:
                for column in (0, 1):
                    item.setForeground(column, greyed)
                    item.setToolTip(column, self._not_a_joint_tip(joint))
            self._items[joint] = item
        self.expandAll()
        self.blockSignals(False)
        self._show_selection(self.state.selected_joint)

    def _not_a_joint_tip(self, joint: int) -> str:
        rig = self.state.rig
        if not rig.weighted_joints[joint]:
            return NOT_A_JOINT_TIP
        sources = rig.source_nodes
        return BINDING_TIP if sources is not None and sources[joint] < 0 else RIGID_PART_TIP

    def _show_selection(self, joint: int) -> None:
        if 0 <= joint < len(self._items) and self.currentItem() is not self._items[joint]:
            self.setCurrentItem(self._items[joint])
            self.scrollToItem(self._items[joint])

    def _on_current_item_changed(self, current, _previous) -> None:
        if current is not None:
            self.state.select_joint(current.data(0, JOINT_ROLE))
