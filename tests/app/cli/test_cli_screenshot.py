"""`rigscope MODEL --screenshot OUT.png ...`: off-screen images, and one-line errors (exit 2)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import exporter_fixtures
import matplotlib
import numpy as np
import pytest
import pyvista as pv
from handmade_rigs import write_two_skin_gltf
from PIL import Image
from real_rigs import cached_rig

from app.cli.main import main
from app.model.state import ViewerState
from app.render.scene import Scene
from skeleton_core import Rig, load_rig, read_obj, write_pose

ENV_WINDOW = "VTK_DEFAULT_OPENGL_WINDOW"


@pytest.fixture(autouse=True)
def restore_vtk_window_choice(monkeypatch):
    """main() picks VTK's EGL window through the environment: undo that after each test."""
    monkeypatch.setenv(ENV_WINDOW, "")
    monkeypatch.delenv(ENV_WINDOW)


@pytest.fixture
def model(models_dir: Path) -> Path:
    return models_dir / "Model1"


def shoot(capsys, *args) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def image(path: Path) -> np.ndarray:
    with Image.open(path) as picture:
        return np.asarray(picture.convert("RGBA")).astype(int)


def front_projection(rig: Rig, size: tuple[int, int]):
    """Where each vertex lands in a front-view image of ``size`` (the batch camera)."""
    plotter = pv.Plotter(off_screen=True, window_size=size)
    try:
        state = ViewerState()
        state.set_rig(rig)
        scene = Scene(plotter, state)
        scene.view("front")
        renderer = plotter.renderer
        pixels = []
        for point in rig.mesh.vertices:
            renderer.SetWorldPoint(*point, 1.0)
            renderer.WorldToDisplay()
            x, y, _ = renderer.GetDisplayPoint()
            pixels.append((round(size[1] - 1 - y), round(x)))
        normals = rig.vertex_normals.compute(np.asarray(rig.mesh.vertices, dtype=np.float32))
        return np.array(pixels), normals
    finally:
        plotter.close()


def test_weights_screenshot_of_a_joint(capsys, model, shot):
    out = shot("cli_weights_13.png")
    code, _, err = shoot(
        capsys,
        model,
        "--screenshot",
        out,
        "--size",
        "320x240",
        "--mode",
        "weights",
        "--joint",
        "13",
    )
    assert (code, err) == (0, "")
    assert out.is_file()
    with Image.open(out) as picture:
        assert picture.size == (320, 240)
    pixels = image(out)[:, :, :3]
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 200, "the image is blank"

    # Joint 13's heavily weighted skin is drawn in the map's top colours, its unweighted
    # skin in grey: check where the front-facing vertices land.
    rig = cached_rig(str(model))
    weights = np.asarray(rig.weights)[:, 13]
    where, normals = front_projection(rig, (320, 240))
    facing = normals[:, 2] > 0.8
    top = matplotlib.colormaps["viridis"](1.0)[:3]
    heavy = np.flatnonzero(facing & (weights > 0.95))
    none = np.flatnonzero(facing & (weights == 0))[::10]
    assert len(heavy) > 10 and len(none) > 10
    yellowish = [
        (lambda r, g, b: r > b + 40 and g > b + 40)(*pixels[tuple(where[v])]) for v in heavy
    ]
    assert np.mean(yellowish) > 0.8, f"joint 13's region is not drawn like {top}"
    greyish = [np.ptp(pixels[tuple(where[v])]) < 25 for v in none]
    assert np.mean(greyish) > 0.8, "zero-weight skin is not grey"


