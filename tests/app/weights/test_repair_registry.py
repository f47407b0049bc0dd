"""One list of repairs (skeleton_core.weights.REPAIRS) drives the Weights menu, the dock's
repair panel and the command line's flags: each offers exactly the registry's repairs."""

from __future__ import annotations

import argparse

import numpy as np

from app.cli import lint
from app.window.actions import MENUS, SEPARATOR
from skeleton_core import load_rig
from skeleton_core.weights import REPAIRS, clean, limit_total, normalize, smooth


def test_the_weights_menu_lists_the_registry_s_repairs():
    entries = dict(MENUS)["&Weights"]
    repairs = entries[: entries.index(SEPARATOR)]  # the repairs, then Save Weights As
    assert [e.text for e in repairs] == [
        r.menu_text + ("…" if r.parameters else "") for r in REPAIRS
    ]
    assert [e.slot for e in repairs] == [
        f"weights.choose_{r.name}" if r.parameters else f"weights.{r.name}" for r in REPAIRS
    ]


def test_the_command_line_offers_the_registry_s_flags():
    parser = argparse.ArgumentParser()
    lint.add_repair_arguments(parser)
    group = next(g for g in parser._action_groups if g.title == "weights")
    flags = [a.option_strings[0] for a in group._group_actions if a.dest != "save_weights"]
    # The registry's repairs, in its order, then bone heat's two flags.
    assert flags == [r.flag for r in REPAIRS] + ["--auto-weights", "--max-influences"]


def test_each_flag_runs_its_repair(models_dir):
    rig = load_rig(models_dir / "Model1")
    expected = {
        "--normalize": normalize(rig.weights),
        "--clean": clean(rig.weights, 0.01),
        "--limit": limit_total(rig.weights, 3),
        "--smooth": smooth(rig.weights, rig, 2),
    }
    values = {"--normalize": [], "--clean": 0.01, "--limit": 3, "--smooth": 2}
    for flag, result in expected.items():
        reports = []
        repaired = lint.repaired(rig, [(flag, values[flag])], reports.append)
        assert reports == [result.report]
        np.testing.assert_array_equal(repaired.weights.toarray(), result.weights.toarray())


def test_the_panel_has_a_button_and_editors_per_registry_repair(make_window, models_dir):
    window = make_window(models_dir / "Model1")
    panel = window.diagnostics.repair
    assert list(panel.buttons) == [r.name for r in REPAIRS]
    assert [panel.buttons[r.name].text() for r in REPAIRS] == [r.title for r in REPAIRS]
    assert list(panel.editors) == [p.name for r in REPAIRS for p in r.parameters]
