"""Names of a package loaded from its submodules on first use (PEP 562), so that importing the package
imports none of their dependencies (sympy, anywidget, matplotlib) until a name is asked for."""

from __future__ import annotations

import importlib
from typing import Callable, MutableMapping

__all__ = ["lazy_exports"]


def lazy_exports(package: str, where: dict[str, str],
                 namespace: MutableMapping) -> tuple[Callable[[str], object], Callable[[], list]]:
    """A package's ``__getattr__`` and ``__dir__`` for names living in its submodules.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    where : dict
        Exported name -> submodule (relative to ``package``) that defines it.
    namespace : mapping
        The package's ``globals()``: a loaded name is stored there, so it is looked up once.

    Examples
    --------
    >>> ns = {}
    >>> getattr_, dir_ = lazy_exports("symspiral.families", {"declare_family": "declared"}, ns)
    >>> getattr_("declare_family").__name__, "declare_family" in ns
    ('declare_family', True)
    """

    def __getattr__(name: str):
        mod = where.get(name)
        if mod is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{mod}"), name)
        namespace[name] = value
        return value

    def __dir__() -> list:
        return sorted(set(namespace) | set(where))

    return __getattr__, __dir__
