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
import time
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
    while one long kernel call runs, this thread keeps running."""
    vertices, influences = 4000, 2000  # few enough vertices to run on one core
    rest = RNG.normal(size=(vertices, 3)).astype(np.float32)
    indptr = np.arange(0, vertices * influences + 1, influences)
    offsets = np.zeros(vertices * influences, dtype=np.uint32)
    weights = np.full(vertices * influences, 1 / influences, dtype=np.float32)
    table = np.eye(4)
    out = np.empty_like(rest)
    call = {}

    def worker():
        call["start"] = time.perf_counter()
        native.skin_csr(rest, indptr, offsets, weights, table, out)
        call["end"] = time.perf_counter()

    thread = threading.Thread(target=worker)
    stamps = []
    thread.start()
    while thread.is_alive():
        stamps.append(time.perf_counter())
    thread.join()
    np.testing.assert_allclose(out, rest, rtol=1e-4, atol=1e-5)
    start, end = call["start"], call["end"]
    inside = [start, *(s for s in stamps if start < s < end), end]
    # Holding the GIL would leave one gap as long as the whole call.
    assert max(np.diff(inside)) < 0.5 * (end - start)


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


def test_a_wrong_number_of_arguments_is_a_type_error():
    rest, offsets, weights, table = ell4_arguments()
    out = np.zeros((N, 3), dtype=np.float32)
    rows = np.arange(3)
    with pytest.raises(TypeError, match="expected 5 to 6 arguments, got 7"):
        _ckernels.skin_fixed4(rest, offsets, weights, table, out, rows, rows)
    with pytest.raises(TypeError, match="got 4"):
        _ckernels.skin_fixed4(rest, offsets, weights, table)
