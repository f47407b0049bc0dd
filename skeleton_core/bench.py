"""How fast skeleton_core poses, skins and loads a rig, against fair baselines.

Run as ``python -m skeleton_core.bench [--quick] [--no-torch]``. It prints one
GitHub markdown table, measured in one run on the same data:

(a) Model1 pose update: our FK, FK + skin and FK + skin + normals, against a
    PyTorch CPU ``lbs`` in SMPL's style, a plain per-vertex Python loop and the
    memory floor (``np.copyto`` of as many bytes as skinning reads and writes);
(b) the same comparisons on a synthetic rig of 1,000,000 vertices and 64 joints;
(c) loading Model1 against ``trimesh.load`` of its .obj alone;
(d) start-up in a fresh process: what importing skeleton_core adds;
(e) rows from ``python -m app.bench --json``, when that module exists.

Times are medians of repeated runs after warm-up. Ratio = baseline time / our
time, so above 1 means ours is faster. Like the rest of skeleton_core this
module never imports Qt, VTK or pyvista; the app's rows come from a subprocess.
"""

from __future__ import annotations

import argparse
import datetime
import importlib.machinery
import importlib.util
import itertools
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse

from . import _kernels
from .mesh import Mesh
from .rig import Rig, load_rig
from .skeleton import Skeleton

PROJECT_ROOT = Path(__file__).resolve().parent.parent
MODEL = "Model1"
LOOP_SAMPLE = 500  # vertices the Python loop runs on before extrapolating to N
POSE_RANGE = 0.5  # radians: poses are uniform in [-POSE_RANGE, POSE_RANGE] per axis
APP_TIMEOUT = 120.0  # seconds for ``python -m app.bench --json``
# GUI stacks that must never enter this process (the app's rows run in a subprocess).
FORBIDDEN_MODULES = ("PySide6", "PyQt5", "PyQt6", "vtk", "vtkmodules", "pyvista", "pyvistaqt")


@dataclass(frozen=True)
class Settings:
    """Sizes and repeat counts; ``--quick`` shrinks them for the test suite.

    Per-call timings run in ``rounds`` interleaved rounds of ``block`` calls of each
    function (see median_times): ``small`` for Model1, ``large`` for the synthetic rig.
    """

    quick: bool
    torch: bool
    synthetic_vertices: int
    rounds_small: int
    block_small: int
    rounds_large: int
    rounds_load: int

    @classmethod
    def make(cls, quick: bool, torch: bool) -> Settings:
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


# --- timing ------------------------------------------------------------------


def median_time(fn: Callable[[], object], repeats: int, warmup: int = 3) -> float:
    """Median wall time of ``fn()`` in seconds over ``repeats`` calls, after ``warmup`` calls."""
    return median_times({"fn": fn}, repeats, 1, warmup)["fn"]


def median_times(
    fns: dict[str, Callable[[], object]], rounds: int, block: int = 1, warmup: int = 3
) -> dict[str, float]:
    """Median per-call wall time in seconds of each function, timed in interleaved rounds.

    After ``warmup`` calls of each, every round times ``block`` calls of each function
    in turn: all of them see the same spells of load on a shared machine (so their
    ratios hold up), while back-to-back calls within a block keep caches warm.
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


def random_poses(num_joints: int, count: int, seed: int = 0) -> np.ndarray:
    """``count`` poses of uniform Euler angles in ±POSE_RANGE: (count, J, 3) float64."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-POSE_RANGE, POSE_RANGE, size=(count, num_joints, 3))


def cycling(poses: np.ndarray) -> Callable[[], np.ndarray]:
    """A function returning the next (J, 3) pose of (count, J, 3) ``poses`` on each call."""
    return itertools.cycle(list(poses)).__next__


# --- rigs --------------------------------------------------------------------


def models_dir() -> Path:
    """RIGSCOPE_DATA if set, else ../shared/data/models beside the project root (as the tests)."""
    env = os.environ.get("RIGSCOPE_DATA")
    return Path(env) if env else PROJECT_ROOT.parent / "shared" / "data" / "models"


