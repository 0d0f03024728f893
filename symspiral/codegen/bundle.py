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


def __getattr__(name):
    if name == "BACKENDS":  # every back end make_bundle knows (the registry of symspiral.codegen.backends)
        from .backends import backend_names

        return backend_names()
    raise AttributeError(name)


def make_bundle(args: Sequence[sp.Symbol], outputs: dict, backend: str = "numpy", name: str = "kernel"):
    """Generate a kernel bundle from sympy expressions, with a back end of the registry
    (:mod:`symspiral.codegen.backends`).

    Parameters
    ----------
    args : sequence of sympy.Symbol
        The arguments, in call order.  Every free symbol of the outputs must be among them.
    outputs : dict
        Name -> sympy expression or Matrix (its shape is the output's shape per point).
    backend : str
        A registered back end: ``"numpy"``, ``"mpmath"``, ``"c"`` (compiled C,
        :mod:`symspiral.codegen.c_backend`), ``"symengine"`` (symengine's LLVM ``Lambdify``,
        :mod:`symspiral.codegen.symengine_backend`), or one added with
        :func:`~symspiral.codegen.backends.register_backend`.  One whose tool is missing (a C
        compiler, symengine) falls back to numpy with a :class:`RuntimeWarning`.
    name : str
        Name of the generated function (C back end).

    Raises
    ------
    ValueError
        If an output depends on a symbol that is not an argument, or the back end is unknown.
    """
    from .backends import get_backend, unavailable_errors

    be = get_backend(backend)
    flat, shapes = flatten_outputs(outputs)
    missing = set().union(*(e.free_symbols for e in flat)) - set(args)
    if missing:
        names = ", ".join(sorted(map(str, missing)))
        raise ValueError(f"kernel outputs depend on symbols that are not arguments: {names}")
    errors = unavailable_errors(be)
    try:
        return be.build(args, flat, shapes, name)
    except errors as exc:
        warnings.warn(f"{be.label or be.name} unavailable ({exc}); using the numpy back end", RuntimeWarning,
                      stacklevel=2)
    return get_backend("numpy").build(args, flat, shapes, name)
