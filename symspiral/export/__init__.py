"""Export: rational and polynomial cubic approximations (:mod:`.rational`) and the SVG, DXF and JSON
writers built on them (:mod:`.formats`)."""

from .formats import *  # noqa: F401,F403
from .formats import __all__  # noqa: F401
