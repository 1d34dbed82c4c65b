"""Figures of solutions (matplotlib, headless)."""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _finish(plt, fig, path):
    """Lay out ``fig`` and, given a ``path``, save and close it."""
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


def plot_solution(solution, path=None, *, names: Sequence[str] | None = None, title: str | None = None,
                  dense: int = 400):
    """States and controls against time, one panel each; saved to ``path`` if given."""
    plt = _pyplot()
    names = list(names) if names is not None else list(solution.states) + list(solution.controls)
    ncols = 2 if len(names) > 3 else 1
    nrows = int(np.ceil(len(names) / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(6 * ncols, 2.2 * nrows + 0.6), sharex=True, squeeze=False)
    tt = np.linspace(solution.t0, solution.tf, dense)
    values = solution.interpolate(tt)
    for ax, name in zip(axes.flat, names):
        ax.plot(tt, values[name], lw=1.2)
        data = solution.states.get(name, solution.controls.get(name))
        ax.plot(solution.t, data, ".", ms=2.5)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(names):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("t")
    fig.suptitle(title or f"{solution.problem_name}: {solution.transcription}, objective {solution.objective:.8g}")
    return _finish(plt, fig, path)


def plot_refinement(solution, path=None):
    """Mesh density and error estimate per mesh of a refinement against time
    (``oc.solve(..., tolerance=)``): the interval boundaries of each mesh as ticks, and each
    mesh's estimate per interval as a step line; saved to ``path`` if given."""
    plt = _pyplot()
    history = solution.mesh_history
    if not history:
        raise ValueError("plot_refinement needs a solution of oc.solve(..., tolerance=): its mesh_history is empty")
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, len(history)))
    for i, (rec, c) in enumerate(zip(history, colors)):
        edges = np.asarray(rec.edges)
        top.plot(edges, np.full(edges.size, i + 1), "|", color=c, ms=8)
        err = np.maximum(np.asarray(rec.errors), 1e-17)
        bottom.step(edges, np.r_[err, err[-1:]], where="post", color=c, lw=1.1,
                    label=f"mesh {i + 1}: {rec.size} points, max {rec.max_error:.1e}")
    top.set_ylabel("mesh")
    top.set_yticks(range(1, len(history) + 1))
    top.set_title(f"{solution.problem_name}: {solution.transcription} refinement")
    bottom.set_yscale("log")
    bottom.set_ylabel("error estimate")
    bottom.set_xlabel("t")
    bottom.legend(fontsize=7, loc="best")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    return _finish(plt, fig, path)
