"""Checks of everything a user hands in: each value on its own, before any of it is used.

Every check raises :class:`~symspiral.errors.InputError` with a message naming the value and what
to change.  Numbers must be real numbers (Python or numpy ints and floats — never booleans, strings,
complex or ``None``); arrays must have a real numeric dtype; JSON is read strictly
(:func:`load_json`).  :func:`checked_interpolate` wraps :func:`symspiral.interpolate` so that its
arguments are checked first and numpy's floating-point warnings stay inside the solve.
"""

from __future__ import annotations

import functools
import json
import math
import numbers
import re
import warnings
from typing import Any, Callable, Mapping

import numpy as np

from .errors import InputError

__all__ = [
    "real", "integer", "positive_tolerance", "real_array", "load_json", "check_option_values",
    "check_interpolate_arguments",
    "checked_interpolate", "MAX_SEGMENTS", "MAX_SEGMENTS_PER_SPAN", "MAX_ITER", "MAX_JSON_DEPTH",
]

#: most segments of one spline (data spans × segments per span)
MAX_SEGMENTS = 1_000_000
#: most segments one data span is split into
MAX_SEGMENTS_PER_SPAN = 1000
#: most Newton iterations one may ask for
MAX_ITER = 100_000
#: deepest nesting of a JSON input ({"points": [[x, y], ...]} is 3; a spline file 4)
MAX_JSON_DEPTH = 8
_BIG = 10**9  # bound of indices checked for type only
#: the kernel back ends :func:`symspiral.interpolate` takes (``"compiled"`` is ``"c"``)
BACKENDS = ("auto", "numpy", "c", "symengine", "compiled")
#: most digits of an integer in JSON
MAX_JSON_INT_DIGITS = 30


def _show(v: Any) -> str:
    s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


def real(v: Any, what: str, *, finite: bool = True, nonzero: bool = False) -> float:
    """``v`` as a float: a real number (not a bool, string or complex), finite, optionally non-zero."""
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (numbers.Real, np.floating, np.integer)):
        raise InputError(f"{what} must be a number, not {_show(v)} ({type(v).__name__})")
    try:
        f = float(v)
    except (OverflowError, ValueError, TypeError):
        raise InputError(f"{what} = {_show(v)} is too large for a double") from None
    if finite and not math.isfinite(f):
        raise InputError(f"{what} must be finite, not {f}")
    if nonzero and f == 0:
        raise InputError(f"{what} must be non-zero")
    return f


def integer(v: Any, what: str, lo: int | None = None, hi: int | None = None) -> int:
    """``v`` as an int: a Python or numpy integer (not a bool, float or string), within [lo, hi]."""
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (numbers.Integral, np.integer)):
        raise InputError(f"{what} must be an integer, not {_show(v)} ({type(v).__name__})")
    i = int(v)
    if (lo is not None and i < lo) or (hi is not None and i > hi):
        rng = f"in {lo}..{hi}" if lo is not None and hi is not None else (f">= {lo}" if lo is not None else f"<= {hi}")
        shown = str(i) if len(str(i)) <= 30 else f"an integer of {len(str(i))} digits"
        raise InputError(f"{what} must be {rng}, not {shown}")
    return i


def positive_tolerance(v: Any, what: str, hi: float = 0.1) -> float:
    """A tolerance: a finite number in (0, hi]."""
    f = real(v, what)
    if not 0 < f <= hi:
        raise InputError(f"{what} must be positive and at most {hi:g}, not {f:g}")
    return f


