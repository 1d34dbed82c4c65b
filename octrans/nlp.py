"""The nonlinear program a transcription produces and a solver consumes.

A solver sees only an :class:`NLP`: scaled variables ``z`` with bounds, an objective, constraints
with bounds, and CasADi functions for the derivatives with their sparsity.  The :class:`Layout`
maps the flat vector to named blocks (node states and controls, parameters, times) in user units.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Block:
    """A named slice of a flat vector, reshaped column-major to ``shape``, times ``scale``."""

    name: str
    start: int
    shape: tuple[int, int]
    scale: np.ndarray  # broadcastable to shape

    @property
    def size(self) -> int:
        return self.shape[0] * self.shape[1]

    @property
    def stop(self) -> int:
        return self.start + self.size

    @property
    def slice(self) -> slice:
        return slice(self.start, self.stop)


@dataclass
class Layout:
    """Named blocks of a flat vector (variables or constraints)."""

    blocks: dict[str, Block] = field(default_factory=dict)
    size: int = 0

    def add(self, name: str, shape: tuple[int, int], scale=1.0) -> Block:
        scale = np.broadcast_to(np.asarray(scale, dtype=float), shape).copy() if shape[0] * shape[1] else np.ones(shape)
        block = Block(name, self.size, shape, scale)
        self.blocks[name] = block
        self.size += block.size
        return block

    def __contains__(self, name: str) -> bool:
        return name in self.blocks

    def __getitem__(self, name: str) -> Block:
        return self.blocks[name]

    def unpack(self, vec: np.ndarray, name: str, *, unscale: bool = True) -> np.ndarray:
        """Block ``name`` of ``vec`` as an array of its shape; in user units if ``unscale``."""
        b = self.blocks[name]
        arr = np.asarray(vec, dtype=float).ravel()[b.slice].reshape(b.shape, order="F")
        return arr * b.scale if unscale else arr

    def pack(self, values: dict[str, np.ndarray], fill: float = 0.0) -> np.ndarray:
        """A flat scaled vector from user-unit block values (missing blocks get ``fill``, unknown ones are skipped)."""
        out = np.full(self.size, fill, dtype=float)
        for name, val in values.items():
            if name not in self.blocks:
                continue
            b = self.blocks[name]
            out[b.slice] = (np.broadcast_to(np.asarray(val, dtype=float), b.shape) / b.scale).ravel(order="F")
        return out

    def scale_vector(self) -> np.ndarray:
        """The scale of every entry of the flat vector (user units = scaled value * scale)."""
        out = np.ones(self.size)
        for b in self.blocks.values():
            out[b.slice] = np.asarray(b.scale, dtype=float).ravel(order="F")
        return out

    def symbolic(self, z: ca.MX, name: str) -> ca.MX:
        """Block ``name`` of the symbolic vector ``z`` reshaped and in user units."""
        b = self.blocks[name]
        part = ca.reshape(z[b.start:b.stop], b.shape[0], b.shape[1])
        return part * ca.DM(b.scale)


@dataclass
class NLP:
    """``min f(z)  s.t.  lbz <= z <= ubz,  lbg <= g(z) <= ubg`` in scaled variables.

    ``variables`` and ``constraints`` are the layouts; ``z0`` the (scaled) initial guess.
    Multiplier conventions follow CasADi: ``L = f + lam_g' g + lam_x' z``.
    """

    z: ca.MX
    f: ca.MX
    g: ca.MX
    lbz: np.ndarray
    ubz: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    z0: np.ndarray
    variables: Layout
    constraints: Layout
    info: dict = field(default_factory=dict)
    #: initial multipliers (scaled NLP), e.g. from a solution on the same mesh; None = zeros
    lam_g0: np.ndarray | None = None
    lam_x0: np.ndarray | None = None
    #: ``z0`` is a previous solution interpolated onto this NLP (another mesh): a solver may
    #: estimate multipliers there (:mod:`octrans.solvers.duals`)
    primal_from_solution: bool = False
    #: optional structure-aware ``triu`` Hessian of the Lagrangian, ``(z, lam_f, lam_g) -> H``
    hess_lag: ca.Function | None = None
    #: optional structure-aware constraint Jacobian, ``z -> dg/dz``
    jac_g: ca.Function | None = None
    #: optional ``(f, g)`` with the transcription's mapped dynamics compiled
    #: (:func:`octrans.transcriptions.assembly.compile_values`), for evaluation: equal to
    #: ``(f, g)`` to rounding, differentiable once in reverse mode only
    compiled_fg: tuple[ca.MX, ca.MX] | None = None

    def __post_init__(self):
        # a constant objective (a feasibility problem, ``p.minimize(0)``) is a structural zero,
        # which CasADi's IPOPT interface rejects ("Expected a dense 'f'"): stored dense
        self.f = ca.densify(self.f)
        if self.compiled_fg is not None:
            self.compiled_fg = (ca.densify(self.compiled_fg[0]), self.compiled_fg[1])

    @property
    def n(self) -> int:
        return int(self.z.numel())

    @property
    def m(self) -> int:
        return int(self.g.numel())

    @property
    def equality(self) -> np.ndarray:
        """Mask of the equality rows of ``g``."""
        return self.lbg == self.ubg

    @cached_property
    def functions(self) -> NLPFunctions:
        """Compiled CasADi functions with their sparsity patterns (built on first use)."""
        return NLPFunctions(self)


class NLPFunctions:
    """``f``, ``g``, ``grad_f``, ``jac_g`` and the Lagrangian Hessian of an :class:`NLP`."""

    def __init__(self, nlp: NLP):
        z, f, g = nlp.z, nlp.f, nlp.g
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", nlp.m)
        self.fg = ca.Function("fg", [z], list(nlp.compiled_fg or (f, g)))
        self.grad_f = ca.Function("grad_f", [z], [f, ca.gradient(f, z)])
        #: ``z -> dg/dz`` (``g`` comes from :attr:`fg`)
        self.jac_g = nlp.jac_g if nlp.jac_g is not None else ca.Function("jac_g", [z], [ca.jacobian(g, z)])
        if nlp.hess_lag is not None:
            self.hess_lag = nlp.hess_lag
        else:
            lag = lam_f * f + ca.dot(lam_g, g)
            hess = ca.triu(ca.hessian(lag, z)[0])
            self.hess_lag = ca.Function("hess_lag", [z, lam_f, lam_g], [hess])
        self.jac_g_sparsity = self.jac_g.sparsity_out(0)
        self.hess_sparsity = self.hess_lag.sparsity_out(0)
        self._z, self._f, self._g = z, f, g

    @cached_property
    def jac_g_dependence(self) -> ca.Sparsity:
        """Which variables each nonzero of the constraint Jacobian (CCS order) depends on: its
        rows are the nonzeros, its columns the variables (zero rows: constant entries).

        Read off CasADi's own Jacobian of ``g``: a structure-aware ``jac_g`` may call compiled
        kernels, whose dependencies CasADi cannot see, and has the same pattern (tested).
        """
        symbolic = ca.jacobian(self._g, self._z)
        if symbolic.sparsity() != self.jac_g_sparsity:
            raise RuntimeError("the structure-aware jac_g has another pattern than CasADi's Jacobian of g; "
                               "its nonzeros cannot be matched to their dependencies (an octrans bug: please report)")
        return ca.jacobian_sparsity(ca.vec(symbolic.nz[:]), self._z)

    @cached_property
    def hess_f_sparsity(self) -> ca.Sparsity:
        """Sparsity of the objective's Hessian (the SQP's partitioned quasi-Newton needs it)."""
        return ca.jacobian(ca.gradient(self._f, self._z), self._z).sparsity()
