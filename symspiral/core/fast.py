"""The compiled route of :func:`~symspiral.core.solver.interpolate` and ``interpolate_many``.

Where the options are ones the compiled whole solve covers (:func:`symspiral.codegen.whole_solve.
compiled_covers`: log-spiral spans, end tangents, pins of tangents, radii and curvatures, merges,
double knots; the clothoid and any declared family, their kernels generated at first use), the
points go to the solve frame (:class:`~symspiral.core.problem.Frame`), one
compiled call does the checks, the cubic start and Newton, and the :class:`~symspiral.core.spline.Spline`
is built from its arrays directly.  ``kind="auto"`` takes this route too: on data that do not
inflect it means log spirals everywhere; where they do, its clothoid spans (Kuroda et al. 1998,
sec. 6.1) and log spirals are solved together by the engine's mixed module (:func:`_mixed_compiled`;
``span_kinds`` mixing the two as well), with the default or the cubic's ends and no other options,
else the general path puts its clothoid spans in.  Anything the compiled solve declines, or
does not bring to convergence, goes on in the general path (from the compiled iterate in the second
case, with the steps it left of ``maxiter``: the cap bounds the steps from one start, both routes
together).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Optional

import numpy as np

from .options import _POLE, POLE_RADIUS, POLE_STEPS, SplineOptions, fast_options

__all__ = ["fast_options", "interpolate_compiled", "interpolate_thin", "interpolate_thin_clothoid", "ALONE", "Iterate",
           "Pole"]

#: an entry of ``interpolate_many``'s compiled batch (:mod:`symspiral.core.batch`): the compiled Newton found no descent, so the set is
#: to be solved as :func:`~symspiral.core.solver.interpolate` solves it (the general Newton, with its
#: Levenberg–Marquardt steps, from the compiled iterate)
ALONE = "alone"

def _frame(p: np.ndarray):
    """``(centre, scale)`` of :meth:`Frame.of <symspiral.core.problem.Frame.of>`, or None for points
    without a finite, positive extent (the general path names what is wrong with them)."""
    h = _frame_scale(p)
    return None if h is None else (np.zeros(2), h)


def _frame_scale(p: np.ndarray) -> Optional[float]:
    """The scale of :meth:`Frame.of <symspiral.core.problem.Frame.of>` (its centre is 0 for finite points),
    or None for points without a finite, positive extent or with one no power of two exceeds: Frame.of's
    arithmetic on plain floats, the extremes taken a column at a time (a reduction over axis 0 of an
    (n, 2) array is about 12 times slower); a test checks it against Frame.of."""
    x, y = p[:, 0], p[:, 1]
    lo0, hi0, lo1, hi1 = float(x.min()), float(x.max()), float(y.min()), float(y.max())
    if not (math.isfinite(lo0 / 2 + hi0 / 2) and math.isfinite(lo1 / 2 + hi1 / 2)) \
            or not (hi0 - lo0 > 0 or hi1 - lo1 > 0):
        return None  # a nan or inf, or all points one
    extent = max(hi0 / 2 - lo0 / 2, hi1 / 2 - lo1 / 2)
    if not extent < 2.0 ** 1022:
        return None  # Frame.of would overflow: the general path names the problem
    return math.ldexp(1.0, math.frexp(extent)[1] + 1)


def _scaled(opts: dict, h: float) -> dict:
    """Radii and curvatures in the solve frame (lengths / h, curvatures · h)."""
    out = dict(opts)
    for name, f in (("radii", lambda v: v / h), ("curvatures", lambda v: v * h)):
        m = opts.get(name)
        if m:
            out[name] = {i: ((f(float(v[0])), v[1]) if isinstance(v, (tuple, list)) else f(float(v)))
                         for i, v in m.items()}
    return out


def _rows(res, p_len: int, opts: dict) -> tuple:
    """The constraint records of the solved system (as the general path records them)."""
    from symspiral.core.constraints import Curvature, Layout, Merge, Radius, Tangent, resolve, row_to_dict

    n = p_len - 1
    K1 = len(res.rho)
    end = opts.get("end_tangents", "cubic")
    free = isinstance(end, str) and end == "free"  # (two angles may come as an array)
    if free and K1 == n + 1 and n >= 3 and not (opts.get("tangents") or opts.get("radii") or
                                                         opts.get("curvatures")) and \
            [int(i) for i in opts.get("merge", ())] == [0, n - 2]:  # the default's rows: their records made once
        return tuple({**d, "cols": list(d["cols"]), "params": []} for d in _merge_records(n))
    params = list(res.row_params)
    simple = not (opts.get("tangents") or opts.get("radii") or opts.get("curvatures") or opts.get("merge"))
    if simple and K1 == n + 1:
        if free:
            return ()
        th0, thn = K1 + n, K1 + 2 * n
        return ({"kind": "tangent", "cols": [th0], "params": [params[0]], "label": "tangent at point 0",
                 "target": "theta"},
                {"kind": "tangent", "cols": [thn], "params": [params[1]], "label": f"tangent at point {n}",
                 "target": "theta"})
    m = res.multiplicity or (1,) * p_len
    lay = Layout(tuple(m))
    cons = [] if free else [Tangent(0, 0.0), Tangent(n, 0.0)]
    cons += [Tangent(int(i), 0.0) for i in (opts.get("tangents") or {})]
    for cls, name in ((Radius, "radii"), (Curvature, "curvatures")):
        for i, v in (opts.get(name) or {}).items():
            val, side = (v if isinstance(v, (tuple, list)) else (v, None))
            cons.append(cls(int(i), float(val), side))
    cons += [Merge(int(i)) for i in opts.get("merge", ())]
    rows = resolve(cons, lay)
    out = []
    for r, par in zip(rows, params):
        d = row_to_dict(r)
        if r.kind.name == "tangent":
            d["params"] = [float(par)]  # on the branch the solve chose
        out.append(d)
    return tuple(out)


def _seam_rows(winding, p: np.ndarray, clothoid: bool) -> tuple:
    """The seam's rows as the general path records them (:class:`~symspiral.core.constraints.Seam`
    on n + 1 knots: θ_0 and θ_n at 2n + 1 and 3n + 1, θ_n − θ_0 = ``winding``; a curvature row with
    the data's mean chord)."""
    from symspiral.core.constraints import SEAM_LABELS

    n = len(p) - 1
    d = p[1:] - p[:-1]  # np.diff's operations, as the general path's mean chord
    knots = ({"kind": "seam_curvature", "cols": [0, n], "params": [float(np.hypot(d[:, 0], d[:, 1]).mean())],
              "label": SEAM_LABELS[1]} if clothoid else
             {"kind": "seam_radius", "cols": [0, n], "params": [], "label": SEAM_LABELS[1]})
    return ({"kind": "seam_tangent", "cols": [2 * n + 1, 3 * n + 1], "params": [float(winding)],
             "label": SEAM_LABELS[0]}, knots)


