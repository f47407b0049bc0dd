"""Mutated copies of the real 6.837 files: the readers raise RigFormatError or succeed, never
anything else, never hang; and the compiled fast paths agree with the plain readers."""

from __future__ import annotations

import contextlib
import faulthandler
import re
import signal
import tempfile
from functools import cache
from pathlib import Path

import numpy as np
import reference as ref
from hypothesis import given, settings
from hypothesis import strategies as st

from skeleton_core import RigFormatError, load_rig, native, read_attach, read_obj, read_skel
from skeleton_core.io.attach_format import read_attach_plain
from skeleton_core.io.obj_format import read_obj_plain

MODEL_NAMES = ("Model1", "Model2", "Model3", "Model4")
SNIPPET_VERTICES = 120  # small copies keep each example to milliseconds


@contextlib.contextmanager
def deadline(seconds: float):
    """Fail a Python-level hang with TimeoutError; abort the run if a kernel never returns."""

    def expired(signum, frame):
        raise TimeoutError(f"no result within {seconds} s")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    faulthandler.dump_traceback_later(4 * seconds, exit=True)  # a compiled loop ignores signals
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        faulthandler.cancel_dump_traceback_later()


@cache
def real_bytes(folder: Path, model: str, suffix: str) -> bytes:
    return (folder / f"{model}{suffix}").read_bytes()


@cache
def snippet(folder: Path, model: str, suffix: str) -> bytes:
    """The start of a real file: its first vertices (and the real faces among them)."""
    data = real_bytes(folder, model, suffix)
    lines = data.split(b"\n")
    if suffix == ".skel":
        return data
    if suffix == ".attach":
        return b"\n".join(lines[:SNIPPET_VERTICES]) + b"\n"
    vertices = [ln for ln in lines if ln.startswith(b"v ")][:SNIPPET_VERTICES]
    faces = [
        ln
        for ln in lines
        if ln.startswith(b"f ")
        and all(int(c.split(b"/")[0]) <= SNIPPET_VERTICES for c in ln.split()[1:])
    ]
    assert len(faces) > 10
    return b"\n".join(vertices + faces) + b"\n"


JUNK_LINES = [
    b"v",
    b"f",
    b"v 1 2",
    b"f 1 2",
    b"f 0 1 2",
    b"f 1 2 999999",
    b"nan nan nan -1",
    b"0 0 0",
    b"1 2 3 4 5",
    b"-1",
    b"#",
    b"//",
    b"\x00\xff\xfe",
    b"\xef\xbb\xbf",
    b"v 1e999 0 0",
    b"0 0 0 99999999999999999999",
    b"0.5 -0.5",
    b"   ",
    b"\r",
    b"1e39 " * 17,
    b"f -999 1 2",
    b"v#",
    b"f#",
    b"1" * 40,
    b"0 " * 16 + b"nan",
]


@st.composite
def mutations(draw, data: bytes) -> bytes:
    """Up to four edits: truncations, flipped or replaced bytes, junk, deleted lines."""
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(
            st.sampled_from(
                [
                    "truncate",
                    "flip",
                    "replace",
                    "insert_bytes",
                    "insert_line",
                    "delete_line",
                    "duplicate_line",
                ]
            )
        )
        position = draw(st.integers(0, max(len(data) - 1, 0)))
        if kind == "truncate":
            data = data[:position]
        elif kind == "flip" and data:
            bit = 1 << draw(st.integers(0, 7))
            data = data[:position] + bytes([data[position] ^ bit]) + data[position + 1 :]
        elif kind == "replace" and data:
            byte = draw(st.sampled_from(b" \t\r\n#/.-+e0123456789vfnaix\x00\xff"))
            data = data[:position] + bytes([byte]) + data[position + 1 :]
        elif kind == "insert_bytes":
            junk = draw(
                st.binary(min_size=1, max_size=8)
                | st.sampled_from(
                    [b"-", b"e", b".", b"#", b"/", b"\n", b"\r\n", b"e39", b"9" * 30, b"nan"]
                )
            )
            data = data[:position] + junk + data[position:]
        else:
            lines = data.split(b"\n")
            index = draw(st.integers(0, len(lines) - 1))
            if kind == "insert_line":
                lines.insert(index, draw(st.sampled_from(JUNK_LINES)))
            elif kind == "delete_line":
                del lines[index]
            else:
                lines.insert(index, lines[index])
            data = b"\n".join(lines)
    return data


