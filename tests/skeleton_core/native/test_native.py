"""The compiled kernels' own guards: they must refuse, never corrupt memory.

Their arithmetic is tested through Skeleton, Rig.skin, VertexNormals and the
readers against plain references; here, what a wrong call gets.
"""

from __future__ import annotations

import importlib.util
import shlex
import subprocess
import sysconfig
import threading
from pathlib import Path

import numpy as np
import pytest

from skeleton_core import VertexNormals, native
from skeleton_core.native import _ckernels

RNG = np.random.default_rng(7)
N, J = 50, 3


def ell4_arguments():
    rest = RNG.normal(size=(N, 3)).astype(np.float32)
    offsets = (16 * RNG.integers(0, J, size=(N, 4))).astype(np.uint32)
    weights = RNG.uniform(size=(N, 4)).astype(np.float32)
    table = RNG.normal(size=(J, 4, 4))  # M_j transposed
    return rest, offsets, weights, table


def reference_ell4(rest, offsets, weights, table):
    matrices = np.swapaxes(table, 1, 2)
    homogeneous = np.c_[rest.astype(np.float64), np.ones(N)]
    out = np.zeros((N, 4))
    for slot in range(4):
        m = matrices[offsets[:, slot] // 16]
        out += weights[:, slot, None] * np.einsum("nij,nj->ni", m, homogeneous)
    return out[:, :3]


def test_the_listed_rows_are_skinned_and_the_others_left_alone():
    rest, offsets, weights, table = ell4_arguments()
    out = np.full((N, 3), 7.0, dtype=np.float32)
    rows = np.array([3, 0, 41])
    native.skin_fixed4(rest, offsets, weights, table, out, rows)
    expected = reference_ell4(rest, offsets, weights, table)
    np.testing.assert_allclose(out[rows], expected[rows], rtol=1e-5, atol=1e-5)
    others = np.setdiff1d(np.arange(N), rows)
    assert np.all(out[others] == 7.0)


@pytest.mark.parametrize("bad_row", [-1, N])
def test_a_row_outside_the_mesh_raises_and_writes_nothing(bad_row):
    rest, offsets, weights, table = ell4_arguments()
    out = np.zeros((N, 3), dtype=np.float32)
    with pytest.raises(IndexError, match="row"):
        native.skin_fixed4(rest, offsets, weights, table, out, np.array([0, bad_row]))
    assert not out.any()


@pytest.mark.parametrize(
    "out",
    [
        np.zeros((N - 1, 3), dtype=np.float32),  # too few rows: a size error in C
        np.zeros((N, 3), dtype=np.float64),  # wrong dtype: caught before C
        np.zeros((3, N), dtype=np.float32).T,  # not C-contiguous
    ],
    ids=["short", "float64", "transposed"],
)
def test_a_wrong_output_buffer_is_refused(out):
    rest, offsets, weights, table = ell4_arguments()
    with pytest.raises(ValueError):
        native.skin_fixed4(rest, offsets, weights, table, out)


def test_a_read_only_output_is_refused():
    rest, offsets, weights, table = ell4_arguments()
    out = np.zeros((N, 3), dtype=np.float32)
    out.flags.writeable = False
    with pytest.raises(ValueError, match="writable"):
        native.skin_fixed4(rest, offsets, weights, table, out)


def test_csr_row_pointers_must_span_the_influences():
    rest = np.zeros((2, 3), dtype=np.float32)
    out = np.zeros((2, 3), dtype=np.float32)
    offsets = np.zeros(3, dtype=np.uint32)
    weights = np.ones(3, dtype=np.float32)
    with pytest.raises(ValueError, match="indptr"):
        native.skin_csr(rest, np.array([0, 1, 5]), offsets, weights, np.zeros(16), out)


def test_forward_kinematics_refuses_a_parent_out_of_range():
    world = np.empty((2, 4, 4))
    with pytest.raises(ValueError, match="range"):
        native.forward_kinematics(
            np.zeros((2, 3)),
            np.tile([0.0, 0.0, 0.0, 1.0], (2, 1)),
            np.ones((2, 3)),
            np.array([-1, 5]),
            np.array([0, 1]),
            world,
            euler=np.zeros((2, 3)),
        )


def test_normals_refuse_faces_beyond_the_vertices():
    with pytest.raises(ValueError, match="3 vertices"):
        VertexNormals(np.array([[0, 1, 3]]), num_vertices=3)


def test_normal_rows_outside_the_mesh_raise():
    normals = VertexNormals(np.array([[0, 1, 2]]), num_vertices=3)
    points = np.eye(3, dtype=np.float32)
    out = normals.compute(points)
    face_normals = np.empty((1, 3), dtype=np.float32)
    with pytest.raises(IndexError):
        normals.update(points, out, face_normals, np.array([1]), np.array([0]))
    with pytest.raises(IndexError):
        normals.update(points, out, face_normals, np.array([0]), np.array([3]))


def test_the_parsers_return_arrays_of_their_own():
    text = b"v 1 2 3\nv 0 0 0\nv 1 1 1\nf 1 2 3\n"
    vertices, triangles, ok = native.parse_obj(np.frombuffer(text, np.uint8))
    assert ok and vertices.base is None and triangles.base is None
    np.testing.assert_array_equal(vertices[0], [1.0, 2.0, 3.0])
    rows, ok = native.parse_table(np.frombuffer(b"0.5 0.25\n", np.uint8), 2)
    assert ok and rows.base is None and rows.tolist() == [[0.5, 0.25]]


def test_the_kernels_release_the_gil():
    """A pose skinned in a worker thread must not freeze the GUI thread's Python code:
    this thread sees the kernel's output half written (one thread writes the vertices in
    order), which it never could while the kernel held the GIL. No clock is read: the
    proof is what is seen, not how long anything took."""
    vertices, influences = 4000, 2000  # fewer than PARALLEL_MIN vertices: one thread
    rest = RNG.normal(size=(vertices, 3)).astype(np.float32)
    indptr = np.arange(0, vertices * influences + 1, influences)
    offsets = np.zeros(vertices * influences, dtype=np.uint32)
    weights = np.full(vertices * influences, 1 / influences, dtype=np.float32)
    table = np.eye(4)
    out = np.empty_like(rest)
    halfway = False
    for _ in range(50):  # a loaded machine may not run this thread during one call
        out.fill(np.nan)
        thread = threading.Thread(
            target=native.skin_csr, args=(rest, indptr, offsets, weights, table, out)
        )
        thread.start()
        while thread.is_alive() and not halfway:
            written = np.isfinite(out[:, 0])
            halfway = bool(written[0] and not written[-1])
        thread.join()
        np.testing.assert_allclose(out, rest, rtol=1e-4, atol=1e-5)
        if halfway:
            break
    assert halfway, "the kernel's output was never seen half written: it holds the GIL"


def test_threads_reports_the_openmp_pool():
    assert native.threads() >= 1


def test_the_baseline_build_agrees_with_the_one_in_use(tmp_path):
    """CPUs without AVX2 run the kernels' baseline clone: build it alone and compare."""
    source = Path(native.__file__).with_name("_ckernels.c")
    library = tmp_path / Path(_ckernels.__file__).name
    compiler = shlex.split(sysconfig.get_config_var("CC") or "cc")
    subprocess.run(
        [
            *compiler,
            "-shared",
            "-fPIC",
            "-O3",
            "-std=c11",
            "-fopenmp",
            "-DBASELINE_ONLY",
            f"-I{sysconfig.get_paths()['include']}",
            str(source),
            "-o",
            str(library),
        ],
        check=True,
        capture_output=True,
    )
    spec = importlib.util.spec_from_file_location("skeleton_core.native._ckernels", library)
    baseline = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(baseline)

    rest, offsets, weights, table = ell4_arguments()
    ours, theirs = np.empty((N, 3), np.float32), np.empty((N, 3), np.float32)
    _ckernels.skin_fixed4(rest, offsets, weights, table, ours)
    baseline.skin_fixed4(rest, offsets, weights, table, theirs)
    np.testing.assert_allclose(theirs, ours, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(ours, reference_ell4(rest, offsets, weights, table), rtol=1e-5)

    indptr = np.arange(0, 4 * N + 1, 4)
    flat = (offsets.ravel(), weights.ravel())
    _ckernels.skin_csr(rest, indptr, *flat, table, ours)
    baseline.skin_csr(rest, indptr, *flat, table, theirs)
    np.testing.assert_allclose(theirs, ours, rtol=1e-6, atol=1e-6)

    # The loading kernels' vectorised loops: exactly the same results.
    positions = RNG.normal(size=(BIG, 3)).astype(np.float32)
    positions[BIG // 3, 1] = np.nan
    ours, theirs = np.empty((BIG, 3)), np.empty((BIG, 3))
    assert _ckernels.floats_within(FLOAT64_MAX, positions, ours) is False
    assert baseline.floats_within(FLOAT64_MAX, positions, theirs) is False
    np.testing.assert_array_equal(theirs, ours)
    indices = RNG.integers(0, 2**32, size=BIG).astype(np.uint32)
    ours, theirs = np.empty(BIG, dtype=np.int64), np.empty(BIG, dtype=np.int64)
    assert _ckernels.integer_range(indices, ours) == baseline.integer_range(indices, theirs)
    np.testing.assert_array_equal(theirs, ours)
    joints, weights = random_influences(BIG, 4, np.uint8, np.float32)
    ours, theirs = bind_outputs(BIG), bind_outputs(BIG)
    expected, layout = reference_bind(40, joints, weights)
    assert _ckernels.bind_fixed4(40, joints, weights, *ours) == expected
    assert baseline.bind_fixed4(40, joints, weights, *theirs) == expected
    for mine, other, plain in zip(ours, theirs, layout, strict=True):
        np.testing.assert_array_equal(mine, plain)
        np.testing.assert_array_equal(other, plain)


def test_a_wrong_number_of_arguments_is_a_type_error():
    rest, offsets, weights, table = ell4_arguments()
    out = np.zeros((N, 3), dtype=np.float32)
    rows = np.arange(3)
    with pytest.raises(TypeError, match="expected 5 to 6 arguments, got 7"):
        _ckernels.skin_fixed4(rest, offsets, weights, table, out, rows, rows)
    with pytest.raises(TypeError, match="got 4"):
        _ckernels.skin_fixed4(rest, offsets, weights, table)


# --- the loading kernels, against plain numpy ----------------------------------
# They read views of a file's bytes as they are: contiguous, interleaved with other
# data (rows further apart than their items) or misaligned. BIG rows of 3 or more are
# enough items for the kernels to split them between threads (LOAD_PARALLEL_MIN, 2^17).

BIG = 50_000
FLOAT64_MAX = np.finfo(np.float64).max
FLOAT32_MAX = np.finfo(np.float32).max


def layouts(array: np.ndarray) -> dict[str, np.ndarray]:
    """``array`` ((N,) or (N, K)) as a reader may meet it, each a copy of the same values:
    the kernels read each in place (the wrapper passes them on as they are)."""
    rows = array.reshape(len(array), -1)
    wide = np.zeros((len(rows), rows.shape[1] + 3), dtype=array.dtype)
    wide[:, 2 : 2 + rows.shape[1]] = rows
    data = b"\0" + array.tobytes()
    found = {
        "contiguous": array,
        "interleaved": wide[:, 2 : 2 + rows.shape[1]].reshape(array.shape),
        "misaligned": np.frombuffer(data, array.dtype, array.size, offset=1).reshape(array.shape),
        "reversed": np.ascontiguousarray(rows[::-1])[::-1].reshape(array.shape),
    }
    assert not found["interleaved"].flags.c_contiguous
    assert not found["reversed"].flags.c_contiguous
    assert array.itemsize == 1 or not found["misaligned"].flags.aligned
    for name, view in found.items():
        assert np.array_equal(view, array, equal_nan=array.dtype.kind == "f"), name
        if view.dtype in native.FLOAT_TYPES + native.INTEGER_TYPES:
            assert native._rows(view, (view.dtype,)) is view, name
    return found


@pytest.mark.parametrize("count", [7, BIG])
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("out_dtype", [None, np.float32, np.float64])
def test_floats_within_copies_and_bounds_like_numpy(count, dtype, out_dtype):
    values = (RNG.normal(size=(count, 3)) * 10).astype(dtype)
    for name, view in layouts(values).items():
        assert view.dtype == dtype and np.array_equal(view, values), name
        out = None if out_dtype is None else np.full(values.shape, -7, dtype=out_dtype)
        bound = float(np.abs(values).max())
        assert native.floats_within(view, bound, out) is True, name
        if out is not None:
            np.testing.assert_array_equal(out, values.astype(out_dtype), err_msg=name)
        assert native.floats_within(view, np.nextafter(bound, 0)) is False, name
    for where in (0, count // 2, -1):  # each thread's share
        for bad in (np.nan, np.inf, -np.inf):
            spoilt = values.copy()
            spoilt[where, 1] = bad
            for name, view in layouts(spoilt).items():
                assert native.floats_within(view, FLOAT64_MAX) is False, (name, where, bad)


def test_floats_within_narrowing_checks_before_rounding():
    # Just above float32's largest: it would round to it, but lies beyond the bound.
    above = np.nextafter(np.float64(FLOAT32_MAX), np.inf)
    out = np.empty(2, dtype=np.float32)
    assert native.floats_within(np.array([1.0, FLOAT32_MAX]), FLOAT32_MAX, out)
    np.testing.assert_array_equal(out, [1.0, FLOAT32_MAX])
    assert not native.floats_within(np.array([1.0, above]), FLOAT32_MAX, out)
    assert not native.floats_within(np.array([-above]), FLOAT32_MAX)


def test_floats_within_takes_any_shape_of_rows_and_refuses_wrong_outputs():
    assert native.floats_within(np.zeros((0, 3)), 0.0) is True
    assert native.floats_within(np.array([1, 2, 3]), 3.0) is True  # integers become floats
    assert native.floats_within(np.arange(12.0).reshape(3, 4).T, 11.0) is True  # copied
    with pytest.raises(ValueError, match="expected 6 items"):
        native.floats_within(np.zeros((2, 3)), 1.0, np.empty(5))
    with pytest.raises(ValueError, match="float32 or float64"):
        native.floats_within(np.zeros((2, 3)), 1.0, np.empty((2, 3), dtype=np.int64))
    read_only = np.empty((2, 3))
    read_only.flags.writeable = False
    with pytest.raises(ValueError, match="writable"):
        native.floats_within(np.zeros((2, 3)), 1.0, read_only)
    with pytest.raises(ValueError, match="rows"):
        native.floats_within(np.zeros((2, 3, 4)), 1.0)
    # The wrapper copies items that are not side by side; the kernels refuse them.
    transposed = np.zeros((4, 3)).T
    with pytest.raises(ValueError, match="values: expected rows of contiguous items"):
        _ckernels.floats_within(1.0, transposed)
    with pytest.raises(ValueError, match="values: expected rows of contiguous items"):
        _ckernels.integer_range(transposed.astype(np.int64))
    with pytest.raises(ValueError, match="weights: expected rows of contiguous items"):
        _ckernels.bind_fixed4(2, np.zeros((3, 4), dtype=np.uint8), transposed)


@pytest.mark.parametrize("count", [7, 3 * BIG])
@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.uint32, np.int64, np.int8, np.int16])
@pytest.mark.parametrize("with_out", [False, True])
def test_integer_range_copies_and_bounds_like_numpy(count, dtype, with_out):
    info = np.iinfo(dtype)
    low, high = max(info.min, -(2**40)), min(info.max, 2**40)
    for where in (0, count // 2, -1):  # the extremes in each thread's share in turn
        values = RNG.integers(low // 2, high // 2, size=count).astype(dtype)
        values[where], values[(where + 1) % count] = high, low
        for name, view in layouts(values).items():
            out = np.full(count, -7, dtype=np.int64) if with_out else None
            assert native.integer_range(view, out) == (low, high), (name, where)
            if with_out:
                np.testing.assert_array_equal(out, values.astype(np.int64), err_msg=name)


def test_integer_range_of_rows_and_of_nothing():
    faces = np.array([[4, 0, 9], [2, 2, 3]])
    out = np.empty(6, dtype=np.int64)
    assert native.integer_range(faces, out) == (0, 9)
    np.testing.assert_array_equal(out, faces.ravel())
    assert native.integer_range(np.zeros((0, 3), dtype=np.int64)) == (2**63 - 1, -(2**63))
    with pytest.raises(TypeError):  # floats are never truncated to integers
        native.integer_range(np.array([1.5]))
    with pytest.raises(ValueError, match="expected 6 items"):
        native.integer_range(faces, np.empty(5, dtype=np.int64))


def reference_bind(num_joints: int, joints: np.ndarray, weights: np.ndarray):
    """(problem, at, nnz, max_influences), and the fixed layout when K <= 4, by numpy."""
    joints = joints.astype(np.int64)
    w = weights.astype(np.float64)
    bad_weight = ~(np.isfinite(w) & (w >= 0))
    beyond = ~bad_weight & (w > FLOAT32_MAX)
    used = w != 0
    outside = (joints < 0) | (joints >= num_joints)
    problem, at = None, -1
    for name, where in (("weight", bad_weight), ("float32", beyond), ("joint", used & outside)):
        if where.any():
            problem, at = name, int(np.flatnonzero(where)[0])
            break
    counts = used.sum(axis=1)
    result = (problem, at, int(counts.sum()), int(counts.max(initial=0)))
    if joints.shape[1] > 4:
        return result, None
    padding = ((0, 0), (0, 4 - joints.shape[1]))
    offsets = np.pad(np.where(outside, 0, joints) * 16, padding).astype(np.uint32)
    with np.errstate(over="ignore"):  # weights beyond float32: a problem, reported above
        weights32 = np.pad(weights.astype(np.float32), padding)
    sums = weights32[:, 0].astype(np.float64)
    for column in range(1, 4):
        sums += weights32[:, column]
    return result, (offsets, weights32, sums)


def random_influences(count: int, width: int, joint_dtype, weight_dtype, num_joints: int = 40):
    high = min(np.iinfo(joint_dtype).max, 2 * num_joints)
    joints = RNG.integers(0, high, size=(count, width)).astype(joint_dtype)
    weights = RNG.uniform(0.01, 1.0, size=(count, width))
    weights[RNG.random((count, width)) < 0.3] = 0.0  # padding, on joints in the skin or not
    joints[(weights != 0) & (joints >= num_joints)] %= num_joints
    return joints, weights.astype(weight_dtype)


def bind_outputs(count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return (
        np.full((count, 4), 12345, dtype=np.uint32),
        np.full((count, 4), -1, dtype=np.float32),
        np.full(count, -1.0),
    )


@pytest.mark.parametrize("count", [9, BIG])
@pytest.mark.parametrize("joint_dtype", [np.uint8, np.uint16, np.uint32, np.int64, np.int16])
@pytest.mark.parametrize("weight_dtype", [np.float32, np.float64, np.float16])
@pytest.mark.parametrize("width", [4, 3, 1])
def test_bind_fixed4_lays_out_like_numpy(count, joint_dtype, weight_dtype, width):
    joints, weights = random_influences(count, width, joint_dtype, weight_dtype)
    expected, layout = reference_bind(40, joints, weights)
    assert expected[0] is None
    for name, j, w in layout_pairs(joints, weights):
        outputs = bind_outputs(count)
        assert native.bind_fixed4(40, j, w, *outputs) == expected, name
        for ours, theirs in zip(outputs, layout, strict=True):
            np.testing.assert_array_equal(ours, theirs, err_msg=name)
        assert native.bind_fixed4(40, j, w) == expected, name  # checks only


def layout_pairs(joints: np.ndarray, weights: np.ndarray):
    """(name, joints, weights) in the same layout, and each layout beside contiguous data."""
    joint_layouts, weight_layouts = layouts(joints), layouts(weights)
    for name in joint_layouts:
        yield name, joint_layouts[name], weight_layouts[name]
        yield f"{name} joints", joint_layouts[name], weights
        yield f"{name} weights", joints, weight_layouts[name]


def test_bind_fixed4_checks_any_width_without_outputs():
    joints, weights = random_influences(BIG, 8, np.uint16, np.float32)
    expected, _ = reference_bind(40, joints, weights)
    assert native.bind_fixed4(40, joints, weights) == expected
    with pytest.raises(ValueError, match="8 influences per vertex do not fit 4"):
        native.bind_fixed4(40, joints, weights, *bind_outputs(BIG))


@pytest.mark.parametrize("count", [9, BIG])
@pytest.mark.parametrize("width", [4, 3])
@pytest.mark.parametrize(
    ("weight", "joint", "types", "problem"),
    [
        (np.nan, 0, (np.uint8, np.float32), "weight"),
        (np.inf, 0, (np.uint8, np.float32), "weight"),
        (-np.inf, 0, (np.uint16, np.float64), "weight"),
        (-0.5, 0, (np.uint8, np.float32), "weight"),
        (1e39, 0, (np.uint8, np.float64), "float32"),
        (0.5, 40, (np.uint8, np.float32), "joint"),
        (0.5, 70000, (np.uint32, np.float32), "joint"),
        (0.5, -1, (np.int64, np.float32), "joint"),
        (0.5, 2**32 + 1, (np.int64, np.float64), "joint"),  # not in range once truncated
    ],
)
def test_bind_fixed4_finds_the_first_problem(count, width, weight, joint, types, problem):
    last = width * count - 1
    for where in (1, count // 2 + 3, last):  # flat indices, in each thread's share
        joints, weights = random_influences(count, width, *types)
        joints.flat[where], weights.flat[where] = joint, weight
        joints.flat[where + 5 :: 7], weights.flat[where + 5 :: 7] = joint, weight  # later ones
        expected, _ = reference_bind(40, joints, weights)
        assert expected[:2] == (problem, where)
        for name, j, w in layout_pairs(joints, weights):
            assert native.bind_fixed4(40, j, w, *bind_outputs(count)) == expected, name
            assert native.bind_fixed4(40, j, w) == expected, name


def test_bind_fixed4_reports_problems_in_their_order():
    joints = np.array([[0, 99, 0, 0], [0, 0, 0, 0]], dtype=np.uint8)
    weights = np.array([[0.5, 0.5, 0.0, 0.0], [1e39, -1.0, 0.0, 0.0]])
    assert native.bind_fixed4(2, joints, weights)[:2] == ("weight", 5)
    weights[1, 1] = 0.0
    assert native.bind_fixed4(2, joints, weights)[:2] == ("float32", 4)
    weights[1, 0] = 1.0
    assert native.bind_fixed4(2, joints, weights)[:2] == ("joint", 1)
    weights[0, 1] = 0.0  # padding now
    assert native.bind_fixed4(2, joints, weights) == (None, -1, 2, 1)


def test_bind_fixed4_refuses_wrong_arguments():
    joints, weights = random_influences(5, 4, np.uint8, np.float32)
    with pytest.raises(ValueError, match="differ in shape"):
        native.bind_fixed4(40, joints[:4], weights)
    with pytest.raises(ValueError, match="num_joints"):
        native.bind_fixed4(2**28, joints, weights)
    with pytest.raises(ValueError, match="table_offsets must be"):
        native.bind_fixed4(40, joints, weights, None, *bind_outputs(5)[1:])
    offsets, out_weights, row_sums = bind_outputs(5)
    with pytest.raises(ValueError, match="expected 5 items"):
        native.bind_fixed4(40, joints, weights, offsets, out_weights, row_sums[:4])
    with pytest.raises(TypeError, match="expected 3 or 6 arguments"):
        _ckernels.bind_fixed4(40, joints, weights, offsets)
    with pytest.raises(TypeError):  # float joints are not truncated
        native.bind_fixed4(40, joints.astype(np.float32), weights)


@pytest.mark.parametrize(
    ("count", "width"), [(9, 8), (9, 12), (9, 6), (BIG, 8), (BIG, 6), (100_000, 12)]
)  # 100,000 x 12 influences: the kernel's threads share them
@pytest.mark.parametrize("types", [(np.uint8, np.float32), (np.uint16, np.float64)])
def test_bind_counts_checks_and_counts_like_bind_fixed4(count, width, types):
    joints, weights = random_influences(count, width, *types)
    for name, j, w in layout_pairs(joints, weights):
        indptr = np.full(count + 1, -7, dtype=np.int64)
        problem, _, nnz, most = native.bind_fixed4(40, j, w)
        assert native.bind_counts(40, j, w, indptr) == (problem, nnz, most), name
        counts = [sum(1 for x in row if x != 0) for row in weights.tolist()]
        np.testing.assert_array_equal(indptr, np.cumsum([0, *counts]), err_msg=name)
    joints.flat[count // 2] = 99
    weights.flat[count // 2] = 0.5
    assert native.bind_counts(40, joints, weights, indptr)[0] == "joint"


def test_bind_compact_refuses_rows_that_do_not_fit_what_was_counted():
    joints, weights = random_influences(20, 8, np.uint8, np.float32)
    indptr = np.empty(21, dtype=np.int64)
    _, nnz, most = native.bind_counts(40, joints, weights, indptr)
    assert most > 4
    outputs = (np.empty(nnz, np.uint32), np.empty(nnz, np.float32), np.empty(20))
    native.bind_compact(40, False, joints, weights, indptr, *outputs)
    with pytest.raises(ValueError, match="not those bind_counts counted"):  # > 4 a row
        native.bind_compact(40, True, joints, weights, indptr, *bind_outputs(20))
    with pytest.raises(ValueError, match="not those bind_counts counted"):  # joint outside
        native.bind_compact(4, False, joints, weights, indptr, *outputs)
    for bad in (indptr - 1, indptr[::-1].copy(), np.where(indptr > nnz // 2, 0, indptr)):
        with pytest.raises(ValueError, match="not those bind_counts counted"):
            native.bind_compact(40, False, joints, weights, bad, *outputs)
    with pytest.raises(ValueError, match="expected"):  # outputs of another size
        native.bind_compact(40, False, joints, weights, indptr, outputs[0][:-1], *outputs[1:])


# --- clip sampling, against plain Python ------------------------------------------
# One track at a time, written from glTF's definitions (specification 3.11, Appendix A)
# without searchsorted or vectorising, so a wrong kernel cannot share its mistakes.


def reference_track(kind: str, path: str, times, values, t: float) -> np.ndarray:
    t = min(max(t, times[0]), times[-1])
    k = 0
    while k + 1 < len(times) and times[k + 1] <= t:
        k += 1
    key = (lambda i: values[i][1]) if kind == "CUBICSPLINE" else (lambda i: values[i])
    if kind == "STEP":
        return np.array(key(k), dtype=np.float64)
    # A single key is a segment of length 0 from the key to itself, at s = 0.
    k = max(min(k, len(times) - 2), 0)
    following = min(k + 1, len(times) - 1)
    span = times[following] - times[k]
    s = (t - times[k]) / span if span > 0 else 0.0
    if kind == "LINEAR":
        a, b = np.array(values[k]), np.array(values[following])
        if path != "rotation":
            return a + s * (b - a)
        if np.dot(a, b) < 0:
            b = -b
        dot = min(abs(float(np.dot(a, b))), 1.0)
        if dot > 1.0 - 1e-9:
            out = (1 - s) * a + s * b
        else:
            theta = np.arccos(dot)
            out = (np.sin((1 - s) * theta) * a + np.sin(s * theta) * b) / np.sin(theta)
        return out / np.linalg.norm(out)
    v0, b0 = np.array(values[k][1]), np.array(values[k][2])
    a1, v1 = np.array(values[following][0]), np.array(values[following][1])
    out = (
        (2 * s**3 - 3 * s**2 + 1) * v0
        + span * (s**3 - 2 * s**2 + s) * b0
        + (-2 * s**3 + 3 * s**2) * v1
        + span * (s**3 - s**2) * a1
    )
    if path == "rotation":
        norm = np.linalg.norm(out)
        return out / norm if norm > 0 else np.array([0.0, 0.0, 0.0, 1.0])
    return out


def random_tracks(rng, num_joints: int):
    """(joint, path, kind, times, values) of every kind, 1 to 6 keys each; rotation keys
    unit, some pairs on opposite hemispheres, some nearly equal (slerp's lerp branch)."""
    tracks = []
    joints = iter(rng.permutation(num_joints * 3))
    for path in native.TRACK_PATHS:
        width = 4 if path == "rotation" else 3
        for kind in native.TRACK_INTERPOLATIONS:
            for count in (1, 2, 3, 6):
                times = np.cumsum(rng.uniform(0.05, 0.5, count)) + rng.uniform(-1, 1)
                shape = (count, 3, width) if kind == "CUBICSPLINE" else (count, width)
                values = rng.normal(size=shape)
                if path == "rotation" and kind != "CUBICSPLINE":
                    values /= np.linalg.norm(values, axis=-1, keepdims=True)
                    if count >= 3:
                        values[1] = -values[0]  # opposite hemisphere: the shorter arc
                        values[2] = values[1] + 1e-6 * rng.normal(size=4)
                        values[2] /= np.linalg.norm(values[2])
                tracks.append((next(joints) % num_joints, path, kind, times, values))
    return tracks


def test_sample_tracks_agrees_with_a_plain_reference():
    rng = np.random.default_rng(11)
    num_joints = 40
    tracks = random_tracks(rng, num_joints)
    # Each (joint, path) once: later tracks of the same channel would overwrite.
    seen, unique = set(), []
    for track in tracks:
        if (track[0], track[1]) not in seen:
            seen.add((track[0], track[1]))
            unique.append(track)
    rows = np.zeros((len(unique), native.TRACK_FIELDS), dtype=np.int64)
    keys, values, key_offset, value_offset = [], [], 0, 0
    for row, (joint, path, kind, times, vals) in zip(rows, unique, strict=True):
        row[:] = (
            joint,
            native.TRACK_PATHS.index(path),
            native.TRACK_INTERPOLATIONS.index(kind),
            key_offset,
            len(times),
            value_offset,
        )
        keys.append(times)
        values.append(vals.ravel())
        key_offset += len(times)
        value_offset += vals.size
    rest_q = rng.normal(size=(num_joints, 4))
    rest = (
        rng.normal(size=(num_joints, 3)),
        rest_q / np.linalg.norm(rest_q, axis=1, keepdims=True),
        rng.uniform(0.5, 2, size=(num_joints, 3)),
    )
    all_keys = np.concatenate(keys)
    # Before, inside and after every track's keys, and exactly on each key.
    times = np.concatenate([rng.uniform(-3, 5, 40), all_keys, [-np.inf, np.inf]])
    count = len(times)
    out = (
        np.empty((count, num_joints, 3)),
        np.empty((count, num_joints, 4)),
        np.empty((count, num_joints, 3)),
    )
    valid = native.sample_tracks(
        rows, all_keys, np.concatenate(values), rest, times, out=out, tolerance=1e-6
    )
    assert valid
    expected = [np.broadcast_to(r, o.shape).copy() for r, o in zip(rest, out, strict=True)]
    for joint, path, kind, track_times, vals in unique:
        target = expected[native.TRACK_PATHS.index(path)]
        for k, t in enumerate(times):
            target[k, joint] = reference_track(kind, path, track_times, vals, t)
    for mine, plain in zip(out, expected, strict=True):
        np.testing.assert_allclose(mine, plain, rtol=1e-10, atol=1e-12)
    # On a key, every kind gives that key's value (a rotation's up to its sign).
    for joint, path, kind, track_times, vals in unique:
        sampled = out[native.TRACK_PATHS.index(path)]
        key_values = vals[:, 1] if kind == "CUBICSPLINE" else vals
        for t, value in zip(track_times, key_values, strict=True):
            got = sampled[int(np.flatnonzero(times == t)[0]), joint]
            if path == "rotation":
                value = value / np.linalg.norm(value)
                got = got if np.dot(got, value) >= 0 else -got
            np.testing.assert_allclose(got, value, atol=1e-9)


def test_sample_tracks_reports_invalid_outputs_and_refuses_bad_tracks():
    rest = (np.zeros((2, 3)), np.tile([0.0, 0.0, 0.0, 1.0], (2, 1)), np.ones((2, 3)))
    out = (np.empty((1, 2, 3)), np.empty((1, 2, 4)), np.empty((1, 2, 3)))
    step = native.TRACK_INTERPOLATIONS.index("STEP")
    rotation = native.TRACK_PATHS.index("rotation")
    track = np.array([[1, rotation, step, 0, 1, 0]])
    keys = np.zeros(1)
    unit, twice = np.array([0.0, 0, 0, 1]), np.array([0.0, 0, 0, 2])
    assert native.sample_tracks(track, keys, unit, rest, keys, out=out, tolerance=1e-6)
    assert not native.sample_tracks(track, keys, twice, rest, keys, out=out, tolerance=1e-6)
    np.testing.assert_array_equal(out[1][0], [[0, 0, 0, 1], [0, 0, 0, 2]])
    for bad in (
        [2, rotation, step, 0, 1, 0],
        [0, 3, step, 0, 1, 0],
        [0, rotation, 3, 0, 1, 0],
        [0, rotation, step, 1, 1, 0],
        [0, rotation, step, 0, 0, 0],
        [0, rotation, step, 0, 1, 1],
        [0, rotation, step, -1, 1, 0],
    ):
        with pytest.raises(ValueError, match="track 0"):
            native.sample_tracks(np.array([bad]), keys, np.zeros(4), rest, keys, out=out)
    with pytest.raises(ValueError, match="rotations"):
        wrong = (out[0], np.empty((3, 4)), out[2])
        native.sample_tracks(track, keys, np.zeros(4), rest, keys, out=wrong)


# --- dual quaternion and centre-of-rotation kernels ------------------------------------


def blend_arguments(count: int = 60, joints: int = 5, seed: int = 3):
    """Rest points, CSR and fixed-layout influences, rigid and stretched joint data."""
    rng = np.random.default_rng(seed)
    rest = rng.normal(size=(count, 3)).astype(np.float32)
    offsets = (16 * rng.integers(0, joints, size=(count, 4))).astype(np.uint32)
    weights = rng.uniform(0.1, 1.0, size=(count, 4)).astype(np.float32)
    matrices = np.tile(np.eye(4), (joints, 1, 1))
    angles = rng.uniform(-np.pi, np.pi, joints)
    matrices[:, 0, 0] = matrices[:, 1, 1] = np.cos(angles)
    matrices[:, 1, 0], matrices[:, 0, 1] = np.sin(angles), -np.sin(angles)
    matrices[:, :3, 3] = rng.normal(size=(joints, 3))
    dq = np.empty((joints, 8))
    assert native.joint_dual_quaternions(matrices, dq, 1e-9)
    stretch = np.tile(np.diag([1.5, 0.5, 1.0, 1.0]), (joints, 1, 1))
    table = np.ascontiguousarray(np.swapaxes(matrices, 1, 2))
    centres = rng.normal(size=(count, 3)).astype(np.float32)
    # Every (pivot, joint) pair, code pivot * J + joint; each vertex's pivot its largest weight.
    pairs = np.stack(np.divmod(np.arange(joints * joints), joints), axis=1).astype(np.uint32)
    pivots = offsets[np.arange(count), np.argmax(weights, axis=1)] // 16
    pair_index = (pivots[:, None] * joints + offsets // 16).astype(np.uint32)
    blend = native.Blend(pair_index, offsets, weights, pairs)
    return rest, blend, dq, stretch, table, centres


def test_joint_dual_quaternions_tell_rigid_matrices_and_encode_them():
    angle = 0.7
    rotation = np.eye(4)
    rotation[:2, :2] = [[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]]
    rotation[:3, 3] = [1.0, -2.0, 0.5]
    out = np.empty((1, 8))
    assert native.joint_dual_quaternions(rotation[None], out, 1e-9)
    real, dual = out[0, :4], out[0, 4:]
    expected = np.array([0.0, 0.0, np.sin(angle / 2), np.cos(angle / 2)])
    np.testing.assert_allclose(real * np.sign(real[3]), expected, atol=1e-15)
    # t = 2 qe q0*, the translation back.
    conjugate = np.array([-real[0], -real[1], -real[2], real[3]])
    vector = 2 * (
        dual[3] * conjugate[:3] + conjugate[3] * dual[:3] + np.cross(dual[:3], conjugate[:3])
    )
    np.testing.assert_allclose(vector, [1.0, -2.0, 0.5], atol=1e-14)
    for spoilt in (np.diag([1.0, 1.0, 1.001, 1.0]), np.diag([-1.0, 1.0, 1.0, 1.0])):
        assert not native.joint_dual_quaternions((rotation @ spoilt)[None], out, 1e-6)
    with pytest.raises(ValueError, match="out"):
        native.joint_dual_quaternions(rotation[None], np.empty((1, 7)), 1e-6)


def flat(blend):
    """The fixed layout's per-influence arrays as CSR rows of 4."""
    pair_index, offsets, weights, pairs = blend
    return native.Blend(pair_index.ravel(), offsets.ravel(), weights.ravel(), pairs)


@pytest.mark.parametrize("kernel", ["dq_fixed4", "dq_csr", "cor_fixed4", "cor_csr"])
def test_blend_kernels_refuse_wrong_tables_pairs_and_rows(kernel):
    rest, blend, dq, stretch, table, centres = blend_arguments()
    count = len(rest)
    indptr = np.arange(0, 4 * count + 1, 4)
    out = np.zeros((count, 3), np.float32)

    def call(dq=dq, stretch=None, table=table, rows=None, blend=blend):
        blend = native.Blend(*blend)
        dq_move = {"dual_quaternions": dq, "stretch": stretch, "out": out, "rows": rows}
        cor_move = {"table": table, "dual_quaternions": dq, "out": out, "rows": rows}
        if kernel == "dq_fixed4":
            native.skin_dq_fixed4(rest, blend, **dq_move)
        elif kernel == "dq_csr":
            native.skin_dq_csr(rest, indptr, flat(blend), **dq_move)
        elif kernel == "cor_fixed4":
            native.skin_cor_fixed4(rest, centres, blend, **cor_move)
        else:
            native.skin_cor_csr(rest, centres, indptr, flat(blend), **cor_move)

    with pytest.raises(IndexError, match="row"):
        call(rows=np.array([0, count]))
    if kernel.startswith("dq"):
        with pytest.raises(ValueError, match="stretch"):
            call(stretch=stretch[:-1])
    else:
        with pytest.raises(ValueError, match="same joints"):
            call(table=table[:-1])
    with pytest.raises(ValueError, match="dual_quaternions"):
        call(dq=dq[:, :7])
    outside = blend[3].copy()
    outside[-1, 1] = len(dq)
    with pytest.raises(ValueError, match=r"pair 24 names a joint outside 0\.\.4"):
        call(blend=(*blend[:3], outside))
    with pytest.raises(ValueError, match="pair_index"):
        call(blend=(blend[0][:-1], *blend[1:]))
    assert not out.any()
    call()
    assert np.all(np.isfinite(out)) and out.any()


def reference_cor_sums(sigma, ab, vertices, cd, triangles, moments, count):
    """The kernel's sums, by numpy: 2 a b c d exp(-u^2) moments, u = (a d - b c) / sigma;
    and their allowed error: 1e-12 of each term, plus the term times the rounding of u^2
    (a d and b c cancel: 2 |u| (a d + b c) / sigma of 4 ulps), plus e^-708 (where the
    kernel stops the exponent) times the term's factor before the exponential."""
    a, b = ab[:, :1], ab[:, 1:]
    c, d = cd[:, 0], cd[:, 1]
    factor = 2 * a * b * c * d
    u = (a * d - b * c) / sigma
    s = factor * np.exp(-(u**2))
    rounding = 2 * np.abs(u) * (a * d + b * c) / sigma * 4 * np.finfo(float).eps
    sums, allowed = np.zeros((count, 4)), np.zeros((count, 4))
    sums[vertices] = s @ moments[triangles]
    error = s * (1e-12 + rounding) + np.exp(-708.0) * factor
    allowed[vertices] = error @ np.abs(moments[triangles])
    return sums, allowed


@pytest.mark.parametrize("largest", [1.0, 40.0])  # 40: exponents past -708, clamped
def test_cor_accumulate_matches_numpy(largest):
    rng = np.random.default_rng(int(largest))
    count, faces = 700, 900
    vertices = rng.permutation(count)[:600].astype(np.int64)  # 600 x 700: in parallel
    ab = rng.uniform(0.0, largest, (600, 2))
    triangles = rng.integers(0, faces, 701)  # not a whole number of chunks
    cd = rng.uniform(0.0, largest, (701, 2))
    moments = rng.normal(size=(faces, 4))
    sums = np.zeros((count, 4))
    native.cor_accumulate(0.1, ab, vertices, cd, triangles, moments, sums)
    expected, allowed = reference_cor_sums(0.1, ab, vertices, cd, triangles, moments, count)
    assert np.all(np.isfinite(sums))
    assert np.all(np.abs(sums - expected) <= allowed)
    native.cor_accumulate(0.1, ab, vertices, cd, triangles, moments, sums)  # adds to them
    assert np.all(np.abs(sums - 2 * expected) <= 2 * allowed)


def test_cor_accumulate_refuses_indices_outside_and_writes_nothing():
    ab, cd = np.full((2, 2), 0.5), np.full((3, 2), 0.5)
    moments = np.ones((4, 4))
    sums = np.zeros((5, 4))
    good_v, good_t = np.array([0, 4]), np.array([0, 1, 3])
    with pytest.raises(IndexError, match="vertex 5"):
        native.cor_accumulate(0.1, ab, np.array([0, 5]), cd, good_t, moments, sums)
    with pytest.raises(IndexError, match="triangle -1"):
        native.cor_accumulate(0.1, ab, good_v, cd, np.array([0, -1, 3]), moments, sums)
    with pytest.raises(ValueError, match="sigma"):
        native.cor_accumulate(0.0, ab, good_v, cd, good_t, moments, sums)
    with pytest.raises(ValueError, match="vertex_ab"):
        native.cor_accumulate(0.1, ab[:1], good_v, cd, good_t, moments, sums)
    assert not sums.any()


def test_the_baseline_build_of_the_blend_kernels_agrees(tmp_path):
    """The dual quaternion, centre-of-rotation and precompute kernels' AVX-512, AVX2 and
    baseline builds: the baseline alone, built here, against the one in use."""
    source = Path(native.__file__).with_name("_ckernels.c")
    library = tmp_path / Path(_ckernels.__file__).name
    compiler = shlex.split(sysconfig.get_config_var("CC") or "cc")
    include = f"-I{sysconfig.get_paths()['include']}"
    flags = ["-shared", "-fPIC", "-O3", "-std=c11", "-fopenmp", "-DBASELINE_ONLY", include]
    subprocess.run([*compiler, *flags, str(source), "-o", str(library)], check=True)
    spec = importlib.util.spec_from_file_location("skeleton_core.native._ckernels", library)
    baseline = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(baseline)

    rest, blend, dq, stretch, table, centres = blend_arguments(count=5003)  # a partial block
    stretch_t = np.ascontiguousarray(np.swapaxes(stretch, 1, 2))
    indptr = np.arange(0, 4 * len(rest) + 1, 4)
    rows = flat(blend)
    calls = {
        "dq_fixed4": lambda k, out, s: k.skin_dq_fixed4(rest, *blend, dq, s, out),
        "dq_csr": lambda k, out, s: k.skin_dq_csr(rest, indptr, *rows, dq, s, out),
        "cor_fixed4": lambda k, out, s: k.skin_cor_fixed4(rest, centres, *blend, table, dq, out),
        "cor_csr": lambda k, out, s: k.skin_cor_csr(rest, centres, indptr, *rows, table, dq, out),
    }
    for name, call in calls.items():
        for s in (np.empty(0), stretch_t):
            ours, theirs = np.empty_like(rest), np.empty_like(rest)
            call(_ckernels, ours, s)
            call(baseline, theirs, s)
            np.testing.assert_allclose(theirs, ours, rtol=1e-6, atol=1e-6, err_msg=name)

    rng = np.random.default_rng(8)
    ab, cd = rng.random((300, 2)), rng.random((999, 2))
    vertices, triangles = np.arange(300), rng.integers(0, 50, 999)
    moments = rng.normal(size=(50, 4))
    ours, theirs = np.zeros((300, 4)), np.zeros((300, 4))
    _ckernels.cor_accumulate(0.1, ab, vertices, cd, triangles, moments, ours)
    baseline.cor_accumulate(0.1, ab, vertices, cd, triangles, moments, theirs)
    np.testing.assert_allclose(theirs, ours, rtol=1e-12)


# --- connected components ------------------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
def test_graph_components_partition_as_csgraph_does(seed):
    import scipy.sparse
    from scipy.sparse.csgraph import connected_components

    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 400))
    edges = int(rng.integers(0, 2 * n))
    a, b = rng.integers(0, n, edges), rng.integers(0, n, edges)
    order = np.argsort(a, kind="stable")  # CSR rows: edges by their first node
    a, b = a[order], b[order]
    indptr = np.concatenate([[0], np.cumsum(np.bincount(a, minlength=n))])
    count, labels = native.graph_components(indptr, b)
    graph = scipy.sparse.csr_array((np.ones(edges), b, indptr), shape=(n, n))
    expected_count, expected = connected_components(graph, directed=False)
    assert count == expected_count
    # The same partition: labels map one to one...
    pairs = set(zip(labels.tolist(), expected.tolist(), strict=True))
    assert len(pairs) == count
    # ...numbered in the order of each component's lowest node.
    first = [labels[np.flatnonzero(labels == k)[0]] for k in range(count)]
    assert first == list(range(count))
    assert [np.flatnonzero(labels == k)[0] for k in range(count)] == sorted(
        np.flatnonzero(labels == k)[0] for k in range(count)
    )


def test_graph_components_refuses_a_target_outside_the_graph():
    with pytest.raises(IndexError, match=r"target 3 outside 0\.\.2"):
        native.graph_components(np.array([0, 1, 1, 1]), np.array([3]))
    with pytest.raises(ValueError, match="indptr"):
        native.graph_components(np.array([0, 2, 1, 1]), np.array([1]))


# --- the kernels of automatic weights: nearest segments, L D L^T solves ----------------


def plain_segment_distance(point, start, end) -> float:
    """|p − c|, c the closest point of the segment: start + t (end − start), t clipped."""
    direction = end - start
    length2 = float(direction @ direction)
    t = float((point - start) @ direction) / length2 if length2 > 0 else 0.0
    return float(np.linalg.norm(point - (start + min(max(t, 0.0), 1.0) * direction)))


@pytest.mark.parametrize("count", [7, 5000])  # one thread; split between threads
def test_nearest_segments_finds_the_nearest_and_the_ties_a_plain_loop_finds(count):
    rng = np.random.default_rng(count)
    starts = rng.normal(size=(9, 3))
    ends = starts + rng.normal(size=(9, 3))
    starts[3], ends[3] = starts[1], ends[1]  # a double: always a tie
    ends[5] = starts[5]  # a segment of no length: a point
    points = rng.normal(size=(count, 3)) * 2
    points[0] = starts[1]  # on both copies of segment 1
    distance, indptr, segments = native.nearest_segments(points, starts, ends, 1e-5)
    assert indptr[0] == 0 and len(segments) == indptr[-1]
    for i, point in enumerate(points[:300]):
        plain = np.array(
            [plain_segment_distance(point, s, e) for s, e in zip(starts, ends, strict=True)]
        )
        assert distance[i] == pytest.approx(plain.min(), rel=1e-12, abs=1e-15)
        near = np.flatnonzero(plain <= plain.min() * (1 + 1e-5)).tolist()
        assert segments[indptr[i] : indptr[i + 1]].tolist() == near
    assert {1, 3} <= set(segments[indptr[0] : indptr[1]].tolist())
    lists = np.split(segments, indptr[1:-1])
    assert all((1 in found) == (3 in found) for found in lists), "a double is a tie"


def test_nearest_segments_refuses_no_segment_and_a_bad_indptr():
    with pytest.raises(ValueError, match="no segment"):
        native.nearest_segments(np.zeros((2, 3)), np.zeros((0, 3)), np.zeros((0, 3)), 0.0)
    distance, indptr = np.empty(2), np.array([0, 2, 1])
    with pytest.raises(ValueError, match="indptr must not decrease"):
        _ckernels.nearest_segments(
            0.0,
            np.zeros((2, 3)),
            np.zeros((1, 3)),
            np.ones((1, 3)),
            distance,
            indptr,
            np.empty(1, dtype=np.int64),
        )


def unit_lower(n: int, per_column: int, seed: int):
    """A random sparse unit lower triangular (n, n) CSC matrix, its diagonal stored."""
    import scipy.sparse

    rng = np.random.default_rng(seed)
    rows = np.concatenate([np.arange(n), rng.integers(0, n, n * per_column)])
    columns = np.concatenate([np.arange(n), rng.integers(0, n, n * per_column)])
    below = rows > columns
    values = np.concatenate([np.ones(n), rng.uniform(-0.5, 0.5, n * per_column)])
    keep = below | (rows == columns)
    keep[n:] &= below[n:]
    lower = scipy.sparse.coo_array(
        (values[keep], (rows[keep], columns[keep])), shape=(n, n)
    ).tocsc()
    lower.sum_duplicates()
    return lower


@pytest.mark.parametrize("n, columns", [(40, 1), (40, 3), (6000, 5)])
def test_ldl_solve_solves_as_two_triangular_solves_and_a_division(n, columns):
    """x = L^-T D^-1 L^-1 b, against scipy's triangular solves one column at a time."""
    from scipy.sparse.linalg import spsolve_triangular

    lower = unit_lower(n, 3, seed=n + columns)
    rng = np.random.default_rng(columns)
    diagonal = rng.uniform(0.5, 2.0, n)
    b = rng.normal(size=(n, columns))
    x = b.copy()
    assert native.ldl_solve(lower.indptr, lower.indices, lower.data, diagonal, x) is x
    csr = lower.tocsr()
    z = spsolve_triangular(csr, b, lower=True, unit_diagonal=True) / diagonal[:, None]
    expected = spsolve_triangular(csr.T.tocsr(), z, lower=False, unit_diagonal=True)
    np.testing.assert_allclose(x, expected, rtol=1e-9, atol=1e-9)
    if n <= 40:  # and the dense L D L^T it factors
        dense = lower.toarray()
        np.testing.assert_allclose(dense @ np.diag(diagonal) @ dense.T @ x, b, atol=1e-9)


def test_ldl_solve_refuses_an_upper_entry_a_zero_pivot_and_a_wrong_x():
    lower = unit_lower(5, 1, seed=1)
    upper = lower.T.tocsc()
    upper.data[:] = 1.0
    x = np.ones((5, 2))
    with pytest.raises(IndexError, match="lower triangular"):
        native.ldl_solve(upper.indptr, upper.indices, upper.data, np.ones(5), x)
    with pytest.raises(ValueError, match="diagonal 2 is not a nonzero number"):
        native.ldl_solve(lower.indptr, lower.indices, lower.data, [1, 1, 0, 1, 1], x)
    with pytest.raises(ValueError, match="not rows of 5"):
        native.ldl_solve(lower.indptr, lower.indices, lower.data, np.ones(5), np.ones(7))


def plain_largest_weights(row: np.ndarray, k: int, drop_below: float) -> dict[int, float]:
    """One row by the rule, value by value: positives only, the k largest (the lower
    column among equals), those below drop_below of their sum dropped, normalised."""
    candidates = [(value, column) for column, value in enumerate(row) if value > 0]
    kept = sorted(candidates, key=lambda pair: (-pair[0], pair[1]))[:k]
    total = sum(value for value, _ in kept)
    kept = [(value, column) for value, column in kept if not value < drop_below * total]
    total = sum(value for value, _ in kept)
    return {column: value / total for value, column in kept}


@pytest.mark.parametrize("n, m, k", [(50, 7, 3), (6000, 20, 4), (30, 3, 5)])
def test_largest_weights_keeps_what_a_plain_loop_keeps(n, m, k):
    rng = np.random.default_rng(n + m)
    values = rng.uniform(-0.2, 1.0, size=(n, m)) ** 3
    values[0] = 0.0  # an empty row
    values[1] = 0.0
    values[1, [1, 2] + [m - 2, m - 1] * (m > 3)] = 0.5  # ties: the lower columns win
    values[2, 0], values[2, 1] = np.nan, 1.0  # NaN counts as nothing
    values[3, :2] = [1.0, 1e-5]  # one dropped below 1e-3 of the row
    values[3, 2:] = 0.0
    fortran = np.asfortranarray(values)
    indptr, indices, data = native.largest_weights(fortran.T, k, 1e-3)
    assert indptr[0] == 0 and indptr[-1] == len(indices) == len(data)
    for i in range(n):
        row = slice(indptr[i], indptr[i + 1])
        found = dict(zip(indices[row].tolist(), data[row], strict=True))
        expected = plain_largest_weights(values[i], k, 1e-3)
        assert sorted(found) == list(found) == sorted(expected), i
        np.testing.assert_allclose(
            list(found.values()), [expected[c] for c in sorted(expected)], rtol=1e-14
        )
    assert indptr[1] == 0
    ties = [1, 2] + [m - 2, m - 1] * (m > 3)
    assert indices[indptr[1] : indptr[2]].tolist() == ties[:k]
    assert indices[indptr[3] : indptr[4]].tolist() == [0]


def test_largest_weights_refuses_values_that_are_not_whole_columns_and_no_k():
    with pytest.raises(ValueError, match="not columns of"):
        _ckernels.largest_weights(1e-3, 2, np.zeros(7), np.empty(4, dtype=np.int64))
    with pytest.raises(ValueError, match="k must be at least 1"):
        _ckernels.largest_weights(1e-3, 0, np.zeros(6), np.empty(4, dtype=np.int64))
