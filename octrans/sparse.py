"""Small sparse-matrix helpers between CasADi and scipy."""
from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.sparse as sp


def scipy_to_casadi(M: sp.spmatrix) -> ca.DM:
    """A scipy sparse matrix as a CasADi DM with the same pattern, built from its CSC arrays
    (``ca.DM(M)`` itself takes 9 s for a 2-million-entry matrix, this 1 s)."""
    M = sp.csc_matrix(M)
    M.sum_duplicates()
    M.sort_indices()
    return ca.DM(ca.Sparsity(M.shape[0], M.shape[1], M.indptr.tolist(), M.indices.tolist()), M.data)


def unique_integers(values: np.ndarray) -> np.ndarray:
    """The sorted distinct values of an integer array: sort and compare neighbours
    (``np.unique`` took 6.7 s on 5 million int64 keys with numpy 2, this 0.14 s)."""
    v = np.sort(np.asarray(values).ravel())
    return v[np.concatenate([[True], v[1:] != v[:-1]])] if v.size else v


def casadi_to_scipy(M: ca.DM) -> sp.csc_matrix:
    """A CasADi DM as a scipy CSC matrix with the same structural pattern."""
    s = M.sparsity()
    return sp.csc_matrix((np.asarray(M.nonzeros(), dtype=float), np.asarray(s.row()), np.asarray(s.colind())),
                         shape=M.shape)


def pattern_of(s: ca.Sparsity) -> tuple[np.ndarray, np.ndarray, tuple[int, int]]:
    """(row indices, column pointers, shape) of a CasADi sparsity."""
    return np.asarray(s.row()), np.asarray(s.colind()), (s.size1(), s.size2())


class NumericFunction:
    """A CasADi Function evaluated into preallocated numpy arrays (CasADi's ``Function.buffer``).

    No DM is built per call and no sparsity is converted: inputs are copied into fixed buffers,
    outputs are the nonzeros of each output (copies), and :meth:`csc` wraps those of a sparse
    output in a CSC matrix on the output's cached pattern.  About 5 ms per call less than
    ``f(z)`` plus :func:`casadi_to_scipy` for the librating tether's Hessian (30 000 nonzeros).
    """

    def __init__(self, f: ca.Function):
        self.f = f
        self._buffer, self._evaluate = f.buffer()
        self._args = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
        self._res = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
        for i, a in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self._res):
            self._buffer.set_res(i, memoryview(r))
        self._patterns = {}

    def __call__(self, *args) -> list[np.ndarray]:
        for buf, value in zip(self._args, args):
            buf[:] = np.ravel(value) if np.ndim(value) else value
        self._evaluate()
        return [r.copy() for r in self._res]

    def _pattern(self, i: int):
        if i not in self._patterns:
            s = self.f.sparsity_out(i)
            self._patterns[i] = (np.asarray(s.row(), dtype=np.int32), np.asarray(s.colind(), dtype=np.int32),
                                 (s.size1(), s.size2()), np.asarray(s.find(), dtype=np.int64) if not s.is_dense() else None)
        return self._patterns[i]

    def csc(self, i: int, nonzeros: np.ndarray) -> sp.csc_matrix:
        """Output ``i``'s ``nonzeros`` as a CSC matrix of its (cached) structural pattern."""
        row, colind, shape, _ = self._pattern(i)
        return sp.csc_matrix((nonzeros, row, colind), shape=shape)

    def dense(self, i: int, nonzeros: np.ndarray) -> np.ndarray:
        """Output ``i``'s ``nonzeros`` as a dense flat array (column-major; structural zeros are 0)."""
        _, _, shape, where = self._pattern(i)
        if where is None:
            return nonzeros
        out = np.zeros(shape[0] * shape[1])
        out[where] = nonzeros
        return out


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

    def values(self, M: sp.spmatrix, upper: bool = False) -> np.ndarray:
        """Values of ``M`` in the pattern's order (entries outside the pattern are an error);
        ``upper=True``: of ``M``'s upper triangle only (``M`` symmetric, the pattern upper).

        The positions are remembered for the last CSC or CSR structure seen: an SQP passes matrices of
        one structure every iteration, and then this is one scatter."""
        compressed = sp.issparse(M) and M.format in ("csc", "csr") and M.has_canonical_format
        if compressed and self._last is not None:
            fmt, indptr, indices, keep, pos, was_upper = self._last
            if fmt == M.format and was_upper == upper and np.array_equal(indptr, M.indptr) \
                    and np.array_equal(indices, M.indices):
                return np.bincount(pos, weights=M.data[keep] if keep is not None else M.data, minlength=self.nnz)
        coo = sp.coo_matrix(M)
        keep = None
        if upper:  # coo_matrix of a canonical CSC/CSR keeps its storage order
            keep = np.flatnonzero(coo.row <= coo.col)
            rows, cols, data = coo.row[keep], coo.col[keep], coo.data[keep]
        else:
            rows, cols, data = coo.row, coo.col, coo.data
        pos = np.minimum(self.positions(rows, cols), self.nnz - 1)
        if rows.size and not np.all(self.keys[pos] == cols.astype(np.int64) * self.shape[0] + rows):
            raise ValueError("matrix has entries outside the fixed sparsity pattern")
        if compressed:
            self._last = (M.format, M.indptr.copy(), M.indices.copy(), keep, pos, upper)
        out = np.zeros(self.nnz)
        np.add.at(out, pos, data)
        return out

    def matrix(self, values: np.ndarray) -> sp.csc_matrix:
        return sp.csc_matrix((values, self.indices, self.indptr), shape=self.shape)
