/* Compiled kernels behind skeleton_core.native: forward kinematics, linear
 * blend skinning, vertex normals and the text-parsing fast paths.
 *
 * C11 with OpenMP (and GCC's vector extension, which clang shares), built when
 * the package is installed (setup.py). Arrays arrive as C-contiguous buffers
 * whose dtypes skeleton_core/native/__init__.py has checked. This file checks every
 * buffer size and every row list, then releases the GIL for the loop. The index
 * arrays that stay fixed for a mesh (faces, weight offsets, row pointers) are
 * checked once where they are built, in SkinWeights and VertexNormals, not on
 * every pose. Each kernel has a plain reference in the tests.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <string.h>

/* Below this many items a parallel region costs more than it saves. */
#define PARALLEL_MIN 4096

/* --- argument handling ---------------------------------------------------- */

typedef struct {
    Py_buffer view;
    const char *name;
} Arg;

static void release(Arg *args, int count) {
    for (int k = 0; k < count; k++)
        if (args[k].view.obj) PyBuffer_Release(&args[k].view);
}

/* Release every buffer of an Arg array (those never acquired are skipped). */
#define RELEASE(args) release(args, (int)(sizeof(args) / sizeof((args)[0])))

/* Size in items of `arg`, whose items are `itemsize` bytes; -1 with an error set. */
static Py_ssize_t items(const Arg *arg, Py_ssize_t itemsize) {
    if (arg->view.len % itemsize) {
        PyErr_Format(PyExc_ValueError, "%s: %zd bytes is not a whole number of items",
                     arg->name, arg->view.len);
        return -1;
    }
    return arg->view.len / itemsize;
}

static int expect(const Arg *arg, Py_ssize_t itemsize, Py_ssize_t count) {
    if (arg->view.len != itemsize * count) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd items of %zd bytes, got %zd bytes",
                     arg->name, count, itemsize, arg->view.len);
        return -1;
    }
    return 0;
}

/* Parse positional buffers: `spec` has one letter per argument, 'r' read-only or
 * 'w' writable; those after a '|' are optional (their views stay empty). */
static int get_buffers(PyObject *tuple, const char *spec, Arg *args, const char **names) {
    const char *bar = strchr(spec, '|');
    Py_ssize_t given = PyTuple_GET_SIZE(tuple), most = (Py_ssize_t)strlen(spec) - (bar != NULL);
    Py_ssize_t least = bar ? bar - spec : most;
    if (given < least || given > most) {
        PyErr_Format(PyExc_TypeError, "expected %zd to %zd arguments, got %zd", least, most,
                     given);
        return -1;
    }
    for (Py_ssize_t k = 0, letter = 0; k < given; k++, letter++) {
        if (spec[letter] == '|') letter++;
        args[k].name = names[k];
        int flags = PyBUF_C_CONTIGUOUS | (spec[letter] == 'w' ? PyBUF_WRITABLE : 0);
        if (PyObject_GetBuffer(PyTuple_GET_ITEM(tuple, k), &args[k].view, flags) < 0) {
            release(args, (int)k);
            return -1;
        }
    }
    return 0;
}

/* The optional row list `arg`, each row < limit: sets *rows (NULL when absent: every
 * row) and *count, the number of rows to do. */
static int optional_rows(const Arg *arg, Py_ssize_t limit, const int64_t **rows,
                         Py_ssize_t *count) {
    *rows = NULL, *count = limit;
    if (!arg->view.obj) return 0;
    if ((*count = items(arg, 8)) < 0) return -1;
    *rows = arg->view.buf;
    for (Py_ssize_t k = 0; k < *count; k++)
        if ((*rows)[k] < 0 || (*rows)[k] >= limit) {
            PyErr_Format(PyExc_IndexError, "row %lld outside 0..%zd", (long long)(*rows)[k],
                         limit - 1);
            return -1;
        }
    return 0;
}

/* This thread's share [*begin, *end) of `count` items, inside a parallel region. */
static void thread_share(Py_ssize_t count, Py_ssize_t *begin, Py_ssize_t *end) {
    Py_ssize_t threads = omp_get_num_threads(), me = omp_get_thread_num();
    *begin = count * me / threads;
    *end = count * (me + 1) / threads;
}