def test_weights_scalar_bar_fits_in_the_image(capsys, model, tmp_path):
    """The scalar bar's title and labels must not run off the image's right edge."""
    weights, mesh = tmp_path / "weights.png", tmp_path / "mesh.png"
    common = ["--size", "320x240", "--joint", "13"]
    assert shoot(capsys, model, "--screenshot", weights, "--mode", "weights", *common)[0] == 0
    assert shoot(capsys, model, "--screenshot", mesh, "--mode", "mesh", *common)[0] == 0
    edge = np.abs(image(weights)[:, -2:, :3] - image(mesh)[:, -2:, :3]).sum(axis=2)
    rows = np.flatnonzero(edge.max(axis=1) > 60)
    assert len(rows) == 0, f"text touches the right edge on rows {rows.min()}..{rows.max()}"


def test_each_mode_draws_a_different_picture(capsys, model, tmp_path):
    pictures = {}
    for mode in ("skeleton", "mesh", "both", "dominant"):
        out = tmp_path / f"{mode}.png"
        code, _, err = shoot(
            capsys, model, "--screenshot", out, "--size", "200x160", "--mode", mode
        )
        assert (code, err) == (0, ""), mode
        pictures[mode] = image(out)[:, :, :3]
        assert pictures[mode].shape == (160, 200, 3)
        assert len(np.unique(pictures[mode].reshape(-1, 3), axis=0)) > 50, f"{mode} is blank"
    names = list(pictures)
    for i, first in enumerate(names):
        for second in names[i + 1 :]:
            changed = np.abs(pictures[first] - pictures[second]).sum(axis=2) > 30
            assert changed.sum() > 200, f"{first} and {second} look the same"


def test_joint_by_name_or_index_is_the_same_picture(capsys, model, tmp_path):
    by_index, by_name, other = tmp_path / "i.png", tmp_path / "n.png", tmp_path / "o.png"
    args = ["--size", "160x120", "--mode", "weights"]
    name = cached_rig(str(model)).skeleton.names[16]
    assert shoot(capsys, model, "--screenshot", by_index, *args, "--joint", "16")[0] == 0
    assert shoot(capsys, model, "--screenshot", by_name, *args, "--joint", name)[0] == 0
    assert shoot(capsys, model, "--screenshot", other, *args, "--joint", "13")[0] == 0
    np.testing.assert_array_equal(image(by_index), image(by_name))
    assert np.abs(image(by_index) - image(other)).sum() > 0


def test_a_pose_file_poses_the_picture_and_the_export(capsys, model, tmp_path):
    rig = cached_rig(str(model))
    degrees = np.zeros((rig.num_joints, 3))
    degrees[13] = (0.0, 0.0, -70.0)
    degrees[6] = (45.0, 0.0, 0.0)
    pose = tmp_path / "pose.json"
    write_pose(pose, rig.skeleton, degrees)
    posed, bind = tmp_path / "posed.png", tmp_path / "bind.png"
    exported = tmp_path / "posed.obj"
    code, _, err = shoot(
        capsys,
        model,
        "--pose",
        pose,
        "--screenshot",
        posed,
        "--export",
        exported,
        "--size",
        "160x120",
    )
    assert (code, err) == (0, "")
    assert shoot(capsys, model, "--screenshot", bind, "--size", "160x120")[0] == 0
    assert (np.abs(image(posed) - image(bind)).sum(axis=2) > 30).sum() > 50
    mesh = read_obj(exported)
    np.testing.assert_allclose(mesh.vertices, rig.skin(np.radians(degrees)), atol=1e-5)
    np.testing.assert_array_equal(mesh.faces, rig.mesh.faces)


