"""Pose files: round trips, mapping by name and by index, and every rejection."""

from __future__ import annotations

import json
import os
import tempfile

import numpy as np
import pytest

from skeleton_core import RigFormatError, Skeleton, read_pose, write_pose


@pytest.fixture
def skeleton() -> Skeleton:
    offsets = np.array([[0, 0, 0], [0, 1, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    return Skeleton(offsets, [-1, 0, 1, 1], ["root", "spine", "arm", "head"])


def _write(tmp_path, document) -> str:
    path = tmp_path / "pose.json"
    path.write_text(document if isinstance(document, str) else json.dumps(document))
    return path


def test_round_trip_gives_back_equal_angles(tmp_path, skeleton):
    degrees = np.random.default_rng(3).uniform(-180, 180, (4, 3))
    path = tmp_path / "p.json"
    write_pose(path, skeleton, degrees)
    np.testing.assert_array_equal(read_pose(path, skeleton), degrees)
    document = json.loads(path.read_text())
    assert document["format"] == "rigscope-pose" and document["version"] == 1
    assert document["joint_names"] == list(skeleton.names)


def test_rotations_only_map_by_index(tmp_path, skeleton):
    rotations = [[1, 2, 3], [4, 5, 6], [7, 8, 9], [10, 11, 12]]
    pose = read_pose(_write(tmp_path, {"rotations_deg": rotations}), skeleton)
    np.testing.assert_array_equal(pose, np.array(rotations, dtype=float))


def test_names_in_another_order_map_by_name(tmp_path, skeleton):
    document = {
        "joint_names": ["head", "arm", "spine", "root"],
        "rotations_deg": [[40, 0, 0], [30, 0, 0], [20, 0, 0], [10, 0, 0]],
    }
    pose = read_pose(_write(tmp_path, document), skeleton)
    np.testing.assert_array_equal(pose[:, 0], [10, 20, 30, 40])


def test_names_that_do_not_match_fall_back_to_index(tmp_path, skeleton):
    document = {
        "joint_names": ["a", "b", "c", "d"],
        "rotations_deg": [[1, 0, 0], [2, 0, 0], [3, 0, 0], [4, 0, 0]],
    }
    pose = read_pose(_write(tmp_path, document), skeleton)
    np.testing.assert_array_equal(pose[:, 0], [1, 2, 3, 4])


@pytest.mark.parametrize(
    "document",
    [
        "not json at all",
        "[1, 2, 3]",
        {"format": "something-else", "rotations_deg": [[0, 0, 0]] * 4},
        {"version": 2, "rotations_deg": [[0, 0, 0]] * 4},
        {"joint_names": ["root"]},
        {"rotations_deg": [[0, 0, 0]] * 3},  # wrong count
        {"rotations_deg": [[0, 0, 0]] * 5},
        {"rotations_deg": [[0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]},
        {"rotations_deg": [["a", 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]},
        {"rotations_deg": [[True, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]},
        '{"rotations_deg": [[NaN, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]}',
        '{"rotations_deg": [[Infinity, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]}',
        '{"rotations_deg": [[1e999, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]]}',
        {"rotations_deg": "0 0 0"},
    ],
)
def test_bad_pose_files_raise_rig_format_error_naming_the_file(tmp_path, skeleton, document):
    path = _write(tmp_path, document)
    with pytest.raises(RigFormatError) as caught:
        read_pose(path, skeleton)
    assert str(caught.value).startswith(str(path))


def test_json_syntax_error_reports_its_line(tmp_path, skeleton):
    path = _write(tmp_path, '{\n"rotations_deg": [\n[0, 0, 0],,\n]}')
    with pytest.raises(RigFormatError) as caught:
        read_pose(path, skeleton)
    assert caught.value.line == 3


def test_failed_rename_keeps_the_old_file(tmp_path, skeleton, monkeypatch):
    path = tmp_path / "p.json"
    write_pose(path, skeleton, np.ones((4, 3)))
    before = path.read_bytes()

    def full_disk(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", full_disk)
    with pytest.raises(OSError):
        write_pose(path, skeleton, np.zeros((4, 3)))
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.json"]  # no temp file left


def test_read_only_folder_keeps_the_old_file(tmp_path, skeleton, monkeypatch):
    # A read-only folder refuses the temporary file. (Simulated: CI runs as root,
    # which ignores permission bits.)
    path = tmp_path / "p.json"
    write_pose(path, skeleton, np.ones((4, 3)))
    before = path.read_bytes()

    def read_only(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(tempfile, "mkstemp", read_only)
    with pytest.raises(PermissionError):
        write_pose(path, skeleton, np.zeros((4, 3)))
    assert path.read_bytes() == before
