"""Schemes x solvers on a smooth, a bang-bang and the seed paper's problem (issues 4-6).

``pytest benchmarks/test_bench_methods.py --benchmark-only --benchmark-group-by=param:case``
puts IPOPT and SQP side by side per case in one run; ``extra_info`` carries the objective,
iterations and KKT residuals.
"""
import pytest

import octrans as oc
from octrans.solvers.sqp import SQP

SCHEMES = {
    "trapezoidal": {"nodes": 100},
    "hermite-simpson": {"nodes": 100},
    "lgr": {"segments": 10, "degree": 10},
}


def _record(benchmark, sol):
    assert sol.success, sol.message
    k = sol.kkt_residuals()
    benchmark.extra_info.update(objective=sol.objective, iterations=sol.stats["iterations"], kkt=k.max,
                                variables=sol.stats["variables"])


@pytest.mark.parametrize("solver", ["ipopt", "sqp"])
@pytest.mark.parametrize("scheme", list(SCHEMES))
@pytest.mark.parametrize("case", ["brachistochrone", "double-integrator"])
def test_textbook(benchmark, case, scheme, solver):
    benchmark.group = f"{case}-{scheme}"
    problem = oc.problem(case)
    sol = benchmark.pedantic(oc.solve, args=(problem, scheme), kwargs={"solver": solver, **SCHEMES[scheme]},
                             rounds=2, iterations=1)
    _record(benchmark, sol)


TETHER = [("boost", False), ("boost", True), ("deboost", False), ("deboost", True)]
# our SQP as it comes, and its plain active-set SQP alone (docs/solvers.md)
TETHER_SOLVERS = {
    "ipopt": ("ipopt", {}),
    "sqp": ("sqp", {}),
    "sqp-plain": ("sqp", {**SQP.PLAIN, "max_iter": 400}),
}


@pytest.mark.parametrize("solver", list(TETHER_SOLVERS))
@pytest.mark.parametrize("case", TETHER, ids=lambda c: f"{c[0]}-{'librating' if c[1] else 'rigid'}")
def test_tether_400(benchmark, case, solver):
    maneuver, librations = case
    benchmark.group = f"tether-{maneuver}-{'librating' if librations else 'rigid'}"
    problem = oc.problem("tether", maneuver=maneuver, librations=librations)
    name, options = TETHER_SOLVERS[solver]
    sol = benchmark.pedantic(oc.solve, args=(problem, "hermite-simpson"),
                             kwargs={"nodes": 400, "solver": name, "solver_options": options},
                             rounds=1, iterations=1)
    benchmark.extra_info["delta_a_km"] = (sol.states["a"][-1] - 1) * 6878.0
    _record(benchmark, sol)


_TETHER_BASE = {}  # the 4.0 A solution per solver, shared by the re-solves


@pytest.mark.parametrize("current", [3.9, 3.8, 4.1])
@pytest.mark.parametrize("solver", list(TETHER_SOLVERS))
def test_tether_warm_resolve(benchmark, solver, current):
    """Re-solve after the current bound changes 4.0 -> ``current`` A, warm-started from the 4.0 A
    solution, with the cold solve of the new problem in ``extra_info``: ``cold_over_warm`` is the
    ratio of the fastest of three solver runs each (``solve_time``, interleaved, so that the
    machine's drift hits both alike)."""
    benchmark.group = f"tether-warm-resolve-{current}"
    name, options = TETHER_SOLVERS[solver]
    if solver not in _TETHER_BASE:
        _TETHER_BASE[solver] = oc.solve(oc.problem("tether"), "hermite-simpson", nodes=400, solver=name,
                                        solver_options=options)
    base = _TETHER_BASE[solver]
    problem = oc.problem("tether", current_max=current)
    colds, warms = [], []

    def cold_solve():  # before each timed round, untimed
        colds.append(oc.solve(problem, "hermite-simpson", nodes=400, solver=name, solver_options=options))

    def warm_solve():
        warms.append(oc.solve(problem, "hermite-simpson", nodes=400, solver=name, solver_options=options, guess=base))
        return warms[-1]

    sol = benchmark.pedantic(warm_solve, setup=cold_solve, rounds=3, iterations=1)
    cold_time = min(c.stats["solve_time"] for c in colds)
    warm_time = min(w.stats["solve_time"] for w in warms)
    benchmark.extra_info.update(cold_time=cold_time, warm_time=warm_time, cold_over_warm=cold_time / warm_time,
                                cold_iterations=colds[0].stats["iterations"], cold_objective=colds[0].objective)
    _record(benchmark, sol)


WARM_CASES = {
    # a parameter change on a smooth problem, and a mesh refinement of it
    "brachistochrone-xf-10.5": (oc.problem("brachistochrone"), 200, oc.problem("brachistochrone", x_final=10.5), 200),
    "brachistochrone-mesh-40-200": (oc.problem("brachistochrone"), 40, oc.problem("brachistochrone"), 200),
}


@pytest.mark.parametrize("solver", ["ipopt", "sqp"])
@pytest.mark.parametrize("case", list(WARM_CASES))
def test_warm_against_cold(benchmark, case, solver):
    """A warm-started re-solve, with the cold solve of the same problem in ``extra_info`` (one
    run each, so the ratio ``cold_time / warm_time`` is measured in the same run)."""
    benchmark.group = f"warm-{case}"
    base_problem, base_nodes, problem, nodes = WARM_CASES[case]
    base = oc.solve(base_problem, "hermite-simpson", nodes=base_nodes, solver=solver)
    cold = oc.solve(problem, "hermite-simpson", nodes=nodes, solver=solver)
    sol = benchmark.pedantic(oc.solve, args=(problem, "hermite-simpson"),
                             kwargs={"nodes": nodes, "solver": solver, "guess": base}, rounds=1, iterations=1)
    benchmark.extra_info.update(cold_time=cold.stats["solve_time"], warm_time=sol.stats["solve_time"],
                                cold_over_warm=cold.stats["solve_time"] / sol.stats["solve_time"],
                                cold_iterations=cold.stats["iterations"])
    assert sol.objective == pytest.approx(cold.objective, rel=1e-8)
    _record(benchmark, sol)