/* --- forward kinematics ----------------------------------------------------- */
/* L_j = T(t_j) R(q_j) [Rx(rx) Ry(ry) Rz(rz)] S(s_j), W_j = W_parent L_j. The Euler
 * factor is there only when `euler` is given (the spin boxes' edit, relative to the
 * rest rotation q_j). An identity q_j or a unit s_j is skipped, not multiplied in:
 * 6.837 rigs then get exactly the Euler matrices they always had. */

/* 3x3 rotation of the unit quaternion (x, y, z, w), row-major. */
static void quaternion_matrix(const double *q, double r[3][3]) {
    double x = q[0], y = q[1], z = q[2], w = q[3];
    r[0][0] = 1 - 2 * (y * y + z * z), r[0][1] = 2 * (x * y - z * w), r[0][2] = 2 * (x * z + y * w);
    r[1][0] = 2 * (x * y + z * w), r[1][1] = 1 - 2 * (x * x + z * z), r[1][2] = 2 * (y * z - x * w);
    r[2][0] = 2 * (x * z - y * w), r[2][1] = 2 * (y * z + x * w), r[2][2] = 1 - 2 * (x * x + y * y);
}

/* Rx(rx) Ry(ry) Rz(rz), row-major. */
static void euler_xyz_matrix(const double *angles, double r[3][3]) {
    double cx = cos(angles[0]), cy = cos(angles[1]), cz = cos(angles[2]);
    double sx = sin(angles[0]), sy = sin(angles[1]), sz = sin(angles[2]);
    r[0][0] = cy * cz, r[0][1] = -cy * sz, r[0][2] = sy;
    r[1][0] = sx * sy * cz + cx * sz, r[1][1] = cx * cz - sx * sy * sz, r[1][2] = -sx * cy;
    r[2][0] = sx * sz - cx * sy * cz, r[2][1] = cx * sy * sz + sx * cz, r[2][2] = cx * cy;
}

static void local_transform(const double *t, const double *q, const double *s,
                            const double *angles, double local[3][4]) {
    double r[3][3];
    int identity = q[0] == 0.0 && q[1] == 0.0 && q[2] == 0.0 && q[3] == 1.0;
    if (angles && identity) {
        euler_xyz_matrix(angles, r);
    } else if (identity) {
        for (int row = 0; row < 3; row++)
            for (int c = 0; c < 3; c++) r[row][c] = row == c ? 1.0 : 0.0;
    } else {
        quaternion_matrix(q, r);
        if (angles) {
            double e[3][3], rest[3][3];
            euler_xyz_matrix(angles, e);
            memcpy(rest, r, sizeof rest);
            for (int row = 0; row < 3; row++)
                for (int c = 0; c < 3; c++)
                    r[row][c] = rest[row][0] * e[0][c] + rest[row][1] * e[1][c] +
                                rest[row][2] * e[2][c];
        }
    }
    for (int row = 0; row < 3; row++) {
        for (int c = 0; c < 3; c++) local[row][c] = s[c] == 1.0 ? r[row][c] : r[row][c] * s[c];
        local[row][3] = t[row];
    }
}

/* forward_kinematics(translations, rotations, scales, parents, order, world[, euler]) */
static PyObject *forward_kinematics(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"translations", "rotations", "scales", "parents",
                                  "order",        "world",     "euler"};
    Arg a[7] = {0};
    if (get_buffers(tuple, "rrrrrw|r", a, names) < 0) return NULL;
    Py_ssize_t J = items(&a[3], 8);
    if (J < 0 || expect(&a[0], 8, 3 * J) || expect(&a[1], 8, 4 * J) || expect(&a[2], 8, 3 * J) ||
        expect(&a[4], 8, J) || expect(&a[5], 8, 16 * J) || (a[6].view.obj && expect(&a[6], 8, 3 * J)))
        goto fail;
    const double *translations = a[0].view.buf, *rotations = a[1].view.buf;
    const double *scales = a[2].view.buf, *euler = a[6].view.obj ? a[6].view.buf : NULL;
    const int64_t *parents = a[3].view.buf, *order = a[4].view.buf;
    double *world = a[5].view.buf;
    /* The loop below indexes with these: check them first. */
    for (Py_ssize_t k = 0; k < J; k++) {
        int64_t j = order[k];
        if (j < 0 || j >= J || parents[j] < -1 || parents[j] >= J) {
            PyErr_SetString(PyExc_ValueError, "order or parents out of range");
            goto fail;
        }
    }
    for (Py_ssize_t k = 0; k < J; k++) {
        int64_t j = order[k], p = parents[j];
        double local[3][4];
        local_transform(translations + 3 * j, rotations + 4 * j, scales + 3 * j,
                        euler ? euler + 3 * j : NULL, local);
        double *w = world + 16 * j;
        if (p < 0) {
            for (int row = 0; row < 3; row++)
                for (int c = 0; c < 4; c++) w[4 * row + c] = local[row][c];
        } else {
            const double *wp = world + 16 * p;
            for (int row = 0; row < 3; row++)
                for (int c = 0; c < 4; c++) {
                    double value = wp[4 * row] * local[0][c] + wp[4 * row + 1] * local[1][c] +
                                   wp[4 * row + 2] * local[2][c];
                    w[4 * row + c] = c == 3 ? value + wp[4 * row + 3] : value;
                }
        }
        w[12] = 0.0, w[13] = 0.0, w[14] = 0.0, w[15] = 1.0;
    }
    RELEASE(a);
    Py_RETURN_NONE;
