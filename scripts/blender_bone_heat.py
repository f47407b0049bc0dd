"""Blender's own automatic weights on the 6.837 rigs, against the course's and ours: the
oracle for skeleton_core.weights.bone_heat (bpy is not a project dependency; nothing in
the tests needs it).

    python scripts/blender_bone_heat.py [MODELS_DIR] --blender PYTHON_WITH_BPY

Per model: the mean total-variation distance per vertex (½ Σ_j |w_ij − w'_ij|) of
Blender's weights (bpy, scripts/blender/bone_heat_case.py: one deforming bone per
segment of ``heat_bones``, the root's none, then ``parent_set(type='ARMATURE_AUTO')``)
and of ours to the course's, and the seconds each took. Blender gets our very segments,
so the comparison is of the methods, not of the armatures.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE / "bench"))  # bone_heat_quality, beside the bench

from bone_heat_quality import mean_tv  # noqa: E402

from skeleton_core import load_rig  # noqa: E402
from skeleton_core.weights import bone_heat, heat_bones  # noqa: E402
from skeleton_core.weights._common import as_csr  # noqa: E402


def blender_weights(rig, blender: str, folder: Path) -> tuple[np.ndarray, float]:
    """Blender's automatic weights of ``rig`` over our bone segments, and its seconds."""
    bones = heat_bones(rig)
    case, out = folder / f"{rig.name}.npz", folder / f"{rig.name}-blender.npz"
    np.savez(
        case,
        vertices=np.asarray(rig.mesh.vertices),
        faces=np.asarray(rig.mesh.faces),
        starts=bones.starts,
        ends=bones.ends,
        columns=bones.columns,
    )
    script = HERE / "blender" / "bone_heat_case.py"
    subprocess.run([blender, str(script), str(case), str(out)], check=True, capture_output=True)
    result = np.load(out)
    weights = np.zeros((rig.num_vertices, rig.num_joints))
    weights[:, : result["weights"].shape[1]] = result["weights"]
    sums = weights.sum(axis=1, keepdims=True)
    return np.divide(weights, sums, out=np.zeros_like(weights), where=sums > 0), float(
        result["seconds"]
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="?", default=str(HERE.parent.parent / "shared/data/models"))
    parser.add_argument("--blender", required=True, help="a Python that imports bpy")
    args = parser.parse_args()
    print("| model | Blender TV | Rigscope TV | Blender s | Rigscope s | Blender unweighted |")
    print("|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as folder:
        for name in ("Model1", "Model2", "Model3", "Model4"):
            rig = load_rig(Path(args.models) / name)
            course = as_csr(rig).toarray()
            theirs, their_seconds = blender_weights(rig, args.blender, Path(folder))
            began = time.perf_counter()
            ours = bone_heat(rig).toarray()
            seconds = time.perf_counter() - began
            empty = int(np.count_nonzero(theirs.sum(axis=1) == 0))
            print(
                f"| {name} | {mean_tv(theirs, course):.4f} | {mean_tv(ours, course):.4f} "
                f"| {their_seconds:.2f} | {seconds:.2f} | {empty} |"
            )


if __name__ == "__main__":
    main()
