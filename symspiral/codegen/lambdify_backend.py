"""The ``numpy`` and ``mpmath`` back ends: ``sympy.lambdify`` with common subexpressions, and
:class:`KernelBundle`, the interface every back end's bundle offers."""

from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Callable

import numpy as np

__all__ = ["KernelBundle", "lambdify_bundle"]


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


def lambdify_bundle(kind: str, args, flat, shapes) -> KernelBundle:
    """A bundle of the flat outputs ``flat`` (shapes per output name) by ``sympy.lambdify`` for
    ``kind`` ``"numpy"`` or ``"mpmath"``."""
    import sympy as sp

    func = sp.lambdify(list(args), flat, modules=[_numeric_funcs(kind), kind], cse=True, docstring_limit=0)
    return KernelBundle(args=tuple(str(a) for a in args), outputs=shapes, func=func, backend=kind,
                        source=inspect.getsource(func))
