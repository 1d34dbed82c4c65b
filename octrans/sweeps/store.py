"""A sweep's folder: one file per finished cell, the table, and the solutions.

Layout of ``out/``::

    cells/<key>.json       the row of each finished cell (written atomically)
    solutions/<key>.npz    its solution (octrans' solution format, :mod:`octrans.io`)
    results.csv            every finished row in grid order, rewritten as cells finish
    results.md             the same as a Markdown table, at the end

Every file is written to a temporary name in the same folder and then renamed over the
final one (``os.replace``, atomic on POSIX), so a killed process leaves whole files only, and
perhaps a temporary ``.<name>.<pid>.<random>.tmp`` that the next run into the folder deletes
(:meth:`ResultStore.remove_stale_temporaries`).  A cell whose ``cells/<key>.json`` exists is
done: a second run into the same folder skips it.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

from .cell import CellResult
from .grid import Cell

#: columns that lead the table, in this order, when present (the cell's values come first)
LEADING = ("status", "objective", "relative_error", "iterations", "points", "cell_time", "solve_time",
           "propagation_error", "objective_error", "constraint_violation", "verified", "error_estimate", "meshes")
#: columns left out of the Markdown table (they stay in results.csv and cells/*.json)
MARKDOWN_HIDDEN = ("key", "host", "pid", "message", "traceback", "verify_error", "report_error", "transcribe_time",
                   "success", "warm_start",
                   "chain_position", "hamiltonian_spread", "known_optimum", "solution_error", "wall_time",
                   "evaluation_time", "variables", "constraints")


def _atomic_write(path: Path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _writer_alive(tmp: Path) -> bool:
    """Whether the process that named the temporary ``tmp`` (``.<name>.<pid>.<random>.tmp``) runs."""
    parts = tmp.name[:-len(".tmp")].split(".")
    if len(parts) < 3 or not parts[-2].isdigit():
        return False  # not a name of ours with a pid: no writer to wait for
    pid = int(parts[-2])
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's process
    return True


def _json_value(value: Any) -> Any:
    """A value JSON can hold: arrays as lists, numpy scalars as numbers, nan/inf as strings."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)  # JSON has no nan/inf; "nan" reads back through float()
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return _json_value(value.tolist())
    if isinstance(value, (list, tuple)):
        return [_json_value(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _json_value(v) for k, v in value.items()}
    return value


class ResultStore:
    """The folder of one sweep (module docstring)."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.cells_dir = self.folder / "cells"
        self.solutions_dir = self.folder / "solutions"
        self.cells_dir.mkdir(parents=True, exist_ok=True)

    def clear(self) -> None:
        """Forget every finished cell (``octrans sweep --restart``)."""
        for folder in (self.cells_dir, self.solutions_dir):
            for path in folder.glob("*"):
                path.unlink()

    def remove_stale_temporaries(self) -> list[Path]:
        """Delete the temporaries of writers that are gone (a run killed between writing a file
        and renaming it); those of a live process are left.  The paths deleted."""
        stale = [tmp for folder in (self.folder, self.cells_dir, self.solutions_dir)
                 for tmp in folder.glob(".*.tmp") if not _writer_alive(tmp)]
        for tmp in stale:
            tmp.unlink(missing_ok=True)
        return stale

    def done(self) -> set[str]:
        """Keys of the cells finished in this folder (by this run or an earlier one)."""
        return {p.stem for p in self.cells_dir.glob("*.json")}

    def read(self, key: str) -> dict[str, Any]:
        return json.loads((self.cells_dir / f"{key}.json").read_text())

    def write(self, result: CellResult) -> dict[str, Any]:
        """The solution first, then the row: a row on disk always has its solution beside it."""
        row = dict(result.row)
        if result.solution is not None:
            path = self.solutions_dir / f"{result.key}.npz"
            _atomic_write(path, result.solution)
            row["solution_file"] = str(Path("solutions") / path.name)
        text = json.dumps({k: _json_value(v) for k, v in row.items()}, indent=1, default=str)
        _atomic_write(self.cells_dir / f"{result.key}.json", text.encode())
        return json.loads(text)

    def solution(self, key: str):
        """The saved solution of cell ``key`` (a :class:`~octrans.solution.Solution`)."""
        from ..io import load

        return load(self.solutions_dir / f"{key}.npz")

    def rows(self, cells: list[Cell]) -> dict[str, dict[str, Any]]:
        """The finished rows among ``cells``, by key."""
        done = self.done()
        return {c.key: self.read(c.key) for c in cells if c.key in done}

    def write_tables(self, cells: list[Cell], finished: dict[str, dict[str, Any]],
                     markdown: bool = False) -> list[dict[str, Any]]:
        """``results.csv`` (and with ``markdown`` ``results.md``) of the ``finished`` rows, in grid order."""
        rows = [finished[c.key] for c in cells if c.key in finished]
        columns = table_columns(cells, rows)
        buf = io.StringIO()
        w = csv.DictWriter(buf, columns, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
        _atomic_write(self.folder / "results.csv", buf.getvalue().encode())
        if markdown:
            _atomic_write(self.folder / "results.md", markdown_table(rows, columns).encode())
        return rows


def table_columns(cells: list[Cell], rows: list[dict[str, Any]]) -> list[str]:
    """The cells' values, then :data:`LEADING`, report values, then everything else."""
    names = list(dict.fromkeys(k for c in cells[:1] for k in c.values))
    present = list(dict.fromkeys(k for r in rows for k in r))
    lead = [k for k in LEADING if k in present]
    reports = [k for k in present if k.startswith("report.")]
    rest = [k for k in present if k not in names and k not in lead and k not in reports]
    return [*names, *lead, *reports, *rest]


#: the widest text in a Markdown table cell; longer ones end in "..."
MARKDOWN_TEXT = 60


def _cell_text(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, str) and len(value) > MARKDOWN_TEXT:
        return value[:MARKDOWN_TEXT - 3] + "..."
    return "" if value is None else str(value).replace("|", "/")


def markdown_table(rows: list[dict[str, Any]], columns: list[str]) -> str:
    shown = [c for c in columns if c not in MARKDOWN_HIDDEN and c != "solution_file" and c != "traceback"]
    lines = ["| " + " | ".join(shown) + " |", "|" + "---|" * len(shown)]
    for r in rows:
        lines.append("| " + " | ".join(_cell_text(r.get(c)) for c in shown) + " |")
    return "\n".join(lines) + "\n"
