"""The 3D view: a pyvistaqt QtInteractor showing the state's rig through a Scene, and
its highlighted vertices through a VertexHighlight.

The scene and the highlight observe the ViewerState themselves; the viewport builds a
scene for each rig, draws after each change, and never touches the other widgets.
Geometry follows each pose change at once (in place, cheap); renders are
coalesced on a zero-delay timer, so a burst of edits draws once.
"""

from __future__ import annotations

import numpy as np
import pyvista as pv
from psygnal import EmissionInfo
from PySide6 import QtCore, QtGui, QtWidgets
from pyvistaqt import QtInteractor
from vtkmodules.vtkRenderingCore import vtkCellPicker

from app.model.state import DisplayMode, ViewerState, method_label
from app.render.brush_cursor import BrushCursor
from app.render.highlight import VertexHighlight
from app.render.scene import Scene, configure_plotter

CLICK_TOLERANCE_PX = 4  # a press and release this close together is a click, not a drag
MIN_PICK_RADIUS_PX = 6


class Viewport(QtWidgets.QWidget):
    """The render widget. ``plotter`` is the QtInteractor; ``mesh``, ``joints`` and
    ``bones`` are the PolyData on screen (None before a rig is loaded)."""

    status_message = QtCore.Signal(str)
    frame_drawn = QtCore.Signal()  # after every frame the render window draws

    def __init__(self, state: ViewerState, parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        self.state = state
        self.scene: Scene | None = None
        self.renders = 0  # frames actually drawn, for tests and the benchmark

        self.plotter = QtInteractor(self, auto_update=False)
        # The widget draws in Qt's GL context: EGL on Wayland, else GLX (pyvista's rule).
        egl = QtGui.QGuiApplication.platformName().startswith("wayland")
        configure_plotter(self.plotter, egl=egl)
        self.plotter.enable_trackball_style()
        # The filter keeps keys for Qt's actions (VTK's own bindings, 'q' quits, 'w'
        # wireframes, would fight them) and spots clicks for picking.
        self.plotter.installEventFilter(self)
        self.plotter.ren_win.AddObserver("EndEvent", self._count_render)
        self._press_position: QtCore.QPointF | None = None
        # A tool (the weight brush) taking the left button's drags instead of the
        # trackball: press / drag / release / hover(x, y, modifiers) in VTK display
        # coordinates, and leave(); None: the trackball has them.
        self.tool = None
        self.plotter.setMouseTracking(True)

        self._picker = vtkCellPicker()
        self._picker.SetTolerance(0.0005)
        self._picker.PickFromListOn()

        self._render_timer = QtCore.QTimer(self)
        self._render_timer.setSingleShot(True)
        self._render_timer.setInterval(0)
        self._render_timer.timeout.connect(self.render_now)

        layout = QtWidgets.QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.plotter)

        # The highlighted vertices drawn over the skin, in a layer of this plotter.
        self.highlight = VertexHighlight(self.plotter, state)
        self.brush_cursor = BrushCursor(self.plotter)
        # The scene observes the state itself; the viewport replaces it for another
        # rig, turns the camera for another up axis, and draws after any change.
        state.events.rig.connect(self._show_rig, priority=10)
        state.events.up_axis.connect(self._up_axis_changed)
        state.events.connect(self._state_changed)

    # --- what tests and the window read --------------------------------------

    @property
    def mesh(self) -> pv.PolyData | None:
        return self.scene.mesh if self.scene else None

    @property
    def joints(self) -> pv.PolyData | None:
        return self.scene.joints if self.scene else None

    @property
    def bones(self) -> pv.PolyData | None:
        return self.scene.bones if self.scene else None

    # --- state observers -----------------------------------------------------

    def _show_rig(self) -> None:
        if self.scene is not None:
            self.scene.remove()
        self.scene = Scene(self.plotter, self.state)
        self.highlight.scene = self.scene
        self.scene.view("front")
        self.request_render()

    def _up_axis_changed(self) -> None:
        if self.scene is not None:
            self.scene.view("front")  # the old angle means nothing under the new up

    def _state_changed(self, _: EmissionInfo) -> None:
        if self.scene is not None:
            self.request_render()

    # --- rendering and camera --------------------------------------------------

    def request_render(self) -> None:
        """Draw once the event loop is idle; repeated requests before then draw once."""
        self._render_timer.start()

    def render_now(self) -> None:
        self._render_timer.stop()
        self.plotter.render()

    def _count_render(self, *_) -> None:
        self.renders += 1
        self.frame_drawn.emit()

    def view(self, direction: str) -> None:
        """ "front", "side", "top", or "reset" (fit the model, keep the angle)."""
        if self.scene is not None:
            self.scene.view(direction)
            self.request_render()

    def frame_highlighted(self) -> bool:
        """Fit the camera to the highlighted vertices; False when there are none."""
        framed = self.highlight.frame()
        if framed:
            self.request_render()
        return framed

    def eventFilter(self, watched: QtCore.QObject, event: QtCore.QEvent) -> bool:
        """Swallow keys (Qt's actions own them); spot clicks among the mouse events,
        which still go on to VTK's trackball."""
        if watched is not self.plotter:
            return super().eventFilter(watched, event)
        kind = event.type()
        if kind in (QtCore.QEvent.Type.KeyPress, QtCore.QEvent.Type.KeyRelease):
            return True
        left = QtCore.Qt.MouseButton.LeftButton
        if self.tool is not None and self._to_tool(kind, event):
            return True
        if kind == QtCore.QEvent.Type.MouseButtonPress and event.button() == left:
            self._press_position = event.position()
        elif kind == QtCore.QEvent.Type.MouseButtonRelease and event.button() == left:
            start, self._press_position = self._press_position, None
            moved = event.position() - start if start is not None else None
            if moved is not None and moved.manhattanLength() <= CLICK_TOLERANCE_PX:
                # VTK flips y as height - y - 1, in device pixels (QVTKRenderWindowInteractor).
                ratio = self.plotter.devicePixelRatioF()
                self.pick(
                    event.position().x() * ratio,
                    self.plotter.height() * ratio - event.position().y() * ratio - 1,
                )
        return False

    def _to_tool(self, kind: QtCore.QEvent.Type, event) -> bool:
        """Give the tool the left button's press, drags and release (True: taken from
        the trackball), every hover and the cursor leaving."""
        types = QtCore.QEvent.Type
        if kind == types.Leave:
            self.tool.leave()
            return False
        if kind not in (types.MouseButtonPress, types.MouseMove, types.MouseButtonRelease):
            return False
        x, y = self.display_position(event.position())
        modifiers = event.modifiers()
        left = QtCore.Qt.MouseButton.LeftButton
        if kind == types.MouseMove:
            if event.buttons() & left:
                self.tool.drag(x, y, modifiers)
                return True
            self.tool.hover(x, y, modifiers)
            return False
        if event.button() != left:
            return False
        if kind == types.MouseButtonPress:
            return self.tool.press(x, y, modifiers)
        return self.tool.release(x, y, modifiers)

    def display_position(self, position: QtCore.QPointF) -> tuple[float, float]:
        """A widget position as VTK display coordinates (device pixels, y up)."""
        ratio = self.plotter.devicePixelRatioF()
        return position.x() * ratio, self.plotter.height() * ratio - position.y() * ratio - 1

    def widget_position(self, x: float, y: float) -> QtCore.QPointF:
        """VTK display coordinates as a widget position (``display_position`` undone)."""
        ratio = self.plotter.devicePixelRatioF()
        return QtCore.QPointF(x / ratio, (self.plotter.height() * ratio - y - 1) / ratio)

    # --- picking ---------------------------------------------------------------

    def pick(self, x: int, y: int) -> None:
        """A click at display position (x, y), origin bottom-left as in VTK: select the
        joint sphere there, or else report the mesh vertex there in the status bar."""
        if self.scene is None:
            return
        joint = self.joint_at(x, y)
        if joint is not None:
            self.state.select_joint(joint)
            self.status_message.emit(f"joint {joint}: {self.state.rig.skeleton.names[joint]}")
            return
        vertex = self.vertex_at(x, y)
        if vertex is not None:
            self.status_message.emit(self.describe_vertex(vertex))

    def joint_at(self, x: float, y: float) -> int | None:
        """The visible joint sphere under display position (x, y), nearest the camera."""
        if self.scene is None or not self.state.display_mode.shows_skeleton:
            return None
        renderer = self.plotter.renderer
        up = np.array(renderer.camera.up)
        hits = []
        for joint, (center, radius) in enumerate(
            zip(self.scene.joints.points, self.scene.joints.point_data["scale"], strict=True)
        ):
            cx, cy, depth = self._to_display(renderer, center)
            ex, ey, _ = self._to_display(renderer, center + radius * up)
            reach = max(np.hypot(ex - cx, ey - cy), MIN_PICK_RADIUS_PX)
            if np.hypot(x - cx, y - cy) <= reach:
                hits.append((depth, joint))
        return min(hits)[1] if hits else None

    def joint_display_position(self, joint: int) -> tuple[float, float]:
        """Where joint ``joint``'s centre appears, in VTK display coordinates."""
        x, y, _ = self._to_display(self.plotter.renderer, self.scene.joints.points[joint])
        return x, y

    @staticmethod
    def _to_display(renderer, point) -> tuple[float, float, float]:
        renderer.SetWorldPoint(*point, 1.0)
        renderer.WorldToDisplay()
        return renderer.GetDisplayPoint()

    def surface_at(self, x: float, y: float) -> tuple[np.ndarray, int] | None:
        """The (3,) point of the skin on screen under display position (x, y) and the
        nearest corner of its triangle; None off the skin."""
        scene = self.scene
        if scene is None or not self.state.display_mode.shows_mesh:
            return None
        self._picker.InitializePickList()
        self._picker.AddPickList(scene.mesh_actor)
        if not self._picker.Pick(x, y, 0, self.plotter.renderer):
            return None
        cell = self._picker.GetCellId()
        if cell < 0:
            return None
        hit = np.array(self._picker.GetPickPosition())
        corners = scene.rig.mesh.faces[cell]
        distances = np.linalg.norm(scene.mesh.points[corners] - hit, axis=1)
        return hit, int(corners[np.argmin(distances)])

    def world_size(self, point: np.ndarray, pixels: float) -> float:
        """How long ``pixels`` on screen are at the depth of the (3,) world ``point``."""
        renderer = self.plotter.renderer
        x, y, depth = self._to_display(renderer, point)
        renderer.SetDisplayPoint(x + pixels, y, depth)
        renderer.DisplayToWorld()
        world = np.array(renderer.GetWorldPoint()[:3]) / (renderer.GetWorldPoint()[3] or 1.0)
        return float(np.linalg.norm(world - np.asarray(point)))

    def vertex_at(self, x: float, y: float) -> int | None:
        """The mesh vertex nearest the surface point under (x, y), if the mesh is there."""
        found = self.surface_at(x, y)
        return None if found is None else found[1]

    def describe_vertex(self, vertex: int) -> str:
        """The vertex's largest weights, and in a map mode its value there."""
        rig = self.state.rig
        weights = ", ".join(
            f"{rig.skeleton.names[j]} {w:.3f}" for j, w in rig.top_weights(vertex, count=4)
        )
        text = f"vertex {vertex}: {weights or 'no weights'}"
        scene, mode = self.scene, self.state.display_mode
        if scene is not None and mode is DisplayMode.DIFFERENCE:
            scene.update_maps()
            value = scene.mesh.point_data["difference"][vertex]
            reference = method_label(self.state.reference_method)
            text += f"; {value:.2f}% of the model's size from {reference}"
        elif scene is not None and mode is DisplayMode.AREA_CHANGE:
            scene.update_maps()
            value = scene.mesh.point_data["area_change"][vertex]
            text += f"; area {2.0**value:.2f}x bind (log2 {value:+.2f})"
        return text

    def close_plotter(self) -> None:
        """Release the render window; the widget is unusable afterwards."""
        self._render_timer.stop()
        self.tool = None
        self.brush_cursor.remove()
        self.highlight.remove()
        if self.scene is not None:
            self.scene.remove()
        self.plotter.close()
