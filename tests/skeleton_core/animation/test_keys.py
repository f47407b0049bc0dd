"""Keys of your own: poses at times, slerped between as glTF LINEAR."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

from skeleton_core import KeyedClip, Pose, Skeleton


def skeleton() -> Skeleton:
    rest = Rotation.from_euler("z", [[0], [30], [0]], degrees=True).as_quat()
    return Skeleton([[0, 0, 0], [0, 1, 0], [0, 1, 0]], [-1, 0, 1], rest_rotations=rest)


def pose_of(sk: Skeleton, degrees) -> Pose:
    return sk.pose_from_euler(np.radians(degrees))


def test_keys_stay_sorted_and_a_key_at_the_same_time_replaces():
    sk = skeleton()
    keys = KeyedClip.empty("c", 3)
    keys = keys.set_key(1.0, pose_of(sk, [[0, 0, 0], [10, 0, 0], [0, 0, 0]]))
    keys = keys.set_key(0.0, sk.rest_pose())
    keys = keys.set_key(1.0, pose_of(sk, [[0, 0, 0], [20, 0, 0], [0, 0, 0]]))
    np.testing.assert_array_equal(keys.times, [0.0, 1.0])
    np.testing.assert_allclose(
        Pose(keys.rotations[1]).to_euler(sk)[1], np.radians([20, 0, 0]), atol=1e-12
    )
    assert keys.key_at(1.0) == 1 and keys.key_at(0.5) is None


def test_delete_key_and_immutability():
    sk = skeleton()
    keys = KeyedClip.empty("c", 3).set_key(0.0, sk.rest_pose()).set_key(2.0, sk.rest_pose())
    shorter = keys.delete_key(2.0)
    assert len(keys) == 2 and len(shorter) == 1
    with pytest.raises(KeyError, match="no key at 1 s"):
        keys.delete_key(1.0)
    with pytest.raises(ValueError, match="read-only"):
        keys.times[0] = 5.0


def test_the_clip_slerps_between_keys_and_holds_past_the_ends():
    sk = skeleton()
    a = pose_of(sk, [[0, 0, 0], [0, 0, 0], [0, 0, 0]])
    b = pose_of(sk, [[0, 0, 0], [90, 40, -30], [0, 0, 0]])
    keys = KeyedClip.empty("c", 3).set_key(0.5, a).set_key(1.5, b)
    clip = keys.to_clip(sk)
    assert (clip.start, clip.end) == (0.5, 1.5)
    slerp = Slerp([0.5, 1.5], Rotation.from_quat([a.rotations[1], b.rotations[1]]))
    for t in np.linspace(0.0, 2.0, 21):
        expected = slerp([min(max(t, 0.5), 1.5)])
        ours = Rotation.from_quat(clip.sample(t).rotations[1])
        np.testing.assert_allclose(ours.as_matrix(), expected.as_matrix()[0], atol=1e-9)
        pose = clip.sample(t)
        assert pose.translations is not None
        np.testing.assert_array_equal(pose.translations, sk.offsets)  # rest translations


def test_keys_with_translations_interpolate_them():
    sk = skeleton()
    shift = np.array([2.0, 0.0, 0.0])
    moved = Pose(sk.rest_rotations, translations=sk.offsets + shift)
    keys = (
        KeyedClip.empty("c", 3)
        .set_key(0.0, Pose(sk.rest_rotations, sk.offsets))
        .set_key(1.0, moved)
    )
    np.testing.assert_allclose(keys.to_clip(sk).sample(0.25).translations, sk.offsets + shift / 4)
    with pytest.raises(ValueError, match="all carry translations, or none"):
        keys.set_key(2.0, sk.rest_pose())


def test_an_empty_clip_is_the_rest_pose():
    sk = skeleton()
    clip = KeyedClip.empty("c", 3).to_clip(sk)
    assert clip.duration == 0.0
    assert clip.sample(3.0) == Pose(sk.rest_rotations, sk.offsets, sk.rest_scales)
