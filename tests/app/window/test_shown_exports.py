"""Every output of the posed skin holds what the viewport shows: on a clip frame that
moves translations, scales and morph weights, Export Posed Mesh (OBJ, PLY, STL, VTP,
.glb, USD), Save Image, the report, movie frames and --export-frames equal the viewport's
mesh, which is itself the spec's skinning of the file at that frame."""

from __future__ import annotations

import io
import math
from typing import ClassVar

import gltf_reference as gref
import numpy as np
import pytest
import pyvista as pv
from gltf_reference import strip_mesh, write

from app.cli import report
from app.model.state import DisplayMode, ShownPose
from app.render import offscreen
from app.render.scene import Scene
from skeleton_core import load_animations, load_rig, read_obj
from skeleton_core.deform.distortion import SkinMeasures

pytestmark = pytest.mark.usefixtures("dialogs")

FLOAT, SCALAR, VEC3, VEC4 = 5126, "SCALAR", "VEC3", "VEC4"
KEY_TIMES = [0.0, 0.5, 1.0]
FRAME = 1  # the key at 0.5 s: every channel's value there is its key, read from the file
MORPH_KEYS = [[0.25, 0.0], [0.9, 0.6], [0.1, 1.2]]
ROTATION_KEYS = [
    [0.0, 0.0, 0.0, 1.0],
    [0.0, 0.0, math.sin(math.pi / 12), math.cos(math.pi / 12)],
    [0.0, 0.0, math.sin(math.pi / 6), math.cos(math.pi / 6)],
]
SCALE_KEYS = [[1.0, 1.0, 1.0], [1.4, 0.8, 1.1], [0.7, 1.3, 1.0]]
TRANSLATION_KEYS = [[0.0, 1.0, 0.0], [0.3, 1.2, -0.1], [0.5, 1.5, 0.2]]


def moving_clip_file(tmp_path):
    """The 8-vertex ribbon on a 3-joint chain (nodes 1, 2, 3; the mesh is node 0) with two
    morph targets (defaults 0.25, 0), and one clip whose keys turn and scale joint 1,
    move joint 2 and drive the morph weights."""
    builder = gref.Builder()
    doc = gref.chain_document(builder, joints=3)
    strip_mesh(builder)
    deltas = np.random.default_rng(11).normal(scale=0.2, size=(2, 8, 3))
    primitive = doc["meshes"][0]["primitives"][0]
    primitive["targets"] = [{"POSITION": builder.accessor(d, FLOAT, VEC3)} for d in deltas]
    doc["meshes"][0]["weights"] = [0.25, 0.0]
    times = builder.accessor(KEY_TIMES, FLOAT, SCALAR, min=[0.0], max=[1.0])
    channels = [
        (0, "weights", builder.accessor(np.ravel(MORPH_KEYS), FLOAT, SCALAR)),
        (2, "rotation", builder.accessor(ROTATION_KEYS, FLOAT, VEC4)),
        (2, "scale", builder.accessor(SCALE_KEYS, FLOAT, VEC3)),
        (3, "translation", builder.accessor(TRANSLATION_KEYS, FLOAT, VEC3)),
    ]
    doc["animations"] = [
        {
            "name": "everything",
            "samplers": [{"input": times, "output": output} for _, _, output in channels],
            "channels": [
                {"sampler": k, "target": {"node": node, "path": path}}
                for k, (node, path, _) in enumerate(channels)
            ],
        }
    ]
    return write(tmp_path, builder, "moving.gltf")


def reference_frame(path) -> np.ndarray:
    """The spec's skinning of the file at key FRAME, from the file's own numbers."""
    document, buffers = gref.load(path)
    turned = {
        "translation": [0.0, 1.0, 0.0],
        "rotation": ROTATION_KEYS[FRAME],
        "scale": SCALE_KEYS[FRAME],
    }
    moved = {"translation": TRANSLATION_KEYS[FRAME]}
    locals_ = {2: gref.local_matrix(turned), 3: gref.local_matrix(moved)}
    return gref.skinned_positions(
        document, buffers, 0, locals_=locals_, morph={0: MORPH_KEYS[FRAME]}
    )


@pytest.fixture
def clip_window(make_window, tmp_path):
    """Makes a window on the moving rig, paused at the clip's key FRAME (a maker, not
    the window: a fixture's value lives until after the render-leak check)."""

    def make():
        window = make_window(moving_clip_file(tmp_path), size=(300, 240))
        window.playback.set_active(1)
        window.playback.set_time(KEY_TIMES[FRAME])
        window.viewport.render_now()
        return window

    return make


def shown_points(window) -> np.ndarray:
    return np.array(window.viewport.mesh.points)