def outcome(function, *args):
    """('ok', result) or ('error', (path, line, message)); any other exception propagates."""
    try:
        return "ok", function(*args)
    except RigFormatError as error:
        return "error", (error.path, error.line, str(error))


def written(folder: str, data: bytes, suffix: str) -> Path:
    path = Path(folder) / f"fuzz{suffix}"
    path.write_bytes(data)
    return path


def draw_mutated(data, folder: Path, suffix: str, full: bool = False) -> bytes:
    model = data.draw(st.sampled_from(MODEL_NAMES))
    base = real_bytes(folder, model, suffix) if full else snippet(folder, model, suffix)
    return data.draw(mutations(base))


def joint_lines(data: bytes) -> int:
    """Lines with any field left once comments are cut: one joint each, if the file reads."""
    text = data.decode("utf-8-sig")
    return sum(1 for line in text.split("\n") if re.split("#|//", line, maxsplit=1)[0].split())


@given(data=st.data())
def test_mutated_skel_raises_only_rig_format_error(models_dir, data):
    mutated = draw_mutated(data, models_dir, ".skel")
    with tempfile.TemporaryDirectory() as folder, deadline(5):
        path = written(folder, mutated, ".skel")
        kind, result = outcome(read_skel, path)
    if kind == "error":
        assert result[0] == str(path)
        assert result[1] is None or 1 <= result[1] <= mutated.count(b"\n") + 1
        assert result[2].startswith(f"{path}:{result[1]}: " if result[1] else f"{path}: ")
    else:
        assert len(result.parents) == joint_lines(mutated)


def compare_obj(path: Path, data: bytes) -> None:
    body = data.removeprefix(b"\xef\xbb\xbf")
    kind, result = outcome(read_obj, path)
    plain_kind, plain = outcome(read_obj_plain, path, body)
    vertices, triangles, ok = native.parse_obj(np.frombuffer(body, dtype=np.uint8))
    if plain_kind == "error":
        assert not ok  # the fast path must never accept what the plain reader rejects
        assert (kind, result) == ("error", plain)
    elif len(plain[0]) == 0:
        assert kind == "error" and result[:2] == (str(path), None)
    else:
        assert kind == "ok"
        np.testing.assert_array_equal(ref.bits(result.vertices), ref.bits(plain[0]))
        np.testing.assert_array_equal(result.faces, plain[1])
        if ok:
            np.testing.assert_array_equal(ref.bits(vertices), ref.bits(plain[0]))
            np.testing.assert_array_equal(triangles, plain[1])
    if kind == "error":
        assert result[0] == str(path)
        assert result[1] is None or 1 <= result[1] <= data.count(b"\n") + 1
        assert result[2].startswith(f"{path}:{result[1]}: " if result[1] else f"{path}: ")


def compare_attach(path: Path, data: bytes, vertices: int | None) -> None:
    body = data.removeprefix(b"\xef\xbb\xbf")
    kind, result = outcome(read_attach, path, 18, vertices)
    plain_kind, plain = outcome(read_attach_plain, path, body, 17)
    rows, ok = native.parse_table(np.frombuffer(body, dtype=np.uint8), 17)
    if plain_kind == "error":
        assert not ok
        assert (kind, result) == ("error", plain)
    elif vertices is not None and len(plain) != vertices:
        assert kind == "error" and result[:2] == (str(path), None)
    else:
        assert kind == "ok"
        np.testing.assert_array_equal(ref.bits(result[:, 1:]), ref.bits(plain))
        np.testing.assert_array_equal(result[:, 0], 0.0)
        if ok:
            np.testing.assert_array_equal(ref.bits(rows), ref.bits(plain))
    if kind == "error":
        assert result[0] == str(path)
        assert result[1] is None or 1 <= result[1] <= data.count(b"\n") + 1
        assert result[2].startswith(f"{path}:{result[1]}: " if result[1] else f"{path}: ")


