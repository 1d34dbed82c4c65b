"""Mesh refinement to 1e-6 on the bang-bang problems of the suite, with the switches placed where
the switching function puts them (the default) and with their times free (``free_switches=True``).

``pytest benchmarks/test_bench_refinement.py --benchmark-only --benchmark-group-by=param:name``
puts the two side by side per problem and scheme; ``extra_info`` carries the relative error
against ``octrans_textbook.suite.SUITE``, the meshes, the final points and the status.
"""
import pytest
from octrans_textbook.suite import relative_error

import octrans as oc

PROBLEMS = ["double-integrator", "rocket-car", "free-flying-robot"]
LOCAL = ["trapezoidal", "hermite-simpson", "hermite-simpson-separated"]


@pytest.mark.parametrize("free", [False, True], ids=["placed", "free"])
@pytest.mark.parametrize("scheme", LOCAL)
@pytest.mark.parametrize("name", PROBLEMS)
def test_refinement_switches(benchmark, name, scheme, free):
    if name == "free-flying-robot" and scheme == "trapezoidal":
        pytest.skip("needs 5000-7500 trapezoidal nodes and 6 minutes (docs/refinement.md)")
    benchmark.group = f"refine-{name}-{scheme}"
    problem = oc.problem(name)
    sol = benchmark.pedantic(oc.solve, args=(problem, scheme), kwargs={"tolerance": 1e-6, "free_switches": free},
                             rounds=1, iterations=1)
    benchmark.extra_info.update(status=sol.status.value, error=relative_error(name, sol.objective),
                                meshes=len(sol.mesh_history), points=int(sol.t.size))
