"""When the SQP stops, and at which of the points it met."""
from __future__ import annotations

import math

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
#: this many consecutive iterates below ``acceptable_tol``, the KKT error not reduced by
#: IMPROVED among them and at least STALL_UNPOLISHED of their QPs solved by OSQP alone (not
#: polished), is a stall: the SQP stops at the last of them (IPOPT's ``acceptable_iter`` = 15,
#: Wächter & Biegler 2006, Sec. 3.8, with a progress test added so that a slow linear convergence
#: is not cut short, and the inexact QPs so that only a stall at the QPs' own accuracy is).
#: Measured on the tumour problem (trapezoidal 200, from the propagated guess): KKT 1e-8 ... 5e-6
#: from iteration 31 to the limit at 300, most QPs unpolished on the singular arc.  Without the
#: QP test, the hang glider (LGR 40 x 5) and catalyst mixing (LG 40 x 5), whose QPs are polished,
#: were cut at 115 and 46 iterations, short of convergence at 149 and 106 (docs/solvers.md,
#: session 30)
STALL_ITERATIONS, STALL_UNPOLISHED = 15, 0.5


class Termination:
    """The convergence test on the scaled KKT residuals, with the converged point kept while a
    few more steps may improve it, and the last acceptable point kept for a stop at a limit (or
    after a stall, :meth:`stalled`, at the last of its acceptable points).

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
        self.acceptable: Iterate | None = None  # the last point below acceptable_tol
        self.acceptable_since: int | None = None  # start of the current run of acceptable points
        self.improved_at = 0  # the run's start, or its last iteration that cut the KKT error by IMPROVED
        self.improved_kkt = math.inf  # the KKT error there

    def check(self, it: Iterate, k: int, barrier_recent: bool) -> Iterate | None:
        """The point to return as converged at iteration ``k``, or None to go on.
        ``barrier_recent``: the barrier is on, or was dropped at the last iteration; the caller
        drops it when this returns None with :attr:`converged` newly set."""
        kkt = it.kkt.max
        if self.converged is not None and (kkt < IMPROVED * self.converged.kkt.max or k >= self.deadline):
            return self.converged if kkt >= self.converged.kkt.max else it
        self.note_acceptable(it, k, barrier_recent)
        if kkt <= self.tol and self.converged is None and self.ev.unscaled_kkt(it).max <= self.acceptable_tol:
            if not (barrier_recent or (kkt > JUST * self.tol and k > 0)):
                return it
            self.converged = it
            self.deadline = k + (STEPS_AFTER_BARRIER if barrier_recent else STEPS_AFTER_JUST)
        return None

    def note_acceptable(self, it: Iterate, k: int, barrier_recent: bool):
        """Keep the last point below ``acceptable_tol``, and the run of them with the progress in
        it (not with the barrier on: its subproblem's points are not the problem's)."""
        kkt = it.kkt.max
        if kkt <= self.acceptable_tol:
            self.acceptable = it
        if kkt > self.acceptable_tol or barrier_recent:
            self.acceptable_since = None
            return
        if self.acceptable_since is None or kkt < IMPROVED * self.improved_kkt:
            self.improved_at, self.improved_kkt = k, kkt  # a run's progress is measured from its start
        if self.acceptable_since is None:
            self.acceptable_since = k

    def stalled(self, k: int, unpolished: int) -> bool:
        """The last :data:`STALL_ITERATIONS` iterates acceptable, none cutting the KKT error by
        :data:`IMPROVED`, ``unpolished`` of their QPs (OSQP's solutions alone) at least
        :data:`STALL_UNPOLISHED` of them, and no converged point awaiting its extra steps."""
        return self.converged is None and self.acceptable_since is not None \
            and k - self.acceptable_since >= STALL_ITERATIONS and k - self.improved_at >= STALL_ITERATIONS \
            and unpolished >= STALL_UNPOLISHED * STALL_ITERATIONS

    def finish(self, it: Iterate, status: str) -> tuple[Iterate, str]:
        """The point and status to return after the iteration stopped with ``status``."""
        if status == "converged":
            return it, status
        if self.converged is not None:  # stopped during the extra steps: the converged point
            return self.converged, "converged"
        if status == "stalled":  # every point of the stall acceptable: the last
            return it, "acceptable"
        if status in ("max_iterations", "time_limit", "line_search_failed") and self.acceptable is not None \
                and self.acceptable.kkt.max <= it.kkt.max:
            return self.acceptable, "acceptable"
        return it, status
