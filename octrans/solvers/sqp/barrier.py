"""The interior start: a vanishing log-barrier on the variable bounds, around the objective.

With :class:`Barrier` the first iterations minimise ``f - mu sum log(z - lbz) - mu sum
log(ubz - z)`` with the primal-dual barrier Hessian, bound multipliers, fraction-to-boundary
rule and superlinear decrease of ``mu`` of Wächter & Biegler (Math. Program. 106, 2006,
Eqs. 7, 12-16).  :class:`NoBarrier` is the same interface for the plain SQP (and for the
iterations after the barrier is dropped): every term zero, every step allowed.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from ..qp import INF
from .iterate import Evaluator

#: fraction to the boundary (W&B 2006, Eq. 15: tau_min = 0.99)
TAU = 0.99
#: IPOPT's bound push and bound fraction (W&B 2006, Eq. 16: kappa_1 = kappa_2 = 1e-2)
BOUND_PUSH = 1e-2
#: the bound multipliers stay within [mu / (K s), K mu / s] (W&B 2006, Eq. 16: kappa_Sigma = 1e10)
KAPPA_SIGMA = 1e10
#: barrier subproblem solved when its error is below KAPPA_EPS * mu (W&B 2006, Eq. 7: kappa_eps = 10)
KAPPA_EPS = 10.0
#: mu <- min(KAPPA_MU mu, mu ** THETA_MU) (W&B 2006, Eq. 7: kappa_mu = 0.2, theta_mu = 1.5)
KAPPA_MU, THETA_MU = 0.2, 1.5
#: below DROP * tol the barrier is dropped and the iteration is plain SQP
DROP = 0.1


def max_step(v, dv, tau: float = TAU) -> float:
    """Largest ``alpha <= 1`` with ``v + alpha dv >= (1 - tau) v`` for ``v > 0`` (W&B 2006, Eq. 15)."""
    neg = dv < 0
    return min(1.0, float(np.min(-tau * v[neg] / dv[neg]))) if neg.any() else 1.0


class NoBarrier:
    """No barrier: the objective as it is."""

    mu = 0.0
    on = False

    def value(self, z) -> float:
        return 0.0

    def gradient(self, z):
        return 0.0

    def with_hessian(self, H, z):
        """``H`` plus the barrier term's Hessian."""
        return H

    def step_bounds(self, z, lz, uz):
        """The QP's step bounds with the fraction to the boundary: unchanged."""
        return lz, uz

    def fraction_to_boundary(self, z, d) -> float:
        return 1.0

    def multipliers(self, lam_x, z_old, z_new):
        """The bound multipliers after a step: the QP's."""
        return lam_x

    def subproblem_solved(self, kkt, z) -> bool:
        return False


