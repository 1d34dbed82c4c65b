"""Solves of the seed paper's tether problem, checked against independently established values.

The reference values come from an independent implementation of the same formulation
(issue 3): at 400 uniform Hermite–Simpson nodes with the field at the orbit radius,
Δa = +225.2 (boost) and -237.7 km (deboost) without librations; with the field frozen at a0,
the non-librating deboost gives -226.1 km, the paper's number.
"""
import subprocess
import sys

import numpy as np
import pytest

import octrans as oc


def delta_a_km(problem, sol):
    return (sol.states["a"][-1] - 1.0) * problem.tether_parameters.a0 / 1e3


def test_nlp_size_matches_the_paper():
    """400 nodes, librating: 4400 variables and 4004 equality constraints (defects + boundary)."""
    p = oc.problem("tether", maneuver="boost", librations=True)
    from octrans.transcriptions import HermiteSimpson

    nlp = HermiteSimpson(nodes=400).transcribe(p.compile())
    assert nlp.n == 4400
    assert int(np.sum(nlp.lbg == nlp.ubg)) == 4004 == nlp.m


@pytest.mark.parametrize("maneuver, field_radius, expected", [
    ("boost", "orbit", 225.2),
    ("deboost", "orbit", -237.7),
    ("deboost", "initial", -226.1),
])
def test_non_librating_400_nodes(maneuver, field_radius, expected):
    p = oc.problem("tether", maneuver=maneuver, librations=False, field_radius=field_radius)
    sol = oc.solve(p, "hermite-simpson", nodes=400)
    assert sol.success
    assert delta_a_km(p, sol) == pytest.approx(expected, abs=0.3)
    # transversality: a(tf) is maximised (boost) or minimised (deboost): lambda_a(tf) = -/+1
    assert sol.costates["a"][-1] == pytest.approx(-1.0 if maneuver == "boost" else 1.0, abs=1e-6)
    # the current is bang-bang, mean negative for boost (the paper's Fig. 1)
    current = sol.controls["I"]
    assert np.mean(np.abs(current) > 0.99 * 4.0) > 0.9
    assert np.sign(np.mean(current)) == (-1 if maneuver == "boost" else 1)
    # the propagated a(tf) agrees with the collocated one to a few metres
    check = sol.verify()
    assert abs(check.states["a"][-1] - sol.states["a"][-1]) * 6878e3 < 5.0


def test_bad_tether_arguments():
    with pytest.raises(oc.DefinitionError, match="maneuver must be one of 'boost', 'deboost'"):
        oc.problem("tether", maneuver="up")
    with pytest.raises(oc.DefinitionError, match="field_radius"):
        oc.problem("tether", field_radius="surface")
    with pytest.raises(oc.DefinitionError, match="no constant 'mass'"):
        oc.problem("tether", mass=3.0)
    with pytest.raises(oc.DefinitionError, match="current_max"):
        oc.problem("tether", current_max=-1.0)


