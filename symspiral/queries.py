"""The one curve protocol, and the geometry queries every curve class offers as methods.

Every curve — :class:`~symspiral.core.spline.Spline` (its evolute included), the exact associated curves
(involute, offset), :class:`~symspiral.curves.ph.PHCubic` and the PH quintics — answers the same small
interface, :class:`~symspiral.curves.geometry.Curve`: ``position``, ``tangent_angle``, ``curvature``,
``speed`` and ``curve_state`` at the curve's own parameter, its ``knots`` (break points of the parameter),
``length``, ``closed`` and ``draw(pen, tol)``.  The exports (SVG, DXF, OpenDRIVE, fontTools pens) and
the geometry searches use only that interface, never the curve's type.

The mixin below gives the parts every curve shares: unit speed and one ``curve_state`` built from the
single queries (a class with a faster combined evaluation overrides it), ``draw`` and the geometry
queries, each handed to :mod:`symspiral.curves.geometry` or :mod:`symspiral.curves.outline`.  It sits below
``core`` (``Spline`` is one of these curves), so it reaches them through :mod:`symspiral.hooks`, where
``curves/provided.py`` registers them (and the classes' modules stay light). The curve's own parameter is
``s`` (arclength of a spline, of the original for an associated curve, t ∈ [0, 1] of a PH cubic).
"""

from __future__ import annotations

import numpy as np

from symspiral.hooks import provided

__all__ = ["GeometryQueries"]


class GeometryQueries:
    """The shared part of the curve protocol (``knots``, ``speed``, ``curve_state``, ``draw``; a curve without a
    ``closed`` attribute is open) and the
    geometry queries ``derivative``, ``project``, ``bounding_box`` and ``intersections`` as methods."""

    __slots__ = ()

    # ------------------------------------------------------------------ the curve protocol
    @property
    def knots(self) -> np.ndarray:
        """Break points of the parameter (one span between consecutive ones); [0, 1] by default."""
        return np.array([0.0, 1.0])

    def speed(self, s) -> np.ndarray:
        """|dr/ds| at the curve's parameter: 1 for a curve parametrized by its own arclength."""
        return np.ones(np.shape(s))

    def curve_state(self, s):
        """``(points (m, 2), tangent angle (m,), curvature (m,), speed (m,))`` at parameters ``s`` (m,)."""
        s = np.asarray(s, float)
        return self.position(s), self.tangent_angle(s), self.curvature(s), self.speed(s)

    def draw(self, pen, tol: float, *, extrema: bool = False, pieces=None):
        """Draw the curve into a fontTools pen as cubic Béziers within ``tol``:
        :func:`symspiral.curves.outline.draw`."""
        return provided("draw")(self, pen, tol, extrema=extrema, pieces=pieces)

    # ------------------------------------------------------------------ geometry queries
    def derivative(self, s, order: int = 1) -> np.ndarray:
        """d^order position / ds^order (orders 1–3) at the curve's parameter ``s``, shape ``s.shape + (2,)``:
        :func:`symspiral.curves.geometry.derivative`."""
        return provided("derivative")(self, s, order)

    def project(self, q, **options):
        """Global nearest point(s) to ``q``: ``(s, distance)``, :func:`symspiral.curves.geometry.project`."""
        return provided("project")(self, q, **options)

    def bounding_box(self, **options) -> tuple:
        """``(xmin, ymin, xmax, ymax)``, exact: :func:`symspiral.curves.geometry.bounding_box`."""
        return provided("bounding_box")(self, **options)

    def intersections(self, other, **options):
        """Meetings with another curve or a line: :func:`symspiral.curves.geometry.intersections`."""
        return provided("intersections")(self, other, **options)
