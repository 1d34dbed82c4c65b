"""Legendre pseudospectral transcriptions: LGR and LG in differential form, LGL in integral form.

The horizon ``[t0, tf]`` is cut at the normalised ``breaks`` ``0 = b_0 < ... < b_K = 1`` into
``K`` segments; on segment ``k`` (half width ``h_k/2``, ``h_k = (tf - t0)(b_{k+1} - b_k)``) the
state is a polynomial through its *support* points ``s_j`` of the reference interval
``[-1, 1]``, and the dynamics are collocated at the scheme's *collocation* points, where the
controls live.  Every scheme writes its defect rows as

    ``Dx X_seg - (h_k/2) Df F_c = 0``,      ``F_c = f(X_c, U_c, p, t_c)``,

with constant matrices per segment (:class:`SegmentRule`); the state value at a segment
boundary is one NLP variable shared by the two segments (state continuity).  Integrals use
the scheme's quadrature, ``q = sum_k (h_k/2) sum_i w_i L_i``.  Per scheme:

======= ============================== ============================= ======================
scheme  collocation points (controls)  state support points          defect rows
======= ============================== ============================= ======================
``lgr`` the ``d`` LGR points           the LGR points and ``+1``     differential:
        (``-1`` included)                                            ``Dx = D``, ``Df = I``
``lg``  the ``d`` LG points            ``-1``, the LG points, ``+1`` differential, and the
        (all interior)                                               end by the quadrature
                                                                     ``X_e = X_0 + (h/2)
                                                                     sum_i w_i f_i``
``lgl`` the ``d + 1`` LGL points,      the same points               integral (Lobatto
        shared at segment boundaries                                 IIIA): ``X_i - X_0 -
                                                                     (h/2) sum_j A_ij f_j``
======= ============================== ============================= ======================

``D`` is the (rectangular) differentiation matrix of :mod:`octrans.nodes`, ``A`` the Lobatto
IIIA matrix ``A_ij = int_{-1}^{s_i} l_j`` (:func:`octrans.nodes.integration_matrix`).

LGL in integral form is the ``(d + 1)``-stage Lobatto IIIA collocation method (Hairer &
Wanner, *Solving ODEs II*, Sec. IV.5; Betts 2010, Sec. 4.6): a state polynomial of degree
``d + 1`` whose derivative interpolates ``f`` at the ``d + 1`` points, order ``2d`` at the
segment ends.  Degree 1 is exactly the trapezoidal rule and degree 2 the separated
Hermite--Simpson method on the same mesh.  The earlier differential form (Fahroo & Ross
2001) collocated a degree-``d`` polynomial at both ends of every segment and so over-determined
the state; it failed on most published problems.

References: LGR -- Garg, Patterson, Hager, Rao, Benson, Huntington, *Automatica* 46 (2010)
1843-1851; Garg, Patterson, Francolin, Darby, Huntington, Hager, Rao, *Comput. Optim. Appl.*
49 (2011) 335-358; Patterson & Rao, *ACM TOMS* 41 (2014) (GPOPS-II).  LG -- Benson,
Huntington, Thorvaldsen, Rao, *J. Guid. Control Dyn.* 29 (2006) 1435-1440.

Controls where there is no collocation point (the final time for LGR; the segment ends for
LG) are the segment's control polynomial (through its collocation points) extrapolated
there and clipped to the control bounds; at a boundary shared by two segments the right-hand
segment's control is reported, the same convention :meth:`dense_output` uses.

Costates
--------
CasADi's Lagrangian is ``L = J + mu' G + ...`` with ``mu`` the multipliers of the (unscaled)
defect rows.  Summation by parts, exact for the quadrature (Garg et al. 2010, 2011), turns the
KKT stationarity in an interior support state ``X_j`` into the collocated costate equation
``dlambda/ds = -(h/2) dH/dx`` for

    ``lambda_i = -mu_i / w_i``     (LGR; the sign is CasADi's, cf. ``lambda ~ -nu`` of the
                                    local schemes),
    ``lambda_i = -mu_i / w_i + lambda_e``,  ``lambda_e = -nu_e``   (LG, ``nu_e`` the multiplier
                                    of the segment's quadrature row; Benson et al. 2006),
    ``lambda_j = -(sum_i mu_i A_ij) / w_j``   (LGL: the stationarity in an interior ``X_j``
                                    reads ``mu_j = -(h/2) w_j dH/dx`` at this ``lambda_j``;
                                    the multipliers are a density ``mu_i ~ w_i dlambda/ds``
                                    except the last row's, which also carries ``-lambda(+1)``,
                                    and by parts ``sum_i mu_i A_ij ~ -w_j lambda(s_j)``),

with ``w_i`` the reference weights on ``[-1, 1]``.  At a segment end the estimate comes from
the stationarity in that end state, split into the contributions of the segment to its left
and to its right as in :mod:`.local`: with ``l_k = mu_k' G_k + nu_k' E_k + phi_q' Q_k`` the
Lagrangian terms of segment ``k``, ``lambda^+ = dl_k/dX_start`` and ``lambda^- =
-dl_k/dX_end`` (averaged at a shared boundary, where they agree up to the node's own active
bounds).  This gives the published end formulas -- LGR's ``lambda(tf) = -D_{:,end}' mu``
(Garg et al. 2011), LG's ``lambda(t0) = lambda_e + D_{:,0}' mu`` (Benson et al. 2006) -- and
for LGL degree 1 the trapezoidal rule's staggered costates.  At an LGR segment start the
split estimate is also used: on the linear-quadratic test it is 10^3 or more times more
accurate at ``t0`` than the nodal ``-mu_0/w_0``.  The Hamiltonian is
``H = phi_q' L + lambda' f`` at the support points, with the controls described above.
"""
from __future__ import annotations

