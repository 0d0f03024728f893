"""How :func:`symspiral.fit` treats span families other than the clothoid and the log spiral.

**Knot moving in clothoid spans** (:func:`knot_moving`).  The Levenberg–Marquardt passes that move a
fit's knots (:func:`symspiral.core.fit._lm_fit`) evaluate every span row and every foot point at
each trial step.  For a family whose chord is a quadrature (the log-aesthetic curves ``lac:ALPHA``,
declared families without a closed chord) a trial step that brings an end radius near zero (a pole of
the family) needs thousands of quadrature panels, and the removal passes try many such steps.  The
knots are therefore moved and removed with clothoid spans (closed-form kernels), from the family's start
converted to clothoids (the same knots, curvatures, lengths and angles; the constraint restoration at
the start of a pass makes it curvature-continuous).  The knots found are then given the requested
family: its interpolant of the moved knots (with the clothoid fit's end tangents) starts one
Levenberg–Marquardt pass in that family (no removal), the local correction of the difference between
the two families on the same knots, when that interpolant is within 2 ``tol`` of the data (farther, one
local pass rarely reaches ``tol`` and its trial steps head for the family's poles).  The result is
measured on the spline returned, so it is kept only when within ``tol`` (the caller's check, as for
any moved fit); otherwise the fit without moved knots stands.

**Inflections** (:func:`inflection_spans`).  A log spiral, a log-aesthetic curve and a declared radius
family cannot pass an inflection: where the knots of a fit's interpolant turn in opposite directions the span between them is
made a clothoid span, the rule of ``kind="auto"`` (Kuroda et al. 1998, sec. 6.1), instead of the
interpolation refusing the knots; ``spline.families`` says which spans are clothoids.

**Interpolants with clothoid spans** (:func:`mixed_interpolant`).  The compiled whole solve takes one
family; the general Newton on a radius family with clothoid spans, from its own start, often wanders (the
Jacobian singular after 50 steps) and then retries pins by continuation: 14–20 s for ``lac:2`` on 2,000
noisy points of a sine, most of it in interpolants that failed.  Such an interpolant is started instead from the
clothoid interpolant of the same knots and end tangents (compiled, O(n)): a G2 curve through the same
points, near the family's where both exist.  A span whose clothoid curvature changes sign, comes near
zero or turns against the knots' polygon is made a clothoid span too (no radius span can follow it there:
its radii keep one sign); Newton from that start converges in 5–9 steps on the sets measured.  When it
does not, a growth's subset counts as failed (:func:`symspiral.core.fit_grow.grow` takes a denser one, as
after any failure: the general path failed there too wherever measured, after seconds of continuation);
the other callers run the general path as before.

**Where the clothoid spans go** (:func:`fairer_on_clothoid_knots`).  Placed by the turning of a noisy
fit's knots, the clothoid spans sit where the noise inflects, and the family's spans beside them keep the
noise's curvature signs (a radius knot cannot change sign: the fair step cannot remove those extrema;
a noisy ellipse arc gave 10 curvature extrema where the curve has 1).  So on open inflecting data a
radius family's fit is also tried on the knots of the clothoid fit (whose fair step may change any
sign): the family's interpolant of those knots, with clothoid spans where that fit's curvature changes
sign (or the knots' polygon turns), kept when within ``tol`` with fewer curvature extrema.  That clothoid
fit's coarse start is compiled (:func:`start_backend`), as the family's own fit's: the clothoid's numpy
kernels, derived by sympy on a process's first use, were most of that fit's cost inside a ``lac:2`` fit.
The interpolant is made before the family's fair step (:class:`ClothoidKnots`, each interpolant once):
a fair step's curve is kept over it only with as few extrema or fewer, so the step looks only for
patterns that simple (``fit_fair.fair_fit(..., below=)``; a noisy 2,000-point ``lac:2`` sine: 0.14 s
against 0.26 s, the same fit).  Where that interpolant has no more curvature extrema than the clothoid fit
itself and no more spans than the family's own grown fit, that interpolant is the fit's result, as a fair
step's result would be (``fit._ROUTE_AS_FAIR``:
neither the family's fair step nor its knot moving run): the clothoid fit's search could change any span's
curvature sign, the family's radius spans cannot, and on the held-out fits measured that step found a tie
at best (benchmarks/results/fit_families.md).
"""

