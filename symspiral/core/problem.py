"""``build_problem``: data points and options -> :class:`Problem` (Kuroda et al. 1998, secs. 3.1–3.2).

A problem is everything the solver needs and nothing it has to guess: the layout of the unknowns
u = (ρ_0…ρ_{k_n}, Δs_0…Δs_{n−1}, θ_0…θ_n) of eq. (11) (curvatures where a clothoid span touches a
knot), the span families, the constraint rows, the start vector from the cubic C² interpolant,
and the frame the solve runs in.

**Frame.** A geometric construction has no preferred position or size, but floating point does:
the data are divided by a power of two near their extent before anything else (so the division is
exact and the same data at any scale give the same solve frame up to the rounding of the input), and
the solution is mapped back exactly — radii and lengths times the scale, curvatures divided by it,
angles unchanged.  They are not shifted: ``p − centre`` would round every point by up to
``ε |p − centre|``, far more than the differences ``p_{i+1} − p_i`` the equations use carry, and the
stored solution would solve the equations of other points than the data (:mod:`symspiral.verify`
judges the data's own); ``Frame.centre`` stays (zero) for the free points' mapping.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from symspiral.core.constraints import (Curvature, EqualLength, Equation, Layout, Merge, Radius, Tangent, as_constraint,
                                        resolve)
from ..errors import InputError
from ..families import curvature_mask, get_family
from ..numeric.cubic import cubic_interpolant
from .start import (circle_end_tangents, clothoid_g1_start, cubic_start, end_sides_ok, end_tangent_side_check,
                    two_point_start)
from .system import Block, System, _units

__all__ = ["Frame", "Problem", "build_problem", "check_points", "turning_direction", "span_families",
           "span_turning"]

TWO_PI = 2.0 * np.pi
_SEGMENTS_MAX = 64  # segments per span: more is no use for a fair curve and costs memory


# ----------------------------------------------------------------------------- points
def check_points(points, closed: bool = False) -> np.ndarray:
    """Validate data points: an (n+1, 2) finite real array, n ≥ 1, no consecutive duplicates.

    Two consecutive points coincide when they are closer than the rounding of the coordinates
    allows to tell apart (relative to the data's extent and to their distance from the origin).
    On a closed contour the last point may repeat the first (it is dropped: the contour closes by
    itself), and the last and the first point are consecutive too.
    """
    from ..validate import real_array  # the one strict reader of numeric input

    p = real_array(points, "points")
    if p.ndim != 2 or p.shape[1] != 2:
        raise InputError(f"points must be an (n+1, 2) array of (x, y); got shape {p.shape}")
    if len(p) < 2:
        raise InputError(f"need at least 2 points, got {len(p)}")
    bad = np.flatnonzero(~np.all(np.isfinite(p), axis=1))
    if len(bad):
        raise InputError(f"point {bad[0]} is not finite: {p[bad[0]].tolist()}")
    if closed:
        if len(p) > 1 and np.array_equal(p[0], p[-1]):
            p = p[:-1]
        if len(p) < 3:
            raise InputError(f"a closed contour needs at least 3 distinct points, got {len(p)}")
        q = check_points(np.vstack([p, p[:1]]))
        return q[:-1]
    check_magnitude(p)
    lo, hi = p.min(axis=0), p.max(axis=0)
    extent = float(np.max(hi / 2 - lo / 2)) * 2
    d = np.hypot(*np.diff(p, axis=0).T)
    mag = np.maximum(np.abs(p[:-1]).max(axis=1), np.abs(p[1:]).max(axis=1))
    same = (d <= 8 * np.finfo(float).eps * mag) | (d == 0)  # equal to the rounding of the coordinates
    dup = np.flatnonzero(same | (d <= 1e-14 * extent))
    if len(dup):
        i = int(dup[0])
        if same[i]:
            raise InputError(f"points {i} and {i + 1} coincide ({p[i].tolist()}): remove the duplicate")
        far = int(np.argmax(np.abs(p - np.median(p, axis=0)).max(axis=1)))
        raise InputError(f"points {i} and {i + 1} are {d[i]:.3g} apart, {d[i] / extent:.1e} of the data's extent "
                         f"{extent:.3g}: too close to solve at that scale in double precision (is point {far}, "
                         f"{p[far].tolist()}, mistyped?)")
    return p


#: largest coordinate accepted (2**1000 ≈ 1.07e301): the solve runs in a frame scaled to the data, and
#: lengths and radii mapped back from it, several times the data's extent, stay finite doubles
MAX_COORDINATE = 2.0**1000


def check_magnitude(p: np.ndarray, what: str = "point") -> None:
    """InputError naming the first point with a coordinate beyond :data:`MAX_COORDINATE` in size."""
    big = np.flatnonzero(np.abs(p).max(axis=1) > MAX_COORDINATE)
    if len(big):
        i = int(big[0])
        raise InputError(f"{what} {i} has a coordinate of {np.abs(p[i]).max():.3g}, beyond the {MAX_COORDINATE:.2g} "
                         f"the solve handles: scale the data down")


def _interior_sines(p):
    d = np.diff(p, axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    return cross / (np.hypot(*d[:-1].T) * np.hypot(*d[1:].T))


def turning_direction(p: np.ndarray, rel_tol: float = 1e-10) -> int:
    """+1 if the data turn left (counter-clockwise) at every interior point, −1 if right.

    Raises InputError naming the points for collinear data and the span for a change of turning
    direction (a log spiral has no inflection: that span needs a clothoid).
    """
    sine = _interior_sines(p)
    flat = np.flatnonzero(np.abs(sine) <= rel_tol)
    if len(flat) == len(sine):
        raise InputError("the points are collinear: no spiral passes through them (kind='auto' makes them "
                         "straight spans, kind='clothoid' a clothoid spline)")
    if len(flat):
        i = int(flat[0]) + 1
        raise InputError(
            f"points {i - 1}, {i} and {i + 1} are collinear: a spiral without inflection cannot pass "
            f"through them (move point {i}, or split the data there)"
        )
    sign = np.sign(sine)
    change = np.flatnonzero(sign[1:] != sign[:-1])
    if len(change):
        i = int(change[0]) + 1  # turning differs at points i and i+1: inflection in span i
        raise InputError(
            f"the data's turning direction changes between points {i} and {i + 1}: span {i} needs an "
            f"inflection, which a log spiral or log-aesthetic span cannot have (a clothoid span is needed "
            f"there: kind='auto', kind='clothoid' or span_kinds={{{i}: 'clothoid'}})"
        )
    return int(sign[0])


def inflecting_spans(sines: np.ndarray, closed: bool = False) -> np.ndarray:
    """Which spans need a clothoid (``kind="auto"``'s rule; Kuroda et al. 1998, sec. 6.1): those whose end
    points turn in opposite directions or not at all, from the turning sines at points 1..n-1 (open; the
    ends have none) or at every point 0..n-1 (closed, span i from point i to i + 1 mod n)."""
    sg = np.sign(np.where(np.abs(sines) <= 1e-10, 0.0, sines))
    if closed:
        a, b = sg, np.roll(sg, -1)
    else:
        a = np.concatenate([[np.nan], sg])  # sign at each span's start point (nan: an end)
        b = np.concatenate([sg, [np.nan]])
    return (a == 0) | (b == 0) | (np.isfinite(a) & np.isfinite(b) & (a != b))


def span_families(p: np.ndarray, kind: str = "logspiral", *, alpha=None, span_kinds=None) -> tuple:
    """Family key of each span: ``kind`` everywhere, ``"auto"`` (clothoids where the data's turning
    direction changes sign, log spirals elsewhere), then the ``span_kinds`` overrides."""
    n = len(p) - 1
    if not isinstance(kind, str):
        raise InputError(f"kind must be a family name such as 'logspiral', 'clothoid', 'lac:2' or 'auto', "
                         f"not {kind!r}")
    if kind == "auto":
        if n >= 3:
            keys = np.where(inflecting_spans(_interior_sines(p)), get_family("clothoid").key,
                            get_family("logspiral").key).tolist()
        else:
            keys = [get_family("logspiral").key] * n
    else:
        if kind == "lac" or (alpha is not None and str(kind).startswith("lac")):
            if alpha is None:
                raise InputError("kind='lac' needs its LCG slope: pass alpha=... (or kind='lac:ALPHA')")
            key = get_family("lac", alpha=_number(alpha, "alpha")).key
        else:
            key = get_family(kind).key
        keys = [key] * n
    for i, f in _mapping(span_kinds, "span_kinds").items():
        i = _index(i, "span_kinds")
        if not 0 <= i < n:
            raise InputError(f"span_kinds: span {i} does not exist (spans are 0..{n - 1})")
        if f == "auto":
            raise InputError("span_kinds: 'auto' is for the whole spline (kind='auto'), not one span")
        if not isinstance(f, str):
            raise InputError(f"span_kinds: the family of span {i} must be a name, not {f!r}")
        keys[i] = get_family(f, **({"alpha": alpha} if f == "lac" and alpha is not None else {})).key
    return tuple(keys)


def span_turning(p: np.ndarray, radius_span) -> np.ndarray:
    """Turning sign (+1 left, −1 right) each radius-family span must keep; 0 for clothoid spans.

    Raises InputError naming the points for collinear data and the span for a change of turning
    direction inside a span that cannot inflect.
    """
    radius_span = np.asarray(radius_span, bool)
    n = len(p) - 1
    if radius_span.all():
        return np.full(n, float(turning_direction(p)))
    sine = _interior_sines(p)
    out = np.zeros(n)
    for i in np.flatnonzero(radius_span):
        pts = [j for j in (i, i + 1) if 1 <= j <= n - 1]
        for j in pts:
            if abs(sine[j - 1]) <= 1e-10:
                raise InputError(
                    f"points {j - 1}, {j} and {j + 1} are collinear: span {i} cannot pass through them "
                    f"without an inflection (make it a clothoid span)"
                )
        signs = {float(np.sign(sine[j - 1])) for j in pts}
        if len(signs) > 1:
            raise InputError(
                f"the data's turning direction changes between points {i} and {i + 1}: span {i} needs an "
                f"inflection, which a log spiral or log-aesthetic span cannot have (a clothoid span is needed "
            f"there: kind='auto', kind='clothoid' or span_kinds={{{i}: 'clothoid'}})"
            )
        out[i] = signs.pop() if signs else 0.0
    return out


# ----------------------------------------------------------------------------- option values
def _number(v, what: str, *, positive: bool = False) -> float:
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise InputError(f"{what} must be a number, not {v!r}")
    try:
        x = float(v)
    except OverflowError:
        raise InputError(f"{what} is too large: {v!r}") from None
    if not math.isfinite(x):
        raise InputError(f"{what} must be finite, not {x}")
    if positive and not x > 0:
        raise InputError(f"{what} must be positive, not {x}")
    return x


def _index(i, what: str) -> int:
    if isinstance(i, (bool, np.bool_)) or not isinstance(i, (int, np.integer)):
        raise InputError(f"{what}: {i!r} is not a point or span index (an integer)")
    return int(i)


def _mapping(m, what: str) -> Mapping:
    if m is None:
        return {}
    if not isinstance(m, Mapping):
        raise InputError(f"{what} must be a mapping {{index: value}}, not {type(m).__name__}")
    return m


def _positive_int(v, what: str, cap: int | None = None) -> int:
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)) or int(v) < 1:
        raise InputError(f"{what} must be a positive integer, not {v!r}")
    if cap is not None and int(v) > cap:
        raise InputError(f"{what} = {v} is more than this toolkit allows ({cap})")
    return int(v)


def _drop_repeated_entry(points, point_types, multiplicity):
    """A closed contour given with its first point repeated at the end: per-point lists one entry
    longer lose that last entry too (it must say what the first says)."""
    try:
        p = np.asarray(points, float)
        repeated = p.ndim == 2 and len(p) > 1 and np.array_equal(p[0], p[-1])
    except (TypeError, ValueError):
        return point_types, multiplicity
    if not repeated:
        return point_types, multiplicity
    out = []
    for what, v in (("point_types", point_types), ("multiplicity", multiplicity)):
        if v is not None and not isinstance(v, (str, bytes, Mapping)) and hasattr(v, "__len__") and len(v) == len(p):
            v = list(v)
            if v[-1] != v[0]:
                raise InputError(f"{what}: the last point repeats the first, so its entry must too "
                                 f"({v[-1]!r} against {v[0]!r})")
            v = v[:-1]
        out.append(v)
    return tuple(out)


def _nonempty(seq, what: str) -> bool:
    if isinstance(seq, (str, bytes)) or not hasattr(seq, "__len__"):
        raise InputError(f"{what} must be a list of span indices, not {seq!r}")
    return len(seq) > 0


def _all_g2(point_types, n_points: int) -> bool:
    """No point types, or only ``"g2"`` ones, one per point (the plain system; given, they still stop
    ``kind="auto"`` from inferring straight spans)."""
    if point_types is None:
        return True
    if isinstance(point_types, (str, bytes, Mapping)) or not hasattr(point_types, "__len__") or \
            len(point_types) != n_points:
        return False  # the typed path reads mappings and names what is wrong
    try:
        return all(isinstance(t, str) and t.lower() == "g2" for t in point_types)
    except TypeError:
        return False


def _has_straight_runs(p) -> bool:
    """Whether ``kind="auto"`` sees straight parts in open data (:func:`topology.collinear_runs`)."""
    if len(p) < 3:
        return False
    from .topology import collinear_runs, point_sines

    sine = point_sines(p, False)
    if not np.any(np.abs(sine[1:-1]) <= 1e-10):
        return False
    return bool(collinear_runs(sine, False, np.zeros(len(p), bool)))


def _typed(data, frame, opts):
    """A closed contour, point types or straight spans: :func:`symspiral.core.topology.build_typed`."""
    from .topology import build_typed

    closed, end_tangents = bool(opts.closed), opts.end_tangents
    k_seg = _positive_int(opts.segments_per_span, "segments_per_span", _SEGMENTS_MAX)
    release = opts.release
    if isinstance(release, (str, bytes)) or not hasattr(release, "__iter__"):
        raise InputError(f"release must be a list of span indices, not {release!r}")
    release = {_index(i, "release") for i in release}
    if release and k_seg == 1:
        raise InputError("release= frees the merge of a span's segments: it needs segments_per_span >= 2")
    clamp = None
    if not isinstance(end_tangents, str):
        if closed:
            raise InputError("a closed contour has no end tangents: use end_tangents='cubic' or 'free', or "
                             "tangents={point: angle}")
        a0, a1 = end_tangents
        clamp = (_number(a0, "end_tangents[0]"), _number(a1, "end_tangents[1]"))
        end_tangents = "given"
    elif end_tangents == "not-a-knot":
        end_tangents = "cubic"  # closed contours, point types, straight spans: each piece cubic's tangents
    elif end_tangents not in ("cubic", "free"):
        raise InputError(f"end_tangents must be 'not-a-knot', 'cubic', 'free' or two angles, not {end_tangents!r}")
    N = len(data)
    user = _user_constraints(opts.tangents, opts.radii, opts.curvatures, opts.merge, N if closed else N - 1)
    constraints = opts.constraints
    if isinstance(constraints, (str, bytes)) or not hasattr(constraints, "__iter__"):
        constraints = [constraints]
    extra = [as_constraint(c) for c in constraints]

    def user_rows_of(layout, qpt):
        def pt(i):
            i = int(i) % N if -N <= int(i) < N else int(i)
            if not 0 <= i < N:
                raise InputError(f"point {i} does not exist (points are 0..{N - 1})")
            return int(qpt[i])

        out = []
        for c in user:
            if isinstance(c, Tangent):
                out.append(Tangent(pt(c.point), c.angle, c.side))
            elif isinstance(c, Radius):
                out.append(Radius(pt(c.point), c.radius, c.side))
            elif isinstance(c, Curvature):
                out.append(Curvature(pt(c.point), c.curvature, c.side))
            elif isinstance(c, Merge):
                if not 0 <= c.span < len(qpt) - 2 or qpt[c.span + 1] - qpt[c.span] != 1:
                    raise InputError(f"merge {c.span}: spans {c.span} and {c.span + 1} must both exist and be "
                                     f"single segments")
                out.append(Merge(int(qpt[c.span])))
        return out + extra

    return build_typed(data, frame, closed=closed, point_types=opts.point_types, lines=opts.lines, kind=opts.kind,
                       alpha=opts.alpha, span_kinds=opts.span_kinds, end_tangents=end_tangents, clamp=clamp,
                       multiplicity=opts.multiplicity, user_rows_of=user_rows_of, formulation=opts.formulation,
                       make_problem=Problem, span_families=span_families,
                       segments=k_seg, release=release)


# ----------------------------------------------------------------------------- frame and problem
@dataclass(frozen=True)
class Frame:
    """The solve frame: data = ``centre`` + ``scale`` · frame coordinates; ``scale`` a power of 2."""

    centre: np.ndarray
    scale: float

    @classmethod
    def of(cls, p: np.ndarray) -> "Frame":
        lo, hi = p.min(axis=0).tolist(), p.max(axis=0).tolist()  # two coordinates: plain floats
        centre = np.array([lo[0] / 2 + hi[0] / 2, lo[1] / 2 + hi[1] / 2])
        extent = max(hi[0] / 2 - lo[0] / 2, hi[1] / 2 - lo[1] / 2)  # half the extent: never overflows
        # no shift: p - centre would round each point by up to ε|p - centre|, far more than the
        # differences p_{i+1} - p_i carry (ε of themselves), and the stored solution would then
        # solve the equations of other points (symspiral.verify judges the data's own equations);
        # the division by a power of two is exact, so the frame's equations are the data's
        centre = np.where(np.isfinite(centre), 0.0, centre)
        if math.isfinite(extent) and extent > MAX_COORDINATE:
            check_magnitude(np.asarray(p, float))
        return cls(centre, math.ldexp(1.0, math.frexp(extent)[1] + 1))

    @classmethod
    def identity(cls) -> "Frame":
        return cls(np.zeros(2), 1.0)

    def to_frame(self, p: np.ndarray) -> np.ndarray:
        return (p - self.centre) / self.scale

    def to_data(self, q: np.ndarray) -> np.ndarray:
        return self.centre + q * self.scale


@dataclass(eq=False)
class Problem:
    """One spline problem: points, layout of unknowns, families, rows, start and frame.

    Attributes
    ----------
    points : ndarray, shape (N+1, 2)
        The knots in the solve frame (data points, and inner knots of multi-segment spans).
    data_points : ndarray, shape (N+1, 2)
        The same in the data's coordinates (the data points exactly as given).
    layout : Layout
    families : tuple of str
        Family key of each span.
    rows : list of ConstraintRow
        Constraint rows, in the data's units (see :mod:`symspiral.core.system`).
    u0 : ndarray
        Start vector in the solve frame.
    frame : Frame
    knot_sign : ndarray
        The sign each knot's radius or curvature must keep (0: free).
    free_points : tuple of int
        Knot indices of the inner knots of multi-segment spans.
    """

    points: np.ndarray
    data_points: np.ndarray
    layout: Layout
    families: tuple
    rows: list
    u0: np.ndarray
    frame: Frame
    knot_sign: np.ndarray | None = None
    free_points: tuple = ()
    end_mode: str = "given"
    formulation: str = "full"
    lines: tuple = ()  # straight segments (spans of zero curvature)
    alt_u0: np.ndarray | None = None  # another start; solve() takes the one of smaller residual
    _system: dict = field(default_factory=dict, repr=False)

    @property
    def n(self) -> int:
        return self.layout.n

    @property
    def n_equations(self) -> int:
        return 3 * self.layout.n + len(self.rows)

    @property
    def n_unknowns(self) -> int:
        return self.layout.size

    @functools.cached_property
    def units(self) -> np.ndarray:
        """Unit of each unknown in the data's units (frame scale for lengths, 1 for angles)."""
        return _units(self.layout, self.frame.scale)

    def block(self, rows=None) -> Block:
        rows = self.rows if rows is None else rows
        units = None if self.frame.scale == 1.0 else self.units
        return Block(self.points, self.layout, self.families, tuple(rows), units)

    def system(self, backend: str = "numpy") -> System:
        """The (cached) system of this problem for a kernel back end."""
        if backend not in self._system:
            self._system[backend] = System.stacked([self.block()], backend)
        return self._system[backend]

    def with_rows(self, extra) -> "Problem":
        """The same problem with more constraint rows (a start of the same layout)."""
        return Problem(self.points, self.data_points, self.layout, self.families, list(self.rows) + list(extra),
                       self.u0, self.frame, self.knot_sign, self.free_points, self.end_mode, self.formulation,
                       self.lines)

    def to_data_units(self, u: np.ndarray) -> np.ndarray:
        """Unknowns from the solve frame to the data's units (free point coordinates shifted too)."""
        out = np.asarray(u, float) * self.units if self.frame.scale != 1.0 else np.array(u, float)
        if self.layout.free_points:
            x, y = self.layout.point_xy(np.arange(len(self.layout.free_points)))
            out[x] += self.frame.centre[0]
            out[y] += self.frame.centre[1]
        return out

    def to_frame_units(self, u: np.ndarray) -> np.ndarray:
        out = np.array(u, float)
        if self.layout.free_points:
            x, y = self.layout.point_xy(np.arange(len(self.layout.free_points)))
            out[x] -= self.frame.centre[0]
            out[y] -= self.frame.centre[1]
        return out / self.units if self.frame.scale != 1.0 else out

    @classmethod
    def from_spline(cls, spline) -> "Problem":
        """The problem a solved spline answers (its points, layout, families and recorded rows),
        in the data's own frame, started from the spline's solution."""
        from symspiral.core.constraints import row_from_dict

        lay = spline.layout
        rows = [row_from_dict(dict(c), lay) for c in getattr(spline, "constraints", ())]
        p = np.asarray(spline.points, float)
        knots = getattr(spline, "knot_values", spline.rho)
        free = list(getattr(spline, "free_points", ()))
        u = np.concatenate([np.asarray(knots, float), np.asarray(spline.ds, float),
                            np.asarray(spline.theta, float), p[free].ravel()])
        return cls(p, p, lay, tuple(spline.families), rows, u, Frame.identity(), None, tuple(free),
                   lines=tuple(getattr(spline, "lines", ())))


def _split_spans(p, m, families, k, release, cub):
    """Insert k − 1 points per span on the cubic interpolant ``cub`` of the data (free unknowns of
    the solve), with the default rows of sec. 6.2: equal segment arclengths, segments merged."""
    n = len(p) - 1
    frac = np.arange(k) / k
    u = (cub.u[:-1, None] + frac * np.diff(cub.u)[:, None]).ravel()
    pts = np.vstack([cub.position(u), p[-1:]])
    pts[::k] = p  # the data points themselves, exactly
    mult = [1] * (n * k + 1)
    for i, mi in enumerate(m):
        mult[i * k] = mi
    fams = tuple(f for f in families for _ in range(k))
    free = [i * k + j for i in range(n) for j in range(1, k)]
    release = {_index(i, "release") for i in release}
    bad = sorted(i for i in release if not 0 <= i < n)
    if bad:
        raise InputError(f"release: span {bad[0]} does not exist (spans are 0..{n - 1})")
    rows = []
    for i in range(n):
        for j in range(k - 1):
            rows.append(EqualLength(i * k + j))
            if i not in release:
                rows.append(Merge(i * k + j))
    return pts, tuple(mult), fams, tuple(free), rows, np.concatenate([u, cub.u[-1:]])


def _remap(c, k):
    """A constraint on data points/spans as a constraint on the knots/segments of split spans."""
    if isinstance(c, Tangent):
        return Tangent(c.point * k if c.point >= 0 else c.point, c.angle)
    if isinstance(c, Radius):
        return Radius(c.point * k if c.point >= 0 else c.point, c.radius, c.side)
    if isinstance(c, Curvature):
        return Curvature(c.point * k if c.point >= 0 else c.point, c.curvature, c.side)
    if isinstance(c, Merge):
        return Merge(c.span * k + k - 1)
    return c


def _user_constraints(tangents, radii, curvatures, merge, n):
    user = []
    for i, a in _mapping(tangents, "tangents").items():
        a, side = (a if isinstance(a, (tuple, list)) and len(a) == 2 else (a, None))
        if side is not None and side not in ("before", "after"):
            raise InputError(f"tangents: the side at point {i} must be 'before' or 'after', not {side!r}")
        user.append(Tangent(_index(i, "tangents"), _number(a, f"tangents: the angle at point {i}"), side))
    for what, cls, values in (("radii", Radius, radii), ("curvatures", Curvature, curvatures)):
        for i, v in _mapping(values, what).items():
            i = _index(i, what)
            val, side = (v if isinstance(v, (tuple, list)) and len(v) == 2 else (v, None))
            val = _number(val, f"{what}: the value at point {i}")
            if what == "radii" and val == 0:
                raise InputError(f"radii: the radius at point {i} must be non-zero (a curvature of 0 is "
                                 f"curvatures={{{i}: 0}} on a clothoid knot)")
            if side is not None and side not in ("before", "after"):
                raise InputError(f"{what}: the side at point {i} must be 'before' or 'after', not {side!r}")
            user.append(cls(i, val, side))
    if isinstance(merge, (str, bytes)) or not hasattr(merge, "__iter__"):
        raise InputError(f"merge must be a list of span indices, not {merge!r}")
    for i in merge:
        user.append(Merge(_index(i, "merge")))
    return user


def build_problem(points, options: "SplineOptions | None" = None, /, **kw) -> Problem:
    """The :class:`Problem` of a spline through ``points`` with these options.

    The options are those of :func:`symspiral.interpolate` that describe the curve (not the
    solver's ``tol``, ``maxiter``, ``backend``), as keywords or as one parsed
    :class:`~symspiral.core.options.SplineOptions`; see there.  Every option value is checked on its
    own and a bad one raises :class:`~symspiral.errors.InputError` naming it.

    The phases, each a function of its own: the checks against the data
    (:func:`_checked_points`), the route (closed contours, point types and straight spans go to
    :func:`symspiral.core.topology.build_typed`), the knots (:func:`_multiplicities`), the split
    into segments (:func:`_segments`), the user's rows (:func:`_user_rows`), the start and the end
    rows (:func:`_single_span_start`, :func:`_start_and_ends`), the signs (:func:`_knot_signs`), the
    count of equations (:func:`_check_count`) and the pins set in the start (:func:`_pins_in_start`).
    """
    from .options import SplineOptions

    if options is None:
        opts = SplineOptions.parse(kw, caller="build_problem")
    elif kw:
        opts = SplineOptions.parse({**SplineOptions.parse(options).given(), **kw}, caller="build_problem")
    else:
        opts = SplineOptions.parse(options)
    data, frame, opts = _checked_points(points, opts)
    p = frame.to_frame(data)
    n = len(p) - 1
    if opts.closed or not _all_g2(opts.point_types, len(p)) or _nonempty(opts.lines, "lines") or \
            (opts.kind == "auto" and opts.point_types is None and _has_straight_runs(p)):
        return _typed(data, frame, opts)
    m = _multiplicities(opts.multiplicity, n)
    families = span_families(p, opts.kind, alpha=opts.alpha, span_kinds=opts.span_kinds)
    radius_span = ~curvature_mask(families)
    clamp = _clamp(opts.end_tangents)
    end_tangents = opts.end_tangents  # a name, or two floats (check_interpolate_arguments)
    if isinstance(end_tangents, str) and end_tangents == "not-a-knot" and opts.formulation == "reduced":
        end_tangents = "cubic"  # the paper's comparison system keeps the paper's end condition
    seg = _segments(p, m, families, radius_span, clamp, opts)
    p, m, families, radius_span = seg.p, seg.m, seg.families, seg.radius_span
    n = len(p) - 1
    lay = Layout.for_families(m, families, seg.free)
    units = _units(lay, frame.scale)
    user = _user_rows(opts, n, seg)
    if n == 1:
        u0, rows, span_sign = _single_span_start(p, lay, user, clamp, radius_span, frame, end_tangents)
    else:
        span_sign = seg.span_sign if seg.span_sign is not None else span_turning(p, radius_span)
        u0, rows = _start_and_ends(p, lay, user, clamp, span_sign, seg, end_tangents)
    u0 = clothoid_g1_start(u0, p, lay, families)  # clothoid spans: the minimal G1 clothoid's values
    knot_sign = _knot_signs(lay, span_sign)
    _check_pin_signs(rows, knot_sign)
    _check_count(n, rows, lay)
    rows = _pins_in_start(rows, u0, lay, units)
    data_pts = frame.to_data(p)
    if seg.k > 1:
        data_pts[::seg.k] = data
    else:
        data_pts = data
    end_mode = end_tangents if isinstance(end_tangents, str) else "given"
    return Problem(p, data_pts, lay, families, rows, u0, frame, knot_sign, tuple(seg.free), end_mode,
                   opts.formulation)


def check_constraint(c, n: int) -> None:
    """Check one entry of ``constraints`` for ``n`` spans on its own (a constraint object's fields, or an
    expression's type and length): InputError naming it (:func:`symspiral.validate.check_interpolate_arguments`
    calls it in turn)."""
    from symspiral.validate import _show, integer, real

    if isinstance(c, Tangent):
        integer(c.point, "Tangent point", -(n + 1), n)
        real(c.angle, f"Tangent angle at point {c.point}")
    elif isinstance(c, (Radius, Curvature)):
        what = "Radius" if isinstance(c, Radius) else "Curvature"
        integer(c.point, f"{what} point", -(n + 1), n)
        real(c.radius if isinstance(c, Radius) else c.curvature, f"{what} at point {c.point}",
             nonzero=isinstance(c, Radius))
        if c.side not in (None, "before", "after"):
            raise InputError(f"{what} at point {c.point}: side is 'before', 'after' or None, not {_show(c.side)}")
    elif isinstance(c, (Merge, EqualLength)):
        integer(c.span, f"{type(c).__name__} span", 0, None)
    elif isinstance(c, Equation):
        import sympy as sp

        if not isinstance(c.expr, (str, sp.Basic)):
            raise InputError(f"Equation takes a string or a sympy expression, not {_show(c.expr)}")
    else:
        import sympy as sp

        if not isinstance(c, (str, sp.Basic)):
            raise InputError(f"not a constraint: {_show(c)} (use Tangent, Radius, Curvature, Merge, Equation "
                             f"or an expression string)")
        if isinstance(c, str):
            from symspiral.core.expr import MAX_LENGTH

            if len(c) > MAX_LENGTH:
                raise InputError(f"constraint of {len(c)} characters: at most {MAX_LENGTH}")


def _checked_points(points, opts):
    """Phase 1: the options checked against the points (once: :func:`symspiral.validate.
    check_interpolate_arguments`), the points read, a repeated first point of a closed contour
    dropped; returns the data, their solve frame and the options (with plain end tangents)."""
    from ..validate import check_interpolate_arguments

    fixes = check_interpolate_arguments(dict(points=points, **opts.as_kwargs()), parsed=True,
                                        check_constraint=check_constraint)
    points = fixes.get("points", points)
    if "end_tangents" in fixes:
        opts = dataclasses.replace(opts, end_tangents=fixes["end_tangents"])
    if opts.closed:
        point_types, multiplicity = _drop_repeated_entry(points, opts.point_types, opts.multiplicity)
        opts = dataclasses.replace(opts, point_types=point_types, multiplicity=multiplicity)
    data = check_points(points, closed=bool(opts.closed))
    return data, Frame.of(data), opts


def _multiplicities(multiplicity, n: int) -> tuple:
    """Phase 2: the knot multiplicities m_0 … m_n (eq. (4)), each 1 or 2, the ends 1."""
    if multiplicity is None:
        m = np.ones(n + 1, int)
    else:
        try:
            m = np.asarray(multiplicity)
        except (TypeError, ValueError):
            raise InputError("multiplicity must be a list of 1s and 2s, one per point") from None
        if m.ndim != 1 or len(m) != n + 1:
            raise InputError(f"multiplicity needs one entry per point ({n + 1}), got {m.size}")
        if m.dtype.kind not in "iuf" or m.dtype == bool:
            raise InputError("multiplicity entries must be the integers 1 or 2")
    bad = np.flatnonzero((m != 1) & (m != 2))
    if len(bad):
        raise InputError(f"multiplicities must be 1 or 2: point {bad[0]} has {m[bad[0]]}")
    if m[0] != 1 or m[-1] != 1:
        raise InputError("the end points have multiplicity 1 (eq. (4)): set m_0 = m_n = 1")
    return tuple(m.astype(int).tolist())


def _clamp(end_tangents):
    """The two given end tangents as floats, or None for a named end condition."""
    if isinstance(end_tangents, str):
        if end_tangents not in ("not-a-knot", "cubic", "free"):
            raise InputError(f"end_tangents must be 'not-a-knot', 'cubic', 'free' or two angles, "
                             f"not {end_tangents!r}")
        return None
    try:
        a0, a1 = end_tangents
    except (TypeError, ValueError):
        raise InputError(f"end_tangents must be 'not-a-knot', 'cubic', 'free' or two angles, "
                         f"not {end_tangents!r}") from None
    return (_number(a0, "end_tangents[0]"), _number(a1, "end_tangents[1]"))


@dataclass
class _Segments:
    """The spans after phase 3 (split into ``k`` segments each, or as they were for ``k == 1``)."""

    p: np.ndarray
    m: tuple
    families: tuple
    radius_span: np.ndarray
    k: int = 1
    free: tuple = ()
    rows: list = field(default_factory=list)
    span_sign: np.ndarray | None = None
    cubic: object = None
    u_knots: np.ndarray | None = None


def _segments(p, m, families, radius_span, clamp, opts) -> _Segments:
    """Phase 3: every span split into ``segments_per_span`` segments of equal arclength (sec. 6.2),
    merged unless released; the inserted knots are free unknowns started on the cubic."""
    k_seg = _positive_int(opts.segments_per_span, "segments_per_span", _SEGMENTS_MAX)
    release = opts.release
    if isinstance(release, (str, bytes)) or not hasattr(release, "__iter__"):
        raise InputError(f"release must be a list of span indices, not {release!r}")
    release = list(release)
    if release and k_seg == 1:
        raise InputError("release= frees the merge of a span's segments: it needs segments_per_span >= 2")
    if k_seg == 1:
        return _Segments(p, m, families, radius_span)
    if len(p) - 1 < 2:
        raise InputError("segments_per_span needs at least three points")
    span_sign = np.repeat(span_turning(p, radius_span), k_seg)
    cub = cubic_interpolant(p, end_tangents=clamp)
    p2, m2, fams2, free, rows, u_knots = _split_spans(p, m, families, k_seg, release, cub)
    return _Segments(p2, m2, fams2, np.repeat(radius_span, k_seg), k_seg, free, rows, span_sign, cub, u_knots)


def _user_rows(opts, n: int, seg: _Segments) -> list:
    """Phase 4: the user's constraints (pins, merges, equations) on the knots and segments, then the
    segments' own rows."""
    user = _user_constraints(opts.tangents, opts.radii, opts.curvatures, opts.merge, n)
    if seg.k > 1:  # data point i is knot i·k; merging data spans i, i+1 joins their adjoining segments
        user = [_remap(c, seg.k) for c in user]
    constraints = opts.constraints
    if isinstance(constraints, (str, bytes)) or not hasattr(constraints, "__iter__"):
        constraints = [constraints]
    user.extend(as_constraint(c) for c in constraints)
    user.extend(seg.rows)
    return user


def _single_span_start(p, lay, user, clamp, radius_span, frame, end_tangents):
    """Phase 5 for one span: its rows and start (two end tangents or other pins make it square)."""
    if isinstance(end_tangents, str) and end_tangents in ("cubic", "not-a-knot"):
        raise InputError(
            "a single span needs two of its end tangents and radii: pass end_tangents=(a0, a1) "
            "or 'free' with tangents={...} / radii={...}"
        )
    ends = [Tangent(0, clamp[0]), Tangent(1, clamp[1])] if clamp else []
    rows = resolve(ends + user, lay)
    given = {r.cols[0]: r.params[0] for r in rows if r.kind.name == "tangent"}
    th0, th1 = int(lay.theta(0)), int(lay.theta(1))
    if th0 in given and th1 in given and not radius_span[0]:
        span_sign = np.zeros(1)
        u0, _ = cubic_start(p, lay, span_sign, (given[th0], given[th1]))
    else:
        u0, sigma = two_point_start(p, rows, lay, frame.scale)
        span_sign = np.array([float(sigma) if radius_span[0] else 0.0])
        if lay.kind(0) == "kappa":
            u0[: lay.K + 1] = 1.0 / u0[: lay.K + 1]
    return u0, rows, span_sign


def _start_and_ends(p, lay, user, clamp, span_sign, seg: _Segments, end_tangents):
    """Phase 5: the cubic C² interpolant's start (Kuroda et al. sec. 3.2) and the end rows: the
    cubic's end tangents (the circle's through the three end points where the cubic inflects in an
    end span), the given ones, or none."""
    n = len(p) - 1
    if clamp is not None:
        end_tangent_side_check(p, span_sign, *clamp)
    u0, cubic_inflects = cubic_start(p, lay, span_sign, clamp, seg.cubic, seg.u_knots)
    if isinstance(end_tangents, str) and end_tangents in ("cubic", "not-a-knot"):
        a0, a1 = float(u0[lay.theta(0)]), float(u0[lay.theta(n)])
        ok0, ok1 = end_sides_ok(p, span_sign, a0, a1)
        ok0, ok1 = ok0 and not cubic_inflects[0], ok1 and not cubic_inflects[1]
        if not (ok0 and ok1):
            # the cubic's curvature has the wrong sign at an end: it inflects in that end span and
            # its tangent there may admit no spiral; take the tangent of the circle through the
            # three end points instead
            c0, c1 = circle_end_tangents(p, span_sign[0] or 1.0, span_sign[-1] or 1.0)
            a0 = a0 if ok0 else c0
            a1 = a1 if ok1 else c1
        ends = [Tangent(0, a0), Tangent(n, a1)]
        if isinstance(end_tangents, str) and end_tangents == "not-a-knot":
            ends = _not_a_knot_ends(lay, seg, user, ends)
    elif clamp is not None:
        ends = [Tangent(0, clamp[0]), Tangent(n, clamp[1])]
    else:
        ends = []
    return u0, resolve(ends + user, lay)


#: families whose merge row (Δv_i/Δs_i = Δv_{i+1}/Δs_{i+1} on the knot values v) makes two spans one
#: arc of the family: the log spiral (ρ linear in arclength) and the clothoid (κ linear in arclength)
_MERGE_EXACT = ("logspiral", "clothoid")


def _not_a_knot_ends(lay, seg: _Segments, user: list, cubic_ends: list) -> list:
    """The end rows of ``end_tangents="not-a-knot"`` (the default): the first two data spans are one
    arc, and so are the last two (Kuroda et al.'s merge, Fig. 2(d), as ``merge=[0, n - 2]``), so that
    samples of one log spiral, or of one clothoid with ``kind="clothoid"``, give that curve back.

    Each end gives one row, as the cubic's tangent does, so that the user's constraints need the same
    freedoms as with ``end_tangents="cubic"``.  An end keeps the cubic's tangent (``cubic_ends``)
    where its merge would not be well posed: fewer than four points (three points do not fix one
    arc), a double knot at the second (second to last) point, end spans of two families or of one
    whose merge row is not its own arc (a log-aesthetic or declared family), knots of two kinds (a
    log-spiral span whose third knot touches a clothoid span), or a merge the user asked for there
    already."""
    k = seg.k
    n = (len(seg.p) - 1) // k  # data spans
    if n < 3:
        return cubic_ends
    asked = {c.span for c in user if isinstance(c, Merge)}
    out = []
    for end, (a, b) in enumerate(((0, 1), (n - 2, n - 1))):
        span = a * k + k - 1  # the last segment of data span a and the first of data span b
        fa, fb = seg.families[a * k], seg.families[b * k]
        ok = fa == fb and str(fa) in _MERGE_EXACT and seg.m[b * k] == 1 and span not in asked
        if ok:  # the three knots of one kind (a radius knot next to a clothoid span is a curvature)
            ka = int(lay.k[span])
            ok = len({lay.kind(j) for j in (ka, ka + 1, ka + 2)}) == 1
        out.append(Merge(span) if ok else cubic_ends[end])
    return out


def _knot_signs(lay, span_sign) -> np.ndarray:
    """Phase 6: the sign each knot's radius or curvature must keep (0: free, e.g. between two
    clothoid spans)."""
    ia, ib = lay.span_radii()
    knot_sign = np.zeros(lay.K + 1)
    knot_sign[ia] = np.where(span_sign != 0, span_sign, knot_sign[ia])
    knot_sign[ib] = np.where(span_sign != 0, span_sign, knot_sign[ib])
    return knot_sign


def _check_pin_signs(rows, knot_sign) -> None:
    """A pinned radius or curvature of the wrong sign is named before any count of equations."""
    for r in rows:
        if r.kind.name in ("radius", "curvature", "radius_k", "curvature_k"):
            j, value = r.cols[0], r.params[0]
            kap = 1.0 / value if r.kind.name.startswith("radius") else value
            if knot_sign[j] != 0 and np.sign(kap) != knot_sign[j]:
                turn = "left (counter-clockwise)" if knot_sign[j] > 0 else "right (clockwise)"
                raise InputError(
                    f"{r.label} is {value:g}, but the curve turns {turn} there: "
                    f"radii and curvatures carry the turning's sign, use {-value:g}"
                )


def _check_count(n: int, rows, lay) -> None:
    """Phase 7: no more equations than unknowns."""
    n_eq, n_unk = 3 * n + len(rows), lay.size
    if n_eq > n_unk:
        named = "; ".join(r.label for r in rows)
        raise InputError(
            f"too many constraints: {n_eq} equations ({3 * n} span equations and {len(rows)} constraints: "
            f"{named}) for {n_unk} unknowns; remove {n_eq - n_unk} constraint(s), use end_tangents='free', "
            f"or add double knots (multiplicity 2)"
        )


def _pins_in_start(rows, u0, lay, units) -> list:
    """Phase 8: constraints that pin one unknown set it in the start, on the branch nearest the cubic
    (``u0`` is changed in place); returns the rows with the tangents on that branch."""
    fixed = []
    for r in rows:
        j = r.cols[0]
        if r.kind.name == "tangent":
            a = r.params[0]
            a += TWO_PI * np.round((u0[j] - a) / TWO_PI)
            r = type(r)(r.kind, r.cols, (a,), r.label, r.target)
            u0[j] = a
        elif r.kind.name in ("radius", "curvature", "radius_k", "curvature_k"):
            value = r.params[0]
            kap = 1.0 / value if r.kind.name.startswith("radius") else value
            u0[j] = (kap if lay.kind(j) == "kappa" else 1.0 / kap) / units[j]
        fixed.append(r)
    return fixed