def real_array(v: Any, what: str) -> np.ndarray:
    """``v`` as a float array: real numeric dtype, or a (nested) list of real numbers.

    Complex, boolean, string and object arrays (other than of plain numbers) are refused: nothing is
    silently cast.  Integers too large for a double are refused."""
    if isinstance(v, np.ndarray):
        arr = v
    else:
        if isinstance(v, (str, bytes, Mapping)) or v is None:
            raise InputError(f"{what} must be an array of numbers, not {type(v).__name__}")
        try:
            arr = np.asarray(v, dtype=object)
        except (TypeError, ValueError, RecursionError):
            raise InputError(f"{what} must be a rectangular array of numbers") from None
    kind = arr.dtype.kind
    if kind in "iuf":
        out = arr.astype(float)
    elif kind == "O":
        flat = arr.ravel()
        types = set(map(type, flat.tolist())) if flat.size else set()
        ok = {int, float, np.float64, np.float32, np.int64, np.int32}
        bad = [t for t in types if t not in ok and not (issubclass(t, (numbers.Real,)) and not issubclass(t, bool))]
        if bad or bool in types or np.bool_ in types:
            t = next(iter(bad)) if bad else bool
            if t in (list, tuple, np.ndarray):
                raise InputError(f"{what} must be a rectangular array of numbers (rows of equal length)")
            ex = next(x for x in flat.tolist() if type(x) is t)
            raise InputError(f"{what} must hold numbers only, not {_show(ex)} ({t.__name__})")
        try:
            out = flat.astype(float).reshape(arr.shape)
        except (OverflowError, TypeError, ValueError):
            raise InputError(f"{what} holds an integer too large for a double") from None
    elif kind == "c":
        raise InputError(f"{what} must be real numbers, not complex ({arr.dtype})")
    elif kind == "b":
        raise InputError(f"{what} must be numbers, not booleans")
    else:
        raise InputError(f"{what} must be numbers, not {arr.dtype} values")
    return out


# ---------------------------------------------------------------- JSON
def _no_constant(name: str):
    raise InputError(f"JSON holds {name}, which is not a number JSON allows (use null where allowed)")


def _bounded_int(text: str):
    if len(text.lstrip("-")) > MAX_JSON_INT_DIGITS:
        raise InputError(f"JSON holds an integer of {len(text)} digits (at most {MAX_JSON_INT_DIGITS} are read)")
    return int(text)


_JSON_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.S)


def _max_depth(text: str) -> int:
    """Deepest bracket nesting of JSON text, strings left out (vectorized: no per-character loop)."""
    b = np.frombuffer(_JSON_STRING.sub("", text).encode("utf-8", "replace"), np.uint8)
    # in blocks, one byte per step: memory a small constant times the text, not 8 bytes per byte
    # for each of several whole-text temporaries
    deepest, depth, block = 0, 0, 1 << 20
    lut = np.zeros(256, np.int8)
    lut[[ord("["), ord("{")]] = 1
    lut[[ord("]"), ord("}")]] = -1
    for i in range(0, len(b), block):
        run = np.cumsum(lut[b[i:i + block]], dtype=np.int64)
        if len(run):
            deepest = max(deepest, depth + int(run.max()))
            depth += int(run[-1])
    return deepest


def load_json(text: str | bytes, name: str = "input"):
    """Parse JSON strictly: UTF-8 (a byte-order mark is skipped), no NaN/Infinity, integers of at most
    30 digits, nesting at most :data:`MAX_JSON_DEPTH` deep."""
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise InputError(f"{name}: not UTF-8 text (byte {exc.start})") from None
    text = text.lstrip("\ufeff")
    if _max_depth(text) > MAX_JSON_DEPTH:  # before the parser recurses into it
        raise InputError(f"{name}: JSON nested too deeply (at most {MAX_JSON_DEPTH} levels)")
    try:
        data = json.loads(text, parse_constant=_no_constant, parse_int=_bounded_int)
    except json.JSONDecodeError as exc:
        raise InputError(f"{name}: not valid JSON (line {exc.lineno}, column {exc.colno}): {exc.msg}") from None
    except RecursionError:
        raise InputError(f"{name}: JSON nested too deeply (at most {MAX_JSON_DEPTH} levels)") from None
    except InputError as exc:
        raise InputError(f"{name}: {exc}") from None
    except ValueError as exc:  # e.g. Python's own limit on integer digits
        raise InputError(f"{name}: JSON holds a value that cannot be read ({exc})") from None
    return data


# ---------------------------------------------------------------- interpolate()
def _mapping(v, what: str) -> dict:
    if v is None:
        return {}
    if not isinstance(v, Mapping):
        raise InputError(f"{what} must be a dict {{point: value}}, not {type(v).__name__}")
    return dict(v)


def _index_list(v, what: str, lo: int, hi: int) -> list:
    if isinstance(v, (str, bytes, Mapping)) or not hasattr(v, "__iter__"):
        raise InputError(f"{what} must be a list of integers, not {_show(v)}")
    return [integer(i, f"{what} entry", lo, hi) for i in list(v)]