from __future__ import annotations

import contextvars

import numpy as np

__all__ = ["knot_moving", "quadrature_family", "inflection_spans", "start_backend", "fairer_on_clothoid_knots",
           "ClothoidKnots", "clothoid_route", "mixed_interpolant", "route_result"]

_REACH = 2.0  # the family's interpolant of the moved knots gets its local pass when within this many tol


def quadrature_family(families, backend: str = "auto") -> bool:
    """Whether any of ``families`` has a quadrature chord (no closed-form span kernels)."""
    from ..codegen.kernels import family_kernels

    return any(family_kernels(f, backend).method != "closed" for f in dict.fromkeys(families))


# set while a radius family's fit runs its clothoid fit (fairer_on_clothoid_knots): that fit's start is compiled
_COMPILED_START: contextvars.ContextVar = contextvars.ContextVar("compiled_start", default=False)


def start_backend(key: str, backend: str = "auto") -> str:
    """The back end of a fit's coarse start interpolant in family ``key``: numpy for closed-chord families
    (as it has always been), the compiled kernels the fit itself uses for quadrature families (their numpy
    kernels are derived by sympy on first use: about 2 s of CPU per process for ``lac:2``, a first fit's
    largest cost), unless the fit was asked for numpy kernels (``backend``).  The clothoid fit that
    :func:`fairer_on_clothoid_knots` runs inside a quadrature family's fit starts compiled too: the clothoid's
    numpy kernels, derived on first use, were 0.5-1.1 s of a noisy 600-point ``lac:2`` sine's 1.3-1.4 s."""
    if backend == "numpy":
        return "numpy"
    return "auto" if _COMPILED_START.get() or quadrature_family((key,), "auto") else "numpy"


def _as_family(state, families):
    """``state``'s knots, curvatures, lengths and angles with ``families`` on its spans."""
    from .fit_points import _make_state

    return _make_state(tuple(families), state.curvature().copy(), state.L().copy(), state.theta().copy(),
                       state.xy().copy(), state.closed)


def _foot_guess(state, q):
    """Each data point's span and fraction by arclength: the data's chord-length parameter scaled to the
    spline's length (a start the foot-point Newton refines, hopping to neighbouring spans)."""
    from .fit_points import _chord_params

    s = _chord_params(q, state.closed)
    s = s[: len(q)] * (float(np.sum(state.L())) / s[-1])
    knots = np.concatenate([[0.0], np.cumsum(state.L())])
    spans = np.clip(np.searchsorted(knots, s, side="right") - 1, 0, state.n - 1)
    t = np.clip((s - knots[spans]) / state.L()[spans], 0.0, 1.0)
    return spans, t


def _interpolant(z, family, closed, end_tangents, backend):
    """The fit state of the ``family`` interpolant of the knots ``z`` (None when it loops)."""
    opts = dict(kind=family, backend=backend, polish=False, closed=True) if closed else \
        dict(kind=family, backend=backend, polish=False, end_tangents=tuple(end_tangents))
    opts.update(inflection_spans(family, z, closed))
    st = _interpolant_state(z, family, opts, backend, closed)
    return None if st is None else st[0]


