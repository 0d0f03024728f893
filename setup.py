"""Build the compiled whole solve at install time, when a C compiler is there (metadata: pyproject.toml).

The extensions ``symspiral.codegen._whole_solve_<family>`` (log spiral, clothoid, and the mixed module of
``kind="auto"`` on data that inflect) are compiled from the committed generated C
(the held kernels, the engine, the band LU: ``symspiral/codegen/_ws_source.py`` assembles them as the
package does at run time).  Without a compiler, or if the build fails, the install goes on without it
and the package builds the module at first use instead (or takes the numpy path, with its warning).
"""

import importlib.util
import os
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent
_spec = importlib.util.spec_from_file_location("_ws_source", HERE / "symspiral" / "codegen" / "_ws_source.py")
ws = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ws)

FAMILIES = ("logspiral", "clothoid", "mixed")
# as the first-use build (symspiral.codegen.whole_solve.EXT_CFLAGS): ISO C99, no contraction into
# fused multiply-adds, so the module rounds like the numpy path
UNIX_FLAGS = ["-std=c99", "-ffp-contract=off", "-fno-math-errno"]


class OptionalBuildExt(build_ext):
    """build_ext that writes each module's source first and never fails the install."""

    def run(self):
        try:
            super().run()
        except Exception as exc:  # noqa: BLE001  (no compiler, no Python headers, ...)
            self._skip("all", exc)

    def build_extension(self, ext):
        family = ext.name.rsplit("_", 1)[-1]
        try:
            src = ws.module_source(family)
            tmp = Path(self.build_temp) / f"whole_solve_{family}.c"
            tmp.parent.mkdir(parents=True, exist_ok=True)
            tmp.write_text(src)
            ext.sources = [str(tmp)]
            short = ext.name.rsplit(".", 1)[-1]
            ext.define_macros = [("WS_BUILD_KEY", f'"{ws.installed_key(src)}"'),
                                 ("WS_MODULE_NAME_STR", f'"{ext.name}"'), ("WS_INIT_FUNC", f"PyInit_{short}")]
            if self.compiler.compiler_type == "unix":
                ext.extra_compile_args = UNIX_FLAGS
            super().build_extension(ext)
        except Exception as exc:  # noqa: BLE001
            self._skip(ext.name, exc)

    def _skip(self, what, exc):
        msg = (f"symspiral: the compiled whole solve ({what}) was not built at install time ({exc}); "
               "it is built at first use where a C compiler is present, else the numpy path is used")
        print(msg, file=sys.stderr)


ext_modules = [] if os.environ.get("SYMSPIRAL_NO_EXTENSION") else [
    Extension(f"symspiral.codegen.{ws.INSTALLED.format(family=f)}", sources=["symspiral/codegen/whole_solve_engine.c"],
              libraries=["m"] if os.name != "nt" else [])
    for f in FAMILIES]

setup(ext_modules=ext_modules, cmdclass={"build_ext": OptionalBuildExt})
