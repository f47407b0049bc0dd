"""The 3D viewport in a real window: picking, renders, pixels, camera style, keys."""

from __future__ import annotations

import re

import numpy as np
import pytest
from PySide6 import QtCore

from app.model.state import DisplayMode

Qt = QtCore.Qt


pytestmark = pytest.mark.usefixtures("dialogs")


def shown_window(make_window, model, mode=DisplayMode.BOTH):
    window = make_window(model)
    window.state.set_display_mode(mode)
    window.viewport.render_now()
    return window


def joint_pixels(viewport) -> tuple[np.ndarray, np.ndarray]:
    """Each joint's display position (VTK, origin bottom-left) and on-screen radius."""
    renderer = viewport.plotter.renderer
    up = np.array(renderer.camera.up)
    centers, radii = [], []
    for joint in range(viewport.joints.n_points):
        x, y = viewport.joint_display_position(joint)
        point = viewport.joints.points[joint] + viewport.joints.point_data["scale"][joint] * up
        renderer.SetWorldPoint(*point, 1.0)
        renderer.WorldToDisplay()
        ex, ey, _ = renderer.GetDisplayPoint()
        centers.append((x, y))
        radii.append(np.hypot(ex - x, ey - y))
    return np.array(centers), np.array(radii)


def separated_joints(viewport, margin: float = 8.0) -> list[int]:
    """Joints whose centre is well clear of every other joint's disc on screen."""
    centers, radii = joint_pixels(viewport)
    width, height = viewport.plotter.ren_win.GetSize()
    clear = []
    for joint, (x, y) in enumerate(centers):
        if not (margin < x < width - margin and margin < y < height - margin):
            continue
        distance = np.hypot(*(centers - (x, y)).T)
        distance[joint] = np.inf
        if np.all(distance > np.maximum(radii, 6.0) * 1.35 + margin):
            clear.append(joint)
    return clear


def qt_point(viewport, x: float, y: float) -> QtCore.QPoint:
    """VTK display coordinates (pixels, origin bottom-left) to the interactor's Qt position."""
    widget = viewport.plotter
    ratio = widget.devicePixelRatioF()
    return QtCore.QPoint(round(x / ratio), round(widget.height() - y / ratio))


def click(qtbot, viewport, x: float, y: float) -> None:
    qtbot.mouseClick(viewport.plotter, Qt.MouseButton.LeftButton, pos=qt_point(viewport, x, y))
    qtbot.wait(10)


def frontmost_vertex(window) -> tuple[int, float, float]:
    """A vertex facing the camera near the middle of the body, and its display position."""
    viewport = window.viewport
    renderer = viewport.plotter.renderer
    points = np.asarray(viewport.mesh.points)
    normals = np.asarray(viewport.mesh.point_data["Normals"])
    camera = renderer.camera
    toward = np.subtract(camera.position, camera.focal_point)
    toward /= np.linalg.norm(toward)
    facing = normals @ toward > 0.9
    depth = points @ toward
    center = points.mean(axis=0)
    # Nearest the camera among the facing vertices close to the body's centre line.
    near_middle = np.linalg.norm(
        (points - center) - np.outer(depth - center @ toward, toward), axis=1
    )
    candidates = np.flatnonzero(facing & (near_middle < np.percentile(near_middle, 20)))
    vertex = int(candidates[np.argmax(depth[candidates])])
    renderer.SetWorldPoint(*points[vertex], 1.0)
    renderer.WorldToDisplay()
    x, y, _ = renderer.GetDisplayPoint()
    return vertex, x, y


def check_vertex_report(window, message: str, x: float, y: float) -> int:
    """The status message names a vertex under (x, y) with its largest weights."""
    match = re.search(r"vertex (\d+)", message)
    assert match, f"no vertex index in the status bar: {message!r}"
    vertex = int(match.group(1))
    rig = window.state.rig
    renderer = window.viewport.plotter.renderer
    renderer.SetWorldPoint(*window.viewport.mesh.points[vertex], 1.0)
    renderer.WorldToDisplay()
    vx, vy, _ = renderer.GetDisplayPoint()
    assert np.hypot(vx - x, vy - y) < 4, "the reported vertex is not where the click was"
    row = np.asarray(rig.weights)[vertex]
    largest = np.argsort(-row, kind="stable")
    top = largest[0]
    assert f"{rig.skeleton.names[top]} {row[top]:.3f}" in message
    named = [j for j in np.flatnonzero(row) if f"{rig.skeleton.names[j]} " in message]
    assert top in named
    return vertex


