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
the two families on the same knots.  The result is
measured on the spline returned, so it is kept only when within ``tol`` (the caller's check, as for
any moved fit); otherwise the fit without moved knots stands.
"""

from __future__ import annotations

import numpy as np

__all__ = ["knot_moving", "quadrature_family"]


def quadrature_family(families, backend: str = "auto") -> bool:
    """Whether any of ``families`` has a quadrature chord (no closed-form span kernels)."""
    from ..codegen.kernels import family_kernels

    return any(family_kernels(f, backend).method != "closed" for f in dict.fromkeys(families))


def _as_family(state, families):
    """``state``'s knots, curvatures, lengths and angles with ``families`` on its spans."""
    from .fit_points import _make_state

    return _make_state(tuple(families), state.curvature().copy(), state.L().copy(), state.theta().copy(),
                       state.xy().copy(), state.closed)


def _foot_guess(state, q):
    """Each data point's span and fraction by arclength: the data's chord-length parameter scaled to the
    spline's length (a start the foot-point Newton refines, hopping to neighbouring spans)."""
    d = np.hypot(*np.diff(np.vstack([q, q[:1]]) if state.closed else q, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(d)])
    s = s[: len(q)] * (float(np.sum(state.L())) / s[-1])
    knots = np.concatenate([[0.0], np.cumsum(state.L())])
    spans = np.clip(np.searchsorted(knots, s, side="right") - 1, 0, state.n - 1)
    t = np.clip((s - knots[spans]) / state.L()[spans], 0.0, 1.0)
    return spans, t


def knot_moving(lm_fit, start, qf, frame, tol_f, closed, end_tangents, backend, ends, passes, progress, key,
                budget, action):
    """``lm_fit(start, ...)`` (:func:`symspiral.core.fit._lm_fit`, same arguments), for a quadrature family
    with the knots moved in clothoid spans and one pass in the family at the end (the module's docstring).

    Returns the :class:`~symspiral.core.fit_result.FitResult` of the moved fit, or None when a pass
    failed or left ``tol``."""
    from ..errors import ConvergenceError, InputError
    from .fit_points import _project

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
    from . import fit_grow as G

    # the family's interpolant of the moved knots, with the clothoid fit's end tangents (open curves)
    z = frame.to_frame(np.asarray(sp.points, float))
    th = np.asarray(sp.theta, float)
    if closed:
        z, ends_t = z[:-1], None
    else:
        ends_t = end_tangents if end_tangents is not None else (float(th[0]), float(th[-1]))
    try:
        _, st, loops = G._interpolant(z, np.arange(len(z)), family, closed, ends_t, backend)
        if loops:
            return None
        spans, t = _project(st, st.u, qf, *_foot_guess(st, qf), backend, sweeps=8)
    except (ConvergenceError, InputError, ValueError, np.linalg.LinAlgError):
        return None
    # one pass in the family from there (budget 1: no knot removal in it)
    res = lm_fit((st, spans, t), qf, frame, tol_f, closed, end_tangents, backend, ends, list(moved.passes),
                 progress, key, 1, f"{family} spans on the moved knots")
    if res is None or not res.max_distance <= tol_f * frame.scale:
        return None
    return res
