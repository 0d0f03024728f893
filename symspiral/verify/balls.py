"""Exact conversions between mpmath numbers and Arb balls (python-flint), shared by the interval
certificate (:mod:`symspiral.verify.interval`) and the quadrature certification
(:mod:`symspiral.verify.certify_quad`)."""

from __future__ import annotations

__all__ = ["mpf_to_arb", "arf_to_mpf"]


def mpf_to_arb(x):
    """The exact Arb ball of an mpmath ``mpf`` (or int / float)."""
    import flint
    from mpmath import mp

    if isinstance(x, (int, float)):
        return flint.arb(x)
    if not isinstance(x, mp.mpf):
        x = mp.mpf(x)
    if not mp.isfinite(x):
        return flint.arb("nan")
    sign, man, exp, _ = x._mpf_  # exact (mpf.man_exp drops the sign)
    return flint.arb(flint.arf(((-1) ** sign * int(man), int(exp))))


def arf_to_mpf(a, inf):
    """The mpmath number of an Arb ``arf`` (exact), ``inf`` where it is not finite."""
    from mpmath import mp
    from mpmath.libmp import from_man_exp

    if not a.is_finite():
        return mp.mpf(inf)
    man, exp = a.man_exp()
    return mp.make_mpf(from_man_exp(int(man), int(exp)))
