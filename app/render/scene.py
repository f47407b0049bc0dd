"""The picture of a rig on any pyvista plotter: skin mesh, joint spheres, bone boxes.

One Scene serves both the window's QtInteractor and the batch screenshot's
off-screen Plotter, so both draw the same picture. It owns three PolyData
(``mesh``, ``joints``, ``bones``) and one actor for each, and every pose update
writes the core's output straight into their VTK arrays.

A Scene draws one ViewerState, as napari's vispy layers draw their layer: it holds
the state, observes its events and reads it at each one, keeping no copy of what is
shown (mode, selection, methods, colour map, pose). The skin is posed by the state's
skinning method. The difference and area-change maps are computed from the skin on
screen just before a frame is drawn (the render window's StartEvent), and only when
the skin changed since: a burst of pose edits, one render, one computation.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable

import numpy as np
import pyvista as pv

from app.model.state import DisplayMode, ShownPose, ViewerState, same_morph_weights
from app.render.skeleton_actors import (  # noqa: F401  (the scene's look, for callers)
    CARRIER_COLOR,
    JOINT_COLOR,
    SkeletonActors,
    joint_radius,
)
from app.render.skin_colours import SkinColours, fill_weight_table
from app.render.skin_maps import SkinMaps
from skeleton_core import PosedMesh, Rig
from skeleton_core.deform.distortion import Closedness, SkinMeasures

SKIN_COLOR = (0.87, 0.80, 0.74)
BACKGROUND = ("#3b3f46", "#1f2126")  # top, bottom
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


def view_frame(direction: str, up: str = "y") -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(direction to the camera, camera up) of a named view, for a y-up or z-up model."""
    to_camera, camera_up = VIEWS[direction]
    if up == "z":
        to_camera, camera_up = Y_UP_TO_Z_UP @ to_camera, Y_UP_TO_Z_UP @ camera_up
    return tuple(map(float, to_camera)), tuple(map(float, camera_up))


