"""The window's Skinning selector and the volume readout.

``SkinningSelector`` switches the method posing the skin (LBS / DQS / CoR) and the one
the difference map compares with (or "weights before": the same method with the weights
before the last weight change), from the Skinning menu or the dock's combo boxes.
A method with a precomputation (CoR) is bound first, on a worker thread under a
progress dialog with Cancel, while the event loop goes on; cancelled or failed, the
method stays as it was. ``VolumeReadout`` is the status bar's "volume 0.93× bind (LBS)".
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from app.model.state import (
    METHOD_LABELS,
    METHOD_NAMES,
    PREVIOUS_LABEL,
    PREVIOUS_WEIGHTS,
    ViewerState,
    check_method,
    file_skinning,
    method_label,
)
from app.render.offscreen import cache_folder  # one for the window and the command line
from app.widgets.progress import run_with_progress
from skeleton_core import Rig
from skeleton_core.deform.distortion import Closedness
from skeleton_core.errors import Cancelled


def volume_text(ratio: float | None, closedness: Closedness, method: str) -> str:
    """The status bar's volume readout for a skin posed by ``method``."""
    if not closedness.closed:
        return f"volume undefined: the skin is {closedness}"
    if ratio is None:
        return "volume undefined: the skin encloses none at rest"
    return f"volume {ratio:.3f}× bind ({method_label(method)})"


def _cause(error: BaseException) -> BaseException:
    """The error itself, not psygnal's wrapper of an error raised in a callback."""
    return error.__cause__ if error.__cause__ is not None else error


