"""The weight brush in the window: paint mode's strokes on the posed skin, live, each
one undo step.

In paint mode (``PaintSettings.active``) the viewport gives this tool the left button:
a drag paints the selected joint's weights with ``skeleton_core.weights.paint_stroke``
(Ctrl turns add and subtract round, Shift smooths), a Ctrl+click selects the dominant
joint of the vertex under the cursor (Blender's sample tool). The brush's radius in
screen pixels becomes a world radius where the stroke starts; between drag events on
the skin the stroke lays dabs a quarter radius apart. The stroke measures on the
posed skin as it was at its start (what one sees), and each drag step repaints
the whole stroke from the rig before it (Blender's Accumulate off), showing it at once;
only the rows that changed since the step before are compared, bound and skinned
again, the new weights staying ``EditedWeights`` (the matrix before the stroke, shared,
with the stroke's rows), so a step costs in the stroke's rows, not in the mesh. The
release pushes one ``PaintStrokeCommand``: undo puts back the rig before the stroke,
whose weights and kernels' arrays the stroke never wrote.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from PySide6 import QtCore

from app.document.commands import PaintStrokeCommand
from app.document.document import RigDocument
from app.model.paint import PaintSettings
from app.model.state import DisplayMode, ViewerState
from app.weights.brush_resize import BrushResize
from app.widgets.viewport import CLICK_TOLERANCE_PX, Viewport
from skeleton_core import Rig
from skeleton_core.model.edited_weights import differing_rows, sorted_union
from skeleton_core.weights.paint import PaintResult, paint_stroke

# Between two drag events on the skin the stroke lays dabs this many radii apart at
# most, in a straight line (Blender's Spacing): a quick drag paints a line, not dots.
DAB_SPACING = 0.25
CONTROL = QtCore.Qt.KeyboardModifier.ControlModifier
SHIFT = QtCore.Qt.KeyboardModifier.ShiftModifier


@dataclass
class Stroke:
    """A stroke under way: the rig before it, its mode and world radius, its dabs, the
    posed skin it measures on, the rig showing it now and that rig's changed rows."""

    before: Rig
    joint: int
    mode: str
    radius: float
    points: np.ndarray  # (N, 3) float32, read-only: the skin at the stroke's start
    pressed: tuple[float, float]
    sample: bool  # Ctrl: a click samples the joint, a drag subtracts
    dabs: list[np.ndarray] = field(default_factory=list)
    on_skin: bool = True  # the last event was on the skin
    live: Rig | None = None
    changed: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    result: PaintResult | None = None