def knot_moving(lm_fit, start, qf, frame, tol_f, closed, end_tangents, backend, ends, passes, progress, key,
                budget, action):
    """``lm_fit(start, ...)`` (:func:`symspiral.core.fit._lm_fit`, same arguments), for a quadrature family
    with the knots moved in clothoid spans and one pass in the family at the end (the module's docstring).

    Returns the :class:`~symspiral.core.fit_result.FitResult` of the moved fit, or None when a pass
    failed or left ``tol``."""
    from ..errors import ConvergenceError, InputError
    from .fit_points import _evaluate, _project

    state0 = start[0]
    if not quadrature_family(state0.families, backend):
        return lm_fit(start, qf, frame, tol_f, closed, end_tangents, backend, ends, passes, progress, key,
                      budget, action)
    fams = state0.families
    clo = _as_family(state0, ("clothoid",) * state0.n)
    moved = lm_fit((clo, start[1], start[2]), qf, frame, tol_f, closed, end_tangents, backend, ends, passes,
                   progress, "clothoid", budget, f"{action} (clothoid spans)")
    if moved is None:
        return None
    sp = moved.spline
    family = fams[0] if len(set(fams)) == 1 else None
    if family is None:  # (mixed families: not from a grown fit of one kind) the clothoid fit stands
        return None
    # the family's interpolant of the moved knots, with the clothoid fit's end tangents (open curves)
    z = frame.to_frame(np.asarray(sp.points, float))
    th = np.asarray(sp.theta, float)
    if closed:
        z, ends_t = z[:-1], None
    else:
        ends_t = end_tangents if end_tangents is not None else (float(th[0]), float(th[-1]))
    try:
        st = _interpolant(z, family, closed, ends_t, backend)
        if st is None:
            return None
        spans, t = _project(st, st.u, qf, *_foot_guess(st, qf), backend, sweeps=8)
        far = np.hypot(*(qf - _evaluate(st, st.u, spans, t, backend=backend)["p"]).T).max()
    except (ConvergenceError, InputError, ValueError, np.linalg.LinAlgError):
        return None
    if not far <= _REACH * tol_f:  # the family differs too much on these knots for one local pass
        return None
    # one pass in the family from there (budget 1: no knot removal in it)
    res = lm_fit((st, spans, t), qf, frame, tol_f, closed, end_tangents, backend, ends, list(moved.passes),
                 progress, key, 1, f"{family} spans on the moved knots")
    if res is None or not res.max_distance <= tol_f * frame.scale:
        return None
    return res


def inflection_spans(key: str, points, closed: bool) -> dict:
    """Interpolation options for a fit of family ``key`` through ``points`` (its knots): for a family whose
    end values are radii (the log spiral, ``lac:ALPHA``, declared radius families), which cannot inflect,
    ``{"span_kinds": {i: "clothoid"}}`` on each span i whose ends turn in opposite
    directions (or where three knots are collinear), the rule of ``kind="auto"``
    (:func:`symspiral.core.problem.span_families`; Kuroda et al. 1998, sec. 6.1: a clothoid span at an
    inflection); else ``{}`` (the spline is the family's alone)."""
    from ..families import get_family
    from .problem import inflecting_spans

    if key == "auto":
        return {}
    fam = get_family(key)
    # (the log-aesthetic curves too: a lac span beside an inflection's clothoid span often has an end radius
    # near zero, its curvature's pole, whose chord the quadrature integrates on a mesh graded towards it)
    if fam.end_values == "curvature":
        return {}
    p = np.asarray(points, float)
    if len(p) < 3:
        return {}
    if closed:  # the turning at every knot, the first between the last and the second
        d = np.diff(np.vstack([p[-1:], p, p[:1]]), axis=0)
    else:
        d = np.diff(p, axis=0)
    cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
    sine = cross / np.maximum(np.hypot(*d[:-1].T) * np.hypot(*d[1:].T), 1e-300)  # at knots 1..n-1 / 0..n-1
    bad = inflecting_spans(sine, closed)
    return {"span_kinds": {int(i): "clothoid" for i in np.flatnonzero(bad)}} if bad.any() else {}


def _clothoid_kinds(kinds: dict, kappa: np.ndarray, span_sign) -> dict:
    """``kinds`` with a clothoid on every span where the clothoid interpolant's curvature ``kappa`` (at
    the knots) changes sign, comes within 1e-6 of its largest magnitude of zero, or has the other sign
    than the span's turning ``span_sign`` (0 where free): no radius span can take those values."""
    out = dict(kinds)
    ka, kb = kappa[:-1], kappa[1:]
    flat = np.minimum(np.abs(ka), np.abs(kb)) < 1e-6 * max(float(np.abs(kappa).max()), 1e-300)
    against = (span_sign != 0) & ((np.sign(ka) != span_sign) | (np.sign(kb) != span_sign))
    for i in np.flatnonzero((ka * kb <= 0) | flat | against).tolist():
        out[int(i)] = "clothoid"
    return out


