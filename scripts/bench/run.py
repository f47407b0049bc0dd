"""How fast Rigscope poses, skins, loads and draws a rig, against fair baselines.

Run as ``python scripts/bench/run.py [--quick] [--no-torch]`` (``make bench`` does, under
Xvfb). It prints one GitHub markdown table, measured in one run on the same data:

(a) Model1 pose update: our FK, FK + skin and FK + skin + normals, against a
    PyTorch CPU ``lbs`` in SMPL's style, a plain per-vertex Python loop and the
    memory floor (``np.copyto`` of as many bytes as skinning reads and writes);
(b) FK alone on a 1,000-joint skeleton with rest rotations and scales, and the
    comparisons of (a) on a synthetic rig of 1,000,000 vertices and 64 joints;
(c) loading Model1 against ``trimesh.load`` of its .obj alone; glTF files against
    ``trimesh.load(path, process=False)``: a Blender-like .glb with three influence sets
    and a knight of 701 primitives; and linearity in the number of primitives
    (``gltf_bench.py``); FBX fixtures (a Model1-sized one of tests/data/fbx) against
    ``ufbx.load_file`` alone, and Model1 written as a .usdc against pxr's reading of its
    arrays alone (``formats_bench.py``);
(d) start-up in a fresh process: what importing skeleton_core adds;
(e) the app in a real window (needs a display), from ``app_bench.py --json`` in a
    subprocess; ``RIGSCOPE_BENCH_EXTRA=0`` leaves it out;
(g) the weight tools: diagnosing and repairing Model1 and 1,000,000-vertex rigs
    (``weights_bench.py``).

Times are medians of repeated runs after warm-up. Ratio = baseline time / our
time, so above 1 means ours is faster. This process never imports Qt, VTK or
pyvista (it checks at the end); the app's rows come from their own process.
The 6.837 rigs are read from RIGSCOPE_DATA, or else ../shared/data/models.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import sys
from collections.abc import Sequence
from pathlib import Path

import app_bench
import core_bench
import numpy as np
import scipy
import weights_bench
from common import MODEL, BenchConfig, markdown_table, models_dir

from skeleton_core import native

# GUI stacks that must never enter this process (the app's rows run in a subprocess).
FORBIDDEN_MODULES = ("PySide6", "PyQt5", "PyQt6", "vtk", "vtkmodules", "pyvista", "pyvistaqt")


def machine_line(config: BenchConfig, load_at_start: float | None) -> str:
    """One line: date, CPU model, cores, load, kernel threads, library versions.

    The 1-minute load average at the start and end of the run tells whether other
    work shared the cores: parallel kernels suffer most from that.
    """
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    torch = sys.modules.get("torch")  # only if a baseline imported it
    versions = [
        f"numpy {np.__version__}",
        f"scipy {scipy.__version__}",
    ]
    versions.append(
        f"torch {torch.__version__} ({torch.get_num_threads()} threads)" if torch else "no torch"
    )
    end = load_average()
    load = "?" if load_at_start is None or end is None else f"{load_at_start:.2f} → {end:.2f}"
    date = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    mode = " · `--quick`" if config.quick else ""
    return (
        f"**skeleton_core bench** · {date} · {cpu}, {os.cpu_count()} cores, load {load} · "
        f"kernels: C, {native.threads()} OpenMP threads · "
        f"Python {platform.python_version()} · {', '.join(versions)}{mode}"
    )


def load_average() -> float | None:
    try:
        return os.getloadavg()[0]
    except (AttributeError, OSError):  # not on this platform
        return None


def main(argv: Sequence[str] | None = None) -> int:
    """Measure everything and print the table. Returns the exit code (2: no data)."""
    parser = argparse.ArgumentParser(
        prog="python scripts/bench/run.py",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--quick", action="store_true", help="small synthetic rig, few repeats")
    parser.add_argument("--no-torch", action="store_true", help="leave out the torch baseline")
    args = parser.parse_args(argv)
    config = BenchConfig.make(quick=args.quick, torch=not args.no_torch)
    load_at_start = load_average()

    base = models_dir() / MODEL
    missing = [s for s in (".skel", ".obj", ".attach") if not base.with_suffix(s).is_file()]
    if missing:
        print(
            f"bench: the 6.837 rig {MODEL} is missing from {base.parent} "
            f"(no {', '.join(MODEL + s for s in missing)}): "
            "set RIGSCOPE_DATA or place the rigs in ../shared/data/models",
            file=sys.stderr,
        )
        return 2

    rows = core_bench.rows(base, config) + app_bench.rows(config)
    rows += core_bench.sampling_rows(base, config)
    rows += weights_bench.rows(base, config)

    print(machine_line(config, load_at_start))
    print()
    print(markdown_table(rows))
    print()
    print("Medians after warm-up. Ratio = baseline time / our time (above 1: ours is faster).")

    leaked = sorted(m for m in sys.modules if m.split(".")[0] in FORBIDDEN_MODULES)
    if leaked:
        print(f"bench: GUI modules were imported: {', '.join(leaked)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
