"""Globalisation of the SQP step: a backtracking filter line search or the l1 merit function,
each with its second-order correction against the Maratos effect (N&W Sec. 15.6)."""
from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from ..qp import INF
from .barrier import NoBarrier
from .iterate import Evaluator, Iterate
from .steps import Step, StepComputer

#: Armijo constant (N&W Eq. 3.4; W&B 2005: eta_phi = 1e-4)
ETA = 1e-4
#: the shortest step tried
ALPHA_MIN = 1e-10
#: backtracking factor
BACKTRACK = 0.5
#: filter margins and switching-condition exponents (Wächter & Biegler 2005, SIAM J. Optim. 16:
#: gamma_theta = gamma_phi = 1e-5, s_theta = 1.1, s_phi = 2.3)
GAMMA_THETA, GAMMA_F, S_THETA, S_F = 1e-5, 1e-5, 1.1, 2.3
#: the filter's upper violation bound and its switching bound, from the violation at the start
#: (W&B use 1e4 max(1, theta0); SQP steps are not damped by a barrier, so tighter: 10 max(0.1, theta0))
THETA_MAX_FACTOR, THETA_MAX_FLOOR, THETA_MIN_FACTOR = 10.0, 0.1, 1e-4
#: an accepted full step of a QP whose Hessian was shifted (so the shift, not the curvature, set its
#: length) is extended by doubling, up to EXPAND_MAX times, while the objective keeps falling at the
#: Armijo rate, the violation stays within the current one and the point within the bounds (the
#: expansion phase of a line search, N&W Sec. 3.5, Alg. 3.5).  Measured on COPS' hanging chain,
#: LG 40 x 5: with the reduced Hessian indefinite the shift (tau = 4e-3) held the steps near 0.1
#: for 280 iterations, each accepted in full (max_iterations, 7.5e-8 above IPOPT's optimum);
#: EXPAND_MAX 4, 8, 16: max_iterations, optimal in 83, optimal in 135 iterations.  The tumour
#: problem (trapezoidal 200 nodes, singular arc) took 52, 51 and 140 ('optimal_inaccurate')
#: iterations against 48 without expansion.
EXPAND_MAX = 8.0
#: ... and while each doubling gains at least this share of what the step had gained so far: on a
#: quadratic ``f0 - g a + k a^2 / 2`` that stops before the line's minimiser ``g / k`` (at most
#: 0.4 of it before the last doubling), so a step is not extended where the objective flattens
EXPAND_GAIN = 0.5
#: l1 penalty: nu >= |lam|_inf and the decrease condition of N&W Eq. 18.36 with rho = 0.5; a
#: penalty above PENALTY_SLACK times what it needs comes back down by halves
RHO_PENALTY, PENALTY_MARGIN, PENALTY_SLACK = 0.5, 1.1, 10.0


@dataclass
class Trial:
    """An accepted trial point ``z + alpha d`` (or the corrected one) with its values."""

    z: np.ndarray
    f: float
    g: np.ndarray
    alpha: float


def rounding(value):
    """What the comparisons forgive: 10 eps max(1, |value|) (elementwise for an array)."""
    return 10 * np.finfo(float).eps * np.maximum(1.0, np.abs(value))


def left_active_rows(ev: Evaluator, step: Step, g: np.ndarray, g_trial: np.ndarray) -> bool:
    """Whether the step left an inequality row the QP held active (multiplier ``y_i != 0``)
    farther from the bound its multiplier's sign names (CasADi's ``lam < 0`` at a lower bound)
    than it was, beyond rounding.  A sign that names an infinite bound, and elastic steps (whose
    rows carry the elastic weight), say nothing."""
    if step.elastic:
        return False
    lam = step.y[:ev.m]
    bound = np.where(lam < 0, ev.lbg, ev.ubg)
    held = ~ev.eq & (lam != 0) & (np.abs(bound) < INF)
    b, before, after = bound[held], g[held], g_trial[held]
    return bool(np.any(np.abs(after - b) > np.abs(before - b) + rounding(after)))


