"""`rigscope RIG --report [--json]` and `--skinning`: the report's numbers against a plain
recomputation from the formulas, its worst-frame rule over a clip, CoR's progress line,
and the skinning method of screenshots, exports and frame meshes."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from real_rigs import cached_rig

from app.cli.main import main
from app.render import offscreen
from skeleton_core import (
    DEFORMERS,
    KeyedClip,
    Rig,
    load_animations,
    load_rig,
    read_obj,
    write_clip,
    write_pose,
)

ENV_WINDOW = "VTK_DEFAULT_OPENGL_WINDOW"
METHODS = ("lbs", "dqs", "cor")
ELBOW = 14  # Model1's left elbow (13 the shoulder): its forearm is joint 14's region


@pytest.fixture(autouse=True)
def restore_vtk_window_choice(monkeypatch):
    """main() picks VTK's EGL window through the environment: undo that after each test."""
    monkeypatch.setenv(ENV_WINDOW, "")
    monkeypatch.delenv(ENV_WINDOW)


@pytest.fixture
def model1(models_dir: Path) -> Rig:
    return cached_rig(str(models_dir / "Model1"))


def elbow_pose(rig: Rig, degrees: float = -110.0) -> np.ndarray:
    angles = np.zeros((rig.num_joints, 3))
    angles[ELBOW, 2] = degrees
    return angles


@pytest.fixture
def elbow_file(tmp_path: Path, model1: Rig) -> Path:
    path = tmp_path / "elbow.json"
    write_pose(path, model1.skeleton, elbow_pose(model1))
    return path


def run(capsys, *args) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_every_method_is_registered():
    assert set(METHODS) <= set(DEFORMERS)


# --- plain references, from the formulas ------------------------------------------------


def plain_area(p, face) -> float:
    a, b, c = (np.asarray(p[k], dtype=float) for k in face)
    u, v = b - a, c - a
    x, y, z = u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]
    return 0.5 * math.sqrt(x * x + y * y + z * z)


def plain_volume(p, faces) -> float:
    total = 0.0
    for face in faces:
        a, b, c = (np.asarray(p[k], dtype=float) for k in face)
        total += float(
            a
            @ np.array(
                [b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0]]
            )
        )
    return total / 6.0


def plain_area_change(bind, posed, faces) -> np.ndarray:
    """Per vertex, the mean over its triangles of log2(posed area / bind area) (Model1
    has no degenerate triangle)."""
    sums, counts = np.zeros(len(bind)), np.zeros(len(bind))
    for face in faces:
        ratio = math.log2(plain_area(posed, face) / plain_area(bind, face))
        for corner in face:
            sums[corner] += ratio
            counts[corner] += 1
    return sums / counts


def numpy_area_change(bind, posed, faces) -> np.ndarray:
    """The same, vectorised straight from the formula (for many frames)."""

    def areas(p):
        p = np.asarray(p, dtype=float)
        return 0.5 * np.linalg.norm(
            np.cross(p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]]), axis=1
        )

    ratio = np.log2(areas(posed) / areas(bind))
    sums = np.zeros(len(bind))
    for corner in range(3):
        np.add.at(sums, faces[:, corner], ratio)
    return sums / np.bincount(faces.ravel(), minlength=len(bind))


def size_of(rig: Rig) -> float:
    rest = np.asarray(rig.rest_points, dtype=float)
    return float(np.linalg.norm(rest.max(axis=0) - rest.min(axis=0)))


def top_regions(rig: Rig, change: np.ndarray, count: int = 5) -> list[tuple[int, float]]:
    dominant = np.argmax(
        rig.weights.toarray() if hasattr(rig.weights, "toarray") else np.asarray(rig.weights),
        axis=1,
    )
    means = {}
    for joint in range(rig.num_joints):
        mine = np.abs(change[dominant == joint])
        if len(mine):
            means[joint] = float(mine.mean())
    return sorted(means.items(), key=lambda item: (-item[1], item[0]))[:count]


# --- the report at one pose --------------------------------------------------------------


