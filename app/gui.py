"""Starting the window: QApplication, error handling, the first rig."""

from __future__ import annotations

import argparse
import os
import sys
import traceback

from PySide6 import QtCore, QtGui, QtWidgets

from app.resources import ICON, SAMPLE_RIG
from app.state import DisplayMode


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
    from app.main_window import MainWindow  # after QApplication exists (fonts, styles)

    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(sys.argv[:1])
    if ICON.exists():
        app.setWindowIcon(QtGui.QIcon(str(ICON)))
    _install_excepthook()
    window = MainWindow(open_sample=False)
    if not (args.model and window.open_rig(args.model)):
        window.open_rig(SAMPLE_RIG)
    if args.mode:
        window.state.set_display_mode(DisplayMode(args.mode))
    if args.joint is not None and window.state.rig is not None:
        try:
            window.select_joint(window.state.rig.skeleton.joint_index(args.joint))
        except KeyError as error:
            window.statusBar().showMessage(f"--joint: {error.args[0]}", 8000)
    if args.pose:
        window.open_pose(args.pose)
    window.show()
    if os.environ.get("RIGSCOPE_FIRST_FRAME_EXIT"):  # for app.bench: time to first frame
        window.viewport.plotter.ren_win.AddObserver("EndEvent", lambda *_: _first_frame(app))
    QtCore.QTimer.singleShot(0, window.viewport.render_now)
    return app.exec()


def _first_frame(app: QtWidgets.QApplication) -> None:
    print("first frame", flush=True)
    os._exit(0)  # skip teardown: the measurement ends here
