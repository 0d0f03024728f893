"""Writing files atomically (standard library only): shared by :mod:`symspiral.io`, the command line and
the code generator (:func:`symspiral.codegen.c_backend.write_standalone`), which sits below ``io``."""

from __future__ import annotations

import os
import tempfile

from .errors import InputError

__all__ = ["write_atomic"]


def write_atomic(path: str | os.PathLike, data: str | bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder (no half-written file).

    A symbolic link is written through: the file it points to is replaced (atomically, in its own
    folder) and the link stays.  An existing file keeps its permission bits; a new one gets the
    usual mode (0666 less the umask).  A FIFO, device, socket or folder is refused with an
    InputError, never replaced.
    """
    import stat

    given = os.fspath(path)
    if isinstance(given, bytes):
        given = os.fsdecode(given)
    try:
        real = os.path.realpath(given)  # through every symbolic link, to the file to replace
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot write {given}: {exc}") from None
    if os.path.islink(real):  # a link loop: realpath stopped on a link
        raise InputError(f"cannot write {given}: its symbolic links form a loop")
    try:
        st = os.stat(real)
    except FileNotFoundError:
        st = None
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot write {given}: {getattr(exc, 'strerror', None) or exc}") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise InputError(f"cannot write {given}: it is a folder; give a file name")
        if not stat.S_ISREG(st.st_mode):
            what = ("a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device" if stat.S_ISCHR(st.st_mode)
                    or stat.S_ISBLK(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
            raise InputError(f"cannot write {given}: it is {what}, not a regular file; give a file name")
    folder = os.path.dirname(real)
    mode = "wb" if isinstance(data, bytes) else "w"
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=os.path.basename(real))
    except OSError as exc:
        raise InputError(f"cannot write {given}: {exc.strerror or exc} (does the folder exist?)") from None
    try:
        with os.fdopen(fd, mode, **({} if mode == "wb" else {"encoding": "utf-8"})) as fh:
            fh.write(data)
        if st is not None:
            perm = stat.S_IMODE(st.st_mode)
        else:
            umask = os.umask(0)
            os.umask(umask)
            perm = 0o666 & ~umask  # mkstemp makes 0600; a new file gets the usual mode
        os.chmod(tmp, perm)
        os.replace(tmp, real)
    except OSError as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise InputError(f"cannot write {given}: {exc.strerror or exc}") from None
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
