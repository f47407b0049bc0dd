"""Starting the window: the deferred pyplot import, and the first frame."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parents[3]


def run_python(code: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=PROJECT_ROOT,
        env={**os.environ, **env},
    )


def test_pyplot_is_deferred_yet_whole_when_used():
    """pyvista imports pyplot but the window never uses it: its code runs on first use,
    into the one module object everyone holds."""
    done = run_python(
        """
        import sys, types
        from app.window.launch import defer_import
        defer_import("matplotlib.pyplot")
        import pyvista
        import pyvista.plotting.colors as colors
        import matplotlib, matplotlib.pyplot as plt
        deferred = type(sys.modules["matplotlib.pyplot"]).__name__
        assert deferred == "_DeferredModule", deferred
        assert plt is colors.plt is matplotlib.pyplot is sys.modules["matplotlib.pyplot"]
        figure = plt.figure()  # the first use runs pyplot's code
        assert type(plt) is types.ModuleType
        assert plt.gcf() is figure and callable(plt.subplots)
        assert "matplotlib.figure" in sys.modules
        print("ok")
        """,
        MPLBACKEND="Agg",
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ok"


def test_the_window_reaches_its_first_frame_with_the_sample_rig():
    done = run_python(
        "import sys; from app.cli.main import main; sys.exit(main([]))",
        RIGSCOPE_FIRST_FRAME_EXIT="1",
    )
    assert done.returncode == 0, done.stderr
    assert "first frame" in done.stdout


SHOW_WINDOW = """
    import json, os, sys
    from PySide6 import QtWidgets

    def report(app):
        window = next(w for w in app.topLevelWidgets() if hasattr(w, "state"))
        state = window.state
        print(json.dumps({
            "rig": state.rig.name,
            "vertices": state.rig.num_vertices,
            "skin": window.rig_skin,
            "path": str(window.rig_path),
            "mode": state.display_mode.value,
            "joint": state.rig.skeleton.names[state.selected_joint],
            "skinning": state.skinning_method,
        }), flush=True)
        os._exit(0)  # the window is never shown to anyone: no teardown

    QtWidgets.QApplication.exec = report
    QtWidgets.QInputDialog.getItem = staticmethod(lambda *a, **k: sys.exit("asked for a skin"))
    from app.cli.main import main
    main(sys.argv[1:])
"""


def show_window(home: Path, *args: str) -> dict:
    """What ``rigscope ARGS`` shows in its window, which it opens with settings and
    recovery files of its own under ``home``."""
    import json

    env = {**os.environ, "XDG_CONFIG_HOME": str(home / "config"), "XDG_DATA_HOME": str(home)}
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(SHOW_WINDOW), *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=PROJECT_ROOT,
        env=env,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_rigscope_opens_the_window_on_a_gltf_file(gltf_dir, tmp_path):
    figure = gltf_dir / "RiggedFigure.gltf"
    shown = show_window(tmp_path, str(figure), "--mode", "weights", "--joint", "arm_joint_L_2")
    assert shown == {
        "rig": "RiggedFigure",
        "vertices": 370,
        "skin": None,
        "path": str(figure),
        "mode": "weights",
        "joint": "arm_joint_L_2",
        "skinning": "lbs",
    }


def test_rigscope_skinning_opens_the_window_skinning_by_that_method(gltf_dir, tmp_path):
    shown = show_window(tmp_path, str(gltf_dir / "RiggedFigure.gltf"), "--skinning", "dqs")
    assert shown["skinning"] == "dqs"


def test_rigscope_skin_opens_that_skin_without_asking(tmp_path):
    from handmade_rigs import write_two_skin_gltf

    twins = write_two_skin_gltf(tmp_path / "Twins.gltf")
    shown = show_window(tmp_path, str(twins), "--skin", "0")
    assert (shown["vertices"], shown["skin"], shown["path"]) == (4, 0, str(twins))