def needs_correction(ev: Evaluator, step: Step, g: np.ndarray, theta: float, g_trial: np.ndarray,
                     theta_trial: float) -> bool:
    """Whether a rejected full step is worth its second-order correction (N&W Sec. 15.6): it
    raised the violation, or it left rows the QP held active off their bounds
    (:func:`left_active_rows`).  A curved row held active by the QP ends ``O(|d|^2)`` off its
    bound on the feasible side: the violation does not see it, but the objective does, and the
    correction brings the row back.  (The Alp rider, whose path rows ``|x|^2 >= p(t)`` are
    active on arcs, trapezoidal and HS 200 nodes, the correction in the trust box and the rows
    in the convexification: 115 and 83 iterations with the violation alone as the trigger, 65
    and 39 with the rows too; docs/solvers.md, session 37.)"""
    if not math.isfinite(theta_trial):
        return False
    return (theta_trial >= theta and theta_trial > 0) or left_active_rows(ev, step, g, g_trial)


class FilterSearch:
    """Backtracking filter line search (Wächter & Biegler 2005, Alg. A): a trial point is
    accepted if the filter accepts it and it decreases the violation ``theta`` or the objective
    sufficiently (h-type: the filter grows), or, under the switching condition at an almost
    feasible point, satisfies Armijo on the objective (f-type).  With the interior start the
    objective is the barrier objective."""

    penalty = 0.0

    def __init__(self, ev: Evaluator, steps: StepComputer, stats: Counter, theta0: float, soc: bool):
        self.ev, self.steps, self.stats, self.soc = ev, steps, stats, soc
        self.theta_max = THETA_MAX_FACTOR * max(THETA_MAX_FLOOR, theta0)
        self.theta_min = THETA_MIN_FACTOR * max(1.0, theta0)
        self.filter: list[tuple[float, float]] = []

    def reset(self):
        """Forget the filter (the barrier parameter, so the objective, changed)."""
        self.filter = []

    def search(self, it: Iterate, step: Step, barrier: NoBarrier) -> tuple[Trial | None, float]:
        """``(accepted trial or None, alpha_max)``: alpha_max the fraction to the boundary."""
        theta = self.ev.violation(it.g)
        f = it.f + barrier.value(it.z)
        gd = float(step.data.q @ step.d)
        tol = rounding(f)
        alpha = alpha_max = barrier.fraction_to_boundary(it.z, step.d)
        tried_soc = not self.soc
        while alpha >= ALPHA_MIN:
            zt = np.clip(it.z + alpha * step.d, self.ev.lbz, self.ev.ubz)
            ft, gt = self.ev.values(zt)
            kind, tht = self.judge(theta, f, zt, ft, gt, alpha, gd, tol, barrier)
            if kind:
                trial = Trial(zt, ft, gt, alpha)
                if alpha == 1.0 and gd < 0 and step.modification.method == "shift" and not step.elastic:
                    trial = self.expanded(it, step, trial, theta, f, gd, tol, barrier)
                return self.accept(kind, theta, f, trial), alpha_max
            if alpha == alpha_max and not tried_soc and needs_correction(self.ev, step, it.g, theta, gt, tht):
                tried_soc = True
                trial = self.corrected(it, step, gt, theta, f, gd, tol, barrier)
                if trial is not None:
                    return trial, alpha_max
            self.stats["backtracks"] += 1
            alpha *= BACKTRACK
        return None, alpha_max

    def expanded(self, it, step, trial: Trial, theta, f, gd, tol, barrier) -> Trial:
        """``trial`` (the accepted full step) or the longest ``z + alpha d``, alpha doubled up to
        EXPAND_MAX, that keeps improving on it (see EXPAND_MAX)."""
        alpha, phi = 1.0, trial.f + barrier.value(trial.z)   # phi: the (barrier) objective at trial
        while 2.0 * alpha <= EXPAND_MAX:
            alpha *= 2.0
            zt = it.z + alpha * step.d
            if np.any(zt < self.ev.lbz) or np.any(zt > self.ev.ubz):
                break
            ft, gt = self.ev.values(zt)
            kind, tht = self.judge(theta, f, zt, ft, gt, alpha, gd, tol, barrier)
            phi_t = ft + barrier.value(zt)
            if not (kind and phi - phi_t >= EXPAND_GAIN * (f - phi) and phi_t <= f + ETA * alpha * gd + tol
                    and tht <= max(theta, self.theta_min)):
                break
            trial, phi = Trial(zt, ft, gt, alpha), phi_t
            self.stats["step_expansions"] += 1
        return trial

    def corrected(self, it, step, gt, theta, f, gd, tol, barrier) -> Trial | None:
        soc = self.steps.correction(step, it.z, gt)
        if soc is None:
            return None
        zs = np.clip(it.z + soc, self.ev.lbz, self.ev.ubz)
        fs, gs = self.ev.values(zs)
        kind, _ = self.judge(theta, f, zs, fs, gs, 1.0, gd, tol, barrier)
        if not kind:
            return None
        self.stats["second_order_corrections"] += 1
        return self.accept(kind, theta, f, Trial(zs, fs, gs, 1.0))

    def accept(self, kind: str, theta: float, f: float, trial: Trial) -> Trial:
        if kind == "h":
            self.filter.append(((1 - GAMMA_THETA) * theta, f - GAMMA_F * theta))
        return trial

    def judge(self, theta, f, zt, ft, gt, alpha, gd, tol, barrier) -> tuple[str, float]:
        """``("f" | "h" | "", trial violation)``: Armijo step, filter step or rejected."""
        ftb = ft + barrier.value(zt)
        if not (math.isfinite(ftb) and np.all(np.isfinite(gt))):
            return "", math.inf
        tht = self.ev.violation(gt)
        if tht > self.theta_max or any(tht >= th_j and ftb >= f_j + tol for th_j, f_j in self.filter):
            return "", tht
        m = alpha * gd
        switching = gd < 0 and (-m) ** S_F * alpha ** (1 - S_F) > theta ** S_THETA
        if switching and theta <= self.theta_min:
            return ("f" if ftb <= f + ETA * m + tol else ""), tht
        if tht <= (1 - GAMMA_THETA) * theta or ftb <= f - GAMMA_F * theta + tol:
            return "h", tht
        return "", tht


