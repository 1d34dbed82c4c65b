"""octrans — optimal control by direct transcription.

State a continuous problem once with :class:`Problem`, solve it with :func:`solve` on a
chosen transcription and NLP solver, and check the :class:`Solution` it returns.
"""
__version__ = "0.1.0"

from .api import problem, problems, solve, solvers, transcriptions
from .errors import (
                     DefinitionError,
                     DefinitionTypeError,
                     OctransError,
                     SolutionFileError,
                     SolveError,
                     UnknownNameError,
)
from .io import load
from .problem import Problem
from .solution import Solution
from .status import Status
from .sweeps import SweepError, SweepResult, sweep
from .verify import PropagationCheck

__all__ = [
                     "DefinitionError",
                     "DefinitionTypeError",
                     "OctransError",
                     "Problem",
                     "PropagationCheck",
                     "Solution",
                     "SolutionFileError",
                     "SolveError",
                     "Status",
                     "SweepError",
                     "SweepResult",
                     "UnknownNameError",
                     "__version__",
                     "load",
                     "problem",
                     "problems",
                     "solve",
                     "solvers",
                     "sweep",
                     "transcriptions",
]
