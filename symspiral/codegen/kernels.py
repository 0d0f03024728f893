"""Per-family kernel bundles generated from :func:`symspiral.symbolic.derive` (cached per process)."""

from __future__ import annotations

import functools
from dataclasses import dataclass

from ..families import Family, get_family
from .bundle import KernelBundle, make_bundle

__all__ = ["FamilyKernels", "family_kernels"]


@dataclass(frozen=True)
class FamilyKernels:
    """The generated kernels of one family.

    ``span(a, b, L, theta_a, theta_b, dx, dy)`` -> ``{"residual": (3, m), "jacobian": (3, 5, m)}``;
    ``curve(t, a, b, L)`` -> ``{"x", "y", "heading", "radius"}`` on the canonical span (start at the
    origin, heading 0), ``t`` in [0, 1].
    """

    family: Family
    span: KernelBundle
    curve: KernelBundle


@functools.lru_cache(maxsize=None)
def family_kernels(family: Family | str, backend: str = "numpy") -> FamilyKernels:
    """Generate (once per process) the kernels of ``family`` for ``backend``."""
    from ..symbolic import derive

    fam = get_family(family)
    d = derive(fam)
    S = d.symbols
    span = make_bundle(d.args, {"residual": d.residuals, "jacobian": d.jacobian}, backend)
    curve = make_bundle(
        (S["t"], S["a"], S["b"], S["L"]),
        {"x": d.chord[0], "y": d.chord[1], "heading": d.heading, "radius": d.radius},
        backend,
    )
    return FamilyKernels(family=fam, span=span, curve=curve)