def _turning_sign(p: np.ndarray) -> int:
    """The data's turning direction when it is one and the same everywhere, else 0."""
    if len(p) < 3:
        return 0
    d = np.diff(p, axis=0)
    with np.errstate(all="ignore"):
        cross = d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0]
        sine = cross / (np.hypot(*d[:-1].T) * np.hypot(*d[1:].T))
    if not np.all(np.isfinite(sine)) or np.any(np.abs(sine) <= 1e-10):
        return 0
    s = np.sign(sine)
    return int(s[0]) if np.all(s == s[0]) else 0


def _signed_value(i, v, what: str, sign: int, recip: bool):
    """A radius or curvature option value: a number or (number, side); its sign must be the turning's."""
    side = None
    if isinstance(v, (tuple, list)):
        if len(v) != 2:
            raise InputError(f"{what} at point {i}: give a number or (number, 'before'|'after'), not {_show(v)}")
        v, side = v
        if side not in ("before", "after"):
            raise InputError(f"{what} at point {i}: the side is 'before' or 'after', not {_show(side)}")
    f = real(v, f"{what} at point {i}", nonzero=(what == "radius"))
    if sign and f != 0 and np.sign(f) != sign:
        turn = "left (counter-clockwise)" if sign > 0 else "right (clockwise)"
        raise InputError(f"{what} at point {i} is {f:g}, but the curve turns {turn} there: radii and curvatures carry "
                         f"the turning's sign, use {-f:g}")
    return f, side


def check_option_values(v: Mapping[str, Any]) -> None:
    """The checks of :func:`symspiral.interpolate`'s option values that need no data (their forms and
    types: :meth:`SplineOptions.parse <symspiral.core.options.SplineOptions.parse>` runs them once)."""
    et = v.get("end_tangents", "not-a-knot")
    if isinstance(et, str):
        if et not in ("not-a-knot", "cubic", "free"):
            raise InputError(f"end_tangents must be 'not-a-knot', 'cubic', 'free' or two angles, not {_show(et)}")
    elif isinstance(et, Mapping) or not hasattr(et, "__len__") or len(et) != 2:
        raise InputError(f"end_tangents must be 'not-a-knot', 'cubic', 'free' or two angles, not {_show(et)}")
    kind = v.get("kind", "auto")
    if not isinstance(kind, str):
        raise InputError(f"kind must be a family name (str), not {_show(kind)}")
    if v.get("alpha") is not None:
        real(v["alpha"], "alpha")
    closed = v.get("closed", False)
    if not isinstance(closed, (bool, np.bool_)):
        raise InputError(f"closed must be True or False, not {closed!r}")
    formulation = v.get("formulation", "full")
    if not isinstance(formulation, str) or formulation not in ("full", "reduced"):
        raise InputError(f"formulation must be 'full' or 'reduced', not {_show(formulation)}")
    for name in ("tangents", "radii", "curvatures", "span_kinds"):
        m = v.get(name)
        if m is not None and not isinstance(m, Mapping):
            raise InputError(f"{name} must be a dict {{point: value}}, not {type(m).__name__}")
    k = v.get("segments_per_span", 1)
    if not (type(k) is int and 1 <= k <= 1000):
        integer(k, "segments_per_span", 1, MAX_SEGMENTS_PER_SPAN)