def synthetic_rig(
    num_vertices: int, num_joints: int = 64, influences: int = 4, seed: int = 0
) -> Rig:
    """A deterministic random rig: a random joint tree, vertices uniform in [-1, 1]^3, and
    each vertex bound to ``influences`` distinct random joints by positive weights summing to 1.

    Weights are built as an (N, J) scipy.sparse CSR array, (N * influences) non-zeros.
    """
    rng = np.random.default_rng(seed)
    parents = np.array([-1, *(rng.integers(0, j) for j in range(1, num_joints))])
    offsets = rng.normal(scale=0.2, size=(num_joints, 3))
    vertices = rng.uniform(-1.0, 1.0, size=(num_vertices, 3))

    joints = rng.integers(0, num_joints, size=(num_vertices, influences))
    while True:  # redraw the rows that picked a joint twice
        ordered = np.sort(joints, axis=1)
        repeated = np.flatnonzero(np.any(ordered[:, 1:] == ordered[:, :-1], axis=1))
        if len(repeated) == 0:
            break
        joints[repeated] = rng.integers(0, num_joints, size=(len(repeated), influences))
    weights = rng.uniform(0.05, 1.0, size=(num_vertices, influences))
    weights /= weights.sum(axis=1, keepdims=True)
    csr = scipy.sparse.csr_array(
        (weights.ravel(), joints.ravel(), np.arange(0, num_vertices * influences + 1, influences)),
        shape=(num_vertices, num_joints),
    )
    skeleton = Skeleton(offsets, parents)
    return Rig(skeleton, Mesh(vertices, np.zeros((0, 3), dtype=np.int64)), csr, name="synthetic")


# --- baselines ---------------------------------------------------------------


def skinning_matrices(rig: Rig, angles: np.ndarray) -> np.ndarray:
    """A_j = W_j(pose) B_j^-1 for a (J, 3) pose in radians: (J, 4, 4) float64."""
    return rig.skeleton.world_transforms(angles) @ rig.skeleton.inverse_bind_transforms


def python_loop_skin(
    rest: np.ndarray,
    weights: scipy.sparse.csr_array,
    matrices: np.ndarray,
    vertices: Sequence[int],
) -> np.ndarray:
    """The formula one vertex at a time: p_i' = sum_j w_ij A_j [p_i, 1] over row i's non-zeros.

    rest: (N, 3); weights: (N, J) CSR; matrices: (J, 4, 4) A_j; vertices: indices to skin.
    Returns (len(vertices), 3) float64.
    """
    indptr, indices, data = weights.indptr, weights.indices, weights.data
    out = np.empty((len(vertices), 3))
    for row, i in enumerate(vertices):
        point = np.array([rest[i, 0], rest[i, 1], rest[i, 2], 1.0])
        total = np.zeros(4)
        for k in range(indptr[i], indptr[i + 1]):
            total += data[k] * (matrices[indices[k]] @ point)
        out[row] = total[:3]
    return out


def torch_lbs_inputs(rig: Rig) -> tuple[Any, Any]:
    """SMPL-style inputs: dense W (N, J) float32 and homogeneous rest vertices (N, 4, 1) float32.

    Both are per-rig constants, so they are built once, outside the timed call.
    """
    import torch

    weights = rig.weights
    dense = weights.astype(np.float32).toarray() if scipy.sparse.issparse(weights) else weights
    rest = np.concatenate([rig._rest, np.ones((rig.num_vertices, 1), np.float32)], axis=1)
    return (
        torch.from_numpy(np.ascontiguousarray(dense, dtype=np.float32)),
        torch.from_numpy(rest).unsqueeze(-1),
    )


def torch_lbs(weights: Any, matrices: Any, rest_homogeneous: Any) -> Any:
    """Skinning as SMPL's ``lbs`` does it: blend 4x4s per vertex, then one batched matmul.

    weights: (N, J) float32; matrices: (J, 4, 4) float32 A_j; rest_homogeneous: (N, 4, 1).
    Returns (N, 3) float32 tensor. Call under ``torch.no_grad()``.
    """
    num_vertices, num_joints = weights.shape
    blended = (weights @ matrices.view(num_joints, 16)).view(num_vertices, 4, 4)
    return (blended @ rest_homogeneous)[:, :3, 0]


