"""How a scene colours its skin: the mapper's scalars and lookup tables, the colour bar
and the legend, for the weights, the dominant joints and the maps.

One table per colouring, refilled in place: the scalar bar keeps pointing at it.
"""

from __future__ import annotations

import matplotlib
import numpy as np
import pyvista as pv

from app.model.state import DisplayMode
from app.render.skin_maps import ARRAYS, SkinMaps
from skeleton_core import Rig

ZERO_WEIGHT_COLOR = (0.75, 0.75, 0.75)  # neutral, 76+ RGB units from every offered map
TEXT_COLOR = "#d8d8de"
# Weights mode: the first of this many colour-table entries is the zero-weight
# colour, so only weights below 1/WEIGHT_TABLE_SIZE (1.5e-5) show as "none".
WEIGHT_TABLE_SIZE = 65536
WEIGHTS_LEGEND = "weight of the selected joint; grey: none"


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


def _scalar_bar(plotter: pv.BasePlotter, mapper) -> object:
    bar = plotter.add_scalar_bar(
        title="weight",
        mapper=mapper,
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
    bar.SetVerticalTitleSeparation(8)
    bar.GetAnnotationTextProperty().SetColor(pv.Color(TEXT_COLOR).float_rgb)
    bar.GetAnnotationTextProperty().SetFontSize(14)
    return bar


class SkinColours:
    """The colouring of ``mesh`` (drawn by ``actor``) on ``plotter``: ``scalar_bar`` and
    ``legend`` say what the colours mean; ``maps`` are the skin's distortion maps."""

    def __init__(
        self, plotter: pv.BasePlotter, mesh: pv.PolyData, actor: pv.Actor, maps: SkinMaps
    ) -> None:
        self.mesh, self.actor, self.maps = mesh, actor, maps
        self.weights_table = pv.LookupTable()
        self.dominant_table = pv.LookupTable()
        actor.mapper.lookup_table = self.weights_table
        self.scalar_bar = _scalar_bar(plotter, actor.mapper)
        self.legend = plotter.add_text(
            WEIGHTS_LEGEND,
            position="upper_right",
            font_size=10,
            color=TEXT_COLOR,
            name="legend",
            render=False,
        )

    def show(self, mode: DisplayMode, rig: Rig, joint: int, method: str, reference: str) -> None:
        """Colour the skin as ``mode`` says, for the selected ``joint`` and the skinning
        ``method`` and ``reference`` method the map titles name."""
        if mode is DisplayMode.WEIGHTS:
            self.mesh.point_data["weight"][:] = rig.weight_column(joint)
            self._show_scalars("weight", self.weights_table)
            self._label_bar(rig.skeleton.names[joint], "%.1f", 6, annotated=False)
            self.legend.set_text("upper_right", WEIGHTS_LEGEND)
        elif mode is DisplayMode.DOMINANT:
            fill_dominant_table(self.dominant_table, rig.num_joints, joint)
            self._show_scalars("dominant", self.dominant_table)
        elif mode.is_map:
            self._show_scalars(ARRAYS[mode], self.maps.table(mode))
            title, fmt, labels, annotated, legend = self.maps.label(mode, method, reference)
            self._label_bar(title, fmt, labels, annotated)
            self.legend.set_text("upper_right", legend)
        mapper = self.actor.mapper
        if mode.colours_skin:
            mapper.SetScalarModeToUsePointFieldData()
            mapper.SelectColorArray(self.mesh.point_data.active_scalars_name)
            mapper.SetUseLookupTableScalarRange(True)
            # Weights and joints: colour each vertex, then blend; a colour texture would
            # resample the table and lose the zero-weight entry and the categorical
            # edges. The maps are continuous: interpolate, then colour.
            mapper.SetInterpolateScalarsBeforeMapping(mode.is_map)
        mapper.SetScalarVisibility(mode.colours_skin)
        self.scalar_bar.SetVisibility(mode.has_scale)
        self.legend.SetVisibility(mode.has_scale)

    def _show_scalars(self, name: str, table: pv.LookupTable) -> None:
        self.mesh.point_data.active_scalars_name = name
        self.actor.mapper.lookup_table = table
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