def _spline(res, p: np.ndarray, h: float, opts: dict):
    from symspiral.core.spline import Spline

    from ..codegen.whole_solve import curvature_knots

    n = len(p) - 1
    closed = bool(opts.get("closed"))
    family = opts.get("family", "logspiral")
    curvature = curvature_knots(family)
    common = dict(points=p, ds=res.ds * h, theta=res.theta.copy(), multiplicity=res.multiplicity or (1,) * (n + 1),
                  iterations=int(res.iterations), residual=float(res.residual), converged=True,
                  residual_history=tuple(res.history), closed=closed,
                  constraints=_seam_rows(res.row_params[0], p, curvature) if closed else _rows(res, len(p), opts))
    if curvature:  # the knot unknowns are curvatures (frame units: κ·h)
        kappa = res.rho / h
        with np.errstate(divide="ignore"):
            return Spline(rho=1.0 / kappa, kappa=kappa, families=(family,) * n, **common)
    return Spline(rho=res.rho * h, families=(family,) * n, **common)


def _points(points) -> Optional[np.ndarray]:
    if isinstance(points, np.ndarray):
        arr = points
    else:  # a list is read strictly (no booleans or strings taken for numbers)
        from ..validate import real_array

        try:
            arr = real_array(points, "points")
        except Exception:  # noqa: BLE001  (the general path names the problem)
            return None
    if arr.dtype.kind not in "fiu" or arr.ndim != 2 or arr.shape[1] != 2 or len(arr) < 3:
        return None
    return np.asarray(arr, float)


def interpolate_compiled(points, options, tol: float, maxiter: int):
    """``(spline, None)`` when the compiled solve converged; ``(None, it)`` when it ran but did not
    converge: an :class:`Iterate` with its frame iterate and its steps (``restart`` for merged clothoid
    ends), or a :class:`Pole` when merged log-spiral ends head for a pole; ``(None, None)`` when it
    declined (or is not available).  ``options``: a :class:`~symspiral.core.options.SplineOptions` (or a
    dict of keyword options)."""
    from ..codegen.whole_solve import compiled_solve, curvature_knots

    options = SplineOptions.parse(options)
    pt = options.point_types
    if isinstance(pt, (list, tuple)) and hasattr(points, "__len__") and len(pt) == len(points) and \
            all(isinstance(t, str) and t.lower() == "g2" for t in pt):
        options = dataclasses.replace(options, point_types=None)  # one G2 point each: the plain system
    opts = options.fast
    if opts is None:
        if options.span_kinds:
            return _span_kinds_compiled(points, options, tol, maxiter) or (None, None)
        return None, None
    p = _points(points)
    if p is None:
        return None, None
    if opts.get("closed"):
        out = _closed_compiled(p, opts.get("family", "logspiral"), tol, maxiter)
        if out[0] is None and out[1] is None and options.auto and "family" not in opts:
            # declined (the log-spiral module's turning check on data that inflect): log-spiral and
            # clothoid spans in the mixed module, else the general path
            return _closed_mixed_compiled(p, tol, maxiter) or out
        return out
    if options.auto and "family" not in opts:
        mixed = _mixed_compiled(p, opts, tol, maxiter)
        if mixed is not None:
            return mixed
    opts = _ends_resolved(opts, len(p) - 1)
    if opts is None:
        return None, None
    merged = bool(opts.get("merge")) and curvature_knots(opts.get("family", "logspiral"))
    if merged and _family_key(opts["family"]) != "clothoid":
        return None, None  # a declared curvature family's merge is not its arc: the general path, as before
    fr = _frame(p)
    if fr is None:
        return None, None
    c, h = fr
    q = (p - c) / h
    res = compiled_solve(q, tol=tol, maxiter=maxiter, **_scaled(opts, h))
    if res is None or res.status == "not handled":
        return None, None
    if not res.converged:
        pole = _pole(res, q, opts)
        if pole is not None:
            return None, pole
        # merged clothoid spans (the not-a-knot ends): the general path from its own start (the minimal
        # G1 clothoids, core.start.clothoid_g1_start), as it solved them before the compiled solve took
        # merges; from this iterate it took more steps on the rough sets measured (random walks, noisy
        # samples), and the engine stops a stalled Newton early for this reason
        return None, Iterate(res.u, int(res.iterations), float(res.residual), tuple(res.history), res.message,
                             restart=bool(merged))
    return _spline(res, p, h, opts), None


def _mixed_spans(q: np.ndarray):
    """``kind="auto"``'s families on open points ``q`` (solve frame) as the compiled mixed solve takes them:
    each span's turning sign (±1 a log-spiral span, 0 a clothoid span:
    :func:`~symspiral.core.problem.span_families` and :func:`~symspiral.core.problem.span_turning`), or
    None where no span inflects (the log-spiral route) or the data have straight runs (the general path's
    straight spans)."""
    from .problem import _has_straight_runs, _interior_sines, inflecting_spans

    sine = _interior_sines(q)
    clo = inflecting_spans(sine)
    if not clo.any() or _has_straight_runs(q):
        return None
    sg = np.sign(sine)
    first = np.concatenate([[0.0], sg])  # the sign at each span's start point (0: the first point, none)
    last = np.concatenate([sg, [0.0]])
    return np.where(clo, 0.0, np.where(first != 0, first, last))


def _mixed_compiled(p: np.ndarray, opts: dict, tol: float, maxiter: int):
    """:func:`interpolate_compiled` of ``kind="auto"`` on open data that inflect: log-spiral and clothoid
    spans in one compiled call (:func:`symspiral.codegen.whole_solve.compiled_solve_mixed`), with the
    default not-a-knot ends or the cubic's (no other options); None where it does not apply (the routes
    after it decide), else what :func:`interpolate_compiled` returns."""
    end = opts.get("end_tangents", "not-a-knot")
    if set(opts) - {"end_tangents"} or not isinstance(end, str) or end not in ("not-a-knot", "cubic"):
        return None
    n = len(p) - 1
    h = _frame_scale(p) if n >= 3 else None
    if h is None:
        return None
    q = p / h  # Frame.of: centre 0, scale h
    sign = _mixed_spans(q)
    if sign is None:
        return None
    return _mixed_solve(p, q, h, sign, end, tol, maxiter)


