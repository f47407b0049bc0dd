import numpy as np
from PySide6 import QtWidgets


def test_window_opens_model_and_follows_spin_boxes(make_window, models_dir):
    window = make_window(models_dir / "Model1")
    rig = window.state.rig
    window.select_joint(13)
    spin = window.findChild(QtWidgets.QDoubleSpinBox, "rotationZ")
    spin.setValue(-40.0)
    expected = np.zeros((rig.num_joints, 3))
    expected[13, 2] = np.radians(-40.0)
    np.testing.assert_allclose(window.state.pose, expected)
    np.testing.assert_array_equal(window.viewport.mesh.points, rig.skin(expected))
