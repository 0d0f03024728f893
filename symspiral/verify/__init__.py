"""High-precision verification of solved splines: the verdict, the certificate and polishing.

Modules: :mod:`.verdict` (:func:`verify`, :class:`VerifyReport`), :mod:`.interval` (interval
engines and the banded Krawczyk certificate), :mod:`.certify_quad` (Arb enclosures of chord
integrals).
"""

from __future__ import annotations

import sys as _sys

from . import verdict as _verdict
from .verdict import *  # noqa: F401,F403
from .verdict import VerifyReport, verify  # noqa: F401
from . import polish as _polish  # noqa: F401  (registers interpolate's polish and the edits' finish: symspiral.hooks)

__all__ = ["VerifyReport", "verify"]


def __getattr__(name):  # the verdict module's helpers by their former path symspiral.verify.<name>
    try:
        return getattr(_verdict, name)
    except AttributeError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None


def _alias(old: str, new: str) -> None:
    """Make the former module path ``symspiral.<old>`` import the module now at ``.<new>``."""
    import importlib

    _sys.modules.setdefault(f"{__name__.rpartition('.')[0]}.{old}", importlib.import_module(f"{__name__}.{new}"))


_alias("interval", "interval")
_alias("certify_quad", "certify_quad")
