"""Independent propagation check: integrate the dynamics under the solution's control.

The paper's check ("propagated using ode45"), done with scipy's adaptive DOP853
(Hairer, Nørsett & Wanner, *Solving ODEs I*, Sec. II.10) at tight tolerances.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp


@dataclass
class PropagationCheck:
    """Result of :func:`propagate`.

    ``errors``: per-state max |propagated - collocated| over the nodes (user units);
    ``max_error``: the largest of those divided by each state's scale (a float).
    """

    errors: dict[str, float]
    relative_errors: dict[str, float]
    max_error: float
    t: np.ndarray
    states: dict[str, np.ndarray]
    success: bool
    message: str
    nfev: int

    def __repr__(self) -> str:
        return f"PropagationCheck(max_error={self.max_error:.3e}, success={self.success})"


def propagate(solution, problem=None, *, rtol: float = 1e-10, atol: float | None = None,
              method: str = "DOP853") -> PropagationCheck:
    """Integrate from the collocated initial state with the interpolated control."""
    ocp = problem.compile() if problem is not None else solution._ocp
    if ocp is None:
        raise ValueError("this solution was loaded from a file: pass problem=<the Problem> to verify()")
    if list(ocp.state_names) != list(solution.states):
        raise ValueError(f"problem states {ocp.state_names} do not match the solution's {list(solution.states)}")
    scales = np.asarray(ocp.x_scale, dtype=float)
    if atol is None:
        atol = rtol * scales
    p = np.array([solution.parameters[n] for n in ocp.parameter_names], dtype=float)
    f = ocp.f
    T = solution.t

    def u_of(t):
        _, U = solution._scheme().dense_output(solution.dense, np.array([t]))
        return U[:, 0]

    def rhs(t, x):
        return np.asarray(f(x, u_of(min(max(t, T[0]), T[-1])), p, t)).ravel()

    x0 = np.array([solution.states[n][0] for n in ocp.state_names])
    # integrate interval by interval so the control's kinks at the nodes are steps of the solver
    ys, ok, msg, nfev = [x0], True, "", 0
    x = x0
    for k in range(T.size - 1):
        r = solve_ivp(rhs, (T[k], T[k + 1]), x, method=method, rtol=rtol, atol=atol)
        nfev += r.nfev
        if not r.success:
            ok, msg = False, f"integration failed at t={T[k]:.6g}: {r.message}"
            break
        x = r.y[:, -1]
        ys.append(x)
    Y = np.array(ys).T
    if Y.shape[1] < T.size:
        Y = np.hstack([Y, np.full((Y.shape[0], T.size - Y.shape[1]), np.nan)])
    errors, rel = {}, {}
    for i, n in enumerate(ocp.state_names):
        e = float(np.nanmax(np.abs(Y[i] - solution.states[n]))) if ok else float("inf")
        errors[n] = e
        rel[n] = e / scales[i]
    return PropagationCheck(
        errors=errors, relative_errors=rel, max_error=max(rel.values()), t=T.copy(),
        states={n: Y[i] for i, n in enumerate(ocp.state_names)}, success=ok,
        message=msg or f"propagated with {method}, rtol={rtol:g}", nfev=nfev,
    )