def test_the_report_numbers_equal_a_plain_recomputation(
    capsys, model1, models_dir, elbow_file, tmp_path
):
    out = tmp_path / "report.json"
    code, text, err = run(
        capsys, models_dir / "Model1", "--pose", elbow_file, "--report", "--json", out, "--quiet"
    )
    assert code == 0, err
    assert err == "", "--quiet: no progress lines"
    report = json.loads(out.read_text())
    assert report["format"] == "rigscope-report" and report["closed"] is True
    assert list(report["methods"]) == list(METHODS)
    faces, bind = model1.mesh.faces, model1.rest_points
    bind_volume = plain_volume(bind, faces)
    size = size_of(model1)
    pose = elbow_pose(model1)
    lbs = model1.skin(np.radians(pose), method="lbs")
    for method in METHODS:
        entry = report["methods"][method]
        points = model1.skin(np.radians(pose), method=method)
        assert entry["volume_ratio"] == pytest.approx(
            plain_volume(points, faces) / bind_volume, rel=1e-9
        )
        change = plain_area_change(bind, points, faces)
        expected = np.percentile(change, [5, 50, 95])
        got = [entry["area_change_log2"][k] for k in ("p5", "p50", "p95")]
        np.testing.assert_allclose(got, expected, atol=1e-9)
        largest = max(
            math.dist(map(float, p), map(float, q)) for p, q in zip(points, lbs, strict=True)
        )
        assert entry["max_difference_from_lbs"] == pytest.approx(
            largest / size, rel=1e-9, abs=1e-15
        )
        top = [(j["index"], j["mean_abs_log2_area_change"]) for j in entry["top_joints"]]
        expected_top = top_regions(model1, change)
        assert [j for j, _ in top] == [j for j, _ in expected_top]
        np.testing.assert_allclose([v for _, v in top], [v for _, v in expected_top], atol=1e-9)
        assert entry["frame"] is None and entry["per_frame"] is None
        label = {"lbs": "LBS", "dqs": "DQS", "cor": "CoR"}[method]
        block = text.split(f"\n{label} (", 1)[1].split("\n\n", 1)[0]
        assert f"{entry['volume_ratio']:.4f}x bind" in block
        assert f"p50 {entry['area_change_log2']['p50']:+.4f}" in block
        assert f"{100 * entry['max_difference_from_lbs']:.3f}% of the model's size" in block
    assert report["methods"]["lbs"]["max_difference_from_lbs"] == 0.0
    # The canonical artefact: bent, LBS loses volume that DQS and CoR keep.
    volumes = {m: report["methods"][m]["volume_ratio"] for m in METHODS}
    assert 1 - volumes["lbs"] > 2 * abs(1 - volumes["dqs"])
    assert 1 - volumes["lbs"] > 2 * abs(1 - volumes["cor"])
    # The elbow's neighbourhood changes most.
    assert {j["index"] for j in report["methods"]["lbs"]["top_joints"][:2]} == {13, ELBOW}
    assert "mean |log2 area change|" in text


def test_an_open_skin_has_no_volume(capsys, gltf_dir, tmp_path):
    out = tmp_path / "simple.json"
    code, text, err = run(
        capsys, gltf_dir / "RiggedSimple.gltf", "--report", "--json", out, "--quiet"
    )
    assert code == 0, err
    report = json.loads(out.read_text())
    assert report["closed"] is False and report["edges"]["boundary"] > 0
    assert all(entry["volume_ratio"] is None for entry in report["methods"].values())
    assert "undefined (the skin is open)" in text
    assert f"open: {report['edges']['boundary']} boundary edges" in text


# --- over a clip -------------------------------------------------------------------------


@pytest.fixture
def bend_clip(tmp_path: Path, model1: Rig) -> Path:
    """Keys bending the elbow 0, -60, -120 degrees over 0.5 s: at 8 fps, 5 frames."""
    skeleton = model1.skeleton
    angles = np.zeros((3, skeleton.num_joints, 3))
    angles[1, ELBOW, 2], angles[2, ELBOW, 2] = np.radians(-60), np.radians(-120)
    rotations = np.stack([skeleton.pose_from_euler(a).rotations for a in angles])
    path = tmp_path / "bend.json"
    write_clip(path, skeleton, KeyedClip("bend", (0.0, 0.25, 0.5), rotations))
    return path


