"""Our SQP and its parts, against independently known answers."""
import math
import sys
import time
import types

import casadi as ca
import numpy as np
import pytest
import scipy.sparse as sp

import octrans as oc
from octrans.nlp import NLP, Layout
from octrans.solvers.convexify import Convexifier, DefinitenessTest, is_positive_definite
from octrans.solvers.qp import INF, FaceKKT, OSQPBackend, primal_active_set, primal_dual_active_set, qp_residual
from octrans.solvers.sqp import SQP
from octrans.solvers.sqp.settings import SQPSettings
from octrans.solvers.sqp.termination import STALL_ITERATIONS, Termination


def hs071(**options):
    """Hock & Schittkowski problem 71; optimum f* = 17.0140173 (HS 1981, p. 92)."""
    z = ca.MX.sym("z", 4)
    f = z[0] * z[3] * (z[0] + z[1] + z[2]) + z[2]
    g = ca.vertcat(z[0] * z[1] * z[2] * z[3], ca.sumsqr(z))
    V, C = Layout(), Layout()
    V.add("z", (4, 1))
    C.add("g", (2, 1))
    return NLP(z, f, g, np.ones(4), 5 * np.ones(4), np.array([25.0, 40.0]), np.array([np.inf, 40.0]),
               np.array([1.0, 5.0, 5.0, 1.0]), V, C)


HS071_X = np.array([1.0, 4.74299963, 3.82114998, 1.37940829])


BANG = {"preset": "bang-bang"}


@pytest.mark.parametrize("options", [{}, {"line_search": "l1"}, {"hessian": "bfgs"}, {"hessian": "partitioned-bfgs"},
                                     {"qp_solver": "cvxpy"}, BANG, {**BANG, "interior_start": False},
                                     {**BANG, "fallback": False}, {**BANG, "face_step": False, "fallback": False},
                                     {"polish": False}, {"face_step": True}])
def test_hs071(options):
    """HS071 from its standard start: the bang-bang preset falls back to the plain SQP (the
    interior start needs a restoration there); with fallback=False the interior start goes through it."""
    res = SQP(**options).solve(hs071())
    if options.get("fallback") is False:
        assert "fallback" not in res.stats and res.stats["restoration_phases"] >= 1
    if options == BANG:
        assert "plain SQP" in res.stats["fallback"]
    assert res.status == oc.Status.OPTIMAL, res.message
    assert res.f == pytest.approx(17.0140173, rel=1e-7)
    np.testing.assert_allclose(res.z, HS071_X, rtol=1e-6)
    # active bound x1 >= 1: negative multiplier (CasADi's sign); product constraint active at lower bound
    assert res.lam_x[0] < 0 and res.lam_g[0] < 0
    if options.get("polish") is False:  # OSQP alone: the option really switches our polish off
        assert res.stats["polish_attempts"] == 0


def test_convexify_coupled_uses_augmented_lagrangian_then_shift():
    n = 500
    H = sp.diags([np.r_[np.ones(n - 1), -1.0], 0.3 * np.ones(n - 1)], [0, 1], format="csc")
    H = H + sp.triu(H, 1).T
    assert not is_positive_definite(H)
    J = sp.csr_matrix(([1.0], ([0], [n - 1])), shape=(1, n))  # constrains the negative direction
    conv = Convexifier(n)
    P, mod = conv(H, J)
    assert mod.method == "rho" and is_positive_definite(P)
    P2, mod2 = Convexifier(n)(H, None)
    assert mod2.method == "shift" and is_positive_definite(P2)
    assert np.linalg.eigvalsh(P2.toarray()).min() > 0


def test_convexify_shift_is_within_a_small_factor_of_the_smallest():
    """A diagonal Hessian with smallest eigenvalue -0.37 and no constraints needs a shift just
    above 0.37.  The search tries 1e-4 |H|, x100 each (1e-4, 1e-2, 1: the last passes, 2.7x the
    smallest); the log-bisection of [1e-2, 1] then brings it within 100^(1/8) = 1.78."""
    n = 50
    H = sp.diags(np.r_[np.linspace(1.0, 2.0, n - 1), -0.37], format="csc")
    P, mod = Convexifier(n)(H, None)
    assert mod.method == "shift"
    assert 0.37 < mod.shift <= 0.37 * 100 ** (1 / 8)
    assert np.linalg.eigvalsh(P.toarray()).min() > 0


def _random_qp(seed, n=40, m_eq=10, m_in=30):
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    P = sp.csc_matrix(M @ M.T / n + 0.1 * np.eye(n))
    q = rng.normal(size=n)
    A = sp.csc_matrix(rng.normal(size=(m_eq + m_in, n)))
    b = A @ rng.uniform(-0.2, 0.2, size=n)  # feasible by construction
    l = np.r_[b[:m_eq], -INF * np.ones(m_in)]
    u = np.r_[b[:m_eq], b[m_eq:] + 0.1]
    A = sp.vstack([A, sp.identity(n)], format="csc")
    l = np.r_[l, -0.3 * np.ones(n)]
    u = np.r_[u, 0.3 * np.ones(n)]
    return P, q, A, l, u


