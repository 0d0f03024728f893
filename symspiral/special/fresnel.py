r"""The clothoid chord integral and its moments, through Fresnel integrals (numpy, mpmath, C).

For a clothoid span of arclength L with end curvatures κ_a, κ_b the canonical chord is
L·F(b, c) with b = κ_a L and c = (κ_b − κ_a) L (Kuroda et al. 1998, eqs. (19), (21)), where

.. math:: M_n(b, c) = \int_0^1 t^n e^{i\varphi(t)}\,dt, \qquad \varphi(t) = b t + c t^2/2, \qquad F = M_0.

The Jacobian needs ∂F/∂b = i M_1 and ∂F/∂c = (i/2) M_2.  Completing the square
(φ = y² − x_0², y = (b + c t)/√(2c), derived by :func:`derive_forms`) gives, for c > 0,

.. math:: F = \sqrt{2\pi/c}\, e^{i\pi/4} \left[K(x_0) - e^{i\varphi(1)} K(x_1)\right],
          \qquad K(x) = \frac{e^{-i(x^2+\pi/4)}}{\sqrt\pi} \int_x^\infty e^{iy^2} dy,

with x_0 = b/√(2c), x_1 = (b + c)/√(2c); K is the smooth (non-oscillating) auxiliary Fresnel
function, so no phase b²/(2c) is formed unless the inflection t = −b/c lies inside the span
(K(−x) = e^{−ix²} − K(x)).  c < 0 is the complex conjugate of (−b, −c).  Integrating d(t^n e^{iφ})
by parts gives b M_0 + c M_1 = −i(e^{iφ(1)} − 1) and b M_1 + c M_2 = −i e^{iφ(1)} + i M_0.

Branches (the same in numpy and C; switch points chosen from the error analysis in the tests):

* |c| ≤ 4 (small quadratic coefficient, incl. the circle and the line): the series in c,
  M_n = Σ_k (ic/2)^k/k! m_{n+2k}(b) with m_j(b) = ∫ t^j e^{ibt} dt, the m_j by upward recurrence
  m_j = (e^{ib} − j m_{j−1})/(ib) for j < |b| and downward from a start index where the neglected
  start value is damped below 1e-17 for j ≥ |b| (each direction is the stable one there);
  the sum's terms exceed it by at most e^{|c|/2} ≤ e², so about one digit is lost at |c| = 4.
  The C form evaluates the same sums faster: for |b| ≤ 1/2 the m_j directly,
  m_j(b) = Σ_l (ib)^l/(l!(j + l + 1)) (no serial recurrence, no sine or cosine), with the numbers of
  terms in c and in b fixed per tier of |c| and |b| (bounds from the tolerance, :func:`_small_tiers`)
  so that its loops unroll; elsewhere the downward recurrence two steps per link,
  m_{k−2} = e^{ib}(1 − ib/k)/(k − 1) − b² m_k/(k(k − 1)).  Results agree with numpy's to rounding.
* |c| > 4: the Fresnel form above, the moments from the two identities (division by |c| > 4).
  K(x) for x ≤ 3 from ``scipy.special.fresnel`` (numpy) or a Taylor series about tabulated
  centres x_j = j/2 derived from K' = −2ixK − e^{−iπ/4}/√π (C), and for x > 3 from the Laplace
  continued fraction of erfc (K(x) = 1/(2√π (z + ½/(z + 1/(z + 3/2/(z + …))))), z = e^{−iπ/4} x).

Accuracy (``tests/test_fresnel.py``, against mpmath at 50 digits over |c| ≤ 1e4, |b| ≤ 1e3):
absolute error of F, M_1, M_2 below about (1 + |b| + |c|/2)·eps, which is the conditioning of
the integral itself (the phase φ carries a relative rounding error eps).
"""

from __future__ import annotations

import numpy as np

__all__ = ["aux_fresnel", "clothoid_moments", "mp_clothoid_moments", "c_source", "derive_forms",
           "NUMPY_TWINS", "MPMATH_TWINS", "FUSED_NAMES", "C_SERIES_LIMIT"]

C_SERIES_LIMIT = 4.0  # |c| at or below: series in c; above: Fresnel form
_FRESNEL_LIMIT = 3.0  # K(x): Fresnel integrals (numpy) / tabulated Taylor (C) at or below, continued fraction above
_SQRT_PI = float(np.sqrt(np.pi))
_BETA = np.exp(-0.25j * np.pi) / _SQRT_PI  # K'(x) = −2ixK(x) − β
_TOL = 1e-17


