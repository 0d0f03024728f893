"""Example data shipped with the package: ``points("spiral")`` and the papers' point sets.

The files live in ``symspiral/examples/data`` (package data), so they are there after any install,
whatever the working folder:

* ``"spiral"``: ten points of a log spiral turning about 2.5 times (``examples/spiral.csv``);
* ``"kuroda_fig2"``, ``"kuroda_fig3"``, ``"kuroda_fig5"``: the point sets of Kuroda, Kuragano and
  Kubo (1998), Figs. 2 (and 4), 3 and 5, with a note saying what each was chosen to show (the
  same records as ``POINT_SETS`` of ``paper_figures/figures.py``);
* :func:`spiro_path` ``(0 … 5)``: libspiro's six test paths (its ``tests/call-test.c``) as Spiro
  point lists ``(x, y, type)`` for :func:`symspiral.from_spiro`.

``python -m symspiral.examples NAME`` prints a set as CSV (``x,y`` header), e.g. to feed
``symspiral solve -``.
"""

from __future__ import annotations

import json
from importlib import resources

import numpy as np

from ..errors import InputError

__all__ = ["names", "points", "note", "path", "csv_text", "spiro_path", "spiro_note"]

_FILES = {"spiral": "spiral.csv", "kuroda_fig2": "kuroda_fig2.json", "kuroda_fig3": "kuroda_fig3.json",
          "kuroda_fig5": "kuroda_fig5.json"}


def names() -> list[str]:
    """The names of the example point sets."""
    return list(_FILES)


def path(name: str):
    """The packaged file of example ``name`` (a ``pathlib``-like resource path)."""
    if name not in _FILES:
        raise InputError(f"no example {name!r}: the examples are {', '.join(_FILES)}")
    return resources.files(__name__).joinpath("data", _FILES[name])


def _record(name: str) -> dict:
    text = path(name).read_text(encoding="utf-8")
    if _FILES[name].endswith(".json"):
        return json.loads(text)
    from ..io import parse_points

    return {"points": parse_points(text, _FILES[name]).tolist(), "note": ""}


def points(name: str = "spiral") -> np.ndarray:
    """The data points of example ``name``, shape (n+1, 2).

    Examples
    --------
    >>> points("spiral").shape
    (10, 2)
    """
    return np.asarray(_record(name)["points"], float)


def note(name: str) -> str:
    """What the point set was chosen to show (empty for ``"spiral"``)."""
    return str(_record(name).get("note", ""))


def csv_text(name: str) -> str:
    """Example ``name`` as CSV text with an ``x,y`` header (full float precision)."""
    return "x,y\n" + "".join(f"{x!r},{y!r}\n" for x, y in points(name).tolist())


def _spiro_paths() -> dict:
    text = resources.files(__name__).joinpath("data", "spiro_paths.json").read_text(encoding="utf-8")
    return json.loads(text)["paths"]


def spiro_path(k: int) -> list:
    """libspiro's test path ``k`` (0 … 5) as a Spiro point list of ``(x, y, type)`` tuples.

    Examples
    --------
    >>> spiro_path(4)[:2]
    [(-100, 0, 'o'), (0, 100, 'o')]
    """
    paths = _spiro_paths()
    if str(k) not in paths:
        raise InputError(f"no Spiro test path {k!r}: they are {', '.join(paths)}")
    return [(x, y, t) for x, y, t in paths[str(k)]["points"]]


def spiro_note(k: int) -> str:
    """What libspiro's test path ``k`` is (closed or open, its point types)."""
    spiro_path(k)
    return str(_spiro_paths()[str(k)]["note"])
