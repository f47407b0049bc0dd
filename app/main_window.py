"""The Rigscope main window: joint tree and rotation editor beside the 3D viewport."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from PySide6 import QtCore, QtGui, QtWidgets

from app import batch
from app.image_dialog import ImageOptionsDialog
from app.joint_tree import JointTree
from app.pose_commands import SetAxisCommand, SetPoseCommand
from app.recovery import Recovery
from app.resources import SAMPLE_RIG
from app.rotation_editor import RotationEditor
from app.settings import Settings
from app.state import COLORMAPS, DisplayMode, ViewerState, to_radians
from app.viewport import Viewport
from skeleton_core import RigFormatError, load_rig, read_pose, write_pose

RIG_FILTER = "6.837 rigs (*.skel *.obj *.attach);;All files (*)"
POSE_FILTER = "Rigscope poses (*.json);;All files (*)"
MESH_FILTER = "Wavefront OBJ (*.obj);;Stanford PLY (*.ply);;STL (*.stl);;VTK PolyData (*.vtp)"
Button = QtWidgets.QMessageBox.StandardButton


class MainWindow(QtWidgets.QMainWindow):
    """Opens a rig, shows it, and routes the user's edits through an undo stack."""

    def __init__(
        self,
        open_sample: bool = True,
        recovery: Recovery | None = None,
        settings: Settings | None = None,
    ) -> None:
        super().__init__()
        # Names QSettings and AppDataLocation use, however the QApplication was made.
        QtCore.QCoreApplication.setOrganizationName("Rigscope")
        QtCore.QCoreApplication.setApplicationName("Rigscope")
        self.state = ViewerState()
        self.settings = settings or Settings()
        self.recovery = recovery or Recovery()
        self.undo_stack = QtGui.QUndoStack(self)
        self.rig_path: Path | None = None
        self.pose_path: Path | None = None  # the pose file "Save" writes to
        self.ask_before_discarding = True  # tests switch the Save/Discard/Cancel prompt off
        self._mode_before_weights = DisplayMode.MESH  # where W goes back to

        self.viewport = Viewport(self.state, self)
        self.setCentralWidget(self.viewport)
        self.joint_tree = JointTree(self.state)
        self.rotation_editor = RotationEditor(self.state)
        self.display_mode = QtWidgets.QComboBox()
        self.display_mode.setObjectName("displayMode")
        for mode in DisplayMode:
            self.display_mode.addItem(mode.label, mode)
        self.colormap = QtWidgets.QComboBox()
        self.colormap.setObjectName("colormap")
        self.colormap.addItems(COLORMAPS)
        self._build_dock()
        self._build_actions()
        self.weights_label = QtWidgets.QLabel()
        self.statusBar().addPermanentWidget(self.weights_label)

        self.display_mode.currentIndexChanged.connect(
            lambda i: self.state.set_display_mode(self.display_mode.itemData(i))
        )
        self.colormap.currentTextChanged.connect(self.state.set_colormap)
        self.state.colormap_changed.connect(self._show_colormap)
        self.state.colormap_changed.connect(self.settings.set_colormap)
        self.rotation_editor.rotation_edited.connect(self._edit_axis)
        self.rotation_editor.editing_finished.connect(self._end_gesture)
        self.rotation_editor.reset_requested.connect(self.reset_joint)
        self.viewport.status_message.connect(self.statusBar().showMessage)
        self.state.display_mode_changed.connect(self._show_display_mode)
        self.state.rig_changed.connect(self._update_title)
        self.undo_stack.cleanChanged.connect(self._update_title)
        self.undo_stack.indexChanged.connect(self._keep_recovery)
        self.undo_stack.cleanChanged.connect(self._keep_recovery)

        self.state.set_display_mode(self.settings.display_mode(DisplayMode.BOTH))
        self._show_display_mode(self.state.display_mode)
        self.colormap.setCurrentText(self.settings.colormap(COLORMAPS[0]))
        self.resize(1100, 720)
        self.settings.restore_window(self)
        self._update_title()
        if open_sample:
            self.open_rig(SAMPLE_RIG)

    # --- layout ----------------------------------------------------------------

    def _build_dock(self) -> None:
        panel = QtWidgets.QWidget()
        panel.setMinimumWidth(290)  # room for nested joint names and their indices
        form = QtWidgets.QFormLayout()
        form.addRow("Display", self.display_mode)
        form.addRow("Colour map", self.colormap)
        layout = QtWidgets.QVBoxLayout(panel)
        layout.setContentsMargins(4, 4, 4, 4)
        layout.addLayout(form)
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

    def _action(self, menu: QtWidgets.QMenu, text: str, slot, shortcut=None) -> QtGui.QAction:
        action = menu.addAction(text)
        action.triggered.connect(slot)
        if shortcut is not None:
            action.setShortcut(QtGui.QKeySequence(shortcut))
            action.setShortcutContext(QtCore.Qt.ShortcutContext.WindowShortcut)
        return action

    def _build_actions(self) -> None:
        bar = self.menuBar()
        file_menu = bar.addMenu("&File")
        self._action(file_menu, "&Open Rig…", self.choose_rig, QtGui.QKeySequence.StandardKey.Open)
        self.recent_menu = file_menu.addMenu("Open &Recent")
        self.recent_menu.aboutToShow.connect(self._fill_recent_menu)
        file_menu.addSeparator()
        self._action(file_menu, "Open &Pose…", self.choose_pose, "Ctrl+Shift+O")
        self._action(file_menu, "&Save Pose", self.save_pose, QtGui.QKeySequence.StandardKey.Save)
        self._action(file_menu, "Save Pose &As…", self.save_pose_as, "Ctrl+Shift+S")
        file_menu.addSeparator()
        self._action(file_menu, "&Export Posed Mesh…", self.choose_export, "Ctrl+E")
        self._action(file_menu, "Save &Image…", self.choose_image, "Ctrl+I")
        file_menu.addSeparator()
        self._action(file_menu, "&Quit", self.close, QtGui.QKeySequence.StandardKey.Quit)

        edit_menu = bar.addMenu("&Edit")
        undo = self.undo_stack.createUndoAction(self, "&Undo")
        undo.setShortcut(QtGui.QKeySequence.StandardKey.Undo)
        redo = self.undo_stack.createRedoAction(self, "&Redo")
        redo.setShortcuts([QtGui.QKeySequence("Ctrl+Shift+Z"), QtGui.QKeySequence("Ctrl+Y")])
        edit_menu.addAction(undo)
        edit_menu.addAction(redo)
        edit_menu.addSeparator()
        self._action(edit_menu, "Reset &Joint", lambda: self.reset_joint(), "Ctrl+R")
        self._action(edit_menu, "Reset &Pose", self.reset_pose, "Ctrl+Shift+R")

        view_menu = bar.addMenu("&View")
        self._action(view_menu, "Toggle &Skeleton / Mesh", self.toggle_skeleton, "S")
        self._action(view_menu, "Toggle &Weights", self.toggle_weights, "W")
        view_menu.addSeparator()
        self._action(view_menu, "&Reset View", lambda: self.viewport.view("reset"), "R")
        self._action(view_menu, "&Front", lambda: self.viewport.view("front"), "1")
        self._action(view_menu, "S&ide", lambda: self.viewport.view("side"), "3")
        self._action(view_menu, "&Top", lambda: self.viewport.view("top"), "7")
        view_menu.addSeparator()
        view_menu.addAction(self.history_dock.toggleViewAction())

        help_menu = bar.addMenu("&Help")
        self._action(help_menu, "&Keyboard Shortcuts", self.show_shortcuts, "F1")

    # --- opening rigs --------------------------------------------------------------

    def choose_rig(self) -> None:
        start = str(self.rig_path.parent) if self.rig_path else ""
        path, _ = QtWidgets.QFileDialog.getOpenFileName(self, "Open Rig", start, RIG_FILTER)
        if path:
            self.open_rig(path)

    def open_rig(self, path: str | os.PathLike) -> bool:
        """Load and show a rig (base path or any of its three files).

        On failure, show why in a message box and keep the current rig unchanged.
        """
        try:
            rig = load_rig(path)
        except RigFormatError as error:
            QtWidgets.QMessageBox.critical(self, "Cannot open rig", str(error))
            return False
        except Exception as error:  # never let a traceback reach the user
            QtWidgets.QMessageBox.critical(
                self, "Cannot open rig", f"{path}: unexpected error: {error}"
            )
            return False
        # Asked only now: a file that fails to load loses nothing.
        if not self.maybe_keep_changes():
            return False
        state = self.state
        previous = (state.rig, state.pose.copy(), state.selected_joint)
        try:
            state.set_rig(rig)
        except Exception as error:  # e.g. the scene could not be built: put back what was
            if previous[0] is not None:
                state.set_rig(previous[0])
                state.set_pose(previous[1])
                state.select_joint(previous[2])
            QtWidgets.QMessageBox.critical(self, "Cannot show rig", f"{path}: {error}")
            return False
        self._leave_document()
        self.rig_path = Path(path)
        self.undo_stack.clear()
        self._update_title()
        self.settings.add_recent_model(str(path))
        report = rig.weights_report()
        self.weights_label.setText(str(report))
        self.weights_label.setStyleSheet("" if report.ok else "color: #e0a030")
        self.statusBar().showMessage(
            f"Opened {rig.name}: {rig.num_joints} joints, {rig.num_vertices} vertices", 5000
        )
        self._offer_recovery()
        return True

    def _fill_recent_menu(self) -> None:
        self.recent_menu.clear()
        for path in self.settings.recent_models():
            self.recent_menu.addAction(path, lambda p=path: self.open_rig(p))
        if self.recent_menu.isEmpty():
            self.recent_menu.addAction("(none)").setEnabled(False)

    # --- poses ---------------------------------------------------------------------

    def choose_pose(self) -> None:
        if self.state.rig is None:
            return
        path, _ = QtWidgets.QFileDialog.getOpenFileName(
            self, "Open Pose", self._pose_dir(), POSE_FILTER
        )
        if path:
            self.open_pose(path)

    def open_pose(self, path: str | os.PathLike) -> bool:
        """Apply a pose file as one undoable step; on error show why and change nothing."""
        if self.state.rig is None:
            return False
        try:
            degrees = read_pose(path, self.state.rig.skeleton)
        except RigFormatError as error:
            QtWidgets.QMessageBox.critical(self, "Cannot open pose", str(error))
            return False
        self.undo_stack.push(
            SetPoseCommand(self.state, to_radians(degrees), f"Load {Path(path).name}")
        )
        self.pose_path = Path(path)
        self.undo_stack.setClean()
        self._update_title()
        return True

    def save_pose(self) -> bool:
        """Write the pose to its file (asking for one the first time). True when saved."""
        if self.pose_path is None:
            return self.save_pose_as()
        return self.write_pose_file(self.pose_path)

    def save_pose_as(self) -> bool:
        if self.state.rig is None:
            return False
        suggested = str(Path(self._pose_dir()) / f"{self.state.rig.name}-pose.json")
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, "Save Pose", suggested, POSE_FILTER)
        return bool(path) and self.write_pose_file(Path(path))

    def write_pose_file(self, path: Path) -> bool:
        """Save atomically; a failed save leaves any existing file as it was."""
        try:
            write_pose(path, self.state.rig.skeleton, self.state.pose_degrees())
        except OSError as error:
            QtWidgets.QMessageBox.critical(
                self, "Cannot save pose", f"{path}: {error.strerror or error}"
            )
            return False
        self.pose_path = path
        self.undo_stack.setClean()
        self._update_title()
        self.statusBar().showMessage(f"Saved {path}", 5000)
        return True

    def _pose_dir(self) -> str:
        for path in (self.pose_path, self.rig_path):
            if path is not None:
                return str(path.parent)
        return ""

    def maybe_keep_changes(self) -> bool:
        """Before unsaved edits would be lost: Save / Discard / Cancel. True to go on."""
        if self.undo_stack.isClean() or not self.ask_before_discarding:
            return True
        answer = QtWidgets.QMessageBox.question(
            self,
            "Unsaved pose",
            "The pose has unsaved changes. Save them first?",
            Button.Save | Button.Discard | Button.Cancel,
            Button.Save,
        )
        if answer == Button.Save:
            return self.save_pose()
        return answer == Button.Discard

    def _leave_document(self) -> None:
        """The current rig's edits are saved or discarded: drop its recovery file."""
        if self.rig_path is not None:
            self.recovery.discard(self.rig_path)
        self.pose_path = None

    def _keep_recovery(self, *_) -> None:
        if self.state.rig is None or self.rig_path is None:
            return
        if self.undo_stack.isClean():
            self.recovery.discard(self.rig_path)
        else:
            self.recovery.schedule(
                self.rig_path, self.state.rig.skeleton, self.state.pose_degrees()
            )

    def _offer_recovery(self) -> None:
        found = self.recovery.find(self.rig_path)
        if found is None:
            return
        try:
            degrees = read_pose(found, self.state.rig.skeleton)
        except RigFormatError:
            self.recovery.discard(self.rig_path)  # unreadable: nothing to offer
            return
        stamp = QtCore.QDateTime.fromSecsSinceEpoch(int(found.stat().st_mtime)).toString()
        answer = QtWidgets.QMessageBox.question(
            self,
            "Restore pose?",
            f"Rigscope found an unsaved pose for {self.state.rig.name} from {stamp}, "
            "probably left by a crash. Restore it?",
            Button.Yes | Button.No,
            Button.Yes,
        )
        if answer == Button.Yes:
            self.undo_stack.push(SetPoseCommand(self.state, to_radians(degrees), "Restore pose"))
        else:
            self.recovery.discard(self.rig_path)

    # --- export ----------------------------------------------------------------------

    def choose_export(self) -> None:
        if self.state.rig is None:
            return
        suggested = str(Path(self._pose_dir()) / f"{self.state.rig.name}-posed.obj")
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            self, "Export Posed Mesh", suggested, MESH_FILTER
        )
        if path:
            self.export_mesh(path)

    def export_mesh(self, path: str | os.PathLike) -> bool:
        try:
            batch.export_posed_mesh(self.state, path)
        except (OSError, ValueError) as error:
            QtWidgets.QMessageBox.critical(self, "Cannot export", f"{path}: {error}")
            return False
        self.statusBar().showMessage(f"Exported {path}", 5000)
        return True

    def choose_image(self) -> None:
        if self.state.rig is None:
            return
        view = self.viewport.plotter
        dialog = ImageOptionsDialog((view.width(), view.height()), self)
        if dialog.exec() != QtWidgets.QDialog.DialogCode.Accepted:
            return
        suggested = str(Path(self._pose_dir()) / f"{self.state.rig.name}.png")
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            self, "Save Image", suggested, "PNG (*.png)"
        )
        if path:
            self.save_image(path, dialog.image_size(), dialog.transparent.isChecked())

    def save_image(self, path: str | os.PathLike, size: tuple[int, int], transparent: bool) -> bool:
        """The view as shown (same camera, mode and pose) as a PNG of ``size``."""
        try:
            view = self.viewport.plotter
            batch.render_screenshot(
                self.state,
                path,
                size,
                transparent,
                camera=view.camera,
                camera_aspect=view.width() / max(view.height(), 1),
            )
        except (OSError, ValueError) as error:
            QtWidgets.QMessageBox.critical(self, "Cannot save image", f"{path}: {error}")
            return False
        self.statusBar().showMessage(f"Saved {path}", 5000)
        return True

    # --- editing -----------------------------------------------------------------

    def select_joint(self, index: int) -> None:
        self.state.select_joint(index)

    def _edit_axis(self, joint: int, axis: int, degrees: float) -> None:
        if self.state.rig is not None:
            self.undo_stack.push(SetAxisCommand(self.state, joint, axis, degrees))

    def _end_gesture(self) -> None:
        """The user finished an edit: the next step starts a new undo entry."""
        index = self.undo_stack.index() - 1
        command = self.undo_stack.command(index) if index >= 0 else None
        if isinstance(command, SetAxisCommand):
            command.close()

    def reset_joint(self, joint: int | None = None) -> None:
        if self.state.rig is None:
            return
        joint = self.state.selected_joint if joint is None else joint
        pose = self.state.pose.copy()
        if np.any(pose[joint]):
            pose[joint] = 0.0
            name = self.state.rig.skeleton.names[joint]
            self.undo_stack.push(SetPoseCommand(self.state, pose, f"Reset {name}"))

    def reset_pose(self) -> None:
        if self.state.rig is not None and np.any(self.state.pose):
            self.undo_stack.push(
                SetPoseCommand(self.state, np.zeros_like(self.state.pose), "Reset pose")
            )

    # --- display -------------------------------------------------------------------

    def _show_display_mode(self, mode: DisplayMode) -> None:
        self.display_mode.setCurrentIndex(self.display_mode.findData(mode))
        self.settings.set_display_mode(mode)

    def _show_colormap(self, name: str) -> None:
        # A bound method, not a lambda: psygnal holds methods weakly, so the window can go.
        self.colormap.setCurrentText(name)

    def toggle_skeleton(self) -> None:
        """S, as in the 6.837 program: skeleton alone, or the skinned mesh."""
        showing_skeleton = self.state.display_mode is DisplayMode.SKELETON
        self.state.set_display_mode(DisplayMode.MESH if showing_skeleton else DisplayMode.SKELETON)

    def toggle_weights(self) -> None:
        """W: the selected joint's weights, or back to the mode before."""
        if self.state.display_mode is DisplayMode.WEIGHTS:
            self.state.set_display_mode(self._mode_before_weights)
        else:
            self._mode_before_weights = self.state.display_mode
            self.state.set_display_mode(DisplayMode.WEIGHTS)

    def _update_title(self, *_) -> None:
        name = self.state.rig.name if self.state.rig else "no rig"
        if self.pose_path is not None:
            name += f" · {self.pose_path.name}"
        dirty = "" if self.undo_stack.isClean() else "*"
        self.setWindowTitle(f"{name}{dirty} — Rigscope")

    def show_shortcuts(self) -> None:
        QtWidgets.QMessageBox.information(self, "Keyboard shortcuts", SHORTCUTS_TEXT)

    # --- closing ---------------------------------------------------------------------

    def closeEvent(self, event: QtGui.QCloseEvent) -> None:
        if not self.maybe_keep_changes():
            event.ignore()
            return
        self._leave_document()
        self.recovery.close()
        self.settings.save_window(self)
        self.viewport.close_plotter()
        super().closeEvent(event)


SHORTCUTS_TEXT = """\
Ctrl+O  open a rig
S  toggle skeleton / mesh
W  toggle weights of the selected joint
R  reset view;  1 front,  3 side,  7 top
Ctrl+Z  undo;  Ctrl+Shift+Z or Ctrl+Y  redo
Ctrl+R  reset joint;  Ctrl+Shift+R  reset pose
Click a joint sphere to select it; click the skin to see a vertex's weights."""
