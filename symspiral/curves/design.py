r"""Design by the radius-of-curvature graph and by the evolute (Kuroda et al. 1998, sec. 7).

A spline of curvature-defined spans is fixed by its *radius graph*: the start point p_0, the start
tangent θ_0, the knot arclengths s_i and the knot values (radii ρ, or curvatures κ at knots next to a
clothoid span) with each span's family.  Integrating the spans forward in closed form,

.. math::  θ_{a,i+1} = θ_{a,i} + φ_i(a_i, b_i, Δs_i) (+ \text{the turn at a corner}),\qquad
           p_{i+1} = p_i + R(θ_{a,i})\, z_i(a_i, b_i, Δs_i),

with z_i, φ_i the canonical chord and heading change of span i (its family's generated span kernel),
gives the curve (:func:`from_radius_graph`).

Editing one knot of the graph with the ends held (:func:`with_radius`, :func:`with_length`,
``hold="ends"``) solves the paper's system, eqs. (9)–(12), with the inner points released: the
unknowns are ρ (or κ), Δs, θ and the inner points p_1 … p_{n−1}; the equations are the span rows
(chord and tangent continuity), the recorded structural rows (merges, equal lengths, equations);
the end points, the end tangents and the edited knot value are held.  There are more unknowns than
equations, and Newton takes the Moore–Penrose (minimum-norm) step of eq. (13) in the solver's column
scaling (lengths by the mean span, curvatures by its inverse, angles in radians) from the current
curve, so the curve changes as little as the edit allows.  ``hold="start"`` integrates the edited
graph forward instead (the far end moves).

:func:`from_evolute` unwinds an involute from a given evolute (eq. (15) read backwards): see there.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace

import numpy as np

from symspiral.core.spline import Spline
from symspiral.errors import InputError

from .approximation import _Associated
from .queries import GeometryQueries

__all__ = ["RadiusGraph", "radius_graph", "from_radius_graph", "with_radius", "with_length", "with_point", "from_evolute",
           "edit_evolute", "EvoluteInvolute", "CorneredInvolute"]

_PIN_KINDS = {"tangent", "radius", "curvature", "radius_k", "curvature_k"}


# ---------------------------------------------------------------------------------- the graph
@dataclass(frozen=True, eq=False)
class RadiusGraph:
    """The radius-of-curvature graph of a spline, with what places it: all a spline is made of.

    Attributes
    ----------
    start : ndarray, shape (2,)
        The first point p_0.
    theta0 : float
        The tangent angle at p_0 (radians).
    ds : ndarray, shape (n,)
        Span arclengths Δs_i (the knot arclengths are :attr:`s`).
    values : ndarray, shape (K + 1,)
        Knot values: the radius ρ where ``kinds[j] == "rho"``, the curvature κ where ``"kappa"``
        (next to a clothoid span, which may pass through zero curvature).
    kinds : tuple of str
        ``"rho"`` or ``"kappa"`` per knot.
    multiplicity : tuple of int
        Knot multiplicity per point (2: the radius jumps there, two values).
    families : tuple of str
        Family of each span.
    turn : ndarray, shape (n + 1,)
        Tangent jump at each point (non-zero only at corners).
    tangent_multiplicity : tuple of int
        2 at a corner (as :attr:`Spline.tangent_multiplicity`); empty without corners.
    lines : tuple of int
        Straight spans (zero curvature at both knots).
    constraints : tuple of dict
        Equation rows recorded with the spline (plain data); :func:`from_radius_graph` rewrites
        their pinned values to the rebuilt curve's, so the result verifies.
    """

    start: np.ndarray
    theta0: float
    ds: np.ndarray
    values: np.ndarray
    kinds: tuple
    multiplicity: tuple
    families: tuple
    turn: np.ndarray = None
    tangent_multiplicity: tuple = ()
    lines: tuple = ()
    constraints: tuple = field(default=())

    @property
    def n_spans(self) -> int:
        return len(self.ds)

    @property
    def s(self) -> np.ndarray:
        """Knot arclengths s_0 = 0, …, s_n, shape (n + 1,)."""
        return np.concatenate([[0.0], np.cumsum(self.ds)])

    @property
    def is_kappa(self) -> np.ndarray:
        return np.asarray(self.kinds, dtype=object) == "kappa"

    @property
    def rho(self) -> np.ndarray:
        """Radius at each knot (infinite where a curvature knot is zero)."""
        with np.errstate(divide="ignore"):
            return np.where(self.is_kappa, 1.0 / self.values, self.values)

    @property
    def kappa(self) -> np.ndarray:
        """Curvature at each knot."""
        with np.errstate(divide="ignore"):
            return np.where(self.is_kappa, self.values, 1.0 / self.values)

    @property
    def knot_s(self) -> np.ndarray:
        """Arclength of each knot (a double knot's two values share one), shape (K + 1,)."""
        return np.repeat(self.s, np.asarray(self.multiplicity, int))

    def layout(self, free_points=()):
        from symspiral.core.constraints import Layout

        return Layout.for_families(tuple(self.multiplicity), self.families, tuple(free_points),
                                   self.tangent_multiplicity, False)

    def span_values(self):
        """Each span's end values in its family's terms (a, b), two arrays (n,)."""
        from symspiral.families import curvature_mask

        lay = self.layout()
        ia, ib = lay.span_radii()
        curv = curvature_mask(self.families)
        kap, rho = self.kappa, self.rho
        return np.where(curv, kap[ia], rho[ia]), np.where(curv, kap[ib], rho[ib])


def _check_designable(spline: Spline, what: str) -> None:
    if spline.closed:
        raise InputError(f"{what}: a closed contour has no free end to integrate to; split it "
                         f"(spline.split(s)) and design the open piece")
    if spline.free_points:
        raise InputError(f"{what}: the spline has multi-segment spans (free points {list(spline.free_points)}); "
                         f"the radius graph describes one segment per span — interpolate without them")


def radius_graph(spline: Spline) -> RadiusGraph:
    """The radius graph of ``spline`` (:class:`RadiusGraph`); :func:`from_radius_graph` inverts it.

    Raises
    ------
    InputError
        A closed contour, or one with multi-segment spans (free points).
    """
    _check_designable(spline, "radius_graph")
    lay = spline.layout
    ta, tb = spline.span_thetas()
    turn = np.zeros(spline.n_spans + 1)
    turn[1:-1] = ta[1:] - tb[:-1]
    return RadiusGraph(
        start=np.array(spline.points[0], float),
        theta0=float(ta[0]),
        ds=np.array(spline.ds, float),
        values=np.array(spline.knot_values, float),
        kinds=tuple(lay.kind(j) for j in range(lay.K + 1)),
        multiplicity=tuple(int(m) for m in spline.multiplicity),
        families=tuple(spline.families),
        turn=turn,
        tangent_multiplicity=tuple(spline.tangent_multiplicity),
        lines=tuple(spline.lines),
        constraints=tuple(dict(c) for c in spline.constraints),
    )


def _check_graph(g: RadiusGraph) -> None:
    n = len(g.ds)
    if n < 1:
        raise InputError("a radius graph needs at least one span")
    if len(g.multiplicity) != n + 1 or len(g.families) != n:
        raise InputError(f"radius graph: {n} spans need {n + 1} multiplicities and {n} families, "
                         f"got {len(g.multiplicity)} and {len(g.families)}")
    if len(g.values) != int(np.sum(g.multiplicity)) or len(g.kinds) != len(g.values):
        raise InputError(f"radius graph: multiplicities {tuple(g.multiplicity)} need {int(np.sum(g.multiplicity))} "
                         f"knot values and kinds, got {len(g.values)} and {len(g.kinds)}")
    ds = np.asarray(g.ds, float)
    bad = np.flatnonzero(~(np.isfinite(ds) & (ds > 0)))
    if bad.size:
        i = int(bad[0])
        raise InputError(f"radius graph: span {i} has arclength {ds[i]!r}; arclengths must be finite and positive")
    if not (np.all(np.isfinite(g.start)) and np.isfinite(g.theta0)):
        raise InputError("radius graph: the start point and tangent must be finite")
    lay = g.layout()
    want = tuple(lay.kind(j) for j in range(lay.K + 1))
    if tuple(g.kinds) != want:
        raise InputError(f"radius graph: knot kinds {tuple(g.kinds)} do not match the families "
                         f"(a knot next to a clothoid span holds a curvature): expected {want}")
    v = np.asarray(g.values, float)
    isk = g.is_kappa
    bad = np.flatnonzero(~np.isfinite(v) | (~isk & (v == 0)))
    if bad.size:
        j = int(bad[0])
        raise InputError(f"radius graph: knot {j} has {g.kinds[j]} = {v[j]!r}; radii must be finite and non-zero "
                         "(a log spiral never straightens), curvatures finite")
    # a radius-family span (log spiral) keeps one sign of radius: it cannot pass through zero curvature
    from symspiral.families import get_family

    a, b = g.span_values()
    for i, fam in enumerate(g.families):
        f = get_family(fam)
        if f.end_values == "radius" and not (a[i] * b[i] > 0 and np.isfinite(a[i] * b[i])):
            raise InputError(f"radius graph: span {i} ({f.name}) runs from radius {a[i]:.6g} to {b[i]:.6g}; a "
                             f"{f.name} span keeps the sign of its radius (it cannot pass through an inflection) — "
                             f"give both ends the same sign or make the span a clothoid")


def _span_chords(families, a, b, L):
    """Canonical chord z (2, n) and heading change φ (n,) of each span: one kernel call per family."""
    from symspiral.codegen.kernels import family_kernels

    n = len(L)
    z = np.empty((2, n))
    phi = np.empty(n)
    fam = np.asarray(families, dtype=object)
    zero = np.zeros(n)
    for name in dict.fromkeys(families):
        sel = np.flatnonzero(fam == name) if len(set(families)) > 1 else slice(None)
        out = family_kernels(name, "auto").span(a[sel], b[sel], L[sel], zero[sel], zero[sel], zero[sel], zero[sel])
        r = out["residual"]
        z[:, sel] = r[0:2]
        phi[sel] = r[2]
    return z, phi


def _integrate(g: RadiusGraph):
    """Points (n + 1, 2) and span start/end headings (n,), (n,) of the graph, by forward integration."""
    a, b = g.span_values()
    L = np.asarray(g.ds, float)
    z, phi = _span_chords(g.families, a, b, L)
    turn = np.zeros(len(L) + 1) if g.turn is None else np.asarray(g.turn, float)
    step = phi.copy()
    step[:-1] += turn[1:-1]
    ta = float(g.theta0) + np.concatenate([[0.0], np.cumsum(step[:-1])])
    tb = ta + phi
    c, sn = np.cos(ta), np.sin(ta)
    d = np.stack([c * z[0] - sn * z[1], sn * z[0] + c * z[1]], axis=1)
    pts = np.asarray(g.start, float) + np.vstack([[0.0, 0.0], np.cumsum(d, axis=0)])
    if not np.all(np.isfinite(pts)):
        raise InputError("radius graph: a span's chord is not finite (its heading varies too much for the family); "
                         "shorten it or change its radii")
    return pts, ta, tb


def _thetas(tm, ta, tb) -> np.ndarray:
    """The ``theta`` array of a spline from span start/end headings (two angles at a corner)."""
    n = len(ta)
    out = [ta[0]]
    for i in range(1, n):
        if tm and tm[i] == 2:
            out.extend([tb[i - 1], ta[i]])
        else:
            out.append(ta[i])
    out.append(tb[-1])
    return np.asarray(out, float)


def _spline(g: RadiusGraph, pts, theta, rows=None, **extra) -> Spline:
    isk = g.is_kappa
    v = np.asarray(g.values, float)
    with np.errstate(divide="ignore"):
        rho = np.where(isk, 1.0 / v, v)
        kappa = np.where(isk, v, 1.0 / v) if isk.any() else None
    sp = Spline(points=np.asarray(pts, float), rho=rho, kappa=kappa, ds=np.array(g.ds, float), theta=theta,
                multiplicity=tuple(g.multiplicity), families=tuple(g.families),
                tangent_multiplicity=tuple(g.tangent_multiplicity), lines=tuple(g.lines), **extra)
    rows = _default_rows(sp) if rows is None and not g.constraints else (rows if rows is not None else g.constraints)
    return replace(sp, constraints=_true_rows(sp, rows))


def from_radius_graph(graph: RadiusGraph) -> Spline:
    r"""The spline of a radius graph, by integrating its spans forward in closed form.

    Span i starts at p_i with heading θ_{a,i}; its family's kernel gives the canonical chord z_i and
    heading change φ_i, so p_{i+1} = p_i + R(θ_{a,i}) z_i and θ_{a,i+1} = θ_{a,i} + φ_i (+ the turn at
    a corner).  Cumulative sums, one kernel call per family: O(n).

    The recorded constraint rows of the graph are kept with their pinned values rewritten to the
    new curve's (a structural row the new graph breaks is replaced by a pin of one of its unknowns);
    a graph without rows gets the end tangents (and the second value of each double knot, the
    leaving tangent of each corner) pinned, so the equations of the result are square and
    :func:`symspiral.verify` judges it.

    Examples
    --------
    >>> import numpy as np, symspiral as ss
    >>> sp = ss.interpolate([[0, 0], [1, 0.4], [2, 0.5], [3, 0.2]])
    >>> back = ss.from_radius_graph(sp.radius_graph())
    >>> bool(np.allclose(back.points, sp.points, atol=1e-13))
    True
    """
    if not isinstance(graph, RadiusGraph):
        raise InputError(f"from_radius_graph needs a RadiusGraph (spline.radius_graph()), not {type(graph).__name__}")
    _check_graph(graph)
    pts, ta, tb = _integrate(graph)
    return _spline(graph, pts, _thetas(graph.tangent_multiplicity, ta, tb))


# ---------------------------------------------------------------------------------- constraint rows
def _default_rows(sp: Spline) -> tuple:
    """Pins that make the system of ``sp`` square and true: end tangents, the second value of each
    double knot, the leaving tangent of each corner."""
    from symspiral.core.constraints import Curvature, Radius, Tangent, resolve, row_to_dict

    lay = sp.layout
    n = sp.n_spans
    ta, tb = sp.span_thetas()
    cons = [Tangent(0, float(ta[0]), "after" if lay.tangent_multiplicity and lay.tangent_multiplicity[0] == 2
                    else None),
            Tangent(n, float(tb[-1]))]
    vals = sp.knot_values
    for i in range(1, n):
        if sp.multiplicity[i] == 2:
            j = lay.radius_index(i, "after")
            cons.append(Curvature(i, float(vals[j]), "after") if lay.kind(j) == "kappa"
                        else Radius(i, float(vals[j]), "after"))
        if lay.tangent_multiplicity and lay.tangent_multiplicity[i] == 2:
            cons.append(Tangent(i, float(ta[i]), "after"))
    return tuple(row_to_dict(r) for r in resolve(cons, lay))


def _unknowns(sp: Spline) -> np.ndarray:
    lay = sp.layout
    return np.concatenate([sp.knot_values, sp.ds, sp.theta])[: lay.size]


def _pin_value(kind: str, v: float) -> float:
    if kind in ("curvature", "radius_k"):
        return 1.0 / v if v != 0 else np.inf
    return v


def _true_rows(sp: Spline, rows) -> tuple:
    """``rows`` (plain data) made true at ``sp``: pins take its values; a structural row it breaks is
    replaced by a pin of its first unknown not pinned already."""
    from symspiral.core.constraints import Equation, row_from_dict, row_to_dict

    lay = sp.layout
    u = _unknowns(sp)
    out, pinned, structural = [], set(), []
    for d in rows:
        d = dict(d)
        if d.get("kind") in _PIN_KINDS and len(d.get("cols", ())) == 1:
            c = int(d["cols"][0])
            val = _pin_value(d["kind"], float(u[c]))
            if not np.isfinite(val):  # a radius pin on a curvature that became zero: pin the curvature
                d = {**d, "kind": "curvature_k", "params": [0.0]}
            else:
                d["params"] = [val]
            pinned.add(c)
            out.append(d)
        else:
            structural.append(d)
    if not structural:
        return tuple(out)
    from symspiral.core.system import System

    objs = [row_from_dict(d, lay) for d in structural]
    f = System(sp.points, lay, sp.families, objs).evaluate(u)[0][3 * sp.n_spans:]
    names = lay.names
    for d, r, val in zip(structural, objs, f):
        if abs(val) <= 1e-10:
            out.append(d)
            continue
        free = [c for c in r.cols if c not in pinned]
        if not free:  # nothing left to pin: the row is dropped (its unknowns are pinned already)
            continue
        c = free[0]
        pinned.add(c)
        name = names[c]
        if name.startswith("theta_"):
            out.append({"kind": "tangent", "cols": [c], "params": [float(u[c])], "label": f"tangent {name}",
                        "target": "theta"})
        elif c <= lay.K:
            kind = "curvature_k" if lay.kind(c) == "kappa" else "radius"
            out.append({"kind": kind, "cols": [c], "params": [float(u[c])], "label": f"value of {name}",
                        "target": "rho"})
        else:
            (row,) = Equation(f"{name} - {float(u[c])!r}").rows(lay)
            out.append(row_to_dict(row))
    return tuple(out)


# ---------------------------------------------------------------------------------- edits
def _check_hold(hold: str) -> str:
    if hold not in ("ends", "start"):
        raise InputError(f"hold must be 'ends' (keep both end points and tangents) or 'start' (integrate "
                         f"forward), not {hold!r}")
    return hold


def with_radius(spline: Spline, i: int, rho: float, hold: str = "ends", *, tol: float = 1e-12,
                maxiter: int = 30) -> Spline:
    r"""The spline with knot ``i`` of its radius graph at radius ``rho``.

    Parameters
    ----------
    spline : Spline
        Open, one segment per span.
    i : int
        Knot index 0 … K (the point index when no knot is double; a double knot has two).
    rho : float
        The new signed radius (positive turning left).  At a curvature knot (next to a clothoid)
        its curvature becomes 1/ρ; ``rho = inf`` there means zero curvature.
    hold : {"ends", "start"}
        ``"ends"``: keep both end points and end tangents; the other unknowns (radii, arclengths,
        tangents, inner points) move by minimum-norm Newton steps (Kuroda et al. eq. (13) with the
        Moore–Penrose inverse), so the curve changes as little as the edit allows.  ``"start"``:
        keep the rest of the graph and integrate forward (the far end moves).
    tol, maxiter
        Newton target for the scaled residual and step cap (``hold="ends"``).

    Raises
    ------
    InputError
        A knot that does not exist, a radius of the wrong sign for a log-spiral knot (which cannot
        pass through an inflection), or an edit with no solution holding the ends.
    """
    _check_designable(spline, "with_radius")
    g = radius_graph(spline)
    K = len(g.values) - 1
    try:
        i = int(i)
    except (TypeError, ValueError):
        raise InputError(f"with_radius: the knot index must be an integer, not {i!r}") from None
    if not 0 <= i <= K:
        raise InputError(f"with_radius: knot {i} does not exist (knots are numbered 0..{K})")
    rho = float(rho)
    if g.kinds[i] == "kappa":
        if np.isnan(rho) or rho == 0:
            raise InputError(f"with_radius: radius {rho!r} at knot {i}; give a non-zero radius (inf for zero curvature)")
        value = 0.0 if np.isinf(rho) else 1.0 / rho
    else:
        if not np.isfinite(rho) or rho == 0:
            raise InputError(f"with_radius: knot {i} holds a log-spiral radius, which must be finite and non-zero, "
                             f"not {rho!r}")
        old = float(g.values[i])
        if np.sign(rho) != np.sign(old):
            raise InputError(
                f"with_radius: knot {i} has radius {old:.6g} and {rho:.6g} has the wrong sign: its log-spiral span "
                f"cannot pass through an inflection (zero curvature); keep the sign "
                f"({'positive, turning left' if old > 0 else 'negative, turning right'}) or use a clothoid span")
        value = rho
    if i in _line_knots(g):
        raise InputError(f"with_radius: knot {i} ends a straight span (curvature 0); it cannot take a radius")
    return _edit(spline, g, ("knot", i, value), _check_hold(hold), tol, maxiter)


def with_length(spline: Spline, i: int, ds: float, hold: str = "ends", *, tol: float = 1e-12,
                maxiter: int = 30) -> Spline:
    """The spline with span ``i`` of arclength ``ds`` (see :func:`with_radius` for ``hold``).

    Raises
    ------
    InputError
        A span that does not exist, a non-positive length, or no solution holding the ends.
    """
    _check_designable(spline, "with_length")
    g = radius_graph(spline)
    try:
        i = int(i)
    except (TypeError, ValueError):
        raise InputError(f"with_length: the span index must be an integer, not {i!r}") from None
    if not 0 <= i < g.n_spans:
        raise InputError(f"with_length: span {i} does not exist (spans are numbered 0..{g.n_spans - 1})")
    ds = float(ds)
    if not (np.isfinite(ds) and ds > 0):
        raise InputError(f"with_length: span {i} needs a finite positive arclength, not {ds!r}")
    return _edit(spline, g, ("ds", i, ds), _check_hold(hold), tol, maxiter)


def with_point(spline: Spline, i: int, xy, *, tol: float = 1e-12, maxiter: int = 30) -> Spline:
    """The spline with inner point ``i`` moved to ``xy``, both end points and end tangents held, the
    other unknowns (radii, arclengths, tangents and the other inner points) moved by minimum-norm
    Newton steps as in :func:`with_radius`: a drag of one point that changes the curve as little as it
    allows.  Used to edit an evolute knot (:func:`edit_evolute`).

    Raises
    ------
    InputError
        Not an inner point, a point that is not finite, or no solution holding the ends.
    """
    _check_designable(spline, "with_point")
    g = radius_graph(spline)
    try:
        i = int(i)
        xy = np.asarray(xy, float).reshape(2)
    except (TypeError, ValueError):
        raise InputError(f"with_point: give a point index and (x, y), not {i!r}, {xy!r}") from None
    if not 0 < i < g.n_spans:
        raise InputError(f"with_point: point {i} is not an inner point (inner points are 1..{g.n_spans - 1}; "
                         "the ends are held)")
    if not np.all(np.isfinite(xy)):
        raise InputError(f"with_point: the point must be finite, not {xy.tolist()}")
    return _solve_ends(spline, g, ("point", i, xy), tol, maxiter)


def _line_knots(g: RadiusGraph) -> set:
    lay = g.layout()
    ia, ib = lay.span_radii()
    return {int(ia[i]) for i in g.lines} | {int(ib[i]) for i in g.lines}


def _edit(spline: Spline, g: RadiusGraph, edit, hold: str, tol: float, maxiter: int) -> Spline:
    what, i, value = edit
    if hold == "start":
        if what == "knot":
            vals = np.array(g.values, float)
            vals[i] = value
            g2 = replace(g, values=vals)
        else:
            ds = np.array(g.ds, float)
            ds[i] = value
            g2 = replace(g, ds=ds)
        return from_radius_graph(g2)
    return _solve_ends(spline, g, edit, tol, maxiter)


def _solve_ends(spline: Spline, g: RadiusGraph, edit, tol: float, maxiter: int, depth: int = 0) -> Spline:
    """The ends held: minimum-norm Newton on eqs. (9)–(12) with the inner points released."""
    from symspiral.core.constraints import row_from_dict
    from symspiral.core.system import System, _units
    from symspiral.numeric.band import SingularJacobian
    from symspiral.numeric.newton import newton

    what, i, value = edit
    n = spline.n_spans
    inner = tuple(range(1, n))
    lay = g.layout(inner)
    structural = [row_from_dict(d, lay) for d in spline.constraints if d.get("kind") not in _PIN_KINDS]
    u0 = np.concatenate([spline.knot_values, spline.ds, spline.theta, spline.points[1:-1].ravel()])
    if what == "point":  # inner point i (the (i−1)-th free point) moved to value = (x, y)
        xc, yc = lay.point_xy(i - 1)
        cols = [int(xc), int(yc)]
        vals = list(value)
    else:
        cols = [int(i) if what == "knot" else int(lay.ds(i))]
        vals = [value]
    start = u0.copy()
    start[cols] = vals
    L = float(np.mean(spline.ds))
    D = _units(lay, L)
    D[cols] = 0.0  # held: the minimum-norm step does not move an unknown of zero scale
    D[int(lay.theta_knot(0))] = 0.0
    D[int(lay.theta_knot(lay.T))] = 0.0
    for j in _line_knots(g):
        D[j] = 0.0
    sysm = System(spline.points, lay, spline.families, structural)
    lock = sysm.sign_locked()
    try:
        with np.errstate(over="ignore", invalid="ignore"):  # overflow on the way: the line search steps back
            res = newton(sysm.evaluate, start, tol=tol, maxiter=maxiter, col_scale=D, sign_locked=lock)
        ok = bool(res.converged) and np.all(np.isfinite(res.x))
    except (SingularJacobian, FloatingPointError, ValueError, ArithmeticError):
        ok, res = False, None
    if not ok:
        old = u0[cols] if what == "point" else u0[cols[0]]
        big = np.max(np.abs(np.asarray(value) - old)) > 1e-9 * max(np.max(np.abs(old)), np.max(np.abs(value)))
        if depth < 6 and big:
            # continuation: reach the target through its midpoint (a large drag in smaller steps)
            mid = 0.5 * (old + np.asarray(value)) if what == "point" else 0.5 * (old + value)
            try:
                half = _solve_ends(spline, g, (what, i, mid), tol, maxiter, depth + 1)
                return _solve_ends(half, radius_graph(half), edit, tol, maxiter, depth + 1)
            except InputError:
                pass
        name = (f"knot {i} at {'curvature' if g.kinds[i] == 'kappa' else 'radius'} {value:.6g}" if what == "knot"
                else f"span {i} of arclength {value:.6g}" if what == "ds"
                else f"point {i} at ({value[0]:.6g}, {value[1]:.6g})")
        raise InputError(
            f"no curve with {name} keeps both end points and end tangents (minimum-norm Newton did not converge"
            + (f": {res.message}" if res is not None and res.message else "")
            + "); try a smaller change, or hold='start' to let the far end move")
    x = res.x
    K1 = lay.K + 1
    pts = spline.points.copy()
    xc, yc = lay.point_xy(np.arange(len(inner)))
    pts[1:-1] = np.c_[x[xc], x[yc]]
    vals = x[:K1]
    g2 = replace(g, values=vals.copy(), ds=x[K1:K1 + n].copy())
    _check_graph(g2)
    theta = x[K1 + n:K1 + n + lay.T + 1].copy()
    out = _spline(g2, pts, theta, rows=spline.constraints or None, iterations=int(res.iterations),
                  residual=float(res.residual), converged=True, residual_history=tuple(res.history))
    # the moved points are data now: double-precision Newton steps on the spline's own equations bring
    # every row to its rounding level, the verdict of symspiral.verify (the edit's rows released the points)
    from symspiral.hooks import provided  # verify/polish.py's finish, registered by verify (above curves)

    return provided("finish")(out)


# ---------------------------------------------------------------------------------- the evolute
def _wrap(a):
    """Angles to (−π, π]."""
    return np.pi - np.mod(np.pi - np.asarray(a, float), 2 * np.pi)


def _evolute_spans(E: Spline):
    """E's spans: length ℓ, end radii, start and arriving headings, and the kind of each inner knot
    (0 smooth, 1 cusp: the heading reverses, 2 corner: it turns by ``jump``)."""
    if getattr(E, "closed", False):
        raise InputError("from_evolute: E is a closed contour; give an open evolute (split it)")
    Ra, Rb = E.span_end_values()
    from symspiral.families import get_family

    for i, fam in enumerate(E.families):
        if get_family(fam).end_values != "radius":
            raise InputError(f"from_evolute: span {i} of E is a {get_family(fam).name} span; the evolute must be a "
                             "log-spiral spline (the evolute of a log-spiral spline is one, eq. (14))")
    ell = np.asarray(E.ds, float)
    ta = E.span_thetas()[0]
    _, phi = _span_chords(E.families, Ra, Rb, ell)
    tb = ta + phi
    jump = _wrap(ta[1:] - tb[:-1])
    kind = np.zeros(len(jump), int)
    cusp = np.abs(np.abs(jump) - np.pi) <= 1e-9
    kind[cusp] = 1
    kind[~cusp & (np.abs(jump) > 1e-12)] = 2
    for x in getattr(E, "singularities", ()):  # an Evolute names its cusps
        if x.kind == "cusp":
            j = int(np.argmin(np.abs(E.s - float(E.sigma(x.s))))) if hasattr(E, "sigma") else None
            if j is not None and 0 < j < E.n_spans:
                kind[j - 1] = 1
    return ell, Ra, Rb, ta, tb, jump, kind


def from_evolute(E: Spline, rho0: float, *, rtol: float = 1e-9, start=None):
    r"""The curve whose evolute is ``E`` and whose signed radius at the start is ``rho0``.

    The involute of E unwound from E's start (eq. (15) read backwards): a string of length |ρ_0|
    tangent to E at E(0), so the curve is r(σ) = E(σ) + g(σ) T_E(σ), with g' = −1 along E (σ its
    arclength) and g reflected (g → −g) at a cusp of E, where E's tangent reverses and the curve's
    radius |g| has an extremum; at a corner of E (its heading turns by δ) the curve is a circular arc
    of the string's radius turning by δ.  The curve's radius is ρ = −sgn(k) g, k = dR_E/dσ the rate
    of E's radius on the span (the same on both curves, Kuroda et al. sec. 5).

    On E's span j (radius R_a → R_b over ℓ, rate k = (R_b − R_a)/ℓ) the involute is a log spiral
    exactly when its radius there is ρ_a = R_a/|k|: it then runs ρ_a → ρ_a + sgn(k) ℓ over the
    arclength ℓ/|k|.  When every span is so (E is the evolute of a log-spiral spline, to ``rtol``)
    the result is that spline, exactly (built from its radius graph).  Otherwise (E edited, as a
    spline: :func:`edit_evolute`) the involute is still the exact curve with evolute E, but not a
    log-spiral spline (its radius is linear in σ, not in its own arclength): the result is then the
    exact curve, an :class:`EvoluteInvolute` (position, tangent, radius as functions of σ), whose
    ``approximate(tol)`` gives a log-spiral spline within ``tol``.

    Parameters
    ----------
    E : Spline
        An open log-spiral spline (e.g. :meth:`Spline.evolute`, or one edited from it).
    rho0 : float
        Signed radius of curvature of the curve at its start (positive turning left).
    rtol : float
        Relative tolerance of the log-spiral test above.
    start : (x, y), optional
        The curve's start point, which picks the string's side at E(0): E(0) ± |ρ_0| T_E(0), the
        nearer.  By default the side is read from E's first span (the string is unwound towards the
        side the curve's radius changes to, as on a log-spiral spline's evolute); an edited E whose
        first span's radius rate changed sign needs the original curve's start here.

    Returns
    -------
    Spline, EvoluteInvolute or CorneredInvolute
        The log-spiral spline when E is the evolute of one; otherwise the exact involute (with a
        circular arc about each corner of E).

    Raises
    ------
    InputError
        E closed or not log spirals; ``rho0`` of the wrong sign for E (the curve turns the way E
        turns) or zero; the string runs out on E (the radius would pass through zero: the curve
        has a cusp there, E is not the evolute of a regular curve with this start radius).

    Examples
    --------
    >>> import numpy as np, symspiral as ss
    >>> a = np.linspace(0.0, 2.0, 5); r = np.exp(0.3 * a)
    >>> sp = ss.interpolate(np.c_[r * np.cos(a), r * np.sin(a)])
    >>> back = ss.from_evolute(sp.evolute(), sp.rho[0])
    >>> bool(np.allclose(back.points, sp.points, atol=1e-10))
    True
    """
    if not isinstance(E, Spline):
        raise InputError(f"from_evolute needs a spline for E, not {type(E).__name__}")
    side = start
    try:
        rho0 = float(rho0)
    except (TypeError, ValueError):
        raise InputError(f"from_evolute: rho0 must be a number, not {rho0!r}") from None
    if not np.isfinite(rho0) or rho0 == 0:
        raise InputError(f"from_evolute: rho0 must be finite and non-zero, not {rho0!r}")
    ell, Ra, Rb, ta, tb, jump, kind = _evolute_spans(E)
    k = (Rb - Ra) / ell
    if np.any(k == 0) or not np.all(np.isfinite(k)):
        j = int(np.flatnonzero((k == 0) | ~np.isfinite(k))[0])
        raise InputError(f"from_evolute: span {j} of E is a circular arc; an evolute is never one "
                         "(its curve's radius would be constant and the evolute one point)")
    sg = np.sign(k)
    if np.sign(rho0) != np.sign(Ra[0]):
        raise InputError(f"from_evolute: rho0 = {rho0:.6g} has the wrong sign: E turns "
                         f"{'left' if Ra[0] > 0 else 'right'} at its start, and so does the curve "
                         f"(use {-rho0:.6g})")
    # the string along E as the log-spiral reading has it: the curve's radius at each E knot
    rho_a = rho0 + np.concatenate([[0.0], np.cumsum(sg * ell)[:-1]])
    rho_b = rho_a + sg * ell
    scale = float(max(np.max(np.abs(rho_a)), np.max(np.abs(rho_b)), 1e-300))
    exact = np.abs(np.abs(rho_a) - np.abs(Ra) / np.abs(k)) <= rtol * scale
    start_heading = float(ta[0] - sg[0] * 0.5 * np.pi)
    start = np.asarray(E.points[0], float) - rho0 * np.array([-np.sin(start_heading), np.cos(start_heading)])
    g0 = float(-sg[0] * rho0)  # the string's signed length along T_E at E(0)
    if side is not None:
        try:
            p0 = np.asarray(side, float).reshape(2)
        except (TypeError, ValueError):
            raise InputError(f"from_evolute: start must be a point (x, y), not {side!r}") from None
        t0 = np.array([np.cos(ta[0]), np.sin(ta[0])])
        e0 = np.asarray(E.points[0], float)
        if np.hypot(*(e0 - g0 * t0 - p0)) < np.hypot(*(e0 + g0 * t0 - p0)):
            g0, exact = -g0, np.zeros_like(exact)  # the other side: not the log-spiral reading
    if np.all(exact):
        bad = np.flatnonzero((np.sign(rho_b) != np.sign(Ra)) | (rho_b == 0))
        if bad.size:
            _runs_out(rho0, int(bad[0]), float(np.sum(ell[:int(bad[0])]) + abs(rho_a[int(bad[0])])))
        return _exact_involute(E, rho0, start, start_heading, ell, k, sg, rho_a, rho_b, ta, tb, kind)
    return _general_involute(E, rho0, g0, kind, jump, Ra, Rb, ta, tb)


def _runs_out(rho0: float, j: int, sigma: float) -> None:
    raise InputError(
        f"from_evolute: with rho0 = {rho0:.6g} the unwound string runs out on E's span {j} (at E arclength "
        f"{sigma:.6g}): the curve's radius would pass through zero, a cusp, so E is not the evolute of a "
        f"regular curve starting with that radius; use a larger |rho0|, or move E's knots back")


def _exact_involute(E, rho0, start, heading, ell, k, sg, rho_a, rho_b, ta, tb, kind) -> Spline:
    """The log-spiral spline whose evolute is E: one span per E span, a circular span per corner."""
    ds, vals, fams = [], [float(rho_a[0])], []
    for j in range(len(ell)):
        if j and kind[j - 1] == 2:  # a corner of E: the curve turns about it on a circular arc
            th_arr = tb[j - 1] - sg[j - 1] * 0.5 * np.pi
            th_dep = ta[j] - sg[j] * 0.5 * np.pi
            turn = float(_wrap(th_dep - th_arr))
            r = float(rho_a[j])
            if np.sign(turn) != np.sign(r):
                turn += 2 * np.pi * np.sign(r)
            ds.append(r * turn)
            vals.append(r)
            fams.append("logspiral")
        ds.append(float(ell[j] / abs(k[j])))
        vals.append(float(rho_b[j]))
        fams.append("logspiral")
    n = len(ds)
    g = RadiusGraph(start=start, theta0=heading, ds=np.asarray(ds), values=np.asarray(vals), kinds=("rho",) * (n + 1),
                    multiplicity=(1,) * (n + 1), families=tuple(fams))
    return from_radius_graph(g)


def _general_involute(E, rho0, g0, kind, jump, Ra, Rb, ta, tb):
    """The exact involute of E: r = E + g T_E with g' = −1 along E (σ), g → −g where E's tangent
    reverses (a cusp); an :class:`EvoluteInvolute`, and where E has corners a :class:`CorneredInvolute`
    with a circular arc about each corner point.  No log-spiral spline.

    At a corner (E's heading turns by δ, |δ| < π) the taut string turns about the corner point with
    its length kept: the curve turns by δ.  Where δ turns against the curve (sgn δ ≠ sgn R: E turns
    the way the curve does), the string is read reflected there (g → −g, the curve's radius has an
    extremum over the arc, as over a circular span of a log-spiral spline) and the arc turns by δ ∓ π."""
    n = E.n_spans
    reflect = (kind == 1) | ((kind == 2) & (np.sign(jump) != np.sign(Ra[1:])))
    cut = np.flatnonzero(reflect) + 1
    first = np.concatenate([[0], cut]).astype(int)
    ends = np.concatenate([cut, [n]]).astype(int)
    # g at each branch start: g0 at E's start, then reflected at every cut
    c = []
    for a, b in zip(first, ends):
        c.append(g0 + float(E.s[a]))  # g = c_b − σ on the branch
        g_end = c[-1] - float(E.s[b])
        if np.sign(g_end) != np.sign(g0) or g_end == 0:  # the string runs out on this branch
            j = int(a + np.searchsorted(E.s[a + 1:b + 1], c[-1]))
            _runs_out(rho0, min(j, n - 1), c[-1])
        g0 = -g_end
    inv = EvoluteInvolute(E, tuple(c), tuple(map(float, E.s[cut])))
    corners = np.flatnonzero(kind == 2) + 1
    if not corners.size:
        return inv
    arcs = []
    for j in corners:
        b = int(np.searchsorted(E.s[cut], E.s[j], side="left"))  # the branch arriving at the corner
        g_in = c[b] - float(E.s[j])
        g_out = -g_in if reflect[j - 1] else g_in
        rho = float(np.sign(Ra[j]) * abs(g_in))
        head_in = float(tb[j - 1] + (0.5 if g_in / Rb[j - 1] >= 0 else -0.5) * np.pi)
        head_out = float(ta[j] + (0.5 if g_out / Ra[j] >= 0 else -0.5) * np.pi)
        turn = float(_wrap(head_out - head_in))
        if np.sign(turn) != np.sign(rho):  # the arc turns the way the curve does (its radius' sign)
            turn += 2 * np.pi * np.sign(rho)
        arcs.append((float(E.s[j]), tuple(map(float, E.points[j])), rho, head_in, turn))
    return CorneredInvolute(inv, tuple(arcs))


@dataclass(frozen=True, eq=False)
class EvoluteInvolute(_Associated):
    r"""The exact involute of a spline E through its cusps: r(σ) = E(σ) + g(σ) T_E(σ), g = c_b − σ on
    the branch b between cusps (σ: E's arclength).  Its radius is sgn(R_E)|g|, its speed |g|/|R_E|.

    Attributes
    ----------
    spline : Spline
        The evolute E.
    c : tuple of float
        The unwinding constant of each branch.
    cusps : tuple of float
        E's arclength at its cusps (the branch boundaries).
    """

    spline: Spline
    c: tuple
    cusps: tuple = ()
    what = "involute"

    def _g(self, s):
        b = np.searchsorted(np.asarray(self.cusps, float), s, side="right")
        return np.asarray(self.c, float)[b] - s

    def _raw(self, s):
        from .pieces import _HALF_PI, _tangent

        s = np.asarray(s, float)
        p, th, R = self._base(s)
        g = self._g(s)
        pos = p + g[..., None] * _tangent(th)
        head = th + np.where(g / R >= 0, _HALF_PI, -_HALF_PI)
        return pos, head, np.sign(R) * np.abs(g), np.abs(g / R)

    @functools.cached_property
    def _turns(self) -> np.ndarray:
        """Multiples of 2π added on each branch so the tangent angle is continuous through E's cusps."""
        out = [0.0]
        for c in self.cusps:
            eps = 1e-9 * max(1.0, abs(c))
            before = float(self._raw(np.array([c - eps]))[1][0]) + out[-1]
            after = float(self._raw(np.array([c + eps]))[1][0])
            out.append(2 * np.pi * round((before - after) / (2 * np.pi)))
        return np.asarray(out)

    def _terms(self, s):
        pos, head, rad, speed = self._raw(s)
        b = np.searchsorted(np.asarray(self.cusps, float), np.asarray(s, float), side="right")
        return pos, head + self._turns[b], rad, speed

    def _sign_function(self, s):
        return np.abs(self._g(np.asarray(s, float)))  # the string is checked never to run out

    def _cusp_detail(self, s: float) -> str:
        return f"the involute has a cusp at E arclength {s:.6g}, where the unwound string runs out"


class CorneredInvolute(GeometryQueries):
    r"""The exact involute of an evolute E with corners: :class:`EvoluteInvolute` on E's smooth parts
    and, at each corner point C of E, a circular arc about C.

    At a corner E's tangent turns by δ with E's point fixed; the string unwinding from E stays taut
    about C, so the curve turns by δ on a circle of centre C and radius the string's length |g| (its
    centre of curvature stays at C: eq. (14) read at a point of E where E does not advance).

    Parameter ``u``: E's arclength σ on the smooth parts, plus the arcs' lengths before; over an arc
    it is the arc's own arclength (speed 1).

    Attributes
    ----------
    involute : EvoluteInvolute
        The smooth parts, by σ.
    arcs : tuple of (sigma, centre, rho, heading_in, turn)
        E's arclength at each corner, the corner point, the arc's signed radius, the curve's heading
        arriving and the arc's turning (same sign as ``rho``).
    """

    __slots__ = ("involute", "arcs", "_at", "_len", "_shift")
    what = "involute"

    def __init__(self, involute: "EvoluteInvolute", arcs: tuple) -> None:
        self.involute, self.arcs = involute, tuple(arcs)
        self._len = np.array([abs(a[2] * a[4]) for a in self.arcs])
        # u at each arc's start: σ there plus the arcs before
        self._at = np.array([a[0] for a in self.arcs]) + np.concatenate([[0.0], np.cumsum(self._len)[:-1]])
        # headings continuous: each arc starts at the heading arriving (a multiple of 2π added), the part
        # after it continues the arc's end (multiples of 2π added to the involute's own)
        shift, arcs = [0.0], []
        scale = max(1.0, float(involute.spline.length))
        for (sig, c, r, h_in, turn) in self.arcs:
            left = float(self.involute.tangent_angle(np.array([sig - 1e-9 * scale]))[0]) + shift[-1]
            h_in = h_in + 2 * np.pi * round((left - h_in) / (2 * np.pi))
            arcs.append((sig, c, r, h_in, turn))
            right = float(self.involute.tangent_angle(np.array([sig]))[0])
            shift.append(2 * np.pi * round((h_in + turn - right) / (2 * np.pi)))
        self.arcs, self._shift = tuple(arcs), np.asarray(shift)

    # -- the pieces
    def _split(self, u):
        """For each u: the number of arcs fully before it, whether it is on an arc, σ (smooth parts)
        or the arclength along its arc."""
        u = np.asarray(u, float)
        b = np.searchsorted(self._at, u, side="right")  # arcs starting at or before u
        before = np.concatenate([[0.0], np.cumsum(self._len)])
        on = np.zeros(u.shape, bool)
        t = np.zeros(u.shape)
        k = np.maximum(b - 1, 0)
        if len(self._at):
            t = u - self._at[k]
            on = (b > 0) & (t < self._len[k])
        done = np.where(on, k, b)  # arcs wholly before u
        sigma = u - before[done]
        sigma = np.where(on, np.asarray([a[0] for a in self.arcs])[k] if len(self.arcs) else sigma, sigma)
        return on, k, t, sigma, done

    def state(self, u):
        """Position, tangent angle, signed radius and speed du → arclength, at ``u``."""
        u = np.asarray(u, float)
        on, k, t, sigma, done = self._split(u)
        pos, head, rad, speed = self.involute.state(sigma)
        head = head + self._shift[done]
        if np.any(on):
            c = np.array([a[1] for a in self.arcs])[k[on]]
            r = np.array([a[2] for a in self.arcs])[k[on]]
            th = np.array([a[3] for a in self.arcs])[k[on]] + t[on] / r
            pos = np.array(pos, float)
            pos[on] = c + r[:, None] * np.stack([np.sin(th), -np.cos(th)], axis=-1)
            head, rad, speed = np.array(head, float), np.array(rad, float), np.array(speed, float)
            head[on], rad[on], speed[on] = th, r, 1.0
        return pos, head, rad, speed

    def position(self, u) -> np.ndarray:
        return self.state(u)[0]

    def tangent_angle(self, u) -> np.ndarray:
        return self.state(u)[1]

    def radius(self, u) -> np.ndarray:
        return self.state(u)[2]

    def curvature(self, u) -> np.ndarray:
        from symspiral.numeric.projection import safe_curvature

        return safe_curvature(self.radius(u))

    def speed(self, u) -> np.ndarray:
        return self.state(u)[3]

    def curve_state(self, u):
        p, th, r, v = self.state(u)
        from symspiral.numeric.projection import safe_curvature

        return p, th, safe_curvature(r), v

    @property
    def knots(self) -> np.ndarray:
        """E's knots in u, and both ends of every arc."""
        sk = np.asarray(self.involute.spline.s, float)
        before = np.searchsorted(np.array([a[0] for a in self.arcs]), sk, side="right")
        cum = np.concatenate([[0.0], np.cumsum(self._len)])
        u = sk + cum[before]
        return np.unique(np.concatenate([u, self._at, self._at + self._len]))

    @property
    def domain(self) -> tuple:
        return 0.0, float(self.involute.spline.length + np.sum(self._len))

    @property
    def length(self) -> float:
        """Arclength: the smooth parts' (:attr:`EvoluteInvolute.length`) and the arcs'."""
        return float(self.involute.length + np.sum(self._len))

    @property
    def singularities(self) -> tuple:
        """The smooth parts' cusps and self-intersections (in σ; an arc has none of its own)."""
        return self.involute.singularities

    @property
    def regular(self) -> bool:
        return self.involute.regular

    def check(self) -> None:
        self.involute.check()

    def approximate(self, tol: float = 1e-6, **options) -> Spline:
        """A log-spiral spline within ``tol``: each smooth part approximated
        (:meth:`EvoluteInvolute.approximate`), the arcs exact (circular spans), joined with double knots."""
        from .pieces import sub_spline

        E, inv = self.involute.spline, self.involute
        cuts = [0] + [int(np.argmin(np.abs(E.s - a[0]))) for a in self.arcs] + [E.n_spans]
        parts = []
        for m, (a, b) in enumerate(zip(cuts[:-1], cuts[1:])):
            if m:
                sig, _c, r, h_in, turn = self.arcs[m - 1]
                p, th = self.state(np.array([self._at[m - 1], self._at[m - 1] + self._len[m - 1]]))[:2]
                parts.append(Spline(points=p, rho=np.array([r, r]), ds=np.array([abs(r * turn)]), theta=th,
                                    multiplicity=(1, 1), families=("logspiral",)))
            sub = sub_spline(E, a, b) if (a, b) != (0, E.n_spans) else E
            s0 = float(E.s[a])
            inside = [x for x in inv.cusps if E.s[a] < x < E.s[b]]
            b_of = int(np.searchsorted(np.asarray(inv.cusps, float), s0, side="right"))
            c = [float(x) - s0 for x in inv.c[b_of:b_of + len(inside) + 1]]
            part = EvoluteInvolute(sub, tuple(c), tuple(x - s0 for x in inside))
            parts.append(part.approximate(tol, **options))
        from .pieces import join_splines

        return join_splines(parts)


def edit_evolute(E: Spline, j: int, xy, *, allow_crossing: bool = False) -> Spline:
    """``E`` with its knot ``j`` moved to ``xy`` (:func:`with_point` on the branch of E between cusps
    or corners that holds it: the branch's ends and end tangents held, its double knots kept, the
    rest moved as little as the drag allows).  :func:`from_evolute` of the result is the new curve.

    An edit that makes the evolute cross itself (more crossings than ``E`` has, found by
    :func:`~symspiral.curves.evolute.self_crossings` on the sampled evolute) is refused: the drag went
    too far, folding the evolute over itself.  ``allow_crossing=True`` skips that test.

    Raises
    ------
    InputError
        A knot that does not exist, a cusp, corner or end of E (held), a point that is not finite,
        no branch through the moved point, or the edited evolute crosses itself.
    """
    from .pieces import sub_spline

    ell, Ra, Rb, ta, tb, jump, kind = _evolute_spans(E)
    n = E.n_spans
    try:
        j = int(j)
    except (TypeError, ValueError):
        raise InputError(f"edit_evolute: the knot index must be an integer, not {j!r}") from None
    cuts = [0] + [int(c) + 1 for c in np.flatnonzero(kind != 0)] + [n]
    if not 0 <= j <= n:
        raise InputError(f"edit_evolute: knot {j} does not exist (E's knots are numbered 0..{n})")
    if j in cuts:
        what = "an end" if j in (0, n) else ("a cusp" if kind[j - 1] == 1 else "a corner")
        raise InputError(f"edit_evolute: knot {j} is {what} of E and is held; move a knot between them")
    parts = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        branch = sub_spline(E, a, b) if (a, b) != (0, n) else Spline(
            points=E.points, rho=E.rho, ds=E.ds, theta=E.theta, multiplicity=E.multiplicity, families=E.families)
        if a < j < b:
            branch = with_point(branch, j - a, xy)
        parts.append(branch)
    out = _join_branches(parts)
    if not allow_crossing:
        from .evolute import self_crossings

        now = self_crossings(out)
        if now and len(now) > len(self_crossings(E)):
            s1, s2, (x, y) = now[0]
            p = np.asarray(out.points[j], float)
            raise InputError(
                f"edit_evolute: with knot {j} at ({p[0]:.6g}, {p[1]:.6g}) the evolute crosses itself at "
                f"({x:.6g}, {y:.6g}) (its arclengths {s1:.6g} and {s2:.6g}): the edit folds it over itself; "
                f"move the knot back")
    return out


def _join_branches(parts) -> Spline:
    """Branches end to start, each keeping its own start heading at the join (the heading leaving a
    cusp or corner, as :class:`~symspiral.curves.evolute.Evolute` stores it), a double knot there."""
    if len(parts) == 1:
        p = parts[0]
        return Spline(points=p.points, rho=p.rho, ds=p.ds, theta=p.theta, multiplicity=p.multiplicity,
                      families=p.families)
    pts, theta, mult = [parts[0].points], list(parts[0].theta[:-1]), list(parts[0].multiplicity)
    for p in parts[1:]:
        th = np.asarray(p.theta, float)
        th = th + 2 * np.pi * np.round((theta[-1] - th[0]) / (2 * np.pi))
        pts.append(p.points[1:])
        theta.extend(th[:-1])
        mult[-1] = 2
        mult.extend(p.multiplicity[1:])
    theta.append(float(th[-1]))
    return Spline(points=np.concatenate(pts), rho=np.concatenate([p.rho for p in parts]),
                  ds=np.concatenate([p.ds for p in parts]), theta=np.asarray(theta, float),
                  multiplicity=tuple(int(m) for m in mult), families=tuple(f for p in parts for f in p.families))
