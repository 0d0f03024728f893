"""Export a spiral spline (or an exact associated curve) for drawing and CAD.

* **SVG** — one ``<path>`` of *polynomial* cubic Béziers within the tolerance
  (:func:`symspiral.export.rational.cubic_approximation`); SVG has no rational curves.
* **DXF** — one ``SPLINE`` entity per curve, a *rational* cubic B-spline (NURBS) written by
  ``ezdxf``: the rational cubic Bézier pieces of :func:`symspiral.export.rational.rational_approximation`
  joined with triple interior knots (C0 in the knot vector, G1/G2 in the geometry), the knot values
  the source's parameter (arclength for a spline) at the piece ends.  A closed contour is one
  entity with the closed flag (its last control point its first); a straight span is a piece
  whose control points lie on the segment (weights 1), a corner a join where the tangent jumps.
* **JSON** — the spline itself (``"format": "symspiral.spline/1"``), exact.
* **xodr** — OpenDRIVE: the spline as a road's reference line (:mod:`.opendrive`).
* **glif** — one UFO glyph: the curve as cubics within the tolerance, the spline kept in its lib
  (:mod:`.glyphs`; needs the ``fonts`` extra).

Every format reaches the curve only through the curve protocol (:class:`~symspiral.curves.geometry.Curve`).

Every approximate format reports what it achieved: the functions return the text and the
:class:`~symspiral.export.rational.BezierApproximation` (max distance and radius deviation, measured
densely).  Kuroda et al. (1998) motivate it: CAD takes rational curves of degree ≤ 3.
"""

from __future__ import annotations

import io
from typing import Tuple

import numpy as np

from symspiral.errors import InputError
from symspiral.export.rational import BezierApproximation, cubic_approximation, rational_approximation

__all__ = ["to_svg", "to_dxf", "to_json", "export", "FORMATS"]

FORMATS = ("svg", "dxf", "json", "xodr", "glif")


def _num(x: float) -> str:
    return repr(float(x))


def to_svg(curve, tol: float = 1e-6, *, stroke: str = "black", points: bool = True) -> Tuple[str, BezierApproximation]:
    """SVG text of ``curve`` as polynomial cubics within ``tol``, and the approximation used.

    The path is in the curve's own coordinates (y up) inside a ``scale(1,-1)`` group; the data
    points of a spline are drawn as small circles when ``points`` is true.  A straight span is an
    ``L`` segment; a closed curve is one path closed by ``Z``.
    """
    import re

    if not isinstance(stroke, str) or not re.fullmatch(r"#?[A-Za-z0-9]{1,32}", stroke):
        raise InputError(f"stroke must be a colour name or #hex (letters and digits), not {stroke!r}")
    approx = cubic_approximation(curve, tol)
    cp = approx.control_points
    d = [f"M {_num(cp[0, 0])} {_num(cp[0, 1])}"]
    for j, piece in enumerate(approx.pieces):
        if piece.line:  # a straight span: one line segment
            d.append(f"L {_num(cp[3 * j + 3, 0])} {_num(cp[3 * j + 3, 1])}")
            continue
        c = cp[3 * j + 1 : 3 * j + 4]
        d.append("C " + " ".join(f"{_num(x)} {_num(y)}" for x, y in c))
    if approx.closed:
        d.append("Z")
    lo, hi = cp.min(axis=0), cp.max(axis=0)
    size = float(max(hi - lo)) or 1.0
    pad = 0.05 * size
    vb = (lo[0] - pad, -hi[1] - pad, hi[0] - lo[0] + 2 * pad, hi[1] - lo[1] + 2 * pad)
    dots = ""
    pts = getattr(curve, "points", None)
    if points and pts is not None:
        r = 0.006 * size
        dots = "".join(
            f'<circle cx="{_num(x)}" cy="{_num(y)}" r="{r:.6g}" fill="white" stroke="{stroke}" '
            f'stroke-width="1" vector-effect="non-scaling-stroke"/>' for x, y in np.asarray(pts)
        )
    text = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="{" ".join(f"{v:.9g}" for v in vb)}" '
        'width="800" height="' + f"{800 * vb[3] / vb[2]:.0f}" + '">\n'
        f"<desc>symspiral: {len(approx.pieces)} cubic Bezier pieces, max deviation "
        f"{approx.max_deviation:.3g} (tol {tol:g}), max radius deviation {approx.max_radius_deviation:.3g}</desc>\n"
        '<g transform="scale(1,-1)">\n'
        f'<path d="{" ".join(d)}" fill="none" stroke="{stroke}" stroke-width="1.5" '
        'vector-effect="non-scaling-stroke"/>\n'
        f"{dots}\n</g>\n</svg>\n"
    )
    return text, approx


