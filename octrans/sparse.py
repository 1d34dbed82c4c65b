"""Small sparse-matrix helpers between CasADi and scipy."""
from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.sparse as sp


def casadi_to_scipy(M: ca.DM) -> sp.csc_matrix:
    """A CasADi DM as a scipy CSC matrix with the same structural pattern."""
    s = M.sparsity()
    return sp.csc_matrix((np.asarray(M.nonzeros(), dtype=float), np.asarray(s.row()), np.asarray(s.colind())),
                         shape=M.shape)


def pattern_of(s: ca.Sparsity) -> tuple[np.ndarray, np.ndarray, tuple[int, int]]:
    """(row indices, column pointers, shape) of a CasADi sparsity."""
    return np.asarray(s.row()), np.asarray(s.colind()), (s.size1(), s.size2())


class FixedPattern:
    """Scatter the entries of matrices whose pattern is a subset of a fixed CSC pattern.

    OSQP is set up once on a fixed sparsity and then given new values in that pattern's order.
    """

    def __init__(self, pattern: sp.spmatrix):
        p = sp.csc_matrix(pattern)
        p.sum_duplicates()
        p.sort_indices()
        self.shape = p.shape
        self.indices, self.indptr = p.indices.copy(), p.indptr.copy()
        cols = np.repeat(np.arange(p.shape[1]), np.diff(p.indptr))
        self.keys = cols.astype(np.int64) * p.shape[0] + p.indices
        self.nnz = self.keys.size
        self._last = None  # (format, indptr, indices, positions) of the last CSC/CSR structure

    def positions(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """Indices into the pattern's values of the entries ``(rows[i], cols[i])`` (all in it)."""
        return np.searchsorted(self.keys, np.asarray(cols, np.int64) * self.shape[0] + np.asarray(rows, np.int64))

    def values(self, M: sp.spmatrix) -> np.ndarray:
        """Values of ``M`` in the pattern's order (entries outside the pattern are an error).

        The positions are remembered for the last CSC or CSR structure seen: an SQP passes matrices of
        one structure every iteration, and then this is one scatter."""
        compressed = sp.issparse(M) and M.format in ("csc", "csr") and M.has_canonical_format
        if compressed and self._last is not None:
            fmt, indptr, indices, pos = self._last
            if fmt == M.format and np.array_equal(indptr, M.indptr) and np.array_equal(indices, M.indices):
                return np.bincount(pos, weights=M.data, minlength=self.nnz)
        coo = sp.coo_matrix(M)
        pos = np.minimum(self.positions(coo.row, coo.col), self.nnz - 1)
        if coo.nnz and not np.all(self.keys[pos] == coo.col.astype(np.int64) * self.shape[0] + coo.row):
            raise ValueError("matrix has entries outside the fixed sparsity pattern")
        if compressed:  # coo_matrix of a canonical CSC/CSR keeps its storage order
            self._last = (M.format, M.indptr.copy(), M.indices.copy(), pos)
        out = np.zeros(self.nnz)
        np.add.at(out, pos, coo.data)
        return out

    def matrix(self, values: np.ndarray) -> sp.csc_matrix:
        return sp.csc_matrix((values, self.indices, self.indptr), shape=self.shape)
