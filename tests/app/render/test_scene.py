"""The Scene on a plain off-screen plotter: what is drawn for a rig, checked against the core
and the formulas (FK positions, LBS, area-weighted normals, argmax weights)."""

from __future__ import annotations

from pathlib import Path

import exporter_fixtures
import gltf_reference
import matplotlib
import numpy as np
import pytest
import pyvista as pv
from handmade_rigs import carrier_rig
from real_rigs import cached_rig
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkRenderingCore import vtkGlyph3DMapper

from app.model.state import COLORMAPS, PREVIOUS_WEIGHTS, DisplayMode, ViewerState
from app.render.scene import VIEWS, Scene, configure_plotter, joint_radius, view_frame
from skeleton_core import Mesh, Rig, Skeleton, load_rig

SIZE = (240, 180)


@pytest.fixture
def rig(model_base: Path) -> Rig:
    return cached_rig(str(model_base))


@pytest.fixture
def model1(models_dir: Path) -> Rig:
    return cached_rig(str(models_dir / "Model1"))


@pytest.fixture
def plotter():
    plotter = pv.Plotter(off_screen=True, window_size=SIZE)
    configure_plotter(plotter)
    yield plotter
    plotter.close()


def make_scene(plotter, rig: Rig, **fields) -> Scene:
    """A Scene drawing a state that shows ``rig``, with ``fields`` assigned first."""
    state = ViewerState()
    state.set_rig(rig)
    for name, value in fields.items():
        setattr(state, name, value)
    return Scene(plotter, state)


def random_pose(rig: Rig, seed: int = 0, spread: float = 0.7) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-spread, spread, (rig.num_joints, 3))