def _closed_points(p: np.ndarray) -> Optional[tuple]:
    """``(pc, q, h, sine)`` of a closed contour's points ``p`` (a repeated first point dropped): the closed
    points (the first again at the end), the solve frame's (``pc / h``, :meth:`Frame.of
    <symspiral.core.problem.Frame.of>`), its scale and the turning sine at each distinct point
    (:func:`symspiral.core.topology.point_sines`'s operations without its rolls: the same numbers, a test
    compares them); None for fewer than 3 distinct points or no extent."""
    if p[0, 0] == p[-1, 0] and p[0, 1] == p[-1, 1]:
        p = p[:-1]
    n = len(p)
    if n < 3:
        return None
    h = _frame_scale(p)
    if h is None:
        return None
    pc = np.empty((n + 1, 2))
    pc[:n] = p
    pc[n] = p[0]
    q = pc / h
    d = q[1:] - q[:-1]  # the chords; d_in: each point's incoming chord (point 0's: the last)
    hyp = np.hypot(d[:, 0], d[:, 1])
    d_in = np.concatenate((d[-1:], d[:-1]))
    with np.errstate(all="ignore"):
        sine = (d_in[:, 0] * d[:, 1] - d_in[:, 1] * d[:, 0]) / (np.concatenate((hyp[-1:], hyp[:-1])) * hyp)
    return pc, q, h, sine


def _closed_inflecting(sine: np.ndarray) -> np.ndarray:
    """:func:`symspiral.core.problem.inflecting_spans` of a closed contour's sines (without its roll)."""
    sg = np.sign(np.where(np.abs(sine) <= 1e-10, 0.0, sine))
    b = np.concatenate((sg[1:], sg[:1]))
    return (sg == 0) | (b == 0) | (sg != b)


def _closed_straight(sine: np.ndarray) -> bool:
    """Whether ``kind="auto"`` sees straight parts in a closed contour (:func:`symspiral.core.topology.
    collinear_runs`, which also names a contour of collinear points), or a sine is not finite."""
    from .topology import _COLLINEAR, collinear_runs

    if not np.all(np.isfinite(sine)):
        return True
    zero = np.abs(sine) <= _COLLINEAR
    if not zero.any():
        return False
    if zero.all():
        return True
    return bool(collinear_runs(sine, True, np.zeros(len(sine), bool)))


def _closed_mixed_compiled(p: np.ndarray, tol: float, maxiter: int):
    """:func:`interpolate_compiled` of ``interpolate(points, closed=True)`` (``kind="auto"``) on a contour that
    inflects: the families of :func:`symspiral.core.topology._typed_families` (a clothoid span where the turning
    at its two points differs or vanishes, Kuroda et al. 1998, sec. 6.1; log spirals elsewhere, each turning
    as the data at its start point), solved in the mixed module's closed layout; None where it does not
    apply (no span inflects, straight parts, the engine declines)."""
    closed = _closed_points(p)
    if closed is None:
        return None
    pc, q, h, sine = closed
    if _closed_straight(sine):
        return None
    clo = _closed_inflecting(sine)
    if not clo.any():
        return None
    return _closed_mixed_solve(pc, q, h, np.where(clo, 0.0, np.sign(sine)), tol, maxiter)


def _closed_mixed_solve(pc: np.ndarray, q: np.ndarray, h: float, sign: np.ndarray, tol: float, maxiter: int):
    """The compiled mixed solve of the closed contour ``pc`` (solve frame ``q = pc / h``; ``pc[-1]`` is
    ``pc[0]``), spans turning ``sign`` (0: a clothoid span): what :func:`interpolate_compiled` returns, or
    None where the engine declines.  A run that did not converge, or that the general Newton's watch would
    have ended (:func:`_mixed_lost`), hands over to the general path's own run from its own start
    (``restart``: its further starts, the circles' among them, follow there); a run that took the whole
    iteration cap, the watch not ending it, is the failed solve (the cap bounds the steps from one start: the general run from the
    same start would take the same steps)."""
    from ..codegen.whole_solve import compiled_solve_mixed
    from ..families import get_family

    n = len(pc) - 1
    clo = sign == 0
    kappa = np.zeros(n + 1, bool)  # Layout.for_families, closed: the seam's two knots of one kind
    kappa[:-1] |= clo
    kappa[1:] |= clo
    kappa[0] = kappa[n] = kappa[0] or kappa[n]
    res = compiled_solve_mixed(q, sign, closed=True, tol=tol, maxiter=maxiter)
    if res is None or res.status == "not handled":
        return None
    lost = _mixed_lost(q, kappa, res)
    if lost is None and not res.converged and res.status != "iteration cap":
        lost = res.message
    if lost is not None:
        return None, Iterate(res.u, int(res.iterations), float(res.residual), tuple(res.history), lost, restart=True)
    if not res.converged:  # the cap bounds the steps from this start, both routes together
        return None, Iterate(res.u, int(res.iterations), float(res.residual), tuple(res.history), res.message)
    fams = np.where(clo, get_family("clothoid").key, get_family("logspiral").key).tolist()
    knots = np.where(kappa, res.rho / h, res.rho * h)  # data units, as Problem.to_data_units
    with np.errstate(divide="ignore"):
        rho = np.where(kappa, 1.0 / knots, knots)
        kap = np.where(kappa, knots, 1.0 / knots)
    return _new_spline({"points": pc, "rho": rho, "kappa": kap, "ds": res.ds * h, "theta": res.theta.copy(),
                        "multiplicity": (1,) * (n + 1), "families": tuple(fams), "iterations": int(res.iterations),
                        "residual": float(res.residual), "converged": True, "residual_history": tuple(res.history),
                        "closed": True, "constraints": _seam_rows(res.row_params[0], pc, bool(kappa[0]))}), None


def _span_kinds_compiled(points, options, tol: float, maxiter: int):
    """:func:`interpolate_compiled` of ``span_kinds`` that mix log-spiral and clothoid spans (on ``kind``
    "auto", "logspiral" or "clothoid", no other option but the default or the cubic's ends): the compiled
    mixed solve; None where it does not apply (the general path then solves, and names what is wrong)."""
    from ..errors import InputError
    from .problem import _has_straight_runs, span_families, span_turning

    given = options.given()
    kind = given.pop("kind", "auto")
    kinds = given.pop("span_kinds")
    if given.get("closed") is True:
        given.pop("closed")
        if given.pop("end_tangents", "cubic") not in ("cubic", "not-a-knot"):
            return None  # (a closed contour has no ends: the general path names the problem)
        return _closed_span_kinds(points, kind, kinds, given, tol, maxiter)
    end = given.pop("end_tangents", "not-a-knot")
    if given or kind not in ("auto", "logspiral", "clothoid") or not isinstance(end, str) or \
            end not in ("not-a-knot", "cubic") or not isinstance(kinds, dict) or \
            not all(isinstance(v, str) and v in ("logspiral", "clothoid") for v in kinds.values()):
        return None
    p = _points(points)
    if p is None or len(p) < 4:
        return None
    h = _frame_scale(p)
    if h is None:
        return None
    q = p / h
    try:
        fams = span_families(q, kind, span_kinds=kinds)
        clo = np.array([f == "clothoid" for f in fams])
        if clo.all() or not clo.any() or (kind == "auto" and _has_straight_runs(q)):
            return None  # one family (its own routes), or straight spans (the general path's)
        sign = span_turning(q, ~clo)
    except (InputError, TypeError, ValueError):
        return None
    return _mixed_solve(p, q, h, sign, end, tol, maxiter)


