"""The SQP step: the QP at an iterate, then (when it fails) a restoration phase or elastic mode.

:meth:`StepComputer.compute` returns a :class:`Step`, a :class:`Restored` iterate (the
restoration phase moved the point: start the iteration again there) or a :class:`Stop`."""
from __future__ import annotations

import math
import sys
import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..convexify import Modification
from ..qp import QPResult, primal_dual_active_set
from .barrier import NoBarrier
from .hessian import ExactHessian, HessianFailed, QuasiNewtonHessian, at_bounds
from .iterate import Evaluator, Iterate
from .qpsolve import DIRECT_FACE_BUDGET, QPSolver
from .restoration import irreducible, least_violation, restore
from .settings import SQPSettings
from .trust import TrustBox

#: QP multipliers beyond this (relative to |grad f|) mean an inconsistent linearisation
Y_BIG = 1e6
#: a convexification shift above this (relative to |H|) makes the plain SQP try the inertia-
#: corrected KKT step on OSQP's face first, with up to KKT_TRIES modifications (x100 each)
LARGE_SHIFT, KKT_TRIES = 1e-2, 12
#: a row or bound active at the QP's solution within this relative gap (its rho term is exact)
STILL_ACTIVE = 1e-12
#: re-solves of a convexified QP whose solution left augmented-Lagrangian rows.  Measured: with 1
#: the tumour problem (trapezoidal 200 nodes) reached 300 iterations, the first re-solve leaving
#: other bounds, with 2 it converges in 40; orbit raising with LGR took 30 with 1, 39 with 2
RESETTLE = 2
#: restoration phases per solve
MAX_RESTORATIONS = 3
#: a QP that fails in a small trust box is left to elastic mode (the box may be what makes it
#: inconsistent), but after this many elastic steps in a row to a restoration phase
#: (hypersensitive, HS 200 nodes: 100 elastic steps with |y| ~ 1e15, then "infeasible")
ELASTIC_PATIENCE = 10
#: the elastic weight starts at ELASTIC_WEIGHT |grad f| and grows by 10 to at most ELASTIC_WEIGHT_MAX
ELASTIC_WEIGHT, ELASTIC_WEIGHT_MAX = 100.0, 1e8
#: Byrd, Nocedal & Waltz (2008) steering: the step must achieve this share of the possible
#: reduction of the linearised infeasibility, else the weight grows
STEERING_SHARE = 0.1


@dataclass
class QPData:
    """The QP at an iterate: ``min 1/2 d'P d + q'd`` s.t. ``l <= A d <= u`` (``A = [J; I]``),
    ``lz <= d <= uz`` the variable bounds within the trust box and the fraction to the boundary."""

    q: np.ndarray
    A: sp.csc_matrix
    l: np.ndarray
    u: np.ndarray
    lz: np.ndarray
    uz: np.ndarray
    eps: float  # the QP tolerance, tied to the KKT error (inexact SQP)
    gmax: float  # max(1, |grad f|)
    H: sp.csc_matrix | None = None  # the exact Hessian (+ barrier, + proximal term)
    h_scale: float = 1.0


@dataclass
class Step:
    """A QP step ``d`` with the QP's multipliers ``y`` (``[lam_g, lam_x]``)."""

    d: np.ndarray
    y: np.ndarray
    qp: QPResult
    P: sp.csc_matrix  # the QP's Hessian (convexified, or exact on a face step)
    data: QPData
    modification: Modification = field(default_factory=Modification)
    #: the face step on the last QP's active set, without OSQP: P is the exact Hessian on that
    #: face (not for OSQP, so its second-order correction is by the active-set method too)
    direct: bool = False
    elastic: bool = False

    @property
    def norm(self) -> float:
        return float(np.max(np.abs(self.d), initial=0.0))


@dataclass
class Restored:
    """The restoration phase moved the iterate."""

    iterate: Iterate


@dataclass
class Stop:
    """No step: the solve ends with this native status (and, for ``infeasible``, at ``iterate``)."""

    status: str
    iterate: Iterate | None = None


