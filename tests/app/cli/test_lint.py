"""``rigscope lint`` and the headless weight repairs (--clean, --limit, --normalize,
--smooth, --save-weights) of the rigscope command."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from weight_rigs import (
    clean_weights,
    mixamo_robot,
    strip_rig,
    unity_character,
    vertex,
    whole_scene_rig,
    write_rig,
)

from app.cli.main import main
from skeleton_core import load_rig, write_glb
from skeleton_core.weights import clean, diagnose, limit_total, normalize, smooth

# Model1 skinned with its weights after --clean 1e-3 --limit 4 --normalize, against its
# own weights, over random poses of up to 0.5 radians per axis and joint. Limit total
# drops weights of up to 0.13 (a vertex's fifth influence): a vertex some 0.3 from the
# joints that disagree by a few tenths of a radian moves by about 0.13 x 0.3 x 0.5 ~ 0.02,
# so the worst vertex stays within 0.04 (measured 0.031), 3.6% of the model's 1.12
# bounding-box diagonal; the mean over all vertices within 0.001 (measured 0.0005),
# 0.09% of it.
MAX_SKIN_DISTANCE = 0.04
MEAN_SKIN_DISTANCE = 1e-3
POSE_RANGE = 0.5


def with_attach(models_dir: Path, attach: Path, folder: Path) -> Path:
    """Model1's .skel and .obj beside ``attach``, as one rig in ``folder``."""
    folder.mkdir(exist_ok=True)
    for suffix in (".skel", ".obj"):
        shutil.copy(models_dir / f"Model1{suffix}", folder / f"Model1{suffix}")
    shutil.copy(attach, folder / "Model1.attach")
    return folder / "Model1"


def table_lines(stdout: str) -> list[list[str]]:
    """The table's rows split on runs of two or more spaces (cells hold single spaces)."""
    import re

    return [re.split(r"\s{2,}", line) for line in stdout.splitlines()[1:] if "  " in line]


def test_lint_model1_reports_the_influence_counts_numpy_counts(models_dir, tmp_path, capsys):
    out = tmp_path / "lint.json"
    assert main(["lint", str(models_dir / "Model1"), "--json", str(out), "--info"]) == 0
    stdout = capsys.readouterr().out
    weights = np.asarray(load_rig(models_dir / "Model1").weights)
    many = np.flatnonzero(np.count_nonzero(weights, axis=1) > 4)
    negligible = np.flatnonzero(((weights > 0) & (weights < 1e-3)).any(axis=1))
    rows = {row[0]: row for row in table_lines(stdout)}
    assert rows["too-many-influences"][1:4] == ["warning", "—", f"{len(many):,}"]
    assert rows["negligible-weights"][1:4] == ["info", "—", f"{len(negligible):,}"]
    assert stdout.rstrip().splitlines()[-1].startswith("Model1: 0 errors, ")
    document = json.loads(out.read_text())
    assert document["rig"] == "Model1"
    found = {f["kind"]: f for f in document["findings"] if f["joint"] is None}
    assert found["too-many-influences"]["vertices"] == many.tolist()
    assert found["negligible-weights"]["vertices"] == negligible.tolist()
    assert not [f for f in document["findings"] if f["severity"] == "error"]


def test_lint_max_influences_moves_the_limit(models_dir, capsys):
    assert main(["lint", str(models_dir / "Model1"), "--max-influences", "13"]) == 0
    assert "too-many-influences" not in capsys.readouterr().out
    assert main(["lint", str(models_dir / "Model1"), "--max-influences", "12"]) == 0
    weights = np.asarray(load_rig(models_dir / "Model1").weights)
    thirteen = int(np.count_nonzero(np.count_nonzero(weights, axis=1) > 12))
    assert f"{thirteen} vertices with more than 12 influences" in capsys.readouterr().out


def test_lint_exits_1_on_errors_and_lists_them(tmp_path, capsys):
    weights = clean_weights()
    weights[vertex(2, 1)] *= 1.5
    weights[vertex(7, 0)] = 0
    base = write_rig(tmp_path, strip_rig(weights))
    assert main(["lint", str(base), "--json", str(tmp_path / "out.json")]) == 1
    rows = table_lines(capsys.readouterr().out)
    assert [row[:4] for row in rows[:2]] == [
        ["row-sum", "error", "—", "1"],
        ["unweighted", "error", "—", "1"],
    ]
    document = json.loads((tmp_path / "out.json").read_text())
    assert [f["vertices"] for f in document["findings"][:2]] == [[vertex(2, 1)], [vertex(7, 0)]]


def test_lint_of_clean_weights_says_so(tmp_path, capsys):
    assert main(["lint", str(write_rig(tmp_path, strip_rig()))]) == 0
    assert capsys.readouterr().out == "Strip: no problems found in 48 vertices' weights\n"


