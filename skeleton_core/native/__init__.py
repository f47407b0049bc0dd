"""Compiled kernels: forward kinematics, skinning, normals, text parsing, the
one-pass conversions and checks that loading a big mesh needs, clip sampling, and the
weight brush's passes over the rows of edited weight matrices.

The loops are C with OpenMP (``_ckernels.c``, built at install). This module is
their typed face: it states shapes and dtypes, converts inputs when needed
(never outputs, which must be the caller's own buffers) and keeps
``_ckernels`` from ever seeing a wrong dtype. Nothing outside this package
imports ``_ckernels``. These are implementation details behind
``Skeleton.world_transforms``, the deformers, ``VertexNormals``, ``Mesh``, ``Rig``,
``SkinWeights``, ``Clip``, ``EditedWeights``, ``paint_stroke`` and the format readers;
each has a plain reference in the tests.
"""

from __future__ import annotations

import os
from typing import NamedTuple

# OpenMP workers that spin while waiting make poses far slower on a busy CPU
# (Model1 skin + normals beside two busy processes, 90th percentile: 23 ms
# spinning, 3 ms passive); passive ones cost ~0.2 ms of wake-up when idle.
# libgomp reads this once, when the extension loads.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numpy as np
import numpy.typing as npt

from . import _ckernels


def threads() -> int:
    """The number of OpenMP threads the parallel loops use (OMP_NUM_THREADS to change)."""
    return _ckernels.threads()


def _input(array: npt.ArrayLike, dtype: npt.DTypeLike) -> np.ndarray:
    return np.ascontiguousarray(array, dtype=dtype)


def _output(name: str, array: np.ndarray, dtype: npt.DTypeLike) -> np.ndarray:
    if not (
        isinstance(array, np.ndarray)
        and array.dtype == dtype
        and array.flags.c_contiguous
        and array.flags.writeable
    ):
        raise ValueError(f"{name} must be a writable C-contiguous {np.dtype(dtype)} array")
    return array


def _optional_rows(rows: npt.ArrayLike | None) -> tuple[np.ndarray, ...]:
    """The kernels' optional last argument: the int64 rows to do, when not all."""
    return () if rows is None else (_input(rows, np.int64),)


# --- forward kinematics ------------------------------------------------------


