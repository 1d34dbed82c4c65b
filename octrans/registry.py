"""Registries of transcriptions, solvers, problems and commands: built-ins plus entry points.

Entry-point groups ``octrans.transcriptions``, ``octrans.solvers``, ``octrans.problems`` and
``octrans.commands`` are discovered once and cached (cf. xarray's ``backends/plugins.py``).
A plugin that fails to load warns with a ``RuntimeWarning`` and does not break the others.
The core ships the schemes and solvers; every problem and every plugin command comes from an
entry point (the problem plugins in ``plugins/`` register theirs in ``pyproject.toml``).
"""
from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from importlib.metadata import entry_points
from typing import Any

from .errors import UnknownNameError

GROUPS = {
    "transcription": "octrans.transcriptions",
    "solver": "octrans.solvers",
    "problem": "octrans.problems",
    "command": "octrans.commands",
}

BUILTIN: dict[str, dict[str, str]] = {
    "transcription": {
        "trapezoidal": "octrans.transcriptions.trapezoidal:Trapezoidal",
        "hermite-simpson": "octrans.transcriptions.hermite_simpson:HermiteSimpson",
        "hermite-simpson-separated": "octrans.transcriptions.hermite_simpson:HermiteSimpsonSeparated",
        "lgr": "octrans.transcriptions.pseudospectral:LGR",
        "lgl": "octrans.transcriptions.pseudospectral:LGL",
        "lg": "octrans.transcriptions.pseudospectral:LG",
    },
    "solver": {
        "ipopt": "octrans.solvers.ipopt:Ipopt",
        "sqp": "octrans.solvers.sqp:SQP",
    },
    "problem": {},
    "command": {},
}


@dataclass(frozen=True)
class Command:
    """A plugin's ``octrans`` subcommand, registered under the ``octrans.commands`` entry points.

    ``add_arguments(parser)`` declares its arguments on an ``argparse`` parser; ``run(args)``
    carries it out and returns the exit code.  The entry point's name is the command's name.
    """

    help: str
    add_arguments: Callable[[Any], None]
    run: Callable[[Any], int]


def _load_target(target: str) -> Any:
    module, _, attr = target.partition(":")
    obj = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


@cache
def _table(kind: str) -> dict[str, Callable[[], Any]]:
    """name -> loader, built-ins first, then entry points (which may add names)."""
    table: dict[str, Callable[[], Any]] = {name: (lambda t=t: _load_target(t)) for name, t in BUILTIN[kind].items()}
    try:
        eps = entry_points(group=GROUPS[kind])
    except Exception as exc:  # noqa: BLE001 - a broken environment must not break octrans
        warnings.warn(f"could not read entry points {GROUPS[kind]!r}: {exc}", RuntimeWarning, stacklevel=2)
        eps = []
    for ep in eps:
        if ep.name in BUILTIN[kind] and ep.value == BUILTIN[kind][ep.name]:
            continue
        table[ep.name] = ep.load
    return table


@cache
def _load(kind: str, name: str) -> Any:
    return _table(kind)[name]()


def available(kind: str) -> list[str]:
    """Names registered for ``kind`` whose plugin loads (broken ones warn and are left out)."""
    names = []
    for name in _table(kind):
        try:
            _load(kind, name)
        except Exception as exc:  # noqa: BLE001
            warnings.warn(f"octrans {kind} plugin {name!r} failed to load: {exc}", RuntimeWarning, stacklevel=2)
            continue
        names.append(name)
    return sorted(names)


def lookup(kind: str, name: str) -> Any:
    """The class (transcription, solver), factory (problem) or :class:`Command` registered as ``name``."""
    table = _table(kind)
    if not isinstance(name, str) or name not in table:
        raise UnknownNameError(kind, str(name), available(kind))
    try:
        return _load(kind, name)
    except Exception as exc:
        raise UnknownNameError(kind, f"{name} (its plugin failed to load: {exc})", available(kind)) from exc


def clear_cache() -> None:
    _table.cache_clear()
    _load.cache_clear()
