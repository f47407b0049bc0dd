"""The suite runs the same on a new machine: no fixed temporary paths, no user's home."""

from __future__ import annotations

import io
import os
import re
import tokenize
from pathlib import Path

import pytest
from conftest import PROJECT_ROOT, SANDBOX

# Python source a fresh clone runs: the packages, the tests, the tooling.
SOURCE_FOLDERS = ("app", "skeleton_core", "tests", "scripts", "benchmarks")
# A string literal (any prefix, any quotes) whose text starts with a shared
# temporary folder: such a path exists on one machine and not the next.
FIXED_TEMP_PATH = re.compile(r"""^[rRbBuUfF]*("{3}|'{3}|"|')/(var/)?tmp(/|\1)""")


def fixed_temp_paths(source: str) -> list[tuple[int, str]]:
    """(line, literal) for each string literal in ``source`` naming /tmp or /var/tmp."""
    found = []
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type == tokenize.STRING and FIXED_TEMP_PATH.match(token.string):
            found.append((token.start[0], token.string))
    return found


def test_the_guard_spots_fixed_temporary_paths():
    # Built by concatenation so this file holds no such literal itself.
    tmp = "/" + "tmp"
    for literal in (f'"{tmp}/shots/a.png"', f"'{tmp}'", f'f"{tmp}/x"', f'r"/var{tmp}/y"'):
        assert fixed_temp_paths(f"save({literal})\n") == [(1, literal)]
    for literal in ('"tmp/a"', '"/tmpfs"', '"a/tmp/b"', "x / 'tmp'"):
        assert fixed_temp_paths(f"save({literal})\n") == []


def test_no_source_file_writes_to_a_fixed_temporary_path():
    offenders = []
    for folder in SOURCE_FOLDERS:
        for path in sorted((PROJECT_ROOT / folder).rglob("*.py")):
            for line, literal in fixed_temp_paths(path.read_text(encoding="utf-8")):
                offenders.append(f"{path.relative_to(PROJECT_ROOT)}:{line}: {literal}")
    assert not offenders, "use pytest's tmp_path or tempfile instead:\n" + "\n".join(offenders)


@pytest.mark.parametrize(
    "variable", ["HOME", "XDG_CONFIG_HOME", "XDG_DATA_HOME", "XDG_CACHE_HOME", "XDG_STATE_HOME"]
)
def test_the_run_has_its_own_home(variable):
    assert Path(os.environ[variable]).is_relative_to(SANDBOX)
    assert Path(os.path.expanduser("~")) == SANDBOX / "home"


def test_qt_settings_and_data_live_in_the_sandbox(qapp):
    from PySide6 import QtCore

    from app.recovery import default_directory

    assert Path(QtCore.QSettings("Rigscope", "Rigscope").fileName()).is_relative_to(SANDBOX)
    assert default_directory().is_relative_to(SANDBOX)


def test_a_remembered_display_mode_does_not_leak_into_other_windows(make_window, sample_base):
    from app.state import DisplayMode

    first = make_window(sample_base)
    first.state.set_display_mode(DisplayMode.WEIGHTS)
    assert first.preferences.display_mode(DisplayMode.BOTH) is DisplayMode.WEIGHTS
    first.close()
    second = make_window(sample_base)
    assert second.state.display_mode is DisplayMode.BOTH
