"""Weight repairs as undo steps, and the weights as a part of the rig's document.

Each repair (Normalize, Clean, Limit Total, Smooth) runs the core's function on the
rig on screen, over every vertex or over the highlighted ones only, and pushes a
``SetWeightsCommand``: the rig on screen becomes ``rig.with_weights(new)``, keeping
the pose, the selection, the camera, the clips and the history. Undo puts back the
exact rig before. Save Weights As writes a 6.837 ``.attach``; unsaved weight edits
join the unsaved-changes prompt and crash recovery (a ``weights.npz``).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from PySide6 import QtCore, QtWidgets

from app.document.commands import WEIGHTS_PART, SetWeightsCommand
from app.document.document import RigDocument
from app.document.parts import DocumentPart
from app.document.weight_recovery import (
    WEIGHTS_SUFFIX,
    BadRecoveryFile,
    read_weights,
    write_weights,
)
from app.model.paint import PaintSettings
from app.model.state import ViewerState
from app.weights.automatic import AutomaticWeights
from app.widgets.parameters_dialog import ask_parameters
from skeleton_core import Rig
from skeleton_core.io.attach_format import write_attach
from skeleton_core.weights import REPAIRS, repair_named

if TYPE_CHECKING:
    from skeleton_core.weights.repair import RepairResult

# Each repair parameter's starting value, as the registry gives it.
_DEFAULTS = {parameter.name: parameter.default for r in REPAIRS for parameter in r.parameters}

ATTACH_FILTER = "6.837 weights (*.attach);;All files (*)"


@dataclass
class RepairSettings:
    """The repairs' parameters, shared by the Weights menu's dialogs and the dock.

    epsilon: Clean drops weights below it. max_influences: Limit Total keeps this
    many per vertex. iterations: Smooth's passes, over every joint or only the
    selected one (``all_joints``). only_highlighted: repair the highlighted vertices
    only (when some are), not every vertex.
    """

    epsilon: float = _DEFAULTS["epsilon"]
    max_influences: int = _DEFAULTS["max_influences"]
    iterations: int = _DEFAULTS["iterations"]
    all_joints: bool = _DEFAULTS["all_joints"]
    only_highlighted: bool = False
    listeners: list[Callable[[], None]] = field(default_factory=list, repr=False)

    def changed(self) -> None:
        for listener in self.listeners:
            listener()


@dataclass(frozen=True)
class Repaired:
    """What the last repair did: the rig before and after, and its one-line report."""

    before: Rig
    after: Rig
    report: str
    changed_vertices: np.ndarray


def _given(**values) -> dict:
    """The keyword arguments that were given (not None)."""
    return {name: value for name, value in values.items() if value is not None}


def _kind(repair, name: str) -> type:
    """The type of ``repair``'s parameter ``name`` (a dialog's answers become it)."""
    return next(p.kind for p in repair.parameters if p.name == name)


class WeightEditing(QtCore.QObject):
    """The Weights menu: each repair one undo step on the document's stack, and Save
    Weights As. ``repaired`` carries a ``Repaired`` after each repair that changed
    something; ``status_message`` its report. With no rig shown they do nothing."""

    status_message = QtCore.Signal(str)
    repaired = QtCore.Signal(object)

    def __init__(
        self,
        state: ViewerState,
        document: RigDocument,
        window: QtWidgets.QWidget,
        prepare_rig: Callable[..., bool] | None = None,
    ) -> None:
        super().__init__(window)
        # Binds the skinning methods in use to a rig before it is shown (the centres of
        # rotation take seconds: off the GUI thread, behind a dialog); False if that was
        # cancelled or failed. ``fallback``: whether a method that was not bound falls
        # back to LBS.
        self.prepare_rig = prepare_rig
        self.state = state
        self.document = document
        self.undo_stack = document.undo_stack
        self.window = window
        self.settings = RepairSettings()
        self.paint = PaintSettings()  # the weight brush's (app.weights.paint_tool)
        self.weights_path: Path | None = None
        self.last: Repaired | None = None
        self._recovery_written: dict = {}  # recovery file -> the weights it holds
        # The parameter dialogs of the menu's "…" entries; tests replace it.
        self.ask: Callable[..., dict | None] = ask_parameters
        self.automatic = AutomaticWeights(self)  # Weights → Automatic Weights
        state.events.rig.connect(self._forget)
        document.add_part(
            DocumentPart(
                WEIGHTS_PART, WEIGHTS_SUFFIX, self.save_weights, self._snapshot, self._restore
            )
        )

    def _forget(self) -> None:
        self.weights_path, self.last = None, None

    # --- which vertices ----------------------------------------------------------

    def target_vertices(self) -> np.ndarray | None:
        """The vertices a repair works on: the highlighted ones when "only the
        highlighted vertices" is on and some are, else None (every vertex)."""
        highlighted = self.state.highlighted_vertices
        if self.settings.only_highlighted and len(highlighted):
            return highlighted
        return None

    def target_description(self) -> str:
        vertices = self.target_vertices()
        if vertices is None:
            return "all vertices"
        return f"{len(vertices):,} highlighted vertices"

    # --- the repairs ---------------------------------------------------------------

    def run_repair(self, name: str, **values) -> Repaired | None:
        """Run the repair ``name`` of ``skeleton_core.weights.REPAIRS``: ``values`` given
        become the settings, the settings give the rest."""
        repair = repair_named(name)
        if values:
            self._set(**{key: _kind(repair, key)(value) for key, value in values.items()})
        given = {p.name: getattr(self.settings, p.name) for p in repair.parameters}
        joint = self.state.selected_joint
        return self._run(
            lambda rig, vertices: repair.run(rig, vertices=vertices, selected_joint=joint, **given)
        )

    def choose(self, name: str) -> None:
        """Ask for the repair's parameters (starting from the settings), then run it."""
        repair = repair_named(name)
        fields = [(p.name, p.label, getattr(self.settings, p.name)) for p in repair.parameters]
        values = self._ask(repair.title, fields)
        if values is not None:
            self.run_repair(name, **values)

    def normalize(self) -> Repaired | None:
        """Rows sum to 1."""
        return self.run_repair("normalize")

    def clean(self, epsilon: float | None = None) -> Repaired | None:
        """Drop weights below ``epsilon`` (default: the settings'), then normalise."""
        return self.run_repair("clean", **_given(epsilon=epsilon))

    def limit_total(self, max_influences: int | None = None) -> Repaired | None:
        """Keep the K largest weights per vertex, then normalise."""
        return self.run_repair("limit_total", **_given(max_influences=max_influences))

    def smooth(
        self, iterations: int | None = None, all_joints: bool | None = None
    ) -> Repaired | None:
        """``iterations`` of Laplacian smoothing over the mesh's edges, of every joint's
        weights or of the selected joint's only, then normalise."""
        return self.run_repair("smooth", **_given(iterations=iterations, all_joints=all_joints))

    def _set(self, **values) -> None:
        for name, value in values.items():
            setattr(self.settings, name, value)
        self.settings.changed()

    def _run(self, function: Callable[[Rig, np.ndarray | None], RepairResult]):
        """Run ``function(rig, vertices)`` on the rig shown and push its weights as one
        undo step (none if nothing changed); the report goes to the status bar."""
        rig = self.state.rig
        if rig is None:
            return None
        if self.settings.only_highlighted and not len(self.state.highlighted_vertices):
            # Never "every vertex" when the user asked for a few (a repair can clear them).
            self.status_message.emit(
                "No highlighted vertices to repair: select a finding, or untick "
                "'Only the highlighted vertices'"
            )
            return None
        try:
            result = function(rig, self.target_vertices())
        except ValueError as error:
            QtWidgets.QMessageBox.critical(self.window, "Cannot repair the weights", str(error))
            return None
        return self.apply(rig, result)

    def apply(self, rig: Rig, result: RepairResult) -> Repaired | None:
        """Show ``result``'s weights of ``rig`` (the rig shown) as one undo step, none
        if nothing changed (binding the methods in use first; cancelled, nothing)."""
        try:
            # Only the changed rows are bound anew and, on screen, skinned again.
            after = rig.with_weights(result.weights, changed_rows=result.changed)
        except ValueError as error:
            QtWidgets.QMessageBox.critical(self.window, "Cannot repair the weights", str(error))
            return None
        report = result.report  # "Limit total 4: 6,466 vertices lost ..."
        if len(result.changed) == 0:
            self.status_message.emit(report)
            return None
        if self.prepare_rig is not None and not self.prepare_rig(after, fallback=False):
            self.status_message.emit(f"{result.title} cancelled: the weights are unchanged")
            return None
        command = SetWeightsCommand(self.state, after, result.title, self.prepare_rig)
        command.prepared = True  # just above: its first redo need not bind again
        self.undo_stack.push(command)
        self.last = Repaired(rig, after, report, result.changed)
        self.repaired.emit(self.last)
        self.status_message.emit(report)
        return self.last

    # --- the menu's "…" entries ----------------------------------------------------

    def choose_clean(self) -> None:
        self.choose("clean")

    def choose_limit_total(self) -> None:
        self.choose("limit_total")

    def choose_smooth(self) -> None:
        self.choose("smooth")

    def _ask(self, title: str, fields: list) -> dict | None:
        if self.state.rig is None:
            return None
        return self.ask(self.window, title, f"{title} {self.target_description()}:", fields)

    # --- saving ------------------------------------------------------------------------

    def _folder(self) -> str:
        if self.weights_path is not None:
            return str(self.weights_path.parent)
        return self.document.folder()

    def save_weights(self) -> bool:
        """Write the weights to their .attach file (asking for one the first time)."""
        if self.weights_path is None:
            return self.save_weights_as()
        return self.state.rig is not None and self.write_weights_file(self.weights_path)

    def save_weights_as(self) -> bool:
        if self.state.rig is None or not self._check_root():
            return False
        suggested = self.weights_path or Path(self._folder()) / f"{self.state.rig.name}.attach"
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            self.window, "Save Weights", str(suggested), ATTACH_FILTER
        )
        return bool(path) and self.write_weights_file(Path(path))

    def _check_root(self) -> bool:
        """False, having said why, when the root joint holds weight (.attach has no
        column for it) or is not joint 0 (.attach's columns are joints 1..J-1)."""
        rig = self.state.rig
        root = rig.skeleton.root
        if root != 0:
            QtWidgets.QMessageBox.critical(
                self.window,
                "Cannot save weights",
                f"A 6.837 .attach file holds the weights of joints 1 to J-1, joint 0 being "
                f"the root, but this rig's root is joint {root} "
                f"({rig.skeleton.names[root]}). Export the rig as .glb instead.",
            )
            return False
        column = rig.weight_column(root)
        weighted = np.count_nonzero(column)
        if not weighted:
            return True
        QtWidgets.QMessageBox.critical(
            self.window,
            "Cannot save weights",
            f"The root joint ({rig.skeleton.names[root]}) has weight on {weighted:,} "
            f"{'vertex' if weighted == 1 else 'vertices'} (up to {column.max():.3g}), "
            "and a 6.837 .attach file has no "
            "column for the root: its rows hold joints 1 to J-1 only. Move that weight "
            "to other joints first, or export the rig as .glb, which keeps it.",
        )
        return False

    def write_weights_file(self, path: str | os.PathLike) -> bool:
        """Save the weights as .attach atomically; a failed save leaves any old file."""
        path = Path(path)
        if not self._check_root():
            return False
        rig = self.state.rig
        try:
            write_attach(path, rig)
        except (OSError, ValueError) as error:
            reason = error.strerror if isinstance(error, OSError) else None
            QtWidgets.QMessageBox.critical(
                self.window, "Cannot save weights", f"{path}: {reason or error}"
            )
            return False
        self.weights_path = path
        self.document.mark_saved(WEIGHTS_PART)
        self.status_message.emit(f"Saved {path}")
        return True

    # --- crash recovery ------------------------------------------------------------------

    def _snapshot(self):
        weights = self.state.rig.weights  # never changed in place: a repair makes a new rig
        written = self._recovery_written

        def write(path: Path) -> None:
            # Every edit (a pose tweak too) snapshots each unsaved part: weights the
            # file already holds are not written again (100 MB at a million vertices).
            if written.get(path) is weights and path.exists():
                return
            write_weights(path, weights)
            written.clear()
            written[path] = weights

        return write

    def _restore(self, path: Path) -> SetWeightsCommand | None:
        rig = self.state.rig
        try:
            weights = read_weights(path, (rig.num_vertices, rig.num_joints))
            restored = rig.with_weights(weights)
        except (BadRecoveryFile, ValueError):
            return None
        # Bound when restored (after the user said yes), not before asking.
        return SetWeightsCommand(self.state, restored, "Restore weights", self.prepare_rig)
