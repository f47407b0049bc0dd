"""The Rigscope window as a user drives it: tree, spin boxes, modes, shortcuts, opening files."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pytest
from PySide6 import QtCore, QtWidgets
from pyvistaqt import QtInteractor
from vtkmodules.util.numpy_support import vtk_to_numpy

from app.model.state import DisplayMode
from app.render.scene import CARRIER_COLOR, JOINT_COLOR
from skeleton_core import RigFormatError, load_rig

Qt = QtCore.Qt
AXES = "XYZ"


pytestmark = pytest.mark.usefixtures("dialogs")


def open_window(make_window, model, mode=DisplayMode.BOTH):
    window = make_window(model)
    window.state.set_display_mode(mode)
    window.state.set_colormap("viridis")
    window.viewport.render_now()
    return window


def activate(qtbot, window) -> None:
    """Shortcuts are window shortcuts: the window must be the active one, as for a user."""
    window.activateWindow()
    window.raise_()
    qtbot.waitUntil(lambda: QtWidgets.QApplication.activeWindow() is window, timeout=2000)


def spin(window, axis: int) -> QtWidgets.QDoubleSpinBox:
    return window.findChild(QtWidgets.QDoubleSpinBox, f"rotation{AXES[axis]}")


def spins_show(window) -> np.ndarray:
    return np.array([spin(window, axis).value() for axis in range(3)])


def tree_row(window, joint: int) -> QtWidgets.QTreeWidgetItem:
    tree = window.findChild(QtWidgets.QTreeWidget, "jointTree")
    found = tree.findItems(str(joint), Qt.MatchFlag.MatchExactly | Qt.MatchFlag.MatchRecursive, 1)
    assert len(found) == 1, f"{len(found)} rows show index {joint}"
    return found[0]


def click_row(qtbot, window, joint: int) -> None:
    tree = window.findChild(QtWidgets.QTreeWidget, "jointTree")
    item = tree_row(window, joint)
    tree.scrollToItem(item)
    qtbot.mouseClick(
        tree.viewport(), Qt.MouseButton.LeftButton, pos=tree.visualItemRect(item).center()
    )


def check_agreement(window) -> None:
    """Tree, spin boxes, sliders, mesh and skeleton all show the state's pose and selection."""
    state, viewport = window.state, window.viewport
    rig, joint = state.rig, state.selected_joint
    tree = window.findChild(QtWidgets.QTreeWidget, "jointTree")
    assert int(tree.currentItem().text(1)) == joint
    np.testing.assert_allclose(spins_show(window), np.degrees(state.pose[joint]), atol=0.005)
    sliders = [window.findChild(QtWidgets.QSlider, f"rotation{a}Slider").value() for a in AXES]
    assert sliders == [round(v) for v in np.degrees(state.pose[joint])]
    np.testing.assert_array_equal(viewport.mesh.points, rig.skin(state.pose))
    np.testing.assert_allclose(
        viewport.joints.points, rig.skeleton.world_transforms(state.pose)[:, :3, 3], atol=1e-12
    )
    colors = np.asarray(viewport.joints.point_data["color"]).astype(int)
    # Every other joint in the joints' colour, non-joint nodes dim, the selected one lit.
    expected = np.where(rig.skeleton.is_joint[:, None], JOINT_COLOR, CARRIER_COLOR)
    others = np.delete(np.arange(rig.num_joints), joint)
    np.testing.assert_array_equal(colors[others], expected[others])
    assert np.any(colors[joint] != expected[joint]), "the selected joint is highlighted"


# --- layout -----------------------------------------------------------------------------


def test_window_layout(make_window, models_dir, shot):
    window = open_window(make_window, models_dir / "Model1")
    assert isinstance(window, QtWidgets.QMainWindow)
    assert window.centralWidget() is window.viewport
    interactor = window.viewport.findChild(QtInteractor)
    assert interactor is window.viewport.plotter
    assert interactor.size() == window.viewport.size(), "the 3D view fills its area"
    docks = window.findChildren(QtWidgets.QDockWidget)
    # (The Diagnostics dock is empty until first shown.)
    rig_dock = next(
        d for d in docks if d.widget() and d.widget().findChild(QtWidgets.QTreeWidget, "jointTree")
    )
    assert window.dockWidgetArea(rig_dock) == Qt.DockWidgetArea.LeftDockWidgetArea
    assert rig_dock.isVisible()
    panel = rig_dock.widget()
    for cls, name in (
        (QtWidgets.QTreeWidget, "jointTree"),
        (QtWidgets.QDoubleSpinBox, "rotationX"),
        (QtWidgets.QDoubleSpinBox, "rotationY"),
        (QtWidgets.QDoubleSpinBox, "rotationZ"),
        (QtWidgets.QComboBox, "displayMode"),
        (QtWidgets.QComboBox, "colormap"),
        (QtWidgets.QPushButton, "resetJoint"),
    ):
        widget = panel.findChild(cls, name)
        assert widget is not None and widget.isVisible(), f"{name} is missing from the dock"
    left = rig_dock.mapTo(window, QtCore.QPoint(rig_dock.width(), 0)).x()
    assert window.viewport.mapTo(window, QtCore.QPoint(0, 0)).x() >= left
    assert window.statusBar().isVisible()
    menus = [action.text().replace("&", "") for action in window.menuBar().actions()]
    assert {"File", "Edit", "View"} <= set(menus)
    assert "Model1" in window.windowTitle()
    assert window.grab().save(str(shot("window_both.png")))