def mixed_interpolant(points, key: str, opts: dict, backend: str):
    """The interpolant of ``points`` in the radius family ``key`` with the clothoid spans of
    ``opts["span_kinds"]`` (``opts`` as for :func:`symspiral.interpolate`; a closed contour's start is the
    periodic clothoid interpolant), started from the clothoid interpolant of the same points and end tangents, with
    clothoid spans added where that one's curvature says so (the module's docstring); None when that
    start is not available or its Newton does not converge (the caller then interpolates as before).
    A LoopWarning is issued as :func:`symspiral.interpolate` issues it; an InputError of the problem
    itself (the points, the options) is raised as :func:`symspiral.interpolate` raises it."""
    from ..errors import ConvergenceError, InputError
    from .solver import (Solution, _finished, _newton_on, _polished, _warn_loops, build_problem, interpolate,
                         resolve_backend, spline_from_solution)

    shape = {k: v for k, v in opts.items() if k not in ("backend", "polish")}
    prob = build_problem(points, **shape)  # (an InputError here is the general path's own: raised)
    try:
        lay = prob.layout
        if lay.free_points or lay.tangent_multiplicity or lay.T != lay.n or lay.K != lay.n:
            return None  # single knots and tangents only (the fit's interpolants)
        closed = bool(shape.get("closed"))
        u0 = prob.to_data_units(prob.u0)
        ends = (float(u0[lay.theta(0)]), float(u0[lay.theta(lay.n)]))
        clo = {k: v for k, v in shape.items() if k not in ("span_kinds", "kind", "end_tangents")}
        # tangents given at the ends (a fit's G1 joins) are the clothoid's end tangents, not also constraints
        # (two rows fixing one unknown: refused)
        tg = dict(clo.pop("tangents", None) or {})
        for k in list(tg):
            at = int(k) % (lay.n + 1) if isinstance(k, (int, np.integer)) else None
            if at in (0, lay.n) and isinstance(tg[k], (int, float, np.floating, np.integer)):
                ends = (float(tg.pop(k)), ends[1]) if at == 0 else (ends[0], float(tg.pop(k)))
        if tg:
            clo["tangents"] = tg
        with np.errstate(all="ignore"):  # (a closed contour: the periodic clothoid interpolant, no ends)
            sc = interpolate(points, kind="clothoid", **({} if closed else {"end_tangents": ends}), backend=backend,
                             polish=False, **clo)
        kappa = np.asarray(sc.kappa, float)
        if len(kappa) != lay.n + 1:
            return None
        kinds = dict(shape.get("span_kinds") or {})
        for _ in range(2):  # the spans' turning signs of the new problem checked once more
            ia, _ = lay.span_radii()
            sign = np.where(prob.layout.is_kappa[ia], 0.0, prob.knot_sign[ia])
            new = _clothoid_kinds(kinds, kappa, sign)
            if new == kinds:
                break
            kinds = new
            prob = build_problem(points, **dict(shape, span_kinds=kinds))
            lay = prob.layout
        u = np.empty(lay.size)
        isk = lay.is_kappa
        with np.errstate(divide="ignore"):
            u[: lay.K + 1] = np.where(isk, kappa, 1.0 / kappa)
        u[lay.ds(np.arange(lay.n))] = sc.ds
        u[lay.theta_knot(np.arange(lay.T + 1))] = sc.theta
        if not np.all(np.isfinite(u)):
            return None
        # Newton from that start alone (not solve()'s fallbacks from other starts and by continuation, which
        # cost seconds where this start fails: the caller decides what then)
        be = resolve_backend(backend)
        with np.errstate(all="ignore"):
            res = _newton_on(prob, prob.system(be), prob.to_frame_units(u), tol=1e-12, maxiter=50, callback=None)
        if not res.converged:
            return None
        x = res.x
        if prob.n_equations == prob.n_unknowns and prob.formulation == "full":
            x = _finished(prob.system(be), x, res.history)  # rows at their own rounding level, as solve()
        spline = spline_from_solution(Solution(prob, x, True, int(res.iterations), float(res.residual),
                                               [float(h) for h in res.history], res.message, list(prob.rows)))
    except (ConvergenceError, InputError, ValueError, np.linalg.LinAlgError):
        return None
    _warn_loops(spline)
    return _polished(spline, opts.get("polish"))


