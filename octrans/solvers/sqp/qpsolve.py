"""The SQP's QP solves: OSQP (or cvxpy) with our active-set polish, face steps with the exact
Hessian, and the l1-elastic QP.  Counts and times go to the shared ``stats``."""
from __future__ import annotations

import math
import time
from collections import Counter

import numpy as np
import scipy.sparse as sp

from ..qp import (
    INF,
    CvxpyBackend,
    FaceKKT,
    FaceSolver,
    OSQPBackend,
    QPResult,
    primal_active_set,
    primal_dual_active_set,
    qp_residual,
)
from .settings import SQPSettings

#: OSQP's tolerance when the polish will finish the QP (inexact SQP)
POLISH_PROPOSAL_TOL = 1e-3
#: OSQP's tolerance when it only proposes the active set of a face step: 1e-2 instead of 1e-3
#: gives the same tether iterates with 45-60 % fewer OSQP iterations (librating cases)
FACE_PROPOSAL_TOL = 1e-2
#: a face step gives up at its second singular face: on the four tether cases no face step that
#: met two succeeded (each then cost its whole budget of 10 factorisations)
FACE_MAX_SINGULAR = 2
#: factorisations of the primal-dual face step, and of the primal one (one working-set change or
#: one pivot each)
FACE_BUDGET, PRIMAL_BUDGET = 10, 15
#: factorisations of the direct face step (from the last QP's active set, before any
#: convexification: where it settles it is the whole QP solve, and where it does not, OSQP runs
#: on the convexified QP, 100-400 ms a time on the librating tether).  Measured on the four tether
#: cases (HS 400, bang-bang preset): 10 -> 20 took the librating deboost from 40 iterations and
#: 5.0-5.3 s to 39 and 3.8 s, the others unchanged; 40: 4.1 s
DIRECT_FACE_BUDGET = 20
#: working-set changes of the polish of a convexified QP
POLISH_BUDGET = 15
#: faces tried on the last QP's active set before OSQP is asked (the QP's own warm start); not
#: tuned; it settles 6 of 9 QPs on the brachistochrone (trapezoidal 200), 54 of 61 on orbit
#: raising and 78 of 114 on the hypersensitive problem (HS 200), 1 of 10 on Bryson-Denham
#: (separated HS, where the primal-dual iteration oscillates on the state constraint's arc);
#: a failed try costs at most these factorisations
WARM_BUDGET = 4
#: a face needing a modification above this (relative to |H|) is left to the convexified QP
FACE_DELTA_MAX = 1e-6
#: the face step's first modification, relative to |H|, raised by FACE_DELTA_GROWTH when refused
FACE_DELTA_MIN, FACE_DELTA_GROWTH = 1e-12, 100.0
#: the step-only curvature test d'(H + delta I)d >= KAPPA |H| |d|^2 where the inertia is not
#: known (Chiang & Zavala, Comput. Optim. Appl. 64, 2016)
KAPPA_CURVATURE = 1e-10


