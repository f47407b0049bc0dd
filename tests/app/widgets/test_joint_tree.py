"""The joint tree on its own (no 3D view): hierarchy, selection both ways, keyboard."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from exporter_fixtures import rigid_parts, threejs_skins
from PySide6 import QtCore, QtGui, QtWidgets
from real_rigs import cached_rig

from app.model.state import ViewerState
from app.widgets.joint_tree import BINDING_TIP, NOT_A_JOINT_TIP, RIGID_PART_TIP, JointTree
from skeleton_core import Rig, load_rig

Qt = QtCore.Qt


@pytest.fixture
def tree(qtbot, models_dir: Path) -> JointTree:
    state = ViewerState()
    tree = JointTree(state)
    qtbot.addWidget(tree)
    tree.resize(260, 520)
    state.set_rig(cached_rig(str(models_dir / "Model1")))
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
    rig = cached_rig(str(model_base))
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
    other = cached_rig(str(models_dir / "Model3"))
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

    from app.widgets.joint_tree import NOT_A_JOINT_TIP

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
                assert NOT_A_JOINT_TIP not in item.toolTip(column)
            else:
                assert item.foreground(column).color() == greyed, rig.skeleton.names[joint]
                assert item.toolTip(column).endswith(f"\n{NOT_A_JOINT_TIP}")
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


# --- deep rigs: a Mixamo character twelve levels down ---------------------------------------


@pytest.fixture
def mixamo_tree(qtbot, tmp_path) -> JointTree:
    import exporter_fixtures

    state = ViewerState()
    tree = JointTree(state)
    qtbot.addWidget(tree.filter_box)
    qtbot.addWidget(tree)
    tree.resize(280, 900)
    state.set_rig(load_rig(exporter_fixtures.mixamo_character(tmp_path)))
    tree.show()
    qtbot.waitExposed(tree)
    return tree


def path_from_root(skeleton, joint: int) -> list[str]:
    names = []
    while joint >= 0:
        names.append(skeleton.names[joint])
        joint = skeleton.parents[joint]
    return names[::-1]


def test_the_deepest_names_keep_the_part_that_differs(mixamo_tree, shot):
    """At 280 px, twelve levels down, the name column still holds "LeftHandIndex4"
    (Qt's default indent left "..." from the fifth level down)."""
    tree = mixamo_tree
    skeleton = tree.state.rig.skeleton
    assert skeleton.depth.max() == 12
    metrics = tree.fontMetrics()
    for joint in np.flatnonzero(skeleton.depth >= 9):
        item = tree.item_for_joint(joint)
        tree.scrollToItem(item)
        rect = tree.visualRect(tree.indexFromItem(item, 0))
        tail = skeleton.names[joint].split(":")[-1]
        assert metrics.horizontalAdvance(tail) + 8 <= rect.width(), tail
    assert tree.grab().save(str(shot("tree_mixamo.png")))


def test_the_tooltip_is_the_path_from_the_root(mixamo_tree):
    skeleton = mixamo_tree.state.rig.skeleton
    tip = mixamo_tree.item_for_joint(skeleton.names.index("mixamorig:LeftHandIndex3")).toolTip(0)
    assert tip.split(" › ") == [
        "Armature",
        "mixamorig:Hips",
        "mixamorig:Spine",
        "mixamorig:Spine1",
        "mixamorig:Spine2",
        "mixamorig:LeftShoulder",
        "mixamorig:LeftArm",
        "mixamorig:LeftForeArm",
        "mixamorig:LeftHand",
        "mixamorig:LeftHandIndex1",
        "mixamorig:LeftHandIndex2",
        "mixamorig:LeftHandIndex3",
    ]
    for joint in range(skeleton.num_joints):
        path = mixamo_tree.item_for_joint(joint).toolTip(1).split("\n")[0]
        assert path.split(" › ") == path_from_root(skeleton, joint)


@pytest.mark.parametrize("text", ["index", "LEFTHANDTHUMB", "Foot", "mixamorig:Spine1", "zzz"])
def test_the_filter_keeps_the_matches_and_their_ancestors(qtbot, mixamo_tree, text):
    tree = mixamo_tree
    skeleton = tree.state.rig.skeleton
    qtbot.keyClicks(tree.filter_box, text)
    matches = {j for j, n in enumerate(skeleton.names) if text.lower() in n.lower()}
    expected = {a for j in matches for a in _ancestors_and_self(skeleton, j)}
    shown = tree.matching_joints()
    assert set(shown) == expected and len(shown) == len(expected)
    for joint in range(skeleton.num_joints):
        item = tree.item_for_joint(joint)
        assert item.isHidden() == (joint not in expected)
        assert item.font(0).bold() == (joint in matches)
        if joint in expected and joint not in matches:
            assert item.isExpanded(), "an ancestor is open on its matches"
    tree.filter_box.clear()
    assert sorted(tree.matching_joints()) == list(range(skeleton.num_joints))
    assert not any(tree.item_for_joint(j).font(0).bold() for j in range(skeleton.num_joints))


def _ancestors_and_self(skeleton, joint: int) -> list[int]:
    chain = []
    while joint >= 0:
        chain.append(joint)
        joint = int(skeleton.parents[joint])
    return chain


def test_the_filter_holds_when_another_rig_opens_and_arrows_walk_the_shown_rows(
    qtbot, mixamo_tree, models_dir
):
    tree = mixamo_tree
    tree.filter_box.setText("index")
    tree.setFocus()
    tree.state.select_joint(tree.state.rig.skeleton.names.index("mixamorig:LeftHandIndex1"))
    qtbot.keyClick(tree, Qt.Key.Key_Down)
    assert tree.state.rig.skeleton.names[tree.state.selected_joint].endswith("LeftHandIndex2")
    model1 = cached_rig(str(models_dir / "Model1"))
    tree.state.set_rig(model1)
    assert tree.matching_joints() == [], "no joint of Model1 is named like an index finger"
    tree.filter_box.setText("joint 1")
    names = model1.skeleton.names
    matches = [j for j, n in enumerate(names) if "joint 1" in n]
    assert len(matches) == 9  # joint 1 and joints 10..17
    expected = {a for j in matches for a in _ancestors_and_self(model1.skeleton, j)}
    assert set(tree.matching_joints()) == expected


# --- what a greyed node carries (glTF files) ------------------------------------------


def test_the_joint_tree_says_what_each_greyed_node_carries(qtbot, tmp_path):
    state = ViewerState()
    tree = JointTree(state)
    qtbot.addWidget(tree)
    expected = {}
    for path in (rigid_parts(tmp_path / "robot.glb"), threejs_skins(tmp_path / "j.glb", 3, True)):
        rig = load_rig(path)
        state.set_rig(rig)
        items = {}
        stack = [tree.topLevelItem(k) for k in range(tree.topLevelItemCount())]
        while stack:
            item = stack.pop()
            items[item.text(0)] = item.toolTip(0)
            stack += [item.child(k) for k in range(item.childCount())]
        expected.update({name: items[name] for name in items})
    assert RIGID_PART_TIP in expected["Head"] and RIGID_PART_TIP in expected["Pedestal"]
    assert NOT_A_JOINT_TIP in expected["Armature"] and NOT_A_JOINT_TIP in expected["scene"]
    assert BINDING_TIP in expected["j1 (skin 2)"]
    assert RIGID_PART_TIP not in expected["j0"] and NOT_A_JOINT_TIP not in expected["j0"]


# --- the Lock column (paint mode) ---------------------------------------------------


@pytest.fixture
def painting(tree):
    """The tree bound to a brush's settings: (tree, settings)."""
    from app.model.paint import PaintSettings

    settings = PaintSettings()
    tree.bind_paint(settings)
    return tree, settings


def check_indicator(tree, item) -> QtCore.QPoint:
    """The centre of the Lock column's check box of ``item``, where the style draws it."""
    from app.widgets.joint_tree import LOCK_COLUMN

    tree.scrollToItem(item)
    option = QtWidgets.QStyleOptionViewItem()
    tree.initViewItemOption(option)
    option.rect = tree.visualRect(tree.indexFromItem(item, LOCK_COLUMN))
    option.features |= QtWidgets.QStyleOptionViewItem.ViewItemFeature.HasCheckIndicator
    element = QtWidgets.QStyle.SubElement.SE_ItemViewItemCheckIndicator
    return tree.style().subElementRect(element, option, tree).center()


def locked_rows(tree) -> list[int]:
    from app.widgets.joint_tree import LOCK_COLUMN

    checked = QtCore.Qt.CheckState.Checked
    return sorted(joint_of(i) for i in all_items(tree) if i.checkState(LOCK_COLUMN) == checked)


def test_the_lock_column_shows_in_paint_mode_only(tree, painting):
    from app.widgets.joint_tree import LOCK_COLUMN

    _, settings = painting
    assert tree.headerItem().text(LOCK_COLUMN) == "Lock"
    assert tree.isColumnHidden(LOCK_COLUMN)
    settings.active = True
    assert not tree.isColumnHidden(LOCK_COLUMN)
    settings.active = False
    assert tree.isColumnHidden(LOCK_COLUMN)


def test_the_lock_column_shows_the_settings_locks(tree, painting, models_dir):
    _, settings = painting
    assert locked_rows(tree) == []
    settings.locked = (3, 14)
    assert locked_rows(tree) == [3, 14]
    settings.toggle_lock(3)
    assert locked_rows(tree) == [14]
    tree.state.set_rig(cached_rig(str(models_dir / "Model2")))  # rebuilt rows keep them
    assert locked_rows(tree) == [14]


def test_clicking_a_lock_locks_that_joint_and_keeps_the_selection(qtbot, tree, painting):
    _, settings = painting
    settings.active = True
    tree.state.select_joint(13)
    item = next(i for i in all_items(tree) if joint_of(i) == 14)
    for expected in ((14,), ()):
        qtbot.mouseClick(
            tree.viewport(), Qt.MouseButton.LeftButton, pos=check_indicator(tree, item)
        )
        assert settings.locked == expected
        assert locked_rows(tree) == list(expected)
        assert tree.state.selected_joint == 13  # still the joint being painted
