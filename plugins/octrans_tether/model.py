"""Physics model of an electrodynamic tether (EDT) for orbit transfer.

The equations follow the Engineering Note *Optimal Orbital Transfer with
Electrodynamic Tether* (Eqs. 1-17), which is treated as the specification:

* Eqs. 1-6   Gauss variational equations for the classical elements
  (see also Battin, *An Introduction to the Mathematics and Methods of
  Astrodynamics*, AIAA 1999, Ch. 10, and Vallado, *Fundamentals of
  Astrodynamics and Applications*, Ch. 9, Gauss form of the
  variation-of-parameters equations);
* Eqs. 7-8   in-plane (``theta``) and out-of-plane (``phi``) libration of a
  rigid tether relative to the Euler-Hill frame;
* Eq. 9      Lorentz force on a tether element, ``dF = I dl x B``;
* Eqs. 10-12 non-tilted dipole field in the Euler-Hill frame;
* Eqs. 13-14 generalised electrodynamic torques;
* Eqs. 15-17 perturbing acceleration of the system centre of mass.

Frames and conventions
----------------------
Euler-Hill frame: ``x`` radial (outwards), ``y`` along-track (transverse),
``z`` along the orbit normal.  The unit vector of the tether (the direction
in which the current ``I`` flows) is
``l = (cos phi cos theta, cos phi sin theta, sin phi)``; this is the
parametrisation for which Eqs. 7-8 follow from a Lagrangian and for which
Eqs. 15-17 equal ``I L (l x B) / m``.

.. note::
   Eq. 14 as printed has the opposite sign to what the principle of virtual
   work gives for the tether direction and mass layout that reproduce
   Eqs. 13 and 15-17: with ``m1`` at the end where the current enters the
   tether, virtual work gives Eq. 13 exactly and ``-Q_phi`` of Eq. 14.  No
   choice of which end carries ``m1`` reconciles both torques, since the
   ratio ``Q_phi / Q_theta`` does not depend on it.  This module implements
   Eq. 14 *as printed*; the test-suite documents the relationship.

Dual numeric / symbolic evaluation
----------------------------------
Every function is written once and works on

* python floats and numpy arrays (vectorised, broadcasting), returning
  floats / numpy arrays, and
* casadi ``SX`` / ``MX`` (or ``DM``) expressions, returning casadi
  expressions,

by dispatching the elementary functions (``sin``, ``cos``, ``tan``,
``sqrt``) to :mod:`casadi` when any argument is a casadi object and to
:mod:`numpy` otherwise.
"""

from __future__ import annotations

import math
import numbers
from collections import namedtuple
from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = [
    "FIELD_RADIUS_OPTIONS",
    "OrbitQuantities",
    "TetherParameters",
    "electrodynamic_torques",
    "gauss_rates",
    "libration_accelerations",
    "magnetic_field",
    "orbit_quantities",
    "perturbing_acceleration",
    "tether_direction",
    "tether_rates",
]

#: Accepted values of the ``field_radius`` argument of :func:`tether_rates`.
FIELD_RADIUS_OPTIONS = ("orbit", "initial", "initial-position")

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


# ----------------------------------------------------------------------------
# math shim
# ----------------------------------------------------------------------------
def _is_casadi(x) -> bool:
    if isinstance(x, _CASADI_TYPES):
        return True
    if isinstance(x, (list, tuple)):
        return any(_is_casadi(v) for v in x)
    return False


def _ops(*args):
    """Return the module providing ``sin``/``cos``/``tan``/``sqrt`` for *args*.

    :mod:`casadi` if any argument (or any item of a list/tuple argument) is a
    casadi ``SX``, ``MX`` or ``DM``; :mod:`numpy` otherwise.
    """
    return ca if any(_is_casadi(a) for a in args) else np


