"""The registry of segment families: :func:`get_family` by key, :func:`register_family`,
:func:`register_factory` for parametrized families (the package registers its own in
:mod:`symspiral.families`)."""

from __future__ import annotations

import functools
from typing import Callable, Optional

from .base import Family

__all__ = ["get_family", "register_family", "register_factory", "family_names", "curvature_mask", "BUILTIN_NAMES"]

#: names the package's own families (and kind options) take; a declared family may not use them
BUILTIN_NAMES = frozenset({"logspiral", "clothoid", "lac", "auto"})

_REGISTRY: dict[str, Family] = {}
_FACTORIES: dict[str, Callable[..., Family]] = {}


def register_family(family: Family) -> Family:
    """Add ``family`` to the registry under its key (replacing one of the same key) and return it.

    Raises
    ------
    InputError
        The family's name is a built-in one (``logspiral``, ``clothoid``, ``lac``, ``auto``) and it is
        not that family.
    """
    from ..errors import InputError

    builtin = _BUILTIN.get(family.name)
    if family.name in BUILTIN_NAMES and not _BUILTIN_LOADING[0] and family is not builtin:
        raise InputError(f"family name {family.name!r} is a built-in family's: give your family another name")
    _REGISTRY[family.key] = family
    _member.cache_clear()
    return family


_BUILTIN: dict = {}
_BUILTIN_LOADING = [True]


def register_factory(name: str, factory: Callable[..., Family]) -> None:
    """Register a parametrized family: ``factory(*params) -> Family`` for keys ``"name:p1,p2"``."""
    _FACTORIES[name] = factory


@functools.lru_cache(maxsize=None)
def _from_factory(name: str, params: tuple) -> Family:
    return _FACTORIES[name](*params)


def _factory_params(name: str) -> Optional[tuple]:
    """The names of a factory's positional parameters and how many of them have no default (None where
    its signature does not say)."""
    import inspect

    try:
        sig = inspect.signature(_FACTORIES[name])
    except (TypeError, ValueError):
        return None
    kinds = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    if any(p.kind == inspect.Parameter.VAR_POSITIONAL for p in sig.parameters.values()):
        return None
    pos = [p for p in sig.parameters.values() if p.kind in kinds]
    return tuple(p.name for p in pos), sum(p.default is inspect.Parameter.empty for p in pos)


def _factory_form(name: str) -> str:
    """A key's form for a factory family, e.g. ``lac:ALPHA`` or ``spiro:P,Q,LAM``."""
    sig = _factory_params(name)
    return f"{name}:" + (",".join(n.upper() for n in sig[0]) if sig and sig[0] else "ALPHA")


@functools.lru_cache(maxsize=4096)
def _member(base: str, values: tuple) -> Family:
    return _REGISTRY[base].member(*values)


def _span_values(decl, name, params) -> tuple:
    """A member's span values from keywords, in the declaration's order (unknown or missing names refused)."""
    from ..errors import InputError

    extra = sorted(set(params) - set(decl.span_params))
    missing = [p for p in decl.span_params if p not in params]
    if extra or missing:
        raise InputError(f"family {name!r} takes the span parameters {', '.join(decl.span_params)}"
                         + (f"; unknown: {', '.join(extra)}" if extra else "")
                         + (f"; missing: {', '.join(missing)}" if missing else ""))
    return tuple(float(params[p]) for p in decl.span_params)


def get_family(name: str | Family, **params) -> Family:
    """The family with key ``name`` (``"lac:2"``, or ``get_family("lac", alpha=2)``)."""
    from ..errors import InputError

    if isinstance(name, Family):
        return name
    if name in _REGISTRY and not params:
        return _REGISTRY[name]
    base, _, rest = str(name).partition(":")
    decl = _REGISTRY.get(base)
    if decl is not None and decl.span_params:  # a member: the declaration with its span values
        try:
            values = tuple(float(v) for v in rest.split(",")) if rest else _span_values(decl, name, params)
        except InputError:
            raise
        except (TypeError, ValueError):
            raise InputError(f"family {name!r}: span parameters must be numbers "
                             f"({', '.join(decl.span_params)})") from None
        if len(values) == len(decl.span_params):
            import math

            if not all(math.isfinite(v) for v in values):
                raise InputError(f"family {name!r}: span parameters must be finite numbers")
            return _member(base, values)
        if base not in _FACTORIES:
            raise InputError(f"family {base!r} takes {len(decl.span_params)} span parameters "
                             f"({', '.join(decl.span_params)}), got {len(values)}")
    if base in _FACTORIES:
        try:
            values = tuple(float(v) for v in rest.split(",")) if rest else tuple(float(v) for v in params.values())
        except ValueError:
            raise InputError(f"family {name!r}: parameters must be numbers (e.g. 'lac:2')") from None
        if not values:
            raise InputError(f"family {base!r} needs its parameter (e.g. '{base}:2' or alpha=2)")
        if not all(abs(v) <= 20 for v in values):  # also rejects nan and inf
            raise InputError(f"family {name!r}: parameters must be finite numbers between -20 and 20")
        sig = _factory_params(base)
        if sig is not None and not sig[1] <= len(values) <= len(sig[0]):  # (else the factory's own TypeError)
            most, least = len(sig[0]), sig[1]
            count = f"{most}" if least == most else f"{least} to {most}"
            raise InputError(f"family {name!r}: {base} takes {count} parameter{'s' if most > 1 else ''} "
                             f"({_factory_form(base)}), got {len(values)}")
        return _from_factory(base, values)
    known = ", ".join(sorted(set(_REGISTRY) | {_factory_form(f) for f in _FACTORIES}))
    raise InputError(f"unknown segment family {name!r}: known families are {known}")


def curvature_mask(families) -> "np.ndarray":
    """Boolean array: which of ``families`` (keys, one per span) declare curvature end values.

    One registry look-up per distinct family, not per span."""
    import numpy as np

    fams = families if isinstance(families, (tuple, list)) else None
    if fams is not None and fams and fams.count(fams[0]) == len(fams):  # one family (the common case)
        return np.full(len(fams), get_family(fams[0]).end_values == "curvature", bool)
    if fams is not None:
        distinct = set(fams)
        if len(distinct) <= 4 and all(type(k) is str for k in distinct):  # a few (kind="auto": two): no sort
            curv = [k for k in distinct if _is_curvature(k)]
            if len(curv) in (0, len(distinct)):
                return np.full(len(fams), bool(curv), bool)
            arr = np.array(fams, dtype=object)
            mask = arr == curv[0]
            for k in curv[1:]:
                mask |= arr == k
            return np.asarray(mask, bool)
    keys, inverse = np.unique(np.asarray(families, dtype=object).astype(str), return_inverse=True)
    flags = np.array([_is_curvature(k) for k in keys.tolist()], bool)
    return flags[inverse].reshape(-1) if len(keys) else np.zeros(0, bool)


def _is_curvature(key: str) -> bool:
    """Whether family ``key`` declares curvature end values; a member of a family with span parameters
    answers from its declaration's name, without a registry look-up of the member."""
    base, colon, _ = key.partition(":")
    decl = _REGISTRY.get(base) if colon else None
    if decl is not None and decl.span_params:
        return decl.end_values == "curvature"
    return get_family(key).end_values == "curvature"


def family_names() -> list[str]:
    """Keys of the registered families and names of the parametrized ones."""
    return sorted(_REGISTRY) + sorted(_FACTORIES)
