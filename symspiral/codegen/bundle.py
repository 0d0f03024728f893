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
from typing import Sequence

import sympy as sp

from .backends import backend_names, get_backend, unavailable_errors
from .lambdify_backend import KernelBundle, _numeric_funcs  # noqa: F401  (the interface; the lambdify namespace)
from .outputs import flatten_outputs

__all__ = ["BACKENDS", "KernelBundle", "flatten_outputs", "make_bundle"]


def __getattr__(name):
    if name == "BACKENDS":  # every back end make_bundle knows (the registry of symspiral.codegen.backends)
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
