"""Rig: loading from disk, the weights report, normalisation, and RigFormatError."""

from __future__ import annotations

import math
import pickle
import re
import shutil

import numpy as np
import pytest
import scipy.sparse

from skeleton_core import Mesh, Rig, RigFormatError, Skeleton, load_rig, read_obj, read_skel

SUFFIXES = (".skel", ".obj", ".attach")


def dense(weights) -> np.ndarray:
    return np.asarray(weights.toarray() if scipy.sparse.issparse(weights) else weights, float)


# --- load_rig -------------------------------------------------------------------


def test_the_real_rigs_load(model_base):
    rig = load_rig(model_base)
    assert len(rig.skeleton.parents) == 18
    assert rig.mesh.vertices.shape == (13_336, 3)
    assert rig.mesh.faces.shape == (26_668, 3)
    assert rig.weights.shape == (13_336, 18)
    weights = dense(rig.weights)
    np.testing.assert_array_equal(weights[:, 0], 0)  # the root carries no weight
    # README: at most 13 influences per vertex; every vertex is weighted.
    assert np.count_nonzero(weights, axis=1).max() <= 13
    assert np.all(weights.sum(axis=1) > 0)


@pytest.mark.parametrize("form", ["base", "base str", ".skel", ".obj", ".attach"])
def test_load_rig_accepts_the_base_path_or_any_of_the_three_files(models_dir, form):
    base = models_dir / "Model2"
    path = str(base) if form == "base str" else base if form == "base" else f"{base}{form}"
    rig = load_rig(path)
    reference = load_rig(base)
    np.testing.assert_array_equal(rig.skeleton.offsets, reference.skeleton.offsets)
    np.testing.assert_array_equal(rig.mesh.vertices, reference.mesh.vertices)
    np.testing.assert_array_equal(dense(rig.weights), dense(reference.weights))
    # ...and it is Model2, not another model.
    other = load_rig(models_dir / "Model1")
    assert not np.array_equal(rig.mesh.vertices, other.mesh.vertices)


@pytest.mark.parametrize("missing", SUFFIXES)
@pytest.mark.parametrize("opened", ["base", *SUFFIXES])
def test_a_missing_sibling_is_named(models_dir, tmp_path, missing, opened):
    for suffix in SUFFIXES:
        if suffix != missing:
            shutil.copy(models_dir / f"Model3{suffix}", tmp_path / f"Model3{suffix}")
    path = tmp_path / "Model3" if opened == "base" else tmp_path / f"Model3{opened}"
    with pytest.raises(RigFormatError) as info:
        load_rig(path)
    # Under the path opened; the missing file in the message, unless it is that one.
    assert info.value.path == str(path)
    assert info.value.line is None
    missing_file = "file" if opened == missing else f"Model3{missing}"
    assert str(info.value).startswith(f"{path}: cannot read {missing_file} (no such file")


def test_a_file_error_propagates_with_its_line(models_dir, tmp_path):
    for suffix in SUFFIXES:
        shutil.copy(models_dir / f"Model1{suffix}", tmp_path / f"Model1{suffix}")
    lines = (tmp_path / "Model1.attach").read_text().splitlines(keepends=True)
    lines[99] = "0 0 0 oops\n"
    (tmp_path / "Model1.attach").write_text("".join(lines))
    with pytest.raises(RigFormatError) as info:
        load_rig(tmp_path / "Model1")
    assert (info.value.path, info.value.line) == (str(tmp_path / "Model1.attach"), 100)


def test_attach_rows_must_match_the_mesh(models_dir, tmp_path):
    for suffix in SUFFIXES:
        shutil.copy(models_dir / f"Model1{suffix}", tmp_path / f"Model1{suffix}")
    lines = (tmp_path / "Model1.attach").read_text().splitlines(keepends=True)
    (tmp_path / "Model1.attach").write_text("".join(lines[:-1]))
    with pytest.raises(RigFormatError) as info:
        load_rig(tmp_path / "Model1.obj")
    assert (info.value.path, info.value.line) == (str(tmp_path / "Model1.attach"), None)
    assert "13335" in str(info.value).replace(",", "")
    assert "13336" in str(info.value).replace(",", "")


