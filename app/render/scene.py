"""The picture of a rig on any pyvista plotter: skin mesh, joint spheres, bone boxes.

One Scene serves both the window's QtInteractor and the batch screenshot's
off-screen Plotter, so both draw the same picture. It owns three PolyData
(``mesh``, ``joints``, ``bones``) and one actor for each, and every pose update
writes the core's output straight into their VTK arrays.

The skin is posed by the skinning method the state names. The difference and
area-change maps are computed from the skin on screen just before a frame is drawn
(the render window's StartEvent), and only when the skin changed since: a burst of
pose edits, one render, one computation.
"""

from __future__ import annotations

import weakref

import matplotlib
import numpy as np
import pyvista as pv
from vtkmodules.vtkRenderingCore import vtkGlyph3DMapper

from app.model.state import COLORMAPS, UP_AXES, DisplayMode, ShownPose, ViewerState
from app.render.skin_maps import MAP_MODES, SkinMaps
from skeleton_core import BoneBoxes, Pose, PosedMesh, Rig
from skeleton_core.deform.distortion import Closedness, SkinMeasures

SKIN_COLOR = (0.87, 0.80, 0.74)
JOINT_COLOR = np.array([205, 214, 232], dtype=np.uint8)
# Non-joint nodes (glTF ancestors that carry the joints): smaller and dim, as the tree
# greys them; no bone is drawn from them.
CARRIER_COLOR = np.array([110, 116, 128], dtype=np.uint8)
CARRIER_SCALE = 0.6
BONE_COLOR = np.array([140, 160, 190], dtype=np.uint8)
HIGHLIGHT_COLOR = np.array([255, 160, 40], dtype=np.uint8)
ZERO_WEIGHT_COLOR = (0.75, 0.75, 0.75)  # neutral, 76+ RGB units from every offered map
BACKGROUND = ("#3b3f46", "#1f2126")  # top, bottom
TEXT_COLOR = "#d8d8de"

JOINT_RADIUS_FRACTION = 0.025  # of the skeleton's bounding-box diagonal
BONE_WIDTH_FRACTION = 0.5  # of the joint radius
HIGHLIGHT_SCALE = 1.35
TRANSLUCENT_OPACITY = 0.35
FIT_MARGIN = 0.92  # the fitted model spans this much of the view's half-width or height
# The views of a y-up model (6.837 rigs, and glTF, whose world is y-up with the front
# facing +z): direction from the model to the camera, and the camera's up. "front"
# looks along -z with +y up.
VIEWS = {
    "front": ((0, 0, 1), (0, 1, 0)),
    "side": ((1, 0, 0), (0, 1, 0)),
    "top": ((0, 1, 0), (0, 0, -1)),
    "iso": ((1, 0.6, 1.4), (0, 1, 0)),
}
# The views of a z-up model (a file that breaks glTF's y-up rule, turned by the user:
# View -> Up axis, --up z): the y-up ones turned by +90 degrees about x, so +y up
# becomes +z up and the front camera sits on -y (Blender's front).
Y_UP_TO_Z_UP = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]])
# Weights mode: the first of this many colour-table entries is the zero-weight
# colour, so only weights below 1/WEIGHT_TABLE_SIZE (1.5e-5) show as "none".
WEIGHT_TABLE_SIZE = 65536


def configure_plotter(
    plotter: pv.BasePlotter, anti_aliasing: str = "fxaa", egl: bool | None = None
) -> None:
    """The look shared by the window and batch images: background and anti-aliasing
    (FXAA on screen; off-screen EGL supports only SSAA).

    ``egl``: whether the plotter draws through EGL, if the caller knows. Left None,
    pyvista finds out for FXAA by making and dropping a render window (~50 ms).
    """
    plotter.set_background(BACKGROUND[1], top=BACKGROUND[0])
    if anti_aliasing == "fxaa" and egl is False:
        # What enable_anti_aliasing("fxaa") does once its EGL check says no.
        plotter.render_window.SetMultiSamples(0)
        for renderer in plotter.renderers:
            renderer.SetUseFXAA(True)
    else:
        plotter.enable_anti_aliasing(anti_aliasing)


