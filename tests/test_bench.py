"""The benchmark (scripts/bench) runs and prints its table, and its baselines compute what
Rig.skin computes."""

from __future__ import annotations

import importlib
import os
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
import scipy.sparse

from skeleton_core import Skeleton, load_rig

PROJECT_ROOT = Path(__file__).resolve().parent.parent
BENCH_DIR = PROJECT_ROOT / "scripts" / "bench"
RUN = BENCH_DIR / "run.py"
SECTIONS = ("(a) Model1 pose", "(b) synthetic", "(c) load Model1", "(d) start-up", "(e) app")
GUI_MODULES = ("PySide6", "PyQt5", "PyQt6", "vtk", "vtkmodules", "pyvista", "pyvistaqt", "app")


def bench_module(name: str) -> ModuleType:
    """A module of scripts/bench, a folder of scripts (not a package) that import each other
    by their bare names, as ``python scripts/bench/run.py`` runs them."""
    if str(BENCH_DIR) not in sys.path:
        sys.path.insert(0, str(BENCH_DIR))
    return importlib.import_module(name)


common = bench_module("common")
core_bench = bench_module("core_bench")
app_bench = bench_module("app_bench")


@pytest.fixture(scope="module")
def model1(models_dir: Path):
    return load_rig(models_dir / "Model1")


@pytest.fixture(scope="module")
def synthetic():
    """A small rig in the padded 4-influence layout (Model1 uses the CSR one)."""
    return core_bench.synthetic_rig(2_000, num_joints=16)


def table_rows(stdout: str) -> list[list[str]]:
    """The cells of each markdown table line, header and separator included."""
    return [
        [cell.strip() for cell in re.split(r"(?<!\\)\|", line.strip()[1:-1])]
        for line in stdout.splitlines()
        if line.startswith("|")
    ]


