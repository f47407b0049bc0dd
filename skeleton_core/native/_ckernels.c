/* Compiled kernels behind skeleton_core.native: forward kinematics, linear
 * blend skinning, dual quaternion and centre-of-rotation skinning and the centres'
 * precompute, vertex normals, the text-parsing fast paths and the one-pass
 * conversions and checks that loading a big mesh needs, animation clips' sampling, and
 * the nearest segments, the segment-triangle visibility test and the sparse LDL^T
 * solves of automatic weights, the faces around moved vertices, and the weight brush's
 * passes over the rows of edited weight matrices.
 *
 * C11 with OpenMP (and GCC's vector extension, which clang shares), built when
 * the package is installed (setup.py). Arrays arrive as C-contiguous buffers (the
 * loading kernels' inputs as rows any stride apart) whose dtypes
 * skeleton_core/native/__init__.py has checked. This file checks every buffer size
 * and every row list, then releases the GIL for the loop. The index arrays that stay
 * fixed for a mesh (faces, weight offsets, row pointers, blend pair indices) are checked
 * once where they are built, in SkinWeights (by bind_fixed4 for the fixed layout),
 * VertexNormals and rigid_parts.blend_pairs, not on every pose. Each kernel has a plain
 * reference in the tests.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <float.h>
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <string.h>

/* Below this many items a parallel region costs more than it saves. */
#define PARALLEL_MIN 4096
/* The same for the loading kernels' copies, which do little per item: a second
 * thread breaks even near 2^17 items and pays on big, freshly allocated outputs. */
#define LOAD_PARALLEL_MIN (1 << 17)
/* The binding passes over several influence sets (bind_counts, bind_compact): a
 * glTF character's 13,336 x 12 took 0.2 to 0.5 ms on one thread, and waking a second on a
 * busy machine cost more than it saved (1.5 to 4 ms more over the whole load). */
#define BIND_PARALLEL_MIN (1 << 20)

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
 * 'w' writable (both C-contiguous), 's' read-only rows any stride apart (see
 * item_rows); those after a '|' are optional (their views stay empty). */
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
        int flags = spec[letter] == 's'   ? PyBUF_STRIDED_RO
                    : spec[letter] == 'w' ? PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE
                                          : PyBUF_C_CONTIGUOUS;
        if (PyObject_GetBuffer(PyTuple_GET_ITEM(tuple, k), &args[k].view, flags) < 0) {
            release(args, (int)k);
            return -1;
        }
    }
    return 0;
}

/* The buffers after a leading scalar argument: get_buffers on tuple[1:]. */
static int buffers_after_first(PyObject *tuple, const char *spec, Arg *args,
                               const char **names) {
    PyObject *buffers = PyTuple_GetSlice(tuple, 1, PyTuple_GET_SIZE(tuple));
    int got = buffers ? get_buffers(buffers, spec, args, names) : -1;
    Py_XDECREF(buffers);
    return got;
}

/* A leading float argument (`what` names it in the error): 0, or -1 with an error set. */
static int leading_double(PyObject *tuple, const char *what, double *value) {
    if (PyTuple_GET_SIZE(tuple) < 1) {
        PyErr_Format(PyExc_TypeError, "expected a %s first", what);
        return -1;
    }
    *value = PyFloat_AsDouble(PyTuple_GET_ITEM(tuple, 0));
    return *value == -1.0 && PyErr_Occurred() ? -1 : 0;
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

/* A strided ('s') argument as rows of contiguous items: *rows rows of *columns items,
 * *stride bytes apart (any stride, even negative). A 1-D buffer is one column. */
static int item_rows(const Arg *arg, Py_ssize_t *rows, Py_ssize_t *columns, Py_ssize_t *stride) {
    const Py_buffer *v = &arg->view;
    if (v->ndim < 1 || v->ndim > 2 ||
        (v->ndim == 2 && v->shape[1] > 1 && v->strides[1] != v->itemsize)) {
        PyErr_Format(PyExc_ValueError, "%s: expected rows of contiguous items", arg->name);
        return -1;
    }
    *rows = v->shape[0], *columns = v->ndim == 2 ? v->shape[1] : 1, *stride = v->strides[0];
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

/* --- dual quaternion skinning and centres of rotation ------------------------ */
/* Each joint's unit dual quaternion (real part q0, dual part qe, each x y z w: 8
 * doubles) of the rigid part [R t] of M_j. Per vertex, each joint's quaternion enters the
 * weighted sum flipped into the hemisphere of the vertex's largest-weight joint, its
 * pivot (Kavan et al. 2008's rule against antipodality). The pivot depends on the weights
 * alone: the caller lists each influence's (pivot, joint) pair, and each call first flips
 * every pair's quaternion once, so the per-vertex sum has no test in it. A vertex with no
 * weight ends at the origin, as linear blend skinning puts it. */

#define DQ_INLINE static inline __attribute__((always_inline))

/* The loops over many lanes also get an AVX-512 build, where the CPU has it. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(BASELINE_ONLY)
#define WIDE_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define WIDE_CLONES
#endif

/* Eight lanes: an AVX-512 clone does them in one instruction, the others in two or four
 * (independent chains, which the out-of-order core overlaps). */
typedef double vec8 __attribute__((vector_size(64)));
typedef int64_t lvec8 __attribute__((vector_size(64)));

static inline vec8 load8(const double *p) {
    vec8 v;
    memcpy(&v, p, sizeof v);
    return v;
}

/* (x, y, z, w) of the rotation in the upper 3x3 of the row-major 4x4 `m`, normalised:
 * Shepperd's method, the largest of 4w^2, 4x^2, 4y^2, 4z^2 choosing the branch. */
static void rotation_quaternion(const double *m, double *q) {
    double m00 = m[0], m01 = m[1], m02 = m[2], m10 = m[4], m11 = m[5], m12 = m[6];
    double m20 = m[8], m21 = m[9], m22 = m[10], trace = m00 + m11 + m22, s;
    if (trace >= m00 && trace >= m11 && trace >= m22) {
        s = 2.0 * sqrt(1.0 + trace);
        q[3] = 0.25 * s, q[0] = (m21 - m12) / s, q[1] = (m02 - m20) / s, q[2] = (m10 - m01) / s;
    } else if (m00 >= m11 && m00 >= m22) {
        s = 2.0 * sqrt(1.0 + m00 - m11 - m22);
        q[0] = 0.25 * s, q[3] = (m21 - m12) / s, q[1] = (m01 + m10) / s, q[2] = (m02 + m20) / s;
    } else if (m11 >= m22) {
        s = 2.0 * sqrt(1.0 + m11 - m00 - m22);
        q[1] = 0.25 * s, q[3] = (m02 - m20) / s, q[0] = (m01 + m10) / s, q[2] = (m12 + m21) / s;
    } else {
        s = 2.0 * sqrt(1.0 + m22 - m00 - m11);
        q[2] = 0.25 * s, q[3] = (m10 - m01) / s, q[0] = (m02 + m20) / s, q[1] = (m12 + m21) / s;
    }
    double norm = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int c = 0; c < 4; c++) q[c] /= norm;
}

/* Whether the upper 3x3 A of the row-major 4x4 `m` is a rotation: |A^T A - I| <= tolerance
 * entrywise and det A > 0. */
static int is_rotation(const double *m, double tolerance) {
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            double g = m[r] * m[c] + m[4 + r] * m[4 + c] + m[8 + r] * m[8 + c];
            if (!(fabs(g - (r == c)) <= tolerance)) return 0;
        }
    double det = m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
                 m[2] * (m[4] * m[9] - m[5] * m[8]);
    return det > 0.0;
}

/* joint_dual_quaternions(tolerance, matrices, out) -> whether every matrix is rigid
 * within `tolerance`. out (J, 8): q0 of the upper 3x3 taken as a rotation, and
 * qe = t q0 / 2 for the translation t (as a pure quaternion). */
static PyObject *joint_dual_quaternions(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"matrices", "out"};
    Arg a[2] = {0};
    double tolerance;
    if (leading_double(tuple, "tolerance", &tolerance) < 0 ||
        buffers_after_first(tuple, "rw", a, names) < 0)
        return NULL;
    Py_ssize_t J = items(&a[0], 128);
    if (J < 0 || expect(&a[1], 8, 8 * J)) {
        RELEASE(a);
        return NULL;
    }
    const double *matrices = a[0].view.buf;
    double *out = a[1].view.buf;
    int rigid = 1;
    for (Py_ssize_t j = 0; j < J; j++) {
        const double *m = matrices + 16 * j;
        double *q = out + 8 * j, *e = q + 4;
        rigid &= is_rotation(m, tolerance);
        rotation_quaternion(m, q);
        double tx = m[3], ty = m[7], tz = m[11];
        e[0] = 0.5 * (q[3] * tx + ty * q[2] - tz * q[1]);
        e[1] = 0.5 * (q[3] * ty + tz * q[0] - tx * q[2]);
        e[2] = 0.5 * (q[3] * tz + tx * q[1] - ty * q[0]);
        e[3] = -0.5 * (tx * q[0] + ty * q[1] + tz * q[2]);
    }
    RELEASE(a);
    return PyBool_FromLong(rigid);
}

/* The hemisphere-aligned table: for each (pivot, joint) pair, the joint's dual quaternion
 * with the sign that puts its real part on the pivot's side (dot >= 0), so that a vertex's
 * blend is a plain weighted sum over its influences' pairs. NULL with an error set when a
 * pair names a joint outside the D of `dq`. */
static double *aligned_pairs(const uint32_t *pairs, Py_ssize_t P, const double *dq,
                             Py_ssize_t D) {
    double *aligned = PyMem_Malloc((P > 0 ? P : 1) * 8 * sizeof(double));
    if (!aligned) return (double *)PyErr_NoMemory();
    for (Py_ssize_t k = 0; k < P; k++) {
        uint32_t pivot = pairs[2 * k], joint = pairs[2 * k + 1];
        if (pivot >= D || joint >= D) {
            PyErr_Format(PyExc_ValueError, "pair %zd names a joint outside 0..%zd", k, D - 1);
            PyMem_Free(aligned);
            return NULL;
        }
        const double *q = dq + 8 * joint, *r = dq + 8 * pivot;
        double dot = q[0] * r[0] + q[1] * r[1] + q[2] * r[2] + q[3] * r[3];
        for (int c = 0; c < 8; c++) aligned[8 * k + c] = dot < 0.0 ? -q[c] : q[c];
    }
    return aligned;
}

/* Vertices are posed in blocks of BLEND_BLOCK: each one's blend is summed into lanes (a
 * structure of arrays), then one loop over the lanes normalises and applies them all,
 * which the compiler vectorises: no vertex's square root and division wait on another's. */
#define BLEND_BLOCK 16

typedef struct {
    double x[BLEND_BLOCK], y[BLEND_BLOCK], z[BLEND_BLOCK], w[BLEND_BLOCK]; /* real part */
    double ex[BLEND_BLOCK], ey[BLEND_BLOCK], ez[BLEND_BLOCK], ew[BLEND_BLOCK]; /* dual */
    double px[BLEND_BLOCK], py[BLEND_BLOCK], pz[BLEND_BLOCK]; /* the point to turn */
    double sx[BLEND_BLOCK], sy[BLEND_BLOCK], sz[BLEND_BLOCK]; /* added after turning it */
} Lanes;

/* Each lane's p <- R(q) p + t, q = real / |real|: R(q) p = p + 2 v x (v x p + w p) for
 * q = (v, w); t = 2 (w de - ew v + v x de) / |real|^2 from the dual part (Kavan et al.
 * 2008, Algorithm 1) when `dual`, else (sx, sy, sz). A lane whose real part is zero (no
 * weight) becomes the origin. */
DQ_INLINE void apply_lanes(Lanes *l, int dual) {
    for (int k = 0; k < BLEND_BLOCK; k++) {
        double norm2 = l->x[k] * l->x[k] + l->y[k] * l->y[k] + l->z[k] * l->z[k] +
                       l->w[k] * l->w[k];
        double keep = (double)(norm2 > 0.0); /* arithmetic, not a branch: it vectorises */
        double inverse = keep / sqrt(norm2 + (1.0 - keep));
        double x = l->x[k] * inverse, y = l->y[k] * inverse, z = l->z[k] * inverse;
        double w = l->w[k] * inverse, px = l->px[k], py = l->py[k], pz = l->pz[k];
        double tx = y * pz - z * py + w * px, ty = z * px - x * pz + w * py,
               tz = x * py - y * px + w * pz;
        double rx = px + 2.0 * (y * tz - z * ty), ry = py + 2.0 * (z * tx - x * tz),
               rz = pz + 2.0 * (x * ty - y * tx);
        if (dual) {
            double ex = l->ex[k] * inverse, ey = l->ey[k] * inverse, ez = l->ez[k] * inverse;
            double ew = l->ew[k] * inverse;
            rx += 2.0 * (w * ex - ew * x + y * ez - z * ey);
            ry += 2.0 * (w * ey - ew * y + z * ex - x * ez);
            rz += 2.0 * (w * ez - ew * z + x * ey - y * ex);
        } else {
            rx += l->sx[k], ry += l->sy[k], rz += l->sz[k];
        }
        l->px[k] = keep * rx, l->py[k] = keep * ry, l->pz[k] = keep * rz;
    }
}

DQ_INLINE void store_lanes(const Lanes *l, Py_ssize_t start, Py_ssize_t count,
                           const int64_t *rows, float *out) {
    for (Py_ssize_t k = 0; k < count; k++) {
        int64_t i = rows ? rows[start + k] : start + k;
        out[3 * i] = (float)l->px[k], out[3 * i + 1] = (float)l->py[k];
        out[3 * i + 2] = (float)l->pz[k];
    }
}

/* Lane k gets one vertex's dual quaternion blend of `count` influences (their aligned
 * pairs) and the point it applies to: the rest point, or with `stretch` (the transposed
 * [S_j 0; 0 1] of the two-phase method) p' = sum w S_j p / sum w. */
DQ_INLINE void dq_vertex(const float *rest, const uint32_t *pair_index, const uint32_t *offsets,
                         const float *weights, int64_t count, const double *aligned,
                         const double *stretch, Lanes *l, int k) {
    double x = rest[0], y = rest[1], z = rest[2];
    /* Two 4-wide sums, not one 8-wide: reading the lanes of an 8-wide one made the whole
     * blend 4.5 times slower on an AMD EPYC (Model1: 705 against 155 us). */
    vec4 real = {0.0, 0.0, 0.0, 0.0}, dual = real, stretched = real;
    double total = 0.0;
    for (int64_t n = 0; n < count; n++) {
        double w = weights[n];
        const double *q = aligned + 8 * (size_t)pair_index[n];
        real += w * load4(q), dual += w * load4(q + 4);
        if (stretch) stretched += w * transformed(stretch + offsets[n], x, y, z), total += w;
    }
    if (stretch && total > 0.0)
        x = stretched[0] / total, y = stretched[1] / total, z = stretched[2] / total;
    l->x[k] = real[0], l->y[k] = real[1], l->z[k] = real[2], l->w[k] = real[3];
    l->ex[k] = dual[0], l->ey[k] = dual[1], l->ez[k] = dual[2], l->ew[k] = dual[3];
    l->px[k] = x, l->py[k] = y, l->pz[k] = z;
}

/* Lane k gets one vertex's centre-of-rotation blend (Le and Hodgins 2016): the real parts'
 * sum q, p - p* to turn by R(q), and sum w M_j p* to add. */
