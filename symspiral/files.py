"""Reading text files within a size bound, and writing files atomically (standard library only): shared by
:mod:`symspiral.io`, :class:`~symspiral.core.spline.Spline`'s JSON, the command line and the code generator
(:func:`symspiral.codegen.c_backend.write_standalone`), which sit below ``io``.

Every file is first written to a temporary file in its own folder and renamed over the target once
complete.  :class:`Outputs` does this for all the files of one run together: none is renamed until
all are written, so a run that fails half-way leaves no file behind.  The temporary files pending
are listed in :data:`_PENDING`; :func:`remove_on_sigterm` makes a SIGTERM remove them too.
"""

from __future__ import annotations

import contextlib
import os
import stat
import sys
import tempfile
from collections.abc import Iterator

from .errors import InputError

__all__ = ["write_atomic", "Outputs", "remove_on_sigterm", "printable", "read_text", "MAX_INPUT_BYTES"]

#: temporary files written but not yet renamed into place (removed on failure and on SIGTERM)
_PENDING: set = set()


def printable(name) -> str:
    """A file name (or any text from outside) safe to print on a terminal: control characters,
    escape sequences among them, appear escaped (``\\x1b``), never raw."""
    text = os.fsdecode(name) if isinstance(name, bytes) else str(name)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] if c not in "'\"" else c for c in text)


