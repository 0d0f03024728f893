"""symspiral: a symbolic-numeric toolkit for fair curves.

The log-spiral spline of Kuroda, Kuragano and Kubo (1998), derived in sympy, solved by sparse
Newton from generated kernels, and the curves around it.

The public names are loaded on first use, so ``import symspiral`` costs little and a solve from a
warm kernel cache never imports sympy (it is imported when a derivation is asked for).
"""

from __future__ import annotations

import importlib

from .verify import VerifyReport, verify  # a function named like its module: bound here, not lazily
from . import plot as _plot  # noqa: F401  (these three register what the lower layers call: symspiral.hooks)
from .curves import provided as _provided  # noqa: F401

__version__ = "0.1.0"

_EXPORTS = {
    "interpolate": "symspiral.core.solver",
    "polish": "symspiral.verify.polish",
    "from_spiro": "symspiral.spiro",
    "spiro_arguments": "symspiral.spiro",
    "fit": "symspiral.core.fit",
    "FitResult": "symspiral.core.fit",
    "build_problem": "symspiral.core.problem",
    "solve": "symspiral.core.solver",
    "solve_many": "symspiral.core.solver",
    "spline_from_solution": "symspiral.core.solver",
    "Problem": "symspiral.core.problem",
    "Solution": "symspiral.core.solver",
    "interpolate_many": "symspiral.core.batch",
    "Spline": "symspiral.core.spline",
    "derive": "symspiral.symbolic",
    "cubic_interpolant": "symspiral.numeric.cubic",
    "Family": "symspiral.families",
    "get_family": "symspiral.families",
    "register_family": "symspiral.families",
    "declare_family": "symspiral.families",
    "Tangent": "symspiral.core.constraints",
    "Radius": "symspiral.core.constraints",
    "Curvature": "symspiral.core.constraints",
    "Merge": "symspiral.core.constraints",
    "Equation": "symspiral.core.constraints",
    "SymspiralError": "symspiral.errors",
    "InputError": "symspiral.errors",
    "ConvergenceError": "symspiral.errors",
    "read_opendrive": "symspiral.export.opendrive",
    "from_glyph": "symspiral.export.glyphs",
    "Line": "symspiral.curves.geometry",
    "RadiusGraph": "symspiral.curves.design",
    "from_radius_graph": "symspiral.curves.design",
    "from_evolute": "symspiral.curves.design",
    "Intersections": "symspiral.curves.geometry",
}
#: submodules reachable as attributes (``ss.examples.points("spiral")``), imported on first use
_SUBMODULES = {name: f"symspiral.{name}" for name in ("examples", "io", "core", "curves", "families", "symbolic",
                                                     "codegen", "numeric", "export", "editors", "plot")}
_SUBMODULES.update({"geometry": "symspiral.curves.geometry", "ph": "symspiral.curves.ph", "lcg": "symspiral.curves.lcg",
                    "associated": "symspiral.curves.associated", "rational": "symspiral.export.rational"})

__all__ = sorted(_EXPORTS) + ["verify", "VerifyReport", "examples", "geometry"]


def __getattr__(name: str):
    if name in _SUBMODULES:
        return importlib.import_module(_SUBMODULES[name])
    mod = _EXPORTS.get(name)
    if mod is None:
        raise AttributeError(f"module 'symspiral' has no attribute {name!r}")
    value = getattr(importlib.import_module(mod), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS) | set(_SUBMODULES))
