"""The solver core: layout of unknowns and constraint rows -> problem -> system -> one Newton -> spline.

``build_problem(points, **options) -> Problem`` → ``solve(problem) -> Solution`` →
``spline_from_solution(solution) -> Spline``; :func:`interpolate` composes the three and
:func:`solve_many` solves independent problems as one stacked system.
"""

from .problem import Frame, Problem, build_problem, check_points, span_families, span_turning, turning_direction
from .solver import Solution, interpolate, resolve_backend, solve, solve_many, spline_from_solution
from .system import Block, System

# What every solve uses is loaded with ``interpolate`` rather than inside the first solve (its Spline,
# the compiled-solve driver and the kernel store: about 3 ms, none of them imports sympy or scipy).
from . import spline as _spline  # noqa: E402,F401
from ..codegen import whole_solve as _whole_solve  # noqa: E402,F401
from .. import diagnostics as _diagnostics  # noqa: E402,F401

__all__ = ["Block", "Frame", "Problem", "Solution", "System", "build_problem", "check_points", "interpolate",
           "resolve_backend", "solve", "solve_many", "span_families", "span_turning", "spline_from_solution",
           "turning_direction"]
