"""The .attach reader: layout, errors with lines, fast path against plain path, round trips."""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

import numpy as np
import pytest
import reference as ref
import scipy.sparse
from float_spellings import float_tokens
from hypothesis import given, settings
from hypothesis import strategies as st

from skeleton_core import RigFormatError, native, read_attach, write_attach
from skeleton_core.io.attach_format import read_attach_plain

BOM = b"\xef\xbb\xbf"


def write(folder, content: str | bytes, name: str = "w.attach") -> Path:
    path = Path(folder) / name
    path.write_bytes(content.encode() if isinstance(content, str) else content)
    return path


def fast(data: bytes, columns: int):
    return native.parse_table(np.frombuffer(data.removeprefix(BOM), dtype=np.uint8), columns)


def expect_error(path, line, num_joints, num_vertices=None):
    with pytest.raises(RigFormatError) as info:
        read_attach(path, num_joints, num_vertices)
    error = info.value
    assert (error.path, error.line) == (str(path), line)
    prefix = f"{path}:{line}: " if line is not None else f"{path}: "
    assert str(error).startswith(prefix)
    return str(error)[len(prefix) :]


# --- reading ------------------------------------------------------------------


def test_layout_root_column_zero(tmp_path):
    weights = read_attach(write(tmp_path, "0.25 0.75 0\n0 0 1\n1 0 0\n0.5 0.25 0.125\n"), 4)
    assert weights.dtype == np.float64
    np.testing.assert_array_equal(
        weights, [[0, 0.25, 0.75, 0], [0, 0, 0, 1], [0, 1, 0, 0], [0, 0.5, 0.25, 0.125]]
    )


def test_rows_need_not_sum_to_one(tmp_path):
    weights = read_attach(write(tmp_path, "0.3 0.3\n0 0\n2 5\n"), 3, 3)
    np.testing.assert_array_equal(weights[:, 1:], [[0.3, 0.3], [0, 0], [2, 5]])


def test_blank_lines_crlf_tabs_bom_and_float_syntax(tmp_path):
    text = BOM + b"\r\n  .5\t5.\r\n\r\n1e-3 -0\r\n\t+0.25   1E+0 \r\n"
    weights = read_attach(write(tmp_path, text), 3, 3)
    expected = [[0, 0.5, 5.0], [0, 1e-3, -0.0], [0, 0.25, 1.0]]
    np.testing.assert_array_equal(ref.bits(weights), ref.bits(expected))


def test_num_vertices_is_optional(tmp_path):
    assert read_attach(write(tmp_path, "1\n1\n1\n1\n1\n"), 2).shape == (5, 2)


def test_the_real_rigs_read_on_the_fast_path(model_base):
    data = Path(f"{model_base}.attach").read_bytes()
    weights = read_attach(f"{model_base}.attach", 18, 13_336)
    assert weights.shape == (13_336, 18)
    np.testing.assert_array_equal(weights[:, 0], 0.0)
    rows, ok = fast(data, 17)
    assert ok
    plain = read_attach_plain("x", data, 17)
    np.testing.assert_array_equal(ref.bits(rows), ref.bits(plain))
    np.testing.assert_array_equal(ref.bits(weights[:, 1:]), ref.bits(plain))
    first, last = data.decode().splitlines()[0], data.decode().splitlines()[-1]
    np.testing.assert_array_equal(weights[0, 1:], [float(t) for t in first.split()])
    np.testing.assert_array_equal(weights[-1, 1:], [float(t) for t in last.split()])
    # The README: rows sum to 1 within about 4e-4.
    assert np.abs(weights.sum(axis=1) - 1).max() < 5e-4


# --- errors -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("bad", "why"),
    [
        ("0.5 0.5", "too few columns"),
        ("0.5 0.25 0.25 0", "too many columns"),
        ("0.5", "one column"),
        ("0.5 -0.25 0.75", "negative"),
        ("0.5 0.5 -1e-300", "tiny negative"),
        ("nan 0.5 0.5", "NaN"),
        ("0.5 NaN 0.5", "NaN capitalised"),
        ("0.5 0.5 inf", "infinity"),
        ("0.5 0.5 1e999", "overflow"),
        ("0.5 abc 0.5", "a word"),
        ("0.5 0.5x 0", "a trailing letter"),
        ("0.5,0.5 0 0", "a comma"),
        ("1/2 0 0", "a fraction"),
    ],
)
def test_errors_name_the_line(tmp_path, bad, why):
    path = write(tmp_path, "0 0 1\n\n0.5 0.5 0\n" + bad + "\n1 0 0\n")
    message = expect_error(path, 4, 4, 4)
    data = path.read_bytes()
    with pytest.raises(RigFormatError) as info:
        read_attach_plain(path, data, 3)
    assert info.value.line == 4
    assert not fast(data, 3)[1]
    if "columns" in why:
        assert re.search(r"\b3\b", message), message  # says how many were expected


