"""Posed-mesh export, from the window and from the command line."""

from __future__ import annotations

import struct

import numpy as np
import pytest
import pyvista as pv

from app.cli.main import build_parser, main
from app.model.state import ViewerState, to_radians
from app.render.offscreen import export_posed_mesh
from skeleton_core import load_rig, read_obj, write_pose


@pytest.fixture
def posed_state(models_dir) -> ViewerState:
    state = ViewerState()
    state.set_rig(load_rig(models_dir / "Model1"))
    pose = np.zeros((18, 3))
    pose[13] = [10, -20, -60]
    pose[6] = [-70, 0, 5]
    state.set_pose(to_radians(pose))
    return state


def test_exported_obj_keeps_vertex_order_and_faces(posed_state, tmp_path):
    path = tmp_path / "posed.obj"
    export_posed_mesh(posed_state, path)
    mesh = read_obj(path)
    rig = posed_state.rig
    np.testing.assert_array_equal(mesh.vertices, rig.skin(posed_state.pose).astype(np.float64))
    np.testing.assert_array_equal(mesh.faces, rig.mesh.faces)


@pytest.mark.parametrize("suffix", [".ply", ".stl", ".vtp"])
def test_other_formats_hold_the_posed_surface(posed_state, tmp_path, suffix):
    path = tmp_path / f"posed{suffix}"
    export_posed_mesh(posed_state, path)
    mesh = pv.read(path)
    skinned = posed_state.rig.skin(posed_state.pose)
    if suffix == ".stl":  # STL stores triangles, not shared vertices
        np.testing.assert_allclose(
            np.sort(np.unique(mesh.points, axis=0), axis=0),
            np.sort(np.unique(skinned, axis=0), axis=0),
            atol=1e-6,
        )
    else:
        np.testing.assert_allclose(mesh.points, skinned, atol=1e-6)
    assert mesh.n_cells == len(posed_state.rig.mesh.faces)


def test_unknown_export_format_is_refused(posed_state, tmp_path):
    with pytest.raises(ValueError, match="use one of"):
        export_posed_mesh(posed_state, tmp_path / "posed.fbx")


def test_window_export_writes_the_current_pose(make_window, models_dir, tmp_path):
    window = make_window(models_dir / "Model1")
    window.select_joint(9)
    window.rotation_editor.spin_boxes[0].setValue(40)
    path = tmp_path / "from-window.obj"
    assert window.export_mesh(path)
    np.testing.assert_array_equal(
        read_obj(path).vertices, window.state.rig.skin(window.state.pose).astype(np.float64)
    )


def test_the_export_dialog_offers_binary_gltf_and_adds_the_chosen_suffix():
    from app.window.exports import MESH_FILTER, with_filter_suffix

    filters = MESH_FILTER.split(";;")
    assert "Binary glTF (*.glb)" in filters and filters[0] == "Wavefront OBJ (*.obj)"
    assert with_filter_suffix("out/posed", "Binary glTF (*.glb)") == "out/posed.glb"
    assert with_filter_suffix("out/posed.ply", "Binary glTF (*.glb)") == "out/posed.ply"
    assert with_filter_suffix("out/posed", "") == "out/posed"


def test_window_export_asks_where_and_writes_a_glb(
    make_window, models_dir, tmp_path, monkeypatch, dialogs
):
    from PySide6 import QtWidgets

    window = make_window(models_dir / "Model1")
    window.select_joint(13)
    window.rotation_editor.spin_boxes[2].setValue(-50)
    asked = []

    def save_as(parent, title, suggested, filters):
        asked.append((title, suggested, filters))
        return str(tmp_path / "posed"), "Binary glTF (*.glb)"

    monkeypatch.setattr(QtWidgets.QFileDialog, "getSaveFileName", save_as)
    window.choose_export()
    assert asked and "Binary glTF (*.glb)" in asked[0][2]
    assert dialogs == [], "the export failed"
    check_glb(tmp_path / "posed.glb", window.state)


def joint_names(rig) -> list[str]:
    skeleton = rig.skeleton
    return [name for name, joint in zip(skeleton.names, skeleton.is_joint, strict=True) if joint]


def check_glb(path, state) -> None:
    """``path`` is a binary glTF of the state's rig whose scene shows it in its pose."""
    data = path.read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data)
    assert (magic, version, length) == (b"glTF", 2, len(data))
    rig = state.rig
    loaded = load_rig(path)
    assert loaded.num_vertices == rig.num_vertices
    np.testing.assert_array_equal(loaded.mesh.faces, rig.mesh.faces)
    assert set(joint_names(loaded)) >= set(joint_names(rig))
    # The file holds the pose as its nodes' rest TRS, and weight rows normalised as
    # glTF requires.
    shown = loaded.skin(np.zeros((loaded.num_joints, 3)))
    np.testing.assert_allclose(shown, rig.normalized().skin(state.pose), atol=1e-5)