def test_title_names_the_open_model(make_window, models_dir):
    window = open_window(make_window, models_dir / "Model1")
    assert window.open_rig(models_dir / "Model3")
    assert "Model3" in window.windowTitle() and "Model1" not in window.windowTitle()


# --- tree, spin boxes and mesh agree ---------------------------------------------------------


def test_tree_spin_boxes_and_mesh_agree(qtbot, make_window, model_base):
    window = open_window(make_window, model_base)
    state = window.state
    check_agreement(window)
    click_row(qtbot, window, 13)
    assert state.selected_joint == 13
    check_agreement(window)
    spin(window, 0).setValue(25.0)
    spin(window, 2).setValue(-60.0)
    np.testing.assert_allclose(state.pose[13], np.radians([25.0, 0.0, -60.0]))
    check_agreement(window)
    click_row(qtbot, window, 16)
    check_agreement(window)
    spin(window, 1).setValue(90.0)
    check_agreement(window)
    click_row(qtbot, window, 13)
    np.testing.assert_allclose(spins_show(window), [25.0, 0.0, -60.0])
    check_agreement(window)
    expected = np.zeros((state.rig.num_joints, 3))
    expected[13] = np.radians([25.0, 0.0, -60.0])
    expected[16] = np.radians([0.0, 90.0, 0.0])
    np.testing.assert_allclose(state.pose, expected)


def test_select_joint_updates_tree_editor_and_highlight(qtbot, make_window, models_dir):
    window = open_window(make_window, models_dir / "Model1")
    window.select_joint(16)
    spin(window, 1).setValue(-15.0)
    for joint in (5, 17, 0, 16):
        window.select_joint(joint)
        check_agreement(window)
        title = window.findChild(QtWidgets.QLabel, "rotationTitle")
        assert window.state.rig.skeleton.names[joint] in title.text()
    # Keyboard navigation in the tree selects everywhere.
    tree = window.findChild(QtWidgets.QTreeWidget, "jointTree")
    tree.setFocus()
    below = tree.itemBelow(tree.currentItem())
    qtbot.keyClick(tree, Qt.Key.Key_Down)
    assert window.state.selected_joint == int(below.text(1))
    check_agreement(window)
    qtbot.keyClick(tree, Qt.Key.Key_Up)
    assert window.state.selected_joint == 16
    np.testing.assert_allclose(spins_show(window), [0.0, -15.0, 0.0])
    check_agreement(window)


def test_typing_in_a_box_deforms_the_model_live(qtbot, make_window, models_dir):
    window = open_window(make_window, models_dir / "Model1")
    rig = window.state.rig
    window.select_joint(13)
    box = spin(window, 2)
    box.setFocus()
    box.lineEdit().selectAll()
    qtbot.keyClicks(box, "-4")
    np.testing.assert_allclose(window.state.pose[13, 2], np.radians(-4.0))
    np.testing.assert_array_equal(window.viewport.mesh.points, rig.skin(window.state.pose))
    qtbot.keyClicks(box, "5")
    np.testing.assert_allclose(window.state.pose[13, 2], np.radians(-45.0))
    np.testing.assert_array_equal(window.viewport.mesh.points, rig.skin(window.state.pose))
    # The digits went to the box, not to the 1/3/7 view shortcuts.
    qtbot.keyClicks(box, "\b\b\b13")
    assert box.value() == 13.0
    check_agreement(window)


def test_a_burst_of_edits_draws_a_few_frames(qtbot, make_window, models_dir):
    window = open_window(make_window, models_dir / "Model1")
    viewport, state = window.viewport, window.state
    window.select_joint(13)
    qtbot.wait(20)
    box = spin(window, 0)
    before = viewport.renders
    for step in range(100):
        box.setValue(-90.0 + 1.7 * step)
    qtbot.wait(100)
    drawn = viewport.renders - before
    assert 1 <= drawn <= 3, f"100 edits drew {drawn} frames"
    np.testing.assert_allclose(state.pose[13, 0], np.radians(-90.0 + 1.7 * 99))
    np.testing.assert_array_equal(viewport.mesh.points, state.rig.skin(state.pose))


