"""Transcription schemes: trapezoidal, Hermite–Simpson (compressed, separated)."""
from .base import Transcription
from .hermite_simpson import HermiteSimpson, HermiteSimpsonSeparated
from .pseudospectral import LG, LGL, LGR
from .trapezoidal import Trapezoidal

__all__ = ["Transcription", "Trapezoidal", "HermiteSimpson", "HermiteSimpsonSeparated", "LGR", "LGL", "LG"]
