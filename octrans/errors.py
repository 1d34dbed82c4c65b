"""The exceptions octrans raises.

Every error derives from :class:`OctransError`.  Errors in a problem's definition
are also :class:`ValueError` or :class:`TypeError`, so code that catches the builtin
exceptions keeps working.
"""
from __future__ import annotations

from collections.abc import Iterable


class OctransError(Exception):
    """Base class of every octrans error."""


class DefinitionError(OctransError, ValueError):
    """A problem, transcription or solver was defined with an invalid value."""


class DefinitionTypeError(OctransError, TypeError):
    """A problem, transcription or solver was given an argument of the wrong type."""


class UnknownNameError(OctransError, ValueError):
    """A name (transcription, solver, problem, option) is not registered."""

    def __init__(self, kind: str, name: str, available: Iterable[str]):
        self.kind, self.name, self.available = kind, name, sorted(available)
        super().__init__(
            f"unknown {kind} {name!r}; available: {', '.join(self.available) or '(none)'}"
        )


class SolveError(OctransError, RuntimeError):
    """A solve failed and ``raise_on_failure=True`` was given."""

    def __init__(self, status: str, message: str):
        self.status = status
        super().__init__(f"{status}: {message}")


class SolutionFileError(OctransError, ValueError):
    """A file is not an octrans solution, or is of an unsupported schema."""