import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from typing import ClassVar

import casadi as ca
import numpy as np
import scipy.sparse as sp

from ..errors import DefinitionError, DefinitionTypeError
from ..nlp import NLP, Layout
from ..nodes import (
    barycentric_integration_matrix,
    barycentric_matrix,
    barycentric_weights,
    differentiation_matrix_rect,
    integration_matrix,
    interpolation_matrix,
    legendre_gauss,
    legendre_gauss_lobatto,
    legendre_gauss_radau,
)
from ..problem import OCP
from ..sparse import casadi_to_scipy
from .assembly import (
    Collocation,
    Points,
    add_static_blocks,
    assemble,
    block_multipliers,
    compile_values,
    event_multipliers,
    integral_weights_at,
    point_bounds,
    static_symbols,
    static_values,
    transfer_multipliers,
)
from .base import Transcription, clipped_to_bounds, guess_at

__all__ = ["LG", "LGL", "LGR", "LegendrePseudospectral", "SegmentRule", "segment_rule"]


# ----------------------------------------------------------------------------- node data
@dataclass(frozen=True)
class SegmentRule:
    """Reference-interval data of one segment of degree ``d`` (arrays are read-only).

    ``support`` (``ns``,) the state's interpolation points, first ``-1`` and last ``+1``;
    ``colloc`` (``nc``,) the collocation points (where the controls live), ``weights`` their
    quadrature weights; the defect rows are ``Dx @ X_seg - (h/2) Df @ F_colloc`` with ``Dx``
    (rows x ``ns``) and ``Df`` (rows x ``nc``); ``D`` (``nc`` x ``ns``) the derivative of the
    state's support interpolant at the collocation points (differential form only);
    ``colloc_support`` the index of each collocation point among the support points;
    ``shares_ends``: the collocation points include both ends, so neighbouring segments share
    their boundary control (LGL); ``bw_support``/``bw_colloc`` barycentric weights.
    """

    kind: str
    degree: int
    support: np.ndarray
    colloc: np.ndarray
    weights: np.ndarray
    Dx: np.ndarray
    Df: np.ndarray
    colloc_support: np.ndarray
    bw_support: np.ndarray
    bw_colloc: np.ndarray
    shares_ends: bool = False
    D: np.ndarray | None = None

    @property
    def n_support(self) -> int:
        return int(self.support.size)

    @property
    def n_colloc(self) -> int:
        return int(self.colloc.size)

    @property
    def n_rows(self) -> int:
        return int(self.Dx.shape[0])

    @property
    def top_mode(self) -> np.ndarray:
        """``P_{nc-1}`` at the collocation points: the highest discrete Legendre mode."""
        return np.polynomial.legendre.legval(self.colloc, np.eye(self.n_colloc)[-1])


def _frozen(a) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


@cache
def segment_rule(kind: str, degree: int) -> SegmentRule:
    """The :class:`SegmentRule` of scheme ``kind`` (``"lgr"``, ``"lg"``, ``"lgl"``) and ``degree``."""
    d = int(degree)
    D = None
    if kind == "lgr":
        s, w = legendre_gauss_radau(d)
        support = np.concatenate([s, [1.0]])
        D = Dx = differentiation_matrix_rect(support, s)
        Df, cs = np.eye(d), np.arange(d)
    elif kind == "lg":
        s, w = legendre_gauss(d)
        support = np.concatenate([[-1.0], s, [1.0]])
        D = Dx = np.hstack([differentiation_matrix_rect(support[:-1], s), np.zeros((d, 1))])
        Df, cs = np.eye(d), np.arange(1, d + 1)
    elif kind == "lgl":  # Lobatto IIIA in integral form: X_i - X_0 = (h/2) sum_j A_ij f_j, i >= 1
        s, w = legendre_gauss_lobatto(d + 1)
        support = s.copy()
        Dx = np.hstack([-np.ones((d, 1)), np.eye(d)])
        Df = integration_matrix(s, s)[1:]
        cs = np.arange(d + 1)
    else:  # pragma: no cover - the classes below pass their own kind
        raise ValueError(f"unknown pseudospectral kind {kind!r}")
    return SegmentRule(kind, d, _frozen(support), _frozen(s), _frozen(w), _frozen(Dx), _frozen(Df), _frozen(cs),
                       _frozen(barycentric_weights(support)), _frozen(barycentric_weights(s)),
                       shares_ends=kind == "lgl", D=None if D is None else _frozen(D))


@dataclass(frozen=True)
class MeshIndex:
    """Where each segment's support and collocation points and defect rows sit globally.

    Support points are numbered globally with each boundary counted once (segment ``k``
    owns ``support_start[k] : support_start[k] + rule.n_support``); collocation points are
    numbered segment after segment (``colloc_start[k] : colloc_start[k] + n_colloc``), a
    shared boundary counted once where the rule shares its ends; defect rows likewise
    (``row_start``).
    """

    rules: tuple[SegmentRule, ...]
    support_start: np.ndarray
    colloc_start: np.ndarray
    row_start: np.ndarray
    n_support: int
    n_colloc: int
    n_rows: int

    @property
    def segments(self) -> int:
        return len(self.rules)


