"""A sweep's grid: axes of values over a problem's parameters and the solve's settings.

An axis is a name and its values.  A problem parameter (any argument of the registered
problem's factory) or one of :data:`SOLVE_AXES` (the scheme, solver, mesh or ``tolerance=``)
may be swept.  On the command line the values are written

- ``START:STOP:COUNT`` — ``COUNT`` evenly spaced values, both ends included
  (``current_max=3.0:4.0:11``); ``START:STOP:COUNT:log`` spaces them geometrically
  (``tolerance=1e-4:1e-8:5:log``);
- ``A,B,C`` — a list, each item a Python literal (``librations=True,False``, ``nodes=20,40``)
  or, failing that, a string (``maneuver=boost,deboost``).
"""
from __future__ import annotations

import ast
import hashlib
import inspect
import itertools
import json
import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import registry
from ..errors import DefinitionError, DefinitionTypeError

#: axes that set the solve rather than the problem
SOLVE_AXES = ("transcription", "solver", "nodes", "segments", "degree", "tolerance")

#: the short hash that makes a cell's file name unique (hex digits of SHA-1 of its settings)
KEY_DIGITS = 12
#: significant digits a number keeps in a cell's key and in a range's values, so that 2 and 2.0,
#: or a log range's 9.999999999999999e-06 and a typed 1e-5, are the same cell
KEY_SIGNIFICANT = 12


def _literal(text: str) -> Any:
    text = text.strip()
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def _split_items(text: str) -> list[str]:
    """Split at commas that are not inside brackets: ``(1,2),(3,4)`` is two items."""
    items, depth, start = [], 0, 0
    for k, ch in enumerate(text):
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        elif ch == "," and depth == 0:
            items.append(text[start:k])
            start = k + 1
    items.append(text[start:])
    return [item for item in (i.strip() for i in items) if item]


def parse_values(name: str, text: str) -> tuple:
    """The values an axis ``name`` takes, from its command-line text (module docstring)."""
    if not isinstance(text, str) or not text.strip():
        raise DefinitionError(f"--param {name}= needs values, e.g. {name}=1,2,3 or {name}=0.0:1.0:5")
    parts = text.split(":")
    if len(parts) in (3, 4) and "," not in text:
        return _range(name, text, parts)
    return tuple(_literal(item) for item in _split_items(text))


def _range(name: str, text: str, parts: list[str]) -> tuple:
    start, stop, count = (_literal(p) for p in parts[:3])
    spacing = parts[3].strip() if len(parts) == 4 else "linear"
    real = all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in (start, stop))
    if not real or isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise DefinitionError(f"--param {name}={text}: a range is START:STOP:COUNT with numbers START, STOP "
                              f"and an integer COUNT >= 1 (optionally :log), e.g. {name}=3.0:4.0:11")
    if spacing == "log":
        if start <= 0 or stop <= 0:
            raise DefinitionError(f"--param {name}={text}: a :log range needs positive ends")
        values = np.geomspace(start, stop, count)
    elif spacing == "linear":
        values = np.linspace(start, stop, count)
    else:
        raise DefinitionError(f"--param {name}={text}: the fourth field of a range may only be 'log', got {spacing!r}")
    if isinstance(start, int) and isinstance(stop, int) and np.allclose(values, np.round(values)):
        return tuple(round(float(v)) for v in values)  # an int with numpy 1.x too
    return tuple(_rounded(float(v)) for v in values)


def _rounded(value: float) -> float:
    return float(f"{value:.{KEY_SIGNIFICANT}g}")


def _key_value(value: Any) -> Any:
    """A value as a cell's key sees it: every real number a float of :data:`KEY_SIGNIFICANT` digits."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, numbers.Real):
        return _rounded(float(value))
    if isinstance(value, (tuple, list)):
        return [_key_value(v) for v in value]
    return repr(value)


def parse_axis(text: str) -> tuple[str, tuple]:
    """``NAME=VALUES`` -> ``(name, values)``."""
    if not isinstance(text, str) or "=" not in text:
        raise DefinitionError(f"--param takes NAME=VALUES (e.g. current_max=3.0:4.0:11), got {text!r}")
    name, values = text.split("=", 1)
    name = name.strip()
    return name, parse_values(name, values)


def _plain(value: Any) -> Any:
    """A value with numpy scalars turned into Python numbers (tuples stay tuples: hashable)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (tuple, list)):
        return type(value)(_plain(v) for v in value)
    return value