def _cf_depth(x: float) -> int:
    return 40 if x < 6.0 else (20 if x < 10.0 else 10)


def _aux_cf(x):
    z = np.exp(-0.25j * np.pi) * x
    f = z.copy()
    for k in range(_cf_depth(float(np.min(x))), 0, -1):
        f = z + (0.5 * k) / f
    return 1.0 / (2.0 * _SQRT_PI * f)


def _aux_fresnel_integrals(x):
    from scipy.special import fresnel

    S, C = fresnel(x * np.sqrt(2.0 / np.pi))
    T = 0.5 * _SQRT_PI * np.exp(0.25j * np.pi) - np.sqrt(np.pi / 2.0) * (C + 1j * S)  # ∫_x^∞ e^{iy²} dy
    return np.exp(-1j * (x * x + 0.25 * np.pi)) * T / _SQRT_PI


def aux_fresnel(x):
    r"""The auxiliary Fresnel function K(x) = e^{−i(x²+π/4)}/√π ∫_x^∞ e^{iy²} dy for x ≥ 0 (complex array).

    K(0) = 1/2 and K(x) ~ i e^{−iπ/4}/(2√π x) as x → ∞; smooth, no oscillation.

    Examples
    --------
    >>> k0 = complex(aux_fresnel(np.array([0.0]))[0])
    >>> abs(k0 - 0.5) < 1e-15
    True
    """
    x = np.asarray(x, dtype=float)
    out = np.empty(x.shape, complex)
    near = x <= _FRESNEL_LIMIT
    if near.any():
        out[near] = _aux_fresnel_integrals(x[near])
    if (~near).any():
        out[~near] = _aux_cf(x[~near])
    return out


def _series_terms(cmax: float) -> int:
    """Terms k = 0..K of the series in c with (|c|/2)^k/k! below 1e-17 beyond K."""
    K, term = 0, 1.0
    while term > _TOL:
        K += 1
        term *= 0.5 * cmax / K
    return K


def _down_start(bmax: float, top: int) -> int:
    """Start index N of the downward recurrence: the start error is damped by Π_{k>top}^{N} |b|/k < 1e-17."""
    N, damp = top, 1.0
    while damp > _TOL:
        N += 1
        damp *= bmax / N
    return N


def _moments_exp(b, top: int):
    """m_j(b) = ∫_0^1 t^j e^{ibt} dt for j = 0..top, shape (top + 1,) + b.shape."""
    ab = np.abs(b)
    e = np.exp(1j * b)
    m = np.empty((top + 1,) + b.shape, complex)
    down = ab < top  # some j ≥ |b| needs the downward recurrence
    if down.any():
        bd, ed = b[down], e[down]
        mk = np.zeros(bd.shape, complex)
        for k in range(_down_start(float(ab[down].max()), top), 0, -1):
            mk = (ed - 1j * bd * mk) / k  # m_{k−1}
            if k - 1 <= top:
                m[k - 1][down] = mk
    up = ab >= 1.0
    if up.any():
        bu, eu = b[up], e[up]
        half = 0.5 * bu
        cur = np.sin(half) / half * np.exp(1j * half)  # m_0 = (e^{ib} − 1)/(ib) without cancellation
        abu = ab[up]
        for j in range(0, top + 1):
            if j > 0:
                cur = (eu - j * cur) / (1j * bu)
            sel = j < abu
            if not sel.any():
                break
            m[j][up] = np.where(sel, cur, m[j][up])
    return m


def _moments_series(b, c):
    K = _series_terms(float(np.abs(c).max()) if c.size else 0.0)
    m = _moments_exp(b, 2 * K + 2)
    w = 0.5j * c
    f = np.zeros(b.shape, complex)
    g = np.zeros(b.shape, complex)
    h = np.zeros(b.shape, complex)
    for k in range(K, -1, -1):  # Horner in w = ic/2 with the 1/k! folded in
        f = f * w / (k + 1) + m[2 * k]
        g = g * w / (k + 1) + m[2 * k + 1]
        h = h * w / (k + 1) + m[2 * k + 2]
    return f, g, h