fail:
    RELEASE(a);
    return NULL;
}

/* --- linear blend skinning -------------------------------------------------- */
/* The table holds each joint's M_j = W_j IBM_j transposed, (J, 4, 4): its rows
 * are M_j's columns, so M_j p = col0 x + col1 y + col2 z + col3 is three 4-wide
 * multiply-adds. Weights arrive as (offset, weight) pairs, offset = 16 * joint
 * (premultiplied: no integer multiply on each influence's load chain). */

typedef double vec4 __attribute__((vector_size(32)));

/* The hot loops also get an AVX2 + FMA build, picked at load time on CPUs that
 * have it (measured 1.8x on 1M vertices); elsewhere the baseline build runs.
 * BASELINE_ONLY lets the tests build the baseline alone and compare. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(BASELINE_ONLY)
#define VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define VECTOR_CLONES
#endif

static inline vec4 load4(const double *p) {
    vec4 v;
    memcpy(&v, p, sizeof v);
    return v;
}

/* M_j p for the joint whose transposed matrix starts at `t`. */
static inline vec4 transformed(const double *t, double x, double y, double z) {
    return load4(t) * x + load4(t + 4) * y + load4(t + 8) * z + load4(t + 12);
}

static inline void store3(float *out, vec4 v) {
    out[0] = (float)v[0], out[1] = (float)v[1], out[2] = (float)v[2];
}

/* Vertices rows[begin..end), or begin..end when rows is NULL. */
VECTOR_CLONES
static void skin_csr_range(Py_ssize_t begin, Py_ssize_t end, const int64_t *rows,
                           const float *rest, const int64_t *indptr, const uint32_t *offsets,
                           const float *weights, const double *table, float *out) {
    for (Py_ssize_t k = begin; k < end; k++) {
        int64_t i = rows ? rows[k] : k;
        double x = rest[3 * i], y = rest[3 * i + 1], z = rest[3 * i + 2];
        vec4 sum = {0.0, 0.0, 0.0, 0.0};
        for (int64_t n = indptr[i]; n < indptr[i + 1]; n++)
            sum += (double)weights[n] * transformed(table + offsets[n], x, y, z);
        store3(out + 3 * i, sum);
    }
}

/* Exactly 4 influences per vertex (padding has weight 0): straight-line code. */
VECTOR_CLONES
static void skin_fixed4_range(Py_ssize_t begin, Py_ssize_t end, const int64_t *rows,
                            const float *rest, const uint32_t *offsets, const float *weights,
                            const double *table, float *out) {
    for (Py_ssize_t k = begin; k < end; k++) {
        int64_t i = rows ? rows[k] : k;
        double x = rest[3 * i], y = rest[3 * i + 1], z = rest[3 * i + 2];
        const uint32_t *o = offsets + 4 * i;
        const float *w = weights + 4 * i;
        store3(out + 3 * i, ((double)w[0] * transformed(table + o[0], x, y, z) +
                             (double)w[1] * transformed(table + o[1], x, y, z)) +
                                ((double)w[2] * transformed(table + o[2], x, y, z) +
                                 (double)w[3] * transformed(table + o[3], x, y, z)));
    }
}

