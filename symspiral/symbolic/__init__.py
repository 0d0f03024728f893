"""Symbolic layer (sympy only): derive headings, chords, residuals and Jacobians of families."""

from .derive import SYMBOLS, SegmentDerivation, derive
from .functions import dlog1p_x, log1p_x

__all__ = ["derive", "SegmentDerivation", "SYMBOLS", "log1p_x", "dlog1p_x"]
