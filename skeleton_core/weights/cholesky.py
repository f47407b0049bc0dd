"""Sparse symmetric positive definite factorisations, factored once and solved for many
right-hand sides (bone heat's one system for every bone).

Two backends behind ``SymmetricFactor``:
- ``cholmod``: CHOLMOD's supernodal Cholesky (SuiteSparse, through scikit-sparse) with
  its AMD ordering; BLAS-3 throughout. At a million vertices it orders, factors and
  solves in about half the time of the other.
- ``superlu``: SciPy's SuperLU in symmetric mode without pivoting, after METIS's nested
  dissection (pymetis) or, without pymetis, SuperLU's own minimum degree; its L D L^T
  is swept for many columns at once by ``native.ldl_solve`` (SuperLU's own solve takes
  one column at a time, ten times slower at a million rows).

The default is CHOLMOD where scikit-sparse imports (it needs the SuiteSparse library),
else SuperLU; a system CHOLMOD finds not positive definite goes to SuperLU, which then
pivots.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from .. import native

BACKENDS = ("cholmod", "superlu")


def default_backend() -> str:
    """ "cholmod" when scikit-sparse's CHOLMOD imports, else "superlu"."""
    try:
        import sksparse.cholmod  # noqa: F401
    except ImportError:
        return "superlu"
    return "cholmod"


def fill_reducing_order(matrix: scipy.sparse.sparray) -> np.ndarray | None:
    """(n,) int64 order (new -> old) of the rows of a symmetric (n, n) ``matrix`` that
    keeps its Cholesky factor sparse: METIS's nested dissection (pymetis) of its graph;
    None without pymetis."""
    try:
        import pymetis
    except ImportError:  # then SuperLU's own minimum degree orders it
        return None
    graph = scipy.sparse.csr_array(matrix, copy=True)
    graph.setdiag(0)
    graph.eliminate_zeros()
    if graph.shape[0] < 2 or graph.nnz == 0:
        return np.arange(graph.shape[0], dtype=np.int64)
    order, _ = pymetis.nested_dissection(
        pymetis.CSRAdjacency(graph.indptr.astype(np.int64), graph.indices.astype(np.int64))
    )
    return np.asarray(order, dtype=np.int64)


class SymmetricFactor:
    """A sparse symmetric positive definite (n, n) ``system`` factored once; ``solve``
    takes (n, k) right-hand sides. backend: one of BACKENDS, default
    ``default_backend()``. progress: called with 0.5 once the system is ordered (a
    chance to cancel by raising), before the numeric factorisation."""

    def __init__(
        self,
        system: scipy.sparse.sparray,
        backend: str | None = None,
        progress: Callable[[float], None] | None = None,
    ) -> None:
        backend = default_backend() if backend is None else backend
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, not {backend!r}")
        self.backend = backend
        progress = progress or (lambda fraction: None)
        if backend == "cholmod":
            from sksparse.cholmod import CholmodNotPositiveDefiniteError

            try:
                self._solver = _Cholmod(system, progress)
                return
            except CholmodNotPositiveDefiniteError:  # rounding: SuperLU may pivot
                self.backend = backend = "superlu"
        self._solver = _SuperLU(system, progress)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """(n, k) float64: the system's solution for each of the (n, k) ``rhs`` columns."""
        return self._solver.solve(np.asarray(rhs, dtype=np.float64).reshape(self.size, -1))

    @property
    def size(self) -> int:
        return self._solver.size


class _Cholmod:
    """P S P^T = L L^T by CHOLMOD (supernodal, AMD order)."""

    def __init__(self, system: scipy.sparse.sparray, progress: Callable[[float], None]) -> None:
        from sksparse.cholmod import analyze

        matrix = scipy.sparse.csc_matrix(system, dtype=np.float64)
        self.size = matrix.shape[0]
        self._factor = analyze(matrix, mode="supernodal", ordering_method="amd")
        progress(0.5)
        self._factor.cholesky_inplace(matrix)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        # CHOLMOD's dense matrices are column-major: a C-ordered block would be copied.
        return self._factor.solve_A(np.asfortranarray(rhs))


class _SuperLU:
    """Pr S Pc = L U by SuperLU with U = D L^T (no pivot is needed: S is SPD)."""

    def __init__(self, system: scipy.sparse.sparray, progress: Callable[[float], None]) -> None:
        order = fill_reducing_order(system)
        if order is not None:
            system = system[order][:, order]
        progress(0.5)
        self.size = system.shape[0]
        factor = scipy.sparse.linalg.splu(
            scipy.sparse.csc_matrix(system),
            permc_spec="NATURAL" if order is not None else "MMD_AT_PLUS_A",
            diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )
        order = np.arange(system.shape[0]) if order is None else order
        self._pivoted = not np.array_equal(factor.perm_r, factor.perm_c)
        self._factor, self._order = factor, order
        if not self._pivoted:
            within = np.empty_like(factor.perm_r)
            within[factor.perm_r] = np.arange(len(within))
            self._gather = order[within]  # L's row j is the system's row _gather[j]
            lower = factor.L
            # As the kernel takes them, once: each solve sweeps L again.
            self._lower = tuple(
                np.ascontiguousarray(array, dtype=dtype)
                for array, dtype in (
                    (lower.indptr, np.int64),
                    (lower.indices, np.int64),
                    (lower.data, np.float64),
                )
            )
            self._diagonal = factor.U.diagonal()

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        solution = np.empty_like(rhs)
        if self._pivoted:  # never for an SPD system; SuperLU's solve then
            solution[self._order] = self._factor.solve(np.ascontiguousarray(rhs[self._order]))
            return solution
        swept = native.ldl_solve(
            *self._lower, self._diagonal, np.ascontiguousarray(rhs[self._gather])
        )
        solution[self._gather] = swept
        return solution
