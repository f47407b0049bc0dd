"""VertexHighlight on a plain off-screen plotter: it draws the state's highlighted
vertices where the scene's skin has them, following the field and the pose."""

from __future__ import annotations

import numpy as np
import pytest
import pyvista as pv

from app.model.state import ViewerState
from app.render.highlight import VertexHighlight
from app.render.scene import Scene, configure_plotter
from skeleton_core import load_rig


@pytest.fixture
def shown(models_dir):
    """(state, scene, highlight) for Model1 on an off-screen plotter."""
    plotter = pv.Plotter(off_screen=True, window_size=(160, 120))
    configure_plotter(plotter)
    state = ViewerState()
    state.set_rig(load_rig(models_dir / "Model1"))
    scene = Scene(plotter, state)
    highlight = VertexHighlight(plotter, state)
    highlight.scene = scene
    yield state, scene, highlight
    highlight.remove()
    scene.remove()
    plotter.close()


def test_assigning_the_field_shows_those_vertices_of_the_skin(shown):
    state, scene, highlight = shown
    assert not highlight.actor.visibility
    state.highlighted_vertices = [500, 20, 3000]
    assert highlight.actor.visibility
    scene.plotter.ren_win.Render()
    np.testing.assert_array_equal(highlight.points.points, scene.mesh.points[[20, 500, 3000]])
    state.highlighted_vertices = []
    assert not highlight.actor.visibility


def test_the_highlight_follows_the_pose_at_the_next_frame(shown):
    state, scene, highlight = shown
    state.highlighted_vertices = np.arange(100, 140)
    pose = np.zeros((state.num_joints, 3))
    pose[14, 2] = -2.0
    state.set_pose(pose)
    scene.plotter.ren_win.Render()
    np.testing.assert_array_equal(highlight.points.points, state.posed_points()[100:140])


def test_frame_fits_the_camera_to_the_highlighted_vertices(shown):
    state, scene, highlight = shown
    assert not highlight.frame(), "nothing to frame"
    state.highlighted_vertices = [20]
    assert highlight.frame()
    focal = np.array(scene.plotter.renderer.camera.focal_point)
    np.testing.assert_allclose(focal, scene.mesh.points[20], atol=1e-5)
