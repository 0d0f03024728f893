"""Interactive editors for PH cubics, PH quintic Hermite interpolants and spiral splines.

* Browser widgets (anywidget; JupyterLab, Notebook 7, VS Code): :class:`PHCubicWidget`,
  :class:`SplineWidget`, :class:`PHQuinticWidget` in :mod:`symspiral.editors.widgets`.  The kernel
  solves; the browser draws.
* matplotlib editors (:mod:`symspiral.editors.mpl`: :class:`PHEditor`, :class:`SplineEditor`,
  :class:`PHQuinticEditor`) for scripts with a desktop back end (Qt, Tk), where there is no browser.

Names are imported on first use, so importing this package needs neither anywidget nor matplotlib.
"""

from __future__ import annotations

import importlib

_WHERE = {"PHEditor": "mpl", "SplineEditor": "mpl", "PHQuinticEditor": "mpl",
          "PHCubicWidget": "widgets", "SplineWidget": "widgets", "PHQuinticWidget": "widgets"}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module 'symspiral.editors' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"symspiral.editors.{mod}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_WHERE))
