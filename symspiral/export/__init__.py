"""Export: rational and polynomial cubic approximations (:mod:`.rational`), the SVG, DXF and JSON
writers built on them (:mod:`.formats`), OpenDRIVE roads (:mod:`.opendrive`), fontTools pens
(:mod:`.pens`) and UFO glyphs (:mod:`.glyphs`) — all through the one curve protocol."""

from .formats import *  # noqa: F401,F403
from .formats import __all__ as _formats_all
from .glyphs import from_glyph, to_glif, to_glyph
from .opendrive import read_opendrive, to_opendrive
from .pens import cubic_outline, draw, piece_counts

__all__ = list(_formats_all) + ["to_opendrive", "read_opendrive", "to_glyph", "from_glyph", "to_glif", "draw",
                                "cubic_outline", "piece_counts"]
