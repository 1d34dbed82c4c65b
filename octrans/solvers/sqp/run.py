"""One SQP solve: the main loop (Nocedal & Wright, Numerical Optimization, 2nd ed., Alg. 18.3)
over the parts of this package."""
from __future__ import annotations

import math
import time
from collections import Counter

import numpy as np

from ...nlp import NLP
from ...status import ADVICE, Status
from ..base import NLPResult
from .barrier import Barrier, NoBarrier
from .globalisation import FilterSearch, MeritSearch
from .hessian import hessian_model
from .iterate import Evaluator, Iterate
from .log import IterationLog
from .settings import SQPSettings
from .steps import Restored, Step, StepComputer, Stop
from .termination import STALL_ITERATIONS, Termination
from .trust import TrustBox

#: this many elastic iterations in a row: locally infeasible
ELASTIC_STREAK_MAX = 100

#: the failure message names inexact QPs when at least INACCURATE_SHARE of the last
#: INACCURATE_WINDOW iterations' QPs ended 'solved_inaccurate' (Goddard's rocket, HS 200: 18 of
#: the last 20 at its time limit)
INACCURATE_WINDOW, INACCURATE_SHARE = 10, 0.5

STATUS_MAP = {
    "converged": Status.OPTIMAL,
    "acceptable": Status.OPTIMAL_INACCURATE,
    "infeasible": Status.INFEASIBLE,
    "max_iterations": Status.MAX_ITERATIONS,
    "time_limit": Status.TIME_LIMIT,
    "line_search_failed": Status.NUMERICAL_ERROR,
    "nan_at_guess": Status.NUMERICAL_ERROR,
    "qp_failed": Status.NUMERICAL_ERROR,
    "hessian_failed": Status.NUMERICAL_ERROR,
    "barrier_restoration": Status.NUMERICAL_ERROR,
}

MESSAGES = {
    "converged": "SQP converged: scaled KKT residuals below tol",
    "acceptable": ("SQP stopped at an acceptable point (KKT residuals below acceptable_tol, not tol: "
                   "a stall, a limit or a failed line search)"),
    "infeasible": ("SQP converged to a point that locally minimises the constraint violation "
                   "(the linearised constraints cannot be satisfied)"),
    "max_iterations": "SQP reached max_iter",
    "time_limit": "SQP reached time_limit",
    "line_search_failed": "SQP line search failed: no step decreases the merit function",
    "nan_at_guess": "NaN or inf in the objective or constraints at the initial guess",
    "qp_failed": "the QP subproblem could not be solved",
    "hessian_failed": "NaN or inf in the Lagrangian Hessian",
    "barrier_restoration": "the interior start needed a feasibility restoration",
}


#: an objective whose gradient at the guess is everywhere below this is scaled up to gradient 1.
#: The batch reactor in 1e-6 mol/L with its yield given its scale (gradient 1e-6 on the scaled
#: variables) ended `optimal` 5.8 % short (trapezoidal) and `optimal_inaccurate` 0.5-4.8 % short,
#: the absolute tol meeting a reduced gradient that small (docs/solvers.md, session 30).  The
#: suite's and the tether's smallest nonzero gradients at their guesses are 3.4e-3 (an O(1)
#: integrand on 200 nodes), so none of them is scaled up
MIN_GRADIENT = 1e-4


def objective_scale(nlp: NLP, max_gradient: float) -> float:
    """The factor on the objective that brings its gradient at the guess down to at most
    ``max_gradient`` (IPOPT's gradient-based scaling, Wächter & Biegler 2006, Sec. 3.8;
    ``nlp_scaling_max_gradient``), or up to 1 where it is below :data:`MIN_GRADIENT`; 1 where it
    is in between, zero or not finite."""
    z0 = np.clip(np.asarray(nlp.z0, float), nlp.lbz, nlp.ubz)
    try:
        grad = np.asarray(nlp.functions.grad_f(z0)[1], float).ravel()
    except RuntimeError:
        return 1.0
    gmax = float(np.max(np.abs(grad), initial=0.0))
    if not math.isfinite(gmax) or gmax == 0.0:
        return 1.0
    if gmax < MIN_GRADIENT:
        return 1.0 / gmax
    return max_gradient / gmax if gmax > max_gradient else 1.0