DQ_INLINE void cor_vertex(const float *rest, const float *centre, const uint32_t *pair_index,
                          const uint32_t *offsets, const float *weights, int64_t count,
                          const double *table, const double *aligned, Lanes *l, int k) {
    double cx = centre[0], cy = centre[1], cz = centre[2];
    vec4 real = {0.0, 0.0, 0.0, 0.0}, sum = real;
    for (int64_t n = 0; n < count; n++) {
        double w = weights[n];
        real += w * load4(aligned + 8 * (size_t)pair_index[n]);
        sum += w * transformed(table + offsets[n], cx, cy, cz);
    }
    l->x[k] = real[0], l->y[k] = real[1], l->z[k] = real[2], l->w[k] = real[3];
    l->px[k] = rest[0] - cx, l->py[k] = rest[1] - cy, l->pz[k] = rest[2] - cz;
    l->sx[k] = sum[0], l->sy[k] = sum[1], l->sz[k] = sum[2];
}

/* The buffers both blends read. */
typedef struct {
    const float *rest, *centres, *weights;
    const int64_t *indptr, *rows;
    const uint32_t *pair_index, *offsets;
    const double *table, *stretch, *aligned;
    float *out;
} Blend;

/* Lanes left empty in a block's last, partial fill: zero, they cost nothing to apply. */
static void clear_lanes(Lanes *l, int from) {
    for (int k = from; k < BLEND_BLOCK; k++)
        l->x[k] = l->y[k] = l->z[k] = l->w[k] = l->ex[k] = l->ey[k] = l->ez[k] = l->ew[k] =
            l->px[k] = l->py[k] = l->pz[k] = l->sx[k] = l->sy[k] = l->sz[k] = 0.0;
}

/* Vertices rows[begin..end), or begin..end when rows is NULL; the fixed layout (4
 * influences per vertex, the count a constant) when indptr is NULL. */
WIDE_CLONES
static void skin_dq_range(Py_ssize_t begin, Py_ssize_t end, const Blend *b) {
    Lanes l;
    for (Py_ssize_t start = begin; start < end; start += BLEND_BLOCK) {
        int count = end - start < BLEND_BLOCK ? (int)(end - start) : BLEND_BLOCK;
        for (int k = 0; k < count; k++) {
            int64_t i = b->rows ? b->rows[start + k] : start + k;
            int64_t first = b->indptr ? b->indptr[i] : 4 * i;
            const uint32_t *pairs = b->pair_index + first, *offsets = b->offsets + first;
            const float *rest = b->rest + 3 * i, *weights = b->weights + first;
            if (b->stretch)
                dq_vertex(rest, pairs, offsets, weights,
                          b->indptr ? b->indptr[i + 1] - first : 4, b->aligned, b->stretch, &l,
                          k);
            else if (b->indptr)
                dq_vertex(rest, pairs, offsets, weights, b->indptr[i + 1] - first, b->aligned,
                          NULL, &l, k);
            else
                dq_vertex(rest, pairs, offsets, weights, 4, b->aligned, NULL, &l, k);
        }
        clear_lanes(&l, count);
        apply_lanes(&l, 1);
        store_lanes(&l, start, count, b->rows, b->out);
    }
}

WIDE_CLONES
static void skin_cor_range(Py_ssize_t begin, Py_ssize_t end, const Blend *b) {
    Lanes l;
    for (Py_ssize_t start = begin; start < end; start += BLEND_BLOCK) {
        int count = end - start < BLEND_BLOCK ? (int)(end - start) : BLEND_BLOCK;
        for (int k = 0; k < count; k++) {
            int64_t i = b->rows ? b->rows[start + k] : start + k;
            int64_t first = b->indptr ? b->indptr[i] : 4 * i;
            const uint32_t *pairs = b->pair_index + first, *offsets = b->offsets + first;
            const float *rest = b->rest + 3 * i, *centre = b->centres + 3 * i;
            if (b->indptr)
                cor_vertex(rest, centre, pairs, offsets, b->weights + first,
                           b->indptr[i + 1] - first, b->table, b->aligned, &l, k);
            else
                cor_vertex(rest, centre, pairs, offsets, b->weights + first, 4, b->table,
                           b->aligned, &l, k);
        }
        clear_lanes(&l, count);
        apply_lanes(&l, 0);
        store_lanes(&l, start, count, b->rows, b->out);
    }
}

/* skin_dq(rest, [indptr,] pair_index, offsets, weights, pairs, dq, stretch, out[, rows])
 * and skin_cor(rest, centres, [indptr,] pair_index, offsets, weights, pairs, table, dq,
 * out[, rows]). pair_index, offsets and weights: one item per influence (4 per vertex
 * without indptr); pairs (P, 2) uint32 (pivot, joint); dq (J, 8); stretch (J, 4, 4)
 * transposed or empty; table (J, 4, 4) transposed M_j. */
static PyObject *skin_blend(PyObject *tuple, int has_indptr, int cor) {
    static const char *dq_names[] = {"rest",  "indptr",           "pair_index", "table_offsets",
                                     "weights", "pairs", "dual_quaternions", "stretch",
                                     "out",   "rows"};
    static const char *cor_names[] = {"rest",          "centres", "indptr", "pair_index",
                                      "table_offsets", "weights", "pairs",  "table",
                                      "dual_quaternions", "out",  "rows"};
    const char *names[11];
    int count = 0;
    const char **all = cor ? cor_names : dq_names;
    for (int k = 0; k < (cor ? 11 : 10); k++)
        if (has_indptr || strcmp(all[k], "indptr") != 0) names[count++] = all[k];
    char spec[16];
    for (int k = 0; k < count - 1; k++) spec[k] = strcmp(names[k], "out") ? 'r' : 'w';
    spec[count - 1] = '|', spec[count] = 'r', spec[count + 1] = '\0';
    Arg a[11] = {0};
    if (get_buffers(tuple, spec, a, names) < 0) return NULL;
    /* Positions: rest, [centres], [indptr], pair_index, offsets, weights, pairs, then
     * stretch or table, dq, out, rows. */
    int at = 1 + cor, h = has_indptr;
    Arg *indptr = h ? &a[at] : NULL, *pair_index = &a[at + h], *offsets = pair_index + 1;
    Arg *weights = offsets + 1, *pairs = weights + 1;
    Arg *dq = cor ? pairs + 2 : pairs + 1, *extra = cor ? pairs + 1 : pairs + 2;
    Arg *out = dq + (cor ? 1 : 2), *rows_arg = out + 1;
    Py_ssize_t N = items(&a[0], 12), influences = items(weights, 4), P = items(pairs, 8);
    Py_ssize_t D = items(dq, 64), E = items(extra, 128), K;
    Blend b = {0};
    double *aligned = NULL;
    if (N < 0 || influences < 0 || P < 0 || D < 0 || E < 0 || expect(out, 4, 3 * N) ||
        expect(pair_index, 4, influences) || expect(offsets, 4, influences) ||
        (cor && expect(&a[1], 4, 3 * N)) || optional_rows(rows_arg, N, &b.rows, &K))
        goto fail;
    if (h) {
        b.indptr = indptr->view.buf;
        if (expect(indptr, 8, N + 1)) goto fail;
        if (b.indptr[0] != 0 || b.indptr[N] != influences) {
            PyErr_SetString(PyExc_ValueError, "indptr does not span the influences");
            goto fail;
        }
    } else if (influences != 4 * N) {
        PyErr_Format(PyExc_ValueError, "weights: expected %zd items, got %zd", 4 * N, influences);
        goto fail;
    }
    if (cor ? E != D : E != 0 && E != D) {
        PyErr_SetString(PyExc_ValueError, cor ? "table and dual_quaternions must cover the same "
                                                "joints"
                                              : "stretch must be empty or one matrix per joint");
        goto fail;
    }
    if (!(aligned = aligned_pairs(pairs->view.buf, P, dq->view.buf, D))) goto fail;
    b.rest = a[0].view.buf, b.centres = cor ? a[1].view.buf : NULL;
    b.pair_index = pair_index->view.buf, b.offsets = offsets->view.buf;
    b.weights = weights->view.buf, b.aligned = aligned, b.out = out->view.buf;
    b.table = cor ? extra->view.buf : NULL, b.stretch = !cor && E ? extra->view.buf : NULL;
    Py_BEGIN_ALLOW_THREADS
#pragma omp parallel if (K > PARALLEL_MIN)
    {
        Py_ssize_t begin, end;
        thread_share(K, &begin, &end);
        if (cor) skin_cor_range(begin, end, &b);
        else skin_dq_range(begin, end, &b);
    }
    Py_END_ALLOW_THREADS
    PyMem_Free(aligned);
    RELEASE(a);
    Py_RETURN_NONE;
fail:
    RELEASE(a);
    return NULL;
}

static PyObject *skin_dq_csr(PyObject *self, PyObject *t) { return skin_blend(t, 1, 0); }
static PyObject *skin_dq_fixed4(PyObject *self, PyObject *t) { return skin_blend(t, 0, 0); }
static PyObject *skin_cor_csr(PyObject *self, PyObject *t) { return skin_blend(t, 1, 1); }
static PyObject *skin_cor_fixed4(PyObject *self, PyObject *t) { return skin_blend(t, 0, 1); }

/* --- centres of rotation: the precompute ------------------------------------- */
/* Le and Hodgins 2016: p*_i = sum_t s(w_i, w_t) a_t c_t / sum_t s(w_i, w_t) a_t, with
 * s(w_p, w_v) = sum_{j != k} w_pj w_pk w_vj w_vk exp(-(w_pj w_vk - w_pk w_vj)^2 / sigma^2).
 * A term is non-zero only where vertex and triangle both weigh joints j and k, so the
 * sum is taken one joint pair at a time: for pair (j, k), every vertex entry
 * (a, b) = (w_ij, w_ik) meets every triangle entry (c, d) = (w_tj, w_tk), each unordered
 * pair standing for its two ordered terms. The caller lists the entries per pair. */

DQ_INLINE double sum8(vec8 v) {
    return ((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7]));
}

/* e^-y for 0 <= y <= 708 (the caller keeps it there), relative error below 1e-13:
 * y = m ln2 - r, |r| <= ln2 / 2, e^-y = 2^-m e^r, e^r by its degree-11 Taylor polynomial
 * (remainder < 0.35^12 / 12! * 1.42 < 1e-14), 2^-m built in the exponent bits. r is
 * m ln2 - y in one rounding or two: off by at most 0.5 ulp(708) = 6e-14. */
DQ_INLINE vec8 exp_minus(vec8 y) {
    const double shifter = 0x1.8p52; /* adding it rounds to an integer in the low bits */
    vec8 t = y * 1.4426950408889634 + shifter;
    vec8 m = t - shifter;
    vec8 r = m * 0.6931471805599453 - y;
    static const double inverse_factorials[11] = {
        1.0 / 3628800.0, 1.0 / 362880.0, 1.0 / 40320.0, 1.0 / 5040.0, 1.0 / 720.0, 1.0 / 120.0,
        1.0 / 24.0,      1.0 / 6.0,      0.5,           1.0,          1.0};
    const double last = 1.0 / 39916800.0; /* 1 / 11! */
    vec8 p = {last, last, last, last, last, last, last, last};
    for (int k = 0; k < 11; k++) p = p * r + inverse_factorials[k];
    const vec8 shifters = {shifter, shifter, shifter, shifter,
                           shifter, shifter, shifter, shifter};
    lvec8 bits = (1023 - ((lvec8)t - (lvec8)shifters)) << 52;
    return p * (vec8)bits;
}

#define COR_CHUNK 256 /* triangle entries gathered at once: 7 arrays of them fit in L1 */
#define COR_LARGEST_EXPONENT 708.0 /* e^-708 ~ 3e-308, the end of double's normal range */

/* One vertex's sums against a gathered chunk; `clamped` keeps the exponent in range when
 * weights beyond 1 could push it past COR_LARGEST_EXPONENT. */
DQ_INLINE void cor_vertex_chunk(double a, double b, Py_ssize_t padded, const double *cs,
                                const double *ds, const double *prod, const double *mx,
                                const double *my, const double *mz, const double *ma,
                                int clamped, double sum[4]) {
    vec8 sx = {0.0}, sy = sx, sz = sx, sa = sx;
    const vec8 largest = sx + COR_LARGEST_EXPONENT;
    for (Py_ssize_t e = 0; e < padded; e += 8) {
        vec8 u = a * load8(ds + e) - b * load8(cs + e); /* (a d - b c) / sigma */
        vec8 y = u * u;
        if (clamped) {
            lvec8 above = y > largest;
            y = (vec8)(((lvec8)y & ~above) | ((lvec8)largest & above));
        }
        vec8 s = load8(prod + e) * exp_minus(y);
        sx += s * load8(mx + e), sy += s * load8(my + e), sz += s * load8(mz + e);
        sa += s * load8(ma + e);
    }
    sum[0] = sum8(sx), sum[1] = sum8(sy), sum[2] = sum8(sz), sum[3] = sum8(sa);
}

/* Vertex entries [begin, end) against all E triangle entries. */
WIDE_CLONES
static void cor_pair_range(Py_ssize_t begin, Py_ssize_t end, double sigma, const double *ab,
                           const int64_t *vertices, Py_ssize_t E, const double *cd,
                           const int64_t *triangles, const double *moments, double *sums) {
    double cs[COR_CHUNK], ds[COR_CHUNK], prod[COR_CHUNK];
    double mx[COR_CHUNK], my[COR_CHUNK], mz[COR_CHUNK], ma[COR_CHUNK];
    for (Py_ssize_t start = 0; start < E; start += COR_CHUNK) {
        Py_ssize_t size = E - start < COR_CHUNK ? E - start : COR_CHUNK, padded = (size + 7) & ~7;
        double largest_c = 0.0, largest_d = 0.0;
        for (Py_ssize_t e = 0; e < padded; e++) {
            if (e < size) {
                double c = cd[2 * (start + e)], d = cd[2 * (start + e) + 1];
                const double *m = moments + 4 * triangles[start + e];
                cs[e] = c / sigma, ds[e] = d / sigma, prod[e] = c * d;
                mx[e] = m[0], my[e] = m[1], mz[e] = m[2], ma[e] = m[3];
                largest_c = cs[e] > largest_c ? cs[e] : largest_c;
                largest_d = ds[e] > largest_d ? ds[e] : largest_d;
            } else { /* padding: a zero term */
                cs[e] = ds[e] = prod[e] = mx[e] = my[e] = mz[e] = ma[e] = 0.0;
            }
        }
        for (Py_ssize_t k = begin; k < end; k++) {
            double a = ab[2 * k], b = ab[2 * k + 1], part[4];
            /* |a d - b c| / sigma <= max(a d, b c) / sigma, all weights being >= 0 */
            double bound = a * largest_d > b * largest_c ? a * largest_d : b * largest_c;
            if (bound * bound < COR_LARGEST_EXPONENT)
                cor_vertex_chunk(a, b, padded, cs, ds, prod, mx, my, mz, ma, 0, part);
            else
                cor_vertex_chunk(a, b, padded, cs, ds, prod, mx, my, mz, ma, 1, part);
            double *sum = sums + 4 * vertices[k], scale = 2.0 * a * b; /* j, k and k, j */
            for (int c = 0; c < 4; c++) sum[c] += scale * part[c];
        }
    }
}

/* cor_accumulate(sigma, vertex_ab, vertices, triangle_cd, triangles, moments, sums):
 * one joint pair's terms. vertex_ab (M, 2) and vertices (M,) int64 (each at most once:
 * the sums are not atomic); triangle_cd (E, 2) and triangles (E,) int64; moments (F, 4)
 * (a_t c_t, a_t) per triangle; sums (N, 4) += (sum s a_t c_t, sum s a_t). */
