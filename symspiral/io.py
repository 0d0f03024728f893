"""Reading data points: CSV (x,y per line, optional header, # comments) or JSON ``{"points": [...]}``.

Input is read as UTF-8 (a byte-order mark is skipped), JSON strictly (numbers must be numbers), and
at most :data:`MAX_INPUT_BYTES` bytes; anything else is an :class:`~symspiral.errors.InputError`.
"""

from __future__ import annotations

import re

import numpy as np

from .errors import InputError
from .files import MAX_INPUT_BYTES, read_text  # noqa: F401  (re-exported: they live in symspiral.files)

__all__ = ["read_points", "parse_points", "read_spline", "read_svg_path", "read_text", "write_atomic", "MAX_INPUT_BYTES"]

def parse_points(text: str, name: str = "input") -> np.ndarray:
    """Parse CSV or JSON text into an (n+1, 2) array; errors name the file and line."""
    from .validate import load_json, real_array

    text = text.lstrip("\ufeff")
    stripped = text.lstrip()
    if stripped.startswith("{") or stripped.startswith("["):
        data = load_json(text, name)
        pts = data.get("points") if isinstance(data, dict) else data
        if pts is None:
            raise InputError(f'{name}: the JSON has no "points" key (expected {{"points": [[x, y], ...]}})')
        if not isinstance(pts, list):
            raise InputError(f'{name}: "points" must be a list of [x, y] number pairs')
        arr = real_array(pts, f'{name}: "points"')
        if arr.ndim != 2 or arr.shape[1] != 2:
            raise InputError(f'{name}: "points" must be a list of [x, y] pairs, got shape {arr.shape}')
        return arr
    rows = []
    first = True
    for lineno, line, fields in _csv_fields(text):
        header_allowed, first = first, False
        try:
            values = [float(f) for f in fields]
        except ValueError:
            if header_allowed and not any(_is_number(f) for f in fields):
                continue  # a header line
            raise InputError(f"{name}, line {lineno}: cannot read {line.strip()!r} as two numbers x,y") from None
        if len(values) != 2:
            raise InputError(f"{name}, line {lineno}: expected two numbers x,y, got {len(values)}")
        rows.append(values)
    if not rows:
        raise InputError(f"{name}: no points found")
    return np.asarray(rows, dtype=float)


