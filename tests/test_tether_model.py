"""Independent checks of the electrodynamic-tether physics model.

Each test derives the expected result by a route that does not reuse the
model's formulas: numerical cross products, virtual work by quadrature along
the tether, finite differences of a Cartesian two-body state, a Lagrangian
differentiated by casadi's AD, and the Kepler equation.
"""

import math

import casadi as ca
import numpy as np
import pytest
from octrans_tether import model
from octrans_tether.model import TetherParameters
from scipy.integrate import solve_ivp

MU = 3.986004418e14
P = TetherParameters()


# ----------------------------------------------------------------------------
# helpers written independently of the model
# ----------------------------------------------------------------------------
def unit_l(theta, phi):
    """Tether unit vector for the attitude convention (x radial, y along-track, z normal)."""
    return np.array([math.cos(phi) * math.cos(theta),
                     math.cos(phi) * math.sin(theta),
                     math.sin(phi)])


def coe_to_rv(a, e, i, Om, w, nu, mu=MU):
    """Classical elements -> inertial position/velocity (perifocal, then 3-1-3 rotation)."""
    p = a * (1 - e * e)
    r = p / (1 + e * math.cos(nu))
    r_pf = np.array([r * math.cos(nu), r * math.sin(nu), 0.0])
    v_pf = math.sqrt(mu / p) * np.array([-math.sin(nu), e + math.cos(nu), 0.0])

    def R3(x):
        c, s = math.cos(x), math.sin(x)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])

    def R1(x):
        c, s = math.cos(x), math.sin(x)
        return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])

    Q = R3(Om) @ R1(i) @ R3(w)
    return Q @ r_pf, Q @ v_pf


def rv_to_coe(r, v, mu=MU):
    """Inertial position/velocity -> (a, e, i, Omega, omega, nu), angles via atan2."""
    rn = np.linalg.norm(r)
    hv = np.cross(r, v)
    hn = np.linalg.norm(hv)
    hhat = hv / hn
    ev = ((v @ v - mu / rn) * r - (r @ v) * v) / mu
    e = np.linalg.norm(ev)
    a = 1.0 / (2.0 / rn - (v @ v) / mu)
    i = math.atan2(math.hypot(hv[0], hv[1]), hv[2])
    Om = math.atan2(hv[0], -hv[1])
    nhat = np.array([math.cos(Om), math.sin(Om), 0.0])
    m_hat = np.cross(hhat, nhat)
    w = math.atan2(ev @ m_hat, ev @ nhat)
    ehat = ev / e
    nu = math.atan2(r @ np.cross(hhat, ehat), r @ ehat)
    return np.array([a, e, i, Om, w, nu])


def wrap(x):
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi


def solve_kepler(M, e):
    E = M if e < 0.8 else math.pi
    for _ in range(50):
        dE = (E - e * math.sin(E) - M) / (1 - e * math.cos(E))
        E -= dE
        if abs(dE) < 1e-15:
            break
    return E


def random_field(rng):
    return tuple(rng.normal(scale=3e-5, size=3))


# ----------------------------------------------------------------------------
# 1. force = I L (l x B) / m
# ----------------------------------------------------------------------------
def test_force_is_cross_product():
    rng = np.random.default_rng(1)
    for _ in range(50):
        theta, phi = rng.uniform(-np.pi, np.pi), rng.uniform(-np.pi / 2, np.pi / 2)
        B = random_field(rng)
        I = rng.uniform(-4, 4)
        expected = I * P.L * np.cross(unit_l(theta, phi), np.array(B)) / P.m
        got = np.array(model.perturbing_acceleration(I, theta, phi, B, P), dtype=float)
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())
        np.testing.assert_allclose(model.tether_direction(theta, phi), unit_l(theta, phi),
                                   rtol=0, atol=1e-15)


def test_force_vectorised_over_numpy_arrays():
    rng = np.random.default_rng(11)
    theta = rng.uniform(-1, 1, 7)
    phi = rng.uniform(-1, 1, 7)
    B = tuple(rng.normal(scale=3e-5, size=(3, 7)))
    f = model.perturbing_acceleration(2.0, theta, phi, B, P)
    assert all(isinstance(c, np.ndarray) and c.shape == (7,) for c in f)
    for k in range(7):
        scalar = model.perturbing_acceleration(2.0, theta[k], phi[k], tuple(b[k] for b in B), P)
        np.testing.assert_allclose([c[k] for c in f], scalar, rtol=1e-14)


