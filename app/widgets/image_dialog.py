"""Options for File → Save Image: size and background."""

from __future__ import annotations

from PySide6 import QtWidgets


class ImageOptionsDialog(QtWidgets.QDialog):
    def __init__(self, size: tuple[int, int], parent: QtWidgets.QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Save Image")
        self.width_box = QtWidgets.QSpinBox(objectName="imageWidth")
        self.height_box = QtWidgets.QSpinBox(objectName="imageHeight")
        for box, value in ((self.width_box, size[0]), (self.height_box, size[1])):
            box.setRange(16, 8192)
            box.setValue(value)
            box.setSuffix(" px")
        self.transparent = QtWidgets.QCheckBox("Transparent background")
        buttons = QtWidgets.QDialogButtonBox(
            QtWidgets.QDialogButtonBox.StandardButton.Ok
            | QtWidgets.QDialogButtonBox.StandardButton.Cancel
        )
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        form = QtWidgets.QFormLayout(self)
        form.addRow("Width", self.width_box)
        form.addRow("Height", self.height_box)
        form.addRow(self.transparent)
        form.addRow(buttons)

    def image_size(self) -> tuple[int, int]:
        return self.width_box.value(), self.height_box.value()