def reference_normals(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Normalised sum of the adjacent faces' (b - a) x (c - a), in float64."""
    p = np.asarray(points, dtype=np.float64)
    a, b, c = p[faces[:, 0]], p[faces[:, 1]], p[faces[:, 2]]
    cross = np.cross(b - a, c - a)
    sums = np.zeros_like(p)
    for corner in range(3):
        np.add.at(sums, faces[:, corner], cross)
    lengths = np.linalg.norm(sums, axis=1, keepdims=True)
    return np.divide(sums, lengths, out=np.zeros_like(sums), where=lengths > 0)


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate v by the unit quaternion q = (w, x, y, z)."""
    w, u = q[0], np.asarray(q[1:], dtype=np.float64)
    return v + 2.0 * w * np.cross(u, v) + 2.0 * np.cross(u, np.cross(u, v))


def expected_bones(rig: Rig, pose: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """(start, end) world positions of every non-zero-length parent-child pair."""
    world = rig.skeleton.world_transforms(pose)[:, :3, 3]
    pairs = []
    for child, parent in enumerate(rig.skeleton.parents):
        if parent >= 0 and np.linalg.norm(rig.skeleton.offsets[child]) > 0:
            pairs.append((world[parent], world[child]))
    return pairs


def mapped_colors(actor) -> np.ndarray:
    """The per-point RGBA the mesh mapper actually sends to the GPU."""
    return vtk_to_numpy(actor.mapper.MapScalars(1.0)).astype(int)


def snap(plotter) -> np.ndarray:
    """A fresh frame: pyvista's screenshot() alone re-uses the last one."""
    plotter.render()
    return plotter.screenshot().astype(int)


def lut_rgb(table, value: float) -> np.ndarray:
    """The table's colour for ``value``, 0..255."""
    rgb = [0.0, 0.0, 0.0]
    table.GetColor(value, rgb)
    return np.array(rgb) * 255


def to_pixel(plotter, point) -> tuple[int, int]:
    """(row, column) of a world point in plotter.screenshot()'s image (row 0 at the top)."""
    renderer = plotter.renderer
    renderer.SetWorldPoint(*point, 1.0)
    renderer.WorldToDisplay()
    x, y, _ = renderer.GetDisplayPoint()
    height = plotter.window_size[1]
    return round(height - 1 - y), round(x)


# --- geometry follows the pose ----------------------------------------------------


def test_mesh_points_and_normals_follow_the_pose(plotter, rig):
    scene = make_scene(plotter, rig)
    pose = random_pose(rig, seed=3)
    scene.state.set_pose(pose)
    points = np.asarray(scene.mesh.points)
    np.testing.assert_array_equal(points, rig.skin(pose))
    # Independent of the kernel: the joint-by-joint LBS sum.
    from reference import skin_by_joint

    expected = skin_by_joint(
        rig.mesh.vertices, rig.weights, rig.skeleton.offsets, rig.skeleton.parents, pose
    )
    np.testing.assert_allclose(points, expected, atol=2e-5)

    normals = np.asarray(scene.mesh.point_data["Normals"])
    assert scene.mesh.point_data.active_normals_name == "Normals"
    reference = reference_normals(points, rig.mesh.faces)
    lengths = np.linalg.norm(normals, axis=1)
    covered = np.linalg.norm(reference, axis=1) > 0
    np.testing.assert_allclose(lengths[covered], 1.0, atol=1e-5)
    np.testing.assert_allclose(normals, reference, atol=2e-4)


def test_joint_points_are_fk_positions(plotter, rig):
    scene = make_scene(plotter, rig)
    np.testing.assert_allclose(scene.joints.points, rig.skeleton.rest_world_transforms[:, :3, 3])
    pose = random_pose(rig, seed=5)
    scene.state.set_pose(pose)
    np.testing.assert_allclose(
        scene.joints.points, rig.skeleton.world_transforms(pose)[:, :3, 3], atol=1e-12
    )


def test_pose_updates_rewrite_the_same_vtk_arrays(plotter, model1):
    scene = make_scene(plotter, model1)
    plotter.render()
    mesh, actor = scene.mesh, scene.mesh_actor
    actors_before = plotter.renderer.GetActors().GetNumberOfItems()
    points_view = np.asarray(mesh.points)
    normals_view = np.asarray(mesh.point_data["Normals"])
    points_array = mesh.GetPoints().GetData()
    pointer = points_array.GetVoidPointer(0)
    mtime = mesh.GetPoints().GetMTime()

    for seed in range(3):
        pose = random_pose(model1, seed=seed)
        scene.state.set_pose(pose)
        plotter.render()
        assert scene.mesh is mesh and scene.mesh_actor is actor
        assert actor.mapper.GetInput() is mesh
        assert np.shares_memory(points_view, np.asarray(mesh.points))
        assert np.shares_memory(normals_view, np.asarray(mesh.point_data["Normals"]))
        assert mesh.GetPoints().GetData() is points_array
        assert points_array.GetVoidPointer(0) == pointer
        np.testing.assert_array_equal(points_view, model1.skin(pose))
        # VTK must know: otherwise the picture would not change.
        assert mesh.GetPoints().GetMTime() > mtime
        mtime = mesh.GetPoints().GetMTime()
        assert plotter.renderer.GetActors().GetNumberOfItems() == actors_before
        skinned = model1.skin(pose)
        np.testing.assert_allclose(
            actor.GetBounds(),
            np.column_stack([skinned.min(axis=0), skinned.max(axis=0)]).ravel(),
            atol=1e-6,
        )


def test_mesh_is_smooth_shaded(plotter, model1):
    scene = make_scene(plotter, model1)
    assert scene.mesh_actor.prop.interpolation.name.lower() in ("gouraud", "phong", "pbr")
    assert scene.mesh.GetPointData().GetNormals() is not None
    assert scene.mesh.GetPointData().GetNormals().GetName() == "Normals"
    assert scene.mesh.n_cells == len(model1.mesh.faces)
    np.testing.assert_array_equal(scene.mesh.regular_faces, model1.mesh.faces)


# --- skeleton glyphs -----------------------------------------------------------------------


def test_one_glyph_actor_each_for_joints_and_bones(plotter, model1):
    scene = make_scene(plotter, model1)
    for actor, data, source_cells in (
        (scene.joints_actor, scene.joints, None),
        (scene.bones_actor, scene.bones, 6),
    ):
        mapper = actor.GetMapper()
        assert isinstance(mapper, vtkGlyph3DMapper)
        assert mapper.GetInputDataObject(0, 0) is data
        if source_cells is not None:
            assert mapper.GetSourceTableTree() is None
            assert mapper.GetSource(0).GetNumberOfCells() == source_cells  # a box
    assert scene.joints.n_points == model1.num_joints
    sphere = scene.joints_actor.GetMapper().GetSource(0)
    radii = np.linalg.norm(vtk_to_numpy(sphere.GetPoints().GetData()), axis=1)
    np.testing.assert_allclose(radii, radii[0], rtol=1e-6)  # a sphere about its centre
    assert scene.bones_actor.GetMapper().GetOrientationModeAsString() == "Quaternion"
    names = {plotter.renderer.actors[name] for name in ("mesh", "joints", "bones")}
    assert names == {scene.mesh_actor, scene.joints_actor, scene.bones_actor}


def test_joint_radius_is_about_2_5_percent_of_the_skeleton_diagonal(plotter, rig):
    bind = rig.skeleton.world_transforms(np.zeros((rig.num_joints, 3)))[:, :3, 3]
    diagonal = np.linalg.norm(bind.max(axis=0) - bind.min(axis=0))
    radius = joint_radius(rig)
    assert 0.02 * diagonal <= radius <= 0.03 * diagonal
    scene = make_scene(plotter, rig)
    sphere = scene.joints_actor.GetMapper().GetSource(0)
    source_radius = np.linalg.norm(vtk_to_numpy(sphere.GetPoints().GetData()), axis=1).max()
    scales = np.asarray(scene.joints.point_data["scale"])
    others = np.delete(scales, scene.state.selected_joint)
    np.testing.assert_allclose(others * source_radius, radius, rtol=1e-9)


def test_bones_run_from_parent_to_child(plotter, rig):
    scene = make_scene(plotter, rig)
    for seed in (None, 11):
        pose = np.zeros((rig.num_joints, 3)) if seed is None else random_pose(rig, seed)
        scene.state.set_pose(pose)
        expected = expected_bones(rig, pose)
        bones = scene.bones
        assert bones.n_points == len(expected)
        centers = np.asarray(bones.points)
        quats = np.asarray(bones.point_data["orientation"], dtype=np.float64)
        scales = np.asarray(bones.point_data["scale"], dtype=np.float64)
        assert np.all(np.isfinite(quats)) and np.all(np.isfinite(scales))
        np.testing.assert_allclose(np.linalg.norm(quats, axis=1), 1.0, atol=1e-9)
        unmatched = list(range(len(expected)))
        for center, q, (length, width, depth) in zip(centers, quats, scales, strict=True):
            axis = rotate(q, np.array([1.0, 0.0, 0.0]))
            start = center - 0.5 * length * axis
            end = center + 0.5 * length * axis
            match = next(
                (
                    k
                    for k in unmatched
                    if np.allclose(expected[k][0], start, atol=1e-9)
                    and np.allclose(expected[k][1], end, atol=1e-9)
                ),
                None,
            )
            assert match is not None, f"bone at {center} matches no parent->child segment"
            unmatched.remove(match)
            radius = scene.radius
            assert width == depth
            assert 0.35 * radius <= width <= 0.65 * radius
        assert not unmatched


def test_bone_boxes_are_drawn_along_their_segments(plotter, model1):
    """Pixels a third and two thirds along each bone are covered by the box glyphs
    (wrong quaternion order or scale mode would draw the boxes elsewhere)."""
    scene = make_scene(plotter, model1)
    pose = np.zeros((model1.num_joints, 3))
    pose[13] = (0.0, 0.0, -0.8)
    pose[6] = (0.5, 0.0, 0.0)
    scene.state.set_pose(pose)
    scene.state.display_mode = DisplayMode.SKELETON
    scene.view("front")
    scene.joints_actor.visibility = False
    scene.bones_actor.visibility = False
    background = snap(plotter)
    scene.bones_actor.visibility = True
    image = snap(plotter)
    checked = 0
    for start, end in expected_bones(model1, pose):
        (r0, c0), (r1, c1) = to_pixel(plotter, start), to_pixel(plotter, end)
        if np.hypot(r1 - r0, c1 - c0) < 12:
            continue  # seen end-on
        for t in (1 / 3, 2 / 3):
            row, col = to_pixel(plotter, start + t * (end - start))
            window = (slice(row - 1, row + 2), slice(col - 1, col + 2))  # bones are ~2 px wide
            diff = np.abs(image[window] - background[window]).sum(axis=2).max()
            assert diff > 30, f"bone pixel at {t:.2f} of {start}->{end} shows background"
        checked += 1
    assert checked >= 8


def _toy_rig(offsets, parents) -> Rig:
    """A rig with the given skeleton and a one-triangle mesh weighted to every joint (so
    that every bone deforms and is drawn)."""
    skeleton = Skeleton(np.array(offsets, dtype=float), parents)
    corners = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    mesh = Mesh(corners, np.array([[0, 1, 2]]))
    weights = np.full((3, skeleton.num_joints), 1.0 / skeleton.num_joints)
    return Rig(skeleton, mesh, weights, name="toy")


def test_zero_length_bones_are_left_out_and_all_directions_work(plotter):
    offsets = [
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],  # zero length: no bone
        [-1.0, 0.0, 0.0],  # exactly against the box's +x axis
        [1.0, 0.0, 0.0],
        [0.0, 0.0, -2.0],
        [0.0, 0.0, 0.0],  # zero length again, at the end of a chain
        [-1.0, 1e-9, 0.0],  # nearly antiparallel
    ]
    parents = [-1, 0, 1, 2, 3, 4, 0]
    toy = _toy_rig(offsets, parents)
    scene = make_scene(plotter, toy)
    for pose in (np.zeros((7, 3)), random_pose(toy, seed=2, spread=2.0)):
        scene.state.set_pose(pose)
        expected = expected_bones(toy, pose)
        assert scene.bones.n_points == len(expected) == 4
        quats = np.asarray(scene.bones.point_data["orientation"], dtype=np.float64)
        assert np.all(np.isfinite(quats))
        directions = sorted(tuple(np.round(rotate(q, np.array([1.0, 0, 0])), 6)) for q in quats)
        wanted = sorted(tuple(np.round((e - s) / np.linalg.norm(e - s), 6)) for s, e in expected)
        np.testing.assert_allclose(directions, wanted, atol=1e-6)
    plotter.render()  # no NaN reaches VTK


