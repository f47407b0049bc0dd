"""Shared fixtures: where the real 6.837 rigs live, and test-wide settings."""

from __future__ import annotations

import atexit
import contextlib
import gc
import os
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

PROJECT_ROOT = Path(__file__).resolve().parent.parent

# The whole run gets a throwaway home: settings, recovery files and caches never read
# or touch the user's own, so a user who ran Rigscope before gets the same results.
SANDBOX = Path(tempfile.mkdtemp(prefix="rigscope-tests-"))
atexit.register(shutil.rmtree, SANDBOX, ignore_errors=True)
for _variable, _folder in (
    ("HOME", "home"),
    ("XDG_CONFIG_HOME", "config"),
    ("XDG_DATA_HOME", "data"),
    ("XDG_CACHE_HOME", "cache"),
    ("XDG_STATE_HOME", "state"),
):
    (SANDBOX / _folder).mkdir()
    os.environ[_variable] = str(SANDBOX / _folder)
os.environ.setdefault("QT_QPA_PLATFORM", "xcb")  # a real X server (Xvfb): VTK needs OpenGL
MODEL_NAMES = ("Model1", "Model2", "Model3", "Model4")
GLTF_SAMPLES = ("RiggedSimple", "RiggedFigure", "SimpleSkin")

# The machine is shared and noisy: time limits per example would only flake.
settings.register_profile(
    "rigscope", deadline=None, suppress_health_check=[HealthCheck.too_slow], max_examples=60
)
settings.load_profile("rigscope")


# What needs a display (Qt widgets, a render window): marked ``gui`` here, so that
# ``pytest -m "not gui"`` runs the core and the Qt-free app in seconds. A test is
# marked by where it lives, by the fixtures it asks for, or by its own ``gui`` mark.
GUI_FOLDERS = ("app/document", "app/render", "app/widgets", "app/weights", "app/window")
GUI_MODULES = ("test_cli_screenshot.py", "test_cli_movie.py")
GUI_FIXTURES = {"qtbot", "qapp", "make_window", "shot", "check_render_leaks", "dialogs"}


def needs_display(item: pytest.Item) -> bool:
    path, tests = Path(item.path).resolve(), Path(__file__).resolve().parent
    where = path.relative_to(tests).as_posix() if path.is_relative_to(tests) else path.name
    return (
        where.startswith(GUI_FOLDERS)
        or Path(where).name in GUI_MODULES
        or bool(GUI_FIXTURES.intersection(getattr(item, "fixturenames", ())))
    )


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "gui: needs a display (Qt widgets or VTK rendering); -m 'not gui' runs the rest"
    )


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if needs_display(item):
            item.add_marker(pytest.mark.gui)


def real_models_dir() -> Path:
    """RIGSCOPE_DATA if set, else ../shared/data/models beside the project root."""
    env = os.environ.get("RIGSCOPE_DATA")
    return Path(env) if env else PROJECT_ROOT.parent / "shared" / "data" / "models"


def _required_data(path: Path, names: tuple[str, ...], suffix: str, what: str, hint: str) -> Path:
    """``path`` if it holds every ``name + suffix``; else fail the test, never skip it."""
    missing = [n for n in names if not (path / f"{n}{suffix}").is_file()]
    if missing:
        pytest.fail(
            f"the {what} are missing from {path} ({', '.join(missing)}): {hint}", pytrace=False
        )
    return path


@pytest.fixture(scope="session")
def models_dir() -> Path:
    """The folder of the four 6.837 rigs. Missing data fails the test; it never skips."""
    hint = "set RIGSCOPE_DATA or place them in ../shared/data/models"
    return _required_data(real_models_dir(), MODEL_NAMES, ".skel", "6.837 rigs", hint)


def real_gltf_dir() -> Path:
    """The Khronos glTF samples: ``gltf`` beside the models folder."""
    return real_models_dir().parent / "gltf"


@pytest.fixture(scope="session")
def gltf_dir() -> Path:
    """The folder of the shared glTF samples. Missing data fails the test; it never skips."""
    hint = "place them in ../shared/data/gltf beside the models"
    return _required_data(real_gltf_dir(), GLTF_SAMPLES, ".gltf", "glTF samples", hint)


@pytest.fixture(params=MODEL_NAMES)
def model_base(models_dir: Path, request: pytest.FixtureRequest) -> Path:
    """Base path (no suffix) of each 6.837 rig in turn."""
    return models_dir / request.param


@pytest.fixture(scope="session")
def sample_base() -> Path:
    """Base path of the bundled sample rig in resources/."""
    return PROJECT_ROOT / "resources" / "sample"


# --- screenshots kept for people ----------------------------------------------


