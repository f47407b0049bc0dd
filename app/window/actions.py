"""The window's actions, each declared once: menu, text, shortcuts, slot and F1 help line.

``build_menus`` makes the menu bar and its shortcuts from ``MENUS``, and ``help_text``
makes the F1 "Keyboard shortcuts" list from the same table, so no shortcut can be
bound without being listed. The README's shortcut table lists the same rows (a test
compares them).
"""

from __future__ import annotations

import functools
from collections.abc import Iterator
from dataclasses import dataclass

from PySide6 import QtCore, QtGui, QtWidgets

from app.model.state import PREVIOUS_WEIGHTS, DisplayMode
from skeleton_core.weights import REPAIRS

Key = QtGui.QKeySequence.StandardKey
Shortcut = str | QtGui.QKeySequence.StandardKey
NATIVE = QtGui.QKeySequence.SequenceFormat.NativeText


@dataclass(frozen=True)
class Action:
    """One menu entry. ``slot`` is a dotted path from the window ("save_pose",
    "document.save_pose", "viewport.view"), called with ``args`` when triggered.

    ``help`` is its line in the F1 list; ``same_row`` puts it on the row of the
    action before, keys and help each joined by " / " ("Ctrl+S / Ctrl+Shift+S").
    ``group`` makes it checkable, one of a named set of choices of which one is
    checked (the window keeps the check where its state is: ``group_actions``).
    """

    text: str
    slot: str
    shortcuts: tuple[Shortcut, ...] = ()
    help: str = ""
    args: tuple = ()
    same_row: bool = False
    group: str = ""


@dataclass(frozen=True)
class Submenu:
    """A submenu: the window fills it each time it opens (``window.<fill>(menu)``), or
    it holds fixed ``entries``."""

    text: str
    fill: str = ""
    entries: tuple[Action, ...] = ()


@dataclass(frozen=True)
class DockToggle:
    """The show / hide action of the dock widget at ``window.<dock>``."""

    dock: str


SEPARATOR = "-"


def repair_action(repair) -> Action:
    """The Weights menu's entry of a ``skeleton_core.weights.Repair``: a repair with
    parameters asks for them first ("…", ``WeightEditing.choose_<name>``)."""
    if repair.parameters:
        return Action(f"{repair.menu_text}…", f"weights.choose_{repair.name}")
    return Action(repair.menu_text, f"weights.{repair.name}")


Entry = Action | Submenu | DockToggle | str

# Undo and redo come from the undo stack, whose actions follow it (enabled, "Undo Rotate …").
_STACK_ACTIONS = {
    "undo_stack.undo": QtGui.QUndoStack.createUndoAction,
    "undo_stack.redo": QtGui.QUndoStack.createRedoAction,
}

