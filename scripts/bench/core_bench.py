"""Sections (a) to (d): how fast skeleton_core poses, skins and loads a rig, against fair
baselines.

(a) Model1 pose update: our FK, FK + skin and FK + skin + normals, against a
    PyTorch CPU ``lbs`` in SMPL's style, a plain per-vertex Python loop and the
    memory floor (``np.copyto`` of as many bytes as skinning reads and writes);
    and the other skinning methods against our LBS in the same run: dual quaternions (DQS)
    and centres of rotation (CoR) per pose, and CoR's precompute;
(b) FK alone on a 1,000-joint skeleton with rest rotations and scales, and the
    comparisons of (a) on a synthetic rig of 1,000,000 vertices and 64 joints, with DQS
    and CoR against LBS;
(c) loading Model1 against ``trimesh.load`` of its .obj alone; RiggedFigure.gltf against
    ``trimesh.load`` of the same file (which skips the skin); a 1,000,000-vertex,
    64-joint .glb from our exporter against the floor: reading its bytes plus one
    ``np.frombuffer`` copy of each accessor it uses; and the rows of gltf_bench.py (a Blender-like
    .glb with three influence sets, a knight of 700 primitives, linearity);
(d) start-up in a fresh process: what importing skeleton_core adds;
(f) animation: sampling clips, and whole frames (run.py prints it after the app's (e)).

Uses skeleton_core's public names only, and never imports Qt, VTK or pyvista.
"""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import formats_bench
import gltf_bench
import numpy as np
import scipy.sparse
from common import (
    BENCH_DIR,
    BenchConfig,
    Row,
    format_ms,
    format_size,
    median_times,
    one_line,
)

from skeleton_core import (
    Clip,
    KeyedClip,
    Mesh,
    Rig,
    Skeleton,
    load_animations,
    load_rig,
    write_glb,
)

LOOP_SAMPLE = 500  # vertices the Python loop runs on before extrapolating to N
POSE_RANGE = 0.5  # radians: poses are uniform in [-POSE_RANGE, POSE_RANGE] per axis
BIG_SKELETON_JOINTS = 1_000  # the FK-only skeleton of section (b)


def random_poses(num_joints: int, count: int, seed: int = 0) -> np.ndarray:
    """``count`` poses of uniform Euler angles in ±POSE_RANGE: (count, J, 3) float64."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-POSE_RANGE, POSE_RANGE, size=(count, num_joints, 3))


def cycling(poses: np.ndarray) -> Callable[[], np.ndarray]:
    """A function returning the next (J, 3) pose of (count, J, 3) ``poses`` on each call."""
    return itertools.cycle(list(poses)).__next__


# --- rigs --------------------------------------------------------------------


def random_parents(rng: np.random.Generator, num_joints: int) -> np.ndarray:
    """A random joint tree: joint 0 is the root, joint j's parent is uniform in 0..j-1."""
    return np.array([-1, *(rng.integers(0, j) for j in range(1, num_joints))])


def synthetic_rig(
    num_vertices: int,
    num_joints: int = 64,
    influences: int = 4,
    seed: int = 0,
    faces: bool = False,
) -> Rig:
    """A deterministic random rig: a random joint tree, vertices uniform in [-1, 1]^3, and
    each vertex bound to ``influences`` distinct random joints by positive weights summing to 1.

    Weights are built as an (N, J) scipy.sparse CSR array, (N * influences) non-zeros.
    """
    rng = np.random.default_rng(seed)
    parents = random_parents(rng, num_joints)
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
    # With ``faces``, two random triangles per vertex (a mesh's usual ratio).
    triangles = rng.integers(0, num_vertices, size=(2 * num_vertices if faces else 0, 3))
    return Rig(skeleton, Mesh(vertices, triangles), csr, name="synthetic")


def synthetic_skeleton(num_joints: int = BIG_SKELETON_JOINTS, seed: int = 0) -> Skeleton:
    """A deterministic random joint tree with a random rest rotation (a unit quaternion,
    x y z w) and a non-uniform rest scale (each axis in [0.5, 1.5]) on every joint."""
    rng = np.random.default_rng(seed)
    parents = random_parents(rng, num_joints)
    offsets = rng.normal(scale=0.2, size=(num_joints, 3))
    rotations = rng.normal(size=(num_joints, 4))
    rotations /= np.linalg.norm(rotations, axis=1, keepdims=True)
    scales = rng.uniform(0.5, 1.5, size=(num_joints, 3))
    return Skeleton(offsets, parents, rest_rotations=rotations, rest_scales=scales)


