"""File → Export Movie…'s dialog: a clip written under a progress dialog, or cancelled
with nothing written."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest

from app import movie_dialog
from app.state import ViewerState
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
