"""Section (e): the app's own timings, in a real window.

``run.py`` calls ``rows()``, which runs this file in a subprocess (``app_bench.py
--json``) so that Qt and VTK never enter the process timing the core. Run alone,
``python scripts/bench/app_bench.py`` prints its rows as a table. Needs a display
(Xvfb will do). It measures:
- a pose edit's app time (state -> core -> VTK arrays, no draw) and its draw time,
  on a 6.837 rig and on a 1,000,000-vertex rig;
- how many frames a burst of 100 spin-box changes draws;
- launch to first frame of ``rigscope`` on the sample, with a warm cache.

Importing this module imports no Qt, VTK or app: the window code imports them when it runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.sparse
from common import (
    MODEL,
    PROJECT_ROOT,
    BenchConfig,
    Row,
    markdown_table,
    median_times,
    models_dir,
    one_line,
)

from skeleton_core import Mesh, Rig, Skeleton, load_rig, write_glb

SECTION = "(e) app"
WINDOW_SIZE = (1024, 768)
BIG_VERTICES = 1_000_000
TIMEOUT = 120.0  # seconds for the whole ``app_bench.py --json`` subprocess


# --- in the benchmark's process ---------------------------------------------


def rows(config: BenchConfig) -> list[Row]:
    """(e): the app's rows, from this file run in a subprocess; failures become one row."""
    case = "`scripts/bench/app_bench.py --json`"
    if os.environ.get("RIGSCOPE_BENCH_EXTRA") == "0":
        return [Row(SECTION, case, note="skipped (RIGSCOPE_BENCH_EXTRA=0)")]
    if config.quick:
        return [Row(SECTION, case, note="skipped (--quick)")]
    try:
        done = subprocess.run(
            [sys.executable, str(Path(__file__).resolve()), "--json"],
            capture_output=True,
            text=True,
            timeout=TIMEOUT,
            cwd=PROJECT_ROOT,
        )
    except (subprocess.SubprocessError, OSError) as error:
        return [Row(SECTION, case, note=f"failed: {one_line(error)}")]
    if done.returncode != 0:
        detail = one_line(done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "")
        return [Row(SECTION, case, note=f"failed (exit {done.returncode}): {detail}")]
    try:
        return parse_rows(done.stdout)
    except (ValueError, TypeError, KeyError, AttributeError) as error:
        return [Row(SECTION, case, note=f"unreadable output: {one_line(error)}")]


def parse_rows(stdout: str) -> list[Row]:
    """Rows from ``--json`` output: a JSON list of Row fields (times in seconds)."""
    found = []
    for item in json.loads(stdout):
        row = Row(**item)
        for name in ("ours", "baseline"):  # JSON may write a whole number of seconds as 2
            value = getattr(row, name)
            if isinstance(value, int) and not isinstance(value, bool):
                row = dataclasses.replace(row, **{name: float(value)})
        found.append(row)
    return found


# --- in the subprocess: the window ------------------------------------------


