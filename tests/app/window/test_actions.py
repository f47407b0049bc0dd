"""The action table: menus, shortcuts and the F1 list come from it, and match the README."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from conftest import PROJECT_ROOT
from PySide6 import QtCore, QtGui

from app.window import actions

PORTABLE = QtGui.QKeySequence.SequenceFormat.PortableText
NATIVE = QtGui.QKeySequence.SequenceFormat.NativeText


def readme_shortcut_rows() -> list[tuple[str, str]]:
    """(key, action) for each row of the table under the README's "### Shortcuts"."""
    text = (PROJECT_ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("\n### Shortcuts\n", 1)[1].splitlines()
    start = next(i for i, line in enumerate(section) if line.startswith("|"))
    table = list(itertools.takewhile(lambda line: line.startswith("|"), section[start:]))
    cells = [[cell.strip() for cell in row.strip().strip("|").split("|")] for row in table]
    assert cells[0] == ["key", "action"] and set("".join(cells[1])) <= set("-:")
    assert all(len(row) == 2 for row in cells), cells
    return [(key, action) for key, action in cells[2:]]


def keys_of(row_keys: str) -> list[str]:
    """The key sequences a row names: "Ctrl+S / Ctrl+Shift+S", "Ctrl+Shift+Z, Ctrl+Y"."""
    return [key for part in row_keys.split(" / ") for key in part.split(", ")]


def test_the_readme_table_is_read_whole():
    rows = readme_shortcut_rows()
    assert rows[0] == ("Ctrl+O", "open a rig")
    assert rows[-1] == ("F1", "list the shortcuts")
    assert len(rows) > 10


def test_the_f1_list_has_the_readme_rows(qapp):
    assert actions.help_rows(text_format=PORTABLE) == readme_shortcut_rows()


def test_the_table_is_consistent(qapp):
    table = list(actions.all_actions())
    bound = [s.toString(PORTABLE) for a in table for s in actions.key_sequences(a)]
    assert len(bound) == len(set(bound)), f"a shortcut bound twice: {sorted(bound)}"
    for action in table:
        assert bool(action.shortcuts) == bool(action.help), action  # listed iff bound
    for _title, entries in actions.MENUS:
        first = next(entry for entry in entries if isinstance(entry, actions.Action))
        assert not first.same_row, "a row cannot continue from another menu"


def test_f1_lists_every_shortcut_the_window_binds(qtbot, make_window, sample_base, dialogs):
    window = make_window(sample_base)
    bound = {
        sequence.toString(NATIVE)
        for action in window.findChildren(QtGui.QAction)
        for sequence in action.shortcuts()
        if not sequence.isEmpty()
    }
    assert {"Ctrl+Shift+O", "Ctrl+S", "Ctrl+Shift+S", "Ctrl+E", "Ctrl+I", "F1"} <= bound
    qtbot.keyClick(window, QtCore.Qt.Key.Key_F1)
    assert [(kind, title) for kind, title, _ in dialogs] == [("information", "Keyboard shortcuts")]
    text = dialogs.pop()[2]
    assert text == actions.help_text()
    listed = []
    for line in text.splitlines()[:-1]:
        keys, help_line = line.split("  ", 1)
        assert help_line.strip()
        listed.extend(keys_of(keys))
    assert sorted(listed) == sorted(bound), "F1 must list exactly the shortcuts bound"
    assert "click the skin" in text.splitlines()[-1]


def test_the_menus_hold_the_table(make_window):
    window = make_window()
    menus = {
        action.text(): [entry.text() for entry in action.menu().actions()]
        for action in window.menuBar().actions()
    }
    for title, entries in actions.MENUS:
        shown = [text for text in menus[title] if text]  # separators have no text
        for entry in entries:
            if isinstance(entry, actions.Action | actions.Submenu):
                assert entry.text in shown, f"{entry.text} missing from {title}"
    assert "History" in menus["&View"]
    assert set(window.menu_actions) == set(actions.all_actions())


@pytest.mark.parametrize("name", ["Reset &Joint", "Reset &Pose"])
def test_triggering_a_menu_action_runs_its_slot_without_its_checked_flag(
    make_window, models_dir, name
):
    window = make_window(models_dir / "Model1")
    window.select_joint(13)
    window.rotation_editor.spin_boxes[0].setValue(30.0)
    window.select_joint(0)
    window.rotation_editor.spin_boxes[2].setValue(-20.0)
    window.select_joint(13)
    (action,) = [q for spec, q in window.menu_actions.items() if spec.text == name]
    action.trigger()
    pose = window.state.pose
    assert not np.any(pose[13])  # the selected joint, not joint False == 0
    assert np.any(pose[0]) == (name == "Reset &Joint")


def test_open_recent_lists_the_rigs_opened(make_window, sample_base, models_dir):
    window = make_window(sample_base)
    assert window.open_rig(models_dir / "Model2")
    recent = next(
        action.menu()
        for action in window.menuBar().actions()[0].menu().actions()
        if action.menu() is not None
    )
    recent.aboutToShow.emit()
    assert [action.text() for action in recent.actions()] == [
        str(models_dir / "Model2"),
        str(sample_base),
    ]
    recent.aboutToShow.emit()  # filled afresh each time, not appended to
    assert len(recent.actions()) == 2
