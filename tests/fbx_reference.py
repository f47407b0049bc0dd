"""The Blender fixtures of tests/data/fbx/ and tests/data/usd/ and Blender's values for
them (see scripts/make_blender_fixtures.py): shared by the FBX and USD rig and animation
tests. Each character's .npz holds ``C`` (4, 4), Blender world -> the file's world,
and Blender's evaluated world vertices of each mesh object (``rest/<object>``,
``anim/<k>/<object>`` at ``frames[k]``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

DATA = Path(__file__).parent / "data" / "fbx"
USD_DATA = Path(__file__).parent / "data" / "usd"
# The characters, each written by Blender as FBX and USD: the 6.837 Model1 decimated,
# Mixamo's layout, a chain with props (and the chain alone).
USD_FILES = {
    "chain": "chain.usda",
    "model1_small": "model1_small.usdc",
    "mixamo": "mixamo.usda",
    "prop": "prop.usda",
}
# The FBX fixtures skinned by LBS in Blender: the characters and a shape-keyed ribbon;
# dqs.fbx (Blender's "Preserve Volume", SkinningType "DualQuaternion") is tested alone.
FIXTURES = (*USD_FILES, "shapes")
TOLERANCE = 2e-5  # of the bounding box's diagonal


def blender(name: str, folder: Path = DATA) -> dict[str, np.ndarray]:
    with np.load(folder / f"{name}.npz") as arrays:
        return dict(arrays)


def in_file_space(points: np.ndarray, c: np.ndarray) -> np.ndarray:
    return points @ c[:3, :3].T + c[:3, 3]


def relative_error(ours: np.ndarray, expected: np.ndarray) -> float:
    diagonal = np.linalg.norm(np.ptp(expected, axis=0))
    return float(np.abs(ours - expected).max() / diagonal)


def usd_blender_points(rig, ref: dict, key: str) -> np.ndarray:
    """Blender's points ``key`` ("rest", "anim/<k>") of a USD rig's mesh parts, in its
    vertex order and the stage's world. Blender writes each object as an Xform holding
    its mesh: a part's object is its prim path's last but one name."""
    points = [ref[f"{key}/{part.name.split('/')[-2]}"] for part in rig.mesh.parts]
    return in_file_space(np.concatenate(points), ref["C"])


# Points without weights (prop's ribbon's top row): Blender leaves them with their object,
# UsdSkel skins them by their zero weights, to the origin (BakeSkinning and we agree).
UNWEIGHTED = {"prop": 2}


def weighted(rig, name: str) -> np.ndarray:
    """(N,) bool: the USD rig's points that have weights, which Blender and UsdSkel
    deform alike; exactly UNWEIGHTED's count of the others."""
    has = rig.weights.toarray().sum(axis=1) > 0
    assert np.count_nonzero(~has) == UNWEIGHTED.get(name, 0)
    return has
