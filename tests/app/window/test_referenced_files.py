"""A file the user did not name (a glTF buffer's URI, a 6.837 rig's sibling) that cannot
be read is reported under the file the user opened: that file, the place in it, then
the cause: ``Model.gltf: buffers[0]: cannot read nothing-here.bin (no such file)``."""

from __future__ import annotations

import errno
import json
import math
import os

import gltf_reference as gref
import numpy as np
import pytest
from gltf_reference import strip_mesh
from weight_rigs import strip_rig, write_rig

from app.cli.main import main
from skeleton_core import RigFormatError, load_animations, load_rig, read_clip, read_pose
from skeleton_core.io import files

NEEDS = "a 6.837 rig is a .skel, an .obj and an .attach side by side"
OPENED = ("one of the others", "base path")


def gltf_with_buffer(folder, uri: str, name: str = "Model.gltf", write_bin: bool = False):
    """The strip rig as a .gltf whose one buffer is the file ``uri`` (written beside it
    when ``write_bin``, else left missing)."""
    builder = gref.Builder()
    gref.chain_document(builder)
    strip_mesh(builder)
    path = builder.write(folder / name)
    document = json.loads(path.read_text())
    document["buffers"][0]["uri"] = uri
    path.write_text(json.dumps(document))
    if write_bin:
        (folder / uri).write_bytes(bytes(builder.blob))
    return path, builder


def exact(path, text: str) -> str:
    return f"{path}: {text}"


def test_a_missing_buffer_file_is_named_under_the_gltf_and_its_buffer(tmp_path):
    path, _ = gltf_with_buffer(tmp_path, "nothing-here.bin")
    with pytest.raises(RigFormatError) as raised:
        load_rig(path)
    reason = "buffers[0]: cannot read nothing-here.bin (no such file)"
    assert str(raised.value) == exact(path, reason)
    assert raised.value.path == str(path)


@pytest.mark.parametrize(
    ("uri", "make", "shown", "cause"),
    [
        ("data%20dir/mesh.bin", None, "data dir/mesh.bin", "no such file"),
        ("parts/", "folder", "parts/", "a folder, not a file"),
        ("parts", "folder", "parts", "a folder, not a file"),
        ("loop.bin", "loop", "loop.bin", "a loop of symbolic links"),
        ("x" * 120 + ".bin", None, "x" * 77 + "...", "no such file"),
    ],
)
def test_each_cause_of_an_unreadable_buffer_is_said(tmp_path, uri, make, shown, cause):
    if make == "folder":
        (tmp_path / "parts").mkdir()
    elif make == "loop":
        os.symlink("loop.bin", tmp_path / "loop.bin")
    path, _ = gltf_with_buffer(tmp_path, uri)
    with pytest.raises(RigFormatError) as raised:
        load_rig(path)
    assert str(raised.value) == exact(path, f"buffers[0]: cannot read {shown} ({cause})")


def refuse_reading(monkeypatch, name: str) -> None:
    """Opening any file called ``name`` fails as an unreadable file does (the tests run
    as root, whom file modes do not stop)."""
    real_open = open

    def guarded(path, *args, **kwargs):
        if os.path.basename(os.fspath(path)) == name:
            raise PermissionError(errno.EACCES, "Permission denied", os.fspath(path))
        return real_open(path, *args, **kwargs)

    monkeypatch.setattr(files, "open", guarded, raising=False)


def test_a_buffer_the_os_will_not_read_says_why(tmp_path, monkeypatch):
    path, _ = gltf_with_buffer(tmp_path, "mesh.bin", write_bin=True)
    refuse_reading(monkeypatch, "mesh.bin")
    with pytest.raises(RigFormatError) as raised:
        load_rig(path)
    assert str(raised.value) == exact(path, "buffers[0]: cannot read mesh.bin (permission denied)")


def test_a_readable_buffer_file_still_loads(tmp_path):
    path, _ = gltf_with_buffer(tmp_path, "mesh.bin", write_bin=True)
    document, buffers = gref.load(path)
    rig = load_rig(path)
    np.testing.assert_allclose(
        rig.skin(rig.skeleton.rest_pose()), gref.skinned_positions(document, buffers, 0), atol=1e-6
    )


def test_a_buffer_file_longer_than_its_byte_length_is_read_up_to_it(tmp_path):
    path, _ = gltf_with_buffer(tmp_path, "mesh.bin", write_bin=True)
    with open(tmp_path / "mesh.bin", "ab") as f:
        f.write(b"\xff" * 4096)  # trailing bytes no view reaches
    rig = load_rig(path)
    document, buffers = gref.load(path)
    np.testing.assert_allclose(
        rig.skin(rig.skeleton.rest_pose()), gref.skinned_positions(document, buffers, 0), atol=1e-6
    )