def test_the_viewport_shows_the_frames_translations_scales_and_morph_weights(clip_window):
    window = clip_window()
    state, rig = window.state, window.state.rig
    base = state.base_pose
    assert not np.allclose(base.translations, rig.skeleton.offsets), "the clip moves a joint"
    assert not np.allclose(base.scales, 1.0), "the clip scales a joint"
    assert set(state.morph_weights) == {0}
    np.testing.assert_allclose(state.morph_weights[0], MORPH_KEYS[FRAME], atol=1e-7)
    shown = shown_points(window)
    np.testing.assert_allclose(shown, reference_frame(window.document.rig_path), atol=1e-5)
    # What the exports wrote before: the Euler angles alone, or no morph weights.
    for partial in (rig.skin(state.pose), rig.skin(state.shown_pose())):
        assert np.abs(partial - shown).max() > 0.05
    np.testing.assert_array_equal(state.posed_points(), shown)


@pytest.mark.parametrize("method", ["lbs", "dqs"])
def test_export_posed_mesh_from_the_window_writes_the_viewports_mesh(
    clip_window, tmp_path, method, dialogs
):
    window = clip_window()
    window.state.set_skinning_method(method)
    window.viewport.render_now()
    shown = shown_points(window)
    normals = np.array(window.viewport.mesh.point_data["Normals"])
    faces = window.state.rig.mesh.faces
    for suffix in (".obj", ".ply", ".stl", ".vtp"):
        out = tmp_path / f"shown-{method}{suffix}"
        assert window.export_mesh(out), dialogs
        if suffix == ".obj":
            written = read_obj(out)
            np.testing.assert_array_equal(written.vertices, shown.astype(np.float64))
            np.testing.assert_array_equal(written.faces, faces)
            continue
        mesh = pv.read(out)
        corners = mesh.faces.reshape(-1, 4)[:, 1:]
        # STL keeps triangles, not shared vertices: compare corner by corner.
        np.testing.assert_array_equal(mesh.points[corners], shown[faces], err_msg=suffix)
        if suffix != ".stl":
            np.testing.assert_array_equal(mesh.points, shown)
            np.testing.assert_array_equal(mesh.point_data["Normals"], normals)
    assert dialogs == []


def test_a_glb_export_holds_the_frame_with_its_morph_weights(clip_window, tmp_path, dialogs):
    window = clip_window()
    out = tmp_path / "shown.glb"
    assert window.export_mesh(out), dialogs
    loaded = load_rig(out)
    # The file's nodes hold the frame's pose; a glTF viewer skins it by LBS.
    rest = loaded.skin(loaded.skeleton.rest_pose())
    np.testing.assert_allclose(rest, shown_points(window), atol=2e-6)
    (carried,) = load_animations(out, loaded)
    assert {track.path for track in carried.tracks} == {"rotation", "scale", "translation"}


def test_a_usd_export_holds_the_frame_and_carries_the_clip(clip_window, tmp_path, dialogs):
    from pxr import Usd, UsdSkel

    from skeleton_core.io import read_usd, read_usd_animations

    window = clip_window()
    out = tmp_path / "shown.usda"
    assert window.export_mesh(out), dialogs
    stage = Usd.Stage.Open(str(out))
    (skel,) = [p for p in stage.Traverse() if p.IsA(UsdSkel.Skeleton)]
    (animation,) = [UsdSkel.Animation(p) for p in stage.Traverse() if p.IsA(UsdSkel.Animation)]
    # At the default time, the frame on screen: its joints (scales as UsdSkel's half
    # floats) and its morph weights.
    state, rig = window.state, window.state.rig
    shown = state.shown()
    query = UsdSkel.Cache().GetSkelQuery(UsdSkel.Skeleton(skel))
    default = Usd.TimeCode.Default()
    local = np.array(query.ComputeJointLocalTransforms(default)).transpose(0, 2, 1)
    names = list(UsdSkel.Skeleton(skel).GetJointNamesAttr().Get())
    expected = rig.skeleton.local_transforms(shown.pose)
    order = [rig.skeleton.names.index(name) for name in names]
    np.testing.assert_allclose(local, expected[order], atol=2e-3)  # half-float scales
    weights = np.array(animation.GetBlendShapeWeightsAttr().Get(default))
    np.testing.assert_allclose(weights, shown.morph_weights[0], atol=1e-7)
    # Its time samples, the clip's keys: our reader plays them back.
    back = read_usd(out)
    (carried,) = read_usd_animations(out, back)
    assert carried.name == "everything" and (carried.start, carried.end) == (0.0, 1.0)
    assert carried.morph_tracks
    frame = back.skin(
        carried.sample(KEY_TIMES[FRAME]),
        morph_weights=carried.sample_morph_weights(KEY_TIMES[FRAME]),
    )
    np.testing.assert_allclose(frame, shown_points(window), atol=2e-3)


class _RecordingScene(Scene):
    """A Scene that keeps a copy of its skin each time it is shown a pose."""

    shown: ClassVar[list[np.ndarray]] = []

    def show(self, shown) -> None:
        super().show(shown)
        _RecordingScene.shown.append(np.array(self.mesh.points))