class PaintTool(QtCore.QObject):
    """Paint mode's mouse handling (the viewport's ``tool`` while active)."""

    status_message = QtCore.Signal(str)
    stroke_finished = QtCore.Signal(object)  # the stroke's PaintResult

    def __init__(
        self,
        state: ViewerState,
        document: RigDocument,
        viewport: Viewport,
        settings: PaintSettings,
        prepare_rig: Callable[..., object] | None = None,
    ) -> None:
        super().__init__(viewport)
        self.state, self.document, self.viewport = state, document, viewport
        self.settings = settings
        self.prepare_rig = prepare_rig
        self.stroke: Stroke | None = None
        self.resize: BrushResize | None = None  # F / Shift+F under way
        self._hovered: tuple[float, float] | None = None  # the cursor over the viewport
        settings.events.active.connect(self._activated)
        state.events.rig.connect(self._rig_changed)

    # --- the mode -------------------------------------------------------------------

    def _activated(self, active: bool) -> None:
        if self.resize is not None:
            self.resize.finish(False)
        if active and self.state.rig is None:
            self.settings.active = False
            return
        self.viewport.tool = self if active else None
        if active:
            self.state.set_display_mode(DisplayMode.WEIGHTS)
            self.status_message.emit(
                "Paint: drag on the skin to paint the selected joint (Ctrl: the other way, "
                "Shift: smooth, Ctrl+click: pick a joint)"
            )
        else:
            self.viewport.brush_cursor.hide()
            self.viewport.request_render()

    def _rig_changed(self) -> None:
        if self.resize is not None:
            self.resize.finish(False)
        self.stroke = None
        self.settings.locked = ()
        self.settings.active = False

    # --- the viewport's events (display coordinates) ------------------------------------

    def start_resize(self, which: str) -> bool:
        """F ("radius") or Shift+F ("strength") with the cursor over the viewport in
        paint mode: the mouse sets it (``BrushResize``). False otherwise."""
        if not self.settings.active or self.stroke is not None or self._hovered is None:
            return False
        if self.resize is None:
            self.resize = BrushResize(
                self.viewport, self.settings, which, self._hovered, self._resize_done
            )
            self.status_message.emit(
                f"Brush {which}: move the mouse; click or Enter keeps it, Esc puts it back"
            )
        return True

    def _resize_done(self, kept: bool) -> None:
        resize, self.resize = self.resize, None
        name = resize.which
        value = f"{resize.value} px" if name == "radius" else f"{resize.value:.2f}"
        self.status_message.emit(
            f"Brush {name} {value}" if kept else f"Brush {name} back to {value}"
        )
        if self._hovered is not None:
            self.hover(*self._hovered)

    def leave(self) -> None:
        """The cursor left the viewport: no circle."""
        self._hovered = None
        if self.resize is None and self.viewport.brush_cursor.visible:
            self.viewport.brush_cursor.hide()
            self.viewport.request_render()

    def hover(self, x: float, y: float, modifiers=None) -> None:
        self._hovered = (x, y)
        if self.resize is not None:
            self.resize.move(x, y)
            return
        found = self.viewport.surface_at(x, y)
        cursor = self.viewport.brush_cursor
        if found is None:
            if cursor.visible:
                cursor.hide()
                self.viewport.request_render()
            return
        point = found[0]
        radius = self.stroke.radius if self.stroke else self._world_radius(point)
        cursor.place(point, radius)
        self.viewport.request_render()

    def press(self, x: float, y: float, modifiers) -> bool:
        """Start a stroke on the skin (False off it: the trackball turns the view)."""
        found = self.viewport.surface_at(x, y)
        if found is None or self.state.rig is None:
            return False
        points = np.array(self.viewport.mesh.points, dtype=np.float32)
        points.flags.writeable = False
        reverse, smooth = bool(modifiers & CONTROL), bool(modifiers & SHIFT)
        self.stroke = Stroke(
            before=self.state.rig,
            joint=self.state.selected_joint,
            mode=self.settings.stroke_mode(reverse, smooth),
            radius=self._world_radius(found[0]),
            points=points,
            pressed=(x, y),
            sample=reverse,
            live=self.state.rig,
        )
        self.stroke.dabs.append(found[0])
        if not reverse:
            self._apply()
        self.hover(x, y)
        return True

    def drag(self, x: float, y: float, modifiers=None) -> None:
        stroke = self.stroke
        if stroke is None:
            return
        if stroke.sample and stroke.result is None:
            if np.hypot(x - stroke.pressed[0], y - stroke.pressed[1]) <= CLICK_TOLERANCE_PX:
                return  # still a click, perhaps
        found = self.viewport.surface_at(x, y)
        if found is not None:
            if stroke.on_skin:  # dabs at most DAB_SPACING radii apart from the last
                stroke.dabs.extend(_spaced(stroke.dabs[-1], found[0], stroke.radius * DAB_SPACING))
            else:  # back on the skin: no bridge over what lay between
                stroke.dabs.append(found[0])
            self._apply()
        stroke.on_skin = found is not None
        self.hover(x, y)

    def release(self, x: float, y: float, modifiers=None) -> bool:
        stroke, self.stroke = self.stroke, None
        if stroke is None:
            return False
        if stroke.result is None:
            if stroke.sample:
                self._sample(x, y)
            return True
        if len(stroke.result.changed) == 0:
            self.status_message.emit(stroke.result.report)
            return True
        command = PaintStrokeCommand(
            self.state, stroke.before, stroke.live, stroke.result.title, self.prepare_rig
        )
        command.prepared = True  # on screen already
        self.document.undo_stack.push(command)
        self.status_message.emit(stroke.result.report)
        self.stroke_finished.emit(stroke.result)
        return True

    # --- painting --------------------------------------------------------------------

    def _world_radius(self, point: np.ndarray) -> float:
        return max(self.viewport.world_size(point, self.settings.radius_px), 1e-12)

    def _apply(self) -> None:
        """Paint the whole stroke so far from the rig before it, and show it."""
        stroke, settings = self.stroke, self.settings
        rig = stroke.before
        result = paint_stroke(
            rig,
            stroke.joint,
            np.array(stroke.dabs),
            radius=stroke.radius,
            strength=settings.strength,
            mode=stroke.mode,
            falloff=settings.falloff,
            locked=settings.locked,
            mirror="x" if settings.mirror else None,
            points=stroke.points,
        )
        previous, stroke.result = stroke.result, result
        if previous is None:  # the first step: the rows that differ from the rig before
            rows = result.changed
        else:  # the live rig holds the step before's weights
            candidates = sorted_union(stroke.changed, result.changed)
            rows = differing_rows(result.edited, previous.edited, candidates)
        stroke.changed = result.changed
        if not len(rows):
            return
        stroke.live = stroke.live.with_weights(result.edited, changed_rows=rows)
        self.state.set_weights_rig(stroke.live)

    def _sample(self, x: float, y: float) -> None:
        """Ctrl+click: select the dominant joint of the vertex under the cursor."""
        vertex = self.viewport.vertex_at(x, y)
        if vertex is None:
            return
        joint = int(self.state.rig.dominant_joints[vertex])
        self.state.select_joint(joint)
        self.status_message.emit(
            f"Paint joint {joint}: {self.state.rig.skeleton.names[joint]} (vertex {vertex})"
        )


def _spaced(start: np.ndarray, end: np.ndarray, step: float) -> list[np.ndarray]:
    """Points from the (3,) ``start`` (left out) to ``end`` (the last), evenly, at
    most ``step`` apart."""
    count = max(int(np.ceil(np.linalg.norm(end - start) / step)), 1)
    return [start + (end - start) * (k / count) for k in range(1, count + 1)]
