"""Tests of octrans.nodes (Legendre pseudospectral node maths).

Every check compares with an independently known number: closed-form small rules,
``numpy.polynomial.legendre.leggauss``, the Abramowitz & Stegun error constants of
the Gauss, Radau and Lobatto rules, analytic integrals and derivatives of Legendre
series, known entries of spectral differentiation matrices, closed-form barycentric
weights, and (if mpmath is installed) extended-precision Legendre evaluations.
"""
from __future__ import annotations

from math import factorial

import numpy as np
import numpy.polynomial.legendre as npleg
import pytest

from octrans import nodes

EPS = np.finfo(float).eps
KINDS = ("lg", "lgr", "lgl")
MIN_N = {"lg": 1, "lgr": 1, "lgl": 2}
# degree of exactness of the n-point rule
DEGREE = {"lg": lambda n: 2 * n - 1, "lgr": lambda n: 2 * n - 2, "lgl": lambda n: 2 * n - 3}


def monomial_integral(k: int) -> float:
    """Integral of x^k over [-1, 1]."""
    return 2.0 / (k + 1) if k % 2 == 0 else 0.0


def chebyshev_points(n: int) -> np.ndarray:
    """n Chebyshev points of the second kind, increasing."""
    return np.sort(-np.cos(np.pi * np.arange(n) / (n - 1)))


def node_sets(n: int) -> dict[str, np.ndarray]:
    return {
        "lg": nodes.legendre_gauss(n)[0],
        "lgr": nodes.legendre_gauss_radau(n)[0],
        "lgr_flipped": nodes.legendre_gauss_radau(n, flipped=True)[0],
        "lgl": nodes.legendre_gauss_lobatto(n)[0],
        "cheb": chebyshev_points(n),
    }


# --------------------------------------------------------------------------- #
# quadrature rules: known values
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize("n", [1, 2, 3, 5, 10, 17, 32, 64, 100, 150])
def test_lg_matches_numpy_leggauss(n):
    x, w = nodes.legendre_gauss(n)
    xr, wr = npleg.leggauss(n)
    np.testing.assert_allclose(x, xr, rtol=0, atol=1e-14)
    np.testing.assert_allclose(w, wr, rtol=0, atol=1e-14)


def test_small_rules_closed_form():
    s3, s5, s6 = np.sqrt(3.0), np.sqrt(0.6), np.sqrt(6.0)
    cases = [
        (nodes.legendre_gauss(1), [0.0], [2.0]),
        (nodes.legendre_gauss(2), [-1 / s3, 1 / s3], [1.0, 1.0]),
        (nodes.legendre_gauss(3), [-s5, 0.0, s5], [5 / 9, 8 / 9, 5 / 9]),
        (nodes.legendre_gauss_radau(1), [-1.0], [2.0]),
        (nodes.legendre_gauss_radau(2), [-1.0, 1 / 3], [0.5, 1.5]),
        (
            nodes.legendre_gauss_radau(3),
            [-1.0, (1 - s6) / 5, (1 + s6) / 5],
            [2 / 9, (16 + s6) / 18, (16 - s6) / 18],
        ),
        (nodes.legendre_gauss_radau(2, flipped=True), [-1 / 3, 1.0], [1.5, 0.5]),
        (nodes.legendre_gauss_lobatto(2), [-1.0, 1.0], [1.0, 1.0]),
        (nodes.legendre_gauss_lobatto(3), [-1.0, 0.0, 1.0], [1 / 3, 4 / 3, 1 / 3]),
        (
            nodes.legendre_gauss_lobatto(4),
            [-1.0, -1 / np.sqrt(5), 1 / np.sqrt(5), 1.0],
            [1 / 6, 5 / 6, 5 / 6, 1 / 6],
        ),
        (
            nodes.legendre_gauss_lobatto(5),
            [-1.0, -np.sqrt(3 / 7), 0.0, np.sqrt(3 / 7), 1.0],
            [1 / 10, 49 / 90, 32 / 45, 49 / 90, 1 / 10],
        ),
    ]
    for (x, w), xr, wr in cases:
        np.testing.assert_allclose(x, xr, rtol=0, atol=4 * EPS)
        np.testing.assert_allclose(w, wr, rtol=0, atol=4 * EPS)


