"""The whole-solve extension module's C source, assembled from the package's files (standard library only).

Used at run time by :mod:`symspiral.codegen.whole_solve` and at install time by ``setup.py`` (loaded
there by file path, before the package or numpy can be imported), so both compile the same text.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

CODEGEN = Path(__file__).resolve().parent
#: the band LU, expanded into the engine where it includes it
BAND_LU = CODEGEN.parent / "numeric" / "band_lu.h"
_INCLUDE = '#include "band_lu.h"\n'
#: families whose knot unknowns are curvatures: the engine compiled with ``WS_CURVATURE_KNOTS``
CURVATURE_FAMILIES = ("clothoid",)
#: the name of the module built at install time, in the package (``symspiral.codegen._whole_solve_<family>``)
INSTALLED = "_whole_solve_{family}"


def module_source(family: str, codegen: Path = CODEGEN, band_lu: Path = BAND_LU) -> str:
    """Python.h, the held kernels of ``family``, the engine with the band LU expanded."""
    kern = (codegen / f"whole_solve_kernels_{family}.c").read_text()
    engine = (codegen / "whole_solve_engine.c").read_text()
    if _INCLUDE not in engine:
        raise ValueError("the whole-solve engine source does not include band_lu.h")
    engine = engine.replace(_INCLUDE, band_lu.read_text(), 1)  # expanded: the build key covers the band LU too
    flags = "#define WS_CURVATURE_KNOTS 1\n" if family in CURVATURE_FAMILIES else ""
    return "#define PY_SSIZE_T_CLEAN\n#include <Python.h>\n" + flags + kern + "\n" + engine


def installed_key(source: str) -> str:
    """The ``build_key`` of a module built at install time from ``source``: its SHA-256, marked."""
    return "installed:" + hashlib.sha256(source.encode()).hexdigest()