def test_reset_joint_button(qtbot, make_window, models_dir):
    window = open_window(make_window, models_dir / "Model1")
    window.select_joint(14)
    spin(window, 0).setValue(33.0)
    window.select_joint(13)
    spin(window, 1).setValue(-20.0)
    button = window.findChild(QtWidgets.QPushButton, "resetJoint")
    qtbot.mouseClick(button, Qt.MouseButton.LeftButton)
    np.testing.assert_array_equal(window.state.pose[13], [0.0, 0.0, 0.0])
    np.testing.assert_allclose(window.state.pose[14], np.radians([33.0, 0.0, 0.0]))
    check_agreement(window)


# --- display modes and shortcuts ----------------------------------------------------------------


def test_display_mode_combo_drives_the_scene(make_window, models_dir):
    window = open_window(make_window, models_dir / "Model1")
    combo = window.findChild(QtWidgets.QComboBox, "displayMode")
    scene = window.viewport.scene
    labels = [combo.itemText(i) for i in range(combo.count())]
    assert labels == [
        "Skeleton",
        "Mesh",
        "Mesh + skeleton",
        "Weights",
        "Dominant joint",
        "Difference",
        "Area change",
    ]
    for index, label in enumerate(labels):
        combo.setCurrentIndex(index)
        mode = window.state.display_mode
        assert mode.label == label
        assert bool(scene.mesh_actor.GetVisibility()) is (label != "Skeleton")
        assert bool(scene.joints_actor.GetVisibility()) is (
            label in ("Skeleton", "Mesh + skeleton")
        )
        assert (scene.mesh_actor.prop.opacity < 1.0) is (label == "Mesh + skeleton")


@pytest.mark.parametrize("target", ["window", "interactor", "tree"])
def test_s_and_w_toggle_the_display(qtbot, make_window, models_dir, target):
    window = open_window(make_window, models_dir / "Model1")
    activate(qtbot, window)
    widget = {
        "window": window,
        "interactor": window.viewport.plotter,
        "tree": window.joint_tree,
    }[target]
    widget.setFocus()
    combo = window.findChild(QtWidgets.QComboBox, "displayMode")
    state = window.state
    sequence = [
        (Qt.Key.Key_S, DisplayMode.SKELETON),
        (Qt.Key.Key_S, DisplayMode.MESH),
        (Qt.Key.Key_S, DisplayMode.SKELETON),
        (Qt.Key.Key_S, DisplayMode.MESH),
        (Qt.Key.Key_W, DisplayMode.WEIGHTS),
        (Qt.Key.Key_W, DisplayMode.MESH),
        (Qt.Key.Key_S, DisplayMode.SKELETON),
        (Qt.Key.Key_W, DisplayMode.WEIGHTS),
        (Qt.Key.Key_W, DisplayMode.SKELETON),
    ]
    for key, expected in sequence:
        qtbot.keyClick(widget, key)
        assert state.display_mode is expected, f"after {key.name} on the {target}"
        assert combo.currentData() is expected
    assert window.viewport.scene.mesh_actor.GetProperty().GetRepresentation() == 2


def test_weights_mode_in_the_window(qtbot, make_window, models_dir, shot):
    window = open_window(make_window, models_dir / "Model1", DisplayMode.WEIGHTS)
    rig = window.state.rig
    scene = window.viewport.scene
    for joint in (13, 10):
        click_row(qtbot, window, joint)
        window.viewport.render_now()
        np.testing.assert_array_equal(scene.mesh.active_scalars, np.asarray(rig.weights)[:, joint])
        assert scene.scalar_bar.GetVisibility()
        assert rig.skeleton.names[joint] in scene.scalar_bar.GetTitle()
    window.viewport.plotter.screenshot(shot("window_weights_10.png"))
    colormap = window.findChild(QtWidgets.QComboBox, "colormap")
    assert colormap.isEnabled()
    colormap.setCurrentText("magma")
    assert window.state.colormap == "magma"
    window.viewport.render_now()
    rgb = [0.0, 0.0, 0.0]
    scene.mesh_actor.mapper.GetLookupTable().GetColor(1.0, rgb)
    np.testing.assert_allclose(rgb, matplotlib.colormaps["magma"](1.0)[:3], atol=2 / 255)
    # The colouring follows the deformation.
    spin(window, 2).setValue(-70.0)
    np.testing.assert_array_equal(scene.mesh.points, rig.skin(window.state.pose))
    np.testing.assert_array_equal(scene.mesh.active_scalars, np.asarray(rig.weights)[:, 10])