def test_a_rig_whose_only_bone_has_zero_length_draws_no_bones(plotter):
    """A valid 6.837 rig: a root and one child at offset 0 0 0 (nothing to draw as a bone)."""
    toy = _toy_rig([[0.3, 0.2, 0.1], [0.0, 0.0, 0.0]], [-1, 0])
    scene = make_scene(plotter, toy)
    assert scene.bones.n_points == 0
    assert scene.joints.n_points == 2
    assert joint_radius(toy) > 0
    pose = np.array([[0.5, 0.5, 0.5], [0.1, 0.0, 0.0]])
    scene.state.set_pose(pose)
    np.testing.assert_allclose(scene.joints.points, [[0.3, 0.2, 0.1], [0.3, 0.2, 0.1]])
    np.testing.assert_array_equal(scene.mesh.points, toy.skin(pose))
    plotter.render()


# --- selection, display modes ----------------------------------------------------------


def test_selected_joint_is_highlighted(plotter, model1):
    scene = make_scene(plotter, model1)
    bind = model1.skeleton.rest_world_transforms[:, :3, 3]
    x_axis = np.array([1.0, 0.0, 0.0])
    for joint in (13, 5, 16, 7):  # joints with a position of their own
        scene.state.selected_joint = joint
        colors = np.asarray(scene.joints.point_data["color"]).astype(int)
        scales = np.asarray(scene.joints.point_data["scale"])
        others = np.delete(np.arange(model1.num_joints), joint)
        assert np.all(colors[others] == colors[others[0]]), "only one joint is highlighted"
        assert np.abs(colors[joint] - colors[others[0]]).sum() > 60
        assert np.all(scales[joint] > scales[others])
        assert np.all(scales[others] == scales[others[0]])
        # The bones leaving the selected joint share its highlight; the others do not.
        bone_colors = np.asarray(scene.bones.point_data["color"]).astype(int)
        starts = np.array(
            [
                center - 0.5 * scale[0] * rotate(quat, x_axis)
                for center, quat, scale in zip(
                    scene.bones.points,
                    scene.bones.point_data["orientation"],
                    scene.bones.point_data["scale"],
                    strict=True,
                )
            ]
        )
        leaving = np.all(np.isclose(starts, bind[joint], atol=1e-9), axis=1)
        assert np.all(bone_colors[leaving] == colors[joint])
        assert not np.any(np.all(bone_colors[~leaving] == colors[joint], axis=1))
        assert len(np.unique(bone_colors[~leaving], axis=0)) == 1