class Barrier(NoBarrier):
    """The log-barrier of the finite, unequal variable bounds with parameter ``mu``."""

    on = True

    def __init__(self, ev: Evaluator, mu: float):
        self.mu = float(mu)
        self.lbz, self.ubz = ev.lbz, ev.ubz
        self.blo = np.flatnonzero((ev.lbz > -INF) & (ev.lbz < ev.ubz))
        self.bhi = np.flatnonzero((ev.ubz < INF) & (ev.lbz < ev.ubz))
        self.zl = self.zu = np.zeros(0)

    def slacks(self, z):
        """Distances of ``z`` to its finite lower and upper bounds (``blo`` and ``bhi``)."""
        return z[self.blo] - self.lbz[self.blo], self.ubz[self.bhi] - z[self.bhi]

    def enter(self, z):
        """``z`` moved strictly inside its bounds (IPOPT's bound push, W&B 2006, Eq. 16), the bound
        multipliers started on the central path, ``z_L = mu / s_L``."""
        z = z.copy()
        width = self.ubz - self.lbz
        with np.errstate(invalid="ignore"):
            lo_push = np.minimum(BOUND_PUSH * np.maximum(1.0, np.abs(self.lbz)), BOUND_PUSH * width)
            hi_push = np.minimum(BOUND_PUSH * np.maximum(1.0, np.abs(self.ubz)), BOUND_PUSH * width)
        z[self.blo] = np.maximum(z[self.blo], self.lbz[self.blo] + lo_push[self.blo])
        z[self.bhi] = np.minimum(z[self.bhi], self.ubz[self.bhi] - hi_push[self.bhi])
        lo, hi = self.slacks(z)
        self.zl, self.zu = self.mu / lo, self.mu / hi
        return z

    def value(self, z) -> float:
        lo, hi = self.slacks(z)
        if np.any(lo <= 0) or np.any(hi <= 0):
            return math.inf
        return float(-self.mu * (np.sum(np.log(lo)) + np.sum(np.log(hi))))

    def gradient(self, z):
        """The gradient of :meth:`value`."""
        grad = np.zeros(z.size)
        lo, hi = self.slacks(z)
        grad[self.blo] -= self.mu / lo
        grad[self.bhi] += self.mu / hi
        return grad

    def hessian_diagonal(self, z):
        """The primal-dual barrier Hessian ``Z_L/S_L + Z_U/S_U`` (W&B 2006, Eq. 13), a diagonal."""
        diag = np.zeros(z.size)
        lo, hi = self.slacks(z)
        diag[self.blo] += self.zl / lo
        diag[self.bhi] += self.zu / hi
        return diag

    def with_hessian(self, H, z):
        return H + sp.diags(self.hessian_diagonal(z), format="csc")

    def step_bounds(self, z, lz, uz):
        """The fraction to the boundary as QP step bounds (W&B 2006, Eq. 15)."""
        lo, hi = self.slacks(z)
        lz, uz = lz.copy(), uz.copy()
        lz[self.blo] = np.maximum(lz[self.blo], -TAU * lo)
        uz[self.bhi] = np.minimum(uz[self.bhi], TAU * hi)
        return lz, uz

    def release_bounds(self, lz, uz, radius):
        """The step bounds without the fraction to the boundary (left to the line search): for a
        QP the fraction-to-boundary bounds made inconsistent."""
        lz, uz = lz.copy(), uz.copy()
        lz[self.blo], uz[self.bhi] = -radius, radius
        return lz, uz

    def fraction_to_boundary(self, z, d) -> float:
        """Largest ``alpha <= 1`` with ``z + alpha d`` at least ``1 - TAU`` of the way from each bound."""
        lo, hi = self.slacks(z)
        return min(max_step(lo, d[self.blo]), max_step(hi, -d[self.bhi]))

    def bound_multipliers(self) -> np.ndarray:
        lam = np.zeros(self.lbz.size)
        lam[self.blo] -= self.zl
        lam[self.bhi] += self.zu
        return lam

    def multipliers(self, lam_x, z_old, z_new):
        """The primal-dual step of ``z_L, z_U`` (W&B 2006, Eqs. 12, 15, 16); the bound multipliers
        of the step: the barrier's plus the QP's (of the fraction-to-boundary bounds)."""
        mu = self.mu
        dz = z_new - z_old
        lo, hi = self.slacks(z_old)
        dzl = mu / lo - self.zl - self.zl / lo * dz[self.blo]
        dzu = mu / hi - self.zu + self.zu / hi * dz[self.bhi]
        alpha = min(max_step(self.zl, dzl), max_step(self.zu, dzu))
        lo, hi = self.slacks(z_new)
        self.zl = np.clip(self.zl + alpha * dzl, mu / (KAPPA_SIGMA * lo), KAPPA_SIGMA * mu / lo)
        self.zu = np.clip(self.zu + alpha * dzu, mu / (KAPPA_SIGMA * hi), KAPPA_SIGMA * mu / hi)
        return lam_x + self.bound_multipliers()

    def complementarity(self, z) -> float:
        lo, hi = self.slacks(z)
        cl, cu = np.abs(self.zl * lo - self.mu), np.abs(self.zu * hi - self.mu)
        return float(max(np.max(cl, initial=0.0), np.max(cu, initial=0.0)))

    def subproblem_solved(self, kkt, z) -> bool:
        """The barrier problem's error below ``KAPPA_EPS mu`` (W&B 2006, Eq. 7)."""
        return max(kkt.primal, kkt.stationarity, self.complementarity(z)) <= KAPPA_EPS * self.mu

    def decreased(self, tol: float) -> NoBarrier:
        """This barrier with ``mu`` decreased superlinearly (W&B 2006, Eq. 7), or none once ``mu``
        is below ``DROP tol``."""
        self.mu = min(KAPPA_MU * self.mu, self.mu ** THETA_MU)
        return self if self.mu >= DROP * tol else NoBarrier()