def test_wrong_row_count_is_a_whole_file_error_naming_both_counts(tmp_path):
    path = write(tmp_path, "1 0\n0 1\n0.5 0.5\n")
    for vertices in (2, 4, 7):
        message = expect_error(path, None, 3, vertices)
        assert re.search(r"\b3\b", message), message
        assert re.search(rf"\b{vertices}\b", message), message


def test_empty_file_with_vertices_expected(tmp_path):
    message = expect_error(write(tmp_path, ""), None, 3, 5)
    assert re.search(r"\b0\b", message) and re.search(r"\b5\b", message), message


def test_missing_file(tmp_path):
    expect_error(tmp_path / "gone.attach", None, 3)


def test_a_one_joint_skeleton_cannot_be_weighted(tmp_path):
    with pytest.raises(RigFormatError):
        read_attach(write(tmp_path, "\n"), 1)


# --- random files: fast path against plain path --------------------------------


@st.composite
def attach_files(draw, simple: bool):
    """(bytes, columns, expected (R, columns) rows, the text of each line)."""
    columns = draw(st.integers(1, 6))
    rows, lines = [], []
    for _ in range(draw(st.integers(0, 15))):
        if draw(st.integers(0, 5)) == 0:
            lines.append(draw(st.sampled_from(["", "  ", "\t", " \t "])))
            continue
        tokens = [draw(float_tokens(simple)).lstrip("-") for _ in range(columns)]
        rows.append([float(t) for t in tokens])
        seps = [draw(st.sampled_from([" ", "\t", "  ", "\x0b"])) for _ in range(columns - 1)]
        body = tokens[0] + "".join(s + t for s, t in zip(seps, tokens[1:], strict=True))
        lead = draw(st.sampled_from(["", " ", "\t"]))
        tail = draw(st.sampled_from(["", " ", "\t"]))
        if not simple and draw(st.booleans()):
            tail += draw(st.sampled_from(["# note", " # 1 2 3", "#"]))
        lines.append(lead + body + tail)
    if not simple and draw(st.booleans()):
        lines.insert(draw(st.integers(0, len(lines))), "# a comment line")
    endings = [draw(st.sampled_from(["\n", "\r\n"])) for _ in lines]
    if endings and draw(st.booleans()):
        endings[-1] = ""
    text = "".join(line + end for line, end in zip(lines, endings, strict=True)).encode()
    if draw(st.booleans()):
        text = BOM + text
    return text, columns, np.array(rows, dtype=float).reshape(-1, columns), lines


def check_valid(data, columns, rows, must_be_fast):
    with tempfile.TemporaryDirectory() as folder:
        path = write(folder, data)
        weights = read_attach(path, columns + 1, len(rows))
        plain = read_attach_plain(path, data.removeprefix(BOM), columns)
    assert weights.shape == (len(rows), columns + 1)
    np.testing.assert_array_equal(ref.bits(weights[:, 0]), ref.bits(np.zeros(len(rows))))
    np.testing.assert_array_equal(ref.bits(weights[:, 1:]), ref.bits(rows))
    np.testing.assert_array_equal(ref.bits(plain), ref.bits(rows))
    fast_rows, ok = fast(data, columns)
    if must_be_fast:
        assert ok
    if ok:
        np.testing.assert_array_equal(ref.bits(fast_rows), ref.bits(rows))


@given(attach_files(simple=True))
def test_fast_and_plain_agree_on_plain_grammar(case):
    data, columns, rows, _ = case
    check_valid(data, columns, rows, must_be_fast=True)


@given(attach_files(simple=False))
def test_fast_and_plain_agree_on_any_valid_file(case):
    data, columns, rows, _ = case
    check_valid(data, columns, rows, must_be_fast=False)


BAD_ROWS = [
    "{few}",
    "{many}",
    "-{one}",
    "-1e-9 {rest}",
    "nan {rest}",
    "NaN {rest}",
    "inf {rest}",
    "1e999 {rest}",
    "abc {rest}",
    "0.5x {rest}",
    "- {rest}",
    ". {rest}",
    "1e {rest}",
    "1e+ {rest}",
    "0x1 {rest}",
    "1..5 {rest}",
    "1e5.5 {rest}",
    "++1 {rest}",
]


@pytest.mark.parametrize("bad", BAD_ROWS)
@settings(max_examples=6)
@given(case=attach_files(simple=True), data=st.data())
def test_fast_and_plain_reject_the_same_line(case, bad, data):
    _, columns, _, lines = case
    position = data.draw(st.integers(0, len(lines)))
    bad = bad.format(
        few=" ".join(["0.5"] * (columns - 1)) if columns > 1 else "",
        many=" ".join(["0.5"] * (columns + 1)),
        one=" ".join(["0.5"] * columns),
        rest=" ".join(["0"] * (columns - 1)),
    )
    if not bad.split():
        bad = "0 0"  # one column expected, two given
    broken = [*lines[:position], bad, *lines[position:]]
    text = data.draw(st.sampled_from(["\n", "\r\n"])).join(broken).encode()
    with tempfile.TemporaryDirectory() as folder:
        path = write(folder, text)
        with pytest.raises(RigFormatError) as by_reader:
            read_attach(path, columns + 1)
        with pytest.raises(RigFormatError) as by_plain:
            read_attach_plain(path, text, columns)
    assert not fast(text, columns)[1]
    assert (by_reader.value.path, by_reader.value.line) == (str(path), position + 1)
    assert (by_plain.value.path, by_plain.value.line) == (str(path), position + 1)
    assert str(by_reader.value) == str(by_plain.value)


