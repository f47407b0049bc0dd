"""`rigscope RIG --animation/--clip ... --movie/--frames/--export-frames`: a clip's frames
rendered off-screen (one plotter and scene for all), progress on stderr, one-line errors
(exit 2), and no partial output when a render fails or is cancelled."""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as iio2
import imageio.v3 as iio
import numpy as np
import pytest
import pyvista as pv

from app.cli.main import main
from app.render import offscreen
from skeleton_core import KeyedClip, load_animations, load_rig, read_obj, write_clip

ENV_WINDOW = "VTK_DEFAULT_OPENGL_WINDOW"
SIZE = (64, 48)
FPS = 8
KEY_TIMES = (0.0, 0.25, 0.5)  # 0.5 s at 8 fps: 5 frames


@pytest.fixture(autouse=True)
def restore_vtk_window_choice(monkeypatch):
    """main() picks VTK's EGL window through the environment: undo that after each test."""
    monkeypatch.setenv(ENV_WINDOW, "")
    monkeypatch.delenv(ENV_WINDOW)


@pytest.fixture(scope="module")
def model1(models_dir: Path):
    return load_rig(models_dir / "Model1")


@pytest.fixture
def keys(tmp_path: Path, models_dir: Path, model1) -> Path:
    """A rigscope-clip file: three keys bending the arms and a leg of Model1."""
    skeleton = model1.skeleton
    angles = np.zeros((len(KEY_TIMES), skeleton.num_joints, 3))
    angles[1, 13] = (0, 0, 1.2)
    angles[2, 13] = (0, 0, -0.6)
    angles[1:, 4] = (0.8, 0, 0)
    rotations = np.stack([skeleton.pose_from_euler(a).rotations for a in angles])
    path = tmp_path / "keys.json"
    write_clip(path, skeleton, KeyedClip("bend", KEY_TIMES, rotations))
    return path


def clip_of(keys_path: Path, rig):
    from skeleton_core import read_clip

    return read_clip(keys_path, rig.skeleton).to_clip(rig.skeleton)


def run(capsys, *args) -> tuple[int, str]:
    code = main([str(a) for a in args])
    return code, capsys.readouterr().err


def common(models_dir: Path, keys: Path, *more) -> list:
    return [models_dir / "Model1", "--clip", keys, "--size", "64x48", "--fps", FPS, *more]


def assert_distinct_non_blank(frames: np.ndarray) -> None:
    for frame in frames:
        assert frame[..., :3].std() > 5  # more than the background
    assert np.abs(frames[0].astype(int) - frames[2]).sum() > 0  # the pose moved


def only_entries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# --- outputs ---------------------------------------------------------------------------


def test_frame_times_run_from_start_to_end_inclusive(model1, keys):
    clip = clip_of(keys, model1)
    np.testing.assert_allclose(offscreen.frame_times(clip, 8), np.arange(5) / 8)
    np.testing.assert_allclose(offscreen.frame_times(clip, 3), [0, 0.25, 0.5])  # 1.5 steps -> 2
    assert len(offscreen.frame_times(clip, 30)) == 16


def test_a_gif_holds_every_frame(capsys, models_dir, keys, tmp_path):
    out = tmp_path / "bend.gif"
    code, err = run(capsys, *common(models_dir, keys, "--movie", out, "--mode", "weights"))
    assert code == 0, err
    frames = iio.imread(out, index=None)
    assert frames.shape == (5, SIZE[1], SIZE[0], 3)
    assert_distinct_non_blank(frames)
    assert only_entries(tmp_path) == ["bend.gif", "keys.json"]  # no temporary file left


def test_png_frames_are_numbered_in_order(capsys, models_dir, keys, tmp_path):
    out = tmp_path / "frames"
    code, err = run(capsys, *common(models_dir, keys, "--frames", out, "--quiet"))
    assert code == 0, err
    names = only_entries(out)
    assert names == [f"frame_{k:04d}.png" for k in range(1, 6)]
    frames = np.stack([iio.imread(out / name) for name in names])
    assert frames.shape[1:3] == (SIZE[1], SIZE[0])
    assert_distinct_non_blank(frames)
    assert only_entries(tmp_path) == ["frames", "keys.json"]


