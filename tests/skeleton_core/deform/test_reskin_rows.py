"""A repair re-skins only its changed rows: ``Rig.with_weights(new, changed_rows)`` and
``PosedMesh.set_rig`` must give the points and normals of a full skin of the repaired rig
(the plain formulas of tests/reference.py), passing only those rows to the deformer."""

from __future__ import annotations

import numpy as np
import pytest
import reference as ref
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
    full = SkinWeights(result.weights)
    assert (spliced.layout, spliced.nnz, spliced.max_influences) == (
        full.layout,
        full.nnz,
        full.max_influences,
    )
    for name in ("table_offsets", "weights", "indptr", "row_sums"):
        a, b = getattr(spliced, name), getattr(full, name)
        if b is None:
            assert a is None
        else:
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name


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
