"""The ``symspiral`` command line: one module per subcommand (solve, verify, export, codegen, fit).

Exit codes: 0 success, 2 bad input (one ``error: …`` line on stderr), 3 Newton did not converge.
Output files are written atomically: a failed run leaves none behind.
"""

from __future__ import annotations

import argparse
import sys

from symspiral.errors import InputError, SymspiralError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # usage errors: one line, exit 2
        from symspiral.files import printable

        print(f"error: {printable(message)} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


#: modules that add a subcommand: each has ``register(subparsers)`` setting ``func=run(args) -> int``
COMMAND_MODULES = ["symspiral.cli.solve", "symspiral.cli.verify", "symspiral.cli.export", "symspiral.cli.codegen",
                   "symspiral.cli.fit"]


def _build_parser() -> argparse.ArgumentParser:
    import importlib

    from symspiral import __version__

    p = _Parser(prog="symspiral", description="Fair curves: log-spiral splines derived in sympy.")
    p.add_argument("--version", action="version", version=f"symspiral {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    p.commands = sub.choices  # {name: subparser}: their flags, to say messages in
    return p


def main(argv=None) -> int:
    """Entry point of the ``symspiral`` command; returns the exit code."""
    if sys.stdout is None:  # started with standard output closed
        sys.stdout = _Closed()
    from symspiral.files import remove_on_sigterm

    previous = remove_on_sigterm()  # a SIGTERM removes the temporary files of writes in progress
    try:
        return _main(argv)
    finally:
        if previous is not None:  # main() called in a process of its own: its handler back
            import signal

            signal.signal(signal.SIGTERM, previous)


def _main(argv) -> int:
    parser = _build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    import warnings

    import numpy as np

    try:
        # numpy's floating-point warnings are the solver's business, never console lines
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=r".*encountered in", category=RuntimeWarning)
            code = int(args.func(args))
            if sys.stdout is not None:
                sys.stdout.flush()  # a full or closed output fails here, inside the error handling
            return code
    except SymspiralError as exc:
        from symspiral.cli.terms import flag_names, in_flags

        from symspiral.files import printable

        line = in_flags(_one_line(exc), flag_names(parser.commands[args.command]))
        print(f"error: {printable(line)}", file=sys.stderr)  # names from outside: escapes shown, not run
        return exc.exit_code
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except (BrokenPipeError, OSError) as exc:  # e.g. standard output closed or full
        print(f"error: cannot write the output: {exc.strerror or exc}", file=sys.stderr)
        try:  # no second complaint when the interpreter flushes the broken stream at exit
            import os

            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 2
    except (RecursionError, MemoryError) as exc:
        print(f"error: the input is too large or nested too deeply ({type(exc).__name__})", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug: still one line, and a non-zero exit
        print(f"error: internal error {type(exc).__name__}: {_one_line(exc)} (please report it)", file=sys.stderr)
        return 1


class _Closed:
    """Standard output of a process started without one: writing to it is an error."""

    def write(self, text):
        raise OSError("standard output is closed")

    def flush(self):
        pass


def _one_line(exc: BaseException) -> str:
    from symspiral.files import printable

    return printable(" ".join(str(exc).split()))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