def test_a_weight_too_large_for_the_kernel_is_a_format_error(tmp_path):
    (tmp_path / "r.skel").write_text("0 0 0 -1\n0 0 0 0\n")
    (tmp_path / "r.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "r.attach").write_text("1\n1e39\n1\n")  # finite, beyond float32
    with pytest.raises(RigFormatError) as info:
        load_rig(tmp_path / "r")
    assert info.value.path == str(tmp_path / "r.attach")


# --- Rig --------------------------------------------------------------------------


def hand_rig(weights) -> Rig:
    count = len(dense(weights))
    skel = Skeleton([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [-1, 0, 0])
    mesh = Mesh(np.arange(count * 3, dtype=float).reshape(count, 3), np.zeros((0, 3), int))
    return Rig(skel, mesh, weights)


HAND_WEIGHTS = np.array(
    [
        [0.0, 0.5, 0.5],  # 1
        [0.0, 0.6, 0.4005],  # 1.0005: within 1e-3
        [0.1, 0.2, 0.7009],  # 1.0009: within
        [0.0, 1.0, 0.002],  # 1.002: off
        [0.0, 0.25, 0.25],  # 0.5: off
        [0.0, 0.0, 0.0],  # 0: off, unweighted
        [0.0, 1.5, 0.0],  # 1.5: off
        [0.0, 0.0, 0.9991],  # 0.9991: within
        [0.0, 0.5, 0.5015],  # 1.0015: off, if only just
        [0.0, 0.4985, 0.5],  # 0.9985: off, if only just
    ]
)
WEIGHTED_ROWS = [i for i in range(len(HAND_WEIGHTS)) if i != 5]


def reference_report(weights, tolerance=1e-3):
    sums = [math.fsum(row) for row in dense(weights)]
    deviations = [abs(s - 1.0) for s in sums]
    return (
        sum(1 for d in deviations if d > tolerance),
        max(deviations),
        sum(1 for s in sums if s == 0),
    )


@pytest.mark.parametrize("kind", ["dense", "csr", "coo"])
def test_weights_report_on_a_hand_made_rig(kind):
    weights = (
        HAND_WEIGHTS if kind == "dense" else getattr(scipy.sparse, f"{kind}_array")(HAND_WEIGHTS)
    )
    report = hand_rig(weights).weights_report()
    assert (report.rows_off, report.unweighted) == (6, 1)
    assert report.max_deviation == pytest.approx(1.0, abs=1e-12)  # the all-zero row
    rows_off, max_deviation, unweighted = reference_report(HAND_WEIGHTS)
    assert (report.rows_off, report.unweighted) == (rows_off, unweighted)
    assert report.max_deviation == pytest.approx(max_deviation, abs=1e-12)
    text = str(report)
    assert re.search(r"\b6\b", text) and re.search(r"\b10\b", text), text
    assert re.search(r"\b1 vert", text), text


def test_weights_report_largest_deviation_without_an_empty_row():
    weights = HAND_WEIGHTS[[0, 1, 3, 6]]  # sums 1, 1.0005, 1.002, 1.5
    report = hand_rig(weights).weights_report()
    assert (report.rows_off, report.unweighted) == (2, 0)
    assert report.max_deviation == pytest.approx(0.5, abs=1e-12)


def test_weights_report_of_clean_weights():
    weights = np.array([[0, 0.5, 0.5], [0, 0.2, 0.8], [0, 1, 0]])
    report = hand_rig(weights).weights_report()
    assert (report.rows_off, report.unweighted) == (0, 0)
    assert report.max_deviation < 1e-15


def test_weights_report_of_the_real_rigs(model_base):
    rig = load_rig(model_base)
    report = rig.weights_report()
    rows_off, max_deviation, unweighted = reference_report(rig.weights)
    assert (report.rows_off, report.unweighted) == (rows_off, unweighted) == (0, 0)
    assert report.max_deviation == pytest.approx(max_deviation, abs=1e-12)
    assert 1e-5 < report.max_deviation < 5e-4  # README: within about 4e-4


@pytest.mark.parametrize("kind", ["dense", "csr", "csc"])
def test_normalized_rows_sum_to_one_and_zero_rows_stay_zero(kind):
    weights = (
        HAND_WEIGHTS if kind == "dense" else getattr(scipy.sparse, f"{kind}_array")(HAND_WEIGHTS)
    )
    rig = hand_rig(weights)
    normal = rig.normalized()
    assert isinstance(normal, Rig)
    got = dense(normal.weights)
    sums = got.sum(axis=1)
    np.testing.assert_allclose(sums[WEIGHTED_ROWS], 1.0, atol=1e-12)
    np.testing.assert_array_equal(got[5], 0.0)
    # Proportions within each row are kept.
    for i in WEIGHTED_ROWS:
        np.testing.assert_allclose(got[i], HAND_WEIGHTS[i] / math.fsum(HAND_WEIGHTS[i]), atol=1e-15)
    np.testing.assert_array_equal(dense(rig.weights), HAND_WEIGHTS)  # the original untouched
    assert normal.weights_report().rows_off == 1  # only the empty row
    assert normal.skeleton is rig.skeleton or normal.skeleton == rig.skeleton
    np.testing.assert_array_equal(normal.mesh.vertices, rig.mesh.vertices)


def test_weights_are_kept_as_given():
    weights = scipy.sparse.csr_array(HAND_WEIGHTS)
    rig = hand_rig(weights)
    assert scipy.sparse.issparse(rig.weights)
    np.testing.assert_array_equal(dense(rig.weights), HAND_WEIGHTS)
    np.testing.assert_array_equal(dense(hand_rig(HAND_WEIGHTS).weights), HAND_WEIGHTS)


def test_building_a_rig_leaves_the_callers_sparse_matrix_alone():
    # Explicit zeros and unsorted indices: a rig's own compact copy must not edit these.
    data = np.array([0.0, 0.5, 0.5, 1.0])
    indices = np.array([2, 1, 0, 2])
    indptr = np.array([0, 3, 4])
    weights = scipy.sparse.csr_array((data.copy(), indices.copy(), indptr.copy()), shape=(2, 3))
    skel = Skeleton([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [-1, 0, 0])
    Rig(skel, Mesh(np.zeros((2, 3)), np.zeros((0, 3), int)), weights)
    np.testing.assert_array_equal(weights.data, data)
    np.testing.assert_array_equal(weights.indices, indices)
    np.testing.assert_array_equal(weights.indptr, indptr)


@pytest.mark.parametrize(
    "weights",
    [
        np.zeros((3, 3)),
        np.zeros((4, 2)),
        np.zeros(4),
        np.full((4, 3), -0.1),
        np.full((4, 3), np.nan),
        np.full((4, 3), np.inf),
        np.full((4, 3), 1e39),  # finite, but not as the kernel's float32
    ],
)
def test_rig_rejects_bad_weights(weights):
    skel = Skeleton([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [-1, 0, 0])
    with pytest.raises(ValueError):
        Rig(skel, Mesh(np.zeros((4, 3)), np.zeros((0, 3), int)), weights)


# --- RigFormatError ------------------------------------------------------------------


def test_rig_format_error_fields_and_message():
    with_line = RigFormatError("a/b.skel", 7, "bad thing")
    assert isinstance(with_line, ValueError)
    assert (with_line.path, with_line.line) == ("a/b.skel", 7)
    assert str(with_line).startswith("a/b.skel:7: ")
    assert "bad thing" in str(with_line)
    whole = RigFormatError("a/b.attach", None, "too short")
    assert whole.line is None
    assert str(whole).startswith("a/b.attach: ")
    assert "too short" in str(whole)


def test_rig_format_error_survives_pickling(tmp_path):
    error = RigFormatError(tmp_path / "x.obj", 3, "why")
    back = pickle.loads(pickle.dumps(error))
    assert (back.path, back.line, str(back)) == (str(tmp_path / "x.obj"), 3, str(error))


def test_sibling_files_are_found_whatever_their_case(tmp_path, models_dir):
    for suffix, stored in ((".skel", ".SKEL"), (".obj", ".Obj"), (".attach", ".ATTACH")):
        shutil.copy(models_dir / f"Model1{suffix}", tmp_path / f"Model1{stored}")
    rig = load_rig(tmp_path / "Model1.SKEL")
    assert rig.num_vertices == 13336 and rig.num_joints == 18


def test_coordinates_beyond_float32_are_a_format_error(tmp_path):
    (tmp_path / "r.skel").write_text("0 0 0 -1\n0 1 0 0\n")
    (tmp_path / "r.obj").write_text("v 1e39 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n")
    (tmp_path / "r.attach").write_text("1\n1\n1\n")
    with pytest.raises(RigFormatError) as caught:
        load_rig(tmp_path / "r")
    assert caught.value.path.endswith("r.obj") and "float32" in caught.value.reason


def test_a_tiny_negative_weight_is_refused(tmp_path):
    (tmp_path / "r.skel").write_text("0 0 0 -1\n0 1 0 0\n")
    (tmp_path / "r.obj").write_text("v 0 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n")
    weights = np.array([[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]])
    weights[1, 1] = -1e-50  # float32 would round it to -0.0
    skeleton = read_skel(tmp_path / "r.skel")
    with pytest.raises(ValueError, match="non-negative"):
        Rig(skeleton, read_obj(tmp_path / "r.obj"), weights)


@pytest.mark.parametrize("influences", [2, 4, 7])  # fixed4 and csr layouts
def test_weighted_joints_are_the_columns_holding_a_non_zero_weight(influences):
    rng = np.random.default_rng(influences)
    joints, vertices = 9, 40
    skeleton = Skeleton(rng.normal(size=(joints, 3)), [-1, *range(joints - 1)])
    weights = np.zeros((vertices, joints))
    for row in weights:
        row[rng.choice([0, 2, 3, 5, 8], size=min(influences, 5), replace=False)] = rng.random()
    mesh = Mesh(rng.normal(size=(vertices, 3)), np.zeros((0, 3), dtype=np.int64))
    rig = Rig(skeleton, mesh, weights)
    assert rig.skin_weights.layout == ("fixed4" if influences <= 4 else "csr")
    np.testing.assert_array_equal(rig.weighted_joints, (weights != 0).any(axis=0))
