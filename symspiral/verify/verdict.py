r"""High-precision verification of a solved spline, and a certificate of its solution.

A spline's unknowns ``u = (ρ_0 … ρ_K, Δs_0 … Δs_{n−1}, θ_0 … θ_n)`` (Kuroda, Kuragano, Kubo 1998,
eq. (11)) solve ``f(u) = 0``: per span the interpolation residuals (eq. (9), divided by the chord
length) and the tangent-continuity residual (eq. (10)), then one row per constraint — the system
that :class:`symspiral.core.system.System` assembles in double precision.  :func:`verify` rebuilds that
system from the spline (its points, multiplicities, families and the constraint rows recorded in its
JSON) and evaluates it in mpmath through the System's own assembly
(:meth:`~symspiral.core.system.System.evaluate_in`, :mod:`symspiral.verify.assembly`):

1. **The verdict** judges the stored values: row by row, the residual of the stored doubles
   (evaluated at ``dps`` digits; the points are data and enter through their exact differences)
   against the row's rounding level,

   .. math:: |f_i(u)| ≤ c\,u\,T_i, \qquad
             T_i = \sum_j |∂f_i/∂u_j|\,|u_j| + \sum_k |∂f_i/∂d_k|\,|d_k| + M_i,

   ``u = 2^-53``, ``c =`` :data:`BOUND_FACTOR` ``= 4``.  Rounding each stored unknown ``u_j`` and
   each datum ``d_k`` (the chord's Δx, Δy) to a double moves row ``i`` by at most ``u T_i`` (first
   order; ``M_i = 1`` on chord rows, whose terms are of the chord's size), and a double-precision
   Newton stalls where the residual is as large as the error of evaluating it in double precision,
   of the same size: ``c = 2 × 2``.  Rows of spans whose double-precision chord is a quadrature also
   get twice its measured truncation error.  ``backward_error`` is ``max_i |f_i| / (u T_i)`` and
   ``worst_equation`` its row.  This does not depend on the conditioning: a 1e-12 edit of a length,
   angle or point moves its rows by ~1e-12, thousands of times the bound, however ill-conditioned the
   problem; a radius edit moves them by ``(Δs/ρ)·1e-12``, caught while that exceeds ``c u T_i``.
2. **Newton in mpmath** (eq. (13)) from the stored values at ``dps`` digits (plus guard digits):
   ``δ = −J⁻¹ f`` for a square system; for fewer equations than unknowns the minimum-norm step
   ``δ = −D (JD)ᵀ ((JD)(JD)ᵀ)⁻¹ f`` with the solver's column scaling D.  The residual ``‖f‖∞``
   before every step is reported (quadratic convergence).
3. **Forward digits** (information, beside the verdict): per unknown ``−log10(|u_j − û_j| / w_j)``
   with ``w_j = |û_j|`` for radii and arclengths and ``w_j = max(1, |û_j|)`` for angles; and
   ``condition``, the forward error over the backward error.  ``min_digits`` makes a number of
   digits an extra demand (none by default).
4. **Certificate** (``certify=True``): the Krawczyk operator

   .. math:: K(X) = c − Y f(c) + (I − Y J(X))(X − c),

   with ``c = û``, ``Y ≈ J(c)^{-1}`` and ``J(X)`` the derived Jacobian evaluated in interval
   arithmetic over a box ``X`` around ``c``.  If ``K(X) ⊂ int X`` then ``f`` has exactly one zero
   in ``X`` and it lies in ``K(X)`` (Krawczyk 1969; Moore 1977): ``certified``.  ``box_radius`` is
   the radius of ``K(X)`` relative to ``w`` and ``certified_digits`` the proved distance of the
   stored values from that zero.  A minimum-norm solution lies on a family of solutions: the
   unknowns a column-pivoted QR of ``J D`` leaves out are fixed at ``û`` (rows ``u_j − û_j = 0``)
   and the point of the family they select is certified (``certificate`` names them).

By default (``method="banded"``) the Newton steps use a banded LU on a band ordering of the
Jacobian and the minimum-norm step goes through the banded augmented system
(:mod:`symspiral.numeric.band_mp`), and the certificate is the norm-wise Krawczyk test of
:func:`symspiral.interval.krawczyk_banded` (the preconditioner's norm bounded through a banded
Cholesky factor), in Arb balls when python-flint is installed: cost linear in the number of spans.
``method="dense"`` is the dense LU and the entrywise Krawczyk operator above (cubic; the reference).

Interval enclosures of the stable special functions: ``log1p_x(x) = log(1+x)/x`` is decreasing and
``dlog1p_x`` increasing on (−1, ∞) (``log1p_x(x) = ∫_0^1 dt/(1+xt)``), so an interval maps to the
values at its endpoints; near 0 these are the Taylor series with a rigorous bound of the tail,
elsewhere the formula in interval arithmetic.  Chords that are integrals — an unevaluated
``Integral`` in the derivation (log-aesthetic and quadrature families) or the clothoid moments — are
enclosed with Arb's ``acb.integral`` when python-flint is installed (:mod:`symspiral.certify_quad`),
in the Newton iteration too (``quadrature_error``: the largest residual ball radius); without it they
are evaluated with ``mpmath.quad`` and its error estimate, which is no enclosure, and such splines
are reported as not certified, as are families using functions without a rigorous interval version.

Examples
--------
>>> import numpy as np, symspiral as ss
>>> a = np.linspace(0.0, 2.0, 5)
>>> sp = ss.interpolate(np.c_[np.cos(a), np.sin(a)] * np.exp(0.2 * a)[:, None])
>>> rep = ss.verify(sp, dps=30, certify=True)
>>> rep.verified, rep.certified, rep.digits >= 12
(True, True, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Sequence

import numpy as np

from ..errors import InputError, VerificationError

__all__ = ["VerifyReport", "verify"]

#: guard digits carried above ``dps`` by the mpmath Newton iteration and the interval evaluation
GUARD_DIGITS = 10


# ---------------------------------------------------------------- the report
@dataclass(frozen=True)
class VerifyReport:
    """Outcome of :func:`verify` (plain attributes; :meth:`to_dict` is the CLI's JSON).

    Attributes
    ----------
    dps : int
        Decimal digits of the high-precision solution (mpmath runs with ``GUARD_DIGITS`` more).
    iterations : int
        mpmath Newton steps taken.
    residual_history : tuple of float
        ``‖f‖∞`` of the scaled system before each step (the first entry at the double solution) and
        at the final iterate.
    residual : float
        ``‖f‖∞`` at the high-precision solution.
    converged : bool
        Whether the mpmath Newton iteration reached ``10^-dps`` (or its round-off floor).
    digits : float or None
        Minimum over unknowns of ``digits_per_unknown`` (None when Newton did not converge).
    digits_per_unknown : dict
        Unknown name (``rho_0``, ``ds_2``, ``theta_5``) -> decimal digits of agreement, capped at dps.
    certified : bool
        A Krawczyk inclusion proved a unique exact zero near the high-precision solution (and the
        stored values agree with it to ``min_digits`` digits, when demanded).
    box_radius : float or None
        Relative radius (in units of ``w_j``, rounded up) of the box ``K(X)`` around ``solution``
        that provably contains the exact zero; None when no inclusion was proved.
    uniqueness_radius : float or None
        Relative radius of the box ``X`` in which that zero is the only one.
    certified_digits : float or None
        Rigorous lower bound of the stored values' digits of agreement with the exact zero.
    verified : bool
        Every row's residual at the stored values within ``bound_factor · u · T_i`` (module
        docstring), and ``digits ≥ min_digits`` when demanded, and ``certified`` when a certificate
        was requested.
    message : str
        What was established, or what failed and why.
    square : bool
        Equations == unknowns (else the minimum-norm step was used).
    n_equations, n_unknowns : int
    min_digits : float
    quadrature_error : float
        Largest error of the chord integrals in the Newton iteration: Arb's ball radius (a bound) with
        python-flint, else ``mpmath.quad``'s error estimate (0 for elementary closed-form families).
    failures : tuple of str
        The reasons ``verified`` is False (empty when it is True).
    unknowns : tuple of str
        Names of the unknowns, in the order of ``solution``.
    solution : tuple of mpmath.mpf
        The high-precision solution û.
    """

    dps: int
    iterations: int
    residual_history: tuple
    residual: float
    converged: bool
    digits: Optional[float]
    digits_per_unknown: dict
    certified: bool
    box_radius: Optional[float]
    uniqueness_radius: Optional[float]
    certified_digits: Optional[float]
    verified: bool
    message: str
    square: bool
    n_equations: int
    n_unknowns: int
    min_digits: Optional[float]
    quadrature_error: float = 0.0
    failures: tuple = ()
    unknowns: tuple = ()
    solution: tuple = field(default=(), repr=False)
    stage: str = "done"
    #: max_i |f_i(u_stored)| / (u T_i): the stored values' residual in units of each row's rounding level
    backward_error: Optional[float] = None
    bound_factor: float = 0.0
    worst_equation: str = ""
    stored_residual: Optional[float] = None
    condition: Optional[float] = None
    certificate: str = ""

    def to_dict(self) -> dict:
        """Plain data (JSON-ready): floats, strings, the solution as decimal strings of ``dps`` digits."""
        from mpmath import mp

        return {
            "dps": self.dps,
            "verified": self.verified,
            "converged": self.converged,
            "iterations": self.iterations,
            "residual_history": list(self.residual_history),
            "residual": self.residual,
            "digits": self.digits,
            "digits_per_unknown": dict(self.digits_per_unknown),
            "certified": self.certified,
            "box_radius": self.box_radius,
            "uniqueness_radius": self.uniqueness_radius,
            "certified_digits": self.certified_digits,
            "min_digits": self.min_digits,
            "square": self.square,
            "n_equations": self.n_equations,
            "n_unknowns": self.n_unknowns,
            "quadrature_error": self.quadrature_error,
            "message": self.message,
            "failures": list(self.failures),
            "stage": self.stage,
            "backward_error": self.backward_error,
            "bound_factor": self.bound_factor,
            "worst_equation": self.worst_equation,
            "stored_residual": self.stored_residual,
            "condition": self.condition,
            "certificate": self.certificate,
            "solution": {k: mp.nstr(v, self.dps, strip_zeros=False) for k, v in zip(self.unknowns, self.solution)},
        }


from .assembly import (  # noqa: E402,F401  (the evaluators, by their former names here)
    _HighPrecisionSystem, _NoEnclosure, _QUAD, _SpanEvaluator, _interval_obstacle, _iv_constraint,
    _iv_functions, _printer, _span_evaluator, system_of, unknown_vector, iv_dlog1p_x, iv_dlogdiv_a, iv_dlogdiv_b, iv_log1p_x, iv_logdiv,
)


def _dense(J: dict, shape):
    from mpmath import mp

    A = mp.zeros(*shape)
    for (r, c), v in J.items():
        A[r, c] = v
    return A


def _norm_inf(f) -> Any:
    from mpmath import mp

    return max((abs(v) for v in f), default=mp.mpf(0))


def _linear_step(J: dict, f, shape, col_scale, method: str):
    """Newton step ``J δ = −f`` (square) or its scaled minimum-norm solution (fewer equations)."""
    from mpmath import mp

    m, N = shape
    if method == "banded":
        from ..numeric.band_mp import BandLU, min_norm_step

        if m == N:
            return BandLU(J, N).solve([-v for v in f])
        return min_norm_step(J, f, shape, [mp.mpf(float(s)) for s in col_scale])
    A = _dense(J, shape)
    rhs = mp.matrix([-v for v in f])
    if m == N:
        return mp.lu_solve(A, rhs)
    D = mp.diag([mp.mpf(float(s)) for s in col_scale])
    AD = A * D
    return D * (AD.T * mp.lu_solve(AD * AD.T, rhs))


def _newton_mp(hp: _HighPrecisionSystem, u0, dps: int, maxiter: int, col_scale, method: str = "banded",
               first: Optional[tuple] = None, callback: Optional[Callable] = None):
    """Newton in mpmath from ``u0``: LU for square systems, the scaled minimum-norm step otherwise.

    The one Newton of :func:`symspiral.numeric.newton.newton` on numpy arrays of mpmath numbers, with
    an mpmath linear step: ``method="banded"``: LU with partial pivoting on the band-ordered
    Jacobian, and the minimum-norm step through the augmented system
    (:mod:`symspiral.numeric.band_mp`), ``O(n b²)`` per step; ``"dense"``: mpmath's dense LU and
    normal equations, ``O(n³)`` (the reference).  ``first``: ``(f, J)`` already evaluated at ``u0``.

    Stops when ``‖f‖∞ ≤ max(10^-dps, 16 ε max_i (|J| |u|)_i)`` (ε of the working precision: the
    change in f that rounding u alone causes), when no step passes the line search, or after
    ``maxiter`` steps.  No polish: the target is already below the double-precision level.
    """
    from mpmath import mp

    from ..numeric.newton import newton

    m, N = hp.shape
    cache = {}
    last: list = [None, None, None]  # the latest evaluation: the final iterate's is reused
    if first is not None:
        cache[tuple(u0)] = first

    def fun(x):
        key = tuple(x)
        f, J = cache.pop(key) if key in cache else hp.evaluate(list(x))
        last[:] = [key, f, J]
        return np.array(f, dtype=object), J

    res = newton(fun, np.array(list(u0), dtype=object), tol=mp.mpf(10) ** (-dps), maxiter=maxiter,
                 solver=_MpStep((m, N), col_scale, method), eps=mp.eps, sqrt=mp.sqrt, lm=False, max_polish=0,
                 callback=None if callback is None else (lambda it, x, r: callback(it, r)))
    u = list(res.x)
    f, J = (last[1], last[2]) if last[0] == tuple(u) else hp.evaluate(u)
    message = "" if res.converged else (
        f"mpmath Newton did not reach 1e-{dps} in {maxiter} steps" if "cap" in res.message
        else f"Newton stalled at residual {mp.nstr(res.residual, 3)}: no step reduces it")
    return u, f, J, list(res.history), int(res.iterations), bool(res.converged), message


class _MpStep:
    """The mpmath linear step of :func:`symspiral.numeric.newton.newton` on the sparse dict Jacobian."""

    def __init__(self, shape, col_scale, method):
        self.shape, self.col_scale, self.method = shape, col_scale, method

    def step(self, J, f):
        from ..numeric.newton import SingularJacobian

        try:
            d = _linear_step(J, list(f), self.shape, self.col_scale, self.method)
        except ZeroDivisionError as exc:
            raise SingularJacobian(J, None) from exc
        return np.array([d[k] for k in range(self.shape[1])], dtype=object)

    def abs_matvec(self, J, x):
        from mpmath import mp

        out = [mp.mpf(0)] * self.shape[0]
        for (r, c), v in J.items():
            out[r] += abs(v * x[c])
        return np.array(out, dtype=object)


def _weights(names: Sequence[str], u, length: float = 1.0) -> list:
    """Scale of each unknown: |û| for radii and arclengths, max(1, |û|) for angles (radians),
    max(1/length, |û|) for curvatures (which may pass through 0 on a clothoid span)."""
    from mpmath import mp

    floor = {"theta": mp.mpf(1), "kappa": 1 / mp.mpf(length), "x": mp.mpf(length), "y": mp.mpf(length)}
    return [max(abs(v), floor.get(nm.split("_")[0], mp.mpf(10) ** (-300))) for nm, v in zip(names, u)]


def _round_up(x) -> float:
    v = float(x)
    return math.nextafter(v, math.inf) if v < math.inf else v


def _krawczyk(hp: _HighPrecisionSystem, c, w, radii: Sequence[float], refine: int = 8, method: str = "banded",
              engine: str = "auto"):
    """Krawczyk inclusion test over boxes ``c ± r w`` for each r in ``radii`` (largest first).

    ``method="banded"``: the norm-wise Krawczyk test of :func:`symspiral.interval.krawczyk_banded`
    (preconditioner ``J(c)⁻¹`` bounded through a banded Cholesky factor; ``O(n b²)``) in the
    interval ``engine`` ("auto", "arb", "mpmath").  ``method="dense"``, the reference, described next
    (``O(n³)``, mpmath intervals):

    On the first box X with ``K(X) ⊂ int X`` the zero of f in X is unique and lies in K(X); the
    enclosure is then tightened by ``X ← hull(K(X) ∩ X, c)`` (a zero in X stays in K(X)) for at
    most ``refine`` rounds while its width keeps halving.  Returns ``(r, K)`` — K the final
    enclosure, a list of intervals — or ``(None, reason)``.
    """
    from mpmath import iv, mp

    if method == "banded":
        from .interval import krawczyk_banded

        return krawczyk_banded(hp, c, w, radii, engine)
    m, N = hp.shape
    Jc = _dense(hp.evaluate(c)[1], (m, N))
    try:
        Y = mp.inverse(Jc)
    except ZeroDivisionError:
        return None, "the Jacobian is singular at the high-precision solution"
    Yiv = [[iv.mpf(Y[i, k]) for k in range(N)] for i in range(N)]
    ci = [iv.mpf(v) for v in c]
    fc = hp.evaluate(ci, "iv", jacobian=False)[0]
    Yf = [sum((Yiv[i][k] * fc[k] for k in range(N)), iv.mpf(0)) for i in range(N)]

    def K_of(X):
        JX = hp.evaluate(X, "iv")[1]
        cols: dict = {}
        for (row, col), v in JX.items():
            cols.setdefault(col, []).append((row, v))
        dX = [X[j] - ci[j] for j in range(N)]
        K = []
        for i in range(N):
            acc = ci[i] - Yf[i]
            for j in range(N):
                mij = iv.mpf(1 if i == j else 0) - sum((Yiv[i][k] * v for k, v in cols.get(j, ())), iv.mpf(0))
                acc += mij * dX[j]
            K.append(acc)
        return K

    def width(K):
        return max(mp.make_mpf((Kj.delta)._mpi_[1]) / wj for Kj, wj in zip(K, w))

    reason = ""
    for r in radii:
        rad = [mp.mpf(r) * wj for wj in w]
        X = [iv.mpf([cj - rj, cj + rj]) for cj, rj in zip(c, rad)]
        K = K_of(X)
        bad = [j for j in range(N) if not (K[j].a > X[j].a and K[j].b < X[j].b)]
        if bad:
            reason = f"K(X) ⊄ int X for the box of relative radius {r:.0e} ({len(bad)} of {N} unknowns)"
            continue
        for _ in range(refine):
            X = [iv.mpf([min(Kj.a, cj).a, max(Kj.b, cj).b]) for Kj, cj in zip(K, ci)]
            K2 = K_of(X)
            K2 = [iv.mpf([max(a.a, b.a).a, min(a.b, b.b).b]) for a, b in zip(K2, X)]  # K(X) ∩ X
            shrunk = width(K2) < width(K) / 2
            K = K2
            if not shrunk:
                break
        return r, K
    return None, reason


#: unit roundoff of double precision, 2^-53
UNIT_ROUNDOFF = 2.0 ** -53
#: the verdict's factor c of the rounding-level bound ``c u T_i`` of every equation (see :func:`verify`)
BOUND_FACTOR = 4.0
#: highest working precision accepted (decimal digits)
MAX_DPS = 2000

# ---------------------------------------------------------------- the public function
_unknown_vector, _system_of = unknown_vector, system_of  # by their former names


def verify(
    spline,
    dps: int = 50,
    certify: bool = False,
    maxiter: int = 20,
    *,
    min_digits: float | None = None,
    raise_on_failure: bool = False,
    method: str = "banded",
    engine: str = "auto",
    progress: Optional[Callable[[str], None]] = None,
    timeout: Optional[float] = None,
) -> VerifyReport:
    """Check a double-precision spline solution in mpmath, and optionally certify it.

    Parameters
    ----------
    spline : Spline
        A solved spline (from :func:`symspiral.interpolate` or :meth:`Spline.from_json`).  Its
        ``constraints`` (rows recorded by ``interpolate``) complete the system of eqs. (9)–(12); a
        spline without them is checked as the unconstrained (minimum-norm) system.
    dps : int
        Decimal digits of the high-precision solution (≥ 20).
    certify : bool
        Also run the Krawczyk interval test (a wide system: at the point of its family fixed by
        its free directions).
    maxiter : int
        Cap on mpmath Newton steps.
    min_digits : float, optional
        An extra demand: digits of agreement with the high-precision (and, when certifying, the
        exact) solution that the stored values must also reach.  Default None: not demanded (the
        verdict is the residual test; the digits depend on the problem's conditioning).
    raise_on_failure : bool
        Raise :class:`~symspiral.errors.VerificationError` (its ``.report`` attached) when the
        spline does not verify, instead of returning the report.
    method : {"banded", "dense"}
        Linear algebra of the Newton steps and the certificate: banded LU / augmented system and
        the norm-wise banded Krawczyk test (cost linear in the number of spans), or dense mpmath
        LU and the entrywise Krawczyk operator (cubic; the reference).
    engine : {"auto", "arb", "mpmath"}
        Interval arithmetic of the banded certificate: Arb balls through python-flint
        (``symspiral[certify]``), mpmath ``iv``, or Arb when installed.
    progress : callable, optional
        ``progress(text)`` at each stage: the evaluation of the system, every Newton step (its
        residual), the certificate.
    timeout : float, optional
        Seconds (wall clock) after which verification stops: checked at each stage, Newton step and
        span evaluation (inside the quadrature of a nested chord integral, at each panel); the
        report then says the stage reached (``report.stage``) and is not verified.

    Returns
    -------
    VerifyReport

    Raises
    ------
    InputError
        ``dps`` below 20, or a spline that cannot describe a curve, named field and entry: arrays that are
        not numbers or do not fit together, a radius that is NaN, infinite or zero, ``rho`` and ``kappa``
        that disagree (ρ κ = 1), curvature knots without ``kappa``, recorded constraints that do not fit
        (:func:`symspiral.validate.check_spline`).
    """
    from ..core.system import System  # noqa: F401  (import errors surface here, not mid-run)

    from ..validate import check_spline, integer, real

    dps = integer(dps, "dps", 20, MAX_DPS)
    maxiter = integer(maxiter, "maxiter", 1, 1000)
    min_digits = None if min_digits is None else real(min_digits, "min_digits")
    if min_digits is not None and not 0 < min_digits <= dps:
        raise InputError(f"min_digits must be in (0, dps={dps}], not {min_digits:g}")
    if not isinstance(certify, (bool, np.bool_)):
        raise InputError(f"certify must be True or False, not {certify!r}")
    check_spline(spline)
    if method not in ("banded", "dense"):
        raise InputError(f"method must be 'banded' or 'dense', not {method!r}")
    from .interval import resolve_engine

    engine = resolve_engine(engine)
    dps = int(dps)
    if timeout is not None:
        timeout = real(timeout, "timeout")
        if not timeout > 0:
            raise InputError(f"timeout must be a positive number of seconds, not {timeout:g}")
    clock = _Clock(progress, timeout)
    try:
        with _active_clock(clock):  # the span evaluators check the limit too (verify.deadline)
            return _verify(spline, dps, certify, maxiter, min_digits, raise_on_failure, method, engine, clock)
    except _Stopped as stop:
        report = VerifyReport(
            dps=dps, iterations=clock.steps, residual_history=tuple(clock.history),
            residual=clock.history[-1] if clock.history else float("nan"), converged=False, digits=None,
            digits_per_unknown={}, certified=False, box_radius=None, uniqueness_radius=None, certified_digits=None,
            verified=False, message=str(stop), failures=(str(stop),), square=clock.square,
            n_equations=clock.shape[0], n_unknowns=clock.shape[1], min_digits=min_digits, stage=clock.stage)
        if raise_on_failure:
            raise VerificationError(str(stop), report=report) from None
        return report


from .deadline import Stopped as _Stopped, active as _active_clock  # noqa: E402


class _Clock:
    """Stages, progress reports and the time limit of one verification."""

    def __init__(self, progress, timeout):
        import time

        self.progress, self.timeout = progress, timeout
        self.t0 = time.monotonic()
        self.stage, self.steps, self.history = "start", 0, []
        self.square, self.shape = True, (0, 0)

    def enter(self, stage: str, text: str = "") -> None:
        self.stage = stage
        self.check()
        if self.progress is not None:
            self.progress(text or stage)

    def step(self, it, residual) -> None:
        self.steps = int(it)
        self.history.append(float(residual))
        if self.progress is not None:
            self.progress(f"Newton step {it}: residual {float(residual):.2e}")
        self.check()

    def check(self) -> None:
        import time

        if self.timeout is not None and time.monotonic() - self.t0 > self.timeout:
            raise _Stopped(f"stopped by the time limit of {self.timeout:g} s during {self.stage} "
                           f"(after {self.steps} Newton step(s))")


def _row_terms(hp: "_HighPrecisionSystem", J: dict, u, col_scale=None, angle_cols=None) -> list:
    r"""``T_i`` of every equation: the magnitude its double-precision evaluation works with.

    .. math:: T_i = \sum_j |∂f_i/∂u_j|\,|u_j| + \sum_k |∂f_i/∂d_k|\,|d_k| + M_i

    — the change of row ``i`` when every stored unknown ``u_j`` and every datum ``d_k`` (the point
    differences Δx, Δy of a chord row, whose double-precision rounding is relative) moves by one
    unit of its own size, plus ``M_i = 1`` for a chord row: its terms, the rotated chord
    ``L (A cos θ_a − B sin θ_a)`` and Δx, divided by ``|Δp|``, are of magnitude ≈ 1 whatever
    their difference.  Tangent and constraint rows are covered by the first sum (their terms are
    their unknowns' contributions); a constraint row also counts each unknown at no less than its
    scale ``s_j`` (``col_scale``): a row pinning an unknown to 0 (zero curvature of a straight span)
    is met by a Newton whose steps had that scale, so to ``u s_j``, not to ``u |u_j| = 0``.  So is a
    span's tangent row in its angles (``angle_cols``, scale 1 rad): along an axis, a straight span and the
    clothoid it joins store θ and κ of 1e-30 where they are 0, and the row's terms of that size had made
    a residual of 5e-40 read as 5e5 times its rounding level.
    """
    from mpmath import mp

    T = [mp.mpf(0)] * hp.shape[0]
    F = [mp.mpf(0)] * hp.shape[0]
    first = 3 * hp.n
    for (r, c), v in J.items():
        T[r] += abs(v * u[c])
        if col_scale is not None and r >= first:
            F[r] += abs(v) * mp.mpf(float(col_scale[c]))
        elif angle_cols is not None and r % 3 == 2 and angle_cols[c]:
            F[r] += abs(v)
    for r in range(first, hp.shape[0]):
        T[r] = max(T[r], F[r])
    if angle_cols is not None:
        for r in range(2, first, 3):
            T[r] = max(T[r], F[r])
    for i in range(hp.n):
        (xa, ya), (xb, yb) = hp.points[i], hp.points[i + 1]
        dx, dy = mp.mpf(xb) - mp.mpf(xa), mp.mpf(yb) - mp.mpf(ya)
        c = mp.sqrt(dx * dx + dy * dy)
        T[3 * i] += abs(dx) / c + 1
        T[3 * i + 1] += abs(dy) / c + 1
    return T


def _quadrature_slack(hp: "_HighPrecisionSystem", f, fd) -> list:
    """Per row, the truncation error of the double-precision kernels where they are quadratures:
    ``2 |f̃_i − f_i|`` (f̃ the double-precision rows at the stored values, f the exact ones) on the
    rows of spans whose chord is an integral (Gauss–Legendre in double precision: the solver
    zeroes f̃, so its solution is that far from zeroing f), 0 elsewhere."""
    out = [0.0] * len(f)
    for i, fam in enumerate(hp.families):
        if _span_evaluator(fam, "mp").quadrature:
            for r in range(3 * i, 3 * i + 3):
                out[r] = 2.0 * abs(float(f[r]) - float(fd[r]))
    return out


def _backward(f, T, slack=None) -> tuple[float, int]:
    """``(max_i (|f_i| − s_i) / (u T_i), i)``: the residual of the stored values, less the slack
    ``s_i`` of :func:`_quadrature_slack`, in units of each row's rounding level (inf for a row with
    T_i = 0 and a non-zero residual)."""
    worst, k = 0.0, 0
    for i, (fi, ti) in enumerate(zip(f, T)):
        a = max(abs(fi) - slack[i], 0) if slack is not None else abs(fi)
        q = float(a / (UNIT_ROUNDOFF * ti)) if ti > 0 else (math.inf if a > 0 else 0.0)
        if not q <= worst:  # nan (a non-finite residual) counts as the worst
            worst, k = (q if q == q else math.inf), i
    return worst, k


def _kernel_mismatch(f, fd, T) -> tuple[float, int]:
    """``(max_i |f_i − f̃_i| / (T_i + |f̃_i|), i)``: how far the double-precision rows ``fd`` are from the
    mpmath rows ``f`` at the same values, each relative to the size of its own terms ``T_i``
    (:func:`_row_terms`; 1 where a row has none).

    A row evaluated in the data's units (a constraint row such as a clothoid merge, κ' in 1/length²)
    has terms of its units' size, so its double-precision rounding is ``u T_i`` whatever the
    residual; kernels that are out of step differ by a fraction of T_i itself.
    """
    worst, k = 0.0, 0
    for i, (a, b) in enumerate(zip(f, fd)):
        size = float(T[i]) + abs(float(b))
        q = abs(float(a) - float(b)) / (size if size > 0 else 1.0)
        if not q <= worst:  # nan counts as the worst
            worst, k = (q if q == q else math.inf), i
    return worst, k


def _verify(spline, dps, certify, maxiter, min_digits, raise_on_failure, method, engine, clock):
    from mpmath import iv, mp

    clock.enter("set-up", "building the high-precision system")
    system = _system_of(spline)
    names = system.layout.names
    labels = system.labels()
    m, N = system.shape
    square = m == N
    ud = _unknown_vector(spline)
    hp = _HighPrecisionSystem(system)
    scale = float(np.mean(system.chord))
    col_scale = system.column_scale(scale)

    base = dict(dps=dps, square=square, n_equations=m, n_unknowns=N, min_digits=min_digits, unknowns=tuple(names),
                bound_factor=BOUND_FACTOR)
    with mp.workdps(dps + GUARD_DIGITS):
        u0 = [mp.mpf(float(v)) for v in ud]
        _QUAD.error = 0.0
        try:
            f0, J0 = hp.evaluate(u0)  # reused as the Newton iteration's first evaluation
        except _NoEnclosure as exc:  # pragma: no cover - mp evaluators always exist
            raise InputError(str(exc)) from None
        # the mpmath rows must be the double-precision system's rows (same model, same scaling)
        fd = system.evaluate(ud)[0]
        T = _row_terms(hp, J0, u0, col_scale, np.array([str(nm).startswith("theta") for nm in names]))
        mismatch, row = _kernel_mismatch(f0, fd, T)
        if mismatch > 1e-9:
            raise InputError(f"the mpmath system disagrees with the double-precision one by {mismatch:.2e} "
                             f"of its terms' size in row {labels[row]!r} at the stored solution: the derived "
                             f"kernels are out of step")
        # the verdict: the stored values' residual, row by row, against the row's rounding level
        backward, worst_row = _backward(f0, T, _quadrature_slack(hp, f0, fd)) if m else (0.0, 0)
        stored_res = float(_norm_inf(f0)) if m else 0.0
        worst_eq = labels[worst_row] if m else ""
        quad0 = _QUAD.error
        clock.square, clock.shape = square, (m, N)
        clock.enter("Newton", f"mpmath Newton at {dps} digits ({m} equations, {N} unknowns)")
        u, f, J, hist, iterations, converged, message = _newton_mp(hp, u0, dps, maxiter, col_scale, method,
                                                                   first=(f0, J0), callback=clock.step)
        quad_err = max(_QUAD.error, quad0)
        quad_bad = quad_err > 10.0 ** (-dps) and quad_err > UNIT_ROUNDOFF * 1e-3 * float(min(T, default=1))
        converged = converged and not quad_bad
        residual = float(hist[-1])
        history = tuple(float(h) for h in hist)
        w = _weights(names, u, scale)
        err = [abs(mp.mpf(float(a)) - b) / wj for a, b, wj in zip(ud, u, w)]
        per = {nm: (float(min(dps, -mp.log10(e))) if e > 0 else float(dps)) for nm, e in zip(names, err)}
        digits = min(per.values()) if converged and per else None
        if not converged:
            per = {}
        condition = None
        if digits is not None and backward > 0:  # forward error / backward error (information)
            condition = float(10.0 ** (-digits) / (UNIT_ROUNDOFF * backward))

        certified, box_radius, uniq, cdigits = False, None, None, None
        notes: list = []  # what was established
        failures: list = []  # what failed (the CLI's error line)
        bound_ok = backward <= BOUND_FACTOR
        if bound_ok:
            notes.append(f"the stored values satisfy every equation to rounding level: worst {worst_eq}, "
                         f"residual {backward:.2g} u T (bound {BOUND_FACTOR:g} u T)")
        else:
            failures.append(f"the stored values do not satisfy {worst_eq}: its residual "
                            f"{float(abs(f0[worst_row])):.2e} is {backward:.3g} times its rounding level u T = "
                            f"{float(UNIT_ROUNDOFF * T[worst_row]):.2e} (bound {BOUND_FACTOR:g} u T)")
        if quad_bad:
            failures.append(f"the quadrature error {quad_err:.1e} exceeds 1e-{dps} and the rounding level: the "
                            f"chord integrals are not resolved to the working precision")
        elif converged:
            notes.append(f"mpmath Newton converged in {iterations} step(s) to residual {residual:.1e} at {dps} digits; "
                         f"the stored values agree with that solution to {digits:.1f} digits "
                         f"(worst: {min(per, key=per.get)}; information: the condition is about {condition or 0:.1e})")
        else:
            (failures if bound_ok else notes).append(message or "mpmath Newton did not converge")
        cert_system, cert_kind = None, ""
        if certify:
            cert_note = ""
            if not converged:
                cert_note = "not certified: no high-precision solution to centre a box on"
            elif square:
                cert_system, cert_kind = hp, "the isolated solution"
            else:
                pins = _free_directions(J, (m, N), col_scale)
                if pins is None:
                    why = ("the dense pivoted QR that picks the free directions is limited to 4,000 unknowns"
                           if N > 4000 else f"no {N - m} unknowns fixing it were found (the Jacobian is rank-deficient)")
                    cert_note = (f"not certified: {m} equations for {N} unknowns — the solutions form a "
                                 f"{N - m}-dimensional family, and {why}")
                else:
                    cert_system = _Pinned(hp, pins, u)
                    cert_kind = ("the point of the " + f"{N - m}-dimensional family of solutions with "
                                 + ", ".join(names[j] for j in pins) + " fixed at the high-precision values")
            if cert_system is not None:
                iv_prec = mp.prec
                old = iv.prec
                iv.prec = iv_prec
                clock.enter("certificate", f"certificate ({method}, {engine} intervals)")
                try:
                    radii = [r for r in (1e-8, 10.0 ** (-(dps // 2)), 10.0 ** (-(dps - 8))) if r > 10.0 ** (-dps)]
                    r, K = _krawczyk(cert_system, u, w, radii, method=method, engine=engine)
                except _NoEnclosure as exc:
                    r, K = None, str(exc)
                except (TypeError, ValueError, ArithmeticError) as exc:  # an evaluation the engine cannot do
                    r, K = None, f"the interval evaluation failed ({type(exc).__name__}: {exc})"
                finally:
                    iv.prec = old
                if r is None:
                    cert_note = f"not certified: {K}"
                else:
                    iv.prec = iv_prec
                    try:
                        rel = [max(abs((Kj - iv.mpf(cj)).a), abs((Kj - iv.mpf(cj)).b)) / iv.mpf(wj)
                               for Kj, cj, wj in zip(K, u, w)]
                        box = max(x.b for x in rel)
                        gap = max(((abs(iv.mpf(float(a)) - Kj)) / iv.mpf(wj)).b
                                  for a, Kj, wj in zip(ud, K, w))
                    finally:
                        iv.prec = old
                    box_radius = _round_up(mp.make_mpf(box._mpi_[1]))
                    uniq = float(r)
                    gap = mp.make_mpf(gap._mpi_[1])
                    cdigits = float(mp.floor(-mp.log10(gap) * 100) / 100) if gap > 0 else float(dps)
                    if min_digits is None or cdigits >= min_digits:
                        certified = True
                        cert_note = (f"certified: {cert_kind} exists, unique within relative {uniq:.0e}, and lies "
                                     f"within relative {box_radius:.1e} of the {dps}-digit solution; the stored "
                                     f"values are within relative 1e-{cdigits:.1f} of it")
                    else:
                        cert_note = (f"not certified: an exact solution is proved within relative {box_radius:.1e} of "
                                     f"the {dps}-digit solution, but the stored values agree with it to only "
                                     f"{cdigits:.1f} digits (min_digits={min_digits:g})")
            (notes if certified else failures).append(cert_note)
        digits_ok = min_digits is None or (digits is not None and digits >= min_digits)
        if min_digits is not None and converged and digits is not None and digits < min_digits:
            failures.append(f"the stored values agree with the {dps}-digit solution to only "
                            f"{digits:.1f} digits (min_digits={min_digits:g}), worst {min(per, key=per.get)}")
        verified = bool(bound_ok and not quad_bad and digits_ok and (certified or not certify)
                        and (converged or min_digits is None))
        if converged and not square and not getattr(spline, "constraints", ()):
            notes.append("no constraints recorded: checked as the unconstrained system (minimum-norm Newton)")
        report = VerifyReport(
            iterations=iterations, residual_history=history, residual=residual, converged=converged,
            digits=digits, digits_per_unknown=per, certified=certified, box_radius=box_radius,
            uniqueness_radius=uniq, certified_digits=cdigits, verified=verified, message="; ".join(notes + failures),
            failures=tuple(failures), quadrature_error=quad_err, solution=tuple(u),
            backward_error=float(backward), worst_equation=worst_eq, stored_residual=stored_res,
            condition=condition, certificate=cert_kind if certified else "", **base,
        )
    if raise_on_failure and not verified:
        raise VerificationError("; ".join(report.failures), report=report)
    return report


def _free_directions(J: dict, shape, col_scale) -> Optional[list]:
    """``N − m`` unknowns whose values fix a point of the solutions' family: the columns left out
    by a column-pivoted QR factorization of the scaled Jacobian ``J D`` in double precision (the
    ``m`` columns it keeps are the best-conditioned basis; None when J is rank-deficient or too
    large for the dense factorization)."""
    import scipy.linalg as sla

    m, N = shape
    if N > 4000:
        return None
    A = np.zeros((m, N))
    for (r, c), v in J.items():
        A[r, c] = float(v) * float(col_scale[c])
    _, R, piv = sla.qr(A, mode="economic", pivoting=True)
    d = np.abs(np.diag(R))
    if m and not d[-1] > 1e-12 * d[0]:
        return None
    return sorted(int(j) for j in piv[m:])


class _Pinned:
    """A wide system made square by rows ``u_j − c_j = 0`` for the pinned unknowns ``j``."""

    def __init__(self, hp, pins: Sequence[int], c):
        self.hp, self.pins, self.c = hp, list(pins), list(c)
        m, N = hp.shape
        self.shape = (m + len(self.pins), N)

    def evaluate(self, u, context: str = "mp", jacobian: bool = True):
        f, J = self.hp.evaluate(u, context, jacobian)
        m = self.hp.shape[0]
        if context == "arb":
            from .interval import mpf_to_arb as conv
        else:
            from mpmath import iv, mp

            conv = mp.mpf if context == "mp" else iv.mpf
        for k, j in enumerate(self.pins):
            f.append(u[j] - conv(self.c[j]))
            if jacobian:
                J[m + k, j] = conv(1)
        return f, J