def _csv_fields(text: str):
    """``(line number, line, fields)`` of each non-empty line: comments after ``#`` dropped, fields
    split at commas, semicolons or tabs (or at spaces when there are none)."""
    for lineno, line in enumerate(text.splitlines(), 1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        fields = [f.strip() for f in body.replace(";", ",").replace("\t", ",").split(",")]
        if len(fields) == 1:
            fields = body.split()
        yield lineno, line, [f for f in fields if f != ""]


def parse_point_list(text: str, name: str = "input"):
    """Points, or a Spiro point list of ``x,y,type`` rows (type letters ``v c o [ ] { } z``).

    Returns ``(points, None)`` for plain x,y data and ``(control_points, "spiro")`` when the rows
    carry a third field, a type letter (compared with the known letters, never evaluated)."""
    from .spiro import SPIRO_TYPES

    body = text.lstrip("\ufeff")
    if body.lstrip().startswith(("{", "[")):
        return parse_points(text, name), None
    cps, xy_only, first, plain = [], True, True, 0
    for lineno, line, fields in _csv_fields(body):
        header, first = first and not any(_is_number(f) for f in fields), False
        if header:
            continue  # a header line such as x,y,type
        if len(fields) == 3 and not _is_number(fields[2]):
            if plain:
                raise InputError(f"{name}, line {lineno}: an x,y,type row after {plain} x,y row(s): give every "
                                 f"point a type, or none")
            xy_only = False
            if not (_is_number(fields[0]) and _is_number(fields[1])):
                raise InputError(f"{name}, line {lineno}: cannot read {line.strip()!r} as x,y,type")
            if fields[2] not in SPIRO_TYPES:
                raise InputError(f"{name}, line {lineno}: unknown Spiro point type {fields[2][:20]!r} "
                                 f"(known: {' '.join(SPIRO_TYPES)})")
            cps.append((float(fields[0]), float(fields[1]), fields[2]))
        elif not xy_only:
            raise InputError(f"{name}, line {lineno}: expected x,y,type like the lines before it")
        else:
            plain += 1
    if xy_only:
        return parse_points(text, name), None
    return cps, "spiro"


def _is_number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def _shown(path: str) -> str:
    from .files import printable

    return "stdin" if path == "-" else printable(path)


def read_points(path: str) -> np.ndarray:
    """Read points from a file path, or from standard input when ``path`` is ``-``."""
    return parse_points(read_text(path), _shown(path))


def read_point_list(path: str):
    """:func:`parse_point_list` of a file path, or of standard input when ``path`` is ``-``."""
    return parse_point_list(read_text(path), _shown(path))


#: the fields of a spline JSON (:meth:`symspiral.core.spline.Spline.to_dict`); any other is refused
SPLINE_FIELDS = frozenset({"format", "points", "multiplicity", "rho", "kappa", "ds", "theta", "segments",
                           "free_points", "closed", "tangent_multiplicity", "lines", "s", "length", "iterations",
                           "residual", "converged", "residual_history", "constraints", "routes"})


def read_spline(path: str):
    """Read a spline JSON from a file path, or from standard input when ``path`` is ``-``, strictly:
    the one reader of every subcommand.  Unknown fields are refused, the arrays must describe a curve
    (:func:`symspiral.validate.check_spline`) and every constraint record must be one the verifier
    reads (:func:`symspiral.core.constraints.row_from_dict`)."""
    from symspiral.core.constraints import row_from_dict
    from symspiral.core.spline import Spline
    from .files import printable
    from .validate import check_spline, load_json

    name = printable("stdin" if path == "-" else path)
    text = read_text(path)
    data = load_json(text, name)
    if isinstance(data, dict):
        unknown = sorted(set(data) - SPLINE_FIELDS, key=str)
        if unknown:
            raise InputError(f"{name}: unknown field {printable(unknown[0])[:40]!r} in the spline JSON (its fields: "
                             f"{', '.join(sorted(SPLINE_FIELDS))}): remove it")
    try:
        spline = Spline.from_dict(data)
        check_spline(spline)
        layout = spline.layout
        for record in spline.constraints:
            row_from_dict(dict(record), layout)
    except InputError as exc:
        raise InputError(f"{name}: {exc}") from None
    return spline


# ------------------------------------------------------------------------------------ SVG paths
_SVG_ARGS = {"M": 2, "L": 2, "H": 1, "V": 1, "C": 6, "S": 4, "Q": 4, "T": 2, "A": 7, "Z": 0}
_SVG_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_SVG_SPACE = " \t\r\n,"


def _svg_tokens(d: str):
    """Commands and numbers of SVG path data; the arc flags (one character, 0 or 1) are read as such."""
    out = []
    i, n = 0, len(d)
    cmd = None
    argi = 0
    while i < n:
        ch = d[i]
        if ch in _SVG_SPACE:
            i += 1
            continue
        if ch.upper() in _SVG_ARGS and ch.isalpha():
            cmd, argi = ch, 0
            out.append(ch)
            i += 1
            continue
        if cmd is None:
            raise InputError(f"SVG path data must begin with a command (M or m), found {ch!r} at character {i}")
        if cmd.upper() == "A" and argi % 7 in (3, 4):  # large-arc and sweep flags
            if ch not in "01":
                raise InputError(f"SVG arc flag at character {i} must be 0 or 1, found {ch!r}")
            out.append(float(ch))
            i += 1
            argi += 1
            continue
        m = _SVG_NUMBER.match(d, i)
        if not m:
            raise InputError(f"SVG path data: cannot read {d[i:i + 12]!r} at character {i} as a number or command")
        out.append(float(m.group()))
        i = m.end()
        argi += 1
    return out


def read_svg_path(d: str, subpath: int | None = None):
    """The on-curve nodes of an SVG path as data points, and whether the path is closed.

    Every command of SVG 1.1 path data is read (M L H V C S Q T A Z, absolute and relative); the
    nodes are the end points of its segments (control points are not on the curve and are left
    out).  Repeated nodes (zero-length segments) are dropped, and so is the last node of a closed
    path when it repeats the first.  Nothing in ``d`` is evaluated: it is parsed as numbers.

    Parameters
    ----------
    d : str
        The ``d`` attribute of a ``<path>`` element.
    subpath : int, optional
        Which subpath (each begins with M/m) to read when there are several; required then.

    Returns
    -------
    points : ndarray, shape (k, 2)
    closed : bool
        The subpath ends with Z/z.

    Examples
    --------
    >>> pts, closed = read_svg_path("M 0 0 C 1 1 2 1 3 0 S 5 -1 6 0")
    >>> pts.tolist(), closed
    ([[0.0, 0.0], [3.0, 0.0], [6.0, 0.0]], False)
    """
    if not isinstance(d, str):
        raise InputError(f"read_svg_path takes the path data as a string, not {type(d).__name__}")
    toks = _svg_tokens(d)
    subpaths = []  # each: [nodes, closed]
    cur = np.zeros(2)
    start = np.zeros(2)
    i = 0
    cmd = None
    while i < len(toks):
        if isinstance(toks[i], str):
            cmd = toks[i]
            i += 1
            if cmd in "Zz":
                if not subpaths:
                    raise InputError("SVG path data: Z before any M")
                subpaths[-1][1] = True
                cur = start.copy()
                continue
        elif cmd in ("Z", "z", None):
            raise InputError(f"SVG path data: numbers after {cmd or 'the start'} without a command")
        k = _SVG_ARGS[cmd.upper()]
        args = toks[i : i + k]
        if len(args) < k or any(isinstance(a, str) for a in args):
            raise InputError(f"SVG path data: command {cmd} needs {k} numbers, got {len([a for a in args if not isinstance(a, str)])}")
        i += k
        rel = cmd.islower()
        up = cmd.upper()
        if up == "H":
            end = np.array([args[0] + (cur[0] if rel else 0.0), cur[1]])
        elif up == "V":
            end = np.array([cur[0], args[0] + (cur[1] if rel else 0.0)])
        else:
            end = np.array(args[-2:], float) + (cur if rel else 0.0)
        if up == "M":
            subpaths.append([[end], False])
            start = end.copy()
            cmd = "l" if rel else "L"  # further pairs after M are line-to
        else:
            if not subpaths:
                raise InputError("SVG path data must begin with M or m")
            subpaths[-1][0].append(end)
        cur = end
    if not subpaths:
        raise InputError("SVG path data holds no path (no M command)")
    if subpath is None:
        if len(subpaths) > 1:
            raise InputError(f"the SVG path has {len(subpaths)} subpaths: choose one with subpath=0..{len(subpaths) - 1}")
        subpath = 0
    if not 0 <= subpath < len(subpaths):
        raise InputError(f"subpath {subpath} does not exist: the path has subpaths 0..{len(subpaths) - 1}")
    nodes, closed = subpaths[subpath]
    pts = np.asarray(nodes, float)
    keep = np.r_[True, np.any(np.diff(pts, axis=0) != 0, axis=1)]
    pts = pts[keep]
    if closed and len(pts) > 1 and np.all(pts[-1] == pts[0]):
        pts = pts[:-1]
    if not np.all(np.isfinite(pts)):
        raise InputError("SVG path data has a coordinate that is not a finite number")
    return pts, bool(closed)


# ------------------------------------------------------------------------------------ writing
from .files import write_atomic  # noqa: E402,F401  (re-exported: it lives in symspiral.files, below the code generator)