# ----------------------------------------------------------------------------
# 2. torques by virtual work
# ----------------------------------------------------------------------------
def virtual_work_torques(I, theta, phi, B, params, n=2000, m1_at_start=True):
    """Generalised forces Q_q = sum_s dF(s) . dr(s)/dq by midpoint quadrature.

    The current flows along +l (s from 0 to L).  With ``m1_at_start`` the
    subsatellite m1 sits at s = 0 and m2 at s = L; the centre of mass is at
    s_cm = (m2 L + mt L/2) / m and an element sits at r(s) = (s - s_cm) l.
    dr/dq is taken by central finite differences of l(theta, phi).
    """
    L, m = params.L, params.m
    heavy_far = params.m2 if m1_at_start else params.m1
    s_cm = (heavy_far * L + params.mt * L / 2) / m
    ds = L / n
    s = (np.arange(n) + 0.5) * ds
    Bv = np.array(B)
    l0 = unit_l(theta, phi)
    dF = I * ds * np.cross(l0, Bv)                # same for every element
    h = 1e-6
    dl_dth = (unit_l(theta + h, phi) - unit_l(theta - h, phi)) / (2 * h)
    dl_dph = (unit_l(theta, phi + h) - unit_l(theta, phi - h)) / (2 * h)
    arm = s - s_cm
    Q_th = np.sum((arm[:, None] * dl_dth[None, :]) @ dF)
    Q_ph = np.sum((arm[:, None] * dl_dph[None, :]) @ dF)
    return Q_th, Q_ph


def test_torques_against_virtual_work():
    """Eq. 13 matches virtual work; Eq. 14 as printed has the opposite sign.

    Findings (established numerically here):

    * Theta = [m1^2 - m2^2 + mt (m1 - m2)] / m^2 = (m1 - m2) / m, and the
      moment integral  int_0^L (s - s_cm) ds = Theta L^2 / 2  when m1 is at
      s = 0, i.e. the end where the current enters the tether (current along
      +l, the same l that makes Eqs. 15-17 equal I L (l x B)/m).
    * With that layout virtual work gives Q_theta of Eq. 13 exactly, but
      Q_phi = +(I L^2/2) Theta [By cos theta - Bx sin theta], i.e. the
      negative of Eq. 14 as printed.
    * Putting m1 at s = L flips both torques, so then Eq. 14 matches and
      Eq. 13 does not.  The ratio Q_phi/Q_theta is independent of the layout,
      hence no layout reproduces both printed torques: Eq. 14 (or Eq. 13)
      carries a sign inconsistent with Eqs. 15-17 and the virtual work of
      Eq. 9.
    * The model follows the paper as printed (the paper is the spec); this
      test asserts Q_theta = Q_theta^vw and Q_phi = -Q_phi^vw.
    """
    assert P.Theta == pytest.approx((P.m1 - P.m2) / P.m, rel=1e-14)
    rng = np.random.default_rng(2)
    for _ in range(20):
        theta, phi = rng.uniform(-np.pi, np.pi), rng.uniform(-1.4, 1.4)
        B = random_field(rng)
        I = rng.uniform(-4, 4)
        Qth_vw, Qph_vw = virtual_work_torques(I, theta, phi, B, P)
        Qth, Qph = model.electrodynamic_torques(I, theta, phi, B, P)
        scale = abs(I) * P.L**2 * np.linalg.norm(B)
        assert abs(Qth - Qth_vw) < 1e-8 * scale
        assert abs(Qph - (-Qph_vw)) < 1e-8 * scale
        # the other layout flips both signs -> Q_theta no longer matches
        Qth_alt, Qph_alt = virtual_work_torques(I, theta, phi, B, P, m1_at_start=False)
        assert Qth_alt == pytest.approx(-Qth_vw, rel=1e-9, abs=1e-12 * scale)
        assert Qph_alt == pytest.approx(-Qph_vw, rel=1e-9, abs=1e-12 * scale)


