"""octrans' own SQP: exact-Hessian line-search SQP with OSQP subproblems.

The algorithm (Nocedal & Wright, *Numerical Optimization*, 2nd ed., Alg. 18.3, with the
safeguards of Secs. 15.4-15.6 and 18.3-18.5; Gill, Murray & Saunders 2005 for elastic mode):

1. QP subproblem at ``z_k``: ``min 1/2 d'P d + grad f'd`` s.t. the linearised constraints and
   the variable bounds, ``P`` the exact Lagrangian Hessian made positive definite
   (:mod:`.convexify`) or a damped BFGS approximation (Powell 1978).
2. The QP is solved by OSQP on a fixed sparsity set up once per solve, warm-started from the
   previous step and multipliers, with tolerances tied to the current KKT error (inexact SQP);
   then polished by our active-set polish (:func:`.qp.active_set_polish`), keeping whichever
   point has the smaller QP residual.
3. Globalisation by the l1 merit function ``phi = f + nu ||c||_1`` with the penalty update
   of N&W Eq. 18.36, Armijo backtracking, and a second-order correction (N&W Sec. 15.6)
   against the Maratos effect when the full step is rejected.  A failed line search is never
   accepted; a NaN or inf in an evaluation counts as a rejected trial.
4. Elastic mode (l1 relaxation of the linearised constraints) when a QP is infeasible or its
   multipliers blow up; a point where the elastic feasibility QP cannot reduce the linearised
   infeasibility is reported as locally ``infeasible``.
5. Termination on the scaled KKT residuals of :mod:`octrans.kkt` (the same function is
   applied to IPOPT's results).

Three parts that make it follow IPOPT's path on bang-bang (LP-like) problems, on by default:

6. ``face_step``: once OSQP (with the convexified ``P``) has proposed the active set, the QP on
   that face is re-solved with the exact Hessian by the active-set polish and kept if the face's
   KKT matrix has the right inertia (reduced Hessian positive definite, read off QDLDL's ``D``:
   :class:`.qp.FaceKKT`); the next iteration first tries the face step on the previous active set
   without OSQP.  On the tether the shift that OSQP's ``P`` needs would otherwise make the
   iteration crawl.  Where both face steps fail, the convexified QP's (polished, feasible)
   solution starts the primal active-set method on the exact QP (``face_step(primal=True)``),
   which does not cycle at the near-vertices of bang-bang QPs.  Warm starts too: the first face
   step is then on the previous solution's active set (tether 4.0 -> 3.9 / 3.8 / 4.1 A: 9 / 10 /
   10 iterations against 38 / 59 / 34 cold).
7. ``interior_start``: the first iterations minimise the log-barrier problem of the variable
   bounds, with the primal-dual barrier Hessian, bound multipliers and fraction-to-boundary rule
   of Wächter & Biegler (Math. Program. 106, 2006, Eqs. 7, 12-16) and the barrier parameter
   driven to zero superlinearly, so the iterates follow an approximate central path until the
   active set settles — the path IPOPT takes, which on bang-bang problems with many local optima
   tends to the same optimum as IPOPT.  Off for warm starts (they begin on the previous active set).
   The box trust region then starts at 0.5 (scaled units; ``trust_radius=None``) so that the
   first bang-bang steps do not overshoot.
8. ``fallback``: when the interior start fails or needs a feasibility restoration (a degenerate
   guess such as the brachistochrone's ``v = 0``), the problem is solved again from the guess by
   the plain active-set SQP (items 1-5, ``SQP.PLAIN``; trust radius 1e3 unless one is given),
   within what is left of ``max_iter`` and ``time_limit``; ``stats["fallback"]`` says so.
"""
from __future__ import annotations

import math
import sys
import time
from typing import Any, ClassVar

import numpy as np
import scipy.sparse as sp

from ..errors import DefinitionError
from ..kkt import kkt_residuals
from ..nlp import NLP
from ..sparse import NumericFunction, pattern_of
from ..status import ADVICE, Status
from .base import NLPResult, NLPSolver
from .convexify import Convexifier, Modification, symmetric_from_upper
from .qp import (
    INF,
    CvxpyBackend,
    FaceKKT,
    OSQPBackend,
    QPResult,
    active_set_polish,
    qp_residual,
)
from .quasi_newton import DenseBFGS, PartitionedBFGS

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
    "acceptable": "SQP stopped at an acceptable point (KKT residuals below acceptable_tol, not tol)",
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


class SQP(NLPSolver):
    """Line-search SQP with OSQP subproblems (see the module docstring).

    Options
    -------
    tol : KKT tolerance (primal, scaled stationarity and complementarity), default 1e-8.
    acceptable_tol : tolerance for ``optimal_inaccurate`` when the iteration stalls (1e-5).
    max_iter : SQP iterations (300).  time_limit : seconds (inf).
    hessian : ``"exact"`` (default), ``"bfgs"`` (dense damped BFGS, small problems) or
    ``"partitioned-bfgs"`` (sparse: damped BFGS per element function, :mod:`.quasi_newton`).
    qp_solver : ``"osqp"`` (default) or ``"cvxpy"``; ``cvxpy_solver``: the solver cvxpy uses.
    qp_max_iter : OSQP iterations per QP (5000: OSQP only has to propose the active set, the
    polish solves the QP; brachistochrone 200 nodes: 2.8 s instead of 4.3 s with 20000).
    polish : our active-set polish (True).
    second_order_correction : (True).  elastic : elastic mode (True).
    line_search : ``"filter"`` (default) or ``"l1"`` (merit function).
    face_step : exact-Hessian QP steps on the active set OSQP identified (True; item 6 above).
    interior_start : a vanishing log-barrier phase first (True; item 7); ``barrier_init`` its
    first barrier parameter (0.1).
    trust_radius : initial half-width of the box trust region on the scaled step (None: 0.5 when
    the interior start runs — the first bang-bang steps of the tether do not overshoot — and
    1e3 otherwise, as in the plain SQP of item 8).
    fallback : when the interior start fails or needs a feasibility restoration, solve again
    from the guess by plain SQP (``SQP.PLAIN``: interior start and face steps off) (True).
    verbose : a line per iteration (False).
    """

    name = "sqp"
    description = "octrans SQP: exact Hessian, OSQP subproblems with active-set polish, filter line search"
    options: ClassVar[dict[str, Any]] = {
        "tol": 1e-8, "acceptable_tol": 1e-5, "max_iter": 300, "time_limit": math.inf,
        "hessian": "exact", "qp_solver": "osqp", "cvxpy_solver": None, "qp_max_iter": 5000,
        "polish": True, "second_order_correction": True, "elastic": True, "verbose": False,
        "line_search": "filter", "interior_start": True, "barrier_init": 0.1,
        "face_step": True, "trust_radius": None, "fallback": True,
    }
    STATUS_MAP = STATUS_MAP
    time_limit_option = "time_limit"

    def __init__(self, **options: Any):
        super().__init__(**options)
        if self.settings["hessian"] not in ("exact", "bfgs", "partitioned-bfgs"):
            raise DefinitionError("sqp option hessian must be 'exact', 'bfgs' or 'partitioned-bfgs', "
                                  f"got {self.settings['hessian']!r}")
        if self.settings["line_search"] not in ("filter", "l1"):
            raise DefinitionError(f"sqp option line_search must be 'filter' or 'l1', got {self.settings['line_search']!r}")
        if self.settings["qp_solver"] not in ("osqp", "cvxpy"):
            raise DefinitionError(f"sqp option qp_solver must be 'osqp' or 'cvxpy', got {self.settings['qp_solver']!r}")
        radius = self.settings["trust_radius"]
        if radius is not None and not (isinstance(radius, (int, float)) and radius > 0):
            raise DefinitionError(f"sqp option trust_radius must be None or a positive number, got {radius!r}")
        for key in ("tol", "acceptable_tol"):
            if not (isinstance(self.settings[key], (int, float)) and self.settings[key] > 0):
                raise DefinitionError(f"sqp option {key} must be a positive number, got {self.settings[key]!r}")

    #: the plain active-set SQP (items 1-5 of the module docstring), what the fallback (item 8) runs
    PLAIN: ClassVar[dict[str, bool]] = {"interior_start": False, "face_step": False}

    def solve(self, nlp: NLP) -> NLPResult:
        s = self.settings
        run = _Run(nlp, s)
        res = run.run()
        left_iter = s["max_iter"] - res.iterations
        left_time = s["time_limit"] - res.stats["solve_time"]
        if not (run.interior and s["fallback"]) or res.native_status in ("converged", "acceptable", "time_limit") \
                or left_iter <= 0 or left_time <= 0:
            return res
        # the barrier path failed (a degenerate guess such as v = 0 that needs a restoration):
        # the plain active-set SQP from the guess, within what is left of max_iter and time_limit
        plain = _Run(nlp, {**s, **self.PLAIN, "max_iter": left_iter, "time_limit": left_time}).run()
        note = (f"interior start ended '{res.native_status}' after {res.iterations} iterations; "
                "solved again from the guess by plain SQP")
        first_kkt = res.stats["kkt"]["max"] if res.stats.get("kkt") else math.inf
        plain_kkt = plain.stats["kkt"]["max"] if plain.stats.get("kkt") else math.inf
        if plain.native_status not in ("converged", "acceptable", "infeasible") \
                and res.native_status != "barrier_restoration" and first_kkt < plain_kkt:
            keep = res  # neither ended with an answer: the one nearer a KKT point
            note += f", which ended '{plain.native_status}' further from a KKT point"
        else:
            keep = plain
        _merge_attempts(keep, res, plain)
        keep.stats["fallback"] = note
        keep.message += f" (after a fallback: {note})"
        return keep


