"""The exceptions octrans raises.

Every error derives from :class:`OctransError`.  Errors in a problem's definition
are also :class:`ValueError` or :class:`TypeError`, so code that catches the builtin
exceptions keeps working.
"""
from __future__ import annotations

import difflib
from collections.abc import Iterable


class OctransError(Exception):
    """Base class of every octrans error."""


class DefinitionError(OctransError, ValueError):
    """A problem, transcription or solver was defined with an invalid value."""


class DefinitionTypeError(OctransError, TypeError):
    """A problem, transcription or solver was given an argument of the wrong type."""


#: how alike (difflib's ratio) a name must be to be suggested for an unknown one: "snopt" is not
#: a misspelt "ipopt" (0.6), "brachistochrne" is one of "brachistochrone" (0.96)
SUGGESTION_CUTOFF = 0.8


class UnknownNameError(OctransError, ValueError):
    """A name (transcription, solver, problem, option) is not registered."""

    def __init__(self, kind: str, name: str, available: Iterable[str], known: Iterable[str] = ()):
        """``known``: further names to suggest from (beyond ``available``) when ``name`` is close
        to one of them, such as the common IPOPT options behind ``<any IPOPT option>``."""
        self.kind, self.name, self.available = kind, name, sorted(available)
        close = difflib.get_close_matches(str(name), [*self.available, *known], n=1, cutoff=SUGGESTION_CUTOFF)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        super().__init__(
            f"unknown {kind} {name!r}{hint}; available: {', '.join(self.available) or '(none)'}"
        )


class SolveError(OctransError, RuntimeError):
    """A solve failed and ``raise_on_failure=True`` was given."""

    def __init__(self, status: str, message: str):
        self.status = status
        super().__init__(f"{status}: {message}")


class SolutionFileError(OctransError, ValueError):
    """A file is not an octrans solution, or is of an unsupported schema."""
