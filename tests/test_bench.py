"""The benchmark runs and prints its table, and its baselines compute what Rig.skin computes."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse

from skeleton_core import bench, load_rig

PROJECT_ROOT = Path(__file__).resolve().parent.parent
SECTIONS = ("(a) Model1 pose", "(b) synthetic", "(c) load Model1", "(d) start-up", "(e) app")


@pytest.fixture(scope="module")
def model1(models_dir: Path):
    return load_rig(models_dir / "Model1")


@pytest.fixture(scope="module")
def synthetic():
    """A small rig in the padded 4-influence layout (Model1 uses the CSR one)."""
    return bench.synthetic_rig(2_000, num_joints=16)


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
        [sys.executable, "-m", "skeleton_core.bench", "--quick", "--no-torch"],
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
    assert "100,000" in next(row[0] for row in body if row[0].startswith("(b)"))
    assert any(row[1].startswith("FK + skin + normals") and row[5] == "< 1 ms" for row in body)
    assert any(row[0] == "(e) app" and "RIGSCOPE_BENCH_EXTRA=0" in row[7] for row in body)


def test_missing_data_is_reported_and_exits_nonzero(tmp_path: Path) -> None:
    env = {**os.environ, "RIGSCOPE_BENCH_EXTRA": "0", "RIGSCOPE_DATA": str(tmp_path)}
    done = subprocess.run(
        [sys.executable, "-m", "skeleton_core.bench", "--quick", "--no-torch"],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert done.returncode != 0
    assert "Model1" in done.stderr and str(tmp_path) in done.stderr


@pytest.mark.parametrize("rig_name", ["model1", "synthetic"])
def test_python_loop_matches_rig_skin(rig_name: str, request: pytest.FixtureRequest) -> None:
    rig = request.getfixturevalue(rig_name)
    pose = bench.random_poses(rig.num_joints, 1, seed=3)[0]
    vertices = [0, 1, rig.num_vertices // 2, rig.num_vertices - 1]
    vertices.append(int(np.argmax(np.count_nonzero(rig._skin_weights.weights, axis=-1))))
    weights = scipy.sparse.csr_array(rig.weights)
    ours = bench.python_loop_skin(
        rig.mesh.vertices, weights, bench.skinning_matrices(rig, pose), vertices
    )
    np.testing.assert_allclose(ours, rig.skin(pose)[vertices], rtol=0, atol=1e-5)


def test_synthetic_rig_is_deterministic_with_four_distinct_normalised_influences() -> None:
    rig = bench.synthetic_rig(5_000, num_joints=64, seed=7)
    weights = scipy.sparse.csr_array(rig.weights)
    assert weights.shape == (5_000, 64)
    assert np.all(np.diff(weights.indptr) == 4)
    joints = np.sort(weights.indices.reshape(-1, 4), axis=1)
    assert np.all(joints[:, 1:] != joints[:, :-1])
    assert np.all(weights.data > 0)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0)
    assert rig._skin_weights.layout == "fixed"
    again = bench.synthetic_rig(5_000, num_joints=64, seed=7)
    assert rig.skeleton == again.skeleton and rig.mesh == again.mesh
    assert (weights != scipy.sparse.csr_array(again.weights)).nnz == 0


def test_app_rows_are_parsed_and_failures_become_rows(monkeypatch: pytest.MonkeyPatch) -> None:
    stdout = '[{"section": "render", "case": "frame", "ms": 2.5, "baseline": null, "note": "x"}]'
    (row,) = bench.parse_app_rows(stdout)
    assert (row.section, row.case, row.ours, row.baseline, row.note) == (
        "(e) render",
        "frame",
        0.0025,
        None,
        "x",
    )
    with pytest.raises(ValueError):
        bench.parse_app_rows("not json")

    settings = bench.Settings.make(quick=False, torch=False)
    monkeypatch.setenv("RIGSCOPE_BENCH_EXTRA", "1")
    monkeypatch.setattr(bench, "find_app_bench", lambda: None)
    (row,) = bench.app_rows(settings)
    assert row.section == "(e) app" and "not found" in row.note


def test_find_app_bench_does_not_import_app() -> None:
    code = (
        "import sys; from skeleton_core import bench; bench.find_app_bench(); "
        "print('app' in sys.modules)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert done.stdout.strip() == "False"


def test_table_formats_times_ratios_and_marks() -> None:
    rows = [
        bench.Row("(x)", "fast", 2e-4, 4e-4, "≥ 1.5×", True),
        bench.Row("(x)", "slow", 0.006, "not installed", "< 1 ms", False, "a | b"),
    ]
    lines = bench.markdown_table(rows).splitlines()
    assert lines[2] == "| (x) | fast | 200 µs | 400 µs | 2.00× | ≥ 1.5× | ✅ |  |"
    assert lines[3] == (
        "| (x) | slow | 6.00 ms | not installed |  | < 1 ms | ❌ **missed** | a \\| b |"
    )


@pytest.mark.parametrize(
    ("outcome", "expected"),
    [
        ((0, '[{"section": "s", "case": "c", "ms": 1.0, "baseline": "2 ms", "note": ""}]'), "c"),
        ((1, ""), "failed (exit 1)"),
        ((0, "{not json"), "unreadable output"),
        (subprocess.TimeoutExpired("app.bench", 120), "failed"),
    ],
)
def test_app_rows_never_crash(
    outcome: tuple[int, str] | Exception, expected: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    def fake_run(args: list[str], **kwargs: object) -> subprocess.CompletedProcess:
        assert args[1:] == ["-m", "app.bench", "--json"]
        if isinstance(outcome, Exception):
            raise outcome
        return subprocess.CompletedProcess(args, outcome[0], outcome[1], "Traceback\nBoom")

    monkeypatch.setenv("RIGSCOPE_BENCH_EXTRA", "1")
    monkeypatch.setattr(bench, "find_app_bench", lambda: object())
    monkeypatch.setattr(bench.subprocess, "run", fake_run)
    (row,) = bench.app_rows(bench.Settings.make(quick=False, torch=False))
    assert expected in (row.case if expected == "c" else row.note)