def _closed_span_kinds(points, kind, kinds, rest: dict, tol: float, maxiter: int):
    """:func:`_span_kinds_compiled` of a closed contour: the families of :func:`symspiral.core.topology.
    _typed_families` (``kind`` "auto": the inflecting spans' clothoids, "logspiral" or "clothoid" everywhere;
    then ``kinds``), when they mix the two; a log-spiral span turns as the data at its two points, which must
    agree (else the general path names the inflection).  None where it does not apply."""
    from ..errors import InputError
    from .problem import span_families

    if rest or kind not in ("auto", "logspiral", "clothoid") or not isinstance(kinds, dict) or \
            not all(isinstance(v, str) and v in ("logspiral", "clothoid") for v in kinds.values()):
        return None
    p = _points(points)
    if p is None:
        return None
    closed = _closed_points(p)
    if closed is None:
        return None
    pc, q, h, sine = closed
    n = len(pc) - 1
    if kind == "auto" and _closed_straight(sine):
        return None
    try:
        given = span_families(pc, "logspiral", span_kinds=kinds)  # checks the indices and the names
    except (InputError, TypeError, ValueError):
        return None
    if kind == "auto":
        clo = _closed_inflecting(sine)
    else:
        clo = np.full(n, kind == "clothoid")
    for i in kinds:
        clo[int(i)] = given[int(i)] == "clothoid"
    if clo.all() or not clo.any():
        return None  # one family: its own routes
    a, b = sine, np.roll(sine, -1)  # the turning at each span's two points
    ls = ~clo
    if not np.all(np.isfinite(sine)) or np.any(ls & ((np.abs(a) <= 1e-10) | (np.abs(b) <= 1e-10) |
                                                    (np.sign(a) != np.sign(b)))):
        return None  # a log-spiral span through collinear points or an inflection: the general path's error
    return _closed_mixed_solve(pc, q, h, np.where(clo, 0.0, np.sign(sine)), tol, maxiter)


def _mixed_solve(p: np.ndarray, q: np.ndarray, h: float, sign: np.ndarray, end: str, tol: float, maxiter: int):
    """The compiled mixed solve of data ``p`` (solve frame ``q = p / h``), spans turning ``sign`` (0: a
    clothoid span), ``end`` "not-a-knot" or "cubic": what :func:`interpolate_compiled` returns, or None where
    the engine declines."""
    from symspiral.core.constraints import Layout, Merge, Tangent, resolve, row_to_dict

    from ..codegen.whole_solve import compiled_solve_mixed
    from ..families import get_family

    n = len(p) - 1
    clo = sign == 0
    kappa = np.zeros(n + 1, bool)  # Layout.for_families: a curvature where a clothoid span touches the knot
    kappa[:-1] |= clo
    kappa[1:] |= clo
    # core.problem._not_a_knot_ends: the two end spans of one family, their three knots of one kind
    ends = (end == "not-a-knot" and clo[0] == clo[1] and kappa[0] == kappa[2],
            end == "not-a-knot" and clo[-1] == clo[-2] and kappa[-1] == kappa[-3])
    res = compiled_solve_mixed(q, sign, merge_ends=ends, tol=tol, maxiter=maxiter)
    if res is None or res.status == "not handled":
        return None
    lost = _mixed_lost(q, kappa, res)
    if lost is not None:  # the general path's own run, from its own start (the same start: under the whole cap)
        return None, Iterate(res.u, int(res.iterations), float(res.residual), tuple(res.history), lost, restart=True)
    if not res.converged:
        return None, Iterate(res.u, int(res.iterations), float(res.residual), tuple(res.history), res.message)
    fams = np.where(clo, get_family("clothoid").key, get_family("logspiral").key).tolist()
    lay = Layout((1,) * (n + 1), tuple(np.where(kappa, "kappa", "rho").tolist()))  # Layout.for_families's
    par = list(res.row_params)
    cons = []
    for k, (merged, span, pt) in enumerate(((ends[0], 0, 0), (ends[1], n - 2, n))):
        cons.append(Merge(span) if merged else Tangent(pt, 0.0))
    tangents = iter(par)  # the engine's rows: the kept end tangents first, then the merges
    rows = []
    for r in resolve(cons, lay):
        d = row_to_dict(r)
        if r.kind.name == "tangent":
            d["params"] = [float(next(tangents))]
        rows.append(d)
    from symspiral.core.spline import Spline

    knots = np.where(kappa, res.rho / h, res.rho * h)  # data units, as Problem.to_data_units
    with np.errstate(divide="ignore"):
        rho = np.where(kappa, 1.0 / knots, knots)
        kap = np.where(kappa, knots, 1.0 / knots)
    return Spline(points=p, rho=rho, kappa=kap, ds=res.ds * h, theta=res.theta.copy(), multiplicity=(1,) * (n + 1),
                  families=tuple(fams), iterations=int(res.iterations), residual=float(res.residual), converged=True,
                  residual_history=tuple(res.history), constraints=tuple(rows)), None


def _mixed_lost(q: np.ndarray, kappa: np.ndarray, res) -> Optional[str]:
    """Where the general Newton's watch (``core.solver._watch``) would have ended the mixed run that the engine
    did not end: its residual stalled (``options._stalled``: the general run then fails there and its fallbacks
    follow, and a continuation from the engine's iterate could only take a fresh cap; the engine ends the run at
    its first stalled step, since a stalled history is lost whatever follows), or its result has a radius knot collapsed to zero or a span longer than 100 chords (a pole or
    a loop, which the watch refuses on the way: the engine's ``ws_watched`` checks every iterate of a mixed run, open or
    closed, and ends the run where they hold, so the result here is that iterate).  The message, or None.  The engine takes the general
    problem's start, so the general path's run from its own start is that run with the watch on."""
    from .options import COLLAPSE, LOOP_RATIO, _stalled

    if _stalled(res.history):
        return "Newton stalls (the general Newton's rule: the residual fell by less than 10 % over 12 steps)"
    chord = np.hypot(*np.diff(q, axis=0).T)
    mean = float(np.mean(chord))
    small = np.flatnonzero(~kappa & ~(np.abs(res.rho) >= COLLAPSE * mean))
    if len(small):
        return f"the radius at knot {int(small[0])} collapses to zero"
    long = np.flatnonzero(~(res.ds <= LOOP_RATIO * chord))
    if len(long):
        return f"span {int(long[0])} grows past {LOOP_RATIO:.0f} times its chord: the iteration is looping"
    return None