class ClothoidKnots:
    """The clothoid fit of a radius family's data and the family's interpolants of its knots
    (:func:`fairer_on_clothoid_knots`), each made once when first asked for: the fit may ask before its
    fair step (whose search then needs only patterns as simple as the interpolant found) and after it."""

    _RATIOS = (0.0, 0.5, 0.75)

    def __init__(self, q, tol, key, end_tangents, backend, fit):
        from ..errors import ConvergenceError, InputError

        self.q, self.tol, self.key, self.backend = q, tol, key, backend
        self.end_tangents = end_tangents
        self.clo = None
        self._tried: dict = {}
        flag = _COMPILED_START.set(True)  # (its coarse start compiled, as the family's: no numpy kernels derived)
        try:
            self.clo = fit(q, tol, kind="clothoid", end_tangents=end_tangents, backend=backend)
        except (ConvergenceError, InputError, ValueError, np.linalg.LinAlgError):
            self.clo = None
        finally:
            _COMPILED_START.reset(flag)

    def usable(self, extrema: int) -> bool:
        """Whether the clothoid fit has fewer curvature extrema than ``extrema`` (and no local knots)."""
        return self.clo is not None and not self.clo.local_knots and self.clo.fairness["extrema"] < extrema

    def _interpolant(self, ratio):
        """(spline, distances, extrema) of the family's interpolant of the clothoid fit's knots with
        clothoid spans by ``ratio`` (None when there is none or it is no fit in the family)."""
        from ..errors import ConvergenceError, InputError
        from .fairness import fairness
        from .fit_points import _evaluate, _project, end_distances

        if ratio in self._tried:
            return self._tried[ratio]
        sp = self.clo.spline
        z = np.asarray(sp.points, float)
        k = np.asarray(sp.kappa, float)
        end_tangents = self.end_tangents
        ends = end_tangents if end_tangents is not None else (float(sp.theta[0]), float(sp.theta[-1]))
        a, b = np.abs(k[:-1]), np.abs(k[1:])
        flat = np.minimum(a, b) < 1e-6 * np.abs(k).max()
        kinds = inflection_spans(self.key, z, False).get("span_kinds", {})
        for i in np.flatnonzero((k[:-1] * k[1:] <= 0) | flat | (np.minimum(a, b) < ratio * np.maximum(a, b))):
            kinds[int(i)] = "clothoid"
        out = None
        if not (ratio and len(kinds) > 0.5 * (len(z) - 1)):  # most spans clothoids: no longer a fit in the
            try:                                                # family asked for (inflections alone may)
                st = _interpolant_state(z, self.key, dict(kind=self.key, backend=self.backend,
                                                          end_tangents=tuple(ends), span_kinds=kinds), self.backend)
                if st is not None:
                    new, spline = st
                    spans, t = _project(new, new.u, self.q, *_foot_guess(new, self.q), self.backend, sweeps=12)
                    d = np.hypot(*(self.q - _evaluate(new, new.u, spans, t, backend=self.backend)["p"]).T)
                    d = end_distances(new, self.q, d, self.backend)
                    out = (spline, d, fairness(spline)["extrema"])
            except (ConvergenceError, InputError, ValueError, np.linalg.LinAlgError):
                out = None
        self._tried[ratio] = out
        return out

    def found(self, extrema: int):
        """(spline, distances, extrema): the fairest of the family's interpolants within tol with fewer
        curvature extrema than ``extrema``; None when none is.

        Clothoid spans where the clothoid fit inflects; failing that (no interpolant of the family, one over
        tol, or one with more extrema than the clothoid fit), also where its curvature changes by more than a
        factor 2, then 4/3, along a span: a shape the family's spans follow less closely (lac:2: ρ² linear in
        arclength), the interpolant then nearer the clothoid fit.  The fairest is kept, and one as fair as
        the clothoid fit ends the search (a noisy 2,000-point sine's clothoid fit of 34 knots, 2 extrema:
        11 extrema at a factor 2, 6 at 4/3)."""
        if not self.usable(extrema):
            return None
        best = None
        for ratio in self._RATIOS:
            got = self._interpolant(ratio)
            if got is None or not got[1].max() <= self.tol:
                continue
            if got[2] < (extrema if best is None else best[2]):
                best = got
            if got[2] <= self.clo.fairness["extrema"]:
                break  # as fair as the clothoid fit whose knots it takes
        return best


