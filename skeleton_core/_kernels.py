"""Compiled kernels (numba, cached on disk): skinning, normals and text parsing.

Everything here is an implementation detail behind ``Rig.skin``,
``VertexNormals`` and the format readers; each has a plain reference in the tests.
"""

from __future__ import annotations

import os

# OpenMP workers that spin while waiting turn a busy CPU into 10-50x slower
# poses (measured: 0.55 ms -> 25 ms beside two busy processes); passive ones
# cost ~5% when idle. Set before numba loads its OpenMP threading layer.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba as nb
import numpy as np

_JIT = {"cache": True, "nogil": True}


# --- forward kinematics ------------------------------------------------------


@nb.njit(**_JIT)
def forward_kinematics(offsets, parents, order, angles, world):  # pragma: no cover - jitted
    """W_j = W_parent L_j, L_j = Translate(t_j) Rx Ry Rz, visiting parents before children.

    offsets: (J, 3), parents: (J,) int, order: (J,) topological order,
    angles: (J, 3) radians, world: (J, 4, 4) float64 output.
    """
    local = np.empty((3, 4))
    for j in order:
        cx, cy, cz = np.cos(angles[j, 0]), np.cos(angles[j, 1]), np.cos(angles[j, 2])
        sx, sy, sz = np.sin(angles[j, 0]), np.sin(angles[j, 1]), np.sin(angles[j, 2])
        local[0, 0] = cy * cz
        local[0, 1] = -cy * sz
        local[0, 2] = sy
        local[1, 0] = sx * sy * cz + cx * sz
        local[1, 1] = cx * cz - sx * sy * sz
        local[1, 2] = -sx * cy
        local[2, 0] = sx * sz - cx * sy * cz
        local[2, 1] = cx * sy * sz + sx * cz
        local[2, 2] = cx * cy
        local[0, 3] = offsets[j, 0]
        local[1, 3] = offsets[j, 1]
        local[2, 3] = offsets[j, 2]
        p = parents[j]
        for r in range(3):
            for c in range(4):
                if p < 0:
                    world[j, r, c] = local[r, c]
                else:
                    value = (
                        world[p, r, 0] * local[0, c]
                        + world[p, r, 1] * local[1, c]
                        + world[p, r, 2] * local[2, c]
                    )
                    world[j, r, c] = value + world[p, r, 3] if c == 3 else value
        world[j, 3, 0] = 0.0
        world[j, 3, 1] = 0.0
        world[j, 3, 2] = 0.0
        world[j, 3, 3] = 1.0


# --- linear blend skinning ---------------------------------------------------
# Weights arrive as (offset, weight) pairs, offset = 12 * joint into the flat
# (J * 12,) table of M_j = W_j B_j^-1 rows. Premultiplied offsets keep an
# integer multiply off each influence's load chain, which measurably matters.


@nb.njit(inline="always", fastmath={"contract"}, **_JIT)
def _influence(table, offset, weight, x, y, z, row):  # pragma: no cover - jitted
    o = offset + 4 * row
    return weight * (table[o] * x + table[o + 1] * y + table[o + 2] * z + table[o + 3])


@nb.njit(inline="always", fastmath={"contract"}, **_JIT)
def _skin_csr_vertex(i, rest, indptr, offsets, weights, table, out):  # pragma: no cover
    x = np.float64(rest[i, 0])
    y = np.float64(rest[i, 1])
    z = np.float64(rest[i, 2])
    ox = 0.0
    oy = 0.0
    oz = 0.0
    for k in range(indptr[i], indptr[i + 1]):
        o = offsets[k]
        w = np.float64(weights[k])
        ox += _influence(table, o, w, x, y, z, 0)
        oy += _influence(table, o, w, x, y, z, 1)
        oz += _influence(table, o, w, x, y, z, 2)
    out[i, 0] = ox
    out[i, 1] = oy
    out[i, 2] = oz


@nb.njit(inline="always", fastmath={"contract"}, **_JIT)
def _skin_ell4_vertex(i, rest, offsets, weights, table, out):  # pragma: no cover
    x = np.float64(rest[i, 0])
    y = np.float64(rest[i, 1])
    z = np.float64(rest[i, 2])
    o0, o1, o2, o3 = offsets[i, 0], offsets[i, 1], offsets[i, 2], offsets[i, 3]
    w0, w1 = np.float64(weights[i, 0]), np.float64(weights[i, 1])
    w2, w3 = np.float64(weights[i, 2]), np.float64(weights[i, 3])
    for row in range(3):
        out[i, row] = (
            _influence(table, o0, w0, x, y, z, row) + _influence(table, o1, w1, x, y, z, row)
        ) + (_influence(table, o2, w2, x, y, z, row) + _influence(table, o3, w3, x, y, z, row))