def test_dominant_mode_in_the_window(qtbot, make_window, models_dir, shot):
    window = open_window(make_window, models_dir / "Model2", DisplayMode.DOMINANT)
    # The colour map choice is Weights mode's only.
    assert not window.findChild(QtWidgets.QComboBox, "colormap").isEnabled()
    rig = window.state.rig
    click_row(qtbot, window, 16)
    window.viewport.render_now()
    window.viewport.plotter.screenshot(shot("window_dominant_16.png"))
    mapper = window.viewport.scene.mesh_actor.mapper
    colors = vtk_to_numpy(mapper.MapScalars(1.0))[:, :3].astype(int)
    dominant = np.argmax(np.asarray(rig.weights), axis=1)
    by_joint = {}
    for joint in np.unique(dominant):
        group = np.unique(colors[dominant == joint], axis=0)
        assert len(group) == 1
        by_joint[int(joint)] = tuple(group[0])
    assert len(set(by_joint.values())) == len(by_joint)
    # The selected region is the most saturated one.
    saturation = {j: max(c) - min(c) for j, c in by_joint.items()}
    assert saturation[16] == max(saturation.values())


@pytest.mark.parametrize("target", ["window", "interactor"])
def test_view_shortcuts(qtbot, make_window, models_dir, target):
    window = open_window(make_window, models_dir / "Model1")
    activate(qtbot, window)
    widget = window if target == "window" else window.viewport.plotter
    widget.setFocus()
    camera = window.viewport.plotter.camera

    def direction():
        look = np.subtract(camera.position, camera.focal_point)
        return look / np.linalg.norm(look)

    for key, expected in ((Qt.Key.Key_3, (1, 0, 0)), (Qt.Key.Key_7, (0, 1, 0))):
        qtbot.keyClick(widget, key)
        np.testing.assert_allclose(direction(), expected, atol=1e-9, err_msg=key.name)
    qtbot.keyClick(widget, Qt.Key.Key_1)
    np.testing.assert_allclose(direction(), (0, 0, 1), atol=1e-9)
    np.testing.assert_allclose(camera.up, (0, 1, 0), atol=1e-9)
    fitted = camera.position
    camera.azimuth = 30
    camera.zoom(5.0)
    turned = direction()
    qtbot.keyClick(widget, Qt.Key.Key_R)
    np.testing.assert_allclose(direction(), turned, atol=1e-9)
    distance = np.linalg.norm(np.subtract(camera.position, camera.focal_point))
    assert distance == pytest.approx(np.linalg.norm(np.subtract(fitted, camera.focal_point)))