static PyObject *cor_accumulate(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"vertex_ab", "vertices", "triangle_cd", "triangles",
                                  "moments",   "sums"};
    Arg a[6] = {0};
    double sigma;
    if (leading_double(tuple, "sigma", &sigma) < 0 ||
        buffers_after_first(tuple, "rrrrrw", a, names) < 0)
        return NULL;
    Py_ssize_t M = items(&a[1], 8), E = items(&a[3], 8), F = items(&a[4], 32);
    Py_ssize_t N = items(&a[5], 32);
    if (M < 0 || E < 0 || F < 0 || N < 0 || expect(&a[0], 16, M) || expect(&a[2], 16, E))
        goto fail;
    if (!(sigma > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "sigma must be positive");
        goto fail;
    }
    const int64_t *vertices = a[1].view.buf, *triangles = a[3].view.buf;
    for (Py_ssize_t k = 0; k < M; k++)
        if (vertices[k] < 0 || vertices[k] >= N) {
            PyErr_Format(PyExc_IndexError, "vertex %lld outside 0..%zd", (long long)vertices[k],
                         N - 1);
            goto fail;
        }
    for (Py_ssize_t e = 0; e < E; e++)
        if (triangles[e] < 0 || triangles[e] >= F) {
            PyErr_Format(PyExc_IndexError, "triangle %lld outside 0..%zd",
                         (long long)triangles[e], F - 1);
            goto fail;
        }
    Py_BEGIN_ALLOW_THREADS
#pragma omp parallel if (M > 1 && M * E > 64 * PARALLEL_MIN)
    {
        Py_ssize_t begin, end;
        thread_share(M, &begin, &end);
        cor_pair_range(begin, end, sigma, a[0].view.buf, vertices, E, a[2].view.buf, triangles,
                       a[4].view.buf, a[5].view.buf);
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

/* --- loading: conversions and checks in one pass ----------------------------- */
/* A big mesh is read once: each kernel copies a file's values (views of its bytes,
 * of any alignment: loads go through memcpy) into the arrays kept, converting them,
 * and finds what the checks need on the way. Item sizes tell the types, which the
 * wrapper has checked: floats are float32 (4 bytes) or float64 (8); integers uint8,
 * uint16, uint32 (1, 2, 4) or int64 (8). Contiguous rows are one run of items, each
 * pair of types its own loop, which the compiler vectorises (the sizes are constants
 * there); interleaved rows take the same loop with sizes known only at run time. */

#define ALWAYS_INLINE inline __attribute__((always_inline))

static ALWAYS_INLINE double load_float(const char *p, int size) {
    if (size == 4) {
        float v;
        memcpy(&v, p, 4);
        return v;
    }
    double v;
    memcpy(&v, p, 8);
    return v;
}

/* uint8, uint16 and uint32 are zero-extended; int64 is as stored. */
static ALWAYS_INLINE int64_t load_integer(const char *p, int size) {
    if (size == 1) return *(const uint8_t *)p;
    if (size == 2) {
        uint16_t v;
        memcpy(&v, p, 2);
        return v;
    }
    if (size == 4) {
        uint32_t v;
        memcpy(&v, p, 4);
        return v;
    }
    int64_t v;
    memcpy(&v, p, 8);
    return v;
}

/* Whether the rows are one run of items: then *values, *out, *begin, *end and
 * *columns are moved onto that run, taken as rows of one item. */
static int as_run(Py_ssize_t stride, Py_ssize_t *columns, int size, const char **values,
                  char **out, int out_size, Py_ssize_t *begin, Py_ssize_t *end) {
    if (stride != *columns * size) return 0;
    *values += *begin * stride;
    if (*out) *out += *begin * *columns * out_size;
    *end = (*end - *begin) * *columns, *begin = 0, *columns = 1;
    return 1;
}

/* Rows [begin, end) of `values` (`columns` floats of `size` bytes, rows `stride` bytes
 * apart), each also into `out` (C order, floats of `out_size` bytes; none when 0):
 * whether every |value| <= bound (NaN never is). */
static ALWAYS_INLINE int floats_within_rows(const char *values, Py_ssize_t stride,
                                            Py_ssize_t columns, int size, char *out,
                                            int out_size, double bound, Py_ssize_t begin,
                                            Py_ssize_t end) {
    int within = 1;
    for (Py_ssize_t i = begin; i < end; i++)
        for (Py_ssize_t k = 0; k < columns; k++) {
            double x = load_float(values + i * stride + k * size, size);
            within &= fabs(x) <= bound;
            if (out_size == 4)
                ((float *)out)[i * columns + k] = (float)x;
            else if (out_size == 8)
                ((double *)out)[i * columns + k] = x;
        }
    return within;
}

VECTOR_CLONES
static int floats_within_share(const char *values, Py_ssize_t stride, Py_ssize_t columns,
                               int size, char *out, int out_size, double bound,
                               Py_ssize_t begin, Py_ssize_t end) {
    if (!as_run(stride, &columns, size, &values, &out, out_size, &begin, &end))
        return floats_within_rows(values, stride, columns, size, out, out_size, bound, begin,
                                  end);
    if (size == 4 && out_size == 8)
        return floats_within_rows(values, 4, 1, 4, out, 8, bound, begin, end);
    if (size == 4 && out_size == 4)
        return floats_within_rows(values, 4, 1, 4, out, 4, bound, begin, end);
    if (size == 4) return floats_within_rows(values, 4, 1, 4, NULL, 0, bound, begin, end);
    if (out_size == 8) return floats_within_rows(values, 8, 1, 8, out, 8, bound, begin, end);
    if (out_size == 4) return floats_within_rows(values, 8, 1, 8, out, 4, bound, begin, end);
    return floats_within_rows(values, 8, 1, 8, NULL, 0, bound, begin, end);
}

/* floats_within(bound, values[, out]) -> whether every |value| <= bound. */
static PyObject *floats_within(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"values", "out"};
    Arg a[2] = {0};
    double bound;
    if (leading_double(tuple, "bound", &bound) < 0 ||
        buffers_after_first(tuple, "s|w", a, names) < 0)
        return NULL;
    Py_ssize_t N, K, stride;
    int size = (int)a[0].view.itemsize, out_size = a[1].view.obj ? (int)a[1].view.itemsize : 0;
    if (item_rows(&a[0], &N, &K, &stride) || (out_size && expect(&a[1], out_size, N * K)))
        goto fail;
    if ((size != 4 && size != 8) || (out_size != 0 && out_size != 4 && out_size != 8)) {
        PyErr_SetString(PyExc_ValueError, "floats must be float32 or float64");
        goto fail;
    }
    int within = 1;
    Py_BEGIN_ALLOW_THREADS
#pragma omp parallel if (N * K > LOAD_PARALLEL_MIN) reduction(&& : within)
    {
        Py_ssize_t begin, end;
        thread_share(N, &begin, &end);
        within = floats_within_share(a[0].view.buf, stride, K, size, a[1].view.buf, out_size,
                                     bound, begin, end);
    }
    Py_END_ALLOW_THREADS
    RELEASE(a);
    return PyBool_FromLong(within);
fail:
    RELEASE(a);
    return NULL;
}

/* Rows [begin, end) of `values` (integers of `size` bytes), each also into the int64
 * `out` (C order) when given: *lo and *hi. */
static ALWAYS_INLINE void integer_range_rows(const char *values, Py_ssize_t stride,
                                             Py_ssize_t columns, int size, int64_t *out,
                                             Py_ssize_t begin, Py_ssize_t end, int64_t *lo,
                                             int64_t *hi) {
    int64_t low = INT64_MAX, high = INT64_MIN;
    for (Py_ssize_t i = begin; i < end; i++)
        for (Py_ssize_t k = 0; k < columns; k++) {
            int64_t x = load_integer(values + i * stride + k * size, size);
            low = x < low ? x : low;
            high = x > high ? x : high;
            if (out) out[i * columns + k] = x;
        }
    *lo = low, *hi = high;
}

VECTOR_CLONES
static void integer_range_share(const char *values, Py_ssize_t stride, Py_ssize_t columns,
                                int size, int64_t *out, Py_ssize_t begin, Py_ssize_t end,
                                int64_t *lo, int64_t *hi) {
    char *run_out = (char *)out;
    if (!as_run(stride, &columns, size, &values, &run_out, 8, &begin, &end)) {
        integer_range_rows(values, stride, columns, size, out, begin, end, lo, hi);
        return;
    }
    out = (int64_t *)run_out;
    if (size == 1 && out) integer_range_rows(values, 1, 1, 1, out, begin, end, lo, hi);
    else if (size == 1) integer_range_rows(values, 1, 1, 1, NULL, begin, end, lo, hi);
    else if (size == 2 && out) integer_range_rows(values, 2, 1, 2, out, begin, end, lo, hi);
    else if (size == 2) integer_range_rows(values, 2, 1, 2, NULL, begin, end, lo, hi);
    else if (size == 4 && out) integer_range_rows(values, 4, 1, 4, out, begin, end, lo, hi);
    else if (size == 4) integer_range_rows(values, 4, 1, 4, NULL, begin, end, lo, hi);
    else if (out) integer_range_rows(values, 8, 1, 8, out, begin, end, lo, hi);
    else integer_range_rows(values, 8, 1, 8, NULL, begin, end, lo, hi);
}

/* integer_range(values[, out]) -> (min, max); (INT64_MAX, INT64_MIN) when empty. */
static PyObject *integer_range(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"values", "out"};
    Arg a[2] = {0};
    if (get_buffers(tuple, "s|w", a, names) < 0) return NULL;
    Py_ssize_t N, K, stride;
    int size = (int)a[0].view.itemsize;
    if (item_rows(&a[0], &N, &K, &stride) || (a[1].view.obj && expect(&a[1], 8, N * K)))
        goto fail;
    if (size != 1 && size != 2 && size != 4 && size != 8) {
        PyErr_SetString(PyExc_ValueError, "integers must be uint8, uint16, uint32 or int64");
        goto fail;
    }
    int64_t lo = INT64_MAX, hi = INT64_MIN;
    Py_BEGIN_ALLOW_THREADS
#pragma omp parallel if (N * K > LOAD_PARALLEL_MIN)
    {
        Py_ssize_t begin, end;
        int64_t low, high;
        thread_share(N, &begin, &end);
        integer_range_share(a[0].view.buf, stride, K, size, a[1].view.buf, begin, end, &low,
                            &high);
#pragma omp critical
        lo = low < lo ? low : lo, hi = high > hi ? high : hi;
    }
    Py_END_ALLOW_THREADS
    RELEASE(a);
    return Py_BuildValue("LL", (long long)lo, (long long)hi);
fail:
    RELEASE(a);
    return NULL;
}

/* What can be wrong with influences, in the order they are reported: a weight NaN,
 * infinite or negative; a float64 weight beyond float32; a non-zero weight on a joint
 * outside 0..num_joints-1 (a zero weight is padding, whatever joint it names). */
enum { BAD_WEIGHT, WEIGHT_RANGE, BAD_JOINT, PROBLEMS };
static const char *const PROBLEM_NAMES[PROBLEMS] = {"weight", "float32", "joint"};

typedef struct {
    const char *joints, *weights;
    Py_ssize_t joint_stride, weight_stride, columns;
    int joint_size, weight_size;
    uint64_t num_joints;
    uint32_t *offsets; /* the outputs, all or none */
    float *weights_out;
    double *row_sums;
    int64_t *counts; /* optional: each row's non-zero weights */
} Binding;

/* Rows [begin, end) of b, whose layout is passed again as constants where it is
 * known: with `outputs` (columns <= 4), the fixed layout (16 * joint and the float32
 * weight, padded with (0, 0); the padding's joint outside the skin becomes 0) and
 * the rows' sums of those weights, in float64. Adds the non-zero weights to *nnz,
 * keeps the most in one row in *most (and each row's count in b->counts, if set) and
 * returns a bit per problem found. */
static ALWAYS_INLINE int bind_rows(const Binding *b, Py_ssize_t joint_stride, int joint_size,
                                   Py_ssize_t weight_stride, int weight_size,
                                   Py_ssize_t columns, int outputs, Py_ssize_t begin,
                                   Py_ssize_t end, Py_ssize_t *nnz, Py_ssize_t *most) {
    const char *joints = b->joints, *weights = b->weights;
    const uint64_t num_joints = b->num_joints;
    uint32_t *offsets = b->offsets;
    float *weights_out = b->weights_out;
    double *row_sums = b->row_sums;
    int64_t *counts = b->counts;
    int bad_weight = 0, beyond = 0, bad_joint = 0;
    Py_ssize_t total = 0, fullest = 0;
    for (Py_ssize_t i = begin; i < end; i++) {
        const char *joint_row = joints + i * joint_stride;
        const char *weight_row = weights + i * weight_stride;
        Py_ssize_t used = 0;
        double sum = 0.0;
        for (Py_ssize_t k = 0; k < columns; k++) {
            /* In the stored widths where they suffice (num_joints < 2^28): vectors of
             * narrower items hold more of them. A negative int64 is huge: outside. */
            int64_t j = load_integer(joint_row + k * joint_size, joint_size);
            int outside = joint_size == 8 ? (uint64_t)j >= num_joints
                                          : (uint32_t)j >= (uint32_t)num_joints;
            float w32;
            int bad, nonzero;
            if (weight_size == 4) {
                memcpy(&w32, weight_row + 4 * k, 4);
                bad = !(w32 >= 0.0f) | !(w32 <= FLT_MAX), nonzero = w32 != 0.0f;
            } else {
                double w = load_float(weight_row + 8 * k, 8);
                bad = !(w >= 0.0) | !(w <= DBL_MAX), nonzero = w != 0.0;
                beyond |= w > FLT_MAX;
                w32 = (float)w;
            }
            bad_weight |= bad;
            bad_joint |= nonzero & outside;
            used += nonzero;
            if (outputs) {
                offsets[4 * i + k] = outside ? 0 : 16 * (uint32_t)j;
                weights_out[4 * i + k] = w32;
                sum += w32;
            }
        }
        if (outputs) {
            for (Py_ssize_t k = columns; k < 4; k++)
                offsets[4 * i + k] = 0, weights_out[4 * i + k] = 0.0f;
            row_sums[i] = sum;
        }
        if (counts) counts[i] = used;
        total += used;
        fullest = used > fullest ? used : fullest;
    }
    *nnz += total;
    if (fullest > *most) *most = fullest;
    return bad_weight << BAD_WEIGHT | beyond << WEIGHT_RANGE | bad_joint << BAD_JOINT;
}

VECTOR_CLONES
static int bind_share(const Binding *b, Py_ssize_t begin, Py_ssize_t end, Py_ssize_t *nnz,
                      Py_ssize_t *most) {
    int outputs = b->offsets != NULL, js = b->joint_size;
    /* glTF's layout (float32 weights, four a row, beside uint8 or uint16 joints), and
     * numpy's int64 joints, get loops of their own; so do two and three such sets side
     * by side (checks only: they do not fit the fixed layout). */
    if (b->columns == 4 && b->weight_size == 4 && b->weight_stride == 16 &&
        b->joint_stride == 4 * js && js != 4) {
        if (js == 1 && outputs) return bind_rows(b, 4, 1, 16, 4, 4, 1, begin, end, nnz, most);
        if (js == 1) return bind_rows(b, 4, 1, 16, 4, 4, 0, begin, end, nnz, most);
        if (js == 2 && outputs) return bind_rows(b, 8, 2, 16, 4, 4, 1, begin, end, nnz, most);
        if (js == 2) return bind_rows(b, 8, 2, 16, 4, 4, 0, begin, end, nnz, most);
        if (outputs) return bind_rows(b, 32, 8, 16, 4, 4, 1, begin, end, nnz, most);
        return bind_rows(b, 32, 8, 16, 4, 4, 0, begin, end, nnz, most);
    }
    if ((b->columns == 8 || b->columns == 12) && !outputs && b->weight_size == 4 &&
        b->weight_stride == 4 * b->columns && b->joint_stride == js * b->columns &&
        (js == 1 || js == 2)) {
        if (b->columns == 8 && js == 1)
            return bind_rows(b, 8, 1, 32, 4, 8, 0, begin, end, nnz, most);
        if (b->columns == 8) return bind_rows(b, 16, 2, 32, 4, 8, 0, begin, end, nnz, most);
        if (js == 1) return bind_rows(b, 12, 1, 48, 4, 12, 0, begin, end, nnz, most);
        return bind_rows(b, 24, 2, 48, 4, 12, 0, begin, end, nnz, most);
    }
    return bind_rows(b, b->joint_stride, js, b->weight_stride, b->weight_size, b->columns,
                     outputs, begin, end, nnz, most);
}

