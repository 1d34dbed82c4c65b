"""Every scheme on every problem of the published-problem suite, IPOPT, one round each.

``pytest benchmarks/test_bench_suite.py --benchmark-only --benchmark-group-by=param:name``
puts the six schemes side by side per problem; ``extra_info`` carries the relative error
against ``octrans_textbook.suite.SUITE``, the iterations, the status and the propagation
check.  Meshes as in ``benchmarks/suite_table.py`` (200 nodes; 40 segments of degree 5).
A failed solve is recorded (``status``), not asserted: the table is what is being measured.
"""
import math
import sys
from pathlib import Path

import pytest
from octrans_textbook.suite import SUITE, relative_error

import octrans as oc

sys.path.insert(0, str(Path(__file__).resolve().parent))
from suite_table import SCHEMES, mesh

TIME_LIMIT = 60.0  # IPOPT max_cpu_time per solve [s]


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("name", list(SUITE))
def test_suite(benchmark, name, scheme):
    benchmark.group = f"suite-{name}"
    problem = oc.problem(name)
    kw = mesh(scheme)
    sol = benchmark.pedantic(oc.solve, args=(problem, scheme),
                             kwargs={"solver": "ipopt", "solver_options": {"max_cpu_time": TIME_LIMIT}, **kw},
                             rounds=1, iterations=1)
    rel = relative_error(name, sol.objective) if math.isfinite(sol.objective) else math.nan
    try:
        verify = sol.verify().max_error
    except Exception:  # noqa: BLE001 - a failed check is recorded as NaN
        verify = math.nan
    benchmark.extra_info.update(
        kind=SUITE[name]["kind"], reference=SUITE[name]["reference"], objective=sol.objective,
        rel_error=rel, iterations=sol.stats["iterations"], status=str(getattr(sol.status, "value", sol.status)),
        success=sol.success, verify_max_error=verify, variables=sol.stats["variables"], **kw)
