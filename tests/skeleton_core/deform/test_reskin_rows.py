"""A repair re-skins only its changed rows: ``Rig.with_weights(new, changed_rows)`` and
``PosedMesh.set_rig`` must give the points and normals of a full skin of the repaired rig
(the plain formulas of tests/reference.py), passing only those rows to the deformer."""

from __future__ import annotations

import numpy as np
import pytest
import reference as ref
import scipy.sparse
from tube_rigs import chain_rig

from skeleton_core import PosedMesh, VertexNormals
from skeleton_core.model.skin_weights import SkinWeights
from skeleton_core.weights import limit_total, smooth


def _dense(weights) -> np.ndarray:
    return weights.toarray() if hasattr(weights, "toarray") else np.asarray(weights)


def _posed(rig, method: str, pose: np.ndarray) -> PosedMesh:
    points = np.empty((rig.num_vertices, 3), dtype=np.float32)
    posed = PosedMesh(rig, points, np.empty_like(points), method=method)
    posed.update(rig.skeleton.world_transforms(pose))
    return posed


def _bent_pose(rig) -> np.ndarray:
    pose = np.zeros((rig.num_joints, 3))
    pose[rig.num_joints // 2] = [0.2, 0.1, 0.7]
    pose[1] = [0.0, 0.3, 0.0]
    return pose


def _reference_points(rig, method: str, pose: np.ndarray) -> np.ndarray:
    """The repaired rig skinned by the formula, every vertex, in float64."""
    matrices = rig.skinning_matrices(rig.skeleton.world_transforms(pose))
    vertices, weights = rig.mesh.vertices, _dense(rig.weights)
    if method == "lbs":
        return ref.skin_with_matrices(vertices, weights, matrices)
    if method == "dqs":
        return ref.dqs_skin(vertices, weights, matrices)
    centres = ref.cor_centres(vertices, rig.mesh.faces, weights)
    return ref.cor_skin(vertices, weights, matrices, centres)


@pytest.mark.parametrize("method", ["lbs", "dqs", "cor"])
@pytest.mark.parametrize("influences", [4, 6])  # the fixed and the CSR layout
def test_reskinned_rows_equal_a_full_skin_of_the_repaired_rig(method, influences):
    side = 8 if method == "cor" else 16
    rig = chain_rig(num_joints=10, side=side, influences=influences)
    pose = _bent_pose(rig)
    posed = _posed(rig, method, pose)
    band = np.arange(rig.num_vertices // 3, rig.num_vertices // 2)
    result = smooth(rig.weights, rig, 2, vertices=band)
    assert 0 < len(result.changed) < rig.num_vertices
    after = rig.with_weights(result.weights, changed_rows=result.changed)
    np.testing.assert_array_equal(after.changed_rows(rig), result.changed)
    np.testing.assert_array_equal(rig.changed_rows(after), result.changed)  # an undo's
    skinned = posed.set_rig(after, after.changed_rows(rig))
    # CoR's centres weigh every triangle: new weights move every vertex there.
    assert skinned == (rig.num_vertices if method == "cor" else len(result.changed))
    expected = _reference_points(after, method, pose)
    np.testing.assert_allclose(posed.points, expected, atol=2e-5)
    normals = VertexNormals(rig.mesh.faces, rig.num_vertices).compute(posed.points)
    np.testing.assert_allclose(posed.normals, normals, atol=1e-6)


class _Counting:
    """A deformer that records the rows it is asked to skin."""

    def __init__(self, deformer) -> None:
        self.inner, self.rows = deformer, []
        self.rest_points, self.per_row = deformer.rest_points, deformer.per_row

    def deform(self, matrices, out, rows=None) -> None:
        self.rows.append(None if rows is None else np.array(rows))
        self.inner.deform(matrices, out, rows)


def test_only_the_changed_rows_reach_the_deformer():
    rig = chain_rig(num_joints=10, side=20, influences=4)
    pose = _bent_pose(rig)
    posed = _posed(rig, "lbs", pose)
    result = smooth(rig.weights, rig, 1, vertices=np.arange(40, 90))
    after = rig.with_weights(result.weights, changed_rows=result.changed)
    counting = _Counting(after.deformer("lbs"))
    after._deformers["lbs"] = counting
    posed.set_rig(after, after.changed_rows(rig))
    assert len(counting.rows) == 1
    np.testing.assert_array_equal(counting.rows[0], result.changed)
    assert len(counting.rows[0]) < rig.num_vertices // 4


def test_weights_of_unknown_kinship_are_skinned_whole():
    rig = chain_rig(num_joints=10, side=12, influences=4)
    posed = _posed(rig, "lbs", _bent_pose(rig))
    other = rig.with_weights(limit_total(rig.weights, 2).weights)  # no changed rows given
    assert other.changed_rows(rig) is None
    assert posed.set_rig(other, other.changed_rows(rig)) == rig.num_vertices
    np.testing.assert_allclose(
        posed.points, _reference_points(other, "lbs", _bent_pose(rig)), atol=2e-5
    )


@pytest.mark.parametrize("influences,keep", [(4, 3), (6, 5), (6, 4), (4, 4)])
def test_rebinding_rows_is_a_full_bind_bit_for_bit(influences, keep):
    rig = chain_rig(num_joints=10, side=16, influences=influences)
    rows = np.arange(rig.num_vertices // 4, rig.num_vertices // 2)
    result = limit_total(rig.weights, keep, vertices=rows)
    spliced = rig.skin_weights.with_rows(result.weights, result.changed)
    _same_arrays(spliced, SkinWeights(result.weights))


@pytest.mark.parametrize("influences", [4, 6])  # the fixed and the CSR layout
def test_rebinding_rows_of_the_same_joints_shares_the_arrays_they_leave(influences):
    """Rows whose weights change but not their joints (a brush stroke inside a joint's
    reach): bit for bit a full bind, sharing the read-only joint offsets (and row
    pointers) with the layout before instead of copying them."""
    rig = chain_rig(num_joints=10, side=16, influences=influences)
    rows = np.arange(rig.num_vertices // 4, rig.num_vertices // 2)
    weights = _dense(rig.weights).copy()
    weights[rows] *= 0.5
    before = rig.skin_weights
    spliced = before.with_rows(weights, rows)
    full = SkinWeights(weights)
    for name in ("table_offsets", "weights", "indptr", "row_sums"):
        a, b = getattr(spliced, name), getattr(full, name)
        if b is None:
            assert a is None
        else:
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name
    assert spliced.table_offsets is before.table_offsets
    assert spliced.indptr is before.indptr  # None in the fixed layout
    assert spliced.weights is not before.weights and not spliced.weights.flags.writeable


def test_dominant_joints_follow_the_changed_rows():
    rig = chain_rig(num_joints=10, side=16, influences=6)
    assert rig.dominant_joints is not None  # computed before the repair, then carried
    result = limit_total(rig.weights, 1, vertices=np.arange(0, 100))
    after = rig.with_weights(result.weights, changed_rows=result.changed)
    np.testing.assert_array_equal(after.dominant_joints, np.argmax(_dense(after.weights), axis=1))


# --- layouts whose rebound rows are kept apart (not laid out yet) --------------------


def _same_arrays(layout, full) -> None:
    """The arrays, row sums and counts of ``layout`` are ``full``'s, bit for bit."""
    assert (layout.layout, layout.nnz, layout.max_influences) == (
        full.layout,
        full.nnz,
        full.max_influences,
    )
    for name in ("table_offsets", "weights", "indptr", "row_sums"):
        a, b = getattr(layout, name), getattr(full, name)
        assert (a is None) if b is None else (a.dtype == b.dtype and a.tobytes() == b.tobytes())


def _lbs_points(weights, rig, pose, rows=None, out=None) -> np.ndarray:
    from skeleton_core.deform.lbs import LinearBlendSkinning

    deformer = LinearBlendSkinning(rig.rest_points, rig.mesh.faces, weights)
    out = np.zeros((rig.num_vertices, 3), dtype=np.float32) if out is None else out
    deformer.deform(rig.skinning_matrices(rig.skeleton.world_transforms(pose)), out, rows)
    return out


@pytest.mark.parametrize("influences", [4, 6])  # the fixed and the CSR layout
def test_a_layout_keeping_its_rows_apart_skins_and_counts_as_a_full_bind(influences):
    rig = chain_rig(num_joints=10, side=16, influences=influences)
    rows = np.arange(rig.num_vertices // 3, rig.num_vertices // 3 + 30)
    result = limit_total(rig.weights, influences - 1, vertices=rows)
    patched = rig.skin_weights.with_rows(result.weights, result.changed)
    full = SkinWeights(result.weights)
    assert patched.patch is not None and patched.patch.base is rig.skin_weights
    pose = _bent_pose(rig)
    some = np.arange(0, rig.num_vertices, 3)  # inside the rebound rows and out
    for asked in (result.changed, some, result.changed[::2]):
        expected = _lbs_points(full, rig, pose, asked)
        assert _lbs_points(patched, rig, pose, asked).tobytes() == expected.tobytes()
    joints = np.zeros(rig.num_joints, dtype=bool)
    joints[[2, 5]] = True
    assert np.array_equal(patched.rows_using(joints), full.rows_using(joints))
    assert np.array_equal(patched.row_counts(), full.row_counts())
    assert patched.row_sums.tobytes() == full.row_sums.tobytes()
    assert patched.max_influences == full.max_influences and patched.nnz == full.nnz
    assert patched.patch is not None  # all of that without laying it out
    # A pass over every row lays it out first: the arrays of a full bind.
    assert _lbs_points(patched, rig, pose).tobytes() == _lbs_points(full, rig, pose).tobytes()
    assert patched.patch is None
    _same_arrays(patched, full)


def test_rows_rebound_again_join_those_kept_apart():
    rig = chain_rig(num_joints=10, side=16, influences=6)
    first = np.arange(40, 70)
    weights = _dense(rig.weights).copy()
    weights[first] *= 0.5
    once = rig.skin_weights.with_rows(weights, first)
    second = np.arange(60, 90)
    weights[second] *= 0.25
    twice = once.with_rows(weights, second)
    assert twice.patch.base is rig.skin_weights  # not a patch of a patch
    assert np.array_equal(twice.patch.rows, np.arange(40, 90))
    _same_arrays(twice, SkinWeights(weights))


@pytest.mark.parametrize("wide_rows", [(5, 9), ()])
def test_rebinding_the_only_wide_rows_changes_the_layout(wide_rows):
    """A CSR layout whose rows of more than 4 influences are all rebound with fewer
    binds as the fixed layout; a fixed one given a fifth influence as CSR (as a full
    bind would)."""
    rig = chain_rig(num_joints=10, side=16, influences=4)
    weights = _dense(rig.weights).copy()
    rows = np.array([5, 9, 40])
    weights[list(wide_rows)] = 0.1  # every joint: ten influences
    layout = SkinWeights(weights)
    assert layout.layout == ("csr" if wide_rows else "fixed4")
    new = weights.copy()
    new[rows] = _dense(rig.weights)[rows]  # four influences again
    if not wide_rows:
        new[40] = 0.1
    rebound = layout.with_rows(new, rows)
    _same_arrays(rebound, SkinWeights(new))
    assert rebound.layout == ("fixed4" if wide_rows else "csr")


def test_showing_the_rig_before_restores_its_skin_and_arrays_bit_for_bit():
    """Repaint then undo on a posed skin: the rig before is shown again, its weights and
    kernels' arrays never written, the points and normals those of before."""
    from skeleton_core.model.edited_weights import EditedWeights

    rig = chain_rig(num_joints=10, side=16, influences=6)
    posed = _posed(rig, "lbs", _bent_pose(rig))
    points, normals = posed.points.copy(), posed.normals.copy()
    layout = rig.skin_weights
    arrays = [a.tobytes() for a in (layout.table_offsets, layout.weights, layout.indptr)]
    matrix = rig.weights
    stored = [a.tobytes() for a in (matrix.indptr, matrix.indices, matrix.data)]
    rows = np.arange(50, 80)
    new = _dense(rig.weights)[rows] * 0.5
    new[:, 0] += 0.3  # a joint these rows had no weight on: their entries grow
    replacement = scipy.sparse.csr_array(new)
    edited = EditedWeights(matrix, rows, replacement.indptr, replacement.indices, replacement.data)
    after = rig.with_weights(edited, changed_rows=rows)
    posed.set_rig(after, after.changed_rows(rig))
    assert after.edited_weights is edited  # not built as one matrix
    assert not np.array_equal(posed.points, points)
    posed.set_rig(rig, rig.changed_rows(after))
    assert posed.points.tobytes() == points.tobytes()
    assert posed.normals.tobytes() == normals.tobytes()
    assert [a.tobytes() for a in (layout.table_offsets, layout.weights, layout.indptr)] == arrays
    assert [a.tobytes() for a in (matrix.indptr, matrix.indices, matrix.data)] == stored
    np.testing.assert_array_equal(after.weights.toarray()[rows], new)