@pytest.mark.parametrize("seed", range(4))
def test_polish_matches_a_dense_direct_solve(seed):
    """OSQP at a loose tolerance + our polish == an interior-point solve by cvxpy/Clarabel."""
    import cvxpy as cp

    P, q, A, l, u = _random_qp(seed)
    backend = OSQPBackend(P, A, polishing=False)  # our polish alone
    rough = backend.solve(P, q, A, l, u, eps=1e-4)
    assert rough.ok
    pol = primal_dual_active_set(P, q, A, l, u, rough.x, rough.y, max_iter=15)
    assert pol is not None and pol.polished
    x = cp.Variable(q.size)
    fin_l, fin_u = l > -INF, u < INF
    prob = cp.Problem(cp.Minimize(0.5 * cp.quad_form(x, cp.psd_wrap(P)) + q @ x),
                      [A[fin_l] @ x >= l[fin_l], A[fin_u] @ x <= u[fin_u]])
    prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    np.testing.assert_allclose(pol.x, x.value, atol=1e-7)
    assert pol.residual < 1e-9 < qp_residual(P, q, A, l, u, rough.x, rough.y)
    # the same with the active bounds eliminated instead of added as rows (rows 40.. are I)
    elim = primal_dual_active_set(P, q, A, l, u, rough.x, rough.y, max_iter=15, bound_rows=40)
    assert elim is not None
    np.testing.assert_allclose(elim.x, pol.x, atol=1e-10)
    np.testing.assert_allclose(elim.y, pol.y, atol=1e-9)
    assert elim.residual < 1e-9
    # and with the KKT systems factorised by QDLDL on one fixed pattern (P is positive definite)
    kkt = FaceKKT(P, A[:40])
    fast = primal_dual_active_set(P, q, A, l, u, rough.x, rough.y, max_iter=15, bound_rows=40, kkt=kkt)
    assert fast is not None and kkt.factorisations >= 1 and fast.info["inertia_ok"]
    np.testing.assert_allclose(fast.x, pol.x, atol=1e-10)
    np.testing.assert_allclose(fast.y, pol.y, atol=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_face_kkt_against_dense_solve_and_inertia(seed):
    """The embedded fixed-pattern KKT system == the reduced system solved densely, and its
    inertia flag == whether the reduced Hessian Z'P_ff Z (Z a null-space basis of the active
    rows on the free variables) is positive definite (Nocedal & Wright 2006, Thm 16.3)."""
    import scipy.linalg as sla

    rng = np.random.default_rng(seed)
    n, m = 12, 5
    M = sp.random(n, n, density=0.3, random_state=rng).toarray()
    Pd = M + M.T + np.diag(rng.normal(2.0, 1.0, size=n))  # symmetric, indefinite for some seeds
    Ag = sp.random(m, n, density=0.5, random_state=rng).toarray() + np.eye(m, n)
    kkt = FaceKKT(sp.csc_matrix(Pd != 0) + sp.identity(n), sp.csc_matrix(Ag != 0))
    assert kkt.load(sp.csc_matrix(Pd), sp.csc_matrix(Ag))
    fixed = rng.random(n) < 0.25
    active = rng.random(m) < 0.7
    xF = rng.normal(size=n) * fixed
    q, b = rng.normal(size=n), rng.normal(size=m)
    fact = kkt.factor(fixed, active)
    assert fact is not None
    inertia_ok = kkt.inertia_ok()
    rhs = np.concatenate([np.where(fixed, xF, -q - Pd @ xF), np.where(active, b - Ag @ xF, 0.0)])
    sol, _, _ = kkt.solve(fact, rhs)
    f, W = ~fixed, active
    Pff, AWf = Pd[np.ix_(f, f)], Ag[np.ix_(W, f)]
    K = np.block([[Pff, AWf.T], [AWf, np.zeros((W.sum(), W.sum()))]])
    dense = np.linalg.solve(K, np.concatenate([-q[f] - (Pd @ xF)[f], b[W] - Ag[W] @ xF]))
    np.testing.assert_allclose(sol[:n][f], dense[:f.sum()], rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(sol[:n][fixed], xF[fixed], atol=1e-14)
    np.testing.assert_allclose(sol[n:][W], dense[f.sum():], rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(sol[n:][~W], 0.0, atol=1e-14)
    Z = sla.null_space(AWf)
    assert inertia_ok == bool(np.linalg.eigvalsh(Z.T @ Pff @ Z).min() > 0)
    assert inertia_ok == (seed not in (1, 5))  # both outcomes are exercised


def _sparse_face(seed):
    """A face of a sparse QP whose rows AMD eliminates early: an indefinite P of size 1e-3 and
    constraint rows with one or two nonzeros."""
    rng = np.random.default_rng(seed)
    n, m = 60, 40
    M = sp.random(n, n, density=0.08, random_state=rng)
    P = (M + M.T).tocsc() * 1e-3
    Ag = (sp.random(m, n, density=0.04, random_state=rng) + sp.eye(m, n)).tocsc()
    return P, Ag, rng.normal(size=n + m)


def test_face_kkt_dual_regularisation_keeps_the_unpivoted_ldl_stable():
    """With the dual regularisation at 1e-11 eliminating a row first multiplies errors by ~1e11:
    refined residuals up to O(1) on these faces; the default 1e-9 solves them like a dense solve."""
    worst_old, count = 0.0, 0
    for seed in (0, 2, 3, 4, 5, 6, 7):
        P, Ag, rhs = _sparse_face(seed)
        n, m = Ag.shape[1], Ag.shape[0]
        K0 = np.block([[P.toarray(), Ag.toarray().T], [Ag.toarray(), np.zeros((m, m))]])
        dense = np.linalg.solve(K0, rhs)
        for reg_dual in (1e-9, 1e-11):
            kkt = FaceKKT(abs(P) + sp.identity(n), Ag != 0, reg_dual=reg_dual)
            assert kkt.load(P, Ag)
            fact = kkt.factor(np.zeros(n, dtype=bool), np.ones(m, dtype=bool))
            assert fact is not None
            sol, res, _ = kkt.solve(fact, rhs)
            if reg_dual == 1e-9:
                assert res < 1e-9
                np.testing.assert_allclose(sol, dense, atol=1e-7 * np.abs(dense).max())
                count += 1
            else:
                worst_old = max(worst_old, res)
    assert count == 7 and worst_old > 1e-6  # the old setting fails on these faces


def test_polish_gives_up_on_a_singular_face():
    """Two copies of one active row make the face's KKT matrix singular: the polish says so (None)
    after one factorisation instead of iterating on a system it cannot solve."""
    n = 4
    P = sp.identity(n, format="csc")
    Ag = sp.csr_matrix(np.array([[1.0, 1.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0]]))
    A = sp.vstack([Ag, sp.identity(n)], format="csc")
    l = np.concatenate([[1.0, 2.0], np.full(n, -10.0)])  # inconsistent copies: x0 + x1 = 1 and = 2
    u = np.concatenate([[1.0, 2.0], np.full(n, 10.0)])
    kkt = FaceKKT(P, Ag)
    res = primal_dual_active_set(P, np.zeros(n), A, l, u, np.zeros(n), np.zeros(n + 2), bound_rows=2, kkt=kkt)
    assert res is None and kkt.factorisations == 1


def test_a_stalled_refinement_is_the_lus_to_judge_until_stalled_faces_have_proved_singular(monkeypatch):
    """Two copies of one active row, x0 + x1 = 1 and = 1 + 1e-6: the refined residual stays near
    5e-7 of the rhs, far below FaceKKT.SINGULAR, but the refinement stops contracting at once.
    The first FaceKKT.STALL_PROBES such faces go to SuperLU, which finds each singular; after
    that a stall alone marks a face singular without SuperLU (on the two-link arm 68 such faces
    had cost 22 ms of SuperLU each).  The consistent copies (= 1 and = 1) are solved:
    x = (0.5, 0.5, 0, 0)."""
    from octrans.solvers import qp

    lu_calls = []
    real_lu = qp.FaceSolver._lu_solve

    def counted_lu(self, *args):
        lu_calls.append(1)
        return real_lu(self, *args)

    monkeypatch.setattr(qp.FaceSolver, "_lu_solve", counted_lu)
    n = 4
    P = sp.identity(n, format="csc")
    Ag = sp.csr_matrix(np.array([[1.0, 1.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0]]))
    A = sp.vstack([Ag, sp.identity(n)], format="csc")
    bounds = np.full(n, 10.0)
    kkt = FaceKKT(P, Ag)

    def face(second):
        l = np.concatenate([[1.0, second], -bounds])
        u = np.concatenate([[1.0, second], bounds])
        return qp.FaceSolver(P, np.zeros(n), A, l, u, bound_rows=2, kkt=kkt).solve(
            np.zeros(n + 2, dtype=bool), np.zeros(n + 2, dtype=bool))

    for probe in range(FaceKKT.STALL_PROBES + 2):
        assert face(1.0 + 1e-6) == "singular"
        assert len(lu_calls) == min(probe + 1, FaceKKT.STALL_PROBES)
    assert (kkt.stalls_solvable, kkt.stalls_singular) == (0, FaceKKT.STALL_PROBES)
    np.testing.assert_allclose(face(1.0).x, [0.5, 0.5, 0.0, 0.0], atol=1e-8)


def test_a_stalled_face_the_lu_solves_is_solved_and_keeps_the_lu_asked(monkeypatch):
    """A consistent face whose QDLDL refinement is made to stall at 1e-6 of the rhs (as on the
    triple integrator's ill-conditioned faces): the LU solves it, x = (0.5, 0.5, 0, 0) for
    min |x|^2 / 2 with x0 + x1 = 1, and counts it solvable, so stalled faces keep going to the
    LU after FaceKKT.STALL_PROBES of them."""
    from octrans.solvers import qp

    real_solve = qp.FaceKKT.solve

    def stalling(self, face, rhs):
        best = real_solve(self, face, rhs)
        return best._replace(residual=1e-6 * qp._scale(rhs), stalled=True)

    monkeypatch.setattr(qp.FaceKKT, "solve", stalling)
    n = 4
    P = sp.identity(n, format="csc")
    Ag = sp.csr_matrix(np.array([[1.0, 1.0, 0.0, 0.0]]))
    A = sp.vstack([Ag, sp.identity(n)], format="csc")
    l = np.concatenate([[1.0], np.full(n, -10.0)])
    u = np.concatenate([[1.0], np.full(n, 10.0)])
    kkt = FaceKKT(P, Ag)
    for _ in range(FaceKKT.STALL_PROBES + 2):
        face = qp.FaceSolver(P, np.zeros(n), A, l, u, bound_rows=1, kkt=kkt).solve(
            np.zeros(n + 1, dtype=bool), np.zeros(n + 1, dtype=bool))
        np.testing.assert_allclose(face.x, [0.5, 0.5, 0.0, 0.0], atol=1e-12)
        np.testing.assert_allclose(face.y[0], -0.5, atol=1e-12)
    assert (kkt.stalls_solvable, kkt.stalls_singular) == (FaceKKT.STALL_PROBES + 2, 0)


def test_the_sqp_polishes_the_ill_conditioned_faces_of_a_bang_bang_qp():
    """Luus' triple integrator with LG (40 x 5): once the interior start's barrier curvature is
    gone, the faces' reduced Hessians (~h^6 on the controls) make QDLDL's refinement stall,
    although the pivoting LU solves every one.  Taken as singular, no polish succeeded after
    iteration 6 and the SQP stalled at a KKT error of 7e-8, `optimal_inaccurate` after 23
    iterations (2.5e-7 below IPOPT's objective, which carries IPOPT's complementarity gap).
    Judged by the LU it ends `optimal` (measured: 12 iterations)."""
    p = oc.problem("triple-integrator")
    ip = oc.solve(p, "lg", segments=40, degree=5)
    sol = oc.solve(p, "lg", segments=40, degree=5, solver="sqp")
    assert ip.status.value == sol.status.value == "optimal", sol.message
    assert sol.objective <= ip.objective * (1 + 1e-6)
    assert sol.stats["iterations"] <= 16


def test_polish_backs_off_a_singular_face_without_the_lu(monkeypatch):
    """x0 + x1 = 1 with x0 <= 0.4 and x1 >= 0.7 both violated at the face minimiser (0.5, 0.5):
    fixing both is inconsistent (the start (0.2, 0.8, 0) is inside both).  QDLDL's refinement leaves a residual of the size of the rhs,
    which is taken as a singular face (no SuperLU), and the back-off keeps the more violated
    bound: x = (0.3, 0.7, 0), multiplier -0.4 on x1's lower bound (by hand), in three
    factorisations."""
    from octrans.solvers import qp

    def no_lu(*_):
        raise AssertionError("SuperLU called on a face QDLDL showed to be singular")

    monkeypatch.setattr(qp.FaceSolver, "_lu_solve", no_lu)
    P = sp.identity(3, format="csc")
    q = np.array([-0.5, -0.5, 0.0])
    Ag = sp.csr_matrix(np.array([[1.0, 1.0, 0.0]]))
    A = sp.vstack([Ag, sp.identity(3)], format="csc")
    l = np.array([1.0, -1.0, 0.7, -1.0])
    u = np.array([1.0, 0.4, 1.0, 1.0])
    kkt = FaceKKT(P, Ag)
    res = primal_dual_active_set(P, q, A, l, u, np.array([0.2, 0.8, 0.0]), np.zeros(4), bound_rows=1, kkt=kkt)
    assert res is not None and kkt.factorisations == 3
    np.testing.assert_allclose(res.x, [0.3, 0.7, 0.0], atol=1e-12)
    np.testing.assert_allclose(res.y, [0.2, 0.0, -0.4, 0.0], atol=1e-12)
    # max_singular=1 (a face step's cheap way out) gives up at that singular face instead
    kkt = FaceKKT(P, Ag)
    res = primal_dual_active_set(P, q, A, l, u, np.array([0.2, 0.8, 0.0]), np.zeros(4), bound_rows=1, kkt=kkt,
                            max_singular=1)
    assert res is None and kkt.factorisations == 2


def test_elastic_qp_on_inconsistent_linearisation():
    """z1 = 1 and z1 = 2 linearised: the elastic QP splits the difference, total slack 1."""
    z = ca.MX.sym("z", 2)
    V, C = Layout(), Layout()
    V.add("z", (2, 1))
    C.add("g", (2, 1))
    nlp = NLP(z, ca.sumsqr(z), ca.vertcat(z[0], z[0]), -10 * np.ones(2), 10 * np.ones(2),
              np.array([1.0, 2.0]), np.array([1.0, 2.0]), np.zeros(2), V, C)
    from octrans.solvers.sqp.run import SQPRun

    run = SQPRun(nlp, SQP().config)
    J = sp.csr_matrix(np.array([[1.0, 0.0], [1.0, 0.0]]))
    P = sp.identity(2, format="csc")
    res, d, _, slack = run.steps.qp.elastic(P, np.zeros(2), J, nlp.lbg, nlp.ubg, -10 * np.ones(2), 10 * np.ones(2),
                                            100.0)
    assert res.ok
    assert slack == pytest.approx(1.0, abs=1e-6)
    assert 1.0 - 1e-6 <= d[0] <= 2.0 + 1e-6
    # and the full solve reports the contradiction as infeasible
    out = SQP().solve(nlp)
    assert out.status == oc.Status.INFEASIBLE


@pytest.mark.parametrize("scheme, nodes", [("trapezoidal", 40), ("hermite-simpson", 40), ("hermite-simpson", 200)])
def test_brachistochrone_matches_ipopt(scheme, nodes):
    p = oc.problem("brachistochrone")
    ip = oc.solve(p, scheme, nodes=nodes, solver="ipopt")
    sq = oc.solve(p, scheme, nodes=nodes, solver="sqp")
    assert sq.success, sq.message
    assert sq.objective == pytest.approx(ip.objective, rel=1e-6)
    k_sq, k_ip = sq.kkt_residuals(), ip.kkt_residuals()
    assert k_sq.max <= k_ip.max  # the criterion: no larger than IPOPT's, same residual function
    for key in ("qp_iterations", "polish_successes", "backtracks", "second_order_corrections",
                "elastic_iterations", "function_evaluation_time", "qp_time"):
        assert key in sq.stats


def test_contradictory_problem_is_infeasible_quickly():
    from octrans.testing import contradictory_problem

    p = contradictory_problem()
    t = time.perf_counter()
    sol = oc.solve(p, "trapezoidal", nodes=20, solver="sqp")
    assert time.perf_counter() - t < 30
    assert sol.status == oc.Status.INFEASIBLE
    assert "contradictory" in sol.message
    # the restart from another scheme's solution (api._restart_from_low_order) is infeasible too
    assert sol.stats["infeasible_restart"]["status"] == "infeasible"
    assert "may be infeasible" in sol.message
    assert sol.stats["wall_time"] <= time.perf_counter() - t  # (both solves counted)
    assert sol.stats["wall_time"] > sol.stats["solve_time"] + sol.stats["transcribe_time"]


def test_a_long_elastic_streak_after_a_feasible_iterate_is_a_qp_failure_not_infeasibility(monkeypatch):
    """The streak rule (ELASTIC_STREAK_MAX elastic steps in a row: locally infeasible) is made to
    fire at the first accepted iterate: on the linear-quadratic problem that iterate satisfies
    the linear dynamics, so the verdict is the QPs' failure (numerical_error, with the QP's
    message), never 'infeasible'; on the contradictory problem, never feasible, it stays
    'infeasible'."""
    from octrans.solvers.sqp import run
    from octrans.testing import contradictory_problem

    monkeypatch.setattr(run, "ELASTIC_STREAK_MAX", -1)
    sol = oc.solve(oc.problem("linear-quadratic"), "trapezoidal", nodes=20, solver="sqp")
    assert sol.status == oc.Status.NUMERICAL_ERROR and "QP subproblem" in sol.message
    sol = oc.solve(contradictory_problem(), "trapezoidal", nodes=20, solver="sqp")
    assert sol.status == oc.Status.INFEASIBLE


def test_nan_at_the_guess_is_a_clear_status():
    p = oc.Problem("nan")
    x = p.state("x", initial=0.0, final=1.0)
    u = p.control("u", bounds=(-1, 1))
    p.final_time(1.0)
    p.dynamics({x: np.sqrt(x - 2.0) + u})  # sqrt of a negative number at the guess
    p.minimize(p.integral(u**2))
    sol = oc.solve(p, "trapezoidal", nodes=10, solver="sqp")
    assert sol.status == oc.Status.NUMERICAL_ERROR
    assert "NaN" in sol.message and "guess" in sol.message


def test_unknown_sqp_option():
    with pytest.raises(oc.UnknownNameError, match="option for solver 'sqp' 'maxiter'"):
        oc.solve(oc.problem("brachistochrone"), nodes=10, solver="sqp", solver_options={"maxiter": 3})
    with pytest.raises(oc.DefinitionError, match="hessian"):
        SQP(hessian="newton")


def _barrier(nlp, mu=0.1):
    from octrans.solvers.sqp.barrier import Barrier
    from octrans.solvers.sqp.iterate import Evaluator

    return Barrier(Evaluator(nlp), mu)


def test_fraction_to_boundary_by_hand():
    """W&B 2006 Eq. 15 with tau = 0.99 on HS071's box [1, 5]^4, worked out by hand."""
    from octrans.solvers.sqp.barrier import NoBarrier

    barrier = _barrier(hs071())
    z = np.array([2.0, 3.0, 4.0, 1.5])
    d = np.array([-2.0, 0.5, 2.0, 0.0])  # hits x1 = 1 at 0.5, x3 = 5 at 0.5
    assert barrier.fraction_to_boundary(z, d) == pytest.approx(0.99 * 0.5)
    assert barrier.fraction_to_boundary(z, np.array([0.1, 0.0, 0.0, 0.0])) == 1.0
    # plain SQP: the QP bounds hold the bounds, full step allowed
    assert NoBarrier().fraction_to_boundary(z, d) == 1.0


def test_barrier_derivatives_match_finite_differences():
    barrier = _barrier(hs071())
    z = np.array([1.5, 2.0, 4.5, 3.0])
    barrier.zl = barrier.mu / (z - 1.0)  # on the central path the primal-dual Hessian is the primal one
    barrier.zu = barrier.mu / (5.0 - z)
    grad, diag = barrier.gradient(z), barrier.hessian_diagonal(z)
    h = 1e-6
    for i in range(4):
        e = np.zeros(4)
        e[i] = h
        fd = (barrier.value(z + e) - barrier.value(z - e)) / (2 * h)
        e2 = 1e-3 * e / h
        fd2 = (barrier.value(z + e2) - 2 * barrier.value(z) + barrier.value(z - e2)) / 1e-6
        assert grad[i] == pytest.approx(fd, rel=1e-6)
        assert diag[i] == pytest.approx(fd2, rel=1e-4)
    assert barrier.value(np.array([1.0, 2.0, 2.0, 2.0])) == np.inf  # on a bound: outside the interior


def test_barrier_parameter_decreases_superlinearly_then_drops():
    """W&B 2006 Eq. 7: mu <- min(0.2 mu, mu^1.5): 0.1 -> 0.02 -> 0.002828... -> 1.5e-4 ...; below
    0.1 tol the barrier is dropped (NoBarrier)."""
    barrier = _barrier(hs071(), mu=0.1)
    assert barrier.decreased(1e-8).mu == pytest.approx(0.02)
    assert barrier.decreased(1e-8).mu == pytest.approx(0.02 ** 1.5)
    mus = []
    while barrier.on:
        mus.append(barrier.mu)
        barrier = barrier.decreased(1e-8)
    assert mus[-1] >= 1e-9 and mus[-1] ** 1.5 < 1e-9 and barrier.mu == 0.0


def test_face_step_solves_the_face_qp_with_an_indefinite_hessian():
    """H indefinite in R^3 but positive definite on the face {d1 + d2 + d3 = 1, d3 = 0 (bound)}:
    the face step is the equality-constrained minimiser (worked out by hand).  With d3 free the
    reduced Hessian on {d1 + d2 + d3 = 0} is still positive definite: the step is the face's
    minimiser although d'Hd < 0 (the inertia test accepts what the curvature test of the
    inertia-free method would refuse); with H33 = -3 the reduced Hessian is indefinite: refused."""
    from collections import Counter

    from octrans.solvers.sqp.qpsolve import QPSolver
    from octrans.solvers.sqp.settings import resolve

    H = sp.csc_matrix(np.diag([2.0, 1.0, -0.5]))
    solver = QPSolver(resolve({}), H, sp.csc_matrix(np.ones((1, 3))), Counter())
    q = np.array([1.0, -1.0, -3.0])
    A = sp.csc_matrix(np.vstack([np.ones((1, 3)), np.eye(3)]))
    l = np.array([1.0, -10.0, -10.0, 0.0])
    u = np.array([1.0, 10.0, 10.0, 0.0])
    res = solver.face_step(H, q, A, l, u, np.zeros(3), np.zeros(4), scale=2.0)
    assert res is not None and res.info["inertia_ok"]
    # on the face d3 = 0, d2 = 1 - d1: minimise d1^2 + (1-d1)^2/2 + d1 - (1-d1)  ->  d1 = -1/3
    np.testing.assert_allclose(res.x, [-1.0 / 3.0, 4.0 / 3.0, 0.0], atol=1e-10)
    assert qp_residual(H, q, A, l, u, res.x, res.y) < 1e-10
    # d3 free and q = 0: H d = lambda (1,1,1) on the plane -> d = (-1, -2, 4), d'Hd = -2 < 0, but
    # Z'HZ = [[1.5, -0.5], [-0.5, 0.5]] (Z = [[1, 0], [0, 1], [-1, -1]]) is positive definite
    l[3], u[3] = -10.0, 10.0
    res = solver.face_step(H, np.zeros(3), A, l, u, np.zeros(3), np.zeros(4), scale=2.0)
    assert res is not None
    np.testing.assert_allclose(res.x, [-1.0, -2.0, 4.0], atol=1e-10)
    # H33 = -3: Z'HZ = [[-1, -3], [-3, -2]] is indefinite -> no face step
    H3 = sp.csc_matrix(np.diag([2.0, 1.0, -3.0]))
    assert solver.face_step(H3, np.zeros(3), A, l, u, np.zeros(3), np.zeros(4), scale=2.0) is None


def test_refinement_reports_a_stall_but_not_a_residual_gone_nan():
    """Iterative refinement of K x = b (K = diag(1, 2)) with an approximate inverse: one that
    contracts (M = diag(1.1, 2.2): error x0.09 a step) reaches 1e-14 and has not stalled; one
    that stops contracting (a singular K's inconsistent part, here M's solve leaves the second
    component's residual unchanged) has; a solve that returns NaN has not (that is instability,
    for the pivoting LU to settle, not a singular face)."""
    from octrans.solvers.qp import refine

    b = np.array([1.0, 1.0])

    def K0(v):
        return np.array([1.0, 2.0]) * v

    good = refine(lambda r: r / np.array([1.1, 2.2]), K0, b, steps=30, contraction=0.9)
    assert not good.stalled and good.residual < 1e-14
    np.testing.assert_allclose(good.x, [1.0, 0.5], rtol=1e-13)
    flat = refine(lambda r: np.array([r[0], 0.0]), K0, b, steps=30, contraction=0.9)
    assert flat.stalled and flat.residual == pytest.approx(1.0)
    calls = []

    def nan_after_first(r):
        calls.append(1)
        return r / 1.5 if len(calls) == 1 else np.full(2, np.nan)

    gone = refine(nan_after_first, K0, b, steps=30, contraction=0.9)
    assert not gone.stalled and np.all(np.isfinite(gone.x))


def test_an_osqp_run_stopped_by_its_iteration_limit_is_not_resumed_at_a_tighter_tolerance(monkeypatch):
    """OSQP proposes at a loose tolerance and is re-run warm at tighter ones while the polish fails;
    but a run that ended at its iteration limit did not reach even the loose one, and resuming
    it seldom gave a point the polish could finish (1 of 19 such QPs on eight suite cells, 6 s of
    their 22): one OSQP call then, and its point is the QP's answer."""
    from collections import Counter

    from octrans.solvers import qp
    from octrans.solvers.sqp import qpsolve
    from octrans.solvers.sqp.settings import resolve

    class Stub:
        def __init__(self, limit):
            self.limit, self.calls = limit, []

        def solve(self, P, q, A, l, u, *, x0=None, y0=None, eps=1e-6):
            self.calls.append(eps)
            return qp.QPResult(np.zeros(2), np.zeros(3), "solved_inaccurate", iterations=1000,
                               info={"iteration_limit": self.limit})

    monkeypatch.setattr(qpsolve, "primal_dual_active_set", lambda *a, **k: None)  # the polish fails
    P = sp.identity(2, format="csc")
    J = sp.csc_matrix(np.ones((1, 2)))
    solver = qpsolve.QPSolver(resolve({}), P, J, Counter())
    A = sp.vstack([J, sp.identity(2)], format="csc")
    l, u = np.array([1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0])
    for limit, calls in ((False, 3), (True, 1)):
        stub = Stub(limit)
        res = solver.solve(P, np.zeros(2), A, l, u, None, None, 1e-9, backend=stub, bound_rows=1)
        assert len(stub.calls) == calls and res.iterations == 1000 * calls
        assert stub.calls[0] == qpsolve.POLISH_PROPOSAL_TOL


@pytest.mark.parametrize("scheme", ["trapezoidal", "hermite-simpson"])
def test_bang_bang_options_on_the_minimum_time_double_integrator(scheme):
    """Bang-bang, t_f* = 2 (analytic): the interior start + face steps (made to go through their
    restoration, fallback=False) reach the same KKT point as the plain SQP (the default), within
    the discretisation error of 2, with residuals far below IPOPT's; the bang-bang preset falls
    back to the plain SQP here (the guess needs a restoration) and says so."""
    p = oc.problem("double-integrator")
    plain = oc.solve(p, scheme, nodes=41, solver="sqp")
    bang = oc.solve(p, scheme, nodes=41, solver="sqp", solver_options={"preset": "bang-bang", "fallback": False})
    fallback = oc.solve(p, scheme, nodes=41, solver="sqp", solver_options={"preset": "bang-bang"})
    ip = oc.solve(p, scheme, nodes=41, solver="ipopt")
    assert plain.stats["preset"] == "plain" and fallback.stats["preset"] == "bang-bang"
    assert "fallback" not in bang.stats and "fallback" not in plain.stats
    assert "plain SQP" in fallback.stats["fallback"] and "fallback" in fallback.message
    assert fallback.objective == pytest.approx(plain.objective, rel=1e-12)
    assert len(fallback.stats["history"]["obj"]) == len(plain.stats["history"]["obj"])  # + none from attempt 1
    assert bang.success, bang.message
    assert bang.objective == pytest.approx(2.0, abs=2e-3)
    assert bang.objective == pytest.approx(plain.objective, rel=1e-10)
    assert bang.objective <= ip.objective + 1e-9  # IPOPT stops at a barrier residual above the optimum
    assert bang.kkt_residuals().max < 1e-10


def _box_nlp():
    """``min z0 + z1 + 0.1 z0^2`` on [0, 1]^2 with an inactive ``z0^2 + z1^2 <= 10``: the optimum
    (0, 0) has every variable at a bound (an empty KKT system in the polish)."""
    z = ca.MX.sym("z", 2)
    V, C = Layout(), Layout()
    V.add("z", (2, 1))
    C.add("g", (1, 1))
    return NLP(z, z[0] + z[1] + 0.1 * z[0] ** 2, ca.sumsqr(z), np.zeros(2), np.ones(2), np.array([-np.inf]),
               np.array([10.0]), np.array([0.5, 0.5]), V, C)


@pytest.mark.parametrize("options", [{}, {"face_step": True}, {"interior_start": True}])
def test_every_variable_at_a_bound(options):
    res = SQP(**options).solve(_box_nlp())
    assert res.status == oc.Status.OPTIMAL, res.message
    np.testing.assert_allclose(res.z, [0.0, 0.0], atol=1e-8)
    np.testing.assert_allclose(res.lam_x, [-1.0, -1.0], atol=1e-7)  # the gradient at (0, 0), lower bounds


def test_partitioned_bfgs_elements_satisfy_their_secant_conditions():
    """Constraints g_r = 1/2 z_S' Q_r z_S on overlapping supports S (rows 0, 1 share one): after
    one update every element matrix satisfies its own secant condition B_e s_e = y_e with
    y_e = sum_r lam_r Q_r s_e, and the assembled matrix is the sum of the embedded elements."""
    from octrans.solvers.quasi_newton import PartitionedBFGS

    rng = np.random.default_rng(3)
    n = 7
    supports = [[0, 1, 2], [0, 1, 2], [2, 3, 4], [4, 5, 6]]
    Q = []
    for S in supports:
        M = rng.normal(size=(3, 3))
        Q.append(np.eye(3) + 0.1 * (M + M.T))
    lam = np.array([1.0, 0.5, 2.0, 1.5])

    def jac(z):
        J = np.zeros((4, n))
        for r, S in enumerate(supports):
            J[r, S] = Q[r] @ z[S]
        return sp.csc_matrix(J)

    pattern = sp.csc_matrix(np.array([[1.0 if c in S else 0.0 for c in range(n)] for S in supports]))
    qn = PartitionedBFGS(pattern, sp.csc_matrix((n, n)), n)
    assert qn.elements == 3  # rows 0 and 1 have the same support: one element
    z0, s = rng.normal(size=n), 0.1 * rng.normal(size=n)
    qn.update(s, np.zeros(n), np.zeros(n), jac(z0 + s), jac(z0), lam)
    dense = np.zeros((n, n))
    for S, rows in (([0, 1, 2], [0, 1]), ([2, 3, 4], [2]), ([4, 5, 6], [3])):
        y = sum(lam[r] * Q[r] @ s[S] for r in rows)
        blocks = next(c for c in qn.classes if c["k"] == 3)
        e = next(i for i, v in enumerate(blocks["var"]) if list(v) == S)
        B = blocks["B"][e]
        np.testing.assert_allclose(B @ s[S], y, rtol=1e-12)
        assert np.linalg.eigvalsh(B).min() > 0
        dense[np.ix_(S, S)] += B
    np.testing.assert_allclose(qn.matrix().toarray(), dense + qn.floor * np.eye(n), atol=1e-14)


def test_partitioned_bfgs_on_the_brachistochrone():
    """The sparse quasi-Newton Hessian reaches IPOPT's optimum (Hermite-Simpson, 40 nodes)."""
    p = oc.problem("brachistochrone")
    ref = oc.solve(p, "hermite-simpson", nodes=40)
    sol = oc.solve(p, "hermite-simpson", nodes=40, solver="sqp", solver_options={"hessian": "partitioned-bfgs"})
    assert sol.success
    assert sol.objective == pytest.approx(ref.objective, rel=1e-6)
    assert sol.kkt_residuals().max < 1e-8


def test_dense_bfgs_refuses_large_nlps_and_names_the_sparse_one():
    p = oc.problem("brachistochrone")
    with pytest.raises(oc.DefinitionError, match="partitioned-bfgs"):
        oc.solve(p, "hermite-simpson", nodes=1200, solver="sqp", solver_options={"hessian": "bfgs"})


def test_fixed_pattern_values_with_the_remembered_structure():
    """Values of CSC and CSR matrices (subsets of the pattern, in turn, twice each: the second
    call uses the remembered positions) == the scatter from COO; entries outside are an error."""
    from octrans.sparse import FixedPattern

    rng = np.random.default_rng(1)
    P = sp.random(30, 20, density=0.3, random_state=rng, format="csc")
    F = FixedPattern(P)
    for fmt in ("csr", "csc", "csr", "csc"):
        M = P.asformat(fmt).copy()
        M.data = rng.normal(size=M.nnz)
        ref = F.values(sp.coo_matrix(M))
        np.testing.assert_array_equal(F.values(M), ref)
        np.testing.assert_array_equal(F.values(M), ref)
        np.testing.assert_allclose(F.matrix(ref).toarray(), M.toarray())
    outside = sp.csc_matrix(np.ones((30, 20)))
    with pytest.raises(ValueError, match="outside"):
        F.values(outside)


def test_partitioned_bfgs_without_constraints():
    """An NLP with no constraints (m = 0): the only elements are the objective's Hessian blocks,
    ``min (z0 - 1)^2 + (z1 + 2)^2 + z2`` on z2 >= 0, optimum (1, -2, 0)."""
    z = ca.MX.sym("z", 3)
    V, C = Layout(), Layout()
    V.add("z", (3, 1))
    nlp = NLP(z, (z[0] - 1) ** 2 + (z[1] + 2) ** 2 + z[2], ca.MX(0, 1), np.array([-10.0, -10.0, 0.0]),
              np.full(3, 10.0), np.zeros(0), np.zeros(0), np.array([3.0, 3.0, 3.0]), V, C)
    res = SQP(hessian="partitioned-bfgs").solve(nlp)
    assert res.status == oc.Status.OPTIMAL, res.message
    np.testing.assert_allclose(res.z, [1.0, -2.0, 0.0], atol=1e-7)


def test_fallback_stays_within_max_iter():
    """The fallback's plain SQP gets what is left of max_iter, not a fresh budget."""
    res = SQP(max_iter=3).solve(hs071())
    assert res.iterations <= 3
    assert res.status in (oc.Status.MAX_ITERATIONS, oc.Status.OPTIMAL_INACCURATE)


def test_numeric_function_matches_casadi_on_sparse_outputs():
    """The buffered evaluation the SQP uses == CasADi's own, with structurally zero entries kept:
    a zero objective (no nonzeros), a gradient of a subset of the variables, a sparse Jacobian."""
    import casadi as ca

    from octrans.sparse import NumericFunction, casadi_to_scipy

    z = ca.MX.sym("z", 4)
    f0 = ca.MX(1, 1)  # structurally zero
    g = ca.vertcat(z[0] * z[1], ca.sin(z[3]), ca.MX(1, 1))
    fn = ca.Function("t", [z], [f0, ca.gradient(z[2] ** 2, z), g, ca.jacobian(g, z)])
    nf = NumericFunction(fn)
    zv = np.array([0.5, -2.0, 3.0, 0.25])
    out = nf(zv)
    ref = fn(zv)
    assert nf.dense(0, out[0]).tolist() == [0.0]
    np.testing.assert_array_equal(nf.dense(1, out[1]), np.asarray(ref[1]).ravel())
    np.testing.assert_array_equal(nf.dense(2, out[2]), np.asarray(ref[2]).ravel())
    np.testing.assert_array_equal(nf.csc(3, out[3]).toarray(), casadi_to_scipy(ref[3]).toarray())
    out2 = nf(2 * zv)  # buffers are reused: the first result is a copy, not a view
    np.testing.assert_array_equal(nf.dense(1, out[1]), np.asarray(ref[1]).ravel())
    np.testing.assert_array_equal(nf.dense(1, out2[1]), [0, 0, 12.0, 0])


def test_primal_active_set_follows_negative_curvature_to_the_other_bound():
    """min -x1^2/2 - 1.5 x1 + x2^2/2 on the box [-1, 1]^2 from x = (-1, 0): the lower bound of
    x1 has the wrong multiplier (0.5), the face without it has no minimiser (curvature -1), so the
    step runs downhill to x1 = 1, the global minimiser, with multiplier 2.5 on that upper bound."""
    P = sp.csc_matrix(np.diag([-1.0, 1.0]))
    q = np.array([-1.5, 0.0])
    A = sp.identity(2, format="csc")
    l, u = np.full(2, -1.0), np.full(2, 1.0)
    res = primal_active_set(P, q, A, l, u, np.array([-1.0, 0.0]), np.array([-1.0, 0.0]), bound_rows=0)
    assert res is not None
    np.testing.assert_allclose(res.x, [1.0, 0.0], atol=1e-14)
    np.testing.assert_allclose(res.y, [2.5, 0.0], atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_primal_active_set_matches_the_convex_qp_solution(seed):
    """On a strictly convex box-constrained QP the primal active-set method from the feasible
    point 0 ends at the solution a dense solve of its KKT conditions confirms."""
    import cvxpy as cp

    rng = np.random.default_rng(seed)
    n = 15
    M = rng.normal(size=(n, n))
    P = sp.csc_matrix(M @ M.T + 0.1 * np.eye(n))
    q = 3.0 * rng.normal(size=n)
    A = sp.identity(n, format="csc")
    l, u = -np.ones(n), np.ones(n)
    res = primal_active_set(P, q, A, l, u, np.zeros(n), np.zeros(n), bound_rows=0, max_iter=60)
    assert res is not None
    x = cp.Variable(n)
    cp.Problem(cp.Minimize(0.5 * cp.quad_form(x, cp.psd_wrap(P)) + q @ x), [x >= l, x <= u]).solve(
        solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    np.testing.assert_allclose(res.x, x.value, atol=1e-7)
    assert res.residual < 1e-10
    assert 0 < np.sum(np.abs(res.x) == 1.0) < n  # some bounds active, some not


def test_primal_active_set_keeps_the_ordinary_step_when_the_curvature_along_it_is_positive():
    """P = diag(1, -1e-3, 1), q = (0, 0, -2) on [-10, 10]^3 from x3 at its lower bound (wrong
    multiplier): releasing it, the step to the face's stationary point (0, 0, 2) has positive
    curvature although the face's inertia is wrong (x2); the method takes that step and reports
    the wrong inertia, instead of running past it along the line (the objective would rise)."""
    P = sp.csc_matrix(np.diag([1.0, -1e-3, 1.0]))
    q = np.array([0.0, 0.0, -2.0])
    Ag = sp.csc_matrix((1, 3))  # no general rows: the FaceKKT path with only bounds
    A = sp.vstack([Ag, sp.identity(3)], format="csc")
    l = np.concatenate([[-INF], np.full(3, -10.0)])
    u = np.concatenate([[INF], np.full(3, 10.0)])
    kkt = FaceKKT(sp.identity(3, format="csc"), Ag)
    res = primal_active_set(P, q, A, l, u, np.array([0.0, 0.0, -10.0]), np.array([0.0, 0.0, 0.0, -1.0]),
                            bound_rows=1, kkt=kkt)
    assert res is not None
    np.testing.assert_allclose(res.x, [0.0, 0.0, 2.0], atol=1e-12)
    assert res.info["inertia_ok"] is False


def test_primal_active_set_pivots_where_the_released_face_has_no_curvature():
    """min -x1 - x2/2 + x2^2/2 on [0, 1]^2 from the corner (0, 0), both lower bounds in the working
    set with wrong multipliers (1 and 0.5).  Releasing x1 leaves a face on which x1 has no
    curvature (an LP-like control): its KKT matrix is singular, so instead of solving it the
    method moves along the release direction to the first constraint in the way, x1's upper bound
    (a pivot); then x2's release has curvature 1 and stops at its minimiser 0.5.  Solution
    (1, 0.5) with multiplier 1 on x1's upper bound (by hand), in three factorisations."""
    P = sp.csc_matrix(np.diag([0.0, 1.0]))
    q = np.array([-1.0, -0.5])
    Ag = sp.csc_matrix((1, 2))  # no general rows: the FaceKKT path with only bounds
    A = sp.vstack([Ag, sp.identity(2)], format="csc")
    l = np.array([-INF, 0.0, 0.0])
    u = np.array([INF, 1.0, 1.0])
    kkt = FaceKKT(sp.identity(2, format="csc"), Ag)
    res = primal_active_set(P, q, A, l, u, np.zeros(2), np.zeros(3), bound_rows=1, kkt=kkt)
    assert res is not None and kkt.factorisations == 3
    np.testing.assert_allclose(res.x, [1.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(res.y, [0.0, 1.0, 0.0], atol=1e-12)


def test_primal_active_set_without_face_kkt_releases_plainly():
    """The primal method with the bounds as general rows (no ``bound_rows``, so no QDLDL factors
    and no release direction): min (x1^2 + x2^2)/2 - 2 x1 - x2/2 on [0, 1]^2 from the corner
    (0, 0) releases, re-solves and blocks as in N&W Alg. 16.3, to (1, 0.5) with multiplier 1 on
    x1's upper bound (by hand)."""
    P = sp.identity(2, format="csc")
    q = np.array([-2.0, -0.5])
    A = sp.identity(2, format="csc")
    l, u = np.zeros(2), np.ones(2)
    res = primal_active_set(P, q, A, l, u, np.zeros(2), np.zeros(2))
    assert res is not None
    np.testing.assert_allclose(res.x, [1.0, 0.5], atol=1e-12)
    np.testing.assert_allclose(res.y, [1.0, 0.0], atol=1e-12)


def test_polish_counts_equal_bounds_as_fixed_variables():
    """x1 fixed by equal bounds, x2 + x3 = 1, min 1/2|x|^2 - 3 x2 - 2 x3: on the row the minimiser
    (x2, x3) = (1, 0) breaks both x2 <= 0.8 and x3 >= 0.1, but the row leaves one variable free
    besides x1, so only the more violated bound is added: x = (0.5, 0.8, 0.2) with multiplier 0.4
    on x2's bound (by hand), in two factorisations (an over-determined face would cost more)."""
    P = sp.identity(3, format="csc")
    q = np.array([0.0, -3.0, -2.0])
    Ag = sp.csr_matrix(np.array([[0.0, 1.0, 1.0]]))
    A = sp.vstack([Ag, sp.identity(3)], format="csc")
    l = np.array([1.0, 0.5, -1.0, 0.1])
    u = np.array([1.0, 0.5, 0.8, 1.0])
    kkt = FaceKKT(P, Ag)
    res = primal_dual_active_set(P, q, A, l, u, np.full(3, 0.5), np.zeros(4), bound_rows=1, kkt=kkt)
    assert res is not None and kkt.factorisations == 2
    np.testing.assert_allclose(res.x, [0.5, 0.8, 0.2], atol=1e-12)
    np.testing.assert_allclose(res.y[2], 0.4, atol=1e-12)


def test_settings_are_frozen_typed_and_checked():
    """Options become a frozen SQPSettings; wrong types, values and names are errors that name the
    option and what is accepted."""
    import dataclasses

    from octrans.solvers.sqp.settings import SQPSettings

    cfg = SQP(tol=1e-9).config
    assert isinstance(cfg, SQPSettings) and cfg.tol == 1e-9
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.tol = 1.0
    for bad, match in (({"tol": -1.0}, "tol must be a positive number"), ({"max_iter": 2.5}, "max_iter"),
                       ({"polish": "yes"}, "polish must be True or False"), ({"qp_solver": "gurobi"}, "qp_solver"),
                       ({"trust_radius": 0.0}, "trust_radius")):
        with pytest.raises(oc.DefinitionError, match=match):
            SQP(**bad)
    with pytest.raises(oc.UnknownNameError, match="sqp preset"):
        SQP(preset="fast")


def test_contradictory_options_raise_and_dependent_defaults_follow():
    """An option given with a partner that contradicts it is an error naming both; one the preset
    switched on follows the options given (derived off), and the settings say so."""
    with pytest.raises(oc.DefinitionError, match=r"interior_start=True needs line_search='filter'.*got line_search='l1'"):
        SQP(interior_start=True, line_search="l1")
    with pytest.raises(oc.DefinitionError, match=r"face_step=True needs polish=True"):
        SQP(face_step=True, polish=False)
    with pytest.raises(oc.DefinitionError, match=r"fallback=True needs interior_start=True"):
        SQP(preset="plain", fallback=True)
    with pytest.raises(oc.DefinitionError, match=r"cvxpy_solver='CLARABEL' needs qp_solver='cvxpy'"):
        SQP(cvxpy_solver="CLARABEL")
    bang = SQP(preset="bang-bang").config
    assert bang.interior_start and bang.face_step and bang.fallback
    l1 = SQP(preset="bang-bang", line_search="l1").config
    assert not l1.interior_start and l1.face_step and not l1.fallback  # fallback follows interior_start
    bfgs = SQP(preset="bang-bang", hessian="bfgs").config
    assert not (bfgs.interior_start or bfgs.face_step or bfgs.fallback)
    assert SQP(preset="bang-bang", interior_start=False).config.face_step
    assert SQP(qp_solver="cvxpy", cvxpy_solver="CLARABEL").config.cvxpy_solver == "CLARABEL"


@pytest.mark.parametrize("preset", ["plain", "bang-bang"])
def test_rocket_car_leaves_the_infeasible_region_its_first_step_enters(preset):
    """Minimum time x'' = u, |u| <= 1, from (1, 1) to rest (t_f* = 1 + sqrt(6), Bryson & Ho 1975):
    the first full step goes to t_f = 0.1, where no trajectory reaches the origin.  The restoration
    phase (l1 violation with a proximal term) walks back out, as IPOPT's does, and the SQP reaches
    IPOPT's optimum; a Levenberg-Marquardt phase on the squared violation stopped at a spurious
    stationary point there and the solve ended 'infeasible' on every scheme."""
    p = oc.problem("rocket-car")
    ip = oc.solve(p, "hermite-simpson", nodes=50, solver="ipopt")
    sq = oc.solve(p, "hermite-simpson", nodes=50, solver="sqp", solver_options={"preset": preset})
    assert sq.status == oc.Status.OPTIMAL, sq.message
    assert sq.stats["restoration_phases"] >= 1
    assert sq.objective == pytest.approx(ip.objective, rel=1e-6)
    assert sq.objective == pytest.approx(1 + np.sqrt(6), rel=2e-3)  # the discretisation's error at 50 nodes


def test_the_interior_start_begins_with_the_barriers_newton_step():
    """With the interior start no bound is active at the guess, so the first step is the face step
    on the empty working set with the exact Hessian (no convexification recorded), not OSQP's
    convexified QP (which the old code recorded as ``rho=...``); the rigid tether boost at 100
    nodes still reaches IPOPT's optimum (measured 2.3e-7 apart)."""
    p = oc.problem("tether")
    sq = oc.solve(p, "hermite-simpson", nodes=100, solver="sqp")
    ip = oc.solve(p, "hermite-simpson", nodes=100)
    assert sq.status == oc.Status.OPTIMAL, sq.message
    assert sq.stats["history"]["hessian"][0] == "-"
    assert sq.objective == pytest.approx(ip.objective, rel=1e-6)


def test_a_problem_recommends_solver_options_under_the_users():
    """The tether asks for the SQP's bang-bang preset (Problem.solver_defaults); options given to
    solve() win, and other problems get the SQP's own default."""
    from octrans.api import _solver

    tether = oc.problem("tether")
    assert tether.solver_defaults == {"sqp": {"preset": "bang-bang"}}
    assert _solver("sqp", {"max_iter": 3}, tether).config.preset == "bang-bang"
    assert _solver("sqp", {"preset": "plain"}, tether).config.preset == "plain"
    assert _solver("sqp", {}, oc.problem("brachistochrone")).config.preset == "plain"
    assert _solver("ipopt", {}, tether).settings.get("preset") is None  # only the solver it names


def test_positive_definiteness_from_the_ldl_inertia_matches_the_eigenvalues():
    """QDLDL's D decides definiteness as the smallest eigenvalue does, on 200 random sparse
    symmetric matrices of both kinds (and on the empty one)."""
    rng = np.random.default_rng(0)
    outcomes = set()
    for _ in range(200):
        n = int(rng.integers(1, 30))
        A = rng.normal(size=(n, n))
        M = A + A.T + rng.normal() * n * np.eye(n)
        M[np.abs(M) < 0.5] = 0.0
        M = (M + M.T) / 2
        expected = bool(np.linalg.eigvalsh(M).min() > 0)
        assert is_positive_definite(sp.csc_matrix(M)) == expected
        outcomes.add(expected)
    assert outcomes == {True, False} and is_positive_definite(sp.csc_matrix((0, 0)))


def test_definiteness_on_a_fixed_pattern_matches_the_eigenvalues():
    """The refactorising test (one QDLDL symbolic analysis, then numeric updates) decides as the
    smallest eigenvalue does, on 200 matrices of one pattern taken in turn, singular ones (a zero
    row and column: a zero pivot) among them, and on one outside the pattern."""
    rng = np.random.default_rng(1)
    n = 12
    mask = np.abs(rng.normal(size=(n, n))) > 0.8
    mask = mask | mask.T | np.eye(n, dtype=bool)
    test = DefinitenessTest(sp.csc_matrix(mask.astype(float)))
    outcomes = set()
    for k in range(200):
        M = rng.normal(size=(n, n)) * mask
        M = (M + M.T) / 2 + rng.normal(loc=2.0, scale=2.0) * np.eye(n)
        singular = k % 7 == 0
        if singular:  # (eigvalsh may put its zero eigenvalue at +1e-17)
            j = int(rng.integers(n))
            M[j, :] = M[:, j] = 0.0
        expected = not singular and bool(np.linalg.eigvalsh(M).min() > 0)
        assert test(sp.csc_matrix(M)) == expected
        outcomes.add(expected)
    assert outcomes == {True, False}
    assert test(sp.csc_matrix(np.ones((n, n)) + n * np.eye(n)))  # outside the pattern: the one-off test


def test_hypersensitive_needs_the_inertia_corrected_kkt_step():
    """The hypersensitive problem with t_f = 1e4 (Rao & Mease 2000; the standard hard case), HS
    200 nodes: far from the solution the reduced Hessian is indefinite, H + rho J'J cannot be made
    positive definite, and the shift it then needs (tau ~ 1e6) made the SQP crawl to max_iter.
    The KKT step on OSQP's face with the smallest inertia-correcting delta (IPOPT's correction)
    reaches IPOPT's optimum."""
    p = oc.problem("hypersensitive")
    ip = oc.solve(p, "hermite-simpson", nodes=200, solver="ipopt")
    sq = oc.solve(p, "hermite-simpson", nodes=200, solver="sqp")
    assert sq.status == oc.Status.OPTIMAL, sq.message
    assert sq.objective == pytest.approx(ip.objective, rel=1e-6)
    assert sq.stats["face_steps"] >= 1  # the inertia-corrected steps


def test_qps_on_a_settled_active_set_need_no_osqp():
    """The linear-quadratic problem's QPs have only equality rows, so the primal-dual active-set
    method on the last multipliers' working set solves each one exactly with one factorisation:
    OSQP is never called, and the optimum is IPOPT's.  On a bound-constrained problem (the
    shared-capacity problem) the QPs of later iterations settle the same way."""
    p = oc.problem("linear-quadratic")
    ip = oc.solve(p, "hermite-simpson", nodes=50, solver="ipopt")
    sq = oc.solve(p, "hermite-simpson", nodes=50, solver="sqp")
    assert sq.status == oc.Status.OPTIMAL, sq.message
    assert sq.objective == pytest.approx(ip.objective, rel=1e-9)
    assert sq.stats["qp_iterations"] == 0
    assert sq.stats["warm_active_set_successes"] == sq.stats["warm_active_set_attempts"] == sq.stats["iterations"]
    p = oc.problem("shared-capacity")
    ip = oc.solve(p, "lgl", segments=20, degree=5, solver="ipopt")
    sq = oc.solve(p, "lgl", segments=20, degree=5, solver="sqp")
    assert sq.status == oc.Status.OPTIMAL, sq.message
    assert sq.objective == pytest.approx(ip.objective, rel=1e-6)
    assert sq.stats["warm_active_set_successes"] >= sq.stats["iterations"] - 1


@pytest.mark.parametrize("scheme, mesh", [("trapezoidal", {"nodes": 100}), ("lgr", {"segments": 20, "degree": 5})])
def test_singular_arc_of_catalyst_mixing_converges(scheme, mesh):
    """Catalyst mixing (COPS 14): its Lagrangian Hessian is indefinite in every node's block
    (``u`` times the states).  Flipping each block's negative eigenvalues (the convexification
    before wave 2) damped every step: 300 iterations and ``max_iterations`` on both meshes.  The
    augmented-Lagrangian term, which leaves the QP's step alone, converges (22 and 37 measured)
    to IPOPT's optimum on the same NLP."""
    problem = oc.problem("catalyst-mixing")
    ipopt = oc.solve(problem, scheme, **mesh)
    sol = oc.solve(problem, scheme, solver="sqp", **mesh)
    assert sol.status == oc.Status.OPTIMAL, sol.message
    assert sol.objective <= ipopt.objective + 1e-6 * abs(ipopt.objective)
    assert sol.stats["iterations"] < 100


def test_free_flying_robot_with_lgr_converges_to_ipopts_optimum():
    """The free-flying robot (Betts Ex. 6.13), LGR 40 x 5: its controls' reduced Hessian is
    indefinite, no augmented-Lagrangian weight makes it positive definite, and the shift on
    ``H + rho J_E'J_E`` with ``rho`` capped at 1e2 rho0 was ~0.05: every step damped, 300
    iterations (``max_iterations``) 9.6e-4 short of IPOPT's optimum.  With the cap at 1e4 rho0
    (``convexify.SHIFT_RHO``) it converges to IPOPT's optimum or better (78 iterations; 48 with
    the shift bisected)."""
    p = oc.problem("free-flying-robot")
    ip = oc.solve(p, "lgr", segments=40, degree=5)
    sq = oc.solve(p, "lgr", segments=40, degree=5, solver="sqp", solver_options={"time_limit": 60.0})
    assert sq.status == oc.Status.OPTIMAL, sq.message
    assert sq.objective <= ip.objective * (1 + 1e-6)
    assert sq.stats["iterations"] < 200


def test_a_kkt_step_whose_primal_dual_iteration_cycles_is_found_by_the_primal_one():
    """COPS' robot arm (three bang-bang controls, minimum time), LGR 40 x 5: the convexification
    shift is ~0.1 |H|, and the inertia-corrected KKT step on OSQP's face did not settle (the
    primal-dual active-set iteration cycles on its near-vertex faces: 32 failures in 40
    iterations), so every step was damped by the shift and the SQP crept to IPOPT's optimum in
    164 iterations.  The primal active-set method from the polished QP solution then solves the
    face: 15 iterations."""
    p = oc.problem("robot-arm")
    ip = oc.solve(p, "lgr", segments=40, degree=5, solver_options={"tol": 1e-12})
    sq = oc.solve(p, "lgr", segments=40, degree=5, solver="sqp", solver_options={"max_iter": 40})
    assert sq.status == oc.Status.OPTIMAL, sq.message
    assert abs(sq.objective - ip.objective) <= 1e-8 * ip.objective
    assert sq.stats["primal_face_steps"] > 0


def test_a_qp_solution_that_leaves_augmented_lagrangian_bounds_is_solved_again_without_them():
    """Orbit raising, trapezoidal 200 nodes: the convexification adds ``rho e_i e_i'`` on the
    bounds active at the current multipliers; where the QP's solution leaves one, that term damps
    the step off it and stays in the next iterate's stationarity (no multiplier takes it), so
    the SQP converged linearly: 43 iterations.  Re-solved without the bounds it left
    (``steps.RESETTLE``), 21 (measured) to IPOPT's optimum."""
    p = oc.problem("orbit-raising")
    ip = oc.solve(p, "trapezoidal", nodes=200, solver_options={"tol": 1e-12})
    sq = oc.solve(p, "trapezoidal", nodes=200, solver="sqp", solver_options={"max_iter": 30})
    assert sq.status == oc.Status.OPTIMAL, sq.message
    assert abs(sq.objective - ip.objective) <= 1e-8 * abs(ip.objective)
    assert sq.stats["resettled_qps"] > 0


def _stall_run(kkts, unpolished=STALL_ITERATIONS):
    """The iteration (or None) at which :class:`Termination` calls a stall over iterates with
    these scaled KKT errors, ``unpolished`` of each window's QPs solved by OSQP alone, and the
    point it would then return."""
    term = Termination(SQPSettings(), ev=None)
    points = [types.SimpleNamespace(kkt=types.SimpleNamespace(max=v)) for v in kkts]
    for k, it in enumerate(points):
        assert term.check(it, k, barrier_recent=False) is None
        if term.stalled(k, unpolished):
            return k, term.finish(it, "stalled")
    return None, None


def test_a_stall_among_acceptable_points_on_inexact_qps_stops_there():
    """KKT errors that wander between 1e-7 and 3e-7 over unpolished QPs (the tumour problem's
    trapezoidal run did from its 31st iteration to the limit) stop the SQP STALL_ITERATIONS after
    the first of them, at the last one, as ``acceptable``.  Not a stall: the same over polished
    QPs (the hang glider with LGR wanders so and converges later), a linear convergence at rate
    0.85 (10x in 15 steps) from 1e-5, iterates above acceptable_tol."""
    wander = [1e-3, 1e-4, *(2e-7 + 1e-7 * math.sin(k) for k in range(40))]
    k, (point, status) = _stall_run(wander)
    assert k == 2 + STALL_ITERATIONS and status == "acceptable"
    assert point.kkt.max == wander[k]
    assert _stall_run(wander, unpolished=STALL_ITERATIONS // 2 - 1)[0] is None
    assert _stall_run([1e-5 * 0.85 ** k for k in range(40)])[0] is None  # ends at 1.8e-8 > tol
    assert _stall_run([2e-5] * 60)[0] is None


@pytest.mark.parametrize("scheme", ["trapezoidal", "hermite-simpson"])
def test_an_objective_of_tiny_gradient_is_scaled_up(scheme):
    """The batch reactor in small units (x1(0) = 1e-6 mol/L, time in seconds, the yield x2
    given its scale 1e-6): the objective's gradient on the scaled variables is 1e-6, and the
    absolute tol then let the SQP stop 'optimal' 5.8 % short (trapezoidal) and
    'optimal_inaccurate' 4.8 % short (HS).  Scaled up to gradient 1 (MIN_GRADIENT) it reaches
    IPOPT's optimum, 8-9 iterations (measured 4.8e-7 above it: IPOPT's complementarity gap)."""
    p = oc.Problem("batch-small-units")
    x1 = p.state("x1", initial=1e-6)
    x2 = p.state("x2", initial=0.0, scale=1e-6)
    w = p.control("w", bounds=(0.0, 5.0 / 3600.0))
    p.final_time(3600.0)
    p.dynamics({x1: -(w + 1800.0 * w**2) * x1, x2: w * x1})
    p.maximize(p.final(x2))
    ip = oc.solve(p, scheme, solver_options={"tol": 1e-12})
    sq = oc.solve(p, scheme, solver="sqp")
    assert sq.status == oc.Status.OPTIMAL, sq.message
    assert sq.stats["objective_scale"] == pytest.approx(1e6, rel=1e-6)
    assert sq.objective == pytest.approx(ip.objective, rel=1e-6)


@pytest.mark.slow
def test_an_objective_of_large_gradient_is_scaled_to_the_sqps_constants():
    """The tumour anti-angiogenesis problem (GPOPS-II's example): states ~1e4, objective
    gradient 1e4 at the guess.  Unscaled, the convexification's weights and shifts (tuned where
    gradients are ~1) damped every step and the SQP crept to 300 iterations (trapezoidal 200
    nodes: ``max_iterations`` at 7571.36, 4e-5 from IPOPT's optimum); scaled to gradient 1
    (``max_gradient``) it reaches IPOPT's optimum to 2e-9.  Whether it then also meets ``tol``
    is a matter of rounding on this singular arc (measured: ``optimal`` in 40 and in 93
    iterations, ``optimal_inaccurate`` at 150, after changes that moved the iterates at the
    level of rounding; with QPs solved exactly by Clarabel it does not terminate in 300), so
    the test asserts the objective, not the status.  From the propagated default guess (session
    30) its KKT error wanders between 1e-8 and 5e-6 from iteration 31 on; the stall rule stops
    it ``optimal_inaccurate`` at 53 (measured) instead of at the limit."""
    p = oc.problem("tumor-anti-angiogenesis")
    ip = oc.solve(p, "trapezoidal", nodes=200, solver_options={"tol": 1e-12})
    sq = oc.solve(p, "trapezoidal", nodes=200, solver="sqp", solver_options={"max_iter": 150})
    assert sq.status in (oc.Status.OPTIMAL, oc.Status.OPTIMAL_INACCURATE), sq.message
    assert sq.stats["objective_scale"] == pytest.approx(1e-4, rel=1e-9)
    assert abs(sq.objective - ip.objective) <= 1e-8 * abs(ip.objective)


@pytest.mark.slow
def test_a_solve_whose_qps_stay_inaccurate_says_so_and_names_ipopt():
    """Goddard's rocket (a singular arc under free final time), HS 200: OSQP ends most QPs
    'solved_inaccurate' and the polish fails on them (18 of the last 20 at the suite's time
    limit; IPOPT solves it in 22 iterations), so the SQP's steps are inexact and it does not
    converge.  Stopped after 30 iterations (9 of the last 10 QPs inaccurate, measured; a limit
    of iterations, not of time, so that a slower machine stops at the same point: an 8 s limit
    passed on one fresh machine and not on another), the message says so and names IPOPT; a
    solve that stops at max_iter with accurate QPs (the brachistochrone after 5 iterations)
    does not."""
    sq = oc.solve(oc.problem("goddard-rocket"), "hermite-simpson", nodes=200, solver="sqp",
                  solver_options={"max_iter": 30})
    assert sq.status == oc.Status.MAX_ITERATIONS
    assert "solved only inaccurately" in sq.message and "solver='ipopt'" in sq.message
    short = oc.solve(oc.problem("brachistochrone"), "hermite-simpson", nodes=40, solver="sqp",
                     solver_options={"max_iter": 5})
    assert short.status == oc.Status.MAX_ITERATIONS and "inaccurately" not in short.message


def test_restoration_accepts_full_steps_against_recent_violations():
    """The brachistochrone with LGL, 40 x 5: its guess (``v = 0``) makes the first QP infeasible,
    and the restoration's full steps, which the constraints' curvature makes increase the
    violation now and then, were cut back to alpha ~ 0.1 against the current violation: 38
    restoration steps.  Accepted against the largest of the last five violations
    (``restoration.NONMONOTONE_MEMORY``), 19 (measured); the solve still ends at IPOPT's
    optimum."""
    p = oc.problem("brachistochrone")
    ip = oc.solve(p, "lgl", segments=40, degree=5)
    sq = oc.solve(p, "lgl", segments=40, degree=5, solver="sqp")
    assert sq.status == oc.Status.OPTIMAL, sq.message
    assert sq.objective == pytest.approx(ip.objective, rel=1e-8)
    assert 0 < sq.stats["restoration_steps"] <= 25


def test_shuttle_with_lg_and_its_free_final_time_converges():
    """The shuttle's re-entry (Betts Sec. 6.1) with LG, 40 x 5: the final time's column is dense,
    and before the bordered LU the face steps' SuperLU fallbacks filled in (the solve ran out
    of time at 60 s after 30 iterations). Now it converges to IPOPT's optimum."""
    p = oc.problem("shuttle-reentry")
    ip = oc.solve(p, "lg", segments=40, degree=5)
    sq = oc.solve(p, "lg", segments=40, degree=5, solver="sqp", solver_options={"time_limit": 60.0})
    assert sq.status == oc.Status.OPTIMAL, sq.message
    assert sq.objective == pytest.approx(ip.objective, rel=1e-6)


def test_gauss_newton_restoration_step_is_the_bounded_least_squares_solution():
    """A Gauss-Newton restoration step solves ``min 1/2 |g + J d|^2 + zeta/2 |d|^2`` within the
    variable bounds (equality constraints): the same as scipy's bounded linear least squares
    (``lsq_linear``, a different algorithm) on ``[J; sqrt(zeta) I] d = [-g; 0]``, its faces
    factorised by QDLDL on the fixed pattern of ``J``."""
    from types import SimpleNamespace

    from scipy.optimize import lsq_linear

    from octrans.solvers.sqp.restoration import GaussNewton

    rng = np.random.default_rng(3)
    n, m, zeta = 30, 20, 1e-3
    J = sp.random(m, n, density=0.3, random_state=rng, format="csc") + sp.eye(m, n, format="csc")
    g = rng.normal(size=m)
    z = np.zeros(n)
    lbz, ubz = np.full(n, -0.05), np.full(n, 0.05)
    ev = SimpleNamespace(n=n, lbz=lbz, ubz=ubz, lbg=np.zeros(m), ubg=np.zeros(m))
    J.sort_indices()
    gn = GaussNewton(J)
    P = gn.hessian(J, zeta)                                      # the scatter on J's fixed pattern
    np.testing.assert_allclose(P.toarray(), GaussNewton.matrix(J, zeta).toarray(), rtol=0, atol=1e-14)
    d = gn.step(ev, P, J, z, g)
    assert gn.kkt.factorisations > 0                             # its faces by QDLDL, not the LU
    ref = lsq_linear(sp.vstack([J, np.sqrt(zeta) * sp.identity(n)]).tocsr(), np.concatenate([-g, np.zeros(n)]),
                     bounds=(lbz, ubz), tol=1e-14, lsmr_tol="auto")
    assert np.sum(np.isclose(np.abs(ref.x), 0.05)) > 3          # some bounds are active
    np.testing.assert_allclose(d, ref.x, atol=1e-9)


def test_brachistochrone_restoration_takes_gauss_newton_steps():
    """The brachistochrone with LG, 40 x 5: its guess (``v = 0``, ``theta = pi/2``) makes the
    first QP infeasible.  Most restoration steps are Gauss-Newton steps (one sparse
    factorisation per active-set face instead of OSQP on the elastic QP; 18 of 19 measured),
    and the solve reaches the published optimum (Bryson & Ho Sec. 2.7, the plugin's value)."""
    from octrans_textbook import KNOWN_OPTIMA

    sq = oc.solve(oc.problem("brachistochrone"), "lg", segments=40, degree=5, solver="sqp")
    assert sq.status == oc.Status.OPTIMAL, sq.message
    assert sq.objective == pytest.approx(KNOWN_OPTIMA["brachistochrone"], rel=1e-8)
    assert sq.stats["restoration_gauss_newton"] >= sq.stats["restoration_steps"] / 2 > 0


def test_qp_pattern_holds_the_active_path_rows_of_the_convexification():
    """The convexification adds ``rho J'J`` over the active inequality rows too; the Alp rider's
    path inequality ``|y|^2 >= ...`` couples y1 .. y4 at a node, which no defect row does.  The
    QP's fixed pattern held only the equalities' ``J'J``, and Hermite-Simpson at 40 nodes raised
    "matrix has entries outside the fixed sparsity pattern" from OSQP's setup in the second-order
    correction.  Now it converges to a KKT point (the problem has several local minima: IPOPT's
    at this mesh is 2722.70, the SQP's 2723.24; both above the 2030.856 of fine meshes).  The
    objective's gradient at the guess is ~900, so the SQP solves it scaled to gradient 1
    (``max_gradient``): ``tol`` holds for the scaled problem, and as stated the residuals are
    within ``tol / scale`` (measured 5e-7, as IPOPT's 5.1e-7 here).  Warm-started from its own
    solution it converges at iteration 0 (the multipliers rescaled)."""
    sol = oc.solve(oc.problem("alp-rider"), "hermite-simpson", nodes=40, solver="sqp")
    assert sol.status == oc.Status.OPTIMAL, sol.message
    scale = sol.stats["objective_scale"]
    assert scale < 1e-2
    assert sol.stats["kkt"]["max"] < 1e-8
    assert sol.kkt_residuals().max < min(1e-8 / scale, 1e-5)
    assert sol.objective > 2030.0
    # the multipliers come back as stated and are scaled again for a warm start: it converges at once
    warm = oc.solve(oc.problem("alp-rider"), "hermite-simpson", nodes=40, solver="sqp", guess=sol)
    assert warm.status == oc.Status.OPTIMAL and warm.stats["iterations"] <= 1


def test_the_alp_riders_curved_active_rows_are_corrected_and_convexified():
    """The Alp rider (Betts 2010, Ex. 4.11), trapezoidal 100 nodes: its path rows ``|y|^2 >= p(t)``
    are active on arcs.  A step the QP holds on such a row leaves it ``O(|d|^2)`` slack: the
    violation does not see it, so no second-order correction was tried, and the correction,
    when tried, ignored the trust box; the rows, off their bound by more than 1e-9, left the
    convexification, whose shift then damped every step.  The SQP ended 'optimal_inaccurate'
    after 300 iterations, 1.1e-5 above IPOPT's optimum of the same NLP; now 'optimal' within
    1e-6 of it (measured 4.5e-7, 88 iterations; the NLP has several local minima)."""
    p = oc.problem("alp-rider")
    ip = oc.solve(p, "trapezoidal", nodes=100)
    sq = oc.solve(p, "trapezoidal", nodes=100, solver="sqp")
    assert ip.status == oc.Status.OPTIMAL
    assert sq.status == oc.Status.OPTIMAL, sq.message
    assert sq.objective == pytest.approx(ip.objective, rel=1e-6)


def test_a_curved_row_held_active_stays_in_the_convexification_just_off_its_bound():
    """HS071's product row ``z1 z2 z3 z4 >= 25`` near the optimum, 1e-6 (relative) off its bound
    on the feasible side, with a multiplier: the augmented-Lagrangian rows hold it.  Within 1e-9
    of the bound only, as before, they did not: a curved row the QP held active ends
    ``O(|d|^2)`` off it after any step.  1 % off, the row is not active."""
    from octrans.solvers.sqp.hessian import ExactHessian
    from octrans.solvers.sqp.iterate import Evaluator

    ev = Evaluator(hs071())
    model = ExactHessian(ev)
    for z, held in ((HS071_X * (1 + 1e-6) ** 0.25, True), (HS071_X * 1.01 ** 0.25, False)):
        f, g = ev.values(z)
        it = ev.iterate(z, f, g, np.array([-0.55, -0.16]), np.zeros(4))
        assert g[0] / 25 - 1 > 9e-7
        _, mod = model.convexified(model.exact(it)[0], it)
        assert (0 in mod.active_rows) is held


def _rows(lbg, ubg, m_eq=0):
    """An evaluator's row data for :func:`needs_correction`: the first ``m_eq`` rows equalities."""
    lbg, ubg = np.asarray(lbg, float), np.asarray(ubg, float)
    return types.SimpleNamespace(m=lbg.size, lbg=lbg, ubg=ubg, eq=lbg == ubg)


def test_a_rejected_step_is_corrected_where_it_left_the_qps_active_rows():
    """The second-order correction's trigger: the violation rose, or an inequality row the QP
    held active (its multiplier's sign naming the bound) moved farther off that bound, even to
    the feasible side; rows without a multiplier, equalities, a sign naming an infinite bound
    and elastic steps are the violation's to judge."""
    from octrans.solvers.sqp.globalisation import needs_correction

    ev = _rows([0.0, 0.0, -np.inf], [0.0, np.inf, 1.0])  # an equality, a lower and an upper bound
    g = np.array([0.0, 0.0, 1.0])
    held = types.SimpleNamespace(y=np.array([0.3, -2.0, 0.0, 0.0]), elastic=False)  # the lower bound held
    # the curved row ends slack, the violation unchanged (0): corrected
    assert needs_correction(ev, held, g, 0.0, np.array([0.0, 1e-6, 1.0]), 0.0)
    # rows where they were: not
    assert not needs_correction(ev, held, g, 0.0, g.copy(), 0.0)
    # the upper row moved, but the QP did not hold it: not
    assert not needs_correction(ev, held, g, 0.0, np.array([0.0, 0.0, 0.5]), 0.0)
    # the violation rose (the equality): corrected, as before
    assert needs_correction(ev, held, g, 0.0, np.array([1e-6, 0.0, 1.0]), 1e-6)
    # the upper row held (positive multiplier) and left: corrected
    upper = types.SimpleNamespace(y=np.array([0.0, 0.0, 4.0, 0.0]), elastic=False)
    assert needs_correction(ev, upper, g, 0.0, np.array([0.0, 0.0, 0.9]), 0.0)
    assert not needs_correction(ev, held, g, 0.0, g, math.inf)
    # a wrong-signed multiplier naming the lower row's infinite upper bound does not hide it
    mixed = types.SimpleNamespace(y=np.array([0.0, -2.0, -1e-3, 0.0]), elastic=False)
    assert needs_correction(ev, mixed, g, 0.0, np.array([0.0, 1e-3, 1.0]), 0.0)
    assert not needs_correction(ev, mixed, g, 0.0, np.array([0.0, 0.0, 0.5]), 0.0)
    # a row back towards its bound while another leaves: corrected (no sum to hide it)
    two = _rows([0.0, 0.0], [np.inf, np.inf])
    both = types.SimpleNamespace(y=np.array([-1.0, -1.0]), elastic=False)
    assert needs_correction(two, both, np.array([1e-3, 0.0]), 0.0, np.array([0.0, 1e-4]), 0.0)
    # an elastic step's rows carry the elastic weight: the violation alone decides
    assert not needs_correction(ev, types.SimpleNamespace(y=held.y, elastic=True), g, 0.0,
                                np.array([0.0, 1e-6, 1.0]), 0.0)


def test_a_guess_where_a_constraint_is_flat_is_left_along_negative_curvature():
    """Dido's problem: the most area ``int y dt`` under a curve ``y' = u`` from (0, 0) to (1, 0)
    of length ``int sqrt(1 + u^2) dt = 1.2``.  The optimum is a circular arc: half-angle ``a``
    with ``a / sin a = 1.2``, radius ``R = 1/(2 sin a)``, area ``R^2 (a - sin a cos a)``.  From the
    default guess ``u = 0`` the length's gradient vanishes: no linearisation reaches 1.2, the
    restoration stopped at that stationary point of the violation (a maximum of it) and the SQP
    ended 'infeasible' at iteration 0 on every scheme."""
    from scipy.optimize import brentq

    a = brentq(lambda t: t / math.sin(t) - 1.2, 1e-6, math.pi / 2 - 1e-9)
    area = (a - math.sin(a) * math.cos(a)) / (4 * math.sin(a) ** 2)
    p = oc.Problem("dido")
    y, u = p.state("y", initial=0.0, final=0.0), p.control("u")
    p.final_time(1.0)
    p.dynamics({y: u})
    p.boundary(p.integral(ca.sqrt(1 + u**2)), equals=1.2)
    p.maximize(p.integral(y))
    sol = oc.solve(p, "lgr", segments=10, degree=5, solver="sqp")
    assert sol.status == oc.Status.OPTIMAL and sol.stats["restoration_curvature_steps"] >= 1
    assert sol.objective == pytest.approx(area, rel=1e-7)


@pytest.mark.parametrize("scheme", ["trapezoidal", "hermite-simpson"])
def test_a_line_search_failed_in_the_smallest_box_at_an_infeasible_point_restores(scheme):
    """The batch reactor (max x2(1), x1' = -(u + u^2/2) x1, x2' = u x1, 0 <= u <= 5) from the
    default guess: the box shrank from 0.1 to its floor over elastic steps that the box itself
    made inconsistent (the violation 0.146 throughout), and the SQP ended 'line_search_failed'
    with the trapezoidal rule and Hermite-Simpson.  A restoration phase there instead: the
    SQP reaches IPOPT's optimum of the same NLP (IPOPT at tol 1e-12; measured within 1e-10), and
    the suite's reference to the schemes' accuracy on 50 nodes (measured 4.2e-5 and 1.2e-5).
    That was the default guess before session 30, the states constant at their initial values;
    from today's, the states integrated under the guessed control (:mod:`octrans.guess`), the
    SQP needs no restoration and reaches the same optimum."""
    from octrans_textbook.suite import relative_error

    ipopt = oc.solve(oc.problem("batch-reactor"), scheme, solver_options={"tol": 1e-12})
    sol = oc.solve(_batch_reactor(guess_x1=1.0, guess_x2=0.0), scheme, solver="sqp")
    assert sol.status == oc.Status.OPTIMAL, sol.message
    assert sol.stats["restoration_phases"] >= 1
    assert sol.objective == pytest.approx(ipopt.objective, rel=1e-8)
    assert relative_error("batch-reactor", sol.objective) < 1e-4
    default = oc.solve(oc.problem("batch-reactor"), scheme, solver="sqp")
    assert default.status == oc.Status.OPTIMAL, default.message
    assert default.objective == pytest.approx(ipopt.objective, rel=1e-8)


def _batch_reactor(guess_x1: float, guess_x2: float) -> oc.Problem:
    """The suite's batch reactor (``octrans_textbook.applications.batch_reactor``) with its
    states' guesses given."""
    p = oc.Problem("batch-reactor")
    x1 = p.state("x1", initial=1.0, guess=guess_x1)
    x2 = p.state("x2", initial=0.0, guess=guess_x2)
    u = p.control("u", bounds=(0.0, 5.0))
    p.final_time(1.0)
    p.dynamics({x1: -(u + u**2 / 2.0) * x1, x2: u * x1})
    p.maximize(p.final(x2))
    return p


def test_a_full_step_of_a_shifted_qp_is_extended_while_the_objective_keeps_falling():
    """COPS' hanging chain with LG (40 x 5): after the restoration the reduced Hessian is
    indefinite, the convexification's shift (4e-3) held every step near 0.1 and the SQP crept
    for 280 iterations, each step accepted in full, to ``max_iterations`` 7.5e-8 above the
    optimum.  Extended by doubling while the objective keeps falling at the Armijo rate it
    converges (measured: 83 iterations) to the catenary's closed-form energy, which LG's
    spectral accuracy reproduces on this mesh (measured 5e-13)."""
    from octrans_textbook.suite import relative_error

    sol = oc.solve(oc.problem("hanging-chain"), "lg", segments=40, degree=5, solver="sqp")
    assert sol.status == oc.Status.OPTIMAL, sol.message
    assert sol.stats["step_expansions"] > 0
    assert relative_error("hanging-chain", sol.objective) < 1e-9


@pytest.mark.parametrize("scheme", ["trapezoidal", "lgl"])
def test_constraint_rows_with_large_gradients_are_scaled_as_ipopt_scales_them(scheme, monkeypatch):
    """Orbit raising in SI units: the radial velocity's defect rows have gradients of 1.4e4 at
    the guess beside others of 3e-5.  Unscaled, OSQP's QPs ended solved_inaccurate with
    multipliers up to 1e15, and the SQP ended optimal_inaccurate after 83 iterations
    (trapezoidal) and 'infeasible' after 31 s (LGL), where IPOPT solves both in 10.  With
    those rows scaled to a gradient of 100 (IPOPT's gradient-based scaling,
    max_constraint_gradient), both reach IPOPT's optimum in 14 and 17 iterations.

    Measured from the constant guess of ``theta`` and ``m`` (the default before session 30, kept
    here with the propagation of :mod:`octrans.guess` switched off): from the propagated guess
    the SQP converges on LGL too (17 iterations) but to another local optimum of the NLP, 5.3e-5
    below, with ``alpha`` on its bound ``pi`` at one segment boundary (IPOPT started there stays;
    ``verify()`` fails it: docs/solvers.md, session 30)."""
    from octrans_textbook.applications import orbit_raising_si

    monkeypatch.setattr(sys.modules["octrans.problem"], "propagate", lambda f, states, specs, *args: specs)
    p = orbit_raising_si()
    ip = oc.solve(p, scheme, solver="ipopt")
    sq = oc.solve(p, scheme, solver="sqp")
    assert ip.status == sq.status == oc.Status.OPTIMAL, sq.message
    assert sq.objective == pytest.approx(ip.objective, rel=1e-9)
    assert sq.stats["iterations"] <= 30
    # the multipliers come back unscaled: the costates agree with IPOPT's
    np.testing.assert_allclose(sq.costates["vr"], ip.costates["vr"], rtol=1e-3, atol=1e-6 * np.abs(ip.costates["vr"]).max())
