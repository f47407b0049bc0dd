"""Importing the engine stays cheap: the heavy or optional libraries a format or a tool
needs (scipy.sparse, ufbx, pxr) are imported when first used, never by ``import
skeleton_core``, so the window and the command line start without them."""

from __future__ import annotations

import subprocess
import sys

import pytest

LAZY = ("scipy.sparse", "ufbx", "pxr", "PySide6", "vtkmodules", "pyvista")


@pytest.mark.parametrize("module", ["skeleton_core", "app.cli.main"])
def test_importing_leaves_the_heavy_libraries_unloaded(module):
    probe = f"import sys, {module}; print(' '.join(m for m in {LAZY!r} if m in sys.modules))"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == []
