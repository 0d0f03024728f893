r"""Rigorous interval engines and the banded (norm-wise Krawczyk) certificate of a spline's zero.

Engines
-------
An engine is the interval arithmetic in which the derived residuals and Jacobians are enclosed:
``"arb"`` (Arb balls through ``python-flint``, install ``symspiral[certify]``; C speed) or
``"mpmath"`` (``mpmath.iv``, pure Python; the reference).  ``"auto"`` takes Arb when it imports.
Both enclose the *same* sympy-derived expressions; the stable special functions ``log1p_x`` and
``dlog1p_x`` are monotone on (−1, ∞) and are enclosed from their values at the interval's ends
(a Taylor series with a rigorous tail bound near 0), as in :mod:`symspiral.verify`.  Arb alone
also encloses the clothoid moments ``clothoid_cos<n>``, ``clothoid_sin<n>`` (n ≤ 2: the chord of
a clothoid span and its Jacobian) by its rigorous integration of the entire integrand
t^n e^{i(bt + ct²/2)} (the Arb forms of the records in :mod:`symspiral.special.fresnel`), so clothoid spans, straight spans among them,
are certified with ``"arb"`` and not with ``"mpmath"``.

The banded certificate
----------------------
Let ``c`` be the high-precision solution, ``W = diag(w)`` the scale of the unknowns, ``S`` a
diagonal row scaling by powers of two and ``g(z) = S f(c + W z)``.  Take the point matrix
``A ≈ S J(c) W`` (any nonsingular matrix will do) and the Newton-type map
``T(z) = z − A⁻¹ g(z)``, whose fixed points are the zeros of ``g``.  On the ball
``B_r = {‖z‖₂ ≤ r}`` the mean-value form ``g(z) = g(0) + M z``, ``M`` in the interval Jacobian
``[S J(X) W]`` over the box ``X = c + W·[−r, r]ᴺ ⊇ c + W B_r``, gives

.. math:: ‖T(z)‖₂ ≤ β (η + γ r),  \quad  ‖T(z₁) − T(z₂)‖₂ ≤ β γ ‖z₁ − z₂‖₂,

with ``β ≥ ‖A⁻¹‖₂``, ``η ≥ ‖g(0)‖₂`` and ``γ ≥ ‖A − M‖₂`` for every ``M`` in the interval matrix.
If ``β (η + γ r) ≤ r`` then ``T`` maps ``B_r`` into itself and contracts (``βγ < 1``): ``g`` has
exactly one zero in ``B_r`` (Banach), and it lies within ``r* = βη / (1 − βγ)`` of 0.  This is
the Krawczyk operator ``K(X) = c − Y f(c) + (I − Y J(X))(X − c)`` with ``Y = A⁻¹`` bounded in a
norm instead of entrywise, as in Rump's verification methods for large sparse systems, where the
smallest singular value is bounded below through a Cholesky factorization of ``AᵀA − λ̃ I``
(S. M. Rump, *Verification methods: rigorous results using floating-point arithmetic*, Acta
Numerica 19 (2010) 287–449): the preconditioner is never formed, only its norm is bounded.

* ``β``: ``σ_min(A)² = λ_min(AᵀA)``.  With ``λ̃`` (a power of two below an inverse-iteration
  estimate of ``λ_min``) a Cholesky factor ``R`` of ``AᵀA − λ̃ I`` is computed — LAPACK's banded
  Cholesky in double precision, or :func:`symspiral.numeric.band_mp.band_cholesky` in mpmath when
  double precision is not enough (``AᵀA`` condition near 10¹⁶); then ``E = RᵀR − (AᵀA − λ̃ I)`` is
  enclosed entrywise in interval arithmetic (each entry a short sum — no interval elimination, so
  no wrapping), and ``AᵀA = RᵀR + λ̃ I − E ⪰ (λ̃ − ‖E‖₂) I`` (Weyl), ``‖E‖₂ ≤ ‖E‖∞`` for symmetric
  ``E``: ``β = (λ̃ − ‖E‖∞)^{-1/2}`` rounded up (Rump, *Verification of positive definiteness*,
  BIT 46 (2006), uses the same idea with an a-priori bound in place of the enclosure of E).
* ``η``: the interval residual at the point ``c``.
* ``γ ≤ (‖|Δ|‖₁ ‖|Δ|‖∞)^{1/2}`` with ``|Δ|`` the entrywise magnitude bound of ``[S J(X) W] − A``.

Every product is an interval (or ball) operation with outward rounding; the only non-rigorous
computations (``A``, ``λ̃``, ``R``) choose quantities whose effect is then enclosed.  The cost is
two interval evaluations of the system and ``O(N b²)`` operations for bandwidth ``b``: linear in
the number of spans.  The zero is proved unique in the 2-norm ball of relative radius ``r``,
which contains the box of relative radius ``r/√N`` reported as the uniqueness radius.
"""

from __future__ import annotations

import functools
import math
from typing import Any, Callable, Optional, Sequence

import numpy as np

from .balls import arf_to_mpf, mpf_to_arb  # noqa: F401  (mpf_to_arb: a public name here)

__all__ = ["ENGINES", "resolve_engine", "have_arb", "krawczyk_banded", "arb_namespace", "engine_of", "mpf_to_arb"]

ENGINES = ("auto", "arb", "mpmath")


def have_arb() -> bool:
    """Whether ``python-flint`` (Arb) imports."""
    try:
        import flint  # noqa: F401
    except ImportError:
        return False
    return True


def resolve_engine(engine: str) -> str:
    """``"arb"`` or ``"mpmath"`` for ``engine`` in :data:`ENGINES`."""
    from ..errors import InputError

    if engine not in ENGINES:
        raise InputError(f"interval engine must be one of {', '.join(ENGINES)}, not {engine!r}")
    if engine == "auto":
        return "arb" if have_arb() else "mpmath"
    if engine == "arb" and not have_arb():
        raise InputError("the 'arb' interval engine needs python-flint: pip install 'symspiral[certify]'")
    return engine


# ---------------------------------------------------------------- engines
class _IvEngine:
    """mpmath ``iv`` intervals."""

    name, context = "mpmath", "iv"

    def __init__(self):
        from mpmath import iv

        self.iv = iv
        self.unit = iv.mpf([-1, 1])

    def set_prec(self, prec: int) -> int:
        old, self.iv.prec = self.iv.prec, prec
        return old

    def point(self, x):
        """The exact interval of an mpf / float / int (at ``iv.prec`` ≥ its precision)."""
        return self.iv.mpf(x)

    lift = point

    def upper(self, x):
        from mpmath import mp

        return mp.make_mpf(self.iv.mpf(x)._mpi_[1])

    def lower(self, x):
        from mpmath import mp

        return mp.make_mpf(self.iv.mpf(x)._mpi_[0])

    def mag(self, x):
        """An mpf ≥ |t| for every t in x."""
        x = self.iv.mpf(x)
        return max(abs(self.upper(x)), abs(self.lower(x)))

    def magI(self, x):
        return self.iv.mpf(self.mag(x))

    def upI(self, x):
        return self.iv.mpf(self.upper(x))

    def mid(self, x):
        """A point (exact) near the middle of x."""
        x = self.iv.mpf(x)
        return self.iv.mpf(x.mid)

    def to_float(self, x) -> float:
        return float(self.iv.mpf(x).mid)

    def positive(self, x) -> bool:
        return bool(self.iv.mpf(x).a > 0)

    def sqrt(self, x):
        return self.iv.sqrt(x)

    def to_iv(self, x):
        """The mpmath interval of x (at ``iv.prec``)."""
        return self.iv.mpf(x)


class _ArbEngine:
    """Arb balls (python-flint)."""

    name, context = "arb", "arb"

    def __init__(self):
        import flint

        self.flint = flint
        self.arb = flint.arb
        self.unit = flint.arb(0, 1)

    def set_prec(self, prec: int) -> int:
        old, self.flint.ctx.prec = self.flint.ctx.prec, prec
        return old

    def point(self, x):
        return mpf_to_arb(x)

    def lift(self, x):
        return x if isinstance(x, self.arb) else mpf_to_arb(x)

    def upper(self, x):
        return arf_to_mpf(self.lift(x).upper(), math.inf)

    def lower(self, x):
        return arf_to_mpf(self.lift(x).lower(), -math.inf)

    def mag(self, x):
        return arf_to_mpf(self.lift(x).abs_upper(), math.inf)

    def magI(self, x):
        return self.arb(self.lift(x).abs_upper())

    def upI(self, x):
        return self.arb(self.lift(x).upper())

    def mid(self, x):
        return self.arb(self.lift(x).mid())

    def to_float(self, x) -> float:
        return float(self.lift(x).mid())

    def positive(self, x) -> bool:
        return bool(self.lift(x) > 0)

    def sqrt(self, x):
        return self.lift(x).sqrt()

    def to_iv(self, x):
        """An mpmath interval containing the ball x (at ``iv.prec``: rounded outward)."""
        from mpmath import iv

        return iv.mpf([self.lower(x), self.upper(x)])


def engine_of(name: str):
    """The engine object of ``name`` in :data:`ENGINES`."""
    return _ArbEngine() if resolve_engine(name) == "arb" else _IvEngine()


# ---------------------------------------------------------------- Arb special functions
# (declared with their records in symspiral.special; re-exported here by name)
from ..special.log1p import arb_dlog1p_x, arb_log1p_x  # noqa: E402,F401
from ..special.logdiv import arb_dlogdiv_a, arb_dlogdiv_b, arb_logdiv  # noqa: E402,F401


def _arb_sign(x):
    import flint

    x = flint.arb(x)
    if x > 0:
        return 1
    if x < 0:
        return -1
    return flint.arb(0, 1)


#: the clothoid moments with a ball enclosure (the chord and Jacobian of a clothoid span)
from ..special.fresnel import FUSED_NAMES as ARB_CLOTHOID_MOMENTS  # noqa: E402  (their Arb forms: the records)


def arb_namespace() -> dict:
    """Name -> function on real Arb balls for the code of :func:`symspiral.verify.certify_quad._printer`
    (branch-cut functions take an ``analytic`` flag, unused on the real line: outside its real
    domain an Arb function returns a non-finite ball)."""
    import flint

    # the printer's function table and ball logic, at call time (certify_quad imports this module)
    from .certify_quad import _ELEMENTARY, _and, _cmp, _not, _or, _pw

    A = flint.arb

    def mpf(v):
        if isinstance(v, tuple):  # mpmath's raw (sign, man, exp, bc): exact
            sign, man, exp, _ = v
            return A(flint.arf(((-1) ** sign * int(man), int(exp))))
        return A(v) if isinstance(v, (int, str)) else mpf_to_arb(v)

    def power(x, y, an=False):
        return A(x) ** (y if isinstance(y, int) else A(y))

    ns = {name: (lambda meth: (lambda x, an=False: getattr(A(x), meth)()))(meth)
          for name, (meth, _) in _ELEMENTARY.items() if name not in ("Abs", "sign")}
    ns.update(Abs=lambda x, an=False: abs(A(x)), sign=lambda x, an=False: _arb_sign(x), mpf=mpf, _an=False,
              _pow=power, _sqrt=lambda x, an=False: A(x).sqrt(), _rsqrt=lambda x, an=False: A(x).rsqrt(),
              _cmp=_cmp, _and=_and, _or=_or, _not=_not, _pw=_pw,
              _pi=lambda: A.pi(), _e=lambda: A(1).exp(), _euler=lambda: A.const_euler(),
              _catalan=lambda: A.const_catalan(), _phi=lambda: (1 + A(5).sqrt()) / 2)
    ns.update(_arb_functions())
    return ns


def _arb_functions() -> dict:
    """Each special-function record's Arb ball enclosure, by name."""
    from ..special import registry

    return {r.name: r.arb for r in registry.records() if r.arb is not None}


# ---------------------------------------------------------------- the banded certificate
def _gram(A: dict, m: int, zero) -> dict:
    """Upper triangle ``{(i, j): Σ_r A[r,i] A[r,j]}`` (i ≤ j) of ``AᵀA``."""
    rows: list[list] = [[] for _ in range(m)]
    for (r, c), v in A.items():
        rows[r].append((c, v))
    G: dict = {}
    for row in rows:
        row.sort(key=lambda t: t[0])
        for a, (i, vi) in enumerate(row):
            for j, vj in row[a:]:
                G[i, j] = G.get((i, j), zero) + vi * vj
    return G


def _float_band(G: dict, order: np.ndarray, n: int, shift: float = 0.0):
    """Upper band storage ``ab[u + i − j, j]`` of the permuted symmetric float matrix, and u."""
    inv = np.empty(n, np.int64)
    inv[order] = np.arange(n)
    ij = np.array(list(G.keys()), np.int64).reshape(-1, 2)
    pi, pj = inv[ij[:, 0]], inv[ij[:, 1]]
    lo, hi = np.minimum(pi, pj), np.maximum(pi, pj)
    u = int((hi - lo).max(initial=0))
    ab = np.zeros((u + 1, n))
    ab[u + lo - hi, hi] = np.fromiter(G.values(), float, len(G))
    ab[u] -= shift
    return ab, u


def _lambda_min_estimate(ab) -> Optional[float]:
    """Inverse-iteration estimate (from above) of the smallest eigenvalue of the band SPD matrix."""
    from scipy.linalg import cho_solve_banded, cholesky_banded

    try:
        cb = cholesky_banded(ab)
    except np.linalg.LinAlgError:
        return None
    n = ab.shape[1]
    x = 1.0 + (np.arange(n) % 7) / 7.0
    lam = None
    for _ in range(12):  # ‖x‖/‖G⁻¹x‖ ≥ λ_min, decreasing towards it
        x /= np.linalg.norm(x)
        y = cho_solve_banded((cb, False), x)
        new = 1.0 / np.linalg.norm(y)
        x = y
        if lam is not None and abs(new - lam) < lam / 100:
            return new
        lam = new
    return lam


def _spd_lower_bound(Gi: dict, order: np.ndarray, n: int, R: list, shift, E_):
    """Rigorous ``λ_min(G) ≥ shift − ‖E‖∞``, ``E = RᵀR − (G − shift·I)`` enclosed entrywise.

    ``Gi`` is the enclosure of G (upper triangle, original indices); ``R`` the rows of an upper
    factor in permuted positions, as ``{j: exact point}``.  Returns an engine number (may be ≤ 0).
    """
    inv = np.empty(n, np.int64)
    inv[order] = np.arange(n)
    zero = E_.point(0)
    E: dict = {}
    for k in range(n):
        items = sorted(R[k].items())
        for a, (i, vi) in enumerate(items):
            for j, vj in items[a:]:
                E[i, j] = E.get((i, j), zero) + vi * vj
    for (ci, cj), g in Gi.items():
        i, j = int(inv[ci]), int(inv[cj])
        key = (i, j) if i <= j else (j, i)
        E[key] = E.get(key, zero) - g
    s_iv = E_.point(shift)
    for j in range(n):
        E[j, j] = E.get((j, j), zero) + s_iv
    rowsum = [zero] * n
    for (i, j), e in E.items():
        a = E_.magI(e)
        rowsum[i] = rowsum[i] + a
        if i != j:
            rowsum[j] = rowsum[j] + a
    normE = max((E_.upI(v) for v in rowsum), key=E_.to_float, default=zero)
    return s_iv - normE


def sigma_min_lower_bound(A: dict, shape, E_) -> tuple[Optional[Any], str]:
    """Rigorous lower bound (engine number) of the smallest singular value of the point matrix A.

    The factor of ``AᵀA − λ̃ I`` comes from LAPACK's banded Cholesky in double precision when that
    suffices (its backward error, about ``10⁻¹⁶ ‖AᵀA‖``, must stay below λ̃), else from the banded
    Cholesky in mpmath; either way only its effect ``E`` enters the bound, enclosed in ``E_``.
    """
    from mpmath import mp
    from scipy.linalg import cholesky_banded

    from ..numeric.band_mp import band_cholesky, symmetric_band_order

    m, N = shape
    Gi = _gram(A, m, E_.point(0))
    order = symmetric_band_order(Gi.keys(), N)
    Gf = {k: E_.to_float(v) for k, v in Gi.items()}
    ab, u = _float_band(Gf, order, N)
    lam = _lambda_min_estimate(ab)
    if lam is not None and lam > 0:
        shift = mp.ldexp(1, int(math.floor(math.log2(lam / 2))))
        for _ in range(6):
            try:
                cb = cholesky_banded(_float_band(Gf, order, N, float(shift))[0])
            except np.linalg.LinAlgError:
                shift /= 4
                continue
            R = [{} for _ in range(N)]
            for d in range(u + 1):  # cb[u + i − j, j] = R[i, j]
                for j in range(u - d, N):
                    v = cb[d, j]
                    if v != 0.0:
                        R[j - (u - d)][j] = E_.point(float(v))
            low = _spd_lower_bound(Gi, order, N, R, shift, E_)
            if E_.positive(low):
                return E_.sqrt(low), ""
            break  # double precision is not enough here: the mpmath factor below
    # mpmath Cholesky: as accurate as the working precision
    Gm = {k: E_.upper(E_.mid(v)) for k, v in Gi.items()}
    if lam is None:
        try:
            R0 = band_cholesky(Gm, N, order, mp.sqrt)
        except ValueError:
            return None, "the Jacobian is numerically singular at the high-precision solution"
        lam = float(min(row[k] for k, row in enumerate(R0))) ** 2 / N  # crude: the smallest pivot
    shift = mp.ldexp(1, int(math.floor(math.log2(max(lam, 1e-300) / 2))))
    for _ in range(12):
        B = dict(Gm)
        for j in range(N):
            B[j, j] = B.get((j, j), mp.mpf(0)) - shift
        try:
            Rm = band_cholesky(B, N, order, mp.sqrt)
        except ValueError:
            shift /= 4
            continue
        R = [{j: E_.point(v) for j, v in row.items()} for row in Rm]
        low = _spd_lower_bound(Gi, order, N, R, shift, E_)
        if E_.positive(low):
            return E_.sqrt(low), ""
        shift /= 4
    return None, "no positive lower bound of the Jacobian's smallest singular value could be proved"


def _row_scale(J: dict, m: int, E_) -> list:
    """Powers of two making each row's largest entry about 1 (exact scalings)."""
    big = [0.0] * m
    for (r, _), v in J.items():
        a = abs(E_.to_float(v))
        if a > big[r]:
            big[r] = a
    return [math.ldexp(1.0, -math.frexp(b)[1]) if b > 0 and math.isfinite(b) else 1.0 for b in big]


def krawczyk_banded(hp, c: Sequence, w: Sequence, radii: Sequence[float], engine: str = "auto"):
    """Banded certificate over 2-norm balls of relative radius r in ``radii`` (module docstring).

    Returns ``(u, K)`` on success — ``u`` the relative radius of a box in which the zero is unique
    (``r/√N``, rounded down) and ``K`` the enclosure as mpmath intervals ``c_j ± r* w_j`` — or
    ``(None, reason)``.  The caller sets ``mp`` and ``iv`` to the working precision; the engine
    follows ``mp.prec``.
    """
    from mpmath import iv, mp

    E_ = engine_of(engine)
    m, N = hp.shape
    old = E_.set_prec(mp.prec)
    try:
        cI = [E_.point(v) for v in c]
        wI = [E_.point(v) for v in w]
        fc, Jc = hp.evaluate(cI, E_.context)  # enclosures at the point c
        # the point matrix A = S mid(J(c)) W: any matrix does, its distance to J(X) is enclosed below
        wJ = {(r, k): E_.lift(v) * wI[k] for (r, k), v in Jc.items()}
        s = [E_.point(x) for x in _row_scale(wJ, m, E_)]
        A = {(r, k): E_.mid(v * s[r]) for (r, k), v in wJ.items()}
        sig, why = sigma_min_lower_bound(A, (m, N), E_)
        if sig is None:
            return None, why
        bI = E_.upI(1 / sig)
        eta2 = E_.point(0)
        for v, sr in zip(fc, s):
            eta2 = eta2 + E_.magI(E_.lift(v) * sr) ** 2
        eI = E_.upI(E_.sqrt(eta2))
        beta, eta = E_.upper(bI), E_.upper(eI)
        zero = E_.point(0)
        reason = ""
        todo = [float(r) for r in radii]
        retried = False
        while todo:
            r = todo.pop(0)
            rI = E_.point(mp.mpf(r))
            X = [cj + wj * rI * E_.unit for cj, wj in zip(cI, wI)]
            JX = hp.evaluate(X, E_.context)[1]
            rows, cols = [zero] * m, [zero] * N
            for key in set(JX) | set(A):
                rr, cc = key
                d = E_.lift(JX.get(key, 0)) * wI[cc] * s[rr] - A.get(key, zero)
                a = E_.magI(d)
                rows[rr] = rows[rr] + a
                cols[cc] = cols[cc] + a
            rmax = max((E_.upI(v) for v in rows), key=E_.to_float)
            cmax = max((E_.upI(v) for v in cols), key=E_.to_float)
            gI = E_.upI(E_.sqrt(rmax * cmax))
            q = E_.upper(bI * gI)
            bound = E_.upper(bI * (eI + gI * rI))
            if not (q < 1 and bound <= mp.mpf(r)):
                reason = (f"K(X) ⊄ X for the ball of relative radius {r:.0e}: β(η + γr) = {mp.nstr(bound, 3)} "
                          f"(β = {mp.nstr(beta, 3)}, η = {mp.nstr(eta, 3)}, γ = {mp.nstr(E_.upper(gI), 3)})")
                # γ grows about linearly with r: once, the radius at which βγ would be about 1/4
                guess = float(r / (4 * max(q, mp.mpf(1))))
                if not retried and q > 1 / 4 and (not todo or guess > 10 * todo[0]) and guess > float(eta) * 1e3:
                    todo.insert(0, guess)
                    retried = True
                continue
            rstar = E_.upper(bI * eI / (1 - bI * gI))
            K = [iv.mpf(cj) + iv.mpf(rstar) * iv.mpf(wj) * iv.mpf([-1, 1]) for cj, wj in zip(c, w)]
            return mp.mpf(r) / mp.sqrt(N) * (1 - mp.mpf(10) ** -10), K
        return None, reason
    finally:
        E_.set_prec(old)
