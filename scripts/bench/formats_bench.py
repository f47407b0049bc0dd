"""Section (c), FBX and USD loading against their own libraries alone.

- FBX: ``load_rig`` against ``ufbx.load_file`` of the same file, its scene freed at
  once. Ours reads in the child process (``fbx_process``), already started by the
  first repeat (its start, ~0.3 s, is paid once per 32 files): the committed fixtures
  tests/data/fbx/chain.fbx (small) and model_sized.fbx (Model1's size, 13,336 vertices
  and 18 bones, written by scripts/make_blender_fixtures.py with Blender; the bench needs
  no Blender); target: ours ≤ 1.5× ufbx.
- USD: ``load_rig`` of Model1 written here as a .usdc (one Skeleton of Model1's 18
  joints, one mesh with all its influences) against pxr alone: ``Usd.Stage.Open``, then
  ``Get()`` of the mesh's points and face vertex indices and of its jointIndices and
  jointWeights primvars; target: ours ≤ 1.5× pxr.

The authoring below is a copy of tests/usd_reference.py's, cut to what Model1 needs
(scripts never import tests). Never imports Qt, VTK or pyvista.
"""

from __future__ import annotations

import importlib.metadata
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import scipy.sparse
from common import PROJECT_ROOT, BenchConfig, Row, format_size, median_times

from skeleton_core import Rig, load_rig

FBX_DATA = PROJECT_ROOT / "tests" / "data" / "fbx"
FBX_FILES = {"chain.fbx": "3 bones, 26 vertices", "model_sized.fbx": "18 bones, 13,336 vertices"}
FACTOR = 1.5  # ours at most this times the library alone
WARMUP = 3


def _factor_row(section: str, case: str, times: dict[str, float], base: str, note: str) -> Row:
    ours, theirs = times["ours"], times[base]
    factor = ours / theirs
    return Row(
        section,
        case,
        ours,
        theirs,
        f"ours ≤ {FACTOR:g}× {base}",
        factor <= FACTOR,
        f"{factor:.2f}× {base}; {note}",
    )


# --- FBX ----------------------------------------------------------------------------


def ufbx_alone(path: Path) -> Callable[[], None]:
    """Parse ``path`` with ufbx and free the scene, touching no wrapper (fbx_format's
    notes: ufbx 0.0.5's wrappers must not outlive their scene)."""
    import ufbx

    name = str(path)

    def load() -> None:
        scene = ufbx.load_file(name)
        scene.free()

    return load


def fbx_rows(config: BenchConfig) -> list[Row]:
    """(c): the FBX fixtures against ufbx alone (chain.fbx only with --quick)."""
    try:
        version = importlib.metadata.version("ufbx")  # the module has no __version__
    except importlib.metadata.PackageNotFoundError:
        return [Row("(c) load FBX", "`load_rig` vs `ufbx.load_file`", None, "ufbx not installed")]
    found = []
    names = list(FBX_FILES)[:1] if config.quick else list(FBX_FILES)
    for name in names:
        path = FBX_DATA / name
        fns = {"ours": lambda path=path: load_rig(path), "ufbx": ufbx_alone(path)}
        times = median_times(fns, config.rounds_load * 2, warmup=WARMUP)
        note = (
            f"tests/data/fbx/{name} ({FBX_FILES[name]}, {format_size(path.stat().st_size)}); "
            f"ufbx {version}; the file in the OS cache"
        )
        found.append(
            _factor_row(
                f"(c) load FBX {name}",
                "`load_rig` vs `ufbx.load_file` + `scene.free()`",
                times,
                "ufbx",
                note,
            )
        )
    return found


# --- USD ----------------------------------------------------------------------------


