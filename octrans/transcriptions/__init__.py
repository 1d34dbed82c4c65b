"""Transcription schemes: trapezoidal, Hermite–Simpson (compressed, separated)."""
from .base import Transcription
from .hermite_simpson import HermiteSimpson, HermiteSimpsonSeparated
from .pseudospectral import LG, LGL, LGR
from .trapezoidal import Trapezoidal

__all__ = ["LG", "LGL", "LGR", "HermiteSimpson", "HermiteSimpsonSeparated", "Transcription", "Trapezoidal"]
