"""Clips sample as glTF defines: STEP, LINEAR (slerp on the shorter arc) and CUBICSPLINE."""

from __future__ import annotations

import numpy as np
import pytest
from gltf_reference import hermite
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation, Slerp

from skeleton_core import Clip, Track

REST = (np.zeros((3, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (3, 1)), np.ones((3, 3)))


def random_times(rng, count):
    return np.cumsum(rng.uniform(0.05, 0.5, size=count)) + rng.uniform(0, 1)


@given(st.integers(0, 2**31), st.integers(1, 6))
def test_linear_translations_and_slerped_rotations(seed, keys):
    rng = np.random.default_rng(seed)
    times = random_times(rng, keys)
    translations = rng.normal(size=(keys, 3))
    rotations = Rotation.random(keys, random_state=seed).as_quat()
    rotations[rng.random(keys) < 0.5] *= -1  # either sign of each key: the same rotation
    clip = Clip(
        "c",
        REST,
        [
            Track(1, "translation", "LINEAR", times, translations),
            Track(2, "rotation", "LINEAR", times, rotations),
        ],
    )
    queries = np.linspace(times[0] - 0.3, times[-1] + 0.3, 41)
    poses = clip.sample_many(queries)
    expected_t = np.column_stack([np.interp(queries, times, translations[:, c]) for c in range(3)])
    np.testing.assert_allclose(poses.translations[:, 1], expected_t, atol=1e-12)
    if keys > 1:
        inside = np.clip(queries, times[0], times[-1])
        expected_r = Slerp(times, Rotation.from_quat(rotations))(inside)
    else:
        expected_r = Rotation.from_quat(np.repeat(rotations, len(queries), axis=0))
    ours = Rotation.from_quat(poses.rotations[:, 2])
    np.testing.assert_allclose(ours.as_matrix(), expected_r.as_matrix(), atol=1e-9)
    # Untouched joints and paths keep the rest values.
    np.testing.assert_array_equal(poses.translations[:, 0], 0.0)
    np.testing.assert_array_equal(poses.scales, 1.0)
    np.testing.assert_array_equal(poses.rotations[:, 0], [[0.0, 0.0, 0.0, 1.0]] * len(queries))


def test_step_holds_each_key_until_the_next():
    times = np.array([1.0, 2.0, 4.0])
    values = np.array([[1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]])
    clip = Clip("c", REST, [Track(0, "scale", "STEP", times, values)])
    for t, x in ((0.0, 1.0), (1.0, 1.0), (1.99, 1.0), (2.0, 2.0), (3.9, 2.0), (4.0, 3.0), (9, 3.0)):
        assert clip.sample(t).scales[0, 0] == x, t


@given(st.integers(0, 2**31), st.sampled_from(["translation", "rotation"]))
def test_cubic_splines_follow_the_hermite_formula(seed, path):
    rng = np.random.default_rng(seed)
    times = random_times(rng, 4)
    width = 4 if path == "rotation" else 3
    keys = rng.normal(size=(4, 3, width))
    if path == "rotation":
        keys[:, 1] /= np.linalg.norm(keys[:, 1], axis=1, keepdims=True)
    clip = Clip("c", REST, [Track(1, path, "CUBICSPLINE", times, keys)])
    for t in np.linspace(times[0] - 0.2, times[-1] + 0.2, 23):
        expected = hermite(times, keys, t)
        if path == "rotation":
            expected = expected / np.linalg.norm(expected)
            np.testing.assert_allclose(clip.sample(t).rotations[1], expected, atol=1e-12)
        else:
            np.testing.assert_allclose(clip.sample(t).translations[1], expected, atol=1e-12)


def test_tracks_have_their_own_times_and_the_clip_spans_them_all():
    a = Track(0, "translation", "LINEAR", np.array([0.5, 1.0]), np.zeros((2, 3)))
    moves = np.array([[0.0, 0, 0], [3.0, 0, 0]])
    b = Track(1, "translation", "LINEAR", np.array([0.0, 3.0]), moves)
    clip = Clip("c", REST, [a, b])
    assert (clip.start, clip.end, clip.duration) == (0.0, 3.0, 3.0)
    np.testing.assert_allclose(clip.sample(1.5).translations[1], [1.5, 0, 0])


def test_sample_many_equals_sample():
    rng = np.random.default_rng(1)
    times = random_times(rng, 5)
    tracks = [
        Track(0, "rotation", "LINEAR", times, Rotation.random(5, random_state=2).as_quat()),
        Track(1, "scale", "STEP", times, rng.uniform(0.5, 2, size=(5, 3))),
        Track(2, "translation", "CUBICSPLINE", times, rng.normal(size=(5, 3, 3))),
    ]
    clip = Clip("c", REST, tracks)
    queries = rng.uniform(times[0] - 1, times[-1] + 1, size=17)
    many = clip.sample_many(queries)
    for k, t in enumerate(queries):
        one = clip.sample(t)
        np.testing.assert_array_equal(one.rotations, many.rotations[k])
        np.testing.assert_array_equal(one.translations, many.translations[k])
        np.testing.assert_array_equal(one.scales, many.scales[k])


@pytest.mark.parametrize(
    ("track", "match"),
    [
        (Track(5, "scale", "STEP", np.array([0.0]), np.ones((1, 3))), "joint 5"),
        (Track(0, "scale", "STEP", np.array([1.0, 1.0]), np.ones((2, 3))), "increase strictly"),
        (Track(0, "scale", "LINEAR", np.array([0.0]), np.ones((1, 4))), "shape"),
        (Track(0, "weights", "LINEAR", np.array([0.0]), np.ones((1, 3))), "unknown track"),
    ],
)
def test_bad_tracks_are_refused(track, match):
    with pytest.raises(ValueError, match=match):
        Clip("c", REST, [track])