def _moments_fresnel(b, c):
    neg = c < 0
    b = np.where(neg, -b, b)
    c = np.abs(c)
    r = np.sqrt(2.0 * c)
    x0, x1 = b / r, (b + c) / r
    E1 = np.exp(1j * (b + 0.5 * c))
    k0, k1 = aux_fresnel(np.abs(x0)), aux_fresnel(np.abs(x1))
    inside = (x0 < 0) & (x1 > 0)  # the inflection t = −b/c lies in the span
    bracket = np.where(x0 >= 0, k0 - E1 * k1, E1 * k1 - k0)
    bracket = np.where(inside, np.exp(-1j * x0 * x0) - k0 - E1 * k1, bracket)
    f = np.sqrt(2.0 * np.pi / c) * np.exp(0.25j * np.pi) * bracket
    g = (-b * f - 1j * (E1 - 1.0)) / c
    h = (-1j * E1 + 1j * f - b * g) / c
    return (np.where(neg, v.conj(), v) for v in (f, g, h))


def clothoid_moments(b, c):
    """M_0, M_1, M_2 of φ(t) = b t + c t²/2 on [0, 1] (complex arrays of the broadcast shape).

    Parameters
    ----------
    b, c : array_like
        Linear and quadratic phase coefficients (for a span: b = κ_a L, c = (κ_b − κ_a) L = (dκ/ds) L²).

    Examples
    --------
    >>> F, M1, M2 = clothoid_moments(0.0, 0.0)  # the straight line: ∫ t^n dt
    >>> float(F.real), float(M1.real), round(float(M2.real), 15)
    (1.0, 0.5, 0.333333333333333)
    """
    b, c = np.broadcast_arrays(np.asarray(b, float), np.asarray(c, float))
    shape = b.shape
    b, c = b.ravel(), c.ravel()
    out = [np.full(b.shape, np.nan + 0j) for _ in range(3)]
    ok = np.isfinite(b) & np.isfinite(c)
    ser = ok & (np.abs(c) <= C_SERIES_LIMIT)
    fr = ok & ~ser
    with np.errstate(all="ignore"):
        for sel, fn in ((ser, _moments_series), (fr, _moments_fresnel)):
            if sel.any():
                for o, v in zip(out, fn(b[sel], c[sel])):
                    o[sel] = v
    return tuple(o.reshape(shape) for o in out)


# --------------------------------------------------------------------------- twins for code generation
#: the six real components, in this order: Re/Im of M_0, M_1, M_2 (``clothoid_cos0`` = ∫ cos φ, ...)
FUSED_NAMES = ("clothoid_cos0", "clothoid_sin0", "clothoid_cos1", "clothoid_sin1", "clothoid_cos2", "clothoid_sin2")

_last: list = [None, None, None]  # copies of (b, c) of the last evaluation, and its components


def _components(b, c):
    """All six components at once.  A generated kernel calls the six twins on the same two arrays, so
    the last evaluation is kept and reused when the arguments are equal (compared by value: O(m))."""
    lb, lc, comps = _last
    if (lb is not None and lb.shape == b.shape and lc.shape == c.shape
            and np.array_equal(lb, b) and np.array_equal(lc, c)):
        return comps
    F, M1, M2 = clothoid_moments(b, c)
    comps = (F.real, F.imag, M1.real, M1.imag, M2.real, M2.imag)
    _last[:] = [np.array(b, dtype=float), np.array(c, dtype=float), comps]
    return comps


def _twin(k):
    def f(b, c):
        b, c = np.broadcast_arrays(np.asarray(b, dtype=float), np.asarray(c, dtype=float))
        return _components(b, c)[k]

    f.__name__ = FUSED_NAMES[k]
    return f


#: numpy twins by name (the kernels' lambdify namespace)
NUMPY_TWINS = {name: _twin(k) for k, name in enumerate(FUSED_NAMES)}


