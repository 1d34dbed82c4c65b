"""The sweep's loop: tasks to an executor, rows to the folder as they finish."""
from __future__ import annotations

import time
from collections import deque
from concurrent.futures import FIRST_COMPLETED, BrokenExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .cell import CellOptions, run_cells
from .executors import Backend
from .grid import Cell, Grid
from .progress import Progress
from .store import ResultStore, markdown_table, table_columns


def failed(row: dict[str, Any]) -> bool:
    """A cell that raised (status ``error``), was lost with its worker (``lost``) or whose solve
    did not succeed."""
    return not row.get("success")


@dataclass
class SweepResult:
    """The rows of a finished sweep, in grid order, and where they are on disk."""

    problem: str
    folder: Path
    cells: list[Cell]
    rows: list[dict[str, Any]]
    ran: int
    skipped: int
    wall_time: float
    backend: str
    axes: dict[str, tuple] = field(default_factory=dict)

    @property
    def failed(self) -> list[dict[str, Any]]:
        return [r for r in self.rows if failed(r)]

    def solution(self, row: dict[str, Any] | int):
        """The saved solution of a row (or of the row at that index)."""
        row = self.rows[row] if isinstance(row, int) else row
        return ResultStore(self.folder).solution(row["key"])

    def plot(self, path: str | Path, *, value: str | None = None, x: str | None = None, y: str | None = None) -> Path:
        """Draw ``value`` against ``x`` (lines per combination of the other axes), or a heat map over
        ``x`` and ``y``, failed cells crossed out (:func:`octrans.sweeps.plot.plot_sweep`)."""
        from .plot import plot_sweep

        return plot_sweep(self, path, value=value, x=x, y=y)

    def table(self) -> str:
        """The rows as a Markdown table."""
        return markdown_table(self.rows, table_columns(self.cells, self.rows))

    def summary(self) -> str:
        n_fail = len(self.failed)
        return (f"{len(self.rows)} cells: {len(self.rows) - n_fail} solved, {n_fail} failed; ran {self.ran}, "
                f"{self.skipped} already in {self.folder}; {self.wall_time:.1f} s on {self.backend}")


def tasks(cells: list[Cell], grid: Grid, chain: str | None) -> list[list[Cell]]:
    """One task per cell, or with ``chain`` one per line along that axis (in the axis' order)."""
    if chain is None:
        return [[c] for c in cells]
    order = {repr(v): k for k, v in enumerate(grid.axes[chain])}
    lines: dict[tuple, list[Cell]] = {}
    for c in cells:
        rest = tuple((k, repr(v)) for k, v in c.values.items() if k != chain)
        lines.setdefault(rest, []).append(c)
    return [sorted(line, key=lambda c: order[repr(c.values[chain])]) for line in lines.values()]


def _lost_rows(task: list[Cell], exc: BaseException) -> dict[str, dict[str, Any]]:
    """Rows for cells whose task itself failed (a worker died too often, a broken pool): shown in
    this run's table with status ``lost``, but not written to ``cells/``, so a re-run retries them."""
    return {c.key: {"key": c.key, **c.values, "status": "lost", "success": False,
                    "exception": f"{type(exc).__name__}: {exc}"} for c in task}


def _fill(queue: deque, running: dict, backend: Backend, options: CellOptions, finished: dict) -> None:
    """Submit tasks until every slot is busy; if the pool is broken, what is left is lost."""
    while queue and len(running) < backend.slots:
        task = queue.popleft()
        try:
            running[backend.executor.submit(run_cells, task, options)] = task
        except BrokenExecutor as exc:
            for t in (task, *queue):
                finished.update(_lost_rows(t, exc))
            queue.clear()


def _collect(fut, task: list[Cell], store: ResultStore, finished: dict) -> tuple[int, int]:
    """Write a finished task's rows (or record its cells as lost); return (cells, failed)."""
    try:
        results = fut.result()
    except Exception as exc:  # noqa: BLE001 - recorded per cell, the sweep goes on
        finished.update(_lost_rows(task, exc))
        return len(task), len(task)
    for result in results:
        finished[result.key] = store.write(result)
    return len(results), sum(failed(r.row) for r in results)


def execute(grid: Grid, store: ResultStore, backend: Backend, *, chain: str | None = None,
            time_limit: float | None = None, verify: bool = True, quiet: bool = False) -> SweepResult:
    """Run the grid's unfinished cells on ``backend``; rows go to ``store`` as they finish."""
    t0 = time.perf_counter()
    cells = grid.cells()
    finished = store.rows(cells)
    todo = [c for c in cells if c.key not in finished]
    queue = deque(tasks(todo, grid, chain))
    progress = Progress(len(todo), f"{grid.problem} sweep", quiet)
    options = CellOptions(time_limit=time_limit, warm=chain is not None, verify=verify)
    running: dict = {}
    try:
        while queue or running:
            _fill(queue, running, backend, options, finished)
            progress.update(running=len(running))
            if not running:
                break
            done, _ = wait(list(running), return_when=FIRST_COMPLETED)
            for fut in done:
                n, n_failed = _collect(fut, running.pop(fut), store, finished)
                store.write_tables(cells, finished)
                progress.update(finished=n, failed=n_failed, running=len(running))
    finally:
        progress.close()
        rows = store.write_tables(cells, finished, markdown=True)
    return SweepResult(grid.problem, store.folder, cells, rows, ran=len(todo), skipped=len(cells) - len(todo),
                       wall_time=time.perf_counter() - t0, backend=backend.description, axes=dict(grid.axes))