def dxf_document(curve, tol: float = 1e-6, *, layer: str = "SPIRAL"):
    """An ``ezdxf`` document holding ``curve`` as one rational cubic SPLINE entity, and the approximation."""
    try:
        import ezdxf
    except ImportError:  # pragma: no cover - ezdxf is in the test/all extras
        raise InputError("DXF export needs the ezdxf package: pip install ezdxf") from None
    approx = rational_approximation(curve, tol)
    cp = approx.control_points
    u = approx.breaks
    knots = [u[0]] * 4 + [x for x in u[1:-1] for _ in range(3)] + [u[-1]] * 4
    doc = ezdxf.new("R2010")
    doc.layers.add(layer)
    msp = doc.modelspace()
    entity = msp.add_rational_spline([(float(x), float(y), 0.0) for x, y in cp],
                                     [float(w) for w in approx.weights], degree=3,
                                     knots=[float(k) for k in knots], dxfattribs={"layer": layer})
    if approx.closed:  # a closed contour: the end control point is the start one, flagged closed
        entity.closed = True
    return doc, approx


def to_dxf(curve, tol: float = 1e-6) -> Tuple[str, BezierApproximation]:
    """DXF (R2010) text of ``curve`` as a rational cubic SPLINE within ``tol``, and the approximation."""
    doc, approx = dxf_document(curve, tol)
    buf = io.StringIO()
    doc.write(buf)
    return buf.getvalue(), approx


def to_json(spline) -> str:
    """The spline's own JSON (exact; ``symspiral.spline/1``)."""
    if not hasattr(spline, "to_json"):
        raise InputError("JSON export writes a Spline; approximate an associated curve first (.approximate(tol))")
    return spline.to_json(indent=1)


def export(curve, fmt: str, tol: float | None = None, *, name: str | None = None):
    """Text of ``curve`` in ``fmt`` and what the writer reports.

    ``svg``, ``dxf``: the :class:`~symspiral.export.rational.BezierApproximation` (``tol`` default 1e-6);
    ``json``: None; ``xodr``: the :class:`~symspiral.export.opendrive.RoadReport` (``tol`` default 1e-6 of
    the length; ``name`` the road's); ``glif``: the :class:`~symspiral.export.pens.CubicOutline` (``tol``
    default 0.5, half a font unit; ``name`` the glyph's).
    """
    from symspiral.validate import real

    if fmt not in FORMATS:
        raise InputError(f"format must be one of {', '.join(FORMATS)}, not {fmt!r}")
    if tol is not None and not 0 < real(tol, "tol") < float("inf"):
        raise InputError(f"tol must be a positive distance, not {tol!r}")
    if fmt == "svg":
        return to_svg(curve, 1e-6 if tol is None else tol)
    if fmt == "dxf":
        return to_dxf(curve, 1e-6 if tol is None else tol)
    if fmt == "json":
        return to_json(curve), None
    if fmt == "xodr":
        from .opendrive import to_opendrive

        return to_opendrive(curve, tol, **({"name": name} if name else {}))
    from .glyphs import to_glif

    text, outlines = to_glif(curve, 0.5 if tol is None else tol, **({"name": name} if name else {}))
    return text, outlines[0]
