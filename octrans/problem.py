"""The problem builder: a continuous optimal control problem stated once, like the maths.

A :class:`Problem` collects states, controls, parameters, time, dynamics, constraints and
an objective as CasADi ``SX`` expressions, validates them, and compiles them into a
canonical :class:`OCP` of CasADi functions that every transcription consumes:

- dynamics        ``f(x, u, p, t) -> xdot``
- integrands      ``L(x, u, p, t) -> l`` (one row per :meth:`Problem.integral`)
- path            ``c(x, u, p, t)`` with bounds
- boundary        ``b(x0, xf, t0, tf, p, q)`` with bounds
- objective       ``J(x0, xf, t0, tf, p, q)`` (always to be *minimised*; ``sense`` records
  whether the user asked for a maximum)

where ``q`` holds the values of the integrals.
"""
from __future__ import annotations

import math
import numbers
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .errors import DefinitionError, DefinitionTypeError
from .guess import propagate

try:  # numpy functions on SX symbols (np.sin(theta)) keep returning SX, silently
    ca.GlobalOptions.setNumpyMode(-1)
except AttributeError:  # casadi < 3.8
    pass

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
INF = math.inf


# ----------------------------------------------------------------------------- helpers
def _number(value: Any, what: str, *, allow_inf: bool = False) -> float:
    """``value`` as a float, or a clear error naming ``what``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.ndarray)):
        raise DefinitionTypeError(f"{what} must be a real number, got {value!r}")
    arr = np.asarray(value, dtype=float)
    if arr.shape != ():
        raise DefinitionTypeError(f"{what} must be a scalar number, got an array of shape {arr.shape}")
    v = float(arr)
    if math.isnan(v):
        raise DefinitionError(f"{what} is NaN; a finite number is needed")
    if math.isinf(v) and not allow_inf:
        raise DefinitionError(f"{what} is {v}; a finite number is needed")
    return v


def _interval(value: Any, what: str) -> tuple[float, float]:
    """A ``(lower, upper)`` pair with ``None`` (or -inf/+inf) for an open side."""
    if value is None:
        return (-INF, INF)
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise DefinitionTypeError(
            f"{what} must be a (lower, upper) pair, with None for an open side; got {value!r}"
        )
    lo = -INF if value[0] is None else _number(value[0], f"lower {what}", allow_inf=True)
    hi = INF if value[1] is None else _number(value[1], f"upper {what}", allow_inf=True)
    if lo == INF or hi == -INF:
        raise DefinitionError(f"{what} {value!r} excludes every value")
    if lo > hi:
        raise DefinitionError(f"{what} has lower {lo} > upper {hi}")
    return (lo, hi)


def _endpoint(value: Any, what: str) -> tuple[float, float]:
    """A boundary value: a number fixes it, a pair bounds it, None leaves it free."""
    if value is None:
        return (-INF, INF)
    if isinstance(value, (tuple, list)):
        return _interval(value, what)
    v = _number(value, what)
    return (v, v)


def _as_sx(expr: Any, what: str) -> ca.SX:
    if isinstance(expr, ca.SX):
        return expr
    if isinstance(expr, (ca.MX,)):
        raise DefinitionTypeError(f"{what} is a casadi MX expression; build it from the problem's symbols (SX)")
    if isinstance(expr, (numbers.Real, np.ndarray, ca.DM)) and not isinstance(expr, bool):
        arr = np.asarray(expr, dtype=float)
        if np.any(~np.isfinite(arr)):
            raise DefinitionError(f"{what} is not finite ({expr!r})")
        return ca.SX(ca.DM(arr))
    try:
        return ca.SX(expr)
    except Exception as exc:
        raise DefinitionTypeError(
            f"{what} must be an expression of the problem's symbols or a number, got {type(expr).__name__}"
        ) from exc


def _scalar(expr: Any, what: str) -> ca.SX:
    sx = _as_sx(expr, what)
    if sx.shape != (1, 1):
        raise DefinitionError(f"{what} must be scalar, got shape {sx.shape}")
    return sx


# ----------------------------------------------------------------------------- data
@dataclass
class Variable:
    """A declared state, control or parameter."""

    name: str
    kind: str  # "state", "control", "parameter"
    symbol: ca.SX
    bounds: tuple[float, float]
    initial: tuple[float, float] = (-INF, INF)
    final: tuple[float, float] = (-INF, INF)
    guess: Any = None
    scale: float | None = None


@dataclass
class TimeSpec:
    bounds: tuple[float, float]
    guess: float

    @property
    def fixed(self) -> bool:
        return self.bounds[0] == self.bounds[1]


@dataclass
class OCP:
    """Canonical continuous problem, all CasADi functions (see the module docstring)."""

    name: str
    state_names: list[str]
    control_names: list[str]
    parameter_names: list[str]
    f: ca.Function
    L: ca.Function
    c: ca.Function
    b: ca.Function
    J: ca.Function
    c_bounds: tuple[np.ndarray, np.ndarray]
    b_bounds: tuple[np.ndarray, np.ndarray]
    x_bounds: tuple[np.ndarray, np.ndarray]
    x0_bounds: tuple[np.ndarray, np.ndarray]
    xf_bounds: tuple[np.ndarray, np.ndarray]
    u_bounds: tuple[np.ndarray, np.ndarray]
    p_bounds: tuple[np.ndarray, np.ndarray]
    t0: TimeSpec
    tf: TimeSpec
    x_scale: np.ndarray
    u_scale: np.ndarray
    p_scale: np.ndarray
    sense: int  # +1 minimise, -1 maximise (J is sense * user objective)
    guesses: dict[str, Any]
    p_guess: np.ndarray
    autonomous: bool
    problem: Problem | None = field(default=None, repr=False)

    @property
    def nx(self) -> int:
        return len(self.state_names)

    @property
    def nu(self) -> int:
        return len(self.control_names)

    @property
    def np(self) -> int:
        return len(self.parameter_names)

    @property
    def nq(self) -> int:
        return int(self.L.size1_out(0))

    @property
    def t_scale(self) -> float:
        return max(abs(self.tf.guess - self.t0.guess), 1e-12)

    def guess(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States (nx, len(tau)) and controls (nu, len(tau)) of the default or user guess."""
        tau = np.asarray(tau, dtype=float)
        X = np.vstack([_evaluate_guess(self.guesses[n], tau) for n in self.state_names]) if self.nx else np.zeros((0, tau.size))
        U = np.vstack([_evaluate_guess(self.guesses[n], tau) for n in self.control_names]) if self.nu else np.zeros((0, tau.size))
        return X, U


