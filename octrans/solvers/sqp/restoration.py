"""A feasibility restoration phase: Levenberg-Marquardt on the constraint violation."""
from __future__ import annotations

import sys
import time

import numpy as np
import scipy.sparse as sp

from ..qp import FaceKKT, OSQPBackend
from .iterate import Evaluator
from .settings import SQPSettings

#: restoration iterations per phase
MAX_STEPS = 200
#: the gain ratio above which a step is taken (Nielsen 1999)
GAIN_MIN = 1e-4
#: the damping's start (relative to |J_r'J_r|) and the limit at which the phase gives up
MU_START, MU_MAX = 1e-3, 1e12


def restore(ev: Evaluator, qp, z, g, s: SQPSettings, t_start: float):
    """Minimise ``1/2 |r(z)|^2``, ``r = g - clip(g, lbg, ubg)``, by steps ``min 1/2 d'(J_r'J_r + mu I)d
    + (J_r'r)'d`` within the variable bounds, ``mu`` adapted by the gain ratio (Nielsen 1999).
    ``(z, g, status)``: "feasible", "infeasible" (a stationary point of the violation that is not
    feasible) or "stalled".  ``qp`` is the SQP's :class:`~.qpsolve.QPSolver` (OSQP + polish)."""
    mu, nu_gain = MU_START, 2.0
    backend = kkt = None
    eye = sp.identity(ev.n, format="csc")
    for it in range(MAX_STEPS):
        r = g - np.clip(g, ev.lbg, ev.ubg)
        theta = 0.5 * float(r @ r)
        if float(np.max(np.abs(r), initial=0.0)) <= 0.1 * s.tol:
            return z, g, "feasible"
        if time.perf_counter() - t_start > s.time_limit:
            return z, g, "stalled"
        _, J = ev.derivatives(z)
        active = np.flatnonzero(r != 0.0)
        Jr = sp.csr_matrix(J)[active]
        ra = r[active]
        gradth = Jr.T @ ra
        if float(np.max(np.abs(gradth), initial=0.0)) <= 1e-10 * max(1.0, np.sqrt(2 * theta)):
            # stationary: infeasible unless the violation left is a degenerate Jacobian's
            # round-off (brachistochrone from v = 0: |r| 3e-8 with J_r'r = 1e-10)
            small = float(np.max(np.abs(r), initial=0.0)) <= 100 * s.tol * max(1.0, float(np.max(np.abs(g), initial=0.0)))
            return z, g, "feasible" if small else "infeasible"
        JtJ = sp.csc_matrix(Jr.T @ Jr)
        scale = max(float(abs(JtJ).max()) if JtJ.nnz else 1.0, 1e-300)
        P = JtJ + mu * scale * eye
        if backend is None:
            patt = sp.csc_matrix(abs(ev.J_pattern.T @ ev.J_pattern)) + eye
            backend = OSQPBackend(patt, eye, max_iter=s.qp_max_iter, polishing=False)
            # a bound-constrained QP: the polish eliminates the variables at a bound and factorises
            # the rest by QDLDL on one pattern (SuperLU of the bounds as rows: 0.1 s a face on the
            # brachistochrone, separated HS, 200 nodes)
            kkt = FaceKKT(patt, sp.csc_matrix((0, ev.n)))
        res = qp.solve(P, gradth, eye, ev.lbz - z, ev.ubz - z, None, None, 1e-10, backend=backend, bound_rows=0,
                       kkt=kkt)
        if not (res.ok and np.all(np.isfinite(res.x))):
            return z, g, "stalled"
        d = res.x
        lin = ra + Jr @ d
        pred = theta - 0.5 * float(lin @ lin)
        zt = np.clip(z + d, ev.lbz, ev.ubz)
        ft, gt = ev.values(zt)
        if np.isfinite(ft) and np.all(np.isfinite(gt)):
            rt = gt - np.clip(gt, ev.lbg, ev.ubg)
            actual = theta - 0.5 * float(rt @ rt)
        else:
            actual = -np.inf
        ratio = actual / pred if pred > 0 else -1.0
        if ratio > GAIN_MIN:
            z, g = zt, gt
            mu *= max(1 / 3, 1 - (2 * ratio - 1) ** 3)
            nu_gain = 2.0
        else:
            mu *= nu_gain
            nu_gain *= 2.0
            if mu > MU_MAX:
                return z, g, "stalled"
        if s.verbose:
            print(f"    restoration {it:3d}: |r|_inf {np.max(np.abs(r)):.2e}  mu {mu:.1e}  ratio {ratio:+.2f}",
                  file=sys.stdout, flush=True)
    return z, g, "stalled"