def clothoid_route(res_like, key, closed, end_tangents) -> bool:
    """Whether a fit (``res_like``: its spline, ``local_knots`` and curvature extrema as ``(spline, local,
    extrema)``) in family ``key`` is one :func:`fairer_on_clothoid_knots` may replace: an open curve of a
    radius family with clothoid spans, no local knots, more than one curvature extremum."""
    from ..families import get_family

    spline, local, extrema = res_like
    return not (closed or key == "auto" or get_family(key).end_values == "curvature" or local
                or "clothoid" not in spline.families or extrema <= 1)


def fairer_on_clothoid_knots(res, q, tol, key, closed, end_tangents, backend, fit, knots=None):
    """``res`` (a fit in the radius family ``key`` with clothoid spans at inflections), or the family's
    interpolant of the knots of the clothoid fit of the same data when it is within ``tol`` with fewer
    curvature extrema (the module's docstring); ``fit`` is :func:`symspiral.fit`.  Open curves only.
    ``knots``: the :class:`ClothoidKnots` of these data made before the fit's fair step, or None."""
    import dataclasses

    if not clothoid_route((res.spline, res.local_knots, res.fairness["extrema"]), key, closed, end_tangents):
        return res
    if knots is None:
        knots = ClothoidKnots(q, tol, key, end_tangents, backend, fit)
    found = knots.found(res.fairness["extrema"])
    if found is None:
        return res
    spline, d, _ = found
    out = dataclasses.replace(res, spline=spline, max_distance=float(d.max()), rms_distance=float(np.sqrt(np.mean(d * d))),
                              n_spans=spline.n_spans, distances=d, passes=_route_passes(res.passes, knots.clo, spline,
                                                                                        d, key))
    if out.fairness["extrema"] >= res.fairness["extrema"] or out.spline.warnings:
        return res
    return out


def _route_passes(passes, clo, spline, d, key) -> tuple:
    """``passes`` (the family's fit), the clothoid fit's (marked so), and the pass giving the family's spans
    the clothoid fit's knots (``spline``, its distances ``d``)."""
    return tuple(passes) + tuple(dict(p, action=f"{p['action']} (clothoid fit)") for p in clo.passes) + (
        {"pass": len(passes) + len(clo.passes) + 1, "spans": int(spline.n_spans), "max_distance": float(d.max()),
         "rms_distance": float(np.sqrt(np.mean(d * d))), "action": f"{key} spans on the clothoid fit's knots",
         "iterations": 0, "within_tol": True},)


def route_result(knots: ClothoidKnots, found, passes, key: str, tol: float, closed: bool):
    """The :class:`~symspiral.core.fit_result.FitResult` of ``found`` (:meth:`ClothoidKnots.found`'s
    (spline, distances, extrema)) as the fit's result, its passes those of the fit so far (``passes``) and
    of the clothoid fit: where that interpolant is as fair as the clothoid fit, :func:`symspiral.core.fit._fit_grown`
    returns it as it returns a fair step's result (no fair step, no knot moving of the family's own fit)."""
    from .fit_result import FitResult

    spline, d, _ = found
    return FitResult(spline=spline, max_distance=float(d.max()), rms_distance=float(np.sqrt(np.mean(d * d))),
                     n_spans=spline.n_spans, iterations=0, distances=d,
                     passes=_route_passes(passes, knots.clo, spline, d, key), closed=closed, tol=tol)


def _interpolant_state(z, family, opts, backend, closed=False):
    """(fit state, spline) of the ``family`` interpolant of the knots ``z`` (data units) with the
    interpolation options ``opts`` (clothoid spans in ``opts["span_kinds"]`` of an open curve: from the
    clothoid interpolant's start, :func:`mixed_interpolant`); None when it loops."""
    import warnings

    from ..errors import LoopWarning
    from .fit_points import _make_state
    from .solver import interpolate

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LoopWarning)
        sp = mixed_interpolant(z, family, opts, backend) if opts.get("span_kinds") and not closed else None
        if sp is None:
            sp = interpolate(z, **opts)
    if any(issubclass(w.category, LoopWarning) for w in caught):
        return None
    kappa = sp.kappa if sp.kappa is not None else 1.0 / np.asarray(sp.rho, float)
    return _make_state(tuple(sp.families), np.asarray(kappa, float), np.asarray(sp.ds, float),
                       np.asarray(sp.theta, float), np.asarray(sp.points, float), closed), sp