@pytest.mark.parametrize("mode", list(DisplayMode))
def test_display_mode_visibility(plotter, model1, mode):
    scene = make_scene(plotter, model1)
    scene.state.display_mode = mode
    skeleton = mode in (DisplayMode.SKELETON, DisplayMode.BOTH)
    assert bool(scene.joints_actor.GetVisibility()) is skeleton
    assert bool(scene.bones_actor.GetVisibility()) is skeleton
    assert bool(scene.mesh_actor.GetVisibility()) is (mode is not DisplayMode.SKELETON)
    opacity = scene.mesh_actor.prop.opacity
    if mode is DisplayMode.BOTH:
        assert 0.05 < opacity < 0.8, "Mesh + skeleton draws the skin translucent"
    else:
        assert opacity == 1.0
    maps = (DisplayMode.DIFFERENCE, DisplayMode.AREA_CHANGE)
    colored = mode in (DisplayMode.WEIGHTS, DisplayMode.DOMINANT, *maps)
    assert bool(scene.mesh_actor.mapper.GetScalarVisibility()) is colored
    barred = mode in (DisplayMode.WEIGHTS, *maps)
    assert bool(scene.scalar_bar.GetVisibility()) is barred
    assert bool(scene.legend.GetVisibility()) is barred
    plotter.render()


# --- weights mode ------------------------------------------------------------------------


def test_weights_mode_scalars_are_the_weight_column(plotter, rig):
    scene = make_scene(plotter, rig)
    scene.state.display_mode = DisplayMode.WEIGHTS
    weights = np.asarray(rig.weights)
    for joint in (13, 5, 16):
        scene.state.selected_joint = joint
        plotter.render()
        scalars = scene.mesh.active_scalars
        assert scene.mesh.point_data.active_scalars_name is not None
        np.testing.assert_array_equal(scalars, weights[:, joint])
        mapper = scene.mesh_actor.mapper
        assert mapper.GetArrayName() == scene.mesh.point_data.active_scalars_name
        assert tuple(mapper.GetLookupTable().GetRange()) == (0.0, 1.0)
        assert mapper.GetUseLookupTableScalarRange()
        title = scene.scalar_bar.GetTitle()
        assert rig.skeleton.names[joint] in title
        assert scene.scalar_bar.GetLookupTable() is mapper.GetLookupTable()


def test_weights_mode_follows_the_deformation(plotter, model1):
    scene = make_scene(plotter, model1)
    scene.state.display_mode = DisplayMode.WEIGHTS
    scene.state.selected_joint = 13
    pose = random_pose(model1, seed=8)
    scene.state.set_pose(pose)
    plotter.render()
    np.testing.assert_array_equal(scene.mesh.points, model1.skin(pose))
    np.testing.assert_array_equal(scene.mesh.active_scalars, np.asarray(model1.weights)[:, 13])


def test_weights_colours_default_to_viridis_with_grey_zeros(plotter, model1):
    scene = make_scene(plotter, model1)
    scene.state.display_mode = DisplayMode.WEIGHTS
    scene.state.selected_joint = 13
    plotter.render()  # after a real frame, so a rebuilt lookup table would show
    colors = mapped_colors(scene.mesh_actor)[:, :3]
    weights = np.asarray(model1.weights)[:, 13]
    zero, some = weights == 0, weights > 0
    assert zero.any() and some.any()
    zero_colors = np.unique(colors[zero], axis=0)
    assert len(zero_colors) == 1, "every zero-weight vertex gets the one neutral colour"
    grey = zero_colors[0]
    assert grey.max() - grey.min() < 20, "the zero-weight colour is a neutral grey"
    expected = np.round(matplotlib.colormaps["viridis"](weights[some])[:, :3] * 255)
    np.testing.assert_allclose(colors[some], expected, atol=2)
    assert np.all(np.abs(colors[some] - grey).sum(axis=1) > 0)


@pytest.mark.parametrize("name", COLORMAPS)
def test_colormap_choice_recolours_weights(plotter, model1, name):
    scene = make_scene(plotter, model1)
    scene.state.display_mode = DisplayMode.WEIGHTS
    scene.state.selected_joint = 13
    scene.state.colormap = name
    plotter.render()
    table = scene.mesh_actor.mapper.GetLookupTable()
    for value in (0.25, 0.5, 0.75, 1.0):
        np.testing.assert_allclose(
            lut_rgb(table, value),
            np.round(np.array(matplotlib.colormaps[name](value)[:3]) * 255),
            atol=2,
        )


@pytest.mark.parametrize("name", COLORMAPS)
def test_zero_weight_colour_is_distinct_in_every_colormap(plotter, model1, name):
    """Zero weights must not be mistaken for any non-zero weight, whatever the map."""
    scene = make_scene(plotter, model1)
    scene.state.display_mode = DisplayMode.WEIGHTS
    scene.state.colormap = name
    table = scene.mesh_actor.mapper.GetLookupTable()
    zero = lut_rgb(table, 0.0)
    values = np.linspace(1e-4, 1.0, 2001)
    colors = np.array([lut_rgb(table, v) for v in values])
    distance = np.linalg.norm(colors - zero, axis=1)
    closest = values[np.argmin(distance)]
    assert distance.min() > 25, (
        f"with {name}, weight {closest:.3f} is drawn {colors[np.argmin(distance)]}, "
        f"nearly the zero-weight colour {zero}"
    )