def skin_bytes(rig: Rig) -> int:
    """Bytes skinning must move per pose: rest positions and weights in, positions out."""
    return rig._rest.nbytes + rig._skin_weights.nbytes + rig.num_vertices * 3 * 4


def copier(nbytes: int) -> Callable[[], None]:
    """A function that ``np.copyto``-copies ``nbytes`` bytes between two touched buffers."""
    source = np.ones(nbytes, dtype=np.uint8)
    target = np.zeros(nbytes, dtype=np.uint8)
    return lambda: np.copyto(target, source)


# --- measurements ------------------------------------------------------------


def import_torch(settings: Settings) -> tuple[Any, str]:
    """The torch module, or None with the reason it is left out."""
    if not settings.torch:
        return None, "skipped (--no-torch)"
    try:
        import torch
    except ImportError:
        return None, "torch not installed"
    return torch, ""


def torch_baseline(rig: Rig, settings: Settings) -> tuple[Callable[[], None] | None, str]:
    """A call of torch_lbs on the rig under ``no_grad``, its A_j precomputed (not timed),
    and a note on it; or None and the reason torch is left out."""
    torch, why_not = import_torch(settings)
    if torch is None:
        return None, why_not
    weights, rest = torch_lbs_inputs(rig)
    pose = random_poses(rig.num_joints, 1, seed=1)[0]
    matrices = torch.from_numpy(skinning_matrices(rig, pose).astype(np.float32))
    # A baseline is only worth timing if it computes the same skin: check every run.
    with torch.no_grad():
        theirs = torch_lbs(weights, matrices, rest).numpy()
    error = float(np.abs(theirs - rig.skin(pose)).max())
    if not error <= 1e-5 * max(1.0, float(np.abs(rig._rest).max())):
        raise RuntimeError(f"the torch baseline disagrees with rig.skin by {error:.3g}")

    def call() -> None:
        with torch.no_grad():
            torch_lbs(weights, matrices, rest)

    return call, f"float32, {torch.get_num_threads()} threads, A_j precomputed and not timed"


def python_loop_time(rig: Rig) -> float:
    """python_loop_skin's time for all N vertices, extrapolated from LOOP_SAMPLE of them.

    FK and the A_j are timed once; the loop's time scales with the vertex count.
    """
    pose = random_poses(rig.num_joints, 1, seed=1)[0]
    weights = scipy.sparse.csr_array(rig.weights)
    sample = np.linspace(0, rig.num_vertices - 1, LOOP_SAMPLE).astype(np.intp).tolist()
    fk = median_time(lambda: skinning_matrices(rig, pose), 100)
    matrices = skinning_matrices(rig, pose)
    loop = median_time(
        lambda: python_loop_skin(rig.mesh.vertices, weights, matrices, sample), 3, warmup=1
    )
    return fk + loop * rig.num_vertices / LOOP_SAMPLE


def skin_rows(
    section: str,
    rig: Rig,
    times: dict[str, float],
    torch_note: str,
    min_torch_speedup: float | None = None,
    max_floor_factor: float | None = None,
) -> list[Row]:
    """Rows comparing our FK + skin (``times["skin"]``) with torch, the Python loop and the
    memory floor (``times["torch"]``, absent without torch, and ``times["floor"]``).
    ``torch_note`` is torch_baseline's note: the row's note, or its baseline if no torch.

    Targets, where given: torch's time / ours >= ``min_torch_speedup``, and
    ours <= ``max_floor_factor`` x the floor.
    """
    ours, floor = times["skin"], times["floor"]
    dense = _size(4 * rig.num_vertices * rig.num_joints)
    torch_case = f"FK + skin vs torch `lbs` (skin only, dense W {dense})"
    if "torch" not in times:
        torch_row = Row(section, torch_case, ours, torch_note)
    else:
        torch = times["torch"]
        torch_row = Row(section, torch_case, ours, torch, note=torch_note)
        if min_torch_speedup is not None:
            target = f"≥ {min_torch_speedup:g}×"
            passed = torch / ours >= min_torch_speedup
            torch_row = replace(torch_row, target=target, passed=passed)

    loop_case = "FK + skin vs per-vertex Python loop (numpy 4x4s)"
    loop_note = f"extrapolated from {LOOP_SAMPLE} vertices"
    loop_row = Row(section, loop_case, ours, python_loop_time(rig), note=loop_note)

    nbytes = skin_bytes(rig)
    floor_case = f"FK + skin vs memory floor (`np.copyto` of {_size(nbytes)})"
    floor_note = (
        f"{rig._skin_weights.layout} weights; "
        f"{_size(nbytes / ours)}/s ours, {_size(nbytes / floor)}/s copy"
    )
    floor_row = Row(section, floor_case, ours, floor, note=floor_note)
    if max_floor_factor is not None:
        target = f"ours ≤ {max_floor_factor:g}× floor"
        floor_row = replace(floor_row, target=target, passed=ours <= max_floor_factor * floor)
    return [torch_row, loop_row, floor_row]