def _error_constant(kind: str, n: int) -> float:
    """I - Q for the monomial of degree (exactness degree + 1), from the remainder
    terms of Abramowitz & Stegun 25.4.29 (Gauss), 25.4.31 (Radau), 25.4.32
    (Lobatto) with f^(m)(xi) = m! constant."""
    if kind == "lg":
        return 2 ** (2 * n + 1) * factorial(n) ** 4 / ((2 * n + 1) * factorial(2 * n) ** 2)
    if kind == "lgr":
        return 2 ** (2 * n - 1) * n * factorial(n - 1) ** 4 / factorial(2 * n - 1) ** 2
    return -(
        n * (n - 1) ** 3 * 2 ** (2 * n - 1) * factorial(n - 2) ** 4
        / ((2 * n - 1) * factorial(2 * n - 2) ** 2)
    )


@pytest.mark.parametrize(
    "kind, n", [(k, n) for k in KINDS for n in range(MIN_N[k], 13)]
)
def test_degree_of_exactness_is_sharp(kind, n):
    x, w = nodes.quadrature_rule(kind, n)
    deg = DEGREE[kind](n)
    for k in range(deg + 1):
        assert abs(w @ x**k - monomial_integral(k)) <= 1e-14, (kind, n, k)
    err = monomial_integral(deg + 1) - w @ x ** (deg + 1)
    expected = _error_constant(kind, n)
    assert abs(expected) > 1e-8  # measurably inexact at degree + 1 ...
    assert abs(err - expected) <= 1e-14  # ... by exactly the textbook amount


@pytest.mark.parametrize("kind", KINDS)
def test_structure_for_n_2_to_150(kind):
    for n in range(2, 151):
        x, w = nodes.quadrature_rule(kind, n)
        assert x.shape == w.shape == (n,)
        assert np.all(np.diff(x) > 0), (kind, n)
        assert np.all(w > 0), (kind, n)
        assert abs(w.sum() - 2.0) <= 1e-13, (kind, n)
        if kind == "lg":
            assert -1.0 < x[0] and x[-1] < 1.0
        elif kind == "lgr":
            assert x[0] == -1.0 and x[-1] < 1.0
            assert w[0] == 2.0 / n**2
            xf, wf = nodes.legendre_gauss_radau(n, flipped=True)
            assert xf[-1] == 1.0 and xf[0] > -1.0
            np.testing.assert_array_equal(xf, -x[::-1])
            np.testing.assert_array_equal(wf, w[::-1])
        else:
            assert x[0] == -1.0 and x[-1] == 1.0
            assert w[0] == w[-1] == pytest.approx(2.0 / (n * (n - 1)), rel=1e-14)
        if kind != "lgr":  # symmetric rules
            np.testing.assert_array_equal(x, -x[::-1])
            np.testing.assert_array_equal(w, w[::-1])


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("n", [100, 200])
def test_high_degree_legendre_series_integrated_exactly(kind, n):
    """A random Legendre series of the maximal exact degree integrates to 2 c_0."""
    rng = np.random.default_rng(n)
    x, w = nodes.quadrature_rule(kind, n)
    c = rng.standard_normal(DEGREE[kind](n) + 1)
    q = w @ npleg.legval(x, c)
    assert abs(q - 2.0 * c[0]) <= 1e-13 * np.abs(c).sum()


def _mp_legendre(mp, n, t):
    """P_n, P_{n-1}, P_n', P_{n-1}' at t in mpmath arithmetic."""
    p_prev, p, d_prev, d = mp.mpf(1), t, mp.mpf(0), mp.mpf(1)
    for k in range(1, n):
        p_prev, p = p, ((2 * k + 1) * t * p - k * p_prev) / (k + 1)
        d_prev, d = d, (k + 1) * p_prev + t * d
    return p, p_prev, d, d_prev


