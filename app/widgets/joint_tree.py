"""The joint hierarchy as a tree: one row per joint, showing its name and index.

Nodes that are not joints of the skin (``skeleton.is_joint`` False: a glTF ancestor
such as a Z_UP or Armature node) are greyed, with a tooltip saying why, but stay
selectable and editable: rotating one moves every joint below it.

Deep rigs (a Mixamo hand is twelve levels down) get a narrow indent, names elided at
the left (``…:LeftHandIndex3`` keeps the part that differs), the full path from the
root in each row's tooltip, and a filter box (``filter_box``, placed by the window)
that narrows the tree to the joints whose names match, with their ancestors, as
Blender's outliner does.

In weight paint mode (``PaintSettings.active``) a third column, Lock, holds a check box
per joint bound both ways to ``PaintSettings.locked``: the joints the brush never
changes (Blender's vertex-group lock).
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from app.model.paint import PaintSettings
from app.model.state import ViewerState

JOINT_ROLE = QtCore.Qt.ItemDataRole.UserRole
NOT_A_JOINT_TIP = "not a joint of the skin: moves its children, has no weights"
# A non-joint node with weight: a glTF mesh node whose part moves rigidly with it, or a
# binding node of ours ("j1 (skin 2)") holding one skin's own bind matrix of its parent.
RIGID_PART_TIP = "not a joint of a skin: a mesh part moves rigidly with it (weight 1)"
BINDING_TIP = (
    "not a file node: moves exactly with its parent joint, binding one skin's vertices "
    "with that skin's own bind matrix"
)
# Each level's indent, in pixels: at most this (Qt's default of 20 spends 240 px on a
# Mixamo fingertip), and less on deep rigs, so the deepest rows' indents take no more
# than INDENT_SHARE of the tree's width, down to INDENT_MIN_PX.
INDENT_MAX_PX, INDENT_MIN_PX, INDENT_SHARE = 14, 6, 0.35
PATH_SEPARATOR = " › "
LOCK_COLUMN = 2
LOCK_TIP = "locked: the weight brush leaves this joint's weights as they are"


class JointTree(QtWidgets.QTreeWidget):
    """Mirrors the skeleton of ``state.rig``; the current row is the selected joint.
    Bound to a brush (``bind_paint``), the Lock column shows and edits its locked
    joints in paint mode."""

    def __init__(self, state: ViewerState, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        self.state = state
        self.paint: PaintSettings | None = None
        self.setObjectName("jointTree")
        self.setHeaderLabels(["Joint", "Index", "Lock"])
        self.headerItem().setToolTip(LOCK_COLUMN, LOCK_TIP)
        self.setSelectionMode(QtWidgets.QAbstractItemView.SelectionMode.SingleSelection)
        self.setUniformRowHeights(True)
        self.setAlternatingRowColors(True)
        self.setIndentation(INDENT_MAX_PX)
        self.setTextElideMode(QtCore.Qt.TextElideMode.ElideLeft)
        header = self.header()
        header.setStretchLastSection(False)
        header.setSectionResizeMode(0, QtWidgets.QHeaderView.ResizeMode.Stretch)
        for column in (1, LOCK_COLUMN):
            header.setSectionResizeMode(column, QtWidgets.QHeaderView.ResizeMode.ResizeToContents)
        header.setMinimumSectionSize(24)
        self.filter_box = QtWidgets.QLineEdit()
        self.filter_box.setObjectName("jointFilter")
        self.filter_box.setPlaceholderText("Filter joints by name")
        self.filter_box.setClearButtonEnabled(True)
        self.filter_box.setToolTip(
            "Show only the joints whose names contain this text (any case), with their ancestors"
        )
        self.filter_box.textChanged.connect(self.set_filter)
        self._items: list[QtWidgets.QTreeWidgetItem] = []
        self.currentItemChanged.connect(self._on_current_item_changed)
        state.events.rig.connect(self._rebuild)
        state.events.selected_joint.connect(self._show_selection)
        self.itemChanged.connect(self._lock_edited)
        self.setColumnHidden(LOCK_COLUMN, True)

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
        paths: list[str] = [""] * skeleton.num_joints
        for joint in skeleton.order:  # parents first, so every parent item exists
            parent = skeleton.parents[joint]
            owner = self._items[parent] if parent >= 0 else self.invisibleRootItem()
            name = skeleton.names[joint]
            item = QtWidgets.QTreeWidgetItem(owner, [name, str(joint)])
            item.setData(0, JOINT_ROLE, int(joint))
            item.setTextAlignment(1, QtCore.Qt.AlignmentFlag.AlignRight)
            paths[joint] = f"{paths[parent]}{PATH_SEPARATOR}{name}" if parent >= 0 else name
            tip = paths[joint]
            if not skeleton.is_joint[joint]:
                tip += f"\n{self._not_a_joint_tip(joint)}"
                for column in (0, 1):
                    item.setForeground(column, greyed)
            for column in (0, 1):
                item.setToolTip(column, tip)
            item.setFlags(item.flags() | QtCore.Qt.ItemFlag.ItemIsUserCheckable)
            item.setCheckState(LOCK_COLUMN, QtCore.Qt.CheckState.Unchecked)
            item.setToolTip(LOCK_COLUMN, LOCK_TIP)
            self._items[joint] = item
        self.expandAll()
        self.blockSignals(False)
        self._show_locks()
        self._fit_indent()
        self.set_filter(self.filter_box.text())
        self._show_selection(self.state.selected_joint)

    def _not_a_joint_tip(self, joint: int) -> str:
        rig = self.state.rig
        if not rig.weighted_joints[joint]:
            return NOT_A_JOINT_TIP
        sources = rig.source_nodes
        return BINDING_TIP if sources is not None and sources[joint] < 0 else RIGID_PART_TIP

    def _fit_indent(self) -> None:
        depth = int(self.state.rig.skeleton.depth.max()) if self.state.rig is not None else 0
        share = INDENT_SHARE * self.viewport().width() / max(depth, 1)
        self.setIndentation(int(min(INDENT_MAX_PX, max(INDENT_MIN_PX, share))))

    def resizeEvent(self, event: QtGui.QResizeEvent) -> None:
        super().resizeEvent(event)
        self._fit_indent()

    # --- filter ------------------------------------------------------------------

    def set_filter(self, text: str) -> None:
        """Show the joints whose names contain ``text`` (ignoring case) and their
        ancestors; all joints when it is empty. The matches are shown in bold."""
        if self.state.rig is None or not self._items:
            return
        skeleton = self.state.rig.skeleton
        wanted = text.strip().casefold()
        matches = [bool(wanted) and wanted in name.casefold() for name in skeleton.names]
        shown = [not wanted or m for m in matches]
        for joint in reversed(skeleton.order):  # children first: a match shows its parents
            parent = skeleton.parents[joint]
            if shown[joint] and parent >= 0:
                shown[parent] = True
        for joint, item in enumerate(self._items):
            item.setHidden(not shown[joint])
            font = item.font(0)
            font.setBold(matches[joint])
            item.setFont(0, font)
        if wanted:
            self.expandAll()
        current = self.currentItem()
        if current is not None and not current.isHidden():
            self.scrollToItem(current)

    def matching_joints(self) -> list[int]:
        """The joints the filter shows, in row order (every joint without a filter)."""
        shown = []
        iterator = QtWidgets.QTreeWidgetItemIterator(
            self, QtWidgets.QTreeWidgetItemIterator.IteratorFlag.NotHidden
        )
        while iterator.value() is not None:
            shown.append(int(iterator.value().data(0, JOINT_ROLE)))
            iterator += 1
        return shown

    # --- locks (paint mode) ---------------------------------------------------------

    def bind_paint(self, paint: PaintSettings) -> None:
        """Show the Lock column while ``paint.active``, its checks ``paint.locked``."""
        self.paint = paint
        paint.events.active.connect(self._show_lock_column)
        paint.events.locked.connect(self._show_locks)
        self._show_lock_column(paint.active)
        self._show_locks()

    def _show_lock_column(self, active: bool) -> None:
        self.setColumnHidden(LOCK_COLUMN, not active)

    def _show_locks(self, *_) -> None:
        """Check the rows of the locked joints, uncheck the others."""
        locked = set(self.paint.locked) if self.paint is not None else set()
        blocked = self.blockSignals(True)
        for joint, item in enumerate(self._items):
            checked = (
                QtCore.Qt.CheckState.Checked if joint in locked else QtCore.Qt.CheckState.Unchecked
            )
            item.setCheckState(LOCK_COLUMN, checked)
        self.blockSignals(blocked)

    def _lock_edited(self, item: QtWidgets.QTreeWidgetItem, column: int) -> None:
        if column != LOCK_COLUMN or self.paint is None:
            return
        joint = int(item.data(0, JOINT_ROLE))
        checked = item.checkState(LOCK_COLUMN) == QtCore.Qt.CheckState.Checked
        if checked != (joint in self.paint.locked):
            self.paint.toggle_lock(joint)

    # --- selection ---------------------------------------------------------------

    def _show_selection(self, joint: int) -> None:
        if 0 <= joint < len(self._items) and self.currentItem() is not self._items[joint]:
            self.setCurrentItem(self._items[joint])
            self.scrollToItem(self._items[joint])

    def _on_current_item_changed(self, current, _previous) -> None:
        if current is not None:
            self.state.select_joint(current.data(0, JOINT_ROLE))