def test_m_star_is_inertia_about_cm():
    """m* L^2 equals the moment of inertia of m1, m2 and a uniform rod about the CM."""
    L, m = P.L, P.m
    s_cm = (P.m2 * L + P.mt * L / 2) / m
    n = 20000
    s = (np.arange(n) + 0.5) * L / n
    inertia = P.m1 * s_cm**2 + P.m2 * (L - s_cm)**2 + np.sum((P.mt / n) * (s - s_cm)**2)
    assert P.m_star * L**2 == pytest.approx(inertia, rel=1e-8)


# ----------------------------------------------------------------------------
# 3. Gauss equations vs finite differences of Cartesian elements
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("elements", [
    (6878e3, 0.02, math.radians(30), math.radians(30), math.radians(50), 0.3),
    (7500e3, 0.15, math.radians(63), math.radians(-100), math.radians(200), 2.5),
    (8000e3, 0.3, math.radians(100), math.radians(10), math.radians(-40), -1.9),
])
def test_gauss_rates_against_cartesian_finite_differences(elements):
    a, e, i, Om, w, nu = elements
    r, v = coe_to_rv(*elements)
    back = rv_to_coe(r, v)
    assert back[0] == pytest.approx(a, rel=1e-13)
    np.testing.assert_allclose(back[1], e, rtol=0, atol=1e-12)
    np.testing.assert_allclose(wrap(back[2:] - np.array(elements[2:])), 0, atol=1e-11)
    rhat = r / np.linalg.norm(r)
    hhat = np.cross(r, v)
    hhat /= np.linalg.norm(hhat)
    that = np.cross(hhat, rhat)
    dv = 1e-2
    # J[k, j] = d element_k / d v along basis j (r, theta, h)
    J = np.zeros((6, 3))
    for j, d in enumerate((rhat, that, hhat)):
        plus = rv_to_coe(r, v + dv * d)
        minus = rv_to_coe(r, v - dv * d)
        diff = plus - minus
        diff[2:] = wrap(diff[2:])
        J[:, j] = diff / (2 * dv)
    p = a * (1 - e * e)
    h = math.sqrt(MU * p)
    rn = p / (1 + e * math.cos(nu))
    keplerian = np.array([0, 0, 0, 0, 0, h / rn**2])
    for j in range(3):
        f = [0.0, 0.0, 0.0]
        f[j] = 1.0
        rates = np.array(model.gauss_rates(a, e, i, Om, w, nu, *f, MU), dtype=float) - keplerian
        for k in range(6):
            scale = np.abs(J[k]).max()
            assert abs(rates[k] - J[k, j]) <= 1e-6 * scale, (k, j, rates[k], J[k, j])
    # random combination (linearity in f) incl. the Keplerian part of nu
    f = np.array([1e-3, -2e-3, 3e-3])
    rates = np.array(model.gauss_rates(a, e, i, Om, w, nu, *f, MU), dtype=float)
    np.testing.assert_allclose(rates - keplerian, J @ f, rtol=1e-6,
                               atol=1e-6 * (np.abs(J) @ np.abs(f)).max())


def test_orbit_quantities():
    p, h, r = model.orbit_quantities(7000e3, 0.1, 1.0, MU)
    assert p == pytest.approx(7000e3 * 0.99)
    assert h == pytest.approx(math.sqrt(MU * 7000e3 * 0.99))
    rv, vv = coe_to_rv(7000e3, 0.1, 0.5, 0.2, 0.3, 1.0)
    assert r == pytest.approx(np.linalg.norm(rv), rel=1e-12)
    assert h == pytest.approx(np.linalg.norm(np.cross(rv, vv)), rel=1e-12)


