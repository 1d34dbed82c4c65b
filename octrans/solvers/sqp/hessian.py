"""Hessian models of the SQP's QPs: the exact Lagrangian Hessian made positive definite, or a
quasi-Newton approximation that is positive definite by construction."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..convexify import Convexifier, Modification, symmetric_from_upper
from ..quasi_newton import DenseBFGS, PartitionedBFGS
from .iterate import Evaluator, Iterate, csc_pattern

#: a bound counts as active for the augmented-Lagrangian convexification within this relative gap
ACTIVE_GAP = 1e-9
#: ... and an inequality row with a multiplier within this one.  A curved row the last QP held
#: active ends O(|d|^2) off its bound after the step, so 1e-9 dropped it after any step longer
#: than ~3e-5: on the Alp rider (path rows ``|x|^2 >= p(t)``, HS 200 nodes) the rows left out
#: carried the negative curvature, and the shift that replaced them (tau ~ 2e-4 against a
#: smallest reduced curvature of ~8e-6) held the SQP to a linear crawl (233 iterations,
#: ``optimal_inaccurate``; now 39). 1e-3 is measured there (1e-6 kept the crawl: 184 iterations).
#: Where the convexified QP's own step is taken (the plain SQP) a row its solution leaves is
#: dropped again by ``steps.StepComputer.settled_convex_qp``; with face steps the step is the
#: exact QP's on the face OSQP proposes.
ACTIVE_ROW_GAP = 1e-3


def at_bounds(v: np.ndarray, lower: np.ndarray, upper: np.ndarray, gap: float) -> np.ndarray:
    """Where ``v`` is within the relative ``gap`` of its lower or upper bound."""
    with np.errstate(invalid="ignore"):
        return (v <= lower + gap * (1 + np.abs(lower))) | (v >= upper - gap * (1 + np.abs(upper)))


class HessianFailed(Exception):
    """NaN or inf in the Hessian, or no positive-definite modification found."""


class ExactHessian:
    """The exact Lagrangian Hessian (``exact``, for face steps) and its positive-definite
    modification for OSQP (``convexified``: :mod:`..convexify`)."""

    is_exact = True

    def __init__(self, ev: Evaluator):
        self.ev = ev
        # every row, not only the equalities: the convexification adds rho J'J over the active
        # inequality rows too (:meth:`convexified`), and a path inequality couples states that no
        # defect row does (Alp rider: y1 and y2 at one node; the QP's fixed pattern refused it)
        J = abs(ev.J_pattern)
        self.pattern = sp.triu(abs(symmetric_from_upper(ev.H_pattern)) + J.T @ J + sp.identity(ev.n), format="csc")
        self.convexify = Convexifier(ev.n, pattern=self.pattern)
        self.modifications = 0

    def exact(self, it: Iterate) -> tuple[sp.csc_matrix, float]:
        """The symmetric Hessian of the Lagrangian at ``it`` and its scale ``max(1, |H|_max)``."""
        H = self.ev.hessian(it.z, it.lam_g)
        if not np.all(np.isfinite(H.data)):
            raise HessianFailed("NaN or inf in the Lagrangian Hessian")
        H = self.ev.symmetric(H)
        return H, max(float(abs(H).max()) if H.nnz else 0.0, 1.0)

    def convexified(self, H, it: Iterate, active: tuple[np.ndarray, np.ndarray] | None = None
                    ) -> tuple[sp.csc_matrix, Modification]:
        """``H`` made positive definite, the augmented-Lagrangian rows being the equalities and
        the inequality rows and variable bounds active at the current multipliers (constant on
        the QP's face; the free-flying robot's thrust sums ``u1 + u2 <= 1`` are such rows), or
        the ``active = (bounds, rows)`` given."""
        ev = self.ev
        if active is None:
            act = np.flatnonzero((it.lam_x != 0) & at_bounds(it.z, ev.lbz, ev.ubz, ACTIVE_GAP))
            act_rows = np.flatnonzero(~ev.eq & (it.lam_g != 0) & at_bounds(it.g, ev.lbg, ev.ubg, ACTIVE_ROW_GAP))
        else:
            act, act_rows = active
        rows = [it.J[np.flatnonzero(ev.eq)]] if ev.eq.any() else []
        if act_rows.size:
            rows.append(it.J[act_rows])
        if act.size:
            rows.append(sp.csr_matrix((np.ones(act.size), (np.arange(act.size), act)), shape=(act.size, ev.n)))
        J_E = sp.vstack(rows, format="csr") if rows else None
        try:
            P, mod = self.convexify(H, J_E)
        except FloatingPointError as exc:
            raise HessianFailed(str(exc)) from exc
        mod.active_bounds, mod.active_rows = act, act_rows
        if mod.method != "none":
            self.modifications += 1
        return P, mod

    def update(self, *args):
        """Nothing to learn from a step."""


class QuasiNewtonHessian:
    """A damped BFGS matrix, dense or partitioned (:mod:`..quasi_newton`)."""

    is_exact = False

    def __init__(self, ev: Evaluator, kind: str, base_pattern: sp.csc_matrix):
        if kind == "bfgs":
            self.bfgs = DenseBFGS(ev.n)
        else:
            Hf = csc_pattern(ev.functions.hess_f_sparsity)
            dep = csc_pattern(ev.functions.jac_g_dependence)
            self.bfgs = PartitionedBFGS(ev.J_pattern, Hf, ev.n, J_dependence=dep)
        self.pattern = sp.triu(base_pattern + sp.triu(self.bfgs.pattern()), format="csc")
        self.modifications = 0

    def exact(self, it: Iterate):
        return None, 1.0

    def convexified(self, H, it: Iterate):
        return self.bfgs.matrix(), Modification("none")

    def update(self, old: Iterate, new: Iterate):
        self.bfgs.update(new.z - old.z, new.grad, old.grad, new.J, old.J, new.lam_g)


def hessian_model(ev: Evaluator, kind: str) -> ExactHessian | QuasiNewtonHessian:
    exact = ExactHessian(ev)
    return exact if kind == "exact" else QuasiNewtonHessian(ev, kind, exact.pattern)
