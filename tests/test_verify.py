"""verify(): the propagation check's control between the nodes."""
import numpy as np
import pytest
from octrans_textbook.applications import notorious_fit

import octrans as oc


def test_propagation_control_is_the_dense_output_between_nodes():
    """The propagation samples each interval's control once (IntervalControl): on an LGR
    solution whose control leaves its bounds between the points (clipped there), and on a
    control that is no polynomial inside an interval (the interpolant is refused, the dense
    output called instead), it equals the scheme's dense output to rounding."""
    from octrans.verify import IntervalControl

    sol = oc.solve(oc.problem("catalyst-mixing"), "lgr", segments=20, degree=5)
    control = IntervalControl(sol)
    rng = np.random.default_rng(0)
    for k in range(sol.t.size - 1):
        a, b = sol.t[k], sol.t[k + 1]
        control.enter(a, b)
        t = np.sort(rng.uniform(a, b, 7))
        want = sol._scheme().dense_output(sol.dense, t)[1]
        got = np.array([control(ti) for ti in t]).T
        np.testing.assert_allclose(got, want, atol=1e-11)

    class Kinked:  # |t - 0.5|: a kink inside the interval [0, 1]
        @staticmethod
        def dense_output(data, t):
            return None, np.abs(np.atleast_1d(t) - 0.5)[None, :]

    class Stub:
        def __init__(self):
            self.dense = {}

        @staticmethod
        def _scheme():
            return Kinked

    kinked = IntervalControl(Stub())
    kinked.enter(0.0, 1.0)
    assert kinked.interpolant is None
    assert kinked(0.2)[0] == pytest.approx(0.3, abs=1e-15)


def test_the_propagated_objective_is_feasible_and_converges_at_the_schemes_order():
    """The LQ regulator (analytic optimum x0^2 tanh(T)/2, free final state): the objective of
    the propagated trajectory is that of a feasible control, so never below the optimum, and
    the trapezoidal rule's quadrature differs from it by O(h^2) (measured on 20 and 40 intervals)."""
    from octrans_textbook import linear_quadratic, linear_quadratic_solution

    best = linear_quadratic_solution(0.0)["objective"]
    errors = []
    for nodes in (21, 41):
        check = oc.solve(linear_quadratic(), "trapezoidal", nodes=nodes).verify()
        assert best <= check.objective <= best * (1 + 1e-3)
        assert check.ok
        errors.append(check.objective_error)
    assert np.log2(errors[0] / errors[1]) > 1.8


def test_verify_catches_an_objective_that_only_the_quadrature_sees():
    """COPS' hanging chain with separated Hermite-Simpson on 50 nodes, started from the
    catenary (LG's solution): the discrete optimum folds length into a spike of the control
    (|u| > 100, the catenary's steepest slope is 18.3) that Simpson's rule samples at one
    point, 1e-2 below the catenary's energy (closed form).  The states propagate, so only the
    propagated objective -- not below the catenary's -- shows it."""
    from octrans_textbook.applications import hanging_chain, hanging_chain_optimum

    best = hanging_chain_optimum()
    problem = hanging_chain()
    sol = oc.solve(problem, "hermite-simpson-separated", nodes=50, guess=oc.solve(problem, "lg"))
    assert sol.success and sol.objective < best * (1 - 1e-2)
    assert np.abs(sol.controls["u"]).max() > 100
    check = sol.verify()
    assert check.max_error < check.tolerance and check.constraint_violation < check.tolerance
    assert check.objective > best * (1 - check.max_error)
    assert check.objective_error > 1e-2 and not check.ok
    assert "objective" in check.summary()


def test_an_objective_near_zero_is_judged_by_the_scale_of_what_it_is_made_of():
    """Aly & Chan's totally singular problem (1973): ``min x3(pi/2)``, ``x1' = x2``, ``x2' = u``,
    ``x3' = (x2^2 - x1^2)/2``, ``|u| <= 1``: ``u = -sin t`` gives ``x3(pi/2) = sin(pi)/4 = 0``,
    the optimum.  Hermite-Simpson on 50 nodes lands within 1e-8 of it; its objective and the
    propagated one differ by about x3's propagation error, far below 1 as a fraction of ``|J|``
    would make it: the objective is judged by the scale of x3."""
    p = oc.Problem("aly-chan")
    x1, x2, x3 = (p.state(n, initial=v) for n, v in (("x1", 0.0), ("x2", 1.0), ("x3", 0.0)))
    u = p.control("u", bounds=(-1.0, 1.0))
    p.final_time(np.pi / 2)
    p.dynamics({x1: x2, x2: u, x3: 0.5 * (x2**2 - x1**2)})
    p.minimize(p.final(x3))
    sol = oc.solve(p, "hermite-simpson", nodes=50)
    assert abs(sol.objective) < 1e-8
    np.testing.assert_allclose(sol.controls["u"], -np.sin(sol.t), atol=1e-2)
    check = sol.verify()
    assert abs(check.objective - sol.objective) > 0.5 * abs(sol.objective)  # relative to |J|: order 1
    assert check.objective_error < 10 * check.relative_errors["x3"] + 1e-12
    assert check.ok


def test_separated_hermite_simpson_controls_stay_within_their_bounds_between_the_nodes():
    """The rest-to-rest double integrator (t_f = 2, one switch at t = 1; Bryson & Ho 1975, Sec.
    7.2) refined with separated Hermite-Simpson: at the switch's repeated node the control is
    undetermined (the switching function vanishes there) and IPOPT leaves it near 0, so the
    quadratic through 1, 1, 0 on the interval before it peaks at 1.125 -- outside |u| <= 1.
    Clipped to the bounds, the dense output holds them, and the refinement (whose estimate sees
    the clipped control's mismatch) ends on a mesh that verify() passes."""
    problem = oc.problem("double-integrator")
    sol = oc.solve(problem, "hermite-simpson-separated", tolerance=1e-6)
    assert sol.status == oc.Status.OPTIMAL and abs(sol.tf - 2.0) < 1e-6
    t = np.linspace(0.0, sol.tf, 20001)
    assert np.abs(sol.interpolate(t)["u"]).max() <= 1.0
    check = sol.verify()
    assert check.constraint_violation == 0.0 and check.ok


@pytest.mark.parametrize("scheme", ["hermite-simpson", "lgr"])
def test_unstable_dynamics_are_propagated_in_windows_restarted_from_the_solution(scheme):
    """Collocation fits Bock's unstable problem (p within 2e-7 of pi on 50 nodes, 10 x 5 points),
    but one propagation from t = 0 amplifies the interpolated states' 1e-7 by e^60: it differed
    by 1e16 ... 1e22 and verify() failed every scheme.  Restarted from the solution's state
    wherever the linearised dynamics have grown 1e3-fold (verify.WINDOW_GROWTH), it agrees to
    1.1e-5 and 9.7e-7, and the fit's objective (5e-15, 2e-18) is judged against what a state
    error of its scale would cost (verify.ZERO_INTEGRAL), not against its own size."""
    sol = oc.solve(notorious_fit(), scheme)
    assert sol.success and abs(sol.parameters["p"] - np.pi) < 1e-6
    single = sol.verify(max_growth=None)
    assert not single.ok and single.max_error > 1e10 and single.restarts == ()
    check = sol.verify()
    assert check.ok, check.summary()
    assert 10 <= len(check.restarts) <= 25 and "windows" in check.summary()
    # a stable problem keeps the one propagation
    assert oc.solve(oc.problem("linear-quadratic"), scheme).verify().restarts == ()
