"""What every part of the benchmark shares: where the rigs are, the run's sizes, one
table row, the one timer, and the table's formatting.

No Qt, VTK or skeleton_core here: the fresh-process start-up script of section (d)
imports this module for its timer, after its own timings.
"""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parents[2]  # scripts/bench/common.py -> the project
BENCH_DIR = Path(__file__).resolve().parent
MODEL = "Model1"


def models_dir() -> Path:
    """RIGSCOPE_DATA if set, else ../shared/data/models beside the project root (as the tests)."""
    env = os.environ.get("RIGSCOPE_DATA")
    return Path(env) if env else PROJECT_ROOT.parent / "shared" / "data" / "models"


@dataclass(frozen=True)
class BenchConfig:
    """Sizes and repeat counts of one run; ``--quick`` shrinks them for the test suite.

    Per-call timings run in ``rounds`` interleaved rounds of ``block`` calls of each
    function (see median_times): ``small`` for Model1 and the FK-only skeletons,
    ``large`` for the synthetic rig.
    """

    quick: bool
    torch: bool
    synthetic_vertices: int
    rounds_small: int
    block_small: int
    rounds_large: int
    rounds_load: int

    @classmethod
    def make(cls, quick: bool, torch: bool) -> BenchConfig:
        if quick:
            return cls(quick, torch, 100_000, 10, 5, 5, 3)
        return cls(quick, torch, 1_000_000, 40, 10, 15, 9)


@dataclass(frozen=True)
class Row:
    """One table row. Times in seconds; ``baseline`` may be text (e.g. "not installed")."""

    section: str
    case: str
    ours: float | None = None
    baseline: float | str | None = None
    target: str = ""
    passed: bool | None = None
    note: str = ""

    @property
    def ratio(self) -> float | None:
        """Baseline time / our time: above 1, ours is faster."""
        if isinstance(self.baseline, float) and self.ours:
            return self.baseline / self.ours
        return None


def median_times(
    fns: dict[str, Callable[[], object]], rounds: int, block: int = 1, warmup: int = 3
) -> dict[str, float]:
    """Median per-call wall time in seconds of each function, timed in interleaved rounds.

    After ``warmup`` calls of each, every round times ``block`` calls of each function
    in turn: all of them see the same spells of load on a shared machine (so their
    ratios hold up), while back-to-back calls within a block keep caches warm.
    A single function is ``median_times({"f": f}, rounds)["f"]``.
    """
    for fn in fns.values():
        for _ in range(warmup):
            fn()
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(rounds):
        for name, fn in fns.items():
            for _ in range(block):
                start = time.perf_counter()
                fn()
                times[name].append(time.perf_counter() - start)
    return {name: statistics.median(values) for name, values in times.items()}


# --- the table ----------------------------------------------------------------


def markdown_table(rows: Sequence[Row]) -> str:
    """The rows as a GitHub markdown table."""
    header = ("Section", "Case", "Ours", "Baseline", "Ratio", "Target", "Met", "Note")
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        baseline = row.baseline if isinstance(row.baseline, str) else format_time(row.baseline)
        ratio = row.ratio
        cells = (
            row.section,
            row.case,
            format_time(row.ours),
            baseline,
            format_ratio(ratio) if ratio is not None else "",
            row.target,
            {True: "✅", False: "❌ **missed**", None: ""}[row.passed],
            row.note,
        )
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines)


def format_time(seconds: float | None) -> str:
    if seconds is None:
        return ""
    if seconds < 1e-3:
        return f"{seconds * 1e6:.1f} µs" if seconds < 1e-5 else f"{seconds * 1e6:.0f} µs"
    if seconds < 0.9995:
        return f"{_digits(seconds * 1e3)} ms"
    return f"{_digits(seconds)} s"


def _digits(value: float) -> str:
    """Three significant digits, keeping trailing zeros: 6.00, 53.9, 456."""
    return f"{value:#.3g}".rstrip(".")


def format_ms(seconds: float) -> str:
    return f"{seconds * 1e3:.0f} ms"


def format_ratio(ratio: float) -> str:
    return f"{ratio:.2f}×" if ratio < 10 else f"{ratio:,.0f}×"


def format_size(nbytes: float) -> str:
    """Decimal units: 256 MB is 256e6 bytes."""
    for unit in ("B", "kB", "MB"):
        if nbytes < 999.5:
            return f"{nbytes:.0f} {unit}" if unit == "B" else f"{_digits(nbytes)} {unit}"
        nbytes /= 1000
    return f"{_digits(nbytes)} GB"


def one_line(error: object) -> str:
    return " ".join(str(error).split())[:200]
