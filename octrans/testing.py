"""Contract checks a plugin can run on its own scheme or solver, as the built-ins do.

>>> from octrans.testing import check_transcription, check_solver
>>> check_transcription(MyScheme, mesh={"nodes": 40})      # doctest: +SKIP
>>> check_solver(MySolver)                                 # doctest: +SKIP

Each check raises ``AssertionError`` with a message saying what failed.
"""
from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import numpy as np

#: the cycloid through (0, 10) and (10, 5) with g = 9.80665 (Bryson & Ho 1975, Sec. 2.7)
BRACHISTOCHRONE_TF = 1.8016031224530813
#: standard gravity of the brachistochrone [m/s^2]
GRAVITY = 9.80665


def brachistochrone():
    """Minimum-time slide from (0, 10) to (10, 5) (the contract's own copy: octrans' checks
    depend on no problem plugin)."""
    from .problem import Problem

    p = Problem("brachistochrone")
    x = p.state("x", initial=0.0, final=10.0)
    y = p.state("y", initial=10.0, final=5.0)
    v = p.state("v", initial=0.0, bounds=(0.0, None))
    theta = p.control("theta", bounds=(0.0, np.pi), guess=np.pi / 2)
    p.final_time(guess=2.0, bounds=(0.1, 10.0))
    p.dynamics({x: v * np.sin(theta), y: -v * np.cos(theta), v: GRAVITY * np.cos(theta)})
    p.minimize(p.tf)
    return p


def linear_quadratic():
    """``min 1/2 int_0^1 (x^2 + u^2) dt``, ``x' = u``, ``x(0) = 1``: ``x = cosh(1 - t) / cosh 1``."""
    from .problem import Problem

    p = Problem("linear-quadratic")
    x = p.state("x", initial=1.0)
    u = p.control("u")
    p.final_time(1.0)
    p.dynamics({x: u})
    p.minimize(p.integral(0.5 * (x**2 + u**2)))
    return p


def linear_quadratic_state(t) -> np.ndarray:
    """The optimal state of :func:`linear_quadratic` (Riccati ``P = tanh(1 - t)``)."""
    return np.cosh(1.0 - np.asarray(t, dtype=float)) / np.cosh(1.0)


def contradictory_problem():
    """Rest to rest over x = 10 with ``|u| <= 1`` in at most 1 s: impossible (1 s covers 0.25)."""
    from .problem import Problem

    p = Problem("impossible")
    x = p.state("x", initial=0.0, final=10.0)
    v = p.state("v", initial=0.0, final=0.0)
    u = p.control("u", bounds=(-1, 1))
    p.final_time(guess=0.5, bounds=(0.1, 1.0))
    p.dynamics({x: v, v: u})
    p.minimize(p.tf)
    return p


