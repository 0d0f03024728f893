"""The geometry queries every curve class offers as methods, one definition for all of them.

:class:`~symspiral.core.spline.Spline`, the exact associated curves and :class:`~symspiral.curves.ph.PHCubic`
take this mixin; each method hands the curve to :mod:`symspiral.curves.geometry` (imported when first
called, so the classes' modules stay light).  The curve's own parameter is ``s`` (arclength of a spline,
of the original for an associated curve, t ∈ [0, 1] of a PH cubic).
"""

from __future__ import annotations

import numpy as np

__all__ = ["GeometryQueries"]


class GeometryQueries:
    """``derivative``, ``project``, ``bounding_box`` and ``intersections`` as methods."""

    __slots__ = ()

    def derivative(self, s, order: int = 1) -> np.ndarray:
        """d^order position / ds^order (orders 1–3) at the curve's parameter ``s``, shape ``s.shape + (2,)``:
        :func:`symspiral.curves.geometry.derivative`."""
        from symspiral.curves.geometry import derivative

        return derivative(self, s, order)

    def project(self, q, **options):
        """Global nearest point(s) to ``q``: ``(s, distance)``, :func:`symspiral.curves.geometry.project`."""
        from symspiral.curves.geometry import project

        return project(self, q, **options)

    def bounding_box(self, **options) -> tuple:
        """``(xmin, ymin, xmax, ymax)``, exact: :func:`symspiral.curves.geometry.bounding_box`."""
        from symspiral.curves.geometry import bounding_box

        return bounding_box(self, **options)

    def intersections(self, other, **options):
        """Meetings with another curve or a line: :func:`symspiral.curves.geometry.intersections`."""
        from symspiral.curves.geometry import intersections

        return intersections(self, other, **options)
