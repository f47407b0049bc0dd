"""The FBX fixtures of tests/data/fbx/ and Blender's values for them (see
scripts/make_fbx_fixtures.py): shared by the FBX rig and animation tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np

DATA = Path(__file__).parent / "data" / "fbx"
# Skinned by LBS in Blender; dqs.fbx (Blender's "Preserve Volume", SkinningType
# "DualQuaternion") is tested on its own.
FIXTURES = ("chain", "mixamo", "prop", "shapes")
TOLERANCE = 2e-5  # of the bounding box's diagonal


def blender(name: str) -> dict[str, np.ndarray]:
    with np.load(DATA / f"{name}.npz") as arrays:
        return dict(arrays)


def in_file_space(points: np.ndarray, c: np.ndarray) -> np.ndarray:
    return points @ c[:3, :3].T + c[:3, 3]


def relative_error(ours: np.ndarray, expected: np.ndarray) -> float:
    diagonal = np.linalg.norm(np.ptp(expected, axis=0))
    return float(np.abs(ours - expected).max() / diagonal)
