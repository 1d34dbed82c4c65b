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


def csc_pattern(sparsity) -> sp.csc_matrix:
    """A CasADi sparsity as a scipy CSC matrix of ones."""
    row, col, shape = pattern_of(sparsity)
    return sp.csc_matrix((np.ones(row.size), row, col), shape=shape)


class Evaluator:
    """The NLP's functions with their time and count, and its bounds as arrays."""

    def __init__(self, nlp: NLP):
        self.nlp, fn = nlp, nlp.functions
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

    def values(self, z) -> tuple[float, np.ndarray]:
        """``(f, g)`` at ``z``; NaN where the evaluation fails."""
        t = time.perf_counter()
        self.count += 1
        try:
            f, g = self.fg(z)
            f, g = float(self.fg.dense(0, f)[0]), self.fg.dense(1, g)
        except RuntimeError:
            f, g = math.nan, np.full(self.m, math.nan)
        self.time += time.perf_counter() - t
        return f, g

    def derivatives(self, z) -> tuple[np.ndarray, sp.csc_matrix]:
        t = time.perf_counter()
        grad = self.grad_f.dense(1, self.grad_f(z)[1])
        jac = self.jac_g.csc(1, self.jac_g(z)[1])
        self.time += time.perf_counter() - t
        return grad, jac

    def hessian(self, z, lam_g) -> sp.csc_matrix:
        """The upper triangle of the Lagrangian's Hessian (objective weight 1)."""
        t = time.perf_counter()
        H = self.hess_lag.csc(0, self.hess_lag(z, 1.0, lam_g)[0])
        self.time += time.perf_counter() - t
        return H

    def violation(self, g) -> float:
        """``|c(z)|_1``: the l1 distance of ``g`` to its bounds."""
        return float(np.sum(np.maximum(self.lbg - g, 0.0) + np.maximum(g - self.ubg, 0.0)))

    def kkt(self, z, g, grad, J, lam_g, lam_x) -> KKTResiduals:
        return kkt_residuals(z, g, grad, J, lam_g, lam_x, self.lbz, self.ubz, self.lbg, self.ubg)

    def iterate(self, z, f, g, lam_g, lam_x) -> Iterate:
        """The iterate at an evaluated point: its derivatives and KKT residuals added."""
        grad, J = self.derivatives(z)
        return Iterate(z, f, g, grad, J, lam_g, lam_x, self.kkt(z, g, grad, J, lam_g, lam_x))

    def least_squares_multipliers(self, grad, J) -> np.ndarray:
        """``argmin |grad f + J' lam|`` (N&W Eq. 18.21), the usual first multiplier estimate."""
        from scipy.sparse.linalg import splu

        K = sp.csc_matrix(J @ J.T + 1e-8 * sp.identity(self.m))
        try:
            lam = splu(K).solve(-(J @ grad))
        except RuntimeError:
            return np.zeros(self.m)
        return lam if np.all(np.isfinite(lam)) else np.zeros(self.m)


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
