"""Section (c), glTF loading as real files have it: many small parts, several influence sets.

- a 13,336-vertex skinned .glb with three JOINTS/WEIGHTS sets, as Blender exports a
  character (Model1's skin, its 12 largest weights a vertex), against
  ``trimesh.load(path, process=False)`` (which reads no skin); target: faster;
- a knight with props: 701 primitives and 3,805 accessors in 1.7 MB, skinned armour
  pieces, rigid props under joints and a static pedestal, against trimesh; target: at or
  under its time;
- linearity: the time per primitive of files of 2,000 and of 20,000 one-triangle skinned
  primitives (each its own mesh, node and accessors); target: within 1.5x.

The files are made here, in a temporary folder, and are whole-scene files (every mesh
node of the one scene skinned by the one skin, or rigid under a node), so they stay
meaningful for a reader of the whole scene. Never imports Qt, VTK or pyvista.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import scipy.sparse
from common import BenchConfig, Row, format_size, median_times

from skeleton_core import Rig, load_rig, write_glb
from skeleton_core.io.gltf_export import pack_glb

BLENDER_INFLUENCES = 12  # three JOINTS/WEIGHTS sets
KNIGHT_SKINNED_MESHES = 250  # two primitives each: 500 skinned primitives
KNIGHT_PROPS = 100  # two primitives each, rigid under a joint
KNIGHT_JOINTS = 65  # a Mixamo-sized skeleton
LINEAR_COUNTS = (2_000, 20_000)  # tiny primitives; --quick makes them 10 times fewer
LINEAR_FACTOR = 1.5  # per-primitive time at the larger count, at most this x the smaller
WARMUP = 3  # loads of each before timing: the first ones run slower (allocations settle)

FLOAT, UNSIGNED_BYTE, UNSIGNED_SHORT = 5126, 5121, 5123
COMPONENT_TYPES = {np.dtype("<f4"): FLOAT, np.dtype("u1"): UNSIGNED_BYTE}
COMPONENT_TYPES[np.dtype("<u2")] = UNSIGNED_SHORT
ACCESSOR_TYPES = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4", 16: "MAT4"}


# --- files -------------------------------------------------------------------


def capped_rig(rig: Rig, influences: int = BLENDER_INFLUENCES) -> Rig:
    """``rig`` with each vertex's ``influences`` largest weights only (not renormalised:
    write_glb does that, as glTF asks)."""
    dense = scipy.sparse.csr_array(rig.weights).toarray()
    order = np.argsort(-dense, axis=1, kind="stable")
    dense[np.arange(len(dense))[:, None], order[:, influences:]] = 0.0
    return Rig(rig.skeleton, rig.mesh, scipy.sparse.csr_array(dense), name=rig.name)


def blender_like_glb(path: Path, base: Path) -> Path:
    """Model1 as a Blender export: one mesh, POSITION, NORMAL and three JOINTS/WEIGHTS
    sets (uint8 joints, float weights), indexed triangles."""
    write_glb(path, capped_rig(load_rig(base)))
    return path


class GlbBuilder:
    """A glTF document and its one binary buffer, one buffer view per accessor (as
    Blender writes them)."""

    def __init__(self) -> None:
        self.document: dict = {
            "asset": {"version": "2.0", "generator": "Rigscope bench"},
            "scene": 0,
            "scenes": [{"nodes": []}],
            "nodes": [],
            "meshes": [],
            "skins": [],
            "accessors": [],
            "bufferViews": [],
        }
        self._chunks: list[bytes] = []
        self._length = 0

    def accessor(self, array: np.ndarray, bounds: bool = False) -> int:
        """``array`` ((count,) or (count, k)) as an accessor; its index."""
        array = np.ascontiguousarray(array)
        data = array.tobytes()
        pad = -self._length % 4
        self._chunks.append(b"\x00" * pad + data)
        views = self.document["bufferViews"]
        views.append({"buffer": 0, "byteOffset": self._length + pad, "byteLength": len(data)})
        self._length += pad + len(data)
        spec: dict = {
            "bufferView": len(views) - 1,
            "componentType": COMPONENT_TYPES[array.dtype],
            "count": len(array),
            "type": ACCESSOR_TYPES[1 if array.ndim == 1 else array.shape[1]],
        }
        if bounds:
            spec["min"] = array.min(axis=0).tolist()
            spec["max"] = array.max(axis=0).tolist()
        self.document["accessors"].append(spec)
        return len(self.document["accessors"]) - 1

    def node(self, spec: dict, parent: int | None = None) -> int:
        """Add a node, a child of ``parent`` (else a root of the scene); its index."""
        nodes = self.document["nodes"]
        nodes.append(spec)
        if parent is None:
            self.document["scenes"][0]["nodes"].append(len(nodes) - 1)
        else:
            nodes[parent].setdefault("children", []).append(len(nodes) - 1)
        return len(nodes) - 1

    def mesh(self, primitives: list[dict], name: str) -> int:
        self.document["meshes"].append({"name": name, "primitives": primitives})
        return len(self.document["meshes"]) - 1

    def glb(self) -> bytes:
        self.document["buffers"] = [{"byteLength": self._length}]
        if not self.document["skins"]:
            del self.document["skins"]
        return pack_glb(self.document, b"".join(self._chunks))


def _skeleton(builder: GlbBuilder, num_joints: int, rng: np.random.Generator) -> list[int]:
    """An "Armature" root node and a random tree of ``num_joints`` joints under it, and
    the skin over them (identity inverse bind matrices: the rest pose is not the point);
    the joints' node indices."""
    armature = builder.node({"name": "Armature"})
    joints: list[int] = []
    for j in range(num_joints):
        parent = armature if j == 0 else joints[int(rng.integers(0, j))]
        translation = rng.normal(scale=0.1, size=3).tolist()
        joints.append(builder.node({"name": f"joint {j}", "translation": translation}, parent))
    ibms = np.tile(np.eye(4, dtype="<f4").reshape(1, 16), (num_joints, 1))
    builder.document["skins"].append(
        {"joints": joints, "skeleton": joints[0], "inverseBindMatrices": builder.accessor(ibms)}
    )
    return joints


