"""``interpolate``: points and options -> system -> cubic initial values -> Newton -> :class:`Spline`.

Kuroda, Kuragano, Kubo (1998), secs. 3.1–3.2: unknowns u = (ρ_0…ρ_{k_n}, Δs_0…Δs_{n−1},
θ_0…θ_n) (eq. (11)); 3n span equations (interpolation and tangent continuity, eqs. (9)–(10) in
scaled form) plus the constraints; Newton (eq. (13)) from the cubic C² interpolant's values, with
the minimum-norm step when there are fewer equations than unknowns.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from .constraints import Curvature, EqualLength, Layout, Merge, Radius, Tangent, as_constraint, resolve, row_to_dict
from .errors import ConvergenceError, InputError
from .families import curvature_mask, get_family
from .numeric.cubic import cubic_interpolant
from .numeric.newton import NewtonResult, SingularJacobian, newton
from .spline import Spline
from .reduced import ReducedSystem
from .system import System
from .validate import checked_interpolate

__all__ = ["interpolate", "check_points", "turning_direction", "span_families", "span_turning"]

TWO_PI = 2.0 * np.pi


def check_points(points) -> np.ndarray:
    """Validate data points: an (n+1, 2) finite array, n ≥ 1, no consecutive duplicates."""
    try:
        p = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise InputError("points must be an (n+1, 2) array of numbers") from None
    if p.ndim != 2 or p.shape[1] != 2:
        raise InputError(f"points must be an (n+1, 2) array of (x, y); got shape {p.shape}")
    if len(p) < 2:
        raise InputError(f"need at least 2 points, got {len(p)}")
    bad = np.flatnonzero(~np.all(np.isfinite(p), axis=1))
    if len(bad):
        raise InputError(f"point {bad[0]} is not finite: {p[bad[0]].tolist()}")
    d = np.hypot(*np.diff(p, axis=0).T)
    scale = float(np.max(np.abs(p))) or 1.0
    dup = np.flatnonzero(d <= 1e-14 * scale)
    if len(dup):
        i = int(dup[0])
        raise InputError(f"points {i} and {i + 1} coincide ({p[i].tolist()}): remove the duplicate")
    return p


def turning_direction(p: np.ndarray, rel_tol: float = 1e-10) -> int:
    """+1 if the data turn left (counter-clockwise) at every interior point, −1 if right.

    Raises InputError naming the points for collinear data and the span for a change of turning
    direction (a log spiral has no inflection: that span needs a clothoid).
    """
    d = np.diff(p, axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    norm = np.hypot(*d[:-1].T) * np.hypot(*d[1:].T)
    sine = cross / norm
    flat = np.flatnonzero(np.abs(sine) <= rel_tol)
    if len(flat) == len(sine):
        raise InputError("the points are collinear: no spiral passes through them")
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
            f"inflection, which a log spiral cannot have (a clothoid span is needed there)"
        )
    return int(sign[0])


def _wrap(a):
    return (a + np.pi) % TWO_PI - np.pi


def _circumradius(p0, p1, p2):
    """Signed radius (positive turning left) of the circles through rows of p0, p1, p2 ((m, 2) each)."""
    d1, d2, d3 = p1 - p0, p2 - p1, p2 - p0
    a, b, c = (np.hypot(d[..., 0], d[..., 1]) for d in (d1, d2, d3))
    cross = d1[..., 0] * d3[..., 1] - d1[..., 1] * d3[..., 0]
    with np.errstate(divide="ignore"):
        return a * b * c / (2.0 * cross)


def _interior_sines(p):
    d = np.diff(p, axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    return cross / (np.hypot(*d[:-1].T) * np.hypot(*d[1:].T))


def span_families(p: np.ndarray, kind: str = "logspiral", *, alpha=None, span_kinds=None) -> tuple:
    """Family key of each span: ``kind`` everywhere, ``"auto"`` (clothoids where the data's turning
    direction changes sign, log spirals elsewhere), then the ``span_kinds`` overrides."""
    n = len(p) - 1
    if kind == "auto":
        fams = ["logspiral"] * n
        if n >= 3:
            sg = np.sign(np.where(np.abs(_interior_sines(p)) <= 1e-10, 0.0, _interior_sines(p)))
            for i in range(n):
                ends = [sg[j - 1] for j in (i, i + 1) if 1 <= j <= n - 1]
                if 0 in ends or len(set(ends)) > 1:
                    fams[i] = "clothoid"
        keys = [get_family(f).key for f in fams]
    else:
        if kind == "lac" or (alpha is not None and str(kind).startswith("lac")):
            if alpha is None:
                raise InputError("kind='lac' needs its LCG slope: pass alpha=... (or kind='lac:ALPHA')")
            key = get_family("lac", alpha=alpha).key
        else:
            key = get_family(kind).key
        keys = [key] * n
    for i, f in (span_kinds or {}).items():
        i = int(i)
        if not 0 <= i < n:
            raise InputError(f"span_kinds: span {i} does not exist (spans are 0..{n - 1})")
        if f == "auto":
            raise InputError("span_kinds: 'auto' is for the whole spline (kind='auto'), not one span")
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
                f"inflection, which a log spiral cannot have (a clothoid span is needed there)"
            )
        out[i] = signs.pop() if signs else 0.0
    return out


def _end_sides_ok(p, span_sign, a0, a1):
    """Whether the end tangents leave p_0 to the outer side of the first chord and reach p_n from
    the inner side of the last, as a span without inflection does (turning below π)."""
    s_first, s_last = float(span_sign[0]), float(span_sign[-1])
    d0, d1 = p[1] - p[0], p[-1] - p[-2]
    s0 = _wrap(a0 - np.arctan2(d0[1], d0[0]))
    s1 = _wrap(a1 - np.arctan2(d1[1], d1[0]))
    ok0 = s_first == 0 or not (s0 * s_first >= 0 and abs(s0) < np.pi / 2)
    ok1 = s_last == 0 or not (s1 * s_last <= 0 and abs(s1) < np.pi / 2)
    return ok0, ok1


def _circumcentre(q0, q1, q2):
    d = 2.0 * ((q1 - q0)[0] * (q2 - q0)[1] - (q1 - q0)[1] * (q2 - q0)[0])
    a2, b2 = (q1 - q0) @ (q1 - q0), (q2 - q0) @ (q2 - q0)
    return q0 + np.array([(q2 - q0)[1] * a2 - (q1 - q0)[1] * b2, (q1 - q0)[0] * b2 - (q2 - q0)[0] * a2]) / d


def _circle_end_tangents(p, sigma0, sigma1):
    """Tangent angles at p_0 and p_n of the circles through the first and the last three points."""
    out = []
    for q, (q0, q1, q2), sigma in ((p[0], p[:3], sigma0), (p[-1], p[-3:], sigma1)):
        r = q - _circumcentre(q0, q1, q2)
        out.append(float(np.arctan2(sigma * r[0], -sigma * r[1])))  # r rotated by σ·90°
    return out


def _end_tangent_side_check(p, span_sign, a0, a1):
    """User-given end tangents must not force an inflection into an end span."""
    ok0, ok1 = _end_sides_ok(p, span_sign, a0, a1)
    n = len(p) - 1
    if not ok0:
        raise InputError(
            "the end tangent at point 0 points to the inner side of the first chord: with this turning "
            "direction span 0 would need an inflection (a clothoid span)"
        )
    if not ok1:
        raise InputError(
            f"the end tangent at point {n} points to the outer side of the last chord: span {n - 1} "
            "would need an inflection (a clothoid span)"
        )


def _two_point_start(p, rows, lay):
    """Initial values for one span from whatever two end values are given (Baumgarten–Farin case)."""
    chord = p[1] - p[0]
    c = float(np.hypot(*chord))
    phi = float(np.arctan2(chord[1], chord[0]))
    given_t = {r.cols[0]: r.params[0] for r in rows if r.kind.name == "tangent"}
    given_r = {}
    for r in rows:
        if r.kind.name == "radius":
            given_r[r.cols[0]] = r.params[0]
        elif r.kind.name == "curvature":
            given_r[r.cols[0]] = 1.0 / r.params[0]
    th0, th1 = lay.theta(0), lay.theta(1)
    if th0 in given_t or th1 in given_t:
        a0 = given_t.get(th0)
        a1 = given_t.get(th1)
        dev0 = _wrap(a0 - phi) if a0 is not None else None
        dev1 = _wrap(a1 - phi) if a1 is not None else None
        if dev0 is not None and dev1 is not None:
            if dev0 * dev1 >= 0:
                raise InputError(
                    "the two end tangents lie on the same side of the chord: the span needs an inflection "
                    "(a clothoid span), a log spiral cannot have one"
                )
            sigma = 1 if dev1 > 0 else -1
            half = 0.5 * (abs(dev0) + abs(dev1))
        else:
            dev = dev0 if dev0 is not None else -dev1
            if dev == 0:
                raise InputError("the end tangent points along the chord: no spiral turns from it to the other point")
            sigma = -1 if dev > 0 else 1
            half = abs(dev)
        radius = sigma * c / (2.0 * np.sin(min(half, 0.49 * TWO_PI / 2)))
    elif given_r:
        vals = list(given_r.values())
        if len({np.sign(v) for v in vals}) > 1:
            raise InputError("the two radii have opposite signs: that is an inflection, not a log spiral")
        radius = float(np.mean(vals))
        sigma = int(np.sign(radius))
        if c > 2 * abs(radius):
            radius = sigma * 0.51 * c
        half = float(np.arcsin(min(1.0, c / (2 * abs(radius)))))
    else:
        raise InputError(
            "a single span needs two of its end tangents and radii: pass end_tangents=(a0, a1), "
            "or tangents={...} / radii={...} for the two end points"
        )
    u = np.empty(lay.size)
    u[: lay.K + 1] = radius
    u[lay.ds(0)] = 2.0 * abs(radius) * half
    u[th0] = phi - sigma * half
    u[th1] = phi + sigma * half
    return u, sigma


def _cubic_start(p, lay, span_sign, clamp, cub=None, u_knots=None):
    """Initial values measured on the cubic C² interpolant (Kuroda et al. sec. 3.2).

    A knot next to a span that cannot inflect must have that span's turning sign and a finite
    radius: where the cubic's curvature disagrees (or is nearly zero) the circle through the three
    nearest points gives the start instead.  Returns the start and whether that repair was needed
    at the first and the last point.
    """
    if cub is None:
        cub = cubic_interpolant(p, end_tangents=clamp)
        u_knots = cub.u
    theta = cub.tangent_angles(u_knots)
    kap_pts = cub.curvature(u_knots)
    ds = cub.span_lengths(u_knots)
    n = lay.n
    ia, ib = lay.span_radii()
    kap = np.empty(lay.K + 1)
    kap[ia] = kap_pts[:-1]
    kap[ib] = kap_pts[1:]
    need = np.zeros(lay.K + 1)
    need[ia] = np.where(span_sign != 0, span_sign, need[ia])
    need[ib] = np.where(span_sign != 0, span_sign, need[ib])
    bad = np.zeros(lay.K + 1, bool)
    if np.any(need != 0):
        pt = np.empty(lay.K + 1, int)
        pt[ia], pt[ib] = np.arange(n), np.arange(1, n + 1)
        lo = np.clip(pt - 1, 0, n - 2)
        circ = np.abs(_circumradius(p[lo], p[lo + 1], p[lo + 2]))
        bad = (need != 0) & (~np.isfinite(kap) | (kap * need <= 0) | (np.abs(kap) * 1e3 * circ < 1))
        kap = np.where(bad, need / circ, kap)
    u = np.empty(lay.size)
    is_k = lay.is_kappa
    with np.errstate(divide="ignore"):
        u[: lay.K + 1] = np.where(is_k, kap, 1.0 / kap)
    u[lay.ds(np.arange(n))] = ds
    u[lay.theta(np.arange(n + 1))] = theta
    if lay.free_points:
        x, y = lay.point_xy(np.arange(len(lay.free_points)))
        u[x], u[y] = p[list(lay.free_points)].T
    return u, (bool(bad[0]), bool(bad[-1]))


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
    release = {int(i) for i in release}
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


def _explain_singular(system: System, J) -> str:
    labels = system.labels()
    m, N = J.shape
    if m * N > 4e6:
        return "the Jacobian is singular: some constraints are dependent or inconsistent"
    A = J.toarray()
    U, s, Vt = np.linalg.svd(A if m <= N else A.T)
    if m <= N:
        null = U[:, -1]
    else:
        null = Vt[-1]
    w = np.abs(null)
    involved = [labels[i] for i in np.flatnonzero(w > 0.1 * w.max())]
    user = [lab for lab in involved if not lab.startswith(("interpolation", "tangent continuity"))]
    names = user if user else involved
    return "dependent equations (the Jacobian is singular): " + "; ".join(names[:8]) + (
        " …" if len(names) > 8 else ""
    ) + ". Remove or change one of these constraints."


@checked_interpolate  # every argument checked on its own first (symspiral.validate)
def interpolate(
    points,
    *,
    end_tangents="cubic",
    tangents: Mapping[int, float] | None = None,
    radii: Mapping[int, float] | None = None,
    curvatures: Mapping[int, float] | None = None,
    merge: Sequence[int] = (),
    multiplicity: Sequence[int] | None = None,
    constraints: Sequence = (),
    kind: str = "logspiral",
    alpha: float | None = None,
    span_kinds: Mapping[int, str] | None = None,
    segments_per_span: int = 1,
    release: Sequence[int] = (),
    formulation: str = "full",
    tol: float = 1e-12,
    maxiter: int = 50,
    backend: str = "numpy",
    raise_on_failure: bool = True,
    callback=None,
) -> Spline:
    """Curvature-continuous spiral spline through ``points`` (Kuroda, Kuragano, Kubo 1998).

    Parameters
    ----------
    points : array_like, shape (n+1, 2)
        Data points p_0 … p_n.
    end_tangents : "cubic", "free" or (float, float)
        End conditions: the cubic C² interpolant's end tangents (Fig. 2(c)); none (minimum-norm
        Newton, Fig. 4); or two tangent angles in radians.
    tangents : dict, optional
        ``{point: angle}`` tangent angle constraints (radians, taken modulo 2π on the branch nearest
        the cubic's tangent there).
    radii, curvatures : dict, optional
        ``{point: value}`` signed radius (curvature) constraints, positive where the curve turns
        left; at a double knot the value is ``(value, "before" | "after")``.
    merge : sequence of int
        Span i in ``merge``: spans i and i+1 form one spiral arc (Fig. 2(d)).
    multiplicity : sequence of int, optional
        Knot multiplicities m_i ∈ {1, 2} (eq. (4)), ends 1; 2 lets the radius jump (G1) at point i.
    constraints : sequence
        More constraints: :class:`~symspiral.constraints.Tangent`, ``Radius``, ``Curvature``,
        ``Merge``, ``Equation``, or sympy expressions / strings in the unknowns ``rho_j``, ``ds_i``,
        ``theta_i`` (``"ds_0 - ds_1"``).
    kind : str
        Segment family of every span: ``"logspiral"``, ``"clothoid"``, ``"lac"`` (log-aesthetic, with
        ``alpha``; or ``"lac:ALPHA"``), or ``"auto"``: clothoid spans where the data's turning direction
        changes (an inflection), log spirals elsewhere (Kuroda et al. sec. 6.1, Fig. 5).
    alpha : float, optional
        LCG slope of ``kind="lac"`` (1 log spiral, −1 clothoid, 0 Nielsen, 2 circle involute).
    span_kinds : dict, optional
        ``{span: family}`` overrides per span (``{3: "clothoid"}``).
    segments_per_span : int
        Split every span into this many segments of equal arclength (sec. 6.2), joined G2 and by
        default merged into one arc, so the spline is the same as with one segment per span until a
        merge is released.  Inner knots are knots of the result (``Spline.free_points`` lists them;
        data point i is knot i·k, and ``Equation`` names refer to these knots).
    release : sequence of int
        Data spans whose segments are *not* merged into one arc: each releases k − 1 degrees of
        freedom (e.g. for a curvature extremum inside the span) for other constraints or the
        minimum-norm step.
    formulation : {"full", "reduced"}
        ``"full"``: the unknowns of eq. (11) (sparse, O(n)); ``"reduced"``: θ_1…θ_n eliminated through
        eq. (10), the paper's slower alternative (dense Jacobian), for comparison.
    tol : float
        Newton target for the max scaled residual (lengths relative to the span chord, angles in
        radians); never below the residuals' round-off level.
    maxiter : int
        Newton iteration cap.
    raise_on_failure : bool
        Raise :class:`~symspiral.errors.ConvergenceError` when Newton does not converge (default);
        otherwise return the last iterate with ``converged=False``.
    callback : callable, optional
        ``callback(iteration, u, residual)`` after each Newton evaluation.

    Returns
    -------
    Spline

    Raises
    ------
    InputError
        Bad points or options, an inflection in the data, too many or dependent constraints.
    ConvergenceError
        Newton did not converge (the message gives the iterations and the residual reached).

    Examples
    --------
    >>> import numpy as np
    >>> a = np.linspace(0, np.pi, 6)
    >>> sp = interpolate(np.c_[2 * np.cos(a), 2 * np.sin(a)])   # points on a circle of radius 2
    >>> bool(np.allclose(sp.rho, 2.0, atol=1e-10))
    True
    """
    if formulation not in ("full", "reduced"):
        raise InputError(f"formulation must be 'full' or 'reduced', not {formulation!r}")
    p = check_points(points)
    n = len(p) - 1
    m = np.ones(n + 1, int) if multiplicity is None else np.asarray(multiplicity)
    if m.ndim != 1 or len(m) != n + 1:
        raise InputError(f"multiplicity needs one entry per point ({n + 1}), got {m.size}")
    bad = np.flatnonzero((m != 1) & (m != 2))
    if len(bad):
        raise InputError(f"multiplicities must be 1 or 2: point {bad[0]} has {m[bad[0]]}")
    if m[0] != 1 or m[-1] != 1:
        raise InputError("the end points have multiplicity 1 (eq. (4)): set m_0 = m_n = 1")
    m = tuple(m.astype(int).tolist())
    families = span_families(p, kind, alpha=alpha, span_kinds=span_kinds)
    radius_span = ~curvature_mask(families)
    # end conditions
    clamp = None
    if isinstance(end_tangents, str):
        if end_tangents not in ("cubic", "free"):
            raise InputError(f"end_tangents must be 'cubic', 'free' or two angles, not {end_tangents!r}")
    else:
        try:
            a0, a1 = (float(v) for v in end_tangents)
        except (TypeError, ValueError):
            raise InputError(f"end_tangents must be 'cubic', 'free' or two angles, not {end_tangents!r}") from None
        if not (np.isfinite(a0) and np.isfinite(a1)):
            raise InputError("end tangent angles must be finite")
        clamp = (a0, a1)

    k_seg = int(segments_per_span)
    if k_seg != segments_per_span or k_seg < 1:
        raise InputError(f"segments_per_span must be a positive integer, not {segments_per_span!r}")
    if release and k_seg == 1:
        raise InputError("release= frees the merge of a span's segments: it needs segments_per_span >= 2")
    free, span_sign_fixed, default_rows, cub_data, u_knots = (), None, [], None, None
    if k_seg > 1:
        if n < 2:
            raise InputError("segments_per_span needs at least three points")
        span_sign_fixed = np.repeat(span_turning(p, radius_span), k_seg)
        cub_data = cubic_interpolant(p, end_tangents=clamp)
        p, m, families, free, default_rows, u_knots = _split_spans(p, m, families, k_seg, release, cub_data)
        radius_span = np.repeat(radius_span, k_seg)
        n = len(p) - 1
    lay = Layout.for_families(m, families, free)

    user = []
    for i, a in (tangents or {}).items():
        user.append(Tangent(int(i), float(a)))
    for what, cls, values in (("radius", Radius, radii), ("curvature", Curvature, curvatures)):
        for i, v in (values or {}).items():
            val, side = (v if isinstance(v, (tuple, list)) else (v, None))
            user.append(cls(int(i), float(val), side))
    for i in merge:
        user.append(Merge(int(i)))
    if k_seg > 1:  # data point i is knot i·k; merging data spans i, i+1 joins their adjoining segments
        user = [_remap(c, k_seg) for c in user]
    user.extend(as_constraint(c) for c in constraints)
    user.extend(default_rows)

    if n == 1:
        if end_tangents == "cubic":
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
            u0, _ = _cubic_start(p, lay, span_sign, (given[th0], given[th1]))
        else:
            u0, sigma = _two_point_start(p, rows, lay)
            span_sign = np.array([float(sigma) if radius_span[0] else 0.0])
            if lay.kind(0) == "kappa":
                u0[: lay.K + 1] = 1.0 / u0[: lay.K + 1]
    else:
        span_sign = span_sign_fixed if span_sign_fixed is not None else span_turning(p, radius_span)
        if clamp is not None:
            _end_tangent_side_check(p, span_sign, *clamp)
        u0, cubic_inflects = _cubic_start(p, lay, span_sign, clamp, cub_data, u_knots)
        if end_tangents == "cubic":
            a0, a1 = float(u0[lay.theta(0)]), float(u0[lay.theta(n)])
            ok0, ok1 = _end_sides_ok(p, span_sign, a0, a1)
            ok0, ok1 = ok0 and not cubic_inflects[0], ok1 and not cubic_inflects[1]
            if not (ok0 and ok1):
                # the cubic's curvature has the wrong sign at an end: it inflects in that end span and
                # its tangent there may admit no spiral; take the tangent of the circle through the
                # three end points instead
                c0, c1 = _circle_end_tangents(p, span_sign[0] or 1.0, span_sign[-1] or 1.0)
                a0 = a0 if ok0 else c0
                a1 = a1 if ok1 else c1
            ends = [Tangent(0, a0), Tangent(n, a1)]
        elif clamp is not None:
            ends = [Tangent(0, clamp[0]), Tangent(n, clamp[1])]
        else:
            ends = []
        rows = resolve(ends + user, lay)

    n_eq, n_unk = 3 * n + len(rows), lay.size
    if n_eq > n_unk:
        named = "; ".join(r.label for r in rows)
        raise InputError(
            f"too many constraints: {n_eq} equations ({3 * n} span equations and {len(rows)} constraints: "
            f"{named}) for {n_unk} unknowns; remove {n_eq - n_unk} constraint(s), use end_tangents='free', "
            f"or add double knots (multiplicity 2)"
        )

    # the sign each knot's radius or curvature must keep (0: free, e.g. between two clothoid spans)
    ia, ib = lay.span_radii()
    knot_sign = np.zeros(lay.K + 1)
    knot_sign[ia] = np.where(span_sign != 0, span_sign, knot_sign[ia])
    knot_sign[ib] = np.where(span_sign != 0, span_sign, knot_sign[ib])

    # constraints that pin one unknown set it in the start, on the branch nearest the cubic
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
            if knot_sign[j] != 0 and np.sign(kap) != knot_sign[j]:
                turn = "left (counter-clockwise)" if knot_sign[j] > 0 else "right (clockwise)"
                raise InputError(
                    f"{r.label} is {value:g}, but the curve turns {turn} there: "
                    f"radii and curvatures carry the turning's sign, use {-value:g}"
                )
            u0[j] = kap if lay.kind(j) == "kappa" else 1.0 / kap
        fixed.append(r)
    rows = fixed

    system = System(p, lay, families, rows, backend=backend)
    scale = float(np.mean(system.chord))

    def solve(system, start):
        if formulation == "reduced":
            red = ReducedSystem(system)
            res = solve_in(red, red.reduce(start))
            res.x = red.expand(res.x)
            return res
        return solve_in(system, start)

    def solve_in(system, start):
        try:
            return newton(system.evaluate, start, tol=tol, maxiter=maxiter, col_scale=system.column_scale(scale),
                          sign_locked=system.sign_locked(), callback=callback)
        except SingularJacobian as exc:
            if exc.x is None or np.array_equal(exc.x, start):
                # singular at the start: the equations themselves are dependent
                f0, J0 = system.evaluate(start)
                raise InputError(_explain_singular(system, J0)) from None
            f1, _ = system.evaluate(exc.x)
            r = float(np.max(np.abs(f1)))
            return NewtonResult(exc.x, False, maxiter, r, [r], "the Jacobian became singular on the way")

    res = solve(system, u0.copy())
    if not res.converged and n_eq < n_unk:
        # the minimum-norm iteration strayed: pin the free end tangents (then interior ones) at the
        # cubic's values, as many as the system lacks, and solve that; its solution solves this one
        pinned = {r.cols[0] for r in rows if r.kind.name == "tangent"}
        order = [0, n] + list(range(1, n))
        extra = [Tangent(i, float(u0[lay.theta(i)])) for i in order if int(lay.theta(i)) not in pinned]
        extra = resolve(extra[: n_unk - n_eq], lay)
        res2 = solve(System(p, lay, families, rows + extra, backend=backend), u0.copy())
        if res2.converged:
            # report every Newton step taken, the strayed ones included
            res2.iterations += res.iterations
            res2.history = res.history + res2.history
            res = res2
    u = res.x
    knots = u[: lay.K + 1]
    is_k = lay.is_kappa
    with np.errstate(divide="ignore"):
        rho = np.where(is_k, 1.0 / knots, knots)
        kappa = np.where(is_k, knots, 1.0 / knots) if is_k.any() else None
    if lay.free_points:
        p = p.copy()
        x, y = lay.point_xy(np.arange(len(lay.free_points)))
        p[list(lay.free_points)] = np.c_[u[x], u[y]]
    spline = Spline(
        points=p,
        rho=rho,
        kappa=kappa,
        ds=u[lay.ds(np.arange(n))].copy(),
        theta=u[lay.theta(np.arange(n + 1))].copy(),
        multiplicity=m,
        families=families,
        iterations=res.iterations,
        residual=res.residual,
        converged=res.converged,
        residual_history=tuple(res.history),
        constraints=tuple(row_to_dict(r) for r in rows),
        free_points=tuple(free),
    )
    if not res.converged and raise_on_failure:
        hint = ""
        small = np.flatnonzero(np.isfinite(rho) & (np.abs(rho) < 1e-3 * scale))
        if len(small):
            hint = (f"; the radius at knot {int(small[0])} shrinks to zero: these data may admit no spline "
                    f"of this kind with these end conditions (try end_tangents='free', other end "
                    f"tangents, a clothoid span, or more points)")
        raise ConvergenceError(
            f"Newton did not converge after {res.iterations} iterations: residual {res.residual:.3e} "
            f"({res.message}){hint}",
            result=spline,
        )
    return spline
