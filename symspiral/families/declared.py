"""Families declared from text: ``declare_family(curvature="a + (b - a)*t**2")``.

The text is parsed by the expression whitelist of :mod:`symspiral.core.expr` (it is never run as
Python) in the names ``t`` (arclength fraction on the span), ``a``, ``b`` (the end values) and the
family's own parameters, whose numbers are substituted.  The family is registered under a key
derived from its canonical text (``profile-`` and 10 hex digits of a SHA-256), so the same profile
given twice, or read from two spline files, is one family; a spline file records the text
(:meth:`symspiral.core.spline.Spline.segment_records`) so that it can be rebuilt from the file alone.
"""

from __future__ import annotations

import hashlib
import re

from .base import Family, SpanMaps

__all__ = ["declare_family", "profile_key"]

_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_.\-]{0,63}\Z")


def _parse(text: str, what: str, params: dict, span_params: tuple = ()):
    import sympy as sp

    from ..core.expr import FUNCTIONS, parse_expression
    from ..errors import InputError

    names = {"t": sp.Symbol("t"), "a": sp.Symbol("a"), "b": sp.Symbol("b")}
    for k in (*params, *span_params):
        if k in names or k in FUNCTIONS or k in ("pi", "E", "L"):
            raise InputError(f"family parameter {k!r}: the name is taken (t, a, b, L, pi, E and the functions are)")
    both = set(params) & set(span_params)
    if both:
        raise InputError(f"family parameter {sorted(both)[0]!r} is given both a value (params=) and as a span parameter")
    spans = {k: sp.Symbol(k, real=True) for k in span_params}
    try:
        expr = parse_expression(text, {**names, **{k: sp.Symbol(k) for k in params}, **spans})
    except InputError as exc:
        extra = ", ".join((*params, *span_params))
        raise InputError(f"{what} profile {text!r} is refused: {str(exc).split(': ', 1)[-1].split(';')[0]}; a "
                         f"profile may use t, a, b{', ' + extra if extra else ''}, numbers, pi, E, + - * / ** "
                         f"and the functions {', '.join(f for f in FUNCTIONS if f != 'Abs')}") from None
    values = {sp.Symbol(k): sp.nsimplify(v) if float(v) == round(float(v) * 8) / 8 else sp.Float(v)
              for k, v in params.items()}
    return expr.xreplace(values), {**names, **spans}


def profile_key(end_values: str, canonical: str) -> str:
    """The registry name of a text profile: ``profile-`` and 10 hex digits of its SHA-256."""
    return "profile-" + hashlib.sha256(f"{end_values}:{canonical}".encode()).hexdigest()[:10]


#: names a span parameter cannot take: C keywords and math functions, and the generated kernels' locals
_RESERVED_C = frozenset("""auto break case char const continue default do double else enum extern float for goto if
inline int long register restrict return short signed sizeof static struct switch typedef union unsigned void
volatile while sin cos tan asin acos atan atan2 sinh cosh tanh exp expm1 log log1p log2 log10 sqrt cbrt pow hypot
fabs floor ceil fmin fmax fmod erf erfc tgamma lgamma isnan isfinite i j o q out rows cols meta wts wt""".split())