# --- picking --------------------------------------------------------------------------


def test_picking_a_joint_selects_it(make_window, model_base, shot):
    window = shown_window(make_window, model_base)
    viewport = window.viewport
    clear = separated_joints(viewport)
    assert len(clear) >= 6, f"only {clear} are clear of the others on screen"
    for joint in clear:
        x, y = viewport.joint_display_position(joint)
        viewport.pick(x, y)
        assert window.state.selected_joint == joint
        assert int(window.joint_tree.currentItem().text(1)) == joint
    # Picking follows the pose.
    pose = window.state.pose.copy()
    pose[13] = (0.0, 0.0, -1.0)
    pose[9] = (0.6, 0.0, 0.0)
    window.state.set_pose(pose)
    viewport.render_now()
    for joint in separated_joints(viewport):
        x, y = viewport.joint_display_position(joint)
        world = window.state.rig.skeleton.world_transforms(pose)[joint, :3, 3]
        renderer = viewport.plotter.renderer
        renderer.SetWorldPoint(*world, 1.0)
        renderer.WorldToDisplay()
        np.testing.assert_allclose((x, y), renderer.GetDisplayPoint()[:2], atol=1e-6)
        viewport.pick(x, y)
        assert window.state.selected_joint == joint
    if model_base.name == "Model1":
        window.state.set_display_mode(DisplayMode.SKELETON)
        viewport.render_now()
        viewport.plotter.screenshot(shot("viewport_posed_skeleton.png"))
        window.state.set_display_mode(DisplayMode.BOTH)
        viewport.render_now()
        viewport.plotter.screenshot(shot("viewport_posed_both.png"))
    # A click on empty background selects nothing.
    before = window.state.selected_joint
    viewport.pick(3, 3)
    assert window.state.selected_joint == before


def test_joint_display_position_is_where_the_sphere_is_drawn(make_window, models_dir):
    window = shown_window(make_window, models_dir / "Model1", DisplayMode.SKELETON)
    viewport = window.viewport
    viewport.plotter.renderer.actors["bones"].visibility = False
    viewport.render_now()
    image = viewport.plotter.screenshot().astype(int)
    height = image.shape[0]
    corner = image[2, 2]
    for joint in separated_joints(viewport):
        x, y = viewport.joint_display_position(joint)
        pixel = image[round(height - 1 - y), round(x)]
        assert np.abs(pixel - corner).sum() > 60, f"no sphere drawn under joint {joint}"


def test_a_real_click_on_a_joint_selects_it(qtbot, make_window, models_dir):
    window = shown_window(make_window, models_dir / "Model1")
    viewport = window.viewport
    clear = separated_joints(viewport)
    targets = [j for j in clear if j != window.state.selected_joint][:3]
    assert targets
    for joint in targets:
        x, y = viewport.joint_display_position(joint)
        click(qtbot, viewport, x, y)
        assert window.state.selected_joint == joint, (
            f"clicking joint {joint}'s sphere left joint {window.state.selected_joint} selected"
        )
        assert int(window.joint_tree.currentItem().text(1)) == joint


def test_a_drag_is_not_a_click(qtbot, make_window, models_dir):
    window = shown_window(make_window, models_dir / "Model1")
    viewport = window.viewport
    clear = [j for j in separated_joints(viewport) if j != window.state.selected_joint]
    start, end = clear[0], clear[-1]
    before = window.state.selected_joint
    widget = viewport.plotter
    qtbot.mousePress(
        widget,
        Qt.MouseButton.LeftButton,
        pos=qt_point(viewport, *viewport.joint_display_position(start)),
    )
    qtbot.mouseMove(widget, qt_point(viewport, *viewport.joint_display_position(end)))
    qtbot.mouseRelease(
        widget,
        Qt.MouseButton.LeftButton,
        pos=qt_point(viewport, *viewport.joint_display_position(end)),
    )
    qtbot.wait(10)
    assert window.state.selected_joint == before


