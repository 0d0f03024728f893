"""Fairness measures (curvature extrema, ∫κ² ds, ∫κ'² ds, curvature jumps): :mod:`symspiral.core.fairness`.

They live in ``core`` because the fit scores its candidates by them; their names are offered here too."""

from __future__ import annotations

from symspiral.core.fairness import (bspline_samples, distances_to_bspline, fairness, fairness_of_samples,
                                     splprep_at_distance)

__all__ = ["fairness", "fairness_of_samples", "splprep_at_distance", "distances_to_bspline", "bspline_samples"]