def _primitive(
    builder: GlbBuilder,
    vertices: int,
    rng: np.random.Generator,
    num_joints: int | None,
    normals: bool = True,
) -> dict:
    """A primitive of ``vertices`` random points in a random fan of triangles: POSITION
    (with bounds), NORMAL and TEXCOORD_0 if ``normals``, and, if skinned (``num_joints``),
    JOINTS_0 / WEIGHTS_0 with up to 4 influences normalised to 1; uint16 indices."""
    points = rng.uniform(-1.0, 1.0, size=(vertices, 3)).astype("<f4")
    attributes = {"POSITION": builder.accessor(points, bounds=True)}
    if normals:
        unit = points / np.linalg.norm(points, axis=1, keepdims=True)
        attributes["NORMAL"] = builder.accessor(unit.astype("<f4"))
        attributes["TEXCOORD_0"] = builder.accessor(points[:, :2] * 0.5 + 0.5)
    if num_joints is not None:
        joints = rng.integers(0, num_joints, size=(vertices, 4)).astype("u1")
        weights = rng.uniform(0.0, 1.0, size=(vertices, 4))
        weights[:, 2:] *= rng.integers(0, 2, size=(vertices, 2))  # some padding
        weights = (weights / weights.sum(axis=1, keepdims=True)).astype("<f4")
        attributes["JOINTS_0"] = builder.accessor(joints)
        attributes["WEIGHTS_0"] = builder.accessor(weights)
    first = np.arange(1, vertices - 1)
    fan = np.column_stack([np.zeros_like(first), first, first + 1]).reshape(-1)
    return {"attributes": attributes, "indices": builder.accessor(fan.astype("<u2"))}


def knight_glb(path: Path, seed: int = 0) -> Path:
    """A knight with props, as a 1.7 MB Blender export: 250 skinned armour meshes of two
    primitives (16 to 40 vertices each), 100 rigid props of two primitives, each the
    child of a joint, and a static pedestal beside the skeleton: 701 primitives and
    3,805 accessors."""
    rng = np.random.default_rng(seed)
    builder = GlbBuilder()
    joints = _skeleton(builder, KNIGHT_JOINTS, rng)
    for m in range(KNIGHT_SKINNED_MESHES):
        primitives = [
            _primitive(builder, int(rng.integers(16, 41)), rng, KNIGHT_JOINTS) for _ in range(2)
        ]
        builder.node(
            {"name": f"armour {m}", "mesh": builder.mesh(primitives, f"armour {m}"), "skin": 0},
            parent=0,
        )
    for p in range(KNIGHT_PROPS):
        primitives = [_primitive(builder, int(rng.integers(16, 41)), rng, None) for _ in range(2)]
        translation = rng.normal(scale=0.05, size=3).tolist()
        spec = {
            "name": f"prop {p}",
            "mesh": builder.mesh(primitives, f"prop {p}"),
            "translation": translation,
        }
        builder.node(spec, parent=joints[int(rng.integers(0, len(joints)))])
    pedestal = builder.mesh([_primitive(builder, 64, rng, None)], "pedestal")
    builder.node({"name": "pedestal", "mesh": pedestal, "translation": [0.0, -1.0, 0.0]})
    path.write_bytes(builder.glb())
    return path


