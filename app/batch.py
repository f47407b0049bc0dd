"""Batch work with no window and no X server: screenshots and posed-mesh exports."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pyvista as pv

from app.scene import Scene, configure_plotter
from app.state import ViewerState
from skeleton_core import Mesh, write_obj

EXPORT_SUFFIXES = (".obj", ".ply", ".stl", ".vtp", ".glb")


def render_screenshot(
    state: ViewerState,
    path: str | os.PathLike,
    size: tuple[int, int] = (1024, 768),
    transparent: bool = False,
    camera: pv.Camera | None = None,
    view: str = "front",
    camera_aspect: float | None = None,
) -> None:
    """Render the state's rig off-screen to a PNG: fitted and seen from ``view``, or
    through ``camera`` (the window's, for "the view as shown"; give the window's
    width / height as ``camera_aspect`` so all it showed stays in the picture)."""
    plotter = pv.Plotter(off_screen=True, window_size=size)
    try:
        configure_plotter(plotter, anti_aliasing="ssaa")
        scene = Scene(plotter, state.rig)
        scene.show_state(state)
        if camera is None:
            scene.view(view)
        else:
            plotter.camera = camera.copy()
            plotter.camera_set = True  # or pyvista resets the camera on first render
            if camera_aspect:
                _keep_visible(plotter.camera, camera_aspect, size[0] / size[1])
            plotter.reset_camera_clipping_range()
        if transparent:  # a gradient background is drawn opaque: drop it
            plotter.renderer.GradientBackgroundOff()
        plotter.screenshot(str(path), transparent_background=transparent)
    finally:
        plotter.close()


def _keep_visible(camera: pv.Camera, shown_aspect: float, image_aspect: float) -> None:
    """Widen the (vertical) view angle so the image holds everything the window showed."""
    tan_half = np.tan(np.radians(camera.view_angle) / 2)
    tan_half = max(tan_half, tan_half * shown_aspect / image_aspect)
    camera.view_angle = float(np.degrees(2 * np.arctan(tan_half)))


def export_posed_mesh(state: ViewerState, path: str | os.PathLike) -> None:
    """Write the state's posed skin as OBJ (original vertex order and faces), PLY, STL or
    VTP; or, as .glb, the whole rig (skeleton, skin, weights) in its pose."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in EXPORT_SUFFIXES:
        raise ValueError(f"cannot export {path.name}: use one of {', '.join(EXPORT_SUFFIXES)}")
    rig = state.rig
    if suffix == ".glb":
        try:
            from skeleton_core import write_glb  # imported here: the exporter is optional
        except ImportError:
            raise ValueError("this version of skeleton_core cannot write .glb files") from None
        write_glb(path, rig, state.pose)
        return
    points = rig.skin(state.pose)
    if suffix == ".obj":
        write_obj(path, Mesh(points, rig.mesh.faces))
        return
    mesh = pv.PolyData.from_regular_faces(points, rig.mesh.faces)
    mesh.point_data["Normals"] = rig.vertex_normals.compute(points)
    mesh.save(path)