def test_undo_and_redo_shortcuts(qtbot, make_window, models_dir):
    window = open_window(make_window, models_dir / "Model1")
    activate(qtbot, window)
    state = window.state
    window.select_joint(13)
    spin(window, 0).setValue(40.0)
    spin(window, 0).editingFinished.emit()
    window.select_joint(16)
    spin(window, 2).setValue(-30.0)
    posed = state.pose.copy()
    window.viewport.plotter.setFocus()
    qtbot.keyClick(window.viewport.plotter, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    np.testing.assert_allclose(state.pose[16], [0.0, 0.0, 0.0])
    np.testing.assert_allclose(state.pose[13], np.radians([40.0, 0.0, 0.0]))
    check_agreement(window)
    qtbot.keyClick(window, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    np.testing.assert_array_equal(state.pose, np.zeros_like(posed))
    check_agreement(window)
    shift_ctrl = Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.ShiftModifier
    qtbot.keyClick(window, Qt.Key.Key_Z, shift_ctrl)
    qtbot.keyClick(window, Qt.Key.Key_Z, shift_ctrl)
    np.testing.assert_allclose(state.pose, posed)
    check_agreement(window)


# --- opening files ------------------------------------------------------------------------------


def _copy_rig(models_dir: Path, folder: Path, name: str = "Broken") -> Path:
    for suffix in (".skel", ".obj", ".attach"):
        (folder / f"{name}{suffix}").write_bytes((models_dir / f"Model1{suffix}").read_bytes())
    return folder / name


def _bad_rig(kind: str, models_dir: Path, folder: Path) -> Path:
    base = _copy_rig(models_dir, folder)
    if kind == "missing":
        base.with_suffix(".attach").unlink()
    elif kind == "garbage skel":
        base.with_suffix(".skel").write_text("0 0 0 -1\nthis is not a joint\n")
    elif kind == "short attach":
        lines = base.with_suffix(".attach").read_text().splitlines()
        base.with_suffix(".attach").write_text("\n".join(lines[:-5]) + "\n")
    elif kind == "cycle":
        base.with_suffix(".skel").write_text("0 0 0 -1\n0 1 0 2\n0 1 0 1\n")
    return base


@pytest.mark.parametrize("kind", ["missing", "garbage skel", "short attach", "cycle"])
def test_a_bad_file_keeps_the_rig(make_window, models_dir, tmp_path, dialogs, kind):
    window = open_window(make_window, models_dir / "Model1")
    state, viewport = window.state, window.viewport
    window.select_joint(13)
    spin(window, 1).setValue(35.0)
    rig, pose, mesh = state.rig, state.pose.copy(), viewport.mesh
    points = np.array(mesh.points)
    title = window.windowTitle()
    actors = viewport.plotter.renderer.GetActors().GetNumberOfItems()
    bad = _bad_rig(kind, models_dir, tmp_path)
    with pytest.raises(RigFormatError) as error:
        load_rig(bad)
    dialogs.clear()
    assert window.open_rig(bad) is False
    assert [(kind, text) for kind, _, text in dialogs] == [("critical", str(error.value))]
    assert state.rig is rig
    np.testing.assert_array_equal(state.pose, pose)
    assert state.selected_joint == 13
    assert viewport.mesh is mesh
    np.testing.assert_array_equal(mesh.points, points)
    assert window.windowTitle() == title
    assert viewport.plotter.renderer.GetActors().GetNumberOfItems() == actors
    check_agreement(window)
    dialogs.clear()


def test_opening_a_second_rig_replaces_the_scene(make_window, models_dir):
    window = open_window(make_window, models_dir / "Model1")
    renderer = window.viewport.plotter.renderer
    props = renderer.GetViewProps().GetNumberOfItems()
    old_mesh = window.viewport.mesh
    window.select_joint(13)
    spin(window, 0).setValue(20.0)
    assert window.open_rig(models_dir / "Model4")
    rig = window.state.rig
    assert rig.name == "Model4"
    assert renderer.GetViewProps().GetNumberOfItems() == props, "old actors left behind"
    assert window.viewport.mesh is not old_mesh
    np.testing.assert_array_equal(window.state.pose, np.zeros((rig.num_joints, 3)))
    tree = window.findChild(QtWidgets.QTreeWidget, "jointTree")
    count = 0
    iterator = QtWidgets.QTreeWidgetItemIterator(tree)
    while iterator.value() is not None:
        count += 1
        iterator += 1
    assert count == rig.num_joints
    check_agreement(window)
    np.testing.assert_array_equal(window.viewport.mesh.points, rig.skin(window.state.pose))


def test_a_rig_with_only_zero_length_bones_opens(make_window, tmp_path, dialogs):
    """A root and one child at 0 0 0 is a valid 6.837 rig with nothing to draw as a bone."""
    (tmp_path / "Stub.skel").write_text("0.1 0.2 0.3 -1\n0 0 0 0\n")
    (tmp_path / "Stub.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "Stub.attach").write_text("1\n1\n1\n")
    window = make_window()
    try:
        opened = window.open_rig(tmp_path / "Stub")
    except Exception as error:  # report what escaped, not a traceback
        pytest.fail(f"open_rig raised {type(error).__name__}: {error}")
    assert opened, f"the rig did not open: {dialogs}"
    assert not dialogs
    assert window.viewport.bones.n_points == 0
    assert window.viewport.joints.n_points == 2


def test_the_weights_report_is_shown_on_load(make_window, models_dir):
    window = open_window(make_window, models_dir / "Model3")
    report = str(window.state.rig.weights_report())
    labels = [
        label.text()
        for label in window.statusBar().findChildren(QtWidgets.QLabel)
        if label.isVisible()
    ]
    assert report in labels or report in window.statusBar().currentMessage()


def test_the_window_is_not_blank(make_window, models_dir, shot):
    window = open_window(make_window, models_dir / "Model1", DisplayMode.MESH)
    image = window.viewport.plotter.screenshot().astype(int)
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 200
    grab = window.grab().toImage()
    assert grab.width() >= 500
    middle = window.viewport.mapTo(window, window.viewport.rect().center())
    corner = window.viewport.mapTo(window, QtCore.QPoint(3, 3))
    assert grab.pixelColor(middle) != grab.pixelColor(corner), "no model in the middle"
    assert window.grab().save(str(shot("window_mesh.png")))


# --- glTF rigs ---------------------------------------------------------------------------------


def test_the_open_dialog_offers_gltf_files():
    from app.window.rig_opening import RIG_FILTER

    filters = RIG_FILTER.split(";;")
    assert filters[0] == (
        "Rigs (*.skel *.obj *.attach *.gltf *.glb *.fbx *.usd *.usda *.usdc *.usdz)"
    )
    assert "6.837 rigs (*.skel *.obj *.attach)" in filters
    assert "glTF (*.gltf *.glb)" in filters
    assert "FBX (*.fbx)" in filters
    assert "USD (*.usd *.usda *.usdc *.usdz)" in filters
    assert filters[-1] == "All files (*)"


def test_choose_rig_opens_the_gltf_file_picked(make_window, gltf_dir, monkeypatch):
    window = make_window()
    picked = str(gltf_dir / "RiggedFigure.gltf")
    monkeypatch.setattr(
        QtWidgets.QFileDialog, "getOpenFileName", lambda *args: (picked, "glTF (*.gltf *.glb)")
    )
    window.choose_rig()
    assert window.state.rig.name == "RiggedFigure"
    assert window.rig_path == Path(picked) and window.rig_skin is None


def screen_box(window) -> tuple[float, float, float, float]:
    """The skin's projected bounding box in display pixels: x0, x1, y0, y1 (y up)."""
    renderer = window.viewport.plotter.renderer
    points = []
    for point in window.viewport.mesh.points:
        renderer.SetWorldPoint(*point, 1.0)
        renderer.WorldToDisplay()
        points.append(renderer.GetDisplayPoint()[:2])
    points = np.array(points)
    return (*np.sort(points[:, 0])[[0, -1]], *np.sort(points[:, 1])[[0, -1]])


def not_blank(window) -> None:
    image = window.viewport.plotter.screenshot().astype(int)
    corner = image[2, 2]
    model = np.abs(image - corner).sum(axis=2) > 40
    assert model.mean() > 0.03, "the model is missing or tiny"
    assert model.mean() < 0.9, "the model overflows the view"


@pytest.mark.parametrize("name", ["RiggedSimple", "RiggedFigure", "SimpleSkin"])
def test_gltf_samples_open_upright_and_fitted(make_window, gltf_dir, name, shot):
    window = make_window(gltf_dir / f"{name}.gltf", size=(520, 600))
    state, viewport = window.state, window.viewport
    rig = state.rig
    assert rig.name == name and f"{name}" in window.windowTitle()
    assert viewport.scene.up_axis == "y", "glTF is y-up"
    np.testing.assert_array_equal(viewport.mesh.points, rig.skin(state.pose))
    assert rig.skeleton.is_joint[state.selected_joint], "a joint of the skin is selected"
    camera = viewport.plotter.camera
    np.testing.assert_allclose(camera.up, (0, 1, 0), atol=1e-9)
    look = np.subtract(camera.focal_point, camera.position)
    np.testing.assert_allclose(look / np.linalg.norm(look), (0, 0, -1), atol=1e-9)
    for mode in (DisplayMode.MESH, DisplayMode.WEIGHTS):
        state.set_display_mode(mode)
        viewport.render_now()
        not_blank(window)
        viewport.plotter.screenshot(shot(f"window_{name}_{mode.value}.png"))
    x0, x1, y0, y1 = screen_box(window)
    width, height = viewport.plotter.width(), viewport.plotter.height()
    assert x0 >= 0 and y0 >= 0 and x1 <= width and y1 <= height, "the skin leaves the view"
    assert max(x1 - x0, y1 - y0) > 0.6 * min(width, height), "the skin is not fitted"
    assert y1 - y0 > x1 - x0, f"{name} stands taller than wide"


def test_rigged_figure_stands_head_up(make_window, gltf_dir):
    window = make_window(gltf_dir / "RiggedFigure.gltf", size=(520, 600))
    names = window.state.rig.skeleton.names
    heights = {
        joint: window.viewport.joint_display_position(names.index(joint))[1]
        for joint in ("neck_joint_2", "torso_joint_1", "leg_joint_L_5", "leg_joint_R_5")
    }
    assert heights["neck_joint_2"] > heights["torso_joint_1"] > heights["leg_joint_L_5"]
    assert heights["torso_joint_1"] > heights["leg_joint_R_5"]


def test_rotating_a_non_joint_node_moves_the_joints_below(qtbot, make_window, dialogs):
    from handmade_rigs import carrier_rig

    window = make_window()
    rig = carrier_rig()
    window.state.set_rig(rig)
    window.viewport.render_now()
    tree_row(window, 1)  # the Armature node has its row, greyed
    click_row(qtbot, window, 1)
    assert window.state.selected_joint == 1
    before = np.array(window.viewport.mesh.points)
    # About its own y, which the Z_UP node above turns to the world's -z: the standing
    # strip falls over to the right, as one piece.
    spin(window, 1).setValue(90.0)
    check_agreement(window)
    after = np.array(window.viewport.mesh.points)
    assert np.abs(after - before).max() > 1.0, "rotating the carrier moved nothing"
    np.testing.assert_allclose(after, rig.skin(window.state.pose), atol=1e-6)
    expected = before @ np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]])  # (x, y) -> (y, -x)
    np.testing.assert_allclose(after, expected, atol=1e-5)


