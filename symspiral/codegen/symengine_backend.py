"""symengine kernel back end: ``symengine.Lambdify(..., backend="llvm", cse=True)``.

symengine compiles expressions to machine code through LLVM but knows none of the stable special
functions.  Each is rewritten into the elementary ``Piecewise`` expression its record declares
(:mod:`symspiral.special`: the same series coefficient arrays as the numpy form, as Horner
polynomials) with switch points chosen so that the formula branch uses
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

__all__ = ["SymengineUnavailable", "SymengineKernelBundle", "elementary", "make_symengine_bundle"]


class SymengineUnavailable(RuntimeError):
    """symengine (with its LLVM back end) is not installed, or cannot take these expressions."""


def _rewrites() -> dict:
    """Each registered special function's elementary symengine form, by name."""
    from ..special import registry

    return {r.name: r.symengine for r in registry.records() if r.symengine is not None}


def elementary(flat: Sequence[sp.Expr]) -> list:
    """symengine expressions of ``flat`` with every stable special function in elementary form.

    Each distinct special-function call is rewritten once (innermost first) and substituted by
    symengine, so the large series polynomials are built once however often a call occurs.
    """
    import symengine as se

    rewrite = _rewrites()
    names = set(rewrite)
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
            defs.append((se.Symbol(sym.name), rewrite[type(f).__name__](*(se.sympify(a) for a in f.args))))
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
