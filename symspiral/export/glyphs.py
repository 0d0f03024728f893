"""UFO glyphs: curves drawn into a ``ufoLib2`` glyph, the splines kept in its ``lib`` so they come back exactly.

:func:`to_glyph` draws each curve as one contour (cubic Béziers within ``tol``, :mod:`symspiral.export.pens`)
and stores each :class:`~symspiral.core.spline.Spline` among them as its JSON text (``symspiral.spline/1``,
floats exact) in ``glyph.lib["org.symspiral.splines"]``.  :func:`from_glyph` reads them back with the
strict JSON reader and the field checks of :mod:`symspiral.validate`: a lib entry that is not a valid
spline is refused with a message naming it, and nothing in it is ever evaluated.  :func:`to_glif`
writes one ``.glif`` file's text (fontTools' ``glifLib``).

TrueType quadratics are fontTools' business: draw into ``Cu2QuPen(TTGlyphPen(None), max_err)``
(``fontTools.pens.cu2quPen``); no converter of our own.
"""

from __future__ import annotations

from symspiral.errors import InputError

__all__ = ["LIB_KEY", "to_glyph", "from_glyph", "to_glif"]

#: the glyph lib key holding the splines' JSON texts
LIB_KEY = "org.symspiral.splines"


def _curves(curves) -> list:
    if hasattr(curves, "curve_state"):
        return [curves]
    try:
        out = list(curves)
    except TypeError:
        raise InputError(f"to_glyph takes a curve or a list of curves, not {type(curves).__name__}") from None
    if not out:
        raise InputError("to_glyph needs at least one curve")
    return out


def to_glyph(curves, glyph, tol: float = 0.5, *, extrema: bool = True, pieces=None):
    """Draw ``curves`` (one contour each) into ``glyph`` and keep the splines among them in its lib.

    Parameters
    ----------
    curves : Curve or sequence of Curve
    glyph : ufoLib2.objects.Glyph (anything with ``getPen()`` and a ``lib`` dict)
    tol : float
        Largest distance of the cubics from the curves, in font units; the default, half a unit, is
        what the integer coordinates of a compiled font resolve.
    extrema : bool
        On-curve points at x and y extrema (default True, as font tools expect).
    pieces : optional
        Pieces per span (:func:`symspiral.export.pens.piece_counts`), the same for every curve.

    Returns
    -------
    list of CubicOutline
        What was drawn, one per curve.
    """
    from symspiral.core.spline import Spline
    from symspiral.export.pens import cubic_outline

    items = _curves(curves)
    outlines = [cubic_outline(c, tol, extrema=extrema, pieces=pieces) for c in items]  # all before drawing
    pen = glyph.getPen()
    for o in outlines:
        o.draw(pen)
    texts = [c.to_json() for c in items if isinstance(c, Spline)]
    if texts:
        glyph.lib[LIB_KEY] = list(glyph.lib.get(LIB_KEY, [])) + texts
    return outlines


def from_glyph(glyph) -> list:
    """The splines kept in ``glyph.lib`` by :func:`to_glyph`, exactly (a list; empty when there are none).

    Raises
    ------
    InputError
        The lib entry is not a list of JSON texts of splines (which entry, and why).
    """
    from symspiral.core.spline import Spline
    from symspiral.validate import check_spline, load_json

    lib = getattr(glyph, "lib", None)
    name = getattr(glyph, "name", None) or "glyph"
    if lib is None:
        raise InputError(f"{type(glyph).__name__} has no lib: give a UFO glyph")
    entry = lib.get(LIB_KEY)
    if entry is None:
        return []
    if isinstance(entry, (str, bytes)) or not isinstance(entry, (list, tuple)):
        raise InputError(f"glyph {name!r}: lib[{LIB_KEY!r}] must be a list of spline JSON texts, "
                         f"not {type(entry).__name__}")
    out = []
    for i, text in enumerate(entry):
        where = f"glyph {name!r}: lib[{LIB_KEY!r}][{i}]"
        if not isinstance(text, str):
            raise InputError(f"{where} must be the JSON text of a spline, not {type(text).__name__}")
        try:
            sp = Spline.from_dict(load_json(text, where))
            check_spline(sp)
        except InputError as exc:
            msg = str(exc)
            raise InputError(msg if msg.startswith(where) else f"{where}: {msg}") from None
        out.append(sp)
    return out


def to_glif(curves, tol: float, *, name: str = "spline", extrema: bool = True, pieces=None,
            width: float = 0.0) -> tuple:
    """The ``.glif`` text of one glyph named ``name`` holding ``curves``, and the outlines drawn.

    Needs ``ufoLib2`` and ``fontTools`` (the ``fonts`` extra)."""
    import re

    try:
        from fontTools.ufoLib.glifLib import writeGlyphToString
        from ufoLib2.objects import Glyph
    except ImportError:  # pragma: no cover - the fonts extra
        raise InputError("glif export needs fontTools and ufoLib2: pip install 'symspiral[fonts]'") from None
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.\-]{1,63}", name):
        raise InputError(f"the glyph name must be 1–63 letters, digits or . _ -, not {name!r}")
    glyph = Glyph(name)
    glyph.width = float(width)
    outlines = to_glyph(curves, glyph, tol, extrema=extrema, pieces=pieces)
    return writeGlyphToString(name, glyph, glyph.drawPoints, formatVersion=2), outlines