def test_an_mp4_plays_every_frame(capsys, models_dir, keys, tmp_path):
    out = tmp_path / "bend.mp4"
    code, err = run(capsys, *common(models_dir, keys, "--movie", out, "--quiet"))
    assert code == 0, err
    with iio2.get_reader(out, format="FFMPEG") as reader:
        frames = np.stack([frame for frame in reader.iter_data()])
    assert frames.shape == (5, SIZE[1], SIZE[0], 3)
    assert_distinct_non_blank(frames)


def test_an_odd_sized_mp4_gets_even_sides(capsys, models_dir, keys, tmp_path):
    out = tmp_path / "odd.mp4"
    args = common(models_dir, keys, "--movie", out, "--quiet")
    args[args.index("64x48")] = "33x25"
    assert run(capsys, *args)[0] == 0
    with iio2.get_reader(out, format="FFMPEG") as reader:
        assert reader.get_data(0).shape == (26, 34, 3)


@pytest.mark.parametrize("mesh_format", ["vtp", "obj"])
def test_exported_frames_are_the_skin_at_each_frame_time(
    capsys, models_dir, keys, model1, tmp_path, mesh_format
):
    out = tmp_path / "meshes"
    code, err = run(
        capsys, *common(models_dir, keys, "--export-frames", out, "--format", mesh_format)
    )
    assert code == 0, err
    clip = clip_of(keys, model1)
    times = offscreen.frame_times(clip, FPS)
    names = only_entries(out)
    assert names == [f"frame_{k:04d}.{mesh_format}" for k in range(1, len(times) + 1)]
    for name, t in zip(names, times, strict=True):
        expected = model1.skin(clip.sample(t))
        if mesh_format == "vtp":
            mesh = pv.read(out / name)
            np.testing.assert_array_equal(np.asarray(mesh.points), expected)
            np.testing.assert_array_equal(mesh.regular_faces, model1.mesh.faces)
        else:
            mesh = read_obj(out / name)
            np.testing.assert_allclose(mesh.vertices, expected, atol=1e-5)
    assert "frame 5/5" in err


def test_a_gltf_files_own_animation_by_name_or_index(capsys, gltf_dir, tmp_path):
    figure = gltf_dir / "RiggedFigure.gltf"
    for which, out in (("0", tmp_path / "a"), ("animation 0", tmp_path / "b")):
        code, err = run(
            capsys, figure, "--animation", which, "--export-frames", out, "--fps", "4", "--quiet"
        )
        assert code == 0, err
    rig = load_rig(figure)
    (clip,) = load_animations(figure, rig)
    assert len(only_entries(tmp_path / "a")) == len(offscreen.frame_times(clip, 4)) == 6
    assert only_entries(tmp_path / "a") == only_entries(tmp_path / "b")


def test_the_camera_is_fitted_once_to_the_whole_clip(monkeypatch, models_dir, keys, model1):
    from app.cli.main import build_parser, load_state

    cameras, shown = [], []
    real = pv.Plotter.screenshot

    def spy(self, *args, **kwargs):
        cameras.append((self.camera.position, self.camera.focal_point, self.camera.zoom))
        shown.append(np.asarray(self.renderer.actors["mesh"].mapper.dataset.points).copy())
        return real(self, *args, **kwargs)

    monkeypatch.setattr(pv.Plotter, "screenshot", spy)
    monkeypatch.setenv(ENV_WINDOW, "vtkEGLRenderWindow")
    state = load_state(build_parser().parse_args([str(models_dir / "Model1")]))
    clip = clip_of(keys, model1)
    times = offscreen.frame_times(clip, FPS)
    images = []
    offscreen.render_clip(state, clip, times, lambda k, image: images.append(image), SIZE)
    assert len(images) == len(times)
    assert all(c[:2] == cameras[0][:2] for c in cameras)
    for points, t in zip(shown, times, strict=True):  # the scene's own arrays, in place
        np.testing.assert_allclose(points, model1.skin(clip.sample(t)), atol=1e-5)
    x0, x1, y0, y1, z0, z1 = offscreen.clip_bounds(model1, clip, times, 0.0)
    for points in shown:
        assert np.all(points.min(axis=0) >= (x0, y0, z0))
        assert np.all(points.max(axis=0) <= (x1, y1, z1))


