"""Switch times as decision variables (octrans.transcriptions.timegrid, free_switches=): the
rocket car's analytic switch and final time on a coarse mesh, refinement with free switches,
the release of a control held where it should not be, and bad input."""

import numpy as np
import pytest

import octrans as oc
from octrans.errors import DefinitionError, DefinitionTypeError
from octrans.refinement.local import place_jumps
from octrans.refinement.switches import bang_arcs, find_switches, release, wrongly_held
from octrans.registry import lookup

LOCAL = ["trapezoidal", "hermite-simpson", "hermite-simpson-separated"]
#: minimum time x'' = u, |u| <= 1, from (1, 1) to rest: u = -1 until t_s = 1 + sqrt(3/2), then
#: +1 until t_f = 1 + sqrt(6) (Bryson & Ho 1975, Sec. 7.2; octrans_textbook.suite.rocket_car)
T_SWITCH, T_FINAL = 1 + np.sqrt(1.5), 1 + np.sqrt(6)


def _jump_mesh(nodes: int, *jumps: float) -> np.ndarray:
    return np.sort(np.concatenate([np.linspace(0.0, 1.0, nodes), *([j, j] for j in jumps)]))


@pytest.mark.parametrize("scheme", LOCAL)
def test_a_free_jump_with_bang_arcs_finds_the_switch_on_a_coarse_mesh(scheme):
    """With u held at -1 and +1 on the arcs beside one free jump, the dynamics are integrated
    exactly by every local scheme, so 21 nodes give the analytic switch and final time (to the
    solver's tolerance); the same
    jump held in place (at 0.6 of the horizon, the switch is at 0.645) misses by 1e-3."""
    p = oc.problem("rocket-car")
    cls = lookup("transcription", scheme)
    mesh = _jump_mesh(21, 0.6)
    fixed = oc.solve(p, cls(mesh=mesh))
    free = oc.solve(p, cls(mesh=mesh, free_jumps=True, bang_arcs={"u": [-1.0, 1.0]}), guess=fixed)
    assert free.status.value == "optimal"
    assert free.objective == pytest.approx(T_FINAL, rel=1e-7)          # IPOPT's tolerance
    assert free.t[:-1][np.diff(free.t) == 0] == pytest.approx([T_SWITCH], rel=1e-7)
    assert abs(fixed.objective - T_FINAL) > 1e-4


def test_refinement_with_free_switches_needs_fewer_meshes():
    """Refined to 1e-6 from the default 50 nodes, Hermite-Simpson took 4 meshes with the jump
    where the switching function put it, 2 with its time free (measured)."""
    p = oc.problem("rocket-car")
    default = oc.solve(p, "hermite-simpson", tolerance=1e-6)
    free = oc.solve(p, "hermite-simpson", tolerance=1e-6, free_switches=True)
    assert free.status.value == default.status.value == "optimal"
    assert free.objective == pytest.approx(T_FINAL, rel=1e-7)
    assert len(free.mesh_history) < len(default.mesh_history)
    assert "their times free" in free.mesh_history[-1].mesh


def test_controls_held_where_the_optimum_leaves_the_bound_are_released():
    """The free-flying robot (Betts Ex. 6.13) looks bang-bang on 100 nodes (eight switches of four
    controls), but on a fine mesh each control leaves its upper bound for an interior value near
    the ends of its arcs at 1 (u3 = 0.14 for t = 1.04 ... 1.12).  Held at 1 on those arcs, the
    solve's cost is 3e-6 above the optimum (7.9101438, the suite's reference) and the bound
    multipliers have the wrong sign there: every arc held at 1, and no arc held at 0, is
    reported, so refinement frees them."""
    p = oc.problem("free-flying-robot")
    ocp = p.compile()
    coarse = oc.solve(p, "hermite-simpson", nodes=100)
    switches = [s for s in find_switches(coarse, ocp) if not s.chatter]
    assert len(switches) == 8
    tau = place_jumps(np.linspace(0.0, 1.0, 100), np.array([(s.t - coarse.t0) / (coarse.tf - coarse.t0)
                                                          for s in switches]))
    held = bang_arcs(tau, switches, coarse.t0, coarse.tf)
    sol = oc.solve(p, lookup("transcription", "hermite-simpson")(mesh=tau, free_jumps=True, bang_arcs=held),
                   guess=coarse)
    assert sol.success and sol.objective > 7.9101438 + 2e-6
    wrong = wrongly_held(sol, ocp, held)
    jumps = np.concatenate([[sol.t0], sol.t[:-1][np.diff(sol.t) == 0], [sol.tf]])
    at_one = {(name, float(jumps[a])) for name, v in held.items() for a in np.flatnonzero(v == 1.0)}
    assert {(name, a) for name, arcs in wrong.items() for a, _ in arcs} == at_one
    assert len(at_one) == 6


