"""Convergence orders measured from the slope of log(error) against log(h).

The problem is the scalar linear-quadratic regulator of ``octrans_textbook`` whose state,
costate and objective are known in closed form (Riccati P = tanh(T - t)).
"""
import numpy as np
import pytest
from octrans_textbook import linear_quadratic, linear_quadratic_solution

import octrans as oc

MESHES = (6, 11, 21, 41)


def _errors(scheme):
    p = linear_quadratic()
    h, eobj, ex, elam = [], [], [], []
    for n in MESHES:
        s = oc.solve(p, scheme, nodes=n, solver_options={"tol": 1e-13})
        assert s.success
        exact = linear_quadratic_solution(s.t)
        h.append(1.0 / (n - 1))
        eobj.append(abs(s.objective - exact["objective"]))
        ex.append(np.max(np.abs(s.states["x"] - exact["x"])))
        elam.append(np.max(np.abs(s.costates["x"] - exact["lambda"])))
    return np.log(h), {"objective": np.log(eobj), "states": np.log(ex), "costates": np.log(elam)}


def _slope(logh, loge):
    return np.polyfit(logh, loge, 1)[0]


@pytest.mark.parametrize("scheme, order", [
    ("trapezoidal", 2),
    ("hermite-simpson", 4),
    ("hermite-simpson-separated", 4),
])
def test_measured_order(scheme, order):
    logh, errs = _errors(scheme)
    for what, loge in errs.items():
        slope = _slope(logh, loge)
        assert abs(slope - order) < 0.25, f"{scheme} {what}: measured order {slope:.2f}, expected {order}"
    assert oc.problem("linear-quadratic") is not None
    from octrans.registry import lookup

    assert lookup("transcription", scheme).order == order


def test_hamiltonian_constant_for_autonomous_lq():
    s = oc.solve(linear_quadratic(), "hermite-simpson", nodes=41, solver_options={"tol": 1e-13})
    # H = L + lambda f is constant; its value is H(T) = x(T)^2/2 + 0 = (1/cosh T)^2 / 2
    assert np.max(np.abs(s.hamiltonian - 0.5 / np.cosh(1.0) ** 2)) < 1e-7
