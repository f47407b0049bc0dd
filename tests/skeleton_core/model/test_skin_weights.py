"""Influences (per-vertex lists, as glTF stores them) bind like the (N, J) matrix they mean."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from skeleton_core import Influences, Mesh, Rig, Skeleton
from skeleton_core.model.skin_weights import SkinWeights


def matrix_of(joints: np.ndarray, weights: np.ndarray, num_joints: int) -> np.ndarray:
    """The (N, J) matrix the lists mean, summed entry by entry."""
    out = np.zeros((len(joints), num_joints))
    for i in range(len(joints)):
        for j, w in zip(joints[i], weights[i], strict=True):
            out[i, j] += w
    return out


@given(st.integers(0, 2**32 - 1), st.integers(1, 8))
def test_influences_skin_like_their_matrix(seed, width):
    rng = np.random.default_rng(seed)
    count, num_joints = 30, 5
    joints = rng.integers(0, num_joints, size=(count, width))
    weights = rng.random((count, width)) * (rng.random((count, width)) < 0.7)
    influences = Influences(joints, weights, num_joints)
    dense = matrix_of(joints, weights, num_joints)
    np.testing.assert_allclose(influences.to_csr().toarray(), dense)

    skeleton = Skeleton(rng.normal(size=(num_joints, 3)), [-1, 0, 1, 1, 3])
    mesh = Mesh(rng.normal(size=(count, 3)), [])
    angles = rng.uniform(-2, 2, size=(num_joints, 3))
    from_lists = Rig(skeleton, mesh, influences)
    from_matrix = Rig(skeleton, mesh, dense)
    np.testing.assert_allclose(from_lists.skin(angles), from_matrix.skin(angles), atol=1e-5)
    np.testing.assert_allclose(from_lists.skin_weights.row_sums, dense.sum(axis=1))
    np.testing.assert_allclose(from_lists.weights.toarray(), dense)
    moved = np.array([False, True, False, False, False])
    np.testing.assert_array_equal(
        from_lists.skin_weights.rows_using(moved), from_matrix.skin_weights.rows_using(moved)
    )


def test_up_to_four_influences_take_the_fixed_layout():
    weights = SkinWeights(Influences(np.array([[0, 1, 0]]), np.array([[0.5, 0.5, 0.0]]), 2))
    assert weights.layout == "fixed4" and weights.max_influences == 2 and weights.nnz == 2
    np.testing.assert_array_equal(weights.table_offsets, [[0, 16, 0, 0]])


@pytest.mark.parametrize(
    ("joints", "weights", "match"),
    [
        ([[0, 7]], [[0.5, 0.5]], "influence joints must lie in 0..1"),
        ([[0, 1]], [[0.5, -0.5]], "finite and non-negative"),
        ([[0, 1]], [[np.nan, 0.5]], "finite and non-negative"),
        ([[0, 1, 0, 1, 0]], [[0.1, 0.1, 0.1, 0.1, -1]], "finite and non-negative"),
        ([[0, 9, 0, 1, 0]], [[0.1, 0.1, 0.1, 0.1, 0.1]], "influence joints must lie"),
    ],
)
def test_bad_influences_are_refused(joints, weights, match):
    with pytest.raises(ValueError, match=match):
        SkinWeights(Influences(np.array(joints), np.array(weights), 2))


def test_a_padding_joint_index_is_ignored():
    # Zero weights are padding, whatever joint they name.
    influences = Influences(np.array([[1, 99], [-5, 0]]), np.array([[1.0, 0.0], [0.0, 0.5]]), 2)
    weights = SkinWeights(influences)
    np.testing.assert_array_equal(weights.table_offsets, [[16, 0, 0, 0], [0, 0, 0, 0]])
    np.testing.assert_array_equal(influences.to_csr().toarray(), [[0.0, 1.0], [0.5, 0.0]])


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.int64])
@pytest.mark.parametrize("width", [4, 6])
def test_joint_indices_of_any_integer_type_address_their_joint(dtype, width):
    # glTF stores JOINTS as unsigned bytes: 200 * 16 must not wrap in uint8.
    num_joints = 256
    joints = np.zeros((3, width), dtype=dtype)
    joints[:, 0] = [17, 200, 255]
    weights = np.zeros((3, width), dtype=np.float32)
    weights[:, 0] = 1.0
    skin_weights = SkinWeights(Influences(joints, weights, num_joints))
    dense = matrix_of(joints.astype(int), weights, num_joints)
    np.testing.assert_array_equal(
        skin_weights.table_offsets.reshape(-1)[skin_weights.weights.reshape(-1) > 0] // 16,
        [17, 200, 255],
    )
    np.testing.assert_array_equal(Influences(joints, weights, num_joints).to_csr().toarray(), dense)


@pytest.mark.parametrize("width", [0, 1, 3])
def test_fewer_than_four_influence_columns_are_padded(width):
    joints = np.ones((2, width), dtype=np.uint8)
    weights = np.full((2, width), 0.25, dtype=np.float32)
    skin_weights = SkinWeights(Influences(joints, weights, 2))
    assert skin_weights.table_offsets.shape == skin_weights.weights.shape == (2, 4)
    np.testing.assert_allclose(skin_weights.row_sums, [0.25 * width] * 2)
    assert skin_weights.max_influences == width and skin_weights.nnz == 2 * width


def test_a_rig_keeps_no_view_of_the_influence_arrays_it_was_given():
    # glTF influences are views of the whole file's bytes: binding must not keep them.
    import gc
    import weakref

    buffer = np.zeros(2 * 8, dtype=np.float32)
    joints = np.zeros((2, 4), dtype=np.uint8)
    weights = buffer[:8].reshape(2, 4)
    weights[:, 0] = 1.0
    alive = weakref.ref(buffer)
    skeleton = Skeleton(np.zeros((2, 3)), [-1, 0])
    rig = Rig(skeleton, Mesh(np.ones((2, 3)), []), Influences(joints, weights, 2))
    del buffer, weights
    gc.collect()
    assert alive() is None
    np.testing.assert_array_equal(rig.weights.toarray(), [[1.0, 0.0], [1.0, 0.0]])


def plain_layout(joints: np.ndarray, weights: np.ndarray) -> dict:
    """The layout read off the lists one influence at a time: each row's non-zero
    weights in column order as (16 * joint, float32 weight), their float64 sum in that
    order; the fixed layout (padded to 4) when no row has more than 4, else CSR rows."""
    rows = [
        [(16 * int(j), float(w)) for j, w in zip(js, ws, strict=True) if w != 0]
        for js, ws in zip(joints, weights, strict=True)
    ]
    sums = []
    for row in rows:
        total = 0.0
        for _, w in row:
            total += w
        sums.append(total)
    most = max((len(row) for row in rows), default=0)
    if most <= 4:
        padded = [row + [(0, 0.0)] * (4 - len(row)) for row in rows]
        offsets = [[o for o, _ in row] for row in padded]
        values = [[w for _, w in row] for row in padded]
        indptr = None
    else:
        offsets = [o for row in rows for o, _ in row]
        values = [w for row in rows for _, w in row]
        indptr = np.cumsum([0] + [len(row) for row in rows])
    return {
        "layout": "fixed4" if most <= 4 else "csr",
        "nnz": sum(len(row) for row in rows),
        "max_influences": most,
        "table_offsets": np.array(offsets, dtype=np.uint32).reshape(-1, 4 if most <= 4 else 1),
        "weights": np.array(values, dtype=np.float32),
        "row_sums": np.array(sums),
        "indptr": indptr,
    }


def general_path(influences: Influences, monkeypatch: pytest.MonkeyPatch) -> SkinWeights:
    """SkinWeights bound without the fast path for several sets (the CSR detour)."""
    with monkeypatch.context() as patch:
        patch.setattr(SkinWeights, "_compact_from_influences", lambda self, given: False)
        return SkinWeights(influences)


def assert_same_binding(ours: SkinWeights, theirs: SkinWeights) -> None:
    """Bit for bit: layout, counts and every array, dtype and shape included."""
    for name in ("layout", "shape", "nnz", "max_influences"):
        assert getattr(ours, name) == getattr(theirs, name), name
    for name in ("table_offsets", "weights", "row_sums", "indptr"):
        a, b = getattr(ours, name), getattr(theirs, name)
        if a is None or b is None:
            assert a is None and b is None, name
            continue
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), name


SET_JOINT_TYPES = [np.uint8, np.uint16, np.uint32, np.int64, np.int16]


@given(
    st.integers(0, 2**32 - 1),
    st.integers(2, 4),
    st.integers(0, 40),
    st.sampled_from(SET_JOINT_TYPES),
    st.sampled_from([np.float32, np.float64]),
    st.floats(0.0, 1.0),
)
def test_several_sets_bind_as_a_plain_reading_of_the_lists(
    seed, sets, count, joint_type, weight_type, kept
):
    rng = np.random.default_rng(seed)
    num_joints = 20
    joints = rng.integers(0, num_joints, size=(count, 4 * sets)).astype(joint_type)
    weights = rng.uniform(0.0, 1.0, size=(count, 4 * sets)) * (rng.random((count, 4 * sets)) < kept)
    weights = weights.astype(weight_type)
    padding = weights == 0
    joints[padding] = rng.integers(0, 127, size=int(padding.sum()))  # padding: any joint
    bound = SkinWeights(Influences(joints, weights, num_joints))
    expected = plain_layout(joints, weights)
    assert bound.shape == (count, num_joints)
    for name in ("layout", "nnz", "max_influences"):
        assert getattr(bound, name) == expected[name], name
    shape = (count, 4) if expected["layout"] == "fixed4" else (expected["nnz"],)
    assert bound.table_offsets.shape == bound.weights.shape == shape
    np.testing.assert_array_equal(
        bound.table_offsets.reshape(-1), expected["table_offsets"].reshape(-1)
    )
    np.testing.assert_array_equal(bound.weights.reshape(-1), expected["weights"].reshape(-1))
    assert bound.row_sums.tobytes() == expected["row_sums"].tobytes()
    if expected["indptr"] is None:
        assert bound.indptr is None
    else:
        np.testing.assert_array_equal(bound.indptr, expected["indptr"])


@pytest.mark.parametrize("sets", [2, 3])
@pytest.mark.parametrize("count", [50, 100_000])  # 100,000 rows: the kernels' threads share them
@pytest.mark.parametrize("layout", ["fixed4", "csr"])
def test_several_sets_bind_bit_for_bit_as_the_general_path(sets, count, layout, monkeypatch):
    rng = np.random.default_rng(count + sets)
    joints = rng.integers(0, 64, size=(count, 4 * sets)).astype(np.uint8)
    weights = (rng.random((count, 4 * sets)) * (rng.random((count, 4 * sets)) < 0.6)).astype(
        np.float32
    )
    if layout == "fixed4":  # at most 4 non-zero weights a row, anywhere in the sets
        keep = np.argsort(rng.random((count, 4 * sets)), axis=1)[:, :4]
        mask = np.zeros(weights.shape, dtype=bool)
        np.put_along_axis(mask, keep, True, axis=1)
        weights[~mask] = 0.0
    influences = Influences(joints, weights, 64)
    assert SkinWeights.__new__(SkinWeights)._compact_from_influences(influences)  # fast path
    ours = SkinWeights(influences)
    assert ours.layout == layout
    assert_same_binding(ours, general_path(influences, monkeypatch))
    strided = Influences(joints[::2], weights[::2].astype(np.float64), 64)  # other types
    assert_same_binding(SkinWeights(strided), general_path(strided, monkeypatch))


@pytest.mark.parametrize(
    ("joints", "weights", "match"),
    [
        ([[0, 7, 0, 1, 0]], [[0.1, 0.1, 0.1, 0.1, -1.0]], "influence joints must lie"),
        ([[0, 1, 0, 1, 0]], [[0.1, 0.1, 0.1, 0.1, np.inf]], "finite and non-negative"),
        ([[0, 1, 0, 1, 0]], [[0.1, 0.1, 0.1, 0.1, 1e39]], "within float32 range"),
    ],
)
def test_bad_sets_are_refused_as_the_general_path_refuses_them(joints, weights, match):
    # The general path's order: joints first, then finite and non-negative, then range.
    with pytest.raises(ValueError, match=match):
        SkinWeights(Influences(np.array(joints), np.array(weights), 2))
