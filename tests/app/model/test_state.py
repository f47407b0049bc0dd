"""ViewerState: the Qt-free model of what is shown (rig, pose in radians, selection, mode)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from handmade_rigs import carrier_rig
from real_rigs import cached_rig

from app.model.state import (
    COLORMAPS,
    PREVIOUS_WEIGHTS,
    DisplayMode,
    ViewerState,
    to_degrees,
    to_radians,
)
from skeleton_core import Rig


@pytest.fixture
def rig(models_dir: Path) -> Rig:
    return cached_rig(str(models_dir / "Model1"))


class Recorder:
    """Counts every emission of the state's events, with what each carries (the new
    value; ``weights`` carries the new rig)."""

    def __init__(self, state: ViewerState) -> None:
        self.calls: list[tuple[str, tuple]] = []
        state.events.connect(self._record)

    def _record(self, info) -> None:
        self.calls.append((info.signal.name, info.args[:1]))

    def names(self) -> list[str]:
        return [name for name, _ in self.calls]

    def clear(self) -> None:
        self.calls.clear()


@pytest.fixture
def state(rig: Rig) -> ViewerState:
    state = ViewerState()
    state.set_rig(rig)
    return state


def test_a_new_state_has_no_rig_and_shows_both():
    state = ViewerState()
    assert state.rig is None
    assert state.pose.shape == (0, 3)
    assert state.display_mode is DisplayMode.BOTH
    assert state.colormap in COLORMAPS


def test_set_rig_starts_in_bind_pose_with_the_roots_first_child_selected(model_base):
    rig = cached_rig(str(model_base))
    state = ViewerState()
    recorder = Recorder(state)
    state.set_rig(rig)
    assert state.rig is rig
    np.testing.assert_array_equal(state.pose, np.zeros((rig.num_joints, 3)))
    root = int(np.flatnonzero(rig.skeleton.parents == -1)[0])
    first_child = min(np.flatnonzero(rig.skeleton.parents == root))
    assert state.selected_joint == first_child
    assert recorder.names() == ["rig", "selected_joint"]
    assert recorder.calls[1][1] == (first_child,)


def test_set_rig_skips_nodes_that_are_not_joints_of_the_skin():
    """Under glTF's Z_UP and Armature nodes, the first joint with weights is selected."""
    rig = carrier_rig()
    assert not rig.skeleton.is_joint[:2].any()
    state = ViewerState()
    state.set_rig(rig)
    assert state.selected_joint == rig.skeleton.names.index("hip")


def test_pose_is_a_read_only_radian_array(state, rig):
    pose = state.pose
    assert pose.shape == (rig.num_joints, 3)
    assert pose.dtype == np.float64
    with pytest.raises(ValueError):
        pose[0, 0] = 1.0


def test_set_rotation_degrees_converts_once_to_radians(state):
    recorder = Recorder(state)
    state.set_rotation_degrees(13, [90.0, -45.0, 180.0])
    np.testing.assert_allclose(state.pose[13], [np.pi / 2, -np.pi / 4, np.pi])
    np.testing.assert_allclose(state.rotation_degrees(13), [90.0, -45.0, 180.0])
    assert np.count_nonzero(state.pose) == 3
    assert recorder.names() == ["pose"]
    np.testing.assert_allclose(state.pose_degrees()[13], [90.0, -45.0, 180.0])


