"""6.837 rigs with known weight faults, written beside the test, for the window's weight
tests: Model1's skeleton and skin with one stray weight (an island of one joint); and
the helpers those tests share (triggering a menu action, comparing weights bit for bit)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from skeleton_core import load_rig
from skeleton_core.io.attach_format import write_attach

STRAY_JOINT = 17
STRAY_WEIGHT = 0.3


def dense(weights) -> np.ndarray:
    """(N, J) float64 of dense or scipy.sparse weights."""
    return weights.toarray() if hasattr(weights, "toarray") else np.asarray(weights, dtype=float)


def far_vertex(rig, joint: int) -> int:
    """The vertex farthest from the centroid of ``joint``'s weighted vertices among those
    it has no weight on: a weight there is an island of ``joint``."""
    weights = dense(rig.weights)
    points = rig.mesh.vertices
    centroid = points[weights[:, joint] > 0].mean(axis=0)
    distance = np.linalg.norm(points - centroid, axis=1)
    distance[weights[:, joint] > 0] = -1.0
    return int(np.argmax(distance))


def write_stray_rig(models_dir: Path, folder: Path, name: str = "Stray") -> tuple[Path, int]:
    """Model1 as ``folder/name.{skel,obj,attach}`` with joint STRAY_JOINT given weight
    STRAY_WEIGHT on one far vertex (that row rescaled to sum to 1). Returns the base path
    and the vertex."""
    source = models_dir / "Model1"
    folder.mkdir(parents=True, exist_ok=True)
    base = folder / name
    for suffix in (".skel", ".obj"):
        shutil.copyfile(source.with_suffix(suffix), base.with_suffix(suffix))
    rig = load_rig(source)
    vertex = far_vertex(rig, STRAY_JOINT)
    weights = dense(rig.weights)
    weights[vertex, STRAY_JOINT] = STRAY_WEIGHT
    weights[vertex] /= weights[vertex].sum()
    write_attach(base.with_suffix(".attach"), weights)
    return base, vertex


def trigger(window, slot: str) -> None:
    """Trigger the Weights menu's action calling ``slot``, as a click would."""
    action = next(qt for spec, qt in window.menu_actions.items() if spec.slot == slot)
    action.trigger()


def skin_arrays(rig) -> dict[str, np.ndarray]:
    """Copies of the kernels' weight arrays of ``rig``."""
    skin = rig.skin_weights
    arrays = {"table_offsets": skin.table_offsets, "weights": skin.weights}
    if skin.indptr is not None:
        arrays["indptr"] = skin.indptr
    return {name: np.array(array) for name, array in arrays.items()}


def assert_same_bits(a: np.ndarray, b: np.ndarray) -> None:
    assert a.dtype == b.dtype and a.shape == b.shape
    assert a.tobytes() == b.tobytes()


def assert_csr_equal(matrix, expected) -> None:
    """Two canonical CSR matrices hold the same entries, bit for bit."""
    for name in ("indptr", "indices", "data"):
        np.testing.assert_array_equal(getattr(matrix, name), getattr(expected, name))
    assert matrix.shape == expected.shape