@pytest.mark.parametrize("kind", KINDS)
def test_n100_nodes_and_weights_against_mpmath(kind):
    """Distance of each float node to the true zero (one extended-precision Newton
    step) is below one ulp of 1, and the weights agree in relative terms."""
    mp = pytest.importorskip("mpmath")
    n = 100
    x, w = nodes.quadrature_rule(kind, n)
    with mp.workdps(34):
        for xj, wj in zip(x, w):
            t = mp.mpf(float(xj))
            if kind == "lg":
                p, _, d, _ = _mp_legendre(mp, n, t)
                star = t - p / d
                _, _, d, _ = _mp_legendre(mp, n, star)
                w_ref = 2 / ((1 - star**2) * d**2)
            elif kind == "lgr":
                if xj == -1.0:
                    star, w_ref = t, mp.mpf(2) / n**2
                else:
                    p, pm, d, dm = _mp_legendre(mp, n, t)
                    star = t - (p + pm) / (d + dm)
                    _, pm, _, _ = _mp_legendre(mp, n, star)
                    w_ref = (1 - star) / (n**2 * pm**2)
            else:
                big_n = n - 1
                if abs(xj) == 1.0:
                    star, w_ref = t, mp.mpf(2) / (n * (n - 1))
                else:
                    p, _, d, _ = _mp_legendre(mp, big_n, t)
                    d2 = (2 * t * d - big_n * (big_n + 1) * p) / (1 - t**2)
                    star = t - d / d2
                    p, _, _, _ = _mp_legendre(mp, big_n, star)
                    w_ref = mp.mpf(2) / (n * (n - 1) * p**2)
            assert abs(float(star - t)) <= EPS, (kind, xj)
            assert abs(float((wj - w_ref) / w_ref)) <= 1e-13, (kind, xj)


def test_n100_lg_residual_without_mpmath():
    """P_100 vanishes at the nodes to rounding level (float recurrence check)."""
    x, _ = nodes.legendre_gauss(100)
    c = np.zeros(101)
    c[100] = 1.0
    p = npleg.legval(x, c)
    dp = npleg.legval(x, npleg.legder(c))
    assert np.max(np.abs(p / dp)) <= 4 * EPS


# --------------------------------------------------------------------------- #
# dispatcher
# --------------------------------------------------------------------------- #
def test_quadrature_dispatch():
    for kind, fn in [
        ("lg", nodes.legendre_gauss),
        ("lgr", nodes.legendre_gauss_radau),
        ("LGL", nodes.legendre_gauss_lobatto),
    ]:
        x, w = nodes.quadrature_rule(kind, 7)
        xr, wr = fn(7)
        np.testing.assert_array_equal(x, xr)
        np.testing.assert_array_equal(w, wr)
        np.testing.assert_array_equal(nodes.quadrature_weights(kind, 7), wr)
    np.testing.assert_array_equal(
        nodes.quadrature_weights("lgr", 5, flipped=True),
        nodes.legendre_gauss_radau(5, flipped=True)[1],
    )
    assert nodes.QUADRATURE_KINDS == ("lg", "lgr", "lgl")


# --------------------------------------------------------------------------- #
# barycentric weights, interpolation, differentiation
# --------------------------------------------------------------------------- #
def _same_up_to_scale(a, b, tol):
    a = a / a[0]
    b = b / b[0]
    return np.max(np.abs(a - b)) / np.max(np.abs(b)) <= tol


