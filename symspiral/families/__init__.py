"""Segment families: declarations only, and a registry (:func:`get_family`)."""

from __future__ import annotations

from .base import Family

__all__ = ["Family", "get_family", "register_family", "family_names"]

_REGISTRY: dict[str, Family] = {}


def register_family(family: Family) -> Family:
    """Add ``family`` to the registry (replacing a family of the same name) and return it."""
    _REGISTRY[family.name] = family
    return family


def get_family(name: str | Family) -> Family:
    """The declared family called ``name`` (a :class:`Family` passes through)."""
    if isinstance(name, Family):
        return name
    try:
        return _REGISTRY[name]
    except KeyError:
        known = ", ".join(sorted(_REGISTRY))
        from ..errors import InputError

        raise InputError(f"unknown segment family {name!r}: known families are {known}") from None


def family_names() -> list[str]:
    """Names of the registered families."""
    return sorted(_REGISTRY)


from .logspiral import FAMILY as _LOGSPIRAL  # noqa: E402

register_family(_LOGSPIRAL)
