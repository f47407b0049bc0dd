"""The joint tree on its own (no 3D view): hierarchy, selection both ways, keyboard."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from app.joint_tree import JointTree
from app.state import ViewerState
from skeleton_core import Rig, load_rig

Qt = QtCore.Qt


@functools.cache
def _load(path: str) -> Rig:
    return load_rig(path)


@pytest.fixture
def tree(qtbot, models_dir: Path) -> JointTree:
    state = ViewerState()
    tree = JointTree(state)
    qtbot.addWidget(tree)
    tree.resize(260, 520)
    state.set_rig(_load(str(models_dir / "Model1")))
    tree.show()
    qtbot.waitExposed(tree)
    return tree


def all_items(tree: QtWidgets.QTreeWidget) -> list[QtWidgets.QTreeWidgetItem]:
    items = []
    iterator = QtWidgets.QTreeWidgetItemIterator(tree)
    while iterator.value() is not None:
        items.append(iterator.value())
        iterator += 1
    return items


def joint_of(item: QtWidgets.QTreeWidgetItem) -> int:
    """The joint a row stands for, read from what the row shows: its index column."""
    return int(item.text(1))


def test_tree_mirrors_the_hierarchy(qtbot, model_base):
    state = ViewerState()
    tree = JointTree(state)
    qtbot.addWidget(tree)
    rig = _load(str(model_base))
    state.set_rig(rig)
    skeleton = rig.skeleton
    items = all_items(tree)
    assert len(items) == skeleton.num_joints, "one row per joint"
    assert sorted(joint_of(item) for item in items) == list(range(skeleton.num_joints))
    assert tree.topLevelItemCount() == 1
    for item in items:
        joint = joint_of(item)
        assert item.text(0) == skeleton.names[joint]
        parent = item.parent()
        expected_parent = skeleton.parents[joint]
        if expected_parent < 0:
            assert parent is None
        else:
            assert parent is not None and joint_of(parent) == expected_parent
        children = sorted(joint_of(item.child(k)) for k in range(item.childCount()))
        assert children == sorted(np.flatnonzero(skeleton.parents == joint).tolist())
        if item.childCount():
            assert item.isExpanded(), f"joint {joint} is collapsed"
    assert tree.headerItem().text(0).lower().startswith("joint")
    assert "index" in tree.headerItem().text(1).lower()


def test_the_tree_shows_the_selected_joint(tree):
    state = tree.state
    assert joint_of(tree.currentItem()) == state.selected_joint
    for joint in (13, 0, 17, 7):
        state.select_joint(joint)
        assert joint_of(tree.currentItem()) == joint
        assert [joint_of(item) for item in tree.selectedItems()] == [joint]


def test_choosing_a_row_selects_the_joint(tree):
    state = tree.state
    for joint in (14, 3, 9):
        item = next(i for i in all_items(tree) if joint_of(i) == joint)
        tree.setCurrentItem(item)
        assert state.selected_joint == joint


def test_clicking_a_row_selects_the_joint(qtbot, tree):
    state = tree.state
    item = next(i for i in all_items(tree) if joint_of(i) == 10)
    tree.scrollToItem(item)
    rect = tree.visualItemRect(item)
    assert rect.isValid()
    qtbot.mouseClick(tree.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
    assert state.selected_joint == 10


def test_down_and_up_arrows_walk_the_rows(qtbot, tree):
    state = tree.state
    tree.setFocus()
    order = [joint_of(item) for item in all_items(tree)]  # rows top to bottom
    start = order.index(state.selected_joint)
    for step in range(1, 6):
        qtbot.keyClick(tree, Qt.Key.Key_Down)
        assert state.selected_joint == order[start + step]
    qtbot.keyClick(tree, Qt.Key.Key_Up)
    assert state.selected_joint == order[start + 4]
    qtbot.keyClick(tree, Qt.Key.Key_End)
    assert state.selected_joint == order[-1]
    qtbot.keyClick(tree, Qt.Key.Key_Home)
    assert state.selected_joint == order[0]


def test_a_new_rig_rebuilds_the_rows(tree, models_dir):
    state = tree.state
    state.select_joint(16)
    other = _load(str(models_dir / "Model3"))
    state.set_rig(other)
    items = all_items(tree)
    assert len(items) == other.num_joints
    assert joint_of(tree.currentItem()) == state.selected_joint
    for item in items:
        assert item.text(0) == other.skeleton.names[joint_of(item)]


def test_tree_with_names_and_shuffled_file_order(qtbot):
    """Parents may come after their children in the file; names are shown as given."""
    from skeleton_core import Mesh, Skeleton

    parents = [2, -1, 1, 2, 0]
    names = ["hand", "hips", "spine", "head", "finger"]
    skeleton = Skeleton(np.eye(5, 3), parents, names)
    mesh = Mesh(np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]))
    weights = np.zeros((3, 5))
    weights[:, 0] = 1.0
    state = ViewerState()
    tree = JointTree(state)
    qtbot.addWidget(tree)
    state.set_rig(Rig(skeleton, mesh, weights, "toy"))
    top = tree.topLevelItem(0)
    assert (top.text(0), joint_of(top)) == ("hips", 1)
    spine = top.child(0)
    assert (spine.text(0), joint_of(spine)) == ("spine", 2)
    assert sorted(spine.child(k).text(0) for k in range(spine.childCount())) == ["hand", "head"]
    hand = next(spine.child(k) for k in range(2) if spine.child(k).text(0) == "hand")
    assert hand.child(0).text(0) == "finger"
    assert state.selected_joint == 2
    assert tree.currentItem() is spine


# --- nodes that are not joints of the skin (glTF ancestors) --------------------------------


def test_non_joint_nodes_are_greyed_with_a_tooltip_but_selectable(qtbot, shot):
    from handmade_rigs import carrier_rig

    from app.joint_tree import NOT_A_JOINT_TIP

    state = ViewerState()
    tree = JointTree(state)
    qtbot.addWidget(tree)
    tree.resize(260, 200)
    rig = carrier_rig()
    state.set_rig(rig)
    tree.show()
    qtbot.waitExposed(tree)
    greyed = tree.palette().color(QtGui.QPalette.ColorGroup.Disabled, QtGui.QPalette.ColorRole.Text)
    normal = tree.palette().color(QtGui.QPalette.ColorRole.Text)
    assert greyed != normal, "the style has no distinct disabled text colour"
    rows = {joint_of(item): item for item in all_items(tree)}
    for joint, item in rows.items():
        for column in (0, 1):
            if rig.skeleton.is_joint[joint]:
                assert item.data(column, Qt.ItemDataRole.ForegroundRole) is None
                assert item.toolTip(column) == ""
            else:
                assert item.foreground(column).color() == greyed, rig.skeleton.names[joint]
                assert item.toolTip(column) == NOT_A_JOINT_TIP
    assert "no weights" in NOT_A_JOINT_TIP and "children" in NOT_A_JOINT_TIP
    # Greyed, not disabled: a carrier row can be chosen like any other.
    assert state.selected_joint == 2, "the first joint of the skin is selected at first"
    for joint in (0, 1):
        item = rows[joint]
        assert item.flags() & Qt.ItemFlag.ItemIsEnabled
        assert item.flags() & Qt.ItemFlag.ItemIsSelectable
        qtbot.mouseClick(
            tree.viewport(), Qt.MouseButton.LeftButton, pos=tree.visualItemRect(item).center()
        )
        assert state.selected_joint == joint
        assert tree.currentItem() is item
    assert tree.grab().save(str(shot("tree_carriers.png")))
