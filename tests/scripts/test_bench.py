"""The benchmark (scripts/bench) runs and prints its table, and its baselines compute what
Rig.skin computes."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import gltf_reference as gref
import numpy as np
import pytest
import scipy.sparse
from bench_scripts import BENCH_DIR, PROJECT_ROOT, bench_module

from skeleton_core import Skeleton, load_rig

RUN = BENCH_DIR / "run.py"
SECTIONS = ("(a) Model1 pose", "(b) synthetic", "(c) load Model1", "(d) start-up", "(e) app")
GUI_MODULES = ("PySide6", "PyQt5", "PyQt6", "vtk", "vtkmodules", "pyvista", "pyvistaqt", "app")


common = bench_module("common")
core_bench = bench_module("core_bench")
app_bench = bench_module("app_bench")
gltf_bench = bench_module("gltf_bench")
formats_bench = bench_module("formats_bench")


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
    sections = {row[0]: row for row in body}
    for section in ("(c) load Blender-like .glb", "(c) load knight with props .glb"):
        assert "trimesh" in sections[section][1] and sections[section][2].endswith("s")
    linearity = sections["(c) load linearity"]
    assert "2,000 vs at 200" in linearity[1] and linearity[5] == "ours ≤ 1.5× baseline"
    fbx, usd = sections["(c) load FBX chain.fbx"], sections["(c) load Model1.usdc"]
    assert "ufbx.load_file" in fbx[1] and fbx[5] == "ours ≤ 1.5× ufbx" and fbx[4].endswith("×")
    assert "Usd.Stage.Open" in usd[1] and usd[5] == "ours ≤ 1.5× pxr" and usd[4].endswith("×")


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


# --- the glTF rows' files (gltf_bench) ------------------------------------------------


def glb_document(path: Path) -> dict:
    data = path.read_bytes()
    length = int.from_bytes(data[12:16], "little")
    return json.loads(data[20 : 20 + length])


def test_the_knight_has_thousands_of_accessors_skinned_and_rigid_parts(tmp_path: Path) -> None:
    path = gltf_bench.knight_glb(tmp_path / "knight.glb")
    document = glb_document(path)
    assert len(document["accessors"]) >= 3_000
    assert sum(len(m["primitives"]) for m in document["meshes"]) >= 700
    nodes = document["nodes"]
    parent = {c: i for i, n in enumerate(nodes) for c in n.get("children", [])}
    (skin,) = document["skins"]
    joints = set(skin["joints"])
    mesh_nodes = [i for i, n in enumerate(nodes) if "mesh" in n]
    skinned = [i for i in mesh_nodes if nodes[i].get("skin") == 0]
    rigid_under_joints = [
        i for i in mesh_nodes if "skin" not in nodes[i] and parent.get(i) in joints
    ]
    static = [i for i in mesh_nodes if "skin" not in nodes[i] and i not in parent]
    assert len(skinned) == 250 and len(rigid_under_joints) == 100 and len(static) == 1
    assert set(mesh_nodes) == set(skinned) | set(rigid_under_joints) | set(static)
    # Every node is reachable from the one scene: a whole-scene file.
    roots = set(document["scenes"][0]["nodes"])
    assert all(i in roots or i in parent for i in range(len(nodes)))
    rig = load_rig(path)  # the whole scene: skinned pieces, rigid props, the pedestal
    np.testing.assert_allclose(
        rig.skin(rig.skeleton.rest_pose()), gref.SceneReference(path).positions(), atol=1e-5
    )


def test_tiny_primitives_are_each_their_own_skinned_node_mesh_and_accessors(
    tmp_path: Path,
) -> None:
    path = gltf_bench.tiny_primitives_glb(tmp_path / "tiny.glb", 300)
    document = glb_document(path)
    meshes = [n["mesh"] for n in document["nodes"] if "mesh" in n]
    assert sorted(meshes) == list(range(300))
    assert all(n["skin"] == 0 for n in document["nodes"] if "mesh" in n)
    assert all(len(m["primitives"]) == 1 for m in document["meshes"])
    assert len(document["accessors"]) == 1 + 4 * 300  # the bind matrices, then 4 a primitive
    rig = load_rig(path)
    assert rig.num_vertices == 900 and len(rig.mesh.faces) == 300 and len(rig.mesh.parts) == 300


def test_the_blender_like_file_has_model1s_twelve_largest_weights_in_three_sets(
    tmp_path: Path, model1, models_dir: Path
) -> None:
    path = gltf_bench.blender_like_glb(tmp_path / "blender.glb", models_dir / "Model1")
    document = glb_document(path)
    ((primitive,),) = [m["primitives"] for m in document["meshes"]]
    sets = sorted(k for k in primitive["attributes"] if k.startswith("JOINTS_"))
    assert sets == ["JOINTS_0", "JOINTS_1", "JOINTS_2"]
    rig = load_rig(path)
    assert rig.num_vertices == model1.num_vertices == 13_336
    assert rig.skin_weights.layout == "csr" and rig.skin_weights.max_influences == 12
    dense = scipy.sparse.csr_array(model1.weights).toarray()
    for row in (0, int(np.argmax((dense > 0).sum(axis=1)))):  # the most influenced vertex too
        largest = np.sort(dense[row])[::-1][:12]
        kept = np.sort(rig.weights.toarray()[row])[::-1][:12]
        np.testing.assert_allclose(kept, largest / largest.sum(), rtol=1e-6)


def test_the_linearity_row_compares_time_per_primitive(tmp_path: Path, monkeypatch) -> None:
    # A fake timer: 1 ms a primitive, plus 20 % more a primitive in the larger file.
    def fake_times(fns, rounds, block=1, warmup=3):
        (fn,) = fns.values()
        count = len(glb_document(fn.__defaults__[0])["meshes"])
        return {"ours": count * 1e-3 * (1.2 if count > 500 else 1.0)}

    monkeypatch.setattr(gltf_bench, "median_times", fake_times)
    row = gltf_bench.linearity_row(tmp_path, common.BenchConfig.make(quick=True, torch=False))
    assert row.ours == pytest.approx(1.2e-3) and row.baseline == pytest.approx(1e-3)
    assert row.passed and "1.20×" in row.note and "2,000 vs at 200" in row.case


# --- the FBX and USD rows' files (formats_bench) -------------------------------------


def test_the_usd_file_is_model1_with_every_influence(tmp_path: Path, model1) -> None:
    path = formats_bench.write_usd(tmp_path / "Model1.usdc", model1)
    rig = load_rig(path)
    assert rig.num_vertices == 13_336 and np.array_equal(rig.mesh.faces, model1.mesh.faces)
    np.testing.assert_allclose(rig.rest_points, model1.rest_points, atol=1e-5)
    ours = scipy.sparse.csr_array(rig.weights).toarray()[:, 1:]  # node 0: the Skeleton prim
    np.testing.assert_allclose(ours, scipy.sparse.csr_array(model1.weights).toarray(), atol=1e-7)


def test_the_model_sized_fbx_has_model1s_size() -> None:
    rig = load_rig(formats_bench.FBX_DATA / "model_sized.fbx")
    assert rig.num_vertices == 13_336 and int(np.sum(rig.skeleton.is_joint)) == 18
    assert (formats_bench.FBX_DATA / "model_sized.fbx").stat().st_size < 1_500_000
