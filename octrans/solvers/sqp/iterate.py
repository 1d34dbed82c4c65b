"""The NLP as the SQP sees it (timed evaluations, bounds) and one iterate of the SQP."""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ...kkt import KKTResiduals, kkt_residuals
from ...nlp import NLP
from ...sparse import NumericFunction, pattern_of
from ..bordered import solve_normal_equations

#: the first multipliers' regularisation of ``J J'`` (absolute): dependent rows stay solvable
LEAST_SQUARES_DELTA = 1e-8


def csc_pattern(sparsity) -> sp.csc_matrix:
    """A CasADi sparsity as a scipy CSC matrix of ones."""
    row, col, shape = pattern_of(sparsity)
    return sp.csc_matrix((np.ones(row.size), row, col), shape=shape)


class Evaluator:
    """The NLP's functions with their time and count, and its bounds as arrays."""

    def __init__(self, nlp: NLP, objective_scale: float = 1.0):
        """``objective_scale``: the factor on the objective (and so on the multipliers) of the
        problem the SQP solves (:func:`.run.objective_scale`); the rows are scaled by
        :meth:`scale_rows`."""
        self.nlp, fn = nlp, nlp.functions
        self.sigma = objective_scale
        #: the factor on each constraint row (its multiplier is divided by it): :meth:`scale_rows`
        self.D = np.ones(nlp.m)
        self.functions = fn
        self.fg, self.grad_f, self.jac_g, self.hess_lag = (
            NumericFunction(f) for f in (fn.fg, fn.grad_f, fn.jac_g, fn.hess_lag))
        self.n, self.m = nlp.n, nlp.m
        self.lbz, self.ubz = np.asarray(nlp.lbz, float), np.asarray(nlp.ubz, float)
        self.lbg, self.ubg = np.asarray(nlp.lbg, float), np.asarray(nlp.ubg, float)
        self.eq = self.lbg == self.ubg
        self.J_pattern = csc_pattern(fn.jac_g_sparsity)
        self.H_pattern = csc_pattern(fn.hess_sparsity)
        self.time = 0.0
        self.count = 0
        self._A_layout = _stacked_with_identity(self.J_pattern)
        self._H_layout = _symmetric_layout(self.H_pattern)

    def qp_rows(self, J: sp.csc_matrix) -> sp.csc_matrix:
        """``[J; I]``: the QP's constraint rows (the linearised constraints, then the variable
        bounds), assembled on a layout computed once (``J`` has the Jacobian's pattern)."""
        indices, indptr, pos_J, _ = self._A_layout
        data = np.ones(indices.size)
        data[pos_J] = J.data
        return sp.csc_matrix((data, indices, indptr), shape=(self.m + self.n, self.n))

    def symmetric(self, upper: sp.csc_matrix) -> sp.csc_matrix:
        """The symmetric matrix whose upper triangle ``upper`` (the Hessian's pattern) is."""
        indices, indptr, source = self._H_layout
        return sp.csc_matrix((upper.data[source], indices, indptr), shape=upper.shape)

    def scale_rows(self, z0: np.ndarray, max_gradient: float) -> None:
        """Scale each constraint row whose gradient at ``z0`` exceeds ``max_gradient`` down to it
        (IPOPT's gradient-based scaling of the constraints, Wächter & Biegler 2006, Sec. 3.8).

        Bryson & Ho's orbit raising in SI units (``r`` ~ 6.8e6 m, ``mu`` = 3.986e14): the radial
        velocity's defect rows had gradients of 1.4e4 beside others of 3e-5, OSQP's QPs ended
        ``solved_inaccurate`` with multipliers of 1e7 ... 1e15, and the SQP ended ``infeasible``
        (LGL) and ``numerical_error`` (LG) where IPOPT solves every scheme in 10 iterations."""
        if not self.m:
            return
        try:
            J = self.jac_g.csc(0, self.jac_g(z0)[0]).tocsr()
        except RuntimeError:
            return
        if not np.all(np.isfinite(J.data)):  # (NaN at the guess: the run reports it)
            return
        largest = np.zeros(self.m)
        np.maximum.at(largest, np.repeat(np.arange(self.m), np.diff(J.indptr)), np.abs(J.data))
        if largest.max(initial=0.0) <= max_gradient:
            return
        self.D = np.where(largest > max_gradient, max_gradient / np.maximum(largest, 1e-300), 1.0)
        self.lbg, self.ubg = self.D * self.lbg, self.D * self.ubg

    def values(self, z) -> tuple[float, np.ndarray]:
        """``(f, g)`` at ``z``; NaN where the evaluation fails."""
        t = time.perf_counter()
        self.count += 1
        try:
            f, g = self.fg(z)
            f, g = self.sigma * float(self.fg.dense(0, f)[0]), self.D * self.fg.dense(1, g)
        except RuntimeError:
            f, g = math.nan, np.full(self.m, math.nan)
        self.time += time.perf_counter() - t
        return f, g

    def derivatives(self, z) -> tuple[np.ndarray, sp.csc_matrix]:
        t = time.perf_counter()
        grad = self.sigma * self.grad_f.dense(1, self.grad_f(z)[1])
        jac = self.jac_g.csc(0, self.jac_g(z)[0])
        jac.data *= self.D[jac.indices]
        self.time += time.perf_counter() - t
        return grad, jac

    def hessian(self, z, lam_g, objective: float = 1.0) -> sp.csc_matrix:
        """The upper triangle of the Lagrangian's Hessian (the objective weighted by ``objective``)."""
        t = time.perf_counter()
        H = self.hess_lag.csc(0, self.hess_lag(z, self.sigma * objective, self.D * lam_g)[0])
        self.time += time.perf_counter() - t
        return H

    def violation(self, g) -> float:
        """``|c(z)|_1``: the l1 distance of ``g`` to its bounds."""
        return float(np.sum(np.maximum(self.lbg - g, 0.0) + np.maximum(g - self.ubg, 0.0)))

    def kkt(self, z, g, grad, J, lam_g, lam_x) -> KKTResiduals:
        return kkt_residuals(z, g, grad, J, lam_g, lam_x, self.lbz, self.ubz, self.lbg, self.ubg)

    def unscaled_kkt(self, it: Iterate) -> KKTResiduals:
        """The KKT residuals of ``it`` for the problem as stated (objective and rows unscaled)."""
        rows_scaled = self.scaled_row_count > 0
        if self.sigma == 1.0 and not rows_scaled:
            return it.kkt
        s, D = self.sigma, self.D
        J = sp.diags(1.0 / D) @ it.J if rows_scaled else it.J
        return kkt_residuals(it.z, it.g / D, it.grad / s, J, D * it.lam_g / s, it.lam_x / s, self.lbz, self.ubz,
                             self.lbg / D, self.ubg / D)

    @property
    def scaled_row_count(self) -> int:
        """How many rows :meth:`scale_rows` scaled."""
        return int(np.count_nonzero(self.D != 1.0))

    def iterate(self, z, f, g, lam_g, lam_x) -> Iterate:
        """The iterate at an evaluated point: its derivatives and KKT residuals added."""
        grad, J = self.derivatives(z)
        return Iterate(z, f, g, grad, J, lam_g, lam_x, self.kkt(z, g, grad, J, lam_g, lam_x))

    def least_squares_multipliers(self, grad, J) -> np.ndarray:
        """``argmin |grad f + J' lam|`` (N&W Eq. 18.21), the usual first multiplier estimate, by
        the normal equations regularised by LEAST_SQUARES_DELTA; zeros where they cannot be
        solved.  Not :func:`..duals.augmented_least_squares`: the same estimate to rounding, but
        on the hypersensitive problem (HS 200) the SQP started from its rounding ended
        ``line_search_failed`` (tests/test_sqp.py), from this one ``optimal``."""
        try:
            lam = solve_normal_equations(J, -(J @ grad), LEAST_SQUARES_DELTA)
        except (RuntimeError, np.linalg.LinAlgError):
            return np.zeros(self.m)
        return lam if np.all(np.isfinite(lam)) else np.zeros(self.m)