class _RecordingClipScene(_RecordingScene, offscreen._ClipScene):
    pass


@pytest.fixture
def recorded(monkeypatch):
    _RecordingScene.shown = []
    monkeypatch.setattr(offscreen, "Scene", _RecordingScene)
    monkeypatch.setattr(offscreen, "_ClipScene", _RecordingClipScene)
    return _RecordingScene.shown


def test_save_image_renders_the_viewports_mesh(clip_window, tmp_path, recorded, dialogs):
    window = clip_window()
    window.state.set_display_mode(DisplayMode.MESH)
    assert window.save_image(tmp_path / "view.png", (64, 48), transparent=False), dialogs
    assert recorded, "the image was rendered from a Scene"
    np.testing.assert_array_equal(recorded[-1], shown_points(window))


def test_movie_frames_and_frame_meshes_equal_the_viewport_at_each_frame(
    clip_window, tmp_path, recorded
):
    window = clip_window()
    state, clip = window.state, window.playback.clip()
    fps = 2.0  # frames at 0, 0.5 and 1 s
    times = offscreen.frame_times(clip, fps)
    np.testing.assert_array_equal(times, KEY_TIMES)
    offscreen.write_frame_images(state, clip, tmp_path / "frames", fps, size=(48, 48))
    rendered = recorded[-len(times) :]
    offscreen.export_frame_meshes(state, clip, tmp_path / "meshes", fps)
    for k, t in enumerate(times):
        window.playback.set_time(t)
        shown = shown_points(window)
        np.testing.assert_array_equal(rendered[k], shown)
        written = read_obj(tmp_path / "meshes" / offscreen.frame_name(k, len(times), ".obj"))
        np.testing.assert_array_equal(written.vertices, shown.astype(np.float64))


def _area_percentiles(rig, points) -> tuple[float, ...]:
    measures = SkinMeasures(rig.rest_points, rig.mesh.faces)
    change = measures.area_change(points)[measures.on_valid_face]
    return tuple(np.percentile(change, report.PERCENTILES))


@pytest.mark.parametrize("method", ["lbs", "dqs"])
def test_the_report_measures_the_viewports_mesh(clip_window, method):
    window = clip_window()
    state = window.state
    state.set_skinning_method(method)
    window.viewport.render_now()
    measured = report.run(state, stream=io.StringIO())
    (entry,) = [m for m in measured.methods if m.method == method]
    expected = _area_percentiles(state.rig, shown_points(window))
    np.testing.assert_array_equal(entry.area_percentiles, expected)
    bare = _area_percentiles(state.rig, state.rig.skin(state.shown_pose(), method=method))
    assert not np.allclose(entry.area_percentiles, bare), "the morph weights change the areas"


def test_a_clips_report_measures_each_frame_as_the_viewport_shows_it(clip_window):
    window = clip_window()
    state, clip = window.state, window.playback.clip()
    measured = report.run(state, clip, fps=2.0, stream=io.StringIO())
    (lbs,) = [m for m in measured.methods if m.method == "lbs"]
    measures = SkinMeasures(state.rig.rest_points, state.rig.mesh.faces)
    for k, t in enumerate(KEY_TIMES):
        window.playback.set_time(t)
        change = measures.area_change(shown_points(window))[measures.on_valid_face]
        assert lbs.per_frame["mean_abs_area_change"][k] == float(np.abs(change).mean())


def test_a_bare_pose_is_measured_with_the_rigs_default_morph_weights(clip_window):
    window = clip_window()
    rig = window.state.rig
    pose = window.state.shown_pose()
    (bare,) = report.measure(rig, [pose], ["lbs"])
    (wrapped,) = report.measure(rig, [ShownPose(pose)], ["lbs"])
    assert bare.area_percentiles == wrapped.area_percentiles


def test_the_bones_on_a_clip_frame_run_between_the_joints_shown(clip_window):
    import reference as ref

    window = clip_window()
    joints = np.asarray(window.viewport.joints.points)
    bones = window.viewport.bones
    pairs = window.viewport.scene.skeleton.boxes
    lengths = np.asarray(bones.point_data["scale"])[:, 0]
    for k, (parent, child) in enumerate(zip(pairs.parents, pairs.children, strict=True)):
        start, end = joints[parent], joints[child]
        np.testing.assert_allclose(bones.points[k], (start + end) / 2, atol=1e-6)
        np.testing.assert_allclose(lengths[k], np.linalg.norm(end - start), atol=1e-6)
        w, x, y, z = bones.point_data["orientation"][k]
        along = ref.quaternion_rotation([x, y, z, w]) @ [1.0, 0.0, 0.0]
        np.testing.assert_allclose(along, (end - start) / lengths[k], atol=1e-6)
    assert not np.allclose(lengths, pairs.lengths, atol=1e-3), "the clip stretches a bone"
