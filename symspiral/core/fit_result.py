"""The outcome of a fit (:class:`FitResult`), shared by the fit (``fit.py``) and the fit with corners and
straight pieces (``fit_pieces.py``), and the fewest data points a fitted piece takes."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

__all__ = ["FitResult", "MIN_POINTS"]

MIN_POINTS = 4  # a fit needs more data than the few points a single span interpolates


@dataclass(frozen=True, eq=False)
class FitResult:
    """The outcome of :func:`~symspiral.core.fit.fit`.

    Attributes
    ----------
    spline : Spline
        An ordinary :class:`~symspiral.core.spline.Spline` through its knots (a closed contour is
        the open spline whose last knot is its first, with the same tangent and curvature there).
    max_distance, rms_distance : float
        Largest and root-mean-square distance of the data points to the curve (data units).
    n_spans : int
    iterations : int
        Levenberg–Marquardt iterations over all refinement passes.
    distances : ndarray, shape (m,)
        Distance of each data point to its foot point.
    passes : tuple of dict
        Per refinement pass: ``{"pass", "spans", "max_distance", "rms_distance", "action"}``.
    closed : bool
    joins : tuple of (int, str)
        With ``lines=``: each data point where a fitted piece meets a straight one and how: ``"g2"``
        (the line's direction and zero curvature), ``"g1"`` (its direction) or ``"corner"`` (the
        first of these that keeps the piece within tol).
    local_knots : int
        Knots added around the few points a smooth fit left farther than tol (the tails of the noise,
        :func:`symspiral.core.fit_grow.chase`): the curve bends towards them there; 0 when none.
    """

    spline: object
    max_distance: float
    rms_distance: float
    n_spans: int
    iterations: int
    distances: np.ndarray
    passes: tuple = ()
    closed: bool = False
    tol: float = 0.0
    joins: tuple = ()
    local_knots: int = 0

    @functools.cached_property
    def fairness(self) -> dict:
        """:func:`symspiral.core.fairness.fairness` of the fitted spline."""
        from .fairness import fairness

        return fairness(self.spline, closed=self.closed)
