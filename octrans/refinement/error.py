"""The error estimate of a solution, per mesh interval (local schemes) or segment (pseudospectral).

On each interval ``[a, b]`` the scheme's own interpolants ``x(t)``, ``u(t)`` are sampled at
its start and ``m`` Legendre–Gauss points ``s_j``, and the dynamics integrated from the start,

    ``x_hat(s_j) = x(a) + int_a^{s_j} f(x(s), u(s), p, s) ds``

(the interpolant of ``f`` through those ``m + 1`` points), there and at ``b``.  The estimate is the
largest ``|x_hat - x|`` relative to ``1 + max_t |x_i(t)|``:

- for the local schemes this is the integrated residual ``int (x' - f)`` of the interpolant,
  the quantity Betts' refinement equidistributes (Betts, *Practical Methods for Optimal
  Control*, 2nd ed., Sec. 4.7.1, eq. (4.163), PSOPT ``mesh.cxx``), here signed and from the
  interval start rather than of ``|x' - f|``;
- for the pseudospectral schemes it is the difference between the state polynomial and an
  integration of the dynamics on a larger point set (Patterson, Hager & Rao, *Optim. Control
  Appl. Meth.* 36 (2015) 398-421, Sec. 3; Dymos ``ph_adaptive/error_estimation.py``).

The relative scale ``1 + max |x_i|`` is the one both references use.  Four additions, each
measured to matter: the controls are those that make ``H_u = 0`` along the interpolated
costates where ``H`` is convex in ``u`` (:func:`stationary_controls`); the estimate is at
least the path constraints' violation by the interpolants (:func:`path_violation`), and on an
interval whose ends hold a constraint at its bound, their departure from it between the ends
(:func:`arc_residual`), and at least the interpolated states' excursion beyond their bounds
(:func:`state_bound_violation`); and each
integral ``q = int L dt`` of the objective counts as a state ``q' = L`` (Betts Sec. 4.7 treats
the Lagrange term so), its error on an interval being the difference between the scheme's own
quadrature there and ``L`` integrated along the interpolants (:func:`quadrature_error`).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..nodes import integration_matrix, interpolation_matrix, legendre_gauss
from ..transcriptions.local import hermite_cubic
from ..verify import ZERO_INTEGRAL, integrand_variation

#: Gauss points beyond the interval's polynomial degree: enough that the integration error is
#: far below the estimated one (measured: 4 and 8 extra give the same estimate to 3 digits on
#: the linear-quadratic and brachistochrone problems).
EXTRA_POINTS = 4
#: ``H`` counts as strictly convex in ``u`` where ``lambda_min(H_uu)`` exceeds this fraction
#: of ``max(|H_uu|, |H_u|)``: a linear Hamiltonian gives exactly 0
CONVEXITY = 1e-8
#: a stationary control may exceed the interpolated one's path-constraint violation by this much
PATH_SLACK = 1e-9
#: departures from a held path constraint's interpolant below this (relative to ``1 + |bound|``)
#: are the solver's own offset, not counted; a pseudospectral segment is on a constrained arc
#: where both its ends are this close to the bound (IPOPT leaves active rows within about 1e-8)
ARC_ACTIVE = 1e-7
#: a path constraint counts as held at a bound at a local scheme's constraint point within this
#: (relative to ``1 + |bound|``): loose, because an interior-point solver holds an active row off
#: its bound by ``mu / multiplier``, which grows where the multiplier falls towards a junction
#: (Rayleigh's problem, HS 804 nodes: 4e-8 at t = 0.6 to 7.6e-7 at 1.2; 1e-7 cut the arc at
#: 0.73, and 1e-6 near the second junction, so that which intervals counted changed from mesh
#: to mesh and the refinement cycled); as :data:`octrans.refinement.switches.ACTIVE`.
#: (A pseudospectral segment's is :data:`ARC_ACTIVE`: the estimate does not sample its points.)
ARC_HELD = 1e-4
#: an interval with this many nodes or more is a pseudospectral segment: polynomial costates
POLY_NODES = 4


@dataclass(frozen=True)
class ErrorEstimate:
    """Relative error estimate per mesh interval or segment.

    ``edges`` (``K + 1``,) the interval boundaries (user time), ``values`` (``K``,) the estimate
    on each, ``per_state`` (``nx`` x ``K``) the same for each state.
    """

    edges: np.ndarray
    values: np.ndarray
    per_state: np.ndarray
    state_names: tuple[str, ...]

    @property
    def max(self) -> float:
        return float(np.max(self.values)) if self.values.size else 0.0

    @property
    def mean(self) -> float:
        return float(np.mean(self.values)) if self.values.size else 0.0

    @property
    def worst_interval(self) -> tuple[float, float]:
        k = int(np.argmax(self.values))
        return float(self.edges[k]), float(self.edges[k + 1])

    def __len__(self) -> int:
        return int(self.values.size)

    def __repr__(self) -> str:
        a, b = self.worst_interval
        return (f"ErrorEstimate(max={self.max:.3e} on [{a:.6g}, {b:.6g}], mean={self.mean:.3e}, "
                f"intervals={len(self)})")


def estimate_error(solution, ocp=None) -> ErrorEstimate:
    """The :class:`ErrorEstimate` of ``solution`` (see the module docstring)."""
    ocp = ocp if ocp is not None else solution._ocp
    scheme = solution._scheme()
    edges, degrees = scheme.error_intervals(solution.dense)
    edges = np.asarray(edges, dtype=float)
    m = int(np.max(degrees)) + EXTRA_POINTS
    g, gw = legendre_gauss(m)
    s = np.concatenate([[-1.0], g])                 # the interval start and m Gauss points
    A = integration_matrix(s, np.concatenate([g, [1.0]]))
    a, b = edges[:-1], edges[1:]
    half = 0.5 * (b - a)
    K, n = a.size, s.size
    t_in = (a[:, None] + half[:, None] * (s[None, :] + 1.0)).ravel()         # (K n,)
    X, U_interp = scheme.dense_output(solution.dense, t_in)
    U = stationary_controls(solution, ocp, edges, t_in, X, U_interp)
    Xb, _ = scheme.dense_output(solution.dense, b)
    nx = X.shape[0]
    P = np.array([solution.parameters[name] for name in ocp.parameter_names], dtype=float)
    F = np.asarray(ocp.f.map(K * n)(X, U, np.repeat(P[:, None], K * n, axis=1), t_in[None, :])).reshape(nx, K, n)
    X = X.reshape(nx, K, n)
    x_hat = X[:, :, :1] + half[None, :, None] * np.einsum("ikj,lj->ikl", F, A)   # at g and b
    x_int = np.concatenate([X[:, :, 1:], Xb[:, :, None]], axis=2)
    scale = 1.0 + np.max(np.abs(X.reshape(nx, -1)), axis=1, initial=0.0)
    per_state = np.max(np.abs(x_hat - x_int), axis=2) / scale[:, None]
    values = np.max(per_state, axis=0) if nx else np.zeros(K)
    values = np.maximum(values, path_violation(ocp, X.reshape(nx, -1), U, P, t_in).reshape(K, n).max(axis=1))
    values = np.maximum(values, state_bound_violation(ocp, X.reshape(nx, -1), scale).reshape(K, n).max(axis=1))
    values = np.maximum(values, _arc_residual_of(scheme, solution.dense, ocp, X, U_interp, P, t_in, a, b))
    names = tuple(ocp.state_names)
    if ocp.nq and "q_intervals" in solution.dense:
        q_err = quadrature_error(ocp, solution.dense["q_intervals"], X.reshape(nx, -1), U_interp, P, t_in, half, gw)
        per_state = np.vstack([per_state, q_err])
        values = np.maximum(values, np.max(q_err, axis=0))
        names += tuple(f"integral {i}" for i in range(ocp.nq))
    return ErrorEstimate(edges=edges, values=values, per_state=per_state, state_names=names)


def _arc_residual_of(scheme, dense, ocp, X, U, P, t, a, b) -> np.ndarray:
    """:func:`arc_residual` of a solution: at the interval's constraint points
    (``scheme.path_point_fractions``, held within :data:`ARC_HELD`) for the local schemes; from
    the segment's ends, held within :data:`ARC_ACTIVE`, for the pseudospectral ones, whose
    points inside a segment the estimate does not sample."""
    nc = ocp.c.size1_out(0)
    nx, K, n = X.shape
    if not nc or not K:
        return np.zeros(K)
    local = hasattr(scheme, "path_point_fractions")          # the local schemes' class attribute
    fractions = scheme.path_point_fractions if local else (0.0, 1.0)
    held_within = ARC_HELD if local else ARC_ACTIVE
    C = path_values(ocp, X.reshape(nx, -1), U, P, t).reshape(nc, K, n)
    at = (a[:, None] + (b - a)[:, None] * np.asarray(fractions)[None, :]).ravel()          # (K p,)
    Xp, Up = scheme.dense_output(dense, at)
    C_at = path_values(ocp, Xp, Up, P, at).reshape(nc, K, len(fractions))
    where = (t.reshape(K, n) - a[:, None]) / np.maximum(b - a, 1e-300)[:, None]
    return arc_residual(ocp, C, where, C_at, fractions, held_within)


def arc_residual(ocp, C, where, C_at, fractions, held_within: float) -> np.ndarray:
    """``(K,)``: on each interval on a constrained arc, the interpolated path constraint's largest
    departure from its interpolant through the interval's own constraint points, relative to
    ``1 + |bound|``.  On a constrained arc the constraint is an algebraic equation of the dynamics
    (it fixes the control), and its residual counts as the dynamics' does.

    ``C`` (``nc, K, n``): the constraint along the interpolants at the fractions ``where``
    (``K, n``) of each interval; ``C_at`` (``nc, K, len(fractions)``): at the ``fractions`` of the
    interval where the NLP imposes it.  An interval is on the arc where every one of those is
    within ``held_within`` (relative) of the bound; measuring from their interpolant rather than
    from the bound leaves out the solver's own offset there.  Departures below
    :data:`ARC_ACTIVE` do not count (separated Hermite-Simpson's quadratic controls amplify the
    offset to 4e-8 on the free-flying robot's held thrust sums, enough to keep h refinement from
    removing nodes there).

    Measured on Rayleigh's problem with the mixed constraint ``u + x1/6 <= 0`` (Maurer &
    Augustin): compressed Hermite-Simpson interpolates the node controls linearly, so on the arc
    ``u + x1/6`` is off zero by O(h^2) between the nodes while the interpolant stays feasible; the
    refinement ended ``optimal`` with an estimate of 1e-6 and the objective 2.7e-5 off."""
    nc, K = C.shape[:2]
    if not nc or not K:
        return np.zeros(K)
    f = np.asarray(fractions, dtype=float)
    basis = np.ones(where.shape + (f.size,))                       # Lagrange basis on the fractions
    for i in range(f.size):
        for j in range(f.size):
            if j != i:
                basis[..., i] *= (where - f[j]) / (f[i] - f[j])
    departure = np.max(np.abs(C - np.einsum("ckp,knp->ckn", C_at, basis)), axis=2)        # (nc, K)
    out = np.zeros(K)
    for lo_hi, at in zip(ocp.c_bounds, at_bounds(ocp, C_at, held_within)):
        bound = np.asarray(lo_hi, dtype=float)[:, None]
        relative = departure / (1.0 + np.abs(np.where(np.isfinite(bound), bound, 0.0)))
        held = np.all(at, axis=2)
        out = np.maximum(out, np.max(np.where(held & (relative > ARC_ACTIVE), relative, 0.0), axis=0))
    return out


def at_bounds(ocp, C, within: float) -> np.ndarray:
    """``(2, nc, ...)``: each path constraint of ``C`` (``nc, ...``) within ``within`` (relative to
    ``1 + |bound|``) of its lower, then its upper bound (never of an infinite one)."""
    extra = (slice(None),) + (None,) * (C.ndim - 1)
    out = []
    for lo_hi in ocp.c_bounds:
        bound = np.asarray(lo_hi, dtype=float)[extra]
        b = np.where(np.isfinite(bound), bound, 0.0)
        out.append(np.isfinite(bound) & (np.abs(C - b) <= within * (1.0 + np.abs(b))))
    return np.stack(out)


def quadrature_error(ocp, q_intervals, X, U, P, t, half, weights) -> np.ndarray:
    """``(nq, K)``: per interval, the scheme's quadrature error of each integral, scaled so that
    the largest value bounds the whole integral's relative error.

    ``e_k = int_k L dt - Q_k``, with ``L`` integrated along the scheme's own interpolants (the
    controls' error is the states' part of the estimate) by the Gauss rule of the estimate's
    points (the interval start excluded) and ``Q_k`` the scheme's quadrature
    there (``dense``'s ``q_intervals``), times the number of intervals ``K`` and relative to
    ``int |L| dt``: the largest value bounds the relative error of the whole integral,
    ``|sum_k e_k| / int |L| <= max_k``, each interval allowed an equal share.  (Per interval and
    relative to ``1 + |q|``, as for a state, the estimate stayed at 2e-7 on the trapezoidal
    parameter fit while its objective, 1/80, was 3e-4 off; a share by length instead of an
    equal one halved the intervals at the shared-capacity kink for ever, where the error of an
    interval falls only as h^2.)
    """
    nq, K = ocp.nq, half.size
    n = t.size // K
    Pn = np.repeat(P[:, None], t.size, axis=1)
    L = np.asarray(ocp.L.map(t.size)(X, U, Pn, t[None, :])).reshape(nq, K, n)
    exact = half[None, :] * (L[:, :, 1:] @ weights)
    # int |L| dt, or for an integral that vanishes (a fit that matches its data) what a state error
    # of its scale would cost (verify.ZERO_INTEGRAL; Bock's unstable fit, whose Hermite-Simpson
    # refinement to 1e-6 went from 50 nodes, p right to 2e-7, to 14,302 and stopped), that at
    # each interval's start times its length (a floor needs no more; at every point it had cost
    # 8 ms an estimate on Rayleigh's problem, LGR 40 x 5, 40 % of the estimate)
    starts = np.arange(K) * n
    variation = integrand_variation(ocp.L.map(K), L[:, :, 0], X[:, starts], U[:, starts], Pn[:, starts], t[starts], ocp)
    magnitude = np.maximum(np.sum(half[None, :] * (np.abs(L[:, :, 1:]) @ weights), axis=1),
                           ZERO_INTEGRAL * (variation @ (2.0 * half)))
    Q = np.asarray(q_intervals, dtype=float).reshape(nq, K)
    intervals = max(int(np.count_nonzero(half > 0)), 1)   # a zero-length interval (a jump) has no error
    return intervals * np.abs(exact - Q) / np.maximum(magnitude, 1e-300)[:, None]


def path_violation(ocp, X, U, P, t) -> np.ndarray:
    """The worst path-constraint violation at each time, relative to ``1 + |bound|``: the
    interpolants' departure from a constraint between the points where it is imposed (the
    compressed Hermite–Simpson midpoint control of a unit-vector control is inside the
    circle by O(h^2); measured on orbit raising, objective error 1.3e-4 at 50 nodes while the
    dynamics residual is 1.5e-7)."""
    if not ocp.c.size1_out(0):
        return np.zeros(t.size)
    C = path_values(ocp, X, U, P, t)
    lo, hi = (np.asarray(b, dtype=float)[:, None] for b in ocp.c_bounds)
    with np.errstate(invalid="ignore"):
        over = np.maximum(np.where(np.isfinite(lo), (lo - C) / (1 + np.abs(lo)), 0.0),
                          np.where(np.isfinite(hi), (C - hi) / (1 + np.abs(hi)), 0.0))
    return np.max(np.maximum(over, 0.0), axis=0)



def state_bound_violation(ocp, X, scale) -> np.ndarray:
    """The interpolated states' worst excursion beyond their bounds at each time, relative to
    ``scale`` (``1 + max |x_i|``, the states' error scale): the bounds hold at the nodes only.
    Measured on the minimum-time double integrator with ``v <= 0.5`` as a state bound: compressed
    HS's control alternates on the boundary arc, its cubic ``v`` leaves the bound between the
    nodes, and the refinement ended `optimal` on its first mesh, 1.4e-5 below the optimum with an
    estimate of 2.5e-12 (``verify()`` failed it)."""
    lo, hi = (np.asarray(b, dtype=float)[:, None] for b in ocp.x_bounds)
    with np.errstate(invalid="ignore"):
        over = np.maximum(np.where(np.isfinite(lo), lo - X, 0.0), np.where(np.isfinite(hi), X - hi, 0.0))
    return np.max(np.maximum(over, 0.0) / scale[:, None], axis=0, initial=0.0)


def path_values(ocp, X, U, P, t) -> np.ndarray:
    """``(nc, len(t))``: the path constraints at the states, controls and times given."""
    return np.asarray(ocp.c.map(t.size)(X, U, np.repeat(P[:, None], t.size, axis=1), t[None, :]))

def hamiltonian_derivatives(ocp) -> ca.Function:
    """``(H_x, H_u, H_uu)`` of ``H = phi' L + lambda' f`` at ``(x, u, p, t, lambda, phi)``."""
    x, u, p, t = (ca.SX.sym(n, k) for n, k in (("x", ocp.nx), ("u", ocp.nu), ("p", ocp.np), ("t", 1)))
    lam, phi = ca.SX.sym("lam", ocp.nx), ca.SX.sym("phi", ocp.nq)
    H = ca.dot(lam, ocp.f(x, u, p, t)) + (ca.dot(phi, ocp.L(x, u, p, t)) if ocp.nq else 0)
    Hu = ca.gradient(H, u)
    return ca.Function("H_derivatives", [x, u, p, t, lam, phi], [ca.gradient(H, x), Hu, ca.jacobian(Hu, u)])


def _costate_interpolant(solution, ocp, P, dH) -> tuple[np.ndarray, np.ndarray]:
    """The cubic Hermite data (values, slopes) of the costates at the node times: the slopes
    ``-H_x``, except at a node on a state constraint (:func:`on_state_constraint`), where
    ``lambda' = -H_x - mu' c_x`` has a multiplier term the solution does not carry: there the
    costates' central difference (Alp rider, trapezoidal 1765 nodes, on the arc: the estimate's
    median 4.3e-3 with ``-H_x``, 8.6e-7 with the difference, 1.7e-7 with the interpolated
    control)."""
    T = solution.t
    lam = np.vstack([solution.costates[n] for n in ocp.state_names])
    X = np.vstack([solution.states[n] for n in ocp.state_names])
    U = np.vstack([solution.controls[n] for n in ocp.control_names])
    phi = np.asarray(solution.dense.get("phi_q", np.zeros(ocp.nq)), dtype=float)
    n = T.size
    slopes = -np.asarray(dH.map(n)(X, U, np.repeat(P[:, None], n, axis=1), T[None, :], lam,
                                   np.repeat(phi[:, None], n, axis=1))[0])
    held = on_state_constraint(ocp, X, U, P, T)
    first = np.unique(T, return_index=True)[1]                       # a repeated time (a jump) once
    if np.any(held) and first.size > 2:
        difference = np.gradient(lam[:, first], T[first], axis=1)
        use = first[held[first]]
        slopes[:, use] = difference[:, held[first]]
    return lam, slopes


def on_state_constraint(ocp, X, U, P, t) -> np.ndarray:
    """``(len(t),)``: a path constraint that depends on the states is held at its bound there
    (within :data:`ARC_HELD`, relative to ``1 + |bound|``).  There the optimality conditions carry
    its multiplier (``lambda' = -H_x - mu' c_x``), which the solution does not."""
    rows = np.flatnonzero(_depends_on(ocp, 0))                                 # rows with a c_x entry
    if not rows.size:
        return np.zeros(t.size, dtype=bool)
    return at_bounds(ocp, path_values(ocp, X, U, P, t), ARC_HELD)[:, rows].any(axis=(0, 1))


def _costates_at(T, lam, slopes, edges, t) -> np.ndarray:
    """Costates at times ``t``: on an interval holding at least :data:`POLY_NODES` nodes (a
    pseudospectral segment) the polynomial through them, else the cubic Hermite interpolant
    with the slopes ``-H_x`` (a local scheme's interval)."""
    out = hermite_cubic({"t": T, "x": lam, "xdot": slopes}, t)
    k_of = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, edges.size - 2)
    for k in np.unique(k_of):
        inside = np.flatnonzero((T >= edges[k]) & (T <= edges[k + 1]))
        nodes = inside[np.unique(T[inside], return_index=True)[1]]    # a repeated time (a jump) once
        if nodes.size < POLY_NODES:
            continue
        idx = np.flatnonzero(k_of == k)
        out[:, idx] = lam[:, nodes] @ interpolation_matrix(T[nodes], t[idx]).T
    return out