@dataclasses.dataclass(frozen=True)
class Iterate:
    """What :func:`interpolate_compiled` returns where the compiled Newton ran but did not converge (the
    iteration cap, no descent, a singular Jacobian, a residual not finite): its last iterate ``u``
    (solve frame, the general system's layout), the steps it took (``iterations``; ``history``: the
    residual at its start and after each step) and why it stopped.  ``interpolate`` reports those steps,
    and the general Newton goes on from ``u`` with the steps they left of ``maxiter``, or, where
    ``restart`` is set (merged clothoid ends), from the general problem's own start (under the whole
    cap: another start)."""

    u: np.ndarray
    iterations: int
    residual: float
    history: tuple
    message: str
    restart: bool = False


@dataclasses.dataclass(frozen=True)
class Pole:
    """What :func:`interpolate_compiled` returns in place of its iterate when the compiled log-spiral
    solve with merged (not-a-knot) ends did not converge because a merged end arc heads for the pole of
    its log spiral (``core.solver._watch``'s rule: the arc's radius at the end point below
    ``POLE_RADIUS`` mean chords over the last ``POLE_STEPS`` steps, the residual not halved over them).
    That limit is no spline, so the general Newton is not run from there: the caller takes its
    fallbacks (``kind="auto"``: clothoid spans; then the cubic's end tangents) at once."""

    u: np.ndarray
    iterations: int
    residual: float
    history: tuple
    knot: int

    @property
    def message(self) -> str:
        return f"the radius at knot {self.knot} {_POLE} (the end arc's log spiral has its pole at the end point)"


def _pole(res, q: np.ndarray, opts: dict) -> Optional[Pole]:
    """A :class:`Pole` when the compiled result ``res`` (solve frame points ``q``) is a merged log-spiral
    end heading for its pole, else None."""
    merge = [int(i) for i in opts.get("merge") or ()]
    n = len(q) - 1
    ends = ([0] if 0 in merge else []) + ([len(res.rho) - 1] if n - 2 in merge else [])
    if _curvature_knots_of(opts):
        return None
    j = _pole_knot(res.rho, res.history, q, ends)
    if j is None:
        return None
    return Pole(res.u, int(res.iterations), float(res.residual), tuple(res.history), j)


def _pole_knot(rho, h, q: np.ndarray, ends: list) -> Optional[int]:
    """The merged end knot (of ``ends``) whose log spiral heads for its pole: the residual history ``h``
    not halved over the last ``POLE_STEPS`` steps and the end's radius (``rho``, solve frame, as the
    points ``q``) below ``POLE_RADIUS`` mean chords; else None."""
    if not ends or len(h) <= POLE_STEPS or not h[-1] > 0.5 * h[-1 - POLE_STEPS] or not h[-1] > 1e-8:
        return None
    d = q[1:] - q[:-1]
    mean = float(np.mean(np.hypot(d[:, 0], d[:, 1])))
    j = min(ends, key=lambda k: abs(float(rho[k])))
    return j if abs(float(rho[j])) < POLE_RADIUS * mean else None


def _curvature_knots_of(opts: dict) -> bool:
    from ..codegen.whole_solve import curvature_knots

    return curvature_knots(opts.get("family", "logspiral"))


def _closed_compiled(p: np.ndarray, family: str, tol: float, maxiter: int):
    """:func:`interpolate_compiled` of a closed contour (``p`` its points, the first maybe repeated at
    the end): the contour closed and framed once, one call of the compiled module, the spline built
    from its arrays.  The same floating-point operations as :func:`compiled_solve` and :func:`_spline`
    (a test checks the splines are equal to the bit), without their general checks and records."""
    from ..codegen.whole_solve import _module_or_reason, curvature_knots

    if p[0, 0] == p[-1, 0] and p[0, 1] == p[-1, 1]:
        p = p[:-1]  # a repeated first point closes nothing more
    n = len(p)  # spans
    if n < 3:
        return None, None
    h = _frame_scale(p)
    mod = _module_or_reason(family)[0] if h is not None else None
    if mod is None:
        return None, None
    pc = np.empty((n + 1, 2))
    pc[:n] = p
    pc[n] = p[0]
    q = pc / h  # the frame's centre is 0 (Frame.of): (p - 0) / h, the same numbers
    u = np.empty(3 * n + 2)
    hist = np.empty(maxiter + 1)
    rowpar = np.empty(2)
    st, _, it, hl, res = mod.solve_one(q, None, 3, 0.0, 0.0, None, None, float(tol), maxiter, u, hist, rowpar)
    if st == 5:  # not handled: the general path solves (and names what is wrong)
        return None, None
    if st != 0:
        from ..codegen.whole_solve import _message

        return None, Iterate(u, int(it), float(res), tuple(hist[:hl].tolist()), _message(st, 0, maxiter))
    curvature = curvature_knots(family)
    k1 = n + 1
    values = {"points": pc, "ds": u[k1:k1 + n] * h, "theta": u[k1 + n:].copy(), "multiplicity": (1,) * k1,
              "families": (family,) * n, "iterations": int(it), "residual": float(res), "converged": True,
              "residual_history": tuple(hist[:hl].tolist()), "closed": True,
              "constraints": _seam_rows(rowpar[0], pc, curvature)}
    if curvature:  # the knot unknowns are curvatures (frame units: κ·h)
        kappa = u[:k1] / h
        with np.errstate(divide="ignore"):
            values.update(rho=1.0 / kappa, kappa=kappa)
    else:
        values["rho"] = u[:k1] * h
    return _new_spline(values), None


