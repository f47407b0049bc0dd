"""Weight repairs in the window: the Weights menu, undo, saving, export, the unsaved-changes
prompt and crash recovery of the weights."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6 import QtWidgets
from window_weight_rigs import (
    STRAY_JOINT,
    assert_csr_equal,
    assert_same_bits,
    dense,
    skin_arrays,
    trigger,
    write_stray_rig,
)

from app.document.weight_recovery import WEIGHTS_SUFFIX, read_weights, write_weights
from app.model.state import DisplayMode
from skeleton_core import load_rig
from skeleton_core.io.attach_format import read_attach
from skeleton_core.weights import repair

Button = QtWidgets.QMessageBox.StandardButton


def answers(window, **values):
    """The menu's parameter dialogs answer ``values``; returns what they were asked."""
    asked = []

    def ask(parent, title, prompt, fields):
        asked.append((title, prompt, [key for key, _, _ in fields]))
        return values

    window.weights.ask = ask
    return asked


def test_limit_total_from_the_menu_is_the_core_result_and_the_colours_follow(
    make_window, models_dir, dialogs
):
    window = make_window(models_dir / "Model1")
    before = window.state.rig
    window.state.set_display_mode(DisplayMode.WEIGHTS)
    window.select_joint(13)
    asked = answers(window, max_influences=4)
    trigger(window, "weights.choose_limit_total")
    assert asked == [("Limit Total", "Limit Total all vertices:", ["max_influences"])]
    expected = repair.limit_total(before, 4)
    rig = window.state.rig
    assert rig is not before and rig.skeleton is before.skeleton
    assert_csr_equal(rig.weights, expected.weights)
    # The heatmap on screen is the new weight column, the dominant map the new argmax.
    mesh = window.viewport.mesh
    np.testing.assert_array_equal(mesh.point_data["weight"], expected.weights.toarray()[:, 13])
    assert not np.array_equal(mesh.point_data["weight"], dense(before.weights)[:, 13])
    np.testing.assert_array_equal(
        mesh.point_data["dominant"], np.argmax(expected.weights.toarray(), axis=1)
    )
    assert window.statusBar().currentMessage() == expected.report
    assert window.diagnostics.repair.report.text() == expected.report
    assert window.undo_stack.undoText() == "Limit total 4"


def test_the_skin_is_posed_by_the_new_weights(make_window, models_dir, dialogs):
    window = make_window(models_dir / "Model1")
    window.select_joint(13)
    window.rotation_editor.spin_boxes[2].setValue(-60)
    window.weights.limit_total(2)
    rig = window.state.rig
    np.testing.assert_allclose(
        np.asarray(window.viewport.mesh.points), rig.skin(window.state.pose), atol=1e-6
    )
    assert rig.skin_weights.max_influences == 2


def test_a_repair_keeps_pose_selection_camera_keys_and_history(make_window, models_dir, dialogs):
    window = make_window(models_dir / "Model1")
    window.select_joint(16)
    window.rotation_editor.spin_boxes[0].setValue(35)
    window.clips.set_key()
    window.viewport.plotter.renderer.camera.azimuth = 40.0
    camera = window.viewport.plotter.renderer.camera
    position, keys = camera.position, window.playback.keys
    pose, count = window.state.pose.copy(), window.undo_stack.count()
    trigger(window, "weights.normalize")  # Model1's rows are off by up to 4e-4
    assert window.undo_stack.count() == count + 1
    np.testing.assert_array_equal(window.state.pose, pose)
    assert window.state.selected_joint == 16
    assert window.viewport.plotter.renderer.camera.position == position
    assert window.playback.keys == keys
    window.undo_stack.undo()
    window.undo_stack.undo()  # then the key, then the rotation: the history is whole
    assert window.playback.keys != keys


def test_undo_restores_the_exact_weights(make_window, models_dir, dialogs):
    window = make_window(models_dir / "Model1")
    window.state.set_display_mode(DisplayMode.WEIGHTS)
    original = window.state.rig
    matrix = np.array(original.weights)
    arrays = skin_arrays(original)
    column = np.array(window.viewport.mesh.point_data["weight"])
    window.weights.clean(0.01)
    window.weights.limit_total(3)
    window.weights.smooth(2)
    assert window.state.rig is not original
    for _ in range(3):
        window.undo_stack.undo()
    rig = window.state.rig
    assert_same_bits(np.asarray(rig.weights), matrix)
    for name, array in skin_arrays(rig).items():
        assert_same_bits(array, arrays[name])
    np.testing.assert_array_equal(window.viewport.mesh.point_data["weight"], column)
    window.undo_stack.redo()
    assert_csr_equal(window.state.rig.weights, repair.clean(original, 0.01).weights)