def check_interpolate_arguments(args: Mapping[str, Any], parsed: bool = False,
                                check_constraint: Callable[[Any, int], None] | None = None) -> dict:
    """Check each argument of :func:`symspiral.interpolate` on its own; raise InputError naming the first
    bad one.  ``args`` maps the parameter names to the values given; returns the values to pass on in
    plain form where they differ (the points as a float array, end tangents as two floats).

    ``parsed``: the options come from :meth:`SplineOptions.parse <symspiral.core.options.SplineOptions.parse>`,
    which has checked what needs no data (their forms and types); only the checks against the points
    run here then.  ``check_constraint(c, n)`` checks one entry of ``constraints`` for ``n`` spans (the
    constraint classes live in ``core``, which these checks sit below: the solver passes
    ``symspiral.core.problem.check_constraint``); without it only the list itself is checked."""
    fixes: dict = {}
    if not parsed:
        check_option_values(args)

    p = real_array(args["points"], "points")
    if p.ndim != 2 or p.shape[1] != 2:
        raise InputError(f"points must be an (n+1, 2) array of (x, y); got shape {p.shape}")
    n = len(p) - 1
    fixes["points"] = p
    if n < 1:
        raise InputError(f"need at least 2 points, got {len(p)}")
    if not np.all(np.isfinite(p)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(p), axis=1))[0])
        raise InputError(f"point {bad} is not finite: {p[bad].tolist()}")

    et = args.get("end_tangents", "not-a-knot")  # its form: SplineOptions.parse
    if not isinstance(et, str):
        fixes["end_tangents"] = (real(et[0], "end tangent at point 0"), real(et[1], f"end tangent at point {n}"))

    kind = args.get("kind", "auto")
    span_kinds = _mapping(args.get("span_kinds"), "span_kinds")
    for i, f in span_kinds.items():
        integer(i, "span_kinds span", -_BIG, _BIG)  # the range: span_families' own message
        if not isinstance(f, str):
            raise InputError(f"span_kinds: the family of span {i} must be a name (str), not {_show(f)}")

    # the turning sign every knot keeps, where it is one for the whole spline (radius families only)
    radius_only = not span_kinds and (kind == "logspiral" or kind.startswith("lac"))
    sign = _turning_sign(p) if radius_only else 0

    for i, v in _mapping(args.get("tangents"), "tangents").items():
        integer(i, "tangents: point", -(n + 1), n)
        real(v, f"tangent at point {i}")
    for what, key in (("radius", "radii"), ("curvature", "curvatures")):
        for i, v in _mapping(args.get(key), key).items():
            integer(i, f"{key}: point", -(n + 1), n)
            _signed_value(i, v, what, sign, what == "curvature")

    mult = args.get("multiplicity")
    if mult is not None:
        _index_list(mult, "multiplicity", -_BIG, _BIG)  # values and ranges: interpolate's own messages
    _index_list(args.get("merge", ()), "merge", -_BIG, _BIG)

    k = integer(args.get("segments_per_span", 1), "segments_per_span", 1, MAX_SEGMENTS_PER_SPAN)
    if n * k > MAX_SEGMENTS:
        raise InputError(f"segments_per_span={k} makes {n * k} segments: at most {MAX_SEGMENTS}")
    _index_list(args.get("release", ()), "release", -_BIG, _BIG)

    cons = args.get("constraints", ())
    import sys

    sp = sys.modules.get("sympy")  # a sympy object exists only where sympy is loaded
    if isinstance(cons, (str, bytes, Mapping)) or (sp is not None and isinstance(cons, sp.Basic)) \
            or not hasattr(cons, "__iter__"):
        raise InputError(f"constraints must be a list (of expressions or constraint objects), not {_show(cons)}")
    if check_constraint is not None:
        for c in list(cons):
            check_constraint(c, n)

    positive_tolerance(args.get("tol", 1e-12), "tol")
    integer(args.get("maxiter", 50), "maxiter", 0, MAX_ITER)  # 0: the start only (with raise_on_failure=False)
    backend = args.get("backend", "auto")
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise InputError(f"backend must be one of {', '.join(BACKENDS)}, not {_show(backend)}")
    if not isinstance(args.get("raise_on_failure", True), (bool, np.bool_)):
        raise InputError(f"raise_on_failure must be True or False, not {_show(args.get('raise_on_failure'))}")
    cb = args.get("callback")
    if cb is not None and not callable(cb):
        raise InputError(f"callback must be callable, not {_show(cb)}")
    return fixes


def checked_interpolate(func, check_constraint: Callable[[Any, int], None] | None = None):
    """Decorate :func:`symspiral.interpolate`: check its arguments (:func:`check_interpolate_arguments`, each
    constraint by ``check_constraint``) and keep numpy's floating-point warnings (overflow, invalid value …)
    of the solve off the console."""
    import inspect

    sig = inspect.signature(func)

    @functools.wraps(func)
    def wrapper(*a, **kw):
        try:
            bound = sig.bind(*a, **kw)
        except TypeError as exc:
            raise InputError(f"interpolate: {exc}") from None
        bound.apply_defaults()
        bound.arguments.update(check_interpolate_arguments(bound.arguments, check_constraint=check_constraint))
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=r".*encountered in", category=RuntimeWarning)
            try:
                return func(*bound.args, **bound.kwargs)
            except RecursionError:
                raise InputError("interpolate: the input is nested too deeply to be read") from None

    return wrapper


