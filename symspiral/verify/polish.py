r"""Mixed-precision polishing: a solved spline's unknowns refined to the correctly rounded solution.

Iterative refinement (Wilkinson; Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed.,
ch. 12) of the spline's equations ``f(u) = 0`` in the data's units:

.. math:: r_k = f(u_k) \ \text{(high precision)}, \qquad J δ_k = −r_k \ \text{(double precision)},
          \qquad u_{k+1} = u_k + δ_k \ \text{(high precision)},

with ``J`` the double-precision Jacobian at the stored values, factored once by the solver's own
linear step (banded LU on the fixed pattern, sparse LU, or the minimum-norm step of a wide system:
:func:`symspiral.numeric.newton.newton_step`).  The residual is the high-precision assembly of
:mod:`symspiral.verify.verdict` (mpmath, ``dps`` digits), so each step divides the error by about
``cond(J) · 2^-53``; the iterate is kept in high precision and rounded to doubles once, at the end:
the stored doubles are then the correctly rounded solution (each unknown within half an ulp of
the exact one when the last correction is far below an ulp).  The points are data and stay as
they are; the unknowns (radii or curvatures, arclengths, angles, inner points of multi-segment
spans) are polished.  A wide (minimum-norm) system is refined to a nearby point of its family of
solutions, the minimum-norm correction each time.

``precision="double"`` is the cheap finish used by :func:`symspiral.interpolate`: plain Newton
steps in double precision on the data's own equations, while they lower the largest residual
relative to its rounding level (:func:`symspiral.verify.verify`'s ``u T_i``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import InputError
from ..hooks import provide

__all__ = ["polish"]

#: unit roundoff of double precision
_U = 2.0 ** -53


def _with_unknowns(spline, system, u: np.ndarray):
    """``spline`` with the unknown vector ``u`` (layout order, data units) in place of its own."""
    lay = system.layout
    n = lay.n
    knots = u[: lay.K + 1]
    is_k = lay.is_kappa
    with np.errstate(divide="ignore"):
        rho = np.where(is_k, 1.0 / knots, knots)
        kappa = np.where(is_k, knots, 1.0 / knots) if is_k.any() else None
    p = np.array(spline.points, float)
    if lay.free_points:
        x, y = lay.point_xy(np.arange(len(lay.free_points)))
        p[list(lay.free_points)] = np.c_[u[x], u[y]]
    return dataclasses.replace(spline, points=p, rho=rho, kappa=kappa, ds=u[lay.ds(np.arange(n))].copy(),
                               theta=u[lay.theta_knot(np.arange(lay.T + 1))].copy())


def _ratio(system, f: np.ndarray, J, u: np.ndarray) -> float:
    """Largest ``|f_i| / (u T_i)`` in double precision (``T_i`` as in :func:`verify`, ≈)."""
    T = abs(J) @ np.abs(u)
    n = system.layout.n
    T[3 * n :] = np.maximum(T[3 * n :], (abs(J) @ system.column_scale(float(np.mean(system.chord))))[3 * n :])
    dp = np.diff(np.asarray(system.points, float), axis=0)
    c = np.hypot(dp[:, 0], dp[:, 1])
    T[0 : 3 * n : 3] += np.abs(dp[:, 0]) / c + 1
    T[1 : 3 * n : 3] += np.abs(dp[:, 1]) / c + 1
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.abs(f) / (_U * T)
    q[(T == 0) & (f == 0)] = 0.0
    return float(np.max(q, initial=0.0))


def finish(spline, steps: int = 3):
    """Double-precision Newton steps on the data's own equations while each lowers the largest
    residual relative to its rounding level (the spline itself when it is already there)."""
    from ..numeric.newton import newton_step
    from .assembly import system_of as _system_of, unknown_vector as _unknown_vector

    from ..core.solver import resolve_backend

    system = _system_of(spline, resolve_backend("auto"))  # the solve's own kernels (compiled: no sympy)
    u = _unknown_vector(spline)
    f, J = system.evaluate(u)
    best = _ratio(system, f, J, u)
    cs = system.column_scale()
    for _ in range(steps):
        if not best > 1.0:
            break
        try:
            v = u + newton_step(J, f, col_scale=cs)
        except Exception:  # a singular step: keep what there is
            break
        f2, J2 = system.evaluate(v)
        r = _ratio(system, f2, J2, v)
        if not (np.all(np.isfinite(f2)) and r < best):
            break
        u, f, J, best = v, f2, J2, r
    return _with_unknowns(spline, system, u) if best is not None else spline


def polish(spline, *, precision: str = "high", dps: int = 40, maxiter: int = 8):
    """The spline whose stored unknowns are the correctly rounded solution of its equations.

    Parameters
    ----------
    spline : Spline
        A solved spline (its recorded constraint rows complete the system, as for :func:`verify`).
    precision : {"high", "double"}
        "high": iterative refinement with residuals at ``dps`` digits (module docstring);
        "double": the double-precision finish only.
    dps : int
        Digits of the high-precision residual (≥ 30: the refinement's target is far below an ulp).
    maxiter : int
        Cap on refinement steps.

    Returns
    -------
    Spline
        A new spline (points unchanged).  ``verify(polish(sp))`` reports residuals at rounding
        level and, where the problem is well enough conditioned for the refinement to converge,
        forward digits ≈ 16.

    Raises
    ------
    InputError
        Bad arguments, a spline whose arrays do not fit, or a refinement that does not converge
        (the double-precision Jacobian too ill-conditioned: ``cond(J) · 2^-53 ≥ 1``).
    """
    from mpmath import mp

    from ..numeric.newton import newton_step
    from ..validate import check_spline, integer
    from .assembly import _HighPrecisionSystem, system_of as _system_of, unknown_vector as _unknown_vector

    if precision not in ("high", "double"):
        raise InputError(f"precision must be 'high' or 'double', not {precision!r}")
    dps = integer(dps, "dps", 30, 2000)
    maxiter = integer(maxiter, "maxiter", 1, 100)
    check_spline(spline)
    if precision == "double":
        return finish(spline)
    system = _system_of(spline)
    ud = _unknown_vector(spline)
    f, J = system.evaluate(ud)
    cs = system.column_scale()
    hp = _HighPrecisionSystem(system)
    # an ulp of each unknown; for values near 0 (an angle, a curvature) that of 1e-8 of its scale
    ulp = np.maximum(np.spacing(np.abs(ud)), np.spacing(1e-8 * cs))
    with mp.workdps(dps):
        u = [mp.mpf(float(v)) for v in ud]
        done = False
        last = None
        for _ in range(maxiter):
            r = hp.evaluate(u, "mp-residual", jacobian=False)[0]
            rf = np.array([float(v) for v in r])
            if not np.all(np.isfinite(rf)):
                raise InputError("polish: the spline's equations are not finite at its stored values")
            if not rf.any():
                done = True
                break
            d = newton_step(J, rf, col_scale=cs)
            u = [a + mp.mpf(float(b)) for a, b in zip(u, d)]
            # the error left after a correction d is about ρ·|d|, ρ = |d| / |previous d| the observed
            # contraction (≈ cond(J)·2^-53): once that is far below an ulp the rounding is final
            size = float(np.max(np.abs(d) / ulp))
            if size <= 1e-6 or (last is not None and size <= 1e-3 and size / last <= 1e-3):
                done = True
                break
            last = size
        if not done:
            raise InputError(f"polish: the refinement did not converge in {maxiter} steps (the Jacobian's "
                             "condition times 2^-53 is not below 1: use verify(..., dps=...) for this spline)")
        out = np.array([float(v) for v in u])  # mpf -> float rounds to nearest
    return _with_unknowns(spline, system, out)


# interpolate's polish and the radius-graph edits' double finish, which core and curves (below verify) call
# through symspiral.hooks; the names are looked up at each call, so they are this module's functions as they are
provide("polish", lambda spline, **kw: polish(spline, **kw))
provide("finish", lambda spline, **kw: finish(spline, **kw))