@pytest.mark.parametrize(
    "args, message",
    [
        ([], "the following arguments are required: model"),
        (["nowhere/Model9"], "Model9: cannot read Model9.skel (no such file"),
        (["{model}", "--max-influences", "0"], "must be at least 1, not 0"),
        (["{model}", "--max-influences", "four"], "a whole number is needed"),
        (["{model}", "--json", "no/such/folder/out.json"], "cannot write"),
    ],
)
def test_lint_bad_usage_is_one_line_and_exit_2(models_dir, tmp_path, capsys, args, message):
    args = [a.format(model=models_dir / "Model1") for a in args]
    args = [str(tmp_path / a) if a.startswith("no/") else a for a in args]
    assert main(["lint", *args]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and "Traceback" not in captured.err
    assert captured.err.startswith("rigscope lint: error: ") and message in captured.err


# --- repairs on the command line -----------------------------------------------------


def test_repairs_then_lint_finds_no_influence_or_row_problems(models_dir, tmp_path, capsys):
    out = tmp_path / "repaired.attach"
    model = str(models_dir / "Model1")
    args = [model, "--clean", "1e-3", "--limit", "4", "--normalize", "--save-weights", str(out)]
    assert main(args) == 0
    reports = capsys.readouterr().err.splitlines()
    assert [line.split(":")[0] for line in reports] == ["Clean 0.001", "Limit total 4", "Normalize"]
    rig = load_rig(model)
    expected = normalize(limit_total(clean(rig, 1e-3).weights, 4).weights)
    assert reports[2] == expected.report
    base = with_attach(models_dir, out, tmp_path / "repaired")
    assert main(["lint", str(base)]) == 0
    stdout = capsys.readouterr().out
    for kind in ("row-sum", "unweighted", "too-many-influences", "negligible-weights"):
        assert kind not in stdout
    repaired = load_rig(base)
    np.testing.assert_array_equal(np.asarray(repaired.weights), expected.weights.toarray())
    rng = np.random.default_rng(0)
    worst, means = 0.0, []
    for _ in range(20):
        pose = rng.uniform(-POSE_RANGE, POSE_RANGE, size=(rig.num_joints, 3))
        moved = np.linalg.norm(
            repaired.skin(pose).astype(float) - rig.skin(pose).astype(float), axis=1
        )
        worst, means = max(worst, moved.max()), [*means, moved.mean()]
    assert worst <= MAX_SKIN_DISTANCE and np.mean(means) <= MEAN_SKIN_DISTANCE


def test_repairs_run_in_the_order_given(tmp_path, capsys):
    weights = clean_weights()
    rng = np.random.default_rng(5)
    weights[:, 1:] += rng.random((len(weights), 3)) * 0.3
    base = write_rig(tmp_path / "in", strip_rig(weights))
    rig = load_rig(base)
    first, second = tmp_path / "a.attach", tmp_path / "b.attach"
    assert main([str(base), "--limit", "1", "--clean", "0.3", "--save-weights", str(first)]) == 0
    assert main([str(base), "--clean", "0.3", "--smooth", "2", "--limit", "2", "--quiet",
                 "--save-weights", str(second)]) == 0  # fmt: skip
    assert capsys.readouterr().err.count("\n") == 2  # the first run's two reports only
    one = clean(limit_total(rig, 1).weights, 0.3).weights
    two = limit_total(smooth(clean(rig, 0.3).weights, rig, 2).weights, 2).weights
    for path, expected in ((first, one), (second, two)):
        back = load_rig(write_rig_with(base, path, tmp_path / path.stem))
        np.testing.assert_array_equal(np.asarray(back.weights), expected.toarray())
    assert not np.array_equal(one.toarray(), two.toarray())


def write_rig_with(base: Path, attach: Path, folder: Path) -> Path:
    folder.mkdir()
    for suffix in (".skel", ".obj"):
        shutil.copy(f"{base}{suffix}", folder / f"{base.name}{suffix}")
    shutil.copy(attach, folder / f"{base.name}.attach")
    return folder / base.name


def test_repaired_weights_go_into_the_glb_export(models_dir, tmp_path):
    out = tmp_path / "out.glb"
    model = str(models_dir / "Model1")
    assert main([model, "--clean", "1e-3", "--limit", "4", "--export", str(out), "--quiet"]) == 0
    rig = load_rig(model)
    expected = normalize(limit_total(clean(rig, 1e-3).weights, 4).weights).weights
    back = load_rig(out)
    np.testing.assert_allclose(back.weights.toarray(), expected.toarray(), atol=1e-7)
    assert back.skin_weights.max_influences == 4


@pytest.mark.parametrize(
    "args, message",
    [
        (["--clean", "1e-3"], "weight repairs need --save-weights"),
        (["--limit", "0", "--save-weights", "x.attach"], "must be at least 1"),
        (["--clean", "2", "--save-weights", "x.attach"], "a weight threshold lies in [0, 1)"),
        (["--normalize", "--save-weights", "x.txt"], "must be a .attach file"),
    ],
)
def test_repair_flags_bad_usage(models_dir, tmp_path, capsys, args, message):
    args = [str(tmp_path / a) if a.startswith("x.") else a for a in args]
    assert main([str(models_dir / "Model1"), *args]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
    assert list(tmp_path.iterdir()) == []


def test_save_weights_refuses_root_weight_and_says_why(tmp_path, capsys):
    weights = clean_weights()
    weights[vertex(0, 2), :2] = [0.1, 0.9]
    rig = strip_rig(weights)
    assert [f.kind for f in diagnose(rig)] == ["root-weight"]
    write_glb(tmp_path / "strip.glb", rig)
    out = tmp_path / "out.attach"
    assert main([str(tmp_path / "strip.glb"), "--save-weights", str(out)]) == 2
    err = capsys.readouterr().err
    assert "the root joint has weight on 1 vertex; .attach has no root column" in err
    assert not out.exists()


@pytest.mark.parametrize("bad", ["nan", "-0.25", "inf"])
def test_lint_reports_unsound_weights_as_errors_and_exits_1(models_dir, tmp_path, capsys, bad):
    lines = (models_dir / "Model1.attach").read_text().splitlines()
    broken = [7, 4000]  # 0-based vertex rows whose first weight goes bad
    for row in broken:
        values = lines[row].split()
        values[0] = bad
        lines[row] = " ".join(values)
    attach = tmp_path / "broken.attach"
    attach.write_text("\n".join(lines) + "\n")
    base = with_attach(models_dir, attach, tmp_path / "rig")
    out = tmp_path / "out.json"
    assert main(["lint", str(base), "--json", str(out)]) == 1
    document = json.loads(out.read_text())
    rows = [f for f in document["findings"] if f["kind"] == "row-sum"]
    assert rows and all(f["severity"] == "error" for f in rows)
    flagged = sorted({v for f in rows for v in f["vertices"]})
    assert flagged == broken  # Model1's own rows are within the tolerance
    # The rig itself still refuses such weights, naming the line.
    from skeleton_core import RigFormatError

    with pytest.raises(RigFormatError, match=r"broken\.attach:8:|Model1\.attach:8:"):
        load_rig(base)


# --- machine output ----------------------------------------------------------------


def expected_document(rig, weights=None) -> dict:
    """The lint document written from its schema (README), finding by finding."""
    findings = diagnose(rig, weights=weights)
    return {
        "rig": rig.name,
        "summary": {
            s: sum(f.severity == s for f in findings) for s in ("error", "warning", "info")
        },
        "findings": [
            {
                "kind": f.kind,
                "severity": f.severity,
                "joint": f.joint,
                "vertices": f.vertices.tolist(),
                "message": f.message,
                "joint_name": None if f.joint is None else rig.skeleton.names[f.joint],
            }
            for f in findings
        ],
    }


@pytest.mark.parametrize("flags", [["--json", "-"], ["--format", "json"]])
def test_lint_json_goes_to_stdout_and_the_table_to_stderr(models_dir, capsys, flags):
    model = str(models_dir / "Model1")
    assert main(["lint", model, *flags]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out) == expected_document(load_rig(models_dir / "Model1"))
    assert main(["lint", model]) == 0  # the same table as a plain run prints
    assert captured.err == capsys.readouterr().out
    assert captured.err.splitlines()[0].split() == [
        "kind",
        "severity",
        "joint",
        "vertices",
        "message",
    ]


def test_lint_json_on_stdout_keeps_the_exit_statuses(tmp_path, capsys):
    weights = clean_weights()
    weights[vertex(2, 1)] *= 1.5
    base = write_rig(tmp_path / "bad", strip_rig(weights))
    assert main(["lint", str(base), "--json", "-"]) == 1
    captured = capsys.readouterr()
    document = json.loads(captured.out)
    assert document == expected_document(load_rig(base))
    assert document["summary"]["error"] == 1
    assert "row-sum" in captured.err and captured.err.rstrip().endswith(
        "1 error, 0 warnings, 0 info"
    )
    assert main(["lint", str(write_rig(tmp_path / "good", strip_rig())), "--format", "json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out) == {
        "rig": "Strip",
        "summary": {"error": 0, "warning": 0, "info": 0},
        "findings": [],
    }
    assert captured.err == "Strip: no problems found in 48 vertices' weights\n"
    for args in (
        ["nowhere/Model9", "--json", "-"],
        [str(base), "--format", "json", "--json", "x.json"],
    ):
        assert main(["lint", *args]) == 2
        captured = capsys.readouterr()
        assert captured.out == "" and captured.err.startswith("rigscope lint: error: ")
    assert not (Path.cwd() / "x.json").exists()


def test_info_findings_are_counted_and_listed_with_info(tmp_path, capsys):
    weights = clean_weights()
    weights[vertex(0, 2), :2] = [0.1, 0.9]  # root weight: info
    glb = tmp_path / "strip.glb"
    write_glb(glb, strip_rig(weights))
    assert main(["lint", str(glb)]) == 0
    out = capsys.readouterr().out
    assert out == "strip: 0 errors, 0 warnings, 1 info (not listed: --info lists it)\n"
    assert main(["lint", str(glb), "--info"]) == 0
    rows = table_lines(capsys.readouterr().out)
    assert [row[:4] for row in rows] == [["root-weight", "info", "joint root", "1"]]


# --- real rigs and rigs as exporters write them ------------------------------------------


def warning_rows(stdout: str) -> list[list[str]]:
    return [row for row in table_lines(stdout) if row[1] != "info"]


@pytest.mark.parametrize("name", ["Model1", "Model2", "Model3", "Model4"])
def test_lint_of_the_6837_rigs_warns_of_their_influence_counts_only(models_dir, capsys, name):
    # Their weights are sound, but hold up to 13 influences where a game engine takes 4.
    assert main(["lint", str(models_dir / name)]) == 0
    weights = np.asarray(load_rig(models_dir / name).weights)
    many = int(np.count_nonzero(np.count_nonzero(weights, axis=1) > 4))
    rows = warning_rows(capsys.readouterr().out)
    assert [row[:4] for row in rows] == [["too-many-influences", "warning", "—", f"{many:,}"]]


def test_lint_of_robot_expressive_and_rigged_figure_finds_nothing_to_fix(gltf_dir, capsys):
    # Professional rigs: RiggedFigure's low-poly weights step across edge loops and the
    # robot's mechanical hands are weighted hard, which is their design (info only).
    robot = gltf_dir / "RobotExpressive.glb"
    assert robot.is_file(), f"{robot} is needed (see ../shared/data/gltf/README.md)"
    for path in (robot, gltf_dir / "RiggedFigure.gltf"):
        assert main(["lint", str(path), "--json", "-"]) == 0
        document = json.loads(capsys.readouterr().out)
        assert [f for f in document["findings"] if f["severity"] != "info"] == []
    # The whole robot, all 19 meshes (15 of them rigid parts under joints, weighted 1 to
    # their nodes) read by the plain reference reader as the spec's node tree poses them.
    whole = whole_scene_rig(robot)
    assert whole.num_vertices == 7214 and len(whole.mesh.parts) == 19
    assert [f for f in diagnose(whole) if f.severity != "info"] == []


def test_lint_of_rigged_simple_finds_its_three_torn_vertices(gltf_dir, capsys):
    # Three vertices of the far cap are weighted wholly to the first bone: posed, they
    # stay behind with it, tearing the cap. Every warning is about them.
    path = gltf_dir / "RiggedSimple.gltf"
    rig = load_rig(path)
    weights = rig.weights.toarray()
    names = rig.skeleton.names
    bone, far_bone = names.index("Bone"), names.index("Bone.001")
    beyond = np.linalg.inv(rig.inverse_bind_matrices[far_bone])[2, 3]
    stray = np.flatnonzero((weights[:, bone] > 0.5) & (rig.mesh.vertices[:, 2] > beyond))
    assert len(stray) == 3
    assert main(["lint", str(path), "--json", "-"]) == 0
    document = json.loads(capsys.readouterr().out)
    warnings = {f["kind"]: f for f in document["findings"] if f["severity"] != "info"}
    assert set(warnings) == {"torn-seam", "islands", "distant-influence"}
    assert warnings["islands"]["vertices"] == warnings["distant-influence"]["vertices"]
    assert warnings["islands"]["vertices"] == stray.tolist()
    assert warnings["islands"]["joint_name"] == "Bone"
    assert set(stray) <= set(warnings["torn-seam"]["vertices"])


@pytest.mark.parametrize("make", [mixamo_robot, unity_character])
def test_lint_of_exported_glb_fixtures_reports_nothing_to_fix(tmp_path, capsys, make):
    rig = make()
    path = tmp_path / f"{rig.name}.glb"
    write_glb(path, rig)
    assert main(["lint", str(path), "--json", "-"]) == 0
    captured = capsys.readouterr()
    document = json.loads(captured.out)
    assert [f for f in document["findings"] if f["severity"] != "info"] == []
    assert warning_rows(captured.err) == []
    last = captured.err.rstrip().splitlines()[-1]
    assert last.startswith((f"{rig.name}: 0 errors, 0 warnings", f"{rig.name}: no problems"))