# ----------------------------------------------------------------------------
# magnetic field vs a Cartesian dipole
# ----------------------------------------------------------------------------
def test_magnetic_field_matches_cartesian_dipole():
    """Eqs. 10-12 = mu_m/R^3 [3 (m.r) r - m] with m = -Z (Earth's dipole points south)."""
    rng = np.random.default_rng(3)
    for _ in range(10):
        el = (7000e3, 0.05, rng.uniform(0.1, 3.0), rng.uniform(-3, 3),
              rng.uniform(-3, 3), rng.uniform(-3, 3))
        r, v = coe_to_rv(*el)
        R = np.linalg.norm(r)
        rhat = r / R
        hhat = np.cross(r, v)
        hhat /= np.linalg.norm(hhat)
        that = np.cross(hhat, rhat)
        mhat = np.array([0, 0, -1.0])
        Bvec = P.mu_m / R**3 * (3 * (mhat @ rhat) * rhat - mhat)
        expected = [Bvec @ rhat, Bvec @ that, Bvec @ hhat]
        got = model.magnetic_field(el[2], el[4], el[5], R, P.mu_m)
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12 * np.linalg.norm(Bvec))


# ----------------------------------------------------------------------------
# Eqs. 7-8 vs a Lagrangian
# ----------------------------------------------------------------------------
def test_libration_accelerations_from_lagrangian():
    """Eqs. 7-8 = Euler-Lagrange equations of a rigid tether in the rotating Euler-Hill frame.

    Per unit inertia m* L^2: T = |dl/dt + nu_dot z x l|^2 / 2,
    V = (mu/r^3)(1 - 3 (l.x)^2)/2, with nu(t) Keplerian, so that the
    explicit time dependence enters through nu; generalised forces Q/(m* L^2).
    """
    e, p_orb = 0.15, 7200e3
    q = ca.SX.sym("q", 2)
    qd = ca.SX.sym("qd", 2)
    nu = ca.SX.sym("nu")
    Qs = ca.SX.sym("Q", 2)
    th, ph = q[0], q[1]
    l = ca.vertcat(ca.cos(ph) * ca.cos(th), ca.cos(ph) * ca.sin(th), ca.sin(ph))
    ldot = ca.jacobian(l, q) @ qd
    nudot = math.sqrt(MU * p_orb) * (1 + e * ca.cos(nu))**2 / p_orb**2
    mu_r3 = MU * (1 + e * ca.cos(nu))**3 / p_orb**3
    vel = ldot + nudot * ca.cross(ca.DM([0, 0, 1]), l)
    lag = 0.5 * ca.dot(vel, vel) - 0.5 * mu_r3 * (1 - 3 * l[0]**2)
    dL_dqd = ca.gradient(lag, qd)
    M = ca.jacobian(dL_dqd, qd)
    rhs = (ca.gradient(lag, q) + Qs / (P.m_star * P.L**2)
           - ca.jacobian(dL_dqd, q) @ qd - ca.jacobian(dL_dqd, nu) * nudot)
    qdd = ca.solve(M, rhs)
    f = ca.Function("f", [q, qd, nu, Qs], [qdd, nudot])
    rng = np.random.default_rng(4)
    for _ in range(20):
        qv = [rng.uniform(-np.pi, np.pi), rng.uniform(-1.2, 1.2)]
        qdv = list(rng.normal(scale=2e-3, size=2))
        nuv = rng.uniform(-np.pi, np.pi)
        Qv = list(rng.normal(scale=50.0, size=2))
        expected, nud = f(qv, qdv, nuv, Qv)
        got = model.libration_accelerations(qv[0], qv[1], qdv[0], qdv[1], e, nuv,
                                            float(nud), Qv[0], Qv[1], P)
        np.testing.assert_allclose(got, np.array(expected).ravel(), rtol=1e-9,
                                   atol=1e-12 * np.abs(np.array(expected)).max())