/* The flat index (row * columns + column) of the first influence with `problem`. */
static Py_ssize_t first_problem(const Binding *b, Py_ssize_t rows, int problem) {
    for (Py_ssize_t i = 0; i < rows; i++)
        for (Py_ssize_t k = 0; k < b->columns; k++) {
            uint64_t j = (uint64_t)load_integer(b->joints + i * b->joint_stride +
                                                    k * b->joint_size,
                                                b->joint_size);
            double w = load_float(b->weights + i * b->weight_stride + k * b->weight_size,
                                  b->weight_size);
            int bad_weight = !(w >= 0.0) | !(w <= DBL_MAX);
            if ((problem == BAD_WEIGHT && bad_weight) ||
                (problem == WEIGHT_RANGE && !bad_weight && w > FLT_MAX) ||
                (problem == BAD_JOINT && w != 0.0 && j >= b->num_joints))
                return i * b->columns + k;
        }
    return -1;
}

/* bind_fixed4(num_joints, joints, weights[, table_offsets, weights_out, row_sums])
 *   -> (problem, at, nnz, max_influences): problem None or a PROBLEM_NAMES entry, the
 * first by their order, found first at flat index `at` (the outputs are then not all
 * written). Without outputs, only the checks and counts, for any number of columns. */
static PyObject *bind_fixed4(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"joints", "weights", "table_offsets", "weights_out",
                                  "row_sums"};
    Arg a[5] = {0};
    Py_ssize_t given = PyTuple_GET_SIZE(tuple);
    if (given != 3 && given != 6) {
        PyErr_Format(PyExc_TypeError, "expected 3 or 6 arguments, got %zd", given);
        return NULL;
    }
    Py_ssize_t num_joints = PyLong_AsSsize_t(PyTuple_GET_ITEM(tuple, 0));
    if (num_joints == -1 && PyErr_Occurred()) return NULL;
    if (num_joints < 0 || num_joints > UINT32_MAX / 16) {
        PyErr_SetString(PyExc_ValueError, "num_joints must lie in 0..2**28-1");
        return NULL;
    }
    if (buffers_after_first(tuple, "ss|www", a, names) < 0) return NULL;
    Binding b = {.joints = a[0].view.buf, .weights = a[1].view.buf,
                 .joint_size = (int)a[0].view.itemsize, .weight_size = (int)a[1].view.itemsize,
                 .num_joints = (uint64_t)num_joints, .offsets = a[2].view.buf,
                 .weights_out = a[3].view.buf, .row_sums = a[4].view.buf};
    Py_ssize_t N, N2, K2;
    if (item_rows(&a[0], &N, &b.columns, &b.joint_stride) ||
        item_rows(&a[1], &N2, &K2, &b.weight_stride))
        goto fail;
    if (N != N2 || b.columns != K2) {
        PyErr_SetString(PyExc_ValueError, "joints and weights differ in shape");
        goto fail;
    }
    if ((b.joint_size != 1 && b.joint_size != 2 && b.joint_size != 4 && b.joint_size != 8) ||
        (b.weight_size != 4 && b.weight_size != 8)) {
        PyErr_SetString(PyExc_ValueError, "joints must be uint8, uint16, uint32 or int64; "
                                          "weights float32 or float64");
        goto fail;
    }
    if (b.offsets && b.columns > 4) {
        PyErr_Format(PyExc_ValueError, "%zd influences per vertex do not fit 4", b.columns);
        goto fail;
    }
    if (b.offsets &&
        (expect(&a[2], 4, 4 * N) || expect(&a[3], 4, 4 * N) || expect(&a[4], 8, N)))
        goto fail;
    int problems = 0;
    Py_ssize_t nnz = 0, most = 0;
    Py_BEGIN_ALLOW_THREADS
#pragma omp parallel if (N * b.columns > LOAD_PARALLEL_MIN) reduction(| : problems) \
    reduction(+ : nnz) reduction(max : most)
    {
        Py_ssize_t begin, end;
        thread_share(N, &begin, &end);
        problems = bind_share(&b, begin, end, &nnz, &most);
    }
    Py_END_ALLOW_THREADS
    for (int p = 0; p < PROBLEMS; p++)
        if (problems & 1 << p) {
            Py_ssize_t at;
            Py_BEGIN_ALLOW_THREADS
            at = first_problem(&b, N, p);
            Py_END_ALLOW_THREADS
            RELEASE(a);
            return Py_BuildValue("snnn", PROBLEM_NAMES[p], at, nnz, most);
        }
    RELEASE(a);
    return Py_BuildValue("Onnn", Py_None, (Py_ssize_t)-1, nnz, most);
fail:
    RELEASE(a);
    return NULL;
}

/* Rows [begin, end) of b laid out compactly, as the CSR and the fixed layouts need
 * them: each row's non-zero influences in column order, as 16 * joint and the float32
 * weight, row i's from starts[i] to starts[i + 1] (CSR) or from 4 * i, padded with
 * (0, 0) to 4 * i + 4 (fixed: starts NULL); row_sums[i] the float64 sum of those
 * weights as stored (before the float32 rounding), in column order. Returns 1 if a
 * non-zero weight names a joint outside the skin or a row does not fit its place,
 * else 0. */
static ALWAYS_INLINE int compact_rows(const Binding *b, Py_ssize_t joint_stride,
                                      int joint_size, Py_ssize_t weight_stride,
                                      int weight_size, Py_ssize_t columns,
                                      const int64_t *starts, Py_ssize_t begin,
                                      Py_ssize_t end) {
    const char *joints = b->joints, *weights = b->weights;
    const uint64_t num_joints = b->num_joints;
    uint32_t *offsets = b->offsets;
    float *weights_out = b->weights_out;
    double *row_sums = b->row_sums;
    for (Py_ssize_t i = begin; i < end; i++) {
        const char *joint_row = joints + i * joint_stride;
        const char *weight_row = weights + i * weight_stride;
        int64_t at = starts ? starts[i] : 4 * i, stop = starts ? starts[i + 1] : 4 * i + 4;
        double sum = 0.0;
        int outside = 0;
        /* Without a branch on each weight (half of them zeros, unpredictably): every
         * influence is stored at `at` while there is room, and only a non-zero one
         * moves `at` on; a zero one's store is overwritten or padded over. */
        for (Py_ssize_t k = 0; k < columns; k++) {
            double w = load_float(weight_row + k * weight_size, weight_size);
            uint64_t j = (uint64_t)load_integer(joint_row + k * joint_size, joint_size);
            int nonzero = w != 0.0;
            outside |= nonzero & (j >= num_joints);
            if (at < stop) offsets[at] = 16 * (uint32_t)j, weights_out[at] = (float)w;
            sum += w; /* + 0.0 changes no sum that starts at +0.0 */
            at += nonzero;
        }
        if (outside || (starts ? at != stop : at > stop)) return 1;
        for (; at < stop; at++) offsets[at] = 0, weights_out[at] = 0.0f;
        row_sums[i] = sum;
    }
    return 0;
}

VECTOR_CLONES
static int compact_share(const Binding *b, const int64_t *starts, Py_ssize_t begin,
                         Py_ssize_t end) {
    /* glTF's several sets side by side (float32 weights, uint8 or uint16 joints) get
     * loops of their own. */
    int js = b->joint_size;
    if (b->weight_size == 4 && b->weight_stride == 4 * b->columns &&
        b->joint_stride == js * b->columns && (js == 1 || js == 2) &&
        (b->columns == 8 || b->columns == 12)) {
        if (b->columns == 8 && js == 1) return compact_rows(b, 8, 1, 32, 4, 8, starts, begin, end);
        if (b->columns == 8) return compact_rows(b, 16, 2, 32, 4, 8, starts, begin, end);
        if (js == 1) return compact_rows(b, 12, 1, 48, 4, 12, starts, begin, end);
        return compact_rows(b, 24, 2, 48, 4, 12, starts, begin, end);
    }
    return compact_rows(b, b->joint_stride, js, b->weight_stride, b->weight_size, b->columns,
                        starts, begin, end);
}

/* The influence arguments of bind_counts and bind_compact, after num_joints (and
 * `fixed`): b's joints, weights and sizes from a[0] and a[1]. 0, or -1 with an error. */
static int influence_rows(const Arg *a, Binding *b, Py_ssize_t *N) {
    Py_ssize_t N2, K2;
    b->joints = a[0].view.buf, b->weights = a[1].view.buf;
    b->joint_size = (int)a[0].view.itemsize, b->weight_size = (int)a[1].view.itemsize;
    if (item_rows(&a[0], N, &b->columns, &b->joint_stride) ||
        item_rows(&a[1], &N2, &K2, &b->weight_stride))
        return -1;
    if (*N != N2 || b->columns != K2) {
        PyErr_SetString(PyExc_ValueError, "joints and weights differ in shape");
        return -1;
    }
    if ((b->joint_size != 1 && b->joint_size != 2 && b->joint_size != 4 &&
         b->joint_size != 8) ||
        (b->weight_size != 4 && b->weight_size != 8)) {
        PyErr_SetString(PyExc_ValueError, "joints must be uint8, uint16, uint32 or int64; "
                                          "weights float32 or float64");
        return -1;
    }
    return 0;
}

static int leading_joints(PyObject *tuple, Py_ssize_t *num_joints) {
    *num_joints = PyTuple_GET_SIZE(tuple) ? PyLong_AsSsize_t(PyTuple_GET_ITEM(tuple, 0)) : -1;
    if (*num_joints == -1 && PyErr_Occurred()) return -1;
    if (*num_joints < 0 || *num_joints > UINT32_MAX / 16) {
        PyErr_SetString(PyExc_ValueError, "num_joints must lie in 0..2**28-1");
        return -1;
    }
    return 0;
}

/* bind_counts(num_joints, joints, weights, indptr) -> (problem, nnz, max_influences):
 * bind_fixed4's checks and counts (problem None or a PROBLEM_NAMES entry, the first by
 * their order), for any number of columns, in the same pass indptr[i + 1] = the
 * non-zero weights of rows 0..i (indptr[0] = 0): the CSR row pointers. */
static PyObject *bind_counts(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"joints", "weights", "indptr"};
    Arg a[3] = {0};
    Py_ssize_t num_joints, N;
    if (leading_joints(tuple, &num_joints) || buffers_after_first(tuple, "ssw", a, names) < 0)
        return NULL;
    Binding b = {.num_joints = (uint64_t)num_joints};
    if (influence_rows(a, &b, &N) || expect(&a[2], 8, N + 1)) goto fail;
    int64_t *indptr = a[2].view.buf, *quarters = NULL;
    b.counts = indptr + 1;
    /* Sets of four side by side in contiguous rows are checked as rows of four, which
     * the fast loops take (several times faster than rows of 8 or 12); their counts
     * add up to the rows' after. */
    Py_ssize_t rows = N, group = 1;
    if (b.columns > 4 && b.columns % 4 == 0 && b.joint_stride == b.joint_size * b.columns &&
        b.weight_stride == b.weight_size * b.columns) {
        group = b.columns / 4, rows = N * group;
        if (!(quarters = PyMem_RawMalloc((size_t)(rows ? rows : 1) * sizeof(int64_t)))) {
            PyErr_NoMemory();
            goto fail;
        }
        b.counts = quarters, b.columns = 4;
        b.joint_stride = 4 * b.joint_size, b.weight_stride = 4 * b.weight_size;
    }
    int problems = 0;
    Py_ssize_t nnz = 0, most = 0;
    Py_BEGIN_ALLOW_THREADS
#pragma omp parallel if (rows * b.columns > BIND_PARALLEL_MIN) reduction(| : problems) \
    reduction(+ : nnz) reduction(max : most)
    {
        Py_ssize_t begin, end;
        thread_share(rows, &begin, &end);
        problems = bind_share(&b, begin, end, &nnz, &most);
    }
    if (quarters) {
        most = 0;
        for (Py_ssize_t i = 0; i < N; i++) {
            int64_t used = 0;
            for (Py_ssize_t g = 0; g < group; g++) used += quarters[i * group + g];
            indptr[i + 1] = used;
            most = used > most ? used : most;
        }
    }
    indptr[0] = 0;
    for (Py_ssize_t i = 0; i < N; i++) indptr[i + 1] += indptr[i];
    Py_END_ALLOW_THREADS
    PyMem_RawFree(quarters);
    RELEASE(a);
    for (int p = 0; p < PROBLEMS; p++)
        if (problems & 1 << p) return Py_BuildValue("snn", PROBLEM_NAMES[p], nnz, most);
    return Py_BuildValue("Onn", Py_None, nnz, most);
fail:
    RELEASE(a);
    return NULL;
}

/* bind_compact(num_joints, fixed, joints, weights, indptr, table_offsets, weights_out,
 * row_sums) lays out influences that bind_counts found sound and counted in indptr,
 * zeros dropped: in CSR rows of nnz = len(table_offsets) influences, or (`fixed`) in
 * the fixed layout, (N, 4) padded, indptr unused. A ValueError if a non-zero weight
 * names a joint outside the skin, or the rows do not fit indptr or the outputs. */
static PyObject *bind_compact(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"joints",        "weights",     "indptr",
                                  "table_offsets", "weights_out", "row_sums"};
    Arg a[6] = {0};
    Py_ssize_t num_joints, N, nnz;
    if (leading_joints(tuple, &num_joints)) return NULL;
    int fixed = PyTuple_GET_SIZE(tuple) > 1 ? PyObject_IsTrue(PyTuple_GET_ITEM(tuple, 1)) : -1;
    if (fixed < 0) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "expected `fixed` second");
        return NULL;
    }
    PyObject *rest = PyTuple_GetSlice(tuple, 1, PyTuple_GET_SIZE(tuple));
    int got = rest ? buffers_after_first(rest, "ssrwww", a, names) : -1;
    Py_XDECREF(rest);
    if (got < 0) return NULL;
    Binding b = {.num_joints = (uint64_t)num_joints, .offsets = a[3].view.buf,
                 .weights_out = a[4].view.buf, .row_sums = a[5].view.buf};
    const int64_t *indptr = fixed ? NULL : a[2].view.buf;
    if (influence_rows(a, &b, &N) || (nnz = items(&a[3], 4)) < 0 ||
        expect(&a[4], 4, nnz) || expect(&a[5], 8, N) || (fixed && expect(&a[3], 4, 4 * N)) ||
        (!fixed && expect(&a[2], 8, N + 1)))
        goto fail;
    /* The kernels trust the offsets: rows outside the outputs are refused first. */
    int bad = indptr && (indptr[0] != 0 || indptr[N] != nnz);
    for (Py_ssize_t i = 0; indptr && !bad && i < N; i++) bad = indptr[i + 1] < indptr[i];
    if (!bad) {
        Py_BEGIN_ALLOW_THREADS
#pragma omp parallel if (N * b.columns > BIND_PARALLEL_MIN) reduction(| : bad)
        {
            Py_ssize_t begin, end;
            thread_share(N, &begin, &end);
            bad = compact_share(&b, indptr, begin, end);
        }
        Py_END_ALLOW_THREADS
    }
    RELEASE(a);
    if (bad) {
        PyErr_SetString(PyExc_ValueError, "the influences are not those bind_counts counted");
        return NULL;
    }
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