def declare_family(*, curvature: str | None = None, radius: str | None = None, name: str | None = None,
                   params: dict | None = None, span_params=(), positive_only: bool = False,
                   register: bool = True, span_maps=None) -> Family:
    """Declare (and register) a family from its profile as text.

    Parameters
    ----------
    curvature, radius : str
        Exactly one: the signed curvature or radius on the span, in t ∈ [0, 1], the end values
        a, b and ``params`` (e.g. ``"a + (b - a)*(3*t**2 - 2*t**3)"``).
    name : str, optional
        Registry name; by default ``profile-<hash>`` of the canonical text.  Built-in names
        (``logspiral``, ``clothoid``, ``lac``, ``auto``) are refused.
    params : dict, optional
        Numbers substituted for further names in the text (``{"k": 2}``).
    span_params : sequence of str, optional
        Further names in the text whose values vary from span to span (``("p", "q")``): the family
        is derived and compiled once with them as kernel arguments, and its members
        ``"<key>:<p>,<q>"`` (``get_family(key, p=..., q=...)``) are evaluated through those kernels.
        Its heading must come out in closed form.
    positive_only : bool
        The profile holds for positive end values; spans turning right are mirror images.
    span_maps : SpanMaps, optional
        How the span parameters map under reversal, restriction and scaling
        (:class:`~symspiral.families.base.SpanMaps`), for ``split``, ``reverse`` and ``transformed``; without
        it those are refused for the family's members.  Not recorded in spline files.
    register : bool
        Register the family (default), so that ``kind=family.key`` finds it.

    Returns
    -------
    Family

    Raises
    ------
    InputError
        The text is outside the expression language, uses another name, the name is a built-in
        one, or another profile is registered under it.

    Examples
    --------
    >>> fam = declare_family(radius="a + (b - a)*t**2")
    >>> fam.key.startswith("profile-"), fam.profile
    (True, 'a + t**2*(-a + b)')
    """
    import sympy as sp

    from ..core.expr import to_text
    from ..errors import InputError
    from .registry import _REGISTRY, BUILTIN_NAMES, register_family

    if (curvature is None) == (radius is None):
        raise InputError("declare_family: give exactly one of curvature= or radius= (the profile as text)")
    kind = "radius" if radius is not None else "curvature"
    text = radius if radius is not None else curvature
    params = dict(params or {})
    if isinstance(span_params, str):
        span_params = (span_params,)
    span_params = tuple(span_params or ())
    for k in span_params:
        if not isinstance(k, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", k):
            raise InputError(f"span parameter name {k!r} must be an identifier")
        if k in _RESERVED_C or k.isupper() or re.fullmatch(r"w\d+|[prc]_.*|_.*", k):
            # the name becomes a C argument of the generated kernels: it must not be a C keyword, a math
            # function, a macro (upper case) or one of the kernels' own local names
            raise InputError(f"span parameter name {k!r} is reserved in the generated C kernels: choose another "
                             "name (lower case, e.g. 'c' or 'bump')")
    if len(set(span_params)) != len(span_params):
        raise InputError(f"span parameters {span_params}: each name once")
    for k, v in params.items():
        if not isinstance(k, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", k):
            raise InputError(f"family parameter name {k!r} must be an identifier")
        try:
            if not abs(float(v)) < 1e300:
                raise ValueError
        except (TypeError, ValueError):
            raise InputError(f"family parameter {k}={v!r} must be a finite number") from None
    expr, names = _parse(text, kind, params, span_params)
    canonical = to_text(expr)
    fam_name = name if name is not None else profile_key(kind, canonical + (f" | {','.join(span_params)}"
                                                                           if span_params else ""))
    if not isinstance(fam_name, str) or not _NAME.match(fam_name):
        raise InputError(f"family name {fam_name!r}: use letters, digits, '_', '.', '-' (at most 64, a letter first)")
    if fam_name in BUILTIN_NAMES:
        raise InputError(f"family name {fam_name!r} is a built-in family's: give your family another name")
    old = _REGISTRY.get(fam_name)
    if old is not None:
        if (old.profile == canonical and old.end_values == kind and old.positive_only == positive_only
                and old.span_params == span_params):
            if span_maps is None or old.span_maps == span_maps:
                return old
        else:
            raise InputError(f"family name {fam_name!r} is registered with another profile "
                             f"({old.profile or 'declared in Python'}): give this one another name")
    T, A, B = names["t"], names["a"], names["b"]
    SP = tuple(names[k] for k in span_params)

    def profile(t, a, b, *span, _e=expr):
        if len(span) != len(SP):
            raise TypeError(f"the profile takes {len(SP)} span parameter values, got {len(span)}")
        return _e.xreplace({T: sp.sympify(t), A: sp.sympify(a), B: sp.sympify(b),
                            **{s: sp.sympify(v) for s, v in zip(SP, span)}})

    if span_maps is not None and (not span_params or not isinstance(span_maps, SpanMaps)):
        raise InputError("declare_family: span_maps is a SpanMaps (symspiral.families.base), for a family with "
                         "span_params")
    fam = Family(name=fam_name, **{kind: profile}, positive_only=positive_only, profile=canonical,
                 description=f"declared {kind} profile {canonical}", span_params=span_params,
                 span_maps=span_maps)
    return register_family(fam) if register else fam