def _stacked_with_identity(J: sp.csc_matrix):
    """The CSC layout of ``[J; I]`` (``indices, indptr``) and where ``J``'s and ``I``'s entries go."""
    m, n = J.shape
    J = sp.csc_matrix(J)
    counts = np.diff(J.indptr) + 1
    indptr = np.concatenate([[0], np.cumsum(counts)])
    pos_I = indptr[1:] - 1  # each column's identity entry comes last (row m + c)
    pos_J = np.delete(np.arange(indptr[-1]), pos_I)
    indices = np.empty(indptr[-1], dtype=np.int32)
    indices[pos_J] = J.indices
    indices[pos_I] = m + np.arange(n)
    return indices, indptr, pos_J, pos_I


def _symmetric_layout(U: sp.csc_matrix):
    """The CSC layout of the symmetric matrix with upper triangle ``U`` and, for each of its
    entries, the entry of ``U`` it takes its value from."""
    U = sp.csc_matrix(U)
    rows = U.indices
    cols = np.repeat(np.arange(U.shape[1]), np.diff(U.indptr))
    k = np.arange(rows.size)
    off = rows != cols
    full = sp.csc_matrix((np.concatenate([k, k[off]]) + 1.0, (np.concatenate([rows, cols[off]]),
                                                              np.concatenate([cols, rows[off]]))), shape=U.shape)
    full.sort_indices()
    return full.indices, full.indptr, full.data.astype(np.int64) - 1


@dataclass(frozen=True)
class Iterate:
    """A point of the SQP with everything the step and the convergence test need.  Never
    changed in place, so an iterate kept (the best one so far) stays what it was."""

    z: np.ndarray
    f: float
    g: np.ndarray
    grad: np.ndarray
    J: sp.csc_matrix
    lam_g: np.ndarray
    lam_x: np.ndarray
    kkt: KKTResiduals = field(repr=False)

    def with_multipliers(self, ev: Evaluator, lam_g, lam_x) -> Iterate:
        return Iterate(self.z, self.f, self.g, self.grad, self.J, lam_g, lam_x,
                       ev.kkt(self.z, self.g, self.grad, self.J, lam_g, lam_x))