MENUS: tuple[tuple[str, tuple[Entry, ...]], ...] = (
    (
        "&File",
        (
            Action("&Open Rig…", "choose_rig", (Key.Open,), "open a rig"),
            Submenu("Open &Recent", "fill_recent_menu"),
            SEPARATOR,
            Action("Open &Pose…", "document.choose_pose", ("Ctrl+Shift+O",), "open a pose"),
            Action("&Save Pose", "document.save_pose", (Key.Save,), "save the pose"),
            Action(
                "Save Pose &As…",
                "document.save_pose_as",
                ("Ctrl+Shift+S",),
                "save it as",
                same_row=True,
            ),
            SEPARATOR,
            Action("Open &Clip…", "clips.choose_clip"),
            Action("Save C&lip", "clips.save_clip"),
            Action("Save Clip &As…", "clips.save_clip_as"),
            SEPARATOR,
            Action(
                "&Export Posed Mesh…",
                "exports.choose_export",
                ("Ctrl+E",),
                "export the posed mesh",
            ),
            Action(
                "Save &Image…", "exports.choose_image", ("Ctrl+I",), "save an image of the view"
            ),
            Action(
                "Export &Movie…",
                "exports.choose_movie",
                ("Ctrl+Shift+E",),
                "export the clip as a movie",
            ),
            SEPARATOR,
            Action("&Quit", "close", (Key.Quit,), "quit"),
        ),
    ),
    (
        "&Edit",
        (
            Action("&Undo", "undo_stack.undo", (Key.Undo,), "undo"),
            Action("&Redo", "undo_stack.redo", ("Ctrl+Shift+Z", "Ctrl+Y"), "redo"),
            SEPARATOR,
            Action("Reset &Joint", "pose_editing.reset_joint", ("Ctrl+R",), "reset the joint"),
            Action(
                "Reset &Pose",
                "pose_editing.reset_pose",
                ("Ctrl+Shift+R",),
                "reset the whole pose",
                same_row=True,
            ),
        ),
    ),
    (
        "&View",
        (
            Action(
                "Toggle &Skeleton / Mesh",
                "toggle_skeleton",
                ("S",),
                "toggle skeleton / mesh (as in the 6.837 program)",
            ),
            Action(
                "Toggle &Weights",
                "toggle_weights",
                ("W",),
                "toggle the weights of the selected joint",
            ),
            Action(
                "Toggle &Difference",
                "toggle_display",
                ("D",),
                "toggle the difference from the reference method",
                (DisplayMode.DIFFERENCE,),
            ),
            Action(
                "Toggle &Area Change",
                "toggle_display",
                ("A",),
                "toggle the area change map",
                (DisplayMode.AREA_CHANGE,),
            ),
            SEPARATOR,
            Action(
                "&Reset View", "viewport.view", ("R",), "reset the view (fit the model)", ("reset",)
            ),
            Action("&Front", "viewport.view", ("1",), "front", ("front",)),
            Action("S&ide", "viewport.view", ("3",), "side", ("side",), same_row=True),
            Action("&Top", "viewport.view", ("7",), "top view", ("top",), same_row=True),
            Submenu(
                "&Up Axis",
                entries=(
                    Action("&Y (glTF)", "choose_up_axis", args=("y",), group="up_axis"),
                    Action("&Z", "choose_up_axis", args=("z",), group="up_axis"),
                ),
            ),
            SEPARATOR,
            DockToggle("history_dock"),
        ),
    ),
    (
        "&Skinning",
        (
            Action(
                "&Linear Blend (LBS)",
                "skinning.choose_method",
                ("Ctrl+1",),
                "skin by LBS",
                ("lbs",),
                group="skinning",
            ),
            Action(
                "&Dual Quaternion (DQS)",
                "skinning.choose_method",
                ("Ctrl+2",),
                "DQS",
                ("dqs",),
                same_row=True,
                group="skinning",
            ),
            Action(
                "&Centres of Rotation (CoR)",
                "skinning.choose_method",
                ("Ctrl+3",),
                "CoR",
                ("cor",),
                same_row=True,
                group="skinning",
            ),
            SEPARATOR,
            Action(
                "Compare with L&BS", "skinning.choose_reference", args=("lbs",), group="reference"
            ),
            Action(
                "Compare with D&QS", "skinning.choose_reference", args=("dqs",), group="reference"
            ),
            Action(
                "Compare with C&oR", "skinning.choose_reference", args=("cor",), group="reference"
            ),
            Action(
                "Compare with the &Weights Before",
                "skinning.choose_reference",
                args=(PREVIOUS_WEIGHTS,),
                group="reference",
            ),
        ),
    ),
    (
        "&Animation",
        (
            Action("&Play / Pause", "playback.toggle_playing", ("Space",), "play / pause"),
            Action("Previous &Frame", "playback.step", (",",), "one frame back (30 fps)", (-1,)),
            Action("&Next Frame", "playback.step", (".",), "one frame forward", (1,)),
            SEPARATOR,
            Action("Set &Key", "clips.set_key", ("K",), "key the pose at the current time"),
            Action("&Delete Key", "clips.delete_key", ("Shift+K",), "delete the key there"),
            SEPARATOR,
            DockToggle("timeline_dock"),
        ),
    ),
    (
        "&Weights",
        (
            *(repair_action(repair) for repair in REPAIRS),
            SEPARATOR,
            Action("&Automatic Weights", "weights.automatic.whole_skin"),
            Action("Automatic Weights on &Highlighted Vertices", "weights.automatic.highlighted"),
            SEPARATOR,
            Action("&Paint", "toggle_paint", ("P",), "weight paint mode: drag on the skin"),
            Action("Brush &Radius", "focus_brush", ("F",), "the brush's radius", ("radius",)),
            Action(
                "Brush S&trength",
                "focus_brush",
                ("Shift+F",),
                "the brush's strength",
                ("strength",),
                same_row=True,
            ),
            SEPARATOR,
            Action("&Save Weights As…", "weights.save_weights_as"),
            SEPARATOR,
            DockToggle("diagnostics_dock"),
        ),
    ),
    (
        "&Help",
        (Action("&Keyboard Shortcuts", "show_shortcuts", ("F1",), "list the shortcuts"),),
    ),
)

