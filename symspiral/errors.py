"""Errors that carry a message a person can act on, and the CLI exit code that goes with them."""

from __future__ import annotations

__all__ = ["SymspiralError", "InputError", "ConvergenceError", "VerificationError"]


class SymspiralError(Exception):
    """Base class of the toolkit's errors; ``exit_code`` is what the command line returns."""

    exit_code = 1


class InputError(SymspiralError, ValueError):
    """Bad data, options or constraints: the message names the problem and what to change (exit 2)."""

    exit_code = 2


class ConvergenceError(SymspiralError, RuntimeError):
    """Newton did not converge: the message gives the iterations and the residual reached (exit 3)."""

    exit_code = 3

    def __init__(self, message: str, result=None):
        super().__init__(message)
        self.result = result


class VerificationError(SymspiralError, RuntimeError):
    """A stored solution did not verify in high precision (or could not be certified) (exit 4).

    ``report`` is the :class:`~symspiral.verify.VerifyReport` saying what failed.
    """

    exit_code = 4

    def __init__(self, message: str, report=None):
        super().__init__(message)
        self.report = report


class LoopWarning(UserWarning):
    """A converged spline has a span that loops (:func:`symspiral.diagnostics.loop_warnings`): the
    equations are met, but the curve winds round where a fair one would not."""