def _ends_resolved(opts: dict, n: int) -> Optional[dict]:
    """The compiled solve's options with ``end_tangents="not-a-knot"`` said in its terms for ``n``
    spans: no end tangents and the merges of the two first and the two last spans (before the
    user's merges; :func:`symspiral.core.problem._not_a_knot_ends`), the cubic's end tangents for
    fewer than three spans or a family whose merge is not its arc; None where an end keeps the
    cubic's tangent and the other does not (a user's merge there, a double knot at point 1 or
    n − 1).  The log spiral's merge row is on the knot radii, the clothoid's on the knot curvatures
    (the compiled curvature-knot solve takes merges as the general path does)."""
    end = opts.get("end_tangents", "not-a-knot")
    if opts.get("closed") or not isinstance(end, str) or end != "not-a-knot":
        return opts
    fam = opts.get("family")
    key = "logspiral" if fam is None else _family_key(fam)
    if n < 3 or key not in ("logspiral", "clothoid"):
        return {**opts, "end_tangents": "cubic"}  # as the general path: no merge that is the family's arc
    merge = [int(i) for i in opts.get("merge", ())]
    mult = opts.get("multiplicity")
    if 0 in merge or n - 2 in merge or \
            (mult is not None and (len(mult) != n + 1 or int(mult[1]) != 1 or int(mult[n - 1]) != 1)):
        return None
    return {**opts, "end_tangents": "free", "merge": [0, n - 2] + merge}


def _family_key(name) -> str:
    from ..families import get_family

    return str(get_family(name).key)


@functools.lru_cache(maxsize=1)
def _spline_defaults() -> tuple:
    """``Spline``, its fields' plain defaults, and its fields made by a default factory (so splines built
    from a dict keep every field, whatever fields ``Spline`` gains)."""
    from symspiral.core.spline import Spline

    fields = dataclasses.fields(Spline)
    plain = {f.name: f.default for f in fields if f.default is not dataclasses.MISSING}
    made = tuple((f.name, f.default_factory) for f in fields if f.default_factory is not dataclasses.MISSING)
    return Spline, plain, made


def _new_spline(values: dict):
    """A ``Spline`` from already-checked arrays: one dict update, none of the dataclass machinery per field."""
    cls, plain, made = _spline_defaults()
    obj = object.__new__(cls)
    d = dict(plain)
    for name, factory in made:
        if name not in values:
            d[name] = factory()
    d.update(values)
    obj.__dict__.update(d)
    return obj


def _row_template(n1: int, opts: dict, K1: int) -> tuple:
    """The constraint records of one stack with the tangent parameters left to fill (``_rows``'s records)."""

    class _Res:  # what _rows reads of a result: sizes and the row parameters (placeholders)
        rho = np.empty(K1)
        multiplicity = tuple(int(m) for m in opts["multiplicity"]) if opts.get("multiplicity") is not None else ()
        row_params = (0.0,) * (2 + len(opts.get("tangents") or {}) + len(opts.get("merge") or ()))

    rows = _rows(_Res, n1, opts)
    return tuple((d, d.get("kind") == "tangent") for d in rows)


def _filler(template: tuple):
    """``params -> constraint records``: fresh dicts and lists per spline (none shared between splines)."""
    if len(template) == 2 and all(t for _, t in template):  # the common case: the two end tangents
        (a, _), (b, _) = template
        ca, la, cb, lb = a["cols"][0], a["label"], b["cols"][0], b["label"]

        def fill(par):
            return ({"kind": "tangent", "cols": [ca], "params": [par[0]], "label": la, "target": "theta"},
                    {"kind": "tangent", "cols": [cb], "params": [par[1]], "label": lb, "target": "theta"})

        if all(tuple(d) == ("kind", "cols", "params", "label", "target") and d["target"] == "theta"
               and len(d["cols"]) == 1 for d, _ in template):
            return fill

    if len(template) == 2 and all(not t and tuple(d) == ("kind", "cols", "params", "label") and d["params"] == []
                                  for d, t in template):  # the default not-a-knot ends: two merge rows
        (a, _), (b, _) = template
        ka, ca, la, kb, cb, lb = a["kind"], a["cols"], a["label"], b["kind"], b["cols"], b["label"]

        def fill_merges(par):
            return ({"kind": ka, "cols": [*ca], "params": [], "label": la},
                    {"kind": kb, "cols": [*cb], "params": [], "label": lb})

        return fill_merges

    def fill_any(par):
        out = []
        for (d, tangent), v in zip(template, par):
            e = dict(d)
            e["cols"] = list(d["cols"])
            e["params"] = [v] if tangent else list(d["params"])
            out.append(e)
        return tuple(out)

    return fill_any


# ----------------------------------------------------------------------------- the thin path
#: the compiled modules of the thin path once loaded, by family (its one look-up per call)
_THIN_MODULES: dict = {}


def _thin_module(family: str = "logspiral"):
    mod = _THIN_MODULES.get(family)
    if mod is None:
        from ..codegen.whole_solve import _module_or_reason

        mod = _module_or_reason(family)[0]
        if mod is None or not hasattr(mod, "thin"):
            return None
        _THIN_MODULES[family] = mod
    return mod


_NDARRAY = np.ndarray