@nb.njit(parallel=True, fastmath={"contract"}, **_JIT)
def skin_csr(rest, indptr, offsets, weights, table, out):  # pragma: no cover - jitted
    """p_i' = sum_k w_k M_{j_k} p_i over one CSR row of influences per vertex.

    rest: (N, 3) float32; indptr: (N+1,) uint; offsets: (nnz,) uint32 (12 * joint);
    weights: (nnz,) float32; table: (J * 12,) float64; out: (N, 3) float32.
    """
    for i in nb.prange(rest.shape[0]):
        _skin_csr_vertex(i, rest, indptr, offsets, weights, table, out)


@nb.njit(parallel=True, fastmath={"contract"}, **_JIT)
def skin_ell4(rest, offsets, weights, table, out):  # pragma: no cover - jitted
    """The same sum for rigs of at most 4 influences per vertex, padded to exactly 4.

    Straight-line code with no inner loop runs about 15% faster than the CSR loop.
    offsets: (N, 4) uint32; weights: (N, 4) float32 (padding has weight 0).
    """
    for i in nb.prange(rest.shape[0]):
        _skin_ell4_vertex(i, rest, offsets, weights, table, out)


@nb.njit(parallel=True, fastmath={"contract"}, **_JIT)
def skin_csr_rows(rows, rest, indptr, offsets, weights, table, out):  # pragma: no cover
    """skin_csr for the vertices listed in ``rows`` (int64) only; the others keep their value."""
    for k in nb.prange(rows.shape[0]):
        _skin_csr_vertex(rows[k], rest, indptr, offsets, weights, table, out)


@nb.njit(parallel=True, fastmath={"contract"}, **_JIT)
def skin_ell4_rows(rows, rest, offsets, weights, table, out):  # pragma: no cover
    """skin_ell4 for the vertices listed in ``rows`` (int64) only."""
    for k in nb.prange(rows.shape[0]):
        _skin_ell4_vertex(rows[k], rest, offsets, weights, table, out)


# --- vertex normals ----------------------------------------------------------


@nb.njit(inline="always", **_JIT)
def _face_normal(f, points, faces, out):  # pragma: no cover - jitted
    a = faces[f, 0]
    b = faces[f, 1]
    c = faces[f, 2]
    ux = points[b, 0] - points[a, 0]
    uy = points[b, 1] - points[a, 1]
    uz = points[b, 2] - points[a, 2]
    vx = points[c, 0] - points[a, 0]
    vy = points[c, 1] - points[a, 1]
    vz = points[c, 2] - points[a, 2]
    out[f, 0] = uy * vz - uz * vy
    out[f, 1] = uz * vx - ux * vz
    out[f, 2] = ux * vy - uy * vx


@nb.njit(inline="always", **_JIT)
def _vertex_normal(i, face_normals, indptr, incident_faces, out):  # pragma: no cover - jitted
    nx = 0.0
    ny = 0.0
    nz = 0.0
    for k in range(indptr[i], indptr[i + 1]):
        f = incident_faces[k]
        nx += face_normals[f, 0]
        ny += face_normals[f, 1]
        nz += face_normals[f, 2]
    length = np.sqrt(nx * nx + ny * ny + nz * nz)
    scale = 1.0 / length if length > 0.0 else 0.0
    out[i, 0] = nx * scale
    out[i, 1] = ny * scale
    out[i, 2] = nz * scale


@nb.njit(parallel=True, **_JIT)
def face_area_normals(points, faces, out):  # pragma: no cover - jitted
    """Cross products (b - a) x (c - a): normals of length twice the face area.

    points: (N, 3) float32, faces: (F, 3) uint32, out: (F, 3) float32.
    """
    for f in nb.prange(faces.shape[0]):
        _face_normal(f, points, faces, out)


@nb.njit(parallel=True, **_JIT)
def sum_and_normalize(face_normals, indptr, incident_faces, out):  # pragma: no cover - jitted
    """out_i = normalize(sum of the normals of the faces around vertex i).

    Gathering per vertex (rather than scattering per face) keeps it race-free in parallel.
    face_normals: (F, 3) float32; indptr: (N+1,), incident_faces: (3F,) uint32; out: (N, 3).
    """
    for i in nb.prange(out.shape[0]):
        _vertex_normal(i, face_normals, indptr, incident_faces, out)


