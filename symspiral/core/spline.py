"""The :class:`Spline` result: a curvature-continuous chain of segments through the data points.

Span i runs from point p_i at arclength s_i to p_{i+1}, arclength Δs_i, heading θ_i → θ_{i+1},
radius of curvature ρ_{k_i} → ρ_{k_i + 1} (Kuroda et al. 1998, eqs. (3)–(8)).  Evaluation is in
closed form and vectorized: each family's generated curve kernel is called once for all the
arclengths that fall in its spans.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import os
from dataclasses import dataclass, field

import numpy as np

from symspiral.core.constraints import Layout
from symspiral.errors import InputError
from symspiral.hooks import provided
from symspiral.queries import GeometryQueries
from symspiral.validate import SPLINE_FORMAT as FORMAT

__all__ = ["Spline", "FORMAT"]

#: where a bulk builder leaves a deferred field's maker: ``__dict__[DEFERRED + name] = (make, arg)``
DEFERRED = "_deferred_"


class _Deferred:
    """A field that a bulk builder may leave to its first read (``interpolate_many`` leaves the constraint
    records: dicts and lists the garbage collector would otherwise track, thousands at a time).

    A non-data descriptor: a value in the instance's ``__dict__`` (every spline built the usual way) is read as
    it is; without one, ``make, arg = __dict__[DEFERRED + name]`` gives ``make(arg)``, kept in ``__dict__``
    from then on (so every read returns the same object); the class-level read is the default, which is what
    the dataclass takes for the field."""

    def __init__(self, default):
        self.default = default

    def __set_name__(self, owner, name):
        self.name, self.key = name, DEFERRED + name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self.default
        d = obj.__dict__
        spec = d.get(self.key)
        if spec is None:  # none deferred, or another thread made the value since this read began
            return d.get(self.name, self.default)
        # setdefault: where two threads make the value at once, both return (and keep) the first one set
        value = d.setdefault(self.name, spec[0](spec[1]))
        d.pop(self.key, None)
        return value


#: where ``interpolate_many`` leaves the record of a stack's arrays (``__dict__[STACKED]``, shared by the
#: splines of one compiled call) and the spline's row in them (``__dict__[STACKED + "_row"]``, an int)
STACKED = DEFERRED + "stack"
#: the fields such a spline reads from them on first read
STACKED_FIELDS = ("rho", "ds", "theta", "iterations", "residual", "residual_history")
_NO_DEFAULT = object()


class _Stacked:
    """A field that ``interpolate_many`` leaves in its stack's arrays: ``rho``, ``ds``, ``theta`` (row views
    of the stack's unknowns), ``iterations`` and ``residual`` (an int, a float) and ``residual_history`` (a
    tuple of floats), made on the first read by the
    stack record's ``field(name, row)`` and kept in ``__dict__`` (every read returns the same object).

    A non-data descriptor set on the class after the dataclass is made (so the fields keep their place and
    their defaults): a value in the instance's ``__dict__`` (every spline built the usual way) is read
    before it is asked.  Made this way per spline: one object and an int, in place of three array views, two
    numbers and a tuple of floats, for a batch whose splines are mostly never read field by field."""

    def __init__(self, name: str, default=_NO_DEFAULT):
        self.name, self.default = name, default

    def __get__(self, obj, owner=None):
        if obj is not None:
            d = obj.__dict__
            stack = d.get(STACKED)
            if stack is not None:
                # setdefault: where two threads make the value at once, both return (and keep) the first
                return d.setdefault(self.name, stack.field(self.name, d[STACKED + "_row"]))
            if self.name in d:  # made by another thread since this read began
                return d[self.name]
        if self.default is _NO_DEFAULT:
            what = "type object 'Spline'" if obj is None else "'Spline' object"
            raise AttributeError(f"{what} has no attribute '{self.name}'")
        return self.default


@dataclass(frozen=True, eq=False)
class Spline(GeometryQueries):
    """An interpolating spline of curvature-defined segments.

    Attributes
    ----------
    points : ndarray, shape (n+1, 2)
        The data points.
    rho : ndarray, shape (k_n + 1,)
        Signed radii of curvature at the knots (eq. (11); a double knot carries two), positive
        where the curve turns left.
    ds : ndarray, shape (n,)
        Span arclengths Δs_i.
    theta : ndarray, shape (n+1 + corners,)
        Tangent angles at the points, radians, unwrapped along the curve (two at a corner).
    multiplicity : tuple of int
        Knot multiplicities m_i (eq. (4)); 2 means the radius jumps at point i (G1 there).
    families : tuple of str
        Segment family of each span.
    iterations, residual, converged, residual_history
        How the solve went: Newton steps (of the runs ``routes`` names; at most ``maxiter`` from one start, the
        compiled and general routes together), final max scaled residual, whether it met the
        tolerance, and ‖f‖∞ at the start of each Newton run and after each of its steps (the runs of
        ``routes`` in order: ``iterations + 1`` entries for one run, one more for each further run).
    constraints : tuple of dict
        The constraint rows of the solved system as plain data
        (:func:`symspiral.core.constraints.row_to_dict`), so that the equations can be rebuilt
        (``symspiral.verify``); empty for splines read from files that predate them.
    kappa : ndarray, shape (k_n + 1,), optional
        Signed curvatures at the knots, exact where the knot's unknown is a curvature (next to a
        clothoid span, where ``rho`` may be infinite); None when every knot's unknown is a radius.
    free_points : tuple of int
        Indices into ``points`` of the inner knots of multi-segment spans (solved, not data).
    tangent_multiplicity : tuple of int
        2 at a corner point (``theta`` then holds two angles there, ending and starting a span);
        empty when there is no corner.
    closed : bool
        A closed contour: the last point is the first again, and arclength wraps around.
    lines : tuple of int
        The straight spans (zero curvature throughout).
    routes : tuple of (str, int)
        The Newton runs of a solve that took more than one, in order, with the steps of each:
        ``(("compiled", 3), ("general", 1))`` where the compiled engine stopped short of convergence
        and the general Newton went on from its iterate (``"general: fresh cap"`` where the engine's
        run had stalled, so that its iterate took the whole cap again); ``"general: own start"``,
        ``"general: circle start"``, ``"general: pinned tangents"``, ``"continuation"`` for the general
        path's other starts, a ``"clothoid: "`` prefix for ``kind="auto"``'s all-clothoid solve: the
        runs on the path to the result (a fallback from another start that failed as well is not
        listed); a converged clothoid spline that looped, solved again from another start, lists its
        runs and then ``"unlooped: own start"`` (the minimal G1 clothoids) or ``"unlooped: hairpin
        start"`` (the circles' tangents at the looping spans' points).  The compiled engine's own
        second starts inside one call (the not-a-knot ends' start, then the cubic's; the G1 clothoids
        after the cubic's) are not listed: its interface returns one run.  Empty for a solve of one
        run; in JSON ``"routes": [[name, steps], ...]``, left out when empty (a file without it reads
        as one run).
    """

    points: np.ndarray
    rho: np.ndarray
    ds: np.ndarray
    theta: np.ndarray
    multiplicity: tuple
    families: tuple
    iterations: int = 0
    residual: float = 0.0
    converged: bool = True
    residual_history: tuple = field(default=())
    constraints: tuple = _Deferred(())  # a plain default () for every spline built the usual way
    kappa: np.ndarray | None = None
    free_points: tuple = ()
    tangent_multiplicity: tuple = ()
    closed: bool = False
    lines: tuple = ()
    routes: tuple = ()

    def __getstate__(self) -> dict:
        """The fields for pickling and copying, deferred ones made first (the state holds plain values)."""
        d = self.__dict__
        if STACKED in d:  # a batch's spline: its fields read from the stack's arrays
            for name in STACKED_FIELDS:
                getattr(self, name)
        for key in [k for k in list(d) if k.startswith(DEFERRED)]:  # list(d): a snapshot (another thread may
            # make a deferred field meanwhile, which changes d)
            if key not in (STACKED, STACKED + "_row"):
                getattr(self, key[len(DEFERRED):])
        state = {k: v for k, v in d.items() if not k.startswith(DEFERRED)}
        for name in self.__dataclass_fields__:  # a batch's spline reads constant defaults from the class
            if name not in state:
                state[name] = getattr(self, name)
        return state

    @functools.cached_property
    def warnings(self) -> tuple:
        """Messages about spans that loop (:func:`symspiral.diagnostics.loop_warnings`); empty when fair."""
        from symspiral.diagnostics import loop_warnings

        return tuple(loop_warnings(self))

    # ------------------------------------------------------------------ structure
    @property
    def n_spans(self) -> int:
        return len(self.ds)

    @property
    def layout(self) -> Layout:
        return Layout.for_families(tuple(self.multiplicity), self.families, self.free_points,
                                   self.tangent_multiplicity, self.closed)

    @property
    def data_points(self) -> np.ndarray:
        """The data points (``points`` without the inner knots of multi-segment spans)."""
        keep = np.ones(len(self.points), bool)
        keep[list(self.free_points)] = False
        return self.points[keep]

    @property
    def knot_values(self) -> np.ndarray:
        """The knot unknowns of eq. (11): radii, or curvatures at knots touching a clothoid span."""
        lay = self.layout
        kinds = np.where(lay.is_kappa, "kappa", "rho")
        if self.kappa is None:
            return np.asarray(self.rho, float).copy()
        return np.where(kinds == "kappa", self.kappa, self.rho)

    def span_end_values(self):
        """Each span's end values in its family's terms (radii or curvatures), two arrays (n,)."""
        from symspiral.families import curvature_mask

        ia, ib = self.layout.span_radii()
        kap = self.kappa if self.kappa is not None else 1.0 / np.asarray(self.rho, float)
        curv = curvature_mask(self.families)
        a = np.where(curv, kap[ia], self.rho[ia])
        b = np.where(curv, kap[ib], self.rho[ib])
        return a, b

    @property
    def s(self) -> np.ndarray:
        """Arclength at each data point, shape (n+1,)."""
        return np.concatenate([[0.0], np.cumsum(self.ds)])

    @property
    def length(self) -> float:
        return float(np.sum(self.ds))

    def span_thetas(self):
        """Start and end tangent angle of each span, two arrays of shape (n,)."""
        if not self.tangent_multiplicity:
            return self.theta[:-1], self.theta[1:]
        ta, tb = self.layout.span_thetas()
        off = self.layout.K + 1 + self.n_spans
        return self.theta[ta - off], self.theta[tb - off]

    @property
    def corners(self) -> tuple:
        """Indices into ``points`` of the corner points (where the tangent jumps); on a closed contour
        point 0 is one when the seam is a corner (:attr:`seam`)."""
        out = tuple(i for i, t in enumerate(self.tangent_multiplicity) if t == 2)
        if self.closed and self.seam == "corner":
            out = (0,) + out
        return out

    @functools.cached_property
    def seam(self) -> str | None:
        """How a closed contour joins at point 0 = point n: ``"g2"``, ``"g1"`` (the curvature jumps)
        or ``"corner"`` (the tangent jumps); None for an open spline.

        From the recorded seam rows (kinds ``seam_tangent`` and ``seam_radius``/``seam_curvature``/
        ``seam_mixed``) of a solved spline; for one without a solve record (a split, reversed or
        associated curve) from the geometry, to 1e-9 relative."""
        if not self.closed:
            return None
        kinds = {c.get("kind") for c in self.constraints}
        if self.constraints:
            tangent = "seam_tangent" in kinds
            radius = bool(kinds & {"seam_radius", "seam_curvature", "seam_mixed"})
        else:  # no solve record: from the geometry
            ta, tb = self.span_thetas()
            turn = float(tb[-1] - ta[0])
            tangent = abs(turn - 2 * np.pi * round(turn / (2 * np.pi))) <= 1e-9
            a, b = self.span_end_values()
            from symspiral.families import curvature_mask

            curv = curvature_mask(self.families)
            with np.errstate(divide="ignore"):
                k0 = a[0] if curv[0] else 1.0 / a[0]
                k1 = b[-1] if curv[-1] else 1.0 / b[-1]
                big = float(np.max(np.abs(np.where(curv, a, 1.0 / a))))
            radius = abs(k1 - k0) <= 1e-9 * max(abs(k0), abs(k1), big, 1e-300)
        return "corner" if not tangent else ("g2" if radius else "g1")

    def span_radii(self):
        """Start and end radius of each span, two arrays of shape (n,)."""
        ia, ib = self.layout.span_radii()
        return self.rho[ia], self.rho[ib]

    def segment_records(self) -> list[dict]:
        """``{"span": i, "family": name, **parameters}`` for each span (the JSON's ``segments``)."""
        from symspiral.families import get_family

        out = []
        for i, key in enumerate(self.families):
            fam = get_family(key)
            rec = {"span": i, "family": fam.name, **fam.param_dict}
            if fam.profile:  # declared from text: the text rebuilds it
                rec.update(end_values=fam.end_values, profile=fam.profile,
                           **({"positive_only": True} if fam.positive_only else {}),
                           **({"span_params": list(fam.span_params)} if fam.span_params else {}))
            out.append(rec)
        return out

    @property
    def segments(self) -> list[dict]:
        """One record per span: family name and parameters, arclength, end radii, curvatures, tangents."""
        ra, rb = self.span_radii()
        with np.errstate(divide="ignore"):
            kap = self.kappa if self.kappa is not None else 1.0 / np.asarray(self.rho, float)
        lay = self.layout
        ia, ib = lay.span_radii()
        ta, tb = self.span_thetas()
        recs = self.segment_records()
        for i, r in enumerate(recs):
            r.update(length=float(self.ds[i]), rho_a=float(ra[i]), rho_b=float(rb[i]),
                     kappa_a=float(kap[ia[i]]), kappa_b=float(kap[ib[i]]),
                     theta_a=float(ta[i]), theta_b=float(tb[i]))
        return recs

    # ------------------------------------------------------------------ evaluation
    def _locate(self, s):
        s = _arclengths(s, float(self.s[-1]), self.closed)
        knots = self.s
        if self.closed:  # arclength wraps around a closed contour (of length knots[-1], the running sum)
            L = knots[-1]
            s = np.where((s >= 0) & (s <= L * (1 + 1e-14)), s, np.mod(s, L))  # L itself: the end, not 0
        i = np.clip(np.searchsorted(knots, s, side="right") - 1, 0, self.n_spans - 1)
        t = np.clip((s - knots[i]) / self.ds[i], 0.0, 1.0)
        return i, t

    def _eval(self, s, with_curvature: bool = False, positions: bool = True):
        """x, y, heading, radius at arclengths ``s`` (and curvature, finite through an inflection);
        ``positions`` False: x and y left NaN (a quadrature family's chord integrals skipped)."""
        from symspiral.codegen.kernels import kernel_groups

        i, t = self._locate(s)
        ra, rb = self.span_end_values()
        theta_a = self.span_thetas()[0]
        groups, group = kernel_groups(self.families)  # members of a family with span parameters: one group
        gi = group[i]
        x = np.empty(i.shape)
        y = np.empty(i.shape)
        head = np.empty(i.shape)
        rad = np.empty(i.shape)
        curv = np.empty(i.shape)
        for g, (kern, values) in enumerate(groups):
            sel = gi == g if len(groups) > 1 else np.ones(i.shape, bool)
            if not np.any(sel):
                continue
            j = i[sel]
            out = kern.curve(t[sel], ra[j], rb[j], self.ds[j], *(() if values is None else values[:, j]),
                             positions=positions)
            th = theta_a[j]
            if positions:
                c, sn = np.cos(th), np.sin(th)
                x[sel] = self.points[j, 0] + c * out["x"] - sn * out["y"]
                y[sel] = self.points[j, 1] + sn * out["x"] + c * out["y"]
            else:
                x[sel] = y[sel] = np.nan
            head[sel] = th + out["heading"]
            rad[sel] = out["radius"]
            curv[sel] = out["curvature"]
        if with_curvature:
            return x, y, head, rad, curv
        return x, y, head, rad

    def position(self, s) -> np.ndarray:
        """Points at arclengths ``s`` in [0, length] (wrapping round a closed contour), shape
        ``s.shape + (2,)``; an arclength outside, NaN or not a number is an InputError."""
        x, y, _, _ = self._eval(s)
        return np.stack([x, y], axis=-1)

    def tangent_angle(self, s) -> np.ndarray:
        """Tangent angle θ(s), unwrapped (eq. (6))."""
        return self._eval(s, positions=False)[2]

    def radius(self, s) -> np.ndarray:
        """Signed radius of curvature ρ(s), piecewise linear for log spirals."""
        return self._eval(s, positions=False)[3]

    def curvature(self, s) -> np.ndarray:
        """Signed curvature κ(s) = 1/ρ(s), positive turning left (finite through an inflection)."""
        return self._eval(s, with_curvature=True, positions=False)[4]

    @property
    def knots(self) -> np.ndarray:
        """Break points of the parameter (the curve protocol's name for :attr:`s`)."""
        return self.s

    def curve_state(self, s):
        """Points, tangent angle, curvature and speed (1) at arclengths ``s`` (m,), in one kernel pass."""
        x, y, th, _, k = self._eval(np.asarray(s, float), with_curvature=True)
        return np.stack([x, y], axis=-1), th, k, np.ones_like(th)

    def sample(self, num: int = 64):
        """``num`` points per span (plus the end): arclengths ``s`` and points, shapes (M,), (M, 2)."""
        frac = np.arange(num) / num
        s = np.concatenate([(self.s[:-1, None] + frac * self.ds[:, None]).ravel(), [self.length]])
        return s, self.position(s)

    def centres_of_curvature(self, s=None) -> np.ndarray:
        """Evolute points r(s) + ρ(s) n(s) (eq. (14)); by default at the data points."""
        s = self.s if s is None else np.asarray(s, float)
        x, y, th, r = self._eval(s)
        return np.stack([x - r * np.sin(th), y + r * np.cos(th)], axis=-1)

    # ------------------------------------------------------------------ geometry (symspiral.curves.geometry;
    # derivative, project, bounding_box and intersections come from GeometryQueries).  These methods, the
    # design edits, the plot and the associated curves live in the layers above core: they are called
    # through symspiral.hooks, where curves/provided.py and plot.py register them
    def split(self, s: float):
        """Two splines cut exactly at arclength ``s`` (a closed spline: one open spline starting at
        ``s``): :func:`symspiral.curves.geometry.split`."""
        return provided("split")(self, s)

    def reverse(self) -> "Spline":
        """The same curve run backwards (exact): :func:`symspiral.curves.geometry.reverse`."""
        return provided("reverse")(self)

    def transformed(self, matrix) -> "Spline":
        """The spline under a similarity (2×3 or 3×3 matrix), exact: :func:`symspiral.curves.geometry.transformed`."""
        return provided("transformed")(self, matrix)

    # ------------------------------------------------------------------ design (symspiral.curves.design)
    def radius_graph(self):
        """The radius-of-curvature graph with its start point and tangent: :func:`symspiral.curves.design.radius_graph`."""
        return provided("radius_graph")(self)

    def with_radius(self, i: int, rho: float, hold: str = "ends") -> "Spline":
        """Knot ``i`` of the radius graph at radius ``rho``, the ends held (minimum-norm Newton) or
        integrated forward (``hold="start"``): :func:`symspiral.curves.design.with_radius`."""
        return provided("with_radius")(self, i, rho, hold)

    def with_length(self, i: int, ds: float, hold: str = "ends") -> "Spline":
        """Span ``i`` of arclength ``ds``: :func:`symspiral.curves.design.with_length`."""
        return provided("with_length")(self, i, ds, hold)

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict:
        """Plain-data form (the JSON of ``symspiral solve``)."""
        return {
            "format": FORMAT,
            "points": self.points.tolist(),
            "multiplicity": [int(m) for m in self.multiplicity],
            "rho": [float(r) if np.isfinite(r) else None for r in self.rho],
            **({"kappa": np.asarray(self.kappa, float).tolist()} if self.kappa is not None else {}),
            "ds": self.ds.tolist(),
            "theta": self.theta.tolist(),
            "segments": self.segment_records(),
            **({"free_points": [int(i) for i in self.free_points]} if self.free_points else {}),
            **({"closed": True} if self.closed else {}),
            **({"tangent_multiplicity": [int(t) for t in self.tangent_multiplicity]}
               if self.tangent_multiplicity else {}),
            **({"lines": [int(i) for i in self.lines]} if self.lines else {}),
            "s": self.s.tolist(),
            "length": self.length,
            "iterations": int(self.iterations),
            "residual": float(self.residual),
            "converged": bool(self.converged),
            "residual_history": [float(r) for r in self.residual_history],
            "constraints": [dict(c) for c in self.constraints],
            **({"routes": [[str(a), int(k)] for a, k in self.routes]} if self.routes else {}),
        }

    def to_json(self, path: str | os.PathLike | None = None, indent: int | None = None) -> str:
        """JSON text; written atomically to ``path`` when given.  Floats round-trip exactly."""
        text = json.dumps(self.to_dict(), indent=indent) + "\n"
        if path is not None:
            from symspiral.files import write_atomic

            write_atomic(path, text)
        return text

    @classmethod
    def from_dict(cls, d: dict) -> "Spline":
        """A spline from its plain-data form; every field is checked (:func:`symspiral.validate.spline_fields`)."""
        from symspiral.validate import spline_fields

        return cls(**spline_fields(d))

    @classmethod
    def from_json(cls, source: str | os.PathLike) -> "Spline":
        """Read a spline from JSON text or from a file path (UTF-8, strict JSON)."""
        from symspiral.files import read_text
        from symspiral.validate import load_json

        text = source if isinstance(source, str) and source.lstrip("\ufeff").lstrip().startswith("{") else None
        if text is None:
            text = read_text(os.fspath(source))
        return cls.from_dict(load_json(text, "spline JSON" if text is source else os.fspath(source)))

    # ------------------------------------------------------------------ plotting
    def plot(self, axes=None, *, evolute: bool = True, title: str | None = None, num: int = 64):
        """The paper's layout: curve with data points above, radius of curvature against arclength below.

        Data points are white circles, centres of curvature at the points small black dots, knots
        ticked on the arclength axis and labelled to two decimals (Kuroda et al. 1998, sec. 4).
        Returns the figure.
        """
        return provided("plot_spline")(self, axes=axes, evolute=evolute, title=title, num=num)

    # ------------------------------------------------------------------ associated curves (sec. 5)
    def evolute(self):
        """The exact evolute, a log-spiral spline (eq. (14)): :func:`symspiral.curves.associated.evolute`."""
        return provided("evolute")(self)

    def involute(self, c="eq18"):
        """The exact involute of eq. (15): :func:`symspiral.curves.associated.involute`."""
        return provided("involute")(self, c)

    def offset(self, w: float):
        """The exact offset of eq. (16) at signed distance w: :func:`symspiral.curves.associated.offset`."""
        return provided("offset")(self, w)


# a batch's splines read these from their stack's arrays (_Stacked); set after the dataclass is made, which
# keeps their order, their defaults and the class-level defaults it reads
_STACKED_DEFAULTS = {f.name: f.default for f in dataclasses.fields(Spline) if f.default is not dataclasses.MISSING}
for _name in STACKED_FIELDS:
    setattr(Spline, _name, _Stacked(_name, _STACKED_DEFAULTS.get(_name, _NO_DEFAULT)))
del _name

#: arclengths this far (relative to the length) outside [0, length] are rounding, clamped to the ends
_S_SLACK = 1e-9
_INF = float("inf")


def _arclengths(s, length: float, closed: bool) -> np.ndarray:
    """``s`` as a float array of arclengths on a curve of ``length``: numbers only (no strings or
    booleans), finite, and in [0, length] up to rounding unless the curve is closed (then any finite
    arclength wraps round)."""
    if type(s) is float and ((closed and abs(s) < _INF) or -_S_SLACK * length <= s <= length * (1 + _S_SLACK)):
        return np.asarray(s)  # one plain float on the curve (NaN fails the comparison)
    if not (isinstance(s, np.ndarray) and s.dtype.kind == "f") and not type(s) is float:
        from symspiral.validate import real_array

        s = real_array(s, "arclength s")
    s = np.asarray(s, dtype=float)
    if s.size and not (np.isfinite(s).all() and (closed or (s.min() >= -_S_SLACK * length
                                                             and s.max() <= length * (1 + _S_SLACK)))):
        bad = s[~np.isfinite(s)] if not np.isfinite(s).all() else s[(s < 0) | (s > length)]
        raise InputError(f"arclength s = {float(bad.flat[0]):.6g} is not on the curve: give s in [0, {length:.6g}] "
                         f"(the curve's length)")
    return s
