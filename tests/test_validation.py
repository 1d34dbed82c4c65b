"""Each bad input raises an OctransError that is also ValueError/TypeError and names the culprit."""
import math

import numpy as np
import pytest

import octrans as oc


def base():
    p = oc.Problem("t")
    x = p.state("x", initial=0.0, final=1.0)
    v = p.state("v", initial=0.0, final=0.0)
    u = p.control("u", bounds=(-1, 1))
    p.final_time(guess=2.0, bounds=(0.1, 10))
    return p, x, v, u


def raises(exc, match):
    return pytest.raises(exc, match=match)


def test_error_hierarchy():
    assert issubclass(oc.DefinitionError, oc.OctransError) and issubclass(oc.DefinitionError, ValueError)
    assert issubclass(oc.DefinitionTypeError, TypeError) and issubclass(oc.DefinitionTypeError, oc.OctransError)
    assert issubclass(oc.UnknownNameError, ValueError)


def test_state_missing_from_dynamics():
    p, x, v, u = base()
    with raises(oc.DefinitionError, "missing for state.*'?v"):
        p.dynamics({x: v})


def test_unknown_key_in_dynamics():
    p, x, v, u = base()
    with raises(oc.DefinitionError, "'u'.*control.*not a state"):
        p.dynamics({x: v, v: u, u: 1.0})
    with raises(oc.DefinitionError, "'w'.*not a state; states are: x, v"):
        p.dynamics({x: v, v: u, "w": 1.0})


def test_duplicate_names():
    p, x, v, u = base()
    with raises(oc.DefinitionError, "duplicate name 'x'.*state"):
        p.state("x")
    with raises(oc.DefinitionError, "duplicate name 'u'.*control"):
        p.parameter("u")


def test_lower_above_upper():
    p = oc.Problem("t")
    with raises(oc.DefinitionError, "bounds of state 'x' has lower 2.0 > upper 1.0"):
        p.state("x", bounds=(2.0, 1.0))
    with raises(oc.DefinitionError, "control 'u'"):
        p.control("u", bounds=(1, -1))


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nan_or_inf_where_a_number_is_needed(bad):
    p = oc.Problem("t")
    with raises(oc.DefinitionError, "initial value of state 'x'"):
        p.state("x", initial=bad)
    with raises(oc.DefinitionError, "final time"):
        p.final_time(bad)


def test_nan_in_bounds():
    p = oc.Problem("t")
    with raises(oc.DefinitionError, "lower bounds of state 'x' is NaN"):
        p.state("x", bounds=(math.nan, 1.0))


def test_non_numeric():
    p = oc.Problem("t")
    with raises(oc.DefinitionTypeError, "initial value of state 'x' must be a real number"):
        p.state("x", initial="zero")


def test_fixed_boundary_outside_bounds():
    p = oc.Problem("t")
    with raises(oc.DefinitionError, "final value 5.0 of state 'x' lies outside its bounds"):
        p.state("x", final=5.0, bounds=(0.0, 1.0))


def test_dynamics_entry_not_scalar():
    p, x, v, u = base()
    import casadi as ca

    with raises(oc.DefinitionError, "dynamics of state 'v' must be scalar"):
        p.dynamics({x: v, v: ca.vertcat(u, u)})


def test_non_scalar_objective():
    p, x, v, u = base()
    import casadi as ca

    with raises(oc.DefinitionError, "objective must be scalar"):
        p.minimize(ca.vertcat(p.tf, p.tf))


def test_objective_using_a_state_directly():
    p, x, v, u = base()
    p.dynamics({x: v, v: u})
    p.minimize(x)
    with raises(oc.DefinitionError, "objective uses state 'x'.*p.final"):
        p.compile()


def test_final_time_not_after_initial_time():
    p, x, v, u = base()
    p.dynamics({x: v, v: u})
    with raises(oc.DefinitionError, "final-time bounds .* not after the initial time"):
        p.final_time(guess=-1.0, bounds=(-5.0, -0.5))
    with raises(oc.DefinitionError, "final time -1 is not after the initial time 0"):
        p.final_time(-1.0)  # rejected when given, not at the solve
    p.final_time(1.0)
    p.minimize(p.tf)
    p.initial_time(2.0)  # a later initial time is caught when the problem is compiled
    with raises(oc.DefinitionError, "not after the initial time"):
        p.compile()


def test_no_objective_is_a_definition_error():
    p, x, v, u = base()
    p.dynamics({x: v, v: u})
    p.final_time(1.0)
    with raises(oc.DefinitionError, r"no objective: call p.minimize\(expr\) or p.maximize"):
        oc.solve(p, "trapezoidal", nodes=5)


@pytest.mark.parametrize("solver", ["ipopt", "sqp"])
@pytest.mark.parametrize("objective", [0, "zero_times_tf"])
def test_a_constant_objective_is_a_feasibility_problem(solver, objective):
    """``p.minimize(0)`` (find any trajectory meeting the constraints) is a structural zero that
    CasADi's IPOPT interface refused with an assertion ("Expected a dense 'f'"); now both solvers
    solve it, and IPOPT does not solve it again for its complementarity gap (nothing moves a
    constant).  The rest-to-rest double integrator in 3 s with |u| <= 2 is feasible."""
    p = oc.Problem("feasibility")
    x = p.state("x", initial=1.0, final=0.0)
    v = p.state("v", initial=0.0, final=0.0)
    u = p.control("u", bounds=(-2.0, 2.0))
    p.final_time(3.0)
    p.dynamics({x: v, v: u})
    p.minimize(0 * p.tf if objective == "zero_times_tf" else objective)
    sol = oc.solve(p, "hermite-simpson", nodes=30, solver=solver)
    assert sol.status == oc.Status.OPTIMAL, sol.message
    assert sol.objective == 0.0
    assert "gap" not in sol.message
    assert sol.verify().max_error < 1e-3 and abs(sol.states["x"][-1]) < 1e-8


