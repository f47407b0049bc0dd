"""Batch work with no window and no X server: screenshots and posed-mesh exports."""

from __future__ import annotations

import os
from pathlib import Path

import pyvista as pv

from app.scene import Scene, configure_plotter
from app.state import ViewerState
from skeleton_core import Mesh, write_obj

EXPORT_SUFFIXES = (".obj", ".ply", ".stl", ".vtp")


def render_screenshot(
    state: ViewerState,
    path: str | os.PathLike,
    size: tuple[int, int] = (1024, 768),
    transparent: bool = False,
    camera: pv.Camera | None = None,
) -> None:
    """Render the state's rig off-screen to a PNG: from the front, or through ``camera``
    (the window's, for "the view as shown")."""
    plotter = pv.Plotter(off_screen=True, window_size=size)
    try:
        configure_plotter(plotter, anti_aliasing="ssaa")
        scene = Scene(plotter, state.rig)
        scene.show_state(state)
        if camera is None:
            scene.view("front")
        else:
            plotter.camera = camera.copy()
            plotter.reset_camera_clipping_range()
        plotter.screenshot(str(path), transparent_background=transparent)
    finally:
        plotter.close()


def export_posed_mesh(state: ViewerState, path: str | os.PathLike) -> None:
    """Write the state's posed skin as OBJ (original vertex order and faces), PLY, STL or VTP."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in EXPORT_SUFFIXES:
        raise ValueError(f"cannot export {path.name}: use one of {', '.join(EXPORT_SUFFIXES)}")
    rig = state.rig
    points = rig.skin(state.pose)
    if suffix == ".obj":
        write_obj(path, Mesh(points, rig.mesh.faces))
        return
    mesh = pv.PolyData.from_regular_faces(points, rig.mesh.faces)
    mesh.point_data["Normals"] = rig.vertex_normals.compute(points)
    mesh.save(path)
