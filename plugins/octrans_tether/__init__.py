"""The electrodynamic-tether orbit transfer of the seed paper as an octrans problem plugin.

Registered as ``tether`` in the ``octrans.problems`` entry-point group::

    import octrans as oc
    p = oc.problem("tether", maneuver="boost", librations=True)

The model (Gauss equations, dipole field, Lorentz force and torques, libration dynamics) is in
:mod:`octrans_tether.model`; this module states the optimal control problem with octrans'
public API only.
"""
from __future__ import annotations

import dataclasses

import numpy as np

import octrans as oc

from .model import FIELD_RADIUS_OPTIONS, TetherParameters, tether_rates

#: The seed paper's reported semimajor-axis changes [km] and Hamiltonian variations.
PAPER = {
    ("boost", False): {"delta_a_km": 226.2, "hamiltonian_variation": 9.59e-4},
    ("boost", True): {"delta_a_km": 229.6, "hamiltonian_variation": 1.31e-3},
    ("deboost", False): {"delta_a_km": -226.1, "hamiltonian_variation": 1.26e-3},
    ("deboost", True): {"delta_a_km": -233.3, "hamiltonian_variation": 9.21e-4},
}

STATES = ("a", "e", "i", "Omega", "omega", "nu")
LIBRATION_STATES = ("theta", "phi", "theta_p", "phi_p")
MANEUVERS = ("boost", "deboost")
TORQUE_SIGNS = {"paper": 1.0, "virtual-work": -1.0}


def tether(
    maneuver: str = "boost",
    librations: bool = False,
    field_radius: str = "orbit",
    final_time: float = 100.0,
    current_max: float = 4.0,
    q_phi_sign: str = "paper",
    **constants: float,
) -> oc.Problem:
    """Optimal boost or deboost of an electrodynamic tether (the seed paper's problem).

    Parameters
    ----------
    maneuver : {"boost", "deboost"}
        Maximise (boost) or minimise (deboost) the final semimajor axis.
    librations : bool
        Include the in- and out-of-plane librations (Eqs. 7-8) or keep the tether vertical.
    field_radius : {"orbit", "initial"}
        The dipole field at the current orbit radius, or frozen at the initial radius.
    final_time : float
        Final nondimensional time ``tau_f = n0 t_f`` (the paper: 100 rad of mean anomaly).
    current_max : float
        Current bound ``|I| <= current_max`` [A] (the paper: 4 A).
    q_phi_sign : {"paper", "virtual-work"}
        Sign of the out-of-plane torque: Eq. 14 as printed, or the opposite sign that the
        principle of virtual work gives (see :mod:`octrans_tether.model`).
    **constants
        Any field of :class:`~octrans_tether.model.TetherParameters` (``mu``, ``mu_m``, ``m1``,
        ``m2``, ``mt``, ``L``, ``a0``, ``e0``, ``i0``, ``Omega0``, ``omega0``, ``nu0``; SI, radians).

    The states are ``a`` (in units of the initial semimajor axis ``a0``), ``e``, ``i``,
    ``Omega``, ``omega``, ``nu`` (radians) and, with librations, ``theta``, ``phi`` and their
    rates with respect to ``tau``; the control is the current ``I`` [A].
    """
    prm = _parameters(maneuver, field_radius, q_phi_sign, current_max, constants)
    name = f"tether-{maneuver}{'-librating' if librations else ''}"
    p = oc.Problem(name)
    p.description = (f"electrodynamic tether orbit {maneuver}, {'with' if librations else 'without'} librations, "
                     f"tau_f = {final_time:g}, |I| <= {current_max:g} A")
    tf = float(final_time)
    x = _states(p, prm, maneuver, librations, tf)
    current = p.control("I", bounds=(-current_max, current_max), guess=0.0, scale=current_max)
    p.final_time(tf)
    rates = tether_rates(x, current, prm, librations, field_radius, TORQUE_SIGNS[q_phi_sign])
    p.dynamics(dict(zip(x, rates)))
    if maneuver == "boost":
        p.maximize(p.final(x[0]))  # the semimajor axis a
    else:
        p.minimize(p.final(x[0]))
    p.tether_parameters = prm  # a0, n0 and the physical constants, for this plugin's figures
    # the current enters linearly and sits on its bounds with ~32 switches (bang-bang, many nearby
    # local optima): our SQP's interior start and face steps follow IPOPT's path to IPOPT's
    # optimum, where the plain SQP takes 173-400 iterations to worse ones (docs/solvers.md)
    p.solver_defaults["sqp"] = {"preset": "bang-bang"}
    p.add_report(lambda sol: tether_report(sol, prm))
    return p