def test_a_short_buffer_file_is_reported_under_the_gltf(tmp_path):
    path, builder = gltf_with_buffer(tmp_path, "mesh.bin", write_bin=True)
    (tmp_path / "mesh.bin").write_bytes(bytes(builder.blob)[:40])
    with pytest.raises(RigFormatError) as raised:
        load_rig(path)
    assert str(raised.value) == exact(
        path, f"buffers[0]: byteLength is {len(builder.blob)}, but it holds 40 bytes"
    )


def gltf_with_animation_buffer(folder):
    """A .gltf whose mesh is in buffer 0 (a data URI) and whose one animation's keys are
    in buffer 1, the file ``anim.bin``, which is missing."""
    path, _ = gltf_with_buffer(folder, "mesh.bin", write_bin=True)
    document = json.loads(path.read_text())
    keys = np.array([[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, math.sin(0.4), math.cos(0.4)]], "<f4")
    times = np.array([0.0, 1.0], "<f4")
    document["buffers"].append({"uri": "anim.bin", "byteLength": 40})
    views = document["bufferViews"]
    views += [
        {"buffer": 1, "byteOffset": 0, "byteLength": 8},
        {"buffer": 1, "byteOffset": 8, "byteLength": keys.nbytes},
    ]
    accessors = document["accessors"]
    accessors += [
        {"bufferView": len(views) - 2, "componentType": 5126, "count": 2, "type": "SCALAR"},
        {"bufferView": len(views) - 1, "componentType": 5126, "count": 2, "type": "VEC4"},
    ]
    accessors[-2].update(min=[0.0], max=[1.0])
    document["animations"] = [
        {
            "samplers": [{"input": len(accessors) - 2, "output": len(accessors) - 1}],
            "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}],
        }
    ]
    path.write_text(json.dumps(document))
    return path, times.tobytes() + keys.tobytes()


def test_an_animations_missing_buffer_is_named_under_the_gltf(tmp_path):
    path, blob = gltf_with_animation_buffer(tmp_path)
    rig = load_rig(path)  # the mesh does not need buffer 1
    with pytest.raises(RigFormatError) as raised:
        load_animations(path, rig)
    assert str(raised.value) == exact(path, "buffers[1]: cannot read anim.bin (no such file)")
    (tmp_path / "anim.bin").write_bytes(blob)
    (clip,) = load_animations(path, rig)
    assert (clip.start, clip.end) == (0.0, 1.0)


def test_the_window_reports_the_animations_buffer_under_the_gltf(make_window, tmp_path, dialogs):
    path, _ = gltf_with_animation_buffer(tmp_path)
    window = make_window(path)
    assert dialogs == [], "the rig opens"
    assert (
        window.statusBar()
        .currentMessage()
        .endswith(f"; animations not read: {path}: buffers[1]: cannot read anim.bin (no such file)")
    )


def test_the_window_shows_the_gltf_and_its_buffer_when_it_cannot_open(
    make_window, tmp_path, dialogs
):
    window = make_window()
    path, _ = gltf_with_buffer(tmp_path, "nothing-here.bin")
    assert not window.open_rig(path)
    assert dialogs == [
        (
            "critical",
            "Cannot open rig",
            exact(path, "buffers[0]: cannot read nothing-here.bin (no such file)"),
        )
    ]
    dialogs.clear()


def test_the_command_line_shows_the_gltf_and_its_buffer(tmp_path, capsys):
    path, _ = gltf_with_buffer(tmp_path, "nothing-here.bin")
    assert main([str(path), "--export", str(tmp_path / "out.obj")]) == 2
    error = capsys.readouterr().err
    assert error == (
        f"rigscope: error: {path}: buffers[0]: cannot read nothing-here.bin (no such file)\n"
    )
    assert not (tmp_path / "out.obj").exists()


# --- a 6.837 rig's sibling files ------------------------------------------------------


@pytest.fixture
def strip_base(tmp_path):
    return write_rig(tmp_path / "rig", strip_rig())


@pytest.mark.parametrize(
    ("missing", "opened"),
    [
        *((missing, opened) for missing in (".skel", ".obj", ".attach") for opened in OPENED),
        # A folder is opened by its one .skel: without it, see the next test.
        (".obj", "folder"),
        (".attach", "folder"),
    ],
)
def test_a_missing_sibling_is_named_under_the_path_opened(strip_base, missing, opened):
    os.remove(f"{strip_base}{missing}")
    if opened == "base path":
        path = strip_base
    elif opened == "folder":
        path = strip_base.parent
    else:
        other = ".obj" if missing != ".obj" else ".skel"
        path = strip_base.with_suffix(other)
    with pytest.raises(RigFormatError) as raised:
        load_rig(path)
    assert str(raised.value) == exact(path, f"cannot read Strip{missing} (no such file; {NEEDS})")
    assert raised.value.path == str(path)


