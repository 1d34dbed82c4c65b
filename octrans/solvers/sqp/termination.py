"""When the SQP stops, and at which of the points it met."""
from __future__ import annotations

from .iterate import Evaluator, Iterate
from .settings import SQPSettings

#: after converging with the barrier on: up to this many plain SQP steps on the true bounds
#: (KKT residuals 1e-12 instead of the barrier's 1e-9: docs/solvers.md item 8)
STEPS_AFTER_BARRIER = 5
#: converged only just (above JUST * tol): up to this many more (superlinear) steps to land well
#: inside the tolerance (brachistochrone, trapezoidal 40: 5.4e-9 -> 1.6e-15 in one more)
STEPS_AFTER_JUST, JUST = 2, 0.1
#: the extra steps end early once they reduce the KKT error by this factor
IMPROVED = 0.1


class Termination:
    """The convergence test on the scaled KKT residuals, with the converged point kept while a
    few more steps may improve it, and the best acceptable point kept for an early stop.

    With the objective and rows scaled (:func:`.run.objective_scale`,
    :meth:`.iterate.Evaluator.scale_rows`) the test is IPOPT's: ``tol`` on the
    scaled problem, and the residuals of the problem as stated below ``acceptable_tol`` (IPOPT
    checks the unscaled problem against ``dual_inf_tol``, ``constr_viol_tol`` and
    ``compl_inf_tol``: Wächter & Biegler 2006, Sec. 3.8)."""

    def __init__(self, s: SQPSettings, ev: Evaluator):
        self.tol, self.acceptable_tol = s.tol, s.acceptable_tol
        self.ev = ev
        self.converged: Iterate | None = None  # the first point below tol, while extra steps run
        self.deadline = 0
        self.acceptable: Iterate | None = None

    def check(self, it: Iterate, k: int, barrier_recent: bool) -> Iterate | None:
        """The point to return as converged at iteration ``k``, or None to go on.
        ``barrier_recent``: the barrier is on, or was dropped at the last iteration; the caller
        drops it when this returns None with :attr:`converged` newly set."""
        kkt = it.kkt.max
        if self.converged is not None and (kkt < IMPROVED * self.converged.kkt.max or k >= self.deadline):
            return self.converged if kkt >= self.converged.kkt.max else it
        if kkt <= self.acceptable_tol:
            self.acceptable = it
        if kkt <= self.tol and self.converged is None and self.ev.unscaled_kkt(it).max <= self.acceptable_tol:
            if not (barrier_recent or (kkt > JUST * self.tol and k > 0)):
                return it
            self.converged = it
            self.deadline = k + (STEPS_AFTER_BARRIER if barrier_recent else STEPS_AFTER_JUST)
        return None

    def finish(self, it: Iterate, status: str) -> tuple[Iterate, str]:
        """The point and status to return after the iteration stopped with ``status``."""
        if status == "converged":
            return it, status
        if self.converged is not None:  # stopped during the extra steps: the converged point
            return self.converged, "converged"
        if status in ("max_iterations", "time_limit", "line_search_failed") and self.acceptable is not None \
                and self.acceptable.kkt.max < it.kkt.max:
            return self.acceptable, "acceptable"
        return it, status
