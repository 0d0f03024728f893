"""``symspiral export SPLINE.json --format svg|dxf|json|xodr|glif --tol T -o FILE``.

SVG: polynomial cubic Béziers within ``--tol``; DXF: one rational cubic SPLINE (ezdxf); JSON: the
spline, exact; xodr: OpenDRIVE, the spline as a road's reference line (clothoid spans exact, other
spans clothoid chains within ``--tol``, default 1e-6 of the length); glif: one UFO glyph (cubics within
``--tol``, default half a font unit, the spline kept in its lib).  Output goes to ``-o`` (written atomically) or stdout; a summary
line of the measured deviation (for xodr the computed deviation bound) goes to stderr with ``--report``.
Bad input exits 2 with one ``error: …`` line.
"""

from __future__ import annotations

import sys

import numpy as np

from symspiral.errors import InputError

__all__ = ["register"]


def register(sub) -> None:
    """Add the ``export`` subcommand to the ``symspiral`` parser."""
    from symspiral.export import FORMATS

    e = sub.add_parser("export", help="write a spline as SVG (cubics), DXF (rational SPLINE), JSON, OpenDRIVE "
                                      "(xodr) or a UFO glyph (glif)")
    e.add_argument("spline", help="spline JSON (from symspiral solve), - for stdin")
    e.add_argument("--format", choices=FORMATS, default="svg", help="svg | dxf | json | xodr | glif (default svg)")
    e.add_argument("--tol", type=float, default=None,
                   help="max distance from the curve (default 1e-6; xodr: 1e-6 of the length; glif: 0.5)")
    e.add_argument("--name", default=None, help="the road's name (xodr) or the glyph's name (glif)")
    e.add_argument("-o", "--output", help="write here (default: stdout)")
    e.add_argument("--report", action="store_true", help="print pieces and measured deviations to stderr")
    e.set_defaults(func=_export)


def _check(spline) -> None:
    """The arrays of a spline read from JSON must fit together (else evaluation would fail later)."""
    import numpy as np

    n = len(spline.points) - 1
    m = spline.multiplicity
    problems = []
    if n < 1:
        problems.append("it needs at least 2 points")
    elif len(spline.ds) != n or len(m) != n + 1 or \
            len(spline.theta) != n + 1 + sum(t - 1 for t in spline.tangent_multiplicity):
        corners = sum(t - 1 for t in spline.tangent_multiplicity)
        problems.append(f"{n + 1} points need {n} ds, {n + 1 + corners} theta (two at each of {corners} corners) "
                        f"and {n + 1} multiplicities")
    elif any(v not in (1, 2) for v in m) or len(spline.rho) != sum(m) or m[0] != 1 or m[-1] != 1:
        problems.append(f"multiplicities must be 1 or 2 (ends 1) and rho must have sum(multiplicity) = {sum(m)} values")
    elif len(spline.families) != n:
        problems.append(f"{n} spans need {n} segments")
    elif not (np.all(np.isfinite(spline.points)) and np.all(np.isfinite(spline.knot_values))
              and np.all(np.isfinite(spline.theta)) and np.all(spline.ds > 0)):
        # (the knot unknowns: a radius may be infinite where its knot's unknown is a curvature, κ = 0)
        problems.append("points, rho (kappa at curvature knots), theta must be finite and ds positive")
    if problems:
        raise InputError(f"the spline JSON does not describe a spline: {problems[0]}")


def _export(args) -> int:
    from symspiral.export import export
    from symspiral.io import read_spline
    from symspiral.io import write_atomic

    if args.tol is not None and not (args.tol > 0 and args.tol < float("inf")):
        raise InputError(f"--tol must be a positive finite number, not {args.tol!r}")
    spline = read_spline(args.spline)  # checked: arrays fit, radii finite and non-zero, no sign flip
    _check(spline)
    size = max(spline.length, float(np.max(np.abs(spline.points))))
    if args.tol is not None and args.tol < 1e-12 * size:
        raise InputError(f"--tol {args.tol:g} is below what doubles resolve on a curve of size {size:.3g}: "
                         f"use at least {1e-12 * size:.1e}")
    try:
        from symspiral.families import get_family

        for f in dict.fromkeys(spline.families):
            get_family(f)
    except (KeyError, ValueError) as exc:
        raise InputError(f"the spline JSON names an unknown segment family: {exc}") from None
    out, approx = export(spline, args.format, args.tol, name=args.name)
    if args.output:
        write_atomic(args.output, out)
    else:
        sys.stdout.write(out)
    if args.report and approx is not None:
        if args.format == "xodr":
            print(approx.summary(), file=sys.stderr)
        elif args.format == "glif":
            print(f"glif: {len(approx.span)} cubic pieces ({', '.join(map(str, approx.counts))} per span), max "
                  f"deviation {approx.max_deviation:.3g} (tol {approx.tol:g})", file=sys.stderr)
        else:
            print(
                f"{args.format}: {len(approx.pieces)} cubic pieces, max deviation {approx.max_deviation:.3g} "
                f"(tol {approx.tol:g}), max radius deviation {approx.max_radius_deviation:.3g}",
                file=sys.stderr,
            )
    return 0