/* --- animation clips ------------------------------------------------------- */
/* glTF keyframe tracks (specification 3.11, Appendix A), sampled the way
 * skeleton_core/animation/clip.py states: each time is clamped to the track's keys;
 * STEP holds the last key <= t; LINEAR lerps, or slerps rotations on the shorter arc
 * (lerp and normalise below SLERP_LINEAR_DOT's angle); CUBICSPLINE is the Hermite
 * spline with tangents scaled by the key interval, rotations renormalised (a zero
 * norm gives the identity). Each track is one row of TRACK_FIELDS int64s. */

enum { TRACK_JOINT, TRACK_PATH, TRACK_INTERPOLATION, TRACK_KEY_OFFSET, TRACK_KEY_COUNT,
       TRACK_VALUE_OFFSET, TRACK_FIELDS };
enum { PATH_TRANSLATION, PATH_ROTATION, PATH_SCALE };
enum { INTERPOLATION_STEP, INTERPOLATION_LINEAR, INTERPOLATION_CUBICSPLINE };
#define SLERP_LINEAR_DOT (1.0 - 1e-9)

/* The index of the last of `count` increasing keys <= t (0 when none is; the last
 * for a NaN t, which numpy's searchsorted sorts after every key). */
static Py_ssize_t key_at_or_before(const double *keys, Py_ssize_t count, double t) {
    Py_ssize_t low = 0, high = count; /* the answer + 1 lies in [low, high] */
    while (low < high) {
        Py_ssize_t middle = low + (high - low) / 2;
        if (!(t < keys[middle])) low = middle + 1;
        else high = middle;
    }
    return low > 0 ? low - 1 : 0;
}

static void slerp4(const double *a, const double *b0, double s, double *out) {
    double b[4], dot = a[0] * b0[0] + a[1] * b0[1] + a[2] * b0[2] + a[3] * b0[3];
    double sign = dot < 0 ? -1.0 : 1.0;
    for (int c = 0; c < 4; c++) b[c] = sign * b0[c];
    dot = fabs(dot);
    double wa, wb;
    if (dot > SLERP_LINEAR_DOT) {
        wa = 1.0 - s, wb = s;
    } else {
        double theta = acos(dot > 1.0 ? 1.0 : dot), sin_theta = sin(theta);
        wa = sin((1.0 - s) * theta) / sin_theta, wb = sin(s * theta) / sin_theta;
    }
    double norm = 0.0;
    for (int c = 0; c < 4; c++) out[c] = wa * a[c] + wb * b[c], norm += out[c] * out[c];
    norm = sqrt(norm);
    for (int c = 0; c < 4; c++) out[c] /= norm;
}

/* One track at time t into out (its W values). */
static void sample_track(const int64_t *track, const double *keys, const double *values,
                         double t, double *out) {
    int64_t path = track[TRACK_PATH], kind = track[TRACK_INTERPOLATION];
    Py_ssize_t count = track[TRACK_KEY_COUNT], width = path == PATH_ROTATION ? 4 : 3;
    keys += track[TRACK_KEY_OFFSET], values += track[TRACK_VALUE_OFFSET];
    t = t < keys[0] ? keys[0] : t > keys[count - 1] ? keys[count - 1] : t;
    Py_ssize_t found = key_at_or_before(keys, count, t);
    if (kind == INTERPOLATION_STEP) {
        memcpy(out, values + width * found, width * sizeof(double));
        return;
    }
    Py_ssize_t k = found < count - 2 ? found : count - 2 > 0 ? count - 2 : 0;
    Py_ssize_t next = k + 1 < count ? k + 1 : count - 1;
    double span = keys[next] - keys[k], s = span > 0 ? (t - keys[k]) / span : 0.0;
    if (kind == INTERPOLATION_LINEAR) {
        const double *a = values + width * k, *b = values + width * next;
        if (path == PATH_ROTATION) slerp4(a, b, s, out);
        else
            for (Py_ssize_t c = 0; c < width; c++) out[c] = a[c] + s * (b[c] - a[c]);
        return;
    }
    /* CUBICSPLINE: each key is (in-tangent, value, out-tangent). */
    const double *v0 = values + 3 * width * k + width, *b0 = v0 + width;
    const double *a1 = values + 3 * width * next, *v1 = a1 + width;
    double s2 = s * s, s3 = s2 * s;
    double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
           h11 = s3 - s2;
    double norm = 0.0;
    for (Py_ssize_t c = 0; c < width; c++) {
        out[c] = h00 * v0[c] + span * h10 * b0[c] + h01 * v1[c] + span * h11 * a1[c];
        norm += out[c] * out[c];
    }
    if (path == PATH_ROTATION) {
        norm = sqrt(norm);
        if (norm > 0)
            for (int c = 0; c < 4; c++) out[c] /= norm;
        else
            out[0] = out[1] = out[2] = 0.0, out[3] = 1.0;
    }
}

/* Whether `count` rows of `width` values are all finite and, when `unit`, each of
 * length within `tolerance` of 1. */
static int rows_valid(const double *rows, Py_ssize_t count, int width, int unit,
                      double tolerance) {
    for (Py_ssize_t i = 0; i < count; i++) {
        const double *row = rows + width * i;
        double norm = 0.0;
        for (int c = 0; c < width; c++) {
            if (!isfinite(row[c])) return 0;
            norm += row[c] * row[c];
        }
        if (unit && !(fabs(sqrt(norm) - 1.0) <= tolerance)) return 0;
    }
    return 1;
}

/* sample_tracks(tolerance, tracks, keys, values, rest_translations, rest_rotations,
 *               rest_scales, times, translations, rotations, scales) -> whether every
 * output value is finite and every rotation within `tolerance` of unit length. */
static PyObject *sample_tracks(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"tracks",         "keys",  "values",       "rest_translations",
                                  "rest_rotations", "rest_scales", "times", "translations",
                                  "rotations",      "scales"};
    Arg a[10] = {0};
    double tolerance;
    if (leading_double(tuple, "tolerance", &tolerance) < 0 ||
        buffers_after_first(tuple, "rrrrrrrwww", a, names) < 0)
        return NULL;
    Py_ssize_t fields = items(&a[0], 8), K = items(&a[1], 8), V = items(&a[2], 8);
    Py_ssize_t J = items(&a[4], 32), T = items(&a[6], 8);
    if (fields < 0 || K < 0 || V < 0 || J < 0 || T < 0) goto fail;
    if (fields % TRACK_FIELDS) {
        PyErr_Format(PyExc_ValueError, "tracks: %zd items is not rows of %d", fields,
                     TRACK_FIELDS);
        goto fail;
    }
    if (expect(&a[3], 8, 3 * J) || expect(&a[5], 8, 3 * J) || expect(&a[7], 8, 3 * J * T) ||
        expect(&a[8], 8, 4 * J * T) || expect(&a[9], 8, 3 * J * T))
        goto fail;
    Py_ssize_t C = fields / TRACK_FIELDS;
    const int64_t *tracks = a[0].view.buf;
    /* The loop below indexes with these: check them first. */
    for (Py_ssize_t c = 0; c < C; c++) {
        const int64_t *track = tracks + TRACK_FIELDS * c;
        int64_t joint = track[TRACK_JOINT], path = track[TRACK_PATH];
        int64_t kind = track[TRACK_INTERPOLATION], offset = track[TRACK_KEY_OFFSET];
        int64_t count = track[TRACK_KEY_COUNT], start = track[TRACK_VALUE_OFFSET];
        int64_t per_key =
            (path == PATH_ROTATION ? 4 : 3) * (kind == INTERPOLATION_CUBICSPLINE ? 3 : 1);
        if (joint < 0 || joint >= J || path < 0 || path > PATH_SCALE || kind < 0 ||
            kind > INTERPOLATION_CUBICSPLINE || count < 1 || offset < 0 || offset > K - count ||
            start < 0 || start > V || count > (V - start) / per_key) {
            PyErr_Format(PyExc_ValueError, "track %zd: joint, kind, keys or values out of range",
                         c);
            goto fail;
        }
    }
    const double *keys = a[1].view.buf, *values = a[2].view.buf, *times = a[6].view.buf;
    const double *rest[3] = {a[3].view.buf, a[4].view.buf, a[5].view.buf};
    double *out[3] = {a[7].view.buf, a[8].view.buf, a[9].view.buf};
    int valid;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k < T; k++) {
        for (int path = 0; path < 3; path++) {
            Py_ssize_t width = path == PATH_ROTATION ? 4 : 3;
            memcpy(out[path] + width * J * k, rest[path], width * J * sizeof(double));
        }
        for (Py_ssize_t c = 0; c < C; c++) {
            const int64_t *track = tracks + TRACK_FIELDS * c;
            int64_t path = track[TRACK_PATH];
            Py_ssize_t width = path == PATH_ROTATION ? 4 : 3;
            sample_track(track, keys, values, times[k],
                         out[path] + width * (J * k + track[TRACK_JOINT]));
        }
    }
    valid = rows_valid(out[0], J * T, 3, 0, 0.0) && rows_valid(out[1], J * T, 4, 1, tolerance) &&
            rows_valid(out[2], J * T, 3, 0, 0.0);
    Py_END_ALLOW_THREADS
    RELEASE(a);
    return PyBool_FromLong(valid);
fail:
    RELEASE(a);
    return NULL;
}

/* --- module ----------------------------------------------------------------- */

static PyObject *threads(PyObject *self, PyObject *unused) {
    return PyLong_FromLong(omp_get_max_threads());
}

/* --- connected components -------------------------------------------------- */

/* The root of node i, halving the path on the way (every node then points to its
 * grandparent): near-constant time per find. */
static inline int64_t find_root(int64_t *parent, int64_t i) {
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

/* graph_components(indptr, targets, labels) -> count: the connected components of
 * the undirected graph whose CSR rows (int64 indptr of n + 1, int64 targets) list
 * edges, either direction or both; labels (int64, n) numbers them 0.. in the order of
 * each component's lowest node. Union-find with the lower root kept, so no transpose
 * is needed. Edges to nodes outside 0..n-1 raise IndexError. */
static PyObject *graph_components(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"indptr", "targets", "labels"};
    Arg a[3] = {0};
    if (get_buffers(tuple, "rrw", a, names) < 0) return NULL;
    Py_ssize_t rows = items(&a[0], 8), edges = items(&a[1], 8);
    if (rows < 1 || edges < 0 || expect(&a[2], 8, rows - 1)) {
        if (rows == 0) PyErr_SetString(PyExc_ValueError, "indptr: needs at least one entry");
        goto fail;
    }
    const int64_t *indptr = a[0].view.buf, *targets = a[1].view.buf;
    int64_t *labels = a[2].view.buf, n = rows - 1;
    if (indptr[0] != 0 || indptr[n] != edges) {
        PyErr_SetString(PyExc_ValueError, "indptr must run from 0 to the number of targets");
        goto fail;
    }
    for (int64_t i = 0; i < n; i++)
        if (indptr[i + 1] < indptr[i]) {
            PyErr_SetString(PyExc_ValueError, "indptr must not decrease");
            goto fail;
        }
    for (Py_ssize_t e = 0; e < edges; e++)
        if (targets[e] < 0 || targets[e] >= n) {
            PyErr_Format(PyExc_IndexError, "target %lld outside 0..%lld", (long long)targets[e],
                         (long long)(n - 1));
            goto fail;
        }
    int64_t *parent = PyMem_Malloc((size_t)(n ? n : 1) * sizeof(int64_t));
    if (!parent) {
        PyErr_NoMemory();
        goto fail;
    }
    int64_t count = 0;
    Py_BEGIN_ALLOW_THREADS
    for (int64_t i = 0; i < n; i++) parent[i] = i;
    for (int64_t i = 0; i < n; i++)
        for (int64_t e = indptr[i]; e < indptr[i + 1]; e++) {
            int64_t x = find_root(parent, i), y = find_root(parent, targets[e]);
            if (x < y) parent[y] = x;
            else if (y < x) parent[x] = y;
        }
    /* Each root is its component's lowest node, so it is labelled before the rest. */
    for (int64_t i = 0; i < n; i++) {
        int64_t root = find_root(parent, i);
        labels[i] = root == i ? count++ : labels[root];
    }
    Py_END_ALLOW_THREADS
    PyMem_Free(parent);
    RELEASE(a);
    return PyLong_FromLongLong((long long)count);
fail:
    RELEASE(a);
    return NULL;
}

/* --- segment visibility (bone heat) ----------------------------------------- */
/* Whether segment a -> b crosses a triangle, found through a uniform grid of cells
 * (Amanatides and Woo's walk) each listing the triangles whose padded bounding box
 * meets it. A hit counts at segment parameter t in (tmin, 1]; the triangles having
 * vertex `skip` (the segment's start) are left out, as is a triangle the segment
 * runs parallel to (det 0): grazing is no crossing. */

typedef struct {
    const double *points;
    const int64_t *faces, *indptr, *triangles;
    double origin[3], cell, tmin;
    int64_t dims[3];
} Grid;

/* Moller and Trumbore's ray-triangle test for origin a, direction d, t in (tmin, 1]. */
static int crosses(const Grid *g, const double *a, const double *d, int64_t f) {
    const int64_t *corner = g->faces + 3 * f;
    const double *v0 = g->points + 3 * corner[0], *v1 = g->points + 3 * corner[1];
    const double *v2 = g->points + 3 * corner[2];
    double e1[3], e2[3], p[3], s[3], q[3];
    for (int k = 0; k < 3; k++) e1[k] = v1[k] - v0[k], e2[k] = v2[k] - v0[k], s[k] = a[k] - v0[k];
    p[0] = d[1] * e2[2] - d[2] * e2[1], p[1] = d[2] * e2[0] - d[0] * e2[2];
    p[2] = d[0] * e2[1] - d[1] * e2[0];
    double det = e1[0] * p[0] + e1[1] * p[1] + e1[2] * p[2];
    if (det == 0.0) return 0;
    double inverse = 1.0 / det, u = (s[0] * p[0] + s[1] * p[1] + s[2] * p[2]) * inverse;
    if (u < 0.0 || u > 1.0) return 0;
    q[0] = s[1] * e1[2] - s[2] * e1[1], q[1] = s[2] * e1[0] - s[0] * e1[2];
    q[2] = s[0] * e1[1] - s[1] * e1[0];
    double v = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) * inverse;
    if (v < 0.0 || u + v > 1.0) return 0;
    double t = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) * inverse;
    return t > g->tmin && t <= 1.0;
}

static int cell_crossed(const Grid *g, const int64_t *c, const double *a, const double *d,
                        int64_t skip) {
    int64_t cell = (c[0] * g->dims[1] + c[1]) * g->dims[2] + c[2];
    for (int64_t k = g->indptr[cell]; k < g->indptr[cell + 1]; k++) {
        int64_t f = g->triangles[k];
        const int64_t *corner = g->faces + 3 * f;
        if (corner[0] == skip || corner[1] == skip || corner[2] == skip) continue;
        if (crosses(g, a, d, f)) return 1;
    }
    return 0;
}