def check_up_axis(axis: str) -> str:
    """``axis`` if it is one of UP_AXES, else ValueError naming them."""
    if axis not in UP_AXES:
        raise ValueError(f"up axis must be one of {', '.join(UP_AXES)}, not {axis!r}")
    return axis


def view_frame(direction: str, up: str = "y") -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(direction to the camera, camera up) of a named view, for a y-up or z-up model."""
    to_camera, camera_up = VIEWS[direction]
    if up == "z":
        to_camera, camera_up = Y_UP_TO_Z_UP @ to_camera, Y_UP_TO_Z_UP @ camera_up
    return tuple(map(float, to_camera)), tuple(map(float, camera_up))


def joint_radius(rig: Rig) -> float:
    """About 2.5% of the bind-pose skeleton's bounding-box diagonal (mesh's if degenerate)."""
    joints = rig.skeleton.rest_world_transforms[:, :3, 3]
    diagonal = float(np.linalg.norm(np.ptp(joints, axis=0)))
    if diagonal == 0.0:
        diagonal = float(np.linalg.norm(np.ptp(rig.mesh.vertices, axis=0)))
    return JOINT_RADIUS_FRACTION * (diagonal or 1.0)


def fill_weight_table(table: pv.LookupTable, colormap: str) -> None:
    """Weights 0..1 through ``colormap``, with exactly-zero weights in a neutral grey."""
    colors = matplotlib.colormaps[colormap](np.linspace(0.0, 1.0, WEIGHT_TABLE_SIZE))
    colors[0, :3] = ZERO_WEIGHT_COLOR
    table.values = (colors * 255).round().astype(np.uint8)
    table.scalar_range = (0.0, 1.0)


def joint_palette(num_joints: int) -> np.ndarray:
    """Distinct saturated categorical colours, (J, 3) floats in 0..1, cycled if needed.

    tab10, Set1 and Dark2 without their greys: pale or grey entries would not stand
    out when selected.
    """
    greys = {"tab10": 7, "Set1": 8, "Dark2": 7}
    base = np.vstack(
        [
            np.delete(np.asarray(matplotlib.colormaps[name].colors), grey, axis=0)
            for name, grey in greys.items()
        ]
    )
    return base[np.arange(num_joints) % len(base), :3]


def fill_dominant_table(table: pv.LookupTable, num_joints: int, selected: int) -> None:
    """One colour per joint index; all but ``selected`` are washed out so its region stands out."""
    colors = joint_palette(num_joints)
    shown = 0.25 * colors + 0.75 * np.array([0.78, 0.78, 0.80])
    shown[selected] = colors[selected]
    table.values = np.column_stack([shown * 255, np.full(num_joints, 255)]).round().astype(np.uint8)
    table.scalar_range = (-0.5, num_joints - 0.5)  # scalar j falls in entry j


def _glyph_actor(
    points: pv.PolyData, source: pv.PolyData, orient: bool, scale_components: bool
) -> pv.Actor:
    """One actor drawing ``source`` at every point, scaled, oriented and coloured per point."""
    mapper = vtkGlyph3DMapper()
    mapper.SetInputData(points)
    mapper.SetSourceData(source)
    mapper.SetScaleArray("scale")
    if scale_components:
        mapper.SetScaleModeToScaleByVectorComponents()
    else:
        mapper.SetScaleModeToScaleByMagnitude()
    mapper.SetOrient(orient)
    if orient:
        mapper.SetOrientationArray("orientation")
        mapper.SetOrientationModeToQuaternion()
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectColorArray("color")
    mapper.SetColorModeToDirectScalars()
    mapper.ScalarVisibilityOn()
    actor = pv.Actor(mapper=mapper)
    actor.prop.specular = 0.4
    actor.prop.specular_power = 30
    return actor


class Scene:
    """Actors for one rig on ``plotter``. Call ``show_pose`` after every pose change.

    ``method`` is the skinning method posing the skin; ``version`` counts the changes
    of the skin on screen (a pose that moved it, another method).
    """

    def __init__(
        self, plotter: pv.BasePlotter, rig: Rig, method: str = "lbs", up_axis: str = "y"
    ) -> None:
        self.plotter = plotter
        self.up_axis = check_up_axis(up_axis)
        self.rig = rig
        self.radius = joint_radius(rig)
        self._bones = BoneBoxes(rig.skeleton, rig.weighted_joints)
        self._mode = DisplayMode.BOTH
        self._selected = 0
        self._method = method
        self._colormap = COLORMAPS[0]
        self._world: np.ndarray | None = None
        self._morph_weights: dict[int, np.ndarray] = {}  # a clip's, while it drives some
        self.version = 0
        # One table per colouring, refilled in place: the scalar bar keeps pointing at it.
        self._weights_table = pv.LookupTable()
        self._dominant_table = pv.LookupTable()
        fill_weight_table(self._weights_table, self._colormap)

        self.mesh = pv.PolyData.from_regular_faces(
            rig.mesh.vertices.astype(np.float32), rig.mesh.faces
        )
        self.mesh.point_data["Normals"] = np.zeros((rig.num_vertices, 3), dtype=np.float32)
        self.mesh.point_data.active_normals_name = "Normals"
        self.mesh.point_data["weight"] = np.zeros(rig.num_vertices)
        self.mesh.point_data["dominant"] = rig.dominant_joints.astype(np.int32)
        self.maps = SkinMaps(rig, self.mesh)
        # Views of the VTK arrays themselves: the core writes into these, and only
        # where a pose change moved the skin.
        self._points = np.asarray(self.mesh.points)
        self._normals = np.asarray(self.mesh.point_data["Normals"])
        self._posed = PosedMesh(rig, self._points, self._normals, method=method)

        self.joints = pv.PolyData(rig.skeleton.rest_world_transforms[:, :3, 3].copy())
        self.joints.point_data["scale"] = np.full(rig.num_joints, self.radius)
        self.joints.point_data["color"] = np.tile(JOINT_COLOR, (rig.num_joints, 1))

        count = len(self._bones)
        self.bones = pv.PolyData(np.zeros((count, 3)))
        if count:  # pyvista refuses empty arrays; a rig of zero-length bones has none
            self.bones.point_data["orientation"] = np.tile([1.0, 0.0, 0.0, 0.0], (count, 1))
            width = BONE_WIDTH_FRACTION * self.radius
            self.bones.point_data["scale"] = np.column_stack(
                [self._bones.lengths, np.full(count, width), np.full(count, width)]
            )
            self.bones.point_data["color"] = np.tile(BONE_COLOR, (count, 1))

        # render=False throughout: in a shown window each add would draw a frame
        # (5 frames, ~0.5 s, per rig opened); the viewport draws once, when idle.
        self.mesh_actor = plotter.add_mesh(
            self.mesh,
            color=SKIN_COLOR,
            specular=0.25,
            specular_power=20,
            name="mesh",
            reset_camera=False,
            render=False,
        )
        self.mesh_actor.prop.interpolation = "gouraud"
        sphere = pv.Sphere(radius=1.0, theta_resolution=24, phi_resolution=16)
        self.joints_actor = _glyph_actor(self.joints, sphere, orient=False, scale_components=False)
        self.bones_actor = _glyph_actor(self.bones, pv.Cube(), orient=True, scale_components=True)
        plotter.add_actor(self.joints_actor, name="joints", reset_camera=False, render=False)
        plotter.add_actor(self.bones_actor, name="bones", reset_camera=False, render=False)

        self.mesh_actor.mapper.lookup_table = self._weights_table
        self.scalar_bar = plotter.add_scalar_bar(
            title="weight",
            mapper=self.mesh_actor.mapper,
            n_labels=6,
            fmt="%.1f",
            vertical=True,
            position_x=0.80,
            position_y=0.1,
            height=0.55,
            width=0.07,
            title_font_size=16,
            label_font_size=14,
            unconstrained_font_size=True,
            color=TEXT_COLOR,
            render=False,
        )
        self.scalar_bar.SetVerticalTitleSeparation(8)
        self.scalar_bar.GetAnnotationTextProperty().SetColor(pv.Color(TEXT_COLOR).float_rgb)
        self.scalar_bar.GetAnnotationTextProperty().SetFontSize(14)
        self.legend = plotter.add_text(
            "weight of the selected joint; grey: none",
            position="upper_right",
            font_size=10,
            color=TEXT_COLOR,
            name="legend",
            render=False,
        )
        self.show_pose(np.zeros((rig.num_joints, 3)))
        self._apply_display()
        # The maps are brought up to date at the start of every frame, whoever draws it.
        # The observer holds the scene weakly: VTK's hold on it is invisible to Python's
        # collector, and a strong one would keep scene and plotter alive in a cycle.
        scene = weakref.ref(self)

        def frame_starts(*_) -> None:
            if (alive := scene()) is not None:
                alive.update_maps()

        self._start_observer = plotter.ren_win.AddObserver("StartEvent", frame_starts)

    # --- updates ---------------------------------------------------------------

    def show_pose(
        self, pose: np.ndarray | Pose, morph_weights: dict[int, np.ndarray] | None = None
    ) -> None:
        """Skin the mesh and place joints and bones for a (J, 3) Euler pose or a Pose, all
        in place; the skin only where the pose change moved it. ``morph_weights``: a
        clip's (see ``Rig.skin``); none means the rig's defaults."""
        self._set_morph_weights(morph_weights or {})
        world = self.rig.skeleton.world_transforms(pose)
        self._world = world
        if self._posed.update(world):
            self._skin_changed()

        self.joints.points[:] = world[:, :3, 3]
        centers, orientations, lengths = self._bones.frames(world)
        if len(centers):
            self.bones.points[:] = centers
            self.bones.point_data["orientation"][:] = orientations
            self.bones.point_data["scale"][:, 0] = lengths  # world lengths: scales may pose

    def show(self, shown: ShownPose) -> None:
        """``show_pose`` of a shown pose and its morph weights (``ViewerState.shown()``,
        or a clip's frame): the skin then holds ``shown.skin(rig, method)``."""
        self.show_pose(shown.pose, shown.morph_weights)

    def _skin_changed(self) -> None:
        self.mesh.GetPoints().Modified()
        self.mesh.GetPointData().GetNormals().Modified()
        self.version += 1
        self.maps.current = False

    def show_state(self, state: ViewerState) -> None:
        """Everything the state says: colour map, mode, selection, skinning methods, up
        axis (for the next ``view``) and pose."""
        self.set_colormap(state.colormap)
        self._mode = state.display_mode
        self._selected = state.selected_joint
        self.maps.reference = state.reference_method
        self.maps.current = False
        if state.skinning_method != self._method:
            self._method = state.skinning_method
            self._posed = self._posed_mesh(self.rig, self._method)
        self._apply_display()
        self.up_axis = state.up_axis
        self.show(state.shown())

    def _set_morph_weights(self, weights: dict[int, np.ndarray]) -> None:
        """Skin from the rest points morphed by ``weights`` (a full pass when they change)."""
        if not self.rig.morph_targets:
            return
        shown = self._morph_weights
        if weights.keys() == shown.keys() and all(
            np.array_equal(w, shown[k]) for k, w in weights.items()
        ):
            return
        self._morph_weights = dict(weights)
        self.maps.morphed_rest = self.rig.morphed_rest_points(weights) if weights else None
        self._posed.set_rest_points(self.maps.morphed_rest)
        self.maps.current = False

    def _posed_mesh(self, rig: Rig, method: str) -> PosedMesh:
        """The posed skin of ``rig`` by ``method``, from the morphed rest points if any."""
        posed = PosedMesh(rig, self._points, self._normals, method=method)
        if self.maps.morphed_rest is not None:
            posed.set_rest_points(self.maps.morphed_rest)
        return posed

    @property
    def method(self) -> str:
        """The skinning method posing the skin on screen."""
        return self._method

    def set_weights(self, rig: Rig) -> None:
        """Skin by ``rig`` from now on: the same skeleton and mesh with other weights (a
        repair). The pose, camera and mode stay; skin, weights and dominant colours follow."""
        changed = rig.changed_rows(self.rig)  # None: weights of unknown kinship
        self.rig = rig
        self._posed.set_rig(rig, changed)  # only the changed rows are skinned again
        self.mesh.point_data["dominant"][:] = rig.dominant_joints
        self._skin_changed()
        self._apply_display()

    def set_method(self, method: str) -> None:
        """Pose the skin by ``method`` from now on (and at once, for the pose shown)."""
        if method == self._method:
            return
        posed = self._posed_mesh(self.rig, method)
        self._method, self._posed = method, posed
        if self._world is not None:
            posed.update(self._world)
        self._skin_changed()
        self._apply_display()  # the titles name the method

    @property
    def reference_method(self) -> str:
        """The method the difference map measures from."""
        return self.maps.reference

    def set_reference_method(self, method: str) -> None:
        if method != self.maps.reference:
            self.rig.deformer(method)  # an unknown method fails here, changing nothing
            self.maps.reference = method
            self.maps.current = False
            self._apply_display()

    def set_display_mode(self, mode: DisplayMode) -> None:
        self._mode = DisplayMode(mode)
        self._apply_display()

    def set_selected_joint(self, joint: int) -> None:
        self._selected = joint
        self._apply_display()

    def set_colormap(self, name: str) -> None:
        """The weights' colour map."""
        self._colormap = name
        fill_weight_table(self._weights_table, name)

    @property
    def display_mode(self) -> DisplayMode:
        return self._mode

    def _apply_display(self) -> None:
        """Visibility, colouring and highlight for the current mode and selection."""
        mode, joint = self._mode, self._selected
        self.joints_actor.visibility = mode.shows_skeleton
        self.bones_actor.visibility = mode.shows_skeleton
        self.mesh_actor.visibility = mode.shows_mesh
        translucent = mode is DisplayMode.BOTH
        self.mesh_actor.prop.opacity = TRANSLUCENT_OPACITY if translucent else 1.0
        # Unsorted translucency speckles where the skin overlaps itself; the back
        # faces are most of that overlap, and culling them is free.
        self.mesh_actor.prop.backface_culling = translucent

        carriers = ~self.rig.skeleton.is_joint
        colors = self.joints.point_data["color"]
        colors[:] = JOINT_COLOR
        colors[carriers] = CARRIER_COLOR
        colors[joint] = HIGHLIGHT_COLOR
        scale = self.joints.point_data["scale"]
        scale[:] = self.radius
        scale[carriers] = self.radius * CARRIER_SCALE
        scale[joint] = self.radius * HIGHLIGHT_SCALE
        if len(self._bones):
            bone_colors = self.bones.point_data["color"]
            bone_colors[:] = BONE_COLOR
            bone_colors[self._bones.parents == joint] = HIGHLIGHT_COLOR

        mapper = self.mesh_actor.mapper
        colored = mode in (DisplayMode.WEIGHTS, DisplayMode.DOMINANT, *MAP_MODES)
        bar = self.scalar_bar
        if mode is DisplayMode.WEIGHTS:
            self.mesh.point_data["weight"][:] = self.rig.weight_column(joint)
            self._show_scalars("weight", self._weights_table)
            self._label_bar(self.rig.skeleton.names[joint], "%.1f", 6, annotated=False)
            self.legend.set_text("upper_right", "weight of the selected joint; grey: none")
        elif mode is DisplayMode.DOMINANT:
            fill_dominant_table(self._dominant_table, self.rig.num_joints, joint)
            self._show_scalars("dominant", self._dominant_table)
        elif mode in MAP_MODES:
            self._show_scalars(
                "difference" if mode is DisplayMode.DIFFERENCE else "area_change",
                self.maps.table(mode),
            )
            title, fmt, labels, annotated, legend = self.maps.label(mode, self._method)
            self._label_bar(title, fmt, labels, annotated)
            self.legend.set_text("upper_right", legend)
        if colored:
            mapper.SetScalarModeToUsePointFieldData()
            mapper.SelectColorArray(self.mesh.point_data.active_scalars_name)
            mapper.SetUseLookupTableScalarRange(True)
            # Weights and joints: colour each vertex, then blend; a colour texture would
            # resample the table and lose the zero-weight entry and the categorical
            # edges. The maps are continuous: interpolate, then colour.
            mapper.SetInterpolateScalarsBeforeMapping(mode in MAP_MODES)
        mapper.SetScalarVisibility(colored)
        barred = mode in (DisplayMode.WEIGHTS, *MAP_MODES)
        bar.SetVisibility(barred)
        self.legend.SetVisibility(barred)

    def _show_scalars(self, name: str, table: pv.LookupTable) -> None:
        self.mesh.point_data.active_scalars_name = name
        self.mesh_actor.mapper.lookup_table = table
        self.scalar_bar.SetLookupTable(table)

    def _label_bar(self, title: str, fmt: str, labels: int, annotated: bool = False) -> None:
        bar = self.scalar_bar
        bar.SetTitle(title)
        bar.SetLabelFormat(fmt)
        bar.SetNumberOfLabels(labels)
        bar.SetDrawAnnotations(annotated)
        # Annotations go on the side opposite the labels: put them right of the bar.
        if annotated:
            bar.SetTextPositionToPrecedeScalarBar()
        else:
            bar.SetTextPositionToSucceedScalarBar()

    # --- maps and volume -------------------------------------------------------

    @property
    def measures(self) -> SkinMeasures:
        """The rig's surface measures, prepared on first use."""
        return self.maps.measures

    def update_maps(self) -> None:
        """Bring the shown map's scalars up to date with the skin on screen, if the skin,
        the methods or the mode changed since they were computed."""
        if self._world is None or self.maps.current:
            return
        self.maps.update(self._mode, self.rig, self._points, self._world, self._method)
        if self._mode is DisplayMode.DIFFERENCE:
            self.scalar_bar.SetLabelFormat(self.maps.difference_format())

    def reference_points(self) -> np.ndarray:
        """(N, 3) float32: the skin posed as on screen but by the reference method."""
        return self.maps.reference_points(self.rig, self._points, self._world, self._method)

    @property
    def closedness(self) -> Closedness:
        return self.maps.closedness

    def volume_ratio(self) -> float | None:
        """The skin's volume on screen over its bind volume, None for an open mesh;
        computed once per ``version``."""
        return self.maps.volume_ratio(self._points, self.version)

    # --- camera ----------------------------------------------------------------

    def view(self, direction: str) -> None:
        """Look from the "front", "side", "top" or "iso" (three-quarter) direction, or keep
        the angle ("reset"), and fit the model to the window."""
        renderer = self.plotter.renderer
        # The renderer's own methods: the plotter's would each draw a frame.
        if direction in VIEWS:
            renderer.view_vector(*view_frame(direction, self.up_axis), render=False)
        renderer.reset_camera(render=False, bounds=self.bounds())
        # reset_camera fits the bounding sphere, which leaves a tall figure small:
        # zoom until the box's projected corners reach FIT_MARGIN of the view.
        x0, x1, y0, y1, z0, z1 = self.bounds()
        reach = 0.0
        for corner in np.array(np.meshgrid([x0, x1], [y0, y1], [z0, z1])).reshape(3, -1).T:
            renderer.SetWorldPoint(*corner, 1.0)
            renderer.WorldToView()
            reach = max(reach, *np.abs(renderer.GetViewPoint()[:2]))
        if reach > 0:
            renderer.camera.zoom(FIT_MARGIN / reach)

    def set_up_axis(self, axis: str) -> None:
        """Which world axis the views take as up ("y", glTF's and 6.837's, or "z"); the
        camera moves at the next ``view``."""
        self.up_axis = check_up_axis(axis)

    def bounds(self) -> tuple[float, ...]:
        """Bounds of the mesh and skeleton together, padded by a joint radius."""
        points = np.vstack([self._points, self.joints.points])
        low, high = points.min(axis=0) - self.radius, points.max(axis=0) + self.radius
        return (low[0], high[0], low[1], high[1], low[2], high[2])

    def remove(self) -> None:
        """Take this scene's actors off the plotter."""
        self.plotter.ren_win.RemoveObserver(self._start_observer)
        for name in ("mesh", "joints", "bones", "legend"):
            self.plotter.remove_actor(name, reset_camera=False, render=False)
        self.plotter.remove_scalar_bar(render=False)
