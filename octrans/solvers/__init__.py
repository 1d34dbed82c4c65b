"""NLP solvers: IPOPT through CasADi, and octrans' own SQP with OSQP subproblems."""
from .base import NLPResult, NLPSolver

__all__ = ["NLPResult", "NLPSolver"]
