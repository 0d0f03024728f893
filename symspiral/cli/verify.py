"""The ``symspiral verify`` subcommand: check a spline JSON in mpmath, optionally certify it.

``symspiral verify SPLINE.json [--dps 50] [--certify] [--min-digits D] [--maxiter 20]
[--method banded|dense] [--engine auto|arb|mpmath]`` reads the
JSON that ``symspiral solve`` writes (``-`` for stdin) and prints the report of
:func:`symspiral.verify.verify` as JSON on stdout: verified when every equation's residual at the
stored values is at its rounding level.  Exit codes: 0 verified; 4 not verified — the
report is still printed on stdout, and one ``error: …`` line on stderr says what failed; 2 bad
input (unreadable file, not a spline JSON, bad options).
"""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["register"]


def register(sub) -> None:
    """Add the ``verify`` subcommand to the ``symspiral`` argument parser's subparsers."""
    s = sub.add_parser("verify", help="check a spline JSON in high precision (mpmath); --certify for a proof")
    s.add_argument("spline", help="spline JSON written by `symspiral solve`, - for stdin")
    s.add_argument("--dps", type=int, default=50, help="decimal digits of the high-precision solution (default 50)")
    s.add_argument("--certify", action="store_true",
                   help="also prove a unique exact solution near it (Krawczyk interval test; square systems)")
    s.add_argument("--min-digits", type=float, default=None,
                   help="also demand this many digits of agreement with the high-precision solution "
                        "(default: not demanded; the verdict judges the residual)")
    s.add_argument("--maxiter", type=int, default=20, help="mpmath Newton step cap (default 20)")
    s.add_argument("--method", choices=("banded", "dense"), default="banded",
                   help="linear algebra: banded (linear cost, default) or dense (cubic; the reference)")
    s.add_argument("--timeout", type=float, default=None, metavar="SECONDS",
                   help="stop after this many seconds; the report says the stage reached (exit 4)")
    s.add_argument("--progress", action="store_true",
                   help="report each stage and Newton step on stderr (large splines take a while)")
    s.add_argument("--engine", choices=("auto", "arb", "mpmath"), default="auto",
                   help="interval arithmetic of the certificate: Arb (python-flint) when installed, or mpmath")
    s.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from symspiral.errors import VerificationError
    from symspiral.io import read_spline
    from symspiral.verify import verify

    spline = read_spline(args.spline)
    def show(text):
        print(f"verify: {text}", file=sys.stderr, flush=True)

    report = verify(spline, dps=args.dps, certify=args.certify, maxiter=args.maxiter, min_digits=args.min_digits,
                    method=args.method, engine=args.engine, timeout=args.timeout,
                    progress=show if args.progress else None)
    sys.stdout.write(json.dumps(report.to_dict(), indent=2) + "\n")
    sys.stdout.flush()
    if not report.verified:
        raise VerificationError("not verified: " + "; ".join(report.failures), report=report)
    return 0