def test_smooth_one_joint_or_all_from_the_dialog(make_window, models_dir, dialogs):
    window = make_window(models_dir / "Model1")
    window.select_joint(9)
    before = window.state.rig
    answers(window, iterations=2, all_joints=False)
    trigger(window, "weights.choose_smooth")
    assert_csr_equal(window.state.rig.weights, repair.smooth(before, before, 2, joint=9).weights)
    answers(window, iterations=1, all_joints=True)
    middle = window.state.rig
    trigger(window, "weights.choose_smooth")
    assert_csr_equal(window.state.rig.weights, repair.smooth(middle, middle, 1).weights)


def test_clean_on_the_highlighted_vertices_only(make_window, models_dir, dialogs):
    window = make_window(models_dir / "Model1")
    before = window.state.rig
    vertices = np.arange(100, 400)
    window.state.highlighted_vertices = vertices
    window.weights.settings.only_highlighted = True
    asked = answers(window, epsilon=0.02)
    trigger(window, "weights.choose_clean")
    assert asked[0][1] == "Clean 300 highlighted vertices:"
    expected = repair.clean(before, 0.02, vertices=vertices)
    assert_csr_equal(window.state.rig.weights, expected.weights)
    changed = window.weights.last.changed_vertices
    assert len(changed) and set(changed.tolist()) <= set(vertices.tolist())
    assert window.diagnostics.repair.epsilon.value() == 0.02  # the dock shows the setting


def test_cancelled_dialog_and_nothing_to_change_push_nothing(make_window, models_dir, dialogs):
    window = make_window(models_dir / "Model1")
    window.weights.ask = lambda *args: None
    trigger(window, "weights.choose_limit_total")
    # Rows of one weight 1.0: nothing to limit, nothing to normalise.
    whole = np.flatnonzero((dense(window.state.rig.weights) == 1.0).any(axis=1))
    assert len(whole) > 10
    window.state.highlighted_vertices = whole
    window.weights.settings.only_highlighted = True
    window.weights.limit_total(20)
    assert window.undo_stack.count() == 0
    assert "no selected vertex has more than 20" in window.statusBar().currentMessage()


# --- saving ------------------------------------------------------------------------


def test_save_weights_as_round_trips_through_the_attach_reader(
    make_window, models_dir, tmp_path, monkeypatch, dialogs
):
    window = make_window(models_dir / "Model1")
    window.weights.limit_total(4)
    assert "*" in window.windowTitle()
    asked = []

    def save_as(parent, title, suggested, filters):
        asked.append((title, suggested))
        return str(tmp_path / "limited.attach"), filters

    monkeypatch.setattr(QtWidgets.QFileDialog, "getSaveFileName", save_as)
    trigger(window, "weights.save_weights_as")
    assert asked and asked[0][1].endswith("Model1.attach")
    rig = window.state.rig
    read = read_attach(tmp_path / "limited.attach", rig.num_joints, rig.num_vertices)
    np.testing.assert_array_equal(read, rig.weights.toarray())  # repr() round-trips
    assert "*" not in window.windowTitle()


def test_a_rig_with_root_weight_is_refused_and_told_why(
    make_window, models_dir, tmp_path, monkeypatch, dialogs
):
    window = make_window(models_dir / "Model1")
    weights = dense(window.state.rig.weights)
    weights[5, 0] = 0.2
    window.state.set_weights_rig(window.state.rig.with_weights(weights))
    monkeypatch.setattr(
        QtWidgets.QFileDialog, "getSaveFileName", lambda *a: pytest.fail("asked for a file")
    )
    assert not window.weights.save_weights_as()
    assert not window.weights.write_weights_file(tmp_path / "w.attach")
    assert not (tmp_path / "w.attach").exists()
    assert len(dialogs) == 2
    kind, title, text = dialogs[0]
    assert kind == "critical" and title == "Cannot save weights"
    assert "root joint (joint 0) has weight on 1 vertex" in text and "no column" in text
    dialogs.clear()