# ----------------------------------------------------------------------------
# 4. zero current: Keplerian motion
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("librations", [False, True])
def test_zero_current_is_keplerian(librations):
    x0 = [1.0, P.e0, P.i0, P.Omega0, P.omega0, P.nu0]
    if librations:
        x0 += [0.0, 0.0, 0.0, 0.0]
    tau_eval = np.linspace(0, 10, 41)
    sol = solve_ivp(lambda t, x: model.tether_rates(x, 0.0, P, librations),
                    (0, 10), x0, method="DOP853", rtol=1e-11, atol=1e-12, t_eval=tau_eval)
    assert sol.success
    np.testing.assert_allclose(sol.y[:5] - np.array(x0[:5])[:, None], 0, atol=1e-10)
    e = P.e0
    E0 = 2 * math.atan(math.sqrt((1 - e) / (1 + e)) * math.tan(P.nu0 / 2))
    M0 = E0 - e * math.sin(E0)
    nu_expected = []
    for tau in tau_eval:
        E = solve_kepler(M0 + tau, e)  # tau is in units of 1/n0 and n = n0
        nu_expected.append(2 * math.atan2(math.sqrt(1 + e) * math.sin(E / 2),
                                          math.sqrt(1 - e) * math.cos(E / 2)))
    np.testing.assert_allclose(wrap(sol.y[5] - np.array(nu_expected)), 0, atol=1e-8)
    if librations:
        # the out-of-plane angle is not excited, the pitch is (eccentric orbit)
        np.testing.assert_allclose(sol.y[7], 0, atol=1e-14)
        assert np.abs(sol.y[6]).max() > 1e-3


# ----------------------------------------------------------------------------
# 5. units and derived parameters
# ----------------------------------------------------------------------------
def test_derived_parameters_by_hand():
    assert P.m == 420.0
    assert P.m_star == pytest.approx(260.0 * 160.0 / 420.0 - 20.0 / 6.0, rel=1e-14)
    assert P.m_star == pytest.approx(95.7142857142857, rel=1e-12)
    assert P.Theta == pytest.approx(42000.0 / 176400.0, rel=1e-14)   # = 100/420
    assert P.n0 == pytest.approx(math.sqrt(3.986004418e14 / 6878e3**3), rel=1e-14)
    assert P.n0 == pytest.approx(1.10682e-3, rel=1e-5)                # period ~94.6 min
    assert P.r0 == pytest.approx(6878e3 * 0.98, rel=1e-14)            # nu0 = 0
    assert P.i0 == pytest.approx(math.pi / 6) and P.omega0 == pytest.approx(5 * math.pi / 18)


def test_acceleration_magnitude_with_max_current():
    """I = 4 A: the acceleration scale I L mu_m / (m a0^3) is ~3.5e-3 m/s^2."""
    I = 4.0
    scale = I * 15e3 * 8e15 / (420.0 * 6878e3**3)      # I L |B|/m with |B| ~ mu_m/a0^3
    assert scale == pytest.approx(3.51e-3, rel=1e-2)
    R = P.r0                                            # perigee, nu0 = 0
    k = P.mu_m / R**3                                   # ~2.61e-5 T
    i, u = P.i0, P.omega0 + P.nu0
    Bmag = k * math.sqrt(4 * math.sin(u)**2 * math.sin(i)**2
                         + math.cos(u)**2 * math.sin(i)**2 + math.cos(i)**2)
    B = model.magnetic_field(P.i0, P.omega0, P.nu0, R, P.mu_m)
    assert np.linalg.norm(B) == pytest.approx(Bmag, rel=1e-12)
    f = model.perturbing_acceleration(I, 0.0, 0.0, B, P)
    # vertical tether: no radial force, tangential = -I L k cos i / m
    assert f[0] == 0.0
    assert f[1] == pytest.approx(-I * P.L * k * math.cos(i) / P.m, rel=1e-12)
    assert abs(f[1]) == pytest.approx(3.23e-3, rel=1e-2)
    assert 0.5 * scale < abs(f[1]) < 1.5 * scale
    # |f| = I L |B_perp| / m <= I L |B| / m for any attitude
    rng = np.random.default_rng(5)
    for _ in range(20):
        fa = model.perturbing_acceleration(I, rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), B, P)
        assert np.linalg.norm(fa) <= I * P.L * Bmag / P.m * (1 + 1e-12)
    # nondimensional rate: da_bar/dtau = (da/dt)/(a0 n0)
    x = [1.0, P.e0, P.i0, P.Omega0, P.omega0, P.nu0]
    rates = model.tether_rates(x, I, P, librations=False)
    da = model.gauss_rates(P.a0, P.e0, P.i0, P.Omega0, P.omega0, P.nu0, *f, P.mu)[0]
    assert rates[0] == pytest.approx(da / (P.a0 * P.n0), rel=1e-12)