def tiny_primitives_glb(path: Path, count: int, seed: int = 0) -> Path:
    """``count`` one-triangle primitives, each its own mesh, skinned node (of the one
    4-joint skin) and accessors (POSITION, JOINTS_0, WEIGHTS_0, indices)."""
    rng = np.random.default_rng(seed)
    builder = GlbBuilder()
    _skeleton(builder, 4, rng)
    for k in range(count):
        mesh = builder.mesh([_primitive(builder, 3, rng, 4, normals=False)], f"piece {k}")
        builder.node({"name": f"piece {k}", "mesh": mesh, "skin": 0}, parent=0)
    path.write_bytes(builder.glb())
    return path


# --- rows --------------------------------------------------------------------


def _trimesh() -> tuple[Callable[[Path], object] | None, str]:
    """``trimesh.load(path, process=False)`` and its version, or None and why not."""
    try:
        import trimesh
    except ImportError:
        return None, "trimesh not installed"
    return (lambda path: trimesh.load(str(path), process=False)), f"trimesh {trimesh.__version__}"


def _against_trimesh(
    section: str, case: str, path: Path, rounds: int, faster: bool, what: str
) -> Row:
    """Our load_rig of ``path`` against trimesh's; target faster (``faster``) or at most
    trimesh's time."""
    fns: dict[str, Callable[[], object]] = {"ours": lambda: load_rig(path)}
    theirs, version = _trimesh()
    if theirs is None:
        ours = median_times(fns, rounds, warmup=WARMUP)["ours"]
        return Row(section, case, ours, version)
    fns["trimesh"] = lambda: theirs(path)
    times = median_times(fns, rounds, warmup=WARMUP)
    ours, baseline = times["ours"], times["trimesh"]
    target, passed = ("> 1×", baseline > ours) if faster else ("≥ 1×", baseline >= ours)
    note = f"{version}; {what}, {format_size(path.stat().st_size)}; the file in the OS cache"
    return Row(section, case, ours, baseline, target, passed, note)


def linearity_row(folder: Path, config: BenchConfig) -> Row:
    """Time per primitive at the larger count against the smaller one."""
    counts = tuple(c // 10 for c in LINEAR_COUNTS) if config.quick else LINEAR_COUNTS
    per_primitive = {}
    for count in counts:
        path = tiny_primitives_glb(folder / f"tiny-{count}.glb", count)
        rounds = max(3, config.rounds_load // (3 if count == counts[-1] else 1))
        taken = median_times({"ours": lambda path=path: load_rig(path)}, rounds, warmup=1)
        per_primitive[count] = taken["ours"] / count
    small, large = counts
    factor = per_primitive[large] / per_primitive[small]
    return Row(
        "(c) load linearity",
        f"time per primitive at {large:,} vs at {small:,} one-triangle primitives",
        per_primitive[large],
        per_primitive[small],
        f"ours ≤ {LINEAR_FACTOR:g}× baseline",
        factor <= LINEAR_FACTOR,
        f"{factor:.2f}× the smaller file's; each primitive its own mesh, skinned node and "
        "4 accessors",
    )


def rows(base: Path, config: BenchConfig) -> list[Row]:
    """The glTF rows of section (c), in table order."""
    with tempfile.TemporaryDirectory(prefix="rigscope-bench-") as name:
        folder = Path(name)
        blender = blender_like_glb(folder / "blender-like.glb", base)
        knight = knight_glb(folder / "knight.glb")
        found = [
            _against_trimesh(
                "(c) load Blender-like .glb",
                f"`load_rig` ({base.name}'s 13,336 v, 3 JOINTS/WEIGHTS sets) vs "
                "`trimesh.load(glb, process=False)` (mesh only)",
                blender,
                config.rounds_load * 2,
                faster=True,
                what="one primitive",
            ),
            _against_trimesh(
                "(c) load knight with props .glb",
                "`load_rig` (701 primitives, 3,805 accessors) vs "
                "`trimesh.load(glb, process=False)`",
                knight,
                config.rounds_load,
                faster=False,
                what="500 skinned and 201 rigid primitives",
            ),
            linearity_row(folder, config),
        ]
    return found