def test_controls_held_rightly_are_kept():
    """The rocket car held at -1 and +1 beside its switch: nothing is reported, and a released
    time span frees the arcs it overlaps."""
    p = oc.problem("rocket-car")
    right = {"u": np.array([-1.0, np.nan, 1.0])}
    sol = oc.solve(p, lookup("transcription", "hermite-simpson")(mesh=_jump_mesh(31, 0.31, 0.62), free_jumps=True,
                                                                bang_arcs=right))
    assert sol.objective == pytest.approx(T_FINAL, rel=1e-7)
    assert wrongly_held(sol, p.compile(), right) == {}
    tau = (sol.t - sol.t0) / (sol.tf - sol.t0)
    freed = release(right, tau, {"u": [(sol.t0, sol.t0 + 0.1)]}, sol.t0, sol.tf)["u"]
    assert np.isnan(freed[0]) and freed[2] == 1.0


def test_bang_arcs_hold_a_control_only_within_its_runs_at_the_bound():
    from octrans.refinement.switches import Switch

    tau = np.array([0.0, 0.2, 0.4, 0.4, 0.6, 0.8, 0.8, 1.0])
    # a switch at 0.4 from 0 to 1 whose run at 0 starts at 0.1; another at 0.8 back to 0, its run
    # at 0 lasting to the end
    s1 = Switch("u", 0.4, "switching function", 0.0, 1.0, since=0.1, until=0.8)
    s2 = Switch("u", 0.8, "switching function", 1.0, 0.0, since=0.4, until=1.0)
    held = bang_arcs(tau, [s1, s2], 0.0, 1.0)
    assert np.isnan(held["u"][0])                  # the arc from 0 starts before the run at 0
    assert held["u"][1:].tolist() == [1.0, 0.0]
    chatter = Switch("u", 0.4, "control", 0.0, 1.0, chatter=True, since=0.0, until=1.0)
    assert bang_arcs(tau, [chatter], 0.0, 1.0) == {}


def test_bad_free_switch_input_is_named():
    p = oc.problem("rocket-car")
    cls = lookup("transcription", "hermite-simpson")
    with pytest.raises(DefinitionError, match="tolerance="):
        oc.solve(p, "hermite-simpson", free_switches=True)
    with pytest.raises(DefinitionError, match="local scheme"):
        oc.solve(p, "lgr", tolerance=1e-6, free_switches=True)
    with pytest.raises(DefinitionError, match="True or False"):
        oc.solve(p, "hermite-simpson", tolerance=1e-6, free_switches="yes")
    with pytest.raises(DefinitionTypeError, match="free_jumps"):
        cls(nodes=20, free_jumps="yes")
    with pytest.raises(DefinitionError, match="free_jumps=True"):
        cls(nodes=20, bang_arcs={"u": [1.0]})
    with pytest.raises(DefinitionError, match="2 arcs"):
        cls(mesh=_jump_mesh(11, 0.55), free_jumps=True, bang_arcs={"u": [1.0]})
    with pytest.raises(DefinitionError, match="controls are"):
        oc.solve(p, cls(mesh=_jump_mesh(11, 0.55), free_jumps=True, bang_arcs={"w": [1.0, -1.0]}))
    with pytest.raises(DefinitionError, match="bounds"):
        oc.solve(p, cls(mesh=_jump_mesh(11, 0.55), free_jumps=True, bang_arcs={"u": [2.0, -1.0]}))


def test_cli_free_switches(capsys):
    from octrans.cli import main

    rc = main(["solve", "rocket-car", "--tolerance", "1e-6", "--free-switches", "-q"])
    out = capsys.readouterr().out
    assert rc == 0 and "optimal" in out and "times free" in out


def test_the_sqp_solves_free_jump_nlps_too():
    """The same NLP through our SQP (its QPs see the arc rows and the time variables like any
    other): the rocket car's final time to 1e-12, an active-set method sitting on the bounds
    exactly (measured 8e-15), and the refinement with free switches in 2 meshes."""
    p = oc.problem("rocket-car")
    cls = lookup("transcription", "hermite-simpson")
    sol = oc.solve(p, cls(mesh=_jump_mesh(21, 0.6), free_jumps=True, bang_arcs={"u": [-1.0, 1.0]}), solver="sqp")
    assert sol.status.value == "optimal"
    assert sol.objective == pytest.approx(T_FINAL, rel=1e-12)
    refined = oc.solve(p, "hermite-simpson", tolerance=1e-6, free_switches=True, solver="sqp")
    assert refined.status.value == "optimal" and len(refined.mesh_history) == 2
    assert refined.objective == pytest.approx(T_FINAL, rel=1e-10)


def test_mesh_sequencing_passes_free_switches_on():
    """``nodes=[...]`` with ``tolerance=`` refines each mesh of the sequence: with free switches
    too (they had been dropped on that path)."""
    sol = oc.solve(oc.problem("rocket-car"), "hermite-simpson", nodes=[30, 50], tolerance=1e-6, free_switches=True)
    assert sol.status.value == "optimal" and "times free" in sol.mesh_history[-1].mesh
