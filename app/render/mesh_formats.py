"""The posed-mesh export formats, one entry a suffix: what the window's Export Posed Mesh
dialog offers, what ``rigscope --export`` and ``--export-frames`` accept, and how each is
written. Another format (FBX) is one more entry of ``MESH_FORMATS``.

Light to import (the command line checks its flags with it): pyvista only once a PLY,
STL or VTP is written, pxr once a USD file is.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.model.state import ViewerState
from skeleton_core import Clip, Mesh, Rig, write_glb, write_obj, write_usd

SkinWriter = Callable[[Rig, np.ndarray, Path], None]
RigWriter = Callable[[ViewerState, Path, Clip | None], None]


@dataclass(frozen=True)
class MeshFormat:
    """How one suffix is written: ``write_skin(rig, points, path)`` writes a posed skin
    (points (N, 3) in the rig's vertex order); a format that holds more than the skin
    has ``write_rig(state, path, clip)`` instead, which writes the shown rig."""

    label: str  # the export dialog's name for it
    write_skin: SkinWriter | None = None
    write_rig: RigWriter | None = None
    frames: bool = False  # offered for one mesh a clip frame (--export-frames)


def write_obj_skin(rig: Rig, points: np.ndarray, path: Path) -> None:
    """Posed ``points`` (N, 3) of ``rig``'s skin as OBJ: the rig's vertex order and faces."""
    write_obj(path, Mesh(points, rig.mesh.faces))


def write_polydata_skin(rig: Rig, points: np.ndarray, path: Path) -> None:
    """Posed ``points`` (N, 3) of ``rig``'s skin as PLY, STL or VTP (by ``path``'s
    suffix), with the skin's vertex normals."""
    import pyvista as pv

    mesh = pv.PolyData.from_regular_faces(points, rig.mesh.faces)
    mesh.point_data["Normals"] = rig.vertex_normals.compute(points)
    mesh.point_data.active_normals_name = "Normals"  # what the PLY writer writes
    # The skin's own normals, as shaded: pyvista would recompute PLY and STL ones, and
    # may flip faces to make them agree.
    mesh.save(path, recompute_normals=False)


def write_shown_glb(state: ViewerState, path: Path, clip: Clip | None) -> None:
    """The whole rig (skeleton, skin, weights) in the shown pose, the shown morph weights
    applied to its vertices, with ``clip`` as its animation if given."""
    shown = state.shown()
    write_glb(path, state.rig, shown.pose, clip=clip, morph_weights=shown.morph_weights)


def write_shown_usd(state: ViewerState, path: Path, clip: Clip | None) -> None:
    """The whole rig as a UsdSkel asset (.usda, .usdc or .usdz by ``path``'s suffix):
    the shown pose and morph weights as its animation's default, ``clip`` as its time
    samples if given."""
    shown = state.shown()
    write_usd(path, state.rig, shown.pose, clip=clip, morph_weights=shown.morph_weights)


MESH_FORMATS: dict[str, MeshFormat] = {
    ".obj": MeshFormat("Wavefront OBJ", write_skin=write_obj_skin, frames=True),
    ".ply": MeshFormat("Stanford PLY", write_skin=write_polydata_skin, frames=True),
    ".stl": MeshFormat("STL", write_skin=write_polydata_skin),
    ".vtp": MeshFormat("VTK PolyData", write_skin=write_polydata_skin, frames=True),
    ".glb": MeshFormat("Binary glTF", write_rig=write_shown_glb),
    ".usda": MeshFormat("USD text", write_rig=write_shown_usd),
    ".usdc": MeshFormat("USD binary", write_rig=write_shown_usd),
    ".usdz": MeshFormat("USD package", write_rig=write_shown_usd),
}
EXPORT_SUFFIXES = tuple(MESH_FORMATS)
# The suffixes that hold the whole rig, and so a clip: .glb and USD.
RIG_EXPORT_SUFFIXES = tuple(s for s, f in MESH_FORMATS.items() if f.write_rig is not None)
# --export-frames' --format choices: the suffixes without their dot.
FRAME_MESH_FORMATS = tuple(s.removeprefix(".") for s, f in MESH_FORMATS.items() if f.frames)


def mesh_format(path: str | os.PathLike) -> MeshFormat:
    """The entry of ``path``'s suffix (any case); ValueError naming the suffixes there are."""
    found = MESH_FORMATS.get(Path(path).suffix.lower())
    if found is None:
        raise ValueError(f"cannot export {Path(path).name}: use one of {', '.join(MESH_FORMATS)}")
    return found


def holds_rig(path: str | os.PathLike) -> bool:
    """Whether an export to ``path`` writes the whole rig (and so can hold a clip)."""
    return Path(path).suffix.lower() in RIG_EXPORT_SUFFIXES


def frame_mesh_format(name: str) -> MeshFormat:
    """The entry of a frame-mesh format named without its dot ("obj"); ValueError if
    frame meshes are not written in it."""
    if name not in FRAME_MESH_FORMATS:
        raise ValueError(f"frame meshes are one of {', '.join(FRAME_MESH_FORMATS)}")
    return MESH_FORMATS[f".{name}"]