def forward_kinematics(
    translations: npt.ArrayLike,
    rotations: npt.ArrayLike,
    scales: npt.ArrayLike,
    parents: npt.ArrayLike,
    order: npt.ArrayLike,
    world: np.ndarray,
    *,
    euler: npt.ArrayLike | None = None,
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


def skin_csr(
    rest: npt.ArrayLike,
    indptr: npt.ArrayLike,
    table_offsets: npt.ArrayLike,
    weights: npt.ArrayLike,
    table: npt.ArrayLike,
    out: np.ndarray,
    rows: npt.ArrayLike | None = None,
) -> None:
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


def skin_fixed4(
    rest: npt.ArrayLike,
    table_offsets: npt.ArrayLike,
    weights: npt.ArrayLike,
    table: npt.ArrayLike,
    out: np.ndarray,
    rows: npt.ArrayLike | None = None,
) -> None:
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


# --- dual quaternion skinning and centres of rotation ---------------------------
# Each joint's unit dual quaternion (real part, dual part, each x y z w) of the rigid
# part [R t] of M_j, (J, 8) float64. Each influence also names its (pivot, joint) pair:
# ``pairs`` (P, 2) uint32 lists them, the pivot being the vertex's largest-weight joint,
# and ``pair_index`` (one uint32 per influence, laid out as the table offsets, each < P
# as DualQuaternionSkinning builds them: trusted, like the offsets) points into it. A call
# first flips each pair's quaternion into its pivot's hemisphere (Kavan et al. 2008).


class Blend(NamedTuple):
    """A rig's influences as the dual quaternion and CoR kernels read them, one entry an
    influence (the CSR or the fixed layout of the table offsets): pair_index uint32,
    table_offsets uint32 (16 * joint), weights float32; and pairs (P, 2) uint32."""

    pair_index: npt.ArrayLike
    table_offsets: npt.ArrayLike
    weights: npt.ArrayLike
    pairs: npt.ArrayLike

    def inputs(self) -> tuple[np.ndarray, ...]:
        """The four, converted, in the kernels' order."""
        return (
            _input(self.pair_index, np.uint32),
            _input(self.table_offsets, np.uint32),
            _input(self.weights, np.float32),
            _input(self.pairs, np.uint32),
        )


def joint_dual_quaternions(matrices: npt.ArrayLike, out: np.ndarray, tolerance: float) -> bool:
    """Whether every (J, 4, 4) matrix's upper 3x3 A is a rotation: |A^T A - I| <= tolerance
    entrywise and det A > 0. Writes (J, 8) float64 ``out``: A's quaternion (as a rotation,
    normalised: meaningful where it is one) and t q0 / 2 for the translation t."""
    return _ckernels.joint_dual_quaternions(
        float(tolerance), _input(matrices, np.float64), _output("out", out, np.float64)
    )


def skin_dq_fixed4(
    rest: npt.ArrayLike,
    blend: Blend,
    *,
    dual_quaternions: npt.ArrayLike,
    stretch: npt.ArrayLike | None,
    out: np.ndarray,
    rows: npt.ArrayLike | None = None,
) -> None:
    """Dual quaternion linear blending (Kavan et al. 2008) for 4 influences per vertex.

    rest: (N, 3) float32; blend: pair_index, table_offsets, weights (N, 4) (see above and
    ``skin_fixed4``), pairs (P, 2); dual_quaternions: (J, 8); stretch: None for rigid
    matrices, else (J, 4, 4) float64, the transposed [S_j 0; 0 1] of
    M_j = [R_j t_j; 0 1] [S_j 0; 0 1], blended first: p' = sum w S_j p / sum w.
    out: (N, 3) float32; ``rows`` as for ``skin_fixed4``.
    """
    _ckernels.skin_dq_fixed4(
        _input(rest, np.float32),
        *blend.inputs(),
        _input(dual_quaternions, np.float64),
        _stretch(stretch),
        _output("out", out, np.float32),
        *_optional_rows(rows),
    )


def skin_dq_csr(
    rest: npt.ArrayLike,
    indptr: npt.ArrayLike,
    blend: Blend,
    *,
    dual_quaternions: npt.ArrayLike,
    stretch: npt.ArrayLike | None,
    out: np.ndarray,
    rows: npt.ArrayLike | None = None,
) -> None:
    """The same blend over one CSR row of influences per vertex (see ``skin_csr``)."""
    _ckernels.skin_dq_csr(
        _input(rest, np.float32),
        _input(indptr, np.int64),
        *blend.inputs(),
        _input(dual_quaternions, np.float64),
        _stretch(stretch),
        _output("out", out, np.float32),
        *_optional_rows(rows),
    )


def _stretch(stretch: npt.ArrayLike | None) -> np.ndarray:
    return np.empty(0) if stretch is None else _input(stretch, np.float64)


def skin_cor_fixed4(
    rest: npt.ArrayLike,
    centres: npt.ArrayLike,
    blend: Blend,
    *,
    table: npt.ArrayLike,
    dual_quaternions: npt.ArrayLike,
    out: np.ndarray,
    rows: npt.ArrayLike | None = None,
) -> None:
    """Skinning with centres of rotation (Le and Hodgins 2016), 4 influences per vertex:
    p_i' = R(q_i)(p_i - c_i) + sum_j w_ij M_j c_i, q_i the normalised blend of the joints'
    rotations (``dual_quaternions``' real parts), hemisphere-aligned to the pivot.

    centres: (N, 3) float32 c_i; table: (J, 4, 4) float64 M_j^T as for ``skin_fixed4``.
    The rest as for ``skin_dq_fixed4``.
    """
    _ckernels.skin_cor_fixed4(
        _input(rest, np.float32),
        _input(centres, np.float32),
        *blend.inputs(),
        _input(table, np.float64),
        _input(dual_quaternions, np.float64),
        _output("out", out, np.float32),
        *_optional_rows(rows),
    )


def skin_cor_csr(
    rest: npt.ArrayLike,
    centres: npt.ArrayLike,
    indptr: npt.ArrayLike,
    blend: Blend,
    *,
    table: npt.ArrayLike,
    dual_quaternions: npt.ArrayLike,
    out: np.ndarray,
    rows: npt.ArrayLike | None = None,
) -> None:
    """The same over one CSR row of influences per vertex."""
    _ckernels.skin_cor_csr(
        _input(rest, np.float32),
        _input(centres, np.float32),
        _input(indptr, np.int64),
        *blend.inputs(),
        _input(table, np.float64),
        _input(dual_quaternions, np.float64),
        _output("out", out, np.float32),
        *_optional_rows(rows),
    )


def cor_accumulate(
    sigma: float,
    vertex_ab: npt.ArrayLike,
    vertices: npt.ArrayLike,
    triangle_cd: npt.ArrayLike,
    triangles: npt.ArrayLike,
    moments: npt.ArrayLike,
    sums: np.ndarray,
) -> None:
    """One joint pair (j, k)'s terms of the centres' sums (Le and Hodgins 2016):
    sums[v] += sum_e 2 a b c d exp(-((a d - b c) / sigma)^2) moments[t_e], the 2 counting
    the ordered pairs (j, k) and (k, j).

    vertex_ab: (M, 2) float64 (w_vj, w_vk) of vertices (M,) int64, each at most once;
    triangle_cd: (E, 2) float64 (w_tj, w_tk) of triangles (E,) int64; moments: (F, 4)
    float64 (a_t c_t, a_t); sums: (N, 4) float64, added to.
    """
    _ckernels.cor_accumulate(
        float(sigma),
        _input(vertex_ab, np.float64),
        _input(vertices, np.int64),
        _input(triangle_cd, np.float64),
        _input(triangles, np.int64),
        _input(moments, np.float64),
        _output("sums", sums, np.float64),
    )


# --- vertex normals ----------------------------------------------------------


def face_area_normals(
    points: npt.ArrayLike, faces: npt.ArrayLike, out: np.ndarray, rows: npt.ArrayLike | None = None
) -> None:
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


def sum_and_normalize(
    face_normals: npt.ArrayLike,
    indptr: npt.ArrayLike,
    incident_faces: npt.ArrayLike,
    out: np.ndarray,
    rows: npt.ArrayLike | None = None,
) -> None:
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


def faces_around(
    indptr: npt.ArrayLike,
    incident_faces: npt.ArrayLike,
    faces: npt.ArrayLike,
    vertices: npt.ArrayLike,
) -> tuple[np.ndarray, np.ndarray]:
    """The faces touching the (K,) ``vertices`` (int64) and those faces' corners, each
    once, in the order met: (faces, corners) int64. indptr (N+1,) uint32 and
    incident_faces uint32 as for ``sum_and_normalize``; faces (F, 3) uint32. Works in
    the vertices' faces: its (F,) and (N,) marks are zeroed pages touched only where
    marked."""
    indptr, incident_faces = _input(indptr, np.uint32), _input(incident_faces, np.uint32)
    faces, vertices = _input(faces, np.uint32), _input(vertices, np.int64)
    if len(vertices) and (vertices.min() < 0 or vertices.max() >= len(indptr) - 1):
        raise IndexError("vertices outside the mesh")
    room = int(np.sum(indptr[vertices + 1].astype(np.int64) - indptr[vertices]))
    out_faces = np.empty(room, dtype=np.int64)
    out_corners = np.empty(3 * room, dtype=np.int64)
    found, corners = _ckernels.faces_around(
        indptr,
        incident_faces,
        faces,
        vertices,
        np.zeros(len(faces), dtype=np.uint8),
        np.zeros(len(indptr) - 1, dtype=np.uint8),
        out_faces,
        out_corners,
    )
    return out_faces[:found], out_corners[:corners]


# --- loading: conversions and checks in one pass -----------------------------
# Each reads (N,) or (N, K) values whose rows may lie any stride apart, at any
# alignment (a reader's views of a file's bytes go in as they are), and copies them,
# converted, into the caller's C-contiguous output while finding what the checks need.

FLOAT_TYPES = (np.dtype(np.float32), np.dtype(np.float64))
INTEGER_TYPES = tuple(np.dtype(t) for t in (np.uint8, np.uint16, np.uint32, np.int64))


def _rows(values: npt.ArrayLike, types: tuple[np.dtype, ...]) -> np.ndarray:
    """``values`` as the loading kernels read them: (N,) or (N, K) of one of ``types``,
    each row's items side by side. Anything else is converted to the last of ``types``
    (within its kind: floats are never truncated to integers)."""
    values = np.asarray(values)
    if (
        values.dtype in types
        and values.ndim in (1, 2)
        and (values.ndim == 1 or values.shape[1] <= 1 or values.strides[1] == values.itemsize)
    ):
        return values
    return values.astype(types[-1], order="C", casting="same_kind")


def _float_output(name: str, out: np.ndarray | None) -> tuple[np.ndarray, ...]:
    if out is None:
        return ()
    if not (isinstance(out, np.ndarray) and out.dtype in FLOAT_TYPES):
        raise ValueError(f"{name} must be a float32 or float64 array")
    return (_output(name, out, out.dtype),)


def floats_within(values: npt.ArrayLike, bound: float, out: np.ndarray | None = None) -> bool:
    """Whether every |value| <= ``bound`` (NaN never is); copies the values into ``out``,
    converted as ``astype`` does, when given. One pass.

    values: (N,) or (N, K) float32 or float64 (other types are converted to float64
    first); out: C-contiguous float32 or float64 of N * K items, written in C order.
    ``bound = np.finfo(np.float64).max`` checks that all are finite.
    """
    return _ckernels.floats_within(
        float(bound), _rows(values, FLOAT_TYPES), *_float_output("out", out)
    )


def integer_range(values: npt.ArrayLike, out: np.ndarray | None = None) -> tuple[int, int]:
    """(min, max) of integer values, copying them into the int64 ``out`` when given;
    (2**63 - 1, -2**63) when there are none. One pass.

    values: (N,) or (N, K) uint8, uint16, uint32 or int64 (other integer types are
    converted to int64 first); out: C-contiguous int64 of N * K items, in C order.
    """
    optional = () if out is None else (_output("out", out, np.int64),)
    return _ckernels.integer_range(_rows(values, INTEGER_TYPES), *optional)


def bind_fixed4(
    num_joints: int,
    joints: npt.ArrayLike,
    weights: npt.ArrayLike,
    table_offsets: np.ndarray | None = None,
    weights_out: np.ndarray | None = None,
    row_sums: np.ndarray | None = None,
) -> tuple[str | None, int, int, int]:
    """Influence lists checked and, given the outputs, laid out for ``skin_fixed4``; one pass.

    joints: (N, K) uint8, uint16, uint32 or int64 (other integer types are converted to
    int64 first); weights: (N, K) float32 or float64 (others converted to float64). A
    zero weight is padding, whatever joint it names.

    Returns (problem, at, nnz, max_influences). ``problem`` is None or the first of
    "weight" (a weight NaN, infinite or negative), "float32" (a float64 weight beyond
    float32's range) and "joint" (a non-zero weight on a joint outside
    0..num_joints-1) that occurs; ``at`` is the flat index (row * K + column) of its
    first occurrence, else -1. nnz counts the non-zero weights, max_influences the
    most in one row.

    The outputs, all or none (then K <= 4): table_offsets (N, 4) uint32, 16 * joint;
    weights_out (N, 4) float32; each row padded with (0, 0), and a padding joint outside
    the skin becomes 0; row_sums (N,) float64, the sums of the float32 weights in
    column order. When there is a problem they are not all written.
    """
    outputs = ()
    if table_offsets is not None or weights_out is not None or row_sums is not None:
        outputs = (
            _output("table_offsets", table_offsets, np.uint32),
            _output("weights_out", weights_out, np.float32),
            _output("row_sums", row_sums, np.float64),
        )
    return _ckernels.bind_fixed4(
        int(num_joints), _rows(joints, INTEGER_TYPES), _rows(weights, FLOAT_TYPES), *outputs
    )


def bind_counts(
    num_joints: int, joints: npt.ArrayLike, weights: npt.ArrayLike, indptr: np.ndarray
) -> tuple[str | None, int, int]:
    """``bind_fixed4``'s checks and counts, any number of columns, and in the same pass
    the CSR row pointers: indptr (N + 1,) int64, written, indptr[i + 1] the non-zero
    weights of rows 0..i.

    Returns (problem, nnz, max_influences), ``problem`` as for bind_fixed4.
    """
    return _ckernels.bind_counts(
        int(num_joints),
        _rows(joints, INTEGER_TYPES),
        _rows(weights, FLOAT_TYPES),
        _output("indptr", indptr, np.int64),
    )


def bind_compact(
    num_joints: int,
    fixed: bool,
    joints: npt.ArrayLike,
    weights: npt.ArrayLike,
    indptr: npt.ArrayLike,
    table_offsets: np.ndarray,
    weights_out: np.ndarray,
    row_sums: np.ndarray,
) -> None:
    """Influences that ``bind_counts`` found sound and counted into ``indptr``, laid out
    with their zero weights dropped; one pass.

    joints, weights: as for bind_fixed4, (N, K), any K. Each row's non-zero weights in
    column order become (16 * joint, the float32 weight), and row_sums (N,) float64
    their sums as stored (before the float32 rounding), in column order. CSR rows by
    ``indptr``: table_offsets (nnz,) uint32 and weights_out (nnz,) float32; or, if
    ``fixed`` (at most 4 non-zero weights a row), the fixed layout: (N, 4) of each,
    every row padded with (0, 0), ``indptr`` unused.

    ValueError if a non-zero weight names a joint outside 0..num_joints-1 or the rows
    do not fit ``indptr`` or the outputs (they are then not all written): the skinning
    kernels trust these offsets.
    """
    _ckernels.bind_compact(
        int(num_joints),
        bool(fixed),
        _rows(joints, INTEGER_TYPES),
        _rows(weights, FLOAT_TYPES),
        _input(indptr, np.int64),
        _output("table_offsets", table_offsets, np.uint32),
        _output("weights_out", weights_out, np.float32),
        _output("row_sums", row_sums, np.float64),
    )


# --- animation clips ----------------------------------------------------------
# Clip packs its tracks once; one call then samples them all at one or more times.

TRACK_FIELDS = 6  # joint, path, interpolation, key offset, key count, value offset
TRACK_PATHS = ("translation", "rotation", "scale")
TRACK_INTERPOLATIONS = ("STEP", "LINEAR", "CUBICSPLINE")


def sample_tracks(
    tracks: npt.ArrayLike,
    keys: npt.ArrayLike,
    values: npt.ArrayLike,
    rest: tuple[npt.ArrayLike, npt.ArrayLike, npt.ArrayLike],
    times: npt.ArrayLike,
    *,
    out: tuple[np.ndarray, np.ndarray, np.ndarray],
    tolerance: float = 0.0,
) -> bool:
    """Sample glTF keyframe tracks at (T,) ``times`` into poses prefilled with ``rest``.

    tracks: (C, TRACK_FIELDS) int64 rows (joint, path index into TRACK_PATHS,
    interpolation index into TRACK_INTERPOLATIONS, offset of the track's first key in
    ``keys``, its key count >= 1, offset of its first value in ``values``); keys: float64
    key times, each track's strictly increasing; values: float64, each track's keys'
    values flat, W per key (3, or 4 for rotations), 3 W per key for CUBICSPLINE (in-tangent,
    value, out-tangent). rest: (translations (J, 3), rotations (J, 4), scales (J, 3)).
    out: (translations (T, J, 3), rotations (T, J, 4), scales (T, J, 3)) float64; each
    time's rows start as ``rest`` and every track then writes its joint's row. Semantics
    are Clip's (skeleton_core/animation/clip.py). Indices and sizes are checked; key order
    is the caller's (Clip checks it once).

    Returns whether every output value is finite and every rotation's length within
    ``tolerance`` of 1 (what ``Pose`` requires, when ``tolerance`` is no looser).
    """
    translations, rotations, scales = out
    return _ckernels.sample_tracks(
        float(tolerance),
        _input(tracks, np.int64),
        _input(keys, np.float64),
        _input(values, np.float64),
        _input(rest[0], np.float64),
        _input(rest[1], np.float64),
        _input(rest[2], np.float64),
        _input(times, np.float64),
        _output("translations", translations, np.float64),
        _output("rotations", rotations, np.float64),
        _output("scales", scales, np.float64),
    )


# --- text parsing fast paths -------------------------------------------------
# Each returns ok=False on anything outside the plain, common grammar; the
# caller then falls back to the plain Python reader, which either accepts the
# unusual syntax or raises RigFormatError with the file and line.


def parse_obj(text: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, bool]:
    """Fast path for .obj bytes: returns (vertices (V, 3) float64, triangles (T, 3) int32, ok)."""
    text = _input(text, np.uint8)
    # Upper bounds ("v 0 0 0\n" is 8 bytes; a triangle needs 2 bytes per corner);
    # pages never written are never committed.
    vertices = np.empty((len(text) // 6 + 1, 3))
    triangles = np.empty((len(text) // 2 + 1, 3), dtype=np.int32)
    count_v, count_t, ok = _ckernels.parse_obj(text, vertices, triangles)
    return vertices[:count_v].copy(), triangles[:count_t].copy(), ok


def parse_table(text: npt.ArrayLike, columns: int) -> tuple[np.ndarray, bool]:
    """Fast path for .attach bytes: non-blank lines of exactly ``columns`` non-negative
    numbers. Returns (rows (R, columns) float64, ok)."""
    text = _input(text, np.uint8)
    columns = max(int(columns), 1)
    rows = np.empty((len(text) // (2 * columns) + 1, columns))
    count, ok = _ckernels.parse_table(text, columns, rows)
    return rows[:count].copy(), ok


def graph_components(indptr: npt.ArrayLike, targets: npt.ArrayLike) -> tuple[int, np.ndarray]:
    """(count, (n,) int64 labels) of the connected components of an undirected graph
    given as CSR rows: ``indptr`` (n + 1,) and ``targets``, each edge listed in either
    direction or both. Labels number the components in the order of their lowest node.
    As ``scipy.sparse.csgraph.connected_components(directed=False)`` finds them, without
    the transpose it builds (union-find)."""
    indptr = _input(indptr, np.int64)
    labels = np.empty(max(len(indptr) - 1, 0), dtype=np.int64)
    count = _ckernels.graph_components(indptr, _input(targets, np.int64), labels)
    return count, labels


def segments_blocked(
    grid: npt.ArrayLike,
    starts: npt.ArrayLike,
    ends: npt.ArrayLike,
    skip: npt.ArrayLike,
    points: npt.ArrayLike,
    faces: npt.ArrayLike,
    dims: npt.ArrayLike,
    indptr: npt.ArrayLike,
    triangles: npt.ArrayLike,
) -> np.ndarray:
    """(S,) bool: whether each segment ``starts[s] -> ends[s]`` ((S, 3)) crosses a
    triangle of ``points`` (P, 3) and ``faces`` (F, 3) at a segment parameter in
    (tmin, 1], leaving out the triangles having vertex ``skip[s]`` ((S,) int, -1: none).

    The triangles come through a uniform grid: ``grid`` (origin x, y, z, cell size,
    tmin), ``dims`` (3,) cells per axis, and CSR lists ``indptr`` (cells + 1,) and
    ``triangles`` of the triangles whose bounding box meets each cell (cells in x-major
    order: (x * dims[1] + y) * dims[2] + z). A cell must list every triangle meeting it."""
    starts = _input(starts, np.float64)
    out = np.empty(len(starts), dtype=np.uint8)
    _ckernels.segments_blocked(
        _input(grid, np.float64),
        starts,
        _input(ends, np.float64),
        _input(skip, np.int64),
        _input(points, np.float64),
        _input(faces, np.int64),
        _input(dims, np.int64),
        _input(indptr, np.int64),
        _input(triangles, np.int64),
        out,
    )
    return out.view(bool)


def ldl_solve(
    indptr: npt.ArrayLike,
    indices: npt.ArrayLike,
    data: npt.ArrayLike,
    diagonal: npt.ArrayLike,
    x: np.ndarray,
) -> np.ndarray:
    """``x`` (n, m) float64, C-contiguous, overwritten by L^-T D^-1 L^-1 x: the solution
    of (L D L^T) y = x for each of its m columns. L (n, n) is unit lower triangular,
    given as CSC ``indptr`` (n + 1,), ``indices`` and ``data`` (its diagonal entries, if
    stored, are not read); D = diag(``diagonal``) (n,). Returns ``x``."""
    x = _output("x", x, np.float64)
    _ckernels.ldl_solve(
        _input(indptr, np.int64),
        _input(indices, np.int64),
        _input(data, np.float64),
        _input(diagonal, np.float64),
        x,
    )
    return x


def nearest_segments(
    points: npt.ArrayLike, starts: npt.ArrayLike, ends: npt.ArrayLike, tolerance: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each of the (n, 3) ``points``' nearest of the B segments (B, 3) ``starts`` ->
    ``ends``: (distance (n,) float64 to the nearest, indptr (n + 1,) int64, segments
    int64), point i's segments within (1 + ``tolerance``) of that distance being
    ``segments[indptr[i]:indptr[i + 1]]``, in increasing order. The closest point on a
    segment is start + t (end - start), t clipped to [0, 1] (0 on a segment of no
    length)."""
    points = _input(points, np.float64)
    starts, ends = _input(starts, np.float64), _input(ends, np.float64)
    n = len(points)
    distance = np.empty(n, dtype=np.float64)
    indptr = np.empty(n + 1, dtype=np.int64)
    _ckernels.nearest_segments(float(tolerance), points, starts, ends, distance, indptr)
    segments = np.empty(int(indptr[-1]), dtype=np.int64)
    _ckernels.nearest_segments(float(tolerance), points, starts, ends, distance, indptr, segments)
    return distance, indptr, segments


# --- rows of edited weight matrices and the brush's pass ------------------------------
# A matrix as ``skeleton_core.model.edited_weights.EditedWeights`` keeps it: a CSR base
# (indptr, indices of int32 or int64, data float64) with some rows replaced by a patch
# (rows (P,) int64 increasing; indptr (P+1,) int64, indices int32, data float64): the
# seven arrays of ``EditedWeights.buffers()``, in that order. The kernels check them.

EditedBuffers = tuple[np.ndarray, ...]


def _index_input(array: np.ndarray) -> np.ndarray:
    """An index array as the kernels read it: int32 or int64 kept (a big base matrix's
    arrays are not copied), anything else as int64."""
    if array.dtype in (np.int32, np.int64) and array.flags.c_contiguous:
        return array
    return _input(array, np.int64)


def _edited_inputs(buffers: EditedBuffers) -> tuple[np.ndarray, ...]:
    indptr, indices, data, rows, patch_indptr, patch_indices, patch_data = buffers
    return (
        _index_input(indptr),
        _index_input(indices),
        _input(data, np.float64),
        _input(rows, np.int64),
        _input(patch_indptr, np.int64),
        _input(patch_indices, np.int32),
        _input(patch_data, np.float64),
    )


def paint_sums(
    joint: int, locks: npt.ArrayLike, buffers: EditedBuffers, rows: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """For each of the (K,) ``rows`` of an edited matrix: (sums (K, 3) float64, counts
    (K,) int64): the row's weight on ``joint``, the sum of its weights on the other
    joints the (J,) bool ``locks`` lock and on the rest (each in column order, from
    0.0); its number of entries. IndexError for a column outside 0..J-1."""
    rows = _input(rows, np.int64)
    sums = np.empty((len(rows), 3))
    counts = np.empty(len(rows), dtype=np.int64)
    locks = _input(locks, np.uint8)
    _ckernels.paint_sums(int(joint), locks, *_edited_inputs(buffers), rows, sums, counts)
    return sums, counts


class BrushRows(NamedTuple):
    """What ``paint_rows`` makes of each row: its new ``painted`` weight on the joint,
    the ``scale`` of its unlocked other joints, and an ``heir`` (-1: none) taking
    ``heir_value`` (all (K,))."""

    painted: np.ndarray
    scale: np.ndarray
    heirs: np.ndarray
    heir_values: np.ndarray


def paint_rows(
    joint: int,
    locks: npt.ArrayLike,
    buffers: EditedBuffers,
    rows: npt.ArrayLike,
    brush: BrushRows,
    capacity: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """The brush's new (K,) ``rows`` of an edited matrix: each row's entry on ``joint``
    becomes ``brush.painted``, those on ``locks``-ed joints stay, the others are
    multiplied by ``brush.scale``; zeros dropped; (joint, painted) inserted where the
    row had no entry there and painted > 0, (heir, heir_value) where heir >= 0 (a joint
    the row has no entry on), each in column order.

    Returns (changed (K,) bool: the rows that differ from the old, counts (K,) int64 of
    their entries (0 elsewhere), indices int32, data float64: the changed rows' entries
    one row after the other, largest |new - old| over the entries). ``capacity``: at
    least the rows' old entries plus 2 K."""
    rows = _input(rows, np.int64)
    count = len(rows)
    counts = np.empty(count, dtype=np.int64)
    changed = np.empty(count, dtype=np.uint8)
    indices = np.empty(capacity, dtype=np.int32)
    data = np.empty(capacity)
    entries, largest = _ckernels.paint_rows(
        int(joint),
        _input(locks, np.uint8),
        *_edited_inputs(buffers),
        rows,
        _input(brush.painted, np.float64),
        _input(brush.scale, np.float64),
        _input(brush.heirs, np.int64),
        _input(brush.heir_values, np.float64),
        counts,
        changed,
        indices,
        data,
    )
    return changed.view(bool), counts, indices[:entries], data[:entries], largest


def edited_rows(
    buffers: EditedBuffers, rows: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The (K,) ``rows`` of an edited matrix as CSR parts: (indptr (K+1,) int64,
    indices int32, data float64)."""
    inputs, rows = _edited_inputs(buffers), _input(rows, np.int64)
    indptr = np.empty(len(rows) + 1, dtype=np.int64)
    _ckernels.edited_copy(*inputs, rows, indptr)
    indices = np.empty(int(indptr[-1]), dtype=np.int32)
    data = np.empty(int(indptr[-1]))
    _ckernels.edited_copy(*inputs, rows, indptr, indices, data)
    return indptr, indices, data


def edited_differ(first: EditedBuffers, second: EditedBuffers, rows: npt.ArrayLike) -> np.ndarray:
    """(K,) bool: where the ``rows`` of two edited matrices (of as many rows) differ, in
    their entries' number, columns or values."""
    rows = _input(rows, np.int64)
    out = np.empty(len(rows), dtype=np.uint8)
    _ckernels.edited_differ(*_edited_inputs(first), *_edited_inputs(second), rows, out)
    return out.view(bool)


def largest_weights(
    columns: npt.ArrayLike, k: int, drop_below: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each row's ``k`` largest positive values of the (n, m) values given column by
    column, ``columns`` (m, n) (a Fortran-ordered (n, m) array's transpose), less those
    below ``drop_below`` times their sum, normalised to sum 1: CSR (indptr (n + 1,)
    int64, indices int64 in increasing column order, data float64). NaN counts as 0;
    among equal values the lower column is kept. A row with no positive value is
    empty."""
    columns = _input(columns, np.float64)
    n = columns.shape[1] if columns.ndim == 2 else 0
    indptr = np.empty(n + 1, dtype=np.int64)
    _ckernels.largest_weights(float(drop_below), int(k), columns, indptr)
    indices = np.empty(int(indptr[-1]), dtype=np.int64)
    data = np.empty(int(indptr[-1]), dtype=np.float64)
    _ckernels.largest_weights(float(drop_below), int(k), columns, indptr, indices, data)
    return indptr, indices, data
