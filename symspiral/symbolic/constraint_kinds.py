"""The built-in constraint kinds' equations: plain declarations, no sympy until an expression is asked for.

Each kind is ``expr(unknowns; params) = 0`` written as a function of sympy symbols named by
``unknowns`` and ``params`` (real, unless ``assumptions`` says more).  :mod:`symspiral.core.constraints`
builds its :class:`~symspiral.core.constraints.ConstraintKind` objects (rows, kernels) from these, and
the code generator (:mod:`symspiral.codegen.whole_solve`) reads the expressions from here too, so the
generator needs nothing from the core layer.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

__all__ = ["KindDeclaration", "KINDS", "expression"]


class KindDeclaration(NamedTuple):
    """One constraint kind: its function of the symbols, unknown and parameter names, assumptions."""

    name: str
    expr: Callable
    unknowns: tuple
    params: tuple = ()
    assumptions: dict = {}


_POS = {"L_1": {"positive": True}, "L_2": {"positive": True}}

#: the built-in kinds by name (Kuroda et al. 1998, sec. 4: tangent, radius and merge constraints)
KINDS = {k.name: k for k in (
    KindDeclaration("tangent", lambda th, A: th - A, ("theta",), ("A",)),
    KindDeclaration("radius", lambda r, R: r / R - 1, ("rho",), ("R",)),
    KindDeclaration("curvature", lambda r, kap: r * kap - 1, ("rho",), ("kappa",)),
    # the same conditions on a curvature knot (unknown κ): κR − 1, and κ − K (K may be 0 there)
    KindDeclaration("radius_k", lambda k, R: k * R - 1, ("kappa",), ("R",)),
    KindDeclaration("curvature_k", lambda k, kap: k - kap, ("kappa",), ("K",)),
    KindDeclaration("merge", lambda ra, rm, rb, L1, L2: (rm - ra) / L1 - (rb - rm) / L2,
                    ("rho_a", "rho_m", "rho_b", "L_1", "L_2"), (), _POS),
    KindDeclaration("equal_length", lambda L1, L2: (L1 - L2) / (L1 + L2), ("L_1", "L_2"), (), _POS),
    # the seam of a closed contour (point n is point 0): the tangent turns by W = 2π·(turning number)
    # over the contour, and the two knot values there agree (radii, curvatures, or one of each)
    KindDeclaration("seam_tangent", lambda ta, tb, W: tb - ta - W, ("theta_a", "theta_b"), ("W",)),
    KindDeclaration("seam_radius", lambda ra, rb: rb / ra - 1, ("rho_a", "rho_b")),
    KindDeclaration("seam_curvature", lambda ka, kb, C: (kb - ka) * C, ("kappa_a", "kappa_b"), ("C",)),
    KindDeclaration("seam_mixed", lambda r, k: r * k - 1, ("rho", "kappa")),
)}


def symbols(decl: KindDeclaration, names) -> tuple:
    """The sympy symbols of ``names`` under the kind's assumptions (real by default)."""
    import sympy as sp

    return tuple(sp.Symbol(n, **decl.assumptions.get(n, {"real": True})) for n in names)


def expression(name: str) -> tuple:
    """``(expr, unknowns, params)`` of the built-in kind ``name`` as sympy objects."""
    decl = KINDS[name]
    unknowns, params = symbols(decl, decl.unknowns), symbols(decl, decl.params)
    return decl.expr(*unknowns, *params), unknowns, params