# --- progress ----------------------------------------------------------------------------


def test_progress_goes_to_stderr_in_place_and_quiet_silences_it(capsys, models_dir, keys, tmp_path):
    code, err = run(capsys, *common(models_dir, keys, "--frames", tmp_path / "a"))
    assert code == 0
    assert err.startswith("\rframe 1/5") and "\rframe 3/5" in err
    assert err.endswith("frame 5/5\n") and err.count("\n") == 1
    code, err = run(capsys, *common(models_dir, keys, "--frames", tmp_path / "b", "--quiet"))
    assert (code, err) == (0, "")


# --- errors --------------------------------------------------------------------------------


@pytest.mark.parametrize("wanted", ["walk", "1", "-1"])
def test_a_clip_that_is_not_there_is_one_line_naming_the_clips(capsys, gltf_dir, tmp_path, wanted):
    out = tmp_path / "x.gif"
    code, err = run(capsys, gltf_dir / "RiggedFigure.gltf", "--animation", wanted, "--movie", out)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("rigscope: error: --animation:")
    assert f"no animation {wanted!r}" in err and "0 'animation 0'" in err
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--movie", "{tmp}/x.gif"], "need --animation or --clip"),
        (["--animation", "0", "--movie", "{tmp}/x.gif"], "only a glTF or FBX file holds"),
        (["--clip", "{keys}", "--movie", "{tmp}/x.avi"], "--movie: use one of .gif, .mp4"),
        (["--clip", "{keys}", "--export", "{tmp}/x.obj"], "only a .glb or USD file holds the clip"),
        (["--clip", "{tmp}/missing.json", "--movie", "{tmp}/x.gif"], "--clip: "),
        (["--clip", "{keys}", "--animation", "0", "--movie", "{tmp}/x.gif"], "not allowed"),
        (["--clip", "{keys}", "--movie", "{tmp}/x.gif", "--fps", "0"], "--fps"),
        (["--clip", "{keys}", "--movie", "{tmp}/x.gif", "--transparent"], "--transparent"),
        (["--clip", "{keys}"], "need --movie"),
    ],
)
def test_bad_flags_are_one_line_exit_2(capsys, models_dir, keys, tmp_path, args, message):
    args = [a.format(tmp=tmp_path, keys=keys) for a in args]
    code, err = run(capsys, models_dir / "Model1", *args)
    assert code == 2, err
    assert err.count("\n") == 1 and message in err, err
    assert only_entries(tmp_path) == ["keys.json"]


def test_frames_into_a_folder_that_is_not_empty_are_refused(capsys, models_dir, keys, tmp_path):
    out = tmp_path / "full"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    code, err = run(capsys, *common(models_dir, keys, "--frames", out))
    assert code == 2 and "is not empty" in err and err.count("\n") == 1
    assert only_entries(out) == ["mine.txt"]
    empty = tmp_path / "empty"
    empty.mkdir()
    assert run(capsys, *common(models_dir, keys, "--frames", empty, "--quiet"))[0] == 0
    assert len(only_entries(empty)) == 5