# ---------------------------------------------------------------- spline files
#: the ``format`` field of a spline JSON (:meth:`symspiral.core.spline.Spline.to_dict`)
SPLINE_FORMAT = "symspiral.spline/1"


def _declared(name, kind: str, text: str, positive_only: bool, span_params: tuple):
    """:func:`~symspiral.families.declare_family` once per distinct record (a file's spans share one)."""
    from .families import declare_family, get_family

    key = (name, kind, text, positive_only, span_params)
    fam = _DECLARED.get(key)
    if fam is not None:
        try:
            if get_family(fam.key) is fam:  # still the registered one
                return fam
        except InputError:
            pass
    fam = declare_family(name=name, positive_only=positive_only, span_params=span_params, **{kind: text})
    _DECLARED[key] = fam
    return fam


_DECLARED: dict = {}


def _family_key(seg: dict) -> str:
    """The family key of a spline JSON segment record (a declared profile is declared again from its text)."""
    from .families import declare_family, get_family

    if "profile" in seg:  # a family declared from text: rebuilt from it (through the expression whitelist)
        kind, text = seg.get("end_values"), seg["profile"]
        if kind not in ("radius", "curvature") or not isinstance(text, str):
            raise InputError("spline JSON: a segment with a \"profile\" needs \"end_values\": \"radius\" or "
                             "\"curvature\" and the profile as a string")
        names = seg.get("span_params", [])
        if not isinstance(names, list) or not all(isinstance(k, str) and k in seg for k in names):
            raise InputError("spline JSON: a segment's \"span_params\" must list the names of its span "
                             "parameters, each with its value in the record")
        fam = _declared(seg["family"], kind, text, bool(seg.get("positive_only", False)), tuple(names))
        return get_family(fam.key, **{k: seg[k] for k in names}).key if names else fam.key
    params = {k: v for k, v in seg.items() if k not in ("span", "family")}
    return get_family(seg["family"], **params).key if params else get_family(seg["family"]).key


def _list(v, what: str) -> list:
    if not isinstance(v, list):
        raise InputError(f"spline JSON: \"{what}\" must be a list, not {type(v).__name__}")
    return v


def _vector(v, what: str, size: int | None = None, *, positive: bool = False) -> np.ndarray:
    arr = real_array(_list(v, what), f"spline JSON: \"{what}\"")
    if arr.ndim != 1 or (size is not None and len(arr) != size):
        raise InputError(f"spline JSON: \"{what}\" must be a list of {size} numbers, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"spline JSON: \"{what}\" holds a value that is not finite")
    if positive and not np.all(arr > 0):
        raise InputError(f"spline JSON: \"{what}\" must be positive, entry {int(np.argmin(arr > 0))} is not")
    return arr