def test_hidden_joints_cannot_be_picked(make_window, models_dir):
    window = shown_window(make_window, models_dir / "Model1", DisplayMode.MESH)
    viewport = window.viewport
    before = window.state.selected_joint
    for joint in (7, 11, 14, 17):
        x, y = viewport.joint_display_position(joint)
        viewport.pick(x, y)
        assert viewport.joint_at(x, y) is None
    assert window.state.selected_joint == before


def test_picking_the_skin_reports_the_vertex_weights(make_window, models_dir):
    window = shown_window(make_window, models_dir / "Model1", DisplayMode.MESH)
    _vertex, x, y = frontmost_vertex(window)
    messages = []
    window.viewport.status_message.connect(messages.append)
    window.viewport.pick(x, y)
    assert messages, "no status message for a click on the skin"
    assert window.statusBar().currentMessage() == messages[-1]
    check_vertex_report(window, messages[-1], x, y)


def test_a_real_click_on_the_skin_reports_the_vertex_weights(qtbot, make_window, models_dir):
    window = shown_window(make_window, models_dir / "Model1", DisplayMode.MESH)
    window.statusBar().clearMessage()
    _vertex, x, y = frontmost_vertex(window)
    click(qtbot, window.viewport, x, y)
    message = window.statusBar().currentMessage()
    assert "vertex" in message, f"the status bar shows {message!r} after clicking the skin"
    check_vertex_report(window, message, x, y)


# --- rendering ------------------------------------------------------------------------


def test_geometry_follows_at_once_and_renders_coalesce(qtbot, make_window, models_dir):
    window = shown_window(make_window, models_dir / "Model1")
    viewport, state = window.viewport, window.state
    rig = state.rig
    qtbot.wait(20)
    before = viewport.renders
    rng = np.random.default_rng(4)
    for _ in range(100):
        pose = state.pose.copy()
        pose[13] = rng.uniform(-1.0, 1.0, 3)
        state.set_pose(pose)
        np.testing.assert_array_equal(viewport.mesh.points, rig.skin(state.pose))
    assert viewport.renders == before, "nothing is drawn until the event loop runs"
    qtbot.waitUntil(lambda: viewport.renders > before, timeout=2000)
    qtbot.wait(50)
    assert viewport.renders - before <= 3
    np.testing.assert_array_equal(viewport.mesh.points, rig.skin(state.pose))
    np.testing.assert_allclose(
        viewport.joints.points, rig.skeleton.world_transforms(state.pose)[:, :3, 3]
    )


def test_every_state_change_is_drawn(qtbot, make_window, models_dir):
    window = shown_window(make_window, models_dir / "Model1")
    state, viewport = window.state, window.viewport
    state.set_colormap("viridis")
    changes = {
        "selection": lambda: state.select_joint(16),
        "mode": lambda: state.set_display_mode(DisplayMode.WEIGHTS),
        "colormap": lambda: state.set_colormap("magma"),
        "pose": lambda: state.set_rotation(13, [0.3, 0.0, 0.0]),
    }
    for name, change in changes.items():
        viewport.render_now()
        qtbot.wait(5)
        before = viewport.renders
        change()
        qtbot.waitUntil(lambda before=before: viewport.renders > before, timeout=2000)
        assert viewport.renders - before <= 2, f"{name} drew {viewport.renders - before} frames"


def test_a_view_change_draws_one_frame(qtbot, make_window, models_dir):
    """Renders are coalesced: one camera change is one frame, not one per camera call."""
    window = shown_window(make_window, models_dir / "Model1")
    viewport = window.viewport
    frames = {}
    for direction in ("front", "side", "top", "reset"):
        viewport.render_now()
        qtbot.wait(5)
        before = viewport.renders
        viewport.view(direction)
        qtbot.waitUntil(lambda before=before: viewport.renders > before, timeout=2000)
        qtbot.wait(20)
        frames[direction] = viewport.renders - before
    assert frames == dict.fromkeys(frames, 1), f"frames drawn per view change: {frames}"


