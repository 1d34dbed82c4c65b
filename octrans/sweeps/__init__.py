"""Parameter sweeps and comparison grids: ``oc.sweep`` and ``octrans sweep``.

A grid over a registered problem's parameters and the solve's settings (scheme, solver,
mesh, ``tolerance=``), one solve per cell, run here, in local processes or on Dask
distributed; each row is written to the output folder as it finishes, and a second run into
the same folder runs only what is missing.  See ``docs/sweeps.md``.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .. import registry
from ..errors import DefinitionError
from .cell import DEFAULT_SOLVER
from .executors import SweepError, backend
from .grid import SOLVE_AXES, Cell, Grid, parse_axis, parse_values
from .run import SweepResult, execute
from .store import ResultStore

DEFAULT_OUT = "octrans-output/sweep"


def sweep(problem: str, axes: Mapping[str, Sequence] | None = None, *, fixed: Mapping[str, Any] | None = None,
          out: str | Path = DEFAULT_OUT, chain: str | None = None, jobs: int = 1, dask: str | None = None,
          scheduler: str | None = None, time_limit: float | None = None, verify: bool = True,
          restart: bool = False, progress: bool = True, **more_fixed: Any) -> SweepResult:
    """Solve ``problem`` on every combination of ``axes``; return the table of rows.

    Parameters
    ----------
    problem : str
        A registered problem's name (``oc.problems()``).
    axes : dict
        Name -> values, for any of the problem's parameters and ``transcription``, ``solver``,
        ``nodes``, ``segments``, ``degree``, ``tolerance``; e.g.
        ``{"current_max": [3.0, 3.5, 4.0], "maneuver": ["boost", "deboost"]}``.
    fixed, **more_fixed
        Values for every cell (``transcription="lgr"``, ``nodes=100``, ``librations=True``), as a
        dict or as keywords (the dict for a parameter named like one of sweep's own arguments).
    out : path
        The folder of rows (``cells/``), solutions (``solutions/``) and ``results.csv``.  Cells
        already finished there are not run again.
    chain : str, optional
        An ordered axis along which each solve starts from its neighbour's solution
        (continuation); each line of the chain is one task, so it stays on one worker.  Measured
        on the tether's current bound it is not faster and can end in another local optimum
        (docs/sweeps.md): use it where a benchmark says it pays.
    jobs : int
        Local processes (default 1: in this process).
    dask, scheduler : str, optional
        ``dask="local:N"`` starts a Dask ``LocalCluster`` of N workers; ``scheduler="tcp://HOST:8786"``
        runs on that cluster.  Both need the ``distributed`` extra.
    time_limit : float, optional
        Seconds per solve, passed to the solver's own limit (IPOPT ``max_wall_time``, the
        SQP's ``time_limit``); a cell that hits it is a row with status ``time_limit``.  With
        ``tolerance=`` it holds for each mesh's solve.
    restart : bool
        Forget the rows already in ``out`` (after every argument is checked) and run every cell.
    verify : bool
        Check each solution with ``sol.verify()`` (propagation and constraints between the nodes)
        and put its figures in the row; about as long as the solve itself.
    progress : bool
        Draw a progress bar and print a summary.
    """
    both = sorted(set(fixed or {}) & set(more_fixed))
    if both:
        raise DefinitionError(f"{both[0]!r} is given both in fixed= and as a keyword")
    grid = Grid(problem, axes, {**(fixed or {}), **more_fixed})
    _check_time_limit(time_limit, grid)
    if chain is not None and chain not in grid.axes:
        raise SweepError(f"chain={chain!r} is not an axis of the sweep; its axes: {', '.join(grid.axes) or '(none)'}")
    run_on = backend(jobs=jobs, dask=dask, scheduler=scheduler)
    store = ResultStore(out)
    store.remove_stale_temporaries()
    if restart:
        store.clear()
    try:
        result = execute(grid, store, run_on, chain=chain, time_limit=time_limit, verify=verify,
                         quiet=not progress)
    finally:
        run_on.close()
    if progress:
        print(result.summary(), flush=True)
    return result


def _check_time_limit(time_limit, grid: Grid) -> None:
    if time_limit is None:
        return
    if isinstance(time_limit, bool) or not isinstance(time_limit, int | float) or not time_limit > 0:
        raise SweepError(f"time_limit must be a positive number of seconds, got {time_limit!r}")
    solvers = grid.axes.get("solver", (grid.fixed.get("solver", DEFAULT_SOLVER),))
    for name in solvers:
        if getattr(registry.lookup("solver", name), "time_limit_option", None) is None:
            raise SweepError(f"solver {name!r} has no time limit option (NLPSolver.time_limit_option), so "
                             "time_limit= cannot be applied to its cells")


__all__ = [
    "SOLVE_AXES",
    "Cell",
    "Grid",
    "ResultStore",
    "SweepError",
    "SweepResult",
    "parse_axis",
    "parse_values",
    "sweep",
]