def test_field_radius_initial_vs_orbit():
    x = [1.01, 0.05, P.i0, P.Omega0, P.omega0, 1.0]
    a = 1.01 * P.a0
    r = a * (1 - 0.05**2) / (1 + 0.05 * math.cos(1.0))
    orbit = model.tether_rates(x, 3.0, P, False, field_radius="orbit")
    init = model.tether_rates(x, 3.0, P, False, field_radius="initial-position")
    frozen_a0 = model.tether_rates(x, 3.0, P, False, field_radius="initial")
    np.testing.assert_allclose(np.array(orbit[:5]) * (r / P.a0)**3, frozen_a0[:5], rtol=1e-12)
    # the perturbation part scales like 1/R^3
    kep = math.sqrt(P.mu * a * (1 - 0.05**2)) / r**2 / P.n0
    np.testing.assert_allclose(np.array(orbit[:5]) * (r / P.r0)**3, init[:5], rtol=1e-12)
    assert (orbit[5] - kep) * (r / P.r0)**3 == pytest.approx(init[5] - kep, rel=1e-9)


# ----------------------------------------------------------------------------
# 6. validation
# ----------------------------------------------------------------------------
def test_bad_field_radius_raises():
    x = [1.0, P.e0, P.i0, P.Omega0, P.omega0, P.nu0]
    with pytest.raises(ValueError, match="field_radius") as err:
        model.tether_rates(x, 1.0, P, False, field_radius="current")
    assert "orbit" in str(err.value) and "initial" in str(err.value)


def test_bad_state_length_raises():
    with pytest.raises(ValueError, match="state"):
        model.tether_rates([1.0, 0.02, 0.5, 0.5, 0.5, 0.0], 1.0, P, True)


@pytest.mark.parametrize("field,value", [("m1", 0.0), ("m2", -1.0), ("mt", -5.0), ("L", 0.0),
                                         ("a0", -1.0), ("e0", 1.0), ("e0", -0.1)])
def test_parameter_validation(field, value):
    with pytest.raises(ValueError, match=field):
        TetherParameters(**{field: value})


# ----------------------------------------------------------------------------
# casadi symbolic evaluation
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("librations", [False, True])
@pytest.mark.parametrize("field_radius", ["orbit", "initial", "initial-position"])
def test_symbolic_matches_numeric(librations, field_radius):
    n = 10 if librations else 6
    x = ca.SX.sym("x", n)
    I = ca.SX.sym("I")
    rhs = model.tether_rates(x, I, P, librations, field_radius)
    assert all(isinstance(v, ca.SX) for v in rhs)
    f = ca.Function("f", [x, I], [ca.vertcat(*rhs)])
    xv = [1.02, 0.03, 0.6, 0.4, 0.9, 1.3] + ([0.2, -0.1, 0.05, 0.02] if librations else [])
    numeric = model.tether_rates(np.array(xv), 3.5, P, librations, field_radius)
    assert all(isinstance(v, float) for v in numeric)
    np.testing.assert_allclose(np.array(f(xv, 3.5)).ravel(), numeric, rtol=1e-13, atol=1e-18)
    # list-of-SX states work too
    xs = [x[k] for k in range(n)]
    g = ca.Function("g", [x, I], [ca.vertcat(*model.tether_rates(xs, I, P, librations,
                                                                  field_radius))])
    np.testing.assert_allclose(np.array(g(xv, 3.5)).ravel(), numeric, rtol=1e-13, atol=1e-18)


def test_individual_functions_symbolic():
    s = ca.SX.sym("s", 4)
    B = model.magnetic_field(s[0], s[1], s[2], 7e6, P.mu_m)
    f = model.perturbing_acceleration(s[3], s[1], s[2], B, P)
    Q = model.electrodynamic_torques(s[3], s[1], s[2], B, P)
    fun = ca.Function("fun", [s], [ca.vertcat(*B, *f, *Q)])
    v = [0.5, 0.3, -0.2, 2.0]
    Bn = model.magnetic_field(v[0], v[1], v[2], 7e6, P.mu_m)
    expected = (list(Bn) + list(model.perturbing_acceleration(v[3], v[1], v[2], Bn, P))
                + list(model.electrodynamic_torques(v[3], v[1], v[2], Bn, P)))
    got = np.array(fun(v)).ravel()
    np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-25)