def stationary_controls(solution, ocp, edges, t, X, U) -> np.ndarray:
    """The controls that make ``H_u = 0`` along the interpolated states and costates.

    Where ``H`` is strictly convex in the controls one Newton step ``u - H_uu^{-1} H_u`` from
    the interpolated control (exact when ``H`` is quadratic in ``u``), clipped to the control
    bounds; elsewhere (bang-bang and singular arcs, ``H`` linear in ``u``) the interpolated
    control.  With them the estimate sees the error of the control's representation, which
    the dynamics residual alone misses when the interpolants satisfy the dynamics exactly
    (the linear-quadratic problem ``x' = u`` under every scheme), and a discrete solution that
    drifts along a state constraint's arc (Bryson-Denham, HS 160 nodes: ``v`` near -5e-5 on the
    arc, where it is 0; the estimate 1.5e-5 with them, 2.3e-6 with the interpolated controls
    there, the true error 2.8e-5).  Where the costates' node values are off, they overstate: on
    the Alp rider's arc (HS, 9839 nodes) the stationary control is 5 % (smoothly) off the NLP's
    at the nodes, and the estimate's median is 7.4e-6 against 5e-13 with the interpolated
    control, while the objective is 1.2e-7 from Betts' value.
    """
    if not ocp.nu or not solution.costates or any(np.any(~np.isfinite(v)) for v in solution.costates.values()):
        return U
    P = np.array([solution.parameters[n] for n in ocp.parameter_names], dtype=float)
    dH = hamiltonian_derivatives(ocp)
    lam_nodes, slopes = _costate_interpolant(solution, ocp, P, dH)
    lam = _costates_at(solution.t, lam_nodes, slopes, edges, t)
    phi = np.asarray(solution.dense.get("phi_q", np.zeros(ocp.nq)), dtype=float)
    n = t.size
    _, Hu, Huu = dH.map(n)(X, U, np.repeat(P[:, None], n, axis=1), t[None, :], lam, np.repeat(phi[:, None], n, axis=1))
    nu = ocp.nu
    Hu = np.asarray(Hu)
    Huu = np.asarray(Huu).reshape(nu, n, nu).transpose(1, 0, 2)           # (n, nu, nu)
    out = U.copy()
    scale = np.maximum(np.abs(Huu).max(axis=(1, 2)), 1e-300)
    eig_min = np.linalg.eigvalsh(0.5 * (Huu + Huu.transpose(0, 2, 1)))[:, 0]
    convex = eig_min > CONVEXITY * np.maximum(scale, np.abs(Hu).max(axis=0))
    if np.any(convex):
        step = np.linalg.solve(Huu[convex], Hu[:, convex].T[:, :, None])[:, :, 0].T
        out[:, convex] = np.clip(U[:, convex] - step, ocp.u_bounds[0][:, None], ocp.u_bounds[1][:, None])
        # where the stationary point violates a path constraint the true control lies on that
        # constraint: keep the interpolated one (shared capacity: sum u <= 1, estimate 1.4 otherwise)
        infeasible = path_violation(ocp, X, out, P, t) > path_violation(ocp, X, U, P, t) + PATH_SLACK
        out[:, infeasible] = U[:, infeasible]
    on_arc, U_arc = arc_controls(solution, ocp, edges, t, X, U, P)
    out[:, on_arc] = U_arc[:, on_arc]
    return out


