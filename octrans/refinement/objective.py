"""The objective's error once the local estimate is met: every interval halved, Richardson's rule.

The estimate of :mod:`.error` is local: each interval's error, integrated from that interval's
own start.  Where the dynamics do not damp errors, the intervals' errors add up.  The
minimum-time harmonic oscillator with the trapezoidal rule (docs/refinement.md, session 28)
ended `optimal` on 451 nodes with an estimate of 4.7e-7, each interval holding about 1e-7 of
the same phase lag, and its final time 2.1e-5 late.  So a strategy that equidistributes its
error near the tolerance solves the met mesh again with every interval halved and compares the
two objectives.  A scheme of order ``p`` has ``J_h = J + C h^p + ...``, so the halved mesh's error
is about ``|J_h - J_{h/2}| / (2^p - 1)`` (Richardson's step-halving estimate: Hairer, Norsett &
Wanner, *Solving ODEs I*, Sec. II.4).  After two halvings the order is the observed one,
``p = log2(|J_h - J_{h/2}| / |J_{h/2} - J_{h/4}|)`` (Roache, *Verification and Validation in
Computational Science and Engineering*, 1998, Sec. 5.4), if that is lower.  The error is taken
relative to ``1 + |J|``, as the state estimate is to ``1 + max |x|``.  The mesh is halved again
while this estimate is above the tolerance, within ``max_nodes`` and the mesh iterations.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def richardson_error(objectives: list[float], order: int) -> float:
    """The relative error of the last of ``objectives`` (meshes halved in turn) by Richardson's
    rule at ``order``, or the observed order of the last three where that is lower (at least 1)."""
    *_, coarse, fine = objectives
    change = abs(fine - coarse)
    p = float(order)
    if len(objectives) >= 3:
        before = abs(coarse - objectives[-3])
        if before > 0 and change > 0:
            p = float(np.clip(np.log2(before / change), 1.0, order))
    return change / (2.0 ** p - 1.0) / (1.0 + abs(fine))


@dataclass
class ObjectiveCheck:
    """The chain of halved meshes of one refinement: their objectives, the scheme solved last by
    halving (a met mesh that is not it starts a new chain) and the last Richardson estimate."""

    order: int
    objectives: list[float] = field(default_factory=list)
    halved: object = None
    #: the relative error estimate of the chain's last objective (NaN before a comparison)
    error: float = np.nan
    #: why the chain's first mesh was not halved, or its halved mesh not confirmed ("": it was)
    unchecked: str = ""

    def confirmed(self, scheme, objective: float, tolerance: float) -> bool:
        """Whether the met mesh ``scheme`` has its objective confirmed: it is the last halved
        mesh and its Richardson estimate is within ``tolerance``."""
        if scheme is not self.halved:
            self.objectives, self.error, self.unchecked = [], np.nan, ""
        self.objectives.append(float(objective))
        if len(self.objectives) >= 2:
            self.error = richardson_error(self.objectives, self.order)
        return bool(self.error <= tolerance)

    def halving(self, scheme) -> None:
        """``scheme``, the last met mesh with every interval halved, is solved next."""
        self.halved = scheme

    @property
    def diverging(self) -> bool:
        """The objective's change under the last halving is no smaller than under the one before
        (the differences must fall for Richardson's rule to hold)."""
        if len(self.objectives) < 3:
            return False
        *_, a, b, c = self.objectives
        return not abs(c - b) < abs(b - a)

    def unconfirmed(self, tolerance: float) -> bool:
        """The chain has a comparison, and it is not within ``tolerance`` (NaN included)."""
        return len(self.objectives) >= 2 and not self.error <= tolerance

    def note(self, tolerance: float) -> str:
        """The check's outcome, for the refinement's message ("" without a comparison)."""
        if len(self.objectives) < 2:
            return f"; its objective's error is not checked: {self.unchecked}" if self.unchecked else ""
        relation = "<=" if self.error <= tolerance else ">"
        halvings = len(self.objectives) - 1
        return (f"; the objective's error estimate {self.error:.2g} {relation} {tolerance:.3g} (Richardson's rule, "
                f"{'one halving' if halvings == 1 else f'{halvings} halvings'} of every interval)")