def write_usd(path: Path, rig: Rig) -> Path:
    """``rig`` as a stage: /Root (SkelRoot) > Skel (Skeleton, joint paths by the tree,
    rest = the offsets, bind = the rest world transforms) and one mesh of its triangles
    with every vertex's influences (elementSize = the most any vertex has)."""
    from pxr import Gf, Usd, UsdGeom, UsdSkel, Vt

    skeleton = rig.skeleton
    paths: list[str] = []
    for joint, parent in enumerate(skeleton.parents):
        paths.append(f"j{joint}" if parent < 0 else f"{paths[parent]}/j{joint}")
    rest = np.tile(np.eye(4), (skeleton.num_joints, 1, 1))
    rest[:, :3, 3] = skeleton.offsets

    def matrices(columns: np.ndarray) -> Vt.Matrix4dArray:
        return Vt.Matrix4dArray([Gf.Matrix4d(m.T.tolist()) for m in columns])

    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, "Y")
    UsdSkel.Root.Define(stage, "/Root")
    skel = UsdSkel.Skeleton.Define(stage, "/Root/Skel")
    skel.CreateJointsAttr(paths)
    skel.CreateRestTransformsAttr(matrices(rest))
    skel.CreateBindTransformsAttr(matrices(skeleton.rest_world_transforms))
    mesh = UsdGeom.Mesh.Define(stage, "/Root/Body")
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(rig.mesh.vertices.astype(np.float32)))
    faces = rig.mesh.faces.astype(np.int32)
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(faces), 3, np.int32)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(faces.ravel()))
    dense = scipy.sparse.csr_array(rig.weights).toarray()
    size = int(np.count_nonzero(dense, axis=1).max())
    order = np.argsort(-dense, axis=1, kind="stable")[:, :size]
    weights = np.take_along_axis(dense, order, axis=1)
    binding = UsdSkel.BindingAPI.Apply(mesh.GetPrim())
    binding.CreateSkeletonRel().SetTargets([skel.GetPath()])
    binding.CreateJointIndicesPrimvar(False, size).Set(
        Vt.IntArray.FromNumpy(order.astype(np.int32).ravel())
    )
    binding.CreateJointWeightsPrimvar(False, size).Set(
        Vt.FloatArray.FromNumpy(weights.astype(np.float32).ravel())
    )
    stage.GetRootLayer().Save()
    return path


def pxr_alone(path: Path) -> Callable[[], None]:
    """Open the stage and Get() what a skinned mesh is made of, with pxr alone."""
    from pxr import Usd, UsdGeom, UsdSkel

    name = str(path)

    def load() -> None:
        stage = Usd.Stage.Open(name)
        prim = stage.GetPrimAtPath("/Root/Body")
        mesh, binding = UsdGeom.Mesh(prim), UsdSkel.BindingAPI(prim)
        mesh.GetPointsAttr().Get()
        mesh.GetFaceVertexIndicesAttr().Get()
        binding.GetJointIndicesPrimvar().Get()
        binding.GetJointWeightsPrimvar().Get()

    return load


def usd_rows(base: Path, config: BenchConfig) -> list[Row]:
    """(c): Model1 as a .usdc against pxr alone."""
    section = f"(c) load {base.name}.usdc"
    case = "`load_rig` vs `Usd.Stage.Open` + `Get()` of points, indices, joint indices, weights"
    try:
        from pxr import Usd
    except ImportError:
        return [Row(section, case, None, "usd-core not installed")]
    with tempfile.TemporaryDirectory(prefix="rigscope-bench-") as folder:
        path = write_usd(Path(folder) / f"{base.name}.usdc", load_rig(base))
        fns = {"ours": lambda: load_rig(path), "pxr": pxr_alone(path)}
        times = median_times(fns, config.rounds_load * 2, warmup=WARMUP)
        size = format_size(path.stat().st_size)
    version = ".".join(map(str, Usd.GetVersion()))
    note = f"written here with pxr ({size}, all influences); USD {version}; in the OS cache"
    return [_factor_row(section, case, times, "pxr", note)]


def rows(base: Path, config: BenchConfig) -> list[Row]:
    """The FBX and USD rows of section (c), in table order."""
    return fbx_rows(config) + usd_rows(base, config)