# --- dominant-joint mode ------------------------------------------------------------------


def test_dominant_colours_follow_argmax(plotter, rig):
    scene = make_scene(plotter, rig)
    scene.state.display_mode = DisplayMode.DOMINANT
    scene.state.selected_joint = 13
    plotter.render()
    colors = mapped_colors(scene.mesh_actor)[:, :3]
    dominant = np.argmax(np.asarray(rig.weights), axis=1)
    group_color = {}
    for joint in np.unique(dominant):
        in_group = np.unique(colors[dominant == joint], axis=0)
        assert len(in_group) == 1, f"joint {joint}'s vertices are not one colour"
        group_color[int(joint)] = tuple(in_group[0])
    assert len(set(group_color.values())) == len(group_color), "two joints share a colour"
    table = scene.mesh_actor.mapper.GetLookupTable()
    for joint, color in group_color.items():
        np.testing.assert_allclose(lut_rgb(table, joint), color, atol=0.5)


def test_dominant_selection_changes_only_the_two_regions(plotter, model1):
    scene = make_scene(plotter, model1)
    scene.state.display_mode = DisplayMode.DOMINANT
    dominant = np.argmax(np.asarray(model1.weights), axis=1)
    scene.state.selected_joint = 13
    plotter.render()
    before = mapped_colors(scene.mesh_actor)[:, :3]
    scene.state.selected_joint = 16
    plotter.render()
    after = mapped_colors(scene.mesh_actor)[:, :3]
    changed = np.any(before != after, axis=1)
    np.testing.assert_array_equal(changed, np.isin(dominant, [13, 16]))


def test_dominant_selected_region_stands_out(plotter, model1):
    """Whichever joint is selected, its region is clearly unlike every washed-out region."""
    scene = make_scene(plotter, model1)
    scene.state.display_mode = DisplayMode.DOMINANT
    dominant = np.argmax(np.asarray(model1.weights), axis=1)
    faint = []
    for selected in np.unique(dominant):
        scene.state.selected_joint = int(selected)
        colors = mapped_colors(scene.mesh_actor)[:, :3].astype(float)
        mine = colors[dominant == selected][0]
        others = np.unique(colors[dominant != selected], axis=0)
        distance = np.linalg.norm(others - mine, axis=1)
        if distance.min() <= 40:
            faint.append(
                f"joint {selected}: {mine} is {distance.min():.0f} from {others[distance.argmin()]}"
            )
    assert not faint, "selected regions that do not stand out: " + "; ".join(faint)


# --- camera and removal ------------------------------------------------------------------


@pytest.mark.parametrize(
    ("direction", "toward", "up"),
    [("front", (0, 0, 1), (0, 1, 0)), ("side", (1, 0, 0), (0, 1, 0)), ("top", (0, 1, 0), None)],
)
def test_views_look_along_axes_and_fit_the_model(plotter, model1, direction, toward, up):
    scene = make_scene(plotter, model1)
    scene.view(direction)
    camera = plotter.camera
    look = np.subtract(camera.position, camera.focal_point)
    np.testing.assert_allclose(look / np.linalg.norm(look), toward, atol=1e-9)
    if up is not None:
        np.testing.assert_allclose(camera.up, up, atol=1e-9)
    else:
        assert abs(np.dot(camera.up, toward)) < 1e-9
    # Everything is on screen.
    points = np.vstack([model1.mesh.vertices, scene.joints.points])
    pixels = np.array([to_pixel(plotter, p) for p in points[::97]])
    assert pixels[:, 0].min() >= 0 and pixels[:, 0].max() < SIZE[1]
    assert pixels[:, 1].min() >= 0 and pixels[:, 1].max() < SIZE[0]


def test_reset_view_keeps_the_angle_and_refits(plotter, model1):
    scene = make_scene(plotter, model1)
    scene.view("front")
    plotter.camera.azimuth = 35
    plotter.camera.zoom(6.0)
    look = np.subtract(plotter.camera.position, plotter.camera.focal_point)
    scene.view("reset")
    after = np.subtract(plotter.camera.position, plotter.camera.focal_point)
    np.testing.assert_allclose(after / np.linalg.norm(after), look / np.linalg.norm(look))
    pixels = np.array([to_pixel(plotter, p) for p in model1.mesh.vertices[::97]])
    assert pixels[:, 0].min() >= 0 and pixels[:, 0].max() < SIZE[1]
    assert pixels[:, 1].min() >= 0 and pixels[:, 1].max() < SIZE[0]


def test_z_up_views_are_the_y_up_ones_turned_a_quarter_about_x():
    for direction in VIEWS:
        (to_y, up_y), (to_z, up_z) = view_frame(direction, "y"), view_frame(direction, "z")
        assert (to_y, up_y) == VIEWS[direction]
        np.testing.assert_allclose(to_z, [to_y[0], -to_y[2], to_y[1]])
        np.testing.assert_allclose(up_z, [up_y[0], -up_y[2], up_y[1]])
    assert view_frame("front", "z") == ((0, -1, 0), (0, 0, 1))


def test_a_rig_taller_in_z_is_still_seen_y_up(plotter):
    """No guess from the shape: glTF is y-up by definition, so is a 6.837 rig."""
    rig = carrier_rig(False)  # the skin left standing along +z
    scene = make_scene(plotter, rig)
    assert np.ptp(scene.mesh.points[:, 2]) > 3 * np.ptp(scene.mesh.points[:, 1])
    assert scene.up_axis == "y"
    scene.view("front")
    np.testing.assert_allclose(plotter.camera.up, (0, 1, 0), atol=1e-9)


