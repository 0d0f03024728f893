"""The compiled route of :func:`~symspiral.core.solver.interpolate` and ``interpolate_many``.

Where the options are ones the compiled whole solve covers (:func:`symspiral.codegen.whole_solve.
compiled_covers`: log-spiral spans, end tangents, pins of tangents, radii and curvatures, merges,
double knots), the points go to the solve frame (:class:`~symspiral.core.problem.Frame`), one
compiled call does the checks, the cubic start and Newton, and the :class:`~symspiral.core.spline.Spline`
is built from its arrays directly.  ``kind="auto"`` takes this route too: on data that do not
inflect it means log spirals everywhere; where they do, the compiled solve declines (it checks the
turning) and the general path puts its clothoid spans in.  Anything the compiled solve declines, or
does not bring to convergence, goes on in the general path (from the compiled iterate in the second
case), so no input fares worse than there.
"""

from __future__ import annotations

import math
from typing import Optional, Sequence

import numpy as np

__all__ = ["fast_options", "interpolate_compiled", "interpolate_many_compiled"]

_COVERED = {"end_tangents", "tangents", "radii", "curvatures", "merge", "multiplicity", "kind"}


_DEFAULTS = {"constraints": (), "span_kinds": None, "segments_per_span": 1, "release": (), "formulation": "full",
             "alpha": None}


def _is_default(key, value) -> bool:
    if key not in _DEFAULTS:
        return False
    d = _DEFAULTS[key]
    if d is None or d == ():
        return value is None or (isinstance(value, (list, tuple, dict)) and len(value) == 0)
    return type(value) is type(d) and value == d


def fast_options(options: dict) -> Optional[dict]:
    """The compiled solve's options for these ``interpolate`` options, or None when not covered
    (or odd in any way: the general path then checks them and names what is wrong)."""
    try:
        return _fast_options(options)
    except (TypeError, ValueError, OverflowError, AttributeError):
        return None


def _fast_options(options: dict) -> Optional[dict]:
    options = {k: v for k, v in options.items() if not _is_default(k, v)}
    if not set(options) <= _COVERED:
        return None
    kind = options.get("kind", "auto")
    if kind not in ("auto", "logspiral", "clothoid"):
        return None
    end = options.get("end_tangents", "cubic")
    if isinstance(end, str):
        if end not in ("cubic", "free"):
            return None
    else:
        try:
            a0, a1 = end
        except (TypeError, ValueError):
            return None
        if not all(isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
                   and math.isfinite(v) for v in (a0, a1)):
            return None
    for name in ("tangents", "radii", "curvatures"):
        m = options.get(name)
        if m is None:
            continue
        if not isinstance(m, dict):
            return None
        for i, v in m.items():
            val = v[0] if isinstance(v, (tuple, list)) and len(v) == 2 else v
            if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or abs(int(i)) > 2**31 \
                    or isinstance(val, bool) \
                    or not isinstance(val, (int, float, np.integer, np.floating)) or not math.isfinite(val):
                return None  # the general path names the bad value
    merge = options.get("merge", ())
    if isinstance(merge, (str, bytes)) or not all(isinstance(i, (int, np.integer)) and not isinstance(i, bool)
                                                  and abs(int(i)) <= 2**31 for i in merge):
        return None
    mult = options.get("multiplicity")
    if mult is not None and (isinstance(mult, (str, bytes, dict)) or not all(
            isinstance(m, (int, np.integer)) and not isinstance(m, bool) and m in (1, 2) for m in mult)):
        return None
    out = {k: v for k, v in options.items() if k != "kind"}
    if kind == "clothoid":
        if out.get("radii") or out.get("curvatures") or out.get("merge") or out.get("multiplicity"):
            return None  # the compiled clothoid solve takes single knots and tangent pins only
        out["family"] = "clothoid"
    return out


def _frame(p: np.ndarray):
    """``(centre, scale)`` of :meth:`Frame.of <symspiral.core.problem.Frame.of>`, or None for points
    without a finite, positive extent (the general path names what is wrong with them)."""
    from .problem import Frame

    f = Frame.of(p)
    if not (np.isfinite(f.centre).all() and np.ptp(p, axis=0).max() > 0):  # a nan or inf reaches the centre
        return None
    return f.centre, f.scale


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
    params = list(res.row_params)
    simple = not (opts.get("tangents") or opts.get("radii") or opts.get("curvatures") or opts.get("merge"))
    if simple and K1 == n + 1:
        if end == "free":
            return ()
        th0, thn = K1 + n, K1 + 2 * n
        return ({"kind": "tangent", "cols": [th0], "params": [params[0]], "label": "tangent at point 0",
                 "target": "theta"},
                {"kind": "tangent", "cols": [thn], "params": [params[1]], "label": f"tangent at point {n}",
                 "target": "theta"})
    m = res.multiplicity or (1,) * p_len
    lay = Layout(tuple(m))
    cons = [] if end == "free" else [Tangent(0, 0.0), Tangent(n, 0.0)]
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


def _spline(res, p: np.ndarray, h: float, opts: dict):
    from symspiral.core.spline import Spline

    n = len(p) - 1
    common = dict(points=p, ds=res.ds * h, theta=res.theta.copy(), multiplicity=res.multiplicity or (1,) * (n + 1),
                  iterations=int(res.iterations), residual=float(res.residual), converged=True,
                  residual_history=tuple(res.history), constraints=_rows(res, len(p), opts))
    if opts.get("family") == "clothoid":  # the knot unknowns are curvatures (frame units: κ·h)
        kappa = res.rho / h
        with np.errstate(divide="ignore"):
            return Spline(rho=1.0 / kappa, kappa=kappa, families=("clothoid",) * n, **common)
    return Spline(rho=res.rho * h, families=("logspiral",) * n, **common)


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


def interpolate_compiled(points, options: dict, tol: float, maxiter: int):
    """``(spline, None)`` when the compiled solve converged; ``(None, u)`` with its frame iterate when it
    ran but did not converge; ``(None, None)`` when it declined (or is not available)."""
    from ..codegen.whole_solve import compiled_solve

    opts = fast_options(options)
    if opts is None:
        return None, None
    p = _points(points)
    if p is None:
        return None, None
    fr = _frame(p)
    if fr is None:
        return None, None
    c, h = fr
    q = (p - c) / h
    res = compiled_solve(q, tol=tol, maxiter=maxiter, **_scaled(opts, h))
    if res is None or res.status == "not handled":
        return None, None
    if not res.converged:
        return None, res.u
    return _spline(res, p, h, opts), None


def interpolate_many_compiled(point_sets: Sequence, options: dict, tol: float, maxiter: int) -> Optional[list]:
    """The compiled batch: one call for every point set; entries the compiled solve declined or did
    not converge are None (the caller solves those by the general path)."""
    from ..codegen.whole_solve import compiled_solve_many

    opts = fast_options(options)
    if opts is None or opts.get("radii") or opts.get("curvatures"):
        return None  # radii and curvatures scale with each set's frame: not one set of options
    frames, qs, ps = [], [], []
    for pts in point_sets:
        p = _points(pts)
        fr = _frame(p) if p is not None else None
        if fr is None:
            frames.append(None)
            ps.append(None)
            qs.append(np.empty((0, 2)))
            continue
        frames.append(fr)
        ps.append(p)
        qs.append((p - fr[0]) / fr[1])
    res = compiled_solve_many(qs, tol=tol, maxiter=maxiter, **opts)
    if res is None:
        return None
    out = []
    for r, p, fr in zip(res, ps, frames):
        out.append(_spline(r, p, fr[1], opts) if fr is not None and r.converged else None)
    return out