/* skin_csr(rest, indptr, offsets, weights, table, out[, rows]) */
static PyObject *skin_csr(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"rest", "indptr", "table_offsets", "weights", "table", "out", "rows"};
    Arg a[7] = {0};
    if (get_buffers(tuple, "rrrrrw|r", a, names) < 0) return NULL;
    Py_ssize_t N = items(&a[0], 12), nnz = items(&a[2], 4), K;
    const int64_t *indptr = a[1].view.buf, *rows;
    if (N < 0 || nnz < 0 || expect(&a[1], 8, N + 1) || expect(&a[3], 4, nnz) ||
        expect(&a[5], 4, 3 * N) || optional_rows(&a[6], N, &rows, &K))
        goto fail;
    if (indptr[0] != 0 || indptr[N] != nnz) {
        PyErr_SetString(PyExc_ValueError, "indptr does not span the influences");
        goto fail;
    }
    Py_BEGIN_ALLOW_THREADS
#pragma omp parallel if (K > PARALLEL_MIN)
    {
        Py_ssize_t begin, end;
        thread_share(K, &begin, &end);
        skin_csr_range(begin, end, rows, a[0].view.buf, indptr, a[2].view.buf, a[3].view.buf,
                       a[4].view.buf, a[5].view.buf);
    }
    Py_END_ALLOW_THREADS
    RELEASE(a);
    Py_RETURN_NONE;
fail:
    RELEASE(a);
    return NULL;
}

/* skin_fixed4(rest, offsets, weights, table, out[, rows]) */
static PyObject *skin_fixed4(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"rest", "table_offsets", "weights", "table", "out", "rows"};
    Arg a[6] = {0};
    if (get_buffers(tuple, "rrrrw|r", a, names) < 0) return NULL;
    Py_ssize_t N = items(&a[0], 12), K;
    const int64_t *rows;
    if (N < 0 || expect(&a[1], 4, 4 * N) || expect(&a[2], 4, 4 * N) ||
        expect(&a[4], 4, 3 * N) || optional_rows(&a[5], N, &rows, &K))
        goto fail;
    Py_BEGIN_ALLOW_THREADS
#pragma omp parallel if (K > PARALLEL_MIN)
    {
        Py_ssize_t begin, end;
        thread_share(K, &begin, &end);
        skin_fixed4_range(begin, end, rows, a[0].view.buf, a[1].view.buf, a[2].view.buf,
                        a[3].view.buf, a[4].view.buf);
    }
    Py_END_ALLOW_THREADS
    RELEASE(a);
    Py_RETURN_NONE;
fail:
    RELEASE(a);
    return NULL;
}

/* --- vertex normals --------------------------------------------------------- */

/* Faces rows[begin..end), or begin..end when rows is NULL: (b - a) x (c - a). */
static void face_normals_range(Py_ssize_t begin, Py_ssize_t end, const int64_t *rows,
                               const float *p, const uint32_t *faces, float *out) {
    for (Py_ssize_t k = begin; k < end; k++) {
        int64_t f = rows ? rows[k] : k;
        const float *a = p + 3 * faces[3 * f], *b = p + 3 * faces[3 * f + 1],
                    *c = p + 3 * faces[3 * f + 2];
        float ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
        float vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
        out[3 * f] = uy * vz - uz * vy;
        out[3 * f + 1] = uz * vx - ux * vz;
        out[3 * f + 2] = ux * vy - uy * vx;
    }
}

/* Vertices rows[begin..end), or begin..end: the normalised sum of the normals of the
 * faces around each. Gathering per vertex (not scattering per face) is race-free. */
static void vertex_normals_range(Py_ssize_t begin, Py_ssize_t end, const int64_t *rows,
                                 const float *face_normals, const uint32_t *indptr,
                                 const uint32_t *incident_faces, float *out) {
    for (Py_ssize_t k = begin; k < end; k++) {
        int64_t i = rows ? rows[k] : k;
        double nx = 0.0, ny = 0.0, nz = 0.0;
        for (uint32_t n = indptr[i]; n < indptr[i + 1]; n++) {
            const float *normal = face_normals + 3 * (int64_t)incident_faces[n];
            nx += normal[0], ny += normal[1], nz += normal[2];
        }
        double length = sqrt(nx * nx + ny * ny + nz * nz);
        double scale = length > 0.0 ? 1.0 / length : 0.0;
        out[3 * i] = (float)(nx * scale), out[3 * i + 1] = (float)(ny * scale);
        out[3 * i + 2] = (float)(nz * scale);
    }
}