def interpolate_thin(points, backend, tol, maxiter, pole: bool = False, auto: bool = False):
    """``interpolate(points)`` with no options, in as few Python calls as it can be: ``(spline,
    flagged)``, or None where anything is out of the ordinary (the caller then takes its general
    route, which gives the same spline: this is that route's compiled branch with its steps inlined).

    The steps are those of :func:`interpolate_compiled` for the default options (log spirals,
    not-a-knot ends: spans 0, 1 and n − 2, n − 1 merged; the cubic's end tangents for three points) and
    the same floating-point operations, all in one call of the compiled module's ``thin`` (see
    ``whole_solve_engine.c``): the points read (a float64 array as it is), the solve frame
    (:meth:`Frame.of <symspiral.core.problem.Frame.of>`: no shift, a power-of-two scale, so ``q = p / h``),
    the solve, the unknowns in data units and the loop screen; then the
    :class:`~symspiral.core.spline.Spline` is made from one array by one dict (what it derives
    from them, it computes when asked).  ``flagged``: the loop screen of
    ``core.solver._warn_loops`` (a span longer than 2.5 chords or turning by more than 2π, a
    log-spiral span turning by |θ_b − θ_a|) says the spline is to be measured.  ``polish=None`` is
    False here, as there: the system is square and the family the log spiral.

    ``backend="auto"`` takes the compiled solve where its module is loaded (built or shipped), as
    :func:`~symspiral.core.solver.resolve_backend` says; the compiler is looked up only to build it.

    ``pole``: where the log-spiral Newton did not converge because a merged end heads for its pole,
    ``(Pole, None)`` instead of None (:func:`_thin_pole`: ``interpolate`` then takes ``kind="auto"``'s
    clothoid spline without solving the log spirals again).  ``auto`` (with ``pole``): that clothoid
    spline made here, as ``core.solver._auto_after_pole`` makes it (the clothoid module's ``thin``, the
    failed run's steps, route and residuals first), ``(spline, flagged)``; where that call declines,
    ``(Pole, None)`` as without ``auto``.  The pole screen is the engine's (``thin``'s verdict, the
    same comparisons as :func:`_pole_knot` on the same doubles), so that the failed run costs no numpy
    call here.
    """
    if type(backend) is not str or (backend != "auto" and backend != "c" and backend != "compiled"):
        return None
    if type(tol) is not float or not 0.0 < tol <= 0.1 or type(maxiter) is not int or not 0 <= maxiter <= 100_000:
        return None
    mod = _THIN_MODULES.get("logspiral") or _thin_module()
    if mod is None:
        return None
    p = points if type(points) is _NDARRAY else _points(points)
    if p is None:
        return None
    out = np.empty(3 * (p.size >> 1) + 2)  # (n1, 2) points: 3 n1 - 1 unknowns (a wrong shape: declined)
    r = mod.thin(p, 0, tol, maxiter, out, True, POLE_RADIUS, POLE_STEPS) if pole else mod.thin(p, 0, tol, maxiter, out)
    if r.__class__ is int:  # declined, or an array of another dtype: _thin_again (the rare case only)
        if r != -1 or p is not points:
            return None
        p, out, r = _thin_again(mod, points, 0, tol, maxiter)
        if p is None:
            return None
    if r.__class__ is list:  # the log-spiral Newton did not converge: a merged end at its pole, or decline
        if r[4] < 0:
            return None
        if auto:
            thin = interpolate_thin_clothoid(points, backend, tol, maxiter)
            if thin is not None:  # core.solver._after_runs: the failed run first
                d = thin[0].__dict__
                d["routes"] = (("compiled", r[1]), ("clothoid: compiled", d["iterations"]))
                d["iterations"] += r[1]
                d["residual_history"] = r[3] + d["residual_history"]
                return thin
        return _thin_pole(p, out, r)
    n, it, res, hist, flagged, a0, a1 = r
    if n >= 3:  # not-a-knot: fresh records per spline (none shared); the merge rows have no parameters
        a, b = _MERGE_RECORDS.get(n) or _merge_records(n)
        records = ({"kind": "merge", "cols": [*a["cols"]], "params": [], "label": a["label"]},
                   {"kind": "merge", "cols": [*b["cols"]], "params": [], "label": b["label"]})
    else:  # three points: the cubic's end tangents
        records = ({"kind": "tangent", "cols": [5], "params": [a0], "label": "tangent at point 0", "target": "theta"},
                   {"kind": "tangent", "cols": [7], "params": [a1], "label": "tangent at point 2", "target": "theta"})
    cls, plain = _SPLINE or _spline_class()
    spline = object.__new__(cls)
    spline.__dict__.update({**plain, "points": p, "rho": out[:n + 1], "ds": out[n + 1:2 * n + 1],
                            "theta": out[2 * n + 1:3 * n + 2], "multiplicity": (1,) * (n + 1),
                            "families": ("logspiral",) * n, "iterations": it, "residual": res,
                            "residual_history": hist, "constraints": records})
    return spline, bool(flagged)


def _thin_pole(p: np.ndarray, out: np.ndarray, failed: list):
    """:func:`interpolate_thin` where the compiled Newton did not converge and a merged end heads for its
    pole (``failed``: the ``thin`` entry's [status, iterations, residual, history, knot], the knot its
    verdict of :func:`_pole_knot`, its last iterate in ``out``, solve frame): ``(Pole, None)``, as
    :func:`interpolate_compiled` would find by solving again (the same run: the same entry of the
    engine on the same framed points), so that ``interpolate`` takes ``kind="auto"``'s clothoid at
    once."""
    n = len(p) - 1
    _, it, res, hist, j = failed
    return Pole(out[:3 * n + 2].copy(), int(it), float(res), tuple(hist), int(j)), None


def interpolate_thin_clothoid(points, backend, tol, maxiter):
    """``interpolate(points, kind="clothoid")`` (open, not-a-knot ends) in as few Python calls as it can
    be, as :func:`interpolate_thin`: ``(spline, flagged)``, or None where anything is out of the ordinary.

    The steps of :func:`interpolate_compiled` for these options (spans 0, 1 and n − 2, n − 1 merged on
    the knot curvatures, :func:`_ends_resolved`; the cubic's end tangents for three points;
    :func:`_spline`'s κ / h and 1 / κ) and the screens of ``core.solver.interpolate`` after it, in one
    call of the clothoid module's ``thin``.  Declined (None), so that ``interpolate`` takes its route,
    which then does what it did: a run that did not converge (the general path from its own start, then
    the cubic's ends), and a span near a loop (``_looping_spans``: solved again from the minimal G1
    clothoids).  ``flagged``: ``_warn_loops``'s figures, or a point where the data turn back
    (``_any_reversal``), say the spline is to be measured.
    """
    if type(backend) is not str or (backend != "auto" and backend != "c" and backend != "compiled"):
        return None
    if type(tol) is not float or not 0.0 < tol <= 0.1 or type(maxiter) is not int or not 0 <= maxiter <= 100_000:
        return None
    mod = _THIN_MODULES.get("clothoid") or _thin_module("clothoid")
    if mod is None:
        return None
    p = points if type(points) is _NDARRAY else _points(points)
    if p is None:
        return None
    out = np.empty(4 * (p.size >> 1))  # (n1, 2) points: 4 n1 - 1 values (a wrong shape: declined)
    r = mod.thin(p, 0, tol, maxiter, out)
    if r.__class__ is int:
        if r != -1 or p is not points:
            return None
        p, out, r = _thin_again(mod, points, 0, tol, maxiter, curvature=True)
        if p is None:
            return None
    n, it, res, hist, flagged, a0, a1 = r
    if n >= 3:
        a, b = _MERGE_RECORDS.get(n) or _merge_records(n)
        records = ({"kind": "merge", "cols": [*a["cols"]], "params": [], "label": a["label"]},
                   {"kind": "merge", "cols": [*b["cols"]], "params": [], "label": b["label"]})
    else:  # three points: the cubic's end tangents
        records = ({"kind": "tangent", "cols": [5], "params": [a0], "label": "tangent at point 0", "target": "theta"},
                   {"kind": "tangent", "cols": [7], "params": [a1], "label": "tangent at point 2", "target": "theta"})
    cls, plain = _SPLINE or _spline_class()
    spline = object.__new__(cls)
    # out: kappa (n + 1) | ds (n) | theta (n + 1) | rho (n + 1)
    spline.__dict__.update({**plain, "points": p, "kappa": out[:n + 1], "ds": out[n + 1:2 * n + 1],
                            "theta": out[2 * n + 1:3 * n + 2], "rho": out[3 * n + 2:4 * n + 3],
                            "multiplicity": (1,) * (n + 1), "families": ("clothoid",) * n, "iterations": it,
                            "residual": res, "residual_history": hist, "constraints": records})
    return spline, bool(flagged)