# --- baselines ---------------------------------------------------------------


def skinning_matrices(rig: Rig, angles: np.ndarray) -> np.ndarray:
    """A_j = W_j(pose) B_j^-1 for a (J, 3) pose in radians: (J, 4, 4) float64."""
    return rig.skinning_matrices(rig.skeleton.world_transforms(angles))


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
    rest = np.concatenate([rig.rest_points, np.ones((rig.num_vertices, 1), np.float32)], axis=1)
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
    return rig.rest_points.nbytes + rig.skin_weights.nbytes + rig.num_vertices * 3 * 4


def copier(nbytes: int) -> Callable[[], None]:
    """A function that ``np.copyto``-copies ``nbytes`` bytes between two touched buffers."""
    source = np.ones(nbytes, dtype=np.uint8)
    target = np.zeros(nbytes, dtype=np.uint8)
    return lambda: np.copyto(target, source)


# --- measurements ------------------------------------------------------------


def import_torch(config: BenchConfig) -> tuple[Any, str]:
    """The torch module, or None with the reason it is left out."""
    if not config.torch:
        return None, "skipped (--no-torch)"
    try:
        import torch
    except ImportError:
        return None, "torch not installed"
    return torch, ""


def torch_baseline(rig: Rig, config: BenchConfig) -> tuple[Callable[[], None] | None, str]:
    """A call of torch_lbs on the rig under ``no_grad``, its A_j precomputed (not timed),
    and a note on it; or None and the reason torch is left out."""
    torch, why_not = import_torch(config)
    if torch is None:
        return None, why_not
    weights, rest = torch_lbs_inputs(rig)
    pose = random_poses(rig.num_joints, 1, seed=1)[0]
    matrices = torch.from_numpy(skinning_matrices(rig, pose).astype(np.float32))
    # A baseline is only worth timing if it computes the same skin: check every run.
    with torch.no_grad():
        theirs = torch_lbs(weights, matrices, rest).numpy()
    error = float(np.abs(theirs - rig.skin(pose)).max())
    if not error <= 1e-5 * max(1.0, float(np.abs(rig.rest_points).max())):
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
    matrices = skinning_matrices(rig, pose)
    fk = median_times({"fk": lambda: skinning_matrices(rig, pose)}, 100)["fk"]
    loop = median_times(
        {"loop": lambda: python_loop_skin(rig.mesh.vertices, weights, matrices, sample)},
        3,
        warmup=1,
    )["loop"]
    return fk + loop * rig.num_vertices / LOOP_SAMPLE


def fk_row(section: str, case: str, seconds: float, max_us: float, note: str = "") -> Row:
    """An FK-only row with its target: at most ``max_us`` microseconds per pose."""
    return Row(section, case, seconds, None, f"≤ {max_us:g} µs", seconds <= max_us * 1e-6, note)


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
    dense = format_size(4 * rig.num_vertices * rig.num_joints)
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
    floor_case = f"FK + skin vs memory floor (`np.copyto` of {format_size(nbytes)})"
    floor_note = (
        f"{rig.skin_weights.layout} weights; "
        f"{format_size(nbytes / ours)}/s ours, {format_size(nbytes / floor)}/s copy"
    )
    floor_row = Row(section, floor_case, ours, floor, note=floor_note)
    if max_floor_factor is not None:
        target = f"ours ≤ {max_floor_factor:g}× floor"
        floor_row = replace(floor_row, target=target, passed=ours <= max_floor_factor * floor)
    return [torch_row, loop_row, floor_row]


def model_pose_rows(rig: Rig, config: BenchConfig) -> list[Row]:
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
        "fk": lambda: rig.skeleton.world_transforms(poses(), out=world),
        "skin": lambda: rig.skin(poses(), points),
        "normals": pose_skin_normals,
        "floor": copier(skin_bytes(rig)),
    }
    torch, torch_note = torch_baseline(rig, config)
    if torch is not None:
        fns["torch"] = torch
    times = median_times(fns, config.rounds_small, config.block_small)

    full = times["normals"]
    triangles = f"{len(rig.mesh.faces):,} triangles"
    return [
        fk_row(section, f"FK only, {rig.num_joints} joints", times["fk"], max_us=10),
        *skin_rows(section, rig, times, torch_note, min_torch_speedup=1.5),
        Row(section, f"FK + skin + normals ({triangles})", full, None, "< 1 ms", full < 1e-3),
    ]


