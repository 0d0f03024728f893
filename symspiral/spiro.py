"""Spiro's point lists (libspiro, FontForge, Inkscape) as symspiral splines.

A Spiro control point is ``(x, y, type)``:

=======  ====================================================================================
``v``    corner: the tangent may jump
``c``    G2 point: tangent and curvature continuous
``o``    G4 point: tangent, curvature and its first two derivatives continuous
``[``    the curve arrives and a straight segment leaves (its ``]`` is the next point)
``]``    a straight segment (from the ``[`` before) arrives and the curve leaves
``{``    open start (first point only)
``}``    open end (last point only)
``z``    end of the list (an optional last entry, its coordinates ignored)
=======  ====================================================================================

As in libspiro, the contour is open when the list starts with ``{`` and ends with ``}``, and closed
otherwise.  Nothing in a list is evaluated: type letters are compared with the table above.

:func:`from_spiro` without a ``kind`` gives libspiro's curve (its ``run_spiro``).  A span has 0 to 4
curvature coefficients by its end points' types: curvature cubic in arclength when an end is ``o``, or
the span starts at ``]`` or ends at ``[``; a clothoid between two ``c``; constant curvature from ``{``/``v``
to ``c`` and from ``c`` to ``v``/``}``; straight otherwise.  Beside the continuity at each point, a cubic span
has κ = 0 where it meets a straight segment (``[``, ``]``), κ'' = 0 at a ``c`` end and κ' = κ'' = 0 at a
``{``, ``}`` or ``v`` end (the equations: :mod:`symspiral.core.spiro_solve`).  Lists of ``c``, ``v``, ``{``
and ``}`` only are solved by :func:`symspiral.interpolate` with clothoid spans and those conditions as
constraints; lists with ``o``, ``[`` or ``]`` by libspiro's own iteration, their cubic spans members of the
family ``spiro`` (:mod:`symspiral.families.spiro`).  With an explicit ``kind`` (``"auto"``,
``"clothoid"``, …) the list's point types alone are used, with :func:`symspiral.interpolate`'s own
defaults: ``o`` is then a G2 point like ``c``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .core.constraints import Equation
from .errors import InputError

__all__ = ["SPIRO_TYPES", "from_spiro", "spiro_arguments"]

SPIRO_TYPES = {"v": "corner", "c": "g2", "o": "g2", "[": "g2", "]": "g2", "{": "open", "}": "open", "z": "end"}


def _read_one_by_one(cps) -> tuple:
    """Coordinates and type letters of a Spiro list, each entry checked; the first bad one named."""
    from .validate import real

    xy, ty = [], []
    for i, cp in enumerate(cps):
        if isinstance(cp, (str, bytes)) or not hasattr(cp, "__len__") or len(cp) != 3:
            raise InputError(f"control point {i}: expected (x, y, type), got {str(cp)[:60]!r}")
        t = cp[2]
        if not isinstance(t, str) or t not in SPIRO_TYPES:
            raise InputError(f"control point {i}: unknown Spiro type {str(t)[:20]!r} (known: "
                             f"{' '.join(SPIRO_TYPES)})")
        if t == "z":
            if i != len(cps) - 1:
                raise InputError(f"control point {i}: 'z' ends the list; {len(cps) - 1 - i} entries follow it")
            break
        x, y = real(cp[0], f"control point {i}: x"), real(cp[1], f"control point {i}: y")
        if not (np.isfinite(x) and np.isfinite(y)):
            raise InputError(f"control point {i}: its coordinates must be finite, not ({x}, {y})")
        xy.append((x, y))
        ty.append(t)
    return np.asarray(xy, float).reshape(-1, 2), ty


def spiro_arguments(control_points: Sequence) -> tuple:
    """``(points, options)`` for :func:`symspiral.interpolate` from a Spiro point list.

    ``options`` holds ``closed``, ``point_types`` and ``lines``.  Raises
    :class:`~symspiral.errors.InputError` naming the point for an unknown type letter, a ``[``
    without its ``]`` (or the reverse), ``{`` or ``}`` anywhere but the ends, or a corner at an open end.
    """
    from .validate import real_array

    if isinstance(control_points, (str, bytes)) or not hasattr(control_points, "__iter__"):
        raise InputError("control_points must be a sequence of (x, y, type) entries")
    cps = list(control_points)
    try:  # the usual list, read in bulk; anything odd is read again point by point for its message
        if any(isinstance(cp, (str, bytes)) or len(cp) != 3 for cp in cps):
            raise ValueError
        ty = [cp[2] for cp in cps]
        if not all(isinstance(t, str) for t in ty) or not set(ty) <= set(SPIRO_TYPES) or "z" in ty[:-1]:
            raise ValueError
        if ty and ty[-1] == "z":
            cps, ty = cps[:-1], ty[:-1]
        xy = real_array([cp[:2] for cp in cps], "control points") if cps else np.zeros((0, 2))
        if xy.ndim != 2 or not np.all(np.isfinite(xy)):
            raise ValueError
    except (TypeError, ValueError, IndexError, KeyError, InputError):
        xy, ty = _read_one_by_one(cps)
    N = len(ty)
    if N < 2:
        raise InputError(f"a Spiro list needs at least 2 points, got {N}")
    is_open = ty[0] == "{" and ty[-1] == "}"
    t = "".join(ty)  # one letter each: the checks are string searches, no loop over the points
    for m in re.finditer(r"\{", t):
        if not (m.start() == 0 and is_open):
            raise InputError(f"control point {m.start()}: '{{' opens a contour, it is only the first point of a "
                             f"list that ends with '}}'")
    for m in re.finditer(r"\}", t):
        if not (m.start() == N - 1 and is_open):
            raise InputError(f"control point {m.start()}: '}}' ends an open contour, it is only the last point of "
                             f"a list that starts with '{{'")
    closed = not is_open
    if closed and N > 3 and np.array_equal(xy[0], xy[-1]):  # the first point repeated to close the list
        if ty[-1] != ty[0]:
            raise InputError(f"control point {N - 1} repeats point 0 to close the list: give it point 0's type "
                             f"{ty[0]!r} or drop it")
        xy, ty, N = xy[:-1], ty[:-1], N - 1
        t = t[:-1]
    if closed and N < 3:
        raise InputError(f"a closed Spiro contour needs at least 3 points, got {N}")
    ring = t + t[:1] if closed else t  # a closed list's last '[' pairs with its first ']'
    bad = next((m for m in re.finditer(r"\[(?!\])", ring) if m.start() < N), None)
    if bad:
        raise InputError(f"control point {bad.start()}: '[' starts a straight segment that needs its ']' at the "
                         f"next point")
    bad = next((m for m in re.finditer(r"(?<!\[)\]", (t[-1:] + t) if closed else t)
                if m.start() >= (1 if closed else 0)), None)
    if bad:
        i = bad.start() - (1 if closed else 0)
        raise InputError(f"control point {i}: ']' ends a straight segment that needs its '[' at the point before")
    lines = [m.start() for m in re.finditer(r"\[", t)]
    if N == 2:
        lines = [0]  # two points: a straight segment, as libspiro draws it
    types = ["corner" if c == "v" else "g2" for c in t]
    options = {"closed": closed, "point_types": types, "lines": lines}
    return np.asarray(xy, float), options


def _libspiro_options(pts: np.ndarray, opts: dict, letters: str) -> dict:
    """libspiro's span conditions for a list (the module docstring): straight spans between two of
    ``{ v }``, free end tangents, and κ_a = κ_b on the spans from ``{``/``v`` to ``c`` and from ``c``
    to ``v``/``}`` (libspiro's one-coefficient segments, spiro.c ``compute_jinc``)."""
    from .core.problem import build_problem

    N = len(letters)
    n = N if opts["closed"] else N - 1
    ends = set("{v}")
    lines = sorted(set(opts["lines"]) | {i for i in range(n) if letters[i] in ends and letters[(i + 1) % N] in ends})
    out = {**opts, "lines": lines, "kind": "clothoid"}
    if not opts["closed"] or "v" in letters:
        out["end_tangents"] = "free"  # open ends and the sides of corners (a closed G2 list has none)
    arcs = [i for i in range(n) if i not in lines and
            ((letters[i] in ends and letters[(i + 1) % N] == "c") or
             (letters[i] == "c" and letters[(i + 1) % N] in ends))]
    if not arcs:
        return out
    # each row is (κ_b − κ_a)·|Δp_i|, dimensionless like the span rows: in 1/length it grew with 1/scale
    # and, at 1e-8 of the unit size, held the Newton's global stopping floor above the span rows' residual
    chord = np.hypot(*(pts[(np.arange(n) + 1) % N] - pts[:n]).T)
    if not lines and "v" not in letters:  # an open list of G2 points: single knots, span i has knots i, i + 1
        out["constraints"] = [_EqualCurvature(i, i + 1, i, float(chord[i])) for i in arcs]
        return out
    # the spans' knots in the solved layout (double knots at corners; a straight join may split a span)
    prob = build_problem(pts, **out)
    lay = prob.layout
    free = np.zeros(lay.n + 1, bool)
    free[list(lay.free_points)] = True
    q = np.flatnonzero(~free)  # knot point of each data point
    ia, ib = lay.span_radii()
    cons = []
    for i in arcs:
        if q[i + 1] - q[i] != 1:
            continue  # a split span (next to a straight one) keeps its segments' own conditions
        j = int(q[i])
        cons.append(_EqualCurvature(int(ia[j]), int(ib[j]), i, float(chord[i])))
    out["constraints"] = cons
    return out


@dataclass(frozen=True)
class _EqualCurvature(Equation):
    """κ at knot ``a`` equals κ at knot ``b`` (both ends of data span ``span``): libspiro's one-coefficient
    segment.  One row of the built-in kind (κ_b − κ_a)·C, C the span's chord in the data's units (as the
    seam's curvature row takes the mean chord), so that the row is dimensionless and no symbols are made
    for the other unknowns."""

    expr: str = ""
    a: int = 0
    b: int = 0
    span: int = 0
    chord: float = 1.0

    def __init__(self, a: int, b: int, span: int, chord: float = 1.0):
        object.__setattr__(self, "expr", f"kappa_{b} - kappa_{a}")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "span", span)
        object.__setattr__(self, "chord", float(chord))

    def rows(self, layout):
        from .core.constraints import SEAM_CURVATURE, ConstraintRow

        if layout.kind(self.a) != "kappa" or layout.kind(self.b) != "kappa":
            raise InputError(f"span {self.span}: libspiro's constant-curvature span needs clothoid spans")
        return [ConstraintRow(SEAM_CURVATURE, (self.a, self.b), (self.chord,),
                              f"constant curvature on span {self.span} (libspiro's one-coefficient segment)")]


