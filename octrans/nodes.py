"""Legendre pseudospectral node mathematics.

Pure functions (NumPy and SciPy only) for the quadrature rules and the
polynomial interpolation / differentiation operators used by the Legendre
pseudospectral transcriptions:

* :func:`legendre_gauss` -- Legendre-Gauss (LG) nodes and weights,
* :func:`legendre_gauss_radau` -- Legendre-Gauss-Radau (LGR) nodes and weights,
* :func:`legendre_gauss_lobatto` -- Legendre-Gauss-Lobatto (LGL) nodes and weights,
* :func:`quadrature_rule` / :func:`quadrature_weights` -- dispatch on a kind name,
* :func:`barycentric_weights` -- barycentric weights of arbitrary distinct nodes,
* :func:`interpolation_matrix` -- evaluate the interpolant at other points,
* :func:`differentiation_matrix` -- square pseudospectral differentiation matrix,
* :func:`differentiation_matrix_rect` -- derivative of the interpolant through one
  point set evaluated at another (LG / LGR collocation).

All nodes live on the reference interval ``[-1, 1]``.

Nodes are computed by Newton iteration on the three-term Legendre recurrence,
started from the Golub-Welsch eigenvalues of the Jacobi matrix of the matching
Jacobi weight, and are accurate to a few units in the last place for any ``n``
(tested up to ``n = 200``).  The cost is ``O(n^2)`` per rule.

References
----------
.. [GW69] G. H. Golub and J. H. Welsch, "Calculation of Gauss quadrature rules",
   Math. Comp. 23 (1969), 221-230.
.. [HT13] N. Hale and A. Townsend, "Fast and accurate computation of Gauss-Legendre
   and Gauss-Jacobi quadrature nodes and weights", SIAM J. Sci. Comput. 35 (2013),
   A652-A674.
.. [KS05] G. E. Karniadakis and S. J. Sherwin, *Spectral/hp Element Methods for
   Computational Fluid Dynamics*, 2nd ed., Oxford University Press, 2005,
   Appendix B (Gauss, Gauss-Radau and Gauss-Lobatto rules).
.. [Tre00] L. N. Trefethen, *Spectral Methods in MATLAB*, SIAM, 2000.
.. [BT04] J.-P. Berrut and L. N. Trefethen, "Barycentric Lagrange interpolation",
   SIAM Review 46 (2004), 501-517.
.. [SW86] C. Schneider and W. Werner, "Some new aspects of rational interpolation",
   Math. Comp. 47 (1986), 285-299.
.. [GPH09] D. Garg, M. A. Patterson, W. W. Hager, A. V. Rao, D. A. Benson and
   G. T. Huntington, "A unified framework for the numerical solution of optimal
   control problems using pseudospectral methods", Automatica 46 (2010), 1843-1851.
"""
from __future__ import annotations

import functools
import numbers
from collections.abc import Callable

import numpy as np
import numpy.typing as npt
from scipy.special import roots_jacobi

__all__ = [
    "QUADRATURE_KINDS",
    "barycentric_weights",
    "differentiation_matrix",
    "differentiation_matrix_rect",
    "interpolation_matrix",
    "legendre_gauss",
    "legendre_gauss_lobatto",
    "legendre_gauss_radau",
    "quadrature_rule",
    "quadrature_weights",
]

#: Accepted values of the ``kind`` argument of :func:`quadrature_rule`.
QUADRATURE_KINDS: tuple[str, ...] = ("lg", "lgr", "lgl")

_EPS = np.finfo(float).eps
_MAX_NEWTON = 30


# --------------------------------------------------------------------------- #
# argument checking
# --------------------------------------------------------------------------- #
def _check_n(n: object, minimum: int, rule: str) -> int:
    """Return ``n`` as an ``int`` or raise ``ValueError`` naming ``n``."""
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, numbers.Integral):
        raise ValueError(  # noqa: TRY004 - one error type for every bad n, as documented
            f"n must be an integer number of {rule} nodes, got {n!r} "
            f"({type(n).__name__})"
        )
    n = int(n)
    if n < minimum:
        raise ValueError(f"n must be >= {minimum} for {rule} nodes, got n={n}")
    return n


