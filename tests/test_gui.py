"""Starting the window: the deferred pyplot import, and the first frame."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parent.parent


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
        from app.gui import defer_import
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
        "import sys; from app.cli import main; sys.exit(main([]))", RIGSCOPE_FIRST_FRAME_EXIT="1"
    )
    assert done.returncode == 0, done.stderr
    assert "first frame" in done.stdout