class StepComputer:
    """QP (face step on the last active set, else the convexified QP and face steps on its
    active set) -> restoration -> elastic mode."""

    def __init__(self, ev: Evaluator, s: SQPSettings, hessian: ExactHessian | QuasiNewtonHessian, stats: Counter):
        self.ev, self.s, self.hessian, self.stats = ev, s, hessian, stats
        self.qp = QPSolver(s, hessian.pattern, ev.J_pattern, stats)
        self.face_steps = s.face_step and hessian.is_exact
        self.y_last = None  # the last QP's multipliers: their active set seeds the next face step
        self.d_last = None
        self.skip_direct = False  # the last direct face step was rejected by the line search
        self.restorations = 0
        self.restore_first = False  # the last line search failed in the smallest box, infeasible
        self.elastic_weight = ELASTIC_WEIGHT
        self.elastic_streak = 0
        self.hessian_time = 0.0

    # -- the QP at an iterate ---------------------------------------------------------------
    def qp_data(self, it: Iterate, barrier: NoBarrier, trust: TrustBox) -> QPData:
        ev = self.ev
        q = it.grad + barrier.gradient(it.z)
        A = ev.qp_rows(it.J)
        lz, uz = barrier.step_bounds(it.z, np.maximum(ev.lbz - it.z, -trust.radius),
                                     np.minimum(ev.ubz - it.z, trust.radius))
        l = np.concatenate([ev.lbg - it.g, lz])
        u = np.concatenate([ev.ubg - it.g, uz])
        eps = float(np.clip(0.01 * it.kkt.max, 1e-10, 1e-4))
        gmax = max(1.0, float(np.max(np.abs(it.grad), initial=0.0)))
        return QPData(q, A, l, u, lz, uz, eps, gmax)

    def compute(self, it: Iterate, barrier: NoBarrier, trust: TrustBox, t_start: float):
        """The step at ``it``: a :class:`Step`, a :class:`Restored` iterate or a :class:`Stop`."""
        pending = self.pending_restoration(it, barrier, t_start)
        if pending is not None:
            return pending
        t = time.perf_counter()
        data = self.qp_data(it, barrier, trust)
        try:
            H, data.h_scale = self.hessian.exact(it)
        except HessianFailed:
            return Stop("hessian_failed")
        if H is not None:
            H = barrier.with_hessian(H, it.z)
            data.H = H + trust.mu * sp.identity(self.ev.n, format="csc")
        direct = self.direct_face_step(data)
        if direct is not None:
            self.hessian_time += time.perf_counter() - t
            self.elastic_streak = 0
            return direct
        try:
            P, mod = self.hessian.convexified(H, it)
        except HessianFailed:
            return Stop("hessian_failed")
        P = P + trust.mu * sp.identity(self.ev.n, format="csc")
        self.hessian_time += time.perf_counter() - t
        step = self.convex_step(it, data, P, mod, barrier, trust)
        if step.qp.ok and self.ymax(step.qp) <= Y_BIG * data.gmax:
            self.elastic_streak = 0
            return step
        if self.ev.violation(it.g) > self.s.tol and self.restorations < MAX_RESTORATIONS \
                and (trust.radius >= min(1.0, trust.radius0) or self.elastic_streak >= ELASTIC_PATIENCE):
            self.log(f"restoration phase: QP {step.qp.status}, |y| = {self.ymax(step.qp):.1e}")
            outcome = self.restoration(it, barrier, t_start)
            if outcome is not None:
                return outcome
        self.log(f"elastic mode: QP {step.qp.status}, |y| = {self.ymax(step.qp):.1e}")
        if not self.s.elastic:
            return Stop("qp_failed")
        outcome = self.elastic_step(it, data, P)
        if isinstance(outcome, Stop) and outcome.status == "infeasible" and self.restorations < MAX_RESTORATIONS \
                and not (barrier.on and self.s.fallback):
            # the linearisation cannot reduce the violation here: a restoration phase decides
            # (a small trust box kept it from running above; hypersensitive, HS 200 nodes: it
            # reaches a feasible point where elastic mode had ended 'infeasible')
            return self.restoration(it, barrier, t_start) or outcome
        return outcome

    def direct_face_step(self, data: QPData) -> Step | None:
        """The face step on the active set of the last QP, corrected by the polish with the exact
        Hessian: where the active set settles this is the whole QP solve (no convexification)."""
        if not (self.s.polish and self.face_steps and self.y_last is not None and not self.skip_direct):
            return None
        x0 = self.d_last if self.d_last is not None else np.zeros(self.ev.n)
        qp = self.qp.face_step(data.H, data.q, data.A, data.l, data.u, x0, self.y_last, data.h_scale, tries=1,
                               budget=DIRECT_FACE_BUDGET)
        if qp is None:
            return None
        return Step(qp.x, qp.y, qp, data.H, data, direct=True)

    def convex_step(self, it, data: QPData, P, mod: Modification, barrier, trust) -> Step:
        """The QP with the convexified ``P`` by OSQP; with face steps, OSQP only proposes the
        active set and the face step (primal-dual, else primal from the polished convexified
        solution) solves the exact QP on it."""
        y0 = np.concatenate([it.lam_g, it.lam_x])
        face_first = self.face_steps and self.s.polish
        qp, P, mod = self.settled_convex_qp(it, data, P, mod, y0, barrier, trust, polish=not face_first)
        if not face_first and qp.ok and mod.method == "shift" and mod.shift > LARGE_SHIFT * data.h_scale \
                and self.hessian.is_exact and self.s.polish:
            # the shift that makes H + rho J'J positive definite damps the step; the KKT system of
            # OSQP's face needs only its reduced Hessian positive definite: the smallest delta
            # (up to that shift) with the right inertia, as in IPOPT's inertia correction
            kkt_step = self.qp.face_step(data.H, data.q, data.A, data.l, data.u, qp.x, qp.y, data.h_scale,
                                         tries=KKT_TRIES, delta_max=mod.shift)
            if kkt_step is None and qp.info.get("by") == "active_set_polish" \
                    and it.kkt.primal <= self.s.acceptable_tol:
                # the primal-dual iteration cycles on near-vertex faces (COPS' robot arm, LGR 40 x 5:
                # 32 of its KKT steps unsettled, the shift of 0.1 then damping every step, 164
                # iterations); the primal one from the polished solution does not (15 iterations).
                # Near feasibility only: far from it the damped step is the safer one (the
                # brachistochrone, LGR 40 x 5: one primal KKT step at a violation of 0.4 took the
                # solve 15 -> 29 iterations)
                kkt_step = self.qp.face_step(data.H, data.q, data.A, data.l, data.u, qp.x, qp.y, data.h_scale,
                                             tries=KKT_TRIES, delta_max=mod.shift, primal=True)
            if kkt_step is not None:
                return Step(kkt_step.x, kkt_step.y, kkt_step, P, data, mod)
        if face_first and qp.ok:
            exact = self.qp.face_step(data.H, data.q, data.A, data.l, data.u, qp.x, qp.y, data.h_scale)
            if exact is None:
                qp = self.convex_qp(it, data, P, mod, y0, barrier, trust, polish=True, resume=True)
                if qp.ok and qp.info.get("by") == "active_set_polish":
                    # the convexified QP's solution, polished by ours (so feasible to 1e-9, not just
                    # to OSQP's tolerance), starts the primal active-set method on the exact QP:
                    # what still works where the primal-dual steps cycle
                    exact = self.qp.face_step(data.H, data.q, data.A, data.l, data.u, qp.x, qp.y, data.h_scale,
                                              primal=True)
            if exact is not None:  # (its line search and correction work with the convexified P)
                return Step(exact.x, exact.y, exact, P, data, mod)
        return Step(qp.x, qp.y, qp, P, data, mod)

    def convex_qp(self, it, data: QPData, P, mod: Modification, y0, barrier, trust, polish: bool,
                  resume: bool = False) -> QPResult:
        """The convexified QP (+ polish), with the multipliers of the unmodified QP.  ``resume``:
        OSQP goes on from its own last iterate (the proposal of the same QP that came just before),
        not from the last step and ``y0``."""
        m = self.ev.m
        res = self.qp.on_active_set(P, data.q, data.A, data.l, data.u, y0, m) if polish else None
        if res is None:
            x_start, y_start = (None, None) if resume else (self.d_last, y0)
            res = self.qp.solve(P, data.q, data.A, data.l, data.u, x_start, y_start, data.eps, polish=polish,
                                bound_rows=m)
        if barrier.on and ((not res.ok) or self.ymax(res) > Y_BIG * data.gmax):
            # the fraction-to-boundary bounds made the linearisation inconsistent: leave the
            # barrier bounds to the barrier and the line search's fraction to the boundary
            data.lz, data.uz = barrier.release_bounds(data.lz, data.uz, trust.radius)
            data.l, data.u = np.concatenate([data.l[:m], data.lz]), np.concatenate([data.u[:m], data.uz])
            res = self.qp.solve(P, data.q, data.A, data.l, data.u, self.d_last, y0, data.eps, polish=polish,
                                bound_rows=m)
        if res.ok and mod.rho:
            self.undo_rho(res, mod, it.J, data)
        return res

    def settled_convex_qp(self, it, data: QPData, P, mod: Modification, y0, barrier, trust, polish: bool):
        """:meth:`convex_qp` and its ``(result, P, modification)``, solved again (up to
        RESETTLE times) without the augmented-Lagrangian rows the solution left: their term
        ``rho J_i'J_i`` damps the step off them and is no multiplier's, so it stays in the next
        iterate's stationarity.  (The tumour problem, trapezoidal 200 nodes: 45 of 366 bounds
        left with rho = 3e4 put 6.9e-6 there, every other iteration, for 150 iterations.)"""
        qp = self.convex_qp(it, data, P, mod, y0, barrier, trust, polish)
        for _ in range(RESETTLE if polish else 0):  # (unpolished, OSQP only proposes an active set)
            if not (qp.ok and mod.rho and data.H is not None):
                break
            bounds, rows = self.still_active(qp, mod, it.J @ qp.x, data)
            if bounds.size == mod.active_bounds.size and rows.size == mod.active_rows.size:
                break
            try:
                P, mod = self.hessian.convexified(data.H, it, active=(bounds, rows))
            except HessianFailed:
                break
            self.stats["resettled_qps"] += 1
            qp = self.convex_qp(it, data, P, mod, qp.y, barrier, trust, polish)
        return qp, P, mod

    def still_active(self, res: QPResult, mod: Modification, Jd: np.ndarray, data: QPData
                     ) -> tuple[np.ndarray, np.ndarray]:
        """The augmented-Lagrangian bounds and inequality rows still active at the QP's solution
        (``Jd`` the linearised constraints' change, ``J @ res.x``)."""
        m, act, rows = self.ev.m, mod.active_bounds, mod.active_rows
        if rows.size:
            rows = rows[at_bounds(Jd[rows], data.l[:m][rows], data.u[:m][rows], STILL_ACTIVE)]
        if act.size:
            act = act[at_bounds(res.x[act], data.lz[act], data.uz[act], STILL_ACTIVE)]
        return act, rows

    def undo_rho(self, res: QPResult, mod: Modification, J, data: QPData):
        """Multipliers of the unmodified QP from those of ``P + rho J_E'J_E`` (see :mod:`..convexify`):
        the rows' and bounds' terms are exact only where they stayed active."""
        m, eq = self.ev.m, self.ev.eq
        Jd = J @ res.x
        res.y[:m][eq] += mod.rho * Jd[eq]
        bounds, rows = self.still_active(res, mod, Jd, data)
        res.y[rows] += mod.rho * Jd[rows]
        res.y[m + bounds] += mod.rho * res.x[bounds]

    @staticmethod
    def ymax(res: QPResult) -> float:
        return float(np.max(np.abs(res.y), initial=0.0)) if res.ok and np.all(np.isfinite(res.y)) else math.inf

    def pending_restoration(self, it: Iterate, barrier: NoBarrier, t_start: float):
        """The restoration phase :meth:`request_restoration` asked for: its :class:`Restored` point
        or ``Stop``, or None (none asked for, or it did not reduce the violation)."""
        if not self.restore_first:
            return None
        self.restore_first = False
        self.log("restoration phase: the line search failed in the smallest trust box")
        return self.restoration(it, barrier, t_start)

    def request_restoration(self, it: Iterate, tol: float) -> bool:
        """Whether the next step starts with a restoration phase: after a line search that
        failed in the smallest trust box at a point violating the constraints, while phases are
        left.  (The batch reactor, HS 50 nodes: the box shrank from 0.1 to 1e-6 over six
        elastic steps whose linearisation the box made inconsistent, the violation 0.146
        throughout, and the solve ended ``line_search_failed``.)"""
        self.restore_first = self.ev.violation(it.g) > tol and self.restorations < MAX_RESTORATIONS
        return self.restore_first

    # -- when the QP fails ------------------------------------------------------------------
    def restoration(self, it: Iterate, barrier: NoBarrier, t_start: float):
        """A restoration phase from ``it``: a :class:`Restored` iterate, ``Stop("infeasible")``, or
        None when it did not reduce the violation (elastic mode is next); on the interior start
        with its fallback ``Stop("barrier_restoration")``: the plain SQP from the guess does better
        there (``SQP.solve``)."""
        if barrier.on and self.s.fallback:
            return Stop("barrier_restoration")
        ev = self.ev
        self.restorations += 1
        self.stats["restoration_phases"] += 1
        z, g, status = restore(ev, self.qp, it.z, it.g, self.s, t_start)
        if status == "infeasible":
            f, _ = ev.values(z)
            return Stop("infeasible", ev.iterate(z, f, g, it.lam_g, it.lam_x))
        if not ev.violation(g) < ev.violation(it.g):
            return None
        if barrier.on:
            z = barrier.enter(z)
            g = ev.values(z)[1]
        f, _ = ev.values(z)
        grad, J = ev.derivatives(z)
        lam_g = ev.least_squares_multipliers(grad, J)
        lam_x = barrier.bound_multipliers() if barrier.on else np.zeros(ev.n)
        return Restored(ev.iterate(z, f, g, lam_g, lam_x))

    def elastic_step(self, it: Iterate, data: QPData, P) -> Step | Stop:
        """The l1-elastic QP's step, its weight steered (Byrd, Nocedal & Waltz 2008); ``infeasible``
        where not even the feasibility QP can reduce the linearised violation."""
        ev = self.ev
        self.stats["elastic_iterations"] += 1
        viol = ev.violation(it.g)
        weight = self.elastic_weight * data.gmax
        # how far the linearised violation can be reduced at all: within the bounds, not within
        # the trust region (a small region must not make a problem look infeasible)
        d_min, lin_inf = least_violation(ev, self.qp, it.z, it.g, it.J, P)
        if viol > self.s.tol and d_min is not None and irreducible(lin_inf, viol):
            return Stop("infeasible")
        qp, d, y, _ = self.qp.elastic(P, data.q, it.J, ev.lbg - it.g, ev.ubg - it.g, data.lz, data.uz, weight)
        if not qp.ok:
            return Stop("qp_failed")
        qp.x, qp.y = d, y
        lin_after = ev.violation(it.g + it.J @ d)
        possible = viol - (lin_inf if d_min is not None else 0.0)
        if possible > 0 and viol - lin_after < STEERING_SHARE * possible and self.elastic_weight < ELASTIC_WEIGHT_MAX:
            self.elastic_weight *= 10.0
        self.elastic_streak += 1
        return Step(d, y, qp, P, data, elastic=True)

    # -- after the line search ---------------------------------------------------------------
    def taken(self, step: Step, accepted: bool):
        """Remember the step (its active set seeds the next face step)."""
        self.y_last = step.y
        self.skip_direct = not accepted and step.direct
        if accepted:
            self.d_last = step.d

    def correction(self, step: Step, z, g_trial) -> np.ndarray | None:
        """The second-order correction: the QP re-solved with the constraints re-linearised at
        ``z + d`` (N&W Eq. 18.51), in the step's trust box.  (Without the box, on the Alp rider,
        trapezoidal 200 nodes, the correction of a step held at the box's edge was the long
        step the box had refused: the objective 6.4e-5 up where the step had lost 4e-11.  With
        the box the cell ends ``optimal`` in 65 iterations, without it ``optimal_inaccurate``
        after 81: docs/solvers.md, session 37.)  An elastic step's QP was inconsistent, often
        by the box itself: its correction keeps the variable bounds alone."""
        ev, data = self.ev, step.data
        Jd = data.A[:ev.m] @ step.d
        lz, uz = (ev.lbz - z, ev.ubz - z) if step.elastic else (data.lz, data.uz)
        l = np.concatenate([ev.lbg - g_trial + Jd, lz])
        u = np.concatenate([ev.ubg - g_trial + Jd, uz])
        if step.direct:  # P is the exact Hessian on the face: not for OSQP
            res = primal_dual_active_set(step.P, data.q, data.A, l, u, step.d, step.y, max_iter=10, bound_rows=ev.m,
                                         kkt=self.qp.face_kkt)
            return res.x if res is not None else None
        res = self.qp.solve(step.P, data.q, data.A, l, u, step.d, step.y, 1e-9, bound_rows=ev.m)
        return res.x if res.ok and np.all(np.isfinite(res.x)) else None

    def log(self, text: str):
        if self.s.verbose:
            print(f"       {text}", file=sys.stdout, flush=True)