def test_over_a_clip_each_method_is_reported_at_its_worst_frame(
    capsys, model1, models_dir, bend_clip, tmp_path
):
    out = tmp_path / "clip.json"
    code, text, err = run(
        capsys, models_dir / "Model1", "--clip", bend_clip, "--fps", 8, "--report", "--json", out
    )
    assert code == 0, err
    assert "frame 5/5" in err
    report = json.loads(out.read_text())
    from skeleton_core import read_clip

    clip = read_clip(bend_clip, model1.skeleton).to_clip(model1.skeleton)
    times = np.linspace(0.0, 0.5, 5)
    np.testing.assert_allclose(report["times"], times)
    assert "worst frame" in report["rule"] and "worst frame" in text
    faces, bind = model1.mesh.faces, model1.rest_points
    size = size_of(model1)
    for method in METHODS:
        entry = report["methods"][method]
        means, changes, differences = [], [], []
        for t in times:
            pose = clip.sample(t)
            points = model1.skin(pose, method=method)
            change = numpy_area_change(bind, points, faces)
            means.append(np.abs(change).mean())
            changes.append(change)
            delta = points.astype(float) - model1.skin(pose, method="lbs")
            differences.append(np.sqrt((delta**2).sum(axis=1)).max() / size)
        np.testing.assert_allclose(entry["per_frame"]["mean_abs_area_change"], means, rtol=1e-9)
        np.testing.assert_allclose(
            entry["per_frame"]["max_difference"], differences, rtol=1e-9, atol=1e-15
        )
        worst = int(np.argmax(means))
        assert worst == 4, "the most bent frame is the worst"
        assert entry["frame"] == worst and entry["time"] == pytest.approx(times[worst])
        np.testing.assert_allclose(
            [entry["area_change_log2"][k] for k in ("p5", "p50", "p95")],
            np.percentile(changes[worst], [5, 50, 95]),
            atol=1e-9,
        )
        assert entry["max_difference_from_lbs"] == pytest.approx(
            differences[worst], rel=1e-9, abs=1e-15
        )
        assert f"[frame {worst + 1}, t = {times[worst]:.3f} s]" in text


# --- CoR's precompute, the JSON file, bad flags ---------------------------------------------


def test_cor_precompute_progress_goes_to_stderr_and_quiet_silences_it(
    capsys, models_dir, monkeypatch, tmp_path
):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    shot = tmp_path / "cor.png"
    code, _, err = run(
        capsys, models_dir / "Model1", "--skinning", "cor", "--size", "64x48", "--screenshot", shot
    )
    assert code == 0, err
    assert "\rCoR: preparing " in err and err.endswith("\n")
    done, total = err.strip().rsplit(" ", 1)[1].split("/")
    assert done == total
    assert any((tmp_path / "cache" / "Rigscope" / "Rigscope").rglob("*")), "CoR's work is cached"
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "other-cache"))
    code, _, err = run(
        capsys,
        models_dir / "Model1",
        "--skinning",
        "cor",
        "--quiet",
        "--size",
        "64x48",
        "--screenshot",
        shot,
    )
    assert code == 0 and err == ""


def test_the_json_is_written_atomically(capsys, models_dir, monkeypatch, tmp_path):
    out = tmp_path / "report.json"
    out.write_text("old")

    def fail(*_):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("os.replace", fail)
    code, _, err = run(capsys, models_dir / "Model1", "--report", "--json", out, "--quiet")
    assert code == 2 and "No space left on device" in err
    assert out.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--json", "r.json"], "--json: writes the report; add --report"),
        (["--skinning", "dqs", "--export", "x.glb"], "glTF and UsdSkel skin by LBS"),
        (["--skinning", "dqs", "--export", "x.usdz"], "glTF and UsdSkel skin by LBS"),
        (["--skinning", "nope", "--report"], "invalid choice: 'nope'"),
    ],
)
def test_bad_flags_are_one_line(capsys, models_dir, tmp_path, flags, message):
    code, _, err = run(
        capsys,
        models_dir / "Model1",
        *[tmp_path / f if f.endswith((".json", ".glb")) else f for f in flags],
    )
    assert code == 2
    assert message in err and err.count("\n") == 1


# --- --skinning: screenshots, exports, frame meshes ---------------------------------------------


def pixels(path: Path) -> np.ndarray:
    with Image.open(path) as picture:
        return np.asarray(picture.convert("RGB")).astype(int)


