"""Registries of transcriptions, solvers and problems: built-in tables plus entry points.

Entry-point groups ``octrans.transcriptions``, ``octrans.solvers`` and ``octrans.problems``
are discovered once and cached (cf. xarray's ``backends/plugins.py``).  A plugin that fails
to load warns with a ``RuntimeWarning`` and does not break the others.
"""
from __future__ import annotations

import importlib
import sys
import warnings
from collections.abc import Callable
from functools import cache
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any

from .errors import UnknownNameError

GROUPS = {
    "transcription": "octrans.transcriptions",
    "solver": "octrans.solvers",
    "problem": "octrans.problems",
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
    # The problem plugins ship in plugins/ and register by entry point; this table lets a
    # source checkout that was not pip-installed find them too.
    "problem": {
        "brachistochrone": "octrans_textbook:brachistochrone",
        "double-integrator": "octrans_textbook:double_integrator",
        "linear-quadratic": "octrans_textbook:linear_quadratic",
        "tether": "octrans_tether:tether",
    },
}

_PLUGIN_DIR = Path(__file__).resolve().parent.parent / "plugins"


def _load_target(target: str) -> Any:
    module, _, attr = target.partition(":")
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError:
        if _PLUGIN_DIR.is_dir() and str(_PLUGIN_DIR) not in sys.path:
            sys.path.append(str(_PLUGIN_DIR))
            mod = importlib.import_module(module)
        else:
            raise
    obj = mod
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
    """The class (transcription, solver) or factory (problem) registered as ``name``."""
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