/* face_area_normals(points, faces, out[, rows]) */
static PyObject *face_area_normals(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"points", "faces", "out", "rows"};
    Arg a[4] = {0};
    if (get_buffers(tuple, "rrw|r", a, names) < 0) return NULL;
    Py_ssize_t N = items(&a[0], 12), F = items(&a[1], 12), K;
    const int64_t *rows;
    if (N < 0 || F < 0 || expect(&a[2], 4, 3 * F) || optional_rows(&a[3], F, &rows, &K))
        goto fail;
    Py_BEGIN_ALLOW_THREADS
#pragma omp parallel if (K > PARALLEL_MIN)
    {
        Py_ssize_t begin, end;
        thread_share(K, &begin, &end);
        face_normals_range(begin, end, rows, a[0].view.buf, a[1].view.buf, a[2].view.buf);
    }
    Py_END_ALLOW_THREADS
    RELEASE(a);
    Py_RETURN_NONE;
fail:
    RELEASE(a);
    return NULL;
}

/* sum_and_normalize(face_normals, indptr, incident_faces, out[, rows]) */
static PyObject *sum_and_normalize(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"face_normals", "indptr", "incident_faces", "out", "rows"};
    Arg a[5] = {0};
    if (get_buffers(tuple, "rrrw|r", a, names) < 0) return NULL;
    Py_ssize_t F = items(&a[0], 12), N = items(&a[3], 12), E = items(&a[2], 4), K;
    const uint32_t *indptr = a[1].view.buf;
    const int64_t *rows;
    if (F < 0 || N < 0 || E < 0 || expect(&a[1], 4, N + 1) ||
        optional_rows(&a[4], N, &rows, &K))
        goto fail;
    if (indptr[0] != 0 || indptr[N] > E) {
        PyErr_SetString(PyExc_ValueError, "indptr does not fit the incident faces");
        goto fail;
    }
    Py_BEGIN_ALLOW_THREADS
#pragma omp parallel if (K > PARALLEL_MIN)
    {
        Py_ssize_t begin, end;
        thread_share(K, &begin, &end);
        vertex_normals_range(begin, end, rows, a[0].view.buf, indptr, a[2].view.buf,
                             a[3].view.buf);
    }
    Py_END_ALLOW_THREADS
    RELEASE(a);
    Py_RETURN_NONE;
fail:
    RELEASE(a);
    return NULL;
}

/* --- text parsing fast paths ------------------------------------------------ */
/* Each reports failure on anything outside the plain, common grammar; the
 * caller then falls back to the plain Python reader, which either accepts the
 * unusual syntax or raises RigFormatError with the file and line. */

static const double POW10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                 1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

