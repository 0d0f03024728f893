"""Symbolic layer (sympy only): derive headings, chords, residuals and Jacobians of families."""

from .derive import SYMBOLS, SegmentDerivation, derive
from .functions import SPECIAL_FUNCTIONS, dexpm1_x, dlog1p_x, dpowm1_x, expm1_x, log1p_x, plain, powm1_x

__all__ = ["derive", "SegmentDerivation", "SYMBOLS", "log1p_x", "dlog1p_x", "powm1_x", "dpowm1_x",
           "expm1_x", "dexpm1_x", "SPECIAL_FUNCTIONS", "plain"]