def test_the_view_is_not_blank(make_window, models_dir, shot):
    window = shown_window(make_window, models_dir / "Model1", DisplayMode.MESH)
    viewport = window.viewport
    scene = viewport.scene
    image = viewport.plotter.screenshot().astype(int)
    colours = len(np.unique(image.reshape(-1, 3), axis=0))
    assert colours > 200, f"only {colours} colours on screen"
    scene.mesh_actor.visibility = False
    viewport.render_now()
    background = viewport.plotter.screenshot().astype(int)
    scene.mesh_actor.visibility = True
    viewport.render_now()
    height = image.shape[0]
    renderer = viewport.plotter.renderer
    normals = np.asarray(viewport.mesh.point_data["Normals"])
    facing = np.flatnonzero(normals[:, 2] > 0.8)[::50]
    differing = 0
    for vertex in facing:
        renderer.SetWorldPoint(*viewport.mesh.points[vertex], 1.0)
        renderer.WorldToDisplay()
        x, y, _ = renderer.GetDisplayPoint()
        row, col = round(height - 1 - y), round(x)
        differing += np.abs(image[row, col] - background[row, col]).sum() > 30
    assert differing >= 0.9 * len(facing), "the skin is not drawn where its vertices project"
    assert window.grab().save(str(shot("viewport_mesh.png")))


def test_the_selected_joint_is_drawn_highlighted(make_window, models_dir):
    window = shown_window(make_window, models_dir / "Model1", DisplayMode.SKELETON)
    viewport = window.viewport
    clear = separated_joints(viewport)
    selected, other = clear[0], clear[-1]
    window.select_joint(selected)
    viewport.render_now()
    image = viewport.plotter.screenshot().astype(int)
    height = image.shape[0]

    def pixel(joint):
        x, y = viewport.joint_display_position(joint)
        return image[round(height - 1 - y), round(x)]

    mine, theirs = pixel(selected), pixel(other)
    assert np.abs(mine - theirs).sum() > 80, f"selected {mine} looks like unselected {theirs}"
    assert np.abs(pixel(selected) - image[2, 2]).sum() > 60


def test_the_skeleton_shows_through_the_translucent_skin(make_window, models_dir):
    window = shown_window(make_window, models_dir / "Model1", DisplayMode.MESH)
    viewport = window.viewport
    window.select_joint(13)
    viewport.render_now()
    opaque = viewport.plotter.screenshot().astype(int)
    window.state.set_display_mode(DisplayMode.BOTH)
    viewport.render_now()
    both = viewport.plotter.screenshot().astype(int)
    height = both.shape[0]
    inside = [j for j in separated_joints(viewport) if j in (2, 5, 6, 9, 10, 13, 16)]
    assert len(inside) >= 4
    hidden = []
    for joint in inside:
        x, y = viewport.joint_display_position(joint)
        row, col = round(height - 1 - y), round(x)
        window_ = (slice(row - 1, row + 2), slice(col - 1, col + 2))
        if np.abs(both[window_] - opaque[window_]).sum(axis=2).max() <= 30:
            hidden.append(joint)
    assert not hidden, f"joints {hidden} do not show through the skin"
    x, y = viewport.joint_display_position(13)
    r, _, b = both[round(height - 1 - y), round(x)]
    assert r > b + 40, "the highlighted joint shows its colour through the skin"


def test_weights_mode_pixels_show_zero_weights_grey(make_window, models_dir, shot):
    window = shown_window(make_window, models_dir / "Model1", DisplayMode.WEIGHTS)
    window.select_joint(13)
    viewport = window.viewport
    viewport.render_now()
    image = viewport.plotter.screenshot().astype(int)
    viewport.plotter.screenshot(shot("viewport_weights_13.png"))
    height = image.shape[0]
    renderer = viewport.plotter.renderer
    weights = np.asarray(window.state.rig.weights)[:, 13]
    normals = np.asarray(viewport.mesh.point_data["Normals"])
    greys, colourful = 0, 0
    for vertex in np.flatnonzero(normals[:, 2] > 0.7)[::25]:
        renderer.SetWorldPoint(*viewport.mesh.points[vertex], 1.0)
        renderer.WorldToDisplay()
        x, y, _ = renderer.GetDisplayPoint()
        r, g, b = image[round(height - 1 - y), round(x)]
        if weights[vertex] == 0:
            greys += max(r, g, b) - min(r, g, b) < 25
        elif weights[vertex] > 0.5:
            colourful += max(r, g, b) - min(r, g, b) > 40
    assert greys > 20 and colourful > 0


