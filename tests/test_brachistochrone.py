"""The brachistochrone against the cycloid's known optimum."""
import numpy as np
import pytest
from conftest import BRACHISTOCHRONE_TF

import octrans as oc


@pytest.mark.parametrize("scheme, rtol", [
    ("hermite-simpson", 1e-5),
    ("hermite-simpson-separated", 1e-5),
    ("trapezoidal", 1e-3),
])
def test_optimum(brachistochrone, scheme, rtol):
    sol = oc.solve(brachistochrone, transcription=scheme, nodes=40, solver="ipopt")
    assert sol.success and sol.status == oc.Status.OPTIMAL
    assert sol.objective == pytest.approx(BRACHISTOCHRONE_TF, rel=rtol)
    assert sol.tf == pytest.approx(sol.objective)
    assert sol.states["x"][0] == 0.0 or abs(sol.states["x"][0]) < 1e-9
    assert sol.states["y"][-1] == pytest.approx(5.0, abs=1e-8)
    # every contract statistic is present
    for key in ("solver", "transcription", "variables", "constraints", "iterations", "wall_time",
                "transcribe_time", "solve_time", "function_evaluation_time"):
        assert key in sol.stats


def test_hermite_simpson_is_more_accurate_than_trapezoidal(brachistochrone):
    hs = oc.solve(brachistochrone, "hermite-simpson", nodes=40)
    tr = oc.solve(brachistochrone, "trapezoidal", nodes=40)
    assert abs(hs.objective - BRACHISTOCHRONE_TF) < 1e-3 * abs(tr.objective - BRACHISTOCHRONE_TF)


def test_minimum_time_hamiltonian_is_minus_one(brachistochrone):
    """For minimum time with free tf, H = -1 along the whole trajectory (transversality)."""
    sol = oc.solve(brachistochrone, "hermite-simpson", nodes=40)
    assert np.max(np.abs(sol.hamiltonian + 1.0)) < 1e-4
    tr = oc.solve(brachistochrone, "trapezoidal", nodes=40)
    assert np.max(np.abs(tr.hamiltonian + 1.0)) < 1e-3


def test_costate_transversality(brachistochrone):
    """v(tf) is free, so lambda_v(tf) = 0; x and y costates are constant (x, y absent from f)."""
    sol = oc.solve(brachistochrone, "hermite-simpson", nodes=40)
    assert abs(sol.costates["v"][-1]) < 1e-6
    for n in ("x", "y"):
        lam = sol.costates[n]
        assert np.ptp(lam) < 1e-6 * max(1.0, abs(lam).max())


def test_verify_propagates_the_collocated_trajectory(brachistochrone):
    sol = oc.solve(brachistochrone, "hermite-simpson", nodes=40)
    check = sol.verify()
    assert check.success
    assert set(check.errors) == {"x", "y", "v"}
    assert check.max_error < 1e-6
    tr = oc.solve(brachistochrone, "trapezoidal", nodes=40)
    assert tr.verify().max_error > 10 * check.max_error  # the check tells the schemes apart


def test_interpolate_matches_nodes_and_is_smooth(brachistochrone):
    sol = oc.solve(brachistochrone, "hermite-simpson", nodes=40)
    at_nodes = sol.interpolate(sol.t)
    np.testing.assert_allclose(at_nodes["x"], sol.states["x"], atol=1e-12)
    np.testing.assert_allclose(at_nodes["theta"], sol.controls["theta"], atol=1e-12)
    scalar = sol.interpolate(0.5 * sol.tf)
    assert isinstance(scalar["x"], float)
    with pytest.raises(ValueError, match="t0, tf"):
        sol.interpolate(2 * sol.tf)


def test_warm_start_from_a_coarser_solution(brachistochrone):
    coarse = oc.solve(brachistochrone, "trapezoidal", nodes=15)
    cold = oc.solve(brachistochrone, "hermite-simpson", nodes=60)
    warm = oc.solve(brachistochrone, "hermite-simpson", nodes=60, guess=coarse)
    assert warm.objective == pytest.approx(cold.objective, rel=1e-9)
    assert warm.stats["iterations"] < cold.stats["iterations"]


def test_plugin_problem_matches_hand_written(brachistochrone):
    from octrans_textbook import KNOWN_OPTIMA

    sol = oc.solve(oc.problem("brachistochrone"), "hermite-simpson", nodes=40)
    assert sol.objective == pytest.approx(KNOWN_OPTIMA["brachistochrone"], rel=1e-5)


def test_double_integrator_bang_bang():
    sol = oc.solve(oc.problem("double-integrator"), "hermite-simpson", nodes=41)
    assert sol.objective == pytest.approx(2.0, rel=1e-3)  # the switch limits accuracy to O(h)
    u = sol.controls["u"]
    assert np.mean(np.abs(np.abs(u) - 1.0) < 1e-6) > 0.85  # bang-bang
    arcs = sol.hamiltonian_arcs("u")
    assert len(arcs) >= 2
    assert min(spread for _, _, spread in arcs) < 1e-6