def _merge_attempts(keep: NLPResult, first: NLPResult, second: NLPResult):
    """Count both attempts of a fallback in ``keep`` (one of them): iterations, counters and
    times summed, the per-iteration histories one after the other."""
    other = second if keep is first else first
    histories = (first.stats["history"], second.stats["history"])
    keep.iterations += other.iterations
    for key, value in other.stats.items():
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            keep.stats[key] = keep.stats.get(key, 0) + value
    keep.stats["history"] = {k: histories[0].get(k, []) + histories[1].get(k, []) for k in histories[1]}


class _Run:
    """One SQP solve (state kept on the instance so the steps read like the algorithm)."""

    ETA = 1e-4          # Armijo constant
    ALPHA_MIN = 1e-10
    Y_BIG = 1e6         # QP multipliers beyond this (relative to |grad f|) switch to elastic mode
    RHO_PENALTY = 0.5   # N&W Eq. 18.36
    # OSQP's tolerance when it only proposes the active set of a face step: 1e-2 instead of 1e-3
    # gives the same tether iterates with 45-60 % fewer OSQP iterations (librating cases)
    PROPOSAL_TOL = 1e-2
    # a face step gives up at its second singular face: on the four tether cases no face step
    # that met two succeeded (each then cost its whole budget of 10 factorisations)
    FACE_MAX_SINGULAR = 2
    # iterations (factorisations) of the primal active-set face step: one working-set change or
    # one pivot each
    PRIMAL_BUDGET = 15

    def __init__(self, nlp: NLP, settings: dict):
        self.nlp, self.s = nlp, settings
        self.out = sys.stdout
        self.fn = nlp.functions
        self.fg, self.grad_f, self.jac_g, self.hess_lag = (
            NumericFunction(f) for f in (self.fn.fg, self.fn.grad_f, self.fn.jac_g, self.fn.hess_lag))
        self.n, self.m = nlp.n, nlp.m
        self.lbz, self.ubz = np.asarray(nlp.lbz, float), np.asarray(nlp.ubz, float)
        self.lbg, self.ubg = np.asarray(nlp.lbg, float), np.asarray(nlp.ubg, float)
        self.eq = self.lbg == self.ubg
        self.stats = {k: 0 for k in ("qp_iterations", "polish_successes", "polish_attempts", "backtracks",
                                     "second_order_corrections", "elastic_iterations", "hessian_modifications",
                                     "evaluations", "face_steps", "face_step_failures", "face_rejections",
                                     "primal_face_steps", "primal_face_step_failures")}
        self.t_eval = self.t_qp = self.t_hess = 0.0
        self.history: dict[str, list] = {k: [] for k in ("obj", "inf_pr", "inf_du", "compl", "alpha", "merit",
                                                         "qp_status", "qp_iter", "hessian")}
        row, col, shape = pattern_of(self.fn.jac_g_sparsity)
        self.J_pattern = sp.csc_matrix((np.ones(row.size), row, col), shape=shape)
        row, col, shape = pattern_of(self.fn.hess_sparsity)
        self.H_pattern = sp.csc_matrix((np.ones(row.size), row, col), shape=shape)
        self.A_pattern = sp.vstack([self.J_pattern, sp.identity(self.n)], format="csc")
        J_E = self.J_pattern[np.flatnonzero(self.eq)]
        Hs = symmetric_from_upper(self.H_pattern)
        self.convexify = Convexifier(self.H_pattern)
        self.P_pattern = sp.triu(abs(Hs) + abs(J_E.T @ J_E) + sp.identity(self.n) + self.convexify.block_pattern(),
                                 format="csc")
        self.bfgs = None  # a quasi-Newton Hessian (hessian='bfgs' or 'partitioned-bfgs')
        if settings["hessian"] == "bfgs":
            self.bfgs = DenseBFGS(self.n)
        elif settings["hessian"] == "partitioned-bfgs":
            row, col, shape = pattern_of(self.fn.hess_f_sparsity)
            Hf = sp.csc_matrix((np.ones(row.size), row, col), shape=shape)
            row, col, shape = pattern_of(self.fn.jac_g_dependence)
            dep = sp.csc_matrix((np.ones(row.size), row, col), shape=shape)
            self.bfgs = PartitionedBFGS(self.J_pattern, Hf, self.n, J_dependence=dep)
        if self.bfgs is not None:  # the QPs' P has the quasi-Newton matrix's pattern
            self.P_pattern = sp.triu(self.P_pattern + sp.triu(self.bfgs.pattern()), format="csc")
        self.backend = (OSQPBackend(self.P_pattern, self.A_pattern, max_iter=settings["qp_max_iter"])
                        if settings["qp_solver"] == "osqp" else CvxpyBackend(settings["cvxpy_solver"]))
        self.elastic_backend = None
        # every polish of an SQP QP factorises a KKT matrix on this one pattern (QDLDL, inertia)
        self.face_kkt = FaceKKT(self.P_pattern, self.J_pattern)
        self.face_delta = 0.0
        self.skip_direct = False
        self.barrier_dropped_at = -2
        self.alpha_max = 1.0  # the line search's first trial (below 1 by the fraction to the boundary)
        self.y_qp = None  # the last QP's multipliers (its active set seeds the next face step)
        self.nu_elastic = 100.0
        self.elastic_mode = False
        self.blo = np.flatnonzero((self.lbz > -INF) & (self.lbz < self.ubz))
        self.bhi = np.flatnonzero((self.ubz < INF) & (self.lbz < self.ubz))
        # the interior start needs the filter line search (on the barrier objective) and the exact
        # Hessian; a warm start (multipliers given) starts on the previous active set instead
        with_interior = settings["interior_start"] and settings["line_search"] == "filter" \
            and settings["hessian"] == "exact"
        interior = with_interior and nlp.lam_g0 is None
        # box trust region on the (scaled, so O(1)) step: grown after full steps at its edge, shrunk
        # after failed line searches; 0.5 by default with the interior start (warm starts too:
        # tether 4.0 -> 3.9 A, 11 iterations against 17 with 1e3)
        radius = settings["trust_radius"]
        self.radius0 = float(radius) if radius is not None else (0.5 if with_interior else 1e3)
        self.radius = self.radius0
        self.barrier = float(settings["barrier_init"]) if interior else 0.0
        self.interior = interior
        self.face_steps = bool(settings["face_step"])
    # -- evaluations --------------------------------------------------------------
    def evaluate(self, z):
        t = time.perf_counter()
        self.stats["evaluations"] += 1
        try:
            f, g = self.fg(z)
            f, g = float(self.fg.dense(0, f)[0]), self.fg.dense(1, g)
        except RuntimeError:
            f, g = math.nan, np.full(self.m, math.nan)
        self.t_eval += time.perf_counter() - t
        return f, g

    def derivatives(self, z):
        t = time.perf_counter()
        grad = self.grad_f.dense(1, self.grad_f(z)[1])
        jac = self.jac_g.csc(1, self.jac_g(z)[1])
        self.t_eval += time.perf_counter() - t
        return grad, jac

    def hessian(self, z, lam_g):
        t = time.perf_counter()
        H = self.hess_lag.csc(0, self.hess_lag(z, 1.0, lam_g)[0])
        self.t_eval += time.perf_counter() - t
        return H

    def violation(self, g) -> float:
        return float(np.sum(np.maximum(self.lbg - g, 0.0) + np.maximum(g - self.ubg, 0.0)))

    # -- interior start: a vanishing log-barrier on the variable bounds -------------
    def slacks(self, z):
        """Distances of ``z`` to its finite lower and upper bounds (``blo`` and ``bhi``)."""
        return z[self.blo] - self.lbz[self.blo], self.ubz[self.bhi] - z[self.bhi]

    @staticmethod
    def max_step(v, dv, tau: float = 0.99) -> float:
        """Largest ``alpha <= 1`` with ``v + alpha dv >= (1 - tau) v`` for ``v > 0`` (W&B 2006, Eq. 15)."""
        neg = dv < 0
        return min(1.0, float(np.min(-tau * v[neg] / dv[neg]))) if neg.any() else 1.0

    def barrier_value(self, z) -> float:
        """``-mu sum log(z - lbz) - mu sum log(ubz - z)`` over the finite, unequal bounds."""
        if not self.barrier:
            return 0.0
        lo, hi = self.slacks(z)
        if np.any(lo <= 0) or np.any(hi <= 0):
            return math.inf
        return float(-self.barrier * (np.sum(np.log(lo)) + np.sum(np.log(hi))))

    def enter_interior(self, z):
        """Move ``z`` strictly inside its bounds (IPOPT's bound push, Wächter & Biegler 2006, Eq. 16)
        and start the bound multipliers on the central path, ``z_L = mu / s_L``."""
        z = z.copy()
        width = self.ubz - self.lbz
        with np.errstate(invalid="ignore"):
            lo_push = np.minimum(1e-2 * np.maximum(1.0, np.abs(self.lbz)), 1e-2 * width)
            hi_push = np.minimum(1e-2 * np.maximum(1.0, np.abs(self.ubz)), 1e-2 * width)
        z[self.blo] = np.maximum(z[self.blo], self.lbz[self.blo] + lo_push[self.blo])
        z[self.bhi] = np.minimum(z[self.bhi], self.ubz[self.bhi] - hi_push[self.bhi])
        lo, hi = self.slacks(z)
        self.zl, self.zu = self.barrier / lo, self.barrier / hi
        return z

    def barrier_derivatives(self, z):
        """Gradient of :meth:`barrier_value` and the primal-dual barrier Hessian ``Z_L/S_L + Z_U/S_U``
        (Wächter & Biegler 2006, Eq. 13), a diagonal."""
        grad, diag = np.zeros(self.n), np.zeros(self.n)
        if self.barrier:
            lo, hi = self.slacks(z)
            grad[self.blo] -= self.barrier / lo
            grad[self.bhi] += self.barrier / hi
            diag[self.blo] += self.zl / lo
            diag[self.bhi] += self.zu / hi
        return grad, diag

    def update_bound_duals(self, z_old, z_new):
        """Primal-dual step of the bound multipliers (W&B 2006, Eqs. 12, 15 and 16)."""
        mu = self.barrier
        dz = z_new - z_old
        lo, hi = self.slacks(z_old)
        dzl = mu / lo - self.zl - self.zl / lo * dz[self.blo]
        dzu = mu / hi - self.zu + self.zu / hi * dz[self.bhi]
        alpha = min(self.max_step(self.zl, dzl), self.max_step(self.zu, dzu))
        lo, hi = self.slacks(z_new)
        self.zl = np.clip(self.zl + alpha * dzl, mu / (1e10 * lo), 1e10 * mu / lo)
        self.zu = np.clip(self.zu + alpha * dzu, mu / (1e10 * hi), 1e10 * mu / hi)

    def fraction_to_boundary(self, z, d, tau: float = 0.99) -> float:
        """Largest ``alpha <= 1`` with ``z + alpha d`` at least ``1 - tau`` of the way from each
        barrier bound (W&B 2006, Eq. 15); 1 when the barrier is off."""
        if not self.barrier:
            return 1.0
        lo, hi = self.slacks(z)
        return min(self.max_step(lo, d[self.blo], tau), self.max_step(hi, -d[self.bhi], tau))

    def barrier_complementarity(self, z) -> float:
        lo, hi = self.slacks(z)
        cl, cu = np.abs(self.zl * lo - self.barrier), np.abs(self.zu * hi - self.barrier)
        return float(max(np.max(cl, initial=0.0), np.max(cu, initial=0.0)))

    def bound_multipliers(self) -> np.ndarray:
        lam = np.zeros(self.n)
        lam[self.blo] -= self.zl
        lam[self.bhi] += self.zu
        return lam

    # -- QP -----------------------------------------------------------------------
    def solve_qp(self, P, q, A, l, u, x0, y0, eps, backend=None, polish=None, bound_rows=None) -> QPResult:
        """OSQP (or cvxpy) then our polish.  With the polish on, OSQP only has to find the active
        set, so it starts at a loose tolerance and is tightened (warm-started) only if the polish
        fails — the inexact-SQP economy that makes first-order QP solvers usable here."""
        backend = backend or self.backend
        t = time.perf_counter()
        polish = self.s["polish"] and (True if polish is None else polish)  # polish=False in the options wins
        if not self.s["polish"]:
            tol = eps
        else:  # the polish finishes the QP; a proposal for a face step needs even less (PROPOSAL_TOL)
            tol = max(eps, 1e-3 if polish else self.PROPOSAL_TOL)
        iterations = 0
        for attempt in range(3):
            res = backend.solve(P, q, A, l, u, x0=x0, y0=y0, eps=tol)
            iterations += res.iterations
            finite = np.all(np.isfinite(res.x)) and np.all(np.isfinite(res.y))
            if finite:
                res.residual = qp_residual(P, q, A, l, u, res.x, res.y)
            if not (polish and finite and res.status in ("solved", "solved_inaccurate", "max_iterations")):
                break
            self.stats["polish_attempts"] += 1
            pol = active_set_polish(P, q, A, l, u, res.x, res.y, max_iter=15, bound_rows=bound_rows,
                                    kkt=self.face_kkt if bound_rows == self.m else None)
            if pol is not None and pol.residual <= max(res.residual, 1e-9 * (1 + float(np.max(np.abs(q))))):
                self.stats["polish_successes"] += 1
                res = pol
                break
            if tol <= eps:
                break
            tol = max(tol * 1e-2, min(eps, 1e-7))
            x0, y0 = res.x, res.y
        res.iterations = iterations
        self.stats["qp_iterations"] += iterations
        self.t_qp += time.perf_counter() - t
        return res

    def convex_qp(self, P, q, A, l, u, lz, uz, x0, y0, eps, gmax, rho, J, act, polish):
        """The QP with the convexified ``P`` by OSQP (+ polish), multipliers of the unmodified QP."""
        res = self.solve_qp(P, q, A, l, u, x0, y0, eps, polish=polish, bound_rows=self.m)
        if self.barrier and ((not res.ok) or self.qp_ymax(res) > self.Y_BIG * gmax):
            # the fraction-to-boundary bounds made the linearisation inconsistent: leave the
            # barrier bounds to the barrier and the line search's fraction to the boundary
            lz[self.blo], uz[self.bhi] = -self.radius, self.radius
            l[self.m:], u[self.m:] = lz, uz
            res = self.solve_qp(P, q, A, l, u, x0, y0, eps, polish=polish, bound_rows=self.m)
        if res.ok and rho:
            self.undo_rho(res, rho, J, act, lz, uz)
        return res

    @staticmethod
    def qp_ymax(res: QPResult) -> float:
        return float(np.max(np.abs(res.y), initial=0.0)) if res.ok and np.all(np.isfinite(res.y)) else math.inf

    def undo_rho(self, res: QPResult, rho: float, J, act, lz, uz):
        """Multipliers of the unmodified QP from those of ``P + rho J_E'J_E`` (see :mod:`.convexify`)."""
        Jd = J @ res.x
        res.y[:self.m][self.eq] += rho * Jd[self.eq]
        if act.size:  # the bound term is exact only where the bound stayed active
            with np.errstate(invalid="ignore"):
                still = (res.x[act] <= lz[act] + 1e-12 * (1 + abs(lz[act]))) | \
                        (res.x[act] >= uz[act] - 1e-12 * (1 + abs(uz[act])))
            res.y[self.m + act[still]] += rho * res.x[act[still]]

    def face_step(self, H, q, A, l, u, x0, y0, scale: float, tries: int = 3, primal: bool = False) -> QPResult | None:
        """The QP step on the active set ``qp`` identified, with the exact (unmodified) Hessian.

        The convexified ``P`` that OSQP needs damps the step on the QP's face; once OSQP (with
        ``P``) has found the active set, the equality-constrained QP on that face is solved again
        with ``H + delta I`` by the active-set polish and kept if the KKT matrix of the face has
        the inertia ``(n, m, 0)`` (reduced Hessian positive definite; read off QDLDL's ``D``,
        see :class:`.qp.FaceKKT`), ``delta`` raised by factors of 100 otherwise.  Where QDLDL's
        unpivoted factorisation was unstable and the pivoting LU solved the face instead, the
        step-only curvature test ``d'(H + delta I)d >= kappa |d|^2`` of the inertia-free method
        of Chiang & Zavala (Comput. Optim. Appl. 64, 2016) stands in for the inertia.  With
        ``primal=True`` and a feasible ``x0`` (the convexified QP's polished solution) the primal
        active-set method runs instead of the primal-dual one: one working-set change (or pivot)
        per factorisation, but no cycling on the near-vertex faces of bang-bang QPs.
        """
        t = time.perf_counter()
        kappa = 1e-10 * scale
        delta = max(self.face_delta / 4, 1e-12 * scale) if self.face_delta else 1e-12 * scale
        eye = sp.identity(self.n, format="csc")
        try:
            for _ in range(tries):
                if delta > 1e-6 * scale:  # the face needs a real modification: leave it to the convexified QP
                    self.face_delta = 0.0
                    return None
                Pp = H + delta * eye
                pol = active_set_polish(Pp, q, A, l, u, x0, y0, max_iter=self.PRIMAL_BUDGET if primal else 10,
                                        bound_rows=self.m, kkt=self.face_kkt, max_singular=self.FACE_MAX_SINGULAR,
                                        primal_start=primal)
                if pol is None:  # the active-set iteration did not settle: a larger delta rarely helps
                    self.stats["primal_face_step_failures" if primal else "face_step_failures"] += 1
                    return None
                d = pol.x
                inertia_ok = pol.info.get("inertia_ok")  # from QDLDL's factors, when they were used
                if inertia_ok if inertia_ok is not None else float(d @ (Pp @ d)) >= kappa * float(d @ d):
                    self.face_delta = delta
                    self.stats["primal_face_steps" if primal else "face_steps"] += 1
                    pol.info["face_delta"] = delta
                    pol.info["primal"] = primal
                    return pol
                self.stats["face_rejections"] += 1  # wrong inertia (or curvature)
                delta *= 100.0
            return None
        finally:
            self.t_qp += time.perf_counter() - t

    def elastic_qp(self, P, q, J, l, u, lz, uz, nu, feasibility_only=False):
        """The l1-elastic QP in ``(d, p, r)``: ``l <= J d - p + r <= u``, ``p, r >= 0``."""
        n, m = self.n, self.m
        I_m = sp.identity(m, format="csc")
        A_el = sp.bmat([[J, -I_m, I_m], [sp.identity(n), None, None], [None, I_m, None], [None, None, I_m]],
                       format="csc")
        small = 1e-8 * max(1.0, float(abs(P).max()) if P.nnz else 1.0)
        Pd = small * sp.identity(n) if feasibility_only else P
        P_el = sp.block_diag([Pd, small * sp.identity(2 * m)], format="csc")
        q_el = np.concatenate([np.zeros(n) if feasibility_only else q, np.full(2 * m, nu)])
        l_el = np.concatenate([l, lz, np.zeros(2 * m)])
        u_el = np.concatenate([u, uz, np.full(2 * m, INF)])
        if self.elastic_backend is None:
            patt_A = sp.bmat([[self.J_pattern, -I_m, I_m], [sp.identity(n), None, None], [None, I_m, None],
                              [None, None, I_m]], format="csc")
            patt_P = sp.block_diag([self.P_pattern, sp.identity(2 * m)], format="csc")
            self.elastic_backend = (OSQPBackend(patt_P, patt_A, max_iter=self.s["qp_max_iter"])
                                    if self.s["qp_solver"] == "osqp" else CvxpyBackend(self.s["cvxpy_solver"]))
        res = self.solve_qp(P_el, q_el, A_el, l_el, u_el, None, None, 1e-9, backend=self.elastic_backend)
        d = res.x[:n]
        slack = float(np.sum(res.x[n:])) if np.all(np.isfinite(res.x)) else math.inf
        y = np.concatenate([res.y[:m], res.y[m:m + n]]) if np.all(np.isfinite(res.y)) else np.full(m + n, np.nan)
        return res, d, y, slack

    # -- main loop -------------------------------------------------------------------
    def log_header(self):
        if self.s["verbose"]:
            print(" iter     objective     inf_pr    inf_du     compl    |d|      alpha   merit        "
                  "qp(status,iters)  polish  hessian", file=self.out, flush=True)

    def log(self, k, f, kkt, dnorm, alpha, merit, qp, hmod, elastic=False):
        self.history["obj"].append(f)
        self.history["inf_pr"].append(kkt.primal)
        self.history["inf_du"].append(kkt.stationarity)
        self.history["compl"].append(kkt.complementarity)
        self.history["alpha"].append(alpha)
        self.history["merit"].append(merit)
        self.history["qp_status"].append(qp.status if qp else "")
        self.history["qp_iter"].append(qp.iterations if qp else 0)
        self.history["hessian"].append(str(hmod) if hmod else "")
        if self.s["verbose"]:
            qs = f"{qp.status[:12]:>12s},{qp.iterations:5d}" if qp else " " * 18
            hmod = f"{hmod or '-'} mu={self._mu:.0e} R={self.radius:.0e}" if qp else hmod
            if qp and "face_delta" in qp.info:
                hmod += f" face({'primal, ' if qp.info.get('primal') else ''}delta={qp.info['face_delta']:.0e})"
            if self.barrier:
                hmod += f" barrier={self.barrier:.0e}"
            print(f"{k:5d}  {f:+.8e}  {kkt.primal:8.2e}  {kkt.stationarity:8.2e}  {kkt.complementarity:8.2e}"
                  f"  {dnorm:8.2e}  {alpha:7.1e}  {merit:+.6e}  {qs}  {'yes' if qp and qp.polished else 'no':>6s}"
                  f"  {hmod or '-'}{' elastic' if elastic else ''}", file=self.out, flush=True)

    def run(self) -> NLPResult:
        t_start = time.perf_counter()
        s = self.s
        z = np.clip(np.asarray(self.nlp.z0, float), self.lbz, self.ubz)
        if self.barrier:
            z = self.enter_interior(z)
        lam_g = np.zeros(self.m) if self.nlp.lam_g0 is None else np.asarray(self.nlp.lam_g0, float).copy()
        lam_x = np.zeros(self.n) if self.nlp.lam_x0 is None else np.asarray(self.nlp.lam_x0, float).copy()
        f, g = self.evaluate(z)
        if not (math.isfinite(f) and np.all(np.isfinite(g))):
            bad = np.flatnonzero(~np.isfinite(g))
            where = f" (constraint rows {bad[:5].tolist()}{'...' if bad.size > 5 else ''})" if bad.size else ""
            return self.result(z, f, g, lam_g, lam_x, "nan_at_guess", 0, t_start,
                               extra=f"{where}; check that the dynamics are defined at the guess "
                                     "(division by zero, sqrt or log of a negative number) or give a better guess=")
        grad, J = self.derivatives(z)
        theta0 = self.violation(g)
        self.theta_max = 10.0 * max(0.1, theta0)  # tighter than IPOPT's 1e4: SQP steps are not damped by a barrier
        self.theta_min = 1e-4 * max(1.0, theta0)
        self.filter: list[tuple[float, float]] = []
        nu = 0.0
        mu = 1.0  # proximal regularisation 1/2 mu |d|^2: large far from a solution, -> 0 near it
        d_prev = None
        if self.m:
            lam_ls = self.least_squares_multipliers(grad, J)
            if self.nlp.lam_g0 is None:
                lam_g = lam_ls
            else:
                # keep the given (warm-start) multipliers only if they fit this problem better than
                # the least-squares estimate: after a change of the bounds they may not
                given = kkt_residuals(z, g, grad, J, lam_g, lam_x, self.lbz, self.ubz, self.lbg, self.ubg)
                fresh = kkt_residuals(z, g, grad, J, lam_ls, np.zeros(self.n), self.lbz, self.ubz, self.lbg, self.ubg)
                if fresh.max < given.max:
                    lam_g, lam_x = lam_ls, np.zeros(self.n)
        self.log_header()
        if self.face_steps and self.nlp.lam_g0 is not None:
            # a warm start: the first face step is on the active set of the multipliers kept
            # above (the previous solution's, unless the least-squares estimate fits better)
            self.y_qp = np.concatenate([lam_g, lam_x])
        kkt = kkt_residuals(z, g, grad, J, lam_g, lam_x, self.lbz, self.ubz, self.lbg, self.ubg)
        elastic_streak = 0
        restorations = 0
        best_acceptable = None
        converged_at = None
        extra = 0
        k = 0
        status = "max_iterations"
        for k in range(s["max_iter"] + 1):
            if converged_at is not None and (kkt.max < 0.1 * converged_at[5].max or k >= converged_at[6] + extra):
                if kkt.max >= converged_at[5].max:  # the plain SQP steps did not improve it: keep that point
                    z, f, g, lam_g, lam_x, kkt = converged_at[:6]
                status = "converged"
                self.log(k, f, kkt, 0.0, 0.0, f + nu * self.violation(g), None, None)
                break
            if kkt.max <= s["tol"] and converged_at is None:
                # converged with the barrier still on (complementarity ~ mu): drop it and let up to
                # five plain SQP steps on the true bounds finish; only just below tol: up to two
                # more (superlinear) steps to land well inside it; either way this point is kept
                # if they do not improve it
                barrier_on = bool(self.barrier) or self.barrier_dropped_at == k - 1
                if barrier_on or (kkt.max > 0.1 * s["tol"] and k > 0):
                    converged_at = (z.copy(), f, g.copy(), lam_g.copy(), lam_x.copy(), kkt, k)
                    extra = 5 if barrier_on else 2
                    if barrier_on:
                        self.barrier = 0.0
                        self.filter = []
                else:
                    status = "converged"
                    self.log(k, f, kkt, 0.0, 0.0, f + nu * self.violation(g), None, None)
                    break
            if kkt.max <= s["acceptable_tol"]:
                best_acceptable = (z.copy(), f, g.copy(), lam_g.copy(), lam_x.copy(), kkt)
            if k == s["max_iter"]:
                break
            if time.perf_counter() - t_start > s["time_limit"]:
                status = "time_limit"
                break
            # -- the QP ------------------------------------------------------------------
            t = time.perf_counter()
            act = np.zeros(0, dtype=int)
            bgrad, bdiag = self.barrier_derivatives(z)
            q = grad + bgrad
            A = sp.vstack([J, sp.identity(self.n)], format="csc")
            lz = np.maximum(self.lbz - z, -self.radius)  # a box trust region keeps the QP model honest
            uz = np.minimum(self.ubz - z, self.radius)
            if self.barrier:  # fraction to the boundary as QP bounds (Wächter & Biegler 2006, Eq. 15)
                lo, hi = self.slacks(z)
                lz[self.blo] = np.maximum(lz[self.blo], -0.99 * lo)
                uz[self.bhi] = np.minimum(uz[self.bhi], 0.99 * hi)
            l = np.concatenate([self.lbg - g, lz])
            u = np.concatenate([self.ubg - g, uz])
            eps = float(np.clip(0.01 * kkt.max, 1e-10, 1e-4))
            y0 = np.concatenate([lam_g, lam_x])
            direct = None
            if self.bfgs is not None:
                P, hmod = self.bfgs.matrix(), Modification("none")
            else:
                H = self.hessian(z, lam_g)
                if not np.all(np.isfinite(H.data)):
                    status = "hessian_failed"
                    break
                H = symmetric_from_upper(H)
                h_scale = max(float(abs(H).max()) if H.nnz else 0.0, 1.0)  # of the Lagrangian, without the barrier
                if self.barrier:
                    H = H + sp.diags(bdiag, format="csc")
                H_mu = H + mu * sp.identity(self.n, format="csc")
                if s["polish"] and self.face_steps and self.y_qp is not None and not self.skip_direct:
                    # the active set of the last QP, corrected by the polish with the exact Hessian:
                    # where the active set settles this is the whole QP solve (no convexification)
                    direct = self.face_step(H_mu, q, A, l, u, d_prev if d_prev is not None else np.zeros(self.n),
                                            self.y_qp, h_scale, tries=1)
                    hmod = Modification("none")
                if direct is None:
                    # rows the augmented-Lagrangian convexification may use: the equalities and the
                    # variable bounds active at the current multipliers (constant on the QP's face)
                    with np.errstate(invalid="ignore"):
                        at_bound = (z <= self.lbz + 1e-9 * (1 + np.abs(self.lbz))) | \
                                   (z >= self.ubz - 1e-9 * (1 + np.abs(self.ubz)))
                    act = np.flatnonzero((lam_x != 0) & at_bound)
                    rows = [J[np.flatnonzero(self.eq)]] if self.eq.any() else []
                    if act.size:
                        rows.append(sp.csr_matrix((np.ones(act.size), (np.arange(act.size), act)),
                                                  shape=(act.size, self.n)))
                    J_E = sp.vstack(rows, format="csr") if rows else None
                    try:
                        P, hmod = self.convexify(H, J_E)
                    except FloatingPointError:
                        status = "hessian_failed"
                        break
                    if hmod.method != "none":
                        self.stats["hessian_modifications"] += 1
            if direct is None:
                P = P + mu * sp.identity(self.n, format="csc")
            else:
                P = H_mu
            self.t_hess += time.perf_counter() - t
            self._mu = mu
            gmax = max(1.0, float(np.max(np.abs(grad), initial=0.0)))
            elastic = self.elastic_mode = False  # try the plain QP first at every iteration
            self.soc_exact = direct is not None
            if direct is not None:
                qp = direct
                ymax = float(np.max(np.abs(qp.y), initial=0.0))
            elif not elastic:
                # with face steps OSQP only proposes the active set; its own polish runs only if the
                # face step fails
                face_first = s["polish"] and self.bfgs is None and self.face_steps

                args = (P, q, A, l, u, lz, uz, d_prev, y0, eps, gmax, hmod.rho, J, act)
                qp = self.convex_qp(*args, polish=not face_first)
                if face_first and qp.ok:
                    exact = self.face_step(H_mu, q, A, l, u, qp.x, qp.y, h_scale)
                    if exact is None:
                        qp = self.convex_qp(*args, polish=True)
                        if qp.ok and qp.info.get("by") == "active_set_polish":
                            # the convexified QP's solution, polished by ours (so feasible to 1e-9,
                            # not just to OSQP's tolerance), starts the primal active-set method on
                            # the exact QP, one working-set change (or pivot) per factorisation:
                            # what still works where the primal-dual steps cycle
                            exact = self.face_step(H_mu, q, A, l, u, qp.x, qp.y, h_scale, primal=True)
                    qp = exact if exact is not None else qp
                ymax = self.qp_ymax(qp)
                if ((not qp.ok) or ymax > self.Y_BIG * gmax) and self.violation(g) > s["tol"] \
                        and restorations < 3 and self.radius >= min(1.0, self.radius0):
                    if s["verbose"]:
                        print(f"       restoration phase: QP {qp.status}, |y| = {ymax:.1e}", file=self.out)
                    if self.barrier and s["fallback"]:  # plain SQP from the guess does better (SQP.solve)
                        status = "barrier_restoration"
                        break
                    restorations += 1
                    z_r, g_r, rstat = self.restoration(z, g, t_start)
                    if rstat == "infeasible":
                        z, g = z_r, g_r
                        f, _ = self.evaluate(z)
                        status = "infeasible"
                        break
                    if self.violation(g_r) < self.violation(g):
                        z, g = z_r, g_r
                        if self.barrier:
                            z = self.enter_interior(z)
                            g = self.evaluate(z)[1]
                        f, _ = self.evaluate(z)
                        grad, J = self.derivatives(z)
                        lam_g = self.least_squares_multipliers(grad, J)
                        lam_x = self.bound_multipliers() if self.barrier else np.zeros(self.n)
                        kkt = kkt_residuals(z, g, grad, J, lam_g, lam_x, self.lbz, self.ubz, self.lbg, self.ubg)
                        nu = 0.0
                        continue
                if (not qp.ok) or ymax > self.Y_BIG * gmax:
                    if s["verbose"]:
                        print(f"       elastic mode: QP {qp.status}, |y| = {ymax:.1e}", file=self.out)
                    if not s["elastic"]:
                        status = "qp_failed"
                        break
                    elastic = self.elastic_mode = True
            if elastic:
                self.stats["elastic_iterations"] += 1
                viol = self.violation(g)
                nu_e = self.nu_elastic * gmax
                # how far the linearised violation can be reduced at all: within the bounds, not
                # within the trust region (a small region must not make a problem look infeasible)
                fres, _, _, lin_inf = self.elastic_qp(P, grad, J, self.lbg - g, self.ubg - g, self.lbz - z,
                                                      self.ubz - z, 1.0, feasibility_only=True)
                if viol > s["tol"] and fres.ok and lin_inf >= (1 - 1e-6) * viol - 1e-12:
                    status = "infeasible"
                    break
                qp, d_el, y_el, slack = self.elastic_qp(P, q, J, self.lbg - g, self.ubg - g, lz, uz, nu_e)
                if not qp.ok:
                    status = "qp_failed"
                    break
                qp.x, qp.y = d_el, y_el
                # steering (Byrd, Nocedal & Waltz 2008): the step must achieve a fair share of the
                # reduction in linearised infeasibility that is possible at all, else raise the weight
                lin_after = self.violation(g + J @ d_el)
                possible = viol - (lin_inf if fres.ok else 0.0)
                if possible > 0 and viol - lin_after < 0.1 * possible and self.nu_elastic < 1e8:
                    self.nu_elastic *= 10.0
                # leave elastic mode once the linearisation is consistent and the weight is slack
                if slack <= 1e-9 * (1.0 + viol) and float(np.max(np.abs(y_el[:self.m]), initial=0.0)) < 0.1 * nu_e:
                    self.elastic_mode = False
                elastic_streak += 1
            else:
                elastic_streak = 0
            d, y = qp.x, qp.y
            self.y_qp = y
            lam_g_new, lam_x_new = y[:self.m], y[self.m:]
            dnorm = float(np.max(np.abs(d), initial=0.0))
            if s["line_search"] == "filter":
                accepted, trial, alpha = self.filter_search(z, f, g, d, P, q, A, J, y)
                nu = 0.0
            else:
                accepted, trial, alpha, nu = self.merit_search(z, f, g, d, P, grad, A, J, y, nu, lam_g_new, elastic)
            if accepted and alpha >= self.alpha_max:
                mu = max(mu * 0.1, 1e-12)
                if dnorm >= 0.9 * self.radius:
                    self.radius = min(2.0 * self.radius, 1e6)
            elif accepted:
                self.radius = max(alpha * dnorm, 1e-6)
                if alpha < 0.1:
                    mu = min(mu * 10.0, 1e8)
            self.skip_direct = not accepted and direct is not None
            if not accepted and self.radius > 1e-6:
                self.radius = max(0.1 * min(self.radius, dnorm), 1e-6)  # retry with a smaller model region
                self.stats["trust_region_reductions"] = self.stats.get("trust_region_reductions", 0) + 1
                continue
            if not accepted:
                if kkt.max <= s["acceptable_tol"]:
                    status = "acceptable"
                else:
                    status = "line_search_failed"
                break
            z_old, grad_old, J_old = z, grad, J
            z, f, g = trial
            lam_g, lam_x = lam_g_new, lam_x_new
            grad, J = self.derivatives(z)
            if self.barrier:
                # bound multipliers: the primal-dual ones plus the QP's (of the fraction-to-boundary bounds)
                self.update_bound_duals(z_old, z)
                lam_x = lam_x + self.bound_multipliers()
            if self.bfgs is not None:
                self.bfgs.update(z - z_old, grad, grad_old, J, J_old, lam_g)
            d_prev = d
            kkt = kkt_residuals(z, g, grad, J, lam_g, lam_x, self.lbz, self.ubz, self.lbg, self.ubg)
            self.log(k, f, kkt, dnorm, alpha, f + nu * self.violation(g), qp, hmod, elastic)
            if self.barrier and max(kkt.primal, kkt.stationarity, self.barrier_complementarity(z)) \
                    <= 10.0 * self.barrier:
                # barrier subproblem solved well enough: decrease mu superlinearly (W&B 2006, Eq. 7);
                # below the KKT tolerance the barrier is dropped and the iteration is plain SQP
                self.barrier = min(0.2 * self.barrier, self.barrier ** 1.5)
                if self.barrier < 0.1 * s["tol"]:
                    self.barrier = 0.0
                    self.barrier_dropped_at = k
                self.filter = []
            if elastic_streak > 100:
                status = "infeasible"
                break
        if converged_at is not None and status != "converged":
            z, f, g, lam_g, lam_x, kkt = converged_at[:6]
            status = "converged"
        if status in ("max_iterations", "time_limit", "line_search_failed") and best_acceptable is not None \
                and best_acceptable[5].max < kkt.max:
            z, f, g, lam_g, lam_x, kkt = best_acceptable
            status = "acceptable"
        return self.result(z, f, g, lam_g, lam_x, status, k, t_start, kkt=kkt)

    def restoration(self, z, g, t_start):
        """Levenberg–Marquardt on the constraint violation within the bounds (a feasibility phase).

        Minimises ``1/2 |r(z)|^2`` with ``r = g - clip(g, lbg, ubg)`` by steps
        ``min 1/2 d'(J_r'J_r + mu I)d + (J_r'r)'d`` s.t. the variable bounds, ``mu`` adapted by
        the gain ratio (Nielsen 1999).  Returns ``(z, g, status)`` with status "feasible",
        "infeasible" (a stationary point of the violation that is not feasible) or "stalled".
        """
        self.stats["restoration_phases"] = self.stats.get("restoration_phases", 0) + 1
        mu, nu_gain = 1e-3, 2.0
        backend = None
        for it in range(200):
            r = g - np.clip(g, self.lbg, self.ubg)
            theta = 0.5 * float(r @ r)
            if float(np.max(np.abs(r), initial=0.0)) <= 0.1 * self.s["tol"]:
                return z, g, "feasible"
            if time.perf_counter() - t_start > self.s["time_limit"]:
                return z, g, "stalled"
            _, J = self.derivatives(z)
            active = np.flatnonzero(r != 0.0)
            Jr = sp.csr_matrix(J)[active]
            ra = r[active]
            gradth = Jr.T @ ra
            if float(np.max(np.abs(gradth), initial=0.0)) <= 1e-10 * max(1.0, np.sqrt(2 * theta)):
                # stationary: infeasible unless the violation left is a degenerate Jacobian's
                # round-off (brachistochrone from v = 0: |r| 3e-8 with J_r'r = 1e-10)
                small = float(np.max(np.abs(r), initial=0.0)) <= 100 * self.s["tol"] * max(
                    1.0, float(np.max(np.abs(g), initial=0.0)))
                return z, g, "feasible" if small else "infeasible"
            JtJ = sp.csc_matrix(Jr.T @ Jr)
            scale = max(float(abs(JtJ).max()) if JtJ.nnz else 1.0, 1e-300)
            P = JtJ + mu * scale * sp.identity(self.n, format="csc")
            if backend is None:
                patt = sp.csc_matrix(abs(self.J_pattern.T @ self.J_pattern)) + sp.identity(self.n)
                backend = OSQPBackend(patt, sp.identity(self.n, format="csc"), max_iter=self.s["qp_max_iter"],
                                      polishing=False)
            res = self.solve_qp(P, gradth, sp.identity(self.n, format="csc"), self.lbz - z, self.ubz - z,
                                None, None, 1e-10, backend=backend)
            if not (res.ok and np.all(np.isfinite(res.x))):
                return z, g, "stalled"
            d = res.x
            lin = ra + Jr @ d
            pred = theta - 0.5 * float(lin @ lin)
            zt = np.clip(z + d, self.lbz, self.ubz)
            ft, gt = self.evaluate(zt)
            if np.isfinite(ft) and np.all(np.isfinite(gt)):
                rt = gt - np.clip(gt, self.lbg, self.ubg)
                actual = theta - 0.5 * float(rt @ rt)
            else:
                actual = -np.inf
            ratio = actual / pred if pred > 0 else -1.0
            if ratio > 1e-4:
                z, g = zt, gt
                mu *= max(1 / 3, 1 - (2 * ratio - 1) ** 3)
                nu_gain = 2.0
            else:
                mu *= nu_gain
                nu_gain *= 2.0
                if mu > 1e12:
                    return z, g, "stalled"
            if self.s["verbose"]:
                print(f"    restoration {it:3d}: |r|_inf {np.max(np.abs(r)):.2e}  mu {mu:.1e}  ratio {ratio:+.2f}",
                      file=self.out, flush=True)
        return z, g, "stalled"

    def least_squares_multipliers(self, grad, J):
        """``argmin |grad f + J' lam|`` (N&W Eq. 18.21), the usual first multiplier estimate."""
        from scipy.sparse.linalg import splu

        K = sp.csc_matrix(J @ J.T + 1e-8 * sp.identity(self.m))
        try:
            lam = splu(K).solve(-(J @ grad))
        except RuntimeError:
            return np.zeros(self.m)
        return lam if np.all(np.isfinite(lam)) else np.zeros(self.m)

    def merit_search(self, z, f, g, d, P, grad, A, J, y, nu, lam_g_new, elastic):
        """Armijo backtracking on the l1 merit ``f + nu |c|_1`` (N&W Alg. 18.3, penalty Eq. 18.36)."""
        s = self.s
        # -- merit function and penalty (N&W Eq. 18.36) ----------------------------------
        viol = self.violation(g)
        dPd = float(d @ (P @ d))
        gd = float(grad @ d)
        nu_need = float(np.max(np.abs(lam_g_new), initial=0.0))
        if viol > 0:
            nu_need = max(nu_need, (gd + 0.5 * dPd) / ((1 - self.RHO_PENALTY) * viol))
        if nu < nu_need:
            nu = 1.1 * nu_need + 1e-8
        elif not elastic and nu > 10 * nu_need:
            # let a penalty inflated by an early (e.g. elastic) phase come back down, slowly,
            # so it does not freeze the iteration by the Maratos effect later on
            nu = max(0.5 * nu, 1.1 * nu_need + 1e-8)
        phi0 = f + nu * viol
        D = gd - nu * viol
        # -- line search with second-order correction --------------------------------------
        alpha, accepted, trial = 1.0, False, None
        tol_round = 10 * np.finfo(float).eps * max(1.0, abs(phi0))
        tried_soc = not s["second_order_correction"]
        while alpha >= self.ALPHA_MIN:
            zt = np.clip(z + alpha * d, self.lbz, self.ubz)
            ft, gt = self.evaluate(zt)
            if math.isfinite(ft) and np.all(np.isfinite(gt)):
                phit = ft + nu * self.violation(gt)
                if phit <= phi0 + self.ETA * alpha * min(D, 0.0) + tol_round:
                    accepted, trial = True, (zt, ft, gt)
                    break
                if alpha == 1.0 and not tried_soc and viol + self.violation(gt) > 0:
                    tried_soc = True
                    soc = self.second_order_correction(P, grad, A, J, z, d, gt, y)
                    if soc is not None:
                        zs = np.clip(z + soc, self.lbz, self.ubz)
                        fs, gs = self.evaluate(zs)
                        if math.isfinite(fs) and np.all(np.isfinite(gs)) and \
                                fs + nu * self.violation(gs) <= phi0 + self.ETA * min(D, 0.0) + tol_round:
                            self.stats["second_order_corrections"] += 1
                            accepted, trial = True, (zs, fs, gs)
                            break
            self.stats["backtracks"] += 1
            alpha *= 0.5
        return accepted, trial, alpha, nu

    def filter_search(self, z, f, g, d, P, grad, A, J, y):
        """Backtracking filter line search (Wächter & Biegler 2005, SIAM J. Optim. 16, Alg. A).

        A trial point is accepted if the filter accepts it and it either decreases the violation
        ``theta`` or the objective sufficiently (h-type, which augments the filter) or, when the
        switching condition holds at an almost feasible point, satisfies Armijo on ``f`` (f-type).
        During the interior start ``f`` is the barrier objective and ``grad`` its gradient.
        """
        g_th, g_f, s_th, s_f = 1e-5, 1e-5, 1.1, 2.3
        theta = self.violation(g)
        f = f + self.barrier_value(z)
        gd = float(grad @ d)
        tol_round = 10 * np.finfo(float).eps * max(1.0, abs(f))
        alpha, tried_soc = self.fraction_to_boundary(z, d), not self.s["second_order_correction"]
        alpha_max = self.alpha_max = alpha

        def judge(zt, ft, gt, alpha):
            ftb = ft + self.barrier_value(zt)
            if not (math.isfinite(ftb) and np.all(np.isfinite(gt))):
                return "", math.inf
            tht = self.violation(gt)
            return self.filter_test(theta, f, tht, ftb, alpha, gd, g_th, g_f, s_th, s_f, tol_round), tht

        while alpha >= self.ALPHA_MIN:
            zt = np.clip(z + alpha * d, self.lbz, self.ubz)
            ft, gt = self.evaluate(zt)
            kind, tht = judge(zt, ft, gt, alpha)
            if kind:
                if kind == "h":
                    self.filter.append(((1 - g_th) * theta, f - g_f * theta))
                return True, (zt, ft, gt), alpha
            if alpha == alpha_max and not tried_soc and math.isfinite(tht) and tht >= theta and tht > 0:
                tried_soc = True
                soc = self.second_order_correction(P, grad, A, J, z, d, gt, y)
                if soc is not None:
                    zs = np.clip(z + soc, self.lbz, self.ubz)
                    fs, gs = self.evaluate(zs)
                    kind, _ = judge(zs, fs, gs, 1.0)
                    if kind:
                        self.stats["second_order_corrections"] += 1
                        if kind == "h":
                            self.filter.append(((1 - g_th) * theta, f - g_f * theta))
                        return True, (zs, fs, gs), 1.0
            self.stats["backtracks"] += 1
            alpha *= 0.5
        return False, None, alpha

    def filter_test(self, theta, f, tht, ft, alpha, gd, g_th, g_f, s_th, s_f, tol_round):
        """'f' (Armijo step), 'h' (filter step) or '' (rejected)."""
        if tht > self.theta_max:
            return ""
        for th_j, f_j in self.filter:
            if tht >= th_j and ft >= f_j + tol_round:
                return ""
        m = alpha * gd
        switching = gd < 0 and (-m) ** s_f * alpha ** (1 - s_f) > theta ** s_th
        if switching and theta <= self.theta_min:
            return "f" if ft <= f + self.ETA * m + tol_round else ""
        if tht <= (1 - g_th) * theta or ft <= f - g_f * theta + tol_round:
            return "h"
        return ""

    def second_order_correction(self, P, grad, A, J, z, d, g_trial, y):
        """Re-solve the QP with the constraints re-linearised at ``z + d`` (N&W Eq. 18.51)."""
        Jd = J @ d
        l = np.concatenate([self.lbg - g_trial + Jd, self.lbz - z])
        u = np.concatenate([self.ubg - g_trial + Jd, self.ubz - z])
        if self.soc_exact:  # P is the exact Hessian on the face: not for OSQP
            res = active_set_polish(P, grad, A, l, u, d, y, max_iter=10, bound_rows=self.m, kkt=self.face_kkt)
            return res.x if res is not None else None
        res = self.solve_qp(P, grad, A, l, u, d, y, 1e-9, bound_rows=self.m)
        return res.x if res.ok and np.all(np.isfinite(res.x)) else None

    def result(self, z, f, g, lam_g, lam_x, code, iterations, t_start, kkt=None, extra="") -> NLPResult:
        status = STATUS_MAP[code]
        wall = time.perf_counter() - t_start
        msg = f"SQP: {MESSAGES[code]}{extra}; {ADVICE[status]}"
        stats = dict(self.stats)
        stats.update({
            "solve_time": wall,
            "function_evaluation_time": self.t_eval,
            "qp_time": self.t_qp,
            "hessian_modification_time": self.t_hess,
            "solver_internal_time": max(wall - self.t_eval, 0.0),
            "history": self.history,
            "kkt": kkt.as_dict() if kkt is not None else None,
            "native_status": code,
        })
        return NLPResult(z=np.asarray(z, float), f=float(f), g=np.asarray(g, float), lam_g=np.asarray(lam_g, float),
                         lam_x=np.asarray(lam_x, float), status=status, message=msg, iterations=int(iterations),
                         native_status=code, stats=stats)


__all__ = ["SQP", "STATUS_MAP"]
