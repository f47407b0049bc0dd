"""A brush stroke is part of the document's weights: it marks them unsaved (the title and
the unsaved-changes prompt), Save Weights As and a .glb export write it, crash recovery
brings it back after a SIGKILL, and the diagnostics follow it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
from PySide6 import QtCore, QtWidgets
from window_paint import FOREARM_JOINT, paint_forearm, send
from window_weight_rigs import STRAY_JOINT, dense, write_stray_rig

from skeleton_core import load_rig
from skeleton_core.io.attach_format import read_attach

Button = QtWidgets.QMessageBox.StandardButton
TESTS = Path(__file__).resolve().parents[2]  # tests/: window_paint for the children


def changed_rows(new: np.ndarray, old: np.ndarray) -> np.ndarray:
    return np.flatnonzero(np.any(new != old, axis=1))


def assert_painted_forearm(new: np.ndarray, old: np.ndarray) -> np.ndarray:
    """The stroke of ``paint_forearm``: FOREARM_JOINT's weight rose on the rows it
    changed, and they sum to 1. Returns those rows."""
    changed = changed_rows(new, old)
    assert len(changed) > 20
    assert np.all(new[changed, FOREARM_JOINT] > old[changed, FOREARM_JOINT])
    np.testing.assert_allclose(new[changed].sum(axis=1), 1.0, atol=1e-12)
    return changed


def test_a_stroke_marks_the_weights_unsaved_and_the_prompt_names_them(
    make_window, models_dir, monkeypatch
):
    window = make_window(models_dir / "Model1")
    assert "*" not in window.windowTitle()
    paint_forearm(window)
    assert "*" in window.windowTitle()
    assert [part.name for part in window.document.modified_parts()] == ["weights"]
    asked = []

    def question(parent, title, text, *args, **kwargs):
        asked.append((title, text))
        return Button.Cancel

    monkeypatch.setattr(QtWidgets.QMessageBox, "question", question)
    window.ask_before_discarding = True
    window.close()
    assert asked == [
        ("Unsaved changes", "There are unsaved changes to the weights. Save them first?")
    ]
    assert window.isVisible()
    window.undo_stack.undo()  # back to the weights as opened: nothing to save
    assert window.document.modified_parts() == []


def test_save_weights_as_writes_the_painted_weights(
    make_window, models_dir, tmp_path, monkeypatch, dialogs
):
    window = make_window(models_dir / "Model1")
    original = dense(window.state.rig.weights)
    paint_forearm(window)
    out = tmp_path / "painted.attach"
    monkeypatch.setattr(QtWidgets.QFileDialog, "getSaveFileName", lambda *a: (str(out), ""))
    assert window.weights.save_weights_as()
    rig = window.state.rig
    written = read_attach(out, rig.num_joints, rig.num_vertices)
    np.testing.assert_array_equal(written, dense(rig.weights))  # repr() round-trips
    assert_painted_forearm(written, original)
    assert "*" not in window.windowTitle()


def test_a_glb_export_carries_the_painted_weights(make_window, models_dir, tmp_path, dialogs):
    window = make_window(models_dir / "Model1")
    original = dense(window.state.rig.weights)
    paint_forearm(window)
    painted = dense(window.state.rig.weights)
    changed = assert_painted_forearm(painted, original)
    assert window.exports.export_mesh(tmp_path / "painted.glb")
    loaded = load_rig(tmp_path / "painted.glb")
    names = list(loaded.skeleton.names)
    columns = [names.index(name) for name in window.state.rig.skeleton.names]
    written = dense(loaded.weights)[:, columns]
    # The exporter normalises the rows as glTF requires (Model1's, which the stroke did
    # not touch, drift from 1 by up to 4e-4), in float32.
    np.testing.assert_allclose(written, painted / painted.sum(axis=1, keepdims=True), atol=1e-6)
    rise = painted[changed, FOREARM_JOINT] - original[changed, FOREARM_JOINT]
    big = rise > 1e-4  # well above float32's rounding
    assert big.sum() > 10
    assert np.all(written[changed[big], FOREARM_JOINT] > original[changed[big], FOREARM_JOINT])


def test_diagnostics_refresh_after_a_stroke_and_the_island_it_paints_out_goes(
    make_window, models_dir, tmp_path
):
    base, vertex = write_stray_rig(models_dir, tmp_path / "rig")
    window = make_window(base)
    window.diagnostics_dock.show()
    panel = window.diagnostics

    def islands() -> list:
        return [f for f in panel.findings if f.kind == "islands" and f.joint == STRAY_JOINT]

    assert [f.vertices.tolist() for f in islands()] == [[vertex]]
    before = dense(window.state.rig.weights)
    window.state.select_joint(STRAY_JOINT)
    settings = window.weights.paint
    # Subtract at full strength with a flat falloff: the stray weight goes to 0 under
    # the brush; the rest of the row takes it back in proportion.
    settings.mode, settings.falloff, settings.strength, settings.radius_px = (
        "subtract",
        "constant",
        1.0,
        4,
    )
    window.toggle_paint()
    viewport = window.viewport
    viewport.render_now()
    x, y, _ = viewport._to_display(
        viewport.plotter.renderer, window.state.rig.mesh.vertices[vertex]
    )
    assert viewport.vertex_at(x, y) == vertex
    types, left = QtCore.QEvent.Type, QtCore.Qt.MouseButton.LeftButton
    send(viewport, types.MouseButtonPress, x, y, left)
    assert islands(), "not diagnosed again while the stroke is shown live"
    send(viewport, types.MouseButtonRelease, x, y, QtCore.Qt.MouseButton.NoButton)
    after = dense(window.state.rig.weights)
    assert after[vertex, STRAY_JOINT] == 0.0
    assert changed_rows(after, before).tolist() == [vertex]
    expected = before[vertex] / (1.0 - before[vertex, STRAY_JOINT])
    expected[STRAY_JOINT] = 0.0
    np.testing.assert_allclose(after[vertex], expected, atol=1e-12)
    assert islands() == []  # diagnosed again once the stroke ended
    window.undo_stack.undo()
    assert [f.vertices.tolist() for f in islands()] == [[vertex]]


# --- crash recovery: a child paints and is killed, another restores -----------------

CHILD = textwrap.dedent(
    """
    import sys
    import numpy as np
    from PySide6 import QtWidgets
    app = QtWidgets.QApplication([])
    sys.path.insert(0, sys.argv[3])
    from window_paint import paint_forearm
    from app.window.main_window import MainWindow
    model, role, out = sys.argv[1], sys.argv[2], sys.argv[4]
    if role == "restore":
        QtWidgets.QMessageBox.question = staticmethod(
            lambda *a, **k: QtWidgets.QMessageBox.StandardButton.Yes)
    window = MainWindow(open_sample=False)
    window.resize(520, 380)
    window.show()
    app.processEvents()
    assert window.open_rig(model)
    if role == "paint":
        paint_forearm(window)
    weights = window.state.rig.weights
    np.save(out, weights.toarray() if hasattr(weights, "toarray") else np.asarray(weights))
    print(window.undo_stack.undoText(), flush=True)
    if role == "paint":
        app.exec()  # until killed
    """
)


def _child_command(model: Path, role: str, out: Path) -> list[str]:
    return [sys.executable, "-c", CHILD, str(model), role, str(TESTS), str(out)]


def _wait_for(pattern: str, folder: Path, seconds: float = 15.0) -> None:
    for _ in range(int(seconds * 10)):  # the debounced, atomic write of the recovery file
        if list(folder.glob(pattern)):
            break
        time.sleep(0.1)
    time.sleep(0.2)  # let an in-flight atomic rename finish


def test_a_stroke_survives_a_sigkill_via_recovery(models_dir, tmp_path):
    env = dict(
        os.environ, XDG_DATA_HOME=str(tmp_path / "data"), XDG_CONFIG_HOME=str(tmp_path / "config")
    )
    model = models_dir / "Model1"
    painted_file, restored_file = tmp_path / "painted.npy", tmp_path / "restored.npy"
    recovery_dir = tmp_path / "data" / "Rigscope" / "Rigscope" / "recovery"
    child = subprocess.Popen(
        _child_command(model, "paint", painted_file), env=env, stdout=subprocess.PIPE, text=True
    )
    try:
        assert child.stdout.readline().strip().startswith("Paint")  # the stroke's undo text
        _wait_for("*.weights.npz", recovery_dir)
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=10)
    assert child.returncode == -signal.SIGKILL
    assert list(recovery_dir.glob("*.weights.npz")), "no weights recovery file was written"
    painted = np.load(painted_file)
    assert_painted_forearm(painted, dense(load_rig(model).weights))

    restored = subprocess.run(
        _child_command(model, "restore", restored_file),
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert restored.returncode == 0, restored.stderr
    assert restored.stdout.strip().splitlines()[-1] == "Restore weights"
    assert np.load(restored_file).tobytes() == painted.tobytes()  # exactly