def test_a_folder_without_a_skel_says_so(strip_base):
    os.remove(f"{strip_base}.skel")
    with pytest.raises(RigFormatError) as raised:
        load_rig(strip_base.parent)
    assert str(raised.value) == exact(
        strip_base.parent, "the folder holds no .skel file; open one of its files"
    )


def test_the_file_opened_missing_is_named_alone(strip_base):
    path = strip_base.parent / "Other.obj"
    with pytest.raises(RigFormatError) as raised:
        load_rig(path)
    assert str(raised.value) == exact(path, "cannot read file (no such file)")


def test_a_sibling_that_is_a_folder_says_so(strip_base):
    os.remove(f"{strip_base}.attach")
    os.mkdir(f"{strip_base}.attach")
    path = strip_base.with_suffix(".obj")
    with pytest.raises(RigFormatError) as raised:
        load_rig(path)
    assert str(raised.value) == exact(
        path, f"cannot read Strip.attach (a folder, not a file; {NEEDS})"
    )


@pytest.mark.parametrize("refused", [".skel", ".obj", ".attach"])
def test_a_sibling_the_os_will_not_read_is_named_under_the_file_opened(
    strip_base, monkeypatch, refused
):
    opened = strip_base.with_suffix(".skel" if refused != ".skel" else ".attach")
    refuse_reading(monkeypatch, f"Strip{refused}")
    with pytest.raises(RigFormatError) as raised:
        load_rig(opened)
    assert str(raised.value) == exact(opened, f"cannot read Strip{refused} (permission denied)")


def test_the_file_opened_unreadable_is_named_alone(strip_base, monkeypatch):
    opened = strip_base.with_suffix(".obj")
    refuse_reading(monkeypatch, "Strip.obj")
    with pytest.raises(RigFormatError) as raised:
        load_rig(opened)
    assert str(raised.value) == exact(opened, "cannot read file (permission denied)")


def test_a_malformed_sibling_is_named_with_its_line(strip_base):
    """The file at fault, and the line: the place an editor opens."""
    attach = f"{strip_base}.attach"
    lines = open(attach).read().splitlines()
    lines[2] = "0.5 oops"
    with open(attach, "w") as f:
        f.write("\n".join(lines) + "\n")
    with pytest.raises(RigFormatError) as raised:
        load_rig(strip_base.with_suffix(".obj"))
    assert str(raised.value).startswith(f"{attach}:3: ")
    assert (raised.value.path, raised.value.line) == (attach, 3)


def test_the_window_and_the_command_line_name_the_file_opened(
    make_window, strip_base, capsys, dialogs
):
    os.remove(f"{strip_base}.attach")
    opened = strip_base.with_suffix(".obj")
    message = exact(opened, f"cannot read Strip.attach (no such file; {NEEDS})")
    assert main([str(opened), "--export", str(strip_base.parent / "out.obj")]) == 2
    assert capsys.readouterr().err == f"rigscope: error: {message}\n"
    window = make_window()
    assert not window.open_rig(opened)
    assert dialogs == [("critical", "Cannot open rig", message)]
    dialogs.clear()


# --- files the user names: pose and clip files ------------------------------------------


@pytest.mark.parametrize("read", [read_pose, read_clip])
def test_a_missing_pose_or_clip_file_is_named(tmp_path, read):
    path = tmp_path / "gone.json"
    with pytest.raises(RigFormatError) as raised:
        read(path, strip_rig().skeleton)
    assert str(raised.value) == exact(path, "cannot read file (no such file)")


# --- recovery files: never named by the user, never a message ---------------------------


def test_an_unreadable_recovery_file_is_passed_over_in_silence(
    make_window, strip_base, monkeypatch, dialogs
):
    from skeleton_core import write_pose

    window = make_window()
    rig_path = strip_base.with_suffix(".obj")
    path = window.recovery.path_for(rig_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_pose(path, strip_rig().skeleton, np.full((strip_rig().num_joints, 3), 20.0))
    refuse_reading(monkeypatch, path.name)
    assert window.open_rig(rig_path)
    assert dialogs == [] and window.undo_stack.count() == 0
    assert not window.state.pose.any()


def test_a_recovery_folder_that_cannot_be_listed_offers_nothing(
    make_window, strip_base, monkeypatch, dialogs
):
    from pathlib import Path

    window = make_window()
    folder = window.recovery.directory
    folder.mkdir(parents=True, exist_ok=True)
    real_iterdir = Path.iterdir

    def guarded(self):
        if self == folder:
            raise PermissionError(errno.EACCES, "Permission denied", str(self))
        return real_iterdir(self)

    monkeypatch.setattr(Path, "iterdir", guarded)
    assert window.open_rig(strip_base.with_suffix(".obj"))
    assert dialogs == []
    assert window.state.rig.name == "Strip"
