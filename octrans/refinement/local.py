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
#: neighbouring intervals differ in length by at most this factor (the default of a scheme's
#: ``mesh_grading``): the spacing grows at most geometrically away from a refined region
GRADING = 2.0


@dataclass(frozen=True)
class HMesh:
    """Normalised node times ``tau`` (a time listed twice is a control jump: a zero-length
    interval), and for each interval the error of the interval it came from on the previous
    mesh and the points that were added to that one (for the observed orders)."""

    tau: np.ndarray
    parent_error: np.ndarray
    added: np.ndarray
    #: the nodes of the previous mesh that building this one removed
    removed: int = 0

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


def refine_everywhere(mesh: HMesh, errors: np.ndarray, tolerance: float, order: int, jumps: np.ndarray) -> HMesh:
    """The next mesh when local refinement has stalled: every interval split into the same number
    ``m = (eps_max / (SAFETY tol))^(1/p)`` of equal pieces (at least 2, at most
    ``1 + MAX_POINTS_ADDED``), which keeps the mesh's grading, plus the jumps."""
    worst = float(np.max(errors)) if errors.size else 0.0
    factor = (worst / (SAFETY * tolerance)) ** (1.0 / order) if worst > 0 else 1.0
    return split_intervals(mesh, errors, int(np.clip(np.ceil(factor), 2, 1 + MAX_POINTS_ADDED)), jumps)


def split_intervals(mesh: HMesh, errors: np.ndarray, pieces: int, jumps: np.ndarray) -> HMesh:
    """Every interval of ``mesh`` (whose estimate is ``errors``) split into ``pieces`` equal ones,
    plus the ``jumps``."""
    nodes = np.unique(mesh.tau)
    fine = (nodes[:-1, None] + np.diff(nodes)[:, None] * np.arange(pieces)[None, :] / pieces).ravel()
    tau_new = place_jumps(np.append(fine, nodes[-1]), jumps)
    parent, added = _lineage(mesh.tau, errors, tau_new)
    return HMesh(tau_new, parent, added)


def refine_h(mesh: HMesh, errors: np.ndarray, tolerance: float, order: int, jumps: np.ndarray,
             grading: float = GRADING, protected: np.ndarray | None = None,
             removal_margin: float = REMOVAL_MARGIN, refine_above: float | None = None) -> HMesh:
    """The next mesh: points added where ``errors > refine_above`` (default: the tolerance; the
    points an interval gets are for the tolerance), removed where merged intervals would stay
    below ``removal_margin`` times the tolerance (never a node marked in ``protected``; 0: none
    removed), and a repeated node (a control jump) at each of the normalised times ``jumps``."""
    tau = mesh.tau
    q = interval_orders(mesh, errors, order)
    keep = _kept_nodes(tau, errors, q, removal_margin * tolerance)
    if protected is not None:
        keep |= protected
    new = [tau[keep]]
    above = tolerance if refine_above is None else refine_above
    for k in np.flatnonzero((errors > above) & (np.diff(tau) > 0)):
        n_add = int(np.clip(np.ceil((errors[k] / (SAFETY * tolerance)) ** (1.0 / q[k])) - 1, 1, MAX_POINTS_ADDED))
        new.append(np.linspace(tau[k], tau[k + 1], n_add + 2)[1:-1])
    tau_new = place_jumps(graded(np.sort(np.concatenate(new)), grading), jumps)
    parent, added = _lineage(tau, errors, tau_new)
    return HMesh(tau_new, parent, added, removed=int(np.count_nonzero(~keep)))


def _kept_nodes(tau: np.ndarray, errors: np.ndarray, q: np.ndarray, limit: float) -> np.ndarray:
    """False for an interior node between two intervals that merged would stay below ``limit``
    (each error times ``2^q``); never two in a row, never a jump node or its neighbours, never
    below 3 nodes."""
    n = tau.size
    keep = np.ones(n, dtype=bool)
    near_jump = np.zeros(n, dtype=bool)
    for i in np.flatnonzero(np.diff(tau) == 0):
        near_jump[max(i - 1, 0):i + 3] = True
    merged = np.maximum(errors[:-1] * 2.0 ** q[:-1], errors[1:] * 2.0 ** q[1:])
    for i in range(1, n - 1):
        if (not near_jump[i] and keep[i - 1] and merged[i - 1] < limit
                and n - np.count_nonzero(~keep) > 3):
            keep[i] = False
    return keep


def graded(tau: np.ndarray, ratio: float = GRADING) -> np.ndarray:
    """``tau`` re-spaced so that neighbouring intervals differ in length by at most about
    ``ratio`` (zero-length intervals, control jumps, are skipped: the intervals on their two
    sides are neighbours, and the caller's :func:`place_jumps` puts the jumps back); a mesh that
    already satisfies it is returned unchanged.

    The spacing ``s(t)`` is each node's smaller interval, limited to grow at most as
    ``ln(ratio) |t - t_i|`` away from every node (the Lipschitz envelope, two passes) and linear
    between nodes; the new nodes equidistribute ``int dt / s(t)`` (Betts Sec. 4.7.4), so the
    mesh is at least as fine as ``tau`` everywhere, and where ``s`` grows at that slope the
    intervals grow by ``exp(ln(ratio)) = ratio`` each.  (Re-spacing only the offending runs and
    keeping the other nodes was tried: rounding each run's count up cascades, 21 -> 101833 nodes
    at ratio 1.2 on a two-spacing mesh.)
    """
    nodes = np.unique(tau)
    h = np.diff(nodes)
    if h.size < 2 or np.all(np.maximum(h[1:] / h[:-1], h[:-1] / h[1:]) <= ratio * (1 + 1e-9)):
        return tau
    s = _lipschitz_spacing(nodes, h, np.log(ratio))
    sa, sb = s[:-1], s[1:]
    ds = sb - sa
    flat = np.abs(ds) <= 1e-12 * sa
    safe = np.where(flat, 1.0, ds)
    density = np.where(flat, h / sa, h * np.log(np.where(flat, 1.0, sb / sa)) / safe)   # int dt / s
    cumulative = np.concatenate([[0.0], np.cumsum(density)])
    count = int(np.ceil(cumulative[-1] - 1e-9))
    targets = np.arange(1, count) * cumulative[-1] / count
    k = np.clip(np.searchsorted(cumulative, targets, side="right") - 1, 0, h.size - 1)
    c = targets - cumulative[k]                            # the density still to cover in interval k
    step = np.where(flat[k], sa[k] * c, sa[k] * np.expm1(c * ds[k] / h[k]) * h[k] / safe[k])
    return np.concatenate([nodes[:1], nodes[k] + step, nodes[-1:]])


def _lipschitz_spacing(nodes: np.ndarray, h: np.ndarray, slope: float) -> np.ndarray:
    """At each node the smallest ``min(h_adjacent(t_j)) + slope |t_i - t_j|`` over all nodes j:
    ``slope t_i + min_{j <= i} (s_j - slope t_j)`` from the left, and its mirror from the right,
    each a running minimum."""
    s = np.minimum(np.concatenate([h[:1], h]), np.concatenate([h, h[-1:]]))
    left = slope * nodes + np.minimum.accumulate(s - slope * nodes)
    right = -slope * nodes + np.minimum.accumulate((s + slope * nodes)[::-1])[::-1]
    return np.minimum(left, right)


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