def _evaluate_guess(spec: tuple[np.ndarray, np.ndarray], tau: np.ndarray) -> np.ndarray:
    grid, values = spec
    return np.interp(tau, grid, values)


# ----------------------------------------------------------------------------- builder
class Problem:
    """A continuous optimal control problem, stated with CasADi symbols.

    Examples
    --------
    >>> import numpy as np, octrans as oc
    >>> p = oc.Problem("brachistochrone")
    >>> x = p.state("x", initial=0.0, final=10.0)
    >>> y = p.state("y", initial=10.0, final=5.0)
    >>> v = p.state("v", initial=0.0, bounds=(0.0, None))
    >>> theta = p.control("theta", bounds=(0.0, np.pi))
    >>> p.final_time(guess=2.0, bounds=(0.1, 10.0))
    >>> p.dynamics({x: v * np.sin(theta), y: -v * np.cos(theta), v: 9.80665 * np.cos(theta)})
    >>> p.minimize(p.tf)
    """

    def __init__(self, name: str = "problem"):
        if not isinstance(name, str) or not name:
            raise DefinitionTypeError(f"problem name must be a non-empty string, got {name!r}")
        self.name = name
        self._variables: dict[str, Variable] = {}
        self.t = ca.SX.sym("t")
        self.t0 = ca.SX.sym("t0")
        self.tf = ca.SX.sym("tf")
        self._t0 = TimeSpec((0.0, 0.0), 0.0)
        self._tf: TimeSpec | None = None
        self._dynamics: dict[str, ca.SX] | None = None
        self._paths: list[tuple[ca.SX, float, float]] = []
        self._boundaries: list[tuple[ca.SX, float, float]] = []
        self._integrals: list[tuple[ca.SX, ca.SX]] = []  # (value symbol, integrand)
        self._endpoint_symbols: dict[tuple[str, str], ca.SX] = {}
        self._objective: ca.SX | None = None
        self._sense = 1
        self.description = ""
        #: the independently known optimal objective for these parameters, if any (with its source)
        self.known_optimum: float | None = None
        self.known_optimum_source = ""
        self._reports: list[Callable[[Any], Mapping[str, Any]]] = []
        #: options a solver gets for this problem unless ``solver_options`` say otherwise, by solver
        #: name (e.g. the tether's ``{"sqp": {"preset": "bang-bang"}}``)
        self.solver_defaults: dict[str, dict[str, Any]] = {}

    # -- what a plugin reports about a solution ------------------------------------
    def add_report(self, fn: Callable[[Any], Mapping[str, Any]]) -> Callable[[Any], Mapping[str, Any]]:
        """Register ``fn(solution) -> {name: value}``: the problem's own figures of a solution.

        ``octrans sweep``, ``compare`` and a plugin's commands put them beside the generic
        columns (e.g. the tether's semimajor-axis change ``delta_a_km``).  Usable as a decorator.
        """
        if not callable(fn):
            raise DefinitionTypeError(f"add_report() takes a function solution -> dict, got {fn!r}")
        self._reports.append(fn)
        return fn

    def report(self, solution: Any) -> dict[str, Any]:
        """The registered report values of ``solution``, one dict (later reports win on a clash)."""
        values: dict[str, Any] = {}
        for fn in self._reports:
            out = fn(solution)
            if not isinstance(out, Mapping):
                raise DefinitionTypeError(f"report {getattr(fn, '__name__', fn)!r} of problem {self.name!r} "
                                          f"must return a dict of values, got {type(out).__name__}")
            values.update(out)
        return values

    # -- declarations -------------------------------------------------------------
    def _declare(self, name: str, kind: str) -> None:
        if not isinstance(name, str) or not _NAME.match(name):
            raise DefinitionError(f"{kind} name {name!r} is not a valid identifier (letters, digits, _)")
        if name in self._variables:
            raise DefinitionError(
                f"duplicate name {name!r}: already declared as a {self._variables[name].kind}"
            )
        if name in ("t", "t0", "tf"):
            raise DefinitionError(f"{kind} name {name!r} is reserved for time")

    def state(
        self,
        name: str,
        initial: Any = None,
        final: Any = None,
        bounds: Any = None,
        guess: Any = None,
        scale: float | None = None,
    ) -> ca.SX:
        """Declare a state; returns its symbol.

        ``initial``/``final``: a number fixes the boundary value, a ``(lo, hi)`` pair bounds it,
        ``None`` leaves it free.  ``bounds`` holds along the whole path.
        """
        self._declare(name, "state")
        b = _interval(bounds, f"bounds of state {name!r}")
        ini = _endpoint(initial, f"initial value of state {name!r}")
        fin = _endpoint(final, f"final value of state {name!r}")
        for which, (lo, hi) in (("initial", ini), ("final", fin)):
            if lo == hi and not (b[0] <= lo <= b[1]):
                raise DefinitionError(
                    f"{which} value {lo} of state {name!r} lies outside its bounds {b}"
                )
            if lo > b[1] or hi < b[0]:
                raise DefinitionError(
                    f"{which} range ({lo}, {hi}) of state {name!r} does not meet its bounds {b}"
                )
        sc = None if scale is None else self._scale(scale, f"scale of state {name!r}")
        sym = ca.SX.sym(name)
        self._variables[name] = Variable(name, "state", sym, b, ini, fin, guess, sc)
        self._check_guess(self._variables[name])
        return sym

    def control(self, name: str, bounds: Any = None, guess: Any = None, scale: float | None = None) -> ca.SX:
        """Declare a control; returns its symbol."""
        self._declare(name, "control")
        b = _interval(bounds, f"bounds of control {name!r}")
        sc = None if scale is None else self._scale(scale, f"scale of control {name!r}")
        sym = ca.SX.sym(name)
        self._variables[name] = Variable(name, "control", sym, b, guess=guess, scale=sc)
        self._check_guess(self._variables[name])
        return sym

    def parameter(self, name: str, bounds: Any = None, guess: Any = None, scale: float | None = None) -> ca.SX:
        """Declare a static (time-invariant) parameter to optimise; returns its symbol."""
        self._declare(name, "parameter")
        b = _interval(bounds, f"bounds of parameter {name!r}")
        g = None if guess is None else _number(guess, f"guess of parameter {name!r}")
        sc = None if scale is None else self._scale(scale, f"scale of parameter {name!r}")
        sym = ca.SX.sym(name)
        self._variables[name] = Variable(name, "parameter", sym, b, guess=g, scale=sc)
        return sym

    @staticmethod
    def _scale(value: Any, what: str) -> float:
        v = _number(value, what)
        if v <= 0:
            raise DefinitionError(f"{what} must be positive, got {v}")
        return v

    def _check_guess(self, var: Variable) -> None:
        if var.guess is None:
            return
        what = f"guess of {var.kind} {var.name!r}"
        g = var.guess
        if isinstance(g, (tuple, list)) and len(g) == 2 and all(isinstance(v, numbers.Real) for v in g):
            _number(g[0], what)
            _number(g[1], what)
            return
        arr = np.asarray(g, dtype=float) if not isinstance(g, str) else None
        if arr is None or arr.ndim > 1 or (arr.ndim == 1 and arr.size < 2):
            raise DefinitionTypeError(
                f"{what} must be a number, a (start, end) pair, or a 1-D array over normalised time; got {g!r}"
            )
        if not np.all(np.isfinite(arr)):
            raise DefinitionError(f"{what} contains NaN or inf")

    def initial_time(self, value: float | None = None, *, guess: float | None = None, bounds: Any = None) -> None:
        """Fix the initial time (``p.initial_time(0.0)``, the default) or free it with ``bounds``."""
        self._t0 = self._time_spec(value, guess, bounds, "initial time")

    def final_time(self, value: float | None = None, *, guess: float | None = None, bounds: Any = None) -> None:
        """Fix the final time (``p.final_time(100.0)``) or free it (``guess=``, ``bounds=``)."""
        spec = self._time_spec(value, guess, bounds, "final time")
        t0 = self._t0
        if t0.fixed and spec.bounds[1] <= t0.bounds[0]:
            given = f"final time {spec.bounds[0]:g}" if spec.fixed else f"final-time bounds {spec.bounds}"
            raise DefinitionError(f"{given} is not after the initial time {t0.bounds[0]:g}: "
                                  f"give a final time later than t0 (p.final_time(value) or p.final_time(guess=, bounds=))")
        self._tf = spec

    @staticmethod
    def _time_spec(value, guess, bounds, what) -> TimeSpec:
        if value is not None:
            if bounds is not None:
                raise DefinitionError(f"{what}: give either a fixed value or bounds, not both")
            v = _number(value, what)
            return TimeSpec((v, v), v)
        b = _interval(bounds, f"bounds of the {what}")
        if guess is not None:
            g = _number(guess, f"guess of the {what}")
            if not b[0] <= g <= b[1]:
                raise DefinitionError(f"guess {g} of the {what} lies outside its bounds {b}")
        elif math.isfinite(b[0]) and math.isfinite(b[1]):
            g = 0.5 * (b[0] + b[1])
        elif math.isfinite(b[0]):
            g = b[0] + 1.0
        elif math.isfinite(b[1]):
            g = b[1] - 1.0
        else:
            g = 1.0
        return TimeSpec(b, g)

    # -- symbols ------------------------------------------------------------------
    def _var_of(self, sym: Any, what: str) -> Variable:
        for var in self._variables.values():
            if var.symbol is sym:
                return var
        if isinstance(sym, str) and sym in self._variables:
            return self._variables[sym]
        raise DefinitionError(f"{what}: {sym!r} is not a state declared on problem {self.name!r}")

    def initial(self, x: Any) -> ca.SX:
        """Symbol for the state's value at the initial time."""
        return self._endpoint_symbol(x, "initial")

    def final(self, x: Any) -> ca.SX:
        """Symbol for the state's value at the final time."""
        return self._endpoint_symbol(x, "final")

    def _endpoint_symbol(self, x: Any, which: str) -> ca.SX:
        var = self._var_of(x, f"p.{which}()")
        if var.kind != "state":
            raise DefinitionError(f"p.{which}() takes a state; {var.name!r} is a {var.kind}")
        key = (var.name, which)
        if key not in self._endpoint_symbols:
            self._endpoint_symbols[key] = ca.SX.sym(f"{var.name}_{which[0]}")
        return self._endpoint_symbols[key]

    def integral(self, expr: Any) -> ca.SX:
        """Symbol for the integral of ``expr(x, u, p, t)`` over the horizon (a Lagrange term)."""
        integrand = _scalar(expr, "integrand of p.integral()")
        sym = ca.SX.sym(f"q{len(self._integrals)}")
        self._integrals.append((sym, integrand))
        return sym

    # -- equations ----------------------------------------------------------------
    def dynamics(self, rates: Mapping[Any, Any]) -> None:
        """Set ``dx/dt`` for every state: a dict ``{state symbol (or name): expression}``."""
        if not isinstance(rates, Mapping):
            raise DefinitionTypeError(f"dynamics must be a dict {{state: expression}}, got {type(rates).__name__}")
        out: dict[str, ca.SX] = {}
        for key, expr in rates.items():
            var = None
            for v in self._variables.values():
                if v.symbol is key or (isinstance(key, str) and key == v.name):
                    var = v
            if var is None or var.kind != "state":
                label = key if isinstance(key, str) else str(key)
                kind = f" (a {var.kind})" if var is not None else ""
                raise DefinitionError(
                    f"dynamics has an entry for {label!r}{kind}, which is not a state; "
                    f"states are: {', '.join(self.state_names) or '(none)'}"
                )
            if var.name in out:
                raise DefinitionError(f"dynamics gives state {var.name!r} twice")
            out[var.name] = _scalar(expr, f"dynamics of state {var.name!r}")
        missing = [n for n in self.state_names if n not in out]
        if missing:
            raise DefinitionError(f"dynamics missing for state(s): {', '.join(missing)}")
        self._dynamics = out

    def path(self, expr: Any, lower: float | None = None, upper: float | None = None) -> None:
        """Path constraint ``lower <= expr(x, u, p, t) <= upper`` (equality if equal)."""
        e = _scalar(expr, "path constraint")
        lo, hi = _interval((lower, upper), "path constraint bounds")
        if lo == -INF and hi == INF:
            raise DefinitionError("path constraint needs lower= and/or upper=")
        self._paths.append((e, lo, hi))

    def boundary(self, expr: Any, lower: float | None = None, upper: float | None = None, equals: float | None = None) -> None:
        """Event constraint on initial/final values, times, parameters and integrals."""
        e = _scalar(expr, "boundary constraint")
        if equals is not None:
            if lower is not None or upper is not None:
                raise DefinitionError("boundary constraint: give equals= or lower=/upper=, not both")
            v = _number(equals, "equals= of boundary constraint")
            lo = hi = v
        else:
            lo, hi = _interval((lower, upper), "boundary constraint bounds")
            if lo == -INF and hi == INF:
                raise DefinitionError("boundary constraint needs equals=, lower= or upper=")
        self._boundaries.append((e, lo, hi))

    def minimize(self, expr: Any) -> None:
        """Objective to minimise: any mix of ``p.initial``, ``p.final``, times, parameters, integrals."""
        self._objective = _scalar(expr, "objective")
        self._sense = 1

    def maximize(self, expr: Any) -> None:
        """Objective to maximise (``sol.objective`` reports the maximum)."""
        self._objective = _scalar(expr, "objective")
        self._sense = -1

    # -- introspection --------------------------------------------------------------
    def _names(self, kind: str) -> list[str]:
        return [v.name for v in self._variables.values() if v.kind == kind]

    @property
    def state_names(self) -> list[str]:
        return self._names("state")

    @property
    def control_names(self) -> list[str]:
        return self._names("control")

    @property
    def parameter_names(self) -> list[str]:
        return self._names("parameter")

    def __repr__(self) -> str:
        return (f"Problem({self.name!r}, states={self.state_names}, controls={self.control_names}, "
                f"parameters={self.parameter_names})")

    # -- compilation ----------------------------------------------------------------
    def _check_depends(self, expr: ca.SX, allowed: Sequence[ca.SX], what: str, hint: str) -> None:
        for s in ca.symvar(expr):
            if any(ca.is_equal(s, a) for a in allowed):
                continue
            raise DefinitionError(f"{what} uses {self._describe(s)}, which it may not; {hint}")

    def _describe(self, s: ca.SX) -> str:
        for v in self._variables.values():
            if ca.is_equal(s, v.symbol):
                return f"{v.kind} {v.name!r}"
        for (n, which), sym in self._endpoint_symbols.items():
            if ca.is_equal(s, sym):
                return f"p.{which}({n})"
        for sym, _ in self._integrals:
            if ca.is_equal(s, sym):
                return "an integral"
        for name in ("t", "t0", "tf"):
            if ca.is_equal(s, getattr(self, name)):
                return f"time symbol p.{name}"
        return f"symbol {s} from another problem"

    def compile(self) -> OCP:
        """Validate the problem and compile it into CasADi functions."""
        states = [v for v in self._variables.values() if v.kind == "state"]
        controls = [v for v in self._variables.values() if v.kind == "control"]
        params = [v for v in self._variables.values() if v.kind == "parameter"]
        self._check_complete(states)
        t0, tf = self._t0, self._tf
        x0 = ca.vertcat(*[self._endpoint_symbols.get((v.name, "initial"), ca.SX.sym(f"{v.name}_i")) for v in states])
        xf = ca.vertcat(*[self._endpoint_symbols.get((v.name, "final"), ca.SX.sym(f"{v.name}_f")) for v in states])
        self._check_dependencies(states, controls, params, x0, xf)
        f, L, c, b, J, autonomous = self._functions(states, controls, params, x0, xf)

        def arr(pairs):
            return (np.array([a for a, _ in pairs], dtype=float), np.array([b_ for _, b_ in pairs], dtype=float))

        lines = {v.name: self._guess_spec(v) for v in states + controls}
        p_guess = np.array([self._param_guess(v) for v in params], dtype=float)
        # the scales stay those of the boundary values' guesses (a propagated guess is no size)
        guesses = propagate(f, states, lines, [v.name for v in controls], p_guess, t0.guess, tf.guess)
        return OCP(
            name=self.name,
            state_names=[v.name for v in states],
            control_names=[v.name for v in controls],
            parameter_names=[v.name for v in params],
            f=f, L=L, c=c, b=b, J=J,
            c_bounds=arr([(lo, hi) for _, lo, hi in self._paths]),
            b_bounds=arr([(lo, hi) for _, lo, hi in self._boundaries]),
            x_bounds=arr([v.bounds for v in states]),
            x0_bounds=arr([v.initial for v in states]),
            xf_bounds=arr([v.final for v in states]),
            u_bounds=arr([v.bounds for v in controls]),
            p_bounds=arr([v.bounds for v in params]),
            t0=t0, tf=tf,
            x_scale=np.array([self._auto_scale(v, lines[v.name]) for v in states]),
            u_scale=np.array([self._auto_scale(v, lines[v.name]) for v in controls]),
            p_scale=np.array([self._auto_scale(v, None, p_guess[i]) for i, v in enumerate(params)]),
            sense=self._sense,
            guesses=guesses,
            p_guess=p_guess,
            autonomous=autonomous,
            problem=self,
        )

    def _check_complete(self, states):
        """A clear error for each part a solvable problem needs and this one lacks."""
        if not states:
            raise DefinitionError(f"problem {self.name!r} has no states: declare one with p.state()")
        if self._dynamics is None:
            raise DefinitionError(f"problem {self.name!r} has no dynamics: call p.dynamics({{state: expr}})")
        if self._tf is None:
            raise DefinitionError(
                f"problem {self.name!r} has no final time: p.final_time(value) or p.final_time(guess=, bounds=)"
            )
        if self._objective is None:
            raise DefinitionError(f"problem {self.name!r} has no objective: call p.minimize(expr) or p.maximize(expr) "
                                  f"(e.g. p.minimize(p.tf), p.minimize(p.integral(u**2)))")
        t0, tf = self._t0, self._tf
        if tf.bounds[1] <= t0.bounds[0] or (tf.fixed and t0.fixed and tf.bounds[0] <= t0.bounds[0]):
            raise DefinitionError(
                f"final-time bounds {tf.bounds} are not after the initial time {t0.bounds}"
            )
        if tf.guess <= t0.guess:
            raise DefinitionError(f"final-time guess {tf.guess} is not after the initial time {t0.guess}")

    def _check_dependencies(self, states, controls, params, x0, xf):
        """Pointwise expressions (dynamics, integrands, path constraints) of pointwise symbols only,
        event expressions (objective, boundary constraints) of endpoint symbols only."""
        pointwise = [v.symbol for v in states + controls + params] + [self.t]
        hint_pointwise = "dynamics, integrands and path constraints are functions of states, controls, parameters and p.t"
        for v in states:
            self._check_depends(self._dynamics[v.name], pointwise, f"dynamics of state {v.name!r}", hint_pointwise)
        for _, e in self._integrals:
            self._check_depends(e, pointwise, "an integrand", hint_pointwise)
        for e, _, _ in self._paths:
            self._check_depends(e, pointwise, "a path constraint", hint_pointwise)
        event_syms = [x0[i] for i in range(x0.numel())] + [xf[i] for i in range(xf.numel())] + [
            self.t0, self.tf] + [v.symbol for v in params] + [s for s, _ in self._integrals]
        hint_event = ("use p.initial(x) / p.final(x) for boundary values, p.t0 / p.tf for times, "
                      "and p.integral(expr) for integrals")
        self._check_depends(self._objective, event_syms, "the objective", hint_event)
        for e, _, _ in self._boundaries:
            self._check_depends(e, event_syms, "a boundary constraint", hint_event)

    def _functions(self, states, controls, params, x0, xf):
        """The OCP's CasADi functions ``f, L, c`` (pointwise) and ``b, J`` (events), and whether
        the dynamics and integrands are autonomous."""
        x = ca.vertcat(*[v.symbol for v in states])
        u = ca.vertcat(*[v.symbol for v in controls]) if controls else ca.SX(0, 1)
        p = ca.vertcat(*[v.symbol for v in params]) if params else ca.SX(0, 1)
        xdot = ca.vertcat(*[self._dynamics[v.name] for v in states])
        integrands = [e for _, e in self._integrals]
        q = ca.vertcat(*[s for s, _ in self._integrals]) if self._integrals else ca.SX(0, 1)
        event_args = [x0, xf, self.t0, self.tf, p, q]
        f = ca.Function("f", [x, u, p, self.t], [xdot], ["x", "u", "p", "t"], ["xdot"])
        L = ca.Function("L", [x, u, p, self.t], [ca.vertcat(*integrands) if integrands else ca.SX(0, 1)],
                        ["x", "u", "p", "t"], ["l"])
        c = ca.Function("c", [x, u, p, self.t], [ca.vertcat(*[e for e, _, _ in self._paths]) if self._paths else ca.SX(0, 1)],
                        ["x", "u", "p", "t"], ["c"])
        b = ca.Function("b", event_args, [ca.vertcat(*[e for e, _, _ in self._boundaries]) if self._boundaries else ca.SX(0, 1)],
                        ["x0", "xf", "t0", "tf", "p", "q"], ["b"])
        J = ca.Function("J", event_args, [self._sense * self._objective], ["x0", "xf", "t0", "tf", "p", "q"], ["J"])
        autonomous = not ca.depends_on(ca.vertcat(xdot, *integrands), self.t)
        return f, L, c, b, J, autonomous

    @staticmethod
    def _guess_spec(v: Variable) -> tuple[np.ndarray, np.ndarray]:
        """The guess as (normalised time grid, values) for linear interpolation; a state with a free
        final value is guessed constant here and propagated in :meth:`compile` (:mod:`octrans.guess`)."""
        g = v.guess
        lo, hi = v.bounds
        if g is None:
            ini, fin = v.initial, v.final
            start = ini[0] if ini[0] == ini[1] else None
            end = fin[0] if fin[0] == fin[1] else None
            mid = lambda rng: 0.5 * (rng[0] + rng[1]) if all(map(math.isfinite, rng)) else None
            start = start if start is not None else mid(ini)
            end = end if end is not None else mid(fin)
            if start is None and end is None:
                c = mid(v.bounds)
                c = c if c is not None else float(np.clip(0.0, lo, hi))
                return np.array([0.0, 1.0]), np.array([c, c])
            start = end if start is None else start
            end = start if end is None else end
            return np.array([0.0, 1.0]), np.array([start, end])
        if isinstance(g, (tuple, list)) and len(g) == 2 and all(isinstance(a, numbers.Real) for a in g):
            return np.array([0.0, 1.0]), np.array([float(g[0]), float(g[1])])
        arr = np.asarray(g, dtype=float)
        if arr.ndim == 0:
            return np.array([0.0, 1.0]), np.array([float(arr), float(arr)])
        return np.linspace(0.0, 1.0, arr.size), arr

    @staticmethod
    def _param_guess(v: Variable) -> float:
        if v.guess is not None:
            return float(v.guess)
        lo, hi = v.bounds
        if math.isfinite(lo) and math.isfinite(hi):
            return 0.5 * (lo + hi)
        return float(np.clip(0.0, lo, hi))

    #: a bound containing zero and wider than this is a safeguard, not a size: without a guess
    #: or boundary value the variable is left unscaled (measured on the suite's shared-capacity
    #: problem, controls in (0, 1000) held below 1 by a path constraint: 818 IPOPT iterations
    #: scaled by 500, 51 unscaled, at 200 Hermite-Simpson nodes)
    LOOSE_BOUND = 100.0

    @classmethod
    def _auto_scale(cls, v: Variable, guess, p_guess: float | None = None) -> float:
        """A variable's scale: the user's; else the size of what is known of its values (the
        user's guess, boundary values); else of its bounds, unless they are loose (they contain
        zero and reach beyond :attr:`LOOSE_BOUND`), then 1."""
        if v.scale is not None:
            return v.scale
        sizes = [abs(a) for a in (*v.initial, *v.final) if math.isfinite(a)]
        if guess is not None:
            sizes += list(np.abs(guess[1]))
        if p_guess is not None:
            sizes.append(abs(p_guess))
        s = max(sizes, default=0.0)
        known = v.guess is not None or any(math.isfinite(a) for a in (*v.initial, *v.final))
        lo, hi = v.bounds
        if not known and lo <= 0.0 <= hi and max(abs(lo), abs(hi)) > cls.LOOSE_BOUND:
            return 1.0  # the "guess" is the middle of a loose bound: it says nothing of the size
        if s == 0.0:
            s = max([abs(a) for a in v.bounds if math.isfinite(a)], default=0.0)
        return float(s) if s > 0.0 else 1.0
