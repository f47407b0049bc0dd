"""The Difference and Area change maps of a scene's skin, and its volume.

``SkinMaps`` owns two point arrays of the scene's mesh, "difference" (in % of the
model's size) and "area_change" (log2 of posed over bind area), and the lookup tables
that colour them. The difference measures from the skin posed by the reference method,
or, for the reference PREVIOUS_WEIGHTS, from the skin posed by the same method with the
weights before the last weight change: |skin(new) − skin(old)| per vertex. ``update``
writes the core's measures (``SkinMeasures``) into those arrays in place, for the skin
on screen; the scene calls it as a frame starts.
"""

from __future__ import annotations

import copy

import matplotlib
import numpy as np
import pyvista as pv

from app.model.state import PREVIOUS_WEIGHTS, DisplayMode, method_label
from skeleton_core import Rig
from skeleton_core.deform.distortion import Closedness, SkinMeasures

# Difference: the colour bar's top, in % of the model's size, is the first of these at
# or above the largest difference shown (steps, so it does not flicker).
DIFFERENCE_STEPS = (0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)
# Sequential from pale yellow (no difference: the shading stays readable, and the skin
# stands out from the dark background) to dark red.
DIFFERENCE_COLORMAP = "YlOrRd"
# Area change: log2(posed / bind area) through a diverging map centred on 0, from -1
# (half the area, blue) to +1 (double, red); beyond that, the ends' colours.
AREA_COLORMAP = "coolwarm"
AREA_RANGE = 1.0
MAP_TABLE_SIZE = 256
# The area bar is labelled with the ratios themselves, not their logarithms.
AREA_ANNOTATIONS = ((-1.0, "0.5x"), (-0.5, "0.71x"), (0.0, "1x"), (0.5, "1.41x"), (1.0, "2x"))
ARRAYS = {DisplayMode.DIFFERENCE: "difference", DisplayMode.AREA_CHANGE: "area_change"}


def fill_difference_table(table: pv.LookupTable, top: float) -> None:
    """Differences 0..``top`` (% of the model's size) through DIFFERENCE_COLORMAP."""
    colors = matplotlib.colormaps[DIFFERENCE_COLORMAP](np.linspace(0.0, 1.0, MAP_TABLE_SIZE))
    table.values = (colors * 255).round().astype(np.uint8)
    table.scalar_range = (0.0, top)


def fill_area_table(table: pv.LookupTable) -> None:
    """log2 area ratios -AREA_RANGE..AREA_RANGE through AREA_COLORMAP, blue shrinking
    and red stretching, annotated with the ratios they stand for."""
    colors = matplotlib.colormaps[AREA_COLORMAP](np.linspace(0.0, 1.0, MAP_TABLE_SIZE))
    table.values = (colors * 255).round().astype(np.uint8)
    table.scalar_range = (-AREA_RANGE, AREA_RANGE)
    table.ResetAnnotations()
    for value, text in AREA_ANNOTATIONS:
        table.SetAnnotation(value, text)


def difference_top(largest: float) -> float:
    """The colour bar's top for a largest difference of ``largest`` %."""
    return next((step for step in DIFFERENCE_STEPS if step >= largest), DIFFERENCE_STEPS[-1])


