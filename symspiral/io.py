"""Reading data points: CSV (x,y per line, optional header, # comments) or JSON ``{"points": [...]}``.

Input is read as UTF-8 (a byte-order mark is skipped), JSON strictly (numbers must be numbers), and
at most :data:`MAX_INPUT_BYTES` bytes; anything else is an :class:`~symspiral.errors.InputError`.
"""

from __future__ import annotations

import json
import sys

import numpy as np

from .errors import InputError

__all__ = ["read_points", "parse_points", "read_spline", "read_text", "MAX_INPUT_BYTES"]

#: largest input file read (bytes)
MAX_INPUT_BYTES = 1 << 28


def read_text(path: str, name: str | None = None) -> str:
    """The UTF-8 text of the file ``path`` (``-``: standard input), byte-order mark removed."""
    import os
    import stat

    name = name or ("stdin" if path == "-" else path)
    try:
        if path == "-":
            data = sys.stdin.buffer.read(MAX_INPUT_BYTES + 1)
        else:
            with open(path, "rb") as fh:
                if stat.S_ISDIR(os.fstat(fh.fileno()).st_mode):
                    raise InputError(f"{name}: is a folder, not a file")
                data = fh.read(MAX_INPUT_BYTES + 1)
    except FileNotFoundError:
        raise InputError(f"cannot read {name}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{name}: is a folder, not a file") from None
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read {name}: {getattr(exc, 'strerror', None) or exc}") from None
    if len(data) > MAX_INPUT_BYTES:
        raise InputError(f"{name}: larger than {MAX_INPUT_BYTES >> 20} MiB")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{name}: not UTF-8 text (undecodable byte at offset {exc.start}); "
                         f"is it a binary file?") from None
    if "\x00" in text:
        raise InputError(f"{name}: holds NUL bytes; is it a binary file?")
    return text.lstrip("\ufeff")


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
    return parse_points(read_text(path), "stdin" if path == "-" else path)


def read_spline(path: str):
    """Read a spline JSON from a file path, or from standard input when ``path`` is ``-``; it must
    describe a curve (:func:`symspiral.validate.check_spline`)."""
    from .spline import Spline
    from .validate import check_spline, load_json

    name = "stdin" if path == "-" else path
    text = read_text(path)
    spline = Spline.from_dict(load_json(text, name))
    check_spline(spline)
    return spline
