"""The .skel format: reading its syntax, its errors with file and line, and round trips."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
import reference as ref
from general_rigs import shuffled_trees
from hypothesis import given
from hypothesis import strategies as st

from skeleton_core import RigFormatError, Skeleton, read_skel, write_skel


def write(tmp_path, content: str | bytes, name: str = "rig.skel"):
    path = tmp_path / name
    path.write_bytes(content.encode("utf-8") if isinstance(content, str) else content)
    return path


def expect_error(path, line):
    """read_skel must raise RigFormatError at ``line``, its message prefixed by the place."""
    with pytest.raises(RigFormatError) as info:
        read_skel(path)
    error = info.value
    assert error.path == str(path)
    assert error.line == line
    prefix = f"{path}:{line}:" if line is not None else f"{path}:"
    assert str(error).startswith(prefix + " ")
    if line is None:  # "path:" alone, not "path:<number>:"
        assert not str(error)[len(prefix) :].lstrip()[:1].isdigit()
    return error


# --- reading ------------------------------------------------------------------


def test_reads_offsets_parents_and_default_names(tmp_path):
    path = write(tmp_path, "0.5 0.75 -1 -1\n0 0 0 0\n1 2 3 1\n")
    skel = read_skel(path)
    np.testing.assert_array_equal(skel.offsets, [[0.5, 0.75, -1], [0, 0, 0], [1, 2, 3]])
    np.testing.assert_array_equal(skel.parents, [-1, 0, 1])
    assert tuple(skel.names) == ("joint 0", "joint 1", "joint 2")


def test_the_real_rigs_read(model_base):
    skel = read_skel(f"{model_base}.skel")
    lines = [ln.split() for ln in open(f"{model_base}.skel").read().splitlines() if ln.strip()]
    assert len(skel.parents) == 18
    np.testing.assert_array_equal(skel.offsets, [[float(t) for t in ln[:3]] for ln in lines])
    np.testing.assert_array_equal(skel.parents, [int(ln[3]) for ln in lines])
    assert skel.root == 0


def test_accepts_blank_lines_tabs_crlf_bom_and_float_syntax(tmp_path):
    text = (
        "\ufeff\r\n"
        "  .5\t5.\t1e-3   -1  \r\n"
        "\r\n"
        "\t-0 +2.5E+2 1_0 0\r\n"
        "   \t  \r\n"
        "0.1234567890123456789 -1.5e-300 7 1"
    )
    skel = read_skel(write(tmp_path, text))
    expected = [
        [0.5, 5.0, 1e-3],
        [-0.0, 250.0, 10.0],
        [float("0.1234567890123456789"), -1.5e-300, 7.0],
    ]
    np.testing.assert_array_equal(ref.bits(skel.offsets), ref.bits(expected))
    np.testing.assert_array_equal(skel.parents, [-1, 0, 1])


def test_comments_and_names(tmp_path):
    text = (
        "# a whole-line comment\n"
        "// another one\n"
        "0 0 0 -1 # hip joint\n"
        "\n"
        "1 0 0 0 // knee\n"
        "2 0 0 1\n"
        "3 0 0 2#ankle\n"
        "4 0 0 3 #\n"
        "5 0 0 4   //   toe tip  \n"
    )
    skel = read_skel(write(tmp_path, text))
    assert tuple(skel.names) == ("hip joint", "knee", "joint 2", "ankle", "joint 4", "toe tip")
    np.testing.assert_array_equal(skel.parents, [-1, 0, 1, 2, 3, 4])
    np.testing.assert_array_equal(skel.offsets[:, 0], [0, 1, 2, 3, 4, 5])


def test_parents_may_follow_their_children(tmp_path):
    skel = read_skel(write(tmp_path, "1 0 0 2\n2 0 0 0\n0 0 0 -1\n"))
    np.testing.assert_array_equal(skel.parents, [2, 0, -1])
    assert skel.root == 2
    world = skel.world_transforms(np.zeros((3, 3)))
    np.testing.assert_allclose(world[1, :3, 3], [3, 0, 0])


# --- errors -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("bad_line", "case"),
    [
        ("1 2 3", "three fields"),
        ("1 2 3 0 5", "five fields"),
        ("1 2 3 0 extra # name", "five fields before a comment"),
        ("1", "one field"),
        ("1 abc 3 0", "non-numeric offset"),
        ("1 2 3,0 0", "a comma"),
        ("nan 0 0 0", "NaN"),
        ("0 NaN 0 0", "NaN, capitalised"),
        ("0 0 inf 0", "infinity"),
        ("0 0 -Infinity 0", "minus infinity"),
        ("1e999 0 0 0", "overflow to infinity"),
        ("0 0 0 1.0", "a float parent"),
        ("0 0 0 1e0", "an exponent parent"),
        ("0 0 0 one", "a word parent"),
        ("0 0 0 0.5", "a fractional parent"),
        ("0 0 0 5", "parent out of range"),
        ("0 0 0 -2", "parent below -1"),
        ("0 0 0 99999999999999999999", "parent beyond int64"),
        ("0 0 0 -1", "a second root"),
    ],
)
def test_errors_name_the_line(tmp_path, bad_line, case):
    # Joints 0 and 1 (lines 2 and 3) are fine; the bad one is on line 4.
    text = "# header\n0 0 0 -1\n1 0 0 0\n" + bad_line + "\n2 0 0 1\n"
    expect_error(write(tmp_path, text), 4)


def test_own_parent_names_its_line(tmp_path):
    expect_error(write(tmp_path, "0 0 0 -1\n\n1 0 0 0\n1 0 0 2\n"), 4)


def test_a_second_root_names_the_second_root_line(tmp_path):
    expect_error(write(tmp_path, "0 0 0 1\n0 0 0 -1\n# x\n0 0 0 1\n0 0 0 -1\n"), 5)


def test_a_cycle_names_a_joint_on_it(tmp_path):
    # Joint 0 is the root; joints 2, 3, 4 (lines 4, 5, 6) form a cycle; joint 1 is fine.
    text = "0 0 0 -1\n0 0 0 0\n\n0 0 0 4\n0 0 0 2\n0 0 0 3\n"
    with pytest.raises(RigFormatError) as info:
        read_skel(write(tmp_path, text))
    assert info.value.line in (4, 5, 6)
    assert str(info.value).startswith(f"{tmp_path / 'rig.skel'}:{info.value.line}: ")


def test_no_root_is_an_error(tmp_path):
    path = write(tmp_path, "0 0 0 1\n0 0 0 0\n")
    with pytest.raises(RigFormatError) as info:
        read_skel(path)
    # Every joint is as much at fault as any other: a whole-file error, or one of them.
    assert info.value.line in (None, 1, 2)
    assert info.value.path == str(path)


@pytest.mark.parametrize("content", ["", "\n\n", "# only a comment\n// and another\n", "\ufeff"])
def test_empty_file_is_a_whole_file_error(tmp_path, content):
    expect_error(write(tmp_path, content), None)


def test_missing_file_is_a_whole_file_error(tmp_path):
    expect_error(tmp_path / "nothere.skel", None)


def test_non_utf8_bytes_are_an_error_with_line(tmp_path):
    expect_error(write(tmp_path, b"0 0 0 -1\n0 0 0 0 # caf\xe9\n"), 2)


def test_error_is_a_value_error(tmp_path):
    with pytest.raises(ValueError):
        read_skel(write(tmp_path, "0 0 x -1\n"))


# --- round trips --------------------------------------------------------------

# Names that read back as written: one line, non-empty, no surrounding whitespace.
names_st = st.text(min_size=1, max_size=12).filter(
    lambda s: s == s.strip() and "\n" not in s and "\r" not in s
)


@given(shuffled_trees(max_joints=10), st.data())
def test_write_then_read_round_trips(tree, data):
    _, parents, _ = tree
    count = len(parents)
    finite = st.floats(allow_nan=False, allow_infinity=False)
    offsets = np.array(
        data.draw(st.lists(st.tuples(finite, finite, finite), min_size=count, max_size=count))
    ).reshape(count, 3)
    names = data.draw(st.lists(names_st, min_size=count, max_size=count))
    skel = Skeleton(offsets, parents, names)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "round.skel"
        write_skel(path, skel)
        back = read_skel(path)
    np.testing.assert_array_equal(ref.bits(back.offsets), ref.bits(offsets))
    np.testing.assert_array_equal(back.parents, parents)
    assert tuple(back.names) == tuple(names)


def test_round_trip_with_default_names(tmp_path):
    skel = Skeleton(np.array([[0.1, 0.2, 0.3], [-0.0, 5e-324, 1.7976931348623157e308]]), [-1, 0])
    write_skel(tmp_path / "d.skel", skel)
    back = read_skel(tmp_path / "d.skel")
    np.testing.assert_array_equal(ref.bits(back.offsets), ref.bits(skel.offsets))
    assert tuple(back.names) == ("joint 0", "joint 1")


@pytest.mark.parametrize("name", ["", " padded", "padded ", "two\nlines", "cr\r"])
def test_write_refuses_names_that_would_not_read_back(tmp_path, name):
    skel = Skeleton(np.zeros((2, 3)), [-1, 0], ["root", name])
    with pytest.raises(ValueError):
        write_skel(tmp_path / "n.skel", skel)
    assert not (tmp_path / "n.skel").exists()


def test_write_skel_replaces_atomically(tmp_path):
    path = tmp_path / "r.skel"
    path.write_text("old")
    write_skel(path, Skeleton(np.zeros((1, 3)), [-1], ["only"]))
    assert read_skel(path).names == ("only",)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.skel"]  # no temporary left
