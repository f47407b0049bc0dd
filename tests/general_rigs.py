"""Hypothesis strategies for general rigs: shuffled trees with rest TRS and affine IBMs,
and random skinning cases on them with their reference matrices."""

from __future__ import annotations

import math

import numpy as np
import reference as ref
import scipy.sparse
from hypothesis import strategies as st

from skeleton_core import Mesh, Rig, Skeleton


def unit_quaternions(count: int):
    """(count, 4) unit quaternions (x, y, z, w), drawn as normalised Gaussian vectors."""
    return st.integers(0, 2**32 - 1).map(
        lambda seed: _normalised(np.random.default_rng(seed).normal(size=(count, 4)))
    )


def _normalised(q: np.ndarray) -> np.ndarray:
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


@st.composite
def general_trees(draw, min_joints: int = 1, max_joints: int = 10):
    """dict(offsets, parents, rest_rotations, rest_scales, angles, seed) of a random tree
    listed in shuffled order, with non-uniform rest scales of either sign."""
    count = draw(st.integers(min_joints, max_joints))
    choices = draw(st.lists(st.integers(0, 10**6), min_size=count - 1, max_size=count - 1))
    permutation = draw(st.permutations(range(count)))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    magnitudes = rng.uniform(0.3, 2.5, size=(count, 3))
    signs = np.where(rng.random((count, 3)) < 0.15, -1.0, 1.0)
    return {
        "offsets": rng.uniform(-3, 3, size=(count, 3)),
        "parents": ref.random_tree_parents(choices, permutation),
        "rest_rotations": _normalised(rng.normal(size=(count, 4))),
        "rest_scales": magnitudes * signs,
        "angles": rng.uniform(-2 * math.pi, 2 * math.pi, size=(count, 3)),
        "seed": seed,
    }


def random_affine(rng: np.random.Generator, count: int) -> np.ndarray:
    """(count, 4, 4) well-conditioned general affine matrices (rotation, shear, scale)."""
    out = np.zeros((count, 4, 4))
    out[:, :3, :3] = np.eye(3) + rng.uniform(-0.6, 0.6, size=(count, 3, 3))
    out[:, :3, 3] = rng.uniform(-2, 2, size=(count, 3))
    out[:, 3, 3] = 1.0
    return out


def general_skeleton(tree: dict) -> Skeleton:
    """The Skeleton of a ``general_trees`` draw."""
    return Skeleton(
        tree["offsets"],
        tree["parents"],
        rest_rotations=tree["rest_rotations"],
        rest_scales=tree["rest_scales"],
    )


@st.composite
def shuffled_trees(draw, min_joints: int = 1, max_joints: int = 12):
    """(offsets, parents, angles) of a random tree whose parents may follow their children."""
    count = draw(st.integers(min_joints, max_joints))
    choices = draw(st.lists(st.integers(0, 10**6), min_size=count - 1, max_size=count - 1))
    permutation = draw(st.permutations(range(count)))
    parents = ref.random_tree_parents(choices, permutation)
    coordinate = st.floats(-3, 3, allow_nan=False)
    offsets = np.array(
        draw(
            st.lists(st.tuples(coordinate, coordinate, coordinate), min_size=count, max_size=count)
        )
    )
    angle = st.floats(-2 * math.pi, 2 * math.pi, allow_nan=False)
    angles = np.array(
        draw(st.lists(st.tuples(angle, angle, angle), min_size=count, max_size=count))
    )
    return offsets.reshape(count, 3), parents, angles.reshape(count, 3)


def random_weights(rng, count: int, joints: int, most: int) -> np.ndarray:
    """(count, joints) float32-exact weights, 1..most influences per vertex, unnormalised;
    vertex 0 has none."""
    weights = np.zeros((count, joints))
    for i in range(1, count):
        chosen = rng.choice(joints, rng.integers(1, min(most, joints) + 1), replace=False)
        weights[i, chosen] = rng.uniform(0.05, 1.5, len(chosen))
    return weights.astype(np.float32).astype(np.float64)


def random_case(tree: dict, most: int, rigid: bool, affine: bool, faces: int = 0):
    """(rig, vertices, weights, skinning matrices from the reference FK) for a general tree:
    with ``rigid``, no rest scales and default IBMs (every M_j a rotation and translation);
    else the tree's scales and, with ``affine``, sheared and scaled IBMs."""
    rng = np.random.default_rng(tree["seed"])
    count = len(tree["parents"])
    scales = np.ones((count, 3)) if rigid else tree["rest_scales"]
    skeleton = general_skeleton({**tree, "rest_scales": scales})
    vertices = rng.uniform(-2, 2, size=(30, 3)).astype(np.float32).astype(np.float64)
    weights = random_weights(rng, len(vertices), count, most)
    triangles = rng.integers(0, len(vertices), size=(faces, 3))
    rest_world = ref.trs_world_transforms(
        tree["offsets"],
        [ref.quaternion_rotation(q) for q in tree["rest_rotations"]],
        scales,
        tree["parents"],
    )
    ibms = random_affine(rng, count) if affine else np.linalg.inv(rest_world)
    rig = Rig(
        skeleton,
        Mesh(vertices, triangles),
        scipy.sparse.csr_array(weights),
        inverse_bind_matrices=ibms if affine else None,
    )
    rotations = ref.euler_pose_rotations(tree["rest_rotations"], tree["angles"])
    world = ref.trs_world_transforms(tree["offsets"], rotations, scales, tree["parents"])
    return rig, vertices, weights, [w @ b for w, b in zip(world, ibms, strict=True)]