def test_recent_files_reopen_a_gltf_rig(make_window, gltf_dir, models_dir):
    window = make_window(gltf_dir / "RiggedSimple.gltf")
    assert window.open_rig(models_dir / "Model1")
    menu = QtWidgets.QMenu(window)
    window.fill_recent_menu(menu)
    entries = [action.text() for action in menu.actions()]
    assert entries[:2] == [str(models_dir / "Model1"), str(gltf_dir / "RiggedSimple.gltf")]
    menu.actions()[1].trigger()
    assert window.state.rig.name == "RiggedSimple"
    assert window.rig_path == gltf_dir / "RiggedSimple.gltf"


# --- several skins in one file -------------------------------------------------------------------


@pytest.fixture
def two_skins(tmp_path) -> Path:
    from handmade_rigs import write_two_skin_gltf

    return write_two_skin_gltf(tmp_path / "Twins.gltf")


@pytest.fixture
def choose(monkeypatch):
    """Answer the skin chooser with ``choose.answer`` (a label, or None to cancel);
    ``choose.asked`` records (title, label, items, current, editable) per call."""

    class Chooser:
        def __init__(self) -> None:
            self.answer: str | None = None
            self.asked: list[tuple] = []

        def __call__(self, parent, title, label, items, current=0, editable=True, *rest):
            self.asked.append((title, label, list(items), current, editable))
            return (self.answer, True) if self.answer is not None else ("", False)

    chooser = Chooser()
    monkeypatch.setattr(QtWidgets.QInputDialog, "getItem", chooser)
    return chooser


