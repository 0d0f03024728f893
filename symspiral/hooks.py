"""Calls from a lower layer into a higher one, by name, provided by the higher layer at import of the package.

The layers import only downward (``core`` < ``curves`` < ``export`` / ``verify``), yet a few calls go the other
way: :class:`~symspiral.core.spline.Spline` answers geometry queries, design edits, associated curves and plots
whose code lives in ``curves/`` and ``plot.py`` (which import ``core``), and ``interpolate``'s polish and the
radius-graph edits' finish live in ``verify/``.  The lower layer looks the function up here when it is called;
the higher one registers it with :func:`provide`.  ``symspiral/__init__.py`` imports the modules that do
(``curves/provided.py``, ``plot.py``, ``verify/__init__.py``), so the table is full before any spline exists:
importing any ``symspiral`` module runs the package's ``__init__`` first.
"""

from __future__ import annotations

from typing import Callable

__all__ = ["provide", "provided"]

_TABLE: dict[str, Callable] = {}


def provide(name: str, func: Callable) -> Callable:
    """Register ``func`` as the implementation of ``name`` (a later registration replaces it); returns it."""
    _TABLE[name] = func
    return func


def provided(name: str) -> Callable:
    """The function registered as ``name``; a ``LookupError`` naming it when no layer provided it."""
    try:
        return _TABLE[name]
    except KeyError:
        raise LookupError(f"no implementation of {name!r} is registered: import symspiral (its __init__ "
                          f"registers the layers' implementations)") from None