def test_skinning_dqs_screenshot_differs_from_lbs(capsys, models_dir, elbow_file, tmp_path):
    shots = {}
    for method in (None, "lbs", "dqs"):
        shots[method] = tmp_path / f"{method}.png"
        flags = ["--skinning", method] if method else []
        code, _, err = run(
            capsys,
            models_dir / "Model1",
            "--pose",
            elbow_file,
            "--mode",
            "mesh",
            "--size",
            "160x160",
            "--screenshot",
            shots[method],
            *flags,
        )
        assert code == 0, err
    np.testing.assert_array_equal(pixels(shots[None]), pixels(shots["lbs"]))
    changed = np.any(pixels(shots["lbs"]) != pixels(shots["dqs"]), axis=2)
    assert changed.sum() > 10, "DQS moves the skin at the bent elbow"
    _, columns = np.nonzero(changed)
    assert columns.mean() < 80, "the changes are at the model's right arm (the image's left)"


@pytest.mark.parametrize("method", METHODS)
def test_skinning_applies_to_the_posed_mesh_export(
    capsys, model1, models_dir, elbow_file, tmp_path, method
):
    out = tmp_path / "posed.obj"
    code, _, err = run(
        capsys,
        models_dir / "Model1",
        "--pose",
        elbow_file,
        "--skinning",
        method,
        "--export",
        out,
        "--quiet",
    )
    assert code == 0, err
    expected = model1.skin(np.radians(elbow_pose(model1)), method=method)
    np.testing.assert_allclose(read_obj(out).vertices, expected, atol=1e-5)


def test_skinning_applies_to_a_clips_frames(capsys, model1, models_dir, bend_clip, tmp_path):
    out = tmp_path / "frames"
    code, _, err = run(
        capsys,
        models_dir / "Model1",
        "--clip",
        bend_clip,
        "--fps",
        4,
        "--skinning",
        "dqs",
        "--export-frames",
        out,
        "--quiet",
    )
    assert code == 0, err
    from skeleton_core import read_clip

    clip = read_clip(bend_clip, model1.skeleton).to_clip(model1.skeleton)
    for k, t in enumerate(offscreen.frame_times(clip, 4)):
        mesh = read_obj(out / offscreen.frame_name(k, 3, ".obj"))
        np.testing.assert_allclose(
            mesh.vertices, model1.skin(clip.sample(t), method="dqs"), atol=1e-5
        )
    assert not np.allclose(mesh.vertices, model1.skin(clip.sample(0.5)), atol=1e-4)


def test_a_difference_movie_compares_with_lbs(capsys, models_dir, bend_clip, tmp_path):
    out = tmp_path / "difference.gif"
    code, _, err = run(
        capsys,
        models_dir / "Model1",
        "--clip",
        bend_clip,
        "--fps",
        4,
        "--skinning",
        "dqs",
        "--mode",
        "difference",
        "--size",
        "240x240",
        "--movie",
        out,
        "--quiet",
    )
    assert code == 0, err
    import imageio.v3 as iio

    frames = iio.imread(out, index=None).astype(int)
    assert len(frames) == 3
    left = frames[..., :150, :]  # the model's right arm; the colour bar is on the right

    def orange(frame) -> int:  # pale yellow is no difference; orange to red, some
        return int(((frame[..., 0] - frame[..., 2]) > 110).sum())

    assert orange(left[0]) == 0, "at the bind pose DQS and LBS agree"
    assert orange(left[1]) > 0 and orange(left[2]) > 0, "bent, they differ at the elbow"


def test_a_clips_morph_weights_are_in_its_report(tmp_path):
    from distortion_reference import loop_area_change
    from gltf_reference import morph_file

    from app.cli import report
    from app.model.state import clip_frame

    path, _, _ = morph_file(tmp_path, "LINEAR")
    rig = load_rig(path)
    (clip,) = load_animations(path, rig)
    times = offscreen.frame_times(clip, 4)
    sampled = clip.sample_many(times)
    poses = [sampled.pose(k) for k in range(len(sampled))]
    morphs = [sampled.morph(k) for k in range(len(sampled))]
    frames = [clip_frame(sampled, k) for k in range(len(sampled))]
    (lbs,) = report.measure(rig, frames, ["lbs"], times)
    size = float(np.linalg.norm(np.ptp(rig.rest_points, axis=0)))
    expected = [
        np.abs(
            loop_area_change(
                rig.rest_points, rig.skin(pose, morph_weights=morph), rig.mesh.faces, size
            )
        ).mean()
        for pose, morph in zip(poses, morphs, strict=True)
    ]
    np.testing.assert_allclose(lbs.per_frame["mean_abs_area_change"], expected, atol=1e-9)
    assert max(expected) > 0.01  # the morph targets do change the areas
