"""Long work off the GUI thread, behind a progress dialog with Cancel.

The work runs on a QThread while a local event loop keeps the window drawing; the
dialog appears only if the work takes longer than ``delay_ms``. The work is given
``progress(done, total)`` and ``cancelled()``, the core's convention.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from PySide6 import QtCore, QtWidgets

from skeleton_core.errors import Cancelled

PROGRESS_DELAY_MS = 300  # work this quick (a cache hit) shows no dialog

Work = Callable[[Callable[[int, int], None], Callable[[], bool]], Any]


class _Worker(QtCore.QThread):
    """Runs ``work``; ``result`` or ``error`` holds how it ended."""

    progressed = QtCore.Signal(int, int)

    def __init__(self, work: Work, parent: QtCore.QObject | None) -> None:
        super().__init__(parent)
        self.work = work
        self.result: Any = None
        self.error: BaseException | None = None
        self._cancel = False

    def request_cancel(self) -> None:
        self._cancel = True

    def run(self) -> None:
        try:
            self.result = self.work(self.progressed.emit, lambda: self._cancel)
        except BaseException as error:  # raised again on the GUI thread
            self.error = error


def run_with_progress(
    window: QtWidgets.QWidget,
    title: str,
    label: str,
    work: Work,
    *,
    delay_ms: int = PROGRESS_DELAY_MS,
    on_dialog: Callable[[QtWidgets.QProgressDialog | None], None] | None = None,
) -> Any:
    """``work(progress, cancelled)``'s result, computed on a worker thread under a
    window-modal progress dialog. Raises Cancelled if the user cancelled (even if the
    work ended first, so nothing half-wanted is used), or whatever the work raised.
    ``on_dialog`` is told the dialog while it exists, then None."""
    thread = _Worker(work, window)
    dialog = QtWidgets.QProgressDialog(label, "Cancel", 0, 0, window)
    dialog.setWindowTitle(title)
    dialog.setWindowModality(QtCore.Qt.WindowModality.WindowModal)
    dialog.setMinimumDuration(delay_ms)
    dialog.setAutoReset(False)
    dialog.setAutoClose(False)
    dialog.canceled.connect(thread.request_cancel)

    def show_progress(done: int, total: int) -> None:
        if total > 0:
            dialog.setMaximum(total)
            dialog.setValue(min(done, total))

    thread.progressed.connect(show_progress)
    loop = QtCore.QEventLoop()
    thread.finished.connect(loop.quit)  # queued: runs inside exec, however quick
    if on_dialog is not None:
        on_dialog(dialog)
    try:
        thread.start()
        loop.exec()
        thread.wait()
    finally:
        if on_dialog is not None:
            on_dialog(None)
        canceled = dialog.wasCanceled()
        dialog.close()
        dialog.deleteLater()
        thread.deleteLater()
    if canceled or isinstance(thread.error, Cancelled):
        raise Cancelled("cancelled")
    if thread.error is not None:
        raise thread.error
    return thread.result
