"""``symspiral codegen FAMILY -o DIR``: the span kernel of a family as a standalone ``.c``/``.h`` pair."""

from __future__ import annotations

import sys

__all__ = ["register"]


def register(sub) -> None:
    """Add the ``codegen`` subcommand."""
    s = sub.add_parser("codegen", help="write a family's span kernel as standalone C (.c/.h)")
    s.add_argument("family", help="segment family: logspiral, clothoid, lac:ALPHA")
    s.add_argument("-o", "--output", default=".", metavar="DIR", help="folder for the .c/.h pair (default .)")
    s.set_defaults(func=_run)


def _run(args) -> int:
    from symspiral.codegen.c_backend import write_standalone

    paths = write_standalone(args.family, args.output)
    for p in paths:
        print(p, file=sys.stdout)
    return 0
