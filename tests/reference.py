"""Plain, slow reference implementations, written straight from the specification.

Nothing here imports skeleton_core: these are the formulas the tests hold the engine to.

- R_j = Rx(rx) Ry(ry) Rz(rz) for column vectors; L_j = Translate(t_j) R_j.
- W_j = W_parent(j) L_j, W_root = L_root; B_j = W_j at the all-zero pose.
- p_i' = sum_j w_ij W_j(pose) B_j^-1 p_i (homogeneous), weights as given.
- Vertex normal = normalised sum of the adjacent faces' (b - a) x (c - a).
- General rigs: L_j = T(t_j) R(q_j) S(s_j) with q_j a unit quaternion (x, y, z, w);
  an Euler pose means q_j = q_rest_j then Rx Ry Rz; M_j = W_j IBM_j and
  p_i' = sum_j w_ij M_j p_i.
"""

from __future__ import annotations

import math

import numpy as np


def rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def euler_xyz(rx: float, ry: float, rz: float) -> np.ndarray:
    """Rx(rx) @ Ry(ry) @ Rz(rz): (3, 3)."""
    return rot_x(rx) @ rot_y(ry) @ rot_z(rz)


def homogeneous(rotation: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = rotation
    return out


def translate(offset) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = offset
    return out


def local_transform(offset, angles) -> np.ndarray:
    """L_j = Translate(t_j) @ R_j: (4, 4)."""
    return translate(offset) @ homogeneous(euler_xyz(*angles))


def chained(locals_: list[np.ndarray], parents) -> np.ndarray:
    """W_j = L_root ... L_parent L_j by walking up to the root for every joint, no
    caching: (J, 4, 4)."""
    world = np.empty((len(parents), 4, 4))
    for joint in range(len(parents)):
        chain = []
        current = joint
        while current != -1:
            chain.append(current)
            current = int(parents[current])
        matrix = np.eye(4)
        for link in reversed(chain):  # root first
            matrix = matrix @ locals_[link]
        world[joint] = matrix
    return world


def world_transforms(offsets, parents, angles) -> np.ndarray:
    """W_j of the 6.837 definition: (J, 4, 4)."""
    offsets = np.asarray(offsets, dtype=float)
    angles = np.asarray(angles, dtype=float)
    return chained([local_transform(t, a) for t, a in zip(offsets, angles, strict=True)], parents)


def skin(vertices, weights, offsets, parents, angles) -> np.ndarray:
    """p_i' = sum_j w_ij W_j B_j^-1 p_i in float64, one vertex and one joint at a time.

    vertices: (N, 3); weights: dense (N, J). Returns (N, 3) float64.
    """
    vertices = np.asarray(vertices, dtype=float)
    weights = np.asarray(weights, dtype=float)
    count = len(parents)
    world = world_transforms(offsets, parents, angles)
    bind = world_transforms(offsets, parents, np.zeros((count, 3)))
    blend = [world[j] @ np.linalg.inv(bind[j]) for j in range(count)]
    out = np.zeros((len(vertices), 3))
    for i, point in enumerate(vertices):
        p = np.append(point, 1.0)
        total = np.zeros(4)
        for j in range(count):
            if weights[i, j] != 0.0:
                total += weights[i, j] * (blend[j] @ p)
        out[i] = total[:3]
    return out


def skin_by_joint(vertices, weights, offsets, parents, angles) -> np.ndarray:
    """The same sum, looping over joints only (for the 13,336-vertex rigs)."""
    vertices = np.asarray(vertices, dtype=float)
    weights = np.asarray(weights, dtype=float)
    count = len(parents)
    world = world_transforms(offsets, parents, angles)
    bind = world_transforms(offsets, parents, np.zeros((count, 3)))
    points = np.hstack([vertices, np.ones((len(vertices), 1))])
    out = np.zeros((len(vertices), 4))
    for j in range(count):
        blend = world[j] @ np.linalg.inv(bind[j])
        out += weights[:, j : j + 1] * (points @ blend.T)
    return out[:, :3]


def face_cross_products(points, faces) -> np.ndarray:
    """(b - a) x (c - a) per face, float64: (F, 3)."""
    points = np.asarray(points, dtype=float)
    out = np.zeros((len(faces), 3))
    for f, (a, b, c) in enumerate(np.asarray(faces).tolist()):
        out[f] = np.cross(points[b] - points[a], points[c] - points[a])
    return out


def vertex_normals(points, faces) -> tuple[np.ndarray, np.ndarray]:
    """Area-weighted unit vertex normals and the length of each unnormalised sum.

    Returns ((N, 3) normals, (N,) lengths); a vertex whose sum vanishes gets zeros.
    """
    crosses = face_cross_products(points, faces)
    sums = np.zeros((len(points), 3))
    for f, corners in enumerate(np.asarray(faces).tolist()):
        for v in corners:
            sums[v] += crosses[f]
    lengths = np.linalg.norm(sums, axis=1)
    normals = np.zeros_like(sums)
    nonzero = lengths > 0
    normals[nonzero] = sums[nonzero] / lengths[nonzero, None]
    return normals, lengths


def fan_triangles(polygon) -> list[tuple[int, int, int]]:
    """Triangle fan (v0, vk, vk+1) of a polygon's 0-based vertex indices."""
    return [(polygon[0], polygon[k], polygon[k + 1]) for k in range(1, len(polygon) - 1)]


def random_tree_parents(choices, permutation) -> list[int]:
    """A tree listed in shuffled order.

    ``choices[k]`` (for k >= 1) picks joint k's parent among joints 0..k-1 of a tree built
    parents-first; ``permutation[k]`` is joint k's index in the shuffled listing.
    """
    count = len(permutation)
    parents = [-1] * count
    for k in range(1, count):
        parent_in_build_order = choices[k - 1] % k
        parents[permutation[k]] = permutation[parent_in_build_order]
    return parents


def bits(array) -> np.ndarray:
    """The float64 array's bit patterns, so -0.0 and 0.0 compare different."""
    return np.ascontiguousarray(array, dtype=np.float64).view(np.uint64)


# --- general rigs: TRS joints and given inverse bind matrices -------------------


def quaternion_rotation(q) -> np.ndarray:
    """R(q) for a unit quaternion (x, y, z, w), by Rodrigues' formula: (3, 3).

    Axis and angle from q = (sin(a/2) n, cos(a/2)); written independently of the
    polynomial form the engine uses.
    """
    x, y, z, w = (float(c) for c in q)
    vector = np.array([x, y, z])
    sin_half = float(np.linalg.norm(vector))
    if sin_half == 0.0:
        return np.eye(3)
    axis = vector / sin_half
    angle = 2.0 * math.atan2(sin_half, w)
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def trs_transform(translation, rotation_matrix, scale) -> np.ndarray:
    """T(t) R S: (4, 4)."""
    return translate(translation) @ homogeneous(rotation_matrix) @ np.diag([*scale, 1.0])


def trs_world_transforms(translations, rotation_matrices, scales, parents) -> np.ndarray:
    """W_j for per-joint T, R (3x3 matrices) and S: (J, 4, 4)."""
    locals_ = [
        trs_transform(t, r, s)
        for t, r, s in zip(translations, rotation_matrices, scales, strict=True)
    ]
    return chained(locals_, parents)


def euler_pose_rotations(rest_rotations, angles) -> list[np.ndarray]:
    """R_rest_j Rx Ry Rz per joint, as matrices."""
    return [
        quaternion_rotation(q) @ euler_xyz(*a) for q, a in zip(rest_rotations, angles, strict=True)
    ]


def skin_with_matrices(vertices, weights, matrices) -> np.ndarray:
    """p_i' = sum_j w_ij M_j p_i in float64, a joint at a time. Returns (N, 3)."""
    points = np.hstack([np.asarray(vertices, dtype=float), np.ones((len(vertices), 1))])
    weights = np.asarray(weights, dtype=float)
    out = np.zeros((len(points), 4))
    for j, matrix in enumerate(matrices):
        out += weights[:, j : j + 1] * (points @ np.asarray(matrix).T)
    return out[:, :3]
