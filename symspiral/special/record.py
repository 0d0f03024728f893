"""One record per stable special function: every form of it in one place (sympy-free at import).

A family whose heading or chord needs a function with a removable singularity (``log(1+x)/x`` on the
circle, ``log(b/a)/(b − a)`` at b = a, ...) declares it once, as a :class:`SpecialFunction` in a
file of :mod:`symspiral.special`, and registers it (:func:`symspiral.special.registry.register`).
Every consumer reads the registry: the sympy function class (:mod:`symspiral.symbolic.functions`),
the numpy and mpmath kernels (:mod:`symspiral.codegen.bundle`), the C prelude
(:mod:`symspiral.codegen.c_backend`), the symengine rewrite, and the interval enclosures of
:mod:`symspiral.verify` (mpmath ``iv``) and :mod:`symspiral.interval` (Arb).  The tests evaluate
every form of every record against the record's sympy ``definition`` at 50 digits.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Optional

import numpy as np

__all__ = ["SpecialFunction", "FusedGroup", "c_array", "c_code"]


@dataclass(frozen=True, eq=False)
class SpecialFunction:
    """The declaration of one special function and all its forms.

    Attributes
    ----------
    name : str
        The name everywhere: the sympy class, the numpy / mpmath namespace entry, the C function.
    nargs : int
    definition : callable
        ``(*sympy args) -> sympy expression``: the defining formula (what :func:`~symspiral.symbolic.
        functions.plain` substitutes, and what the tests evaluate in mpmath at 50 digits).
    numpy, mpmath : callable
        Vectorised double-precision form (arrays in, array out) and the mpmath form at the working
        precision.
    c : str or callable
        C99 source defining ``double name(double, ...)`` (static inline; may use the prelude's
        ``symspiral_poly`` and the C code of the records named in ``c_needs``), or a function
        returning it (made when a kernel is generated).  Empty when a fused group's C provides it.
    c_needs : tuple of str
        Records whose C code must come first.
    limit : callable, optional
        ``(*sympy args) -> value or None``: the value at the removable singularity (sympy ``eval``).
    evaluate : callable, optional
        Further sympy ``eval`` rules, ``(*args) -> expression or None`` (e.g. ``powm1_x(x, 0) = log1p_x(x)``).
    derivatives : tuple of callable
        Per argument, ``(*sympy args) -> ∂f/∂arg`` in terms of registered functions; a ``None`` entry:
        not differentiable in that argument (sympy's ArgumentIndexError); an empty tuple leaves
        sympy's unevaluated derivative.
    series_limit : float
        Where the double-precision forms switch from the series (``|x| < series_limit``) to the formula.
    symengine, iv, arb : callable, optional
        Elementary symengine expression (no log1p/expm1 there), mpmath ``iv`` enclosure and Arb ball
        enclosure; ``None`` where there is none (such functions are never "certified").
    acb : callable, optional
        Enclosure on Arb complex balls, analytic where the function is and non-finite across a branch
        cut or near a singularity it cannot bound (Arb's rigorous integrator of complex integrands,
        :mod:`symspiral.certify_quad`, subdivides there).
    c_constant_args : tuple of int
        Arguments that, when numbers, get a C function specialised to them (series table printed
        once): ``c_specialise(constants, tag) -> C code`` defining ``NAME_TAG(remaining args)``;
        records sharing ``c_group`` share the specialisations (emitted once per constant tuple).
    sympy_class : callable, optional
        ``() -> sympy Function class`` for functions that belong to a parametrised sympy family
        (the clothoid moments); otherwise the class is made from this record.
    samples : callable
        ``() -> tuple of float arrays``, the arguments the tests check, over the function's range
        including near the removable singularity.
    accuracy : callable, optional
        ``(*args, truth) -> error bound`` per point for the double-precision forms (default
        ``rel_tol · |truth|``).
    rel_tol : float
        Relative error allowed by the default ``accuracy``.
    real : bool
        Whether sympy may take the value as real for real arguments (``is_real``).
    """

    name: str
    nargs: int
    definition: Callable[..., Any]
    numpy: Callable[..., Any]
    mpmath: Callable[..., Any]
    c: Any = ""
    c_needs: tuple = ()
    limit: Optional[Callable[..., Any]] = None
    evaluate: Optional[Callable[..., Any]] = None
    derivatives: tuple = ()
    series_limit: float = 0.0
    symengine: Optional[Callable[..., Any]] = None
    iv: Optional[Callable[..., Any]] = None
    arb: Optional[Callable[..., Any]] = None
    acb: Optional[Callable[..., Any]] = None
    c_constant_args: tuple = ()
    c_specialise: Optional[Callable[..., str]] = None
    c_group: str = ""
    sympy_class: Optional[Callable[[], Any]] = None
    samples: Optional[Callable[[], tuple]] = None
    accuracy: Optional[Callable[..., Any]] = None
    rel_tol: float = 8 * 2.0**-52
    doc: str = ""
    real: bool = True


@dataclass(frozen=True)
class FusedGroup:
    """Functions evaluated by one C call when they appear on equal arguments in one kernel.

    ``names`` in the order of ``c_function(args..., &v_0, &v_1, ...)``'s results; ``prefix`` names
    the generated result variables.  Every name must be a registered record.
    """

    names: tuple
    c_function: str
    prefix: str
    c: Any = field(default="", repr=False)


def c_array(name: str, values) -> str:
    """A ``static const double`` table, four values a line (repr: round-trips exactly)."""
    values = np.asarray(values, dtype=float)
    body = ",\n    ".join(", ".join(repr(float(v)) for v in values[i : i + 4]) for i in range(0, len(values), 4))
    return f"static const double {name}[{len(values)}] = {{\n    {body}\n}};\n"


def c_code(obj) -> str:
    """The C source of a record or fused group (``c`` may be a string or a function making it)."""
    c = obj.c
    return c() if callable(c) else c
