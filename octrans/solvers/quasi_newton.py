"""Quasi-Newton approximations of the Lagrangian Hessian for the SQP (``hessian=`` option).

- :class:`DenseBFGS`: one dense Powell-damped BFGS matrix (Nocedal & Wright 2006, Procedure
  18.2), for small NLPs;
- :class:`PartitionedBFGS`: the partitioned quasi-Newton method of Griewank & Toint (1982,
  "Partitioned variable metric updates for large structured optimization problems", Numer.
  Math. 39): the Lagrangian ``f + sum_r lam_r g_r`` is a sum of *element functions* that each
  depend on a few variables — a group of constraint rows with the same Jacobian support (one
  collocation interval's defects, for instance), restricted to the variables that enter it
  nonlinearly (linear rows have none), and, when the objective's Hessian is block diagonal,
  one element per block of ``f``.  Each element keeps a small dense damped-BFGS matrix on its
  own variables, updated from its own gradient difference; their sum is positive definite on
  the span of the elements, and its pattern — the union of the elements' dense blocks — is
  about that of the exact Hessian as the transcriptions assemble it from dense per-interval
  blocks (tether: 30 751 against 30 787 upper-triangle entries), so OSQP takes it as it is (no
  convexification) and a transcription with thousands of nodes costs a few small dense updates
  per node.

Both take the step ``s`` and the gradients of ``f`` and Jacobians of ``g`` at the old and new
point, with the new multipliers (N&W Eq. 18.13: ``y = grad L(z+, lam+) - grad L(z, lam+)``).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..errors import DefinitionError
from ..sparse import FixedPattern


def _damped_bfgs(B, S, Y):
    """Powell-damped BFGS update of a stack of matrices ``B[e]`` with steps ``S[e]``, ``Y[e]``
    (N&W Procedure 18.2); elements whose step is negligible are left alone."""
    Bs = np.einsum("eij,ej->ei", B, S)
    sBs = np.einsum("ei,ei->e", S, Bs)
    sy = np.einsum("ei,ei->e", S, Y)
    ss = np.einsum("ei,ei->e", S, S)
    ok = sBs > 1e-14 * np.maximum(ss, 1e-300)
    ok &= ss > 1e-28
    with np.errstate(divide="ignore", invalid="ignore"):
        theta = np.where(sy >= 0.2 * sBs, 1.0, 0.8 * sBs / (sBs - sy))
    R = theta[:, None] * Y + (1.0 - theta[:, None]) * Bs
    sr = np.einsum("ei,ei->e", S, R)
    ok &= sr > 0
    e = np.flatnonzero(ok)
    if e.size:
        B[e] += (np.einsum("ei,ej->eij", R[e], R[e]) / sr[e, None, None]
                 - np.einsum("ei,ej->eij", Bs[e], Bs[e]) / sBs[e, None, None])
    return e.size


def _nonlinear_supports(Jc, jr, jc, J_dependence) -> sp.csr_matrix:
    """Each row's nonlinear variables: ``J[r, c]`` depends on ``z_d``  =>  ``d2 g_r / dz_c dz_d != 0``,
    so ``c`` and ``d``; rows whose Jacobian is constant are linear and have none.  Without
    ``J_dependence`` (rows: the Jacobian's nonzeros in CSC order; columns: what they depend on)
    every variable of a row's support counts."""
    if J_dependence is None:
        pairs_r, pairs_c = jr, jc
    else:
        D = sp.csr_matrix(J_dependence)
        nonconst = np.diff(D.indptr) > 0
        pairs_r = np.concatenate([jr[nonconst], np.repeat(jr, np.diff(D.indptr))])
        pairs_c = np.concatenate([jc[nonconst], D.indices])
    N = sp.csr_matrix((np.ones(pairs_r.size), (pairs_r, pairs_c)), shape=Jc.shape)
    N.sum_duplicates()
    N.sort_indices()
    return N


def _constraint_elements(N: sp.csr_matrix):
    """The constraints' elements: rows with identical nonlinear supports; ``(elements, the
    element of each row or -1)``."""
    supports: dict[bytes, list[int]] = {}
    for r in range(N.shape[0]):
        cols = N.indices[N.indptr[r]:N.indptr[r + 1]]
        if cols.size:
            supports.setdefault(cols.astype(np.int64).tobytes(), []).append(r)
    elements = [np.frombuffer(key, dtype=np.int64) for key in supports]
    row_element = np.full(N.shape[0], -1)
    for e, rows in enumerate(supports.values()):
        row_element[rows] = e
    return elements, row_element


def _objective_elements(Hf_pattern, n: int) -> list[np.ndarray]:
    """The objective's elements: the blocks of its Hessian (``f`` is separable across them)."""
    Hf = sp.csr_matrix(abs(sp.csc_matrix(Hf_pattern)))
    Hf = Hf + Hf.T
    if not Hf.nnz:
        return []
    _, label = connected_components(Hf, directed=False)
    touched = np.zeros(n, dtype=bool)
    touched[Hf.nonzero()[0]] = True
    return [np.flatnonzero(label == c).astype(np.int64) for c in np.unique(label[touched])]


class DenseBFGS:
    """One dense damped-BFGS matrix of size ``n`` (refused above ``limit`` variables)."""

    def __init__(self, n: int, limit: int = 3000):
        if n > limit:
            raise DefinitionError(
                f"sqp option hessian='bfgs' keeps a dense {n}x{n} matrix; use hessian='partitioned-bfgs' "
                f"(sparse) or hessian='exact' for NLPs with more than {limit} variables")
        self.B = np.eye(n)
        self.updates = 0

    def pattern(self) -> sp.csc_matrix:
        return sp.csc_matrix(np.ones_like(self.B))

    def matrix(self) -> sp.csc_matrix:
        return sp.csc_matrix(self.B)

    def update(self, s, grad, grad_old, J, J_old, lam_g):
        y = grad + J.T @ lam_g - (grad_old + J_old.T @ lam_g)
        B = self.B[None]
        self.updates += _damped_bfgs(B, s[None], np.asarray(y)[None])
        self.B = B[0]


class PartitionedBFGS:
    """Element-wise damped BFGS on the partially separable Lagrangian (see the module doc).

    ``J_pattern`` is the constraint Jacobian's sparsity, ``Hf_pattern`` the objective Hessian's.
    """

    MAX_ELEMENT = 400  # variables in one element (dense k x k); beyond it the structure is not there

    def __init__(self, J_pattern: sp.spmatrix, Hf_pattern: sp.spmatrix, n: int,
                 J_dependence: sp.spmatrix | None = None):
        self.n = n
        Jc = sp.csc_matrix(J_pattern, dtype=float)
        Jc.sort_indices()
        jr = Jc.indices
        jc = np.repeat(np.arange(Jc.shape[1]), np.diff(Jc.indptr))
        elements, row_element = _constraint_elements(_nonlinear_supports(Jc, jr, jc, J_dependence))
        n_obj0 = len(elements)
        elements += _objective_elements(Hf_pattern, n)
        sizes = np.array([e.size for e in elements], dtype=int)
        if sizes.size and sizes.max() > self.MAX_ELEMENT:
            raise DefinitionError(
                f"sqp option hessian='partitioned-bfgs': one element function couples {sizes.max()} variables "
                f"(at most {self.MAX_ELEMENT}); the Lagrangian is not partially separable enough, use "
                "hessian='exact'")
        slot_start = self._size_classes(elements, sizes)
        # (element, variable) -> slot, for every variable of every element
        ev_e = np.repeat(np.arange(sizes.size), sizes)
        ev_var = np.concatenate(elements + [np.zeros(0, dtype=np.int64)])
        ev_slot = slot_start[ev_e] + np.arange(ev_e.size) - np.repeat(np.cumsum(sizes) - sizes, sizes)
        ev_key = ev_e.astype(np.int64) * n + ev_var  # sorted: elements in order, variables sorted
        # where each Jacobian nonzero (r, col) lands: the slot of col in the element of row r (a
        # linear variable of the row has a constant entry: its difference is zero, it is dropped)
        self.J_fixed = FixedPattern(Jc)
        je = row_element[jr]
        key = je.astype(np.int64) * n + jc
        pos = np.minimum(np.searchsorted(ev_key, key), max(ev_key.size - 1, 0))
        self.J_keep = np.flatnonzero((je >= 0) & (ev_key[pos] == key)) if ev_key.size else np.zeros(0, dtype=int)
        self.J_row, self.J_slot = jr[self.J_keep], ev_slot[pos[self.J_keep]]
        self.obj_slots = ev_slot[ev_e >= n_obj0]
        self._assembled_pattern()
        self.elements = len(elements)
        self.updates = 0
        self.floor = 1e-8  # a small multiple of I: variables in no element still get curvature

    def _size_classes(self, elements, sizes) -> np.ndarray:
        """Elements of equal size are updated together, ``B[class]`` of shape ``(E, k, k)``; slots:
        the elements' variables, stacked class by class.  Returns each element's first slot."""
        self.classes = []
        slot_start = np.zeros(sizes.size, dtype=np.int64)
        offset = 0
        for k in np.unique(sizes):
            members = np.flatnonzero(sizes == k)
            var = np.stack([elements[e] for e in members])
            self.classes.append({"k": int(k), "members": members, "var": var, "B": None, "start": offset})
            slot_start[members] = offset + k * np.arange(members.size)
            offset += members.size * k
        self.n_slots = offset
        self.slot_var = np.empty(offset, dtype=np.int64)
        for c in self.classes:
            self.slot_var[c["start"]:c["start"] + c["var"].size] = c["var"].ravel()
        return slot_start

    def _assembled_pattern(self):
        """The assembled matrix: every element's k x k block summed into one fixed CSC pattern."""
        rows, cols = [], []
        for c in self.classes:
            V = c["var"]
            rows.append(np.repeat(V, c["k"], axis=1).ravel())
            cols.append(np.tile(V, (1, c["k"])).ravel())
        rows = np.concatenate(rows + [np.arange(self.n)])
        cols = np.concatenate(cols + [np.arange(self.n)])
        self.P_fixed = FixedPattern(sp.csc_matrix((np.ones(rows.size), (rows, cols)), shape=(self.n, self.n)))
        self.entry_pos = self.P_fixed.positions(rows, cols)

    def pattern(self) -> sp.csc_matrix:
        return self.P_fixed.matrix(np.ones(self.P_fixed.nnz))

    def _blocks(self):
        for c in self.classes:
            if c["B"] is None:
                c["B"] = np.repeat(np.eye(c["k"])[None], c["members"].size, axis=0)
        return np.concatenate([c["B"].ravel() for c in self.classes] + [np.zeros(0)])

    def matrix(self) -> sp.csc_matrix:
        """The sum of the element matrices (symmetric, full pattern)."""
        vals = np.concatenate([self._blocks(), np.full(self.n, self.floor)])
        data = np.bincount(self.entry_pos, weights=vals, minlength=self.P_fixed.nnz)
        return self.P_fixed.matrix(data)

    def element_gradient_change(self, grad, grad_old, J, J_old, lam_g) -> np.ndarray:
        """``y`` of every element, stacked by slot: the element's own gradient difference."""
        dJ = (self.J_fixed.values(J) - self.J_fixed.values(J_old))[self.J_keep] * lam_g[self.J_row]
        y = np.bincount(self.J_slot, weights=dJ, minlength=self.n_slots).astype(float)
        if self.obj_slots.size:
            y[self.obj_slots] += (grad - grad_old)[self.slot_var[self.obj_slots]]
        return y

    def update(self, s, grad, grad_old, J, J_old, lam_g):
        self._blocks()
        y = self.element_gradient_change(grad, grad_old, J, J_old, lam_g)
        S_all = s[self.slot_var]
        first = self.updates == 0
        for c in self.classes:
            E, k = c["members"].size, c["k"]
            sl = slice(c["start"], c["start"] + E * k)
            S, Y = S_all[sl].reshape(E, k), y[sl].reshape(E, k)
            if first:  # scale each B0 = sigma I by y'y / s'y before the first update (N&W Eq. 6.20)
                sy = np.einsum("ei,ei->e", S, Y)
                yy = np.einsum("ei,ei->e", Y, Y)
                moved = np.einsum("ei,ei->e", S, S) > 1e-28  # else sigma would be round-off
                sigma = np.where(moved & (sy > 1e-300), yy / np.maximum(sy, 1e-300), 1.0)
                c["B"] = np.eye(k)[None] * np.clip(sigma, 1e-6, 1e6)[:, None, None]
            _damped_bfgs(c["B"], S, Y)
            # damping drives the curvature of (partly) linear elements to zero; keep every element
            # uniformly positive definite (eigenvalues >= 1e-6 of its largest), so their sum is too
            lam, V = np.linalg.eigh(c["B"])
            floor = 1e-6 * np.maximum(lam[:, -1:], 1e-8)
            if np.any(lam < floor):
                c["B"] = np.einsum("eij,ej,ekj->eik", V, np.maximum(lam, floor), V)
        self.updates += 1