def check_transcription(cls, mesh: dict[str, Any] | None = None, *, solver: str = "ipopt",
                        meshes: list[dict[str, Any]] | None = None) -> dict[str, float]:
    """Check a :class:`~octrans.transcriptions.base.Transcription` subclass.

    - class data: ``name`` (a non-empty str), ``order`` (int or None), ``mesh_arguments``;
    - the brachistochrone solves to the cycloid's optimum (1e-3 relative), with ``H = -1`` to
      1e-2, ``lambda_v(tf) = 0``, the propagation check passing, ``interpolate`` equal to the
      node values at the nodes, and a save/load round trip giving identical dense output;
    - if ``order`` is an int and ``meshes`` (a list of mesh dicts, coarse to fine) is given, the
      measured order on the linear-quadratic problem is within 0.3 of it.

    Returns the measured numbers.
    """
    from . import api, io
    from .transcriptions.base import Transcription

    assert isinstance(cls, type) and issubclass(cls, Transcription), f"{cls!r} is not a Transcription subclass"
    assert isinstance(cls.name, str) and cls.name, "Transcription.name must be a non-empty string"
    assert cls.order is None or isinstance(cls.order, int), "Transcription.order must be an int or None"
    assert isinstance(cls.mesh_arguments, tuple) and cls.mesh_arguments, "mesh_arguments must be a non-empty tuple"
    mesh = dict(mesh or ({"nodes": 40} if "nodes" in cls.mesh_arguments else {"segments": 4, "degree": 8}))
    sol = api.solve(brachistochrone(), cls(**mesh), solver=solver)
    assert sol.success, f"{cls.name}: brachistochrone failed: {sol.message}"
    err = abs(sol.objective - BRACHISTOCHRONE_TF) / BRACHISTOCHRONE_TF
    assert err < 1e-3, f"{cls.name}: brachistochrone objective {sol.objective} is {err:.1e} from the optimum"
    assert sol.hamiltonian is not None, f"{cls.name}: no Hamiltonian"
    assert np.max(np.abs(sol.hamiltonian + 1)) < 1e-2, f"{cls.name}: H is not -1 for minimum time"
    assert abs(sol.costates["v"][-1]) < 1e-3, f"{cls.name}: lambda_v(tf) should vanish (v(tf) is free)"
    check = sol.verify()
    assert check.success and check.max_error < 1e-1, f"{cls.name}: propagation error {check.max_error}"
    at_nodes = sol.interpolate(sol.t)
    for n, v in sol.states.items():
        np.testing.assert_allclose(at_nodes[n], v, atol=1e-9, err_msg=f"{cls.name}: interpolate at the nodes")
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "s.npz"
        sol.save(path)
        back = io.load(path)
        back._scheme_cls = cls  # the class under test need not be registered yet
        tt = np.linspace(sol.t0, sol.tf, 57)
        a, b = sol.interpolate(tt), back.interpolate(tt)
        assert all(np.array_equal(a[k], b[k]) for k in a), f"{cls.name}: dense output changed by save/load"
    out = {"brachistochrone_error": err, "propagation_error": check.max_error}
    if isinstance(cls.order, int) and meshes:
        hs, es = [], []
        for m in meshes:
            s = api.solve(linear_quadratic(), cls(**m), solver=solver, solver_options={"tol": 1e-13} if solver == "ipopt" else None)
            hs.append(1.0 / (s.t.size - 1))
            es.append(np.max(np.abs(s.states["x"] - linear_quadratic_state(s.t))))
        slope = float(np.polyfit(np.log(hs), np.log(es), 1)[0])
        assert abs(slope - cls.order) < 0.3, f"{cls.name}: measured order {slope:.2f}, declared {cls.order}"
        out["measured_order"] = slope
    return out


def check_solver(cls, **options: Any) -> dict[str, float]:
    """Check an :class:`~octrans.solvers.base.NLPSolver` subclass.

    - unknown options raise :class:`~octrans.errors.UnknownNameError`;
    - Hock–Schittkowski 71 solves to ``f* = 17.0140173`` (1e-6) with CasADi's multiplier signs;
    - the brachistochrone (Hermite–Simpson, 30 nodes) matches the cycloid to 1e-5;
    - a problem with contradictory conditions does not report success.
    """
    import casadi as ca

    from . import api
    from .errors import UnknownNameError
    from .nlp import NLP, Layout
    from .solvers.base import NLPSolver
    from .status import Status

    assert isinstance(cls, type) and issubclass(cls, NLPSolver), f"{cls!r} is not an NLPSolver subclass"
    z = ca.MX.sym("z", 4)
    V, C = Layout(), Layout()
    V.add("z", (4, 1))
    C.add("g", (2, 1))
    nlp = NLP(z, z[0] * z[3] * (z[0] + z[1] + z[2]) + z[2], ca.vertcat(z[0] * z[1] * z[2] * z[3], ca.sumsqr(z)),
              np.ones(4), 5 * np.ones(4), np.array([25.0, 40.0]), np.array([np.inf, 40.0]),
              np.array([1.0, 5.0, 5.0, 1.0]), V, C)
    try:  # an unknown option is an error, at construction or at the latest when solving
        cls(no_such_option_xyz=1, **options).solve(nlp)
        raise AssertionError(f"{cls.name}: an unknown option was accepted")
    except UnknownNameError:
        pass
    res = cls(**options).solve(nlp)
    assert res.status == Status.OPTIMAL, f"{cls.name}: HS071 status {res.status}"
    assert abs(res.f - 17.0140173) < 1e-6 * 17.0140173, f"{cls.name}: HS071 objective {res.f}"
    assert res.lam_x[0] < 0, f"{cls.name}: multiplier of the active lower bound z1 >= 1 must be negative"
    sol = api.solve(brachistochrone(), "hermite-simpson", nodes=30, solver=cls(**options))
    assert sol.success and abs(sol.objective - BRACHISTOCHRONE_TF) < 1e-5 * BRACHISTOCHRONE_TF, \
        f"{cls.name}: brachistochrone {sol.status} {sol.objective}"
    bad = api.solve(contradictory_problem(), "trapezoidal", nodes=15, solver=cls(**options))
    assert not bad.success, f"{cls.name}: a contradictory problem reported success"
    return {"hs071": res.f, "brachistochrone": sol.objective}