class Scene:
    """Actors for ``state``'s rig on ``plotter``, drawing what the state says.

    The scene observes the state's fields itself (before any other listener, so what
    they read of it is current) and reads the state at each event; ``remove`` takes it
    off the plotter and the state. A scene is for one rig: when the state shows another
    (``events.rig``), its owner replaces it. ``show`` draws another pose than the
    state's (a clip's frame, in batch rendering) until the state's pose next changes.
    ``version`` counts the changes of the skin on screen (a pose that moved it, another
    method, other weights).
    """

    def __init__(self, plotter: pv.BasePlotter, state: ViewerState) -> None:
        self.plotter, self.state = plotter, state
        rig = state.rig
        self.radius = joint_radius(rig)
        self.version = 0
        self._world: np.ndarray | None = None  # the transforms drawn, for the maps
        self._morph_drawn: dict[int, np.ndarray] = {}  # the morph weights skinned from
        self._add_mesh(rig)
        self.skeleton = SkeletonActors(plotter, rig, self.radius)
        self.joints, self.bones = self.skeleton.joints, self.skeleton.bones
        self.joints_actor, self.bones_actor = self.skeleton.joints_actor, self.skeleton.bones_actor
        self.colours = SkinColours(plotter, self.mesh, self.mesh_actor, self.maps)
        self.scalar_bar, self.legend = self.colours.scalar_bar, self.colours.legend
        self._posed = self._posed_mesh()
        self._show_colormap()
        self._show_pose()
        self._apply_display()
        self._start_observer = self._observe_frames()
        self._handlers: dict[str, Callable[[], None]] = {
            "pose": self._show_pose,
            "selected_joint": self._apply_display,
            "display_mode": self._mode_changed,
            "colormap": self._show_colormap,
            "skinning_method": self._method_changed,
            "reference_method": self._methods_changed,
            "previous_rig": self._methods_changed,
            "weights": self._weights_changed,
        }
        for name, handler in self._handlers.items():
            state.events[name].connect(handler, priority=10)

    def _add_mesh(self, rig: Rig) -> None:
        """The skin's PolyData, its maps and its actor (no frame drawn)."""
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
        # render=False throughout: in a shown window each add would draw a frame
        # (5 frames, ~0.5 s, per rig opened); the viewport draws once, when idle.
        self.mesh_actor = self.plotter.add_mesh(
            self.mesh,
            color=SKIN_COLOR,
            specular=0.25,
            specular_power=20,
            name="mesh",
            reset_camera=False,
            render=False,
        )
        self.mesh_actor.prop.interpolation = "gouraud"

    def _observe_frames(self) -> int:
        """Bring the maps up to date at the start of every frame, whoever draws it. The
        observer holds the scene weakly: VTK's hold on it is invisible to Python's
        collector, and a strong one would keep scene and plotter alive in a cycle."""
        scene = weakref.ref(self)

        def frame_starts(*_) -> None:
            if (alive := scene()) is not None:
                alive.update_maps()

        return self.plotter.ren_win.AddObserver("StartEvent", frame_starts)

    # --- what the scene reads of the state ---------------------------------------------

    @property
    def rig(self) -> Rig:
        return self.state.rig

    @property
    def method(self) -> str:
        """The skinning method posing the skin on screen."""
        return self.state.skinning_method

    @property
    def reference_method(self) -> str:
        """The method the difference map measures from."""
        return self.state.reference_method

    @property
    def display_mode(self) -> DisplayMode:
        return self.state.display_mode

    @property
    def up_axis(self) -> str:
        return self.state.up_axis

    # --- updates ---------------------------------------------------------------

    def show(self, shown: ShownPose) -> None:
        """Skin the mesh and place joints and bones for ``shown`` (``state.shown()``, or
        a clip's frame), in place: the skin then holds ``shown.skin(rig, method)``,
        rewritten only where the pose change moved it."""
        self._skin_from(shown)
        world = shown.world_transforms(self.rig)
        self._world = world
        if self._posed.update(world):
            self._skin_changed()
        self.skeleton.place(world)

    def _show_pose(self) -> None:
        self.show(self.state.shown())

    def _skin_from(self, shown: ShownPose) -> None:
        """Skin from the rest points morphed by ``shown``'s morph weights (a full pass
        when they change)."""
        if not self.rig.morph_targets or same_morph_weights(shown.morph_weights, self._morph_drawn):
            return
        self._morph_drawn = dict(shown.morph_weights)
        self.maps.morphed_rest = shown.rest_points(self.rig)
        self._posed.set_rest_points(self.maps.morphed_rest)
        self.maps.current = False

    def _skin_changed(self) -> None:
        self.mesh.GetPoints().Modified()
        self.mesh.GetPointData().GetNormals().Modified()
        self.version += 1
        self.maps.current = False

    def _posed_mesh(self) -> PosedMesh:
        """The posed skin of the state's rig by its method, from the morphed rest points
        if any, at the transforms drawn (if any)."""
        posed = PosedMesh(self.rig, self._points, self._normals, method=self.method)
        if self.maps.morphed_rest is not None:
            posed.set_rest_points(self.maps.morphed_rest)
        if self._world is not None:
            posed.update(self._world)
        return posed

    def _method_changed(self) -> None:
        self._posed = self._posed_mesh()
        self._skin_changed()
        self._apply_display()  # the titles name the method

    def _weights_changed(self) -> None:
        """Other weights (a repair): skin, weights and dominant colours follow; the
        pose, camera and mode stay. Only the rows the repair changed are skinned again."""
        rig = self.rig
        changed = rig.changed_rows(self._posed.rig)  # None: weights of unknown kinship
        self._posed.set_rig(rig, changed)
        self.mesh.point_data["dominant"][:] = rig.dominant_joints
        self._skin_changed()
        self._apply_display()

    def _methods_changed(self) -> None:
        self.maps.current = False
        self._apply_display()

    def _mode_changed(self) -> None:
        self.maps.current = False  # the map shown may be the other one
        self._apply_display()

    def _show_colormap(self) -> None:
        fill_weight_table(self.colours.weights_table, self.state.colormap)

    def _apply_display(self) -> None:
        """Visibility, colouring and highlight for the state's mode and selection."""
        state = self.state
        mode, joint = state.display_mode, state.selected_joint
        self.skeleton.show(mode.shows_skeleton, joint)
        self.mesh_actor.visibility = mode.shows_mesh
        translucent = mode is DisplayMode.BOTH
        self.mesh_actor.prop.opacity = TRANSLUCENT_OPACITY if translucent else 1.0
        # Unsorted translucency speckles where the skin overlaps itself; the back
        # faces are most of that overlap, and culling them is free.
        self.mesh_actor.prop.backface_culling = translucent
        self.colours.show(mode, self.rig, joint, state.skinning_method, state.reference_method)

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
        mode = self.state.display_mode
        previous = self.state.previous_rig
        self.maps.update(mode, self.rig, self._points, self._world, self._methods(), previous)
        if mode is DisplayMode.DIFFERENCE:
            self.scalar_bar.SetLabelFormat(self.maps.difference_format())

    def _methods(self) -> tuple[str, str]:
        return self.state.skinning_method, self.state.reference_method

    def reference_points(self) -> np.ndarray:
        """(N, 3) float32: the skin posed as on screen but by the reference method (or
        with the weights before the last change, for the reference PREVIOUS_WEIGHTS)."""
        return self.maps.reference_points(
            self.rig, self._points, self._world, self._methods(), self.state.previous_rig
        )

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
        the angle ("reset"), and fit the model to the window. The views take the
        state's up axis as up."""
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

    def bounds(self) -> tuple[float, ...]:
        """Bounds of the mesh and skeleton together, padded by a joint radius."""
        points = np.vstack([self._points, self.joints.points])
        low, high = points.min(axis=0) - self.radius, points.max(axis=0) + self.radius
        return (low[0], high[0], low[1], high[1], low[2], high[2])

    def remove(self) -> None:
        """Take this scene's actors off the plotter, and the scene off the state."""
        for name, handler in self._handlers.items():
            self.state.events[name].disconnect(handler, missing_ok=True)
        self.plotter.ren_win.RemoveObserver(self._start_observer)
        for name in ("mesh", "joints", "bones", "legend"):
            self.plotter.remove_actor(name, reset_camera=False, render=False)
        self.plotter.remove_scalar_bar(render=False)