def test_barycentric_weights_closed_forms():
    # tiny example by hand: 1/((0-1)(0-3)), 1/((1-0)(1-3)), 1/((3-0)(3-1))
    np.testing.assert_allclose(nodes.barycentric_weights([0.0, 1.0, 3.0]), [2 / 3, -1, 1 / 3])
    assert np.max(np.abs(nodes.barycentric_weights(np.linspace(-1, 1, 9)))) == 1.0
    n = 40
    j = np.arange(n)
    sign = (-1.0) ** j
    # Chebyshev points of the 2nd kind: (-1)^j, halved at the ends (Berrut & Trefethen 2004)
    ref = sign * np.r_[0.5, np.ones(n - 2), 0.5]
    assert _same_up_to_scale(nodes.barycentric_weights(chebyshev_points(n)), ref, 1e-13)
    # Legendre rules (Wang, Huybrechs & Vandewalle, Math. Comp. 83 (2014)):
    x, w = nodes.legendre_gauss(n)
    assert _same_up_to_scale(nodes.barycentric_weights(x), sign * np.sqrt((1 - x**2) * w), 1e-13)
    x, w = nodes.legendre_gauss_radau(n)
    assert _same_up_to_scale(nodes.barycentric_weights(x), sign * np.sqrt((1 - x) * w), 1e-13)
    x, w = nodes.legendre_gauss_lobatto(n)
    assert _same_up_to_scale(nodes.barycentric_weights(x), sign * np.sqrt(w), 1e-13)


def test_barycentric_weights_do_not_overflow():
    # plain products are ~ 2^-n: 2^-1500 underflows in double precision
    n = 1500
    bw = nodes.barycentric_weights(chebyshev_points(n))
    assert np.all(np.isfinite(bw)) and np.all(bw != 0)
    ref = (-1.0) ** np.arange(n) * np.r_[0.5, np.ones(n - 2), 0.5]
    assert _same_up_to_scale(bw, ref, 1e-9)
    # widely scaled nodes (products ~ 1e6^49) also stay finite
    bw = nodes.barycentric_weights(np.linspace(0.0, 1e6, 50))
    assert np.all(np.isfinite(bw)) and np.max(np.abs(bw)) == 1.0


def _random_series(rng, degree):
    return rng.standard_normal(degree + 1) / (1.0 + np.arange(degree + 1))


@pytest.mark.parametrize("n", [1, 2, 3, 8, 20, 40])
def test_interpolation_matrix(n):
    rng = np.random.default_rng(n)
    y = np.sort(rng.uniform(-1, 1, 13))
    sets = node_sets(n) if n >= 2 else {"lg": np.zeros(1), "lgr": np.array([-1.0])}
    for x in sets.values():
        m_id = nodes.interpolation_matrix(x, x)
        np.testing.assert_array_equal(m_id, np.eye(x.size))
        c = _random_series(rng, x.size - 1)
        m = nodes.interpolation_matrix(x, y)
        assert m.shape == (y.size, x.size)
        np.testing.assert_allclose(m @ npleg.legval(x, c), npleg.legval(y, c), rtol=0, atol=1e-13)
        # mixed: some evaluation points are nodes
        k = min(2, x.size)
        ym = np.r_[y[:3], x[:k], y[3:5]]
        mm = nodes.interpolation_matrix(x, ym, bw=nodes.barycentric_weights(x))
        np.testing.assert_array_equal(mm[3 : 3 + k], np.eye(x.size)[:k])
        np.testing.assert_allclose(mm @ npleg.legval(x, c), npleg.legval(ym, c), rtol=0, atol=1e-13)


def test_interpolation_matrix_rows_sum_to_one_and_scalar_point():
    x = nodes.legendre_gauss_lobatto(9)[0]
    m = nodes.interpolation_matrix(x, 0.3)
    assert m.shape == (1, 9)
    assert m.sum() == pytest.approx(1.0, abs=1e-15)


@pytest.mark.parametrize("n", [2, 3, 5, 10, 20, 30, 40])
def test_differentiation_matrix_exact_on_polynomials(n):
    rng = np.random.default_rng(100 + n)
    for name, x in node_sets(n).items():
        d = nodes.differentiation_matrix(x)
        assert d.shape == (n, n)
        np.testing.assert_allclose(d.sum(axis=1), 0.0, atol=1e-13 * n**2)  # negative-sum trick
        for _ in range(3):
            c = rng.standard_normal(n)  # degree n - 1
            exact = npleg.legval(x, npleg.legder(c))
            err = np.max(np.abs(d @ npleg.legval(x, c) - exact))
            assert err <= 1e-10 * max(np.max(np.abs(exact)), 1.0), (name, n)