@pytest.fixture
def shot(tmp_path: Path, request: pytest.FixtureRequest):
    """``shot(name)``: a path under ``tmp_path`` for a screenshot worth looking at.

    Tests write only there. When RIGSCOPE_TEST_SHOTS names a folder, the files are
    copied into it (created if needed) after the test, for a person to open.
    """
    made: list[Path] = []

    def path_for(name: str) -> Path:
        made.append(tmp_path / name)
        return made[-1]

    yield path_for
    keep = os.environ.get("RIGSCOPE_TEST_SHOTS")
    if keep:
        folder = Path(keep)
        folder.mkdir(parents=True, exist_ok=True)
        for path in made:
            if path.is_file():
                shutil.copy2(path, folder / f"{request.node.name}-{path.name}")


# --- windows ------------------------------------------------------------------


def _live_render_objects() -> list[str]:
    """QtInteractors and VTK render windows still alive (after a full collection)."""
    gc.collect()
    names = []
    for obj in gc.get_objects():
        try:
            cls = type(obj).__name__
        except ReferenceError:
            continue
        if cls == "QtInteractor" or (cls.startswith("vtk") and "RenderWindow" in cls):
            names.append(cls)
    return names


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    """Keep each phase's report on the item (``item.rigscope_reports["call"]``), so a
    fixture's teardown can tell whether the test itself failed."""
    report = yield
    item.__dict__.setdefault("rigscope_reports", {})[report.when] = report
    return report


def _test_failed(request: pytest.FixtureRequest) -> bool:
    reports = getattr(request.node, "rigscope_reports", {})
    return any(reports[when].failed for when in ("setup", "call") if when in reports)


@pytest.fixture
def check_render_leaks(request: pytest.FixtureRequest):
    """Fail the test if it leaves a QtInteractor or a VTK render window behind,
    as pyvistaqt's own test suite checks. A test that failed keeps its frames (and so
    its windows) in the traceback: then the leftovers are closed, and its own failure
    is the one reported."""
    before = len(_live_render_objects())
    yield
    import pyvista as pv

    pv.close_all()
    after = _live_render_objects()
    if _test_failed(request):
        for obj in gc.get_objects():
            if type(obj).__name__ == "QtInteractor":
                with contextlib.suppress(RuntimeError):  # its Qt side may be gone already
                    obj.close()
        return
    assert len(after) <= before, f"render objects outlived the test: {after}"


@pytest.fixture
def make_window(qtbot, check_render_leaks, tmp_path):
    """Build small MainWindows; each is closed (and its plotter with it) at teardown.

    Each window keeps its recovery files and preferences in its own folder, so no test
    sees what an earlier one remembered, and it never asks to save.
    """
    from PySide6 import QtCore

    from app.document.recovery import Recovery
    from app.window.main_window import MainWindow
    from app.window.preferences import Preferences

    windows = []

    def make(model: Path | None = None, size: tuple[int, int] = (520, 380)):
        recovery = Recovery(tmp_path / f"recovery-{len(windows)}")
        store = QtCore.QSettings(
            str(tmp_path / f"preferences-{len(windows)}.ini"), QtCore.QSettings.Format.IniFormat
        )
        window = MainWindow(open_sample=False, recovery=recovery, preferences=Preferences(store))
        window.ask_before_discarding = False
        windows.append(window)
        window.resize(*size)
        window.show()
        qtbot.waitExposed(window)
        window.activateWindow()  # window shortcuts need the active window
        qtbot.waitUntil(window.isActiveWindow, timeout=2000)
        if model is not None:
            assert window.open_rig(model)
            window.viewport.render_now()
        return window

    yield make
    for window in windows:
        window.ask_before_discarding = False  # a test may have switched the prompt on
        window.close()
        window.deleteLater()
    qtbot.wait(1)
    windows.clear()


@pytest.fixture
def dialogs(monkeypatch):
    """No modal dialog may block the run: record them instead (and answer No). A test that
    expects a dialog checks and clears the list; any other dialog fails the test."""
    shown: list[tuple[str, str, str]] = []

    def record(kind, answer=None):
        def show(parent, title, text, *args, **kwargs):
            shown.append((kind, title, text))
            return answer

        return show

    from PySide6 import QtWidgets

    box = QtWidgets.QMessageBox
    monkeypatch.setattr(box, "critical", record("critical", box.StandardButton.Ok))
    monkeypatch.setattr(box, "question", record("question", box.StandardButton.No))
    monkeypatch.setattr(box, "information", record("information", box.StandardButton.Ok))
    # A choice (which skin of a glTF file): recorded and cancelled.
    monkeypatch.setattr(QtWidgets.QInputDialog, "getItem", record("getItem", ("", False)))
    yield shown
    assert not shown, f"unexpected dialogs: {shown}"
