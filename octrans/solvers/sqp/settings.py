"""The SQP's options as one frozen, typed object, its presets, and the checks between options.

``SQP(**options)`` resolves options in layers: the field defaults below, the preset's values
(``preset=``, default :data:`DEFAULT_PRESET`), then the options given.  An option that only means something with another one
(the interior start needs the filter and the exact Hessian, face steps need the polish and the
exact Hessian, ``barrier_init`` needs the interior start, ``cvxpy_solver`` needs
``qp_solver="cvxpy"``) is *derived off* when the options given switch its partner off and it
was not given itself; given together with a partner that contradicts it, it is a
:class:`~octrans.errors.DefinitionError` naming both.  Nothing is silently ignored.

Presets (chosen by measurement; docs/solvers.md has the tables):

- ``"plain"``: the active-set SQP alone, no interior start and no face steps (the field
  defaults);
- ``"bang-bang"``: the interior start with face steps and the fallback to the plain SQP
  (docs/solvers.md, items 7-9): for LP-like problems whose controls sit on their bounds with many
  nearby local optima, such as the tether, where it follows IPOPT's path to IPOPT's optimum (the
  tether plugin asks for it: :attr:`octrans.problem.Problem.solver_defaults`).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

from ...errors import DefinitionError, UnknownNameError

HESSIANS = ("exact", "bfgs", "partitioned-bfgs")
LINE_SEARCHES = ("filter", "l1")
QP_SOLVERS = ("osqp", "cvxpy")


@dataclass(frozen=True)
class SQPSettings:
    """Every option of the SQP, typed, with its default (the ``"default"`` preset)."""

    #: scaled KKT tolerance (primal, stationarity, complementarity: :mod:`octrans.kkt`)
    tol: float = 1e-8
    #: KKT tolerance of ``optimal_inaccurate`` when the iteration stalls
    acceptable_tol: float = 1e-5
    max_iter: int = 300
    #: the objective is scaled so that its gradient at the guess is at most this (IPOPT's
    #: ``nlp_scaling_max_gradient``, whose default is 100); ``tol`` applies to the scaled
    #: problem, as in IPOPT.  The SQP's absolute constants (the proximal weight's start, the
    #: floor of |H| at 1) were tuned on gradients ~1: with 100 the tumour problem (gradient 1e4)
    #: failed on all six schemes, with 1 three reach ``optimal`` (docs/solvers.md, session 16)
    max_gradient: float = 1.0
    #: each constraint row is scaled so that its gradient at the guess is at most this (IPOPT's
    #: gradient-based scaling of the constraints, Wächter & Biegler 2006, Sec. 3.8, with IPOPT's
    #: default 100); rows below it are not scaled (docs/solvers.md, session 28)
    max_constraint_gradient: float = 100.0
    time_limit: float = math.inf
    #: "exact" (convexified), "bfgs" (dense damped) or "partitioned-bfgs" (Griewank & Toint 1982)
    hessian: str = "exact"
    qp_solver: str = "osqp"
    #: the solver cvxpy uses (``qp_solver="cvxpy"`` only)
    cvxpy_solver: str | None = None
    #: OSQP iterations per QP: OSQP only proposes the active set, the polish finishes the QP.
    #: Measured with the plain preset on 8 suite cells (brachistochrone, orbit raising, rocket car,
    #: linear tangent, double integrator, Bryson-Denham; HS, trapezoidal, LGR, LGL, LG): 48.3 s in
    #: all with 5000, 22.3 s with 1000, 39.1 s with 300; 100 leaves two cells infeasible
    qp_max_iter: int = 1000
    #: our active-set polish of OSQP's solution (:mod:`..qp`)
    polish: bool = True
    second_order_correction: bool = True
    #: elastic mode for inconsistent linearisations (Gill, Murray & Saunders 2005)
    elastic: bool = True
    line_search: str = "filter"
    #: exact-Hessian QP steps on the active set OSQP proposed (docs/solvers.md item 7)
    face_step: bool = False
    #: a vanishing log-barrier phase first (Wächter & Biegler 2006; docs/solvers.md item 8)
    interior_start: bool = False
    #: the interior start's first barrier parameter (measured on the rigid tether: docs/solvers.md)
    barrier_init: float = 0.1
    #: initial half-width of the box trust region on the scaled step (None: 0.5 with the
    #: interior start, 1e3 without)
    trust_radius: float | None = None
    #: re-solve by the plain SQP from the guess when the interior start fails (item 9)
    fallback: bool = False
    verbose: bool = False
    #: the preset these settings started from (:data:`PRESETS`)
    preset: str = "plain"

    def __post_init__(self):
        _check_choice("hessian", self.hessian, HESSIANS)
        _check_choice("line_search", self.line_search, LINE_SEARCHES)
        _check_choice("qp_solver", self.qp_solver, QP_SOLVERS)
        for key in ("tol", "acceptable_tol", "barrier_init", "time_limit", "max_gradient", "max_constraint_gradient"):
            _check_positive(key, getattr(self, key))
        for key in ("max_iter", "qp_max_iter"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or value < (0 if key == "max_iter" else 1):
                raise DefinitionError(f"sqp option {key} must be a {'non-negative' if key == 'max_iter' else 'positive'}"
                                      f" integer, got {value!r}")
        if self.trust_radius is not None:
            _check_positive("trust_radius", self.trust_radius)
        for key in ("polish", "second_order_correction", "elastic", "face_step", "interior_start", "fallback",
                    "verbose"):
            if not isinstance(getattr(self, key), bool):
                raise DefinitionError(f"sqp option {key} must be True or False, got {getattr(self, key)!r}")
        if self.preset not in PRESETS:
            raise UnknownNameError("sqp preset", str(self.preset), list(PRESETS))
        for option, wrong in _requirements(self).items():
            if getattr(self, option) and wrong:
                raise DefinitionError(f"sqp option {option}={getattr(self, option)!r} needs {wrong}")

    @property
    def initial_radius(self) -> float:
        """The box trust region's first half-width: 0.5 with the interior start (on the librating
        tether the first full face steps otherwise overshoot: docs/solvers.md item 8), else 1e3."""
        if self.trust_radius is not None:
            return float(self.trust_radius)
        return 0.5 if self.interior_start else 1e3

    def plain(self, **changes: Any) -> SQPSettings:
        """These settings as the plain active-set SQP (what the fallback runs)."""
        return replace(self, interior_start=False, face_step=False, fallback=False, **changes)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _check_choice(key: str, value: Any, choices: tuple[str, ...]):
    if value not in choices:
        raise DefinitionError(f"sqp option {key} must be one of {', '.join(map(repr, choices))}, got {value!r}")


def _check_positive(key: str, value: Any):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise DefinitionError(f"sqp option {key} must be a positive number, got {value!r}")


#: the partners each option needs (the values they must have)
NEEDS: dict[str, dict[str, Any]] = {
    "interior_start": {"line_search": "filter", "hessian": "exact"},
    "face_step": {"polish": True, "hessian": "exact"},
    "fallback": {"interior_start": True},
    "cvxpy_solver": {"qp_solver": "cvxpy"},
}
#: an option's value when it is derived off
OFF: dict[str, Any] = {"interior_start": False, "face_step": False, "fallback": False, "cvxpy_solver": None}


def _requirements(s: SQPSettings) -> dict[str, str]:
    """For each option with partners: what is wrong with them ("" when nothing)."""
    out = {}
    for option, needs in NEEDS.items():
        wrong = {k: getattr(s, k) for k, v in needs.items() if getattr(s, k) != v}
        out[option] = "" if not wrong else (
            " and ".join(f"{k}={v!r}" for k, v in needs.items())
            + f" (got {', '.join(f'{k}={v!r}' for k, v in wrong.items())})")
    return out


#: named starting points for the options (cvxpy's ``"knitro_sqp"`` pattern), chosen by measurement
PRESETS: dict[str, dict[str, Any]] = {
    "plain": {},
    # qp_max_iter: OSQP's cap as the tether was tuned with (librating, 800 nodes: with 1000 the
    # QPs end inaccurate, the polish fails more often and the solve takes 292 iterations, 637 s)
    "bang-bang": {"interior_start": True, "face_step": True, "fallback": True, "qp_max_iter": 5000},
}
#: chosen on the published-problem suite (benchmarks/sqp_suite.py, docs/solvers.md): the interior
#: start of "bang-bang" falls back to the plain SQP on every cell where it was measured, at up to
#: twice the time
DEFAULT_PRESET = "plain"

OPTION_NAMES = tuple(f.name for f in fields(SQPSettings))
DEFAULTS = {f.name: f.default for f in fields(SQPSettings)}


def resolve(options: dict[str, Any]) -> SQPSettings:
    """:class:`SQPSettings` from a preset and the options given (see the module docstring)."""
    unknown = sorted(set(options) - set(OPTION_NAMES))
    if unknown:
        raise UnknownNameError("option for solver 'sqp'", unknown[0], list(OPTION_NAMES))
    preset = options.get("preset", DEFAULT_PRESET)
    if preset not in PRESETS:
        raise UnknownNameError("sqp preset", str(preset), list(PRESETS))
    values = {**PRESETS[preset], **options, "preset": preset}

    def value(key):
        return values.get(key, DEFAULTS[key])

    for option, needs in NEEDS.items():  # in order: interior_start is settled before fallback
        if option not in options and value(option) and any(value(k) != v for k, v in needs.items()):
            values[option] = OFF[option]
    return SQPSettings(**values)