def spline_fields(d: Any) -> dict:
    """The fields of a :class:`~symspiral.core.spline.Spline` from its plain-data form, each checked.

    Types must be exact (numbers are numbers, flags are booleans), the arrays must fit the
    multiplicities, and the redundant fields must agree with what they repeat: ``s`` with the
    running sum of ``ds``, ``length`` with its total, ``rho`` with ``kappa`` (ρ κ = 1, κ = 0 where ρ is
    null); a file whose arrays disagree is refused rather than one of them silently preferred."""
    if not isinstance(d, dict):
        raise InputError(f"a spline JSON is an object {{\"format\": \"{SPLINE_FORMAT}\", ...}}, "
                         f"not a {type(d).__name__}")
    if d.get("format") != SPLINE_FORMAT:
        raise InputError(f"not a symspiral spline: the JSON needs \"format\": \"{SPLINE_FORMAT}\"")
    for key in ("points", "multiplicity", "rho", "ds", "theta"):
        if key not in d:
            raise InputError(f"spline JSON: the field \"{key}\" is missing")
    pts = real_array(_list(d["points"], "points"), "spline JSON: \"points\"")
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise InputError(f"spline JSON: \"points\" must be a list of at least two [x, y] pairs, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise InputError("spline JSON: \"points\" holds a value that is not finite")
    n = len(pts) - 1
    mult = [integer(m, "spline JSON: a multiplicity", 1, 2) for m in _list(d["multiplicity"], "multiplicity")]
    if len(mult) != n + 1 or mult[0] != 1 or mult[-1] != 1:
        raise InputError(f"spline JSON: \"multiplicity\" needs {n + 1} entries of 1 or 2, the ends 1")
    K = sum(mult) - 1
    rho_in = _list(d["rho"], "rho")
    if len(rho_in) != K + 1:
        raise InputError(f"spline JSON: \"rho\" needs sum(multiplicity) = {K + 1} values, has {len(rho_in)}")
    rho = np.array([np.inf if r is None else real(r, f"spline JSON: rho[{j}]", nonzero=True)
                    for j, r in enumerate(rho_in)], float)
    kappa = None if d.get("kappa") is None else _vector(d["kappa"], "kappa", K + 1)
    ds = _vector(d["ds"], "ds", n, positive=True)
    closed = d.get("closed", False)
    if not isinstance(closed, bool):
        raise InputError(f"spline JSON: \"closed\" must be true or false, not {_show(closed)}")
    if closed and not np.array_equal(pts[0], pts[-1]):
        raise InputError("spline JSON: a closed spline's last point must repeat its first")
    tmult = tuple(integer(t, "spline JSON: a tangent multiplicity", 1, 2)
                  for t in _list(d.get("tangent_multiplicity", []), "tangent_multiplicity"))
    if tmult and (len(tmult) != n + 1 or tmult[0] != 1 or tmult[-1] != 1):
        raise InputError(f"spline JSON: \"tangent_multiplicity\" needs {n + 1} entries of 1 or 2, the ends 1")
    if any(t == 2 and m != 2 for t, m in zip(tmult, mult)):
        raise InputError("spline JSON: a corner (tangent multiplicity 2) needs multiplicity 2 there too")
    tmult = () if all(t == 1 for t in tmult) else tmult
    theta = _vector(d["theta"], "theta", n + 1 + sum(t - 1 for t in tmult))
    lines = tuple(integer(i, "spline JSON: a straight span", 0, n - 1) for i in _list(d.get("lines", []), "lines"))
    segs = _list(d.get("segments", [{"family": "logspiral"}] * n), "segments")
    if len(segs) != n:
        raise InputError(f"spline JSON: {n} spans need {n} \"segments\" records, there are {len(segs)}")
    fams = []
    for i, seg in enumerate(segs):
        if not isinstance(seg, dict) or not isinstance(seg.get("family"), str):
            raise InputError(f"spline JSON: segment {i} must be an object with a \"family\" name")
        if "span" in seg and integer(seg["span"], f"spline JSON: segment {i} \"span\"") != i:
            raise InputError(f"spline JSON: segment {i} says it is span {seg['span']}")
        for k, v in seg.items():
            if k not in ("span", "family", "profile", "end_values", "positive_only", "span_params"):  # _family_key
                real(v, f"spline JSON: segment {i} parameter {k!r}")
        fams.append(_family_key(seg))
    free = tuple(integer(i, "spline JSON: a free point", 1, n - 1) for i in _list(d.get("free_points", []), "free_points"))
    if len(set(free)) != len(free):
        raise InputError("spline JSON: \"free_points\" lists a point twice")
    converged = d.get("converged", True)
    if not isinstance(converged, bool):
        raise InputError(f"spline JSON: \"converged\" must be true or false, not {_show(converged)}")
    hist = tuple(real(r, "spline JSON: a residual_history entry") for r in _list(d.get("residual_history", []),
                                                                             "residual_history"))
    cons = _list(d.get("constraints", []), "constraints")
    if not all(isinstance(c, dict) for c in cons):
        raise InputError("spline JSON: each \"constraints\" record must be an object")
    routes = tuple(_route(r) for r in _list(d.get("routes", []), "routes"))  # older files: none (one run)

    # redundant fields must repeat what they repeat
    s = np.concatenate([[0.0], np.cumsum(ds)])
    total = float(np.sum(ds))
    slack = 8 * np.finfo(float).eps * n
    if d.get("s") is not None:
        s_in = _vector(d["s"], "s", n + 1)
        if not np.all(np.abs(s_in - s) <= slack * s[-1]):
            j = int(np.argmax(np.abs(s_in - s)))
            raise InputError(f"spline JSON: \"s\"[{j}] = {float(s_in[j])!r} disagrees with the running sum of "
                             f"\"ds\" ({float(s[j])!r}): the file was edited inconsistently")
    if d.get("length") is not None:
        length = real(d["length"], "spline JSON: \"length\"")
        if abs(length - total) > slack * total:
            raise InputError(f"spline JSON: \"length\" = {length!r} disagrees with the sum of \"ds\" ({total!r})")
    if kappa is not None:
        ok = _rho_kappa_agree(rho, kappa)
        if not np.all(ok):
            j = int(np.flatnonzero(~ok)[0])
            raise InputError(f"spline JSON: rho[{j}] = {float(rho[j])!r} and kappa[{j}] = {float(kappa[j])!r} disagree "
                             f"(rho * kappa must be 1): the file was edited inconsistently")
    elif np.any(np.isinf(rho)):
        raise InputError("spline JSON: a radius is null (infinite) but the file has no \"kappa\"")
    return dict(
        points=pts, rho=rho, kappa=kappa, free_points=free, ds=ds, theta=theta, multiplicity=tuple(mult),
        tangent_multiplicity=tmult, closed=closed, lines=lines,
        families=tuple(fams), iterations=integer(d.get("iterations", 0), "spline JSON: \"iterations\"", 0),
        residual=real(d.get("residual", 0.0), "spline JSON: \"residual\""), converged=converged,
        residual_history=hist, constraints=tuple(dict(c) for c in cons), routes=routes,
    )