@given(data=st.data())
def test_mutated_obj_fast_and_plain_agree(models_dir, data):
    mutated = draw_mutated(data, models_dir, ".obj")
    with tempfile.TemporaryDirectory() as folder, deadline(5):
        compare_obj(written(folder, mutated, ".obj"), mutated)


@given(data=st.data(), vertices=st.sampled_from([None, SNIPPET_VERTICES]))
def test_mutated_attach_fast_and_plain_agree(models_dir, data, vertices):
    mutated = draw_mutated(data, models_dir, ".attach")
    with tempfile.TemporaryDirectory() as folder, deadline(5):
        compare_attach(written(folder, mutated, ".attach"), mutated, vertices)


@settings(max_examples=8)
@given(data=st.data())
def test_mutated_full_obj(models_dir, data):
    mutated = draw_mutated(data, models_dir, ".obj", full=True)
    with tempfile.TemporaryDirectory() as folder, deadline(20):
        compare_obj(written(folder, mutated, ".obj"), mutated)


@settings(max_examples=8)
@given(data=st.data())
def test_mutated_full_attach(models_dir, data):
    mutated = draw_mutated(data, models_dir, ".attach", full=True)
    with tempfile.TemporaryDirectory() as folder, deadline(20):
        compare_attach(written(folder, mutated, ".attach"), mutated, 13_336)


@settings(max_examples=10)
@given(suffix=st.sampled_from([".skel", ".obj", ".attach"]), data=st.data())
def test_load_rig_on_a_mutated_file_raises_only_rig_format_error(models_dir, suffix, data):
    model = data.draw(st.sampled_from(MODEL_NAMES))
    mutated = data.draw(mutations(real_bytes(models_dir, model, suffix)))
    with tempfile.TemporaryDirectory() as folder, deadline(20):
        for other in (".skel", ".obj", ".attach"):
            content = mutated if other == suffix else real_bytes(models_dir, model, other)
            (Path(folder) / f"{model}{other}").write_bytes(content)
        kind, result = outcome(load_rig, Path(folder) / model)
    if kind == "error":
        # The mutated file, or the weights that no longer fit its joint or vertex count.
        blamed = Path(result[0])
        assert blamed.parent == Path(folder) and blamed.name in (
            f"{model}{suffix}",
            f"{model}.attach",
        )
        if blamed.suffix == suffix:
            assert result[1] is None or 1 <= result[1] <= mutated.count(b"\n") + 1
    else:
        assert result.weights.shape == (len(result.mesh.vertices), len(result.skeleton.parents))


def test_unmutated_snippets_are_valid_and_take_the_fast_path(models_dir):
    # The fuzz bases themselves parse, on the fast path: mutations start from valid files.
    for model in MODEL_NAMES:
        obj, attach = snippet(models_dir, model, ".obj"), snippet(models_dir, model, ".attach")
        assert native.parse_obj(np.frombuffer(obj, dtype=np.uint8))[2]
        assert native.parse_table(np.frombuffer(attach, dtype=np.uint8), 17)[1]
        with tempfile.TemporaryDirectory() as folder:
            compare_obj(written(folder, obj, ".obj"), obj)
            compare_attach(written(folder, attach, ".attach"), attach, SNIPPET_VERTICES)
            skel = written(folder, snippet(models_dir, model, ".skel"), ".skel")
            assert len(read_skel(skel).parents) == 18
