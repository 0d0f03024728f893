"""Reading data points: CSV (x,y per line, optional header, # comments) or JSON ``{"points": [...]}``."""

from __future__ import annotations

import json
import sys

import numpy as np

from .errors import InputError

__all__ = ["read_points", "parse_points", "read_spline"]


def parse_points(text: str, name: str = "input") -> np.ndarray:
    """Parse CSV or JSON text into an (n+1, 2) array; errors name the file and line."""
    stripped = text.lstrip()
    if stripped.startswith("{") or stripped.startswith("["):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"{name}: not valid JSON (line {exc.lineno}, column {exc.colno}): {exc.msg}") from None
        pts = data.get("points") if isinstance(data, dict) else data
        if pts is None:
            raise InputError(f'{name}: the JSON has no "points" key (expected {{"points": [[x, y], ...]}})')
        try:
            arr = np.asarray(pts, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f'{name}: "points" must be a list of [x, y] number pairs') from None
        if arr.ndim != 2 or arr.shape[1] != 2:
            raise InputError(f'{name}: "points" must be a list of [x, y] pairs, got shape {arr.shape}')
        return arr
    rows = []
    first = True
    for lineno, line in enumerate(text.splitlines(), 1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        fields = [f.strip() for f in body.replace(";", ",").replace("\t", ",").split(",")]
        if len(fields) == 1:
            fields = body.split()
        fields = [f for f in fields if f != ""]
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


def _is_number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def read_points(path: str) -> np.ndarray:
    """Read points from a file path, or from standard input when ``path`` is ``-``."""
    if path == "-":
        return parse_points(sys.stdin.read(), "stdin")
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read it ({exc})") from None
    return parse_points(text, path)


def read_spline(path: str):
    """Read a spline JSON from a file path, or from standard input when ``path`` is ``-``."""
    from .spline import Spline

    if path == "-":
        text = sys.stdin.read()
        if not text.lstrip().startswith("{"):
            raise InputError("stdin does not hold a spline JSON object")
        return Spline.from_json(text)
    return Spline.from_json(path)