static int segment_blocked(const Grid *g, const double *a, const double *b, int64_t skip) {
    double d[3], t0 = 0.0, t1 = 1.0;
    for (int k = 0; k < 3; k++) {
        d[k] = b[k] - a[k];
        double low = g->origin[k], high = low + (double)g->dims[k] * g->cell;
        if (d[k] == 0.0) {
            if (a[k] < low || a[k] > high) return 0;
            continue;
        }
        double ta = (low - a[k]) / d[k], tb = (high - a[k]) / d[k];
        if (ta > tb) { double swap = ta; ta = tb; tb = swap; }
        t0 = ta > t0 ? ta : t0, t1 = tb < t1 ? tb : t1;
    }
    if (t0 > t1) return 0;  /* the segment misses the grid, so every triangle */
    int64_t c[3], step[3];
    double next[3], delta[3];
    for (int k = 0; k < 3; k++) {
        double x = (a[k] + t0 * d[k] - g->origin[k]) / g->cell;
        c[k] = (int64_t)floor(x);
        c[k] = c[k] < 0 ? 0 : (c[k] >= g->dims[k] ? g->dims[k] - 1 : c[k]);
        step[k] = d[k] > 0.0 ? 1 : (d[k] < 0.0 ? -1 : 0);
        if (step[k] == 0) {
            next[k] = delta[k] = INFINITY;
            continue;
        }
        double wall = g->origin[k] + (double)(c[k] + (step[k] > 0)) * g->cell;
        next[k] = (wall - a[k]) / d[k];
        delta[k] = g->cell / fabs(d[k]);
    }
    for (;;) {
        if (cell_crossed(g, c, a, d, skip)) return 1;
        int k = next[0] < next[1] ? (next[0] < next[2] ? 0 : 2) : (next[1] < next[2] ? 1 : 2);
        if (next[k] > t1) return 0;
        c[k] += step[k];
        if (c[k] < 0 || c[k] >= g->dims[k]) return 0;
        next[k] += delta[k];
    }
}

/* segments_blocked(grid, starts, ends, skip, points, faces, dims, indptr, triangles,
 * out): out[s] = 1 when segment starts[s] -> ends[s] crosses a triangle, else 0.
 * grid: float64 (origin x y z, cell size, tmin); starts, ends (S, 3) float64; skip (S,)
 * int64, the vertex each segment starts at (-1: none); points (P, 3) float64; faces
 * (F, 3) int64; dims (3,) int64 cells per axis; indptr (cells + 1,) int64 and triangles
 * int64: each cell's triangles, cells in x-major order; out (S,) uint8. */
static PyObject *segments_blocked(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"grid", "starts", "ends",   "skip",      "points",
                                  "faces", "dims",  "indptr", "triangles", "out"};
    Arg a[10] = {0};
    if (get_buffers(tuple, "rrrrrrrrrw", a, names) < 0) return NULL;
    Py_ssize_t segments = items(&a[3], 8), points = items(&a[4], 24), faces = items(&a[5], 24);
    Py_ssize_t cells = items(&a[7], 8) - 1, listed = items(&a[8], 8);
    if (segments < 0 || points < 0 || faces < 0 || cells < 0 || listed < 0 ||
        expect(&a[0], 8, 5) || expect(&a[1], 24, segments) || expect(&a[2], 24, segments) ||
        expect(&a[6], 8, 3) || expect(&a[9], 1, segments))
        goto fail;
    Grid g = {a[4].view.buf, a[5].view.buf, a[7].view.buf, a[8].view.buf};
    const double *grid = a[0].view.buf;
    const int64_t *dims = a[6].view.buf;
    for (int k = 0; k < 3; k++) g.origin[k] = grid[k], g.dims[k] = dims[k];
    g.cell = grid[3], g.tmin = grid[4];
    if (!(g.cell > 0.0) || dims[0] < 1 || dims[1] < 1 || dims[2] < 1 ||
        dims[0] * dims[1] * dims[2] != cells || g.indptr[0] != 0 || g.indptr[cells] != listed) {
        PyErr_SetString(PyExc_ValueError, "the grid's cell size, dims and indptr disagree");
        goto fail;
    }
    for (Py_ssize_t k = 0; k < cells; k++)
        if (g.indptr[k + 1] < g.indptr[k]) {
            PyErr_SetString(PyExc_ValueError, "indptr must not decrease");
            goto fail;
        }
    for (Py_ssize_t k = 0; k < listed; k++)
        if (g.triangles[k] < 0 || g.triangles[k] >= faces) {
            PyErr_SetString(PyExc_IndexError, "a cell lists a triangle outside the faces");
            goto fail;
        }
    for (Py_ssize_t k = 0; k < 3 * faces; k++)
        if (g.faces[k] < 0 || g.faces[k] >= points) {
            PyErr_SetString(PyExc_IndexError, "a face has a vertex outside the points");
            goto fail;
        }
    const double *starts = a[1].view.buf, *ends = a[2].view.buf;
    const int64_t *skip = a[3].view.buf;
    uint8_t *out = a[9].view.buf;
    Py_BEGIN_ALLOW_THREADS
#pragma omp parallel for schedule(dynamic, 256) if (segments > PARALLEL_MIN)
    for (Py_ssize_t s = 0; s < segments; s++)
        out[s] = (uint8_t)segment_blocked(&g, starts + 3 * s, ends + 3 * s, skip[s]);
    Py_END_ALLOW_THREADS
    RELEASE(a);
    Py_RETURN_NONE;
fail:
    RELEASE(a);
    return NULL;
}

/* --- nearest segments --------------------------------------------------------------- */
/* nearest_segments(tolerance, points, starts, ends, distance, indptr[, segments]): each
 * point's distance to the nearest of the B segments starts -> ends ((B, 3)), into
 * distance (n,), and how many lie within (1 + tolerance) of it, into indptr[1:]
 * (indptr (n + 1,) then holds their running count); given segments (indptr[n],), those
 * segments' indices, in order, after a first call filled indptr. The closest point on a
 * segment is start + t (end - start), t = (p - start).(end - start) / |end - start|^2
 * clipped to [0, 1] (0 for a segment of no length). */

static double segment_distance(const double *p, const double *a, const double *b) {
    double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double o[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    double length2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    double t = length2 > 0.0 ? (o[0] * d[0] + o[1] * d[1] + o[2] * d[2]) / length2 : 0.0;
    t = t < 0.0 ? 0.0 : t > 1.0 ? 1.0 : t;
    double e[3] = {p[0] - (a[0] + t * d[0]), p[1] - (a[1] + t * d[1]), p[2] - (a[2] + t * d[2])};
    return sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
}

static PyObject *nearest_segments(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"points", "starts", "ends", "distance", "indptr", "segments"};
    Arg a[6] = {0};
    double tolerance;
    if (leading_double(tuple, "tolerance", &tolerance) ||
        buffers_after_first(tuple, "rrrww|w", a, names) < 0)
        return NULL;
    Py_ssize_t n = items(&a[0], 24), bones = items(&a[1], 24);
    if (n < 0 || bones < 0 || expect(&a[2], 24, bones) || expect(&a[3], 8, n) ||
        expect(&a[4], 8, n + 1))
        goto fail;
    if (bones == 0 && n > 0) {
        PyErr_SetString(PyExc_ValueError, "no segment to be near");
        goto fail;
    }
    const double *points = a[0].view.buf, *starts = a[1].view.buf, *ends = a[2].view.buf;
    double *distance = a[3].view.buf;
    int64_t *indptr = a[4].view.buf, *segments = NULL;
    if (a[5].view.obj) {
        indptr[0] = 0;
        for (Py_ssize_t i = 0; i < n; i++)
            if (indptr[i + 1] < indptr[i]) {
                PyErr_SetString(PyExc_ValueError, "indptr must not decrease: fill it first");
                goto fail;
            }
        if (expect(&a[5], 8, n ? indptr[n] : 0)) goto fail;
        segments = a[5].view.buf;
    }
    double factor = 1.0 + tolerance;
    Py_BEGIN_ALLOW_THREADS
#pragma omp parallel for schedule(static) if (n > PARALLEL_MIN)
    for (Py_ssize_t i = 0; i < n; i++) {
        const double *p = points + 3 * i;
        double best = DBL_MAX;
        for (Py_ssize_t b = 0; b < bones; b++) {
            double d = segment_distance(p, starts + 3 * b, ends + 3 * b);
            if (d < best) best = d;
        }
        distance[i] = best;
        int64_t count = 0, at = segments ? indptr[i] : 0;
        for (Py_ssize_t b = 0; b < bones; b++)
            if (segment_distance(p, starts + 3 * b, ends + 3 * b) <= best * factor) {
                if (segments) segments[at + count] = b;
                count++;
            }
        if (!segments) indptr[i + 1] = count;
    }
    Py_END_ALLOW_THREADS
    if (!segments) {
        indptr[0] = 0;
        for (Py_ssize_t i = 0; i < n; i++) indptr[i + 1] += indptr[i];
    }
    RELEASE(a);
    Py_RETURN_NONE;
fail:
    RELEASE(a);
    return NULL;
}

/* --- sparse LDL^T solves ---------------------------------------------------------- */
/* ldl_solve(indptr, indices, data, diagonal, x): x (n, m) <- L^-T D^-1 L^-1 x, with L
 * (n, n) unit lower triangular as CSC (indptr (n + 1,), indices, data; its diagonal
 * entries, if stored, are skipped) and D = diag(diagonal). The right-hand sides are
 * x's m columns: each thread sweeps L for its share of them (rows of x are contiguous,
 * so a column of L updates a few contiguous values per row it touches). */

static void ldl_sweep(const int64_t *indptr, const int64_t *indices, const double *data,
                      const double *diagonal, double *x, int64_t n, Py_ssize_t m,
                      Py_ssize_t c0, Py_ssize_t c1) {
    for (int64_t j = 0; j < n; j++) { /* L z = x: column j updates the rows below it */
        const double *xj = x + j * m;
        for (int64_t k = indptr[j]; k < indptr[j + 1]; k++) {
            int64_t i = indices[k];
            if (i == j) continue;
            double v = data[k], *xi = x + i * m;
            for (Py_ssize_t c = c0; c < c1; c++) xi[c] -= v * xj[c];
        }
    }
    for (int64_t j = 0; j < n; j++) {
        double *xj = x + j * m, inverse = 1.0 / diagonal[j];
        for (Py_ssize_t c = c0; c < c1; c++) xj[c] *= inverse;
    }
    for (int64_t j = n - 1; j >= 0; j--) { /* L^T x = z: row j of L^T is column j of L */
        double *xj = x + j * m;
        for (int64_t k = indptr[j]; k < indptr[j + 1]; k++) {
            int64_t i = indices[k];
            if (i == j) continue;
            double v = data[k];
            const double *xi = x + i * m;
            for (Py_ssize_t c = c0; c < c1; c++) xj[c] -= v * xi[c];
        }
    }
}

static PyObject *ldl_solve(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"indptr", "indices", "data", "diagonal", "x"};
    Arg a[5] = {0};
    if (get_buffers(tuple, "rrrrw", a, names) < 0) return NULL;
    Py_ssize_t columns = items(&a[0], 8) - 1, entries = items(&a[1], 8);
    if (columns < 0 || entries < 0 || expect(&a[2], 8, entries) || expect(&a[3], 8, columns))
        goto fail;
    Py_ssize_t values = items(&a[4], 8);
    if (values < 0) goto fail;
    if (columns == 0 ? values != 0 : values % columns) {
        PyErr_Format(PyExc_ValueError, "x: %zd values are not rows of %zd", values, columns);
        goto fail;
    }
    const int64_t *indptr = a[0].view.buf, *indices = a[1].view.buf;
    const double *data = a[2].view.buf, *diagonal = a[3].view.buf;
    int64_t n = columns;
    if (indptr[0] != 0 || indptr[n] != entries) {
        PyErr_SetString(PyExc_ValueError, "indptr must run from 0 to the number of entries");
        goto fail;
    }
    for (int64_t j = 0; j < n; j++) {
        if (indptr[j + 1] < indptr[j]) {
            PyErr_SetString(PyExc_ValueError, "indptr must not decrease");
            goto fail;
        }
        for (int64_t k = indptr[j]; k < indptr[j + 1]; k++)
            if (indices[k] < j || indices[k] >= n) {
                PyErr_Format(PyExc_IndexError,
                             "column %lld has row %lld: L must be lower triangular in 0..%lld",
                             (long long)j, (long long)indices[k], (long long)(n - 1));
                goto fail;
            }
        if (!(diagonal[j] != 0.0)) {
            PyErr_Format(PyExc_ValueError, "diagonal %lld is not a nonzero number", (long long)j);
            goto fail;
        }
    }
    Py_ssize_t m = n ? values / n : 0;
    double *x = a[4].view.buf;
    Py_BEGIN_ALLOW_THREADS
#pragma omp parallel if (n > PARALLEL_MIN && m > 1)
    {
        Py_ssize_t c0, c1;
        thread_share(m, &c0, &c1);
        if (c1 > c0) ldl_sweep(indptr, indices, data, diagonal, x, n, m, c0, c1);
    }
    Py_END_ALLOW_THREADS
    RELEASE(a);
    Py_RETURN_NONE;
fail:
    RELEASE(a);
    return NULL;
}

/* faces_around(indptr, incident_faces, faces, vertices, face_marks, vertex_marks,
 * out_faces, out_corners) -> (faces, corners): the faces touching the (K,) vertices and
 * those faces' corners, each once, in the order met, into out_faces and out_corners
 * (int64, at least as many as the vertices' incident faces and three times that).
 * face_marks (F,) and vertex_marks (N,) uint8 must be zero (calloc'ed: only the pages
 * of what is marked are touched); they are left marked. */
static PyObject *faces_around(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"indptr",     "incident_faces", "faces",     "vertices",
                                  "face_marks", "vertex_marks",   "out_faces", "out_corners"};
    Arg a[8] = {0};
    if (get_buffers(tuple, "rrrrwwww", a, names) < 0) return NULL;
    Py_ssize_t N = items(&a[0], 4) - 1, E = items(&a[1], 4), F = items(&a[2], 12), K;
    Py_ssize_t face_room = items(&a[6], 8), corner_room = items(&a[7], 8);
    const uint32_t *indptr = a[0].view.buf, *incident = a[1].view.buf, *faces = a[2].view.buf;
    const int64_t *vertices;
    if (N < 0 || E < 0 || F < 0 || face_room < 0 || corner_room < 0 ||
        optional_rows(&a[3], N, &vertices, &K) || expect(&a[4], 1, F) || expect(&a[5], 1, N))
        goto fail;
    if (indptr[0] != 0 || indptr[N] > E) {
        PyErr_SetString(PyExc_ValueError, "indptr does not fit the incident faces");
        goto fail;
    }
    uint8_t *face_marks = a[4].view.buf, *vertex_marks = a[5].view.buf;
    int64_t *out_faces = a[6].view.buf, *out_corners = a[7].view.buf;
    Py_ssize_t found = 0, corners = 0;
    for (Py_ssize_t k = 0; k < K; k++) {
        int64_t v = vertices[k];
        for (uint32_t n = indptr[v]; n < indptr[v + 1]; n++) {
            uint32_t f = incident[n];
            if (f >= F || face_marks[f]) continue;
            if (found >= face_room || corners + 3 > corner_room) {
                PyErr_SetString(PyExc_ValueError, "the outputs are too small");
                goto fail;
            }
            face_marks[f] = 1, out_faces[found++] = f;
            for (int c = 0; c < 3; c++) {
                uint32_t corner = faces[3 * (int64_t)f + c];
                if (corner < N && !vertex_marks[corner])
                    vertex_marks[corner] = 1, out_corners[corners++] = corner;
            }
        }
    }
    RELEASE(a);
    return Py_BuildValue("nn", found, corners);
