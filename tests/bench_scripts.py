"""The benchmark's scripts (scripts/bench) as modules the tests can import."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path
from types import ModuleType

PROJECT_ROOT = Path(__file__).resolve().parent.parent
BENCH_DIR = PROJECT_ROOT / "scripts" / "bench"


def bench_module(name: str) -> ModuleType:
    """A module of scripts/bench, a folder of scripts (not a package) that import each other
    by their bare names, as ``python scripts/bench/run.py`` runs them."""
    if str(BENCH_DIR) not in sys.path:
        sys.path.insert(0, str(BENCH_DIR))
    return importlib.import_module(name)