@pytest.mark.parametrize(("corrected", "up"), [(True, (0, 1, 0)), (False, (0, 0, 1))])
def test_the_front_view_stands_the_model_up(plotter, corrected, up):
    """A glTF-like rig turned y-up by its Z_UP node is seen along -z with +y up; the
    same skin left z-up in the world, with the up axis turned to z by the user, is seen
    along +y with +z up."""
    rig = carrier_rig(corrected)
    scene = make_scene(plotter, rig, up_axis="y" if corrected else "z")
    scene.view("front")
    camera = plotter.camera
    np.testing.assert_allclose(camera.up, up, atol=1e-9)
    look = np.subtract(camera.focal_point, camera.position)
    toward = (0, 0, -1) if corrected else (0, 1, 0)
    np.testing.assert_allclose(look / np.linalg.norm(look), toward, atol=1e-9)
    pixels = np.array([to_pixel(plotter, p) for p in scene.mesh.points])
    rows, columns = np.ptp(pixels[:, 0]), np.ptp(pixels[:, 1])
    assert rows > 0.7 * SIZE[1] and rows > 3 * columns, "the strip stands tall and fitted"
    top = np.argmax(scene.mesh.points[:, 1 if corrected else 2])
    assert pixels[top, 0] == pixels[:, 0].min(), "its top is at the top of the view"


def test_a_bad_up_axis_is_refused(plotter, model1):
    with pytest.raises(ValueError, match="up axis"):
        make_scene(plotter, model1, up_axis="x")


def silhouette(plotter, scene: Scene) -> tuple[int, int]:
    """(height, width) in pixels of what differs from the empty background."""
    scene.state.display_mode = DisplayMode.MESH  # the skin alone
    scene.mesh_actor.visibility = False
    background = snap(plotter)
    scene.mesh_actor.visibility = True
    drawn = np.abs(snap(plotter) - background).sum(axis=2) > 30
    rows, columns = np.flatnonzero(drawn.any(axis=1)), np.flatnonzero(drawn.any(axis=0))
    return int(np.ptp(rows)) + 1, int(np.ptp(columns)) + 1


def test_a_z_long_quadruped_shows_its_profile_from_the_side(tmp_path):
    """y-up, 1.6 long in z and 0.7 tall: the side view is wider than tall, the front
    view taller than wide, and the paws are at the bottom of the picture."""
    rig = load_rig(exporter_fixtures.z_long_quadruped(tmp_path))
    plotter = pv.Plotter(off_screen=True, window_size=(240, 240))
    try:
        configure_plotter(plotter)
        scene = make_scene(plotter, rig)
        scene.view("side")
        height, width = silhouette(plotter, scene)
        assert width > 1.8 * height, f"side view {width}x{height} px"
        paws = [rig.skeleton.names.index(n) for n in ("f_paw_left", "b_paw_right")]
        head = rig.skeleton.names.index("head")
        rows = [to_pixel(plotter, scene.joints.points[j])[0] for j in (*paws, head)]
        assert rows[0] > rows[2] and rows[1] > rows[2], "it stands on its paws, head up"
        scene.view("front")
        height, width = silhouette(plotter, scene)
        assert height > 1.5 * width, f"front view {width}x{height} px"
    finally:
        plotter.close()


def test_scaled_armature_bones_end_at_the_joints(plotter, tmp_path):
    """A Mixamo-via-Blender rig (armature scaled 0.01, turned +90 degrees about x, joints
    in centimetres): each drawn bone box runs between two joints' world positions from
    the plain glTF reading, to 1e-6 of the skeleton's size."""
    path = exporter_fixtures.mixamo_character(tmp_path)
    rig = load_rig(path)
    document, _ = gltf_reference.load(path)
    globals_ = gltf_reference.global_matrices(document)
    index = {node["name"]: k for k, node in enumerate(document["nodes"])}
    expected = np.array([globals_[index[name]][:3, 3] for name in rig.skeleton.names])
    size = np.ptp(expected, axis=0).max()
    scene = make_scene(plotter, rig)
    centres = np.asarray(scene.bones.points, dtype=np.float64)
    quaternions = np.asarray(scene.bones.point_data["orientation"], dtype=np.float64)
    scales = np.asarray(scene.bones.point_data["scale"], dtype=np.float64)
    joints = [
        (p, c) for c, p in enumerate(rig.skeleton.parents) if p >= 0 and rig.skeleton.is_joint[p]
    ]
    assert len(centres) == len(joints) == 40
    for centre, q, (length, width, _) in zip(centres, quaternions, scales, strict=True):
        axis = rotate(q, np.array([1.0, 0.0, 0.0]))
        ends = centre - 0.5 * length * axis, centre + 0.5 * length * axis
        gaps = [
            max(np.linalg.norm(ends[0] - expected[p]), np.linalg.norm(ends[1] - expected[c]))
            for p, c in joints
        ]
        assert min(gaps) < 1e-6 * size, f"a bone at {centre} joins no two joints"
        assert width < 0.05 * size, "as thick as the rig's size makes it"
    plotter.render()


def test_remove_takes_every_actor_off(plotter, model1):
    before = plotter.renderer.GetViewProps().GetNumberOfItems()
    scene = make_scene(plotter, model1)
    assert plotter.renderer.GetViewProps().GetNumberOfItems() > before
    scene.remove()
    assert plotter.renderer.GetViewProps().GetNumberOfItems() == before
    second = make_scene(plotter, model1)
    second.remove()
    assert plotter.renderer.GetViewProps().GetNumberOfItems() == before


