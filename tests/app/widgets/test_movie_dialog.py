"""File → Export Movie…'s dialog: a clip written under a progress dialog, or cancelled
with nothing written."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from app.model.state import ViewerState
from app.widgets import movie_dialog
from skeleton_core import KeyedClip, load_rig


@pytest.fixture
def state_and_clip(models_dir):
    rig = load_rig(models_dir / "Model1")
    state = ViewerState()
    state.set_rig(rig)
    skeleton = rig.skeleton
    angles = np.zeros((2, skeleton.num_joints, 3))
    angles[1, 13] = (0, 0, 1.0)
    rotations = np.stack([skeleton.pose_from_euler(a).rotations for a in angles])
    return state, KeyedClip("bend", [0.0, 0.5], rotations).to_clip(skeleton)


def test_the_movie_is_written_with_progress(qtbot, state_and_clip, tmp_path):
    state, clip = state_and_clip
    out = tmp_path / "bend.gif"
    assert movie_dialog.export_movie(None, state, clip, out, fps=6, size=(48, 40))
    assert iio.imread(out, index=None).shape == (4, 40, 48, 3)


def test_cancel_writes_nothing(qtbot, monkeypatch, state_and_clip, tmp_path):
    from PySide6 import QtWidgets

    state, clip = state_and_clip
    monkeypatch.setattr(QtWidgets.QProgressDialog, "wasCanceled", lambda self: True)
    assert not movie_dialog.export_movie(
        None, state, clip, tmp_path / "x.gif", fps=6, size=(48, 40)
    )
    assert list(tmp_path.iterdir()) == []


def test_file_export_movie_writes_the_active_clip(make_window, gltf_dir, tmp_path, monkeypatch):
    from app.widgets import movie_dialog

    window = make_window(gltf_dir / "SimpleSkin.gltf")
    window.playback.set_active(1)  # the file's own animation
    out = tmp_path / "clip.gif"
    monkeypatch.setattr(movie_dialog, "ask_movie_path", lambda parent, suggested: str(out))
    seen = {}

    def export(parent, state, clip, path, size):
        seen.update(clip=clip, size=size)
        Path(path).write_bytes(b"GIF89a")
        return True

    monkeypatch.setattr(movie_dialog, "export_movie", export)
    window.exports.choose_movie()
    assert out.is_file()
    assert seen["clip"] is window.playback.clip()
    assert all(side % 2 == 0 for side in seen["size"])