def test_differentiation_matrix_known_entries():
    # Chebyshev (Trefethen, Spectral Methods in MATLAB, cheb.m): corners +-(2N^2+1)/6
    big_n = 16
    d = nodes.differentiation_matrix(chebyshev_points(big_n + 1))
    assert d[0, 0] == pytest.approx(-(2 * big_n**2 + 1) / 6, rel=1e-13)
    assert d[-1, -1] == pytest.approx((2 * big_n**2 + 1) / 6, rel=1e-13)
    # LGL (Canuto, Hussaini, Quarteroni & Zang, eq. 2.4.34): corners -+N(N+1)/4,
    # zero interior diagonal, off-diagonal P_N(x_i)/(P_N(x_j)(x_i - x_j))
    x, _ = nodes.legendre_gauss_lobatto(big_n + 1)
    d = nodes.differentiation_matrix(x)
    assert d[0, 0] == pytest.approx(-big_n * (big_n + 1) / 4, rel=1e-13)
    assert d[-1, -1] == pytest.approx(big_n * (big_n + 1) / 4, rel=1e-13)
    np.testing.assert_allclose(np.diag(d)[1:-1], 0.0, atol=1e-12)
    c = np.zeros(big_n + 1)
    c[big_n] = 1.0
    p = npleg.legval(x, c)
    ref = p[:, None] / (p[None, :] * (x[:, None] - x[None, :] + np.eye(x.size)))
    off = ~np.eye(x.size, dtype=bool)
    np.testing.assert_allclose(d[off], ref[off], rtol=1e-12)


@pytest.mark.parametrize("n", [1, 2, 3, 5, 10, 20, 40])
def test_rect_lgr_support_plus_one(n):
    """LGR: state on [LGR nodes, +1], derivative at the LGR nodes, exact to degree n."""
    rng = np.random.default_rng(200 + n)
    tau, _ = nodes.legendre_gauss_radau(n)
    support = np.r_[tau, 1.0]
    d = nodes.differentiation_matrix_rect(support, tau)
    assert d.shape == (n, n + 1)
    np.testing.assert_allclose(d.sum(axis=1), 0.0, atol=1e-12 * n**2)
    for _ in range(3):
        c = rng.standard_normal(n + 1)  # degree n
        exact = npleg.legval(tau, npleg.legder(c))
        err = np.max(np.abs(d @ npleg.legval(support, c) - exact))
        assert err <= 1e-10 * max(np.max(np.abs(exact)), 1.0)
    # coincident rows are exactly the square-matrix rows
    np.testing.assert_array_equal(d, nodes.differentiation_matrix(support)[:n])


@pytest.mark.parametrize("n", [1, 4, 15, 40])
def test_rect_lg_support_minus_one(n):
    """LG: state on [-1, LG nodes], derivative at the LG nodes, exact to degree n."""
    rng = np.random.default_rng(300 + n)
    tau, _ = nodes.legendre_gauss(n)
    support = np.r_[-1.0, tau]
    d = nodes.differentiation_matrix_rect(support, tau)
    c = rng.standard_normal(n + 1)
    exact = npleg.legval(tau, npleg.legder(c))
    err = np.max(np.abs(d @ npleg.legval(support, c) - exact))
    assert err <= 1e-10 * max(np.max(np.abs(exact)), 1.0)


@pytest.mark.parametrize("n", [3, 12, 40])
def test_rect_at_points_off_the_support(n):
    rng = np.random.default_rng(400 + n)
    x, _ = nodes.legendre_gauss_lobatto(n)
    # random points, and points within 1 ulp / 1e-12 / 1e-9 of support points
    # (where the textbook barycentric derivative formula cancels badly)
    near = [np.nextafter(x[1], 1.0), x[2] + 1e-9, x[-2] - 1e-12, np.nextafter(x[-1], 0.0)]
    y = np.r_[rng.uniform(-1, 1, 17), near, 0.99999]
    d = nodes.differentiation_matrix_rect(x, y, bw=nodes.barycentric_weights(x))
    assert d.shape == (y.size, n)
    for _ in range(3):
        c = rng.standard_normal(n)
        exact = npleg.legval(y, npleg.legder(c))
        err = np.max(np.abs(d @ npleg.legval(x, c) - exact))
        assert err <= 1e-12 * max(np.max(np.abs(exact)), 1.0)
    # and the rows are continuous at the support points
    np.testing.assert_allclose(
        nodes.differentiation_matrix_rect(x, [np.nextafter(x[1], 1.0)])[0],
        nodes.differentiation_matrix(x)[1],
        rtol=0,
        atol=1e-12 * n**2,
    )


