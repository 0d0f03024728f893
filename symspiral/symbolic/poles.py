"""Spans whose declared profile has a pole inside: :func:`check_span_poles` (one vectorized test per
family, from its derivation)."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..families.base import Family
from ..families.registry import get_family

__all__ = ["check_span_poles"]


def _declared_elsewhere(fam: Family) -> bool:
    """A family not declared by the package itself (its profile may have poles for some end values)."""
    decl = fam.radius or fam.curvature
    return bool(fam.profile) or not (getattr(decl, "__module__", "") or "").startswith("symspiral.")


def check_span_poles(spline) -> None:
    """Raise :class:`~symspiral.errors.InputError` naming the spans of ``spline`` whose declared profile
    has a pole (or a zero radius) inside for the span's end values: one vectorized test per family
    (:meth:`symspiral.symbolic.derive.SegmentDerivation.pole_mask`), for the families not declared by the
    package (its own are checked by their turning-sign rules; sympy is not loaded for them)."""
    fams = np.asarray(spline.families, dtype=object).astype(str)
    keys = [k for k in dict.fromkeys(fams.tolist()) if _declared_elsewhere(get_family(k))]
    if not keys:
        return
    # sympy only now, for a family declared outside the package: its profile alone, not its derivation.  The
    # package's lazy name first: loading the submodule by its own path first would leave the package's name
    # `derive` bound to the submodule, not the function (the import system binds a submodule loaded so;
    # `from ..symbolic import derive` then fails)
    from . import derive  # noqa: F401
    from .derive import profile_derivation, profile_text

    a, b = spline.span_end_values()
    groups: dict = {}  # members of a family with span parameters: one test for all, their values as arrays
    uniq, inv = np.unique(fams, return_inverse=True)  # every key's spans in one pass (not one scan per key)
    order = np.argsort(inv, kind="stable")
    where = dict(zip(uniq.tolist(), np.split(order, np.cumsum(np.bincount(inv, minlength=len(uniq)))[:-1])))
    for key in keys:
        fam = get_family(key)
        groups.setdefault(fam.kernel_key, []).append((key, fam))
    for members in groups.values():
        fam = members[0][1]
        sel = [where[key] for key, _ in members]
        idx = np.concatenate(sel)
        span = ()
        if fam.span_params:
            vals = np.concatenate([np.broadcast_to(np.asarray(f.span_values, float)[:, None], (len(f.span_params), len(j)))
                                   for (_, f), j in zip(members, sel)], axis=1)
            span = tuple(vals)
        bad = np.sort(idx[profile_derivation(fam.base).pole_mask(a[idx], b[idx], *span)])
        key = fams[bad[0]] if bad.size else None
        if bad.size:
            i = int(bad[0])
            more = ""
            if bad.size > 1:
                more = f" (and {bad.size - 1} more: {', '.join(map(str, bad[1:6].tolist()))}{'...' if bad.size > 6 else ''})"
            raise InputError(f"span {i}{more}: the {key} profile ({profile_text(get_family(key))}) has a pole or a "
                             f"zero radius inside the span for its end values a = {a[i]:.6g}, b = {b[i]:.6g}; use "
                             "a family whose profile is finite there, or other constraints")