@dataclass(frozen=True)
class Cell:
    """One solve of a sweep: the problem's parameters and the solve's settings."""

    problem: str
    params: tuple[tuple[str, Any], ...]
    settings: tuple[tuple[str, Any], ...]

    @property
    def key(self) -> str:
        """A file-name-safe id, the same for the same problem, parameters and settings in any
        order, swept or fixed (numbers compared to :data:`KEY_SIGNIFICANT` digits).  A value left
        at the factory's default and the same value given are different cells."""
        values = sorted((k, _key_value(v)) for k, v in (*self.params, *self.settings))
        blob = json.dumps([self.problem, values])
        return f"{self.problem}-{hashlib.sha1(blob.encode()).hexdigest()[:KEY_DIGITS]}"

    @property
    def values(self) -> dict[str, Any]:
        """Every parameter and setting of the cell by name."""
        return {**dict(self.params), **dict(self.settings)}


class Grid:
    """The Cartesian product of ``axes`` over ``problem``, with ``fixed`` values for the rest.

    ``axes`` and ``fixed`` map a problem parameter or a :data:`SOLVE_AXES` name to its values
    (a sequence) or value.  Everything is checked here, before anything runs: the problem
    is registered, every name is one of its parameters or a solve axis, the scheme and solver
    exist, meshes are integers and tolerances positive numbers.
    """

    def __init__(self, problem: str, axes: Mapping[str, Sequence] | None = None,
                 fixed: Mapping[str, Any] | None = None):
        if not isinstance(problem, str):
            raise DefinitionTypeError(f"sweep() takes a registered problem's name, got {type(problem).__name__}")
        factory = registry.lookup("problem", problem)
        self.problem = problem
        self.axes: dict[str, tuple] = {}
        for name, values in (axes or {}).items():
            if isinstance(values, (str, bytes)) or not isinstance(values, Sequence | np.ndarray):
                raise DefinitionTypeError(f"axis {name!r} needs a sequence of values, got {values!r}")
            if len(values) == 0:
                raise DefinitionError(f"axis {name!r} has no values")
            values = tuple(_plain(v) for v in values)
            keys = [json.dumps(_key_value(v)) for v in values]
            if len(set(keys)) < len(keys):
                raise DefinitionError(f"axis {name!r} repeats a value: {list(values)}")
            self.axes[name] = values
        self.fixed = {k: _plain(v) for k, v in (fixed or {}).items()}
        both = sorted(set(self.axes) & set(self.fixed))
        if both:
            raise DefinitionError(f"{both[0]!r} is given both as an axis and as a fixed value")
        self._check_names(factory)
        for name in SOLVE_AXES:
            for value in self.axes.get(name, ()) + ((self.fixed[name],) if name in self.fixed else ()):
                _check_setting(name, value)

    def _check_names(self, factory) -> None:
        try:
            sig = inspect.signature(factory)
        except (TypeError, ValueError):
            return
        if any(p.kind == p.VAR_KEYWORD for p in sig.parameters.values()):
            return
        accepted = [*sig.parameters, *SOLVE_AXES]
        for name in [*self.axes, *self.fixed]:
            if name not in accepted:
                raise DefinitionError(f"problem {self.problem!r} has no parameter {name!r}; a sweep may vary "
                                      f"{', '.join(sig.parameters) or '(no parameters)'} and {', '.join(SOLVE_AXES)}")

    def __len__(self) -> int:
        return math.prod(len(v) for v in self.axes.values())

    def cells(self) -> list[Cell]:
        """Every cell, the last axis varying fastest."""
        names = list(self.axes)
        out = []
        for combo in itertools.product(*self.axes.values()):
            values = {**self.fixed, **dict(zip(names, combo))}
            params = tuple((k, v) for k, v in values.items() if k not in SOLVE_AXES)
            settings = tuple((k, values[k]) for k in SOLVE_AXES if k in values)
            out.append(Cell(self.problem, params, settings))
        return out


def _check_setting(name: str, value: Any) -> None:
    if name in ("transcription", "solver"):
        registry.lookup(name, value)
    elif name in ("nodes", "segments", "degree"):
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 1:
            raise DefinitionError(f"{name} must be a positive integer, got {value!r}")
    elif name == "tolerance" and value is not None and (isinstance(value, bool) or not isinstance(value, numbers.Real)
                                                         or not math.isfinite(value) or value <= 0):
        raise DefinitionError(f"tolerance must be a positive number (or None: no refinement), got {value!r}")