class SkinningSelector(QtCore.QObject):
    """The Skinning menu's and the dock's slots; ``method_box`` and ``reference_box``
    are the dock's combo boxes. Status lines go out through ``status_message``."""

    status_message = QtCore.Signal(str)

    def __init__(self, state: ViewerState, window: QtWidgets.QWidget) -> None:
        super().__init__(window)
        self.state = state
        self.window = window
        self.cache_dir = cache_folder()
        self.dialog: QtWidgets.QProgressDialog | None = None  # while a bind runs
        self.method_box = self._combo("skinningMethod", self.choose_method)
        self.reference_box = self._combo("referenceMethod", self.choose_reference)
        self.reference_box.addItem(PREVIOUS_LABEL.capitalize(), PREVIOUS_WEIGHTS)
        self.reference_box.setItemData(
            self.reference_box.count() - 1,
            "the skin posed by the same method with the weights before the last weight "
            "change (a repair, automatic weights, a stroke, an undo)",
            QtCore.Qt.ItemDataRole.ToolTipRole,
        )
        self._menu: dict[str, dict[str, QtGui.QAction]] = {}
        # (the method a file started its rig in, the one it replaced), until another opens
        self._file_set: tuple[str, str] | None = None
        state.events.skinning_method.connect(self._show_choices)
        state.events.reference_method.connect(self._show_choices)
        self._show_choices()

    def _combo(self, name: str, choose) -> QtWidgets.QComboBox:
        box = QtWidgets.QComboBox()
        box.setObjectName(name)
        for method, label in METHOD_LABELS.items():
            box.addItem(label, method)
            box.setItemData(
                box.count() - 1, METHOD_NAMES[method], QtCore.Qt.ItemDataRole.ToolTipRole
            )
        box.currentIndexChanged.connect(lambda i: choose(box.itemData(i)))
        return box

    def attach_menu(self, actions: dict[str, dict[str, QtGui.QAction]]) -> None:
        """The menu's checkable actions, by group ("skinning", "reference") and method:
        they are kept checked as the state says."""
        self._menu = actions
        self._show_choices()

    # --- choosing ------------------------------------------------------------------

    def choose_method(self, method: str) -> bool:
        """Skin by ``method`` (binding it first). False, the method unchanged, if that
        was cancelled or failed. The user's choice: a file's (``follow_file``) is
        forgotten."""
        self._file_set = None
        return self._skin_by(method)

    def _skin_by(self, method: str) -> bool:
        state = self.state
        binds = [(state.rig, method)]
        if state.reference_method == PREVIOUS_WEIGHTS and state.previous_rig is not None:
            binds.append((state.previous_rig, method))  # compared under that method too
        return self._choose(method, state.set_skinning_method, state.skinning_method, binds)

    def choose_reference(self, method: str) -> bool:
        """Compare the difference map with ``method`` (binding it first), or with the
        weights before (PREVIOUS_WEIGHTS: that rig bound to the skinning method)."""
        state = self.state
        binds = [(state.rig, method)]
        if method == PREVIOUS_WEIGHTS:
            previous = state.previous_rig
            binds = [] if previous is None else [(previous, state.skinning_method)]
        return self._choose(method, state.set_reference_method, state.reference_method, binds)

    def _choose(self, method: str, apply, current: str, binds: list) -> bool:
        """Bind each (rig, method) of ``binds``, then ``apply(method)``."""
        if method == current:
            return True
        if (
            self.state.rig is None
            or self.dialog is not None
            or not all(self.prepare(rig, bound) for rig, bound in binds)
        ):
            self._show_choices()  # the menu and the combo box go back to the state's
            return False
        rig = self.state.rig
        try:
            apply(method)
        except Exception as error:  # the skin could not be posed by it: back to before
            apply(current)
            cause = _cause(error)
            QtWidgets.QMessageBox.critical(
                self.window,
                f"Cannot use {method_label(method)}",
                f"{rig.name}: {type(cause).__name__}: {cause}",
            )
            self._show_choices()
            return False
        return True

    def prepare_rig(self, rig: Rig, fallback: bool = True) -> bool:
        """Before ``rig`` is shown: bind the state's methods to it (those already bound
        cost nothing). False if one could not be (cancelled, failed); that method then
        falls back to LBS, unless ``fallback`` is False and the caller gives up. (The
        weights before are those of the rig shown now: bound to the skinning method.)"""
        for current, apply in (
            (self.state.skinning_method, self.state.set_skinning_method),
            (self.state.reference_method, self.state.set_reference_method),
        ):
            if current in ("lbs", PREVIOUS_WEIGHTS) or rig.is_bound(current):
                continue
            if not self.prepare(rig, current):
                if not fallback:
                    return False
                apply("lbs")
        return True

    def follow_file(self, rig: Rig) -> str:
        """Once ``rig`` is shown: skin it by the method its file asks for (DQS; LBS is
        the default and asks nothing). A rig whose file asks for none, after one whose
        file switched the method (and the user has not changed it since), goes back to
        the method before. What to add to the status line ("" if nothing)."""
        asked, text = file_skinning(rig)
        before = None
        if self._file_set is not None and self.state.skinning_method == self._file_set[0]:
            before = self._file_set[1]
        self._file_set = None
        if asked is None:
            if before is not None:
                self._skin_by(before)
            return text
        current = before or self.state.skinning_method
        if not self._skin_by(asked):
            return f"{text}; kept {method_label(self.state.skinning_method)}"
        if asked != current:
            self._file_set = (asked, current)
        return f"{text}: skinned by {method_label(asked)}"

    def prepare(self, rig: Rig, method: str) -> bool:
        """Bind ``rig``'s deformer for ``method`` on a worker thread, under a progress
        dialog with Cancel (``app.background.run_with_progress``), waiting in a
        local event loop so the window keeps drawing. True once bound; False if
        cancelled (a status line says so) or failed (a message box says why)."""
        label = method_label(method)
        try:
            check_method(method)
        except ValueError as error:
            QtWidgets.QMessageBox.critical(self.window, f"Cannot use {label}", str(error))
            return False
        try:
            run_with_progress(
                self.window,
                f"Skinning: {label}",
                f"Preparing {METHOD_NAMES.get(method, label)} for {rig.name}…",
                lambda progress, cancelled: rig.deformer(
                    method, progress=progress, cancelled=cancelled, cache_dir=self.cache_dir
                ),
                on_dialog=self._set_dialog,
            )
        except Cancelled:
            self.status_message.emit(f"{label} cancelled: skinning unchanged")
            return False
        except Exception as error:  # reported, never raised: the method stays
            QtWidgets.QMessageBox.critical(
                self.window, f"Cannot use {label}", f"{rig.name}: {type(error).__name__}: {error}"
            )
            return False
        return True

    def _set_dialog(self, dialog: QtWidgets.QProgressDialog | None) -> None:
        self.dialog = dialog  # the progress dialog while one is up (tests click it)

    # --- showing the choice -----------------------------------------------------------

    def _show_choices(self, *_) -> None:
        """Combo boxes and menu checks as the state says."""
        for box, method, group in (
            (self.method_box, self.state.skinning_method, "skinning"),
            (self.reference_box, self.state.reference_method, "reference"),
        ):
            blocked = box.blockSignals(True)
            box.setCurrentIndex(box.findData(method))
            box.blockSignals(blocked)
            for choice, action in self._menu.get(group, {}).items():
                action.setChecked(choice == method)


class VolumeReadout(QtWidgets.QLabel):
    """The status bar's volume of the skin on screen, refreshed after each frame that
    shows a changed skin (``frame_drawn``)."""

    def __init__(self, viewport, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("volumeReadout")
        self.viewport = viewport
        self._shown: tuple[object, int] | None = None  # (scene, version) on show
        viewport.frame_drawn.connect(self.refresh)

    def refresh(self) -> None:
        scene = self.viewport.scene
        if scene is None:
            return
        if self._shown is not None and self._shown[0] is scene and self._shown[1] == scene.version:
            return
        self._shown = (scene, scene.version)
        self.setText(volume_text(scene.volume_ratio(), scene.closedness, scene.method))