fail:
    RELEASE(a);
    return NULL;
}

/* --- rows of an edited weight matrix, and the brush's pass over them ------------- */
/* A weight matrix as skeleton_core.model.edited_weights keeps a brush stroke's: a CSR
 * base (indptr (N+1,) and indices (nnz,), each int32 or int64, data (nnz,) float64)
 * with some rows replaced by a patch (rows (P,) int64, strictly increasing; their CSR
 * parts: indptr (P+1,) int64, indices int32, data float64). The seven buffers come in
 * that order. Each row read is found in the patch (walked in step with increasing
 * rows), else in the base. The kernels run on one thread and keep the GIL: the rows a
 * stroke touches are a few hundred thousand entries, read once, and a bad entry stops
 * them with an error that names it. */

#define ROWS_BUFFERS 7
#define ROWS_NAMES                                                                        \
    "base_indptr", "base_indices", "base_data", "patch_rows", "patch_indptr",            \
        "patch_indices", "patch_data"

typedef struct {
    const char *indptr, *indices; /* int32 or int64, as `wide_*` say */
    int wide_indptr, wide_indices;
    const double *data;
    Py_ssize_t rows, nnz;
    const int64_t *patch_rows, *patch_indptr;
    const int32_t *patch_indices;
    const double *patch_data;
    Py_ssize_t patched;
} EditedRows;

typedef struct {
    const char *indices;
    int wide;
    const double *data;
    int64_t count;
} EditedRow;

static inline int64_t index_at(const char *array, int wide, int64_t k) {
    return wide ? ((const int64_t *)array)[k] : ((const int32_t *)array)[k];
}

static int index_width(const Arg *arg, int *wide) {
    if (arg->view.itemsize != 4 && arg->view.itemsize != 8) {
        PyErr_Format(PyExc_ValueError, "%s: expected int32 or int64 items", arg->name);
        return -1;
    }
    *wide = arg->view.itemsize == 8;
    return 0;
}

/* Check the seven buffers a[0..6] (their sizes, the row pointers' ends, the patch's rows
 * and pointers in order) and describe them in *s. */
static int edited_rows(const Arg *a, EditedRows *s) {
    if (index_width(&a[0], &s->wide_indptr) || index_width(&a[1], &s->wide_indices))
        return -1;
    s->indptr = a[0].view.buf, s->indices = a[1].view.buf, s->data = a[2].view.buf;
    s->nnz = items(&a[2], 8);
    s->rows = a[0].view.len / a[0].view.itemsize - 1;
    if (s->nnz < 0 || expect(&a[1], a[1].view.itemsize, s->nnz)) return -1;
    if (s->rows < 0 || index_at(s->indptr, s->wide_indptr, 0) != 0 ||
        index_at(s->indptr, s->wide_indptr, s->rows) != s->nnz) {
        PyErr_SetString(PyExc_ValueError, "base_indptr does not span the entries");
        return -1;
    }
    s->patched = items(&a[3], 8);
    Py_ssize_t patch_nnz = items(&a[6], 8);
    if (s->patched < 0 || patch_nnz < 0 || expect(&a[4], 8, s->patched + 1) ||
        expect(&a[5], 4, patch_nnz))
        return -1;
    s->patch_rows = a[3].view.buf, s->patch_indptr = a[4].view.buf;
    s->patch_indices = a[5].view.buf, s->patch_data = a[6].view.buf;
    if (s->patch_indptr[0] != 0 || s->patch_indptr[s->patched] != patch_nnz) {
        PyErr_SetString(PyExc_ValueError, "patch_indptr does not span the patch's entries");
        return -1;
    }
    for (Py_ssize_t p = 0; p < s->patched; p++) {
        int64_t row = s->patch_rows[p];
        if (row < 0 || row >= s->rows || (p && row <= s->patch_rows[p - 1]) ||
            s->patch_indptr[p + 1] < s->patch_indptr[p]) {
            PyErr_SetString(PyExc_ValueError,
                            "patch rows must increase within the matrix, their pointers "
                            "must not decrease");
            return -1;
        }
    }
    return 0;
}

/* Row r (0 <= r < s->rows) into *row; -1 (an error set) if its base pointers are not in
 * order. *cursor (start at 0) is where the last row was looked for in the patch: rows
 * asked in increasing order walk the patch once, others are found by bisection. */
static int edited_row(const EditedRows *s, int64_t r, Py_ssize_t *cursor, EditedRow *row) {
    Py_ssize_t low = *cursor, high = s->patched;
    if (low > 0 && s->patch_rows[low - 1] >= r) low = 0;
    int step = 0;
    for (; step < 8 && low < high && s->patch_rows[low] < r; step++) low++;
    while (step == 8 && low < high) { /* still short of r: bisect the rest */
        Py_ssize_t middle = low + (high - low) / 2;
        if (s->patch_rows[middle] < r) low = middle + 1;
        else high = middle;
    }
    *cursor = low;
    if (low < s->patched && s->patch_rows[low] == r) {
        int64_t start = s->patch_indptr[low];
        row->indices = (const char *)(s->patch_indices + start), row->wide = 0;
        row->data = s->patch_data + start;
        row->count = s->patch_indptr[low + 1] - start;
        return 0;
    }
    int64_t start = index_at(s->indptr, s->wide_indptr, r);
    int64_t stop = index_at(s->indptr, s->wide_indptr, r + 1);
    if (start < 0 || stop < start || stop > s->nnz) {
        PyErr_Format(PyExc_ValueError, "base_indptr is out of order at row %lld", (long long)r);
        return -1;
    }
    row->indices = s->indices + start * (s->wide_indices ? 8 : 4), row->wide = s->wide_indices;
    row->data = s->data + start, row->count = stop - start;
    return 0;
}

/* The leading joint and the (J,) uint8 locks a[0] (J = their length): -1 on an error. */
static int brush_joint(PyObject *tuple, const Arg *locks, Py_ssize_t *joint) {
    *joint = PyLong_AsSsize_t(PyTuple_GET_ITEM(tuple, 0));
    if (*joint == -1 && PyErr_Occurred()) return -1;
    if (*joint < 0 || *joint >= locks->view.len) {
        PyErr_Format(PyExc_ValueError, "joint %zd outside 0..%zd", *joint, locks->view.len - 1);
        return -1;
    }
    return 0;
}

/* paint_sums(joint, locks, <7 rows buffers>, rows, sums, counts): for each of the K rows,
 * sums[k] = (its weight on `joint`, the sum of its weights on locked joints but
 * `joint`, on the others), each sum taken in column order, and counts[k] its entries.
 * An IndexError for a column outside the locks. */
static PyObject *paint_sums(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"locks", ROWS_NAMES, "rows", "sums", "counts"};
    Arg a[11] = {0};
    if (PyTuple_GET_SIZE(tuple) < 1 || buffers_after_first(tuple, "rrrrrrrrrww", a, names) < 0)
        return NULL;
    EditedRows s;
    Py_ssize_t joint, K;
    const int64_t *rows;
    const uint8_t *locks = a[0].view.buf;
    if (brush_joint(tuple, &a[0], &joint) || edited_rows(a + 1, &s) ||
        optional_rows(&a[8], s.rows, &rows, &K) || expect(&a[9], 8, 3 * K) ||
        expect(&a[10], 8, K))
        goto fail;
    double *sums = a[9].view.buf;
    int64_t *counts = a[10].view.buf;
    Py_ssize_t cursor = 0;
    for (Py_ssize_t k = 0; k < K; k++) {
        EditedRow row;
        if (edited_row(&s, rows[k], &cursor, &row)) goto fail;
        double weight = 0.0, locked = 0.0, others = 0.0;
        for (int64_t n = 0; n < row.count; n++) {
            int64_t column = index_at(row.indices, row.wide, n);
            if (column < 0 || column >= a[0].view.len) {
                PyErr_Format(PyExc_IndexError, "row %lld: column %lld outside 0..%zd",
                             (long long)rows[k], (long long)column, a[0].view.len - 1);
                goto fail;
            }
            if (column == joint) weight = row.data[n];
            else if (locks[column]) locked += row.data[n];
            else others += row.data[n];
        }
        sums[3 * k] = weight, sums[3 * k + 1] = locked, sums[3 * k + 2] = others;
        counts[k] = row.count;
    }
    RELEASE(a);
    Py_RETURN_NONE;
fail:
    RELEASE(a);
    return NULL;
}

/* The brush's row being written: its output so far and the entries still to insert. */
typedef struct {
    int32_t *indices;
    double *data;
    Py_ssize_t at, capacity;
    int64_t insert[2]; /* columns to insert in increasing order */
    double values[2];
    int inserts, next;
} BrushRow;

/* What the brush does to each row k (see paint_rows). */
typedef struct {
    Py_ssize_t joint, joints;
    const uint8_t *locks;
    const double *painted, *scale, *heir_values;
    const int64_t *heirs;
} Brush;

static int brush_emit(BrushRow *b, int64_t column, double value) {
    if (b->at >= b->capacity) {
        PyErr_SetString(PyExc_ValueError, "the output buffers are too small");
        return -1;
    }
    b->indices[b->at] = (int32_t)column, b->data[b->at] = value, b->at++;
    return 0;
}

/* Emit the inserts whose columns come before `column`. */
static int brush_inserts_before(BrushRow *b, int64_t column) {
    while (b->next < b->inserts && b->insert[b->next] < column) {
        if (brush_emit(b, b->insert[b->next], b->values[b->next])) return -1;
        b->next++;
    }
    return 0;
}

/* The entries row k inserts, in column order: the joint where the row has none and
 * painted[k] > 0, the heir where there is one. */
static void brush_inserts(const Brush *brush, Py_ssize_t k, const EditedRow *row, BrushRow *b) {
    int has_joint = 0;
    for (int64_t n = 0; n < row->count; n++)
        has_joint |= index_at(row->indices, row->wide, n) == brush->joint;
    b->inserts = b->next = 0;
    if (!has_joint && brush->painted[k] > 0)
        b->insert[0] = brush->joint, b->values[0] = brush->painted[k], b->inserts = 1;
    if (brush->heirs[k] < 0) return;
    b->insert[b->inserts] = brush->heirs[k], b->values[b->inserts++] = brush->heir_values[k];
    if (b->inserts == 2 && b->insert[1] < b->insert[0]) {
        int64_t column = b->insert[0];
        double value = b->values[0];
        b->insert[0] = b->insert[1], b->values[0] = b->values[1];
        b->insert[1] = column, b->values[1] = value;
    }
}

/* Row k (row r, read as *row) rewritten into b: 1 if it differs from the old, 0 if not
 * (its output taken back), -1 with an error set; *largest raised to its changes. */
static int brush_row(const Brush *brush, Py_ssize_t k, int64_t r, const EditedRow *row,
                     BrushRow *b, double *largest) {
    int64_t heir = brush->heirs[k];
    if (heir >= brush->joints || heir == brush->joint) {
        PyErr_Format(PyExc_ValueError, "heir %lld outside the other joints", (long long)heir);
        return -1;
    }
    Py_ssize_t start = b->at;
    brush_inserts(brush, k, row, b);
    int differs = b->inserts > 0;
    for (int i = 0; i < b->inserts; i++) *largest = fmax(*largest, fabs(b->values[i]));
    for (int64_t n = 0; n < row->count; n++) {
        int64_t column = index_at(row->indices, row->wide, n);
        if (column < 0 || column >= brush->joints || column == heir) {
            PyErr_Format(PyExc_IndexError, "row %lld: column %lld outside 0..%zd or its heir's",
                         (long long)r, (long long)column, brush->joints - 1);
            return -1;
        }
        double old = row->data[n];
        double value = column == brush->joint ? brush->painted[k]
                       : brush->locks[column] ? old
                                              : old * brush->scale[k];
        *largest = fmax(*largest, fabs(value - old));
        differs |= value != old;
        if (brush_inserts_before(b, column)) return -1;
        if (value != 0.0 && brush_emit(b, column, value)) return -1;
    }
    if (brush_inserts_before(b, INT64_MAX)) return -1;
    if (!differs) b->at = start;
    return differs;
}

/* paint_rows(joint, locks, <7 rows buffers>, rows, painted, scale, heirs, heir_values,
 * counts, changed, indices, data) -> (entries, largest): the brush's new rows. Row k's
 * entry on `joint` becomes painted[k], those on locked joints stay, the others are
 * multiplied by scale[k]; zeros are dropped; an entry (joint, painted[k]) is inserted
 * if the row had none and painted[k] > 0, and (heirs[k], heir_values[k]) if heirs[k]
 * >= 0 (a joint the row has no entry on). The rows that then differ from the old are
 * written one after the other into indices (int32) and data, counts[k] their entries
 * (0 for the others) and changed[k] 1; `largest` is the largest |new - old| over the
 * entries (an inserted one's old being 0). ValueError if the outputs are too small. */
static PyObject *paint_rows(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"locks",   ROWS_NAMES, "rows",    "painted", "scale",
                                  "heirs",   "heir_values", "counts", "changed",
                                  "indices", "data"};
    Arg a[17] = {0};
    if (PyTuple_GET_SIZE(tuple) < 1 ||
        buffers_after_first(tuple, "rrrrrrrrrrrrrwwww", a, names) < 0)
        return NULL;
    EditedRows s;
    Brush brush = {.joints = a[0].view.len, .locks = a[0].view.buf};
    Py_ssize_t K, capacity;
    const int64_t *rows;
    if (brush_joint(tuple, &a[0], &brush.joint) || edited_rows(a + 1, &s) ||
        optional_rows(&a[8], s.rows, &rows, &K) || expect(&a[9], 8, K) ||
        expect(&a[10], 8, K) || expect(&a[11], 8, K) || expect(&a[12], 8, K) ||
        expect(&a[13], 8, K) || expect(&a[14], 1, K) || (capacity = items(&a[16], 8)) < 0 ||
        expect(&a[15], 4, capacity))
        goto fail;
    brush.painted = a[9].view.buf, brush.scale = a[10].view.buf;
    brush.heirs = a[11].view.buf, brush.heir_values = a[12].view.buf;
    int64_t *counts = a[13].view.buf;
    uint8_t *changed = a[14].view.buf;
    BrushRow b = {.indices = a[15].view.buf, .data = a[16].view.buf, .capacity = capacity};
    double largest = 0.0;
    Py_ssize_t cursor = 0;
    for (Py_ssize_t k = 0; k < K; k++) {
        EditedRow row;
        Py_ssize_t start = b.at;
        int differs;
        if (edited_row(&s, rows[k], &cursor, &row) ||
            (differs = brush_row(&brush, k, rows[k], &row, &b, &largest)) < 0)
            goto fail;
        counts[k] = b.at - start, changed[k] = (uint8_t)differs;
    }
    RELEASE(a);
    return Py_BuildValue("nd", b.at, largest);
fail:
    RELEASE(a);
    return NULL;
}

/* edited_copy(<7 rows buffers>, rows, indptr[, indices, data]): the K rows' entries.
 * Without the last two, indptr (K+1,) int64 gets their running counts (indptr[0] = 0);
 * with them, indices (int32) and data the entries, row after row, as indptr says. */