#: a route's name in a spline JSON is at most this long (interpolate's are under 60 characters)
_ROUTE_NAME = 200


def _route(r) -> tuple:
    """One ``"routes"`` entry of a spline JSON, ``[name, steps]``, as ``(str, int)``: the name a string
    of printable characters, the steps an integer >= 0."""
    if not (isinstance(r, list) and len(r) == 2 and isinstance(r[0], str)):
        raise InputError(f"spline JSON: each \"routes\" entry must be [name, steps], not {_show(r)}")
    if len(r[0]) > _ROUTE_NAME or not r[0].isprintable():
        raise InputError(f"spline JSON: a route's name must be printable text of at most {_ROUTE_NAME} "
                         f"characters, not {_show(r[0])}")
    return r[0], integer(r[1], f"spline JSON: the steps of route {r[0]!r}", 0)


def _rho_kappa_agree(rho: np.ndarray, kappa: np.ndarray) -> np.ndarray:
    """Per knot, whether a spline's radius and curvature agree: ρ κ = 1 to 1e-13, ρ infinite where κ = 0
    (the rule of a spline file and of a spline handed to ``verify``)."""
    with np.errstate(all="ignore"):
        return np.where(np.isinf(rho), kappa == 0, np.abs(rho * kappa - 1) <= 1e-13)


def _spline_array(v: Any, name: str, shape: tuple) -> np.ndarray:
    """A spline's array field ``name`` as floats of ``shape`` (``None`` entries: any length), or InputError."""
    arr = real_array(v, f"the spline's {name}")
    if arr.ndim != len(shape) or any(want is not None and got != want for got, want in zip(arr.shape, shape)):
        want = "(" + ", ".join("n" if w is None else str(w) for w in shape) + ("," if len(shape) == 1 else "") + ")"
        raise InputError(f"the spline's {name} must be an array of shape {want}, not {arr.shape}")
    return arr