def test_a_file_that_asks_for_dual_quaternions_is_skinned_by_dqs(capsys, tmp_path):
    """dqs.fbx asks for DQS: the export of a pose is its DQS skin, and stderr says why;
    --skinning overrides it; chain.fbx (Linear) is skinned by LBS, nothing said."""
    from fbx_reference import DATA

    outputs = {}
    for name, flags in (("dqs", []), ("dqs", ["--skinning", "lbs"]), ("chain", [])):
        rig = load_rig(DATA / f"{name}.fbx")
        degrees = np.zeros((rig.num_joints, 3))
        for bone, angles in (("b0", (20, 0, 10)), ("b1", (50, 10, 80)), ("b2", (-30, 20, -70))):
            degrees[rig.skeleton.joint_index(bone)] = angles
        pose, exported = tmp_path / f"{name}.json", tmp_path / f"{name}{len(flags)}.obj"
        write_pose(pose, rig.skeleton, degrees)
        code, _, err = shoot(
            capsys, DATA / f"{name}.fbx", "--pose", pose, "--export", exported, *flags
        )
        assert code == 0, err
        outputs[name, len(flags)] = (err, read_obj(exported).vertices, rig, np.radians(degrees))
    err, points, rig, pose = outputs["dqs", 0]
    assert err == "dqs: the file asks for dual quaternions (DQS); skinned by DQS\n"
    np.testing.assert_allclose(points, rig.skin(pose, method="dqs"), atol=1e-5)
    assert np.abs(points - rig.skin(pose)).max() > 1e-2
    err, points, rig, pose = outputs["dqs", 2]
    assert err == "dqs: the file asks for dual quaternions (DQS); skinned by LBS (--skinning)\n"
    np.testing.assert_allclose(points, rig.skin(pose), atol=1e-5)
    err, points, rig, pose = outputs["chain", 0]
    assert err == ""
    np.testing.assert_allclose(points, rig.skin(pose), atol=1e-5)


def test_transparent_background(capsys, model, tmp_path):
    out = tmp_path / "clear.png"
    code, _, _ = shoot(capsys, model, "--screenshot", out, "--size", "120x100", "--transparent")
    assert code == 0
    alpha = image(out)[:, :, 3]
    assert alpha[0, 0] == 0 and alpha[-1, -1] == 0
    assert alpha.max() == 255, "the model is opaque"


def _malformed(tmp_path: Path, models_dir: Path) -> Path:
    base = tmp_path / "Bad"
    for suffix in (".obj", ".attach"):
        (tmp_path / f"Bad{suffix}").write_bytes((models_dir / f"Model1{suffix}").read_bytes())
    (tmp_path / "Bad.skel").write_text("0 0 0 -1\n1 2 three 0\n")
    return base


def _bad_gltf(tmp_path: Path) -> Path:
    path = tmp_path / "Bad.gltf"
    path.write_text('{"asset": {"version": "2.0"}, "nodes": [{"children": [7]}]}')
    return path


def _bad_pose(tmp_path: Path) -> Path:
    path = tmp_path / "pose.json"
    path.write_text('{"rotations_deg": [[1, 2]]}')
    return path


@pytest.mark.parametrize(
    "flags",
    [
        ["--size", "0x0"],
        ["--size", "320by240"],
        ["--size", "-5x100"],
        ["--mode", "nope"],
        ["--joint", "nope"],
        ["--joint", "99"],
        ["--joint", "-1"],
        ["--frobnicate"],
        ["--skin", "-1"],
        ["--skin", "two"],
        ["--skin", "1"],  # a 6.837 rig has the one skin 0
        ["MODEL={twins}", "--skin", "2"],
        ["MODEL={tmp}/Missing.gltf"],
        ["MODEL={bad_gltf}"],
        ["MODEL={bad_gltf}", "--skin", "0"],
        ["--pose", "{bad_pose}"],
        ["--pose", "{tmp}/no-such-pose.json"],
        ["MODEL={tmp}/Missing"],
        ["MODEL={malformed}"],
        ["OUT={tmp}/picture.jpg"],
        ["OUT={tmp}/no/such/folder/picture.png"],
    ],
    ids=lambda flags: " ".join(flags).replace("{", "").replace("}", ""),
)
def test_bad_flags_and_files_give_one_line_and_status_2(capsys, models_dir, model, tmp_path, flags):
    fill = {
        "tmp": str(tmp_path),
        "bad_pose": str(_bad_pose(tmp_path)),
        "malformed": str(_malformed(tmp_path, models_dir)),
        "twins": str(write_two_skin_gltf(tmp_path / "Twins.gltf")),
        "bad_gltf": str(_bad_gltf(tmp_path)),
    }
    flags = [flag.format(**fill) for flag in flags]
    chosen_model, out = str(model), str(tmp_path / "out.png")
    rest = []
    for flag in flags:
        if flag.startswith("MODEL="):
            chosen_model = flag.removeprefix("MODEL=")
        elif flag.startswith("OUT="):
            out = flag.removeprefix("OUT=")
        else:
            rest.append(flag)
    code, stdout, err = shoot(capsys, chosen_model, "--screenshot", out, "--size", "64x48", *rest)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"stderr should be one line, got: {err!r}"
    assert "Traceback" not in err and lines[0].strip()
    assert stdout == ""
    assert not Path(out).exists()


