"""Compile small C sources to shared libraries, cached on disk (no sympy: numeric code uses it too).

The cache folder is ``$SYMSPIRAL_CACHE`` or the user cache folder (``$XDG_CACHE_HOME/symspiral``,
``~/.cache/symspiral``; ``~/Library/Caches/symspiral`` on macOS, ``%LOCALAPPDATA%\\symspiral`` on
Windows).  A library's file name carries a SHA-256 key of its key text (by default the source),
the compiler's identity, the flags and the platform, so a changed source or compiler never loads a
stale build.  Libraries are written atomically (built in a temporary folder, then renamed).

Trust: the folder is created private to the user (mode 0700); a folder owned by someone else or
writable by group or others is not used (a :class:`CacheWarning`, and a fresh private folder for
this process instead).  Beside each library its SHA-256 is recorded when it is built
(``NAME.so.sha256``); a library is loaded only when it is a regular file of the user's, not
writable by others, whose bytes hash to the recorded value — otherwise it is built again.
"""

from __future__ import annotations

import functools
import os
import re
import stat
import sys
import warnings
from pathlib import Path

# subprocess, tempfile, shutil and platform are imported where they are used: a solve from a warm
# cache runs no compiler, and their imports would be most of a small solve's first-call cost


def _sha256_constructor():
    """SHA-256: the interpreter's built-in module where it has one (hashlib's OpenSSL binding takes
    longer to import than a small solve takes), else hashlib's.  Either computes the same digest."""
    for name in ("_sha256", "_sha2"):  # CPython <= 3.11, >= 3.12
        try:
            return __import__(name).sha256
        except (ImportError, AttributeError):
            continue
    import hashlib

    return hashlib.sha256


sha256 = _sha256_constructor()

__all__ = ["CFLAGS", "CacheWarning", "CompilerNotFound", "cache_dir", "cache_folder", "compile_library",
           "find_compiler", "library_key", "library_path", "trusted_library"]