class QPSolver:
    """OSQP (or cvxpy) on the SQP's fixed patterns, then our polish; face steps; elastic QPs."""

    def __init__(self, s: SQPSettings, P_pattern, J_pattern, stats: Counter):
        n, m = P_pattern.shape[0], J_pattern.shape[0]
        self.s, self.n, self.m, self.stats = s, n, m, stats
        self.P_pattern, self.J_pattern = P_pattern, J_pattern
        self.backend = self._backend(P_pattern, sp.vstack([J_pattern, sp.identity(n)], format="csc"))
        self.elastic_backend = None
        # every polish of an SQP QP factorises a KKT matrix on this one pattern (QDLDL, inertia)
        self.face_kkt = FaceKKT(P_pattern, J_pattern)
        self.face_delta = 0.0
        self.time = 0.0

    def _backend(self, P_pattern, A_pattern, polishing: bool = True):
        if self.s.qp_solver == "cvxpy":
            return CvxpyBackend(self.s.cvxpy_solver)
        return OSQPBackend(P_pattern, A_pattern, max_iter=self.s.qp_max_iter, polishing=polishing)

    def solve(self, P, q, A, l, u, x0, y0, eps, *, backend=None, polish: bool = True,
              bound_rows: int | None = None, kkt: FaceKKT | None = None) -> QPResult:
        """OSQP then our polish.  With the polish on, OSQP only has to find the active set, so it
        starts at a loose tolerance and is tightened (warm-started) only if the polish fails —
        the inexact-SQP economy that makes first-order QP solvers usable here — and did not stop
        at its iteration limit (resumed, such a run gave the polish a point it could finish on 1
        of 19 QPs of eight suite cells, at 6 s of their 22: its point is then the answer).  ``polish=False``:
        OSQP proposes an active set for a face step (an even looser tolerance).  The polish
        factorises by QDLDL on ``kkt`` (default: the SQP QP's :class:`..qp.FaceKKT` when the
        general rows are the constraints, ``bound_rows == m``)."""
        backend = backend or self.backend
        if kkt is None and bound_rows == self.m:
            kkt = self.face_kkt
        t = time.perf_counter()
        polish = self.s.polish and polish
        tol = eps if not self.s.polish else max(eps, POLISH_PROPOSAL_TOL if polish else FACE_PROPOSAL_TOL)
        iterations = 0
        for _ in range(3):
            res = backend.solve(P, q, A, l, u, x0=x0, y0=y0, eps=tol)
            iterations += res.iterations
            finite = np.all(np.isfinite(res.x)) and np.all(np.isfinite(res.y))
            if finite:
                res.residual = qp_residual(P, q, A, l, u, res.x, res.y)
            if not (polish and finite and res.status in ("solved", "solved_inaccurate", "max_iterations")):
                break
            self.stats["polish_attempts"] += 1
            pol = primal_dual_active_set(P, q, A, l, u, res.x, res.y, max_iter=POLISH_BUDGET, bound_rows=bound_rows,
                                         kkt=kkt)
            if pol is not None and pol.residual <= max(res.residual, 1e-9 * (1 + float(np.max(np.abs(q))))):
                self.stats["polish_successes"] += 1
                res = pol
                break
            if tol <= eps or res.info.get("iteration_limit"):
                break
            tol = max(tol * 1e-2, min(eps, 1e-7))
            x0, y0 = res.x, res.y
        res.iterations = iterations
        self.stats["qp_iterations"] += iterations
        self.time += time.perf_counter() - t
        return res

    def on_active_set(self, P, q, A, l, u, y0, bound_rows: int, kkt: FaceKKT | None = None,
                      kind: str = "warm_active_set") -> QPResult | None:
        """The QP solved by the primal-dual active-set method from the active set of the
        multipliers ``y0`` (the last QP's) and the bounds tight at ``d = 0``, without OSQP; None
        when that does not settle within WARM_BUDGET faces or leaves a QP residual above
        1e-9 (1 + |q|).  ``P`` must be positive definite (the convexified Hessian, the elastic
        QP's): a KKT point is then the QP's minimiser.  Near a solution the active set changes
        little between QPs, and this is the warm start that makes active-set SQP cheap (Gill,
        Murray & Saunders, SIAM Review 47, 2005, Sec. 4); OSQP's first-order iterations are then
        needed only where the active set moves.  Counted as ``stats[kind + "_attempts"]`` and
        ``[kind + "_successes"]``."""
        if not self.s.polish or y0 is None or not np.all(np.isfinite(y0)):
            return None
        t = time.perf_counter()
        kkt = kkt if kkt is not None else self.face_kkt if bound_rows == self.m else None
        try:
            pol = primal_dual_active_set(P, q, A, l, u, np.zeros(q.size), y0, max_iter=WARM_BUDGET,
                                         bound_rows=bound_rows, kkt=kkt, max_singular=1)
        finally:
            self.time += time.perf_counter() - t
        self.stats[kind + "_attempts"] += 1
        if pol is None or not pol.residual <= 1e-9 * (1.0 + float(np.max(np.abs(q), initial=0.0))):
            return None
        self.stats[kind + "_successes"] += 1
        pol.info["by"] = "active_set_polish"
        return pol

    def face_step(self, H, q, A, l, u, x0, y0, scale: float, tries: int = 3, primal: bool = False,
                  delta_max: float | None = None, budget: int | None = None) -> QPResult | None:
        """The QP step on the active set ``(x0, y0)`` suggests, with the exact Hessian.

        The convexified ``P`` that OSQP needs damps the step on the QP's face; once OSQP (with
        ``P``) has found the active set, the equality-constrained QP on that face is solved again
        with ``H + delta I`` by the active-set method and kept if the KKT matrix of the face has
        the inertia ``(n, m, 0)`` (reduced Hessian positive definite; read off QDLDL's ``D``,
        see :class:`..qp.FaceKKT`), ``delta`` raised by FACE_DELTA_GROWTH otherwise.  Where
        QDLDL's unpivoted factorisation was unstable and the pivoting LU solved the face, the
        curvature test of KAPPA_CURVATURE stands in for the inertia.  With ``delta_max`` (the
        inertia-corrected KKT step of a large convexification shift) the inertia of the starting
        face is tested first, and a ``delta`` it refuses is raised without running the active-set
        method (``stats["face_start_rejections"]``).  ``primal=True`` (``x0``
        feasible: the convexified QP's polished solution) runs the primal active-set method: one
        working-set change per factorisation, but no cycling on the near-vertex faces of
        bang-bang QPs.  ``budget``: the active-set method's factorisations (default FACE_BUDGET,
        PRIMAL_BUDGET).
        """
        t = time.perf_counter()
        budget = budget or (PRIMAL_BUDGET if primal else FACE_BUDGET)
        delta = max(self.face_delta / 4, FACE_DELTA_MIN * scale) if self.face_delta else FACE_DELTA_MIN * scale
        eye = sp.identity(self.n, format="csc")
        kind = "primal_face_step" if primal else "face_step"
        try:
            for _ in range(tries):
                if delta > (FACE_DELTA_MAX * scale if delta_max is None else delta_max):  # a real modification
                    self.face_delta = 0.0
                    return None
                Pp = H + delta * eye
                if delta_max is not None and self._starting_inertia_wrong(Pp, q, A, l, u, x0, y0, primal):
                    self.stats["face_start_rejections"] += 1
                    delta *= FACE_DELTA_GROWTH
                    continue
                method = primal_active_set if primal else primal_dual_active_set
                pol = method(Pp, q, A, l, u, x0, y0, max_iter=budget, bound_rows=self.m, kkt=self.face_kkt,
                             max_singular=FACE_MAX_SINGULAR)
                if pol is None:  # the active-set iteration did not settle: a larger delta rarely helps
                    self.stats[kind + "_failures"] += 1
                    return None
                d = pol.x
                inertia_ok = pol.info.get("inertia_ok")  # from QDLDL's factors, when they were used
                if inertia_ok if inertia_ok is not None else \
                        float(d @ (Pp @ d)) >= KAPPA_CURVATURE * scale * float(d @ d):
                    self.face_delta = delta
                    self.stats[kind + "s"] += 1
                    pol.info.update(face_delta=delta, primal=primal)
                    return pol
                self.stats["face_rejections"] += 1  # wrong inertia (or curvature)
                delta *= FACE_DELTA_GROWTH
            return None
        finally:
            self.time += time.perf_counter() - t

    def _starting_inertia_wrong(self, Pp, q, A, l, u, x0, y0, primal: bool) -> bool:
        """Whether the KKT matrix of the working set the face step starts from already has the
        wrong inertia for ``Pp``: one factorisation, where the active-set iteration would take
        up to its whole budget before its last face's inertia refused ``delta`` (measured on
        linear-tangent steering, LGR: five refusals of 7-12 faces each per KKT step, 1.15 ->
        0.45 s).  Used for the inertia-corrected KKT step only: on the face steps of the
        librating tether (deboost, 400 nodes) it refused deltas the final faces accept, and the
        solve took 86 iterations instead of 40."""
        fs = FaceSolver(Pp, q, A, l, u, bound_rows=self.m, kkt=self.face_kkt)
        if fs.kkt is None:
            return False
        lower, upper, _ = fs.working_set(x0, y0, tight_only=primal)
        face = fs.solve(lower, upper)
        return not isinstance(face, str) and face.fact is not None and not self.face_kkt.inertia_ok()

    def elastic(self, P, q, J, l, u, lz, uz, nu, feasibility_only=False, warm: QPResult | None = None):
        """The l1-elastic QP in ``(d, p, r)``: ``l <= J d - p + r <= u``, ``p, r >= 0``, weight
        ``nu`` on ``p + r`` (Gill, Murray & Saunders 2005).  ``(result, d, y, slack)``; ``warm``
        (an earlier elastic result, as the restoration's last step) is first tried as the active
        set (:meth:`on_active_set`, counted as ``elastic_warm_active_set``), and else starts OSQP
        at its point.

        Its rows are ``[J, -I, I]`` and then the identity on all ``n + 2m`` variables (their
        bounds), so the polish eliminates the variables at a bound and factorises by QDLDL on one
        pattern, as for the SQP's own QP."""
        n, m = self.n, self.m
        I_m = sp.identity(m, format="csc")
        rows = sp.hstack([J, -I_m, I_m], format="csc")
        A_el = sp.vstack([rows, sp.identity(n + 2 * m)], format="csc")
        small = 1e-8 * max(1.0, float(abs(P).max()) if P.nnz else 1.0)
        Pd = small * sp.identity(n) if feasibility_only else P
        P_el = sp.block_diag([Pd, small * sp.identity(2 * m)], format="csc")
        q_el = np.concatenate([np.zeros(n) if feasibility_only else q, np.full(2 * m, nu)])
        l_el = np.concatenate([l, lz, np.zeros(2 * m)])
        u_el = np.concatenate([u, uz, np.full(2 * m, INF)])
        if self.elastic_backend is None:
            patt_rows = sp.hstack([self.J_pattern, I_m, I_m], format="csc")
            patt_A = sp.vstack([patt_rows, sp.identity(n + 2 * m)], format="csc")
            patt_P = sp.block_diag([self.P_pattern, sp.identity(2 * m)], format="csc")
            self.elastic_backend = self._backend(patt_P, patt_A)
            self.elastic_kkt = FaceKKT(patt_P, patt_rows)
        usable = warm is not None and warm.ok and np.all(np.isfinite(warm.x)) and np.all(np.isfinite(warm.y))
        x0, y0 = (warm.x, warm.y) if usable else (None, None)
        res = self.on_active_set(P_el, q_el, A_el, l_el, u_el, y0, m, kkt=self.elastic_kkt,
                                 kind="elastic_warm_active_set") if usable else None
        if res is None:
            res = self.solve(P_el, q_el, A_el, l_el, u_el, x0, y0, 1e-9, backend=self.elastic_backend, bound_rows=m,
                             kkt=self.elastic_kkt)
        d = res.x[:n]
        slack = float(np.sum(res.x[n:])) if np.all(np.isfinite(res.x)) else math.inf
        y = np.concatenate([res.y[:m], res.y[m:m + n]]) if np.all(np.isfinite(res.y)) else np.full(m + n, np.nan)
        return res, d, y, slack