def test_quick_run_prints_one_table_with_every_section(models_dir: Path) -> None:
    env = {**os.environ, "RIGSCOPE_BENCH_EXTRA": "0", "RIGSCOPE_DATA": str(models_dir)}
    done = subprocess.run(
        [sys.executable, str(RUN), "--quick", "--no-torch"],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=PROJECT_ROOT,
        env=env,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("**skeleton_core bench**")
    rows = table_rows(done.stdout)
    header, separator, body = rows[0], rows[1], rows[2:]
    assert header == ["Section", "Case", "Ours", "Baseline", "Ratio", "Target", "Met", "Note"]
    assert all(set(cell) == {"-"} for cell in separator)
    assert all(len(row) == len(header) for row in body)
    for section in SECTIONS:
        assert any(row[0].startswith(section) for row in body), section

    cases = {(row[0].split()[0], row[1].split(" vs ")[-1].split()[0]): row for row in body}
    assert cases["(a)", "torch"][3] == "skipped (--no-torch)"
    assert cases["(a)", "per-vertex"][4].endswith("×")
    assert cases["(b)", "memory"][5] == "ours ≤ 1.5× floor"
    assert "100,000" in cases["(b)", "memory"][0]
    fk = {row[1]: row for row in body if row[1].startswith("FK only")}
    assert fk["FK only, 18 joints"][0].startswith("(a)")
    assert fk["FK only, 18 joints"][5] == "≤ 10 µs"
    assert fk["FK only, 1,000 joints"][0].startswith("(b)")
    assert fk["FK only, 1,000 joints"][5] == "≤ 150 µs"
    assert any(row[1].startswith("FK + skin + normals") and row[5] == "< 1 ms" for row in body)
    assert any(row[0] == "(e) app" and "RIGSCOPE_BENCH_EXTRA=0" in row[7] for row in body)


def test_missing_data_is_reported_and_exits_nonzero(tmp_path: Path) -> None:
    env = {**os.environ, "RIGSCOPE_BENCH_EXTRA": "0", "RIGSCOPE_DATA": str(tmp_path)}
    done = subprocess.run(
        [sys.executable, str(RUN), "--quick", "--no-torch"],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert done.returncode == 2
    assert "Model1" in done.stderr and str(tmp_path) in done.stderr


@pytest.mark.parametrize("rig_name", ["model1", "synthetic"])
def test_python_loop_matches_rig_skin(rig_name: str, request: pytest.FixtureRequest) -> None:
    rig = request.getfixturevalue(rig_name)
    pose = core_bench.random_poses(rig.num_joints, 1, seed=3)[0]
    weights = scipy.sparse.csr_array(rig.weights)
    vertices = [0, 1, rig.num_vertices // 2, rig.num_vertices - 1]
    vertices.append(int(np.argmax(np.diff(weights.indptr))))  # the most influences
    ours = core_bench.python_loop_skin(
        rig.mesh.vertices, weights, core_bench.skinning_matrices(rig, pose), vertices
    )
    np.testing.assert_allclose(ours, rig.skin(pose)[vertices], rtol=0, atol=1e-5)


def test_synthetic_rig_is_deterministic_with_four_distinct_normalised_influences() -> None:
    rig = core_bench.synthetic_rig(5_000, num_joints=64, seed=7)
    weights = scipy.sparse.csr_array(rig.weights)
    assert weights.shape == (5_000, 64)
    assert np.all(np.diff(weights.indptr) == 4)
    joints = np.sort(weights.indices.reshape(-1, 4), axis=1)
    assert np.all(joints[:, 1:] != joints[:, :-1])
    assert np.all(weights.data > 0)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0)
    assert rig.skin_weights.layout == "fixed4"
    again = core_bench.synthetic_rig(5_000, num_joints=64, seed=7)
    assert rig.skeleton == again.skeleton and rig.mesh == again.mesh
    assert (weights != scipy.sparse.csr_array(again.weights)).nnz == 0


def test_synthetic_skeleton_has_rest_rotations_and_scales_that_fk_applies() -> None:
    skeleton = core_bench.synthetic_skeleton(200, seed=5)
    again = core_bench.synthetic_skeleton(200, seed=5)
    plain = Skeleton(skeleton.offsets, skeleton.parents)  # the same tree, no rest values
    assert skeleton.num_joints == 200
    pose = core_bench.random_poses(200, 1, seed=2)[0]
    out = np.empty((200, 4, 4))
    world = skeleton.world_transforms(pose, out=out)
    assert world is out
    np.testing.assert_array_equal(world, again.world_transforms(pose))
    assert not np.allclose(world, plain.world_transforms(pose))
    # Non-uniform scales: the columns of some joint's world 3x3 differ in length.
    lengths = np.linalg.norm(world[:, :3, :3], axis=1)
    assert np.ptp(lengths, axis=1).max() > 0.1


def test_startup_script_reports_first_and_steady_timings(models_dir: Path) -> None:
    run = core_bench.startup_run(models_dir / "Model1")
    for key in ("numpy", "skeleton_core", "load", "skin", "normals", "total", "wall"):
        assert run[key] > 0, key
    for key in ("load", "skin", "normals"):
        assert 0 < run[f"{key}_steady"], key


def test_bench_modules_import_no_gui_and_no_app() -> None:
    code = (
        f"import sys; sys.path.insert(0, {str(BENCH_DIR)!r}); "
        "import common, core_bench, app_bench, run; "
        f"print(sorted(m for m in sys.modules if m.split('.')[0] in {GUI_MODULES!r}))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert done.stdout.strip() == "[]"


def test_app_rows_round_trip_through_json() -> None:
    stdout = (
        '[{"section": "(e) app", "case": "frame", "ours": 0.0025, "baseline": 2,'
        ' "target": "", "passed": null, "note": "x"}]'
    )
    (row,) = app_bench.parse_rows(stdout)
    assert row == common.Row("(e) app", "frame", 0.0025, 2.0, "", None, "x")
    assert isinstance(row.baseline, float)
    with pytest.raises(ValueError):
        app_bench.parse_rows("not json")
    with pytest.raises(TypeError):
        app_bench.parse_rows('[{"section": "s", "case": "c", "ms": 1.0}]')


def test_app_rows_are_skipped_when_asked(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("RIGSCOPE_BENCH_EXTRA", "0")
    (row,) = app_bench.rows(common.BenchConfig.make(quick=False, torch=False))
    assert row.section == "(e) app" and "RIGSCOPE_BENCH_EXTRA=0" in row.note
    monkeypatch.setenv("RIGSCOPE_BENCH_EXTRA", "1")
    (row,) = app_bench.rows(common.BenchConfig.make(quick=True, torch=False))
    assert row.section == "(e) app" and "--quick" in row.note


def test_table_formats_times_ratios_and_marks() -> None:
    rows = [
        common.Row("(x)", "fast", 2e-4, 4e-4, "≥ 1.5×", True),
        common.Row("(x)", "slow", 0.006, "not installed", "< 1 ms", False, "a | b"),
    ]
    lines = common.markdown_table(rows).splitlines()
    assert lines[2] == "| (x) | fast | 200 µs | 400 µs | 2.00× | ≥ 1.5× | ✅ |  |"
    assert lines[3] == (
        "| (x) | slow | 6.00 ms | not installed |  | < 1 ms | ❌ **missed** | a \\| b |"
    )


def test_one_timer_times_each_function_in_interleaved_rounds() -> None:
    calls: list[str] = []
    times = common.median_times(
        {"a": lambda: calls.append("a"), "b": lambda: calls.append("b")}, 3, block=2, warmup=1
    )
    assert set(times) == {"a", "b"} and all(t >= 0 for t in times.values())
    assert calls == ["a", "b"] + ["a", "a", "b", "b"] * 3


ROW = (
    '[{"section": "(e) app", "case": "c", "ours": 0.001, "baseline": "2 ms",'
    ' "target": "", "passed": null, "note": ""}]'
)


@pytest.mark.parametrize(
    ("outcome", "expected"),
    [
        ((0, ROW), "c"),
        ((1, ""), "failed (exit 1)"),
        ((0, "{not json"), "unreadable output"),
        ((0, '[{"ms": 1}]'), "unreadable output"),
        (subprocess.TimeoutExpired("app_bench.py", 120), "failed"),
    ],
)
def test_app_rows_never_crash(
    outcome: tuple[int, str] | Exception, expected: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    def fake_run(args: list[str], **kwargs: object) -> subprocess.CompletedProcess:
        assert args[1:] == [str(BENCH_DIR / "app_bench.py"), "--json"]
        if isinstance(outcome, Exception):
            raise outcome
        return subprocess.CompletedProcess(args, outcome[0], outcome[1], "Traceback\nBoom")

    monkeypatch.setenv("RIGSCOPE_BENCH_EXTRA", "1")
    monkeypatch.setattr(app_bench.subprocess, "run", fake_run)
    (row,) = app_bench.rows(common.BenchConfig.make(quick=False, torch=False))
    assert expected in (row.case if expected == "c" else row.note)
