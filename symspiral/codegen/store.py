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
            "numeric/band_lu.h", "core/constraints.py")
_SUFFIXES = (".py", ".c", ".h")  # the held C (the whole-solve engine, prelude, quadrature kernel) too


def _source_files() -> list:
    out = []
    for rel in _SOURCES:
        p = os.path.join(_PACKAGE, rel)
        if os.path.isdir(p):  # os.listdir: pathlib's glob costs more than a small solve
            out += sorted(os.path.join(p, f) for f in os.listdir(p) if f.endswith(_SUFFIXES))
        elif os.path.exists(p):
            out.append(p)
    return out


def _sources_digest() -> str:
    """SHA-256 of the source files' names and bytes.  Kept in the cache folder under their stat
    signature (path, size, modification time in ns, inode), in a private file of the user's, so a
    process whose sources are as last hashed reads none of them."""
    files = _source_files()
    try:
        sig = "\n".join(f"{f}\0{st.st_size}\0{st.st_mtime_ns}\0{st.st_ino}" for f in files for st in [os.stat(f)])
    except OSError:
        sig = None
    memo = None
    if sig is not None:
        memo = cache_folder() / f"sources-{sha256(sig.encode()).hexdigest()[:24]}.txt"
        try:
            st = os.lstat(memo) if os.path.lexists(memo) else None
            if st is not None and stat.S_ISREG(st.st_mode) and _private_to_user(st):
                text = memo.read_text(encoding="utf-8")
                if text.startswith(sig + "\n\n"):
                    return text[len(sig) + 2:].strip()
        except (OSError, UnicodeDecodeError):
            pass
    h = sha256()
    for f in files:
        h.update(os.path.basename(f).encode())
        with open(f, "rb") as fh:
            h.update(fh.read())
    digest = h.hexdigest()
    if memo is not None:
        _write_private(memo, sig + "\n\n" + digest + "\n")
    return digest


def _write_private(path: Path, text: str) -> None:
    """Write ``text`` atomically to a file only the user may read and write (ignored if it cannot)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError:
        pass


@functools.lru_cache(maxsize=1)
def fingerprint() -> str:
    """SHA-256 over the package's declaring and generating sources (Python and held C), the compiler
    and the flags."""
    h = sha256()
    h.update(_sources_digest().encode())
    import platform

    cc = find_compiler() or ""
    for part in (_compiler_id(cc) if cc else "", " ".join(CFLAGS), platform.machine(), sys.platform, GENERATOR_VERSION):
        h.update(b"\0" + part.encode())
    return h.hexdigest()


def _recorded(path) -> str:
    """The SHA-256 recorded beside a library when it was built."""
    return Path(str(path) + ".sha256").read_text().strip()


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
            # trusted: its bytes hash to the value recorded beside it, which must be the manifest's
            if not trusted_library(lib["path"]) or _recorded(lib["path"]) != lib["sha256"]:
                return None
        except (OSError, KeyError, TypeError, UnicodeDecodeError):
            return None
    return man


def record(name: str, manifest: dict, libraries) -> None:
    """Write the manifest of kernel ``name`` (atomically), with the hashes of ``libraries``."""
    man = dict(manifest)
    man["libraries"] = [{"path": str(p), "sha256": file_sha256(p)} for p in dict.fromkeys(map(str, libraries))]
    # a read-only cache only costs the next process a derivation
    _write_private(_manifest_path(name), json.dumps(man))
