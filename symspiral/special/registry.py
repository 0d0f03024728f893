"""The registry of special-function records, read by every consumer (sympy-free).

The built-in records (``RECORDS`` and ``FUSED`` of :mod:`.log1p`, :mod:`.expm1`, :mod:`.logdiv`,
:mod:`.fresnel`, :mod:`.powm1`, then of any other module of this package, by name) are registered when
the registry is first read.  A new built-in function is one file here declaring its
:class:`~symspiral.special.record.SpecialFunction` in ``RECORDS``; a user's family (or a test) registers
its own at run time with :func:`register` (:func:`registered` does it for a ``with`` block).
"""

from __future__ import annotations

import contextlib
import importlib
import re
from typing import Iterator

from .record import FusedGroup, SpecialFunction

__all__ = ["BUILTIN", "register", "register_fused", "unregister", "registered", "get", "records", "names",
           "fused_groups", "version", "c_order"]

#: modules holding the built-in records, registered first and in this order (the C prelude's order)
BUILTIN = ("log1p", "expm1", "logdiv", "fresnel", "powm1", "atan_sqrt")

_RECORDS: dict = {}
_FUSED: dict = {}
_STATE = {"version": 0, "loaded": False, "loading": False}
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def _builtin_modules() -> tuple:
    """``BUILTIN``, then any other module of this package (sorted by name; not ``_private``, ``record``
    or ``registry``): a new function's file is found without being listed anywhere."""
    import pkgutil
    from pathlib import Path

    here = [str(Path(__file__).resolve().parent)]
    others = sorted(m.name for m in pkgutil.iter_modules(here)
                    if not m.name.startswith("_") and m.name not in BUILTIN + ("record", "registry"))
    return BUILTIN + tuple(others)


def _load_builtins() -> None:
    if _STATE["loaded"] or _STATE["loading"]:
        return
    _STATE["loading"] = True
    try:
        for name in _builtin_modules():
            mod = importlib.import_module(f"{__package__}.{name}")
            for rec in getattr(mod, "RECORDS", ()):
                if rec.name not in _RECORDS:
                    register(rec)
            for group in getattr(mod, "FUSED", ()):
                register_fused(group)
        _STATE["loaded"] = True
    finally:
        _STATE["loading"] = False


def register(record: SpecialFunction, *, replace: bool = False) -> SpecialFunction:
    """Add ``record`` to the registry (``replace=True`` to redefine a name); returns it.

    Raises
    ------
    ValueError
        The name is not a C identifier, is taken (without ``replace``), or a ``c_needs`` entry is
        not registered.
    """
    if not isinstance(record, SpecialFunction):
        raise TypeError("register takes a SpecialFunction record")
    _load_builtins()  # the built-ins first, so a run-time record never takes their place by accident
    if not _IDENT.match(record.name):
        raise ValueError(f"special function name {record.name!r} is not an identifier")
    if record.name in _RECORDS and not replace:
        raise ValueError(f"a special function named {record.name!r} is registered already")
    for need in record.c_needs:
        if need not in _RECORDS and need != record.name:
            raise ValueError(f"{record.name}: its C code needs {need!r}, which is not registered (register it first)")
    _RECORDS[record.name] = record
    _STATE["version"] += 1
    return record


def register_fused(group: FusedGroup) -> FusedGroup:
    """Declare a group evaluated by one C call (see :class:`FusedGroup`)."""
    _load_builtins()
    for n in group.names:
        if n not in _RECORDS:
            raise ValueError(f"fused group {group.c_function}: {n!r} is not registered")
    _FUSED[group.c_function] = group
    _STATE["version"] += 1
    return group


def unregister(name: str) -> None:
    """Remove a record (and any fused group naming it)."""
    _RECORDS.pop(name, None)
    for key in [k for k, g in _FUSED.items() if name in g.names]:
        del _FUSED[key]
    _STATE["version"] += 1


@contextlib.contextmanager
def registered(*recs: SpecialFunction) -> Iterator[tuple]:
    """Register ``recs`` for the ``with`` block, then remove them again."""
    _load_builtins()
    done = []
    try:
        for r in recs:
            done.append(register(r))
        yield tuple(done)
    finally:
        for r in reversed(done):
            if _RECORDS.get(r.name) is r:
                unregister(r.name)


def get(name: str) -> SpecialFunction:
    """The record of ``name`` (KeyError when there is none)."""
    _load_builtins()
    return _RECORDS[name]


def records() -> tuple:
    """Every registered record, in registration order."""
    _load_builtins()
    return tuple(_RECORDS.values())


def names() -> frozenset:
    _load_builtins()
    return frozenset(_RECORDS)


def fused_groups() -> tuple:
    _load_builtins()
    return tuple(_FUSED.values())


def version() -> int:
    """Changes whenever the registry does (cache key of the generated prelude)."""
    _load_builtins()
    return _STATE["version"]


def c_order() -> tuple:
    """The records with C code, each after the ones it needs (otherwise in registration order)."""
    out, seen = [], set()

    def visit(r):
        if r.name in seen:
            return
        seen.add(r.name)
        for n in r.c_needs:
            if n in _RECORDS and n != r.name:
                visit(_RECORDS[n])
        out.append(r)

    for r in records():
        if r.c:
            visit(r)
    return tuple(out)