# ----------------------------------------------------------------------------
# parameters
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class TetherParameters:
    """Physical parameters of the tether system and its initial orbit.

    Defaults are the values of the paper's "Numerical Results" section
    (parameters taken from its Ref. 6).  Angles are stored in radians.

    Parameters
    ----------
    mu : float
        Earth gravitational parameter [m^3/s^2].
    mu_m : float
        Strength of the Earth's (non-tilted) magnetic dipole [Wb m]
        used in Eqs. 10-12.
    m1, m2 : float
        Masses of the two subsatellites [kg].  ``m1`` sits at the end of the
        tether where the current enters (``s = 0`` along ``l``).
    mt : float
        Tether mass [kg].
    L : float
        Tether length [m].
    a0 : float
        Initial semimajor axis [m]; also the length unit of ``a_bar``.
    e0 : float
        Initial eccentricity, ``0 <= e0 < 1``.
    i0, Omega0, omega0, nu0 : float
        Initial inclination, right ascension of the ascending node,
        argument of perigee and true anomaly [rad].
    current_max : float
        Bound on the tether current, ``|I| <= current_max`` [A].

    Raises
    ------
    ValueError
        If a mass, the length, ``a0``, ``mu``, ``mu_m`` or ``current_max``
        is not positive, or ``e0`` is outside ``[0, 1)``; the message names
        the offending field.
    """

    mu: float = 3.986004418e14
    mu_m: float = 8e15
    m1: float = 250.0
    m2: float = 150.0
    mt: float = 20.0
    L: float = 15e3
    a0: float = 6878e3
    e0: float = 0.02
    i0: float = math.radians(30.0)
    Omega0: float = math.radians(30.0)
    omega0: float = math.radians(50.0)
    nu0: float = 0.0
    current_max: float = 4.0

    def __post_init__(self):
        for name in ("mu", "mu_m", "m1", "m2", "mt", "L", "a0", "current_max"):
            value = getattr(self, name)
            if not (isinstance(value, numbers.Real) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
        if not (isinstance(self.e0, numbers.Real) and 0.0 <= self.e0 < 1.0):
            raise ValueError(f"e0 must satisfy 0 <= e0 < 1, got {self.e0!r}")
        for name in ("i0", "Omega0", "omega0", "nu0"):
            value = getattr(self, name)
            if not (isinstance(value, numbers.Real) and math.isfinite(value)):
                raise ValueError(f"{name} must be a finite number (radians), got {value!r}")

    @property
    def m(self) -> float:
        """Total system mass ``m = m1 + m2 + mt`` [kg]."""
        return self.m1 + self.m2 + self.mt

    @property
    def m_star(self) -> float:
        """Reduced mass ``m* = (m1 + mt/2)(m2 + mt/2)/m - mt/6`` [kg] (text after Eq. 8)."""
        return (self.m1 + self.mt / 2) * (self.m2 + self.mt / 2) / self.m - self.mt / 6

    @property
    def Theta(self) -> float:
        """Torque moment-arm parameter ``[m1^2 - m2^2 + mt (m1 - m2)] / m^2`` (after Eq. 14).

        Algebraically equal to ``(m1 - m2) / m``.
        """
        return (self.m1**2 - self.m2**2 + self.mt * (self.m1 - self.m2)) / self.m**2

    @property
    def n0(self) -> float:
        """Initial mean motion ``sqrt(mu / a0^3)`` [rad/s]; ``tau = n0 t``."""
        return math.sqrt(self.mu / self.a0**3)

    @property
    def r0(self) -> float:
        """Initial orbit radius ``a0 (1 - e0^2) / (1 + e0 cos nu0)`` [m]."""
        return self.a0 * (1 - self.e0**2) / (1 + self.e0 * math.cos(self.nu0))


# ----------------------------------------------------------------------------
# field, geometry, forces, torques
# ----------------------------------------------------------------------------
def magnetic_field(i, omega, nu, R, mu_m):
    """Non-tilted dipole magnetic field in the Euler-Hill frame, Eqs. 10-12.

    Parameters
    ----------
    i, omega, nu : float, array_like or casadi expression
        Inclination, argument of perigee and true anomaly [rad].
    R : float, array_like or casadi expression
        Radius at which the field is evaluated [m].
    mu_m : float
        Dipole strength [Wb m].

    Returns
    -------
    tuple
        ``(Bx, By, Bz)`` [T] with

        * ``Bx = -2 (mu_m/R^3) sin(omega + nu) sin i``   (Eq. 10, radial)
        * ``By =    (mu_m/R^3) cos(omega + nu) sin i``   (Eq. 11, along-track)
        * ``Bz =    (mu_m/R^3) cos i``                   (Eq. 12, orbit normal)
    """
    o = _ops(i, omega, nu, R, mu_m)
    u = omega + nu
    k = mu_m / R**3
    si = o.sin(i)
    Bx = -2 * k * o.sin(u) * si
    By = k * o.cos(u) * si
    Bz = k * o.cos(i)
    return Bx, By, Bz


def tether_direction(theta, phi):
    """Unit vector of the tether in the Euler-Hill frame.

    Parameters
    ----------
    theta, phi : float, array_like or casadi expression
        In-plane and out-of-plane libration angles [rad].

    Returns
    -------
    tuple
        ``(lx, ly, lz) = (cos phi cos theta, cos phi sin theta, sin phi)``.
    """
    o = _ops(theta, phi)
    cp = o.cos(phi)
    return cp * o.cos(theta), cp * o.sin(theta), o.sin(phi)


def perturbing_acceleration(I, theta, phi, B, params: TetherParameters):
    """Electrodynamic perturbing acceleration of the centre of mass, Eqs. 15-17.

    Equals ``I L (l x B) / m`` (Eq. 9 integrated over a straight tether with
    uniform current).

    Parameters
    ----------
    I : float, array_like or casadi expression
        Tether current [A] (flowing along ``l``).
    theta, phi : float, array_like or casadi expression
        Libration angles [rad].
    B : tuple
        ``(Bx, By, Bz)`` in the Euler-Hill frame [T], e.g. from
        :func:`magnetic_field`.
    params : TetherParameters

    Returns
    -------
    tuple
        ``(f_r, f_theta, f_h)`` [m/s^2]: radial, transverse and orbit-normal
        components

        * ``f_r     = (IL/m)(Bz sin theta cos phi - By sin phi)``           (Eq. 15)
        * ``f_theta = (IL/m)(Bx sin phi - Bz cos theta cos phi)``           (Eq. 16)
        * ``f_h     = (IL/m)(By cos theta cos phi - Bx sin theta cos phi)`` (Eq. 17)
    """
    Bx, By, Bz = B
    o = _ops(I, theta, phi, B)
    k = I * params.L / params.m
    st, ct = o.sin(theta), o.cos(theta)
    sp, cp = o.sin(phi), o.cos(phi)
    f_r = k * (Bz * st * cp - By * sp)
    f_theta = k * (Bx * sp - Bz * ct * cp)
    f_h = k * (By * ct * cp - Bx * st * cp)
    return f_r, f_theta, f_h


def electrodynamic_torques(I, theta, phi, B, params: TetherParameters, q_phi_sign: float = 1.0):
    """Generalised electrodynamic torques on the libration angles, Eqs. 13-14.

    Implemented exactly as printed in the paper:

    * Eq. 13: ``Q_theta = (I L^2/2) Theta cos phi
      [sin phi (Bx cos theta + By sin theta) - Bz cos phi]``
    * Eq. 14: ``Q_phi = -(I L^2/2) Theta [By cos theta - Bx sin theta]``

    with ``Theta = [m1^2 - m2^2 + mt (m1 - m2)] / m^2``.

    Parameters
    ----------
    I : float, array_like or casadi expression
        Tether current [A].
    theta, phi : float, array_like or casadi expression
        Libration angles [rad].
    B : tuple
        ``(Bx, By, Bz)`` [T].
    params : TetherParameters
    q_phi_sign : float
        ``+1`` (default) for Eq. 14 as printed, ``-1`` for the sign virtual work gives.

    Returns
    -------
    tuple
        ``(Q_theta, Q_phi)`` [N m].

    Notes
    -----
    Virtual work on ``r(s) = (s - s_cm) l`` with ``m1`` at ``s = 0`` (the
    current flows from ``m1`` towards ``m2``) reproduces Eq. 13 but gives the
    opposite sign of Eq. 14; see the module docstring.
    """
    Bx, By, Bz = B
    o = _ops(I, theta, phi, B)
    k = I * params.L**2 / 2 * params.Theta
    st, ct = o.sin(theta), o.cos(theta)
    sp, cp = o.sin(phi), o.cos(phi)
    Q_theta = k * cp * (sp * (Bx * ct + By * st) - Bz * cp)
    Q_phi = -q_phi_sign * k * (By * ct - Bx * st)
    return Q_theta, Q_phi


# ----------------------------------------------------------------------------
# orbit
# ----------------------------------------------------------------------------
OrbitQuantities = namedtuple("OrbitQuantities", ["p", "h", "r"])
OrbitQuantities.__doc__ = (
    "Semi-latus rectum ``p`` [m], angular momentum ``h`` [m^2/s], radius ``r`` [m].")


def orbit_quantities(a, e, nu, mu):
    """Semi-latus rectum, specific angular momentum and radius (text after Eq. 6).

    Parameters
    ----------
    a : float, array_like or casadi expression
        Semimajor axis [m].
    e : float, array_like or casadi expression
        Eccentricity.
    nu : float, array_like or casadi expression
        True anomaly [rad].
    mu : float
        Gravitational parameter [m^3/s^2].

    Returns
    -------
    OrbitQuantities
        Named tuple ``(p, h, r)`` with ``p = a (1 - e^2)``,
        ``h = sqrt(mu p)`` and ``r = p / (1 + e cos nu)``.
    """
    o = _ops(a, e, nu, mu)
    p = a * (1 - e**2)
    h = o.sqrt(mu * p)
    r = p / (1 + e * o.cos(nu))
    return OrbitQuantities(p, h, r)


def gauss_rates(a, e, i, Omega, omega, nu, f_r, f_theta, f_h, mu):
    """Gauss variational equations for the classical elements, Eqs. 1-6.

    Rates are per unit (SI) time.  See also Battin (1999), Ch. 10, and
    Vallado, Ch. 9.  Singular for ``e = 0`` and ``sin i = 0``.

    Parameters
    ----------
    a, e, i, Omega, omega, nu : float, array_like or casadi expression
        Classical orbital elements [m, -, rad, rad, rad, rad].
    f_r, f_theta, f_h : float, array_like or casadi expression
        Perturbing acceleration in the radial, transverse and orbit-normal
        directions [m/s^2].
    mu : float
        Gravitational parameter [m^3/s^2].

    Returns
    -------
    tuple
        ``(da, de, di, dOmega, domega, dnu)`` per second:

        * ``da     = (2 a^2/h)[e sin nu f_r + (p/r) f_theta]``                      (Eq. 1)
        * ``de     = (1/h){p sin nu f_r + [(p + r) cos nu + r e] f_theta}``         (Eq. 2)
        * ``di     = r cos(omega + nu) f_h / h``                                    (Eq. 3)
        * ``dOmega = r sin(omega + nu) f_h / (h sin i)``                            (Eq. 4)
        * ``domega = [-p cos nu f_r + (p + r) sin nu f_theta]/(h e)
          - r sin(omega + nu) cos i f_h / (h sin i)``                               (Eq. 5)
        * ``dnu    = h/r^2 + [p cos nu f_r - (p + r) sin nu f_theta]/(e h)``        (Eq. 6)
    """
    o = _ops(a, e, i, Omega, omega, nu, f_r, f_theta, f_h, mu)
    p, h, r = orbit_quantities(a, e, nu, mu)
    snu, cnu = o.sin(nu), o.cos(nu)
    u = omega + nu
    su, cu = o.sin(u), o.cos(u)
    si, ci = o.sin(i), o.cos(i)
    da = 2 * a**2 / h * (e * snu * f_r + p / r * f_theta)
    de = (p * snu * f_r + ((p + r) * cnu + r * e) * f_theta) / h
    di = r * cu * f_h / h
    dOmega = r * su * f_h / (h * si)
    domega = (-p * cnu * f_r + (p + r) * snu * f_theta) / (h * e) - r * su * ci * f_h / (h * si)
    dnu = h / r**2 + (p * cnu * f_r - (p + r) * snu * f_theta) / (e * h)
    return da, de, di, dOmega, domega, dnu


# ----------------------------------------------------------------------------
# librations
# ----------------------------------------------------------------------------
def libration_accelerations(theta, phi, dtheta, dphi, e, nu, dnu, Q_theta, Q_phi,
                            params: TetherParameters):
    """In-plane and out-of-plane libration accelerations, Eqs. 7-8 (SI time).

    ``nu''`` is taken from Keplerian motion,
    ``ddnu = -2 e sin(nu) dnu^2 / (1 + e cos nu)`` (exact for ``dnu = h/r^2``).

    Parameters
    ----------
    theta, phi : float, array_like or casadi expression
        Libration angles [rad].
    dtheta, dphi : float, array_like or casadi expression
        Their time derivatives [rad/s].
    e, nu : float, array_like or casadi expression
        Eccentricity and true anomaly [rad].
    dnu : float, array_like or casadi expression
        True-anomaly rate [rad/s]; :func:`tether_rates` passes the Keplerian
        ``h / r^2``.
    Q_theta, Q_phi : float, array_like or casadi expression
        Generalised torques [N m], e.g. from :func:`electrodynamic_torques`.
    params : TetherParameters

    Returns
    -------
    tuple
        ``(ddtheta, ddphi)`` [rad/s^2]:

        * ``ddtheta = -ddnu + 2 (dtheta + dnu) dphi tan phi
          - 3 [dnu^2/(1 + e cos nu)] sin theta cos theta + Q_theta/(m* L^2 cos^2 phi)`` (Eq. 7)
        * ``ddphi = -{(dtheta + dnu)^2 + 3 [dnu^2/(1 + e cos nu)] cos^2 theta} sin phi cos phi
          + Q_phi/(m* L^2)``                                                           (Eq. 8)
    """
    o = _ops(theta, phi, dtheta, dphi, e, nu, dnu, Q_theta, Q_phi)
    st, ct = o.sin(theta), o.cos(theta)
    sp, cp = o.sin(phi), o.cos(phi)
    one_ecn = 1 + e * o.cos(nu)
    ddnu = -2 * e * o.sin(nu) * dnu**2 / one_ecn
    gg = 3 * dnu**2 / one_ecn  # = 3 mu / r^3 on a Keplerian orbit
    inertia = params.m_star * params.L**2
    w = dtheta + dnu
    ddtheta = (-ddnu + 2 * w * dphi * o.tan(phi) - gg * st * ct
               + Q_theta / (inertia * cp**2))
    ddphi = -(w**2 + gg * ct**2) * sp * cp + Q_phi / inertia
    return ddtheta, ddphi


# ----------------------------------------------------------------------------
# full right-hand side in nondimensional time
# ----------------------------------------------------------------------------
def _state_length(state):
    if isinstance(state, _CASADI_TYPES):
        return state.numel()
    return len(state)


def tether_rates(state, I, params: TetherParameters, librations: bool,
                 field_radius: str = "orbit", q_phi_sign: float = 1.0):
    """Right-hand side of the EDT orbit-transfer dynamics in nondimensional time.

    The independent variable is ``tau = n0 t`` with ``n0 = sqrt(mu/a0^3)``
    (the paper's "time nondimensionalised with respect to the mean anomaly").

    Parameters
    ----------
    state : sequence, numpy array or casadi column vector
        ``[a_bar, e, i, Omega, omega, nu]`` with ``a_bar = a / a0``, plus
        ``[theta, phi, theta_p, phi_p]`` when ``librations`` is true, where
        ``theta_p = d theta / d tau`` and ``phi_p = d phi / d tau``.
    I : float or casadi expression
        Tether current [A].
    params : TetherParameters
    librations : bool
        If false the tether stays along the local vertical
        (``theta = phi = 0`` in Eqs. 15-17) and the state has 6 entries; if
        true Eqs. 7-8 (with Eqs. 13-14) are appended and the state has 10.
    field_radius : {"orbit", "initial", "initial-position"}
        Radius ``R`` in Eqs. 10-12: the current orbit radius ``r``
        (``"orbit"``), frozen at the initial orbit's radius taken as its
        semimajor axis ``params.a0`` (``"initial"``), or frozen at the initial
        position's radius ``params.r0`` (``"initial-position"``).

    Returns
    -------
    list
        ``d state / d tau``: the SI rates of Eqs. 1-6 divided by ``n0``
        (``da_bar/dtau = (da/dt)/(a0 n0)``), then ``theta_p``, ``phi_p`` and
        the Eq. 7-8 accelerations divided by ``n0^2``.  In Eqs. 7-8 the
        Keplerian ``dnu/dt = h/r^2`` is used.

    Raises
    ------
    ValueError
        If ``field_radius`` is not one of ``"orbit"``, ``"initial"``, or the
        state has the wrong length.
    """
    if field_radius not in FIELD_RADIUS_OPTIONS:
        raise ValueError(
            f"field_radius must be one of {', '.join(repr(v) for v in FIELD_RADIUS_OPTIONS)}; "
            f"got {field_radius!r}")
    n_expected = 10 if librations else 6
    n_state = _state_length(state)
    if n_state != n_expected:
        raise ValueError(
            f"state must have {n_expected} entries when librations={bool(librations)}, "
            f"got {n_state}")

    n0 = params.n0
    a_bar, e, i, Omega, omega, nu = (state[k] for k in range(6))
    a = a_bar * params.a0
    _, h, r = orbit_quantities(a, e, nu, params.mu)
    R = {"orbit": r, "initial": params.a0, "initial-position": params.r0}[field_radius]
    B = magnetic_field(i, omega, nu, R, params.mu_m)

    if librations:
        theta, phi, theta_p, phi_p = (state[k] for k in range(6, 10))
    else:
        theta = phi = 0.0
    f_r, f_theta, f_h = perturbing_acceleration(I, theta, phi, B, params)
    da, de, di, dOmega, domega, dnu = gauss_rates(
        a, e, i, Omega, omega, nu, f_r, f_theta, f_h, params.mu)
    rates = [da / (params.a0 * n0), de / n0, di / n0, dOmega / n0, domega / n0, dnu / n0]
    if not librations:
        return rates

    Q_theta, Q_phi = electrodynamic_torques(I, theta, phi, B, params, q_phi_sign)
    dnu_kepler = h / r**2
    ddtheta, ddphi = libration_accelerations(
        theta, phi, theta_p * n0, phi_p * n0, e, nu, dnu_kepler, Q_theta, Q_phi, params)
    return rates + [theta_p, phi_p, ddtheta / n0**2, ddphi / n0**2]