class SkinMaps:
    """The maps of one rig's skin on ``mesh`` (its PolyData, whose points are on screen).

    ``current`` is False until ``update`` has computed the shown map for the skin as it
    is (the scene clears it when the skin, a method or the mode changes).
    """

    def __init__(self, rig: Rig, mesh: pv.PolyData) -> None:
        self._rest_points, self._faces = rig.rest_points, rig.mesh.faces
        self.mesh = mesh
        self.current = False
        # The rest points with a clip's morph weights, while it drives some (the scene's).
        self.morphed_rest: np.ndarray | None = None
        self.difference_table = pv.LookupTable()
        self.area_table = pv.LookupTable()
        fill_difference_table(self.difference_table, DIFFERENCE_STEPS[0])
        fill_area_table(self.area_table)
        mesh.point_data["difference"] = np.zeros(rig.num_vertices)
        mesh.point_data["area_change"] = np.zeros(rig.num_vertices)
        # Views of the VTK arrays themselves: the measures are written into these.
        self._arrays = {mode: np.asarray(mesh.point_data[name]) for mode, name in ARRAYS.items()}
        self._measures: SkinMeasures | None = None
        self._reference_points: np.ndarray | None = None
        self._volume: tuple[int, float | None] | None = None  # (skin version, ratio)

    @property
    def measures(self) -> SkinMeasures:
        """The rig's surface measures, prepared on first use."""
        if self._measures is None:
            self._measures = SkinMeasures(self._rest_points, self._faces)
        return self._measures

    @property
    def closedness(self) -> Closedness:
        return self.measures.closedness

    def update(
        self,
        mode: DisplayMode,
        rig: Rig,
        points: np.ndarray,
        world: np.ndarray,
        methods: tuple[str, str],
        previous: Rig | None = None,
    ) -> None:
        """Compute ``mode``'s map for the skin at (N, 3) ``points``, posed for (J, 4, 4)
        ``world`` transforms by the first of ``methods`` (the difference measures from
        the second; see ``reference_points`` for ``previous``), into its array; nothing
        if already current."""
        if self.current or not mode.is_map:
            return
        values = self._arrays[mode]
        if mode is DisplayMode.DIFFERENCE:
            reference = self.reference_points(rig, points, world, methods, previous)
            self.measures.difference(points, reference, out=values)
            values *= 100.0
            top = difference_top(float(values.max(initial=0.0)))
            if top != self.difference_table.scalar_range[1]:
                self.difference_table.scalar_range = (0.0, top)
        else:
            self.measures.area_change(points, out=values)
        self.mesh.GetPointData().GetArray(ARRAYS[mode]).Modified()
        self.current = True

    def reference_points(
        self,
        rig: Rig,
        points: np.ndarray,
        world: np.ndarray,
        methods: tuple[str, str],
        previous: Rig | None = None,
    ) -> np.ndarray:
        """(N, 3) float32: the skin posed for ``world`` by the reference method, the
        second of ``methods`` (a copy of ``points``, posed by the first, when the same).
        For PREVIOUS_WEIGHTS, ``previous`` (the rig before the last weight change: the
        same skeleton and mesh) posed by the first method; with none, ``points``."""
        method, reference = methods
        if self._reference_points is None:
            self._reference_points = np.empty_like(points)
        same = reference == method
        if reference == PREVIOUS_WEIGHTS:  # the same method, the weights before
            rig, reference, same = previous, method, previous is None
        if same:
            self._reference_points[:] = points
        else:
            matrices = rig.skinning_matrices(world)
            deformer = rig.deformer(reference)
            if self.morphed_rest is not None:  # the same method from the morphed shape
                deformer = copy.copy(deformer)
                deformer.rest_points = self.morphed_rest
            deformer.deform(matrices, self._reference_points)
        return self._reference_points

    def volume_ratio(self, points: np.ndarray, version: int) -> float | None:
        """The volume at ``points`` over the bind volume (None for an open mesh),
        computed once per ``version`` of the skin."""
        if self._volume is None or self._volume[0] != version:
            self._volume = (version, self.measures.volume_ratio(points))
        return self._volume[1]

    # --- how they are shown ----------------------------------------------------------

    def table(self, mode: DisplayMode) -> pv.LookupTable:
        return self.difference_table if mode is DisplayMode.DIFFERENCE else self.area_table

    def difference_format(self) -> str:
        return "%.2f" if self.difference_table.scalar_range[1] < 1.0 else "%.1f"

    def label(
        self, mode: DisplayMode, method: str, reference: str
    ) -> tuple[str, str, int, bool, str]:
        """(bar title, label format, number of labels, annotated, legend) for ``mode``,
        the skin posed by ``method``, the difference measured from ``reference``."""
        shown = method_label(method)
        if mode is DisplayMode.DIFFERENCE and reference == PREVIOUS_WEIGHTS:
            legend = (
                f"distance from the weights before the last\nchange to the weights now "
                f"({shown}),\nin % of the model's size"
            )
            return f"{shown}: now - before\n% of size", self.difference_format(), 6, False, legend
        if mode is DisplayMode.DIFFERENCE:
            reference = method_label(reference)
            legend = f"distance from {reference} to {shown},\nin % of the model's size"
            return f"{shown} - {reference}\n% of size", self.difference_format(), 6, False, legend
        legend = f"area change under {shown}:\nblue shrinks, red stretches"
        return "area\nred: stretch\nblue: shrink", "%+.1f", 0, True, legend
