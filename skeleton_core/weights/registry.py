"""The weight repairs in one list: what the Weights menu, the dock's repair panel and
the ``rigscope`` command line each offer, and how each runs.

Each ``Repair`` names its function in ``repair``, its title, and its parameters with
their defaults and bounds. A caller collects the parameters' values (a dialog, spin
boxes, a command-line flag) and calls ``run``; a new repair is one entry here. Importing
this module loads no scipy (the window's start-up does not need it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..model.rig import Rig
    from .repair import RepairResult


@dataclass(frozen=True)
class Parameter:
    """One parameter of a repair.

    name:    its keyword in ``Repair.run`` (and the app's setting of that name).
    label:   what a dialog asks, e.g. "Drop weights below".
    default: the value the app starts from.
    minimum, maximum: the bounds an editor offers (None: a choice of two, ``choices``).
    choices: for a bool, the two captions of True and False ("all joints", ...).
    metavar: its value's name on the command line ("EPS"), for the one a flag sets.
    """

    name: str
    label: str
    default: float | int | bool
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, str] | None = None
    metavar: str = ""

    @property
    def kind(self) -> type:
        return type(self.default)


@dataclass(frozen=True)
class Repair:
    """One repair: ``name`` (its function in ``repair``), ``title`` (button, dialog),
    ``menu_text`` (with its mnemonic), ``summary`` (a few words beside its button),
    ``flag`` and ``help`` (the command line, which sets the first parameter only)."""

    name: str
    title: str
    menu_text: str
    summary: str
    flag: str
    help: str
    parameters: tuple[Parameter, ...]
    apply: Callable[..., RepairResult]

    def run(
        self,
        rig: Rig,
        weights=None,
        *,
        vertices: np.ndarray | None = None,
        selected_joint: int | None = None,
        **values,
    ) -> RepairResult:
        """The repair of ``weights`` (default: the rig's) over ``vertices`` (default:
        all), with ``values`` for its parameters (the defaults for those not given).
        ``selected_joint``: the joint a repair of "the selected joint" works on."""
        unknown = set(values) - {parameter.name for parameter in self.parameters}
        if unknown:
            raise TypeError(f"{self.name} has no parameter {sorted(unknown)[0]!r}")
        given = {p.name: values.get(p.name, p.default) for p in self.parameters}
        weights = rig if weights is None else weights
        return self.apply(weights, rig, vertices, selected_joint, **given)


def _repair():
    """``repair``, imported when a repair runs: it brings scipy, which a menu does not need."""
    from . import repair

    return repair


# Each runs one function of ``repair``: (weights, rig, vertices, selected joint, parameters).


def _normalize(weights, rig, vertices, joint) -> RepairResult:
    return _repair().normalize(weights, vertices=vertices)


def _clean(weights, rig, vertices, joint, epsilon: float) -> RepairResult:
    return _repair().clean(weights, epsilon, vertices=vertices)


def _limit_total(weights, rig, vertices, joint, max_influences: int) -> RepairResult:
    return _repair().limit_total(weights, max_influences, vertices=vertices)


def _smooth(weights, rig, vertices, joint, iterations: int, all_joints: bool) -> RepairResult:
    joint = None if all_joints else joint
    return _repair().smooth(weights, rig, iterations, joint=joint, vertices=vertices)


REPAIRS: tuple[Repair, ...] = (
    Repair(
        "normalize",
        "Normalize",
        "&Normalize",
        "rows sum to 1",
        "--normalize",
        "scale each vertex's weights to sum to 1",
        (),
        _normalize,
    ),
    Repair(
        "clean",
        "Clean",
        "&Clean",
        "drop below ε",
        "--clean",
        "drop weights below EPS of their vertex's total (a vertex keeps its largest), "
        "then normalise",
        (Parameter("epsilon", "Drop weights below", 1e-3, 0.0, 1.0, metavar="EPS"),),
        _clean,
    ),
    Repair(
        "limit_total",
        "Limit Total",
        "&Limit Total",
        "keep K largest",
        "--limit",
        "keep each vertex's K largest weights, then normalise",
        (Parameter("max_influences", "Influences kept per vertex", 4, 1, 64, metavar="K"),),
        _limit_total,
    ),
    Repair(
        "smooth",
        "Smooth",
        "S&mooth",
        "",
        "--smooth",
        "N iterations of uniform Laplacian smoothing over the mesh's edges, then normalise",
        (
            Parameter("iterations", "Iterations", 3, 1, 1000, metavar="N"),
            Parameter(
                "all_joints",
                "Every joint (else the selected one)",
                True,
                choices=("all joints", "the selected joint"),
            ),
        ),
        _smooth,
    ),
)


def repair_named(name: str) -> Repair:
    """The entry of REPAIRS called ``name``; ValueError names the known ones."""
    for entry in REPAIRS:
        if entry.name == name:
            return entry
    known = ", ".join(entry.name for entry in REPAIRS)
    raise ValueError(f"unknown repair {name!r}; known: {known}")