def mp_clothoid_moments(b, c):
    """M_0, M_1, M_2 in mpmath at the working precision (erf reduction with guard digits; exact limits)."""
    import mpmath as mp

    b, c = mp.mpf(b), mp.mpf(c)
    dps = mp.mp.dps
    guard = 15 + 2 * int(mp.log10(1 + abs(b) + abs(c))) + (2 * int(max(0, -mp.log10(abs(c)))) if c else 0)
    with mp.workdps(dps + guard):
        if c == 0:
            if b == 0:
                return mp.mpc(1), mp.mpc(1) / 2, mp.mpc(1) / 3
            e = mp.expj(b)
            m0 = mp.expj(b / 2) * mp.sin(b / 2) / (b / 2)
            m1 = (e - m0) / (1j * b)
            m2 = (e - 2 * m1) / (1j * b)
            out = (m0, m1, m2)
        else:
            w = mp.sqrt(-0.5j * c)  # i c/2 (t + b/c)² = −(w (t + b/c))²
            F = mp.expj(-b * b / (2 * c)) * mp.sqrt(mp.pi) / (2 * w) * (mp.erf(w * (1 + b / c)) - mp.erf(w * b / c))
            E1 = mp.expj(b + c / 2)
            M1 = (-b * F - 1j * (E1 - 1)) / c
            M2 = (-1j * E1 + 1j * F - b * M1) / c
            out = (F, M1, M2)
    return tuple(+v for v in out)


