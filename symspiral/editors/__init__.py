"""Interactive editors for PH cubics, PH quintic Hermite interpolants and spiral splines.

* Browser widgets (anywidget; JupyterLab, Notebook 7, VS Code): :class:`PHCubicWidget`,
  :class:`SplineWidget`, :class:`PHQuinticWidget` in :mod:`symspiral.editors.widgets`.  The kernel
  solves; the browser draws.
* matplotlib editors (:mod:`symspiral.editors.mpl`: :class:`PHEditor`, :class:`SplineEditor`,
  :class:`PHQuinticEditor`) for scripts with a desktop back end (Qt, Tk), where there is no browser.

Names are imported on first use, so importing this package needs neither anywidget nor matplotlib.
"""

from __future__ import annotations

from ..lazy import lazy_exports

_WHERE = {"PHEditor": "mpl", "SplineEditor": "mpl", "PHQuinticEditor": "mpl",
          "PHCubicWidget": "widgets", "SplineWidget": "widgets", "PHQuinticWidget": "widgets"}

__all__ = sorted(_WHERE)
__getattr__, __dir__ = lazy_exports(__name__, _WHERE, globals())