def from_spiro(control_points: Sequence, **options):
    """The spline through a Spiro point list: libspiro's curve by default, or, with an explicit
    ``kind``, :func:`symspiral.interpolate` with the list's closed flag, point types and straight
    segments (see the module's docstring for the difference).

    A list with ``o``, ``[`` or ``]`` points has cubic-curvature spans; its solve follows libspiro's
    iteration (full Newton steps from the polygon), so where a list has several solutions the one
    libspiro gives is returned, and where the iteration does not converge (libspiro's test path3, on
    which libspiro gives up too) a :class:`~symspiral.errors.ConvergenceError` is raised.  Each cubic span is
    the member ``"spiro:p,q"`` of the family ``spiro``, whose span parameters p, q are arguments of its one
    set of kernels (no derivation or compile for a new list).  The family maps onto itself, so
    :meth:`~symspiral.core.spline.Spline.reverse`, :meth:`~symspiral.core.spline.Spline.split` (at a knot or
    inside a span) and :meth:`~symspiral.core.spline.Spline.transformed` are exact on such a spline: each
    cubic span becomes one with mapped p, q (:mod:`symspiral.families.spiro`).

    Parameters
    ----------
    control_points : sequence of (x, y, type)
        Spiro control points; type letters ``v c o [ ] { } z``.
    **options
        Further options of :func:`symspiral.interpolate`.  Without ``kind``: libspiro's spans and
        conditions (then ``end_tangents`` and ``constraints`` are set from the list and may not be
        passed; a list with ``o``, ``[`` or ``]`` takes no options).  ``kind="auto"`` (log spirals
        where the data do not inflect) or any other kind: the point types only, with ``interpolate``'s defaults.

    Returns
    -------
    Spline

    Examples
    --------
    >>> import symspiral
    >>> sp = symspiral.from_spiro([(-100, 0, "o"), (0, 100, "o"), (100, 0, "o"), (0, -100, "o")])
    >>> sp.closed, round(float(sp.length), 6)   # libspiro's cyclic test path: a circle
    (True, 628.318531)
    >>> sp.families[0].split(":")[0]            # G4 'o' points: cubic-curvature spans
    'spiro'
    """
    from .core.solver import interpolate

    pts, opts = spiro_arguments(control_points)
    clash = sorted(set(opts) & set(options))
    if clash:
        raise InputError(f"from_spiro takes {', '.join(clash)} from the point list; do not pass it too")
    if "kind" not in options:
        letters = _letters(control_points, len(pts), opts["closed"])
        if set(letters) & set("o[]"):  # cubic-curvature spans: libspiro's equations, solved on their own
            if options:
                raise InputError(f"from_spiro with libspiro's semantics takes no options "
                                 f"({', '.join(sorted(options))}) for a list with 'o', '[' or ']' points; pass "
                                 f"kind='clothoid' (or 'auto') to give them")
            return _libspiro_spline(pts, letters, opts["closed"])
        opts = _libspiro_options(pts, opts, letters)
        clash = sorted(set(opts) & set(options))
        if clash:
            raise InputError(f"from_spiro with libspiro's semantics sets {', '.join(clash)} from the point list; "
                             f"pass kind='clothoid' (or 'auto') to give it yourself")
    return interpolate(pts, **opts, **options)