def test_reproduce_end_to_end(tmp_path):
    r = subprocess.run([sys.executable, "-m", "octrans", "reproduce", "--nodes", "40", "--out", str(tmp_path),
                        "--quiet", "--refine", "60", "--tolerance", "1e-3", "--max-mesh-iterations", "2"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    for name in ("fig1-boost.png", "fig2-deboost.png", "table.md", "table.csv",
                 "tether-boost-rigid.npz", "tether-deboost-librating.npz"):
        assert (tmp_path / name).exists(), name
    assert "| boost, librating |" in r.stdout and "+229.6" in r.stdout  # ours beside the paper's
    # the refinement from 40 nodes (two meshes, far from 1e-3) is reported as such, not as converged
    assert "Mesh refinement to tolerance=0.001" in (tmp_path / "table.md").read_text()
    assert r.stdout.count("| 2 | optimal_inaccurate |") == 4
    assert r.stdout.count("from 60 nodes") == 4 and r.stdout.count("| 60: ") == 4   # the chain's finest start
    refined = oc.load(tmp_path / "tether-boost-rigid-refined.npz")
    assert len(refined.mesh_history) == 2
    sol = oc.load(tmp_path / "tether-boost-librating.npz")
    assert sol.success and sol.stats["variables"] == 40 * 11


def test_sqp_reaches_the_tightly_converged_ipopt_optimum():
    """Non-librating deboost, 400 nodes: our SQP (defaults) and IPOPT at tol = 1e-12 agree to
    1e-8 in the objective (measured 3e-10), while IPOPT at its default tol = 1e-8 stops 1e-6
    away (its final barrier term on ~800 active bounds); KKT residuals 1e-13 or better."""
    p = oc.problem("tether", maneuver="deboost", librations=False)
    sq = oc.solve(p, "hermite-simpson", nodes=400, solver="sqp")
    tight = oc.solve(p, "hermite-simpson", nodes=400, solver="ipopt", solver_options={"tol": 1e-12})
    assert sq.success and tight.success
    assert sq.objective == pytest.approx(tight.objective, rel=1e-8)
    assert sq.kkt_residuals().max < 1e-12
    assert delta_a_km(p, sq) == pytest.approx(-237.7, abs=0.3)


@pytest.mark.parametrize("current, optimum", [(3.9, 1.031959725779), (4.1, 1.033529437653)])
def test_sqp_warm_re_solve_after_a_bound_change(current, optimum):
    """Current bound 4.0 -> 3.9 A and 4.0 -> 4.1 A, 400 nodes, warm-started from the 4.0 A
    solution: the SQP starts on the old switching structure and needs a fraction of a cold
    solve's 34-39 iterations (9 and 10 measured; 4.1 A took 225 before the primal active-set
    face steps); it ends within 1e-6 of IPOPT's optimum at tol = 1e-12 (measured once: the warm
    starts land 1.1e-7 and 3e-10 below it), with a KKT residual below IPOPT's at its default tol
    (2.5e-9 at 3.9 A)."""
    base = oc.solve(oc.problem("tether"), "hermite-simpson", nodes=400, solver="sqp")
    p = oc.problem("tether", current_max=current)
    warm = oc.solve(p, "hermite-simpson", nodes=400, solver="sqp", guess=base)
    assert base.success and warm.success
    assert warm.stats["iterations"] <= 15
    assert warm.objective == pytest.approx(optimum, rel=1e-6)
    assert warm.kkt_residuals().max < 1e-9
    assert warm.stats["primal_face_steps"] >= 1  # what gets it past the near-vertex where it crawled
    assert "fallback" not in warm.stats


def test_long_transfer_case_is_checked_like_the_paper_cases():
    """Rigid boost over 300 rad (about 48 orbits) at the paper's node density: optimal, a(tf)
    maximised (lambda_a(tf) = -1), verified by propagation, and raising a at nearly the rate
    per orbit of the 100-rad case (measured: 13.9 against 14.2 km per orbit at tau_f = 200)."""
    from octrans_tether.long_transfer import default_nodes, long_case

    assert default_nodes(1000, False) == 4000 and default_nodes(1000, True) == 8000
    row = long_case("boost", False, 300.0, default_nodes(300.0, False))
    assert row["status"] == "optimal" and row["verified"]
    assert row["costate_a_tf"] == pytest.approx(-1.0, abs=1e-6)
    assert row["per_orbit_km"] == pytest.approx(row["per_orbit_100rad_km"], rel=0.1)
    assert row["switches"] > 2 * 62     # 62 sign changes of the current over 100 rad at 400 nodes


def test_reproduce_final_time_command(tmp_path):
    r = subprocess.run([sys.executable, "-m", "octrans", "reproduce", "--final-time", "30", "--nodes", "120",
                        "--out", str(tmp_path), "--quiet"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "| case (τ_f = 30) |" in r.stdout and r.stdout.count("| ok |") == 4
    for name in ("table.md", "table.csv", "long-boost-tf30.png", "long-deboost-tf30.png",
                 "tether-deboost-librating-tf30.npz"):
        assert (tmp_path / name).exists(), name
    bad = subprocess.run([sys.executable, "-m", "octrans", "reproduce", "--final-time", "-5"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode != 0 and "--final-time must be positive" in bad.stderr