def model_pose_rows(rig: Rig, settings: Settings) -> list[Row]:
    """(a): FK, FK + skin and FK + skin + normals of a real rig, and the baselines."""
    section = f"(a) {rig.name} pose"
    poses = cycling(random_poses(rig.num_joints, 16))
    world = np.empty((rig.num_joints, 4, 4))
    points = np.empty((rig.num_vertices, 3), dtype=np.float32)
    normals = np.empty_like(points)

    def pose_skin_normals() -> None:
        rig.skin(poses(), points)
        rig.vertex_normals.compute(points, normals)

    fns = {
        "fk": lambda: rig.skeleton.world_transforms(poses(), world),
        "skin": lambda: rig.skin(poses(), points),
        "normals": pose_skin_normals,
        "floor": copier(skin_bytes(rig)),
    }
    torch, torch_note = torch_baseline(rig, settings)
    if torch is not None:
        fns["torch"] = torch
    times = median_times(fns, settings.rounds_small, settings.block_small)

    full = times["normals"]
    triangles = f"{len(rig.mesh.faces):,} triangles"
    return [
        Row(section, f"FK only ({rig.num_joints} joints)", times["fk"]),
        *skin_rows(section, rig, times, torch_note, min_torch_speedup=1.5),
        Row(section, f"FK + skin + normals ({triangles})", full, None, "< 1 ms", full < 1e-3),
    ]


def synthetic_rows(settings: Settings) -> list[Row]:
    """(b): FK + skin of the synthetic rig against the baselines; target ≤ 1.5× the floor."""
    rig = synthetic_rig(settings.synthetic_vertices)
    section = f"(b) synthetic {rig.num_vertices:,} v, {rig.num_joints} j, 4 infl."
    poses = cycling(random_poses(rig.num_joints, 8))
    points = np.empty((rig.num_vertices, 3), dtype=np.float32)
    fns = {"skin": lambda: rig.skin(poses(), points), "floor": copier(skin_bytes(rig))}
    torch, torch_note = torch_baseline(rig, settings)
    if torch is not None:
        fns["torch"] = torch
    times = median_times(fns, settings.rounds_large)
    return skin_rows(section, rig, times, torch_note, max_floor_factor=1.5)


def load_rows(base: Path, settings: Settings) -> list[Row]:
    """(c): ``load_rig`` (.skel + .obj + .attach) against ``trimesh.load`` of the .obj alone."""
    section = f"(c) load {base.name}"
    case = "`load_rig` (3 files) vs `trimesh.load(obj, process=False)`"
    fns: dict[str, Callable[[], object]] = {"ours": lambda: load_rig(base)}
    try:
        import trimesh
    except ImportError:
        ours = median_time(fns["ours"], settings.rounds_load, warmup=1)
        return [Row(section, case, ours, "trimesh not installed")]
    obj = str(base.with_suffix(".obj"))
    fns["trimesh"] = lambda: trimesh.load(obj, process=False)
    times = median_times(fns, settings.rounds_load, warmup=1)
    ours, baseline = times["ours"], times["trimesh"]
    note = f"trimesh {trimesh.__version__}; files in the OS cache"
    return [Row(section, case, ours, baseline, "> 1×", baseline > ours, note)]