def fail_on_third_frame(monkeypatch, error: BaseException) -> None:
    real, calls = pv.Plotter.screenshot, []

    def screenshot(self, *args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise error
        return real(self, *args, **kwargs)

    monkeypatch.setattr(pv.Plotter, "screenshot", screenshot)


@pytest.mark.parametrize("kind", ["--movie gif", "--movie mp4", "--frames"])
@pytest.mark.parametrize(
    ("error", "status"), [(RuntimeError("GPU on fire"), 2), (KeyboardInterrupt(), 130)]
)
def test_a_failure_midway_leaves_no_output(
    capsys, monkeypatch, models_dir, keys, tmp_path, kind, error, status
):
    flag, _, suffix = kind.partition(" ")
    out = tmp_path / (f"out.{suffix}" if suffix else "frames")
    fail_on_third_frame(monkeypatch, error)
    code, err = run(capsys, *common(models_dir, keys, flag, out))
    assert code == status
    assert err.endswith("\n") and err.splitlines()[-1].startswith("rigscope: ")
    assert only_entries(tmp_path) == ["keys.json"]  # neither the output nor a temporary


def test_a_failed_movie_keeps_the_old_file(capsys, monkeypatch, models_dir, keys, tmp_path):
    out = tmp_path / "old.gif"
    out.write_bytes(b"old")
    fail_on_third_frame(monkeypatch, RuntimeError("no"))
    assert run(capsys, *common(models_dir, keys, "--movie", out))[0] == 2
    assert out.read_bytes() == b"old"
    assert only_entries(tmp_path) == ["keys.json", "old.gif"]


def test_the_cancel_check_stops_and_writes_nothing(monkeypatch, models_dir, keys, model1, tmp_path):
    from app.cli.main import build_parser, load_state

    monkeypatch.setenv(ENV_WINDOW, "vtkEGLRenderWindow")
    state = load_state(build_parser().parse_args([str(models_dir / "Model1")]))
    clip = clip_of(keys, model1)
    progress: list[tuple[int, int]] = []
    with pytest.raises(offscreen.Cancelled):
        offscreen.write_movie(
            state,
            clip,
            tmp_path / "x.gif",
            FPS,
            SIZE,
            progress=lambda done, total: progress.append((done, total)),
            cancelled=lambda: len(progress) == 2,
        )
    assert progress == [(1, 5), (2, 5)]
    with pytest.raises(offscreen.Cancelled):
        offscreen.export_frame_meshes(state, clip, tmp_path / "m", FPS, cancelled=lambda: True)
    assert only_entries(tmp_path) == ["keys.json"]


# --- the clip into a .glb ----------------------------------------------------------------


def test_export_glb_carries_the_clip(capsys, models_dir, keys, model1, tmp_path):
    out = tmp_path / "bend.glb"
    code, err = run(capsys, models_dir / "Model1", "--clip", keys, "--export", out)
    assert (code, err) == (0, "")
    rig = load_rig(out)
    (back,) = load_animations(out, rig)
    clip = clip_of(keys, model1)
    assert back.name == "bend" and (back.start, back.end) == pytest.approx((0.0, 0.5))
    expected = model1.normalized()
    for t in (0.0, 0.1, 0.3, 0.5):
        np.testing.assert_allclose(
            rig.skin(back.sample(t)), expected.skin(clip.sample(t)), atol=2e-5
        )


def test_exported_frames_carry_the_clips_morph_weights(capsys, tmp_path):
    from gltf_reference import morph_file

    path, _, _ = morph_file(tmp_path, "LINEAR")
    out = tmp_path / "frames"
    code, err = run(capsys, path, "--animation", "0", "--export-frames", out, "--fps", "4")
    assert code == 0, err
    rig = load_rig(path)
    (clip,) = load_animations(path, rig)
    times = offscreen.frame_times(clip, 4)
    names = only_entries(out)
    assert len(names) == len(times)
    for name, t in zip(names, times, strict=True):
        expected = rig.skin(clip.sample(t), morph_weights=clip.sample_morph_weights(t))
        np.testing.assert_allclose(read_obj(out / name).vertices, expected, atol=1e-5)


def test_an_fbx_files_own_animation(capsys, tmp_path):
    from fbx_reference import DATA

    path, out = DATA / "chain.fbx", tmp_path / "frames"
    code, err = run(capsys, path, "--animation", "Scene", "--export-frames", out, "--fps", "4")
    assert code == 0, err
    rig = load_rig(path)
    (clip,) = load_animations(path, rig)
    assert_frames_skin_the_clip(out, rig, clip)


def test_a_clip_from_another_file_is_matched_by_name(capsys, tmp_path):
    """A Mixamo-style animation without skin, played on a character with the same joint
    names (no prefix): the report line, then each frame the skin at the retargeted pose."""
    from skeleton_core.animation import retarget
    from skeleton_core.io import load_skeleton_and_clips
    from tests.retarget_fixtures import animation_only, character

    rig_path, walk = character(tmp_path / "character.glb"), animation_only(tmp_path / "walk.gltf")
    out = tmp_path / "meshes"
    code, err = run(capsys, rig_path, "--clip", walk, "--export-frames", out, "--fps", 4)
    assert code == 0, err
    assert "walk.gltf 'walk': matched 3 of 4 joints; unmatched in the clip: mixamorig:Tail" in err
    rig = load_rig(rig_path)
    source, (original,) = load_skeleton_and_clips(walk)
    clip, _ = retarget(original, source, rig.skeleton)
    times = offscreen.frame_times(clip, 4)
    names = only_entries(out)
    assert len(names) == len(times) == 5
    for name, t in zip(names, times, strict=True):
        np.testing.assert_allclose(
            read_obj(out / name).vertices, rig.skin(clip.sample(t)), atol=1e-5
        )


@pytest.mark.parametrize("clip_file", ["mixamo_clip.fbx", "walk.usdc"])
def test_a_clip_without_skin_from_fbx_or_usd_is_matched_by_name(capsys, tmp_path, clip_file):
    """--clip with Blender's FBX armature without a mesh, or a USD Skeleton and
    SkelAnimation only, on the mixamo character: the report line, then each frame the
    skin at the retargeted pose."""
    from fbx_reference import DATA
    from usd_reference import write_walk

    from skeleton_core.animation import retarget
    from skeleton_core.io import load_skeleton_and_clips

    path = DATA / clip_file if clip_file.endswith(".fbx") else tmp_path / clip_file
    if path.suffix == ".usdc":
        write_walk(path, skel_root=True)
    out, rig_path = tmp_path / "meshes", DATA / "mixamo.fbx"
    code, err = run(capsys, rig_path, "--clip", path, "--export-frames", out, "--fps", 4)
    assert code == 0, err
    name, unmatched = ("Scene", "mixamorig:Tail") if path.suffix == ".fbx" else ("Anim", "Tail")
    expected_line = (
        f"{clip_file} {name!r}: matched 3 of 3 joints; unmatched in the clip: {unmatched}"
    )
    assert err.splitlines()[0] == expected_line  # then the progress line
    rig = load_rig(rig_path)
    source, (original,) = load_skeleton_and_clips(path)
    clip, _ = retarget(original, source, rig.skeleton)
    assert_frames_skin_the_clip(out, rig, clip)


def test_a_clip_file_without_animations_is_one_line(capsys, tmp_path):
    from tests.retarget_fixtures import character

    rig_path = character(tmp_path / "character.glb")
    code, err = run(capsys, rig_path, "--clip", rig_path, "--export-frames", tmp_path / "o")
    assert code == 2
    assert err.strip() == "rigscope: error: --clip: character.glb has no animations"


def assert_frames_skin_the_clip(out, rig, clip) -> None:
    """The .obj frames in ``out`` (at 4 fps) are the rig skinned by the clip then."""
    times = offscreen.frame_times(clip, 4)
    names = only_entries(out)
    assert len(names) == len(times) > 1
    for entry, t in zip(names, times, strict=True):
        np.testing.assert_allclose(
            read_obj(out / entry).vertices, rig.skin(clip.sample(t)), atol=1e-5
        )
