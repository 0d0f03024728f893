"""Any curve into a fontTools pen: :func:`draw`, :func:`cubic_outline`, :func:`piece_counts`.

The outline is geometry of the curve and lives with the curves (:mod:`symspiral.curves.outline`,
whose notes describe the pieces and their accuracy), so that every curve's ``draw`` method stays
inside its layer; this module keeps the export's names.
"""

from symspiral.curves.outline import CubicOutline, cubic_outline, draw, piece_counts

__all__ = ["CubicOutline", "cubic_outline", "draw", "piece_counts"]