def test_window_save_image_writes_the_view_at_the_chosen_size(make_window, models_dir, tmp_path):
    from PIL import Image

    window = make_window(models_dir / "Model1")
    path = tmp_path / "view.png"
    assert window.save_image(path, (200, 150), transparent=True)
    image = np.asarray(Image.open(path))
    assert image.shape == (150, 200, 4)
    alpha = image[..., 3]
    # clear background, the (translucent in Mesh + skeleton mode) model drawn
    assert (alpha == 0).mean() > 0.3 and (alpha > 0).mean() > 0.05


# --- batch mode ------------------------------------------------------------------


def _pose_file(tmp_path, rig) -> str:
    degrees = np.zeros((rig.num_joints, 3))
    degrees[13] = [0, 0, -70]
    degrees[16] = [0, 0, 70]
    path = tmp_path / "pose.json"
    write_pose(path, rig.skeleton, degrees)
    return str(path), degrees


def test_batch_export_writes_the_posed_mesh(models_dir, tmp_path):
    rig = load_rig(models_dir / "Model2")
    pose_path, degrees = _pose_file(tmp_path, rig)
    out = tmp_path / "out.obj"
    assert main([str(models_dir / "Model2"), "--pose", pose_path, "--export", str(out)]) == 0
    np.testing.assert_array_equal(
        read_obj(out).vertices, rig.skin(to_radians(degrees)).astype(np.float64)
    )


def test_batch_screenshot_of_a_pose_is_not_blank_and_shows_the_pose(models_dir, tmp_path):
    from PIL import Image

    rig = load_rig(models_dir / "Model1")
    pose_path, _ = _pose_file(tmp_path, rig)
    base = [str(models_dir / "Model1"), "--size", "160x160", "--mode", "mesh"]
    posed, rest = tmp_path / "posed.png", tmp_path / "rest.png"
    assert main([*base, "--pose", pose_path, "--screenshot", str(posed)]) == 0
    assert main([*base, "--screenshot", str(rest)]) == 0
    a = np.asarray(Image.open(posed).convert("RGB")).astype(int)
    b = np.asarray(Image.open(rest).convert("RGB")).astype(int)
    assert len(np.unique(a.reshape(-1, 3), axis=0)) > 50  # shaded, not a flat fill
    assert np.abs(a - b).sum(axis=2).astype(bool).mean() > 0.01  # the arms moved


def test_batch_export_of_a_glb(models_dir, gltf_dir, tmp_path):
    """--export out.glb writes the rig in the pose, for a 6.837 rig and a glTF one."""
    for model in (models_dir / "Model2", gltf_dir / "RiggedFigure.gltf"):
        rig = load_rig(model)
        degrees = np.zeros((rig.num_joints, 3))
        degrees[5] = [20, -30, 45]
        pose_path = tmp_path / f"{rig.name}.json"
        write_pose(pose_path, rig.skeleton, degrees)
        out = tmp_path / f"{rig.name}.glb"
        assert main([str(model), "--pose", str(pose_path), "--export", str(out)]) == 0
        state = ViewerState()
        state.set_rig(rig)
        state.set_pose(to_radians(degrees))
        check_glb(out, state)


@pytest.mark.parametrize(
    "argv",
    [
        ["--pose", "missing.json", "--export", "x.obj"],
        ["--export", "x.fbx"],
        ["--screenshot", "x.jpg"],
        ["--joint", "no-such-joint", "--screenshot", "x.png"],
    ],
)
def test_batch_errors_are_one_line_and_exit_2(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("rigscope: error:") and err.count("\n") == 1


def test_bad_pose_file_is_one_line_and_exit_2(models_dir, tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"rotations_deg": [[0, 0, 0]]}')
    out = tmp_path / "never.obj"
    assert main([str(models_dir / "Model1"), "--pose", str(bad), "--export", str(out)]) == 2
    assert not out.exists()
    err = capsys.readouterr().err
    assert "bad.json" in err and err.count("\n") == 1


def test_help_documents_every_flag():
    text = build_parser().format_help()
    for flag in (
        "--pose",
        "--screenshot",
        "--export",
        "--size",
        "--mode",
        "--joint",
        "--transparent",
        "--view",
        "--skin",
        "model",
    ):
        assert flag in text


def test_python_m_app_is_the_same_program():
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-m", "app", "--help"], capture_output=True, text=True)
    assert done.returncode == 0 and "--screenshot" in done.stdout and "--export" in done.stdout


def test_window_glb_export_carries_the_timelines_clip(make_window, gltf_dir, tmp_path):
    from skeleton_core import load_animations, load_rig

    window = make_window(gltf_dir / "RiggedSimple.gltf")
    window.playback.set_active(1)  # the file's own clip
    window.playback.set_time(0.5)
    out = tmp_path / "carried.glb"
    assert window.export_mesh(out)
    rig = load_rig(out)
    (clip,) = load_animations(out, rig)
    original = window.playback.clip()
    assert (clip.start, clip.end) == pytest.approx((original.start, original.end), abs=1e-6)
    for t in (original.start, 0.7, original.end):
        np.testing.assert_allclose(
            rig.skin(clip.sample(t)), window.state.rig.skin(original.sample(t)), atol=1e-4
        )