def skeleton_fk_rows(config: BenchConfig) -> list[Row]:
    """(b): FK alone on a 1,000-joint random tree with rest rotations and scales."""
    skeleton = synthetic_skeleton()
    poses = cycling(random_poses(skeleton.num_joints, 16))
    world = np.empty((skeleton.num_joints, 4, 4))
    fns = {"fk": lambda: skeleton.world_transforms(poses(), out=world)}
    times = median_times(fns, config.rounds_small, config.block_small)
    note = "random tree, unit-quaternion rest rotations, non-uniform rest scales; (J, 3) Euler pose"
    case = f"FK only, {skeleton.num_joints:,} joints"
    return [fk_row("(b) synthetic skeleton", case, times["fk"], max_us=150, note=note)]


def synthetic_rows(config: BenchConfig) -> list[Row]:
    """(b): FK + skin of the synthetic rig against the baselines; target ≤ 1.5× the floor."""
    rig = synthetic_rig(config.synthetic_vertices)
    section = f"(b) synthetic {rig.num_vertices:,} v, {rig.num_joints} j, 4 infl."
    poses = cycling(random_poses(rig.num_joints, 8))
    points = np.empty((rig.num_vertices, 3), dtype=np.float32)
    fns = {"skin": lambda: rig.skin(poses(), points), "floor": copier(skin_bytes(rig))}
    torch, torch_note = torch_baseline(rig, config)
    if torch is not None:
        fns["torch"] = torch
    times = median_times(fns, config.rounds_large)
    return skin_rows(section, rig, times, torch_note, max_floor_factor=1.5)


# Per-pose targets of the other skinning methods: at most this many times our LBS.
METHOD_TARGETS = {"dqs": 2.0, "cor": 2.5}
METHOD_NAMES = {"dqs": "DQS", "cor": "CoR"}
PRECOMPUTE_TARGET = 10.0  # seconds for CoR's centres of Model1, uncached


def method_rows(section: str, rig: Rig, rounds: int, block: int, cor_note: str = "") -> list[Row]:
    """(a), (b): FK + skin by DQS and by CoR against FK + skin by LBS, timed together;
    targets METHOD_TARGETS. The CoR centres are computed first, not timed here."""
    poses = cycling(random_poses(rig.num_joints, 16))
    points = np.empty((rig.num_vertices, 3), dtype=np.float32)
    for method in METHOD_TARGETS:
        rig.deformer(method)
    fns = {
        method: (lambda method=method: rig.skin(poses(), points, method=method))
        for method in ("lbs", *METHOD_TARGETS)
    }
    times = median_times(fns, rounds, block)
    found = []
    for method, most in METHOD_TARGETS.items():
        factor = times[method] / times["lbs"]
        notes = [f"{factor:.2f}× LBS", f"{rig.skin_weights.layout} weights"]
        if method == "cor" and cor_note:
            notes.append(cor_note)
        found.append(
            Row(
                section,
                f"FK + {METHOD_NAMES[method]} skin vs FK + LBS skin",
                times[method],
                times["lbs"],
                f"≤ {most:g}× LBS",
                factor <= most,
                "; ".join(notes),
            )
        )
    return found


def precompute_row(base: Path, config: BenchConfig) -> Row:
    """(a): binding CoR to a freshly loaded rig, no cache: the centres' precompute."""
    seconds = []
    for _ in range(1 if config.quick else 3):
        rig = load_rig(base)
        start = time.perf_counter()
        rig.deformer("cor")
        seconds.append(time.perf_counter() - start)
    taken = float(np.median(seconds))
    note = (
        f"{rig.num_vertices:,} vertices, {len(rig.mesh.faces):,} triangles; "
        f"median of {len(seconds)}"
    )
    target = f"≤ {PRECOMPUTE_TARGET:g} s"
    case = "CoR precompute (centres of rotation, uncached)"
    return Row(f"(a) {rig.name} pose", case, taken, None, target, taken <= PRECOMPUTE_TARGET, note)