def interpolate_thin_closed(points, kind, backend, tol, maxiter):
    """``interpolate(points, closed=True, kind=kind)`` (``kind`` "auto", "logspiral" or "clothoid") in
    as few Python calls as it can be, as :func:`interpolate_thin`: ``(spline, flagged)`` or None.

    The steps of :func:`interpolate_compiled` for a closed contour (:func:`_closed_compiled`: a
    repeated first point dropped, the contour closed and framed, the bordered band solve) and the
    screens of ``core.solver.interpolate`` after it, in one call of the compiled module's ``thin``:
    a clothoid contour with a span near a loop (``_looping_spans``), which ``interpolate`` solves
    again from another start, is declined here; ``flagged``: ``_warn_loops``'s figures or a point where
    the data turn back say the spline is to be measured.
    """
    if type(backend) is not str or (backend != "auto" and backend != "c" and backend != "compiled"):
        return None
    if type(tol) is not float or not 0.0 < tol <= 0.1 or type(maxiter) is not int or not 0 <= maxiter <= 100_000:
        return None
    if type(kind) is not str:
        return None
    if kind == "clothoid":
        family = "clothoid"
    elif kind == "auto" or kind == "logspiral":
        family = "logspiral"
    else:
        return None
    mod = _THIN_MODULES.get(family) or _thin_module(family)
    if mod is None:
        return None
    p = points if type(points) is _NDARRAY else _points(points)
    if p is None:
        return None
    out = np.empty(6 * (p.size >> 1) + 6)  # the closed points and unknowns (_thin_size)
    r = mod.thin(p, 1, tol, maxiter, out)
    if r.__class__ is int:
        if r != -1 or p is not points:
            return None
        p, out, r = _thin_again(mod, points, 1, tol, maxiter)
        if p is None:
            return None
    n, it, res, hist, flagged, winding, chord = r
    k1, m = n + 1, 2 * n + 2
    tangent, knots = _SEAM_LABELS or _seam_labels()
    cls, plain = _SPLINE or _spline_class()
    spline = object.__new__(cls)
    # out: the closed points (k1, 2) | rho or kappa (k1) | ds (n) | theta (k1) | rho (k1, clothoid)
    d = {**plain, "points": out[:m].reshape(k1, 2), "ds": out[m + k1:m + k1 + n],
         "theta": out[m + k1 + n:m + 3 * n + 2], "multiplicity": (1,) * k1, "families": (family,) * n,
         "iterations": it, "residual": res, "residual_history": hist, "closed": True}
    if family == "clothoid":
        d["kappa"] = out[m:m + k1]
        d["rho"] = out[m + 3 * n + 2:m + 4 * n + 3]
        d["constraints"] = ({"kind": "seam_tangent", "cols": [2 * n + 1, 3 * n + 1], "params": [winding],
                             "label": tangent},
                            {"kind": "seam_curvature", "cols": [0, n], "params": [chord], "label": knots})
    else:
        d["rho"] = out[m:m + k1]
        d["constraints"] = ({"kind": "seam_tangent", "cols": [2 * n + 1, 3 * n + 1], "params": [winding],
                             "label": tangent},
                            {"kind": "seam_radius", "cols": [0, n], "params": [], "label": knots})
    spline.__dict__.update(d)
    return spline, bool(flagged)


def _thin_size(n1: int, closed: int, curvature: bool = False) -> int:
    """The length of the compiled ``thin`` entry's output for ``n1`` points: open, 3 n1 − 1 unknowns (and 3
    spare), or with curvature knots their 3 n1 − 1 and the n1 radii (and 1 spare); closed, the closed
    points (n1 + 1, 2) and their unknowns, 6 (n1 + 1)."""
    return 6 * n1 + 6 if closed else (4 * n1 if curvature else 3 * n1 + 2)


def _thin_again(mod, points, closed: int, tol: float, maxiter: int, curvature: bool = False) -> tuple:
    """The compiled ``thin`` call once more for an array it could not read as it is (another dtype or
    byte order: read as floats, as the general path reads it): ``(p, out, result)``, or three Nones.

    Both thin paths call ``thin`` themselves first and come here only for that case, so the common call
    costs no Python call beyond the compiled one; the retry, which both took, is written once here."""
    p = _points(points)
    if p is None:
        return None, None, None
    out = np.empty(_thin_size(len(p), closed, curvature))
    r = mod.thin(p, closed, tol, maxiter, out)
    if r.__class__ is int:
        return None, None, None
    return p, out, r


_MERGE_RECORDS: dict = {}


def _merge_records(n: int) -> tuple:
    """The two merge records of the default end condition for ``n`` spans (as ``_rows`` records
    ``merge=[0, n - 2]``), kept per ``n``."""
    records = _MERGE_RECORDS.get(n)
    if records is not None:
        return records
    from symspiral.core.constraints import Layout, Merge, resolve, row_to_dict

    layout = Layout((1,) * (n + 1))
    # single knots: Layout.k = cumsum(ones) - 1 is 0 .. n; given to its cache, as the cumsum of the tuple
    # (its conversion to an array) had cost 0.09 s at 10^6 points
    layout.__dict__["k"] = np.arange(n + 1)
    rows = resolve([Merge(0), Merge(n - 2)], layout)
    records = tuple(row_to_dict(r) for r in rows)
    assert len(records) == 2 and all(tuple(d) == ("kind", "cols", "params", "label") and d["kind"] == "merge"
                                     and d["params"] == [] for d in records)
    if len(_MERGE_RECORDS) < 1024:
        _MERGE_RECORDS[n] = records
    return records


_SPLINE: list = []  # the Spline class and its fields' defaults (fields with a default factory: none)
_SEAM_LABELS: tuple = ()


def _spline_class():
    cls, plain, made = _spline_defaults()
    if made:  # a field made by a factory would be shared between splines here: build them fully
        raise RuntimeError("Spline fields with a default factory: interpolate_thin must make them")
    _SPLINE.extend((cls, plain))
    return cls, plain


def _seam_labels() -> tuple:
    global _SEAM_LABELS
    from symspiral.core.constraints import SEAM_LABELS

    _SEAM_LABELS = tuple(SEAM_LABELS)
    return _SEAM_LABELS
