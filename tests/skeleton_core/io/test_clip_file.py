"""rigscope-clip files: round trips, joints by name, clear errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from skeleton_core import KeyedClip, RigFormatError, Skeleton, read_clip, write_clip


def skeleton(names=("root", "hip", "knee")) -> Skeleton:
    return Skeleton([[0, 0, 0], [0, 1, 0], [0, 1, 0]], [-1, 0, 1], names=list(names))


def keyed(sk: Skeleton) -> KeyedClip:
    rng = np.random.default_rng(0)
    keys = KeyedClip.empty("walk", 3)
    for t in (0.0, 0.4, 1.0):
        keys = keys.set_key(t, sk.pose_from_euler(rng.uniform(-1, 1, size=(3, 3))))
    return keys


def test_a_clip_round_trips(tmp_path):
    sk = skeleton()
    keys = keyed(sk)
    write_clip(tmp_path / "walk.json", sk, keys)
    assert read_clip(tmp_path / "walk.json", sk) == keys


def test_joints_match_by_name_in_a_reordered_skeleton(tmp_path):
    sk = skeleton()
    keys = keyed(sk)
    write_clip(tmp_path / "walk.json", sk, keys)
    document = json.loads((tmp_path / "walk.json").read_text())
    document["joint_names"] = document["joint_names"][::-1]
    document["rotations"] = [key[::-1] for key in document["rotations"]]
    (tmp_path / "walk.json").write_text(json.dumps(document))
    np.testing.assert_array_equal(read_clip(tmp_path / "walk.json", sk).rotations, keys.rotations)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("not json", "not valid JSON"),
        ('{"format": "rigscope-pose"}', "'format' must be 'rigscope-clip'"),
        ('{"format": "rigscope-clip", "times": [0]}', "no 'rotations' list"),
        ('{"format": "rigscope-clip", "times": [0, 0], "rotations": [[[0,0,0,1]]]}', "shape"),
        (
            '{"format": "rigscope-clip", "times": [1, 0], "rotations": '
            "[[[0,0,0,1],[0,0,0,1],[0,0,0,1]],[[0,0,0,1],[0,0,0,1],[0,0,0,1]]]}",
            "increase strictly",
        ),
        ('{"format": "rigscope-clip", "times": [NaN], "rotations": []}', "NaN"),
        (
            '{"format": "rigscope-clip", "times": [0], "rotations": [[[0,0,0,1],[0,0,0,1]]]}',
            "keys of 2 joints for a skeleton of 3",
        ),
        (
            '{"format": "rigscope-clip", "times": [0], "rotations": '
            "[[[0,0,0,2],[0,0,0,1],[0,0,0,1]]]}",
            "unit quaternion",
        ),
    ],
)
def test_bad_clip_files_name_the_file(tmp_path, text, match):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(RigFormatError, match=match) as error:
        read_clip(path, skeleton())
    assert str(error.value).startswith(str(path))


def test_a_failed_save_keeps_the_old_file(tmp_path, monkeypatch):
    sk = skeleton()
    path = tmp_path / "walk.json"
    write_clip(path, sk, keyed(sk))
    before = path.read_bytes()

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr("skeleton_core.io.files.os.replace", broken)
    with pytest.raises(OSError):
        write_clip(path, sk, KeyedClip.empty("other", 3))
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["walk.json"]