CFLAGS = ("-O3", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-fno-math-errno")
#: part of the cache key: bump when the generated code changes for the same key text
GENERATOR_VERSION = "4"


class CompilerNotFound(RuntimeError):
    """No working C compiler on this machine (or it failed on the source)."""


class CacheWarning(UserWarning):
    """The kernel cache folder or a library in it is not trusted (it is replaced, not used)."""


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


def _private_to_user(st: os.stat_result) -> bool:
    """Owned by this user and not writable by group or others (always true where uids do not exist)."""
    if not hasattr(os, "getuid"):
        return True
    return st.st_uid == os.getuid() and not (st.st_mode & (stat.S_IWGRP | stat.S_IWOTH))


_FOLDERS: dict[str, Path] = {}


def _fresh_folder() -> Path:
    import atexit
    import shutil
    import tempfile

    tmp = Path(tempfile.mkdtemp(prefix="symspiral-cache-"))  # mode 0700
    atexit.register(shutil.rmtree, tmp, True)
    return tmp


def cache_folder() -> Path:
    """The folder libraries are built in and loaded from: :func:`cache_dir` when it is the user's own
    and private (created with mode 0700 when missing), else a fresh private folder for this process."""
    want = cache_dir()
    key = str(want)
    if key in _FOLDERS:
        return _FOLDERS[key]
    problem = None
    try:
        if not want.exists():
            want.mkdir(parents=True, mode=0o700, exist_ok=True)
            os.chmod(want, 0o700)
        st = os.stat(want)
        if not stat.S_ISDIR(st.st_mode):
            problem = "is not a folder"
        elif not _private_to_user(st):
            problem = ("is owned by another user" if hasattr(os, "getuid") and st.st_uid != os.getuid()
                       else "is writable by group or others")
    except OSError as exc:
        problem = f"cannot be created ({exc.strerror or exc})"
    if problem is None:
        folder = want
    else:
        folder = _fresh_folder()
        warnings.warn(f"kernel cache {want} {problem}: not using it; building in {folder} for this run "
                      f"(make the folder private with chmod 700, or set $SYMSPIRAL_CACHE)", CacheWarning,
                      stacklevel=2)
    _FOLDERS[key] = folder
    return folder


def _digest(path: Path) -> str:
    return sha256(path.read_bytes()).hexdigest()


def _record(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")


def trusted_library(path: str | os.PathLike) -> bool:
    """Whether ``path`` may be loaded: a regular file of this user's, not writable by others, whose
    SHA-256 is the one recorded when it was built (``path.sha256``, equally private)."""
    path = Path(path)
    try:
        for p in (path, _record(path)):
            st = os.lstat(p)
            if not stat.S_ISREG(st.st_mode) or not _private_to_user(st):
                return False
        return _record(path).read_text().strip() == _digest(path)
    except (OSError, UnicodeDecodeError):
        return False


def find_compiler() -> str | None:
    """The C compiler to use: ``$CC``, else the first of cc, gcc, clang on the PATH (None if none).

    Looked up once per value of ``$CC`` and ``$PATH`` (a search of the PATH costs more than a
    small solve)."""
    return _find_compiler(os.environ.get("CC", ""), os.environ.get("PATH", ""))


def _which(name: str, path: str) -> str | None:
    """``shutil.which`` for an executable name (or a path), without importing shutil."""
    if os.sep in name or (os.altsep and os.altsep in name):
        return name if os.path.isfile(name) and os.access(name, os.X_OK) else None
    exts = os.environ.get("PATHEXT", ".EXE").split(os.pathsep) if os.name == "nt" else [""]
    for folder in path.split(os.pathsep):
        for ext in exts:
            cand = os.path.join(folder or ".", name + ext)
            if os.path.isfile(cand) and os.access(cand, os.X_OK):
                return cand
    return None


@functools.lru_cache(maxsize=8)
def _find_compiler(cc_env: str, path: str) -> str | None:
    cands = [cc_env] if cc_env else ["cc", "gcc", "clang"]
    for c in cands:
        if _which(c.split()[0], path):
            return c
    return None


@functools.lru_cache(maxsize=8)
def _compiler_id(cc: str) -> str:
    """The first line of ``cc --version``.  Kept in the cache folder under the compiler executable's
    resolved path, size and modification time (a private file of the user's, read only if so), so a
    process that only loads cached kernels runs no compiler at all."""
    exe = _which(cc.split()[0], os.environ.get("PATH", ""))
    memo = None
    if exe is not None:
        try:
            real = os.path.realpath(exe)
            st = os.stat(real)
            sig = "\0".join([cc, real, str(st.st_size), str(st.st_mtime_ns)])
            memo = cache_folder() / f"compiler-{sha256(sig.encode()).hexdigest()[:24]}.txt"
            mst = os.lstat(memo) if os.path.lexists(memo) else None
            if mst is not None and stat.S_ISREG(mst.st_mode) and _private_to_user(mst):
                text = memo.read_text(encoding="utf-8")
                if text.startswith(sig + "\n"):
                    return text[len(sig) + 1:].rstrip("\n") or cc
        except (OSError, UnicodeDecodeError):
            memo = None
    import subprocess

    try:
        out = subprocess.run(cc.split() + ["--version"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        out = ""
    ident = out.splitlines()[0] if out else cc
    if memo is not None and out:
        try:
            tmp = memo.with_suffix(f".tmp{os.getpid()}")
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(sig + "\n" + ident + "\n")
            os.replace(tmp, memo)
        except OSError:
            pass
    return ident


def _ident(name: str) -> str:
    s = re.sub(r"\W", "_", name)
    return s if s and not s[0].isdigit() else "_" + s


def library_key(text: str, cc: str) -> str:
    """Cache key of a library built by ``cc`` from a source identified by ``text``."""
    import platform

    parts = [text, _compiler_id(cc), " ".join(CFLAGS), platform.machine(), sys.platform, GENERATOR_VERSION]
    return sha256("\0".join(parts).encode()).hexdigest()[:24]


def library_path(stem: str, key: str) -> Path:
    """Path of the library ``stem`` of cache key ``key`` in :func:`cache_folder`."""
    ext = ".dll" if os.name == "nt" else ".so"
    return cache_folder() / f"{_ident(stem)}_{key}{ext}"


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
    if trusted_library(target):
        return target
    if os.path.lexists(target) and os.path.lexists(_record(target)):
        warnings.warn(f"kernel library {target} is not the one recorded when it was built (its hash or "
                      f"permissions changed): building it again", CacheWarning, stacklevel=2)
    import subprocess
    import tempfile

    folder = target.parent
    with tempfile.TemporaryDirectory(dir=folder) as tmp:
        src = Path(tmp) / "kernel.c"
        src.write_text(code)
        lib = Path(tmp) / ("kernel" + target.suffix)
        # relative names, run in the build folder: the same source gives the same bytes
        cmd = cc.split() + list(CFLAGS) + [src.name, "-o", lib.name, "-lm"]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp)
        except (OSError, subprocess.SubprocessError) as exc:
            raise CompilerNotFound(f"C compiler {cc!r} failed to run: {exc}") from exc
        if proc.returncode != 0 or not lib.exists():
            raise CompilerNotFound(f"C compiler {cc!r} failed on the source:\n{proc.stderr[-2000:]}")
        os.chmod(lib, 0o700)
        record = Path(tmp) / "kernel.sha256"
        record.write_text(_digest(lib) + "\n")
        os.replace(src, target.with_suffix(".c"))
        os.replace(record, _record(target))
        os.replace(lib, target)  # atomic: concurrent processes see the whole file or none
    return target