def _letters(control_points, N: int, closed: bool) -> str:
    """The type letters of the points :func:`spiro_arguments` kept (no ``z``, no repeated closing point)."""
    ty = [cp[2] for cp in control_points if cp[2] != "z"]
    return "".join(ty[:N])


def _libspiro_spline(pts: np.ndarray, letters: str, closed: bool):
    """libspiro's curve for a list with ``o``, ``[`` or ``]`` points (:mod:`symspiral.core.spiro_solve`) as a
    :class:`~symspiral.core.spline.Spline`: its spans of 0 to 2 coefficients are clothoids (straight
    spans in ``lines``), its four-coefficient spans members of the cubic-curvature family
    (:mod:`symspiral.families.spiro`)."""
    from .core.constraints import Layout
    from .core.spline import Spline
    from .core.spiro_solve import _wrap, solve_spiro, spiro_system
    from .families.spiro import spiro_key

    sysm = spiro_system(letters, closed)
    sol = solve_spiro(sysm, pts)
    L, head0, kap = sol.span_geometry()
    n = len(L)
    N = len(letters)
    # the cubic's p, q from its curvature at t = 1/3, 2/3: g(t) = κ(t) − a(1 − t) − bt = t(1 − t)(p + qt)
    a, b = kap[:, 0], kap[:, 3]
    g1 = kap[:, 1] - (2 * a + b) / 3
    g2 = kap[:, 2] - (a + 2 * b) / 3
    q = 13.5 * (g2 - g1)
    pp = 4.5 * g1 - q / 3
    cubic = sysm.dofs == 4
    families = tuple(spiro_key(float(pp[i]), float(q[i])) if cubic[i] else "clothoid" for i in range(n))
    lines = tuple(int(i) for i in np.flatnonzero(sysm.dofs == 0))
    corner = np.array([c == "v" for c in letters] + ([letters[0] == "v"] if closed else []), bool)
    inner = np.zeros(len(corner), bool)
    inner[1:-1] = True
    two = corner & inner
    mult = tuple(int(m) for m in np.where(two, 2, 1))
    tm = mult if two.any() else ()
    lay = Layout.for_families(mult, families, (), tm, closed)
    # unwrapped headings: each span's turn k₀ + k₂/24, and the (wrapped) jump at a corner between spans
    turn = sol.ks[:, 0] + sol.ks[:, 2] / 24
    jump = _wrap(np.roll(head0, -1) - (head0 + turn))[: n - 1]
    tha = head0[0] + np.concatenate([[0.0], np.cumsum(turn[:-1] + jump)])
    thb = tha + turn
    ia, ib = lay.span_radii()
    ta, tb = lay.span_thetas()
    off = lay.K + 1 + n
    theta = np.empty(lay.T + 1)
    theta[tb - off] = thb
    theta[ta - off] = tha
    kappa = np.empty(lay.K + 1)
    kappa[ib] = b
    kappa[ia] = a
    kappa[ia[list(lines)]] = kappa[ib[list(lines)]] = 0.0
    with np.errstate(divide="ignore"):
        rho = np.where(kappa == 0, np.inf, 1.0 / np.where(kappa == 0, 1.0, kappa))
    points = np.vstack([pts, pts[:1]]) if closed else pts
    sp = Spline(points=points, rho=rho, ds=L, theta=theta, multiplicity=mult, families=families,
                iterations=sol.iterations, residual=sol.residual, converged=True,
                residual_history=sol.residual_history, kappa=kappa, tangent_multiplicity=tm, closed=closed,
                lines=lines)
    from .hooks import provided

    # libspiro's unknowns (the curvature polynomial's coefficients) carried over to κ, θ and span lengths
    # keep libspiro's curve to about 1e-14 but leave rows up to ~50 times their rounding level: the
    # double finish (interpolate's for quadrature families) brings them there, so verify accepts the file
    return provided("finish")(sp)