def _mp_twin(k):
    def f(b, c):
        v = mp_clothoid_moments(b, c)[k // 2]
        return v.real if k % 2 == 0 else v.imag

    f.__name__ = "mp_" + FUSED_NAMES[k]
    return f


#: mpmath twins by name
MPMATH_TWINS = {name: _mp_twin(k) for k, name in enumerate(FUSED_NAMES)}


# --------------------------------------------------------------------------- C
#: term counts of the small-argument tiers of the C form: K terms in c, NL terms in b
_TIERS_K, _TIERS_NL = (4, 7, 11), (6, 10, 16)


def _small_tiers() -> str:
    """C branches of the small-argument tiers, bounds from the tolerance: (|c|/2)^K/K! ≤ tol for
    |c| ≤ 2 (tol K!)^(1/K), |b|^NL/NL! ≤ tol for |b| ≤ (tol NL!)^(1/NL) (both 1 % inside)."""
    import math

    cks = [0.99 * 2 * (_TOL * math.factorial(K)) ** (1 / K) for K in _TIERS_K]
    bls = [min(0.5, 0.99 * (_TOL * math.factorial(nl)) ** (1 / nl)) for nl in _TIERS_NL]
    lines = []
    for K, ck in zip(_TIERS_K, cks):
        inner = " else ".join(f"if (ab <= {bl!r}) {{ symspiral_moments_small(b, c, {K}, {nl}, F, M1, M2); return; }}"
                              for nl, bl in zip(_TIERS_NL, bls))
        lines.append(f"        if (ac <= {ck!r}) {{ {inner} }}")
    return "\n".join(lines)


def _c_complex_table(name: str, values) -> str:
    body = ",\n    ".join(f"{v.real!r} + {v.imag!r} * I" for v in values)
    return f"static const double complex {name}[{len(values)}] = {{\n    {body}\n}};\n"


def c_source() -> str:
    """C99 source of ``symspiral_clothoid6(b, c, out[6])`` and the six one-component wrappers.

    The Taylor centres K(j/2), j = 0..6, are computed here in mpmath (40 digits)."""
    import mpmath as mp

    with mp.workdps(40):
        cent = []
        for j in range(7):
            x = mp.mpf(j) / 2
            T = mp.expj(mp.pi / 4) * mp.sqrt(mp.pi) / 2 * mp.erfc(mp.expj(-mp.pi / 4) * x)
            cent.append(complex(mp.expj(-(x * x + mp.pi / 4)) * T / mp.sqrt(mp.pi)))
    lim, flim, tol = repr(C_SERIES_LIMIT), repr(_FRESNEL_LIMIT), repr(_TOL)
    tiers = _small_tiers()
    inv = ",".join(repr(1.0 / k) if k else "0.0" for k in range(512))
    return ("#include <complex.h>\n" + _c_complex_table("SYMSPIRAL_AUXF_CENTRE", cent)
            + f"static const double SYMSPIRAL_INV[512] = {{{inv}}};\n" + f"""
/* complex products without the C99 Annex G infinity checks (no library call) */
static inline double complex symspiral_cmul(double complex a, double complex b) {{
    double ar = creal(a), ai = cimag(a), br = creal(b), bi = cimag(b);
    return (ar * br - ai * bi) + (ar * bi + ai * br) * I;
}}
static inline double complex symspiral_cinv(double complex a) {{
    double ar = creal(a), ai = cimag(a), d = ar * ar + ai * ai;
    return ar / d - (ai / d) * I;
}}
#define CMUL symspiral_cmul
static double complex symspiral_auxf(double x) {{ /* K(x), x >= 0 */
    const double complex beta = {float(_BETA.real)!r} + {float(_BETA.imag)!r} * I;
    if (x <= {flim}) {{ /* Taylor about x_j = j/2 from K' = -2ixK - beta */
        int j = (int)(x * 2.0 + 0.5);
        double x0 = 0.5 * j, h = x - x0, hp = h * h;
        double complex am = SYMSPIRAL_AUXF_CENTRE[j], a = CMUL(-2.0 * x0 * I, am) - beta, s = am + a * h;
        for (int n = 1; n < 30; ++n) {{
            double complex an = CMUL((-2.0 / (n + 1)) * I, x0 * a + am);
            s += an * hp; hp *= h; am = a; a = an;
        }}
        return s;
    }}
    double complex z = ({float(np.cos(np.pi / 4))!r} - {float(np.sin(np.pi / 4))!r} * I) * x, f = z;
    int depth = x < 6.0 ? 40 : (x < 10.0 ? 20 : 10);
    for (int k = depth; k > 0; --k) f = z + (0.5 * k) * symspiral_cinv(f);
    return symspiral_cinv({float(2 * _SQRT_PI)!r} * f);
}}
/* small |b| and |c|: sum_k (ic/2)^k/k! m_(n+2k)(b), m_j(b) = sum_l (ib)^l / (l! (j + l + 1)), with the term
   counts K, NL fixed per tier (constants at each call: loops unrolled, no data-dependent trip counts) */
#if defined(__GNUC__)
#define SYMSPIRAL_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define SYMSPIRAL_ALWAYS_INLINE inline
#endif
static SYMSPIRAL_ALWAYS_INLINE void symspiral_moments_small(double b, double c, const int K, const int NL,
                                                            double complex *F, double complex *M1, double complex *M2) {{
    double p[24], mr[32], mi[32];
    p[0] = 1.0; /* p[l] = (-1)^floor(l/2) b^l / l!: (ib)^l is p[l] (l even), i p[l] (l odd) */
    for (int l = 1; l <= NL; ++l) p[l] = p[l - 1] * b * SYMSPIRAL_INV[l] * (l % 2 ? 1.0 : -1.0);
    for (int j = 0; j <= 2 * K + 2; ++j) {{
        double re = 0.0, im = 0.0;
        for (int l = NL - (NL % 2); l >= 0; l -= 2) re += p[l] * SYMSPIRAL_INV[j + l + 1];
        for (int l = NL - 1 + (NL % 2); l >= 1; l -= 2) im += p[l] * SYMSPIRAL_INV[j + l + 1];
        mr[j] = re; mi[j] = im;
    }}
    double hc = 0.5 * c, fr = 0.0, fi = 0.0, gr = 0.0, gi = 0.0, hr = 0.0, hi = 0.0, t;
    for (int k = K; k >= 0; --k) {{ /* Horner in w = ic/2: times w/(k+1) = i s, s real */
        double sk = hc * SYMSPIRAL_INV[k + 1];
        t = -sk * fi + mr[2 * k]; fi = sk * fr + mi[2 * k]; fr = t;
        t = -sk * gi + mr[2 * k + 1]; gi = sk * gr + mi[2 * k + 1]; gr = t;
        t = -sk * hi + mr[2 * k + 2]; hi = sk * hr + mi[2 * k + 2]; hr = t;
    }}
    *F = fr + fi * I; *M1 = gr + gi * I; *M2 = hr + hi * I;
}}
static void symspiral_clothoid_moments(double b, double c, double complex *F, double complex *M1, double complex *M2) {{
    if (!(fabs(b) <= 1e300 && fabs(c) <= 1e300)) {{ *F = *M1 = *M2 = NAN; return; }}
    {{ /* tiers: K terms in c suffice for |c| <= CK (|c|/2)^K/K! <= tol, NL terms in b for |b| <= BL */
        double ac = fabs(c), ab = fabs(b);
{tiers}
    }}
    if (fabs(c) <= {lim}) {{ /* series in c over the moments m_j(b) of e^(ibt) */
        int K = 0; double term = 1.0, ab = fabs(b);
        while (term > {tol}) {{ ++K; term *= 0.5 * fabs(c) * SYMSPIRAL_INV[K]; }}
        int top = 2 * K + 2;
        double complex m[2 * 64 + 3];
        if (top > 2 * 64 + 2) top = 2 * 64 + 2;
        if (ab <= 0.5 && top <= 24) {{ /* small |b|: m_j(b) = sum_l (ib)^l / (l! (j + l + 1)), each j on its
            own (no serial recurrence, no sine or cosine); the tail beyond nl is below 2 |b|^nl / nl! */
            int nl = 0; double term = 1.0;
            while (term > {tol}) {{ ++nl; term *= ab * SYMSPIRAL_INV[nl]; }}
            double p[40]; p[0] = 1.0; /* p[l] = (-1)^floor(l/2) b^l / l!: (ib)^l is p[l] (l even), i p[l] (l odd) */
            for (int l = 1; l <= nl; ++l) p[l] = p[l - 1] * b * SYMSPIRAL_INV[l] * (l % 2 ? 1.0 : -1.0);
            for (int j = 0; j <= top; ++j) {{
                double re = 0.0, im = 0.0;
                for (int l = nl - (nl % 2); l >= 0; l -= 2) re += p[l] * SYMSPIRAL_INV[j + l + 1];
                for (int l = nl - 1 + (nl % 2); l >= 1; l -= 2) im += p[l] * SYMSPIRAL_INV[j + l + 1];
                m[j] = re + im * I;
            }}
        }} else {{
            double complex e = cos(b) + sin(b) * I;
            if (ab < top) {{ /* downward, stable for j >= |b| */
                int N = top; double damp = 1.0;
                while (damp > {tol}) {{ ++N; damp *= ab * (N < 512 ? SYMSPIRAL_INV[N] : 1.0 / N); }}
                /* two steps per link of the serial chain: m_(k-2) = e (1 - ib/k)/(k-1) - b^2/(k(k-1)) m_k
                   (the two one-step recurrences composed), m_(k-1) = (e - ib m_k)/k beside it */
                double complex mk = 0.0;
                int k = N;
                for (; k >= 2; k -= 2) {{
                    double ik = k < 512 ? SYMSPIRAL_INV[k] : 1.0 / k, ik1 = k - 1 < 512 ? SYMSPIRAL_INV[k - 1] : 1.0 / (k - 1);
                    double complex a = CMUL(e, 1.0 - (b * ik) * I) * ik1;
                    double complex m1 = (e - CMUL(b * I, mk)) * ik;
                    double complex m2 = a - (b * b * ik * ik1) * mk;
                    if (k - 1 <= top) m[k - 1] = m1;
                    if (k - 2 <= top) m[k - 2] = m2;
                    mk = m2;
                }}
                if (k == 1) m[0] = e - CMUL(b * I, mk);
            }}
            if (ab >= 1.0) {{ /* upward, stable for j < |b| */
                double half = 0.5 * b;
                double complex cur = sin(half) / half * (cos(half) + sin(half) * I), mib = (-1.0 / b) * I;
                for (int j = 0; j <= top && j < ab; ++j) {{
                    if (j > 0) cur = CMUL(e - j * cur, mib);
                    m[j] = cur;
                }}
            }}
        }}
        double hc = 0.5 * c, fr = 0.0, fi = 0.0, gr = 0.0, gi = 0.0, hr = 0.0, hi = 0.0, t;
        for (int k = K; k >= 0; --k) {{ /* Horner in w = ic/2: times w/(k+1) = i s, s real */
            double sk = hc * SYMSPIRAL_INV[k + 1];
            t = -sk * fi + creal(m[2 * k]); fi = sk * fr + cimag(m[2 * k]); fr = t;
            t = -sk * gi + creal(m[2 * k + 1]); gi = sk * gr + cimag(m[2 * k + 1]); gr = t;
            t = -sk * hi + creal(m[2 * k + 2]); hi = sk * hr + cimag(m[2 * k + 2]); hr = t;
        }}
        double complex f = fr + fi * I, g = gr + gi * I, h = hr + hi * I;
        *F = f; *M1 = g; *M2 = h;
        return;
    }}
    int neg = c < 0;
    if (neg) {{ b = -b; c = -c; }}
    double r = sqrt(2.0 * c), x0 = b / r, x1 = (b + c) / r;
    double complex E1 = cos(b + 0.5 * c) + sin(b + 0.5 * c) * I;
    double complex k0 = symspiral_auxf(fabs(x0)), k1 = symspiral_auxf(fabs(x1)), br;
    if (x0 >= 0) br = k0 - CMUL(E1, k1);
    else if (x1 <= 0) br = CMUL(E1, k1) - k0;
    else br = (cos(x0 * x0) - sin(x0 * x0) * I) - k0 - CMUL(E1, k1);
    double complex f = sqrt({float(2 * np.pi)!r} / c) * CMUL({float(np.cos(np.pi / 4))!r} + {float(np.sin(np.pi / 4))!r} * I, br);
    double complex g = (-b * f - CMUL(I, E1 - 1.0)) * (1.0 / c);
    double complex h = (CMUL(I, f - E1) - b * g) * (1.0 / c);
    if (neg) {{ f = conj(f); g = conj(g); h = conj(h); }}
    *F = f; *M1 = g; *M2 = h;
}}
static inline void symspiral_clothoid6(double b, double c, double *v0, double *v1, double *v2, double *v3,
                                       double *v4, double *v5) {{
    double complex F, M1, M2;
    symspiral_clothoid_moments(b, c, &F, &M1, &M2);
    *v0 = creal(F); *v1 = cimag(F); *v2 = creal(M1); *v3 = cimag(M1); *v4 = creal(M2); *v5 = cimag(M2);
}}
""" + "".join(
        f"static inline double {name}(double b, double c) {{ double v[6]; "
        f"symspiral_clothoid6(b, c, v, v + 1, v + 2, v + 3, v + 4, v + 5); return v[{k}]; }}\n"
        for k, name in enumerate(FUSED_NAMES)))


# --------------------------------------------------------------------------- sympy derivation
def derive_forms() -> dict:
    """The reductions above, derived in sympy (imported here only).

    Returns a dict of sympy expressions: ``"phase_square"`` (φ − (y² − x_0²), zero),
    ``"fresnel"`` (M_0 for c > 0 from sympy's own integral of e^{iy²} after the substitution, erf form;
    ``"dt_dy"`` checks the substitution's Jacobian, zero),
    ``"fresnel_form"`` (the auxiliary-function form used here, with ``K`` as a sympy function),
    ``"ode"`` (K' + 2ixK + e^{−iπ/4}/√π with K written through erfc, zero),
    ``"ibp0"``/``"ibp1"`` (the integration-by-parts identities as integrands whose integral over
    [0, 1] is zero, each equal to −i d/dt(t^n e^{iφ}) minus the identity's terms: zero),
    ``"series"`` (the first terms of M_0 in powers of c, from expanding e^{ict²/2}).
    """
    import sympy as sp

    t, y = sp.symbols("t y", real=True)
    b = sp.Symbol("b", real=True)
    c = sp.Symbol("c", positive=True)
    x = sp.Symbol("x", nonnegative=True)
    phi = b * t + c * t**2 / 2
    ysub = (b + c * t) / sp.sqrt(2 * c)
    x0 = b / sp.sqrt(2 * c)
    out = {"phase_square": sp.simplify(phi - (ysub**2 - x0**2))}
    # dt = √(2/c) dy and e^{iφ} = e^{−i x_0²} e^{i y²}: the reduction to ∫ e^{iy²} (erf / Fresnel form, sympy's)
    xa, xb = sp.symbols("x_a x_b", real=True)
    inner = sp.integrate(sp.exp(sp.I * y**2), (y, xa, xb))
    out["dt_dy"] = sp.simplify(sp.diff(ysub, t) * sp.sqrt(2 / c) - 1)  # zero
    out["fresnel"] = sp.sqrt(2 / c) * sp.exp(-sp.I * x0**2) * inner.subs({xa: x0, xb: ysub.subs(t, 1)})
    Kx = sp.exp(-sp.I * (x**2 + sp.pi / 4)) / sp.sqrt(sp.pi) * (
        sp.exp(sp.I * sp.pi / 4) * sp.sqrt(sp.pi) / 2 * sp.erfc(sp.exp(-sp.I * sp.pi / 4) * x))
    out["ode"] = sp.simplify(sp.diff(Kx, x) + 2 * sp.I * x * Kx + sp.exp(-sp.I * sp.pi / 4) / sp.sqrt(sp.pi))
    K = sp.Function("K")
    x1 = (b + c) / sp.sqrt(2 * c)
    out["fresnel_form"] = sp.sqrt(2 * sp.pi / c) * sp.exp(sp.I * sp.pi / 4) * (
        K(x0) - sp.exp(sp.I * phi.subs(t, 1)) * K(x1))
    out["K_erfc"] = sp.Lambda(x, Kx)
    E = sp.exp(sp.I * phi)
    # −i d/dt(t^n e^{iφ}) = −i n t^{n−1} e^{iφ} + t^n φ' e^{iφ}; integrated: b M_n + c M_{n+1} = −i[t^n e^{iφ}]_0^1 + i n M_{n−1}
    out["ibp0"] = sp.simplify(-sp.I * sp.diff(E, t) - (b * E + c * t * E))
    out["ibp1"] = sp.simplify(-sp.I * sp.diff(t * E, t) - (b * t * E + c * t**2 * E - sp.I * E))
    cs = sp.Symbol("c")
    out["series"] = sp.series(sp.exp(sp.I * cs * t**2 / 2), cs, 0, 4).removeO()
    return out


# --------------------------------------------------------------------------- the records
def _records():
    """One record per component; the six share one C call (``symspiral_clothoid6``, a fused group)."""
    from .record import FusedGroup, SpecialFunction

    def sympy_class(n, part):
        def make():
            from ._sympy_classes import clothoid_moment

            return clothoid_moment(n, part)

        return make

    def definition(n, part):
        def d(b, c):
            import sympy as sp

            t = sp.Dummy("t")
            f = sp.cos if part == "cos" else sp.sin
            return sp.Integral(t**n * f(b * t + c * t**2 / 2), (t, 0, 1))

        return d

    def samples():
        """Both branches (|c| ≤ 4 series, Fresnel form beyond), c → 0 (the Fresnel form's division),
        the line b = c = 0 and an inflection inside the span; |b|, |c| ≤ 60 (the 50-digit quadrature
        of the definition converges there; test_fresnel covers |c| ≤ 1e4 against the erf form)."""
        b = np.array([0.0, 0.3, -2.0, 1e-9, 2.5, -7.0, 12.0, 0.5, -0.5, 30.0, -3.0, 1.0, 0.0, -60.0, 5.0])
        c = np.array([0.0, 0.2, 1e-12, 3e-7, C_SERIES_LIMIT, np.nextafter(C_SERIES_LIMIT, 9), -9.0, 40.0, -4.0,
                      -25.0, 6.0, -1e-3, 50.0, 20.0, -60.0])
        return b, c

    def accuracy(b, c, truth):  # the integral's conditioning: (1 + |b| + |c|/2)·eps absolute
        return 8.0 * (1.0 + np.abs(b) + np.abs(c) / 2) * np.finfo(float).eps

    out = []
    for k, name in enumerate(FUSED_NAMES):
        n, part = k // 2, ("cos", "sin")[k % 2]
        out.append(SpecialFunction(
            name=name, nargs=2, definition=definition(n, part), numpy=NUMPY_TWINS[name], mpmath=MPMATH_TWINS[name],
            arb=arb_moment(n, part),
            series_limit=C_SERIES_LIMIT, sympy_class=sympy_class(n, part), samples=samples, accuracy=accuracy,
            doc=f"∫_0^1 t^{n} {part}(b t + c t²/2) dt"))
    return tuple(out), (FusedGroup(FUSED_NAMES, "symspiral_clothoid6", "cm", c_source),)


def arb_moment(n: int, part: str):
    """Ball enclosure of ``clothoid_<part><n>(b, c)`` = ∫_0^1 t^n (cos | sin)(bt + ct²/2) dt, the
    arguments balls: Arb's rigorous integration of the entire integrand t^n e^{i(bt + ct²/2)}."""

    def moment(b, c):
        import flint

        b, c = flint.arb(b), flint.arb(c)
        one_i = flint.acb(0, 1)
        z = flint.acb.integral(lambda t, _: t**n * (one_i * (b * t + c * t * t / 2)).exp(), 0, 1)
        return z.real if part == "cos" else z.imag

    return moment


#: registered by :mod:`.registry`, in this order
RECORDS, FUSED = _records()