def _target(given: str):
    """``(real path, stat or None)`` of a file to replace; InputError when it cannot be written."""
    shown = printable(given)
    try:
        real = os.path.realpath(given)  # through every symbolic link, to the file to replace
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot write {shown}: {exc}") from None
    if os.path.islink(real):  # a link loop: realpath stopped on a link
        raise InputError(f"cannot write {shown}: its symbolic links form a loop")
    try:
        st = os.stat(real)
    except FileNotFoundError:
        st = None
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot write {shown}: {getattr(exc, 'strerror', None) or exc}") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise InputError(f"cannot write {shown}: it is a folder; give a file name")
        if not stat.S_ISREG(st.st_mode):
            what = ("a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device" if stat.S_ISCHR(st.st_mode)
                    or stat.S_ISBLK(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
            raise InputError(f"cannot write {shown}: it is {what}, not a regular file; give a file name")
    return real, st


def _discard(tmp: str) -> None:
    """Remove the temporary file ``tmp`` (if it is still there) and forget it."""
    _PENDING.discard(tmp)
    try:
        os.unlink(tmp)
    except OSError:
        pass


@contextlib.contextmanager
def _discarded_on_failure(tmp: str, shown: str) -> Iterator[None]:
    """Remove the temporary file ``tmp`` when the block fails (any exception, KeyboardInterrupt too);
    an OSError becomes an InputError naming the file the user gave (``shown``)."""
    try:
        yield
    except OSError as exc:
        _discard(tmp)
        raise InputError(f"cannot write {shown}: {exc.strerror or exc}") from None
    except BaseException:
        _discard(tmp)
        raise


def _stage(path, data: str | bytes) -> tuple[str, str, str]:
    """Write ``data`` to a new temporary file next to ``path``'s target; ``(tmp, real, shown)``."""
    given = os.fspath(path)
    if isinstance(given, bytes):
        given = os.fsdecode(given)
    real, st = _target(given)
    shown = printable(given)
    mode = "wb" if isinstance(data, bytes) else "w"
    try:
        fd, tmp = tempfile.mkstemp(dir=os.path.dirname(real), prefix=".tmp-", suffix=os.path.basename(real))
    except OSError as exc:
        raise InputError(f"cannot write {shown}: {exc.strerror or exc} (does the folder exist?)") from None
    _PENDING.add(tmp)
    with _discarded_on_failure(tmp, shown):
        with os.fdopen(fd, mode, **({} if mode == "wb" else {"encoding": "utf-8"})) as fh:
            fh.write(data)
        if st is not None:
            perm = stat.S_IMODE(st.st_mode)
        else:
            umask = os.umask(0)
            os.umask(umask)
            perm = 0o666 & ~umask  # mkstemp makes 0600; a new file gets the usual mode
        os.chmod(tmp, perm)
    return tmp, real, shown


def _install(tmp: str, real: str, shown: str) -> None:
    """Rename the temporary file ``tmp`` over ``real``."""
    with _discarded_on_failure(tmp, shown):
        os.replace(tmp, real)
    _PENDING.discard(tmp)


def write_atomic(path: str | os.PathLike, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder (no half-written file).

    A symbolic link is written through: the file it points to is replaced (atomically, in its own
    folder) and the link stays.  An existing file keeps its permission bits; a new one gets the
    usual mode (0666 less the umask).  A FIFO, device, socket or folder is refused with an
    InputError, never replaced.
    """
    _install(*_stage(path, data))


class Outputs:
    """The output files of one run, written all or none.

    :meth:`add` writes each file's data to a temporary file in the target's folder; leaving the
    ``with`` block normally renames them all into place, leaving it by an exception (or SIGTERM,
    see :func:`remove_on_sigterm`) removes them, so that a failed run leaves no file behind.

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> with Outputs() as out:
    ...     out.add(os.path.join(d, "a.txt"), "one")
    >>> open(os.path.join(d, "a.txt")).read()
    'one'
    """

    def __init__(self) -> None:
        self._staged: list[tuple[str, str, str]] = []

    def add(self, path: str | os.PathLike, data: str | bytes) -> None:
        """Write ``data`` for ``path`` (to a temporary file until the block ends)."""
        self._staged.append(_stage(path, data))

    def __enter__(self) -> "Outputs":
        return self

    def __exit__(self, kind, exc, tb) -> None:
        staged, self._staged = self._staged, []
        if kind is not None:
            for tmp, _, _ in staged:
                _discard(tmp)
            return
        for i, item in enumerate(staged):
            try:
                _install(*item)
            except BaseException:
                for tmp, _, _ in staged[i + 1:]:
                    _discard(tmp)
                raise


def remove_on_sigterm():
    """Make SIGTERM end the process as an exception (exit status 143), so that the temporary files of
    writes in progress are removed on the way out; only from the main thread, where signals arrive.
    Returns the handler it replaced (None when none was installed)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def _terminate(signum, frame):
        for tmp in list(_PENDING):
            _discard(tmp)
        raise SystemExit(128 + signum)

    try:
        return signal.signal(signal.SIGTERM, _terminate)
    except (ValueError, OSError, AttributeError):  # pragma: no cover - no SIGTERM on this platform
        return None


#: largest input file read (bytes)
MAX_INPUT_BYTES = 1 << 28


def _read_bounded(fh, block: int = 1 << 20) -> bytes:
    """At most ``MAX_INPUT_BYTES + 1`` bytes of ``fh``, in blocks: memory about twice what is read
    (``fh.read(limit)`` allocates the whole limit up front, 256 MiB for a small file)."""
    parts, total = [], 0
    while total <= MAX_INPUT_BYTES:
        chunk = fh.read(min(block, MAX_INPUT_BYTES + 1 - total))
        if not chunk:
            break
        parts.append(chunk)
        total += len(chunk)
    return b"".join(parts)


def read_text(path: str, name: str | None = None) -> str:
    """The UTF-8 text of the file ``path`` (``-``: standard input), byte-order mark removed."""
    name = printable(name or ("stdin" if path == "-" else path))
    try:
        if path == "-":
            data = _read_bounded(sys.stdin.buffer)
        else:
            try:
                mode = os.stat(path).st_mode
            except FileNotFoundError:
                raise
            except (OSError, ValueError):
                mode = None
            if mode is not None and (stat.S_ISFIFO(mode) or stat.S_ISSOCK(mode) or stat.S_ISCHR(mode)):
                # reading one may block forever (no writer) or never end: refused before it is opened
                what = "a FIFO (named pipe)" if stat.S_ISFIFO(mode) else "a socket" if stat.S_ISSOCK(mode) \
                    else "a device"
                raise InputError(f"{name}: is {what}, not a regular file; give a file, or send the data "
                                 f"to standard input with -")
            with open(path, "rb") as fh:
                if stat.S_ISDIR(os.fstat(fh.fileno()).st_mode):
                    raise InputError(f"{name}: is a folder, not a file")
                data = _read_bounded(fh)
    except FileNotFoundError:
        raise InputError(f"cannot read {name}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{name}: is a folder, not a file") from None
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot read {name}: {getattr(exc, 'strerror', None) or exc}") from None
    if len(data) > MAX_INPUT_BYTES:
        raise InputError(f"{name}: larger than {MAX_INPUT_BYTES >> 20} MiB")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{name}: not UTF-8 text (undecodable byte at offset {exc.start}); "
                         f"is it a binary file?") from None
    if "\x00" in text:
        raise InputError(f"{name}: holds NUL bytes; is it a binary file?")
    return text.lstrip("\ufeff")
