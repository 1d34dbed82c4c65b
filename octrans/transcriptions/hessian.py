"""Structure-aware Hessian of the Lagrangian for transcribed NLPs.

A transcription's Lagrangian is a sum of small terms, each a function of a few "local"
arguments ``w`` (one interval's node states and controls, the parameters, the interval's
start time and step; one node for a path constraint; the end points for the objective and
events), and each local argument is an *affine* function of the flat variables ``z``:
``w_k = A_k z + const`` (variable scaling, ``t_k = t0 + (tf - t0) tau_k``).  Hence

    ``H(z) = sum_k A_k' H_k(w_k) A_k``,

with ``H_k`` the small dense Hessian of term ``k``.  The ``H_k`` come from one CasADi
function applied to every instance with ``Function.map``, and the contraction with the
constant ``A_k`` is one constant sparse matrix–vector product onto the nonzeros of ``triu(H)``.
Compared with differentiating the assembled NLP graph (which colours the whole banded
Hessian and sweeps the graph once per colour) this evaluates each small Hessian once.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse as sp


@dataclass
class Term:
    """``instances`` copies of ``hess(w, weights) -> dense H_k``.

    ``index[k, i, r]`` / ``coef[k, i, r]``: local argument ``i`` of instance ``k`` is
    ``sum_r coef[k, i, r] * z[index[k, i, r]]`` (+ a constant); ``coef == 0`` pads.
    ``args``: the MX arguments (each ``dim_i x instances``) to call the mapped function with.
    """

    hess: ca.Function          # (w, *weights) -> H (dim x dim), for one instance
    index: np.ndarray          # (instances, dim, R) int
    coef: np.ndarray           # (instances, dim, R) float
    args: list                 # MX values for every input of ``hess``, horizontally stacked


def local_hessian(fn: ca.Function, n_weights_inputs: int) -> ca.Function:
    """Hessian w.r.t. its first input (the stacked local arguments) of the scalar output of ``fn``."""
    ins = [ca.SX.sym(fn.name_in(i), fn.sparsity_in(i)) for i in range(fn.n_in())]
    out = fn(*ins)
    out = out[0] if isinstance(out, (list, tuple)) else out
    H, _ = ca.hessian(out, ins[0])
    return ca.Function(fn.name() + "_hess", ins, [ca.densify(H)])


def assemble(terms: list[Term], nz: int) -> tuple[ca.Sparsity, ca.MX]:
    """The sparsity of ``triu(H)`` and an MX column of its nonzeros (CasADi's CCS order)."""
    rows_all, cols_all, maps = [], [], []
    for t in terms:
        K, dim, R = t.index.shape
        # all (k, i, j, r, s) combinations of the affine maps
        ii, jj = np.meshgrid(np.arange(dim), np.arange(dim), indexing="ij")
        a = t.index[:, ii, :, None]            # (K, dim, dim, R, 1)
        b = t.index[:, jj, None, :]            # (K, dim, dim, 1, R)
        ca_ = t.coef[:, ii, :, None] * t.coef[:, jj, None, :]
        a, b = np.broadcast_arrays(a, b)
        ca_ = np.broadcast_to(ca_, a.shape)
        src = (np.arange(K)[:, None, None, None, None] * dim * dim + jj[None, :, :, None, None] * dim
               + ii[None, :, :, None, None])  # column-major flat index into the mapped output
        src = np.broadcast_to(src, a.shape)
        keep = (ca_ != 0) & (a <= b)
        maps.append((a[keep], b[keep], ca_[keep], src[keep], K * dim * dim))
        rows_all.append(a[keep])
        cols_all.append(b[keep])
    rows = np.concatenate(rows_all) if rows_all else np.zeros(0, int)
    cols = np.concatenate(cols_all) if cols_all else np.zeros(0, int)
    # global triu pattern in CCS order (column-major): key = col * nz + row
    keys = np.unique(cols.astype(np.int64) * nz + rows)
    pattern_cols, pattern_rows = keys // nz, keys % nz
    colind = np.searchsorted(pattern_cols, np.arange(nz + 1))
    sparsity = ca.Sparsity(nz, nz, colind.tolist(), pattern_rows.tolist())
    total = None
    for t, (a, b, c, src, nsrc) in zip(terms, maps):
        pos = np.searchsorted(keys, b.astype(np.int64) * nz + a)
        M = sp.csc_matrix((c, (pos, src)), shape=(keys.size, nsrc))
        K = t.index.shape[0]
        Hk = t.hess.map(K, "thread", 2)(*t.args) if K > 50 else t.hess.map(K)(*t.args)  # dim x (dim * K)
        vals = ca.mtimes(ca.DM(M), ca.vec(Hk))
        total = vals if total is None else total + vals
    if total is None:
        total = ca.MX(0, 1)
    return sparsity, total


def affine_index(blocks: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Stack per-argument ``(index, coef)`` arrays of shape (K, dim_i, R_i) along ``dim``."""
    R = max(b[0].shape[2] for b in blocks)
    idx, cf = [], []
    for index, coef in blocks:
        pad = R - index.shape[2]
        idx.append(np.pad(index, ((0, 0), (0, 0), (0, pad))))
        cf.append(np.pad(coef, ((0, 0), (0, 0), (0, pad))))
    return np.concatenate(idx, axis=1), np.concatenate(cf, axis=1)
