"""The whole-solve extension module's C source, assembled from the package's files (standard library only).

Used at run time by :mod:`symspiral.codegen.whole_solve` and at install time by ``setup.py`` (loaded
there by file path, before the package or numpy can be imported), so both compile the same text.
The held files a module is assembled from: the family's generated kernels
(``whole_solve_kernels_<family>.c``), which include the special-function prelude
(``whole_solve_prelude.h``, generated once for every family) and, for a family whose chord is a
quadrature, the quadrature span kernel (``whole_solve_quadrature.h``); the engine
(``whole_solve_engine.c``), which includes the band LU (``numeric/band_lu.h``).  Includes are
expanded in place, so a module's build key covers every line it is compiled from.
"""

from __future__ import annotations

from pathlib import Path

CODEGEN = Path(__file__).resolve().parent
#: the band LU, expanded into the engine where it includes it
BAND_LU = CODEGEN.parent / "numeric" / "band_lu.h"
PRELUDE = CODEGEN / "whole_solve_prelude.h"
QUADRATURE = CODEGEN / "whole_solve_quadrature.h"
_INCLUDE = '#include "band_lu.h"\n'
PRELUDE_INCLUDE = '#include "whole_solve_prelude.h"\n'
QUADRATURE_INCLUDE = '#include "whole_solve_quadrature.h"\n'
#: built-in families whose knot unknowns are curvatures: the engine compiled with ``WS_CURVATURE_KNOTS``
CURVATURE_FAMILIES = ("clothoid",)
#: the held mixed kernels (clothoid and log-spiral spans, ``whole_solve_kernels_mixed.c``): the curvature-knot
#: engine with ``WS_MIXED`` (its radius knots, where no clothoid span touches them, are marked per knot)
MIXED = "mixed"
#: the name of the module built at install time, in the package (``symspiral.codegen._whole_solve_<family>``)
INSTALLED = "_whole_solve_{family}"


def assemble(kernels: str, curvature_knots: bool, prelude: str | None = None, codegen: Path = CODEGEN,
             band_lu: Path = BAND_LU) -> str:
    """Python.h, the kernels (their includes expanded; ``prelude``: the prelude's text, default the
    held file), the engine with the band LU expanded; ``WS_CURVATURE_KNOTS`` for curvature knots."""
    engine = (codegen / "whole_solve_engine.c").read_text()
    if _INCLUDE not in engine:
        raise ValueError("the whole-solve engine source does not include band_lu.h")
    engine = engine.replace(_INCLUDE, band_lu.read_text(), 1)  # expanded: the build key covers the band LU too
    if PRELUDE_INCLUDE in kernels:
        text = prelude if prelude is not None else (codegen / PRELUDE.name).read_text()
        kernels = kernels.replace(PRELUDE_INCLUDE, text, 1)
    if QUADRATURE_INCLUDE in kernels:
        kernels = kernels.replace(QUADRATURE_INCLUDE, (codegen / QUADRATURE.name).read_text(), 1)
    flags = "#define WS_CURVATURE_KNOTS 1\n" if curvature_knots else ""
    return "#define PY_SSIZE_T_CLEAN\n#include <Python.h>\n" + flags + kernels + "\n" + engine


def module_source(family: str, codegen: Path = CODEGEN, band_lu: Path = BAND_LU) -> str:
    """Python.h, the held kernels of the built-in ``family``, the engine with the band LU expanded."""
    kern = (codegen / f"whole_solve_kernels_{family}.c").read_text()
    return assemble(kern, family in CURVATURE_FAMILIES or family == MIXED, codegen=codegen, band_lu=band_lu)


def installed_key(source: str) -> str:
    """The ``build_key`` of a module built at install time from ``source``: its SHA-256, marked."""
    import hashlib  # here: a warm solve of a declared family never asks for it

    return "installed:" + hashlib.sha256(source.encode()).hexdigest()