def state_constraint_derivatives(ocp) -> ca.Function:
    """``(c', dc'/du)`` of the path constraints along the dynamics, ``c' = c_x f + c_t``, at
    ``(x, u, p, t)``."""
    x, u, p, t = (ca.SX.sym(n, k) for n, k in (("x", ocp.nx), ("u", ocp.nu), ("p", ocp.np), ("t", 1)))
    c = ocp.c(x, u, p, t)
    rate = ca.jtimes(c, x, ocp.f(x, u, p, t)) + ca.jacobian(c, t)
    return ca.Function("state_constraint_rate", [x, u, p, t], [rate, ca.jacobian(rate, u)])


def arc_controls(solution, ocp, edges, t, X, U, P) -> tuple[np.ndarray, np.ndarray]:
    """``(on_arc, U_arc)``: the times ``t`` on a local scheme's interval whose nodes hold a
    first-order state constraint (``c(x, t)`` with ``c_x f_u != 0``) at its bound, and there the
    control that keeps it held, ``U`` moved by the least-norm step to ``c' = c_x f + c_t = 0``.

    On such an arc the control is fixed by the constraint, and the costates are not: the
    constraint's multipliers jump them at every node, so the node costates scatter and the
    stationary controls with them (Jacobson & Lele's time-varying bound, HS 470 nodes: ``lambda_2``
    up to 20 % off ``-0.01 u``, the estimate 8.8e-5 on the arc, the objective 8e-7 off).  A
    constraint of higher order (``c_x f_u = 0``: Bryson-Denham's ``x <= l``) fixes no control
    through ``c'``, and keeps the stationary ones, which see its discrete control's drift.  A
    pseudospectral segment keeps them too: with the arc's control the Alp rider's LGL refinement
    ended ``optimal_inaccurate`` (estimate 2.7e-4 after ten meshes) where it had ended
    ``optimal`` in seven, and LGR and LGL on the moving bound stayed ``optimal_inaccurate``."""
    on_arc = np.zeros(t.size, dtype=bool)
    rows = np.flatnonzero(_depends_on(ocp, 0) & ~_depends_on(ocp, 1))          # pure state constraints
    if not rows.size:
        return on_arc, U
    T = solution.t
    Xn = np.vstack([solution.states[n] for n in ocp.state_names])
    Un = np.vstack([solution.controls[n] for n in ocp.control_names])
    held = at_bounds(ocp, path_values(ocp, Xn, Un, P, T), ARC_HELD)[:, rows].any(axis=0)      # (rows, nodes)
    k_of = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, edges.size - 2)
    first, last = np.searchsorted(T, edges[:-1], side="left"), np.searchsorted(T, edges[1:], side="right")
    distinct = np.unique(T)                          # (a jump's two nodes share their time)
    times = np.searchsorted(distinct, edges[1:], side="right") - np.searchsorted(distinct, edges[:-1], side="left")
    loose = np.concatenate([np.zeros((rows.size, 1), dtype=int), np.cumsum(~held, axis=1)], axis=1)
    arc = (loose[:, last] == loose[:, first]) & ((times > 0) & (times < POLY_NODES))[None, :]  # local intervals held
    if not arc.any():
        return on_arc, U
    n = t.size
    rate, slope = state_constraint_derivatives(ocp).map(n)(X, U, np.repeat(P[:, None], n, axis=1), t[None, :])
    rate = np.asarray(rate)[rows]                                                     # (rows, n)
    slope = np.asarray(slope).reshape(-1, n, ocp.nu)[rows].transpose(1, 0, 2)        # (n, rows, nu)
    first_order = np.linalg.norm(slope, axis=2) > 1e-12 * (1.0 + np.abs(rate.T))      # (n, rows)
    active = arc[:, k_of].T & first_order                                             # (n, rows)
    U_arc = U.copy()
    for pattern in np.unique(active[active.any(axis=1)], axis=0):
        idx = np.flatnonzero((active == pattern).all(axis=1))
        A, r = slope[idx][:, pattern], rate[pattern][:, idx].T                        # (k, m, nu), (k, m)
        step = np.einsum("kmu,km->ku", A, np.linalg.solve(A @ A.transpose(0, 2, 1), r[:, :, None])[:, :, 0])
        U_arc[:, idx] = np.clip(U[:, idx] - step.T, ocp.u_bounds[0][:, None], ocp.u_bounds[1][:, None])
        on_arc[idx] = True
    return on_arc, U_arc


def _depends_on(ocp, argument: int) -> np.ndarray:
    """``(nc,)``: the path constraints whose Jacobian in ``ocp.c``'s ``argument`` (0: the
    states, 1: the controls) has an entry."""
    return np.diff(ocp.c.sparsity_jac(argument, 0).T.colind()) > 0