def test_the_glb_export_writes_the_repaired_weights(make_window, models_dir, tmp_path, dialogs):
    window = make_window(models_dir / "Model1")
    window.weights.limit_total(4)
    rig = window.state.rig
    assert window.exports.export_mesh(tmp_path / "limited.glb")
    loaded = load_rig(tmp_path / "limited.glb")
    names = list(loaded.skeleton.names)
    columns = [names.index(name) for name in rig.skeleton.names]
    written = dense(loaded.weights)[:, columns]
    np.testing.assert_allclose(written, rig.weights.toarray(), atol=1e-6)
    assert np.count_nonzero(written, axis=1).max() == 4


# --- the document ------------------------------------------------------------------


@pytest.fixture
def asked(monkeypatch):
    """The Save / Discard / Cancel and restore questions: records (title, text), answers
    with ``asked.answer`` (Cancel by default)."""

    class Asked(list):
        answer = Button.Cancel

    record = Asked()

    def question(parent, title, text, *args, **kwargs):
        record.append((title, text))
        return record.answer

    monkeypatch.setattr(QtWidgets.QMessageBox, "question", question)
    return record


def test_the_prompt_names_unsaved_weights_and_save_saves_them(
    make_window, models_dir, tmp_path, monkeypatch, asked
):
    window = make_window(models_dir / "Model1")
    window.ask_before_discarding = True
    window.weights.limit_total(4)
    window.close()
    assert asked == [
        ("Unsaved changes", "There are unsaved changes to the weights. Save them first?")
    ]
    assert window.isVisible()
    window.select_joint(3)
    window.rotation_editor.spin_boxes[0].setValue(10)
    asked.clear()
    asked.answer = Button.Save
    out = tmp_path / "saved.attach"
    monkeypatch.setattr(QtWidgets.QFileDialog, "getSaveFileName", lambda *a: (str(out), ""))
    window.document.pose_path = tmp_path / "pose.json"
    window.close()
    assert asked[0][1].startswith("There are unsaved changes to the pose and weights")
    assert not window.isVisible()
    np.testing.assert_array_equal(read_attach(out, 18, 13336), window.state.rig.weights.toarray())


def test_undoing_to_the_saved_weights_is_unmodified(make_window, models_dir, tmp_path, dialogs):
    window = make_window(models_dir / "Model1")
    window.weights.limit_total(4)
    assert window.weights.write_weights_file(tmp_path / "w.attach")
    window.weights.clean(0.01)
    assert "weights" in [part.name for part in window.document.modified_parts()]
    window.undo_stack.undo()
    assert window.document.modified_parts() == []


def test_unsaved_weights_are_written_for_recovery(make_window, models_dir, qtbot, dialogs):
    window = make_window(models_dir / "Model1")
    window.weights.limit_total(4)
    path = window.recovery.path_for(window.rig_path, None, WEIGHTS_SUFFIX)
    recovery = window.recovery
    qtbot.waitUntil(lambda: (recovery.wait(), path.exists())[1], timeout=5000)
    rig = window.state.rig
    assert_csr_equal(read_weights(path, rig.weights.shape), rig.weights)


def test_weights_left_by_a_crash_are_restored(make_window, models_dir, tmp_path, asked):
    base, vertex = write_stray_rig(models_dir, tmp_path / "rig")
    first = make_window()
    fixed = repair.clean(load_rig(base), 0.5)  # what the crashed session had made
    path = first.recovery.path_for(base, None, WEIGHTS_SUFFIX)
    path.parent.mkdir(parents=True)
    write_weights(path, fixed.weights)
    asked.answer = Button.Yes
    assert first.open_rig(base)
    assert [title for title, _ in asked] == ["Restore weights?"]
    rig = first.state.rig
    assert_csr_equal(rig.weights, fixed.weights)
    assert dense(rig.weights)[vertex, STRAY_JOINT] == 0.0
    assert "*" in first.windowTitle()
    assert first.undo_stack.undoText() == "Restore weights"
    first.undo_stack.undo()
    assert dense(first.state.rig.weights)[vertex, STRAY_JOINT] > 0.0