def _parameters(maneuver, field_radius, q_phi_sign, current_max, constants) -> TetherParameters:
    """The tether's constants, with every argument of :func:`tether` checked."""
    if maneuver not in MANEUVERS:
        raise oc.DefinitionError(f"maneuver must be one of {', '.join(map(repr, MANEUVERS))}; got {maneuver!r}")
    if field_radius not in FIELD_RADIUS_OPTIONS:
        raise oc.DefinitionError(
            f"field_radius must be one of {', '.join(map(repr, FIELD_RADIUS_OPTIONS))}; got {field_radius!r}")
    if q_phi_sign not in TORQUE_SIGNS:
        raise oc.DefinitionError(f"q_phi_sign must be one of {', '.join(map(repr, TORQUE_SIGNS))}; got {q_phi_sign!r}")
    known = {f.name for f in dataclasses.fields(TetherParameters)} - {"current_max"}
    unknown = sorted(set(constants) - known)
    if unknown:
        raise oc.DefinitionError(f"tether has no constant {unknown[0]!r}; it takes: {', '.join(sorted(known))}")
    if not (isinstance(current_max, (int, float)) and current_max > 0 and np.isfinite(current_max)):
        raise oc.DefinitionError(f"current_max must be a positive number of amperes, got {current_max!r}")
    try:
        prm = TetherParameters(current_max=float(current_max), **constants)
    except ValueError as exc:
        raise oc.DefinitionError(str(exc)) from None
    return prm


def _states(p: oc.Problem, prm: TetherParameters, maneuver: str, librations: bool, tf: float) -> list:
    """Declare the orbital elements (and, with librations, the libration angles and rates) on
    ``p``, with their end conditions, bounds and guesses; the states in the model's order."""
    sign = 1.0 if maneuver == "boost" else -1.0
    da_guess = sign * 0.033 * tf / 100.0  # about the paper's 226 km over 100 rad
    a = p.state("a", initial=1.0, bounds=(0.5, 2.0), guess=(1.0, 1.0 + da_guess), scale=1.0)
    e = p.state("e", initial=prm.e0, final=prm.e0, bounds=(1e-6, 0.5))
    i = p.state("i", initial=prm.i0, final=prm.i0, bounds=(1e-3, np.pi - 1e-3))
    Om = p.state("Omega", initial=prm.Omega0, final=prm.Omega0)
    om = p.state("omega", initial=prm.omega0, final=prm.omega0)
    nu = p.state("nu", initial=prm.nu0, guess=(prm.nu0, prm.nu0 + tf), scale=max(tf, 1.0))
    x = [a, e, i, Om, om, nu]
    if librations:
        x += [p.state("theta", initial=0.0, bounds=(-np.pi / 2, np.pi / 2)),
              p.state("phi", initial=0.0, bounds=(-np.pi / 2 + 1e-2, np.pi / 2 - 1e-2)),
              p.state("theta_p", initial=0.0), p.state("phi_p", initial=0.0)]
    return x


#: a current counts as at its bound within this fraction of ``current_max`` (the table's "at bound")
AT_BOUND = 0.999


def tether_report(sol, prm: TetherParameters) -> dict[str, float]:
    """The paper's figures of a solution: the semimajor-axis change [km] and the current's use."""
    current = np.asarray(sol.controls["I"])
    return {
        "delta_a_km": float((sol.states["a"][-1] - 1.0) * prm.a0 / 1e3),
        "share_at_bound": float(np.mean(np.abs(current) >= AT_BOUND * prm.current_max)),
        "mean_current_A": float(np.mean(current)),
    }
