"""The app's folders are layers: a module imports only from its own layer and those below.

From the bottom: ``model`` (Qt-free state), ``document`` (undo, recovery, no VTK),
``render`` (VTK scenes, no Qt), ``widgets``, ``weights`` (the diagnostics dock and its
views), ``window`` (the main window and its parts), ``cli``. The root modules (``app``,
``app.resources``) sit below them all; ``app.__main__`` above. ``skeleton_core`` imports
nothing of ``app`` and no Qt or VTK.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PROJECT_ROOT = Path(__file__).resolve().parents[2]
LAYERS = ("model", "document", "render", "widgets", "weights", "window", "cli")
# What each layer must not import at all, whatever the layer order allows.
FORBIDDEN = {
    "model": ("PySide6", "vtk", "vtkmodules", "pyvista", "pyvistaqt"),
    "document": ("vtk", "vtkmodules", "pyvista", "pyvistaqt"),
    "render": ("PySide6", "pyvistaqt"),
}
CORE_FORBIDDEN = ("app", "PySide6", "vtk", "vtkmodules", "pyvista", "pyvistaqt")


def imported_modules(path: Path) -> list[tuple[int, str]]:
    """(line, dotted name) of every import in ``path``, those inside functions and
    ``TYPE_CHECKING`` blocks included: each is a dependency all the same."""
    tree = ast.parse(path.read_text(), str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.lineno, node.module))
            # ``from app.render import offscreen`` depends on app.render.offscreen
            found += [(node.lineno, f"{node.module}.{alias.name}") for alias in node.names]
    return found


def layer_of(module: str) -> int | None:
    """The layer index of an ``app`` module; -1 for the root modules below them all."""
    parts = module.split(".")
    if parts[0] != "app":
        return None
    if len(parts) == 1 or parts[1] not in LAYERS:
        return len(LAYERS) if parts[1:] == ["__main__"] else -1
    return LAYERS.index(parts[1])


def app_modules() -> list[Path]:
    return sorted((PROJECT_ROOT / "app").rglob("*.py"))


def _is_under(module: str, prefixes: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in prefixes)


def layer_violations(path: Path, package: str, root: Path = PROJECT_ROOT) -> list[str]:
    """What ``path`` (a module of ``package``, e.g. ``app.render.scene``) imports against
    the layer order and the forbidden lists, as ``file:line: ... imports ...``."""
    own = layer_of(package)
    folder = package.split(".")[1] if own is not None and 0 <= own < len(LAYERS) else None
    problems = []
    for line, module in imported_modules(path):
        where = f"{path.relative_to(root)}:{line}"
        target = layer_of(module)
        if target is not None and own is not None and target > own:
            problems.append(f"{where}: {package} imports {module}, a higher layer")
        if folder in FORBIDDEN and _is_under(module, FORBIDDEN[folder]):
            problems.append(f"{where}: {package} ({folder}) imports {module}")
    return problems


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PROJECT_ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_app_root_holds_at_most_four_modules():
    modules = sorted(p.name for p in (PROJECT_ROOT / "app").glob("*.py"))
    assert len(modules) <= 4, modules


def test_every_app_module_lives_in_a_layer_folder():
    stray = [
        str(p.relative_to(PROJECT_ROOT))
        for p in app_modules()
        if p.parent != PROJECT_ROOT / "app"
        and p.relative_to(PROJECT_ROOT / "app").parts[0] not in LAYERS
    ]
    assert not stray


def test_no_app_module_imports_a_higher_layer():
    problems = [v for p in app_modules() for v in layer_violations(p, module_name(p))]
    assert not problems, "\n".join(problems)


def test_skeleton_core_imports_no_app_qt_or_vtk():
    problems = [
        f"{p.relative_to(PROJECT_ROOT)}:{line}: {module}"
        for p in sorted((PROJECT_ROOT / "skeleton_core").rglob("*.py"))
        for line, module in imported_modules(p)
        if _is_under(module, CORE_FORBIDDEN)
    ]
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize(
    ("package", "source", "wrong"),
    [
        ("app.model.state", "from app.render.scene import Scene\n", True),
        ("app.render.scene", "def f():\n    from app.widgets import viewport\n", True),
        (
            "app.document.parts",
            "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
            "    from app.window.main_window import MainWindow\n",
            True,
        ),
        ("app.model.state", "from PySide6 import QtCore\n", True),
        ("app.document.parts", "import pyvista as pv\n", True),
        ("app.render.scene", "import pyvistaqt\n", True),
        (
            "app.window.main_window",
            "from app.render.scene import Scene\nimport app.resources\n",
            False,
        ),
        ("app.cli.main", "from app.window.launch import run_window\n", False),
    ],
)
def test_the_check_sees_a_wrong_import(tmp_path, package, source, wrong):
    """The check itself: it catches an upward import wherever it stands (module level,
    a function, a TYPE_CHECKING block) and a forbidden library, and passes a downward one."""
    probe = tmp_path / "probe.py"
    probe.write_text(source)
    problems = layer_violations(probe, package, root=tmp_path)
    assert bool(problems) is wrong, problems
