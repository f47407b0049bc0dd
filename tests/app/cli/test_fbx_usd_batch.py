"""The batch commands on FBX and USD characters (Blender's, tests/data/): ``rigscope
lint``, ``--report``, and a posed export by each skinning method, as on glTF rigs."""

from __future__ import annotations

import json

import numpy as np
import pytest
from fbx_reference import DATA, USD_DATA

from app.cli.main import main
from skeleton_core import load_rig, write_pose
from skeleton_core.io.obj_format import read_obj
from skeleton_core.weights import diagnose

CHARACTERS = [DATA / "model1_small.fbx", USD_DATA / "model1_small.usdc", DATA / "prop.fbx"]
CHARACTERS += [USD_DATA / "mixamo.usda"]


def posed(rig, tmp_path):
    """A pose file turning every joint by up to 0.5 rad, and its (J, 3) radians."""
    angles = np.random.default_rng(5).uniform(-0.5, 0.5, (rig.num_joints, 3))
    angles[~rig.skeleton.is_joint] = 0.0
    path = tmp_path / "pose.json"
    write_pose(path, rig.skeleton, np.degrees(angles))
    return path, angles


@pytest.mark.parametrize("path", CHARACTERS, ids=lambda p: p.name)
def test_lint_lists_what_diagnose_finds(path, capsys):
    code = main(["lint", str(path), "--json", "-"])
    document = json.loads(capsys.readouterr().out)
    findings = diagnose(load_rig(path))
    got = sorted(
        (f["kind"], f["severity"], f["joint"], f["vertices"]) for f in document["findings"]
    )
    expected = [(f.kind, f.severity, f.joint, f.vertices.tolist()) for f in findings]
    assert got == sorted(expected)
    assert code == (1 if any(f.severity == "error" for f in findings) else 0)


@pytest.mark.parametrize("path", CHARACTERS, ids=lambda p: p.name)
def test_each_method_exports_its_skin(path, tmp_path, capsys):
    rig = load_rig(path)
    pose_file, angles = posed(rig, tmp_path)
    for method in ("lbs", "dqs", "cor"):
        out = tmp_path / f"{method}.obj"
        argv = [str(path), "--pose", str(pose_file), "--skinning", method, "--export", str(out)]
        assert main([*argv, "--quiet"]) == 0, capsys.readouterr().err
        expected = rig.skin(angles, method=method)
        size = np.linalg.norm(np.ptp(expected, axis=0))
        np.testing.assert_allclose(read_obj(out).vertices, expected, atol=1e-6 * size)


@pytest.mark.parametrize("path", CHARACTERS[:2], ids=lambda p: p.name)
def test_the_report_compares_the_methods_at_a_pose(path, tmp_path, capsys):
    rig = load_rig(path)
    pose_file, angles = posed(rig, tmp_path)
    out = tmp_path / "report.json"
    argv = [str(path), "--pose", str(pose_file), "--report", "--json", str(out), "--quiet"]
    assert main(argv) == 0, capsys.readouterr().err
    report = json.loads(out.read_text())
    lbs = rig.skin(angles, method="lbs").astype(np.float64)
    size = np.linalg.norm(np.ptp(rig.rest_points, axis=0))
    for method in ("lbs", "dqs", "cor"):
        points = rig.skin(angles, method=method).astype(np.float64)
        largest = np.linalg.norm(points - lbs, axis=1).max() / size
        entry = report["methods"][method]
        assert entry["max_difference_from_lbs"] == pytest.approx(largest, rel=1e-6, abs=1e-12)
    assert report["methods"]["dqs"]["max_difference_from_lbs"] > 0


def test_a_batch_command_on_fbx_files_exits_0_after_its_work(tmp_path):
    # ufbx 0.0.5 once crashed such a process at exit (139), its work done.
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).parents[3]
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")]),
    }
    for name in ("model1_small.fbx", "prop.fbx", "mixamo.fbx"):
        out = tmp_path / f"{name}.obj"
        argv = [sys.executable, "-m", "app", str(DATA / name), "--export", str(out), "--quiet"]
        done = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=300)
        assert done.returncode == 0, done.stderr
        assert len(read_obj(out).vertices) == load_rig(DATA / name).num_vertices