def _check_points(x: npt.ArrayLike, name: str, distinct: bool) -> np.ndarray:
    """Return ``x`` as a finite 1-D float array or raise ``ValueError`` naming it."""
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a 1-D array of real numbers: {exc}") from None
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got an array of shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} must contain at least one point")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite values")
    if distinct and arr.size > 1:
        s = np.sort(arr)
        if np.any(s[1:] == s[:-1]):
            dup = s[1:][s[1:] == s[:-1]][0]
            raise ValueError(f"{name} must contain distinct points; {dup!r} is repeated")
    return arr


def _check_bw(bw: npt.ArrayLike | None, x: np.ndarray) -> np.ndarray:
    """Barycentric weights of ``x``: computed if ``bw`` is None, else validated."""
    if bw is None:
        return barycentric_weights(x)
    arr = np.asarray(bw, dtype=float)
    if arr.shape != x.shape:
        raise ValueError(
            f"bw must have the same shape as the nodes {x.shape}, got {arr.shape}"
        )
    if not np.all(np.isfinite(arr)) or np.any(arr == 0.0):
        raise ValueError("bw must contain only finite, nonzero barycentric weights")
    return arr


# --------------------------------------------------------------------------- #
# Legendre polynomial evaluation
# --------------------------------------------------------------------------- #
def _legendre(n: int, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Evaluate ``P_n``, ``P_{n-1}``, ``P_n'`` and ``P_{n-1}'`` at ``x`` (``n >= 1``).

    Uses the Bonnet recurrence ``(k+1) P_{k+1} = (2k+1) x P_k - k P_{k-1}`` and the
    derivative recurrence ``P_{k+1}' = (k+1) P_k + x P_k'``, both valid on the whole
    closed interval (no division by ``1 - x^2``).
    """
    x = np.asarray(x, dtype=float)
    p_prev = np.ones_like(x)  # P_0
    p = x.copy()  # P_1
    dp_prev = np.zeros_like(x)  # P_0'
    dp = np.ones_like(x)  # P_1'
    for k in range(1, n):
        p_next = ((2 * k + 1) * x * p - k * p_prev) / (k + 1)
        dp_next = (k + 1) * p + x * dp
        p_prev, p = p, p_next
        dp_prev, dp = dp, dp_next
    return p, p_prev, dp, dp_prev


def _newton(
    x0: np.ndarray, step: Callable[[np.ndarray], np.ndarray]
) -> np.ndarray:
    """Vectorised Newton iteration ``x <- x - step(x)`` until the steps are at the
    rounding level, followed by one more step (cheap insurance; a converged
    Newton step only moves a node by rounding noise)."""
    x = x0.copy()
    for _ in range(_MAX_NEWTON):
        dx = step(x)
        x = x - dx
        if np.max(np.abs(dx), initial=0.0) <= 4.0 * _EPS:
            break
    return x - step(x)


def _jacobi_start(m: int, alpha: float, beta: float) -> np.ndarray:
    """Golub-Welsch [GW69]_ zeros of the Jacobi polynomial ``P_m^{(alpha, beta)}``
    (weight ``(1-x)^alpha (1+x)^beta``), used as Newton starting values."""
    if m == 0:
        return np.empty(0)
    return np.sort(roots_jacobi(m, alpha, beta)[0])


# --------------------------------------------------------------------------- #
# quadrature rules
# --------------------------------------------------------------------------- #
def legendre_gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Legendre-Gauss (LG) nodes and weights on ``(-1, 1)``.

    The nodes are the ``n`` zeros of the Legendre polynomial ``P_n``; the weights are
    ``w_j = 2 / ((1 - x_j^2) P_n'(x_j)^2)``.  The rule integrates polynomials of
    degree ``<= 2n - 1`` exactly.

    Parameters
    ----------
    n : int
        Number of nodes, ``n >= 1``.

    Returns
    -------
    x : ndarray, shape (n,)
        Nodes in strictly increasing order, all in the open interval ``(-1, 1)``,
        exactly antisymmetric (``x[j] == -x[n-1-j]``).
    w : ndarray, shape (n,)
        Positive weights, symmetric, summing to 2.

    Raises
    ------
    ValueError
        If ``n`` is not an integer ``>= 1``.

    Notes
    -----
    Starting values are the Golub-Welsch eigenvalues [GW69]_; they are polished by
    Newton's method on the three-term recurrence (as in [Tre00]_ and [KS05]_,
    Appendix B; see [HT13]_ for an analysis of the accuracy of this approach).

    References
    ----------
    See the module docstring.

    Examples
    --------
    >>> x, w = legendre_gauss(2)
    >>> bool(np.allclose(x, [-1 / np.sqrt(3), 1 / np.sqrt(3)]) and np.allclose(w, 1))
    True
    """
    n = _check_n(n, 1, "Legendre-Gauss")
    x, w = _legendre_gauss_rule(n)
    return x.copy(), w.copy()


@functools.lru_cache(maxsize=256)
def _legendre_gauss_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The rule of :func:`legendre_gauss`, computed once per ``n`` (the error estimate and the
    integral-form dense output ask for the same few rules thousands of times per mesh)."""
    if n == 1:
        return np.zeros(1), np.full(1, 2.0)

    def step(t: np.ndarray) -> np.ndarray:
        p, _, dp, _ = _legendre(n, t)
        return p / dp

    x = _newton(_jacobi_start(n, 0.0, 0.0), step)
    x = 0.5 * (x - x[::-1])  # exact antisymmetry (middle node exactly 0 if n odd)
    # Weights at the exact zero x* = x - d, d = P_n(x)/P_n'(x) (a sub-ulp Newton
    # correction that the recurrence still resolves), to first order in d.  Without
    # this the relative error of the weights near +-1 grows like n^2 * ulp(x).
    p, _, dp, _ = _legendre(n, x)
    one_m_x2 = (1.0 - x) * (1.0 + x)
    d = p / dp
    d2p = (2.0 * x * dp - n * (n + 1) * p) / one_m_x2
    w = 2.0 / ((one_m_x2 + 2.0 * x * d) * (dp - d2p * d) ** 2)
    w = 0.5 * (w + w[::-1])
    return x, w


def legendre_gauss_radau(n: int, *, flipped: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Legendre-Gauss-Radau (LGR) nodes and weights.

    The standard rule (``flipped=False``) has the node ``x_0 = -1`` and the ``n - 1``
    further nodes are the zeros of ``(P_{n-1}(x) + P_n(x)) / (1 + x)``, all in
    ``(-1, 1)``.  The weights are ``w_0 = 2 / n^2`` and
    ``w_j = (1 - x_j) / (n^2 P_{n-1}(x_j)^2)``.  The rule integrates polynomials of
    degree ``<= 2n - 2`` exactly.

    Parameters
    ----------
    n : int
        Number of nodes, ``n >= 1``.
    flipped : bool, optional
        If True return the flipped rule, which includes ``x = +1`` instead of ``-1``
        (nodes ``-x[::-1]``, weights ``w[::-1]`` of the standard rule).

    Returns
    -------
    x : ndarray, shape (n,)
        Nodes in strictly increasing order; ``x[0] == -1`` (or ``x[-1] == 1`` if
        ``flipped``).
    w : ndarray, shape (n,)
        Positive weights summing to 2.

    Raises
    ------
    ValueError
        If ``n`` is not an integer ``>= 1``.

    Notes
    -----
    The interior nodes are the zeros of the Jacobi polynomial ``P_{n-1}^{(0,1)}``;
    their Golub-Welsch values [GW69]_ are polished by Newton's method on
    ``P_{n-1} + P_n`` evaluated by the Legendre recurrence ([KS05]_, Appendix B).
    The weight formula is the one used in the LGR pseudospectral method [GPH09]_.

    References
    ----------
    See the module docstring.

    Examples
    --------
    >>> x, w = legendre_gauss_radau(2)
    >>> bool(np.allclose(x, [-1, 1 / 3]) and np.allclose(w, [0.5, 1.5]))
    True
    """
    n = _check_n(n, 1, "Legendre-Gauss-Radau")
    if n == 1:
        x, w = np.array([-1.0]), np.array([2.0])
    else:

        def step(t: np.ndarray) -> np.ndarray:
            p, pm, dp, dpm = _legendre(n, t)
            return (p + pm) / (dp + dpm)

        t = _newton(_jacobi_start(n - 1, 0.0, 1.0), step)
        x = np.concatenate(([-1.0], t))
        # At the nodes (1 - x) / (n^2 P_{n-1}^2) == 1 / ((1 - x) P_{n-1}'^2)
        # (Abramowitz & Stegun 25.4.31).  The recurrence gives P_{n-1} to good
        # relative accuracy for x < 0 but not near +1, where it is small, and
        # P_{n-1}' the other way round; so the first form is used for x < 0 and
        # the second for x >= 0.  Both are evaluated at the exact zero t* = t - d,
        # d = f(t)/f'(t) with f = P_n + P_{n-1}, to first order in the sub-ulp
        # correction d (otherwise the relative error grows like n^2 ulp).
        p, pm, dp, dpm = _legendre(n, t)
        d = (p + pm) / (dp + dpm)
        d2pm = (2.0 * t * dpm - (n - 1) * n * pm) / ((1.0 - t) * (1.0 + t))
        one_m_t = 1.0 - t + d
        w_int = np.where(
            t < 0.0,
            one_m_t / (n**2 * (pm - dpm * d) ** 2),
            1.0 / (one_m_t * (dpm - d2pm * d) ** 2),
        )
        w = np.concatenate(([2.0 / n**2], w_int))
    if flipped:
        return -x[::-1].copy(), w[::-1].copy()
    return x, w


def legendre_gauss_lobatto(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Legendre-Gauss-Lobatto (LGL) nodes and weights on ``[-1, 1]``.

    The nodes are ``-1``, ``+1`` and the ``n - 2`` zeros of ``P_{n-1}'``; the weights
    are ``w_j = 2 / (n (n - 1) P_{n-1}(x_j)^2)`` (so ``w_0 = w_{n-1} = 2/(n(n-1))``).
    The rule integrates polynomials of degree ``<= 2n - 3`` exactly.

    Parameters
    ----------
    n : int
        Number of nodes, ``n >= 2``.

    Returns
    -------
    x : ndarray, shape (n,)
        Nodes in strictly increasing order with ``x[0] == -1`` and ``x[-1] == 1``,
        exactly antisymmetric.
    w : ndarray, shape (n,)
        Positive weights, symmetric, summing to 2.

    Raises
    ------
    ValueError
        If ``n`` is not an integer ``>= 2``.

    Notes
    -----
    The interior nodes are the zeros of the Jacobi polynomial ``P_{n-2}^{(1,1)}``;
    their Golub-Welsch values [GW69]_ are polished by Newton's method on
    ``P_{n-1}'`` with ``P_{n-1}''`` from the Legendre differential equation
    ``(1 - x^2) P'' = 2 x P' - N (N + 1) P`` ([KS05]_, Appendix B; [Tre00]_).

    References
    ----------
    See the module docstring.

    Examples
    --------
    >>> x, w = legendre_gauss_lobatto(3)
    >>> bool(np.allclose(x, [-1, 0, 1]) and np.allclose(w, [1 / 3, 4 / 3, 1 / 3]))
    True
    """
    n = _check_n(n, 2, "Legendre-Gauss-Lobatto")
    big_n = n - 1  # the nodes are the extrema of P_N on [-1, 1]
    if n == 2:
        interior = np.empty(0)
    else:

        def step(t: np.ndarray) -> np.ndarray:
            p, _, dp, _ = _legendre(big_n, t)
            d2p = (2.0 * t * dp - big_n * (big_n + 1) * p) / ((1.0 - t) * (1.0 + t))
            return dp / d2p

        interior = _newton(_jacobi_start(n - 2, 1.0, 1.0), step)
    x = np.concatenate(([-1.0], interior, [1.0]))
    x = 0.5 * (x - x[::-1])
    p, _, _, _ = _legendre(big_n, x)
    w = 2.0 / (n * (n - 1) * p**2)
    w = 0.5 * (w + w[::-1])
    return x, w


_RULES: dict[str, str] = {
    "lg": "Legendre-Gauss",
    "lgr": "Legendre-Gauss-Radau",
    "lgl": "Legendre-Gauss-Lobatto",
}


def quadrature_rule(kind: str, n: int, *, flipped: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights of the Legendre rule named ``kind``.

    Parameters
    ----------
    kind : {"lg", "lgr", "lgl"}
        ``"lg"`` Legendre-Gauss (:func:`legendre_gauss`), ``"lgr"`` Legendre-Gauss-
        Radau (:func:`legendre_gauss_radau`), ``"lgl"`` Legendre-Gauss-Lobatto
        (:func:`legendre_gauss_lobatto`).  Case-insensitive.
    n : int
        Number of nodes: ``>= 1`` for LG and LGR, ``>= 2`` for LGL.
    flipped : bool, optional
        Only for ``"lgr"``: return the rule that includes ``+1`` instead of ``-1``.

    Returns
    -------
    x, w : ndarray, shape (n,)
        Nodes (increasing) and weights.

    Raises
    ------
    ValueError
        If ``kind`` is not one of the accepted names (the message lists them), if
        ``n`` is invalid for the rule, or if ``flipped`` is given for a rule other
        than LGR.
    """
    if not isinstance(kind, str) or kind.lower() not in _RULES:
        raise ValueError(
            f"kind must be one of {', '.join(repr(k) for k in QUADRATURE_KINDS)}; "
            f"got {kind!r}"
        )
    key = kind.lower()
    if flipped and key != "lgr":
        raise ValueError(f"flipped=True is only meaningful for kind='lgr', not {kind!r}")
    if key == "lg":
        return legendre_gauss(n)
    if key == "lgr":
        return legendre_gauss_radau(n, flipped=flipped)
    return legendre_gauss_lobatto(n)


def quadrature_weights(kind: str, n: int, *, flipped: bool = False) -> np.ndarray:
    """Quadrature weights of the Legendre rule named ``kind``.

    Same arguments and errors as :func:`quadrature_rule`, of which this returns
    only the weights ``w`` (shape ``(n,)``, summing to 2 on ``[-1, 1]``).
    """
    return quadrature_rule(kind, n, flipped=flipped)[1]


# --------------------------------------------------------------------------- #
# barycentric interpolation and differentiation
# --------------------------------------------------------------------------- #
def barycentric_weights(x: npt.ArrayLike) -> np.ndarray:
    """Barycentric weights ``w_j = 1 / prod_{k != j} (x_j - x_k)``, scaled.

    Parameters
    ----------
    x : array_like, shape (n,)
        Distinct, finite nodes.

    Returns
    -------
    w : ndarray, shape (n,)
        The barycentric weights multiplied by a common positive constant so that
        ``max |w| == 1``.  The barycentric formulas are invariant under this
        scaling [BT04]_.

    Raises
    ------
    ValueError
        If ``x`` is not 1-D, is empty, contains non-finite values or repeated points.

    Notes
    -----
    The products are formed with the binary exponent split off after every
    factor (``numpy.frexp``), i.e. as a mantissa in ``[1/2, 1)`` times a power of
    two -- the scaled form of the log-sum ``sum_k log|x_j - x_k|`` without its
    rounding error -- and the common power of two is removed before the weights
    are assembled with ``numpy.ldexp``.  So nothing overflows or underflows for
    hundreds or thousands of nodes (the plain products behave like ``(L/4)^n`` on
    an interval of length ``L``, e.g. ``2^-n`` on ``[-1, 1]`` [BT04]_), and each
    weight carries only the ``O(n eps)`` rounding error of an ``n``-factor product.
    """
    x = _check_points(x, "x", distinct=True)
    n = x.size
    if n == 1:
        return np.ones(1)
    mant = np.ones(n)
    expo = np.zeros(n, dtype=np.int64)
    for k in range(n):
        factor = x - x[k]
        factor[k] = 1.0
        mant, e = np.frexp(mant * factor)
        expo += e
    # |prod_j| = |mant_j| 2^expo_j with |mant_j| in [1/2, 1); w_j = 1 / prod_j.
    w = np.ldexp(1.0 / mant, expo.min() - expo)
    return w / np.max(np.abs(w))


def interpolation_matrix(
    x: npt.ArrayLike, y: npt.ArrayLike, bw: npt.ArrayLike | None = None
) -> np.ndarray:
    """Matrix evaluating the polynomial interpolant through ``x`` at points ``y``.

    ``M @ f(x) == p(y)`` where ``p`` is the polynomial of degree ``< len(x)`` with
    ``p(x_j) = f(x_j)``.

    Parameters
    ----------
    x : array_like, shape (n,)
        Distinct interpolation nodes.
    y : array_like, shape (m,)
        Evaluation points (a scalar is treated as one point).
    bw : array_like, shape (n,), optional
        Barycentric weights of ``x`` (any common scaling); computed with
        :func:`barycentric_weights` if omitted.

    Returns
    -------
    M : ndarray, shape (m, n)
        Rows are the Lagrange basis polynomials evaluated at ``y``.  A row whose
        ``y_i`` equals a node ``x_j`` exactly is the unit row ``e_j``.

    Raises
    ------
    ValueError
        If ``x``, ``y`` or ``bw`` is malformed (the message names it).

    Notes
    -----
    Barycentric formula of the second ("true") kind, [BT04]_ eq. (4.2):
    ``p(y) = sum_j (bw_j / (y - x_j)) f_j / sum_j bw_j / (y - x_j)``.
    """
    x = _check_points(x, "x", distinct=True)
    y = _check_points(y, "y", distinct=False)
    return barycentric_matrix(x, y, _check_bw(bw, x))


def barycentric_matrix(x: np.ndarray, y: np.ndarray, bw: np.ndarray) -> np.ndarray:
    """:func:`interpolation_matrix` without its argument checks, for the hot paths (dense output
    and error estimates call it per segment, thousands of times a mesh): ``x``, ``y`` and ``bw``
    must already be valid 1-D float arrays."""
    diff = y[:, None] - x[None, :]
    hit = diff == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        c = bw[None, :] / diff
        m = c / c.sum(axis=1, keepdims=True)
    rows = hit.any(axis=1)
    m[rows] = hit[rows].astype(float)
    return m


def differentiation_matrix(x: npt.ArrayLike, bw: npt.ArrayLike | None = None) -> np.ndarray:
    """Square differentiation matrix of the polynomial interpolant through ``x``.

    ``D @ f(x) == p'(x)`` where ``p`` interpolates ``f`` at the ``n`` nodes; exact
    for polynomials of degree ``<= n - 1``.

    Parameters
    ----------
    x : array_like, shape (n,)
        Distinct nodes.
    bw : array_like, shape (n,), optional
        Barycentric weights of ``x``; computed if omitted.

    Returns
    -------
    D : ndarray, shape (n, n)
        ``D[i, j] = (bw_j / bw_i) / (x_i - x_j)`` for ``i != j`` and
        ``D[i, i] = -sum_{j != i} D[i, j]``.

    Raises
    ------
    ValueError
        If ``x`` or ``bw`` is malformed.

    Notes
    -----
    [BT04]_ eq. (9.4); the diagonal by the "negative sum trick" (rows of ``D``
    annihilate constants), which is more accurate in floating point than the
    analytic diagonal ([BT04]_ sec. 9; Baltensperger & Trummer, SIAM J. Sci.
    Comput. 24 (2003) 1465-1487).
    """
    x = _check_points(x, "x", distinct=True)
    bw = _check_bw(bw, x)
    n = x.size
    diff = x[:, None] - x[None, :]
    np.fill_diagonal(diff, 1.0)
    d = (bw[None, :] / bw[:, None]) / diff
    np.fill_diagonal(d, 0.0)
    d[np.diag_indices(n)] = -d.sum(axis=1)
    return d


def differentiation_matrix_rect(
    x_support: npt.ArrayLike,
    x_colloc: npt.ArrayLike,
    bw: npt.ArrayLike | None = None,
) -> np.ndarray:
    """Derivative of the interpolant through ``x_support`` evaluated at ``x_colloc``.

    ``D @ f(x_support) == p'(x_colloc)`` with ``p`` the polynomial of degree
    ``< len(x_support)`` interpolating ``f`` at the support points.  This is the
    (rectangular) pseudospectral differentiation matrix of the LG and LGR methods,
    where the state is interpolated on the collocation points plus one
    non-collocated point (e.g. support ``[LGR nodes, +1]`` collocated at the LGR
    nodes [GPH09]_).

    Parameters
    ----------
    x_support : array_like, shape (n,)
        Distinct interpolation (support) points.
    x_colloc : array_like, shape (m,)
        Points at which the derivative is wanted; they may or may not coincide with
        support points.
    bw : array_like, shape (n,), optional
        Barycentric weights of ``x_support``; computed if omitted.

    Returns
    -------
    D : ndarray, shape (m, n)
        Exact (up to rounding) for polynomials of degree ``<= n - 1``.

    Raises
    ------
    ValueError
        If an argument is malformed (the message names it).

    Notes
    -----
    With ``L_j`` the Lagrange basis of the support points,
    ``D[i, j] = L_j'(y_i) = L_j(y_i) * sum_{k != j} 1 / (y_i - x_k)``
    (differentiate ``L_j(y) = bw_j prod_{k != j} (y - x_k)``; cf. [BT04]_ sec. 9,
    [SW86]_).  ``L_j(y_i)`` is taken from the barycentric formula of the second
    kind, which is accurate even very close to a support point, and the sums are
    formed with the term of the support point nearest to ``y_i`` added last and
    never subtracted, so there is no cancellation when ``y_i`` is within a few ulps
    of a support point (the usual barycentric derivative formula
    ``sum_j c_j (p(y) - f_j) / sum_j bw_j / (y - x_j)`` loses ``~ eps / |y - x_m|``
    there).  Where ``y_i`` coincides exactly with a support point ``x_m`` the row
    ``m`` of the square matrix :func:`differentiation_matrix` is used.
    """
    xs = _check_points(x_support, "x_support", distinct=True)
    yc = _check_points(x_colloc, "x_colloc", distinct=False)
    bw = _check_bw(bw, xs)
    n, m = xs.size, yc.size
    out = np.zeros((m, n))
    if n == 1:
        return out

    diff = yc[:, None] - xs[None, :]
    coincide = np.any(diff == 0.0, axis=1)
    free = ~coincide
    if free.any():
        df = diff[free]
        rows = np.arange(df.shape[0])
        nearest = np.argmin(np.abs(df), axis=1)
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            inv = 1.0 / df  # 1 / (y_i - x_k)
            c1 = bw[None, :] * inv
            lagrange = c1 / c1.sum(axis=1, keepdims=True)  # L_j(y_i)
            inv_near = inv[rows, nearest]
            inv[rows, nearest] = 0.0
            sum_far = inv.sum(axis=1)  # sum over k != nearest
            # sum_{k != j} = (sum_far - inv_j) + inv_nearest for j != nearest,
            # and sum_far for j == nearest.
            sigma = (sum_far[:, None] - inv) + inv_near[:, None]
            sigma[rows, nearest] = sum_far
            out[free] = lagrange * sigma
    # exact hits, and (pathologically) y within ~1e-300 of a node, where the
    # reciprocals overflow: use the square matrix row of the nearest node
    fallback = coincide | ~np.all(np.isfinite(out), axis=1)
    if fallback.any():
        dsq = differentiation_matrix(xs, bw)
        out[fallback] = dsq[np.argmin(np.abs(diff[fallback]), axis=1)]
    return out


def integration_matrix(x: npt.ArrayLike, y: npt.ArrayLike, bw: npt.ArrayLike | None = None) -> np.ndarray:
    """Matrix integrating the polynomial interpolant through ``x`` from ``x[0]`` to each ``y_i``.

    ``A @ f(x) == int_{x_0}^{y_i} p(s) ds`` with ``p`` the interpolant of degree ``< len(x)``.
    With ``x`` the ``s`` Lobatto points and ``y = x`` this is the coefficient matrix of the
    ``s``-stage Lobatto IIIA method on ``[-1, 1]`` (Hairer & Wanner, *Solving ODEs II*,
    Sec. IV.5; its last row is the Lobatto quadrature weights).

    Each entry is computed by the ``len(x)``-point Gauss rule on ``[x_0, y_i]``, exact for the
    basis polynomials (degree ``len(x) - 1``).
    """
    x = _check_points(x, "x", distinct=True)
    y = _check_points(y, "y", distinct=False)
    return barycentric_integration_matrix(x, y, _check_bw(bw, x))


def barycentric_integration_matrix(x: np.ndarray, y: np.ndarray, bw: np.ndarray) -> np.ndarray:
    """:func:`integration_matrix` without its argument checks, for the hot paths (the integral
    forms' dense output): ``x``, ``y`` and ``bw`` must already be valid 1-D float arrays."""
    g, w = _legendre_gauss_rule(max(x.size, 1))
    half = 0.5 * (y - x[0])                                  # (m,)
    pts = x[0] + half[:, None] * (g[None, :] + 1.0)          # (m, n_gauss)
    basis = barycentric_matrix(x, pts.ravel(), bw).reshape(y.size, g.size, x.size)
    return half[:, None] * np.einsum("g,mgj->mj", w, basis)
