"""The state's highlighted vertices (a weight finding's) drawn over a scene's skin.

One point actor, in a renderer layered above the scene's and sharing its camera, so
the points are drawn on top of the skin (a vertex behind it still shows). Each point
is a small ring, so the skin's colouring stays visible around and inside it. Its
points are a copy of the highlighted vertices of the skin on screen, refreshed at the
start of a frame whenever the skin moved since (posing, playback, another skinning
method, a repair).
"""

from __future__ import annotations

import numpy as np
import pyvista as pv
from vtkmodules.vtkRenderingCore import vtkRenderer

from app.model.state import ViewerState
from app.render.scene import Scene

HIGHLIGHT_RGB = (1.0, 0.17, 0.84)  # magenta: far from viridis' and the joints' hues
RIM_RGB = (0.12, 0.0, 0.12)  # a dark rim: the ring stands out on light colours too
POINT_SIZE_PX = 12.0
# Each point is drawn as a ring: the vertex's own colour shows through the hole. Radii
# squared in the point's square, whose corners are at distance sqrt(2).
RING_SHADER = f"""//VTK::Light::Impl
  vec2 ringCoord = 2.0 * gl_PointCoord - 1.0;
  float ringR2 = dot(ringCoord, ringCoord);
  if (ringR2 > 1.0 || ringR2 < 0.3) {{ discard; }}
  if (ringR2 > 0.68) {{ gl_FragData[0] = vec4({", ".join(map(str, RIM_RGB))}, 1.0); }}
"""
FRAME_MARGIN = 1.6  # the framed box is this much larger than the vertices' box
FRAME_MIN_RADII = 6.0  # and at least this many joint radii across, for context


class VertexHighlight:
    """The state's ``highlighted_vertices`` on ``plotter``, over the skin of ``scene``
    (the scene drawing the state there, set by its owner as it replaces it).

    It keeps no copy of which vertices: it observes the state's field and reads it.
    ``points`` is the PolyData drawn: the same one on every change, written in place
    when the count stays (a new one of the new count otherwise, on the same actor).
    """

    def __init__(self, plotter: pv.BasePlotter, state: ViewerState) -> None:
        self.plotter, self.state = plotter, state
        self.scene: Scene | None = None
        self._synced: tuple[object, int] | None = None  # (scene, version) copied from
        self.points = pv.PolyData()
        self.actor = pv.Actor(mapper=pv.DataSetMapper(self.points))
        prop = self.actor.prop
        prop.color = HIGHLIGHT_RGB
        prop.point_size = POINT_SIZE_PX
        prop.style = "points"
        prop.lighting = False  # flat: the same bright ring on every colouring
        self.actor.mapper.scalar_visibility = False
        self.actor.GetShaderProperty().AddFragmentShaderReplacement(
            "//VTK::Light::Impl", True, RING_SHADER, False
        )
        self.actor.visibility = False

        self.renderer = vtkRenderer()
        render_window = plotter.ren_win
        self.renderer.SetLayer(render_window.GetNumberOfLayers())
        render_window.SetNumberOfLayers(render_window.GetNumberOfLayers() + 1)
        self.renderer.SetActiveCamera(plotter.renderer.GetActiveCamera())
        self.renderer.SetInteractive(False)
        self.renderer.AddActor(self.actor)
        render_window.AddRenderer(self.renderer)
        self._observer = render_window.AddObserver("StartEvent", lambda *_: self.sync())
        state.events.highlighted_vertices.connect(self._vertices_changed)

    @property
    def vertices(self) -> np.ndarray:
        """(K,) int64, read-only: the state's highlighted vertices."""
        return self.state.highlighted_vertices

    def _vertices_changed(self) -> None:
        self._synced = None
        self.actor.visibility = bool(len(self.vertices))

    def sync(self) -> None:
        """Copy the highlighted vertices' positions from the skin on screen, if it moved
        since the last copy (called at the start of every frame)."""
        scene, vertices = self.scene, self.vertices
        if scene is None or not len(vertices):
            return
        if self._synced == (scene, scene.version):
            return
        positions = np.asarray(scene.mesh.points)[vertices]
        if self.points.n_points == len(positions):
            self.points.points[:] = positions
            self.points.GetPoints().Modified()
        else:
            self.points.points = positions
            self.points.verts = np.column_stack(
                [np.ones(len(positions), dtype=np.int64), np.arange(len(positions))]
            ).ravel()
        self._synced = (scene, scene.version)

    def current_points(self) -> np.ndarray:
        """(K, 3) float32: where the highlighted vertices are on screen now."""
        self.sync()
        return np.asarray(self.points.points).reshape(-1, 3)

    def frame(self) -> bool:
        """Fit the camera to the highlighted vertices, keeping its direction (the next
        frame shows it). False when nothing is highlighted."""
        scene = self.scene
        if scene is None or not len(self.vertices):
            return False
        points = self.current_points()
        low, high = points.min(axis=0), points.max(axis=0)
        center = (low + high) / 2
        half = np.maximum((high - low) / 2 * FRAME_MARGIN, FRAME_MIN_RADII * scene.radius)
        bounds = np.column_stack([center - half, center + half]).ravel()
        self.plotter.renderer.reset_camera(render=False, bounds=tuple(bounds))
        return True

    def remove(self) -> None:
        """Take the layer off the render window (before the plotter closes) and off the
        state; once is enough."""
        self.state.events.highlighted_vertices.disconnect(self._vertices_changed)
        render_window = self.plotter.ren_win
        if render_window is not None and self._observer is not None:
            render_window.RemoveObserver(self._observer)
            render_window.RemoveRenderer(self.renderer)
        self._observer = None