HELP_FOOTER = "Click a joint sphere to select it; click the skin to see a vertex's weights."


def all_actions(menus=MENUS) -> Iterator[Action]:
    """Every Action of the table, in menu order."""
    for _title, entries in menus:
        for entry in entries:
            if isinstance(entry, Action):
                yield entry
            elif isinstance(entry, Submenu):
                yield from entry.entries


def key_sequences(action: Action) -> list[QtGui.QKeySequence]:
    """The action's shortcuts as bound (a standard key gives its platform's first binding)."""
    return [QtGui.QKeySequence(shortcut) for shortcut in action.shortcuts]


def resolve(window: QtCore.QObject, path: str):
    """``window.a.b`` for the path "a.b"."""
    return functools.reduce(getattr, path.split("."), window)


def build_menus(window: QtWidgets.QMainWindow, menus=MENUS) -> dict[Action, QtGui.QAction]:
    """Fill the window's menu bar from ``menus``; the QActions made, by their Action."""
    made: dict[Action, QtGui.QAction] = {}
    groups: dict[str, QtGui.QActionGroup] = {}
    for title, entries in menus:
        _fill_menu(window, window.menuBar().addMenu(title), entries, made, groups)
    return made


def _fill_menu(window, menu: QtWidgets.QMenu, entries, made: dict, groups: dict) -> None:
    for entry in entries:
        if entry == SEPARATOR:
            menu.addSeparator()
        elif isinstance(entry, Submenu):
            submenu = menu.addMenu(entry.text)
            if entry.fill:
                fill = resolve(window, entry.fill)
                submenu.aboutToShow.connect(lambda fill=fill, submenu=submenu: fill(submenu))
            _fill_menu(window, submenu, entry.entries, made, groups)
        elif isinstance(entry, DockToggle):
            menu.addAction(resolve(window, entry.dock).toggleViewAction())
        else:
            made[entry] = _make_action(window, entry)
            menu.addAction(made[entry])
            if entry.group:
                if entry.group not in groups:
                    groups[entry.group] = QtGui.QActionGroup(window)
                made[entry].setCheckable(True)
                groups[entry.group].addAction(made[entry])


def group_actions(made: dict[Action, QtGui.QAction], group: str) -> dict:
    """The QActions of one ``group`` of choices, by their first argument (the choice)."""
    return {spec.args[0]: action for spec, action in made.items() if spec.group == group}


def _make_action(window: QtWidgets.QMainWindow, spec: Action) -> QtGui.QAction:
    if spec.slot in _STACK_ACTIONS:
        action = _STACK_ACTIONS[spec.slot](window.undo_stack, window, spec.text)
    else:
        action = QtGui.QAction(spec.text, window)
        slot, args = resolve(window, spec.slot), spec.args
        # Called with the table's arguments only, never with triggered's `checked`.
        action.triggered.connect(lambda *_: slot(*args))
    if spec.shortcuts:
        action.setShortcuts(key_sequences(spec))
        action.setShortcutContext(QtCore.Qt.ShortcutContext.WindowShortcut)
    return action


def help_rows(menus=MENUS, text_format=NATIVE) -> list[tuple[str, str]]:
    """(keys, what they do) per row of the F1 list, as the README's shortcut table has them."""
    rows: list[tuple[str, str]] = []
    for action in all_actions(menus):
        keys = ", ".join(s.toString(text_format) for s in key_sequences(action) if not s.isEmpty())
        if not keys:
            continue
        if action.same_row and rows:
            rows[-1] = (f"{rows[-1][0]} / {keys}", f"{rows[-1][1]} / {action.help}")
        else:
            rows.append((keys, action.help))
    return rows


def help_text(menus=MENUS) -> str:
    """The F1 "Keyboard shortcuts" text: one line per row, then how clicks select."""
    return "\n".join([*(f"{keys}  {text}" for keys, text in help_rows(menus)), HELP_FOOTER])