def test_earlier_pose_views_keep_the_old_pose(state):
    before = state.pose
    state.set_rotation(5, [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(before, np.zeros_like(before))
    np.testing.assert_array_equal(state.pose[5], [0.1, 0.2, 0.3])


def test_unchanged_values_emit_nothing(state):
    state.set_rotation(5, [0.1, 0.2, 0.3])
    recorder = Recorder(state)
    state.set_rotation(5, [0.1, 0.2, 0.3])
    state.set_pose(state.pose.copy())
    state.select_joint(state.selected_joint)
    state.set_display_mode(state.display_mode)
    state.set_colormap(state.colormap)
    assert recorder.calls == []


def test_set_pose_validates_shape_and_finiteness(state, rig):
    recorder = Recorder(state)
    with pytest.raises(ValueError):
        state.set_pose(np.zeros((rig.num_joints + 1, 3)))
    bad = np.zeros((rig.num_joints, 3))
    bad[3, 1] = np.nan
    with pytest.raises(ValueError):
        state.set_pose(bad)
    with pytest.raises(ValueError):
        state.set_rotation(3, [0.0, np.inf, 0.0])
    np.testing.assert_array_equal(state.pose, np.zeros((rig.num_joints, 3)))
    assert recorder.calls == []
    pose = np.random.default_rng(0).uniform(-1, 1, (rig.num_joints, 3))
    state.set_pose(pose)
    np.testing.assert_array_equal(state.pose, pose)
    assert recorder.names() == ["pose"]
    pose[0, 0] = 9.0  # the state keeps its own copy
    assert state.pose[0, 0] != 9.0


def test_select_joint_checks_the_range_and_emits_the_index(state, rig):
    recorder = Recorder(state)
    state.select_joint(rig.num_joints - 1)
    assert state.selected_joint == rig.num_joints - 1
    assert recorder.calls == [("selected_joint", (rig.num_joints - 1,))]
    for bad in (-1, rig.num_joints):
        with pytest.raises(IndexError):
            state.select_joint(bad)
    assert state.selected_joint == rig.num_joints - 1


def test_display_mode_accepts_members_and_values(state):
    recorder = Recorder(state)
    state.set_display_mode("weights")
    assert state.display_mode is DisplayMode.WEIGHTS
    state.set_display_mode(DisplayMode.DOMINANT)
    assert state.display_mode is DisplayMode.DOMINANT
    with pytest.raises(ValueError):
        state.set_display_mode("nope")
    assert recorder.calls == [
        ("display_mode", (DisplayMode.WEIGHTS,)),
        ("display_mode", (DisplayMode.DOMINANT,)),
    ]


def test_display_modes_say_what_they_show():
    shows = {mode: (mode.shows_skeleton, mode.shows_mesh) for mode in DisplayMode}
    assert shows == {
        DisplayMode.SKELETON: (True, False),
        DisplayMode.MESH: (False, True),
        DisplayMode.BOTH: (True, True),
        DisplayMode.WEIGHTS: (False, True),
        DisplayMode.DOMINANT: (False, True),
        DisplayMode.DIFFERENCE: (False, True),
        DisplayMode.AREA_CHANGE: (False, True),
    }
    labels = [mode.label for mode in DisplayMode]
    assert labels == [
        "Skeleton",
        "Mesh",
        "Mesh + skeleton",
        "Weights",
        "Dominant joint",
        "Difference",
        "Area change",
    ]


def test_colormaps_are_checked(state):
    assert COLORMAPS[0] == "viridis", "a perceptually uniform map by default"
    recorder = Recorder(state)
    state.set_colormap("magma")
    assert state.colormap == "magma"
    with pytest.raises(ValueError):
        state.set_colormap("jet")
    assert state.colormap == "magma"
    assert recorder.calls == [("colormap", ("magma",))]


def test_degree_radian_conversions_round_trip():
    degrees = np.array([[-180.0, -90.0, 0.0], [45.0, 90.0, 180.0]])
    np.testing.assert_allclose(to_radians(degrees), degrees * np.pi / 180.0)
    np.testing.assert_allclose(to_degrees(to_radians(degrees)), degrees)
    assert to_radians(30).dtype == np.float64


def test_a_second_rig_resets_pose_and_selection(state, models_dir):
    state.set_rotation(13, [0.3, 0.2, 0.1])
    state.select_joint(16)
    other = cached_rig(str(models_dir / "Model2"))
    state.set_rig(other)
    assert state.rig is other
    np.testing.assert_array_equal(state.pose, np.zeros((other.num_joints, 3)))
    root = int(np.flatnonzero(other.skeleton.parents == -1)[0])
    assert state.selected_joint == min(np.flatnonzero(other.skeleton.parents == root))


# --- the fields are evented properties ---------------------------------------------

CHANGES = [  # (property, value assigned, signal, what the signal carries)
    ("selected_joint", 7, "selected_joint", 7),
    ("display_mode", DisplayMode.WEIGHTS, "display_mode", DisplayMode.WEIGHTS),
    ("display_mode", "dominant", "display_mode", DisplayMode.DOMINANT),
    ("colormap", "magma", "colormap", "magma"),
    ("skinning_method", "dqs", "skinning_method", "dqs"),
    ("skinning_method", "cor", "skinning_method", "cor"),
    ("reference_method", "cor", "reference_method", "cor"),
]


@pytest.mark.parametrize(("name", "value", "signal", "emitted"), CHANGES)
def test_assigning_a_property_emits_its_signal_once(state, name, value, signal, emitted):
    recorder = Recorder(state)
    setattr(state, name, value)
    assert getattr(state, name) == emitted
    assert recorder.calls == [(signal, (emitted,))]


def test_assigning_a_numpy_joint_index_selects_that_joint(state):
    recorder = Recorder(state)
    state.selected_joint = np.int64(4)
    assert state.selected_joint == 4 and type(state.selected_joint) is int
    assert recorder.calls == [("selected_joint", (4,))]


@pytest.mark.parametrize(
    "name", ["selected_joint", "display_mode", "colormap", "skinning_method", "reference_method"]
)
def test_assigning_the_same_value_emits_nothing(state, name):
    recorder = Recorder(state)
    setattr(state, name, getattr(state, name))
    assert recorder.calls == []


def test_assigning_a_display_mode_by_value_when_it_is_shown_emits_nothing(state):
    state.display_mode = DisplayMode.MESH
    recorder = Recorder(state)
    state.display_mode = "mesh"
    assert recorder.calls == []


@pytest.mark.parametrize(
    ("name", "bad", "error"),
    [
        ("selected_joint", -1, IndexError),
        ("selected_joint", 18, IndexError),  # Model1 has 18 joints, 0..17
        ("selected_joint", 2.0, TypeError),
        ("selected_joint", "3", TypeError),
        ("selected_joint", True, TypeError),
        ("selected_joint", None, TypeError),
        ("display_mode", "nope", ValueError),
        ("display_mode", None, ValueError),
        ("colormap", "jet", ValueError),
        ("colormap", None, ValueError),
        ("skinning_method", "LBS", ValueError),
        ("skinning_method", "blend", ValueError),
        ("skinning_method", None, ValueError),
        ("reference_method", "nope", ValueError),
    ],
)
def test_bad_values_raise_and_emit_nothing(state, name, bad, error):
    before = getattr(state, name)
    recorder = Recorder(state)
    with pytest.raises(error):
        setattr(state, name, bad)
    assert getattr(state, name) == before
    assert recorder.calls == []


def test_rig_and_pose_cannot_be_assigned(state, models_dir):
    rig, pose = state.rig, state.pose.copy()
    other = cached_rig(str(models_dir / "Model2"))
    recorder = Recorder(state)
    with pytest.raises(AttributeError):
        state.rig = other
    with pytest.raises(AttributeError):
        state.pose = np.zeros_like(pose)
    assert state.rig is rig
    np.testing.assert_array_equal(state.pose, pose)
    assert recorder.calls == []


def test_set_rig_refuses_a_non_rig_and_changes_nothing(state):
    rig = state.rig
    recorder = Recorder(state)
    with pytest.raises((AttributeError, TypeError)):
        state.set_rig(None)
    assert state.rig is rig and state.num_joints == rig.num_joints
    assert recorder.calls == []


def test_skinning_methods_default_to_lbs_and_survive_another_rig(state, models_dir):
    assert (state.skinning_method, state.reference_method) == ("lbs", "lbs")
    state.skinning_method = "cor"
    state.reference_method = "dqs"
    state.set_rig(cached_rig(str(models_dir / "Model2")))
    assert (state.skinning_method, state.reference_method) == ("cor", "dqs")


def test_an_unknown_method_names_the_known_ones(state):
    with pytest.raises(ValueError, match="choose from lbs, dqs, cor"):
        state.set_skinning_method("nope")


# --- one evented model: every field, highlighted vertices, the pose's parts ------------

EVERY_FIELD = [  # (field, a value other than the default, what is stored)
    ("selected_joint", 7, 7),
    ("display_mode", "area-change", DisplayMode.AREA_CHANGE),
    ("colormap", "cividis", "cividis"),
    ("up_axis", "z", "z"),
    ("skinning_method", "dqs", "dqs"),
    ("reference_method", "cor", "cor"),
]


@pytest.mark.parametrize(("name", "value", "stored"), EVERY_FIELD)
def test_assigning_a_field_emits_its_event_exactly_once_with_new_and_old(
    state, name, value, stored
):
    old = getattr(state, name)
    seen = []
    getattr(state.events, name).connect(lambda new, before: seen.append((new, before)))
    everything = Recorder(state)
    setattr(state, name, value)
    setattr(state, name, value)  # the same again: nothing
    assert getattr(state, name) == stored
    assert seen == [(stored, old)]
    assert everything.calls == [(name, (stored,))]


def test_the_state_declares_one_event_per_field_and_the_weights():
    assert set(ViewerState().events) == {
        "rig",
        "pose",
        "selected_joint",
        "display_mode",
        "colormap",
        "up_axis",
        "skinning_method",
        "reference_method",
        "highlighted_vertices",
        "previous_rig",
        "weights",
    }


def test_highlighted_vertices_are_sorted_unique_read_only_and_checked(state, rig):
    recorder = Recorder(state)
    state.highlighted_vertices = [40, 3, 40, 7]
    vertices = state.highlighted_vertices
    assert vertices.tolist() == [3, 7, 40] and vertices.dtype == np.int64
    with pytest.raises(ValueError):
        vertices[0] = 1
    state.highlighted_vertices = np.array([7, 3, 40])  # the same set: nothing
    assert recorder.names() == ["highlighted_vertices"]
    for bad in ([-1], [rig.num_vertices]):
        with pytest.raises(ValueError, match="vertices of the skin shown"):
            state.highlighted_vertices = bad
    assert state.highlighted_vertices.tolist() == [3, 7, 40]
    assert recorder.names() == ["highlighted_vertices"]


def test_another_rig_clears_the_highlighted_vertices(state, models_dir):
    state.highlighted_vertices = [1, 2]
    recorder = Recorder(state)
    state.set_rig(cached_rig(str(models_dir / "Model2")))
    assert len(state.highlighted_vertices) == 0
    assert recorder.names() == ["rig", "selected_joint", "highlighted_vertices"]


def test_a_sampled_pose_and_its_morph_weights_are_one_pose_event(state, rig):
    recorder = Recorder(state)
    sampled = rig.skeleton.pose_from_euler(np.full((rig.num_joints, 3), 0.2))
    state.set_base_pose(sampled)
    assert recorder.names() == ["pose"]
    assert state.base_pose is sampled
    np.testing.assert_allclose(state.pose, 0.2, atol=1e-12)
    state.set_base_pose(sampled)  # the same again: nothing
    state.set_base_pose(None)  # dropped, the angles kept: one event
    assert recorder.names() == ["pose", "pose"]
    assert state.base_pose is None
    with pytest.raises(AttributeError):
        state.base_pose = sampled
    with pytest.raises(AttributeError):
        state.morph_weights = {}


def test_other_weights_are_one_weights_event_and_no_rig_event(state, rig):
    recorder = Recorder(state)
    repaired = Rig(rig.skeleton, rig.mesh, rig.weights, name=rig.name)
    state.set_weights_rig(repaired)
    state.set_weights_rig(repaired)
    assert state.rig is repaired
    assert recorder.calls == [("weights", (repaired,))]


def test_the_rig_before_a_weight_change_is_kept_for_the_difference_map(state, rig):
    assert state.previous_rig is None
    recorder = Recorder(state)
    repaired = Rig(rig.skeleton, rig.mesh, rig.weights, name=rig.name)
    state.set_weights_rig(repaired, previous=rig)
    assert state.rig is repaired and state.previous_rig is rig
    assert recorder.calls == [("weights", (repaired,)), ("previous_rig", (rig,))]
    recorder.clear()
    state.set_weights_rig(rig, previous=repaired)  # an undo: compared with what it undid
    assert state.previous_rig is repaired
    recorder.clear()
    stroke = Rig(rig.skeleton, rig.mesh, rig.weights, name=rig.name)
    state.set_weights_rig(stroke)  # a stroke's live step keeps it
    assert state.previous_rig is repaired and recorder.names() == ["weights"]
    state.reference_method = PREVIOUS_WEIGHTS
    assert state.reference_method == "previous"
    with pytest.raises(ValueError, match="own skeleton and mesh"):
        state.set_weights_rig(rig, previous=carrier_rig())
    assert state.previous_rig is repaired
    state.set_rig(rig)  # another rig (or the same, again): nothing before it
    assert state.previous_rig is None


def test_display_modes_say_whether_they_are_maps():
    maps = {mode for mode in DisplayMode if mode.is_map}
    assert maps == {DisplayMode.DIFFERENCE, DisplayMode.AREA_CHANGE}
    coloured = {mode for mode in DisplayMode if mode.colours_skin}
    assert coloured == maps | {DisplayMode.WEIGHTS, DisplayMode.DOMINANT}
    scaled = {mode for mode in DisplayMode if mode.has_scale}
    assert scaled == maps | {DisplayMode.WEIGHTS}
