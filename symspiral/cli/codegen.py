"""``symspiral codegen FAMILY -o DIR``: the span kernel of a family as a standalone ``.c``/``.h`` pair."""

from __future__ import annotations

import sys

__all__ = ["register"]


def register(sub) -> None:
    """Add the ``codegen`` subcommand."""
    s = sub.add_parser("codegen", help="write a family's span kernel as standalone C (.c/.h)")
    s.add_argument("family", nargs="?", default=None,
                   help="segment family: logspiral, clothoid, lac:ALPHA (or a profile option)")
    from symspiral.cli.solve import add_profile_options

    add_profile_options(s)
    s.add_argument("-o", "--output", default=".", metavar="DIR", help="folder for the .c/.h pair (default .)")
    s.set_defaults(func=_run)


def _run(args) -> int:
    from symspiral.cli.solve import profile_kind
    from symspiral.codegen.c_backend import write_standalone
    from symspiral.errors import InputError

    family = profile_kind(args, args.family, default=None)
    if family is None:
        raise InputError("codegen needs a family: a name (logspiral, clothoid, lac:ALPHA) or "
                         "--curvature-profile / --radius-profile")
    paths = write_standalone(family, args.output)
    for p in paths:
        print(p, file=sys.stdout)
    return 0
