"""The default guess of a state whose final value is not given: its dynamics integrated.

A state with a fixed final value (or a finite range for it) is guessed on the line from its
initial to its final value (:meth:`octrans.problem.Problem._guess_spec`).  A state whose final
value is free has no such target, and a constant guess contradicts its dynamics wherever they
ask it to move: Zermelo's maximum-distance problem (``x' = cos(theta) + y``, ``x(t_f)`` free)
guessed ``x = 0`` while its dynamics ask ``x' = 1``, and the SQP's first step restored that by
sending ``theta`` to ``-pi``, ending at worse local optima on all six schemes (docs/solvers.md,
session 28).  Such states are guessed instead by integrating their dynamics from their initial
guess under the guessed controls and parameters, the other states held at their guesses: the
start of single shooting (Betts 2010, Sec. 3.1), which every collocation scheme can then refine.

A propagation that fails, produces NaN, or grows past :data:`BLOWUP` times the largest known
size of the state (unstable or stiff dynamics under a guessed control) is not used: those
states keep the constant guess.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import interp1d

#: points of normalised time on which a propagated guess is kept (linear interpolation between)
GRID = 101
#: relative tolerance of the propagation: a guess, not an answer
RTOL = 1e-6
#: a propagation beyond this many times the state's known size (its bounds, boundary values
#: and guess, at least 1) is a blow-up, not a guess
BLOWUP = 1e3
#: right-hand-side evaluations after which a propagation is abandoned (stiff dynamics under a
#: guessed control would otherwise hold up ``compile()``; the suite's propagations take < 2000)
MAX_EVALUATIONS = 20_000


class _Abandoned(Exception):
    """The propagation ran out of :data:`MAX_EVALUATIONS`."""


def free_final(v) -> bool:
    """Whether the state ``v`` has neither a guess nor a final value or finite final range."""
    lo, hi = v.final
    return v.guess is None and lo != hi and not (math.isfinite(lo) and math.isfinite(hi))


def propagate(f: ca.Function, states, specs: dict, control_names, p_guess, t0: float, tf: float) -> dict:
    """``specs`` (name -> (normalised grid, values)) with the states for which :func:`free_final`
    holds replaced by their dynamics ``f(x, u, p, t)`` integrated over ``[t0, tf]``; unchanged
    where there are none or the propagation is rejected (module docstring)."""
    free = [i for i, v in enumerate(states) if free_final(v)]
    if not free:
        return specs
    tau = np.linspace(0.0, 1.0, GRID)
    X = np.vstack([np.interp(tau, *specs[v.name]) for v in states])
    U = np.vstack([np.interp(tau, *specs[n]) for n in control_names]) if control_names else np.zeros((0, GRID))
    limits = np.array([BLOWUP * _known_size(states[i]) for i in free])
    values = _integrate(f, X, U, p_guess, free, t0, tf, limits)
    if values is None:
        return specs
    out = dict(specs)
    for row, i in zip(values, free):
        lo, hi = states[i].bounds
        out[states[i].name] = (tau, np.clip(row, lo, hi))
    return out


def _integrate(f, X, U, p_guess, free, t0, tf, limits) -> np.ndarray | None:
    """The free rows of ``X`` integrated in normalised time (LSODA, stiff or not), or None when
    the integration fails, gives NaN, passes ``limits`` (a terminal event) or runs out of
    :data:`MAX_EVALUATIONS`."""
    tau = np.linspace(0.0, 1.0, X.shape[1])
    states, controls = interp1d(tau, X, axis=1, assume_sorted=True), interp1d(tau, U, axis=1, assume_sorted=True)
    p = np.asarray(p_guess, float)
    span = tf - t0
    calls = [0]

    def rhs(s, y):
        calls[0] += 1
        if calls[0] > MAX_EVALUATIONS:
            raise _Abandoned
        x = states(s)
        x[free] = y
        return span * np.asarray(f(x, controls(s), p, t0 + s * span), float).ravel()[free]

    def blowup(s, y):
        return 1.0 - np.max(np.abs(y) / limits)

    blowup.terminal = True
    with np.errstate(all="ignore"):
        try:
            r = solve_ivp(rhs, (0.0, 1.0), X[free, 0], method="LSODA", t_eval=tau, rtol=RTOL,
                          atol=RTOL, events=blowup)
        except (_Abandoned, RuntimeError, ValueError, FloatingPointError):
            return None
    if not r.success or r.y.shape[1] != tau.size or not np.all(np.isfinite(r.y)):
        return None
    return r.y


def _known_size(v) -> float:
    """The largest finite magnitude among the state's bounds and boundary values, at least 1."""
    known = [abs(a) for a in (*v.bounds, *v.initial, *v.final) if math.isfinite(a)]
    return max(known + [1.0])
