"""Compile small C sources to shared libraries, cached on disk (no sympy: numeric code uses it too).

The cache folder is ``$SYMSPIRAL_CACHE`` or the user cache folder (``$XDG_CACHE_HOME/symspiral``,
``~/.cache/symspiral``; ``~/Library/Caches/symspiral`` on macOS, ``%LOCALAPPDATA%\\symspiral`` on
Windows).  A library's file name carries a SHA-256 key of its key text (by default the source),
the compiler's identity, the flags and the platform, so a changed source or compiler never loads a
stale build.  Libraries are written atomically (built in a temporary folder, then renamed).
"""

from __future__ import annotations

import functools
import hashlib
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["CFLAGS", "CompilerNotFound", "cache_dir", "compile_library", "find_compiler", "library_key",
           "library_path"]

CFLAGS = ("-O3", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-fno-math-errno")
#: part of the cache key: bump when the generated code changes for the same key text
GENERATOR_VERSION = "4"


class CompilerNotFound(RuntimeError):
    """No working C compiler on this machine (or it failed on the source)."""


def cache_dir() -> Path:
    """Where compiled libraries are cached: ``$SYMSPIRAL_CACHE``, else the user cache folder."""
    env = os.environ.get("SYMSPIRAL_CACHE")
    if env:
        return Path(env).expanduser()
    if sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    elif os.name == "nt":
        base = Path(os.environ.get("LOCALAPPDATA", Path.home() / "AppData" / "Local"))
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "symspiral"


def find_compiler() -> str | None:
    """The C compiler to use: ``$CC``, else the first of cc, gcc, clang on the PATH (None if none).

    Looked up once per value of ``$CC`` and ``$PATH`` (a search of the PATH costs more than a
    small solve)."""
    return _find_compiler(os.environ.get("CC", ""), os.environ.get("PATH", ""))


@functools.lru_cache(maxsize=8)
def _find_compiler(cc_env: str, path: str) -> str | None:
    cands = [cc_env] if cc_env else ["cc", "gcc", "clang"]
    for c in cands:
        if shutil.which(c.split()[0]):
            return c
    return None


@functools.lru_cache(maxsize=8)
def _compiler_id(cc: str) -> str:
    try:
        out = subprocess.run(cc.split() + ["--version"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        out = ""
    return out.splitlines()[0] if out else cc


def _ident(name: str) -> str:
    s = re.sub(r"\W", "_", name)
    return s if s and not s[0].isdigit() else "_" + s


def library_key(text: str, cc: str) -> str:
    """Cache key of a library built by ``cc`` from a source identified by ``text``."""
    parts = [text, _compiler_id(cc), " ".join(CFLAGS), platform.machine(), sys.platform, GENERATOR_VERSION]
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()[:24]


def library_path(stem: str, key: str) -> Path:
    ext = ".dll" if os.name == "nt" else ".so"
    return cache_dir() / f"{_ident(stem)}_{key}{ext}"


def compile_library(code: str, stem: str = "kernel", key_text: str | None = None) -> Path:
    """Compile ``code`` to a shared library in the cache (or find it there); return its path.

    The source is kept beside the library as ``.c``.

    Raises
    ------
    CompilerNotFound
        No compiler, or it rejected the source (the message carries its output).
    """
    cc = find_compiler()
    if cc is None:
        raise CompilerNotFound("no C compiler found (set $CC, or install gcc or clang)")
    target = library_path(stem, library_key(code if key_text is None else key_text, cc))
    if target.exists():
        return target
    folder = target.parent
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        src = Path(tmp) / "kernel.c"
        src.write_text(code)
        lib = Path(tmp) / ("kernel" + target.suffix)
        cmd = cc.split() + list(CFLAGS) + [str(src), "-o", str(lib), "-lm"]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        except (OSError, subprocess.SubprocessError) as exc:
            raise CompilerNotFound(f"C compiler {cc!r} failed to run: {exc}") from exc
        if proc.returncode != 0 or not lib.exists():
            raise CompilerNotFound(f"C compiler {cc!r} failed on the source:\n{proc.stderr[-2000:]}")
        os.replace(src, target.with_suffix(".c"))
        os.replace(lib, target)  # atomic: concurrent processes see the whole file or none
    return target
