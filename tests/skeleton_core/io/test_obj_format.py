"""The .obj reader: statements it reads and ignores, errors with lines, the compiled fast
path against the plain reader, and round trips."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
import reference as ref
from float_spellings import float_tokens
from hypothesis import given, settings
from hypothesis import strategies as st

from skeleton_core import Mesh, RigFormatError, native, read_obj, write_obj
from skeleton_core.io.obj_format import read_obj_plain

BOM = b"\xef\xbb\xbf"


def write(folder, content: str | bytes, name: str = "mesh.obj") -> Path:
    path = Path(folder) / name
    path.write_bytes(content.encode() if isinstance(content, str) else content)
    return path


def fast(data: bytes):
    """The compiled reader on the bytes read_obj gives it."""
    return native.parse_obj(np.frombuffer(data.removeprefix(BOM), dtype=np.uint8))


def expect_error(path, line):
    with pytest.raises(RigFormatError) as info:
        read_obj(path)
    error = info.value
    assert (error.path, error.line) == (str(path), line)
    assert str(error).startswith(f"{path}:{line}: " if line is not None else f"{path}: ")
    return error


# --- statements ---------------------------------------------------------------


def test_reads_vertices_in_file_order_and_faces(tmp_path):
    path = write(tmp_path, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n")
    mesh = read_obj(path)
    np.testing.assert_array_equal(mesh.vertices, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    np.testing.assert_array_equal(mesh.faces, [[0, 1, 2], [0, 2, 3]])
    assert mesh.vertices.dtype == np.float64
    assert np.issubdtype(mesh.faces.dtype, np.integer)


def test_optional_w_is_dropped(tmp_path):
    mesh = read_obj(write(tmp_path, "v 1 2 3 0.5\nv 4 5 6 1\nv 7 8 9\nf 1 2 3\n"))
    np.testing.assert_array_equal(mesh.vertices, [[1, 2, 3], [4, 5, 6], [7, 8, 9]])


@pytest.mark.parametrize(
    "face",
    [
        "f 1 2 3",
        "f 1/1 2/2 3/3",
        "f 1//4 2//5 3//6",
        "f 1/1/1 2/2/2 3/3/3",
        "f -3 -2 -1",
        "f -3/1 2//2 -1/3/3",
        "f 1/ 2// 3/9/",
    ],
)
def test_face_corner_forms(tmp_path, face):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n" + face + "\n"
    mesh = read_obj(write(tmp_path, text))
    np.testing.assert_array_equal(mesh.faces, [[0, 1, 2]])


def test_negative_indices_count_back_from_the_vertices_so_far(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -3\nv 5 5 5\nf -1 -2 -3\n"
    mesh = read_obj(write(tmp_path, text))
    np.testing.assert_array_equal(mesh.faces, [[2, 1, 0], [3, 2, 1]])


@pytest.mark.parametrize("corners", [4, 5, 8])
def test_polygons_become_triangle_fans(tmp_path, corners):
    vertices = "".join(f"v {k} {k * k} 0\n" for k in range(corners))
    polygon = list(range(corners))[::-1]  # any order: the fan starts at the first corner
    text = vertices + "f " + " ".join(str(k + 1) for k in polygon) + "\n"
    mesh = read_obj(write(tmp_path, text))
    np.testing.assert_array_equal(mesh.faces, ref.fan_triangles(polygon))


def test_ignored_statements(tmp_path):
    text = (
        "# exported\nmtllib skin.mtl\no Body\ng torso arms\ns 1\nusemtl skin\n"
        "v 0 0 0\nvt 0.5 0.5\nvn 0 0 1\nv 1 0 0\nvp 0.2\nl 1 2\nv 0 1 0\n"
        "s off\nf 1/1/1 2/1/1 3/1/1 # trailing comment\n"
    )
    mesh = read_obj(write(tmp_path, text))
    np.testing.assert_array_equal(mesh.vertices, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    np.testing.assert_array_equal(mesh.faces, [[0, 1, 2]])


def test_faces_may_name_vertices_defined_later(tmp_path):
    mesh = read_obj(write(tmp_path, "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"))
    np.testing.assert_array_equal(mesh.faces, [[0, 1, 2]])


def test_bom_crlf_tabs_and_leading_spaces(tmp_path):
    text = BOM + b"  v\t1\t2\t3\r\n\tv .5 5. -1e-3\r\nv -0 +2 3E2 \r\n f 1 2 3\r\n"
    mesh = read_obj(write(tmp_path, text))
    expected = [[1, 2, 3], [0.5, 5.0, -1e-3], [-0.0, 2, 300]]
    np.testing.assert_array_equal(ref.bits(mesh.vertices), ref.bits(expected))
    np.testing.assert_array_equal(mesh.faces, [[0, 1, 2]])


def test_the_real_rigs_read_on_the_fast_path(model_base):
    data = Path(f"{model_base}.obj").read_bytes()
    mesh = read_obj(f"{model_base}.obj")
    assert mesh.vertices.shape == (13_336, 3)
    assert mesh.faces.shape == (26_668, 3)
    vertices, triangles, ok = fast(data)
    assert ok  # the common grammar must not fall back to the slow reader
    plain_vertices, plain_triangles = read_obj_plain("x", data)
    np.testing.assert_array_equal(ref.bits(vertices), ref.bits(plain_vertices))
    np.testing.assert_array_equal(triangles, plain_triangles)
    np.testing.assert_array_equal(ref.bits(mesh.vertices), ref.bits(plain_vertices))
    np.testing.assert_array_equal(mesh.faces, plain_triangles)
    # Independent spot check against the text itself.
    lines = data.decode().splitlines()
    v_lines = [ln.split() for ln in lines if ln.startswith("v ")]
    f_lines = [ln.split() for ln in lines if ln.startswith("f ")]
    np.testing.assert_array_equal(
        mesh.vertices[[0, -1]], [[float(t) for t in v_lines[k][1:4]] for k in (0, -1)]
    )
    np.testing.assert_array_equal(
        mesh.faces[[0, -1]], [[int(t.split("/")[0]) - 1 for t in f_lines[k][1:]] for k in (0, -1)]
    )


# --- errors -------------------------------------------------------------------

VALID_HEAD = "v 0 0 0\nv 1 0 0\n# c\nv 0 1 0\n"  # lines 1-4; line 5 is the bad one


@pytest.mark.parametrize(
    "bad",
    [
        "v 1 abc 3",
        "v 1 2 3x",
        "v 1,5 2 3",
        "v nan 0 0",
        "v 0 inf 0",
        "v 1e999 0 0",
        "v 1 2",
        "v",
        "v#comment",
        "f 1 2",
        "f",
        "f#comment",
        "f 1",
        "f 0 1 2",
        "f 1 2 0",
        "f 1 2 4",
        "f 1 2 99",
        "f -4 1 2",
        "f 1 2 -9",
        "f 1/2/3/4 2 3",
        "f a 2 3",
        "f 1/x 2 3",
        "f 1.5 2 3",
        "f 1 2 3/-",
    ],
)
def test_errors_name_the_line(tmp_path, bad):
    path = write(tmp_path, VALID_HEAD + bad + "\nf 1 2 3\n")
    expect_error(path, 5)
    data = path.read_bytes()
    with pytest.raises(RigFormatError) as info:
        read_obj_plain(path, data)
    assert info.value.line == 5
    assert not fast(data)[2]  # the fast path never accepts what the plain reader rejects


def test_an_index_outside_the_vertices_is_found_after_reading_them_all(tmp_path):
    # Line 2 references vertex 4, which only line 6 would have defined: there is no line 6.
    expect_error(write(tmp_path, "v 0 0 0\nf 1 2 4\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"), 2)


@pytest.mark.parametrize("content", ["", "# nothing\n", "vn 0 0 1\nvt 0 0\n", "f 1 2 3\n"])
def test_no_vertices_is_an_error(tmp_path, content):
    with pytest.raises(RigFormatError) as info:
        read_obj(write(tmp_path, content))
    assert info.value.path == str(tmp_path / "mesh.obj")


def test_missing_file(tmp_path):
    expect_error(tmp_path / "absent.obj", None)


# --- random files: fast path against plain path --------------------------------

SEPARATORS = [" ", "\t", "  ", " \t ", "\x0b", "\x0c"]
IGNORED = [
    "vn 0 0 1",
    "vt 0.5 0.25",
    "vt 1 2 3",
    "o Body",
    "g group one",
    "s off",
    "s 1",
    "usemtl skin",
    "mtllib model.mtl",
    "l 1 2",
    "# a comment",
    "",
    "   ",
    "vp 0.1",
    "#v 1 2 3",
    "   # indented comment",
    "vertex 1 2 3",
    "fo 1 2 3",
]


@st.composite
def obj_files(draw, simple: bool):
    """(bytes, expected vertices, expected triangles, line of each statement)."""
    kinds = draw(st.lists(st.sampled_from("vvvvffx"), min_size=1, max_size=30))
    if "v" not in kinds:
        kinds.insert(0, "v")
    total = kinds.count("v")
    sep = st.sampled_from(SEPARATORS)
    lines, vertices, triangles = [], [], []
    for kind in kinds:
        lead = draw(st.sampled_from(["", " ", "\t", "  "]))
        tail = draw(st.sampled_from(["", " ", "\t"]))
        if not simple and draw(st.booleans()):
            tail += draw(st.sampled_from(["# note", " # v 1 2 3", "#"]))
        if kind == "v":
            tokens = [draw(float_tokens(simple)) for _ in range(draw(st.sampled_from([3, 3, 4])))]
            vertices.append([float(t) for t in tokens[:3]])
            body = "v" + "".join(draw(sep) + t for t in tokens)
        elif kind == "f":
            polygon, corners = [], []
            for _ in range(draw(st.integers(3, 6))):
                vertex = draw(st.integers(0, total - 1))
                if vertex < len(vertices) and draw(st.booleans()):
                    index = str(vertex - len(vertices))  # relative: -1 is the latest
                else:
                    index = str(vertex + 1)
                form = draw(st.sampled_from(["{}", "{}/{}", "{}//{}", "{}/{}/{}"]))
                extra = [str(draw(st.integers(1, 50))) for _ in range(form.count("{}") - 1)]
                corners.append(form.format(index, *extra))
                polygon.append(vertex)
            triangles.extend(ref.fan_triangles(polygon))
            body = "f" + "".join(draw(sep) + c for c in corners)
        else:
            body = draw(st.sampled_from(IGNORED))
        lines.append(lead + body + tail)
    endings = [draw(st.sampled_from(["\n", "\r\n"])) for _ in lines]
    if draw(st.booleans()):
        endings[-1] = ""
    text = "".join(line + end for line, end in zip(lines, endings, strict=True)).encode()
    if draw(st.booleans()):
        text = BOM + text
    return text, np.array(vertices).reshape(-1, 3), np.array(triangles).reshape(-1, 3), lines


def check_valid(data: bytes, vertices, triangles, must_be_fast: bool) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = write(folder, data)
        mesh = read_obj(path)
        plain_vertices, plain_triangles = read_obj_plain(path, data.removeprefix(BOM))
    np.testing.assert_array_equal(ref.bits(mesh.vertices), ref.bits(vertices))
    np.testing.assert_array_equal(mesh.faces, triangles)
    np.testing.assert_array_equal(ref.bits(plain_vertices), ref.bits(vertices))
    np.testing.assert_array_equal(plain_triangles, triangles)
    fast_vertices, fast_triangles, ok = fast(data)
    if must_be_fast:
        assert ok
    if ok:
        np.testing.assert_array_equal(ref.bits(fast_vertices), ref.bits(vertices))
        np.testing.assert_array_equal(fast_triangles, triangles)


@given(obj_files(simple=True))
def test_fast_and_plain_agree_on_plain_grammar(case):
    data, vertices, triangles, _ = case
    check_valid(data, vertices, triangles, must_be_fast=True)


@given(obj_files(simple=False))
def test_fast_and_plain_agree_on_any_valid_file(case):
    data, vertices, triangles, _ = case
    check_valid(data, vertices, triangles, must_be_fast=False)


BAD_LINES = [
    "v 1 abc 3",
    "v 1 2 3x",
    "v 0x10 1 2",
    "v 1 2",
    "v",
    "v#c",
    "v 1",
    "v nan 0 0",
    "v 0 -inf 0",
    "v 1e999 0 0",
    "v 1 2 3 nan",
    "f 1 2",
    "f",
    "f#c",
    "f 1",
    "f 0 1 1",
    "f 1 -0 1",
    "f 1/2/3/4 1 1",
    "f 1/a 1 1",
    "f a 1 1",
    "f 1 1 1x",
    "f 1 1 {over}",
    "f {before} 1 1",
    "f 1 1 1/-",
    "f 1 1 1/1/x",
    "f 1 1 --1",
]


@pytest.mark.parametrize("bad", BAD_LINES)
@settings(max_examples=6)
@given(case=obj_files(simple=True), data=st.data())
def test_fast_and_plain_reject_the_same_line(case, bad, data):
    _, _, _, lines = case
    position = data.draw(st.integers(0, len(lines)))
    before = sum(1 for line in lines[:position] if line.split()[:1] == ["v"])
    total = sum(1 for line in lines if line.split()[:1] == ["v"])
    bad = bad.format(over=total + 1, before=-(before + 1))
    broken = [*lines[:position], bad, *lines[position:]]
    ending = data.draw(st.sampled_from(["\n", "\r\n"]))
    text = ending.join(broken).encode()
    with tempfile.TemporaryDirectory() as folder:
        path = write(folder, text)
        with pytest.raises(RigFormatError) as by_reader:
            read_obj(path)
        with pytest.raises(RigFormatError) as by_plain:
            read_obj_plain(path, text)
    assert not fast(text)[2]
    assert (by_reader.value.path, by_reader.value.line) == (str(path), position + 1)
    assert (by_plain.value.path, by_plain.value.line) == (str(path), position + 1)
    assert str(by_reader.value) == str(by_plain.value)


# --- round trips --------------------------------------------------------------


@st.composite
def meshes(draw):
    count = draw(st.integers(1, 30))
    finite = st.floats(allow_nan=False, allow_infinity=False)
    vertices = draw(st.lists(st.tuples(finite, finite, finite), min_size=count, max_size=count))
    index = st.integers(0, count - 1)
    faces = draw(st.lists(st.tuples(index, index, index), max_size=40))
    return Mesh(np.array(vertices).reshape(-1, 3), np.array(faces, dtype=np.int64).reshape(-1, 3))


@given(meshes())
def test_write_then_read_round_trips(mesh):
    with tempfile.TemporaryDirectory() as folder:
        write_obj(Path(folder) / "m.obj", mesh)
        back = read_obj(Path(folder) / "m.obj")
    np.testing.assert_array_equal(ref.bits(back.vertices), ref.bits(mesh.vertices))
    np.testing.assert_array_equal(back.faces, mesh.faces)
    assert back == mesh


def test_round_trip_of_a_real_rig(model_base, tmp_path):
    mesh = read_obj(f"{model_base}.obj")
    write_obj(tmp_path / "copy.obj", mesh)
    back = read_obj(tmp_path / "copy.obj")
    np.testing.assert_array_equal(ref.bits(back.vertices), ref.bits(mesh.vertices))
    np.testing.assert_array_equal(back.faces, mesh.faces)
