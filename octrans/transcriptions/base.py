"""The transcription interface.

A transcription turns a canonical :class:`~octrans.problem.OCP` into an :class:`~octrans.nlp.NLP`
and maps a solver's result back to a :class:`~octrans.solution.Solution`.  It knows nothing
about solvers.

To implement a new scheme (cf. scipy.integrate's ``OdeSolver``):

1. Subclass :class:`Transcription` and set the class data ``name`` (the registry name),
   ``order`` (the state accuracy order on smooth problems; ``None`` for spectral) and
   ``mesh_arguments`` (the keywords of ``oc.solve`` it takes, e.g. ``("nodes",)``) and
   ``default_mesh`` (those keywords' values when ``oc.solve`` is given none).
2. Implement ``__init__`` taking those keywords, validated with clear errors.
3. Implement :meth:`transcribe` (OCP, optional warm-start Solution -> NLP). Build it vectorised:
   a per-node or per-interval CasADi function applied with ``Function.map``.
4. Implement :meth:`reconstruct` (OCP, NLP, NLPResult -> Solution), including costates from
   the multipliers and the Hamiltonian.
5. Implement the classmethod :meth:`dense_output` (the data saved in a Solution, times ->
   states and controls), consistent with the scheme.
6. Register it: an entry point in the group ``octrans.transcriptions``, and check it with
   ``octrans.testing.check_transcription(MyScheme)``.
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, ClassVar

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from ..nlp import NLP
    from ..problem import OCP
    from ..solution import Solution
    from ..solvers.base import NLPResult


def guess_at(ocp: OCP, guess, tau: np.ndarray):
    """States ``(nx, len(tau))``, controls, parameters, ``t0`` and ``tf`` of the initial guess at
    the normalised times ``tau``: a previous Solution (on any mesh) interpolated, or the problem's
    own guesses."""
    tau = np.asarray(tau, dtype=float)
    if guess is None:
        X, U = ocp.guess(tau)
        return X, U, ocp.p_guess, ocp.t0.guess, ocp.tf.guess
    t0g, tfg = float(guess.t0), float(guess.tf)
    vals = guess.interpolate(t0g + tau * (tfg - t0g))
    X = np.vstack([vals[n] for n in ocp.state_names])
    U = np.vstack([vals[n] for n in ocp.control_names]) if ocp.nu else np.zeros((0, tau.size))
    P = np.array([guess.parameters[n] for n in ocp.parameter_names], dtype=float)
    return X, U, P, t0g, tfg


def clipped_to_bounds(data: dict, U: np.ndarray) -> np.ndarray:
    """A dense control ``U`` (nu x points) clipped to the control bounds ``data`` carries
    (``u_lower``/``u_upper``, set by a scheme whose control interpolant can leave them between
    its points), else ``U``."""
    if "u_lower" not in data or not U.shape[0]:
        return U
    return np.clip(U, np.asarray(data["u_lower"])[:, None], np.asarray(data["u_upper"])[:, None])


class Transcription(ABC):
    """Base class of the transcription schemes."""

    name: ClassVar[str] = ""
    order: ClassVar[int | None] = None
    mesh_arguments: ClassVar[tuple[str, ...]] = ("nodes",)
    #: the mesh ``oc.solve`` uses when it is given no mesh argument
    default_mesh: ClassVar[dict] = {}
    description: ClassVar[str] = ""
    #: how ``oc.solve(..., tolerance=)`` refines this scheme's mesh: "h" (points added and
    #: removed, :mod:`octrans.refinement.local`), "h-graded" (the same, the whole mesh split
    #: when that stalls at a grading front), or "ph" (degrees raised, segments split and
    #: merged, :mod:`octrans.refinement.pseudospectral`); None: no refinement
    refinement: ClassVar[str | None] = None

    @abstractmethod
    def transcribe(self, ocp: OCP, guess: Solution | None = None) -> NLP:
        """The NLP of ``ocp`` on this scheme's mesh, with an initial guess."""

    @abstractmethod
    def reconstruct(self, ocp: OCP, nlp: NLP, result: NLPResult) -> Solution:
        """The Solution (user units, costates, Hamiltonian) of a solver's result."""

    @classmethod
    @abstractmethod
    def dense_output(cls, data: dict[str, np.ndarray], t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States ``(nx, len(t))`` and controls ``(nu, len(t))`` at any times in the horizon."""

    @classmethod
    def error_intervals(cls, data: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """The intervals the error is estimated on (boundary times, user units) and the degree of
        the scheme's state polynomial on each (:mod:`octrans.refinement.error`)."""
        raise NotImplementedError(f"transcription {cls.name!r} does not say where to estimate its error")

    def describe(self) -> str:
        return self.name
