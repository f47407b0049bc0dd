"""Project rule: no class over 300 lines, no function over 60 (a widget's ``__init__``
too: the layout in one method, the signals in another)."""

from __future__ import annotations

import ast

from conftest import PROJECT_ROOT

# The code the rule covers: the packages and the tooling.
SOURCE_FOLDERS = ("app", "skeleton_core", "scripts")
MAX_CLASS_LINES = 300
MAX_FUNCTION_LINES = 60


def oversized(source: str) -> list[tuple[int, str, int]]:
    """(line, "class Name" or "def name", length in lines) for each class over
    MAX_CLASS_LINES and each function or method over MAX_FUNCTION_LINES in ``source``,
    a length running from the ``class`` / ``def`` line (decorators not counted) to its
    last line."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ClassDef):
            kind, limit = "class", MAX_CLASS_LINES
        elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            kind, limit = "def", MAX_FUNCTION_LINES
        else:
            continue
        length = node.end_lineno - node.lineno + 1
        if length > limit:
            found.append((node.lineno, f"{kind} {node.name}", length))
    return sorted(found)


def test_the_guard_measures_from_the_first_line_to_the_last():
    def body(lines: int, indent: str) -> str:
        return "".join(f"{indent}x{i} = {i}\n" for i in range(lines))

    assert oversized(f"def at_the_limit():\n{body(MAX_FUNCTION_LINES - 1, '    ')}") == []
    method = f"    @staticmethod\n    def one_too_many():\n{body(MAX_FUNCTION_LINES, '        ')}"
    assert oversized(f"class Holder:\n{method}") == [
        (3, "def one_too_many", MAX_FUNCTION_LINES + 1)
    ]
    methods = "".join(f"    def m{i}(self):\n        pass\n" for i in range(150))
    assert oversized(f"class Big:\n{methods}") == [(1, "class Big", 2 * 150 + 1)]


def test_no_class_over_300_lines_no_function_over_60():
    found = []
    for folder in SOURCE_FOLDERS:
        for path in sorted((PROJECT_ROOT / folder).rglob("*.py")):
            name = path.relative_to(PROJECT_ROOT)
            for line, what, length in oversized(path.read_text(encoding="utf-8")):
                found.append(f"{name}:{line}: {what} is {length} lines")
    assert not found, "\n".join(found)