static PyObject *edited_copy(PyObject *self, PyObject *tuple) {
    static const char *names[] = {ROWS_NAMES, "rows", "indptr", "indices", "data"};
    Arg a[11] = {0};
    if (get_buffers(tuple, "rrrrrrrrw|ww", a, names) < 0) return NULL;
    EditedRows s;
    Py_ssize_t K;
    const int64_t *rows;
    if (edited_rows(a, &s) || optional_rows(&a[7], s.rows, &rows, &K) ||
        expect(&a[8], 8, K + 1))
        goto fail;
    int64_t *indptr = a[8].view.buf;
    int fill = a[9].view.obj != NULL;
    if (fill && (!a[10].view.obj || expect(&a[9], 4, indptr[K]) || expect(&a[10], 8, indptr[K])))
        goto fail;
    int32_t *indices = a[9].view.buf;
    double *data = a[10].view.buf;
    if (!fill) indptr[0] = 0;
    Py_ssize_t cursor = 0;
    for (Py_ssize_t k = 0; k < K; k++) {
        EditedRow row;
        if (edited_row(&s, rows[k], &cursor, &row)) goto fail;
        if (!fill) {
            indptr[k + 1] = indptr[k] + row.count;
            continue;
        }
        if (indptr[k + 1] - indptr[k] != row.count) {
            PyErr_SetString(PyExc_ValueError, "indptr does not count these rows");
            goto fail;
        }
        for (int64_t n = 0; n < row.count; n++) {
            indices[indptr[k] + n] = (int32_t)index_at(row.indices, row.wide, n);
            data[indptr[k] + n] = row.data[n];
        }
    }
    RELEASE(a);
    Py_RETURN_NONE;
fail:
    RELEASE(a);
    return NULL;
}

/* edited_differ(<7 rows buffers of a>, <7 of b>, rows, out): out[k] (uint8) 1 where row
 * rows[k] of the two matrices (of as many rows) differs: in its number of entries, a
 * column or a value. */
static PyObject *edited_differ(PyObject *self, PyObject *tuple) {
    static const char *names[] = {ROWS_NAMES, ROWS_NAMES, "rows", "out"};
    Arg a[16] = {0};
    if (get_buffers(tuple, "rrrrrrrrrrrrrrrw", a, names) < 0) return NULL;
    EditedRows first, second;
    Py_ssize_t K;
    const int64_t *rows;
    if (edited_rows(a, &first) || edited_rows(a + 7, &second)) goto fail;
    if (first.rows != second.rows) {
        PyErr_SetString(PyExc_ValueError, "the two matrices have different numbers of rows");
        goto fail;
    }
    if (optional_rows(&a[14], first.rows, &rows, &K) || expect(&a[15], 1, K)) goto fail;
    uint8_t *out = a[15].view.buf;
    Py_ssize_t first_cursor = 0, second_cursor = 0;
    for (Py_ssize_t k = 0; k < K; k++) {
        EditedRow x, y;
        if (edited_row(&first, rows[k], &first_cursor, &x) ||
            edited_row(&second, rows[k], &second_cursor, &y))
            goto fail;
        int differs = x.count != y.count;
        for (int64_t n = 0; n < x.count && !differs; n++)
            differs = index_at(x.indices, x.wide, n) != index_at(y.indices, y.wide, n) ||
                      x.data[n] != y.data[n];
        out[k] = (uint8_t)differs;
    }
    RELEASE(a);
    Py_RETURN_NONE;
fail:
    RELEASE(a);
    return NULL;
}

/* --- largest weights per row --------------------------------------------------------- */
/* largest_weights(drop_below, k, columns, indptr[, indices, data]): for each row i of the
 * (n, m) values given column by column (columns (m, n), C-contiguous: value (i, c) at
 * columns[c * n + i], as a Fortran-ordered solution lies), its k largest positive
 * values (NaN counts as 0; among equal values the lower column), less those below
 * drop_below times their sum, normalised to sum 1, in increasing column order. Without
 * indices and data it fills indptr (n + 1,) with the running count of each row's kept
 * values; with them, it writes those columns and values. */

static int64_t keep_largest(const double *columns, int64_t n, Py_ssize_t m, int64_t i,
                            Py_ssize_t k, double drop_below, int64_t *kept, double *value) {
    int64_t count = 0; /* kept[0..count) in decreasing value, ties by increasing column */
    for (Py_ssize_t c = 0; c < m; c++) {
        double v = columns[c * n + i];
        if (!(v > 0.0)) continue;
        if (count == k && !(v > value[count - 1])) continue;
        int64_t at = count < k ? count++ : count - 1;
        while (at > 0 && v > value[at - 1]) {
            value[at] = value[at - 1], kept[at] = kept[at - 1];
            at--;
        }
        value[at] = v, kept[at] = c;
    }
    double sum = 0.0;
    for (int64_t j = 0; j < count; j++) sum += value[j];
    int64_t left = 0;
    for (int64_t j = 0; j < count; j++)
        if (!(value[j] < drop_below * sum)) value[left] = value[j], kept[left++] = kept[j];
    sum = 0.0;
    for (int64_t j = 0; j < left; j++) sum += value[j];
    for (int64_t j = 0; j < left; j++) value[j] /= sum;
    for (int64_t j = 1; j < left; j++) { /* by column */
        int64_t c = kept[j], at = j;
        double v = value[j];
        while (at > 0 && kept[at - 1] > c) {
            kept[at] = kept[at - 1], value[at] = value[at - 1];
            at--;
        }
        kept[at] = c, value[at] = v;
    }
    return left;
}

static PyObject *largest_weights(PyObject *self, PyObject *tuple) {
    static const char *names[] = {"columns", "indptr", "indices", "data"};
    Arg a[4] = {0};
    double drop_below;
    Py_ssize_t k;
    if (PyTuple_GET_SIZE(tuple) < 2) {
        PyErr_SetString(PyExc_TypeError, "expected drop_below and k first");
        return NULL;
    }
    if (leading_double(tuple, "drop_below", &drop_below)) return NULL;
    k = PyLong_AsSsize_t(PyTuple_GET_ITEM(tuple, 1));
    if (k == -1 && PyErr_Occurred()) return NULL;
    if (k < 1) {
        PyErr_SetString(PyExc_ValueError, "k must be at least 1");
        return NULL;
    }
    PyObject *buffers = PyTuple_GetSlice(tuple, 2, PyTuple_GET_SIZE(tuple));
    int got = buffers ? get_buffers(buffers, "rw|ww", a, names) : -1;
    Py_XDECREF(buffers);
    if (got < 0) return NULL;
    Py_ssize_t rows = items(&a[1], 8) - 1, values = items(&a[0], 8);
    if (rows < 0 || values < 0) goto fail;
    if (rows == 0 ? values != 0 : values % rows) {
        PyErr_Format(PyExc_ValueError, "columns: %zd values are not columns of %zd", values,
                     rows);
        goto fail;
    }
    int64_t n = rows;
    Py_ssize_t m = n ? values / n : 0;
    if (k > m) k = m;
    int64_t *indptr = a[1].view.buf, *indices = NULL;
    double *data = NULL;
    if (a[2].view.obj) {
        if (!a[3].view.obj) {
            PyErr_SetString(PyExc_TypeError, "indices and data go together");
            goto fail;
        }
        indptr[0] = 0;
        for (int64_t i = 0; i < n; i++)
            if (indptr[i + 1] < indptr[i] || indptr[i + 1] - indptr[i] > k) {
                PyErr_SetString(PyExc_ValueError, "indptr is not a count of kept values");
                goto fail;
            }
        if (expect(&a[2], 8, indptr[n]) || expect(&a[3], 8, indptr[n])) goto fail;
        indices = a[2].view.buf, data = a[3].view.buf;
    }
    const double *columns = a[0].view.buf;
    int failed = 0;
    Py_BEGIN_ALLOW_THREADS
#pragma omp parallel if (n > PARALLEL_MIN)
    {
        int64_t *kept = malloc((k ? k : 1) * sizeof *kept);
        double *value = malloc((k ? k : 1) * sizeof *value);
        if (!kept || !value) {
#pragma omp atomic write
            failed = 1;
        } else {
#pragma omp for schedule(static)
            for (int64_t i = 0; i < n; i++) {
                int64_t count = keep_largest(columns, n, m, i, k, drop_below, kept, value);
                if (indices) {
                    memcpy(indices + indptr[i], kept, count * sizeof *kept);
                    memcpy(data + indptr[i], value, count * sizeof *value);
                } else {
                    indptr[i + 1] = count;
                }
            }
        }
        free(kept);
        free(value);
    }
    Py_END_ALLOW_THREADS
    if (failed) {
        PyErr_NoMemory();
        goto fail;
    }
    if (!indices) {
        indptr[0] = 0;
        for (int64_t i = 0; i < n; i++) indptr[i + 1] += indptr[i];
    }
    RELEASE(a);
    Py_RETURN_NONE;
fail:
    RELEASE(a);
    return NULL;
}

static PyMethodDef methods[] = {
    {"forward_kinematics", forward_kinematics, METH_VARARGS,
        "forward_kinematics(translations, rotations, scales, parents, order, world[, "
        "euler]): world (J, 4, 4) float64 W_j = W_parent L_j, parents before "
        "children."},
    {"skin_csr", skin_csr, METH_VARARGS,
        "skin_csr(rest, indptr, table_offsets, weights, table, out[, rows]): linear "
        "blend skinning over CSR rows of influences into out (N, 3) float32."},
    {"skin_fixed4", skin_fixed4, METH_VARARGS,
        "skin_fixed4(rest, table_offsets, weights, table, out[, rows]): linear blend "
        "skinning, exactly 4 influences a vertex, into out (N, 3) float32."},
    {"joint_dual_quaternions", joint_dual_quaternions, METH_VARARGS,
        "joint_dual_quaternions(tolerance, matrices, out) -> bool: each (J, 4, 4) "
        "matrix's unit dual quaternion into out (J, 8); whether all are rigid."},
    {"skin_dq_csr", skin_dq_csr, METH_VARARGS,
        "skin_dq_csr(rest, indptr, pair_index, table_offsets, weights, pairs, "
        "dual_quaternions, stretch, out[, rows]): dual quaternion skinning over CSR "
        "rows."},
    {"skin_dq_fixed4", skin_dq_fixed4, METH_VARARGS,
        "skin_dq_fixed4(rest, pair_index, table_offsets, weights, pairs, "
        "dual_quaternions, stretch, out[, rows]): dual quaternion skinning, 4 "
        "influences a vertex."},
    {"skin_cor_csr", skin_cor_csr, METH_VARARGS,
        "skin_cor_csr(rest, centres, indptr, pair_index, table_offsets, weights, "
        "pairs, table, dual_quaternions, out[, rows]): centres-of-rotation skinning "
        "over CSR rows."},
    {"skin_cor_fixed4", skin_cor_fixed4, METH_VARARGS,
        "skin_cor_fixed4(rest, centres, pair_index, table_offsets, weights, pairs, "
        "table, dual_quaternions, out[, rows]): centres-of-rotation skinning, 4 "
        "influences a vertex."},
    {"cor_accumulate", cor_accumulate, METH_VARARGS,
        "cor_accumulate(sigma, vertex_ab, vertices, triangle_cd, triangles, moments, "
        "sums): one joint pair's terms of the centres' sums, added to sums (N, 4) "
        "float64."},
    {"face_area_normals", face_area_normals, METH_VARARGS,
        "face_area_normals(points, faces, out[, rows]): (b - a) x (c - a) of each "
        "face into out (F, 3) float32."},
    {"sum_and_normalize", sum_and_normalize, METH_VARARGS,
        "sum_and_normalize(face_normals, indptr, incident_faces, out[, rows]): each "
        "vertex's normalised sum of its faces' normals into out (N, 3) float32."},
    {"floats_within", floats_within, METH_VARARGS,
        "floats_within(bound, values[, out]) -> bool: whether every |value| <= bound,"
        " copying the values into out when given."},
    {"integer_range", integer_range, METH_VARARGS,
        "integer_range(values[, out]) -> (min, max): of integer values, copied into "
        "out (int64) when given."},
    {"bind_fixed4", bind_fixed4, METH_VARARGS,
        "bind_fixed4(num_joints, joints, weights[, table_offsets, weights_out, "
        "row_sums]) -> (problem, at, nnz, max_influences): influences checked and "
        "laid out 4 a row."},
    {"bind_counts", bind_counts, METH_VARARGS,
        "bind_counts(num_joints, joints, weights, indptr) -> (problem, nnz, "
        "max_influences): bind_fixed4's checks, any number of columns, and the CSR "
        "row pointers."},
    {"bind_compact", bind_compact, METH_VARARGS,
        "bind_compact(num_joints, fixed, joints, weights, indptr, table_offsets, "
        "weights_out, row_sums): sound influences laid out without their zero "
        "weights."},
    {"parse_obj", parse_obj, METH_VARARGS,
        "parse_obj(text, vertices, triangles) -> (V, T, ok): the plain .obj grammar's"
        " vertices and triangles into the given buffers."},
    {"parse_table", parse_table, METH_VARARGS,
        "parse_table(text, columns, rows) -> (R, ok): non-blank lines of exactly "
        "`columns` non-negative numbers into rows (float64)."},
    {"sample_tracks", sample_tracks, METH_VARARGS,
        "sample_tracks(tolerance, tracks, keys, values, rest_translations, "
        "rest_rotations, rest_scales, times, translations, rotations, scales) -> "
        "bool: keyframe tracks sampled at times; whether all is finite and unit."},
    {"graph_components", graph_components, METH_VARARGS,
        "graph_components(indptr, targets, labels) -> count: the connected components"
        " of an undirected CSR graph, labels (n,) int64."},
    {"nearest_segments", nearest_segments, METH_VARARGS,
        "nearest_segments(tolerance, points, starts, ends, distance, indptr[, "
        "segments]): each point's distance to its nearest segment and (running count "
        "in indptr, then their indices) the segments within (1 + tolerance) of it."},
    {"ldl_solve", ldl_solve, METH_VARARGS,
        "ldl_solve(indptr, indices, data, diagonal, x): x (n, m) <- L^-T D^-1 L^-1 x, "
        "L unit lower triangular CSC, D = diag(diagonal), in place."},
    {"segments_blocked", segments_blocked, METH_VARARGS,
        "segments_blocked(grid, starts, ends, skip, points, faces, dims, indptr, "
        "triangles, out): whether each segment crosses a triangle, through a uniform "
        "grid, into out (S,) uint8."},
    {"faces_around", faces_around, METH_VARARGS,
        "faces_around(indptr, incident_faces, faces, vertices, face_marks, "
        "vertex_marks, out_faces, out_corners) -> (faces, corners): the faces around "
        "the vertices and their corners, each once."},
    {"paint_sums", paint_sums, METH_VARARGS,
        "paint_sums(joint, locks, <7 rows buffers>, rows, sums, counts): each row's "
        "weight on the joint, on locked joints and on the others; its entries."},
    {"paint_rows", paint_rows, METH_VARARGS,
        "paint_rows(joint, locks, <7 rows buffers>, rows, painted, scale, heirs, "
        "heir_values, counts, changed, indices, data) -> (entries, largest): the "
        "brush's new rows, those that differ."},
    {"edited_copy", edited_copy, METH_VARARGS,
        "edited_copy(<7 rows buffers>, rows, indptr[, indices, data]): the rows' "
        "running counts, then their entries."},
    {"edited_differ", edited_differ, METH_VARARGS,
        "edited_differ(<7 rows buffers>, <7 rows buffers>, rows, out): 1 where the "
        "rows of two matrices differ."},
    {"largest_weights", largest_weights, METH_VARARGS,
        "largest_weights(drop_below, k, columns, indptr[, indices, data]): each row's "
        "k largest positive values, less those below drop_below of their sum, "
        "normalised (running count in indptr, then their columns and values)."},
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
