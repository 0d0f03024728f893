"""symengine kernel back end: ``symengine.Lambdify(..., backend="llvm", cse=True)``.

symengine compiles expressions to machine code through LLVM but knows none of the stable special
functions of :mod:`symspiral.symbolic.functions`.  They are rewritten here into elementary
``Piecewise`` expressions with the same series branches (Horner polynomials whose coefficients are
:mod:`symspiral.numeric.special`'s arrays) and switch points chosen so that the formula branch uses
only ``log``/``exp`` where they lose no digits (symengine has no ``log1p``/``expm1``): the series
runs up to |x| < 1/2 for every function (truncation below 2⁻⁶⁴), the defining formula beyond.

Only constant exponents q of ``powm1_x``/``dpowm1_x`` are supported (the log-aesthetic families'
q = 1 − 1/α is a number).  Without symengine (or with a build lacking LLVM) :func:`make_symengine_bundle`
raises :class:`SymengineUnavailable` and :func:`~symspiral.codegen.bundle.make_bundle` falls back to numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import sympy as sp

from ..numeric import special

__all__ = ["SymengineUnavailable", "SymengineKernelBundle", "elementary", "make_symengine_bundle"]

_N = 64


class SymengineUnavailable(RuntimeError):
    """symengine (with its LLVM back end) is not installed, or cannot take these expressions."""


def _horner(coeffs_high_first, x):
    import symengine as se

    acc = se.RealDouble(0.0)
    for c in coeffs_high_first:
        acc = acc * x + se.RealDouble(float(c))
    return acc


def _pw(series, x, formula):
    import symengine as se

    return se.Piecewise((series, se.Abs(x) < se.Rational(1, 2)), (formula, True))


def _log1p_x(x):
    import symengine as se

    k = np.arange(0, _N)
    return _pw(_horner((((-1.0) ** k) / (k + 1.0))[::-1], x), x, se.log(1 + x) / x)


def _dlog1p_x(x):
    import symengine as se

    return _pw(_horner(special._D_COEF, x), x, (1 / (1 + x) - se.log(1 + x) / x) / x)


def _expm1_x(y):
    import symengine as se

    k = np.arange(0, _N)
    return _pw(_horner((1.0 / special._FACT[k])[::-1], y), y, (se.exp(y) - 1) / y)  # Σ y^k/(k+1)!


def _dexpm1_x(y):
    import symengine as se

    k = np.arange(1, _N + 1)
    return _pw(_horner((k / special._FACT[k])[::-1], y), y, (se.exp(y) - (se.exp(y) - 1) / y) / y)


def _q(q) -> float:
    try:
        return float(q)
    except (TypeError, RuntimeError) as exc:
        raise SymengineUnavailable("powm1_x with a symbolic exponent is not supported by this back end") from exc


def _powm1_x(x, q):
    import symengine as se

    qf = _q(q)
    if qf == 0.0:
        return _log1p_x(x)
    c = special._pow_coeffs(qf)
    return _pw(_horner(c[::-1], x), x, (se.exp(q * se.log(1 + x)) - 1) / (q * x))


def _dpowm1_x(x, q):
    import symengine as se

    qf = _q(q)
    if qf == 0.0:
        return _dlog1p_x(x)
    c = special._pow_coeffs(qf)
    d = np.arange(1, len(c)) * c[1:]
    lg = se.log(1 + x)
    return _pw(_horner(d[::-1], x), x, (se.exp((q - 1) * lg) - (se.exp(q * lg) - 1) / (q * x)) / x)


def _logdiv(a, b):
    import symengine as se

    return _pw(_log1p_x((b - a) / a) / a, b / a - 1, se.log(b / a) / (b - a))


def _dlogdiv_a(a, b):
    import symengine as se

    x = (b - a) / a
    return _pw(-_log1p_x(x) / a**2 - _dlog1p_x(x) * (b / a) / a**2, b / a - 1,
               (se.log(b / a) / (b - a) - 1 / a) / (b - a))


def _dlogdiv_b(a, b):
    import symengine as se

    return _pw(_dlog1p_x((b - a) / a) / a**2, b / a - 1, (1 / b - se.log(b / a) / (b - a)) / (b - a))


_REWRITE = {
    "log1p_x": _log1p_x, "dlog1p_x": _dlog1p_x, "expm1_x": _expm1_x, "dexpm1_x": _dexpm1_x,
    "powm1_x": _powm1_x, "dpowm1_x": _dpowm1_x,
    "logdiv": _logdiv, "dlogdiv_a": _dlogdiv_a, "dlogdiv_b": _dlogdiv_b,
}


def elementary(flat: Sequence[sp.Expr]) -> list:
    """symengine expressions of ``flat`` with every stable special function in elementary form.

    Each distinct special-function call is rewritten once (innermost first) and substituted by
    symengine, so the large series polynomials are built once however often a call occurs.
    """
    import symengine as se

    names = set(_REWRITE)
    exprs = [sp.sympify(e).replace(sp.sign, lambda x: sp.Piecewise((1, x > 0), (-1, x < 0), (0, True)))
             for e in flat]
    defs = []
    counter = 0
    while True:
        calls = {f for e in exprs for f in e.atoms(sp.Function) if type(f).__name__ in names
                 and not any(type(g).__name__ in names for a in f.args for g in a.atoms(sp.Function))}
        if not calls:
            break
        rep = {}
        for f in sorted(calls, key=sp.default_sort_key):
            sym = sp.Symbol(f"_sf{counter}")
            counter += 1
            rep[f] = sym
            defs.append((se.Symbol(sym.name), _REWRITE[type(f).__name__](*(se.sympify(a) for a in f.args))))
        exprs = [e.xreplace(rep) for e in exprs]
    out = [se.sympify(e) for e in exprs]
    for sym, value in reversed(defs):
        out = [e.subs({sym: value}) for e in out]
    return out


@dataclass(frozen=True)
class SymengineKernelBundle:
    """An LLVM-compiled symengine kernel with the :class:`~symspiral.codegen.bundle.KernelBundle` interface."""

    args: tuple
    outputs: dict
    backend: str
    source: str
    _func: object = field(repr=False)
    _sizes: tuple = field(repr=False)

    def __call__(self, *values):
        arrs = [np.asarray(v, dtype=np.float64) for v in values]
        bshape = np.broadcast_shapes(*(a.shape for a in arrs))
        M = int(np.prod(bshape, dtype=int))
        inp = np.empty((len(arrs), M))
        for k, a in enumerate(arrs):
            inp[k] = np.broadcast_to(a, bshape).reshape(M)
        out = np.asarray(self._func(inp)).reshape((self._sizes[-1],) + bshape)
        res, k = {}, 0
        for (name, shape), size in zip(self.outputs.items(), self._sizes[:-1]):
            res[name] = out[k : k + size].reshape(shape + bshape)
            k += size
        return res


def make_symengine_bundle(args: Sequence[sp.Symbol], flat: Sequence[sp.Expr], shapes: dict) -> SymengineKernelBundle:
    """Compile the flat outputs with ``symengine.Lambdify(backend="llvm", cse=True)``.

    Raises
    ------
    SymengineUnavailable
        symengine is missing, has no LLVM back end, or cannot convert an expression.
    """
    try:
        import symengine as se
    except ImportError as exc:
        raise SymengineUnavailable("symengine is not installed (pip install symengine)") from exc
    try:
        se_args = [se.sympify(a) for a in args]
        se_exprs = elementary(flat)
        func = se.Lambdify(se_args, se_exprs, backend="llvm", cse=True, real=True, order="F")
    except Exception as exc:  # symengine raises several types for unsupported input / missing LLVM
        raise SymengineUnavailable(f"symengine could not compile the kernel: {exc}") from exc
    sizes = [int(np.prod(s, dtype=int)) for s in shapes.values()]
    return SymengineKernelBundle(args=tuple(str(a) for a in args), outputs=dict(shapes), backend="symengine",
                                 source="\n".join(map(str, se_exprs)), _func=func,
                                 _sizes=tuple(sizes) + (sum(sizes),))
