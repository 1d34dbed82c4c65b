"""An example third-party octrans plugin: one problem and one transcription.

It reaches octrans only through the public API and the entry points declared in
``pyproject.toml``, exactly as a separately installed package would::

    [project.entry-points."octrans.problems"]
    zermelo = "octrans_example:zermelo"

    [project.entry-points."octrans.transcriptions"]
    backward-euler = "octrans_example:BackwardEuler"

after which ``oc.problem("zermelo")`` and ``oc.solve(p, "backward-euler", nodes=...)`` work and
``octrans list`` shows both.  ``docs/plugins.md`` walks through it.
"""
from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np

import octrans as oc
from octrans.transcriptions.local import LocalCollocation, linear

__all__ = ["KNOWN_OPTIMA", "BackwardEuler", "zermelo", "zermelo_solution"]


# ----------------------------------------------------------------------------- the problem
def zermelo_solution(speed: float = 1.0, current: float = 0.5, x_final: float = 1.0,
                     y_final: float = 1.0) -> dict[str, float]:
    """The closed-form optimum of :func:`zermelo`: final time, heading and costates.

    With a constant current the costates are constant (``f`` does not depend on ``x, y``), so
    the heading that maximises ``-H`` is constant and the optimal path is a straight line
    in the ground frame.  Reaching ``(x_f, y_f)`` at ``T`` needs
    ``(V cos(theta) + w) T = x_f`` and ``V sin(theta) T = y_f``; eliminating ``theta``,
    ``(x_f - w T)^2 + y_f^2 = V^2 T^2``, whose positive root (for ``w < V``) is

        ``T = (-w x_f + sqrt(V^2 (x_f^2 + y_f^2) - w^2 y_f^2)) / (V^2 - w^2)``,

    with ``theta = atan2(y_f, x_f - w T)`` and costates
    ``lambda = -(cos(theta), sin(theta)) / (V + w cos(theta))`` (from ``dH/dtheta = 0`` and
    ``H = -1``).  Zermelo (1931); Bryson & Ho, *Applied Optimal Control*, 1975, Sec. 2.7.
    """
    V, w = speed, current
    T = (-w * x_final + math.sqrt(V**2 * (x_final**2 + y_final**2) - w**2 * y_final**2)) / (V**2 - w**2)
    theta = math.atan2(y_final, x_final - w * T)
    k = 1.0 / (V + w * math.cos(theta))
    return {"tf": T, "theta": theta, "lambda_x": -k * math.cos(theta), "lambda_y": -k * math.sin(theta)}


def zermelo(speed: float = 1.0, current: float = 0.5, x_final: float = 1.0, y_final: float = 1.0) -> oc.Problem:
    """Zermelo's navigation problem with a constant current: minimum-time crossing.

    A boat with speed ``V`` relative to the water, heading ``theta``, crosses a river whose
    current ``w`` flows along ``x``, from ``(0, 0)`` to ``(x_f, y_f)`` as fast as possible::

        x' = V cos(theta) + w,   y' = V sin(theta),   min t_f.

    The optimum (see :func:`zermelo_solution`) is a constant heading and

        ``t_f = (-w x_f + sqrt(V^2 (x_f^2 + y_f^2) - w^2 y_f^2)) / (V^2 - w^2)``,

    ``1.0971675407097272`` for the defaults ``V = 1``, ``w = 0.5``, ``(x_f, y_f) = (1, 1)``.
    """
    if not speed > 0:
        raise oc.DefinitionError(f"zermelo: speed must be positive, got {speed!r}")
    if not 0 <= current < speed:
        raise oc.DefinitionError(f"zermelo: current must satisfy 0 <= current < speed, got {current!r}")
    p = oc.Problem("zermelo")
    p.description = "Zermelo's navigation problem, constant current (minimum time)"
    x = p.state("x", initial=0.0, final=x_final)
    y = p.state("y", initial=0.0, final=y_final)
    heading = math.atan2(y_final, x_final)  # a naive guess: point at the target
    theta = p.control("theta", bounds=(-math.pi, math.pi), guess=heading)
    distance = math.hypot(x_final, y_final)
    p.final_time(guess=distance / speed, bounds=(0.01 * distance / speed, 100.0 * distance / speed))
    p.dynamics({x: speed * np.cos(theta) + current, y: speed * np.sin(theta)})
    p.minimize(p.tf)
    p.known_optimum = zermelo_solution(speed, current, x_final, y_final)["tf"]
    p.known_optimum_source = "constant heading, closed form (zermelo_solution)"
    return p


#: Independently known optimal objectives (the closed form above at the default parameters).
KNOWN_OPTIMA = {"zermelo": zermelo_solution()["tf"]}


# ----------------------------------------------------------------------------- the scheme
class BackwardEuler(LocalCollocation):
    """Backward (implicit) Euler collocation, first order: an example of a plugin scheme.

    Defect ``x_{k+1} - x_k - h f(x_{k+1}, u_{k+1}, p, t_{k+1})`` and quadrature
    ``h L(x_{k+1}, u_{k+1}, p, t_{k+1})`` per interval; states and costates O(h).  Dense
    output: states and controls linear between the nodes.  The first control ``u_0`` enters
    neither a defect nor the quadrature, so the NLP leaves it at its guess; unless path
    constraints (evaluated at every node) involve it, the solution reports ``u_0 = u_1``, the
    control of the first interval.  Costates and the Hamiltonian come from
    :class:`~octrans.transcriptions.local.LocalCollocation` unchanged.
    """

    name = "backward-euler"
    order = 1
    description = "backward Euler collocation (example plugin, first order)"

    def interval_function(self, ocp) -> ca.Function:
        xl, ul, xr, ur, _, p, tl, h = self._symbols(ocp, False)
        G = xr - xl - h * ocp.f(xr, ur, p, tl + h)
        Q = h * ocp.L(xr, ur, p, tl + h)
        return ca.Function("backward_euler_interval", [xl, ul, xr, ur, p, tl, h], [G, Q],
                           ["xl", "ul", "xr", "ur", "p", "tl", "h"], ["G", "Q"])

    @classmethod
    def dense_output(cls, data, t):
        t = np.asarray(t, dtype=float)
        return linear(data["t"], data["x"], t), linear(data["t"], data["u"], t)

    def reconstruct(self, ocp, nlp, result):
        if ocp.nu and not ocp.c.size1_out(0):  # report u_0 = u_1 (u_0 is in no defect)
            z = np.array(result.z, dtype=float)
            block = nlp.variables["nodes"]
            W = z[block.slice].reshape(block.shape, order="F").copy()
            W[ocp.nx:, 0] = W[ocp.nx:, 1]  # same row scale, so scaled values copy as they are
            z[block.slice] = W.ravel(order="F")
            result = dataclasses.replace(result, z=z)
        return super().reconstruct(ocp, nlp, result)
