"""Compiled kernels: forward kinematics, skinning, normals and text parsing.

The loops are C with OpenMP (``_ckernels.c``, built at install). This module is
their typed face: it states shapes and dtypes, converts inputs when needed
(never outputs, which must be the caller's own buffers) and keeps
``_ckernels`` from ever seeing a wrong dtype. Nothing outside this package
imports ``_ckernels``. These are implementation details behind
``Skeleton.world_transforms``, the deformers, ``VertexNormals`` and the format
readers; each has a plain reference in the tests.
"""

from __future__ import annotations

import os

# OpenMP workers that spin while waiting make poses far slower on a busy CPU
# (Model1 skin + normals beside two busy processes, 90th percentile: 23 ms
# spinning, 3 ms passive); passive ones cost ~0.2 ms of wake-up when idle.
# libgomp reads this once, when the extension loads.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np

from . import _ckernels


def threads() -> int:
    """The number of OpenMP threads the parallel loops use (OMP_NUM_THREADS to change)."""
    return _ckernels.threads()


def _input(array: np.ndarray, dtype) -> np.ndarray:
    return np.ascontiguousarray(array, dtype=dtype)


def _output(name: str, array: np.ndarray, dtype) -> np.ndarray:
    if not (
        isinstance(array, np.ndarray)
        and array.dtype == dtype
        and array.flags.c_contiguous
        and array.flags.writeable
    ):
        raise ValueError(f"{name} must be a writable C-contiguous {np.dtype(dtype)} array")
    return array


def _optional_rows(rows: np.ndarray | None) -> tuple[np.ndarray, ...]:
    """The kernels' optional last argument: the int64 rows to do, when not all."""
    return () if rows is None else (_input(rows, np.int64),)


# --- forward kinematics ------------------------------------------------------


def forward_kinematics(
    translations: np.ndarray,
    rotations: np.ndarray,
    scales: np.ndarray,
    parents: np.ndarray,
    order: np.ndarray,
    world: np.ndarray,
    euler: np.ndarray | None = None,
) -> None:
    """W_j = W_parent L_j, L_j = T(t_j) R(q_j) [Rx Ry Rz] S(s_j), parents before children.

    translations: (J, 3); rotations: (J, 4) unit quaternions (x, y, z, w);
    scales: (J, 3); parents: (J,) int; order: (J,) topological order;
    world: (J, 4, 4) float64 output; euler: optional (J, 3) radians applied after
    each rotation.
    """
    _ckernels.forward_kinematics(
        _input(translations, np.float64),
        _input(rotations, np.float64),
        _input(scales, np.float64),
        _input(parents, np.int64),
        _input(order, np.int64),
        _output("world", world, np.float64),
        *(() if euler is None else (_input(euler, np.float64),)),
    )


# --- linear blend skinning ---------------------------------------------------
# Weights arrive as (table offset, weight) pairs, offset = 16 * joint into the
# (J, 4, 4) table of the skinning matrices M_j = W_j IBM_j, each transposed;
# SkinWeights builds and checks them.


def skin_csr(rest, indptr, table_offsets, weights, table, out, rows=None) -> None:
    """p_i' = sum_k w_k M_{j_k} p_i over one CSR row of influences per vertex.

    rest: (N, 3) float32; indptr: (N+1,) int64; table_offsets: (nnz,) uint32 (16 * joint,
    each < table.size); weights: (nnz,) float32; table: (J, 4, 4) float64 M_j^T;
    out: (N, 3) float32. With ``rows`` (int64), only those vertices; the others keep
    their value.
    """
    _ckernels.skin_csr(
        _input(rest, np.float32),
        _input(indptr, np.int64),
        _input(table_offsets, np.uint32),
        _input(weights, np.float32),
        _input(table, np.float64),
        _output("out", out, np.float32),
        *_optional_rows(rows),
    )


def skin_fixed4(rest, table_offsets, weights, table, out, rows=None) -> None:
    """The same sum for rigs of at most 4 influences per vertex, padded to exactly 4.

    Straight-line code with no inner loop runs faster than the CSR loop.
    table_offsets: (N, 4) uint32; weights: (N, 4) float32 (padding has weight 0).
    """
    _ckernels.skin_fixed4(
        _input(rest, np.float32),
        _input(table_offsets, np.uint32),
        _input(weights, np.float32),
        _input(table, np.float64),
        _output("out", out, np.float32),
        *_optional_rows(rows),
    )


# --- vertex normals ----------------------------------------------------------


def face_area_normals(points, faces, out, rows=None) -> None:
    """Cross products (b - a) x (c - a): normals of length twice the face area.

    points: (N, 3) float32, faces: (F, 3) uint32 (each < N), out: (F, 3) float32;
    with ``rows`` (int64), only those faces.
    """
    _ckernels.face_area_normals(
        _input(points, np.float32),
        _input(faces, np.uint32),
        _output("out", out, np.float32),
        *_optional_rows(rows),
    )


def sum_and_normalize(face_normals, indptr, incident_faces, out, rows=None) -> None:
    """out_i = normalize(sum of the normals of the faces around vertex i).

    face_normals: (F, 3) float32; indptr: (N+1,) uint32, incident_faces: (3F,) uint32
    (each < F); out: (N, 3) float32; with ``rows`` (int64), only those vertices.
    """
    _ckernels.sum_and_normalize(
        _input(face_normals, np.float32),
        _input(indptr, np.uint32),
        _input(incident_faces, np.uint32),
        _output("out", out, np.float32),
        *_optional_rows(rows),
    )


# --- text parsing fast paths -------------------------------------------------
# Each returns ok=False on anything outside the plain, common grammar; the
# caller then falls back to the plain Python reader, which either accepts the
# unusual syntax or raises RigFormatError with the file and line.


def parse_obj(text: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """Fast path for .obj bytes: returns (vertices (V, 3) float64, triangles (T, 3) int32, ok)."""
    text = _input(text, np.uint8)
    # Upper bounds ("v 0 0 0\n" is 8 bytes; a triangle needs 2 bytes per corner);
    # pages never written are never committed.
    vertices = np.empty((len(text) // 6 + 1, 3))
    triangles = np.empty((len(text) // 2 + 1, 3), dtype=np.int32)
    count_v, count_t, ok = _ckernels.parse_obj(text, vertices, triangles)
    return vertices[:count_v].copy(), triangles[:count_t].copy(), ok


def parse_table(text: np.ndarray, columns: int) -> tuple[np.ndarray, bool]:
    """Fast path for .attach bytes: non-blank lines of exactly ``columns`` non-negative
    numbers. Returns (rows (R, columns) float64, ok)."""
    text = _input(text, np.uint8)
    columns = max(int(columns), 1)
    rows = np.empty((len(text) // (2 * columns) + 1, columns))
    count, ok = _ckernels.parse_table(text, columns, rows)
    return rows[:count].copy(), ok