def test_a_file_with_several_skins_asks_which(make_window, two_skins, choose):
    choose.answer = "Left — 2 joints, 4 vertices"
    window = make_window()
    assert window.open_rig(two_skins)
    [(title, label, items, current, editable)] = choose.asked
    assert "skin" in title.lower() and "Twins.gltf" in label and "2 skins" in label
    assert items == [
        "the whole scene — 5 joints, 10 vertices",
        "Left — 2 joints, 4 vertices",
        "Right — 3 joints, 6 vertices",
    ]
    assert current == 0, "the reader's default (the whole scene) is offered first"
    assert editable is False
    rig = window.state.rig
    assert rig.skeleton.names[:2] == ("left_hip", "left_knee") and rig.num_vertices == 4
    assert window.rig_skin == 0
    np.testing.assert_array_equal(window.viewport.mesh.points, rig.skin(window.state.pose))
    choose.answer = items[2]
    assert window.open_rig(two_skins)
    assert window.state.rig.num_vertices == 6 and window.rig_skin == 1
    choose.answer = items[0]
    assert window.open_rig(two_skins)
    assert window.state.rig.num_vertices == 10 and window.rig_skin is None


def test_cancelling_the_skin_chooser_keeps_the_rig(make_window, models_dir, two_skins, choose):
    window = open_window(make_window, models_dir / "Model1")
    window.select_joint(13)
    spin(window, 0).setValue(25.0)
    rig, pose, title = window.state.rig, window.state.pose.copy(), window.windowTitle()
    choose.answer = None
    assert window.open_rig(two_skins) is False
    assert len(choose.asked) == 1
    assert window.state.rig is rig and window.windowTitle() == title
    np.testing.assert_array_equal(window.state.pose, pose)
    assert window.rig_path == models_dir / "Model1"
    check_agreement(window)


def test_a_skin_given_by_index_is_not_asked(make_window, two_skins, choose, dialogs):
    window = make_window()
    assert window.open_rig(two_skins, skin=0)
    assert choose.asked == [] and window.state.rig.num_vertices == 4
    assert not window.open_rig(two_skins, skin=2)
    [(kind, _title, text)] = dialogs
    assert kind == "critical" and "no skin 2" in text and "2 skins" in text
    dialogs.clear()
    assert window.state.rig.num_vertices == 4


@pytest.mark.parametrize("name", ["RobotExpressive.glb", "three.glb"])
def test_skins_of_one_character_open_whole_without_asking(
    make_window, gltf_dir, tmp_path, choose, name
):
    from exporter_fixtures import threejs_skins

    path = gltf_dir / name if name.endswith("Expressive.glb") else threejs_skins(tmp_path / name)
    window = make_window(path)
    assert choose.asked == [], "its skins share one skeleton: nothing to choose"
    rig = window.state.rig
    assert rig.num_vertices == (7214 if name.startswith("Robot") else 60)
    np.testing.assert_array_equal(window.viewport.mesh.points, rig.skin(window.state.pose))
    assert window.rig_skin is None


def test_a_file_with_one_skin_does_not_ask(make_window, gltf_dir, choose):
    window = make_window(gltf_dir / "RiggedFigure.gltf")
    assert choose.asked == []
    assert window.rig_skin is None


