"""The weights' recovery file: saved CSR arrays come back exactly, and a corrupt or
hostile file is refused before anything of it is used."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest
import scipy.sparse

from app.document.weight_recovery import BadRecoveryFile, read_weights, write_weights

SHAPE = (6, 4)


def sample_weights() -> np.ndarray:
    rng = np.random.default_rng(3)
    weights = rng.random(SHAPE) * (rng.random(SHAPE) > 0.4)
    weights[2] = 0.0  # an empty row
    weights[4, 1] = 1e-300  # tiny, not zero
    return weights


def arrays_of(weights) -> dict[str, np.ndarray]:
    csr = scipy.sparse.csr_array(weights)
    return {
        "indptr": csr.indptr.astype(np.int64),
        "indices": csr.indices.astype(np.int64),
        "data": csr.data.astype(np.float64),
        "shape": np.array(csr.shape, dtype=np.int64),
    }


def save(path, **arrays) -> None:
    with open(path, "wb") as file:
        np.savez(file, **arrays)


@pytest.mark.parametrize("kind", ["dense", "sparse"])
def test_weights_come_back_bit_for_bit(tmp_path, kind):
    weights = sample_weights()
    given = weights if kind == "dense" else scipy.sparse.csc_array(weights)
    path = tmp_path / "w.npz"
    write_weights(path, given)
    read = read_weights(path, SHAPE)
    assert isinstance(read, scipy.sparse.csr_array) and read.shape == SHAPE
    assert read.toarray().tobytes() == weights.tobytes()
    assert read.nnz == np.count_nonzero(weights)  # no explicit zeros were stored


def _broken(name: str) -> dict[str, np.ndarray]:
    arrays = arrays_of(sample_weights())
    if name == "nan":
        arrays["data"][0] = np.nan
    elif name == "infinite":
        arrays["data"][1] = np.inf
    elif name == "negative":
        arrays["data"][0] = -0.1
    elif name == "beyond float32":
        arrays["data"][0] = 1e39
    elif name == "joint out of range":
        arrays["indices"][0] = SHAPE[1]
    elif name == "negative joint":
        arrays["indices"][0] = -1
    elif name == "joints not increasing":
        row = int(np.argmax(np.diff(arrays["indptr"]) >= 2))
        start = arrays["indptr"][row]
        arrays["indices"][start : start + 2] = arrays["indices"][start : start + 2][::-1]
    elif name == "repeated joint":
        row = int(np.argmax(np.diff(arrays["indptr"]) >= 2))
        start = arrays["indptr"][row]
        arrays["indices"][start + 1] = arrays["indices"][start]
    elif name == "indptr decreasing":
        arrays["indptr"][1] = arrays["indptr"][-1]  # then falls back to indptr[2]
    elif name == "indptr past nnz":
        arrays["indptr"][-1] += 1
    elif name == "another shape":
        arrays["shape"] = np.array([SHAPE[0], SHAPE[1] + 1])
    elif name == "float indices":
        arrays["indices"] = arrays["indices"].astype(float)
    elif name == "2-d data":
        arrays["data"] = arrays["data"][:, None]
    elif name == "missing array":
        del arrays["shape"]
    elif name == "extra array":
        arrays["more"] = np.zeros(3)
    elif name == "objects":
        arrays["data"] = np.array([object()] * len(arrays["data"]))
    return arrays


BROKEN = [
    "nan",
    "infinite",
    "negative",
    "beyond float32",
    "joint out of range",
    "negative joint",
    "joints not increasing",
    "repeated joint",
    "indptr decreasing",
    "indptr past nnz",
    "another shape",
    "float indices",
    "2-d data",
    "missing array",
    "extra array",
]


@pytest.mark.parametrize("name", BROKEN)
def test_a_corrupt_file_is_refused(tmp_path, name):
    path = tmp_path / "w.npz"
    save(path, **_broken(name))
    with pytest.raises(BadRecoveryFile):
        read_weights(path, SHAPE)


def test_pickled_objects_are_never_loaded(tmp_path):
    path = tmp_path / "w.npz"
    save(path, **_broken("objects"))  # savez pickles an object array
    with pytest.raises(BadRecoveryFile):
        read_weights(path, SHAPE)


def test_not_a_zip_or_truncated_is_refused(tmp_path):
    path = tmp_path / "w.npz"
    path.write_bytes(b"not an npz at all")
    with pytest.raises(BadRecoveryFile):
        read_weights(path, SHAPE)
    write_weights(path, sample_weights())
    path.write_bytes(path.read_bytes()[:-40])
    with pytest.raises(BadRecoveryFile):
        read_weights(path, SHAPE)
    with pytest.raises(BadRecoveryFile):
        read_weights(tmp_path / "missing.npz", SHAPE)


def test_a_member_larger_than_the_rig_needs_is_refused_before_loading(tmp_path, monkeypatch):
    """A huge array claiming to be the weights is refused from the zip directory."""
    path = tmp_path / "w.npz"
    arrays = arrays_of(sample_weights())
    arrays["data"] = np.zeros(SHAPE[0] * SHAPE[1] + 1000)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    path.write_bytes(buffer.getvalue())
    monkeypatch.setattr(np, "load", lambda *a, **k: pytest.fail("loaded an oversized file"))
    with pytest.raises(BadRecoveryFile, match="larger"):
        read_weights(path, SHAPE)


def test_a_foreign_member_is_refused(tmp_path):
    path = tmp_path / "w.npz"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("indptr.npy", b"")
        archive.writestr("../escape.npy", b"")
    with pytest.raises(BadRecoveryFile, match="unexpected"):
        read_weights(path, SHAPE)


def test_a_pose_edit_does_not_rewrite_unchanged_weights(make_window, models_dir, qtbot):
    window = make_window(models_dir / "Model1")
    window.weights.limit_total(4)
    recovery = window.recovery
    path = recovery.path_for(window.rig_path, suffix="weights.npz")
    qtbot.waitUntil(lambda: (recovery.wait(), path.exists())[1], timeout=5000)
    stamp = path.stat().st_mtime_ns
    pose_file = recovery.path_for(window.rig_path)
    window.select_joint(13)
    window.pose_editing.edit_axis(13, 0, 12.0)
    qtbot.waitUntil(lambda: (recovery.wait(), pose_file.exists())[1], timeout=5000)
    assert path.stat().st_mtime_ns == stamp  # the weights file was left as it was
