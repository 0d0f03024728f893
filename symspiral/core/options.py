"""The options of a spline, parsed once: :class:`SplineOptions`.

``interpolate``, ``interpolate_many``, ``fit`` and the command line take the curve's options as
keywords; each turns them into one :class:`SplineOptions` at its entry (:meth:`SplineOptions.parse`:
names, types and the checks that need no data), and every later stage reads that object: the
compiled route (:attr:`SplineOptions.fast`), the problem builder
(:func:`symspiral.core.problem.build_problem`), the ``kind="auto"`` fallback.  The checks that need
the points (indices in range, signs of radii against the data's turning) run once, in
:func:`symspiral.validate.check_interpolate_arguments`.

At module level this imports nothing of the package but :mod:`symspiral.errors` and the checks of
:mod:`symspiral.validate` (the registry of families when a declared family's name is read), so
that every stage of the solve reads it and none of them needs another for it.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any, Mapping, Optional

import numpy as np

from ..errors import InputError
from ..validate import check_option_values

__all__ = ["SplineOptions", "OPTION_NAMES", "END_CONDITIONS", "fast_options"]

#: the named end conditions (besides two tangent angles): not-a-knot (the default: the first two and
#: the last two spans each one arc), the paper's cubic end tangents, none
END_CONDITIONS = ("not-a-knot", "cubic", "free")
#: a merged end arc's outer radius below this times the mean chord over POLE_STEPS steps in which the
#: residual did not halve: the arc's log spiral is heading for its pole at the end point (the general
#: Newton's watch in core.solver and the compiled route in core.fast)
POLE_RADIUS, POLE_STEPS = 1e-2, 4
#: the general Newton's watch (``core.solver._watch``): residual progress over this many steps, the collapse
#: and loop thresholds (here, as the pole's, because the compiled route reads them too)
STALL_STEPS, STALL_RATIO = 12, 0.9
COLLAPSE = 1e-9  # a radius below this times the mean chord
LOOP_RATIO = 100.0  # a span longer than this many chords


def _stalled(history) -> bool:
    """Whether a run with this residual history (its start, then after each step) would have been
    ended as stalled by the general Newton's watch (``core.solver._watch``: the residual fell by less than
    10 % over 12 steps while above 1e-8)."""
    h = history
    return any(h[j] > STALL_RATIO * h[j - STALL_STEPS] and h[j] > 1e-8 for j in range(STALL_STEPS, len(h)))
_POLE = "of the merged end spans collapses towards zero"

#: the solver's own keywords of ``interpolate`` (not options of the curve)
SOLVER_NAMES = ("tol", "maxiter", "backend", "raise_on_failure", "callback", "polish")


@dataclass(frozen=True, eq=False)
class SplineOptions:
    """What a spline is asked to be, as :func:`symspiral.interpolate` takes it (see there for each field).

    Values are kept as given (after :meth:`parse`'s checks).  Build it with :meth:`parse`; the plain
    constructor checks nothing.
    """

    end_tangents: Any = "not-a-knot"
    tangents: Optional[Mapping] = None
    radii: Optional[Mapping] = None
    curvatures: Optional[Mapping] = None
    merge: Any = ()
    multiplicity: Any = None
    constraints: Any = ()
    kind: str = "auto"
    alpha: Optional[float] = None
    span_kinds: Optional[Mapping] = None
    segments_per_span: int = 1
    release: Any = ()
    formulation: str = "full"
    closed: bool = False
    point_types: Any = None
    lines: Any = ()

    # ------------------------------------------------------------------ parsing
    @classmethod
    def parse(cls, options: "Mapping[str, Any] | SplineOptions | None" = None, *,
              caller: str = "interpolate") -> "SplineOptions":
        """The options object of these keyword options: unknown names and values of the wrong type
        raise :class:`~symspiral.errors.InputError` naming them (``caller`` names the function in
        the message).  An options object is returned as it is; no options give :data:`DEFAULT`."""
        if isinstance(options, SplineOptions):
            return options
        if not options:
            return DEFAULT
        bad = sorted(set(options) - set(OPTION_NAMES))
        if bad:
            raise InputError(f"{caller} got unknown option(s) {', '.join(map(repr, bad))}: the options are "
                             f"{', '.join(OPTION_NAMES)}, {', '.join(SOLVER_NAMES[:5])}")
        values = dict(options)
        check_option_values(values)
        return cls(**values)

    def replace(self, **changes) -> "SplineOptions":
        """These options with ``changes`` (checked as :meth:`parse` checks them)."""
        values = self.given()
        values.update(changes)
        return SplineOptions.parse(values) if values else DEFAULT

    # ------------------------------------------------------------------ reading
    def given(self) -> dict:
        """The options that differ from their defaults, as keywords."""
        d = self.__dict__
        return {k: d[k] for k in OPTION_NAMES if not _is_default(k, d[k])}

    def as_kwargs(self) -> dict:
        """Every option as keywords (``build_problem(points, **opts.as_kwargs())``)."""
        d = self.__dict__
        return {k: d[k] for k in OPTION_NAMES}

    @property
    def auto(self) -> bool:
        """``kind="auto"`` without per-span families: a solve that fails may be tried again with
        clothoid spans (:func:`symspiral.core.solver.interpolate`)."""
        return self.kind == "auto" and not self.span_kinds

    @property
    def ends_are_cubic(self) -> bool:
        """Whether ``end_tangents="not-a-knot"`` names the cubic's end tangents for these options, so
        that the two end conditions give one problem with one start: a closed contour (no ends: the
        periodic cubic's tangents, in :func:`symspiral.core.problem.build_problem`'s typed route and in
        the compiled solve alike), straight spans given in ``lines`` as a list or tuple, or a point type
        other than ``"g2"`` (the typed route: each piece cubic's tangents; straight runs that
        ``kind="auto"`` finds itself, or ``lines`` as an array, are retried as before: the same solve
        again, which costs time only), ``formulation="reduced"`` (the paper's comparison system keeps
        the paper's ends).  ``interpolate`` then does not retry a failed solve under the cubic's ends:
        it would be the same solve again."""
        if self.closed or self.formulation == "reduced":
            return True
        lines = self.lines
        if isinstance(lines, (list, tuple)) and len(lines) > 0:
            return True
        pt = self.point_types
        if pt is None:
            return False
        try:  # (a mapping or a string is the typed route too, which then names what is wrong)
            return isinstance(pt, (str, bytes, Mapping)) or \
                any(not (isinstance(t, str) and t.lower() == "g2") for t in pt)
        except TypeError:
            return False

    @functools.cached_property
    def fast(self) -> Optional[dict]:
        """The compiled whole solve's keywords for these options, or None where it does not cover them
        (:func:`symspiral.core.fast.fast_options`)."""
        return fast_options(self.given())

    @functools.cached_property
    def is_default(self) -> bool:
        """No option differs from its default."""
        return not self.given()


_DEFAULTS = {f.name: f.default for f in dataclasses.fields(SplineOptions)}
#: the option names, in the order of :func:`symspiral.interpolate`'s documentation
OPTION_NAMES = tuple(_DEFAULTS)


def _is_default(name: str, value) -> bool:
    """Whether ``value`` is option ``name``'s default (None and empty containers alike)."""
    d = _DEFAULTS[name]
    if d is None or d == ():
        return value is None or (isinstance(value, (list, tuple, dict)) and len(value) == 0)
    return type(value) is type(d) and value == d


# ----------------------------------------------------------------------------- the compiled route's options
_COVERED = {"end_tangents", "tangents", "radii", "curvatures", "merge", "multiplicity", "kind", "closed"}


#: options that keep the compiled route when left at their defaults
_FAST_DEFAULTS = ("constraints", "span_kinds", "segments_per_span", "release", "formulation", "alpha", "closed",
                  "point_types", "lines")


def fast_options(options: dict) -> Optional[dict]:
    """The compiled solve's options for these ``interpolate`` options, or None when not covered
    (or odd in any way: the general path then checks them and names what is wrong)."""
    try:
        return _fast_options(options)
    except (TypeError, ValueError, OverflowError, AttributeError):
        return None


def _fast_options(options: dict) -> Optional[dict]:
    options = {k: v for k, v in options.items() if not (k in _FAST_DEFAULTS and _is_default(k, v))}
    if not set(options) <= _COVERED:
        return None
    if "closed" in options:  # a closed contour of log spirals with nothing else given
        if options["closed"] is not True or not set(options) <= {"closed", "kind", "end_tangents"} or \
                options.get("end_tangents", "cubic") not in ("cubic", "not-a-knot") or \
                not isinstance(options.get("end_tangents", "cubic"), str):
            return None
        options.pop("end_tangents", None)  # a closed contour has no ends: both name the periodic cubic
    kind = options.get("kind", "auto")
    curvature = kind == "clothoid"
    if kind not in ("auto", "logspiral", "clothoid"):
        fam = _declared(kind)
        if fam is None or fam.span_params:  # span parameters: the general path (the compiled solve has none)
            return None
        curvature = fam.end_values == "curvature"
    end = options.get("end_tangents", "not-a-knot")
    if isinstance(end, str):
        if end not in END_CONDITIONS:
            return None
    else:
        try:
            a0, a1 = end
        except (TypeError, ValueError):
            return None
        if not all(isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
                   and math.isfinite(v) for v in (a0, a1)):
            return None
    for name in ("tangents", "radii", "curvatures"):
        m = options.get(name)
        if m is None:
            continue
        if not isinstance(m, dict):
            return None
        for i, v in m.items():
            val = v[0] if isinstance(v, (tuple, list)) and len(v) == 2 else v
            if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or abs(int(i)) > 2**31 \
                    or isinstance(val, bool) \
                    or not isinstance(val, (int, float, np.integer, np.floating)) or not math.isfinite(val):
                return None  # the general path names the bad value
    merge = options.get("merge", ())
    if isinstance(merge, (str, bytes)) or not all(isinstance(i, (int, np.integer)) and not isinstance(i, bool)
                                                  and abs(int(i)) <= 2**31 for i in merge):
        return None
    mult = options.get("multiplicity")
    if mult is not None and (isinstance(mult, (str, bytes, dict)) or not all(
            isinstance(m, (int, np.integer)) and not isinstance(m, bool) and m in (1, 2) for m in mult)):
        return None
    out = {k: v for k, v in options.items() if k != "kind"}
    if curvature:
        if out.get("radii") or out.get("curvatures") or out.get("multiplicity") or \
                (out.get("merge") and kind != "clothoid"):
            return None  # the compiled curvature-knot solve takes single knots, tangent pins, the clothoid's merges
    elif kind not in ("auto", "logspiral") and out.get("merge"):
        return None  # a merge row makes two spans one arc of radius linear in arclength: the log spiral's
    if kind not in ("auto", "logspiral"):
        out["family"] = str(kind)
    return out


def _declared(kind):
    """The registered family ``kind`` names (not "auto"), or None (the general path names a bad kind)."""
    if not isinstance(kind, str) or kind == "auto" or kind == "lac":
        return None
    from ..families import get_family

    try:
        return get_family(kind)
    except Exception:  # noqa: BLE001
        return None




#: the options with nothing given
DEFAULT = SplineOptions()