def big_rig(side: int = 1000, joints: int = 64, seed: int = 0) -> Rig:
    """A (side x side)-vertex tube (1,000,000 by default) skinned to a 64-joint chain,
    4 influences per vertex: big enough to show how the window scales."""
    rng = np.random.default_rng(seed)
    around, along = np.meshgrid(
        np.linspace(0, 2 * np.pi, side, endpoint=False), np.linspace(0.0, 1.0, side), indexing="xy"
    )
    vertices = np.stack([0.1 * np.cos(around), along, 0.1 * np.sin(around)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(side - 1), np.arange(side), indexing="ij")
    a = (i * side + j).ravel()
    b = (i * side + (j + 1) % side).ravel()
    c, d = a + side, b + side
    # Two triangles per quad, quad by quad: the face order a mesher would write.
    faces = np.stack([np.stack([a, c, b], 1), np.stack([b, c, d], 1)], 1).reshape(-1, 3)
    offsets = np.zeros((joints, 3))
    offsets[1:, 1] = 1.0 / (joints - 1)
    skeleton = Skeleton(offsets, np.arange(joints) - 1)
    nearest = np.clip((vertices[:, 1] * (joints - 1)).astype(int), 1, joints - 4)
    columns = nearest[:, None] + np.arange(-1, 3)[None, :]
    values = rng.random((len(vertices), 4)) + 0.1
    values /= values.sum(axis=1, keepdims=True)
    rows = np.repeat(np.arange(len(vertices)), 4)
    weights = scipy.sparse.csr_array(
        (values.ravel(), (rows, np.clip(columns, 1, joints - 1).ravel())),
        shape=(len(vertices), joints),
    )
    return Rig(skeleton, Mesh(vertices, faces), weights, name="synthetic 1M")


def subtree_mask(rig: Rig, joint: int) -> np.ndarray:
    """(J,) bool: ``joint`` and everything below it, the joints one edit moves."""
    mask = np.zeros(rig.num_joints, dtype=bool)
    stack = [joint]
    while stack:
        j = stack.pop()
        mask[j] = True
        stack.extend(rig.skeleton.children[j])
    return mask


def measure_window() -> list[Row]:
    from PySide6 import QtWidgets

    from app.document.recovery import Recovery
    from app.window.main_window import MainWindow

    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication([])
    recovery = Recovery(Path(tempfile.mkdtemp(prefix="rigscope-bench-")) / "recovery")
    window = MainWindow(open_sample=False, recovery=recovery)
    window.ask_before_discarding = False
    window.resize(*WINDOW_SIZE)
    window.show()
    app.processEvents()
    found = pose_edit_rows(app, window)
    found.append(burst_row(app, window))
    found.append(playback_row(app, window))
    window.close()
    recovery.close()
    return found


def pose_edit_rows(app, window) -> list[Row]:
    """The app and draw times of one joint's edit, on the bench rig (as read and as
    our own .glb read back) and on the big rig."""
    viewport = window.viewport
    size = (viewport.plotter.width(), viewport.plotter.height())
    model1, big = load_rig(models_dir() / MODEL), big_rig()
    # The same rig as a glTF file of our exporter, read back: glTF rest TRS and IBMs.
    gltf_path = Path(tempfile.mkdtemp(prefix="rigscope-bench-")) / f"{MODEL}.glb"
    write_glb(gltf_path, model1)
    model1_gltf = load_rig(gltf_path)
    first_child = 1  # the pelvis-like joint: in both rigs it moves nearly every vertex
    found = []
    for label, rig, joint, target_ms, draw in (
        (f"{MODEL}, a hip", model1, 8, 2.0, True),
        (f"{MODEL} as .glb (glTF rest TRS and IBMs), a hip", model1_gltf, 8, 2.0, False),
        (f"{BIG_VERTICES:,}-vertex rig, its first joint", big, first_child, 50.0, True),
        (
            f"{BIG_VERTICES:,}-vertex rig, a joint near the tip",
            big,
            big.num_joints - 4,
            50.0,
            False,
        ),
    ):
        if window.state.rig is not rig:
            window.state.set_rig(rig)
            viewport.render_now()
        found += edit_rows(window, label, joint, target_ms, draw, size)
        app.processEvents()
    return found


def edit_rows(window, label: str, joint: int, target_ms: float, draw: bool, size) -> list[Row]:
    """Editing ``joint`` of the rig shown: its app time, and its draw time if ``draw``."""
    viewport, rig = window.viewport, window.state.rig
    angles = iter(np.linspace(-1.0, 1.0, 10_000))
    repeats = 40 if rig.num_vertices < 100_000 else 8

    def edit():
        window.state.set_rotation(joint, np.array([next(angles), 0.3, -0.2]))

    def edit_and_draw():
        edit()
        viewport.render_now()

    edit()  # the first edit of a joint finds the vertices it moves; time the next ones
    viewport.render_now()
    app_time = median_times({"edit": edit}, repeats, warmup=0)["edit"]
    moved = rig.skin_weights.rows_using(subtree_mask(rig, joint)).mean()
    found = [
        Row(
            SECTION,
            f"pose edit, {label}: app time (FK, skin, normals, "
            "joints, bones into the VTK arrays; no draw)",
            app_time,
            target=f"≤ {target_ms:g} ms",
            passed=app_time <= target_ms / 1e3,
            note=f"state.set_rotation through the window; {moved:.0%} of vertices move",
        )
    ]
    if draw:
        total = median_times({"draw": edit_and_draw}, max(4, repeats // 4), warmup=0)["draw"]
        found.append(
            Row(
                SECTION,
                f"pose edit, {label}: draw time (one frame, {size[0]}x{size[1]}, software GL)",
                max(total - app_time, 0.0),
                note="render_now() after an edit, minus the app time",
            )
        )
    return found


def burst_row(app, window) -> Row:
    """How many frames a burst of spin-box edits draws: a few, coalesced, not one each."""
    viewport = window.viewport
    window.state.set_rig(load_rig(models_dir() / MODEL))
    viewport.render_now()
    window.select_joint(13)
    spin = window.rotation_editor.spin_boxes[0]
    before = viewport.renders
    for step in range(100):
        spin.setValue(float(step))
    app.processEvents()
    app.processEvents()
    frames = viewport.renders - before
    return Row(
        SECTION,
        "burst of 100 spin-box setValue calls: frames drawn",
        None,
        str(frames),
        target="a few, not 100",
        passed=frames <= 3,
        note=f"{frames} frame(s); the mesh ends at the last value",
    )


PLAY_SECONDS = 0.5  # one stretch of each kind...
PLAY_ROUNDS = 6  # ...alternated, so both see the same share of a noisy machine's load


def playback_row(app, window) -> Row:
    """Frames drawn per second while RiggedFigure's clip plays on the wall clock, against
    drawing the same sampled poses one after another with no sampling or clock.

    The two alternate in short stretches and their frames and seconds are summed, so a
    load that comes and goes on the shared cores falls on both alike.
    """
    viewport, playback = window.viewport, window.playback
    window.open_rig(models_dir().parent / "gltf" / "RiggedFigure.gltf")
    viewport.render_now()
    playback.set_active(1)  # the file's own clip (0 is the user's keys)
    playback.set_loop(True)
    clip = playback.clip()
    poses = clip.sample_many(np.linspace(clip.start, clip.end, 90))

    def play() -> tuple[int, float]:
        start, before = time.perf_counter(), viewport.renders
        playback.set_playing(True)
        while time.perf_counter() - start < PLAY_SECONDS:
            app.processEvents()
        frames, seconds = viewport.renders - before, time.perf_counter() - start
        playback.set_playing(False)
        app.processEvents()
        return frames, seconds

    def draw(k: int) -> tuple[int, float, int]:
        start, before = time.perf_counter(), viewport.renders
        while time.perf_counter() - start < PLAY_SECONDS:
            window.state.set_base_pose(poses.pose(k % len(poses)))
            viewport.render_now()
            app.processEvents()
            k += 1
        return viewport.renders - before, time.perf_counter() - start, k

    played, drawn = np.zeros(2), np.zeros(2)  # (frames, seconds) of each kind
    k = 0
    for _ in range(PLAY_ROUNDS):
        played += play()
        frames, seconds, k = draw(k)
        drawn += (frames, seconds)
    playing, drawing = float(played[0] / played[1]), float(drawn[0] / drawn[1])
    ratio = playing / drawing
    return Row(
        SECTION,
        "playback of RiggedFigure's clip: frames drawn per second, playing vs drawing the "
        "same poses with no sampling",
        None,
        f"{playing:.1f} vs {drawing:.1f} fps",
        target="≥ 0.9×",
        passed=ratio >= 0.9,
        note=f"{ratio:.2f}×; wall-clock playback, frames dropped rather than queued; "
        f"{PLAY_ROUNDS} alternating {PLAY_SECONDS} s stretches of each",
    )


BARE_WINDOW = """
from PySide6 import QtWidgets
import pyvista as pv
from pyvistaqt import QtInteractor
app = QtWidgets.QApplication([])
window = QtWidgets.QMainWindow()
plotter = QtInteractor(window, auto_update=False)
window.setCentralWidget(plotter)
plotter.add_mesh(pv.Sphere())
window.resize(1100, 720)
def done(*_):
    import os
    print("first frame", flush=True)
    os._exit(0)
window.show()
plotter.ren_win.AddObserver("EndEvent", done)  # the first frame after show, as launch does
app.exec()
"""


def launch_time(command: list[str], env: dict[str, str]) -> float:
    """Median wall time in seconds from starting ``command`` to its "first frame" line, over
    3 runs after 2 that warm the caches."""

    def launch() -> None:
        done = subprocess.run(
            command, env=env, capture_output=True, text=True, timeout=60, cwd=PROJECT_ROOT
        )
        if done.returncode != 0 or "first frame" not in done.stdout:
            raise RuntimeError(f"no frame drawn by {command}: {done.stderr.strip()[-200:]}")

    return median_times({"launch": launch}, 3, warmup=2)["launch"]


def measure_launch() -> list[Row]:
    """Wall time from starting ``python -m app`` (sample rig) to its first drawn frame,
    beside a bare pyvistaqt window drawing one sphere: the floor of the stack itself."""
    env = dict(os.environ, RIGSCOPE_FIRST_FRAME_EXIT="1")
    ours = launch_time([sys.executable, "-m", "app"], env)
    bare = launch_time([sys.executable, "-c", BARE_WINDOW], env)
    return [
        Row(
            SECTION,
            "launch to first frame, sample rig, warm cache "
            "vs a bare pyvistaqt window with one sphere",
            ours,
            bare,
            target="< 2000 ms",
            passed=ours < 2.0,
            note="whole processes: `python -m app` vs PySide6 + pyvista + pyvistaqt alone "
            "(ours defers the pyplot import pyvista makes; the bare window does not)",
        )
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python scripts/bench/app_bench.py",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--json", action="store_true", help="print the rows as JSON, for run.py")
    args = parser.parse_args(argv)
    found = measure_window() + measure_launch()
    if args.json:
        print(json.dumps([dataclasses.asdict(row) for row in found]))
    else:
        print(markdown_table(found))
    return 0


if __name__ == "__main__":
    sys.exit(main())