static inline int is_space(unsigned char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

static inline int is_digit(unsigned char c) { return c >= '0' && c <= '9'; }

static inline const unsigned char *skip_spaces(const unsigned char *p, const unsigned char *end) {
    while (p < end && is_space(*p)) p++;
    return p;
}

static inline int token_ends(const unsigned char *p, const unsigned char *end) {
    return p >= end || is_space(*p) || *p == '\n';
}

/* Decimal digits into *mantissa, counting significant ones in *digits; 0 past 18
 * significant digits, where the int64 mantissa would overflow. */
static inline int read_digits(const unsigned char **pp, const unsigned char *end,
                              int64_t *mantissa, int *digits, int *count) {
    const unsigned char *p = *pp, *start = p;
    while (p < end && is_digit(*p)) {
        if (*mantissa > 0 || *p != '0') {
            if (++*digits > 18) return 0;
            *mantissa = *mantissa * 10 + (*p - '0');
        }
        p++;
    }
    *count = (int)(p - start);
    *pp = p;
    return 1;
}

/* [+-]digits[.digits][(e|E)[+-]digits], exact (correctly rounded) only in
 * Clinger's fast case: a mantissa below 2^53 and a power of ten within 10^±22. */
static int parse_float(const unsigned char **pp, const unsigned char *end, double *value) {
    const unsigned char *p = *pp;
    int negative = 0, digits = 0, whole = 0, fraction = 0;
    int64_t mantissa = 0;
    if (p < end && (*p == '+' || *p == '-')) negative = *p++ == '-';
    if (!read_digits(&p, end, &mantissa, &digits, &whole)) return 0;
    if (p < end && *p == '.') {
        p++;
        if (!read_digits(&p, end, &mantissa, &digits, &fraction)) return 0;
    }
    if (whole + fraction == 0) return 0;
    long exponent = -fraction;
    if (p < end && (*p == 'e' || *p == 'E')) {
        p++;
        int exp_negative = 0;
        if (p < end && (*p == '+' || *p == '-')) exp_negative = *p++ == '-';
        if (p >= end || !is_digit(*p)) return 0;
        long e = 0;
        for (; p < end && is_digit(*p); p++)
            if (e < 10000) e = e * 10 + (*p - '0');
        exponent += exp_negative ? -e : e;
    }
    if (!token_ends(p, end)) return 0;
    double v;
    if (mantissa == 0)
        v = 0.0;
    else if (mantissa > 9007199254740992LL || exponent < -22 || exponent > 22)
        return 0;
    else if (exponent < 0)
        v = (double)mantissa / POW10[-exponent];
    else
        v = (double)mantissa * POW10[exponent];
    *value = negative ? -v : v;
    *pp = p;
    return 1;
}

/* [-]digits, at most 16 digits; need not end the token. */
static int parse_int(const unsigned char **pp, const unsigned char *end, int64_t *value) {
    const unsigned char *p = *pp, *start;
    int negative = 0;
    if (p < end && *p == '-') negative = 1, p++;
    start = p;
    int64_t v = 0;
    for (; p < end && is_digit(*p); p++) {
        if (p - start > 15) return 0;
        v = v * 10 + (*p - '0');
    }
    if (p == start) return 0;
    *value = negative ? -v : v;
    *pp = p;
    return 1;
}

static inline const unsigned char *line_end(const unsigned char *p, const unsigned char *end) {
    if (p >= end) return end;
    const unsigned char *found = memchr(p, '\n', (size_t)(end - p));
    return found ? found : end;
}

/* The body of parse_obj, without the GIL: 1 if the fast path accepts the file. */
static int parse_obj_body(const unsigned char *p, const unsigned char *end, double *vertices,
                          Py_ssize_t max_vertices, int32_t *triangles, Py_ssize_t max_triangles,
                          Py_ssize_t *nv_out, Py_ssize_t *nt_out) {
    Py_ssize_t nv = 0, nt = 0;
    int64_t max_index = -1;
    while (p < end) {
        p = skip_spaces(p, end);
        const unsigned char *eol = line_end(p, end);
        if (p + 1 < eol && *p == 'v' && is_space(p[1])) {
            p++;
            int count = 0;
            if (nv >= max_vertices) return 0;
            for (;;) {
                p = skip_spaces(p, eol);
                if (p >= eol) break;
                double value;
                if (!parse_float(&p, eol, &value)) return 0;
                if (count < 3) vertices[3 * nv + count] = value;
                count++;
            }
            if (count < 3) return 0;
            nv++;
        } else if (p + 1 < eol && *p == 'f' && is_space(p[1])) {
            p++;
            int64_t corners = 0, first = 0, previous = 0;
            for (;;) {
                p = skip_spaces(p, eol);
                if (p >= eol) break;
                int64_t index, ignored;
                if (!parse_int(&p, eol, &index) || index == 0) return 0;
                for (int part = 0; part < 2; part++) /* optional /t and /n */
                    if (p < eol && *p == '/') {
                        p++;
                        if (p < eol && (*p == '-' || is_digit(*p)) && !parse_int(&p, eol, &ignored))
                            return 0;
                    }
                if (!token_ends(p, eol)) return 0;
                if (index < 0) {
                    index += nv;
                    if (index < 0) return 0;
                } else if (--index > max_index) {
                    max_index = index;
                }
                if (index > INT32_MAX) return 0;
                if (corners == 0) {
                    first = index;
                } else if (corners >= 2) {
                    if (nt >= max_triangles) return 0;
                    triangles[3 * nt] = (int32_t)first;
                    triangles[3 * nt + 1] = (int32_t)previous;
                    triangles[3 * nt + 2] = (int32_t)index;
                    nt++;
                }
                previous = index;
                corners++;
            }
            if (corners < 3) return 0;
        } else if (p < eol && *p != '#') {
            /* Ignored statements (vn, vt, o, g, s, usemtl, ...) must still be text
             * the plain reader agrees to ignore: a lone 'v' or 'f' is not, nor one
             * followed straight by a comment ('v#...'), which the plain reader rejects. */
            if ((*p == 'v' || *p == 'f') && (eol - p == 1 || p[1] == '#')) return 0;
        }
        p = eol < end ? eol + 1 : end;
    }
    if (max_index >= nv) return 0;
    *nv_out = nv, *nt_out = nt;
    return 1;
}

/* parse_obj(text, vertices, triangles) -> (V, T, ok): fills (max, 3) float64 vertices
 * and (max, 3) int32 triangles, whose sizes must bound the file's counts. */
static PyObject *parse_obj(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"text", "vertices", "triangles"};
    Arg a[3] = {0};
    if (get_buffers(tuple, "rww", a, names) < 0) return NULL;
    Py_ssize_t max_vertices = items(&a[1], 24), max_triangles = items(&a[2], 12);
    Py_ssize_t nv = 0, nt = 0;
    int ok = 0;
    if (max_vertices < 0 || max_triangles < 0) goto fail;
    const unsigned char *p = a[0].view.buf;
    Py_BEGIN_ALLOW_THREADS
    ok = parse_obj_body(p, p + a[0].view.len, a[1].view.buf, max_vertices, a[2].view.buf,
                        max_triangles, &nv, &nt);
    Py_END_ALLOW_THREADS
    RELEASE(a);
    return Py_BuildValue("nnO", nv, nt, ok ? Py_True : Py_False);
fail:
    RELEASE(a);
    return NULL;
}

