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
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
