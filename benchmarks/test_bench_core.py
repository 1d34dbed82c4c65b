"""NLP build and IPOPT solve times for the brachistochrone (issue 2).

Run with ``pytest benchmarks/test_bench_core.py --benchmark-only``; the groups put the node
counts side by side so the growth of the build time with N can be read off one run.
"""
import pytest

import octrans as oc
from octrans.solvers.ipopt import Ipopt
from octrans.transcriptions import HermiteSimpson, Trapezoidal

NODES = (50, 200, 800, 3200)
SCHEMES = {"trapezoidal": Trapezoidal, "hermite-simpson": HermiteSimpson}


@pytest.mark.parametrize("nodes", NODES)
@pytest.mark.parametrize("scheme", list(SCHEMES))
def test_build(benchmark, scheme, nodes):
    """Compile the problem and transcribe it into an NLP (with its derivative functions)."""
    benchmark.group = f"build-{scheme}"
    problem = oc.problem("brachistochrone")

    def build():
        nlp = SCHEMES[scheme](nodes=nodes).transcribe(problem.compile())
        nlp.functions  # noqa: B018 - gradient, Jacobian and Hessian of the Lagrangian
        return nlp

    nlp = benchmark(build)
    benchmark.extra_info.update(variables=nlp.n, constraints=nlp.m)


@pytest.mark.parametrize("nodes", NODES)
@pytest.mark.parametrize("scheme", list(SCHEMES))
def test_ipopt_solve(benchmark, scheme, nodes):
    benchmark.group = f"ipopt-{scheme}"
    problem = oc.problem("brachistochrone")
    sol = benchmark.pedantic(oc.solve, args=(problem, scheme), kwargs={"nodes": nodes, "solver": Ipopt()},
                             rounds=3 if nodes < 3200 else 1, iterations=1)
    assert sol.success
    benchmark.extra_info.update(iterations=sol.stats["iterations"], objective=sol.objective,
                                solve_time=sol.stats["solve_time"], transcribe_time=sol.stats["transcribe_time"])
