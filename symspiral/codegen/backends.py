"""The registry of kernel back ends: how each turns derived expressions into a callable bundle.

A back end is a name and a ``build(args, flat, shapes, name)`` function returning a bundle with the
:class:`~symspiral.codegen.bundle.KernelBundle` interface; ``unavailable`` lists the exceptions by
which it says its tool is missing (no C compiler, symengine not installed), on which
:func:`~symspiral.codegen.bundle.make_bundle` falls back to numpy with a warning.  The built-in back
ends are ``numpy`` and ``mpmath`` (``sympy.lambdify`` with common subexpressions), ``c`` (generated
C99, compiled and cached: :mod:`.c_backend`) and ``symengine`` (LLVM: :mod:`.symengine_backend`); a
new one is one :func:`register_backend` call.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .lambdify_backend import lambdify_bundle

__all__ = ["Backend", "register_backend", "get_backend", "backend_names"]


@dataclass(frozen=True)
class Backend:
    """One kernel back end.

    Attributes
    ----------
    name : str
        The name passed as ``backend=`` (``"numpy"``, ``"c"``, ...).
    build : callable ``(args, flat, shapes, name) -> bundle``
        ``args``: sympy symbols in call order; ``flat``: the flattened outputs; ``shapes``: output
        name -> shape per point (:func:`~symspiral.codegen.bundle.flatten_outputs`); ``name``: a
        function name for generated code.
    unavailable : tuple of exception types (or names of the built-ins' lazily resolved ones)
        Raised by ``build`` when the back end's tool is missing: numpy is used instead, with a warning.
    label : str
        How warnings name it (``"C kernels"``).
    """

    name: str
    build: Callable
    unavailable: tuple = ()
    label: str = ""


_REGISTRY: dict[str, Backend] = {}


def register_backend(backend: Backend, *, replace: bool = False) -> Backend:
    """Add a back end under its name (an existing name only with ``replace=True``)."""
    if backend.name in _REGISTRY and not replace:
        raise ValueError(f"a kernel back end named {backend.name!r} is already registered")
    _REGISTRY[backend.name] = backend
    return backend


def get_backend(name: str) -> Backend:
    """The back end registered as ``name``; ValueError naming the known ones otherwise."""
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown kernel back end {name!r}: use one of {', '.join(_REGISTRY)}") from None


def backend_names() -> tuple:
    return tuple(_REGISTRY)


# ----------------------------------------------------------------------------- the built-in back ends
def _lambdify(kind: str):
    def build(args, flat, shapes, name):
        return lambdify_bundle(kind, args, flat, shapes)

    return build


def _c(args, flat, shapes, name):
    from .c_backend import make_c_bundle

    return make_c_bundle(args, flat, shapes, name=name)


def _symengine(args, flat, shapes, name):
    from .symengine_backend import make_symengine_bundle

    return make_symengine_bundle(args, flat, shapes)


def _unavailable_c():
    from ..numeric.cbuild import CompilerNotFound

    return (CompilerNotFound,)


def _unavailable_symengine():
    from .symengine_backend import SymengineUnavailable

    return (SymengineUnavailable,)


register_backend(Backend("numpy", _lambdify("numpy"), (), "numpy kernels"))
register_backend(Backend("mpmath", _lambdify("mpmath"), (), "mpmath kernels"))
register_backend(Backend("c", _c, ("c",), "C kernels"))
register_backend(Backend("symengine", _symengine, ("symengine",), "symengine kernels"))
_UNAVAILABLE = {"c": _unavailable_c, "symengine": _unavailable_symengine}


def unavailable_errors(backend: Backend) -> tuple:
    """The exception types meaning ``backend``'s tool is missing (the built-ins' resolved on demand)."""
    out = []
    for e in backend.unavailable:
        out.extend(_UNAVAILABLE[e]() if isinstance(e, str) else (e,))
    return tuple(out)