# --- camera and keys ------------------------------------------------------------------------


def test_camera_is_a_trackball(make_window, models_dir):
    window = make_window(models_dir / "Model1")
    style = window.viewport.plotter.iren.interactor.GetInteractorStyle()
    assert "TrackballCamera" in style.GetClassName() or isinstance(
        style,
        __import__(
            "vtkmodules.vtkInteractionStyle"
        ).vtkInteractionStyle.vtkInteractorStyleTrackballCamera,
    )


def test_dragging_rotates_the_camera(qtbot, make_window, models_dir):
    window = shown_window(make_window, models_dir / "Model1")
    viewport = window.viewport
    camera = viewport.plotter.camera
    before = np.subtract(camera.position, camera.focal_point)
    widget = viewport.plotter
    center = QtCore.QPoint(widget.width() // 2, widget.height() // 2)
    qtbot.mousePress(widget, Qt.MouseButton.LeftButton, pos=center)
    for step in range(1, 6):
        qtbot.mouseMove(widget, center + QtCore.QPoint(12 * step, 0))
    qtbot.mouseRelease(widget, Qt.MouseButton.LeftButton, pos=center + QtCore.QPoint(60, 0))
    after = np.subtract(camera.position, camera.focal_point)
    angle = np.degrees(
        np.arccos(np.dot(before, after) / np.linalg.norm(before) / np.linalg.norm(after))
    )
    assert angle > 5, "a left drag orbits the camera"


def test_vtk_key_bindings_do_not_fire(qtbot, make_window, models_dir):
    """VTK's own keys ('w' wireframe, '3' stereo, 'q'/'e' quit...) must not reach VTK."""
    window = shown_window(make_window, models_dir / "Model1")
    viewport = window.viewport
    widget = viewport.plotter
    widget.setFocus()
    style = widget.iren.interactor.GetInteractorStyle().GetClassName()
    camera = widget.camera
    for key in ("w", "s", "3", "e", "q", "f", "p", "j", "u", "v"):
        position = camera.position
        qtbot.keyClick(widget, key)
        qtbot.wait(5)
        for name in ("mesh", "joints", "bones"):
            actor = widget.renderer.actors[name]
            assert actor.GetProperty().GetRepresentation() == 2, f"'{key}': {name} not surface"
        assert not widget.ren_win.GetStereoRender(), f"'{key}' turned stereo on"
        assert widget.iren.interactor.GetInteractorStyle().GetClassName() == style, key
        assert window.isVisible() and widget.ren_win is not None, f"'{key}' closed the view"
        if key not in "3":  # '3' is the window's side view
            assert camera.position == position, f"'{key}' moved the camera"
        before = viewport.renders
        viewport.render_now()
        assert viewport.renders == before + 1, "the view still draws"


def test_opening_a_rig_in_a_shown_window_draws_nothing_until_idle(qtbot, make_window, models_dir):
    """Each pyvista add_* would otherwise draw a frame of its own: five per rig opened."""
    window = make_window()
    frames = []
    observer = window.viewport.plotter.ren_win.AddObserver("EndEvent", lambda *_: frames.append(1))
    try:
        assert window.open_rig(models_dir / "Model1")
        assert frames == []
        qtbot.waitUntil(lambda: len(frames) > 0, timeout=3000)
    finally:
        window.viewport.plotter.ren_win.RemoveObserver(observer)


def test_the_window_draws_with_fxaa(make_window):
    viewport = make_window().viewport
    assert viewport.plotter.renderer.GetUseFXAA()
    assert viewport.plotter.ren_win.GetMultiSamples() == 0