@nb.njit(parallel=True, **_JIT)
def face_area_normals_rows(rows, points, faces, out):  # pragma: no cover - jitted
    """face_area_normals for the faces listed in ``rows`` (int64) only."""
    for k in nb.prange(rows.shape[0]):
        _face_normal(rows[k], points, faces, out)


@nb.njit(parallel=True, **_JIT)
def sum_and_normalize_rows(rows, face_normals, indptr, incident_faces, out):  # pragma: no cover
    """sum_and_normalize for the vertices listed in ``rows`` (int64) only."""
    for k in nb.prange(rows.shape[0]):
        _vertex_normal(rows[k], face_normals, indptr, incident_faces, out)


# --- text parsing fast paths -------------------------------------------------
# Each returns ok=False on anything outside the plain, common grammar; the
# caller then falls back to the plain Python reader, which either accepts the
# unusual syntax or raises RigFormatError with the file and line.

_POW10 = np.array([10.0**k for k in range(23)])


@nb.njit(inline="always", **_JIT)
def _is_space(c):  # pragma: no cover - jitted
    return c == 32 or c == 9 or c == 13 or c == 11 or c == 12


@nb.njit(**_JIT)
def _skip_spaces(buf, pos, end):  # pragma: no cover - jitted
    while pos < end and _is_space(buf[pos]):
        pos += 1
    return pos


@nb.njit(**_JIT)
def _token_ends(buf, pos, end):  # pragma: no cover - jitted
    return pos >= end or _is_space(buf[pos]) or buf[pos] == 10


@nb.njit(inline="always", **_JIT)
def _digits(buf, pos, end, mantissa, digits):  # pragma: no cover - jitted
    """Read decimal digits into ``mantissa``, counting significant ones in ``digits``.

    Returns (pos, mantissa, digits, digits read, ok); not ok past 18 significant
    digits, where the int64 mantissa would overflow.
    """
    start = pos
    while pos < end and 48 <= buf[pos] <= 57:
        if mantissa > 0 or buf[pos] != 48:
            digits += 1
            if digits > 18:
                return pos, mantissa, digits, pos - start, False
            mantissa = mantissa * 10 + (buf[pos] - 48)
        pos += 1
    return pos, mantissa, digits, pos - start, True


@nb.njit(**_JIT)
def _parse_float(buf, pos, end):  # pragma: no cover - jitted
    """Parse [+-]digits[.digits][(e|E)[+-]digits] exactly; returns (value, pos, ok).

    Exact (correctly rounded) only in Clinger's fast case: a mantissa below 2^53
    and a power of ten within 10^±22. Anything else reports ok=False.
    """
    negative = False
    if pos < end and (buf[pos] == 43 or buf[pos] == 45):
        negative = buf[pos] == 45
        pos += 1
    pos, mantissa, digits, whole, ok = _digits(buf, pos, end, 0, 0)
    if not ok:
        return 0.0, pos, False
    fraction = 0
    if pos < end and buf[pos] == 46:  # '.'
        pos, mantissa, digits, fraction, ok = _digits(buf, pos + 1, end, mantissa, digits)
        if not ok:
            return 0.0, pos, False
    if whole + fraction == 0:
        return 0.0, pos, False
    exponent = -fraction
    if pos < end and (buf[pos] == 101 or buf[pos] == 69):  # 'e' / 'E'
        pos += 1
        exp_negative = False
        if pos < end and (buf[pos] == 43 or buf[pos] == 45):
            exp_negative = buf[pos] == 45
            pos += 1
        if pos >= end or not (48 <= buf[pos] <= 57):
            return 0.0, pos, False
        e = 0
        while pos < end and 48 <= buf[pos] <= 57:
            if e < 10000:
                e = e * 10 + (buf[pos] - 48)
            pos += 1
        exponent += -e if exp_negative else e
    if not _token_ends(buf, pos, end):
        return 0.0, pos, False
    if mantissa == 0:
        value = 0.0
    elif mantissa > 9007199254740992 or exponent < -22 or exponent > 22:
        return 0.0, pos, False
    elif exponent < 0:
        value = np.float64(mantissa) / _POW10[-exponent]
    else:
        value = np.float64(mantissa) * _POW10[exponent]
    return (-value if negative else value), pos, True


@nb.njit(**_JIT)
def _parse_int(buf, pos, end):  # pragma: no cover - jitted
    """Parse [-]digits; returns (value, pos, ok). Does not require a token end."""
    negative = False
    if pos < end and buf[pos] == 45:
        negative = True
        pos += 1
    start = pos
    value = 0
    while pos < end and 48 <= buf[pos] <= 57:
        if pos - start > 15:
            return 0, pos, False
        value = value * 10 + (buf[pos] - 48)
        pos += 1
    if pos == start:
        return 0, pos, False
    return (-value if negative else value), pos, True