class SQPRun:
    """One SQP solve of ``nlp`` with settings ``s`` (see :mod:`octrans.solvers.sqp`)."""

    def __init__(self, nlp: NLP, s: SQPSettings):
        self.nlp, self.s = nlp, s
        self.ev = Evaluator(nlp, objective_scale(nlp, s.max_gradient))
        self.ev.scale_rows(np.clip(np.asarray(nlp.z0, float), nlp.lbz, nlp.ubz), s.max_constraint_gradient)
        self.stats: Counter = Counter()
        self.hessian = hessian_model(self.ev, s.hessian)
        self.steps = StepComputer(self.ev, s, self.hessian, self.stats)
        self.trust = TrustBox(s.initial_radius)
        self.termination = Termination(s, self.ev)
        self.log = IterationLog(s.verbose)
        # a warm start (multipliers given) starts on the previous active set, not in the interior
        self.interior = s.interior_start and nlp.lam_g0 is None
        self.barrier = Barrier(self.ev, s.barrier_init) if self.interior else NoBarrier()
        self.dropped_at = -2  # the iteration at which the barrier went below 0.1 tol
        self.feasible_seen = False  # an iterate satisfied the constraints to tol

    def run(self) -> NLPResult:
        t_start = time.perf_counter()
        it = self.start()
        if not np.isfinite(it.f) or not np.all(np.isfinite(it.g)):
            return self.result(it, "nan_at_guess", 0, t_start, extra=self.nan_advice(it))
        search = self.globalisation(it)
        status, k = "max_iterations", 0
        self.log.header(self.ev.sigma, self.ev.scaled_row_count)
        for k in range(self.s.max_iter + 1):
            done = self.termination.check(it, k, self.barrier.on or self.dropped_at == k - 1)
            if done is not None:
                it, status = done, "converged"
                self.log.final(k, it, search.penalty * self.ev.violation(it.g))
                break
            if self.termination.converged is it and self.barrier.on:  # converged with the barrier
                self.drop_barrier(k, search)  # on: a few plain SQP steps on the true bounds finish
            self.feasible_seen = self.feasible_seen or self.ev.violation(it.g) <= self.s.tol
            status = self.stopped(k, t_start)
            if status is not None:
                break
            step = self.steps.compute(it, self.barrier, self.trust, t_start)
            if isinstance(step, Restored):
                it = step.iterate
                search.reset()
                continue
            if isinstance(step, Stop):
                it, status = step.iterate or it, step.status
                break
            trial, alpha_max = search.search(it, step, self.barrier)
            self.trust.after_search(trial is not None, trial.alpha if trial else 0.0, alpha_max, step.norm)
            self.steps.taken(step, trial is not None)
            if trial is None:
                status = self.rejected(it, step)
                if status is None:
                    continue
                break
            it = self.accept(it, trial, step)
            self.log.iteration(k, it, step, trial.alpha, search.penalty * self.ev.violation(it.g), self)
            if self.barrier.on and self.barrier.subproblem_solved(it.kkt, it.z):
                self.drop_barrier(k, search, decrease=True)
            if self.steps.elastic_streak > ELASTIC_STREAK_MAX:
                status = "infeasible"
                break
        it, status = self.termination.finish(it, status)
        return self.result(it, status, k, t_start)

    def stopped(self, k: int, t_start: float) -> str | None:
        """Why the iteration stops before step ``k``: a limit, or a stall among acceptable
        points on inexact QPs (:meth:`.termination.Termination.stalled`); None to go on."""
        if k == self.s.max_iter:
            return "max_iterations"
        if time.perf_counter() - t_start > self.s.time_limit:
            return "time_limit"
        return "stalled" if self.termination.stalled(k, self.log.unpolished(STALL_ITERATIONS)) else None

    def globalisation(self, it: Iterate) -> FilterSearch | MeritSearch:
        soc = self.s.second_order_correction
        if self.s.line_search == "filter":
            return FilterSearch(self.ev, self.steps, self.stats, self.ev.violation(it.g), soc)
        return MeritSearch(self.ev, self.steps, self.stats, soc)

    def drop_barrier(self, k: int, search, decrease: bool = False):
        """The barrier parameter decreased (W&B 2006, Eq. 7; the barrier gone below 0.1 tol), or
        the barrier dropped at once; the filter forgets the old barrier objective."""
        self.barrier = self.barrier.decreased(self.s.tol) if decrease else NoBarrier()
        search.reset()
        if decrease and not self.barrier.on:
            self.dropped_at = k

    def rejected(self, it: Iterate, step: Step) -> str | None:
        """After a failed line search: None to retry in a smaller trust box (or, in the smallest
        box at an infeasible point, after a restoration phase), else the status."""
        if self.trust.shrink(step.norm):
            self.stats["trust_region_reductions"] += 1
            return None
        if self.steps.request_restoration(it, self.s.tol):
            self.trust.reset()
            return None
        return "acceptable" if it.kkt.max <= self.s.acceptable_tol else "line_search_failed"

    def start(self) -> Iterate:
        """The guess (inside the bounds, strictly with the interior start) with least-squares
        multipliers, unless the given (warm-start) ones fit the problem better."""
        ev, nlp = self.ev, self.nlp
        z = np.clip(np.asarray(nlp.z0, float), ev.lbz, ev.ubz)
        if self.barrier.on:
            z = self.barrier.enter(z)
        lam_g = np.zeros(ev.m) if nlp.lam_g0 is None else ev.sigma * np.asarray(nlp.lam_g0, float) / ev.D
        lam_x = np.zeros(ev.n) if nlp.lam_x0 is None else ev.sigma * np.asarray(nlp.lam_x0, float)
        f, g = ev.values(z)
        if not (math.isfinite(f) and np.all(np.isfinite(g))):
            return Iterate(z, f, g, np.zeros(ev.n), None, lam_g, lam_x, None)
        it = ev.iterate(z, f, g, lam_g, lam_x)
        if ev.m:
            fresh = it.with_multipliers(ev, ev.least_squares_multipliers(it.grad, it.J), np.zeros(ev.n))
            if nlp.lam_g0 is None or fresh.kkt.max < it.kkt.max:  # after a change of the bounds the
                it = fresh  # given multipliers may fit worse than the least-squares estimate
        if self.steps.face_steps and self.barrier.on:
            # the interior start: no bound is active, so the first face step is on the empty
            # working set (the barrier's Newton step, as IPOPT's first), not OSQP's convexified
            # QP (librating tether, HS 400: 0.3 s of OSQP and the settled QP's polish saved)
            self.steps.y_last = np.zeros(ev.m + ev.n)
        if self.steps.face_steps and nlp.lam_g0 is not None:
            # a warm start: the first face step is on the active set of the multipliers kept
            self.steps.y_last = np.concatenate([it.lam_g, it.lam_x])
        return it

    def accept(self, it: Iterate, trial, step: Step) -> Iterate:
        """The trial point as the next iterate, with the QP's multipliers (and the barrier's)."""
        m = self.ev.m
        lam_x = self.barrier.multipliers(step.y[m:], it.z, trial.z)
        new = self.ev.iterate(trial.z, trial.f, trial.g, step.y[:m], lam_x)
        self.hessian.update(it, new)
        return new

    @staticmethod
    def nan_advice(it: Iterate) -> str:
        bad = np.flatnonzero(~np.isfinite(it.g))
        where = f" (constraint rows {bad[:5].tolist()}{'...' if bad.size > 5 else ''})" if bad.size else ""
        return (f"{where}; check that the dynamics are defined at the guess "
                "(division by zero, sqrt or log of a negative number) or give a better guess=")

    def inaccurate_qp_advice(self) -> str:
        """What to say when most of the last QPs were solved only inaccurately (and so the SQP's
        steps were inexact): the mark of a nearly degenerate QP, as on a singular arc."""
        recent = [q for q in self.log.history.get("qp_status", []) if q][-INACCURATE_WINDOW:]
        bad = sum(q == "solved_inaccurate" for q in recent)
        if len(recent) < INACCURATE_WINDOW // 2 or bad < INACCURATE_SHARE * len(recent):
            return ""
        return (f"; {bad} of the last {len(recent)} QPs were solved only inaccurately (OSQP "
                "'solved_inaccurate', not polished), as on a singular arc, where the QPs are "
                "nearly degenerate: solver='ipopt' handles these (its barrier gives the controls "
                "the curvature the QPs lack)")

    def result(self, it: Iterate, code: str, iterations: int, t_start: float, extra: str = "") -> NLPResult:
        if code == "infeasible" and self.feasible_seen:
            # a point satisfying the constraints was met: the problem is not infeasible, the
            # steps from here failed (Goddard's rocket, LGR 40 x 5: 'infeasible' at a violation of
            # 3e-5 after iterates feasible to 1e-9, its elastic QPs at |y| ~ 1e15)
            code = "qp_failed"
        status = STATUS_MAP[code]
        if code == "acceptable":
            extra += f" (KKT error {it.kkt.max:.1e}, tol {self.s.tol:.0e})"
        if status != Status.OPTIMAL:
            extra += self.inaccurate_qp_advice()
        wall = time.perf_counter() - t_start
        stats = {key: 0 for key in COUNTERS}
        stats.update(self.stats)
        stats.update({
            "evaluations": self.ev.count,
            "hessian_modifications": self.hessian.modifications,
            "solve_time": wall,
            "function_evaluation_time": self.ev.time,
            "qp_time": self.steps.qp.time,
            "hessian_modification_time": self.steps.hessian_time,
            "solver_internal_time": max(wall - self.ev.time, 0.0),
            "history": self.log.history,
            "kkt": it.kkt.as_dict() if it.kkt is not None else None,  # of the scaled problem
            "native_status": code,
            "preset": self.s.preset,
            "objective_scale": self.ev.sigma,
            "scaled_rows": self.ev.scaled_row_count,
        })
        sigma, D = self.ev.sigma, self.ev.D  # the problem as stated: objective, rows, multipliers unscaled
        return NLPResult(z=np.asarray(it.z, float), f=float(it.f) / sigma, g=np.asarray(it.g, float) / D,
                         lam_g=D * np.asarray(it.lam_g, float) / sigma, lam_x=np.asarray(it.lam_x, float) / sigma,
                         status=status,
                         message=f"SQP: {MESSAGES[code]}{extra}; {ADVICE[status]}", iterations=int(iterations),
                         native_status=code, stats=stats)


#: the counters every result reports (zero when nothing happened)
COUNTERS = ("qp_iterations", "warm_active_set_attempts", "warm_active_set_successes",
            "elastic_warm_active_set_attempts", "elastic_warm_active_set_successes", "restoration_steps",
            "restoration_gauss_newton", "restoration_curvature_steps", "restoration_corrections", "polish_successes",
            "polish_attempts", "backtracks",
            "second_order_corrections", "elastic_iterations", "hessian_modifications", "evaluations", "face_steps",
            "face_step_failures", "face_rejections", "face_start_rejections", "primal_face_steps",
            "primal_face_step_failures", "resettled_qps", "step_expansions")
