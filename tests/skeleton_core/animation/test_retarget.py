"""Retargeting a clip onto another skeleton by joint name, held to a per-joint reference
written from the formula with scipy's Rotation:

    q_t = r_t r_s^-1 q_s,  s_t = rs_t s_s / rs_s,  t_root = o_t + k (t_s - o_s)

k being the ratio of the matched joints' rest bounding-box diagonals (target over
source), both roots here being the skeletons' roots (world space; the reference,
tests.retarget_fixtures.reference, measures them in the root's parent's space)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from skeleton_core import Clip, Skeleton, Track, load_rig
from skeleton_core.animation import match_joints, retarget
from skeleton_core.io import load_skeleton_and_clips
from tests.retarget_fixtures import (
    CHARACTER_JOINTS,
    CLIP_JOINTS,
    animation_only,
    assert_pose_is,
    character,
    reference,
)

SAMPLE_TIMES = np.linspace(-0.2, 1.2, 15)


@pytest.fixture
def files(tmp_path: Path):
    return character(tmp_path / "character.glb"), animation_only(tmp_path / "walk.gltf")


def test_a_skeleton_only_file_gives_its_skeleton_and_clips(files):
    _, walk = files
    source, (clip,) = load_skeleton_and_clips(walk)
    assert source.names == CLIP_JOINTS
    assert clip.name == "walk" and clip.num_joints == 4 and len(clip.tracks) == 6


def test_a_rig_file_gives_its_rigs_skeleton(files):
    rig_path, _ = files
    skeleton, clips = load_skeleton_and_clips(rig_path)
    assert skeleton == load_rig(rig_path).skeleton and clips == []


def test_joints_match_through_the_namespace_prefix(files):
    rig_path, walk = files
    target = load_rig(rig_path).skeleton
    source, _ = load_skeleton_and_clips(walk)
    report = match_joints(source, target)
    named = {(source.names[s], target.names[t]) for s, t in report.pairs}
    assert named == {(f"mixamorig:{n}", n) for n in CHARACTER_JOINTS[:3]}
    assert report.unmatched_source == ("mixamorig:Tail",)
    assert report.unmatched_target == ("Hat",)
    assert report.line() == "matched 3 of 4 joints; unmatched in the clip: mixamorig:Tail"


def test_the_retargeted_clip_is_the_formula_at_every_time(files):
    rig_path, walk = files
    target = load_rig(rig_path).skeleton
    source, (clip,) = load_skeleton_and_clips(walk)
    retargeted, report = retarget(clip, source, target)
    assert (retargeted.start, retargeted.end) == (clip.start, clip.end)
    for t in SAMPLE_TIMES:
        assert_pose_is(retargeted.sample(t), reference(clip, source, target, report.pairs, t))


def test_onto_its_own_skeleton_a_clip_is_unchanged(files):
    _, walk = files
    source, (clip,) = load_skeleton_and_clips(walk)
    same, report = retarget(clip, source, source)
    assert report.matched == 4 and not report.unmatched_source
    for t in SAMPLE_TIMES:
        pose = clip.sample(t)
        assert_pose_is(same.sample(t), (pose.rotations, pose.translations, pose.scales))


@pytest.mark.parametrize("interpolation", ["STEP", "CUBICSPLINE"])
def test_keys_are_mapped_for_every_interpolation(interpolation):
    """Mapping the keys equals mapping the sampled values, between keys too."""
    rng = np.random.default_rng(7)
    rest_s = Rotation.random(2, random_state=1).as_quat()
    rest_t = Rotation.random(2, random_state=2).as_quat()
    source = Skeleton([[0, 0, 0], [0, 1, 0]], [-1, 0], ["a:root", "a:tip"], rest_rotations=rest_s)
    target = Skeleton([[0, 0, 0], [0, 3, 0]], [-1, 0], ["root", "tip"], rest_rotations=rest_t)
    times = np.array([0.0, 0.4, 1.0])
    shape = (3, 3) if interpolation == "CUBICSPLINE" else (3,)
    rotations = Rotation.random(int(np.prod(shape)), random_state=3).as_quat().reshape(*shape, 4)
    translations = rng.normal(size=(*shape, 3))
    tracks = [
        Track(1, "rotation", interpolation, times, rotations),
        Track(0, "translation", interpolation, times, translations),
    ]
    clip = Clip("c", (source.offsets, rest_s, source.rest_scales), tracks)
    retargeted, report = retarget(clip, source, target)
    for t in np.linspace(0.0, 1.0, 11):
        assert_pose_is(retargeted.sample(t), reference(clip, source, target, report.pairs, t))


def test_an_ambiguous_bare_name_matches_nothing():
    source = Skeleton(np.zeros((3, 3)), [-1, 0, 0], ["root", "a:hand", "b:hand"])
    target = Skeleton(np.zeros((2, 3)), [-1, 0], ["root", "hand"])
    report = match_joints(source, target)
    assert report.pairs == ((0, 0),)
    assert report.unmatched_target == ("hand",)