def check_spline(spline) -> None:
    """A spline handed to ``verify`` or ``export`` must describe a curve: numeric arrays of the right
    shapes that fit together, finite values, non-zero radii, ``rho`` and ``kappa`` that agree where both
    are given (ρ κ = 1; ρ infinite where κ = 0), and no change of turning sign inside a span that cannot
    inflect.  Anything else is an :class:`InputError` naming the field (never a ``TypeError`` from deep
    inside the high-precision arithmetic)."""
    from .families import curvature_mask

    try:
        fields = {k: getattr(spline, k) for k in ("points", "rho", "ds", "theta", "kappa", "multiplicity", "families")}
    except AttributeError:
        raise InputError(f"not a spline: {_show(spline)} (read one with Spline.from_json)") from None
    pts = _spline_array(fields["points"], "points", (None, 2))
    ds = _spline_array(fields["ds"], "ds", (None,))
    theta = _spline_array(fields["theta"], "theta", (None,))
    rho = _spline_array(fields["rho"], "rho", (None,))
    kappa = None if fields["kappa"] is None else _spline_array(fields["kappa"], "kappa", (None,))
    n = len(ds)
    fams, mult = fields["families"], fields["multiplicity"]
    if isinstance(fams, str) or not all(isinstance(f, str) for f in _items(fams, "families")):
        raise InputError(f"the spline's families must be a sequence of family names, not {_show(fams)}")
    mult = [integer(m, "a multiplicity of the spline", 1, 2) for m in _items(mult, "multiplicity")]
    if len(pts) != n + 1 or len(fams) != n or len(mult) != n + 1:
        raise InputError(f"the spline's arrays do not fit together: {len(pts)} points, {n} ds, {len(fams)} "
                         f"segments and {len(mult)} multiplicities (n + 1 points, n ds and n segments)")
    lay = spline.layout
    if len(theta) != lay.T + 1 or len(rho) != lay.K + 1 or (kappa is not None and len(kappa) != lay.K + 1) \
            or lay.n != n:
        raise InputError(f"the spline's arrays do not fit together: {len(pts)} points, {n} ds, "
                         f"{len(theta)} theta, {len(rho)} rho"
                         + ("" if kappa is None else f", {len(kappa)} kappa")
                         + f", {len(fams)} segments, multiplicities {list(mult)}")
    if not (np.all(np.isfinite(pts)) and np.all(np.isfinite(theta)) and np.all(np.isfinite(ds)) and np.all(ds > 0)):
        raise InputError("the spline's points and theta must be finite and its ds positive")
    is_k = np.asarray(lay.is_kappa, bool)
    if kappa is None and np.any(is_k):
        j = int(np.flatnonzero(is_k)[0])
        raise InputError(f"the spline has no kappa, but knot {j} is a curvature knot (next to a span of a "
                         f"curvature family, such as the clothoid): give kappa (the knot curvatures, 1/rho)")
    bad = ~is_k & (~np.isfinite(rho) | (rho == 0))
    if np.any(bad):
        j = int(np.flatnonzero(bad)[0])
        raise InputError(f"the spline's radius at knot {j} is {float(rho[j])}: radii must be finite and non-zero")
    knots = rho
    if kappa is not None:
        if not np.all(np.isfinite(kappa)):
            j = int(np.flatnonzero(~np.isfinite(kappa))[0])
            raise InputError(f"the spline's curvature kappa[{j}] is {float(kappa[j])}: curvatures must be finite")
        agree = _rho_kappa_agree(rho, kappa)
        if not np.all(agree):
            j = int(np.flatnonzero(~agree)[0])
            raise InputError(f"the spline's rho[{j}] = {float(rho[j])!r} and kappa[{j}] = {float(kappa[j])!r} "
                             f"disagree: rho must be 1/kappa (infinite where kappa is 0)")
        knots = np.where(is_k, kappa, rho)
    ia, ib = lay.span_radii()
    radius = ~curvature_mask(tuple(fams))
    flip = radius & (np.sign(knots[ia]) != np.sign(knots[ib]))
    if np.any(flip):
        i = int(np.flatnonzero(flip)[0])
        raise InputError(f"span {i} of the spline has end radii of opposite signs ({float(rho[ia[i]])!r}, "
                         f"{float(rho[ib[i]])!r}): a {fams[i]} span cannot inflect")


def _items(v: Any, name: str) -> list:
    """A spline's sequence field as a list (a tuple, list or 1-D array), or InputError."""
    if isinstance(v, (str, bytes, Mapping)) or not isinstance(v, (tuple, list, np.ndarray)) \
            or (isinstance(v, np.ndarray) and v.ndim != 1):
        raise InputError(f"the spline's {name} must be a sequence, not {_show(v)}")
    return list(v.tolist() if isinstance(v, np.ndarray) else v)