# Runs in a fresh interpreter: times the imports, the first calls and then steady calls.
_STARTUP_SCRIPT = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy
t1 = time.perf_counter()
import skeleton_core
t2 = time.perf_counter()
rig = skeleton_core.load_rig(sys.argv[1])
t3 = time.perf_counter()
pose = numpy.full((rig.num_joints, 3), 0.1)
points = rig.skin(pose)
t4 = time.perf_counter()
rig.vertex_normals.compute(points)
t5 = time.perf_counter()

def steady(fn, repeats=5):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return sorted(times)[repeats // 2]

print(json.dumps({
    "numpy": t1 - t0, "skeleton_core": t2 - t1,
    "load": t3 - t2, "skin": t4 - t3, "normals": t5 - t4, "total": t5 - t0,
    "load_steady": steady(lambda: skeleton_core.load_rig(sys.argv[1])),
    "skin_steady": steady(lambda: rig.skin(pose, points)),
    "normals_steady": steady(lambda: rig.vertex_normals.compute(points)),
}))
"""


def startup_run(base: Path) -> dict[str, float]:
    """One fresh-process start-up: the script's timings, plus ``wall`` for the whole process."""
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", _STARTUP_SCRIPT, str(base)],
        capture_output=True,
        text=True,
        timeout=600,
        check=True,
    )
    wall = time.perf_counter() - start
    return {**json.loads(done.stdout.strip().splitlines()[-1]), "wall": wall}


def startup_rows(base: Path, settings: Settings) -> list[Row]:
    """(d): a fresh process importing, loading, skinning and computing normals."""
    section = "(d) start-up"
    if settings.quick:
        return [Row(section, "fresh-process start-up", note="skipped (--quick)")]
    try:
        startup_run(base)  # fills the OS file cache
        run = startup_run(base)
    except (subprocess.SubprocessError, ValueError, KeyError) as error:
        return [Row(section, "fresh-process start-up", note=f"failed: {_one_line(error)}")]
    first_calls = sum(run[k] - run[f"{k}_steady"] for k in ("load", "skin", "normals"))
    added = run["skeleton_core"] + first_calls
    return [
        Row(
            section,
            "`import skeleton_core` vs `import numpy` alone",
            run["numpy"] + run["skeleton_core"],
            run["numpy"],
        ),
        Row(
            section,
            f"import + `load_rig({base.name})` + first skin + first normals",
            run["total"],
            note=f"whole process {run['wall']:.2f} s",
        ),
        Row(
            section,
            "added by skeleton_core: its import, and first calls beyond steady ones",
            added,
            target="< 0.3 s",
            passed=added < 0.3,
            note=f"our modules and the compiled kernels {_ms(run['skeleton_core'])}, "
            f"first-call overhead {_ms(first_calls)}; nothing is compiled at run time",
        ),
    ]


def find_app_bench() -> importlib.machinery.ModuleSpec | None:
    """The spec of ``app.bench`` if it exists, found without importing ``app``.

    ``importlib.util.find_spec("app.bench")`` would import ``app`` (and so maybe Qt),
    hence the two steps: the top-level spec, then a path search in its folders.
    """
    try:
        app = importlib.util.find_spec("app")
        if app is None or app.submodule_search_locations is None:
            return None
        return importlib.machinery.PathFinder.find_spec(
            "bench", list(app.submodule_search_locations)
        )
    except (ImportError, ValueError):
        return None


def parse_app_rows(stdout: str) -> list[Row]:
    """Rows from ``app.bench --json``: a JSON list of {section, case, ms, baseline, note},
    optionally with target (text) and passed (bool)."""
    rows = []
    for item in json.loads(stdout):
        baseline = item.get("baseline")
        if isinstance(baseline, int | float):  # seconds, like our times
            baseline = float(baseline)
        passed = item.get("passed")
        rows.append(
            Row(
                f"(e) {item['section']}",
                str(item["case"]),
                None if item.get("ms") is None else float(item["ms"]) / 1e3,
                baseline if baseline is None or isinstance(baseline, float) else str(baseline),
                target=str(item.get("target", "")),
                passed=None if passed is None else bool(passed),
                note=str(item.get("note", "")),
            )
        )
    return rows