# --- round trips --------------------------------------------------------------


@st.composite
def weight_matrices(draw):
    count = draw(st.integers(1, 20))
    joints = draw(st.integers(2, 7))
    value = st.one_of(st.just(0.0), st.floats(0, 1), st.floats(0, 1e300), st.just(5e-324))
    rows = draw(
        st.lists(
            st.lists(value, min_size=joints - 1, max_size=joints - 1),
            min_size=count,
            max_size=count,
        )
    )
    weights = np.zeros((count, joints))
    weights[:, 1:] = rows
    return weights


@given(weight_matrices(), st.sampled_from(["dense", "csr", "csc", "coo"]))
def test_write_then_read_round_trips(weights, kind):
    given_weights = weights if kind == "dense" else getattr(scipy.sparse, f"{kind}_array")(weights)
    with tempfile.TemporaryDirectory() as folder:
        write_attach(Path(folder) / "w.attach", given_weights)
        back = read_attach(Path(folder) / "w.attach", weights.shape[1], len(weights))
    np.testing.assert_array_equal(ref.bits(back), ref.bits(weights))


def test_round_trip_of_a_real_rig(model_base, tmp_path):
    weights = read_attach(f"{model_base}.attach", 18, 13_336)
    write_attach(tmp_path / "copy.attach", weights)
    back = read_attach(tmp_path / "copy.attach", 18, 13_336)
    np.testing.assert_array_equal(ref.bits(back), ref.bits(weights))


def test_write_refuses_root_weights(tmp_path):
    weights = np.array([[0.5, 0.5], [0.0, 1.0]])
    for given_weights in (weights, scipy.sparse.csr_array(weights)):
        with pytest.raises(ValueError):
            write_attach(tmp_path / "w.attach", given_weights)
    assert not (tmp_path / "w.attach").exists()


# --- the writer, for repaired weights -------------------------------------------------


def test_a_rig_and_its_repaired_weights_round_trip_exactly(model_base, tmp_path):
    from skeleton_core import load_rig
    from skeleton_core.weights import clean, limit_total

    rig = load_rig(model_base)
    write_attach(tmp_path / "rig.attach", rig)
    back = read_attach(tmp_path / "rig.attach", rig.num_joints, rig.num_vertices)
    np.testing.assert_array_equal(ref.bits(back), ref.bits(np.asarray(rig.weights)))
    repaired = limit_total(clean(rig, 1e-3).weights, 4).weights
    write_attach(tmp_path / "repaired.attach", rig.with_weights(repaired))
    back = read_attach(tmp_path / "repaired.attach", rig.num_joints, rig.num_vertices)
    np.testing.assert_array_equal(ref.bits(back), ref.bits(repaired.toarray()))
    # One line per vertex, the root column left out.
    lines = (tmp_path / "repaired.attach").read_text().splitlines()
    assert len(lines) == rig.num_vertices
    assert all(len(line.split()) == rig.num_joints - 1 for line in lines)


def test_the_writer_says_why_it_refuses(tmp_path):
    from skeleton_core import Mesh, Rig, Skeleton

    weights = np.array([[0.5, 0.5], [0.0, 1.0], [0.25, 0.75]])
    with pytest.raises(
        ValueError, match=r"root joint has weight on 2 vertices; \.attach has no root"
    ):
        write_attach(tmp_path / "w.attach", weights)
    with pytest.raises(ValueError, match="on 1 vertex;"):
        write_attach(tmp_path / "w.attach", weights[:2])
    for bad in (np.nan, -0.5, np.inf):
        unsound = np.array([[0.0, 1.0], [0.0, bad]])
        with pytest.raises(ValueError, match="1 weight rows hold negative or non-finite"):
            write_attach(tmp_path / "w.attach", unsound)
    # A rig whose root is joint 1: the format's column 0 would not be its root.
    skeleton = Skeleton([[0, 1, 0], [0, 0, 0]], [1, -1])
    rig = Rig(skeleton, Mesh(np.zeros((1, 3)), np.zeros((0, 3))), [[1.0, 0.0]])
    with pytest.raises(ValueError, match=r"root joint is joint 1; \.attach needs it to be joint 0"):
        write_attach(tmp_path / "w.attach", rig)
    assert list(tmp_path.iterdir()) == []  # nothing written, no temporary file left
