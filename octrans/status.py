"""One status vocabulary for every solver (cf. cvxpy's ``settings.py``)."""
from __future__ import annotations

from enum import Enum


class Status(str, Enum):
    """Outcome of an NLP solve, shared by every solver backend."""

    OPTIMAL = "optimal"
    OPTIMAL_INACCURATE = "optimal_inaccurate"
    INFEASIBLE = "infeasible"
    UNBOUNDED = "unbounded"
    MAX_ITERATIONS = "max_iterations"
    TIME_LIMIT = "time_limit"
    NUMERICAL_ERROR = "numerical_error"
    INVALID_INPUT = "invalid_input"
    INTERRUPTED = "interrupted"

    def __str__(self) -> str:  # "optimal", not "Status.OPTIMAL"
        return self.value

    @property
    def success(self) -> bool:
        return self in (Status.OPTIMAL, Status.OPTIMAL_INACCURATE)


ADVICE = {
    Status.OPTIMAL: "converged to the requested tolerance",
    Status.OPTIMAL_INACCURATE: (
        "converged only to an acceptable tolerance; check sol.verify() and consider "
        "better scaling or a finer mesh"
    ),
    Status.INFEASIBLE: (
        "the constraints appear contradictory: check boundary values against the bounds, "
        "the final-time bounds, and whether the dynamics can reach the final conditions"
    ),
    Status.UNBOUNDED: "the objective appears unbounded: add bounds on states, controls or time",
    Status.MAX_ITERATIONS: (
        "the iteration limit was reached: raise solver_options max_iter, give a better "
        "guess (e.g. guess=<coarser Solution>), or check scaling"
    ),
    Status.TIME_LIMIT: "the time limit was reached: raise it or start from a better guess",
    Status.NUMERICAL_ERROR: (
        "the solver hit a numerical difficulty (NaN/inf or a failed step): check that the "
        "dynamics are defined at the guess, tighten bounds to keep the iterates in the "
        "domain, or rescale with scale="
    ),
    Status.INVALID_INPUT: "the NLP handed to the solver is malformed",
    Status.INTERRUPTED: "the solve was interrupted",
}