def up_axis_menu(window) -> dict:
    """View → Up Axis's two checkable entries, by axis, found through the menu bar."""
    view = next(a.menu() for a in window.menuBar().actions() if a.text() == "&View")
    submenu = next(a.menu() for a in view.actions() if a.text() == "&Up Axis")
    return {a.text().replace("&", "")[0].lower(): a for a in submenu.actions()}


def test_the_up_axis_is_chosen_in_the_view_menu_and_remembered_per_file(
    make_window, tmp_path, models_dir
):
    import exporter_fixtures

    quadruped = exporter_fixtures.z_long_quadruped(tmp_path)
    window = make_window(quadruped)
    state, viewport = window.state, window.viewport
    menu = up_axis_menu(window)
    assert set(menu) == {"y", "z"} and menu["y"].isChecked(), "glTF opens y-up"
    np.testing.assert_allclose(viewport.plotter.camera.up, (0, 1, 0), atol=1e-9)

    menu["z"].trigger()
    assert state.up_axis == "z" and menu["z"].isChecked() and not menu["y"].isChecked()
    np.testing.assert_allclose(viewport.plotter.camera.up, (0, 0, 1), atol=1e-9)
    look = np.subtract(viewport.plotter.camera.focal_point, viewport.plotter.camera.position)
    np.testing.assert_allclose(look / np.linalg.norm(look), (0, 1, 0), atol=1e-9)

    assert window.open_rig(models_dir / "Model1")
    assert state.up_axis == "y" and menu["y"].isChecked(), "another file keeps its own"
    np.testing.assert_allclose(viewport.plotter.camera.up, (0, 1, 0), atol=1e-9)
    assert window.open_rig(quadruped)
    assert state.up_axis == "z" and menu["z"].isChecked(), "the choice came back"
    np.testing.assert_allclose(viewport.plotter.camera.up, (0, 0, 1), atol=1e-9)
    menu["y"].trigger()
    assert window.open_rig(models_dir / "Model1") and window.open_rig(quadruped)
    assert state.up_axis == "y"


def test_up_axis_preferences_survive_a_restart(tmp_path):
    from app.window.preferences import Preferences

    store = str(tmp_path / "preferences.ini")
    first = Preferences(QtCore.QSettings(store, QtCore.QSettings.Format.IniFormat))
    (tmp_path / "a.glb").touch()
    first.set_up_axis(tmp_path / "a.glb", "z")
    first.set_up_axis(tmp_path / "Model1.skel", "z")
    del first
    second = Preferences(QtCore.QSettings(store, QtCore.QSettings.Format.IniFormat))
    assert second.up_axis(tmp_path / "a.glb") == "z"
    assert second.up_axis(tmp_path / "sub" / ".." / "a.glb") == "z", "one file, one choice"
    assert second.up_axis(tmp_path / "Model1.obj") == "z", "a 6.837 rig by its base path"
    assert second.up_axis(tmp_path / "b.glb") == "y"
    assert second.up_axis(tmp_path / "b.glb", default="z") == "z"


def test_a_usd_rig_opens_with_its_up_axis_and_animation(make_window, tmp_path):
    from dataclasses import replace

    from usd_reference import animation, author, chain_spec

    path = tmp_path / "chain.usda"
    author(path, replace(chain_spec(up_axis="Z"), animation=animation(3)))
    window = make_window()
    assert window.open_rig(path)
    assert window.state.rig.name == "chain"
    assert window.state.up_axis == "z"  # the stage's, as no choice was remembered
    assert [clip.name for clip in window.playback.file_clips] == ["Anim"]


def test_fbx_and_usd_characters_open_in_turn_and_pose_by_every_method(qtbot, make_window):
    # Blender's FBX and USD of the test characters, one after another in one window (ufbx
    # once crashed the second load), each posed and skinned by LBS, DQS and CoR.
    from fbx_reference import DATA, USD_DATA

    window = make_window()
    paths = [DATA / "model1_small.fbx", USD_DATA / "model1_small.usdc"]
    paths += [DATA / "prop.fbx", USD_DATA / "mixamo.usda", DATA / "model1_small.fbx"]
    for path in paths:
        assert window.open_rig(path), path
        state, rig = window.state, window.state.rig
        assert rig.num_vertices == load_rig(path).num_vertices
        assert len(window.playback.file_clips) == 1  # each character has its clip
        joint = int(np.flatnonzero(rig.skeleton.is_joint)[1])
        window.select_joint(joint)
        pose = state.pose.copy()
        pose[joint] = (0.3, -0.4, 0.5)
        state.set_pose(pose)
        for method in ("lbs", "dqs", "cor"):
            state.set_skinning_method(method)
            qtbot.wait(5)
            np.testing.assert_allclose(
                window.viewport.mesh.points, rig.skin(state.pose, method=method), atol=1e-6
            )
        state.set_skinning_method("lbs")
        check_agreement(window)