def load_rows(base: Path, config: BenchConfig) -> list[Row]:
    """(c): ``load_rig`` (.skel + .obj + .attach) against ``trimesh.load`` of the .obj alone."""
    section = f"(c) load {base.name}"
    case = "`load_rig` (3 files) vs `trimesh.load(obj, process=False)`"
    fns: dict[str, Callable[[], object]] = {"ours": lambda: load_rig(base)}
    try:
        import trimesh
    except ImportError:
        ours = median_times(fns, config.rounds_load, warmup=1)["ours"]
        return [Row(section, case, ours, "trimesh not installed")]
    obj = str(base.with_suffix(".obj"))
    fns["trimesh"] = lambda: trimesh.load(obj, process=False)
    times = median_times(fns, config.rounds_load, warmup=1)
    ours, baseline = times["ours"], times["trimesh"]
    note = f"trimesh {trimesh.__version__}; files in the OS cache"
    return [Row(section, case, ours, baseline, "> 1×", baseline > ours, note)]


def gltf_load_rows(base: Path, config: BenchConfig) -> list[Row]:
    """(c): loading glTF rigs: a shared sample against trimesh, and a big .glb of our
    exporter against the floor of reading it (target ≤ 2×)."""
    found = []
    sample = base.parent.parent / "gltf" / "RiggedFigure.gltf"
    section = "(c) load RiggedFigure.gltf"
    case = "`load_rig` (skeleton, skin, weights) vs `trimesh.load(gltf)` (mesh only)"
    fns: dict[str, Callable[[], object]] = {"ours": lambda: load_rig(sample)}
    try:
        import trimesh
    except ImportError:
        ours = median_times(fns, config.rounds_load, warmup=1)["ours"]
        found.append(Row(section, case, ours, "trimesh not installed"))
    else:
        fns["trimesh"] = lambda: trimesh.load(str(sample))
        times = median_times(fns, config.rounds_load, warmup=1)
        note = f"trimesh {trimesh.__version__}; the file in the OS cache"
        found.append(
            Row(
                section,
                case,
                times["ours"],
                times["trimesh"],
                "> 1×",
                times["trimesh"] > times["ours"],
                note,
            )
        )

    rig = synthetic_rig(config.synthetic_vertices, faces=True)
    with tempfile.TemporaryDirectory(prefix="rigscope-bench-") as folder:
        path = Path(folder) / "synthetic.glb"
        write_glb(path, rig)
        fns = {"ours": lambda: load_rig(path), "floor": glb_floor(path)}
        times = median_times(fns, max(config.rounds_load // 2, 3), warmup=1)
        size = path.stat().st_size
    section = f"(c) load {rig.num_vertices:,} v, {rig.num_joints} j .glb"
    case = "`load_rig` vs the floor (read the bytes, one `np.frombuffer` copy per accessor)"
    factor = times["ours"] / times["floor"]
    note = f"{format_size(size)} written by `write_glb`; {factor:.2f}× the floor"
    found.append(
        Row(section, case, times["ours"], times["floor"], "ours ≤ 2× floor", factor <= 2.0, note)
    )
    return found


def glb_floor(path: Path) -> Callable[[], None]:
    """Read the file, then copy out every accessor's bytes with one np.frombuffer each."""
    data = path.read_bytes()
    json_length = int.from_bytes(data[12:16], "little")
    document = json.loads(data[20 : 20 + json_length])
    body = 20 + json_length + 8  # the BIN chunk's data
    ranges = []
    for accessor in document["accessors"]:
        view = document["bufferViews"][accessor["bufferView"]]
        start = body + view.get("byteOffset", 0) + accessor.get("byteOffset", 0)
        ranges.append((start, view["byteLength"]))

    def floor() -> None:
        raw = path.read_bytes()
        for start, length in ranges:
            np.frombuffer(raw, np.uint8, length, start).copy()

    return floor


def sampling_rows(base: Path, config: BenchConfig) -> list[Row]:
    """(f): clip sampling: RiggedFigure's own clip (19 joints, 57 channels), a keyed clip
    of 100 joints, and a whole frame of Model1 (sample, FK, skin, normals)."""
    section = "(f) animation"
    sample = base.parent.parent / "gltf" / "RiggedFigure.gltf"
    figure = load_rig(sample)
    (walk,) = load_animations(sample, figure)
    skeleton = synthetic_skeleton(100)
    rng = np.random.default_rng(0)
    keys = KeyedClip.empty("keys", skeleton.num_joints)
    for t in np.linspace(0.0, 2.0, 9):
        keys = keys.set_key(t, skeleton.pose_from_euler(rng.uniform(-1, 1, (100, 3))))
    hundred = keys.to_clip(skeleton)
    rig = load_rig(base)
    model_keys = KeyedClip.empty("keys", rig.num_joints)
    for t in np.linspace(0.0, 2.0, 5):
        pose = rig.skeleton.pose_from_euler(rng.uniform(-0.5, 0.5, (rig.num_joints, 3)))
        model_keys = model_keys.set_key(t, pose)
    model_clip = model_keys.to_clip(rig.skeleton)
    points = np.empty((rig.num_vertices, 3), dtype=np.float32)
    normals = np.empty_like(points)
    times = itertools.cycle(np.linspace(0.0, 2.0, 97))

    def frame(clip: Clip = model_clip) -> None:
        rig.skin(clip.sample(next(times)), points)
        rig.vertex_normals.compute(points, normals)

    fns = {
        "walk": lambda: walk.sample(0.37),
        "hundred": lambda: hundred.sample(0.37),
        "frame": frame,
    }
    times_taken = median_times(fns, config.rounds_small, config.block_small)
    return [
        Row(
            section,
            "sample RiggedFigure's clip (19 joints, 57 channels)",
            times_taken["walk"],
            None,
            "≤ 20 µs",
            times_taken["walk"] <= 20e-6,
        ),
        Row(
            section,
            "sample a 100-joint keyed clip",
            times_taken["hundred"],
            None,
            "≤ 60 µs",
            times_taken["hundred"] <= 60e-6,
        ),
        Row(
            section,
            f"sample + FK + skin + normals, one frame of {base.name}",
            times_taken["frame"],
            None,
            "≤ 1 ms",
            times_taken["frame"] <= 1e-3,
        ),
    ]


# Runs in a fresh interpreter, ``python -c SCRIPT MODEL_BASE BENCH_DIR``: times the imports
# and the first calls, then (with common's timer, imported only then) steady calls.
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

sys.path.insert(0, sys.argv[2])
from common import median_times

steady = median_times(
    {
        "load_steady": lambda: skeleton_core.load_rig(sys.argv[1]),
        "skin_steady": lambda: rig.skin(pose, points),
        "normals_steady": lambda: rig.vertex_normals.compute(points),
    },
    rounds=5,
    warmup=0,
)
print(json.dumps({
    "numpy": t1 - t0, "skeleton_core": t2 - t1,
    "load": t3 - t2, "skin": t4 - t3, "normals": t5 - t4, "total": t5 - t0,
    **steady,
}))
"""


def startup_run(base: Path) -> dict[str, float]:
    """One fresh-process start-up: the script's timings, plus ``wall`` for the whole process."""
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", _STARTUP_SCRIPT, str(base), str(BENCH_DIR)],
        capture_output=True,
        text=True,
        timeout=600,
        check=True,
    )
    wall = time.perf_counter() - start
    return {**json.loads(done.stdout.strip().splitlines()[-1]), "wall": wall}


def startup_rows(base: Path, config: BenchConfig) -> list[Row]:
    """(d): a fresh process importing, loading, skinning and computing normals."""
    section = "(d) start-up"
    if config.quick:
        return [Row(section, "fresh-process start-up", note="skipped (--quick)")]
    try:
        startup_run(base)  # fills the OS file cache
        run = startup_run(base)
    except (subprocess.SubprocessError, ValueError, KeyError) as error:
        return [Row(section, "fresh-process start-up", note=f"failed: {one_line(error)}")]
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
            note=f"our modules and the compiled kernels {format_ms(run['skeleton_core'])}, "
            f"first-call overhead {format_ms(first_calls)}; nothing is compiled at run time",
        ),
    ]


def rows(base: Path, config: BenchConfig) -> list[Row]:
    """Sections (a) to (d), in table order, for the rig at ``base`` (Model1)."""
    rig = load_rig(base)
    found = model_pose_rows(rig, config)
    found += method_rows(f"(a) {rig.name} pose", rig, config.rounds_small, config.block_small)
    found.append(precompute_row(base, config))
    found += skeleton_fk_rows(config)
    found += synthetic_rows(config)
    synthetic = synthetic_rig(config.synthetic_vertices)
    section = f"(b) synthetic {synthetic.num_vertices:,} v, {synthetic.num_joints} j, 4 infl."
    note = "no faces: every centre is its rest point (the per-pose work is the same)"
    found += method_rows(section, synthetic, config.rounds_large, 1, cor_note=note)
    found += load_rows(base, config)
    found += gltf_load_rows(base, config)
    found += gltf_bench.rows(base, config)  # many parts, several sets, linearity
    found += formats_bench.rows(base, config)  # FBX and USD against their libraries
    found += startup_rows(base, config)
    return found