# --- skinning methods and the maps ---------------------------------------------------------


def draw(plotter) -> None:
    """A real frame (pyvista's render() skips a plotter's first one)."""
    plotter.ren_win.Render()


def elbow_pose(rig: Rig, degrees: float = -120.0) -> np.ndarray:
    pose = np.zeros((rig.num_joints, 3))
    pose[14, 2] = np.radians(degrees)
    return pose


@pytest.mark.parametrize("method", ["lbs", "dqs", "cor"])
def test_the_skin_is_posed_by_the_scenes_method(plotter, model1, method):
    scene = make_scene(plotter, model1)
    pose = elbow_pose(model1)
    scene.state.set_pose(pose)
    version = scene.version
    scene.state.skinning_method = method
    assert scene.method == method
    np.testing.assert_array_equal(scene.mesh.points, model1.skin(pose, method=method))
    assert scene.version == version + (method != "lbs")
    scene.state.set_pose(elbow_pose(model1, -60.0))
    np.testing.assert_array_equal(
        scene.mesh.points, model1.skin(elbow_pose(model1, -60.0), method=method)
    )


def test_maps_are_brought_up_to_date_when_a_frame_starts(plotter, model1):
    from skeleton_core.deform.distortion import SkinMeasures

    measures = SkinMeasures(model1.rest_points, model1.mesh.faces)
    scene = make_scene(plotter, model1)
    scene.state.display_mode = DisplayMode.AREA_CHANGE
    pose = elbow_pose(model1)
    scene.state.set_pose(pose)
    assert not np.any(scene.mesh.point_data["area_change"]), "nothing before a frame"
    draw(plotter)
    expected = measures.area_change(model1.skin(pose))
    np.testing.assert_array_equal(scene.mesh.point_data["area_change"], expected)
    assert scene.mesh_actor.mapper.GetInterpolateScalarsBeforeMapping()
    scene.state.display_mode = DisplayMode.DIFFERENCE
    scene.state.skinning_method = "dqs"
    draw(plotter)
    expected = 100 * measures.difference(model1.skin(pose, method="dqs"), model1.skin(pose))
    np.testing.assert_array_equal(scene.mesh.point_data["difference"], expected)
    scene.state.reference_method = "dqs"
    draw(plotter)
    assert not np.any(scene.mesh.point_data["difference"]), "a method against itself"
    with pytest.raises(ValueError, match="unknown skinning method"):
        scene.state.reference_method = "nope"
    assert scene.reference_method == "dqs"


def test_the_difference_colour_bar_steps_up_to_the_largest_difference(plotter, model1):
    scene = make_scene(plotter, model1)
    scene.state.display_mode = DisplayMode.DIFFERENCE
    scene.state.skinning_method = "dqs"
    table = scene.mesh_actor.mapper.GetLookupTable()
    for degrees in (-10.0, -130.0):
        scene.state.set_pose(elbow_pose(model1, degrees))
        draw(plotter)
        largest = scene.mesh.point_data["difference"].max()
        top = table.GetRange()[1]
        assert top >= largest
        smaller = [step for step in (0.5, 1, 2, 5, 10, 20, 50, 100) if step < top]
        assert not smaller or smaller[-1] < largest or top == 0.5
    assert table.GetRange()[1] == 2.0, "bent 130 degrees, DQS is 1.4% from LBS"
    np.testing.assert_allclose(lut_rgb(table, 0.0), [255, 255, 204], atol=2)  # pale yellow


def test_area_change_colours_blue_shrinking_red_stretching(plotter, model1):
    scene = make_scene(plotter, model1)
    scene.state.display_mode = DisplayMode.AREA_CHANGE
    scene.state.set_pose(elbow_pose(model1))
    draw(plotter)
    # The maps are interpolated before mapping (a colour texture): colour the values
    # through the table the mapper uses.
    table = scene.mesh_actor.mapper.GetLookupTable()
    change = np.asarray(scene.mesh.point_data["area_change"])
    colors = np.array([lut_rgb(table, value) for value in change])
    shrunk, stretched = change < -0.9, change > 0.6
    assert shrunk.any() and stretched.any()
    assert np.all(colors[shrunk, 2] > colors[shrunk, 0] + 60), "shrinking is blue"
    assert np.all(colors[stretched, 0] > colors[stretched, 2] + 40), "stretching is red"
    same = np.abs(change) < 0.01
    assert np.all(np.abs(colors[same, 0] - colors[same, 2]) < 20), "unchanged is neutral"


def test_remove_stops_the_maps_frame_hook(plotter, model1, monkeypatch):
    scene = make_scene(plotter, model1)
    scene.state.display_mode = DisplayMode.AREA_CHANGE
    calls = []
    monkeypatch.setattr(scene, "update_maps", lambda: calls.append(1))
    draw(plotter)
    assert calls == [1]
    scene.remove()
    draw(plotter)
    assert calls == [1]


# --- the scene keeps no copy of the state: assigning a field is enough ------------------


def test_the_weights_table_follows_the_states_colormap(plotter, model1):
    scene = make_scene(plotter, model1, display_mode=DisplayMode.WEIGHTS)
    table = scene.mesh_actor.mapper.GetLookupTable()
    for name in ("magma", "turbo", "viridis"):
        scene.state.colormap = name
        expected = np.round(np.array(matplotlib.colormaps[name](0.5)[:3]) * 255)
        np.testing.assert_allclose(lut_rgb(table, 0.5), expected, atol=2)


