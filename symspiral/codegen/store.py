"""A record of the kernels built on this machine, so a warm solve needs no sympy (and no derivation).

A compiled kernel's library is cached under a key of its *expressions* (:mod:`symspiral.codegen.
c_backend`), which takes sympy to compute.  This store adds, for each kernel the package declares
itself (its families and built-in constraint kinds), a small JSON manifest naming the library,
its entry point, argument names and output shapes, and the SHA-256 of the library file.  The
manifest's own name carries a fingerprint of the package's declaring and generating source files
(families, symbolic, codegen, special functions, constraints), the compiler and the platform, so
any change there makes the manifest unreachable and the kernels are derived afresh.

The manifest is plain data: it is parsed as JSON and never executed.  A library whose file no
longer has the recorded hash is not loaded (the kernel is rebuilt instead).
"""

from __future__ import annotations

import functools
import json
import os
import stat
import sys
from pathlib import Path

from ..numeric.cbuild import (sha256, CFLAGS, GENERATOR_VERSION, _compiler_id, _ident, _private_to_user, cache_folder,
                              find_compiler, trusted_library)

__all__ = ["fingerprint", "lookup", "record", "file_sha256", "package_declared"]

_PACKAGE = Path(__file__).resolve().parent.parent
_SOURCES = ("families", "symbolic", "codegen", "special", "numeric/special.py", "numeric/cbuild.py",
            "core/constraints.py")


@functools.lru_cache(maxsize=1)
def fingerprint() -> str:
    """SHA-256 over the package's declaring and generating sources, the compiler and the flags."""
    h = sha256()
    for rel in _SOURCES:
        p = _PACKAGE / rel
        files = sorted(p.glob("*.py")) if p.is_dir() else [p] if p.exists() else []
        for f in files:
            h.update(f.name.encode())
            h.update(f.read_bytes())
    import platform

    cc = find_compiler() or ""
    for part in (_compiler_id(cc) if cc else "", " ".join(CFLAGS), platform.machine(), sys.platform, GENERATOR_VERSION):
        h.update(b"\0" + part.encode())
    return h.hexdigest()


def file_sha256(path) -> str:
    return sha256(Path(path).read_bytes()).hexdigest()


def _manifest_path(name: str) -> Path:
    return cache_folder() / f"manifest-{fingerprint()[:20]}-{_ident(name)}.json"


def package_declared(func) -> bool:
    """Whether a declaration function is the package's own (so the fingerprint covers it)."""
    mod = getattr(func, "__module__", "") or ""
    return mod.startswith("symspiral.")


def lookup(name: str) -> dict | None:
    """The manifest recorded for kernel ``name`` under the current fingerprint, with every library
    it names present and unchanged; else None."""
    try:
        path = _manifest_path(name)
        st = os.lstat(path) if os.path.lexists(path) else None
        if st is None or not stat.S_ISREG(st.st_mode) or not _private_to_user(st):
            return None  # missing, or not a private file of this user's: not trusted
        man = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(man, dict):
        return None
    for lib in man.get("libraries", []):
        try:
            if not trusted_library(lib["path"]) or file_sha256(lib["path"]) != lib["sha256"]:
                return None
        except (OSError, KeyError, TypeError):
            return None
    return man


def record(name: str, manifest: dict, libraries) -> None:
    """Write the manifest of kernel ``name`` (atomically), with the hashes of ``libraries``."""
    man = dict(manifest)
    man["libraries"] = [{"path": str(p), "sha256": file_sha256(p)} for p in dict.fromkeys(map(str, libraries))]
    path = _manifest_path(name)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(json.dumps(man))
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only cache only costs the next process a derivation