def test_rect_single_support_point_is_zero():
    d = nodes.differentiation_matrix_rect([0.2], [0.0, 0.5])
    np.testing.assert_array_equal(d, [[0.0], [0.0]])


# --------------------------------------------------------------------------- #
# bad arguments
# --------------------------------------------------------------------------- #
@pytest.mark.parametrize(
    "call",
    [
        lambda: nodes.legendre_gauss(0),
        lambda: nodes.legendre_gauss(-3),
        lambda: nodes.legendre_gauss(2.5),
        lambda: nodes.legendre_gauss("4"),
        lambda: nodes.legendre_gauss(True),
        lambda: nodes.legendre_gauss_radau(0),
        lambda: nodes.legendre_gauss_radau(0, flipped=True),
        lambda: nodes.legendre_gauss_lobatto(1),
        lambda: nodes.quadrature_rule("lgl", 1),
        lambda: nodes.quadrature_weights("lg", 0),
    ],
)
def test_bad_n(call):
    with pytest.raises(ValueError, match=r"^n must be"):
        call()


def test_n_accepts_numpy_integers():
    x, _ = nodes.legendre_gauss(np.int64(4))
    assert x.size == 4


@pytest.mark.parametrize("kind", ["gauss", "", "lgx", None, 3])
def test_bad_kind(kind):
    with pytest.raises(ValueError, match=r"kind must be one of 'lg', 'lgr', 'lgl'"):
        nodes.quadrature_weights(kind, 4)
    with pytest.raises(ValueError, match=r"kind"):
        nodes.quadrature_rule(kind, 4)


def test_flipped_only_for_lgr():
    with pytest.raises(ValueError, match="flipped"):
        nodes.quadrature_rule("lg", 4, flipped=True)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: nodes.barycentric_weights([0.0, 1.0, 0.0]), "x"),
        (lambda: nodes.barycentric_weights([[0.0, 1.0], [2.0, 3.0]]), "x"),
        (lambda: nodes.barycentric_weights([]), "x"),
        (lambda: nodes.barycentric_weights([0.0, np.nan]), "x"),
        (lambda: nodes.barycentric_weights(["a", "b"]), "x"),
        (lambda: nodes.interpolation_matrix([0.0, 1.0], [[0.5]]), "y"),
        (lambda: nodes.interpolation_matrix([0.0, 1.0], [np.inf]), "y"),
        (lambda: nodes.interpolation_matrix([0.0, 0.0], [0.5]), "x"),
        (lambda: nodes.interpolation_matrix([0.0, 1.0], [0.5], bw=[1.0]), "bw"),
        (lambda: nodes.interpolation_matrix([0.0, 1.0], [0.5], bw=[1.0, 0.0]), "bw"),
        (lambda: nodes.differentiation_matrix([1.0, 1.0]), "x"),
        (lambda: nodes.differentiation_matrix([0.0, 1.0], bw=[1.0, 2.0, 3.0]), "bw"),
        (lambda: nodes.differentiation_matrix_rect([0.0, 0.0], [0.5]), "x_support"),
        (lambda: nodes.differentiation_matrix_rect([0.0, 1.0], [np.nan]), "x_colloc"),
        (lambda: nodes.differentiation_matrix_rect([0.0, 1.0], [0.5], bw=[1.0]), "bw"),
    ],
)
def test_bad_points(call, name):
    with pytest.raises(ValueError, match=rf"^{name} must"):
        call()
