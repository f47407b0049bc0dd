"""fbx_process: ufbx runs in a child process, whose values come back as arrays, and
whose crash, hang or refusal is a RigFormatError naming the file."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fbx_reference import DATA

from skeleton_core import RigFormatError
from skeleton_core.io import fbx_format, fbx_process

ROOT = Path(__file__).parents[3]


def test_loading_every_fixture_and_its_clips_survives_a_poisoned_heap():
    # glibc fills freed memory with 0xA5 (MALLOC_PERTURB_), so a read of freed memory
    # crashes at once; ufbx in this process crashed so, on every fixture (exit 139).
    script = (
        "import sys\n"
        "from skeleton_core import load_rig\n"
        "from skeleton_core.io import load_animations, load_skeleton_and_clips\n"
        "for _ in range(2):\n"
        "    for path in sys.argv[1:]:\n"
        "        if path.endswith('_clip.fbx'):  # a skeleton and a clip, no mesh\n"
        "            skeleton, clips = load_skeleton_and_clips(path)\n"
        "            print(skeleton.num_joints, len(clips))\n"
        "        else:\n"
        "            rig = load_rig(path)\n"
        "            print(rig.num_vertices, len(load_animations(path, rig)))\n"
    )
    paths = sorted(str(p) for p in DATA.glob("*.fbx"))
    assert any(p.endswith("_clip.fbx") for p in paths) and len(paths) >= 6
    env = {**os.environ, "PYTHONMALLOC": "malloc", "MALLOC_PERTURB_": "165"}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    done = subprocess.run(
        [sys.executable, "-c", script, *paths], capture_output=True, text=True, env=env, timeout=600
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert len(done.stdout.splitlines()) == 2 * len(paths)


@pytest.fixture
def no_worker(monkeypatch):
    """No child yet: the next read starts one (closed again after the test)."""
    fbx_process._close_worker()
    monkeypatch.setattr(fbx_process, "_WORKER", None)
    yield
    fbx_process._close_worker()


def test_one_child_reads_file_after_file_and_a_dead_one_is_replaced(no_worker):
    first = fbx_format.read_fbx(DATA / "chain.fbx")
    child = fbx_process._WORKER.process.pid
    fbx_format.read_fbx(DATA / "prop.fbx")
    assert fbx_process._WORKER.process.pid == child and fbx_process._WORKER.loads == 2
    os.kill(child, 9)  # as a crash between two reads would leave it
    fbx_process._WORKER.process.wait()
    again = fbx_format.read_fbx(DATA / "chain.fbx")
    assert fbx_process._WORKER.process.pid != child
    np.testing.assert_array_equal(again.rest_points, first.rest_points)


def test_a_child_that_has_read_its_share_is_replaced(no_worker, monkeypatch):
    monkeypatch.setattr(fbx_process, "MAX_LOADS", 2)
    pids = []
    for _ in range(5):
        fbx_format.read_fbx(DATA / "chain.fbx")
        pids.append(fbx_process._WORKER.process.pid)
    assert pids[0] == pids[1] != pids[2] == pids[3] != pids[4]


def test_a_crash_of_the_reader_is_a_format_error(tmp_path, monkeypatch, no_worker):
    crasher = tmp_path / "crash.sh"
    crasher.write_text("#!/bin/sh\nkill -SEGV $$\n")
    crasher.chmod(crasher.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setattr(sys, "executable", str(crasher))
    with pytest.raises(RigFormatError, match=r"prop\.fbx: .*crashed on this file \(signal 11\)"):
        fbx_format.read_fbx(DATA / "prop.fbx")


def test_a_reader_that_takes_too_long_is_a_format_error(monkeypatch, no_worker):
    monkeypatch.setattr(fbx_process, "TIMEOUT_SECONDS", 1e-3)
    with pytest.raises(RigFormatError, match=r"chain\.fbx: reading took over"):
        fbx_format.read_fbx(DATA / "chain.fbx")


def test_values_cross_the_pipe_unchanged():
    node = fbx_format.FbxNode("hip", -1, np.eye(4), 2 * np.eye(4), np.arange(16.0).reshape(4, 4))
    value = {"nodes": [node], 3: (np.arange(5, dtype=np.int64), "x", 1.5, None, True)}
    arrays: list[np.ndarray] = []
    back = fbx_process._decode(fbx_process._encode(value, arrays), arrays)
    assert list(back) == ["nodes", 3]
    (got,) = back["nodes"]
    assert isinstance(got, fbx_format.FbxNode) and got.name == "hip" and got.parent == -1
    for field in ("to_parent", "to_world", "geometry"):
        np.testing.assert_array_equal(getattr(got, field), getattr(node, field))
    np.testing.assert_array_equal(back[3][0], value[3][0])
    assert back[3][1:] == ["x", 1.5, None, True]


def test_only_the_fbx_modules_copy_functions_run_in_the_child():
    with pytest.raises(ValueError, match="not an FBX copy function"):
        fbx_process.read_scene(DATA / "chain.fbx", os.path.join)
    with pytest.raises(TypeError, match="not an FBX module"):
        fbx_process._decode({"$class": ["os", "stat_result"], "fields": {}}, [])


def test_arrays_cross_as_raw_bytes_and_a_broken_answer_is_refused():
    arrays = [np.arange(12.0).reshape(3, 4), np.array([True, False]), np.zeros((0, 3), np.int64)]
    tree, back = fbx_process._unpack(fbx_process._pack({"x": [1, "a"]}, arrays))
    assert tree == {"x": [1, "a"]}
    for got, sent in zip(back, arrays, strict=True):
        assert got.dtype == sent.dtype and got.shape == sent.shape and got.flags.writeable
        np.testing.assert_array_equal(got, sent)
    answer = bytearray(fbx_process._pack({}, [np.arange(4.0)]))
    with pytest.raises(ValueError, match="does not fit"):
        fbx_process._unpack(bytes(answer[:-8]))  # one float short
    header = b'{"tree": {}, "arrays": [["|O", [1], 0]]}'
    with pytest.raises(ValueError, match="does not fit"):
        fbx_process._unpack(len(header).to_bytes(8, "little") + header + bytes(8))


def test_a_missing_or_broken_ufbx_is_one_clear_message(tmp_path, monkeypatch, no_worker):
    fake = tmp_path / "ufbx"
    fake.mkdir()
    (fake / "__init__.py").write_text("raise ImportError('built for another Python')\n")
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))  # found before the installed one
    with pytest.raises(RigFormatError) as error:
        fbx_format.read_fbx(DATA / "chain.fbx")
    assert str(error.value).endswith(
        "chain.fbx: reading FBX needs the ufbx package (pip install ufbx): built for another Python"
    )


def test_a_reader_that_cannot_start_is_a_format_error(tmp_path, monkeypatch, no_worker):
    monkeypatch.setattr(sys, "executable", str(tmp_path / "no-python"))
    with pytest.raises(RigFormatError, match=r"chain\.fbx: cannot start the FBX reader"):
        fbx_format.read_fbx(DATA / "chain.fbx")
