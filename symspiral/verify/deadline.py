"""The time limit of one :func:`symspiral.verify` call, seen from inside its long stages.

``verify(timeout=...)`` keeps a clock (:class:`symspiral.verify.verdict._Clock`); while it runs, the
clock is the active one here, and the span evaluators of every number context
(:mod:`symspiral.verify.assembly`) and the panels of the nested chord quadrature
(:mod:`symspiral.verify.nested_quad`) call :func:`check`, so a limit is honoured within one span
evaluation, not only at stage boundaries.
"""

from __future__ import annotations

import contextlib
import contextvars

__all__ = ["Stopped", "active", "check"]


class Stopped(Exception):
    """Verification stopped by its time limit (the message names the stage)."""


_ACTIVE: contextvars.ContextVar = contextvars.ContextVar("symspiral_verify_clock", default=None)


def check() -> None:
    """Raise :class:`Stopped` when the active verification is past its time limit (no-op otherwise)."""
    clock = _ACTIVE.get()
    if clock is not None:
        clock.check()


@contextlib.contextmanager
def active(clock):
    """``clock`` (with a ``check()`` method raising :class:`Stopped`) is the active one inside the block."""
    token = _ACTIVE.set(clock if getattr(clock, "timeout", None) is not None else None)
    try:
        yield
    finally:
        _ACTIVE.reset(token)