def test_a_corrupt_weights_recovery_file_is_ignored(make_window, models_dir, asked):
    window = make_window()
    path = window.recovery.path_for(models_dir / "Model1", None, WEIGHTS_SUFFIX)
    path.parent.mkdir(parents=True)
    path.write_bytes(b"PK\x03\x04 not really a zip")
    assert window.open_rig(models_dir / "Model1")
    assert asked == [] and window.undo_stack.count() == 0
    window.recovery.wait()
    assert not path.exists()


def test_a_repair_under_cor_binds_the_repaired_rig_off_the_gui_thread(
    make_window, sample_base, monkeypatch
):
    window = make_window(sample_base)
    assert window.skinning.choose_method("cor")
    prepared = []
    original = window.skinning.prepare

    def prepare(rig, method):
        prepared.append((rig, method, "cor" in rig._deformers))
        return original(rig, method)

    monkeypatch.setattr(window.skinning, "prepare", prepare)
    window.weights.limit_total(2)
    rig = window.state.rig
    # The repaired rig was bound before it was shown, through the dialog's worker.
    assert prepared == [(rig, "cor", False)]
    assert window.state.skinning_method == "cor"
    np.testing.assert_allclose(
        window.viewport.scene.mesh.points,
        rig.skin(window.state.shown_pose(), method="cor"),
        atol=1e-6,
    )


def test_undo_of_a_repair_binds_the_earlier_rig_to_cor_off_the_gui_thread(
    make_window, sample_base, monkeypatch
):
    import threading

    window = make_window(sample_base)
    original = window.state.rig
    window.weights.limit_total(2)  # under LBS: only LBS is bound to either rig
    assert window.skinning.choose_method("cor")  # binds the repaired rig
    bound_on = []
    real = type(original).deformer

    def deformer(rig, method="lbs", **options):
        if method == "cor" and not rig.is_bound("cor"):
            bound_on.append((rig, threading.current_thread() is threading.main_thread()))
        return real(rig, method, **options)

    monkeypatch.setattr(type(original), "deformer", deformer)
    window.undo_stack.undo()
    assert window.state.rig is original and window.state.skinning_method == "cor"
    assert bound_on == [(original, False)]  # on the dialog's worker, not the GUI thread
    np.testing.assert_allclose(
        window.viewport.scene.mesh.points,
        original.skin(window.state.shown_pose(), method="cor"),
        atol=1e-6,
    )


def test_cancelling_cor_during_a_repair_leaves_weights_and_method(
    make_window, sample_base, monkeypatch
):
    import app.window.skinning_selector as skinning_commands
    from skeleton_core.errors import Cancelled

    window = make_window(sample_base)
    assert window.skinning.choose_method("cor")
    rig = window.state.rig

    def cancelled(*args, **kwargs):  # the user presses Cancel in the progress dialog
        raise Cancelled("cancelled")

    monkeypatch.setattr(skinning_commands, "run_with_progress", cancelled)
    assert window.weights.limit_total(2) is None
    assert window.state.rig is rig and window.state.skinning_method == "cor"
    assert window.undo_stack.count() == 0
    assert "cancelled" in window.statusBar().currentMessage()


def test_only_highlighted_with_nothing_highlighted_repairs_nothing(make_window, models_dir):
    window = make_window(models_dir / "Model1")
    rig = window.state.rig
    window.weights.settings.only_highlighted = True
    window.state.highlighted_vertices = []
    assert window.weights.limit_total(4) is None
    assert window.state.rig is rig and window.undo_stack.count() == 0
    assert "No highlighted vertices" in window.statusBar().currentMessage()


def test_a_glb_export_saves_a_gltf_rigs_repaired_weights(make_window, gltf_dir, tmp_path, dialogs):
    window = make_window(gltf_dir / "RiggedFigure.gltf")
    assert window.weights.limit_total(1) is not None
    assert [part.name for part in window.document.modified_parts()] == ["weights"]
    assert not window.weights.save_weights()  # its root is not joint 0: no .attach
    assert [(kind, title) for kind, title, _ in dialogs] == [("critical", "Cannot save weights")]
    assert ".glb" in dialogs.pop()[2]  # it says where they can go
    out = tmp_path / "figure.glb"
    assert window.export_mesh(out)
    assert not window.document.modified_parts()  # the .glb holds them
    reread = load_rig(out)
    np.testing.assert_allclose(dense(reread.weights), dense(window.state.rig.weights), atol=1e-6)
