"""Fits with corners and straight pieces: :func:`symspiral.fit` with ``corners=`` / ``lines=``.

A corner (point type ``"corner"`` of :mod:`symspiral.core.topology`) lets the tangent jump, so the
data between two corners (or a corner and an open end) are one independent piece: each is fitted
by :func:`symspiral.core.fit.fit` on its own with its ends held at the corner points (two linear
rows each, beside the fit's other rows), or, for a piece named in ``lines``, is the chord between
its end points.  The pieces are joined into one :class:`~symspiral.core.spline.Spline` whose
corners carry two tangent angles and two knot values (tangent multiplicity and multiplicity 2),
recorded with the tangent rows of both sides so that ``verify`` rebuilds the system.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError

__all__ = ["fit_pieces"]


def _indices(values, what: str, lo: int, hi: int) -> list:
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise InputError(f"{what} must be a list of indices, not {values!r}")
    out = []
    for v in values:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
            raise InputError(f"{what}: {v!r} is not an index")
        if not lo <= int(v) <= hi:
            raise InputError(f"{what}: {int(v)} is out of range {lo}..{hi}")
        out.append(int(v))
    return sorted(set(out))


def _chord_distances(q: np.ndarray) -> np.ndarray:
    a, b = q[0], q[-1]
    d = b - a
    t = np.clip(((q - a) @ d) / (d @ d), 0.0, 1.0)
    return np.hypot(*(q - (a + t[:, None] * d)).T)


def _no_sharper(smooth, plain) -> bool:
    """A smooth join is taken when it costs the piece no sharper bend and no more curvature extrema
    than its fit with a free corner (a piece bent hard near its end to meet a line's direction within
    tol would be a hook, not a join)."""
    sp, pl = smooth.spline, plain.spline
    k1 = np.max(np.abs(sp.curvature(np.linspace(0, sp.length, 2000))))
    k0 = np.max(np.abs(pl.curvature(np.linspace(0, pl.length, 2000))))
    return bool(k1 <= 1.5 * k0 and smooth.fairness["extrema"] <= plain.fairness["extrema"] + 2)


def fit_pieces(points, tol, *, corners, lines, kind, closed, max_spans, curvature_bounds, end_tangents, alpha,
               maxiter, progress, backend, fairing, fit_piece):
    """:func:`symspiral.fit` with corners and straight pieces (see the module's docstring); ``fit_piece`` is
    the fit each piece is fitted by (:func:`symspiral.core.fit.fit`, which calls this)."""
    from ..families import get_family
    from .constraints import Layout, Tangent, resolve, row_to_dict
    from ..errors import ConvergenceError
    from .fit_result import MIN_POINTS as _MIN_POINTS, FitResult
    from .fit_grow import EndConditions
    from .problem import check_points
    from .spline import Spline

    q = check_points(points)
    if closed and np.array_equal(q[0], q[-1]):
        q = q[:-1]
    m = len(q)
    if end_tangents is not None:
        raise InputError("end_tangents cannot be combined with corners or lines: fit the pieces' ends freely")
    if closed:
        cs = [c % m for c in _indices(corners or (), "corners", -m, m - 1)]
        cs = sorted(set(cs))
        if not cs:
            raise InputError("lines= on a closed contour needs corners= to say where its pieces end")
        shift = cs[0]
        q = np.roll(q, -shift, axis=0)
        cs = [c - shift for c in cs]
        qq = np.vstack([q, q[:1]])
        breaks = cs + [m]
    else:
        cs = _indices(corners or (), "corners", 0, m - 1)
        ends = [c for c in cs if c in (0, m - 1)]
        if ends:
            raise InputError(f"corners: point {ends[0]} is an open end, which cannot be a corner")
        shift, qq = 0, q
        breaks = [0] + cs + [m - 1]
    n_pieces = len(breaks) - 1
    straight = set(_indices(lines, "lines", 0, n_pieces - 1))
    line_key = get_family("clothoid").key
    parts, dists, iterations, passes = [], [], 0, []
    how_joined: dict = {}
    for k in range(n_pieces):
        a, b = breaks[k], breaks[k + 1]
        data = qq[a:b + 1]
        if k in straight:
            d = _chord_distances(data)
            if d.max() > tol:
                raise InputError(f"piece {k} (points {(a + shift) % m}..{(b + shift) % m}) is not straight within tol: "
                                 f"its data lie up to {d.max():.3g} from the chord (tol {tol:g})")
            L = float(np.hypot(*(data[-1] - data[0])))
            phi = float(np.arctan2(*(data[-1] - data[0])[::-1]))
            parts.append(dict(points=data[[0, -1]], kappa=np.zeros(2), ds=np.array([L]), theta=np.array([phi, phi]),
                              families=(line_key,), line=True))
            dists.append(d)
            continue
        if len(data) < _MIN_POINTS:
            raise InputError(f"piece {k} (points {(a + shift) % m}..{(b + shift) % m}) has {len(data)} points; a fitted "
                             f"piece needs at least {_MIN_POINTS}: name it in lines= or remove a corner")
        pinned = (data[0] if (k > 0 or closed) else None, data[-1] if (k < n_pieces - 1 or closed) else None)
        # a join with a straight piece: G2 (the line's direction and κ = 0) where the fit stays within
        # tol so, else G1 (its direction), else a corner; the join reached is recorded per end
        before = (k - 1) % n_pieces if (k > 0 or closed) else None
        after = (k + 1) % n_pieces if (k < n_pieces - 1 or closed) else None
        sides = {}
        for side, j in (("start", before), ("end", after)):
            if j is not None and j in straight and j != k:
                la, lb = breaks[j], breaks[j + 1]
                dv = qq[lb] - qq[la]
                sides[side] = float(np.arctan2(dv[1], dv[0]))
        plain = fit_piece(data, tol, kind=kind, max_spans=max_spans, curvature_bounds=curvature_bounds, alpha=alpha,
                          maxiter=maxiter, progress=progress, backend=backend, fairing=fairing, _ends=pinned)
        res, how = None, "corner"
        trials = []
        if sides and curvature_bounds is None:  # G2 at both ends, at one (the other G1), G1 at both
            names = list(sides)
            trials = [dict.fromkeys(names, "g2")]
            if len(names) == 2:
                trials += [{names[0]: "g2", names[1]: "g1"}, {names[0]: "g1", names[1]: "g2"}]
            trials.append(dict.fromkeys(names, "g1"))
        for trial in trials:
            cond = EndConditions(*(None if side not in sides else (sides[side], 0.0 if trial[side] == "g2" else None)
                                   for side in ("start", "end")))
            try:
                res = fit_piece(data, tol, kind="clothoid" if "g2" in trial.values() else kind, max_spans=max_spans,
                                alpha=alpha, maxiter=maxiter, progress=progress, backend=backend, fairing=fairing,
                                _ends=pinned, _joins=cond)
            except (ConvergenceError, InputError):
                continue
            if _no_sharper(res, plain):
                how = trial
                break
            res = None  # within tol only by a hook at the join (the data turn there): not a fair join
        if res is None:
            res = plain
        for side in sides:
            how_joined[(k, side)] = how[side] if isinstance(how, dict) else how
        sp = res.spline
        kap = sp.kappa if sp.kappa is not None else 1.0 / np.asarray(sp.rho, float)
        pts = np.array(sp.points, float)
        for j, p in ((0, pinned[0]), (-1, pinned[1])):
            if p is not None:
                pts[j] = p  # held there by the fit's rows; the data point itself, exactly
        parts.append(dict(points=pts, kappa=np.asarray(kap, float), ds=np.asarray(sp.ds, float),
                          theta=np.asarray(sp.theta, float), families=tuple(sp.families), line=False))
        dists.append(res.distances)
        iterations += res.iterations
        passes += list(res.passes)
    # one spline: corners are double knots with two tangent angles; angles continued across each join
    thetas = []
    for part in parts:  # each piece's angles, shifted by 2π·k so that the turn at the corner is below π
        th = part["theta"]
        if thetas:
            th = th + 2 * np.pi * np.round((thetas[-1][-1] - th[0]) / (2 * np.pi))
        thetas.append(th)
    pts = np.vstack([parts[0]["points"]] + [p["points"][1:] for p in parts[1:]])
    if closed:
        pts[-1] = pts[0]
    kappa = np.concatenate([p["kappa"] for p in parts])
    with np.errstate(divide="ignore"):
        rho = 1.0 / kappa
    ds = np.concatenate([p["ds"] for p in parts])
    theta = np.concatenate(thetas)
    families = tuple(f for p in parts for f in p["families"])
    joins = np.cumsum([len(p["ds"]) for p in parts])[:-1]  # point index of each corner in the spline
    npts = len(pts)
    mult = np.ones(npts, int)
    mult[joins] = 2
    tmult = mult.copy()
    span0 = np.concatenate([[0], np.cumsum([len(p["ds"]) for p in parts])])
    line_spans = tuple(int(span0[k]) for k, p in enumerate(parts) if p["line"])
    lay = Layout.for_families(tuple(mult.tolist()), families, (), tuple(tmult.tolist()), closed)
    n = npts - 1
    th_b = [float(t[-1]) for t in thetas]
    th_a = [float(t[0]) for t in thetas]
    cons = [Tangent(0, th_a[0]), Tangent(n, th_b[-1])]
    for k, j in enumerate(joins.tolist()):
        cons += [Tangent(j, th_b[k], "before"), Tangent(j, th_a[k + 1], "after")]
    rows = resolve(cons, lay)
    spline = Spline(points=pts, rho=rho, kappa=kappa, ds=ds, theta=theta, multiplicity=tuple(mult.tolist()),
                    families=families, iterations=iterations, residual=0.0, converged=True,
                    constraints=tuple(row_to_dict(r) for r in rows), tangent_multiplicity=tuple(tmult.tolist()),
                    closed=closed, lines=line_spans)
    # each data point once, in the order given
    d = np.concatenate([dists[0]] + [x[1:] for x in dists[1:]])
    if closed:
        d = np.roll(d[:-1], shift)
    # each corner next to a straight piece: how the fitted piece joins it (both sides recorded at one corner)
    line_joins = []
    for k in range(n_pieces):
        for side in ("start", "end"):
            if (k, side) in how_joined:
                c = breaks[k] if side == "start" else breaks[k + 1]
                line_joins.append(((c + shift) % m if closed else c, how_joined[(k, side)]))
    return FitResult(spline=spline, max_distance=float(d.max()), rms_distance=float(np.sqrt(np.mean(d * d))),
                     n_spans=len(ds), iterations=iterations, distances=d, passes=tuple(passes), closed=closed, tol=tol,
                     joins=tuple(sorted(line_joins)))
