"""``symspiral fit POINTS --tol T``: a fair G2 spline within distance T of the data (:func:`symspiral.fit`)."""

from __future__ import annotations

import sys

from symspiral.errors import InputError

__all__ = ["register"]


def _bounds(text: str | None):
    if text is None:
        return None
    try:
        parts = [float(x) for x in text.split(",")]
    except ValueError:
        raise InputError(f"--curvature-bounds takes K or KMIN,KMAX (1/length), not {text!r}") from None
    if len(parts) == 1:
        return parts[0]
    if len(parts) == 2:
        return tuple(parts)
    raise InputError(f"--curvature-bounds takes K or KMIN,KMAX (1/length), not {text!r}")


def _angles(text: str | None):
    if text is None or text == "free":
        return None
    try:
        a, b = (float(x) for x in text.split(","))
    except ValueError:
        raise InputError(f"--end-tangents takes free or A0,AN (radians), not {text!r}") from None
    return (a, b)


def register(sub) -> None:
    """The ``fit`` subcommand."""
    s = sub.add_parser("fit", help="fit a fair G2 spline within a distance of dense or noisy points; JSON out")
    s.add_argument("points", help="CSV (x,y per line, optional header) or JSON {\"points\": [...]}, - for stdin; "
                                  "ordered along the curve")
    s.add_argument("--tol", type=float, required=True, help="largest distance of any point to the curve")
    s.add_argument("-o", "--output", help="write the spline JSON here (default: stdout)")
    s.add_argument("--kind", default="auto",
                   help="span family: auto (clothoids, log spirals where the curve neither inflects nor runs "
                        "straight; the default) | logspiral | clothoid | lac:ALPHA")
    from symspiral.cli.solve import add_profile_options

    add_profile_options(s)
    s.add_argument("--closed", action="store_true", help="the points are a closed contour")
    s.add_argument("--max-spans", type=int, default=None, help="at most this many spans")
    s.add_argument("--curvature-bounds", metavar="K|KMIN,KMAX", help="|κ| ≤ K, or KMIN ≤ κ ≤ KMAX")
    s.add_argument("--end-tangents", default=None, help="free (the default) or A0,AN in radians")
    s.add_argument("--corner", action="append", default=[], type=int, metavar="I",
                   help="data point I is a corner (the tangent may jump; repeatable)")
    s.add_argument("--line", action="append", default=[], type=int, metavar="K",
                   help="piece K (between corners and ends, from 0) is straight (repeatable)")
    s.add_argument("--maxiter", type=int, default=40, help="Levenberg–Marquardt iterations per pass (default 40)")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress (a bar on a terminal, else a line per pass)")
    s.set_defaults(func=_fit)


def _fit(args) -> int:
    from symspiral.core.fit import fit
    from symspiral.io import read_points, write_atomic

    from symspiral.cli.solve import profile_kind

    kind = profile_kind(args, args.kind)
    pts = read_points(args.points)

    from symspiral.core.fit import ProgressBar

    bar = ProgressBar() if not args.quiet and sys.stderr.isatty() else None  # a bar on a terminal

    def progress(info):
        if bar is not None:
            bar(info)
        elif not args.quiet:
            print(f"pass {info['pass']}: {info['spans']} spans, largest distance {info['max_distance']:.3g}, "
                  f"rms {info['rms_distance']:.3g}, {'within' if info['within_tol'] else 'over'} tol "
                  f"({info['action']})", file=sys.stderr, flush=True)

    res = fit(pts, args.tol, kind=kind, closed=args.closed, max_spans=args.max_spans,
              curvature_bounds=_bounds(args.curvature_bounds), end_tangents=_angles(args.end_tangents),
              maxiter=args.maxiter, progress=progress, corners=args.corner or None, lines=args.line)
    if bar is not None:
        bar.close()
    text = res.spline.to_json()
    if not args.quiet:
        print(f"fit: {res.n_spans} spans, largest distance {res.max_distance:.3g} (tol {args.tol:g}), "
              f"rms {res.rms_distance:.3g}", file=sys.stderr)
    if args.output:
        write_atomic(args.output, text)
    else:
        sys.stdout.write(text)
    return 0
