"""``rigscope RIG --auto-weights [--max-influences K]``: bone heat weights, made before
the repair flags run, saved by --save-weights, each step with its report line."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from app.cli.main import USAGE_ERROR, main
from skeleton_core import load_rig
from skeleton_core.weights import auto_weights, normalize


def beside(base: Path, attach: Path, folder: Path) -> Path:
    """A copy of the rig at ``base`` with the weights of ``attach``."""
    folder.mkdir()
    for suffix in (".skel", ".obj"):
        shutil.copy(f"{base}{suffix}", folder / f"{base.name}{suffix}")
    shutil.copy(attach, folder / f"{base.name}.attach")
    return folder / base.name


def test_auto_weights_then_the_repairs_and_save(models_dir, tmp_path, capsys):
    base = models_dir / "Model1"
    out = tmp_path / "auto.attach"
    args = [str(base), "--auto-weights", "--max-influences", "3", "--normalize"]
    assert main([*args, "--save-weights", str(out)]) == 0
    reports = capsys.readouterr().err.splitlines()
    rig = load_rig(base)
    expected = auto_weights(rig, max_influences=3)
    assert reports == [expected.report, normalize(expected.weights).report]
    saved = load_rig(beside(base, out, tmp_path / "saved"))
    np.testing.assert_allclose(np.asarray(saved.weights), expected.weights.toarray(), atol=1e-6)
    assert np.count_nonzero(np.asarray(saved.weights), axis=1).max() <= 3


def test_auto_weights_alone_needs_an_output(models_dir, capsys):
    assert main([str(models_dir / "Model1"), "--auto-weights"]) == USAGE_ERROR
    assert "need --save-weights" in capsys.readouterr().err
