"""symspiral: a symbolic-numeric toolkit for fair curves.

The log-spiral spline of Kuroda, Kuragano and Kubo (1998), derived in sympy, solved by sparse
Newton from generated kernels, and the curves around it.
"""

from .constraints import Curvature, Equation, Merge, Radius, Tangent
from .errors import ConvergenceError, InputError, SymspiralError
from .families import Family, get_family, register_family
from . import examples, geometry
from .geometry import Intersections, Line
from .interpolate import interpolate
from .batch import interpolate_many
from .numeric.cubic import cubic_interpolant
from .spline import Spline
from .symbolic import derive
from .verify import VerifyReport, verify

__version__ = "0.1.0"

__all__ = [
    "interpolate",
    "interpolate_many",
    "Spline",
    "derive",
    "cubic_interpolant",
    "Family",
    "get_family",
    "register_family",
    "Tangent",
    "Radius",
    "Curvature",
    "Merge",
    "Equation",
    "SymspiralError",
    "InputError",
    "ConvergenceError",
    "verify",
    "geometry",
    "examples",
    "Line",
    "Intersections",
]