def test_nodes_below_two(brachistochrone):
    with raises(oc.DefinitionError, "nodes must be >= 2"):
        oc.solve(brachistochrone, "hermite-simpson", nodes=1)
    with raises(oc.DefinitionTypeError, "nodes must be an integer"):
        oc.solve(brachistochrone, "trapezoidal", nodes=10.5)


def test_unknown_transcription_lists_available(brachistochrone):
    with raises(oc.UnknownNameError, "unknown transcription 'rk4'; available: .*hermite-simpson.*trapezoidal"):
        oc.solve(brachistochrone, "rk4", nodes=10)


def test_unknown_solver_lists_available(brachistochrone):
    with raises(oc.UnknownNameError, "unknown solver 'snopt'; available: .*ipopt"):
        oc.solve(brachistochrone, nodes=10, solver="snopt")


def test_unknown_solver_option(brachistochrone):
    with raises(oc.UnknownNameError, "option for solver 'ipopt' 'no_such_option'"):
        oc.solve(brachistochrone, nodes=10, solver_options={"no_such_option": 1})


def test_unknown_problem_and_parameter():
    with raises(oc.UnknownNameError, "unknown problem 'nope'; available: .*brachistochrone"):
        oc.problem("nope")
    with raises(oc.DefinitionError, "no parameter 'gravity'.*takes: g"):
        oc.problem("brachistochrone", gravity=1.0)


def test_mesh_argument_of_another_scheme(brachistochrone):
    with raises(oc.DefinitionError, "'trapezoidal' takes nodes"):
        oc.solve(brachistochrone, "trapezoidal", segments=4)


def test_bad_guess_shape():
    p = oc.Problem("t")
    with raises(oc.DefinitionTypeError, "guess of state 'x'"):
        p.state("x", guess=np.zeros((2, 2)))


def test_failed_solve_returns_status_and_advice():
    """Contradictory conditions: reach x=10 with |u|<=1 in at most 1 s."""
    from octrans.testing import contradictory_problem

    p = contradictory_problem()
    sol = oc.solve(p, "trapezoidal", nodes=20)
    assert not sol.success
    assert sol.status in (oc.Status.INFEASIBLE, oc.Status.NUMERICAL_ERROR)
    assert "check" in sol.message
    with pytest.raises(oc.SolveError):
        oc.solve(p, "trapezoidal", nodes=20, raise_on_failure=True)


def test_a_misspelt_name_gets_the_closest_one_suggested():
    """Problems, transcriptions and solver options, IPOPT's own included (its common options)."""
    with pytest.raises(oc.UnknownNameError, match=r"did you mean 'brachistochrone'\?"):
        oc.problem("brachistochrne")
    with pytest.raises(oc.UnknownNameError, match=r"did you mean 'hermite-simpson'\?"):
        oc.solve(oc.problem("brachistochrone"), "hermite-simson")
    with pytest.raises(oc.UnknownNameError, match=r"did you mean 'mu_strategy'\?"):
        oc.solve(oc.problem("brachistochrone"), solver_options={"mu_stratgy": "adaptive"})
    with pytest.raises(oc.UnknownNameError) as err:
        oc.solve(oc.problem("brachistochrone"), solver="snopt")  # not a misspelt "ipopt"
    assert "did you mean" not in str(err.value)


def test_diverging_iterates_are_unbounded_only_where_they_stay_feasible():
    """IPOPT's Diverging_Iterates was always 'unbounded'.  Iterates that stay feasible still are;
    a two-integral isoperimetric problem whose optimum needs a vertical tangent (maximise the
    area under ``y`` at length 1.3 and first moment 0.06, the slope unbounded) sent the states to
    7e18 with the constraints violated by 2e19: a numerical failure now, whose message says so."""
    from types import SimpleNamespace

    from octrans.solvers.ipopt import DIVERGED_VIOLATION, _diverged

    nlp = SimpleNamespace(lbg=np.zeros(3), ubg=np.array([0.0, 0.0, np.inf]))
    feasible = np.array([0.0, 0.5 * DIVERGED_VIOLATION, 1e30])
    assert _diverged("Diverging_Iterates", feasible, nlp, "m")[0] == oc.Status.UNBOUNDED
    assert _diverged("Diverging_Iterates", feasible - 1.0, nlp, "m")[0] == oc.Status.NUMERICAL_ERROR

    q = oc.Problem("isoperimetric-two-integrals")
    y = q.state("y", initial=0.0, final=0.0)
    v = q.control("v")
    q.final_time(1.0)
    q.dynamics({y: v})
    q.boundary(q.integral(np.sqrt(1 + v**2)), equals=1.3)
    q.boundary(q.integral(q.t * y), equals=0.06)
    q.maximize(q.integral(y))
    sol = oc.solve(q, "hermite-simpson")
    assert sol.status == oc.Status.NUMERICAL_ERROR, sol.message
    assert "Diverging_Iterates while infeasible" in sol.message and "add bounds" in sol.message