def _starts(sizes: np.ndarray, shared: bool) -> tuple[np.ndarray, int]:
    step = sizes - 1 if shared else sizes
    starts = np.concatenate([[0], np.cumsum(step)[:-1]])
    return starts, int(starts[-1] + sizes[-1])


@cache
def mesh_index(kind: str, degrees: tuple[int, ...]) -> MeshIndex:
    rules = tuple(segment_rule(kind, d) for d in degrees)
    support_start, ns = _starts(np.array([r.n_support for r in rules]), True)
    colloc_start, nc = _starts(np.array([r.n_colloc for r in rules]), rules[0].shares_ends)
    row_start, nr = _starts(np.array([r.n_rows for r in rules]), False)
    return MeshIndex(rules, _frozen(support_start), _frozen(colloc_start), _frozen(row_start), ns, nc, nr)


# ----------------------------------------------------------------------------- arguments
def _check_int(value, what: str, minimum: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise DefinitionTypeError(f"{what} must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise DefinitionError(f"{what} must be >= {minimum}, got {value}")
    return int(value)


def _check_breaks(breaks) -> np.ndarray:
    try:
        b = np.asarray(breaks, dtype=float)
    except (TypeError, ValueError):
        raise DefinitionTypeError(f"breaks must be a 1-D array of segment boundaries, got {breaks!r}") from None
    if b.ndim != 1 or b.size < 2:
        raise DefinitionError(f"breaks must be a 1-D array of at least two segment boundaries, got {breaks!r}")
    if not np.all(np.isfinite(b)):
        raise DefinitionError("breaks must be finite")
    if not np.all(np.diff(b) > 0):
        raise DefinitionError(f"breaks must be strictly increasing, got {b.tolist()}")
    b = (b - b[0]) / (b[-1] - b[0])
    b[0], b[-1] = 0.0, 1.0
    if not np.all(np.diff(b) > 0):
        raise DefinitionError("breaks are too close together to be told apart")
    return b


# ----------------------------------------------------------------------------- the schemes
class LegendrePseudospectral(Transcription):
    """Base of the Legendre pseudospectral schemes (see the module docstring).

    Parameters
    ----------
    segments : int, optional
        Number of mesh segments (default 1, or ``len(breaks) - 1``).
    degree : int or sequence of int
        Collocation points per segment (one number for all, or one per segment).
    breaks : array_like, optional
        Segment boundaries as normalised times, strictly increasing, ``segments + 1`` of
        them (rescaled to ``[0, 1]``); uniform segments if omitted.
    """

    order: ClassVar[int | None] = None
    mesh_arguments: ClassVar[tuple[str, ...]] = ("segments", "degree", "breaks")
    default_mesh: ClassVar[dict] = {"segments": 10, "degree": 5}
    #: the node family, an argument of :func:`segment_rule`
    kind: ClassVar[str] = ""
    min_degree: ClassVar[int] = 1
    #: the mesh refinement strategy (:mod:`octrans.refinement`): ph refinement
    refinement: ClassVar[str] = "ph"

    def __init__(self, segments: int | None = None, degree: int | Sequence[int] | None = None, breaks=None):
        if segments is not None:
            segments = _check_int(segments, "segments", 1)
        if breaks is not None:
            b = _check_breaks(breaks)
            if segments is not None and b.size != segments + 1:
                raise DefinitionError(
                    f"breaks has {b.size} boundaries but segments={segments} needs {segments + 1}")
            segments = b.size - 1
        if degree is None:
            raise DefinitionError(
                f"transcription {self.name!r} needs degree= (collocation points per segment, an integer "
                f">= {self.min_degree})")
        if isinstance(degree, (list, tuple, np.ndarray)):
            degrees = [_check_int(d, "degree", self.min_degree) for d in np.asarray(degree, dtype=object).ravel()]
            if not degrees:
                raise DefinitionError("degree must be an integer or a non-empty sequence of integers")
            if segments is not None and len(degrees) != segments:
                raise DefinitionError(f"degree gives {len(degrees)} segment degrees but there are {segments} segments")
            segments = len(degrees)
        else:
            d = _check_int(degree, "degree", self.min_degree)
            segments = 1 if segments is None else segments
            degrees = [d] * segments
        self.segments = segments
        self.degrees = tuple(degrees)
        self.breaks = b if breaks is not None else np.linspace(0.0, 1.0, segments + 1)
        self.uniform = breaks is None
        self._build_mesh()

    @property
    def mesh_size(self) -> int:
        """State support points of the mesh."""
        return int(self.index.n_support)

    @property
    def degree(self) -> int | tuple[int, ...]:
        return self.degrees[0] if len(set(self.degrees)) == 1 else self.degrees

    def __repr__(self) -> str:
        extra = "" if self.uniform else f", breaks={self.breaks.tolist()}"
        return f"{type(self).__name__}(segments={self.segments}, degree={self.degree}{extra})"

    def describe(self) -> str:
        """One line: the scheme, its segments and their degree (its range where they differ: a
        refined mesh has hundreds of segments, ``repr`` lists them all)."""
        deg = f"degree {self.degree}" if isinstance(self.degree, int) else \
            f"degrees {min(self.degrees)}..{max(self.degrees)}"
        return f"{self.name}, {self.segments} segment{'s' * (self.segments > 1)} x {deg}" + (
            "" if self.uniform else " (non-uniform)")

    # -- mesh -----------------------------------------------------------------------------
    def _build_mesh(self) -> None:
        """Numeric mesh data on the normalised horizon [0, 1] (no symbols)."""
        M = mesh_index(self.kind, self.degrees)
        self.index = M
        b = self.breaks
        tau_s, tau_c = np.empty(M.n_support), np.empty(M.n_colloc)
        wq = np.zeros(M.n_colloc)
        Mx, Mf = ([], [], []), ([], [], [])  # triplets of the global defect matrices
        for k, r in enumerate(M.rules):
            ss, cs, rs = M.support_start[k], M.colloc_start[k], M.row_start[k]
            hk = 0.5 * (b[k + 1] - b[k])
            tau_s[ss:ss + r.n_support] = b[k] + hk * (r.support + 1.0)
            tau_c[cs:cs + r.n_colloc] = b[k] + hk * (r.colloc + 1.0)
            wq[cs:cs + r.n_colloc] += hk * r.weights
            for (rows, cols, vals), A, c0, scale in ((Mx, r.Dx, ss, 1.0), (Mf, r.Df, cs, hk)):
                i, j = np.nonzero(A)
                rows.append(rs + i)
                cols.append(c0 + j)
                vals.append(scale * A[i, j])
        # segment boundaries exactly at the breaks
        tau_s[M.support_start] = b[:-1]
        tau_s[-1] = 1.0
        for k, r in enumerate(M.rules):
            cs = M.colloc_start[k]
            if r.colloc[0] == -1.0:
                tau_c[cs] = b[k]
            if r.colloc[-1] == 1.0:
                tau_c[cs + r.n_colloc - 1] = b[k + 1]
        self.tau_support, self.tau_colloc, self.quad_weights = tau_s, tau_c, wq
        self.colloc_index = np.concatenate([M.support_start[k] + r.colloc_support for k, r in enumerate(M.rules)])
        if M.rules[0].shares_ends:
            self.colloc_index = np.arange(M.n_support)

        def sparse_T(triplets, n):  # (n x n_rows): the transpose, for X @ Mx'
            rows, cols, vals = (np.concatenate(t) for t in triplets)
            return ca.DM(ca.Sparsity.triplet(n, M.n_rows, cols.tolist(), rows.tolist()), vals)

        self.Mx_T, self.Mf_T = sparse_T(Mx, M.n_support), sparse_T(Mf, M.n_colloc)

    # -- NLP ------------------------------------------------------------------------------
    def transcribe(self, ocp: OCP, guess=None) -> NLP:
        M = self.index
        Ns, Nc = M.n_support, M.n_colloc
        nx, nu = ocp.nx, ocp.nu

        V = Layout()
        V.add("x", (nx, Ns), ocp.x_scale[:, None])
        V.add("u", (nu, Nc), ocp.u_scale[:, None])
        add_static_blocks(V, ocp)

        z = ca.MX.sym("z", V.size)
        X, U = V.symbolic(z, "x"), V.symbolic(z, "u")
        P, t0, tf = static_symbols(V, z, ocp)
        span = tf - t0
        Tc = t0 + span * ca.DM(self.tau_colloc).T
        Xc = X if M.rules[0].shares_ends else X[:, self.colloc_index.tolist()]
        Pc = ca.repmat(P, 1, Nc)

        Fc = ocp.f.map(Nc)(Xc, U, Pc, Tc)           # compiled for evaluation below (compile_values)
        linear = {"defects": ca.mtimes(X, self.Mx_T)}
        defects = [("defects", linear["defects"] - span * ca.mtimes(Fc, self.Mf_T), ocp.x_scale[:, None])]
        if self.kind == "lg":
            linear["quadrature"] = ca.mtimes(X, ca.sparsify(ca.DM(self._end_minus_start())))
            defects.append(("quadrature", linear["quadrature"]
                            - span * ca.mtimes(Fc, ca.sparsify(ca.DM(self._segment_weights()))), ocp.x_scale[:, None]))
        q = span * ca.mtimes(ocp.L.map(Nc)(Xc, U, Pc, Tc), ca.DM(self.quad_weights)) if ocp.nq else ca.MX(0, 1)
        col = Collocation(defects=defects, q=q, x0=X[:, 0], xf=X[:, -1], control_points=[Points(Xc, U, Tc)])
        lower, upper = {}, {}
        lower["x"], upper["x"] = point_bounds(ocp, Ns, controls=False, first=True, last=True)
        lower["u"], upper["u"] = point_bounds(ocp, Nc, states=False)
        info = {
            "transcription": self.name,
            "segments": M.segments,
            "degree": self.degree,
            "breaks": self.breaks,
            "support_points": Ns,
            "collocation_points": Nc,
            "tau": self.tau_support,
        }
        nlp = assemble(ocp, V, z, col, lower, upper, self._guess(ocp, guess), info)
        compile_values(nlp, ocp.f, Nc, [Xc, U, Pc, Tc], Fc)
        nlp.hess_lag = self._structured_hessian(ocp, nlp, Xc, U, P, t0, tf)
        nlp.jac_g = self._structured_jacobian(ocp, nlp, Xc, U, P, t0, tf, linear)
        transfer_multipliers(nlp, guess)
        return nlp

    def _point_arguments(self, ocp: OCP, V: Layout, Xc, U, P, t0, tf):
        """Every collocation point's local argument ``w = [x_i, u_i, p, t0, tf]``: its affine map
        from ``z`` and its MX value (dim x n_colloc)."""
        from . import hessian as hs

        nx, nu, Nc = ocp.nx, ocp.nu, self.index.n_colloc
        index, coef = hs.affine_index([
            hs.variable_block(V["x"].start, nx, np.asarray(self.colloc_index), 0, nx, ocp.x_scale),
            hs.variable_block(V["u"].start, nu, np.arange(Nc), 0, nu, ocp.u_scale),
            hs.parameter_block(V, ocp.p_scale, Nc),
            hs.time_block(V, ocp.t_scale, np.ones(Nc), np.zeros(Nc)),
            hs.time_block(V, ocp.t_scale, np.zeros(Nc), np.ones(Nc)),
        ])
        w_all = ca.vertcat(Xc, U, ca.repmat(P, 1, Nc), ca.repmat(t0, 1, Nc), ca.repmat(tf, 1, Nc))
        return index, coef, w_all

    def _structured_jacobian(self, ocp: OCP, nlp: NLP, Xc, U, P, t0, tf, linear: dict):
        """``jac_g`` from per-collocation-point Jacobians of ``(tf - t0) f`` spread over the
        defect rows by the (constant) matrix ``Mf`` (and the LG quadrature rows by the segment
        weights), CasADi's Jacobian of the linear ``X Mx'`` parts, and per-point path
        constraint Jacobians (:mod:`.jacobian`)."""
        from . import hessian as hs
        from . import jacobian as jc

        V, C = nlp.variables, nlp.constraints
        nx, nu, npar, Nc = ocp.nx, ocp.nu, ocp.np, self.index.n_colloc
        index, coef, w_all = self._point_arguments(ocp, V, Xc, U, P, t0, tf)
        w, tau = ca.SX.sym("w", index.shape[1]), ca.SX.sym("tau")
        xs, us, ps, t0s, tfs = ca.vertsplit(w, [0, nx, nx + nu, nx + nu + npar, nx + nu + npar + 1, nx + nu + npar + 2])
        span = tfs - t0s
        fn = ca.Function("point_dynamics", [w, tau], [span * ocp.f(xs, us, ps, t0s + span * tau)])
        # output j of point i enters row (r, j) of a block with weight -A[i, r] / x_scale[j]
        spread = [("defects", casadi_to_scipy(self.Mf_T).tocsr())]
        if "quadrature" in C:
            spread.append(("quadrature", sp.csr_matrix(self._segment_weights())))
        width = sum(int(np.diff(A.indptr).max(initial=0)) for _, A in spread)
        rows, weight = np.zeros((Nc, nx, width), int), np.zeros((Nc, nx, width))
        filled = np.zeros(Nc, int)
        for name, A in spread:
            A.sort_indices()
            i = np.repeat(np.arange(Nc), np.diff(A.indptr))         # the point of each entry
            slot = filled[i] + np.arange(A.nnz) - A.indptr[i]       # its place in the point's spread
            rows[i, :, slot] = C[name].start + A.indices[:, None] * nx + np.arange(nx)[None, :]
            weight[i, :, slot] = -A.data[:, None] / ocp.x_scale[None, :]
            filled += np.diff(A.indptr)
        terms = [jc.RowTerm(fn, rows, weight, index, coef, [w_all, ca.DM(self.tau_colloc).T])]
        if "path" in C:
            x_block = hs.variable_block(V["x"].start, nx, np.asarray(self.colloc_index), 0, nx, ocp.x_scale)
            u_block = hs.variable_block(V["u"].start, nu, np.arange(Nc), 0, nu, ocp.u_scale)
            points = hs.normalised_point_set(V, ocp.t_scale, x_block, u_block, self.tau_colloc, t0, tf, Xc, U)
            terms += jc.path_terms(ocp, V, C, [points], P)
        lin = [(np.arange(C[name].start, C[name].stop), ca.reshape(expr / ca.DM(C[name].scale), -1, 1))
               for name, expr in linear.items()]
        return jc.assemble(terms, nlp, lin)

    def _structured_hessian(self, ocp: OCP, nlp: NLP, Xc, U, P, t0, tf):
        """``triu`` Hessian of the Lagrangian from per-collocation-point and end-point Hessians.

        Only ``f``, ``L`` and ``c`` at the collocation points are nonlinear: point ``i``
        contributes ``-(tf - t0) a_i' f + (tf - t0) b_i' L + c_i' c`` at
        ``w = [x_i, u_i, p, t0, tf]`` with ``a = mu Mf`` (plus the LG quadrature row's multiplier
        times its weight) and ``b_i = lam_f dJ/dq w_i`` (see :mod:`.hessian`)."""
        from . import hessian as hs

        c_q = hs.integral_weights(ocp)
        if c_q is None:
            return None
        V, C = nlp.variables, nlp.constraints
        nx, nu, npar = ocp.nx, ocp.nu, ocp.np
        Nc = self.index.n_colloc
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", nlp.m)
        index, coef, w_all = self._point_arguments(ocp, V, Xc, U, P, t0, tf)
        w = ca.SX.sym("w", index.shape[1])
        xs, us, ps, t0s, tfs = ca.vertsplit(w, [0, nx, nx + nu, nx + nu + npar, nx + nu + npar + 1, nx + nu + npar + 2])
        tau_i = ca.SX.sym("tau")
        a, b, cw = ca.SX.sym("a", nx), ca.SX.sym("b", ocp.nq), ca.SX.sym("c", ocp.c.size1_out(0))
        span, t = tfs - t0s, t0s + (tfs - t0s) * tau_i
        expr = -span * ca.dot(a, ocp.f(xs, us, ps, t))
        if ocp.nq:
            expr += span * ca.dot(b, ocp.L(xs, us, ps, t))
        if ocp.c.size1_out(0):
            expr += ca.dot(cw, ocp.c(xs, us, ps, t))
        fn = ca.Function("point_lagrangian", [w, a, b, cw, tau_i], [expr])
        a_all = ca.mtimes(hs.block_multipliers(C, "defects", lam_g), self.Mf_T.T)
        if "quadrature" in C:
            a_all += ca.mtimes(hs.block_multipliers(C, "quadrature", lam_g), ca.sparsify(ca.DM(self._segment_weights())).T)
        b_all = (ca.mtimes(lam_f * ca.DM(c_q), ca.DM(self.quad_weights).T) if ocp.nq else ca.MX(0, Nc))
        c_all = hs.block_multipliers(C, "path", lam_g) if "path" in C else ca.MX(0, Nc)
        terms = [hs.Term(hs.local_hessian(fn, 4), index, coef,
                         [w_all, a_all, b_all, c_all, ca.DM(self.tau_colloc).T])]
        Ns = self.index.n_support
        X = V.symbolic(nlp.z, "x")
        terms.append(hs.endpoint_term(ocp, V, C, hs.variable_block(V["x"].start, nx, np.array([0]), 0, nx, ocp.x_scale),
                                      hs.variable_block(V["x"].start, nx, np.array([Ns - 1]), 0, nx, ocp.x_scale),
                                      X[:, 0], X[:, -1], t0, tf, P, lam_f, lam_g))
        sparsity, values = hs.assemble(terms, nlp.n)
        return ca.Function("hess_lag", [nlp.z, lam_f, lam_g], [ca.MX(sparsity, values)],
                           ["z", "lam_f", "lam_g"], ["triu_hess"])

    def _end_minus_start(self) -> np.ndarray:
        """(n_support, K): column k picks X_end - X_start of segment k."""
        M = self.index
        S = np.zeros((M.n_support, M.segments))
        for k, r in enumerate(M.rules):
            S[M.support_start[k], k] = -1.0
            S[M.support_start[k] + r.n_support - 1, k] = 1.0
        return S

    def _segment_weights(self) -> np.ndarray:
        """(n_colloc, K): column k holds segment k's normalised quadrature weights."""
        M = self.index
        W = np.zeros((M.n_colloc, M.segments))
        for k, r in enumerate(M.rules):
            cs = M.colloc_start[k]
            W[cs:cs + r.n_colloc, k] = 0.5 * (self.breaks[k + 1] - self.breaks[k]) * r.weights
        return W

    def _guess(self, ocp: OCP, guess) -> dict[str, np.ndarray]:
        X, _, P, t0g, tfg = guess_at(ocp, guess, self.tau_support)
        _, U, *_ = guess_at(ocp, guess, self.tau_colloc)
        return {"x": X, "u": U, "p": P[:, None], "t0": t0g, "tf": tfg}

    # -- solution -------------------------------------------------------------------------
    def reconstruct(self, ocp: OCP, nlp: NLP, result):
        from ..solution import Solution

        M = self.index
        V, C = nlp.variables, nlp.constraints
        Nc = M.n_colloc
        z = np.asarray(result.z, dtype=float)
        X, U = V.unpack(z, "x"), V.unpack(z, "u")
        P, t0, tf = static_values(V, z, ocp)
        span = tf - t0
        Ts = t0 + span * self.tau_support
        Tc = t0 + span * self.tau_colloc
        Xc = X[:, self.colloc_index]
        Pc = np.repeat(P[:, None], Nc, axis=1)
        if ocp.nq:
            Lc = np.asarray(ocp.L.map(Nc)(Xc, U, Pc, Tc[None, :]))
            q = span * (Lc @ self.quad_weights)
        else:
            q = np.zeros(0)

        Us = np.clip(self._support_controls(U), ocp.u_bounds[0][:, None], ocp.u_bounds[1][:, None])
        Ps = np.repeat(P[:, None], M.n_support, axis=1)
        f_s = np.asarray(ocp.f.map(M.n_support)(X, Us, Ps, Ts[None, :]))

        mu = block_multipliers(C, result.lam_g, "defects")
        costates = hamiltonian = None
        phi_q = np.zeros(ocp.nq)
        if mu is not None:
            beta = event_multipliers(C, result.lam_g)
            phi_q = integral_weights_at(ocp, X[:, 0], X[:, -1], t0, tf, P, q, beta)
            nu_e = block_multipliers(C, result.lam_g, "quadrature")
            costates = self._costates(ocp, Xc, U, Pc, Tc, span, mu, nu_e, phi_q)
            L_s = np.asarray(ocp.L.map(M.n_support)(X, Us, Ps, Ts[None, :])) if ocp.nq else np.zeros((0, M.n_support))
            hamiltonian = phi_q @ L_s + np.sum(costates * f_s, axis=0)

        q_segments = span * (Lc @ self._segment_weights()) if ocp.nq else np.zeros((0, M.segments))
        dense = {"t": Ts, "x": X, "uc": U, "xdot": f_s, "breaks": t0 + span * self.breaks, "phi_q": phi_q,
                 "q_intervals": q_segments,
                 "degree": np.array(self.degrees, dtype=float),
                 "u_lower": ocp.u_bounds[0], "u_upper": ocp.u_bounds[1]}
        return Solution.from_parts(
            ocp=ocp, transcription=self, result=result, t=Ts, X=X, U=Us, P=P,
            costates=costates, hamiltonian=hamiltonian, dense=dense, nlp=nlp,
        )

    def _support_controls(self, U: np.ndarray) -> np.ndarray:
        """Controls at the support points: collocated values, else the segment's polynomial
        extrapolated; a shared boundary takes the right-hand segment's value."""
        M = self.index
        Us = np.zeros((U.shape[0], M.n_support))
        for k, r in enumerate(M.rules):
            ss, cs = M.support_start[k], M.colloc_start[k]
            E = interpolation_matrix(r.colloc, r.support, r.bw_colloc)  # unit rows where collocated
            Us[:, ss:ss + r.n_support] = U[:, cs:cs + r.n_colloc] @ E.T
        return Us

    def _costates(self, ocp, Xc, U, Pc, Tc, span, mu, nu_e, phi_q) -> np.ndarray:
        """Costate estimates at the support points (see the module docstring)."""
        M = self.index
        nx, Nc = ocp.nx, M.n_colloc
        # pointwise part of dl/dX at each collocation point: d/dx (-a' f + b' L)
        xs, us = ca.SX.sym("x", nx), ca.SX.sym("u", ocp.nu)
        ps, tsym = ca.SX.sym("p", ocp.np), ca.SX.sym("t")
        a, bq = ca.SX.sym("a", nx), ca.SX.sym("b", ocp.nq)
        expr = ca.dot(a, ocp.f(xs, us, ps, tsym)) + (ca.dot(bq, ocp.L(xs, us, ps, tsym)) if ocp.nq else 0)
        adj = ca.Function("adjoint_point", [xs, us, ps, tsym, a, bq], [ca.gradient(expr, xs)])
        a_val = -span * (mu @ np.asarray(self.Mf_T.T))  # (nx, Nc): the weight of f at each point
        if nu_e is not None:
            a_val -= span * (nu_e @ self._segment_weights().T)
        b_val = np.outer(phi_q, span * self.quad_weights) if ocp.nq else np.zeros((0, Nc))
        g_pt = np.asarray(adj.map(Nc)(Xc, U, Pc, Tc[None, :], a_val, b_val))

        K = M.segments
        ends = np.zeros((K, 2, nx))  # lambda^+ at the start, lambda^- at the end of each segment
        for k, r in enumerate(M.rules):
            ss, cs, rs = M.support_start[k], M.colloc_start[k], M.row_start[k]
            grad = mu[:, rs:rs + r.n_rows] @ r.Dx  # (nx, ns): d(mu' G)/dX through the state matrix
            grad[:, r.colloc_support] += g_pt[:, cs:cs + r.n_colloc]
            if nu_e is not None:  # LG: the quadrature row's multiplier
                grad[:, 0] -= nu_e[:, k]
                grad[:, -1] += nu_e[:, k]
            ends[k, 0], ends[k, 1] = grad[:, 0], -grad[:, -1]
        knots = self._knot_costates(ends, a_val, span)
        lam = np.zeros((nx, M.n_support))
        for k, r in enumerate(M.rules):
            ss, rs = M.support_start[k], M.row_start[k]
            lam[:, ss + r.colloc_support] = self._nodal_costates(
                r, mu[:, rs:rs + r.n_rows], knots[k:k + 2], None if nu_e is None else nu_e[:, k])
        lam[:, M.support_start] = knots[:-1].T
        lam[:, -1] = knots[-1]
        return lam

    def _knot_costates(self, ends, a_val, span) -> np.ndarray:
        """``(K + 1, nx)`` costates at the segment boundaries: the split estimates, averaged
        where two segments meet."""
        return np.concatenate([ends[:1, 0], 0.5 * (ends[:-1, 1] + ends[1:, 0]), ends[-1:, 1]])

    @staticmethod
    def _nodal_costates(r: SegmentRule, mu_k, ends, nu_e) -> np.ndarray:
        """Costates at a segment's collocation points, ``-mu_i / w_i`` (LG: ``+ lambda_e``); the
        segment ends are overwritten by the split estimates."""
        lam = -mu_k / r.weights[None, :]
        return lam if nu_e is None else lam - nu_e[:, None]

    # -- dense output ---------------------------------------------------------------------
    @classmethod
    def dense_output(cls, data, t):
        """States by each segment's state polynomial, controls by the polynomial through its
        collocation points (barycentric formula) clipped to the control bounds; a time on a
        boundary belongs to the segment on its right (the last segment includes ``tf``).

        ``data``: ``breaks`` (segment boundary times), ``degree`` (per segment), ``x`` (states
        at the support points), ``uc`` (controls at the collocation points), ``xdot`` (the
        dynamics at the support points, for integral forms), optionally ``u_lower``/``u_upper``.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        breaks = np.asarray(data["breaks"], dtype=float)
        degrees = tuple(round(float(d)) for d in np.asarray(data["degree"]).ravel())
        M = mesh_index(cls.kind, degrees)
        Xd, Ud = np.asarray(data["x"]), np.asarray(data["uc"])
        X = np.zeros((Xd.shape[0], t.size))
        U = np.zeros((Ud.shape[0], t.size))
        seg = np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, M.segments - 1)
        s = np.clip(2.0 * (t - breaks[seg]) / (breaks[seg + 1] - breaks[seg]) - 1.0, -1.0, 1.0)
        degree_of = np.asarray(degrees)[seg]
        for degree in np.unique(degree_of):  # one batch per degree: its segments share a rule
            idx = np.flatnonzero(degree_of == degree)
            k = seg[idx]
            r = M.rules[k[0]]
            half = 0.5 * (breaks[k + 1] - breaks[k])
            X[:, idx] = cls._segment_states(data, r, M.support_start[k], s[idx], half)
            U[:, idx] = _gathered(Ud, M.colloc_start[k], barycentric_matrix(r.colloc, s[idx], r.bw_colloc))
        return X, clipped_to_bounds(data, U)

    @classmethod
    def error_intervals(cls, data):
        """The segments, each with its degree."""
        return np.asarray(data["breaks"], dtype=float), np.asarray(data["degree"], dtype=float).round().astype(int) + 1

    @staticmethod
    def _segment_states(data, r: SegmentRule, starts: np.ndarray, s: np.ndarray, half: np.ndarray) -> np.ndarray:
        """The state polynomials at reference points ``s``, each point in a segment of rule ``r``
        whose support points start at ``starts`` (per point; ``half`` its half-length), in the
        differential form: the interpolant through the support points."""
        return _gathered(np.asarray(data["x"]), starts, barycentric_matrix(r.support, s, r.bw_support))


def _gathered(values: np.ndarray, starts: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``values[:, starts[p] + j] @ B[p, j]`` summed over ``j``, for every point ``p``: each point's
    polynomial (its segment's columns of ``values`` from ``starts[p]``) at the point."""
    cols = starts[:, None] + np.arange(B.shape[1])[None, :]
    return np.einsum("xpj,pj->xp", values[:, cols], B)


class LGR(LegendrePseudospectral):
    """Legendre–Gauss–Radau collocation (Garg et al. 2010, 2011; GPOPS-II).

    Per segment ``d`` LGR points (the segment start included) are collocated; the state
    polynomial has degree ``d`` through them and the (non-collocated) segment end.
    """

    name = "lgr"
    kind = "lgr"
    description = "Legendre-Gauss-Radau pseudospectral (multi-segment, differential form)"


class LG(LegendrePseudospectral):
    """Legendre–Gauss collocation (Benson et al. 2006).

    Per segment ``d`` interior LG points are collocated; the state polynomial has degree
    ``d`` through the segment start and the LG points, and the segment end state is fixed
    by the Gauss quadrature row ``X_e = X_0 + (h/2) sum_i w_i f_i``.
    """

    name = "lg"
    kind = "lg"
    description = "Legendre-Gauss pseudospectral (multi-segment, differential form)"


class LGL(LegendrePseudospectral):
    """Legendre–Gauss–Lobatto collocation in integral form: Lobatto IIIA on every segment.

    Per segment the ``degree + 1`` LGL points (both ends included) carry the states and the
    controls (shared with the neighbouring segment at a boundary), and
    ``X_i = X_0 + (h/2) sum_j A_ij f_j`` holds at every point after the first, with ``A`` the
    Lobatto IIIA matrix.  The state is the polynomial of degree ``degree + 1`` with these values
    whose derivative interpolates ``f``; order ``2 degree`` at the segment ends.  Degree 1 is
    the trapezoidal rule, degree 2 separated Hermite–Simpson.
    """

    name = "lgl"
    kind = "lgl"
    min_degree = 1
    description = "Legendre-Gauss-Lobatto pseudospectral (multi-segment, Lobatto IIIA integral form)"

    def _knot_costates(self, ends, a_val, span) -> np.ndarray:
        """At ``t0`` and ``tf`` the split (transversality) estimates; at a boundary shared by two
        segments the stage costate of both, ``-(a^- + a^+) / (span (h^- w_end + h^+ w_0))``, the
        costate for which ``dH/du = 0`` holds there (the split value is exact on uniform
        segments only: 9e-3 off on the linear-quadratic problem with breaks 0, 0.2, 1)."""
        knots = np.concatenate([ends[:1, 0], 0.5 * (ends[:-1, 1] + ends[1:, 0]), ends[-1:, 1]])
        inner = self.index.support_start[1:]
        knots[1:-1] = (a_val[:, inner] / (span * self.quad_weights[inner])).T  # a = -span mu Mf
        return knots

    @staticmethod
    def _nodal_costates(r: SegmentRule, mu_k, ends, nu_e) -> np.ndarray:
        """``lambda_j = -(sum_i mu_i A_ij) / w_j`` at the interior points, less the oscillating
        mode ``c P_d(s_j)`` (module docstring): ``c`` makes the discrete Legendre coefficient of
        ``P_d`` of the segment's estimates, with the split estimates at its ends, vanish."""
        lam = -(mu_k @ r.Df) / r.weights[None, :]
        lam[:, 0], lam[:, -1] = ends
        mode = r.top_mode
        wm = r.weights * mode
        c = (lam @ wm) / np.dot(wm[1:-1], mode[1:-1]) if r.n_support > 2 else np.zeros(lam.shape[0])
        lam[:, 1:-1] -= np.outer(c, mode[1:-1])
        return lam

    @staticmethod
    def _segment_states(data, r: SegmentRule, starts: np.ndarray, s: np.ndarray, half: np.ndarray) -> np.ndarray:
        """``x(s) = X_0 + (h/2) sum_j (int_{-1}^s l_j) f_j``: the collocation polynomial."""
        x0 = np.asarray(data["x"])[:, starts]
        B = barycentric_integration_matrix(r.support, s, r.bw_support)
        return x0 + half[None, :] * _gathered(np.asarray(data["xdot"]), starts, B)
