"""Convex QP subproblems ``min 1/2 x'Px + q'x  s.t.  l <= A x <= u`` for the SQP.

- :class:`OSQPBackend`: OSQP (Stellato et al. 2020) set up once on a fixed sparsity, values
  updated every call, warm-started, tolerances set per call;
- :class:`CvxpyBackend`: the same QP through cvxpy, to cross-check with any installed solver;
- :func:`active_set_polish`: our own polish — identify the active set from the multipliers
  and constraint values, solve the equality-constrained KKT system with a sparse direct
  factorisation and iterative refinement, then correct the working set by primal-dual
  active-set steps (Hintermüller, Ito & Kunisch 2002) until signs and feasibility hold, with
  safeguards for degenerate faces and a primal active-set method (Nocedal & Wright 2006,
  Alg. 16.3, and Sec. 16.8 for faces without a minimiser) where they cycle; its release step
  follows the direction that leaves the released constraint and keeps the others, to the line's
  minimiser or the first constraint in the way, so that a face without curvature (the controls
  of a bang-bang QP) is not factorised where QDLDL's factors of the current face give that
  direction (inertia-controlling methods: Gill, Murray, Saunders & Wright, SIAM Review 33, 1991);
- :class:`FaceKKT`: the polish's KKT systems on one fixed pattern, factorised by QDLDL (one
  symbolic analysis per SQP solve, the inertia from ``D``), SuperLU where that is unstable.

Multipliers follow OSQP's (and CasADi's) sign: ``y < 0`` at an active lower bound,
``y > 0`` at an active upper bound, stationarity ``P x + q + A' y = 0``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from ..sparse import FixedPattern

INF = 1e30


@dataclass
class QPResult:
    x: np.ndarray
    y: np.ndarray
    status: str  # "solved", "solved_inaccurate", "infeasible", "max_iterations", "error"
    iterations: int = 0
    polished: bool = False
    residual: float = np.inf
    info: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status in ("solved", "solved_inaccurate")


def qp_residual(P, q, A, l, u, x, y) -> float:
    """Largest of primal infeasibility, dual residual and complementarity of a QP point."""
    Ax = A @ x
    prim = np.max(np.maximum(np.maximum(l - Ax, Ax - u), 0.0), initial=0.0)
    dual = np.max(np.abs(P @ x + q + A.T @ y), initial=0.0)
    with np.errstate(invalid="ignore"):
        dl = np.where(l > -INF, np.abs(Ax - l), 1.0)
        du = np.where(u < INF, np.abs(u - Ax), 1.0)
    comp = np.max(np.where(y < 0, -y * dl, y * du), initial=0.0)
    return float(max(prim, dual, comp))


class FaceKKT:
    """KKT systems of the QPs ``l <= [A_g; I] x <= u`` on one fixed pattern, factorised by QDLDL.

    On a working set (active general rows ``W``, variables ``F`` fixed at a bound) the system

        [P_ff + reg I   A_Wf'        ] [x_f]   [-q_f - P_fF x_F]
        [A_Wf          -reg_dual I   ] [y_W] = [ b_W - A_WF x_F]

    is embedded in the full ``(n + m)`` pattern of ``[[P, A_g'], [A_g, 0]]``: a fixed variable's
    row and column become a unit diagonal (``x_j`` = its bound), an inactive row's a ``-1``
    diagonal (``y_r = 0``).  The pattern never changes, so QDLDL's ordering and symbolic analysis
    (Stellato et al. 2020, Sec. 5) are done once per SQP solve and each working set costs one
    numerical LDL' factorisation.  The signs of ``D`` give the inertia (Sylvester's law): the
    reduced Hessian ``Z'PZ`` on the face is positive definite iff ``D`` has ``n`` positive and
    ``m`` negative entries (Nocedal & Wright 2006, Thm 16.3) — the test IPOPT makes.

    The factorisation has no pivoting, so the regularisations set its stability.  Eliminating an
    active row first (AMD often does) adds ``A_r' A_r / reg_dual`` to the rest: with
    ``reg_dual = 1e-11`` that is a growth of ``1e11`` and refined residuals of ``1e-4 .. 1`` on the
    librating tether, while ``1e-9`` solves the same faces to ``1e-16`` in one or two refinement
    steps (the refinement contracts by about ``reg_dual / sigma_min(K)``).  The trade-off is the
    one of quasi-definite factorisations (Gill, Saunders & Shinnerl, SIAM J. Matrix Anal. Appl.
    17, 1996; OSQP's ``-1/rho`` block).
    """

    def __init__(self, P_pattern: sp.spmatrix, Ag_pattern: sp.spmatrix, reg: float = 1e-11,
                 reg_dual: float = 1e-9):
        import qdldl  # noqa: F401  (OSQP's own LDL' package; fail here, not mid-solve)

        n, m = P_pattern.shape[0], Ag_pattern.shape[0]
        self.n, self.m, self.reg, self.reg_dual = n, m, reg, reg_dual
        self.P_fixed = FixedPattern(sp.triu(abs(sp.csc_matrix(P_pattern)) + sp.identity(n)))
        self.A_fixed = FixedPattern(abs(sp.csc_matrix(Ag_pattern)))
        N = n + m
        # the upper triangle of the KKT pattern, and where each source entry lands in its data
        pr, pc = self.P_fixed.indices, np.repeat(np.arange(n), np.diff(self.P_fixed.indptr))
        ar, ac = self.A_fixed.indices, np.repeat(np.arange(n), np.diff(self.A_fixed.indptr))  # A_g[ar, ac]
        rows = np.concatenate([pr, ac, n + np.arange(m)])
        cols = np.concatenate([pc, n + ar, n + np.arange(m)])
        K = FixedPattern(sp.csc_matrix((np.ones(rows.size), (rows, cols)), shape=(N, N)))
        self.indices, self.indptr = K.indices, K.indptr
        self.pos_P = K.positions(pr, pc)
        self.pos_A = K.positions(ac, n + ar)
        self.pos_D = K.positions(n + np.arange(m), n + np.arange(m))
        self.pos_Pdiag = K.positions(np.arange(n), np.arange(n))
        self.pos_diag = K.positions(np.arange(N), np.arange(N))
        # the entries each variable (a P row or column, an A_g column) and each general row touch,
        # as incidence matrices (row i: the entries of owner i): a working set zeroes only those
        # (most of K is the same for every working set)
        owners, entries = np.concatenate([pr, pc, ac]), np.concatenate([self.pos_P, self.pos_P, self.pos_A])
        self.var_entries = sp.csr_matrix((np.ones(owners.size), (owners, entries)), shape=(n, self.indices.size))
        self.row_entries = sp.csr_matrix((np.ones(ar.size), (ar, self.pos_A)), shape=(m, self.indices.size))
        self.solver = None
        self.factorisations = 0

    # a refined residual above this (relative to the rhs) is a singular face, not an unstable LDL'
    # (measured on the tether with reg_dual = 1e-9: unstable faces refine to 1e-4 at worst, and
    # SuperLU then solves them; singular ones stay at 1e-2 .. 1, and SuperLU confirmed each)
    SINGULAR = 1e-2

    def load(self, P, A_g) -> bool:
        """Take the values of ``P`` (symmetric) and ``A_g``; False if they leave the pattern."""
        try:
            Pv = self.P_fixed.values(sp.triu(P, format="csc"))
            Av = self.A_fixed.values(A_g)
        except ValueError:
            return False
        self.values = np.zeros(self.indices.size)  # K with every variable free and every row active
        self.values[self.pos_P] = Pv
        self.values[self.pos_A] = Av
        return True

    def factor(self, fixed: np.ndarray, active: np.ndarray):
        """Factorise the (regularised) system of the working set; returns a handle for
        :meth:`solve`, or None.  :meth:`inertia_ok` then reads the inertia of these factors."""
        import qdldl

        data = self.values.copy()
        data[self.var_entries[fixed].indices] = 0.0
        data[self.row_entries[~active].indices] = 0.0
        data[self.pos_Pdiag[fixed]] = 1.0
        data[self.pos_D] = np.where(active, 0.0, -1.0)
        N = self.n + self.m
        U0 = sp.csc_matrix((data.copy(), self.indices, self.indptr), shape=(N, N))  # exact K0's upper part
        free = np.flatnonzero(~fixed)
        data[self.pos_Pdiag[free]] += self.reg
        data[self.pos_D[active]] = -self.reg_dual
        U = sp.csc_matrix((data, self.indices, self.indptr), shape=(N, N))
        try:
            if self.solver is None:
                self.solver = qdldl.Solver(U, upper=True)
            else:
                self.solver.update(U, upper=True)
        except RuntimeError:  # a zero pivot (Solver() raises; update() does not: its solution then
            self.solver = None  # fails the residual test of solve(), and inertia_ok() says False)
            return None
        self.factorisations += 1
        self._inertia = None
        return U0

    def inertia_ok(self) -> bool:
        """Whether the last factorisation has the inertia ``(n, m, 0)`` (signs of ``D``), read
        from QDLDL's factors when first asked (most factorisations are never asked)."""
        if self._inertia is None:
            D = self.solver.factors()[1]
            self._inertia = bool(np.all(np.isfinite(D)) and np.sum(D > 0) == self.n and np.sum(D < 0) == self.m)
        return self._inertia

    def solve(self, face, rhs):
        """``K0^{-1} rhs`` by the regularised factors and iterative refinement on the exact ``K0``;
        returns the iterate of least residual and that residual (max norm)."""
        U0 = face
        UT, d0 = U0.T, U0.data[self.pos_diag]  # the transpose a CSR view, no copy

        def K0(v):
            return U0 @ v + UT @ v - d0 * v

        return refine(self.solver.solve, K0, rhs, steps=5)


def _scale(v: np.ndarray) -> float:
    """``max(1, |v|_inf)``: what the polish's tolerances are relative to."""
    return max(1.0, float(np.max(np.abs(v), initial=0.0)))


def refine(solve, K0, rhs: np.ndarray, steps: int):
    """``solve(rhs)`` (regularised factors) improved by up to ``steps`` steps of iterative
    refinement against the exact matrix (``K0(v)`` its product); the iterate of least residual
    and that residual (max norm).  It stops at 1e-14 relative or when the residual stops
    decreasing (a singular ``K0``)."""
    sol = solve(rhs)
    tol = 1e-14 * _scale(rhs)
    r = rhs - K0(sol)
    best, best_res = sol, float(np.max(np.abs(r), initial=0.0))
    for _ in range(steps):
        if not np.all(np.isfinite(sol)) or best_res < tol:
            break
        sol = sol + solve(r)
        r = rhs - K0(sol)
        res = float(np.max(np.abs(r), initial=0.0))
        if not res < best_res:
            break
        best, best_res = sol, res
    return best, best_res


def active_set_polish(P, q, A, l, u, x, y, *, max_iter: int = 8, reg: float = 1e-11,
                      bound_rows: int | None = None, kkt: FaceKKT | None = None,
                      primal_start: bool = False, max_singular: int | None = None) -> QPResult | None:
    """Exact solution of the QP on the active set suggested by ``(x, y)`` (see module doc).

    ``bound_rows=r0`` says that rows ``r0 .. r0+n-1`` of ``A`` are the identity (the variable
    bounds, as in the SQP's QP): the variables at an active bound are then eliminated from the
    KKT system instead of adding a row each, and their multipliers recovered from stationarity.
    With ``kkt`` (a :class:`FaceKKT` for ``A``'s first ``bound_rows`` rows, which must then be
    all the general rows) the systems are factorised by QDLDL on its fixed pattern and the
    result's ``info["inertia_ok"]`` says whether the reduced Hessian is positive definite
    (``reg`` is then the one of ``kkt``; this one applies to the SuperLU systems).

    The working set is corrected by primal-dual active-set steps, with three safeguards: no more
    fixed variables than the active general rows leave free (the most violated added first); a
    singular face backs off (first without the constraints identified by the gap alone, then with
    half the last additions); a cycle switches to the primal active-set method from the last
    feasible point met, which on a face without a minimiser follows the negative curvature to
    the first blocking constraint.  ``primal_start=True`` runs that method from the start (``x``
    must then be feasible).  ``max_singular``: give up (None) at that many singular faces.
    """
    n, m = P.shape[0], A.shape[0]
    A = sp.csr_matrix(A)
    Ax = A @ x
    scale_y = _scale(y)
    tol_y = 1e-9 * scale_y
    eq = (l == u)
    gap = 1e-9 * np.maximum(1.0, np.abs(Ax))
    lower = ~eq & (l > -INF) & ((y < -tol_y) | ((Ax - l < gap) & (y <= 0)))
    upper = ~eq & (u < INF) & ((y > tol_y) | ((u - Ax < gap) & (y >= 0)))
    upper &= ~lower
    if primal_start:  # the primal method starts on the constraints that are tight at x
        lower &= Ax - l < gap
        upper &= u - Ax < gap
    weak = (lower | upper) & (np.abs(y) <= tol_y)  # identified by the gap alone
    # the last update (working set before it, constraints it added most violated first and on
    # which side, constraints it released): to back off from a singular face or a cycle
    previous = None
    # after a cycle: a primal active-set method (Nocedal & Wright 2006, Alg. 16.3) from the
    # last feasible point the iteration met: ratio test to the first blocking constraint, one
    # release (most wrong multiplier) at a time; it cannot cycle on a nondegenerate QP
    primal, x_cur, feasible_seen = primal_start, (x.copy() if primal_start else None), None

    def first_blocking(x_from, p, rows):
        """``(step >= 0, row, at its lower bound)`` of the first of ``rows`` that ``x_from + step p``
        reaches (the ratio test); ``step`` is inf when none of them is in the way."""
        Ap, Axf = A @ p, A @ x_from
        with np.errstate(divide="ignore", invalid="ignore"):
            r_lo = np.where(rows & (l > -INF) & (Ap < 0), (l - Axf) / Ap, np.inf)
            r_hi = np.where(rows & (u < INF) & (Ap > 0), (u - Axf) / Ap, np.inf)
        j_lo, j_hi = int(np.argmin(r_lo)), int(np.argmin(r_hi))
        step, j, at_lo = min((r_lo[j_lo], j_lo, True), (r_hi[j_hi], j_hi, False))
        return max(float(step), 0.0), j, at_lo

    def release_direction(j, at_lower, fixed, general, fact):
        """The step ``d`` that moves row ``j`` (in the working set, at its lower bound or not) off
        its bound by one and keeps every other row of the working set, stationary for the QP's
        curvature on that set (its minimiser where the reduced Hessian is positive definite):
        the face's KKT system (QDLDL's factors ``fact``) with the unit change of row ``j`` on the
        right-hand side; None where they do not solve it."""
        sign = 1.0 if at_lower else -1.0
        e = np.zeros(n)
        rhs_rows = np.zeros(bound_rows)
        if j >= bound_rows:  # a variable's bound: it moves by `sign`, the coupling goes right
            e[j - bound_rows] = sign
        else:
            rhs_rows[j] = sign
        rhs = np.concatenate([np.where(fixed, e, -(Pc @ e)), np.where(general[:bound_rows], rhs_rows - Ag @ e, 0.0)])
        sol, res = kkt.solve(fact, rhs)
        if not (np.all(np.isfinite(sol)) and res <= 1e-8 * _scale(rhs)):
            return None
        return np.where(fixed, e, sol[:n])

    def apply(lo, hi, add, add_lo, release):
        lo, hi = lo.copy(), hi.copy()
        lo[release] = hi[release] = False
        lo[add[add_lo]] = True
        hi[add[~add_lo]] = True
        return lo, hi
    Pc = sp.csc_matrix(P)
    Ag = A[:bound_rows] if kkt is not None else None
    if kkt is not None and not (bound_rows == kkt.m and m == kkt.m + n and kkt.load(Pc, Ag)):
        kkt = None
    seen = set()
    singular_faces = 0
    it, budget = -1, max_iter
    while it + 1 < budget:
        it += 1
        key = hash(np.packbits(lower).tobytes() + np.packbits(upper).tobytes())
        if key in seen and not primal:
            # the primal-dual active-set iteration cycles (it does on degenerate QPs, here bounds
            # with multipliers ~1e-7 whose release moves the variable by O(1)): switch to the
            # primal active-set method from the last feasible point, with as many iterations again
            if feasible_seen is None:
                return None
            x_cur, lower, upper, release = feasible_seen
            lower, upper = apply(lower, upper, release[:0], np.zeros(0, dtype=bool), release[:1])
            primal, budget = True, it + max_iter
            key = hash(np.packbits(lower).tobytes() + np.packbits(upper).tobytes())
        seen.add(key)
        active = eq | lower | upper
        bvals = np.where(lower | eq, l, u)
        if bound_rows is None:
            idx, fixed = np.flatnonzero(active), np.zeros(n, dtype=bool)
        else:
            general = active.copy()
            general[bound_rows:bound_rows + n] = False
            idx = np.flatnonzero(general)
            fixed = active[bound_rows:bound_rows + n]
        free = np.flatnonzero(~fixed)
        xs = np.zeros(n)
        if fixed.any():
            xs[fixed] = bvals[bound_rows:bound_rows + n][fixed]
        ys = np.zeros(m)
        Pxs = Pc @ xs
        fact = kkt.factor(fixed, general[:bound_rows]) if kkt is not None else None
        singular = False
        if fact is not None:
            rhs = np.concatenate([np.where(fixed, xs, -q - Pxs),
                                  np.where(general[:bound_rows], bvals[:bound_rows] - Ag @ xs, 0.0)])
            sol, res = kkt.solve(fact, rhs)
            scale_rhs = _scale(rhs)
            if np.all(np.isfinite(sol)) and res <= 1e-8 * scale_rhs:
                xs[free] = sol[:n][free]
                ys[:bound_rows] = sol[n:]
            else:  # LDL' without pivoting was unstable here (the pivoting LU below instead), or
                # the face is singular: a residual the refinement left at the size of the rhs
                # is inconsistency, not instability (on the librating tether the LU then always
                # confirmed it, at 30 ms a time)
                singular = np.all(np.isfinite(sol)) and res > kkt.SINGULAR * scale_rhs
                fact = None
        if fact is None:
            nf = free.size
            if not singular:
                Aw = A[idx]
                Pf = Pc[free][:, free] if fixed.any() else Pc
                Awf = Aw[:, free] if fixed.any() else Aw
                K = sp.bmat([[Pf + reg * sp.identity(nf), Awf.T], [Awf, -reg * sp.identity(idx.size)]], format="csc")
                K0 = sp.bmat([[Pf, Awf.T], [Awf, None]], format="csc")
                rhs = np.concatenate([-q[free] - Pxs[free], bvals[idx] - Aw @ xs])
                try:
                    lu = splu(K)
                except RuntimeError:
                    return None
                sol, res = refine(lu.solve, K0.__matmul__, rhs, steps=3)
                if not np.all(np.isfinite(sol)):
                    return None
                singular = res > 1e-8 * _scale(rhs)
            if singular:
                # a residual even the pivoting LU leaves (or QDLDL's, see above): a (numerically)
                # singular face, dependent active constraints.  Back off: without the constraints
                # identified by the gap alone (first set), or with the first half of the last
                # update's additions (general rows, then bounds most violated first); give up
                # when nothing is left
                # (in primal mode a dependent blocking constraint: no safe way back from there)
                singular_faces += 1
                if primal or singular_faces == max_singular:
                    return None
                if it == 0 and weak.any():
                    lower, upper, weak = lower & ~weak, upper & ~weak, np.zeros_like(weak)
                    continue
                if previous is None or previous[2].size <= 1:
                    return None
                lo0, hi0, add, add_lo, release = previous
                half = add.size // 2
                previous = (lo0, hi0, add[:half], add_lo[:half], release)
                lower, upper = apply(*previous)
                continue
            xs[free] = sol[:nf]
            ys[idx] = sol[nf:]
        if fixed.any():  # the eliminated bounds' multipliers from stationarity P x + q + A'y = 0
            ys[bound_rows + np.flatnonzero(fixed)] = -(Pc @ xs + q + A.T @ ys)[fixed]
        Ax = A @ xs
        tol_p = 1e-9 * np.maximum(1.0, np.abs(Ax))
        viol_lo = ~active & (l > -INF) & (Ax < l - tol_p)
        viol_hi = ~active & (u < INF) & (Ax > u + tol_p)
        wrong_lo = lower & (ys > tol_y)
        wrong_hi = upper & (ys < -tol_y)
        if not (viol_lo.any() or viol_hi.any() or wrong_lo.any() or wrong_hi.any()):
            res = QPResult(xs, ys, "solved", iterations=it + 1, polished=True,
                           residual=qp_residual(P, q, A, l, u, xs, ys), info={"by": "active_set_polish"})
            if fact is not None:
                res.info["inertia_ok"] = kkt.inertia_ok()
            return res
        release = np.flatnonzero(wrong_lo | wrong_hi)
        release = release[np.argsort(-np.abs(ys[release]), kind="stable")]  # most wrong first
        if primal:
            p = xs - x_cur
            Pp = Pc @ p
            curvature = float(p @ Pp)
            moved = float(np.max(np.abs(p), initial=0.0)) > 1e-7 * _scale(x_cur)
            if moved and curvature <= -1e-12 * float(p @ p):
                # negative curvature on the way to the face's stationary point: xs is a saddle,
                # so go downhill along that line to the first constraint that blocks (N&W 2006,
                # Sec. 16.8: the nonconvex primal active-set step)
                if float((Pc @ x_cur + q) @ p) > 0:
                    p = -p
                step, j, at_lo = first_blocking(x_cur, p, ~active)
                if not np.isfinite(step):
                    return None
                x_cur = x_cur + step * p
                lower, upper = apply(lower, upper, np.array([j]), np.array([at_lo]), release[:0])
                continue
            if viol_lo.any() or viol_hi.any():  # step to the first constraint that blocks, and add it
                step, j, at_lo = first_blocking(x_cur, p, viol_lo | viol_hi)
                x_cur = x_cur + min(step, 1.0) * p
                lower, upper = apply(lower, upper, np.array([j]), np.array([at_lo]), release[:0])
            else:  # the face's minimiser is feasible: release the most wrong multiplier
                x_cur = xs
                j = int(release[0])
                d = release_direction(j, bool(lower[j]), fixed, general, fact) if fact is not None else None
                lower, upper = apply(lower, upper, release[:0], np.zeros(0, dtype=bool), release[:1])
                slope = float((Pc @ x_cur + q) @ d) if d is not None else 0.0
                if slope < 0:  # (it is -|y_j| but for rounding; otherwise the plain release)
                    # along the direction that leaves row j and keeps the rest of the working set,
                    # to the minimiser on that line or the first constraint in the way: where the
                    # face without row j has no curvature (a control of an LP-like QP) its KKT
                    # matrix is singular, and the constraint that blocks replaces row j (a pivot)
                    curv = float(d @ (Pc @ d))
                    t_min = -slope / curv if curv > 1e-12 * float(d @ d) else np.inf
                    step, b, at_lo = first_blocking(x_cur, d, ~(eq | lower | upper))
                    if not min(t_min, step) < np.inf:  # a descent line without end: unbounded
                        return None
                    x_cur = x_cur + min(t_min, step) * d
                    if step < t_min:
                        lower, upper = apply(lower, upper, np.array([b]), np.array([at_lo]), release[:0])
            continue
        if not (viol_lo.any() or viol_hi.any()):
            feasible_seen = (xs.copy(), lower, upper, release)
        lo0, hi0 = lower, upper
        lower, upper = lower & ~wrong_lo, upper & ~wrong_hi
        add = np.flatnonzero(viol_lo | viol_hi)
        amount = np.where(viol_lo[add], l[add] - Ax[add], Ax[add] - u[add]) / tol_p[add]
        add = add[np.argsort(-amount, kind="stable")]  # most violated first
        if bound_rows is not None:
            # no more fixed variables than the active general rows leave free (an over-determined
            # face is singular): the most violated bounds first
            is_bound = (add >= bound_rows) & (add < bound_rows + n)
            room = n - int(np.sum((eq | lower | upper)[:bound_rows])) \
                - int(np.sum((eq | lower | upper)[bound_rows:bound_rows + n]))  # variables fixed already
            room -= int(np.sum(~is_bound & (add < bound_rows)))
            bound_add = add[is_bound]
            if bound_add.size > max(room, 0):
                add = np.concatenate([add[~is_bound], bound_add[:max(room, 0)]])
        previous = (lo0, hi0, add, viol_lo[add], release)
        lower, upper = apply(*previous)
    return None


class OSQPBackend:
    """OSQP on fixed patterns of ``P`` (upper triangle) and ``A``."""

    name = "osqp"

    def __init__(self, P_pattern: sp.spmatrix, A_pattern: sp.spmatrix, max_iter: int = 20000, verbose: bool = False,
                 polishing: bool = True):
        self.polishing = polishing
        self.P_fixed = FixedPattern(sp.triu(P_pattern))
        self.A_fixed = FixedPattern(A_pattern)
        self.max_iter = max_iter
        self.verbose = verbose
        self.solver = None

    def solve(self, P, q, A, l, u, *, x0=None, y0=None, eps: float = 1e-6) -> QPResult:
        import osqp

        Px = self.P_fixed.values(sp.triu(P, format="csc"))
        Ax = self.A_fixed.values(A)
        l, u = np.clip(l, -INF, INF), np.clip(u, -INF, INF)
        if self.solver is None:
            self.solver = osqp.OSQP()
            self.solver.setup(self.P_fixed.matrix(Px), q, self.A_fixed.matrix(Ax), l, u, verbose=self.verbose,
                              eps_abs=eps, eps_rel=eps, max_iter=self.max_iter, polishing=self.polishing,
                              polish_refine_iter=5, warm_starting=True, adaptive_rho=True,
                              eps_prim_inf=1e-9, eps_dual_inf=1e-9)
        else:
            self.solver.update(q=q, l=l, u=u, Px=Px, Ax=Ax)
            self.solver.update_settings(eps_abs=eps, eps_rel=eps)
        if x0 is not None:
            self.solver.warm_start(x=x0, y=y0)
        res = self.solver.solve(raise_error=False)
        status = {
            "solved": "solved",
            "solved inaccurate": "solved_inaccurate",
            "primal infeasible": "infeasible",
            "primal infeasible inaccurate": "infeasible",
            "dual infeasible": "unbounded",
            "dual infeasible inaccurate": "unbounded",
            "maximum iterations reached": "max_iterations",
        }.get(res.info.status, "error")
        x = np.asarray(res.x, dtype=float) if res.x is not None else np.full(q.size, np.nan)
        y = np.asarray(res.y, dtype=float) if res.y is not None else np.full(l.size, np.nan)
        if status in ("max_iterations",) and np.all(np.isfinite(x)):
            status = "solved_inaccurate"
        return QPResult(x, y, status, iterations=int(res.info.iter), polished=res.info.status_polish == 1,
                        info={"native": res.info.status})


class CvxpyBackend:
    """The QP through cvxpy (``solver=`` any QP solver cvxpy has installed)."""

    name = "cvxpy"

    def __init__(self, solver: str | None = None):
        self.solver_name = solver

    def solve(self, P, q, A, l, u, *, x0=None, y0=None, eps: float = 1e-6) -> QPResult:
        import cvxpy as cp

        n = q.size
        x = cp.Variable(n)
        A = sp.csr_matrix(A)
        lo = np.flatnonzero(l > -INF)
        hi = np.flatnonzero(u < INF)
        cons = [A[lo] @ x >= l[lo], A[hi] @ x <= u[hi]]
        obj = cp.Minimize(0.5 * cp.quad_form(x, cp.psd_wrap(sp.csc_matrix(P))) + q @ x)
        prob = cp.Problem(obj, cons)
        try:
            prob.solve(solver=self.solver_name)
        except cp.error.SolverError as exc:
            return QPResult(np.full(n, np.nan), np.full(l.size, np.nan), "error", info={"native": str(exc)})
        if prob.status not in ("optimal", "optimal_inaccurate"):
            status = {"infeasible": "infeasible", "unbounded": "unbounded"}.get(prob.status, "error")
            return QPResult(np.full(n, np.nan), np.full(l.size, np.nan), status, info={"native": prob.status})
        y = np.zeros(l.size)
        y[lo] -= np.asarray(cons[0].dual_value).ravel()
        y[hi] += np.asarray(cons[1].dual_value).ravel()
        return QPResult(np.asarray(x.value).ravel(), y,
                        "solved" if prob.status == "optimal" else "solved_inaccurate",
                        info={"native": prob.status, "solver": prob.solver_stats.solver_name})
