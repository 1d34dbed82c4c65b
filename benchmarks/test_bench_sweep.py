"""Sweeps (issue 17): a 12-cell grid on 2 Dask workers against 1, and a warm-started chain
along the current bound against cold cells.

Run with ``pytest benchmarks/test_bench_sweep.py --benchmark-only --benchmark-group-by=group``.
The grid is the tutorial's (docs/sweeps.md): the tether's Δa for current bounds 2, 3, 4 A,
boost and deboost, rigid and librating, Hermite–Simpson on ``GRID_NODES`` nodes.  The chain is
the rigid boost at 400 nodes (the paper's mesh) over ``CHAIN_CURRENTS``.  Each run starts in
an empty folder (a sweep skips what its folder holds); the clusters start outside the timing.
"""
import itertools

import numpy as np
import pytest

import octrans as oc

distributed = pytest.importorskip("distributed")

GRID = {"current_max": [2.0, 3.0, 4.0], "maneuver": ["boost", "deboost"], "librations": [False, True]}
GRID_NODES = 100
CHAIN_CURRENTS = list(np.linspace(2.0, 4.0, 9))
CHAIN_NODES = 400
_run = itertools.count()


@pytest.fixture(scope="module", params=[1, 2], ids=["1-worker", "2-workers"])
def cluster(request):
    with distributed.LocalCluster(n_workers=request.param, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as c:
        yield request.param, c


def test_grid_on_dask(benchmark, cluster, tmp_path):
    workers, c = cluster
    benchmark.group = "sweep-12-cells-dask"

    def run():
        return oc.sweep("tether", GRID, nodes=GRID_NODES, out=tmp_path / f"run-{next(_run)}",
                        scheduler=c.scheduler_address, progress=False)

    result = benchmark.pedantic(run, rounds=2, iterations=1)
    assert len(result.rows) == 12 and not result.failed
    benchmark.extra_info.update(workers=workers, cell_time_sum=sum(r["cell_time"] for r in result.rows))


@pytest.mark.parametrize("warm", [False, True], ids=["cold", "chain"])
def test_chain_against_cold(benchmark, warm, tmp_path):
    benchmark.group = "sweep-current-chain"

    def run():
        return oc.sweep("tether", {"current_max": CHAIN_CURRENTS}, nodes=CHAIN_NODES, chain="current_max" if warm
                        else None, out=tmp_path / f"run-{next(_run)}", progress=False)

    result = benchmark.pedantic(run, rounds=1, iterations=1)
    assert not result.failed
    benchmark.extra_info.update(iterations=sum(r["iterations"] for r in result.rows),
                                solve_time=sum(r["solve_time"] for r in result.rows),
                                delta_a_km=[round(r["report.delta_a_km"], 3) for r in result.rows])