@nb.njit(**_JIT)
def _line_end(buf, pos, end):  # pragma: no cover - jitted
    while pos < end and buf[pos] != 10:
        pos += 1
    return pos


@nb.njit(**_JIT)
def parse_obj(buf):  # pragma: no cover - jitted
    """Fast path for .obj: returns (vertices (V,3) f64, triangles (T,3) i32, ok)."""
    end = buf.shape[0]
    vertices = np.empty((end // 6 + 1, 3), dtype=np.float64)
    triangles = np.empty((end // 2 + 1, 3), dtype=np.int32)
    nv = 0
    nt = 0
    max_index = -1
    pos = 0
    while pos < end:
        pos = _skip_spaces(buf, pos, end)
        line_end = _line_end(buf, pos, end)
        if pos + 1 < line_end and buf[pos] == 118 and _is_space(buf[pos + 1]):  # 'v '
            pos += 1
            count = 0
            while True:
                pos = _skip_spaces(buf, pos, line_end)
                if pos >= line_end:
                    break
                value, pos, ok = _parse_float(buf, pos, line_end)
                if not ok:
                    return vertices[:0], triangles[:0], False
                if count < 3:
                    vertices[nv, count] = value
                count += 1
            if count < 3:
                return vertices[:0], triangles[:0], False
            nv += 1
        elif pos + 1 < line_end and buf[pos] == 102 and _is_space(buf[pos + 1]):  # 'f '
            pos += 1
            corners = 0
            first = 0
            previous = 0
            while True:
                pos = _skip_spaces(buf, pos, line_end)
                if pos >= line_end:
                    break
                index, pos, ok = _parse_int(buf, pos, line_end)
                if not ok or index == 0:
                    return vertices[:0], triangles[:0], False
                for _ in range(2):  # optional /t and /n parts
                    if pos < line_end and buf[pos] == 47:
                        pos += 1
                        if pos < line_end and (buf[pos] == 45 or 48 <= buf[pos] <= 57):
                            _, pos, ok = _parse_int(buf, pos, line_end)
                            if not ok:
                                return vertices[:0], triangles[:0], False
                if not _token_ends(buf, pos, line_end):
                    return vertices[:0], triangles[:0], False
                if index < 0:
                    index = nv + index
                    if index < 0:
                        return vertices[:0], triangles[:0], False
                else:
                    index -= 1
                    if index > max_index:
                        max_index = index
                if corners == 0:
                    first = index
                elif corners >= 2:
                    triangles[nt, 0] = first
                    triangles[nt, 1] = previous
                    triangles[nt, 2] = index
                    nt += 1
                previous = index
                corners += 1
            if corners < 3:
                return vertices[:0], triangles[:0], False
        elif pos < line_end and buf[pos] != 35:  # any other statement but a comment
            # Ignored statements (vn, vt, o, g, s, usemtl, ...) must still be text
            # the plain reader agrees to ignore: a lone 'v' or 'f' is not, nor one
            # followed straight by a comment ('v#...'), which the plain reader rejects.
            if (buf[pos] == 118 or buf[pos] == 102) and (line_end - pos == 1 or buf[pos + 1] == 35):
                return vertices[:0], triangles[:0], False
        pos = line_end + 1
    if max_index >= nv:
        return vertices[:0], triangles[:0], False
    return vertices[:nv], triangles[:nt], True


@nb.njit(**_JIT)
def parse_table(buf, columns):  # pragma: no cover - jitted
    """Fast path for .attach: non-blank lines of exactly ``columns`` non-negative numbers.

    Returns (rows (R, columns) float64, ok).
    """
    end = buf.shape[0]
    rows = np.empty((end // (2 * max(columns, 1)) + 1, max(columns, 1)), dtype=np.float64)
    nrows = 0
    pos = 0
    while pos < end:
        pos = _skip_spaces(buf, pos, end)
        line_end = _line_end(buf, pos, end)
        if pos < line_end:
            count = 0
            while True:
                pos = _skip_spaces(buf, pos, line_end)
                if pos >= line_end:
                    break
                value, pos, ok = _parse_float(buf, pos, line_end)
                if not ok or count >= columns or value < 0.0:
                    return rows[:0], False
                rows[nrows, count] = value
                count += 1
            if count != columns:
                return rows[:0], False
            nrows += 1
        pos = line_end + 1
    return rows[:nrows, :columns], True