def app_rows(settings: Settings) -> list[Row]:
    """(e): the app's own rows, run in a subprocess so that Qt and VTK stay out of this one."""
    section, case = "(e) app", "`python -m app.bench --json`"
    if os.environ.get("RIGSCOPE_BENCH_EXTRA") == "0":
        return [Row(section, case, note="skipped (RIGSCOPE_BENCH_EXTRA=0)")]
    if settings.quick:
        return [Row(section, case, note="skipped (--quick)")]
    if find_app_bench() is None:
        return [Row(section, case, note="app.bench not found: no app rows")]
    try:
        done = subprocess.run(
            [sys.executable, "-m", "app.bench", "--json"],
            capture_output=True,
            text=True,
            timeout=APP_TIMEOUT,
            cwd=PROJECT_ROOT,
        )
    except (subprocess.SubprocessError, OSError) as error:
        return [Row(section, case, note=f"failed: {_one_line(error)}")]
    if done.returncode != 0:
        detail = _one_line(done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "")
        return [Row(section, case, note=f"failed (exit {done.returncode}): {detail}")]
    try:
        return parse_app_rows(done.stdout)
    except (ValueError, TypeError, KeyError, AttributeError) as error:
        return [Row(section, case, note=f"unreadable output: {_one_line(error)}")]


# --- report ------------------------------------------------------------------


def machine_line(settings: Settings, load_at_start: float | None) -> str:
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
    load = "?" if load_at_start is None else f"{load_at_start:.2f} → {_load_average():.2f}"
    date = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    mode = " · `--quick`" if settings.quick else ""
    return (
        f"**skeleton_core bench** · {date} · {cpu}, {os.cpu_count()} cores, load {load} · "
        f"kernels: C, {_kernels.threads()} OpenMP threads · "
        f"Python {platform.python_version()} · {', '.join(versions)}{mode}"
    )


def _load_average() -> float | None:
    try:
        return os.getloadavg()[0]
    except (AttributeError, OSError):  # not on this platform
        return None


def markdown_table(rows: Sequence[Row]) -> str:
    """The rows as a GitHub markdown table."""
    header = ("Section", "Case", "Ours", "Baseline", "Ratio", "Target", "Met", "Note")
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        baseline = row.baseline if isinstance(row.baseline, str) else _time(row.baseline)
        ratio = row.ratio
        cells = (
            row.section,
            row.case,
            _time(row.ours),
            baseline,
            _ratio(ratio) if ratio is not None else "",
            row.target,
            {True: "✅", False: "❌ **missed**", None: ""}[row.passed],
            row.note,
        )
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines)


def _time(seconds: float | None) -> str:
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


def _ms(seconds: float) -> str:
    return f"{seconds * 1e3:.0f} ms"


def _ratio(ratio: float) -> str:
    return f"{ratio:.2f}×" if ratio < 10 else f"{ratio:,.0f}×"


def _size(nbytes: float) -> str:
    """Decimal units: 256 MB is 256e6 bytes."""
    for unit in ("B", "kB", "MB"):
        if nbytes < 999.5:
            return f"{nbytes:.0f} {unit}" if unit == "B" else f"{_digits(nbytes)} {unit}"
        nbytes /= 1000
    return f"{_digits(nbytes)} GB"


def _one_line(error: object) -> str:
    return " ".join(str(error).split())[:200]


def main(argv: Sequence[str] | None = None) -> int:
    """Measure everything and print the table. Returns the exit code (2: no data)."""
    parser = argparse.ArgumentParser(
        prog="python -m skeleton_core.bench",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--quick", action="store_true", help="small synthetic rig, few repeats")
    parser.add_argument("--no-torch", action="store_true", help="leave out the torch baseline")
    args = parser.parse_args(argv)
    settings = Settings.make(quick=args.quick, torch=not args.no_torch)
    load_at_start = _load_average()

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

    rows = model_pose_rows(load_rig(base), settings)
    rows += synthetic_rows(settings)
    rows += load_rows(base, settings)
    rows += startup_rows(base, settings)
    rows += app_rows(settings)

    print(machine_line(settings, load_at_start))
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
