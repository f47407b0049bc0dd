"""A small form of parameters asked before an action (a repair's threshold, say)."""

from __future__ import annotations

from PySide6 import QtWidgets


def ask_parameters(parent: QtWidgets.QWidget, title: str, prompt: str, fields: list) -> dict | None:
    """A dialog of one editor per (key, label, default) field (a float, an int or a
    bool, as the default is); the values by key, or None if cancelled."""
    dialog = QtWidgets.QDialog(parent)
    dialog.setWindowTitle(title)
    form = QtWidgets.QFormLayout(dialog)
    form.addRow(QtWidgets.QLabel(prompt))
    editors = {}
    for key, label, default in fields:
        if isinstance(default, bool):
            editor = QtWidgets.QCheckBox()
            editor.setChecked(default)
        elif isinstance(default, int):
            editor = QtWidgets.QSpinBox()
            editor.setRange(1, 1000)
            editor.setValue(default)
        else:
            editor = QtWidgets.QDoubleSpinBox()
            editor.setDecimals(6)
            editor.setRange(0.0, 1.0)
            editor.setSingleStep(1e-4)
            editor.setValue(default)
        editors[key] = editor
        form.addRow(label, editor)
    buttons = QtWidgets.QDialogButtonBox(
        QtWidgets.QDialogButtonBox.StandardButton.Ok
        | QtWidgets.QDialogButtonBox.StandardButton.Cancel
    )
    buttons.accepted.connect(dialog.accept)
    buttons.rejected.connect(dialog.reject)
    form.addRow(buttons)
    if dialog.exec() != QtWidgets.QDialog.DialogCode.Accepted:
        return None
    return {
        key: editor.isChecked() if isinstance(editor, QtWidgets.QCheckBox) else editor.value()
        for key, editor in editors.items()
    }