static int parse_table_body(const unsigned char *p, const unsigned char *end, Py_ssize_t columns,
                            double *rows, Py_ssize_t max_rows, Py_ssize_t *nrows_out) {
    Py_ssize_t nrows = 0;
    while (p < end) {
        p = skip_spaces(p, end);
        const unsigned char *eol = line_end(p, end);
        if (p < eol) {
            Py_ssize_t count = 0;
            if (nrows >= max_rows) return 0;
            for (;;) {
                p = skip_spaces(p, eol);
                if (p >= eol) break;
                double value;
                if (!parse_float(&p, eol, &value) || count >= columns || value < 0.0) return 0;
                rows[nrows * columns + count++] = value;
            }
            if (count != columns) return 0;
            nrows++;
        }
        p = eol < end ? eol + 1 : end;
    }
    *nrows_out = nrows;
    return 1;
}

/* parse_table(text, columns, rows) -> (R, ok): non-blank lines of exactly `columns`
 * non-negative numbers into the (max, columns) float64 `rows`. */
static PyObject *parse_table(PyObject *self, PyObject *args) {
    Py_buffer text = {0}, rows = {0};
    Py_ssize_t columns, nrows = 0;
    if (!PyArg_ParseTuple(args, "y*nw*", &text, &columns, &rows)) return NULL;
    int ok = 0;
    if (columns < 1 || rows.len % (8 * columns)) {
        PyErr_SetString(PyExc_ValueError, "rows must hold whole rows of `columns` float64");
    } else {
        const unsigned char *p = text.buf;
        Py_BEGIN_ALLOW_THREADS
        ok = parse_table_body(p, p + text.len, columns, rows.buf, rows.len / (8 * columns),
                              &nrows);
        Py_END_ALLOW_THREADS
    }
    PyBuffer_Release(&text);
    PyBuffer_Release(&rows);
    if (PyErr_Occurred()) return NULL;
    return Py_BuildValue("nO", nrows, ok ? Py_True : Py_False);
}

/* --- module ----------------------------------------------------------------- */

static PyObject *threads(PyObject *self, PyObject *unused) {
    return PyLong_FromLong(omp_get_max_threads());
}

static PyMethodDef methods[] = {
    {"forward_kinematics", forward_kinematics, METH_VARARGS, NULL},
    {"skin_csr", skin_csr, METH_VARARGS, NULL},
    {"skin_fixed4", skin_fixed4, METH_VARARGS, NULL},
    {"face_area_normals", face_area_normals, METH_VARARGS, NULL},
    {"sum_and_normalize", sum_and_normalize, METH_VARARGS, NULL},
    {"parse_obj", parse_obj, METH_VARARGS, NULL},
    {"parse_table", parse_table, METH_VARARGS, NULL},
    {"threads", threads, METH_NOARGS, "The number of OpenMP threads a parallel loop uses."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "skeleton_core.native._ckernels",
    .m_doc = "Compiled kernels; use skeleton_core.native, which checks dtypes.",
    .m_size = -1,
    .m_methods = methods,
};

PyMODINIT_FUNC PyInit__ckernels(void) { return PyModule_Create(&module); }
