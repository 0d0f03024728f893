"""Kernel bundles: named outputs of derived expressions, a fixed argument order, shared subexpressions.

A bundle is generated once from sympy expressions by :func:`make_bundle` (``sympy.lambdify`` with
common-subexpression elimination) for a back end:

* ``"numpy"`` — vectorized over the leading axis of the arguments (all spans of a family at once);
* ``"mpmath"`` — the same expressions at mpmath's working precision, for verification;
* ``"c"`` — compiled C, one loop over all points (:mod:`symspiral.codegen.c_backend`);
* ``"symengine"`` — symengine's LLVM ``Lambdify`` (:mod:`symspiral.codegen.symengine_backend`).

Every output is an array of a declared shape (per span); constant entries are broadcast, so a
caller can rely on ``out[name].shape == shape + (m,)``.
"""

from __future__ import annotations

import inspect
import warnings
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
import sympy as sp

__all__ = ["BACKENDS", "KernelBundle", "flatten_outputs", "make_bundle"]


def _numeric_funcs(backend: str) -> dict:
    """Each registered special function's numpy or mpmath form, by name (the lambdify namespace)."""
    from ..special import registry

    attr = "numpy" if backend == "numpy" else "mpmath"
    return {r.name: getattr(r, attr) for r in registry.records()}


@dataclass(frozen=True)
class KernelBundle:
    """Generated function evaluating several named array outputs from one argument list.

    Attributes
    ----------
    args : tuple of str
        Argument names, in call order.
    outputs : dict
        Output name -> shape per evaluation point (``()`` scalar, ``(3,)``, ``(3, 5)``).
    func : callable
        The generated function; returns the flat list of all output entries.
    backend : str
    source : str
        The generated Python source (inspectable).
    """

    args: tuple
    outputs: dict
    func: Callable
    backend: str
    source: str

    def __call__(self, *values):
        """Evaluate; returns ``{name: array of shape outputs[name] + broadcast(values).shape}``."""
        flat = self.func(*values)
        if self.backend == "mpmath":
            res, k = {}, 0
            for name, shape in self.outputs.items():
                size = int(np.prod(shape, dtype=int))
                res[name] = np.array(flat[k : k + size], dtype=object).reshape(shape)
                k += size
            return res
        bshape = np.broadcast(*[np.asarray(v) for v in values]).shape
        res, k = {}, 0
        for name, shape in self.outputs.items():
            size = int(np.prod(shape, dtype=int))
            arr = np.empty((size,) + bshape)
            for j in range(size):
                arr[j] = flat[k + j]
            res[name] = arr.reshape(shape + bshape)
            k += size
        return res


def flatten_outputs(outputs: dict) -> tuple[list, dict]:
    """Flat list of output entries (row-major) and each output's shape per point.

    ``DiracDelta`` terms are dropped: sign(a) of mirrored (positive-only) families is locally
    constant on valid spans (a ≠ 0), so its derivative vanishes there.
    """
    flat, shapes = [], {}
    for name, expr in outputs.items():
        if isinstance(expr, sp.MatrixBase):
            shapes[name] = (expr.shape[0],) if expr.shape[1] == 1 else tuple(expr.shape)
            flat.extend(list(expr))
        else:
            shapes[name] = ()
            flat.append(sp.sympify(expr))
    flat = [e.replace(sp.DiracDelta, lambda *args: sp.Integer(0)) for e in flat]
    return flat, shapes


#: every back end make_bundle knows; "c" and "symengine" fall back to "numpy" with a warning
BACKENDS = ("numpy", "mpmath", "c", "symengine")


def make_bundle(args: Sequence[sp.Symbol], outputs: dict, backend: str = "numpy", name: str = "kernel"):
    """Generate a kernel bundle from sympy expressions.

    Parameters
    ----------
    args : sequence of sympy.Symbol
        The arguments, in call order.  Every free symbol of the outputs must be among them.
    outputs : dict
        Name -> sympy expression or Matrix (its shape is the output's shape per point).
    backend : {"numpy", "mpmath", "c", "symengine"}
        ``"c"``: compiled C (:mod:`symspiral.codegen.c_backend`); ``"symengine"``: symengine's LLVM
        ``Lambdify`` (:mod:`symspiral.codegen.symengine_backend`).  Either falls back to numpy with a
        :class:`RuntimeWarning` when its tool (a C compiler, symengine) is missing.
    name : str
        Name of the generated function (C back end).

    Raises
    ------
    ValueError
        If an output depends on a symbol that is not an argument, or the back end is unknown.
    """
    if backend not in BACKENDS:
        raise ValueError(f"unknown kernel back end {backend!r}: use one of {', '.join(BACKENDS)}")
    flat, shapes = flatten_outputs(outputs)
    missing = set().union(*(e.free_symbols for e in flat)) - set(args)
    if missing:
        names = ", ".join(sorted(map(str, missing)))
        raise ValueError(f"kernel outputs depend on symbols that are not arguments: {names}")
    if backend == "c":
        from .c_backend import CompilerNotFound, make_c_bundle

        try:
            return make_c_bundle(args, flat, shapes, name=name)
        except CompilerNotFound as exc:
            warnings.warn(f"C kernels unavailable ({exc}); using the numpy back end", RuntimeWarning, stacklevel=2)
            backend = "numpy"
    elif backend == "symengine":
        from .symengine_backend import SymengineUnavailable, make_symengine_bundle

        try:
            return make_symengine_bundle(args, flat, shapes)
        except SymengineUnavailable as exc:
            warnings.warn(f"symengine kernels unavailable ({exc}); using the numpy back end", RuntimeWarning,
                          stacklevel=2)
            backend = "numpy"
    modules = [_numeric_funcs(backend), backend]
    func = sp.lambdify(list(args), flat, modules=modules, cse=True, docstring_limit=0)
    return KernelBundle(
        args=tuple(str(a) for a in args),
        outputs=shapes,
        func=func,
        backend=backend,
        source=inspect.getsource(func),
    )
