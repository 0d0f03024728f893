"""Segment families: declarations only, and a registry (:func:`get_family`).

Keys are family names, with parameters after a colon for parametrized families:
``"logspiral"``, ``"clothoid"``, ``"lac:2"`` (log-aesthetic, α = 2).
"""

from __future__ import annotations

from .base import Family, SpanMaps
from .registry import (_BUILTIN, _BUILTIN_LOADING, BUILTIN_NAMES, curvature_mask, family_names, get_family,
                       register_factory, register_family)

__all__ = ["Family", "SpanMaps", "get_family", "register_family", "register_factory", "family_names", "curvature_mask",
           "declare_family", "BUILTIN_NAMES"]

from .clothoid import FAMILY as _CLOTHOID  # noqa: E402
from .lac import lac_family  # noqa: E402
from .logspiral import FAMILY as _LOGSPIRAL  # noqa: E402
from .spiro import FAMILY as _SPIRO  # noqa: E402
from .spiro import spiro_family  # noqa: E402

register_family(_LOGSPIRAL)
register_family(_CLOTHOID)
register_factory("lac", lac_family)
register_family(_SPIRO)
register_factory("spiro", spiro_family)  # keys of the earlier form spiro:P,Q,lam
_BUILTIN.update(logspiral=_LOGSPIRAL, clothoid=_CLOTHOID)
_BUILTIN_LOADING[0] = False

from .declared import declare_family  # noqa: E402
