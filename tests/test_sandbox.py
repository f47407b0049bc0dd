"""The suite runs the same on a new machine: no fixed temporary paths, no user's home."""

from __future__ import annotations

import io
import os
import re
import subprocess
import sys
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

    from app.document.recovery import default_directory

    assert Path(QtCore.QSettings("Rigscope", "Rigscope").fileName()).is_relative_to(SANDBOX)
    assert default_directory().is_relative_to(SANDBOX)


def test_a_remembered_display_mode_does_not_leak_into_other_windows(make_window, sample_base):
    from app.model.state import DisplayMode

    first = make_window(sample_base)
    first.state.set_display_mode(DisplayMode.WEIGHTS)
    assert first.preferences.display_mode(DisplayMode.BOTH) is DisplayMode.WEIGHTS
    first.close()
    second = make_window(sample_base)
    assert second.state.display_mode is DisplayMode.BOTH


# A clock read in a test measures the machine, not the code: the loaded machine of the
# next run fails it. Code on a clock takes one as an argument; speed is for the bench.
CLOCK_READ = re.compile(r"\b(perf_counter|monotonic|time\.time)(_ns)?\(\)")


def test_no_test_reads_the_clock():
    offenders = [
        f"{path.relative_to(PROJECT_ROOT)}:{number}: {line.strip()}"
        for path in sorted((PROJECT_ROOT / "tests").rglob("*.py"))
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if CLOCK_READ.search(line)
    ]
    assert not offenders, "give the code a clock to drive instead:\n" + "\n".join(offenders)


LEFTOVERS = """
class QtInteractor:  # named as pyvistaqt's: what the leak check looks for
    closed = []

    def close(self):
        QtInteractor.closed.append(self)


KEPT = []


def test_fails_holding_a_window(check_render_leaks):
    window = QtInteractor()  # kept alive by the failure's traceback
    assert window is None


def test_leaks_a_window(check_render_leaks):
    KEPT.append(QtInteractor())


def test_only_the_failed_one_was_closed():
    assert len(QtInteractor.closed) == 1 and not KEPT[0] in QtInteractor.closed
"""


def test_a_failed_test_reports_its_failure_not_its_leftovers(tmp_path):
    """The leak check still fails a passing test that leaves a window behind, but a test
    that failed (its traceback holds its windows) reports only its own failure, and its
    windows are closed."""
    (tmp_path / "conftest.py").write_text((PROJECT_ROOT / "tests" / "conftest.py").read_text())
    (tmp_path / "test_leftovers.py").write_text(LEFTOVERS)
    run = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-rfE", "-p", "no:cacheprovider", "-p", "no:xdist"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    out = run.stdout
    assert "1 failed, 2 passed, 1 error" in out, out + run.stderr
    assert "FAILED test_leftovers.py::test_fails_holding_a_window" in out
    assert "ERROR test_leftovers.py::test_leaks_a_window" in out
    assert "ERROR test_leftovers.py::test_fails_holding_a_window" not in out
    assert "render objects outlived the test: ['QtInteractor', 'QtInteractor']" in out
