"""A sparse LU for matrices with a few dense rows and columns (bordered systems).

A free final time (or any parameter) is a column of the Jacobian with an entry in every row, so
the KKT and least-squares systems of such problems have one dense row and column.  SuperLU
orders columns for the pattern of ``K'K``, which that row makes dense, and its partial pivoting
reaches for the dense row wherever the constraint block's diagonal is small: on the shuttle
re-entry (Hermite-Simpson, 200 nodes, a 2743 x 2743 KKT matrix with 70,201 entries) the factors
held 2.9 million entries and took 300 ms, against 115,000 entries and 23 ms without the final
time's row and column.

:class:`BorderedLU` splits the dense rows and columns off, factorises the sparse rest ``B`` by
SuperLU and eliminates the border by its Schur complement ``S = D - R B^{-1} C`` (Golub & Van
Loan, *Matrix Computations*, 4th ed., Sec. 3.2.11 and 4.5; Duff, Erisman & Reid, *Direct Methods
for Sparse Matrices*, 2nd ed., Sec. 7.10, the bordered block form).  Where ``B`` is singular but
``K`` is not, the plain SuperLU of ``K`` is used (:func:`factorise`).
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
from scipy.sparse.linalg import splu

#: a row or column is dense with more entries than DENSE_FACTOR times the median count and
#: than DENSE_MIN (the shuttle's KKT matrix: 37 entries in its fullest sparse column, 2734 in the
#: final time's)
DENSE_FACTOR, DENSE_MIN = 10.0, 50
#: at most this many dense rows/columns are split off (each costs one solve with ``B``); more,
#: and the matrix is not a sparse one with a border
BORDER_MAX = 20
#: a Schur complement whose smallest LU pivot is below this share of its largest: ``B`` was
#: near singular, and the plain LU of ``K`` is used instead
SCHUR_RCOND_MIN = 1e-14


def _dense(counts: np.ndarray) -> np.ndarray:
    """The indices whose entry count is above DENSE_FACTOR times the median and DENSE_MIN;
    empty if there are more than BORDER_MAX of them."""
    limit = max(DENSE_MIN, DENSE_FACTOR * float(np.median(counts)) if counts.size else 0.0)
    dense = np.flatnonzero(counts > limit)
    return dense if dense.size <= BORDER_MAX else dense[:0]


def dense_indices(K: sp.csc_matrix) -> np.ndarray:
    """The rows/columns of square ``K`` with many more entries than the median, as one index
    set (a dense column and its row, in a symmetric matrix)."""
    return _dense(np.maximum(np.diff(K.indptr), np.bincount(K.indices, minlength=K.shape[0])))


def dense_columns(M: sp.csc_matrix) -> np.ndarray:
    """The columns of ``M`` with many more entries than the median."""
    return _dense(np.diff(M.indptr))


class BorderedLU:
    """``K = [[B, C], [R, D]]`` (after a symmetric permutation putting the dense indices last)
    solved by a SuperLU of ``B`` and the dense Schur complement of ``D``.  Raises RuntimeError
    where ``B`` is singular or the complement ill-conditioned."""

    def __init__(self, K: sp.csc_matrix, dense: np.ndarray):
        N = K.shape[0]
        self.dense = dense
        self.sparse = np.setdiff1d(np.arange(N), dense)
        Kr = sp.csr_matrix(K)
        top, bottom = Kr[self.sparse], Kr[dense]
        self.lu = splu(sp.csc_matrix(top[:, self.sparse]))
        C = top[:, dense].toarray()
        self.R = sp.csr_matrix(bottom[:, self.sparse])
        self.BinvC = self.lu.solve(C)
        S = bottom[:, dense].toarray() - self.R @ self.BinvC
        self.schur = la.lu_factor(S, check_finite=False)
        diag = np.abs(np.diag(self.schur[0]))
        if not (np.all(np.isfinite(diag)) and diag.min(initial=np.inf) > SCHUR_RCOND_MIN * max(diag.max(initial=0.0), 1e-300)):
            raise RuntimeError("the Schur complement of the dense border is singular")

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        r1, r2 = rhs[self.sparse], rhs[self.dense]
        y1 = self.lu.solve(r1)
        x2 = la.lu_solve(self.schur, r2 - self.R @ y1, check_finite=False)
        x = np.empty_like(rhs, dtype=float)
        x[self.sparse] = y1 - self.BinvC @ x2
        x[self.dense] = x2
        return x


def factorise(K: sp.spmatrix):
    """An LU of square sparse ``K`` with a ``solve(rhs)`` method: :class:`BorderedLU` where ``K``
    has a few dense rows/columns and its sparse part is non-singular, else SuperLU of ``K``
    (which raises RuntimeError for an exactly singular ``K``)."""
    K = sp.csc_matrix(K)
    dense = dense_indices(K)
    if dense.size:
        try:
            return BorderedLU(K, dense)
        except RuntimeError:
            pass
    return splu(K)


def solve_normal_equations(J: sp.spmatrix, rhs: np.ndarray, delta: float) -> np.ndarray:
    """``(J J' + delta I)^{-1} rhs``.  Dense columns ``U`` of ``J`` (a free final time's) would
    fill ``J J'`` in completely; they enter as the low-rank term of ``A + U U'``, ``A = J_s J_s' +
    delta I`` over the other columns, by the Sherman-Morrison-Woodbury formula (Golub & Van
    Loan, Sec. 2.1.4).  Raises RuntimeError where a factorisation fails."""
    J = sp.csc_matrix(J)
    dense = dense_columns(J)
    keep = np.setdiff1d(np.arange(J.shape[1]), dense)
    Js = J[:, keep] if dense.size else J
    lu = splu(sp.csc_matrix(Js @ Js.T + delta * sp.identity(J.shape[0])))
    x = lu.solve(rhs)
    if not dense.size:
        return x
    U = J[:, dense].toarray()
    AinvU = lu.solve(U)
    small = np.eye(dense.size) + U.T @ AinvU
    return x - AinvU @ np.linalg.solve(small, U.T @ x)