class MeritSearch:
    """Armijo backtracking on the l1 merit ``f + nu |c|_1`` (N&W Alg. 18.3, penalty Eq. 18.36)."""

    def __init__(self, ev: Evaluator, steps: StepComputer, stats: Counter, soc: bool):
        self.ev, self.steps, self.stats, self.soc = ev, steps, stats, soc
        self.penalty = 0.0

    def reset(self):
        """Forget the penalty (after a restoration)."""
        self.penalty = 0.0

    def update_penalty(self, it: Iterate, step: Step, viol: float, gd: float):
        dPd = float(step.d @ (step.P @ step.d))
        need = float(np.max(np.abs(step.y[:self.ev.m]), initial=0.0))
        if viol > 0:
            need = max(need, (gd + 0.5 * dPd) / ((1 - RHO_PENALTY) * viol))
        if self.penalty < need:
            self.penalty = PENALTY_MARGIN * need + 1e-8
        elif not step.elastic and self.penalty > PENALTY_SLACK * need:
            # let a penalty inflated by an early (e.g. elastic) phase come back down, slowly, so
            # that it does not freeze the iteration by the Maratos effect later on
            self.penalty = max(0.5 * self.penalty, PENALTY_MARGIN * need + 1e-8)

    def search(self, it: Iterate, step: Step, barrier: NoBarrier) -> tuple[Trial | None, float]:
        ev = self.ev
        viol = ev.violation(it.g)
        gd = float(it.grad @ step.d)
        self.update_penalty(it, step, viol, gd)
        nu = self.penalty
        phi0 = it.f + nu * viol
        D = min(gd - nu * viol, 0.0)
        tol = rounding(phi0)
        alpha, tried_soc = 1.0, not self.soc
        while alpha >= ALPHA_MIN:
            zt = np.clip(it.z + alpha * step.d, ev.lbz, ev.ubz)
            ft, gt = ev.values(zt)
            if math.isfinite(ft) and np.all(np.isfinite(gt)):
                if ft + nu * ev.violation(gt) <= phi0 + ETA * alpha * D + tol:
                    return Trial(zt, ft, gt, alpha), 1.0
                if alpha == 1.0 and not tried_soc and (viol + ev.violation(gt) > 0
                                                       or left_active_rows(ev, step, it.g, gt)):
                    tried_soc = True
                    trial = self.corrected(it, step, gt, phi0 + ETA * D + tol)
                    if trial is not None:
                        return trial, 1.0
            self.stats["backtracks"] += 1
            alpha *= BACKTRACK
        return None, 1.0

    def corrected(self, it, step, gt, bound) -> Trial | None:
        soc = self.steps.correction(step, it.z, gt)
        if soc is None:
            return None
        zs = np.clip(it.z + soc, self.ev.lbz, self.ev.ubz)
        fs, gs = self.ev.values(zs)
        if not (math.isfinite(fs) and np.all(np.isfinite(gs)) and fs + self.penalty * self.ev.violation(gs) <= bound):
            return None
        self.stats["second_order_corrections"] += 1
        return Trial(zs, fs, gs, 1.0)
