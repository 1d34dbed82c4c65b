"""octrans against a hand-written CasADi script of the same NLP (issue: speed at scale).

The script below is what a CasADi user would write for the tether: compressed Hermite–Simpson
on a uniform mesh, the interval function mapped over the mesh, IPOPT through ``nlpsol`` with
CasADi's own exact Hessian and Jacobian.  It uses the same dynamics, bounds, variable scaling
and initial guess as octrans, so both solve the same NLP from the same point.

``python benchmarks/handwritten_casadi.py [NODES ...]`` (default 400) prints, per case and
mesh, the wall time to build and solve with each, IPOPT's iterations, the objectives and
the ratio.
"""
import sys
import time

import casadi as ca
import numpy as np

import octrans as oc
from octrans.transcriptions import HermiteSimpson


def handwritten(ocp, nodes: int, z0: np.ndarray):
    """Build and solve the Hermite–Simpson NLP with plain CasADi; ``(objective, iterations)``."""
    nx, nu = ocp.nx, ocp.nu
    scale = np.concatenate([ocp.x_scale, ocp.u_scale])
    t = np.linspace(ocp.t0.guess, ocp.tf.guess, nodes)
    xl, xr, ul, ur = ca.SX.sym("xl", nx), ca.SX.sym("xr", nx), ca.SX.sym("ul", nu), ca.SX.sym("ur", nu)
    tl, h, p = ca.SX.sym("tl"), ca.SX.sym("h"), ca.DM.zeros(ocp.np, 1)
    fl, fr = ocp.f(xl, ul, p, tl), ocp.f(xr, ur, p, tl + h)
    xm = (xl + xr) / 2 + h / 8 * (fl - fr)
    fm = ocp.f(xm, (ul + ur) / 2, p, tl + h / 2)
    interval = ca.Function("hs", [xl, ul, xr, ur, tl, h], [(xr - xl - h / 6 * (fl + 4 * fm + fr)) / ocp.x_scale])

    Z = ca.MX.sym("Z", nx + nu, nodes)
    W = Z * ca.repmat(ca.DM(scale), 1, nodes)
    X, U = W[:nx, :], W[nx:, :]
    defects = interval.map(nodes - 1)(X[:, :-1], U[:, :-1], X[:, 1:], U[:, 1:], ca.DM(t[:-1]).T, ca.DM(np.diff(t)).T)
    rows, lbg = [ca.vec(defects)], [np.zeros(nx * (nodes - 1))]
    for col, (lo, hi) in ((0, ocp.x0_bounds), (-1, ocp.xf_bounds)):
        fixed = np.flatnonzero(lo == hi)
        rows.append((X[fixed.tolist(), col] - lo[fixed]) / ocp.x_scale[fixed])
        lbg.append(np.zeros(fixed.size))
    g = ca.vertcat(*rows)
    f = ocp.J(X[:, 0], X[:, -1], t[0], t[-1], p, ca.DM.zeros(ocp.nq, 1))
    lo = np.repeat(np.concatenate([ocp.x_bounds[0], ocp.u_bounds[0]])[:, None], nodes, axis=1)
    hi = np.repeat(np.concatenate([ocp.x_bounds[1], ocp.u_bounds[1]])[:, None], nodes, axis=1)
    for col, (elo, ehi) in ((0, ocp.x0_bounds), (-1, ocp.xf_bounds)):
        ranged = elo < ehi
        lo[:nx, col] = np.where(ranged, np.maximum(lo[:nx, col], elo), lo[:nx, col])
        hi[:nx, col] = np.where(ranged, np.minimum(hi[:nx, col], ehi), hi[:nx, col])
    lbz = (lo / scale[:, None]).ravel(order="F")
    ubz = (hi / scale[:, None]).ravel(order="F")
    solver = ca.nlpsol("handwritten", "ipopt", {"x": ca.vec(Z), "f": f, "g": g},
                       {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False})
    out = solver(x0=z0, lbx=lbz, ubx=ubz, lbg=np.concatenate(lbg), ubg=np.concatenate(lbg))
    return float(out["f"]), int(solver.stats()["iter_count"])


def main(nodes_list):
    for nodes in nodes_list:
        for librations in (False, True):
            problem = oc.problem("tether", maneuver="boost", librations=librations)
            ocp = problem.compile()
            z0 = HermiteSimpson(nodes=nodes).transcribe(ocp).z0[:(ocp.nx + ocp.nu) * nodes]
            t0 = time.perf_counter()
            f_hand, its_hand = handwritten(ocp, nodes, z0)
            t_hand = time.perf_counter() - t0
            t0 = time.perf_counter()
            sol = oc.solve(problem, "hermite-simpson", nodes=nodes)
            t_oc = time.perf_counter() - t0
            print(f"{problem.name:24s} {nodes:5d} nodes: hand-written {t_hand:7.2f} s ({its_hand} its, f {f_hand:.10f}), "
                  f"octrans {t_oc:7.2f} s ({sol.stats['iterations']} its, f {sol.objective:.10f}, kernels "
                  f"{sol.stats['kernels_compiled']} compiled + {sol.stats['kernels_from_cache']} cached), "
                  f"octrans / hand-written {t_oc / t_hand:.2f}", flush=True)


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [400])
