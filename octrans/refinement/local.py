"""h refinement of the local schemes: Betts' point insertion, aware of order reduction.

Betts, *Practical Methods for Optimal Control*, 2nd ed., Sec. 4.7.3-4.7.4: the error of an
interval behaves as ``eps ~ c h^(q)``; adding ``I`` equally spaced points divides it by
``(1 + I)^q``, so ``I = ceil((eps / (SAFETY tol))^(1/q)) - 1`` points, at most
:data:`MAX_POINTS_ADDED` per interval (Betts' ``M1 = 5``, PSOPT's default).  The order ``q`` of
an interval is the scheme's order unless the interval's parent was subdivided on the previous
mesh: then the observed ``q = log(eps_parent / eps) / log(1 + I)`` (Betts eq. (4.168), the
order reduction ``r = p - q``), kept within ``[1, p]``.  Nodes between two intervals whose
errors are both far below the tolerance are removed (never two neighbours in one pass).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Betts' (and PSOPT's) limit on the points added to one interval in one pass
MAX_POINTS_ADDED = 5
#: refine to this fraction of the tolerance, so the next mesh lands below it
SAFETY = 0.5
#: a node goes when both its intervals would stay this far below the tolerance merged
REMOVAL_MARGIN = 0.01
#: neighbouring intervals differ in length by at most this factor.  The trapezoidal rule's
#: node control is O(h_k - h_{k-1}) off where the spacing changes (its stationarity in u_k
#: weights the two intervals by length; measured on the linear-quadratic problem: a jump from
#: h = 0.05 to 0.1 puts a 1.7e-2 control error there), so an abrupt refinement stalls it
GRADING = 2.0


@dataclass(frozen=True)
class HMesh:
    """Normalised node times ``tau`` (a time listed twice is a control jump: a zero-length
    interval), and for each interval the error of the interval it came from on the previous
    mesh and the points that were added to that one (for the observed orders)."""

    tau: np.ndarray
    parent_error: np.ndarray
    added: np.ndarray

    @classmethod
    def start(cls, tau: np.ndarray) -> HMesh:
        n = tau.size - 1
        return cls(np.asarray(tau, dtype=float), np.zeros(n), np.zeros(n, dtype=int))


def interval_orders(mesh: HMesh, errors: np.ndarray, order: int) -> np.ndarray:
    """The observed order of each interval's error (the scheme's order without history)."""
    q = np.full(errors.size, float(order))
    seen = (mesh.added > 0) & (mesh.parent_error > 0) & (errors > 0)
    q[seen] = np.log(mesh.parent_error[seen] / errors[seen]) / np.log1p(mesh.added[seen])
    return np.clip(q, 1.0, float(order))


def refine_uniform(mesh: HMesh, errors: np.ndarray, tolerance: float, order: int, jumps: np.ndarray) -> HMesh:
    """The next mesh of a scheme that needs uniform meshes: ``N (eps / (SAFETY tol))^(1/p)``
    equal intervals (more than ``N``, at most ``1 + MAX_POINTS_ADDED`` times ``N``), plus the jumps."""
    n = int(np.count_nonzero(np.diff(mesh.tau) > 0))
    worst = float(np.max(errors)) if errors.size else 0.0
    factor = (worst / (SAFETY * tolerance)) ** (1.0 / order) if worst > 0 else 1.0
    n_new = int(np.clip(np.ceil(n * factor), n + 1, n * (1 + MAX_POINTS_ADDED)))
    tau_new = place_jumps(np.linspace(mesh.tau[0], mesh.tau[-1], n_new + 1), jumps)
    parent, added = _lineage(mesh.tau, errors, tau_new)
    return HMesh(tau_new, parent, added)


def refine_h(mesh: HMesh, errors: np.ndarray, tolerance: float, order: int, jumps: np.ndarray) -> HMesh:
    """The next mesh: points added where ``errors > tolerance``, removed where far below, and a
    repeated node (a control jump) at each of the normalised times ``jumps``."""
    tau = mesh.tau
    q = interval_orders(mesh, errors, order)
    new = [tau[_kept_nodes(tau, errors, q, tolerance)]]
    for k in np.flatnonzero((errors > tolerance) & (np.diff(tau) > 0)):
        n_add = int(np.clip(np.ceil((errors[k] / (SAFETY * tolerance)) ** (1.0 / q[k])) - 1, 1, MAX_POINTS_ADDED))
        new.append(np.linspace(tau[k], tau[k + 1], n_add + 2)[1:-1])
    tau_new = place_jumps(graded(np.sort(np.concatenate(new))), jumps)
    parent, added = _lineage(tau, errors, tau_new)
    return HMesh(tau_new, parent, added)


def _kept_nodes(tau: np.ndarray, errors: np.ndarray, q: np.ndarray, tolerance: float) -> np.ndarray:
    """False for an interior node between two intervals that merged would stay below
    ``REMOVAL_MARGIN tol`` (each error times ``2^q``); never two in a row, never a jump node
    or its neighbours, never below 3 nodes."""
    n = tau.size
    keep = np.ones(n, dtype=bool)
    near_jump = np.zeros(n, dtype=bool)
    for i in np.flatnonzero(np.diff(tau) == 0):
        near_jump[max(i - 1, 0):i + 3] = True
    merged = np.maximum(errors[:-1] * 2.0 ** q[:-1], errors[1:] * 2.0 ** q[1:])
    for i in range(1, n - 1):
        if (not near_jump[i] and keep[i - 1] and merged[i - 1] < REMOVAL_MARGIN * tolerance
                and n - np.count_nonzero(~keep) > 3):
            keep[i] = False
    return keep


def graded(tau: np.ndarray) -> np.ndarray:
    """``tau`` with intervals halved until neighbours differ by at most :data:`GRADING` (zero-length
    intervals, control jumps, are skipped: the intervals on their two sides are neighbours)."""
    for _ in range(64):
        nodes = np.unique(tau)
        h = np.diff(nodes)
        big = np.zeros(h.size, dtype=bool)
        big[:-1] |= h[:-1] > GRADING * h[1:]
        big[1:] |= h[1:] > GRADING * h[:-1]
        if not big.any():
            break
        extra = 0.5 * (nodes[:-1] + nodes[1:])[big]
        tau = np.sort(np.concatenate([tau, extra]))
    return tau


def place_jumps(tau: np.ndarray, jumps: np.ndarray) -> np.ndarray:
    """``tau`` with its control jumps moved to ``jumps``: repeated nodes become single, a node
    within a quarter of its interval of a new jump is dropped, and each jump is listed twice."""
    tau = np.unique(tau)
    jumps = np.unique(np.asarray(jumps, dtype=float))
    jumps = jumps[(jumps > tau[0]) & (jumps < tau[-1])]
    drop = np.zeros(tau.size, dtype=bool)
    for s in jumps:
        k = int(np.clip(np.searchsorted(tau, s) - 1, 0, tau.size - 2))
        h = tau[k + 1] - tau[k]
        for i in (k, k + 1):
            if 0 < i < tau.size - 1 and abs(tau[i] - s) < 0.25 * h:
                drop[i] = True
    return np.sort(np.concatenate([tau[~drop], jumps, jumps]))


def _lineage(tau_old: np.ndarray, errors: np.ndarray, tau_new: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each new interval the error of the old interval holding it and how many points that
    old interval gained (0 where it was not subdivided)."""
    mid = 0.5 * (tau_new[:-1] + tau_new[1:])
    k = np.clip(np.searchsorted(tau_old, mid, side="right") - 1, 0, tau_old.size - 2)
    positive = np.diff(tau_new) > 0
    pieces = np.bincount(k[positive], minlength=errors.size)
    added = np.where(positive, pieces[k] - 1, 0)
    return errors[k], np.maximum(added, 0)