def test_the_actors_follow_the_states_mode_and_selection(plotter, model1):
    scene = make_scene(plotter, model1)
    state = scene.state
    state.display_mode = "weights"
    assert not scene.joints_actor.visibility and scene.mesh_actor.mapper.GetScalarVisibility()
    for joint in (13, 16):
        state.selected_joint = joint
        np.testing.assert_array_equal(scene.mesh.active_scalars, model1.weight_column(joint))
        assert model1.skeleton.names[joint] in scene.scalar_bar.GetTitle()
    state.display_mode = DisplayMode.SKELETON
    assert scene.joints_actor.visibility and not scene.mesh_actor.visibility
    scales = np.asarray(scene.joints.point_data["scale"])
    assert scales[16] == scales.max(), "the selected joint is drawn larger"


def test_the_skin_is_the_states_posed_points_whatever_changes(plotter, model1):
    scene = make_scene(plotter, model1)
    state = scene.state
    state.set_pose(elbow_pose(model1))
    np.testing.assert_array_equal(scene.mesh.points, state.posed_points())
    state.skinning_method = "dqs"
    np.testing.assert_array_equal(scene.mesh.points, state.posed_points())
    sampled = model1.skeleton.pose_from_euler(random_pose(model1, seed=4))
    state.set_base_pose(sampled)
    np.testing.assert_array_equal(scene.mesh.points, state.posed_points())
    np.testing.assert_allclose(
        scene.joints.points, state.shown().world_transforms(model1)[:, :3, 3], atol=1e-12
    )


def test_the_difference_map_follows_the_states_reference_method(plotter, model1):
    scene = make_scene(plotter, model1, display_mode="difference", skinning_method="dqs")
    state = scene.state
    state.set_pose(elbow_pose(model1))
    draw(plotter)
    assert np.any(scene.mesh.point_data["difference"])
    assert "DQS - LBS" in scene.scalar_bar.GetTitle()
    state.reference_method = "dqs"
    assert "DQS - DQS" in scene.scalar_bar.GetTitle()
    draw(plotter)
    assert not np.any(scene.mesh.point_data["difference"]), "a method against itself"
    state.display_mode = DisplayMode.AREA_CHANGE  # the other map, computed at the next frame
    draw(plotter)
    measures = scene.measures
    expected = measures.area_change(state.posed_points())
    np.testing.assert_array_equal(scene.mesh.point_data["area_change"], expected)


@pytest.mark.parametrize("method", ["lbs", "dqs"])
def test_the_difference_map_compares_the_weights_before_and_now(plotter, model1, method):
    from skeleton_core.weights import repair

    scene = make_scene(
        plotter,
        model1,
        display_mode="difference",
        skinning_method=method,
        reference_method=PREVIOUS_WEIGHTS,
    )
    state = scene.state
    pose = elbow_pose(model1)
    pose[5, 0] = 0.6
    state.set_pose(pose)
    draw(plotter)
    assert not np.any(scene.mesh.point_data["difference"]), "no weight change yet"
    assert f"{method.upper()}: now - before" in scene.scalar_bar.GetTitle()
    after = model1.with_weights(repair.limit_total(model1, 1).weights)
    state.set_weights_rig(after, previous=model1)
    draw(plotter)
    # |skin(now) - skin(before)| under the pose, in % of the rest mesh's box diagonal.
    rest = np.asarray(model1.mesh.vertices, dtype=np.float64)
    size = np.linalg.norm(rest.max(axis=0) - rest.min(axis=0))
    now = after.skin(pose, method=method).astype(np.float64)
    before = model1.skin(pose, method=method).astype(np.float64)
    expected = 100.0 * np.sqrt(((now - before) ** 2).sum(axis=1)) / size
    assert expected.max() > 1.0
    difference = scene.mesh.point_data["difference"]
    np.testing.assert_allclose(difference, expected, rtol=1e-5, atol=1e-5)
    state.set_weights_rig(model1, previous=after)  # undone: against the weights undone
    draw(plotter)
    np.testing.assert_allclose(scene.mesh.point_data["difference"], expected, atol=1e-5)


def test_the_views_take_the_states_up_axis(plotter, model1):
    scene = make_scene(plotter, model1)
    scene.state.up_axis = "z"
    scene.view("front")
    np.testing.assert_allclose(plotter.camera.up, (0, 0, 1), atol=1e-9)


def test_other_weights_reach_the_skin_and_the_dominant_colours(plotter, model1):
    scene = make_scene(plotter, model1, display_mode=DisplayMode.DOMINANT)
    state = scene.state
    state.set_pose(elbow_pose(model1))
    weights = np.asarray(model1.weights)[:, ::-1].copy()  # the joints' columns reversed
    other = Rig(model1.skeleton, model1.mesh, weights, name="reversed")
    state.set_weights_rig(other)
    np.testing.assert_array_equal(scene.mesh.point_data["dominant"], other.dominant_joints)
    np.testing.assert_array_equal(scene.mesh.points, state.posed_points())


def test_a_removed_scene_no_longer_follows_the_state(plotter, model1):
    scene = make_scene(plotter, model1)
    state = scene.state
    listeners = {name: len(state.events[name]) for name in state.events}
    scene.remove()
    assert all(len(state.events[name]) < listeners[name] for name in ("pose", "colormap"))
    points = np.array(scene.mesh.points)
    state.set_pose(elbow_pose(model1))
    state.colormap = "magma"
    np.testing.assert_array_equal(scene.mesh.points, points)
