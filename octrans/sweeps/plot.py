"""Figures of a sweep: a value against one axis (a line per combination of the others), or a
heat map over two axes; failed cells are marked with a red cross."""
from __future__ import annotations

import numbers
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DefinitionError
from .run import SweepResult, failed


def _numeric(values: Sequence) -> bool:
    return all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in values)


def _value(row: dict[str, Any], value: str) -> float:
    try:
        return float(row.get(value))
    except (TypeError, ValueError):
        return float("nan")


def choose_axes(result: SweepResult, x: str | None, y: str | None) -> tuple[str, str | None]:
    """``x``: the given axis or the first numeric one with several values; ``y`` only if given."""
    varying = [k for k, v in result.axes.items() if len(v) > 1]
    if x is None:
        numeric = [k for k in varying if _numeric(result.axes[k])]
        if not (numeric or varying):
            raise DefinitionError("a sweep figure needs an axis with more than one value")
        x = (numeric or varying)[0]
    for name in (x, y):
        if name is not None and name not in result.axes:
            raise DefinitionError(f"{name!r} is not an axis of this sweep; its axes: {', '.join(result.axes)}")
    return x, y


def default_value(result: SweepResult) -> str:
    """The problem's first report value (its headline figure, e.g. the tether's Δa), else the objective."""
    for row in result.rows:
        for key in row:
            if key.startswith("report."):
                return key
    return "objective"


def plot_sweep(result: SweepResult, path: str | Path, *, value: str | None = None, x: str | None = None,
               y: str | None = None) -> Path:
    """Draw ``value`` (a column: ``objective``, ``report.delta_a_km``, ...) and save to ``path``."""
    from ..plotting import _pyplot

    value = value or default_value(result)
    if not any(value in r for r in result.rows):
        columns = sorted({k for r in result.rows for k in r})
        raise DefinitionError(f"the sweep has no column {value!r}; it has: {', '.join(columns)}")
    x, y = choose_axes(result, x, y)
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    if y is None:
        _lines(ax, result, value, x)
    else:
        _heat_map(fig, ax, result, value, x, y)
    ax.set_title(f"{result.problem}: {value}", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _lines(ax, result: SweepResult, value: str, x: str) -> None:
    others = [k for k, v in result.axes.items() if k != x and len(v) > 1]
    lines: dict[tuple, list[dict]] = {}
    for row in result.rows:
        lines.setdefault(tuple((k, row.get(k)) for k in others), []).append(row)
    numeric = _numeric(result.axes[x])
    position = (lambda v: v) if numeric else {v: k for k, v in enumerate(result.axes[x])}.get
    marked = False
    for label, rows in lines.items():
        good = [r for r in rows if not failed(r)]
        ax.plot([position(r[x]) for r in good], [_value(r, value) for r in good], "o-", ms=3, lw=1.2,
                label=", ".join(f"{k}={v}" for k, v in label) or None)
        for r in (r for r in rows if failed(r)):
            v = _value(r, value)
            style = {"color": "red", "marker": "x", "ms": 8, "mew": 2, "ls": "none",
                     "label": None if marked else "failed"}
            if np.isfinite(v):
                ax.plot(position(r[x]), v, **style)
            else:  # no value: the cross sits on the x axis
                ax.plot(position(r[x]), 0.02, transform=ax.get_xaxis_transform(), **style)
            marked = True
    if not numeric:
        ax.set_xticks(range(len(result.axes[x])), [str(v) for v in result.axes[x]])
    ax.set_xlabel(x)
    ax.set_ylabel(value)
    ax.grid(alpha=0.3)
    if any(label for label in lines) or marked:
        ax.legend(fontsize=7)


def _heat_map(fig, ax, result: SweepResult, value: str, x: str, y: str) -> None:
    extra = [k for k, v in result.axes.items() if k not in (x, y) and len(v) > 1]
    if extra:
        raise DefinitionError(f"a heat map over {x!r} and {y!r} needs the other axes fixed; {extra[0]!r} varies")
    xs, ys = list(result.axes[x]), list(result.axes[y])
    grid = np.full((len(ys), len(xs)), np.nan)
    bad = []
    for row in result.rows:
        i, j = ys.index(row[y]), xs.index(row[x])
        if failed(row):
            bad.append((j, i))
        else:
            grid[i, j] = _value(row, value)
    mesh = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=value)
    if bad:
        ax.plot(*zip(*bad), "x", color="red", ms=10, mew=2, label="failed")
        ax.legend(fontsize=7)
    ax.set_xticks(range(len(xs)), [f"{v:g}" if isinstance(v, float) else str(v) for v in xs], fontsize=7)
    ax.set_yticks(range(len(ys)), [f"{v:g}" if isinstance(v, float) else str(v) for v in ys], fontsize=7)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
