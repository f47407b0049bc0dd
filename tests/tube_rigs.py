"""Tubes skinned to joint chains, which the skinning tests share: a chain of twelve joints
in both weight layouts (four influences a vertex, fixed; six, sparse rows), and the
canonical two-joint cylinder of the DQS and CoR papers with what they measure on it."""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse

from skeleton_core import Mesh, Rig, Skeleton


def chain_rig(num_joints: int = 12, side: int = 24, influences: int = 4) -> Rig:
    """A tube around a joint chain with ``influences`` joints per vertex (both layouts)."""
    around, along = np.meshgrid(
        np.linspace(0, 2 * np.pi, side, endpoint=False), np.linspace(0, 1, side)
    )
    vertices = np.stack([0.1 * np.cos(around), along, 0.1 * np.sin(around)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(side - 1), np.arange(side), indexing="ij")
    a, b = (i * side + j).ravel(), (i * side + (j + 1) % side).ravel()
    faces = np.stack([np.stack([a, a + side, b], 1), np.stack([b, a + side, b + side], 1)], 1)
    offsets = np.zeros((num_joints, 3))
    offsets[1:, 1] = 1.0 / (num_joints - 1)
    skeleton = Skeleton(offsets, np.arange(num_joints) - 1)
    nearest = np.clip((vertices[:, 1] * (num_joints - 1)).astype(int), 1, num_joints - influences)
    columns = nearest[:, None] + np.arange(influences)[None, :]
    values = np.random.default_rng(5).random((len(vertices), influences)) + 0.1
    rows = np.repeat(np.arange(len(vertices)), influences)
    weights = scipy.sparse.csr_array(
        (values.ravel(), (rows, columns.ravel())), shape=(len(vertices), num_joints)
    )
    return Rig(skeleton, Mesh(vertices, faces.reshape(-1, 3)), weights)


RIGS = {"fixed4": chain_rig(influences=4), "csr": chain_rig(influences=6)}


# --- the canonical cylinder ---------------------------------------------------------

RADIUS = 0.25
AROUND = 32
RINGS = 41  # rings at x = 0, 0.05, ..., 2: ring 20 is the middle, x = 1


def cylinder_rig(blend: tuple[float, float] = (0.6, 1.4)) -> Rig:
    """A closed tube along x from 0 to 2 (RINGS rings of AROUND vertices, a centre vertex
    closing each end, faces outward), joint 0 at the origin and joint 1 at x = 1; joint
    1's weight ramps from 0 to 1 over x in ``blend``, joint 0 has the rest."""
    x = np.linspace(0.0, 2.0, RINGS)
    theta = 2 * np.pi * np.arange(AROUND) / AROUND
    ring = np.stack([np.zeros(AROUND), RADIUS * np.cos(theta), RADIUS * np.sin(theta)], axis=1)
    rings = (ring + np.array([xr, 0.0, 0.0]) for xr in x)
    vertices = np.concatenate([*rings, [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0]]])

    def v(r: int, k: int) -> int:
        return r * AROUND + k % AROUND

    faces = []
    for r in range(RINGS - 1):
        for k in range(AROUND):
            faces += [
                (v(r, k), v(r, k + 1), v(r + 1, k + 1)),
                (v(r, k), v(r + 1, k + 1), v(r + 1, k)),
            ]
    first, last = RINGS * AROUND, RINGS * AROUND + 1
    for k in range(AROUND):
        faces += [(first, v(0, k + 1), v(0, k)), (last, v(RINGS - 1, k), v(RINGS - 1, k + 1))]
    share = np.clip((vertices[:, 0] - blend[0]) / (blend[1] - blend[0]), 0.0, 1.0)
    skeleton = Skeleton([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], [-1, 0])
    return Rig(skeleton, Mesh(vertices, np.array(faces)), np.stack([1 - share, share], axis=1))


def enclosed_volume(points: np.ndarray, faces: np.ndarray) -> float:
    """V = 1/6 sum p_a . (p_b x p_c) over the outward faces (the divergence theorem)."""
    p = np.asarray(points, dtype=np.float64)[faces]
    return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0)


def middle_ring_radii(points: np.ndarray) -> np.ndarray:
    """Distances from the x axis of ring 20's vertices (x = 1, weights half and half)."""
    ring = points[20 * AROUND : 21 * AROUND]
    return np.hypot(ring[:, 1], ring[:, 2])


TWIST = np.array([[0.0, 0.0, 0.0], [math.pi, 0.0, 0.0]])  # joint 1 turned 180 about x
BEND = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, math.pi / 2]])  # joint 1 bent 90 about z
