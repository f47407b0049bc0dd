"""EditedWeights (a matrix with some rows replaced, kept apart) against dense references:
the matrix it builds, its rows, a column, replacing rows again, the rows that differ,
and the compiled row passes' checks. The base is never written."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse

from skeleton_core import native
from skeleton_core.model.edited_weights import EditedWeights, differing_rows

N, J = 40, 7


def random_weights(seed: int, rows: int = N, zeros: float = 0.5) -> np.ndarray:
    rng = np.random.default_rng(seed)
    weights = rng.uniform(0.1, 1.0, (rows, J))
    weights[rng.uniform(size=weights.shape) < zeros] = 0
    weights[rows // 2 : rows // 2 + 1] = 0  # an empty row
    return weights


def parts(dense: np.ndarray):
    """CSR parts (indptr, indices, data) of dense rows."""
    csr = scipy.sparse.csr_array(dense)
    return csr.indptr, csr.indices, csr.data


def edit(base: np.ndarray, rows, seed: int):
    """(EditedWeights over the CSR of ``base`` with ``rows`` replaced by random rows, the
    dense reference, the base CSR)."""
    matrix = scipy.sparse.csr_array(base)
    replacement = random_weights(seed, len(rows))
    expected = base.copy()
    expected[rows] = replacement
    return EditedWeights(matrix, rows, *parts(replacement)), expected, matrix


def snapshot(matrix) -> list[bytes]:
    return [matrix.indptr.tobytes(), matrix.indices.tobytes(), matrix.data.tobytes()]


@pytest.mark.parametrize("rows", [[], [0], [3, 4, 5, 20, N - 1], list(range(0, N, 2))])
def test_the_matrix_built_is_the_base_with_the_rows_replaced(rows):
    base = random_weights(0)
    edited, expected, matrix = edit(base, np.array(rows, dtype=np.int64), 1)
    before = snapshot(matrix)
    built = edited.to_csr()
    assert np.array_equal(built.toarray(), expected)
    assert built.has_canonical_format and not np.any(built.data == 0)
    assert edited.nnz == built.nnz == np.count_nonzero(expected)
    assert edited.to_csr() is built  # kept
    for name in ("indptr", "indices", "data"):
        assert not np.shares_memory(getattr(built, name), getattr(matrix, name))
    assert snapshot(matrix) == before  # the base, bit for bit


def test_rows_and_a_column_read_the_replaced_rows_and_the_base():
    base = random_weights(2)
    rows = np.array([1, 2, 9, 30], dtype=np.int64)
    edited, expected, _ = edit(base, rows, 3)
    for asked in ([9, 0, 30, 31, 1], rows, []):
        asked = np.array(asked, dtype=np.int64)
        part = edited.rows_of(asked)
        assert part.shape == (len(asked), J)
        assert np.array_equal(part.toarray(), expected[asked])
    for joint in range(J):
        assert np.array_equal(edited.column(joint), expected[:, joint])


def test_replacing_rows_again_merges_them_on_the_same_base():
    base = random_weights(4)
    edited, expected, matrix = edit(base, np.array([2, 5, 11, 12]), 5)
    again = np.array([0, 5, 12, 39], dtype=np.int64)  # two replaced before, two not
    replacement = random_weights(6, len(again))
    expected[again] = replacement
    merged = edited.replaced(again, *parts(replacement))
    assert merged.base is matrix
    assert np.array_equal(merged.rows, [0, 2, 5, 11, 12, 39])
    assert np.array_equal(merged.to_csr().toarray(), expected)


def test_differing_rows_compare_counts_columns_and_values():
    base = random_weights(7)
    matrix = scipy.sparse.csr_array(base)
    changed = base.copy()
    changed[3, np.flatnonzero(changed[3])[0]] *= 0.5  # a value
    changed[8] = 0  # entries gone
    changed[8, 2] = 1.0
    changed[20] = np.roll(changed[20], 1)  # columns moved
    rows = np.array([3, 8, 20], dtype=np.int64)
    edited = EditedWeights(matrix, rows, *parts(changed[rows]))
    every = np.arange(N, dtype=np.int64)
    expected = every[np.any(changed != base, axis=1)]
    assert np.array_equal(differing_rows(edited, matrix, every), expected)
    assert np.array_equal(differing_rows(matrix, edited, every), expected)
    assert len(differing_rows(edited, edited, every)) == 0


def test_int32_and_int64_base_indices_read_alike():
    base = random_weights(8)
    wide = scipy.sparse.csr_array(base)
    wide.indptr, wide.indices = wide.indptr.astype(np.int64), wide.indices.astype(np.int64)
    narrow = scipy.sparse.csr_array(base)
    narrow.indptr, narrow.indices = narrow.indptr.astype(np.int32), narrow.indices.astype(np.int32)
    rows = np.arange(N, dtype=np.int64)
    for matrix in (wide, narrow):
        assert np.array_equal(EditedWeights(matrix).rows_of(rows).toarray(), base)


def test_the_row_passes_refuse_bad_patches_and_rows():
    matrix = scipy.sparse.csr_array(random_weights(9))
    good = EditedWeights(matrix, np.array([4, 2]), *parts(random_weights(10, 2)))
    with pytest.raises(ValueError, match="patch rows must increase"):
        native.edited_rows(good.buffers(), np.array([0]))
    with pytest.raises(IndexError):
        native.edited_rows(EditedWeights(matrix).buffers(), np.array([N]))
    locks = np.zeros(J - 1, dtype=bool)  # too few joints for the columns
    with pytest.raises(IndexError, match="column"):
        native.paint_sums(0, locks, EditedWeights(matrix).buffers(), np.arange(N))
