"""Weights → Automatic Weights: bone heat (``skeleton_core.weights.auto_weights``) over
the whole skin, or over the highlighted vertices of a finding only (the other rows held
as boundary values, left bit for bit), as one undo step.

The solve runs on a worker thread behind the shared progress dialog with Cancel
(``app.widgets.progress``), bone heat's ``progress`` and ``cancelled`` hooks wired to
it; cancelled, the weights are untouched. The result is pushed as any repair is
(``WeightEditing.apply``), so the diagnostics refresh after it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from PySide6 import QtWidgets

from app.widgets.progress import run_with_progress
from skeleton_core.errors import Cancelled
from skeleton_core.weights import auto_weights

if TYPE_CHECKING:
    from app.weights.weight_editing import Repaired, WeightEditing

PROGRESS_STEPS = 1000  # the dialog's range: bone heat reports fractions 0..1


class AutomaticWeights:
    """The two menu entries over ``editing``'s rig, settings (K: Limit Total's
    ``max_influences``) and undo stack. ``dialog`` is the progress dialog while one is
    up (tests press its Cancel)."""

    def __init__(self, editing: WeightEditing) -> None:
        self.editing = editing
        self.dialog: QtWidgets.QProgressDialog | None = None

    def whole_skin(self) -> Repaired | None:
        """Bone heat weights for every vertex."""
        return self._run(None)

    def highlighted(self) -> Repaired | None:
        """Bone heat weights for the highlighted vertices only (the finding's)."""
        vertices = self.editing.state.highlighted_vertices
        if not len(vertices):
            self.editing.status_message.emit(
                "No highlighted vertices to re-weight: select a finding in Diagnostics"
            )
            return None
        return self._run(np.array(vertices))

    def _run(self, vertices: np.ndarray | None) -> Repaired | None:
        editing = self.editing
        rig = editing.state.rig
        if rig is None or self.dialog is not None:
            return None
        max_influences = editing.settings.max_influences
        what = "every vertex" if vertices is None else f"{len(vertices):,} highlighted vertices"

        def work(progress: Callable[[int, int], None], cancelled: Callable[[], bool]):
            return auto_weights(
                rig,
                vertices,
                max_influences,
                progress=lambda f: progress(round(f * PROGRESS_STEPS), PROGRESS_STEPS),
                cancelled=cancelled,
            )

        try:
            result = run_with_progress(
                editing.window,
                "Automatic Weights",
                f"Bone heat weights for {what} of {rig.name}…",
                work,
                on_dialog=self._set_dialog,
            )
        except Cancelled:
            editing.status_message.emit("Automatic weights cancelled: the weights are unchanged")
            return None
        except Exception as error:  # reported, never raised: the weights stay
            QtWidgets.QMessageBox.critical(
                editing.window,
                "Cannot compute automatic weights",
                f"{rig.name}: {type(error).__name__}: {error}",
            )
            return None
        if editing.state.rig is not rig:  # another rig or weights came meanwhile
            editing.status_message.emit("Automatic weights dropped: the weights changed meanwhile")
            return None
        return editing.apply(rig, result)

    def _set_dialog(self, dialog: QtWidgets.QProgressDialog | None) -> None:
        self.dialog = dialog
