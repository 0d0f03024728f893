"""The shared part of the curve protocol, :class:`GeometryQueries`: :mod:`symspiral.queries` (below ``core``, as
:class:`~symspiral.core.spline.Spline` is one of the curves); its name is offered here too."""

from __future__ import annotations

from symspiral.queries import GeometryQueries

__all__ = ["GeometryQueries"]
