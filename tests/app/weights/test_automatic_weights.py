"""Weights → Automatic Weights in the window: bone heat over the whole skin or the
highlighted vertices only, off the GUI thread behind the progress dialog, one undo step;
Cancel leaves the weights untouched."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from window_weight_rigs import (
    STRAY_JOINT,
    assert_csr_equal,
    assert_same_bits,
    dense,
    skin_arrays,
    trigger,
    write_stray_rig,
)

import app.weights.automatic as automatic
from skeleton_core.weights import auto_weights
from skeleton_core.weights.diagnostics import diagnose

pytestmark = pytest.mark.usefixtures("dialogs")


@pytest.fixture
def recorded(monkeypatch):
    """The calls of bone heat the window makes: (thread is the GUI's, progress seen,
    cancelled() at the start) each; the real function computes."""
    calls = []

    def recording(rig, vertices=None, max_influences=4, *, progress, cancelled):
        seen = []

        def report(fraction: float) -> None:
            seen.append(fraction)
            progress(fraction)

        calls.append((threading.current_thread() is threading.main_thread(), seen, cancelled()))
        return auto_weights(rig, vertices, max_influences, progress=report, cancelled=cancelled)

    monkeypatch.setattr(automatic, "auto_weights", recording)
    return calls


def test_automatic_weights_of_the_whole_skin_are_one_undo_step(make_window, models_dir, recorded):
    window = make_window(models_dir / "Model1")
    window.diagnostics_dock.show()
    original = window.state.rig
    matrix, arrays = np.array(original.weights), skin_arrays(original)
    trigger(window, "weights.automatic.whole_skin")
    expected = auto_weights(original, max_influences=window.weights.settings.max_influences)
    rig = window.state.rig
    assert rig is not original and rig.skeleton is original.skeleton
    assert_csr_equal(rig.weights, expected.weights)
    # On a worker thread, its progress reaching 1 through the dialog's hooks.
    [(on_gui_thread, seen, cancelled)] = recorded
    assert not on_gui_thread and not cancelled
    assert seen == sorted(seen) and seen[-1] == 1.0
    assert window.undo_stack.count() == 1
    assert window.undo_stack.undoText() == expected.title
    assert window.state.previous_rig is original  # the Difference map's "weights before"
    assert window.statusBar().currentMessage() == expected.report
    # The diagnostics follow the new weights.
    panel = window.diagnostics
    assert [(f.kind, f.joint) for f in panel.findings] == [(f.kind, f.joint) for f in diagnose(rig)]
    window.undo_stack.undo()
    assert window.state.rig is original
    assert_same_bits(np.asarray(window.state.rig.weights), matrix)
    for name, array in skin_arrays(window.state.rig).items():
        assert_same_bits(array, arrays[name])
    window.undo_stack.redo()
    assert_csr_equal(window.state.rig.weights, expected.weights)


def test_automatic_weights_on_the_highlighted_island_change_only_it(
    make_window, models_dir, tmp_path, recorded
):
    base, vertex = write_stray_rig(models_dir, tmp_path / "rig")
    window = make_window(base, size=(900, 520))
    window.diagnostics_dock.show()
    panel = window.diagnostics
    island = next(f for f in panel.findings if f.kind == "islands" and f.joint == STRAY_JOINT)
    panel.select_finding(island)
    highlighted = np.array(window.state.highlighted_vertices)
    assert vertex in highlighted
    before = window.state.rig
    trigger(window, "weights.automatic.highlighted")
    expected = auto_weights(before, highlighted, window.weights.settings.max_influences)
    after = window.state.rig
    assert_csr_equal(after.weights, expected.weights)
    # Every other row bit for bit as it was.
    others = np.setdiff1d(np.arange(before.num_vertices), highlighted)
    assert_same_bits(dense(after.weights)[others], dense(before.weights)[others])
    assert set(window.weights.last.changed_vertices.tolist()) <= set(highlighted.tolist())
    assert dense(after.weights)[vertex, STRAY_JOINT] < 1e-3
    # The diagnosis ran again: the island is gone, and so its highlight.
    assert not any(f.kind == "islands" and f.joint == STRAY_JOINT for f in panel.findings)
    assert len(window.state.highlighted_vertices) == 0
    window.undo_stack.undo()
    assert window.state.rig is before


def test_with_nothing_highlighted_nothing_is_re_weighted(make_window, models_dir, recorded):
    window = make_window(models_dir / "Model1")
    rig = window.state.rig
    trigger(window, "weights.automatic.highlighted")
    assert window.state.rig is rig and window.undo_stack.count() == 0 and recorded == []
    assert "No highlighted vertices" in window.statusBar().currentMessage()


def test_cancel_leaves_the_weights_untouched(make_window, models_dir, monkeypatch):
    from PySide6 import QtCore, QtWidgets

    window = make_window(models_dir / "Model1")
    rig = window.state.rig
    weights = np.array(rig.weights)
    pressed = threading.Event()
    stopped = []

    def waits_for_cancel(rig, vertices=None, max_influences=4, *, progress, cancelled):
        assert pressed.wait(30), "Cancel was never pressed"
        try:
            return auto_weights(
                rig, vertices, max_influences, progress=progress, cancelled=cancelled
            )
        except automatic.Cancelled:
            stopped.append(True)  # bone heat itself stopped at its first check
            raise

    def press_cancel():  # the dialog's Cancel button, once the dialog exists
        dialog = window.weights.automatic.dialog
        if dialog is None:
            QtCore.QTimer.singleShot(10, press_cancel)
            return
        dialog.findChild(QtWidgets.QPushButton).click()
        pressed.set()

    monkeypatch.setattr(automatic, "auto_weights", waits_for_cancel)
    QtCore.QTimer.singleShot(0, press_cancel)
    assert window.weights.automatic.whole_skin() is None
    assert stopped == [True]
    assert window.state.rig is rig
    assert_same_bits(np.asarray(window.state.rig.weights), weights)
    assert window.undo_stack.count() == 0
    assert window.weights.automatic.dialog is None
    assert "cancelled" in window.statusBar().currentMessage()
