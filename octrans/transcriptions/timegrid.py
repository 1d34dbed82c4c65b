"""The times of a local scheme's mesh as affine functions of the NLP's time variables.

A mesh of normalised node times ``tau`` is split into arcs at some of its control jumps (a
time listed twice).  With ``B = [t0, s_1, ..., s_S, tf]`` the arc boundaries, a point at
fraction ``f`` of arc ``a`` is at ``t = (1 - f) B_a + f B_{a+1}``: interval start times,
interval lengths and midpoints are affine in ``B``, so the structured Jacobian and Hessian
(:mod:`.hessian`) take them as they take ``t0`` and ``tf``.

Without free jumps there is one arc and ``t = t0 + (tf - t0) tau``.  With them the jump times
``s_j`` are decision variables and the nodes of each arc keep their relative places: the
switch times of a bang-bang control are then found by the NLP itself, as in the multi-interval
method of Agamawi, Hager & Rao (*SIAM J. Sci. Comput.* 42 (2020) B374-B408, arXiv 1905.11895),
where each bang arc's duration is a variable.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..sparse import scipy_to_casadi

#: the shortest arc between free jumps, as a fraction of the horizon: an arc the NLP would
#: close keeps its nodes apart (and the mesh valid) at this length
MIN_ARC = 1e-6


@dataclass(frozen=True)
class TimeMap:
    """Times of ``K`` points: ``t_k = w[k, 0] B[a_k] + w[k, 1] B[a_k + 1]``."""

    arc: np.ndarray      # (K,) int
    weights: np.ndarray  # (K, 2)

    def block(self, B_index: np.ndarray, t_scale: float) -> tuple[np.ndarray, np.ndarray]:
        """``(index, coef)`` of shape (K, 1, 2) over the NLP's variables (:mod:`.hessian`);
        ``B_index`` holds each boundary's variable, -1 for a fixed time (it contributes nothing)."""
        ends = np.stack([self.arc, self.arc + 1], axis=1)
        idx = B_index[ends]
        coef = np.where(idx >= 0, self.weights * t_scale, 0.0)
        return np.maximum(idx, 0)[:, None, :], coef[:, None, :]

    def matrix(self, n_boundaries: int) -> sp.csr_matrix:
        """The sparse (K, S + 2) matrix of the map."""
        K = self.arc.size
        rows = np.repeat(np.arange(K), 2)
        cols = np.stack([self.arc, self.arc + 1], axis=1).ravel()
        M = sp.csr_matrix((self.weights.ravel(), (rows, cols)), shape=(K, n_boundaries))
        M.eliminate_zeros()          # a node at an arc's end depends on that end only
        return M

    def value(self, B):
        """The times (1 x K) for symbolic (MX column) or numeric boundaries ``B``."""
        M = self.matrix(int(B.shape[0]))
        if isinstance(B, ca.MX):
            return ca.mtimes(scipy_to_casadi(M.tocsc()), B).T
        return (M @ np.asarray(B, dtype=float).ravel())[None, :]


class TimeGrid:
    """The node, interval and midpoint times of a local mesh ``tau`` (normalised; a time listed
    twice is a control jump), with the jumps' times free when ``free_jumps``."""

    def __init__(self, tau: np.ndarray, free_jumps: bool = False):
        self.tau = np.asarray(tau, dtype=float)
        jump = np.flatnonzero(np.diff(self.tau) == 0) if free_jumps else np.zeros(0, int)
        #: the intervals of zero length whose time is a variable, and the arcs' normalised edges
        #: on this mesh
        self.jump_intervals = jump
        self.edges = np.concatenate([[0.0], self.tau[jump], [1.0]])
        n_int = self.tau.size - 1
        arc = np.searchsorted(jump, np.arange(n_int), side="left")  # jumps strictly before k
        arc = arc + np.isin(np.arange(n_int), jump)                   # a jump interval opens its next arc
        width = np.diff(self.edges)[arc]
        fl = (self.tau[:-1] - self.edges[arc]) / width
        fr = (self.tau[1:] - self.edges[arc]) / width
        fl[jump] = fr[jump] = 0.0
        self._arc, self._fl, self._fr = arc, fl, fr

    @property
    def arcs(self) -> int:
        """The number of arcs (one more than the free jumps)."""
        return self.switches + 1

    @property
    def interval_arc(self) -> np.ndarray:
        """The arc of each interval (a jump interval: the arc it opens)."""
        return self._arc

    @property
    def node_arc(self) -> np.ndarray:
        """The arc of each node (the first copy of a jump node ends the arc before it)."""
        arc = np.append(self._arc, self._arc[-1])
        arc[self.jump_intervals] -= 1
        return arc

    @property
    def switches(self) -> int:
        """The number of free jump times."""
        return int(self.jump_intervals.size)

    @property
    def left(self) -> TimeMap:
        """Each interval's start."""
        return TimeMap(self._arc, np.stack([1 - self._fl, self._fl], axis=1))

    @property
    def length(self) -> TimeMap:
        """Each interval's length."""
        d = self._fr - self._fl
        return TimeMap(self._arc, np.stack([-d, d], axis=1))

    @property
    def midpoint(self) -> TimeMap:
        """Each interval's midpoint."""
        fm = 0.5 * (self._fl + self._fr)
        return TimeMap(self._arc, np.stack([1 - fm, fm], axis=1))

    @property
    def nodes(self) -> TimeMap:
        """Every node: the start of its interval, the last node the end of the last one."""
        last = self._arc[-1]
        return TimeMap(np.append(self._arc, last),
                       np.vstack([np.stack([1 - self._fl, self._fl], axis=1), [[1 - self._fr[-1], self._fr[-1]]]]))

    def boundary_index(self, V) -> np.ndarray:
        """The variable index of each arc boundary ``[t0, s_1, ..., s_S, tf]`` (-1: fixed)."""
        s = V["jumps"].start + np.arange(self.switches) if self.switches else np.zeros(0, int)
        return np.concatenate([[V["t0"].start if "t0" in V else -1], s, [V["tf"].start if "tf" in V else -1]])

    def boundaries(self, jumps, t0, tf):
        """``B`` from the jump times (MX or array) and the end times."""
        if isinstance(t0, ca.MX) or isinstance(tf, ca.MX) or isinstance(jumps, ca.MX):
            return ca.vertcat(t0, jumps, tf) if self.switches else ca.vertcat(t0, tf)
        return np.concatenate([[t0], np.ravel(jumps), [tf]])

    def arc_rows(self, B):
        """``B_{a+1} - B_a - MIN_ARC (tf - t0)`` for each arc: rows that must be >= 0 (linear in
        the time variables), so the arcs keep their order and every node its place."""
        return B[1:] - B[:-1] - MIN_ARC * (B[-1] - B[0])

    def jump_guess(self, t0: float, tf: float) -> np.ndarray:
        """The jump times of this mesh on ``[t0, tf]``."""
        return t0 + (tf - t0) * self.edges[1:-1]
