"""Mesh refinement to a stated accuracy: error estimates, h and ph refinement, switch detection.

``oc.solve(problem, scheme, tolerance=...)`` runs :func:`.loop.refine`; the pieces are
:mod:`.error` (the error estimate of every scheme), :mod:`.local` (h refinement of the
local schemes), :mod:`.pseudospectral` (ph refinement of the Legendre schemes) and
:mod:`.switches` (bang-bang switches located from the switching function or the control).
"""
from .error import ErrorEstimate, estimate_error
from .loop import MeshRecord, refine

__all__ = ["ErrorEstimate", "MeshRecord", "estimate_error", "refine"]