def test_missing_model_names_the_file(capsys, tmp_path):
    code, _, err = shoot(capsys, tmp_path / "Nowhere", "--screenshot", tmp_path / "x.png")
    assert code == 2
    assert "Nowhere" in err and err.count("\n") == 1


def test_batch_needs_no_x_server(model, tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.pop(ENV_WINDOW, None)
    out = tmp_path / "headless.png"
    done = subprocess.run(
        [sys.executable, "-m", "app", str(model), "--screenshot", str(out), "--size", "96x64"],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    with Image.open(out) as picture:
        assert picture.size == (96, 64)


def test_skin_errors_name_the_flag_and_the_choices(capsys, model, tmp_path):
    twins = write_two_skin_gltf(tmp_path / "Twins.gltf")
    out = tmp_path / "out.png"
    code, _, err = shoot(capsys, twins, "--skin", "5", "--screenshot", out)
    assert code == 2
    assert err.startswith("rigscope: error: --skin:") and err.count("\n") == 1
    assert "Twins.gltf" in err and "no skin 5" in err and "2 skins (indices 0..1)" in err
    code, _, err = shoot(capsys, model, "--skin", "1", "--screenshot", out)
    assert code == 2 and "1 skin (index 0)" in err
    assert not out.exists()


def test_skin_picks_one_of_several_in_batch_mode(capsys, tmp_path):
    twins = write_two_skin_gltf(tmp_path / "Twins.gltf")
    for skin, vertices in ((None, 10), (0, 4), (1, 6)):  # default: the whole scene
        out = tmp_path / f"skin-{skin}.obj"
        flags = [] if skin is None else ["--skin", skin]
        assert shoot(capsys, twins, *flags, "--export", out) == (0, "", "")
        assert read_obj(out).num_vertices == vertices, f"--skin {skin}"
    assert shoot(capsys, twins, "--skin", "0", "--screenshot", tmp_path / "a.png")[0] == 0
    assert shoot(capsys, twins, "--skin", "1", "--screenshot", tmp_path / "b.png")[0] == 0
    assert np.abs(image(tmp_path / "a.png") - image(tmp_path / "b.png")).sum() > 0


def model_mask(path: Path) -> np.ndarray:
    """Where a transparent-background screenshot shows the model."""
    return image(path)[:, :, 3] > 0


@pytest.mark.parametrize("name", ["RiggedSimple", "RiggedFigure", "SimpleSkin"])
@pytest.mark.parametrize("mode", ["mesh", "weights"])
def test_gltf_samples_in_batch_mode(capsys, gltf_dir, tmp_path, shot, name, mode):
    """Each sample, upright and fitted in front view; and kept for people in iso view."""
    rig = cached_rig(str(gltf_dir / f"{name}.gltf"))
    joint = 1 if name != "RiggedFigure" else rig.skeleton.names.index("arm_joint_L_2")
    common = ["--mode", mode, "--joint", joint, "--size", "280x320"]
    front = tmp_path / "front.png"
    code, _, err = shoot(
        capsys, gltf_dir / f"{name}.gltf", "--screenshot", front, *common, "--transparent"
    )
    assert (code, err) == (0, "")
    mask = model_mask(front)
    rows, columns = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    height, width = rows[-1] - rows[0], columns[-1] - columns[0]
    assert height > 0.7 * mask.shape[0], f"{name} is not fitted to the image's height"
    assert height > width, f"{name} does not stand upright"
    assert rows[0] > 0 and rows[-1] < mask.shape[0] - 1, f"{name} is cut off"
    iso = shot(f"{name}_{mode}_iso.png")
    code, _, err = shoot(
        capsys, gltf_dir / f"{name}.gltf", "--screenshot", iso, "--view", "iso", *common
    )
    assert (code, err) == (0, "")
    pixels = image(iso)[:, :, :3]
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 50, "the image is blank"
    if mode == "weights":
        top = np.array(matplotlib.colormaps["viridis"](1.0)[:3]) * 255
        near_top = (np.abs(pixels - top).sum(axis=2) < 90).sum()
        assert near_top > 50, "no skin is drawn in the colours of heavy weights"


def test_rigged_figure_is_head_up_in_front_view(capsys, gltf_dir, tmp_path):
    """The head box is at the top of the picture, the feet at the bottom: wider than the
    neck at the top rows, and two separate feet at the bottom."""
    out = tmp_path / "front.png"
    args = ["--mode", "mesh", "--size", "280x320", "--transparent"]
    assert shoot(capsys, gltf_dir / "RiggedFigure.gltf", "--screenshot", out, *args)[0] == 0
    mask = model_mask(out)
    rows = np.flatnonzero(mask.any(axis=1))
    span = rows[-1] - rows[0]
    head_row = mask[rows[0] + span // 20]
    feet_row = mask[rows[-1] - span // 40]
    runs = np.flatnonzero(np.diff(feet_row.astype(int)) == 1)
    assert len(runs) == 2, "the two feet are at the bottom"
    assert head_row.sum() > 0.15 * span, "the head is at the top"


@pytest.mark.parametrize(("up", "wide"), [(None, True), ("y", True), ("z", False)])
def test_up_turns_the_views(capsys, tmp_path, up, wide):
    """A y-up quadruped long in z: its side view is its profile, wider than tall; with
    --up z (for a file that breaks glTF's rule) the same view stands it on its tail."""
    model = exporter_fixtures.z_long_quadruped(tmp_path)
    out = tmp_path / "side.png"
    args = ["--mode", "mesh", "--view", "side", "--size", "240x240", "--transparent"]
    args += [] if up is None else ["--up", up]
    assert shoot(capsys, model, "--screenshot", out, *args)[0] == 0
    mask = model_mask(out)
    height = np.ptp(np.flatnonzero(mask.any(axis=1)))
    width = np.ptp(np.flatnonzero(mask.any(axis=0)))
    assert (width > 1.8 * height) if wide else (height > 1.8 * width)


def test_a_bad_up_axis_is_a_usage_error(capsys, model, tmp_path):
    code, _, err = shoot(capsys, model, "--up", "x", "--screenshot", tmp_path / "a.png")
    assert code == 2 and "--up" in err and not (tmp_path / "a.png").exists()


@pytest.mark.parametrize(("up", "expected"), [(None, "z"), ("y", "y")])
def test_a_z_up_usd_stage_is_shown_z_up_unless_told(tmp_path, up, expected):
    # Blender writes z-up stages: the batch views take the file's upAxis, as the window does.
    import usd_reference

    from app.cli.main import build_parser, load_state

    path = tmp_path / "z_up.usda"
    usd_reference.author(path, usd_reference.chain_spec(up_axis="Z"))
    argv = [str(path), "--screenshot", str(tmp_path / "z.png")]
    argv += [] if up is None else ["--up", up]
    assert load_state(build_parser().parse_args(argv)).up_axis == expected
