"""The Rigscope main window: joint tree and rotation editor beside the 3D viewport.

The window lays out the widgets and switches the display. It delegates the rest:
opening rigs to ``RigOpening``, the pose as a document (open, save, the unsaved-changes
prompt, the title, crash recovery) to ``RigDocument``, undoable edits to ``PoseEditing``,
exports to ``Exports``, and its menus, shortcuts and F1 list to the table in ``actions``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from PySide6 import QtCore, QtGui, QtWidgets

from app.document.document import RigDocument
from app.document.recovery import Recovery
from app.model.playback import Playback
from app.model.state import COLORMAPS, DisplayMode, ViewerState
from app.resources import SAMPLE_RIG
from app.weights.paint_tool import PaintTool
from app.weights.weight_editing import WeightEditing
from app.widgets.joint_tree import JointTree
from app.widgets.rotation_editor import RotationEditor
from app.widgets.timeline import PlaybackClock, Timeline
from app.widgets.viewport import Viewport
from app.window.actions import build_menus, group_actions, help_text
from app.window.clip_editing import ClipEditing
from app.window.exports import Exports
from app.window.pose_editing import PoseEditing
from app.window.preferences import Preferences
from app.window.rig_opening import RigOpening
from app.window.skinning_selector import SkinningSelector, VolumeReadout

if TYPE_CHECKING:
    from app.weights.dock import DiagnosticsPanel

STATUS_MS = 5000  # how long a status-bar message stays


class _Forward:
    """``name = _Forward("part")`` in the window: ``window.name`` is ``window.part.name``.

    Keeps the window's entry points (``window.save_pose``, ``window.pose_path``, …)
    where scripts and tests find them, while the work lives in its part.
    """

    def __init__(self, part: str, writable: bool = False) -> None:
        self.part, self.writable = part, writable

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, window, owner=None):
        if window is None:
            return self
        return getattr(getattr(window, self.part), self.name)

    def __set__(self, window, value) -> None:
        if not self.writable:
            raise AttributeError(f"{self.name} belongs to window.{self.part} and is read-only")
        setattr(getattr(window, self.part), self.name, value)


class MainWindow(QtWidgets.QMainWindow):
    """Opens a rig, shows it, and routes the user's edits through an undo stack."""

    # The pose document's entry points.
    rig_path = _Forward("document")
    rig_skin = _Forward("document")
    pose_path = _Forward("document")
    ask_before_discarding = _Forward("document", writable=True)
    choose_pose = _Forward("document")
    open_pose = _Forward("document")
    save_pose = _Forward("document")
    save_pose_as = _Forward("document")
    write_pose_file = _Forward("document")
    maybe_keep_changes = _Forward("document")
    # Editing (each one undo step) and exporting.
    reset_joint = _Forward("pose_editing")
    reset_pose = _Forward("pose_editing")
    choose_export = _Forward("exports")
    export_mesh = _Forward("exports")
    choose_image = _Forward("exports")
    save_image = _Forward("exports")
    # Opening rigs.
    choose_rig = _Forward("rigs")
    open_rig = _Forward("rigs")
    choose_skin = _Forward("rigs")
    fill_recent_menu = _Forward("rigs")

    def __init__(
        self,
        open_sample: bool = True,
        recovery: Recovery | None = None,
        preferences: Preferences | None = None,
    ) -> None:
        super().__init__()
        # Names QSettings and AppDataLocation use, however the QApplication was made.
        QtCore.QCoreApplication.setOrganizationName("Rigscope")
        QtCore.QCoreApplication.setApplicationName("Rigscope")
        self.state = ViewerState()
        self.preferences = preferences or Preferences()
        self.recovery = recovery or Recovery()
        self._mode_before_weights = DisplayMode.MESH  # where W (D, A) goes back to
        self._build_parts()
        self._build_layout()
        self._connect_signals()

        self.state.set_display_mode(self.preferences.display_mode(DisplayMode.BOTH))
        self._show_display_mode(self.state.display_mode)
        self._show_up_axis(self.state.up_axis)
        self.colormap.setCurrentText(self.preferences.colormap(COLORMAPS[0]))
        self.resize(1100, 720)
        self.preferences.restore_window(self)
        self.setWindowTitle(self.document.title())
        if open_sample:
            self.open_rig(SAMPLE_RIG)

    def _build_parts(self) -> None:
        """The widgets and the parts the work is delegated to (not yet laid out)."""
        self.viewport = Viewport(self.state, self)
        self.joint_tree = JointTree(self.state)
        self.rotation_editor = RotationEditor(self.state)
        self.display_mode = QtWidgets.QComboBox()
        self.display_mode.setObjectName("displayMode")
        for mode in DisplayMode:
            self.display_mode.addItem(mode.label, mode)
        self.colormap = QtWidgets.QComboBox()
        self.colormap.setObjectName("colormap")
        self.colormap.addItems(COLORMAPS)
        self.skinning = SkinningSelector(self.state, self)
        self.document = RigDocument(self.state, self.recovery, self)
        self.undo_stack = self.document.undo_stack
        self.pose_editing = PoseEditing(self.state, self.undo_stack, self)
        self.exports = Exports(self.state, self.viewport, self.document, self)
        self.playback = Playback(self.state)
        self.rigs = RigOpening(
            self.state, self.document, self.skinning, self.playback, self.preferences, self
        )
        self.clips = ClipEditing(self.playback, self.document, self)
        self.highlight = self.viewport.highlight  # a finding's vertices
        self.weights = WeightEditing(self.state, self.document, self, self.skinning.prepare_rig)
        self.joint_tree.bind_paint(self.weights.paint)  # the brush's Lock column
        self.paint_tool = PaintTool(
            self.state, self.document, self.viewport, self.weights.paint, self.skinning.prepare_rig
        )
        # Built when first shown: it brings scipy and matplotlib, which start-up need not.
        self._diagnostics: DiagnosticsPanel | None = None
        self.clock = PlaybackClock(self.playback, lambda: self.viewport.renders, self)
        self.timeline = Timeline(self.playback, self.clock)
        self.volume_label = VolumeReadout(self.viewport)
        self.weights_label = QtWidgets.QLabel()

    def _build_layout(self) -> None:
        """The viewport in the middle, the docks around it, menus and status bar."""
        self.setCentralWidget(self.viewport)
        self.diagnostics_dock = QtWidgets.QDockWidget("Diagnostics", self)
        self.diagnostics_dock.setObjectName("diagnosticsDock")
        self.addDockWidget(QtCore.Qt.DockWidgetArea.RightDockWidgetArea, self.diagnostics_dock)
        self.diagnostics_dock.hide()  # until asked for: Weights → Diagnostics
        self._build_dock()
        self.menu_actions = build_menus(self)
        self.skinning.attach_menu(
            {group: group_actions(self.menu_actions, group) for group in ("skinning", "reference")}
        )
        self._up_axis_actions = group_actions(self.menu_actions, "up_axis")
        self._build_paint_toolbar()
        self.statusBar().addPermanentWidget(self.volume_label)
        self.statusBar().addPermanentWidget(self.weights_label)

    def _connect_signals(self) -> None:
        self.diagnostics_dock.visibilityChanged.connect(
            lambda visible: visible and self.diagnostics
        )
        self.viewport.frame_drawn.connect(self.clock.frame_drawn)
        self.state.events.up_axis.connect(self._show_up_axis)
        self.display_mode.currentIndexChanged.connect(
            lambda i: self.state.set_display_mode(self.display_mode.itemData(i))
        )
        self.colormap.currentTextChanged.connect(self.state.set_colormap)
        self.state.events.colormap.connect(self._show_colormap)
        self.state.events.colormap.connect(self.preferences.set_colormap)
        self.rotation_editor.rotation_edited.connect(self.pose_editing.edit_axis)
        self.rotation_editor.editing_finished.connect(self.pose_editing.end_gesture)
        self.rotation_editor.reset_requested.connect(self.pose_editing.reset_joint)
        self.viewport.status_message.connect(self.statusBar().showMessage)
        for part in (
            self.skinning,
            self.document,
            self.rigs,
            self.exports,
            self.clips,
            self.weights,
            self.paint_tool,
        ):
            part.status_message.connect(self._show_status)
        self.paint_tool.stroke_finished.connect(self._stroke_finished)
        self.rigs.opened.connect(self._show_weights_report)
        self.state.events.weights.connect(self._show_weights_report)
        self.document.title_changed.connect(self.setWindowTitle)
        self.state.events.display_mode.connect(self._show_display_mode)

    @property
    def diagnostics(self) -> DiagnosticsPanel:
        """The Diagnostics dock's panel, built on first use."""
        if self._diagnostics is None:
            from app.weights.dock import DiagnosticsPanel

            self._diagnostics = DiagnosticsPanel(
                self.state, self.weights, self.viewport.frame_highlighted
            )
            self._diagnostics.painting = lambda: self.paint_tool.stroke is not None
            self.diagnostics_dock.setWidget(self._diagnostics)
        return self._diagnostics

    @property
    def settings(self) -> Preferences:
        """The old name of ``preferences``."""
        return self.preferences

    # --- layout ----------------------------------------------------------------

    def _build_dock(self) -> None:
        panel = QtWidgets.QWidget()
        panel.setMinimumWidth(290)  # room for nested joint names and their indices
        form = QtWidgets.QFormLayout()
        form.addRow("Display", self.display_mode)
        form.addRow("Colour map", self.colormap)
        form.addRow("Skinning", self.skinning.method_box)
        form.addRow("Compare with", self.skinning.reference_box)
        layout = QtWidgets.QVBoxLayout(panel)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addLayout(form)
        layout.addWidget(self.joint_tree.filter_box)
        layout.addWidget(self.joint_tree, stretch=1)
        layout.addWidget(self.rotation_editor)
        dock = QtWidgets.QDockWidget("Rig", self)
        dock.setObjectName("rigDock")
        dock.setWidget(panel)
        dock.setFeatures(
            QtWidgets.QDockWidget.DockWidgetFeature.DockWidgetMovable
            | QtWidgets.QDockWidget.DockWidgetFeature.DockWidgetFloatable
        )
        self.addDockWidget(QtCore.Qt.DockWidgetArea.LeftDockWidgetArea, dock)
        history = QtWidgets.QDockWidget("History", self)
        history.setObjectName("historyDock")
        history.setWidget(QtWidgets.QUndoView(self.undo_stack))
        self.addDockWidget(QtCore.Qt.DockWidgetArea.LeftDockWidgetArea, history)
        history.hide()
        self.history_dock = history
        timeline = QtWidgets.QDockWidget("Timeline", self)
        timeline.setObjectName("timelineDock")
        timeline.setWidget(self.timeline)
        timeline.setFeatures(
            QtWidgets.QDockWidget.DockWidgetFeature.DockWidgetMovable
            | QtWidgets.QDockWidget.DockWidgetFeature.DockWidgetFloatable
            | QtWidgets.QDockWidget.DockWidgetFeature.DockWidgetClosable
        )
        self.addDockWidget(QtCore.Qt.DockWidgetArea.BottomDockWidgetArea, timeline)
        self.timeline_dock = timeline

    def _show_status(self, text: str) -> None:
        self.statusBar().showMessage(text, STATUS_MS)

    def _show_weights_report(self) -> None:
        """Whether the rows of the weights on screen sum to 1 (after a repair too)."""
        report = self.state.rig.weights_report()
        self.weights_label.setText(str(report))
        self.weights_label.setStyleSheet("" if report.ok else "color: #e0a030")

    # --- selection and display -------------------------------------------------------

    def select_joint(self, index: int) -> None:
        self.state.select_joint(index)

    def _show_display_mode(self, mode: DisplayMode) -> None:
        self.display_mode.setCurrentIndex(self.display_mode.findData(mode))
        # The choice colours Weights mode only (the other maps keep their own).
        self.colormap.setEnabled(mode is DisplayMode.WEIGHTS)
        self.preferences.set_display_mode(mode)

    def _show_colormap(self, name: str) -> None:
        # A bound method, not a lambda: psygnal holds methods weakly, so the window can go.
        self.colormap.setCurrentText(name)

    def choose_up_axis(self, axis: str) -> None:
        """View → Up Axis: the views of this rig take ``axis`` as up, remembered for its
        file (glTF is y-up by definition; z is for files that break the rule)."""
        self.state.set_up_axis(axis)
        if self.rig_path is not None:
            self.preferences.set_up_axis(self.rig_path, axis)

    def _show_up_axis(self, axis: str) -> None:
        self._up_axis_actions[axis].setChecked(True)

    # --- the weight brush ----------------------------------------------------------

    def _build_paint_toolbar(self) -> None:
        toolbar = self.addToolBar("Paint")
        toolbar.setObjectName("paintToolbar")
        self.paint_action = toolbar.addAction("Paint")
        self.paint_action.setObjectName("paintToggle")
        self.paint_action.setCheckable(True)
        self.paint_action.setToolTip("Weight paint mode (P): drag on the skin")
        self.paint_action.toggled.connect(lambda on: setattr(self.weights.paint, "active", on))
        self.weights.paint.events.active.connect(self._show_paint_active)

    def _show_paint_active(self, active: bool) -> None:
        self.paint_action.setChecked(active)

    def toggle_paint(self) -> None:
        """P, Weights → Paint: paint mode on or off."""
        self.weights.paint.active = not self.weights.paint.active

    def focus_brush(self, which: str) -> None:
        """F (radius) or Shift+F (strength): in paint mode over the view, the mouse sets
        it (a click keeps it, Esc cancels); else the Paint tab's slider has the focus."""
        if self.paint_tool.start_resize(which):
            return
        self.diagnostics_dock.show()
        panel = self.diagnostics.paint
        self.diagnostics.tabs.setCurrentWidget(panel)
        (panel.radius if which == "radius" else panel.strength).setFocus()

    def _stroke_finished(self) -> None:
        if self._diagnostics is not None:
            self._diagnostics.invalidate()

    def toggle_skeleton(self) -> None:
        """S, as in the 6.837 program: skeleton alone, or the skinned mesh."""
        showing_skeleton = self.state.display_mode is DisplayMode.SKELETON
        self.state.set_display_mode(DisplayMode.MESH if showing_skeleton else DisplayMode.SKELETON)

    def toggle_weights(self) -> None:
        """W: the selected joint's weights, or back to the mode before."""
        self.toggle_display(DisplayMode.WEIGHTS)

    def toggle_display(self, mode: DisplayMode) -> None:
        """W, D, A: show ``mode``, or, if shown, go back to the mode before."""
        if self.state.display_mode is mode:
            self.state.set_display_mode(self._mode_before_weights)
        else:
            if not self.state.display_mode.has_scale:
                self._mode_before_weights = self.state.display_mode
            self.state.set_display_mode(mode)

    def show_shortcuts(self) -> None:
        """F1: every shortcut of the menus, from the same table that binds them."""
        QtWidgets.QMessageBox.information(self, "Keyboard shortcuts", help_text())

    # --- closing ---------------------------------------------------------------------

    def closeEvent(self, event: QtGui.QCloseEvent) -> None:
        if not self.document.maybe_keep_changes():
            event.ignore()
            return
        self.playback.set_playing(False)  # no tick may reach the closed plotter
        self.document.leave()
        self.recovery.close()
        self.preferences.save_window(self)
        self.viewport.close_plotter()
        super().closeEvent(event)
