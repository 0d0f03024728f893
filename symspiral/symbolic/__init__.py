"""Symbolic layer (sympy only): derive headings, chords, residuals and Jacobians of families, and the
built-in constraint kinds' equations (:mod:`.constraint_kinds`, which loads no sympy until asked).

The names below are loaded on first use (PEP 562), so importing a sympy-free submodule of this
package (the constraint kinds' declarations) does not import sympy."""

from ..lazy import lazy_exports

_EXPORTS = {
    "derive": "derive", "SegmentDerivation": "derive", "SYMBOLS": "derive",
    "SPECIAL_FUNCTIONS": "functions", "dexpm1_x": "functions", "dlog1p_x": "functions", "dpowm1_x": "functions",
    "expm1_x": "functions", "log1p_x": "functions", "plain": "functions", "powm1_x": "functions",
}

__all__ = ["derive", "SegmentDerivation", "SYMBOLS", "log1p_x", "dlog1p_x", "powm1_x", "dpowm1_x",
           "expm1_x", "dexpm1_x", "SPECIAL_FUNCTIONS", "plain"]
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS, globals())
