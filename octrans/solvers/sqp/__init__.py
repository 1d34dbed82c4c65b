"""octrans' own SQP: line-search SQP with OSQP subproblems and our active-set polish.

The main loop (:class:`.run.SQPRun`) is Nocedal & Wright, *Numerical Optimization*, 2nd ed.,
Alg. 18.3, over parts with a module each:

- :mod:`.iterate`: the NLP's timed evaluations and the :class:`~.iterate.Iterate` (point,
  multipliers, values, derivatives, KKT residuals of :mod:`octrans.kkt`);
- :mod:`.hessian`: the QP's Hessian — exact and convexified (:mod:`..convexify`), or damped
  BFGS, dense or partitioned (:mod:`..quasi_newton`);
- :mod:`.steps` and :mod:`.qpsolve`: the step — OSQP on a fixed sparsity, loosely, then our
  active-set polish (:mod:`..qp`); face steps with the exact Hessian on the active set OSQP
  proposed; a Levenberg-Marquardt restoration (:mod:`.restoration`) or elastic mode (Gill,
  Murray & Saunders 2005; steering of Byrd, Nocedal & Waltz 2008) when the QP fails;
- :mod:`.globalisation`: the filter line search (Wächter & Biegler 2005) or the l1 merit
  function (N&W Eq. 18.36), each with its second-order correction (N&W Sec. 15.6);
- :mod:`.trust`: the box trust region on the step and the proximal term;
- :mod:`.barrier`: the interior start, a vanishing log-barrier around the objective
  (Wächter & Biegler 2006);
- :mod:`.termination`: convergence on the scaled KKT residuals, the points kept;
- :mod:`.settings`: the options, their presets and the checks between them.

docs/solvers.md describes each part with the measurements behind its defaults.
"""
from __future__ import annotations

import math
from typing import Any, ClassVar

from ...nlp import NLP
from ..base import NLPResult, NLPSolver
from .run import MESSAGES, STATUS_MAP, SQPRun
from .settings import DEFAULT_PRESET, OPTION_NAMES, PRESETS, SQPSettings, resolve

#: statuses after which the fallback does not run
FINAL = ("converged", "acceptable", "time_limit")


class SQP(NLPSolver):
    """Line-search SQP with OSQP subproblems (see the package docstring; options:
    :class:`.settings.SQPSettings`, presets :data:`.settings.PRESETS`)."""

    name = "sqp"
    description = "octrans SQP: exact Hessian, OSQP subproblems with active-set polish, filter line search"
    options: ClassVar[dict[str, Any]] = resolve({}).as_dict()
    STATUS_MAP = STATUS_MAP
    time_limit_option = "time_limit"
    #: the plain active-set SQP (no interior start, no face steps): what the fallback runs
    PLAIN: ClassVar[dict[str, str]] = {"preset": "plain"}

    def __init__(self, **options: Any):
        self.config: SQPSettings = resolve(options)
        self.settings = self.config.as_dict()

    def accepted_options(self) -> list[str]:
        return list(OPTION_NAMES)

    def solve(self, nlp: NLP) -> NLPResult:
        cfg = self.config
        first = SQPRun(nlp, cfg)
        res = first.run()
        left_iter = cfg.max_iter - res.iterations
        left_time = cfg.time_limit - res.stats["solve_time"]
        if not (first.interior and cfg.fallback) or res.native_status in FINAL or left_iter <= 0 or left_time <= 0:
            return res
        # the barrier path failed (a degenerate guess such as v = 0 that needs a restoration):
        # the plain active-set SQP from the guess, within what is left of max_iter and time_limit
        plain = SQPRun(nlp, cfg.plain(max_iter=left_iter, time_limit=left_time)).run()
        return _fallback_result(res, plain)


def _fallback_result(first: NLPResult, plain: NLPResult) -> NLPResult:
    """The plain SQP's result unless neither ended with an answer and the first attempt is
    nearer a KKT point; both attempts counted in it."""
    note = (f"interior start ended '{first.native_status}' after {first.iterations} iterations; "
            "solved again from the guess by plain SQP")
    first_kkt = first.stats["kkt"]["max"] if first.stats.get("kkt") else math.inf
    plain_kkt = plain.stats["kkt"]["max"] if plain.stats.get("kkt") else math.inf
    keep = plain
    if plain.native_status not in ("converged", "acceptable", "infeasible") \
            and first.native_status != "barrier_restoration" and first_kkt < plain_kkt:
        keep = first
        note += f", which ended '{plain.native_status}' further from a KKT point"
    _merge_attempts(keep, first, plain)
    keep.stats["fallback"] = note
    keep.message += f" (after a fallback: {note})"
    return keep


def _merge_attempts(keep: NLPResult, first: NLPResult, second: NLPResult):
    """Count both attempts of a fallback in ``keep`` (one of them): iterations, counters and
    times summed, the per-iteration histories one after the other."""
    other = second if keep is first else first
    histories = (first.stats["history"], second.stats["history"])
    keep.iterations += other.iterations
    for key, value in other.stats.items():
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            keep.stats[key] = keep.stats.get(key, 0) + value
    keep.stats["history"] = {k: histories[0].get(k, []) + histories[1].get(k, []) for k in histories[1]}


__all__ = ["DEFAULT_PRESET", "MESSAGES", "PRESETS", "SQP", "STATUS_MAP", "SQPSettings"]
