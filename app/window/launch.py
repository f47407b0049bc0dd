"""Starting the window: QApplication, error handling, the first rig."""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import traceback
import types

from PySide6 import QtCore, QtGui, QtWidgets

from app.model.state import DisplayMode
from app.resources import ICON, SAMPLE_RIG


class _DeferredModule(types.ModuleType):
    """A module whose code runs at the first read of an attribute it does not have yet.

    The stdlib LazyLoader recipe, except that it survives an ``import`` statement:
    on Python 3.11 the import machinery reads ``__spec__`` of a module it finds in
    sys.modules, and a LazyLoader module then runs at once (cpython#127036).
    """

    def __getattr__(self, name: str):
        self.__class__ = types.ModuleType  # once: the module becomes an ordinary one
        self.__spec__.loader.exec_module(self)
        return getattr(self, name)


def defer_import(name: str) -> None:
    """Register ``name`` (a submodule) in sys.modules without running it yet."""
    if name in sys.modules:
        return
    spec = importlib.util.find_spec(name)  # imports the parent package
    module = importlib.util.module_from_spec(spec)
    module.__class__ = _DeferredModule
    sys.modules[name] = module
    parent, _, child = name.rpartition(".")
    setattr(sys.modules[parent], child, module)


def _install_excepthook() -> None:
    """Unexpected errors become a dialog (the traceback goes to stderr for bug reports)."""

    def hook(kind, value, tb) -> None:
        traceback.print_exception(kind, value, tb, file=sys.stderr)
        QtWidgets.QMessageBox.critical(
            None,
            "Rigscope",
            f"Something went wrong: {kind.__name__}: {value}\n\n"
            "Your rig and pose are unchanged where possible.",
        )

    sys.excepthook = hook


def run_window(args: argparse.Namespace) -> int:
    # pyvista imports pyplot (~250 ms) but reads it only for matplotlib's colour cycle
    # and ChartMPL, which the window never uses; our colour maps need only matplotlib.
    defer_import("matplotlib.pyplot")
    from app.window.main_window import MainWindow

    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(sys.argv[:1])
    if ICON.exists():
        app.setWindowIcon(QtGui.QIcon(str(ICON)))
    _install_excepthook()
    window = MainWindow(open_sample=False)
    # Shown before the rig opens (~40 ms sooner to the first frame): the paint inside
    # show() then draws an empty scene, not the rig it would draw again on expose,
    # and the rig is fitted to the real window size, not a 0x0 one. The screen gets
    # its first frame from the event loop, after the rig is in.
    window.show()
    skin = getattr(args, "skin", None)
    if not (args.model and window.open_rig(args.model, skin)):
        window.open_rig(SAMPLE_RIG)
    if args.mode:
        window.state.set_display_mode(DisplayMode(args.mode))
    if getattr(args, "up", None):
        window.choose_up_axis(args.up)  # remembered for the file, as the menu's choice
    if getattr(args, "skinning", None):
        window.skinning.choose_method(args.skinning)  # CoR: behind its progress dialog
    if args.joint is not None and window.state.rig is not None:
        try:
            window.select_joint(window.state.rig.skeleton.joint_index(args.joint))
        except KeyError as error:
            window.statusBar().showMessage(f"--joint: {error.args[0]}", 8000)
    if args.pose:
        window.open_pose(args.pose)
    # The launch benchmark (scripts/bench) times start-up to the first frame.
    if os.environ.get("RIGSCOPE_FIRST_FRAME_EXIT"):
        window.viewport.plotter.ren_win.AddObserver("EndEvent", lambda *_: _first_frame(app))
    QtCore.QTimer.singleShot(0, window.viewport.render_now)
    return app.exec()


def _first_frame(app: QtWidgets.QApplication) -> None:
    print("first frame", flush=True)
    os._exit(0)  # skip teardown: the measurement ends here
