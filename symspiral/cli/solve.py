"""``symspiral solve POINTS``: a spline through the points (:func:`symspiral.interpolate`), JSON out."""

from __future__ import annotations

import sys

from symspiral.errors import InputError

__all__ = ["register", "SolveMonitor"]


def _kv(text: str, what: str):
    try:
        k, v = text.split("=", 1)
        k, v = int(k), float(v)
    except ValueError:
        raise InputError(f"--{what} takes I=VALUE (point index = number), not {text!r}") from None
    if abs(k) > 10**9:
        raise InputError(f"--{what}: point index {str(k)[:12]}... does not exist")
    return k, v


def _unique(pairs, what: str) -> dict:
    """``--what I=V`` flags as a dict; the same I twice is an error, not a silent override."""
    out = {}
    for k, v in pairs:
        if k in out:
            raise InputError(f"--{what} {k} is given twice ({out[k]} and {v}): keep one")
        out[k] = v
    return out


def _span_kind(text: str):
    try:
        k, v = text.split("=", 1)
        return int(k), v.strip()
    except ValueError:
        raise InputError(f"--span-kind takes I=FAMILY (span index = family), not {text!r}") from None


def _point_types(items) -> dict | None:
    out = {}
    for text in items:
        try:
            k, v = text.split("=", 1)
            k = int(k)
        except ValueError:
            raise InputError(f"--point-type takes I=TYPE (point index = g2, g1 or corner), not {text!r}") from None
        if k in out:
            raise InputError(f"--point-type {k} is given twice: keep one")
        out[k] = v.strip()
    return out or None


def _angles(text: str):
    if text in ("not-a-knot", "cubic", "free"):
        return text
    try:
        a, b = (float(x) for x in text.split(","))
        return (a, b)
    except ValueError:
        raise InputError(f"--end-tangents takes not-a-knot, cubic, free or A0,AN (radians), not {text!r}") from None


def add_profile_options(s) -> None:
    """``--curvature-profile`` / ``--radius-profile``: a family declared on the command line."""
    g = s.add_mutually_exclusive_group()
    g.add_argument("--curvature-profile", metavar="EXPR",
                   help="declare the segment family by its curvature on a span, in t (0..1 along the span), a, b "
                        "(end curvatures), e.g. 'a + (b - a)*(3*t**2 - 2*t**3)'; parsed, never run")
    g.add_argument("--radius-profile", metavar="EXPR",
                   help="declare the segment family by its radius of curvature on a span, in t, a, b (end radii), "
                        "e.g. 'a + (b - a)*t**2'")


def profile_kind(args, kind: str | None, default: str = "auto") -> str | None:
    """The key of the family declared by ``--curvature-profile`` / ``--radius-profile`` (then ``--kind``
    must be left at its default), else ``kind``."""
    text = getattr(args, "curvature_profile", None) or getattr(args, "radius_profile", None)
    if not text:
        return kind
    if kind not in (None, default):
        raise InputError(f"--kind {kind} and a profile option both name the family: keep one")
    from symspiral.families import declare_family

    fam = declare_family(**({"curvature": text} if args.curvature_profile else {"radius": text}))
    from symspiral.symbolic import derive

    derive(fam)  # checked now: a profile that cannot be derived is named before any solve
    return fam.key


def register(sub) -> None:
    """The ``solve`` subcommand."""
    s = sub.add_parser("solve", help="interpolate points with a log-spiral spline; JSON out")
    s.add_argument("points", help="CSV (x,y per line, optional header) or JSON {\"points\": [...]}, - for stdin")
    s.add_argument("-o", "--output", help="write the spline JSON here (default: stdout)")
    s.add_argument("--end-tangents", default="not-a-knot",
                   help="not-a-knot | cubic | free | A0,AN in radians (default not-a-knot: the two first and the "
                        "two last spans each one arc; cubic: the paper's cubic end tangents)")
    s.add_argument("--tangent", action="append", default=[], metavar="I=ANGLE", help="tangent angle at point I")
    s.add_argument("--radius", action="append", default=[], metavar="I=R", help="signed radius at point I")
    s.add_argument("--curvature", action="append", default=[], metavar="I=K", help="signed curvature at point I")
    s.add_argument("--merge", action="append", default=[], type=int, metavar="I",
                   help="spans I and I+1 form one spiral arc")
    s.add_argument("--multiplicity", help="knot multiplicities m0,m1,...,mn (1 or 2)")
    s.add_argument("--constraint", action="append", default=[], metavar="EXPR",
                   help="user constraint EXPR = 0 in rho_j, ds_i, theta_i")
    s.add_argument("--kind", default="auto",
                   help="segment family: auto (log spirals, clothoid spans where the data inflect; the default) | "
                        "logspiral | clothoid | lac:ALPHA")
    add_profile_options(s)
    s.add_argument("--span-kind", action="append", default=[], metavar="I=FAMILY",
                   help="family of span I (e.g. 3=clothoid, 2=lac:2)")
    s.add_argument("--segments-per-span", type=int, default=1, metavar="K",
                   help="split each span into K equal-arclength segments, merged into one arc by default")
    s.add_argument("--release", action="append", default=[], type=int, metavar="I",
                   help="do not merge the segments of span I (frees K-1 degrees of freedom)")
    s.add_argument("--formulation", default="full", choices=["full", "reduced"],
                   help="full (eq. 11, sparse) or reduced (θ eliminated, dense; for comparison)")
    s.add_argument("--closed", action="store_true", help="a closed contour: the last point joins the first")
    s.add_argument("--point-type", action="append", default=[], metavar="I=TYPE",
                   help="type of point I: g2 (default), g1 or corner (repeatable)")
    s.add_argument("--line", action="append", default=[], type=int, metavar="I",
                   help="span I is a straight segment (repeatable)")
    s.add_argument("--tol", type=float, default=1e-12, help="Newton tolerance (default 1e-12)")
    s.add_argument("--maxiter", type=int, default=50, help="Newton iteration cap (default 50)")
    s.add_argument("--polish", action="store_true",
                   help="store the correctly rounded solution (residuals in high precision; symspiral.polish)")
    s.add_argument("--plot", metavar="OUT.png", help="also draw the curve and its radius graph")
    s.add_argument("--backend", default="auto", choices=["auto", "c", "numpy"],
                   help="kernels: auto (the default: compiled C where a C compiler exists, else numpy with a "
                        "warning), c, or numpy")
    s.add_argument("-v", "--verbose", action="store_true",
                   help="print the residual of every Newton iteration on stderr")
    s.set_defaults(func=_solve)


class SolveMonitor:
    """``interpolate(callback=...)`` for the command line: the residual per iteration on stderr
    (``verbose``), else a progress indication once a solve has run longer than ``delay`` seconds
    (a tqdm bar when tqdm is installed and stderr is a terminal, else one line per second)."""

    def __init__(self, verbose: bool = False, maxiter: int = 50, delay: float = 1.0, stream=None, clock=None):
        import time

        self.verbose = verbose
        self.maxiter = maxiter
        self.delay = delay
        self.stream = stream if stream is not None else sys.stderr
        self.clock = clock or time.monotonic
        self.start = self.clock()
        self.last_line = None
        self.bar = None
        self.shown = False

    def __call__(self, iteration, u, residual) -> None:
        if self.verbose:
            print(f"iteration {iteration}: residual {residual:.3e}", file=self.stream, flush=True)
            return
        now = self.clock()
        if now - self.start < self.delay:
            return
        if not self.shown:
            self.shown = True
            self.bar = self._tqdm()
        if self.bar is not None:
            self.bar.n = min(iteration, self.maxiter)
            self.bar.set_postfix_str(f"residual {residual:.2e}", refresh=False)
            self.bar.refresh()
        elif self.last_line is None or now - self.last_line >= 1.0:
            self.last_line = now
            print(f"solving: iteration {iteration}, residual {residual:.2e}, {now - self.start:.1f} s",
                  file=self.stream, flush=True)

    def _tqdm(self):
        isatty = getattr(self.stream, "isatty", None)
        if not (isatty and isatty()):
            return None
        try:
            from tqdm import tqdm
        except ImportError:
            return None
        return tqdm(total=self.maxiter, desc="Newton", unit="it", file=self.stream, leave=False)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _solve(args) -> int:
    from symspiral.core.solver import interpolate
    from symspiral.files import Outputs
    from symspiral.io import read_point_list

    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.figure import Figure

        ext = args.plot.rsplit(".", 1)[-1].lower() if "." in args.plot else ""
        supported = Figure().canvas.get_supported_filetypes()
        if ext not in supported:
            raise InputError(f"--plot {args.plot}: use one of the extensions {', '.join(sorted(supported))}")
    from symspiral.validate import integer

    integer(args.maxiter, "--maxiter", 1, None)  # the API's maxiter=0 (start only) is no command-line run
    pts, fmt = read_point_list(args.points)
    topology = {"closed": args.closed, "point_types": _point_types(args.point_type), "lines": args.line}
    if fmt == "spiro":  # x,y,type rows: the list says closed, types and straight segments
        if args.closed or args.point_type or args.line:
            raise InputError("the points are a Spiro list (x,y,type rows), which gives closed, point types and "
                             "straight segments itself: drop --closed / --point-type / --line")
        from symspiral.spiro import spiro_arguments

        pts, topology = spiro_arguments(pts)
    monitor = SolveMonitor(verbose=args.verbose, maxiter=args.maxiter)
    mult = None
    if args.multiplicity:
        try:
            mult = [int(x) for x in args.multiplicity.split(",")]
        except ValueError:
            raise InputError(f"--multiplicity takes integers m0,m1,...,mn, not {args.multiplicity!r}") from None
    options = dict(
        end_tangents=_angles(args.end_tangents),
        tangents=_unique((_kv(t, "tangent") for t in args.tangent), "tangent"),
        radii=_unique((_kv(t, "radius") for t in args.radius), "radius"),
        curvatures=_unique((_kv(t, "curvature") for t in args.curvature), "curvature"),
        merge=args.merge,
        multiplicity=mult,
        constraints=args.constraint,
        kind=profile_kind(args, args.kind),
        span_kinds=_unique((_span_kind(t) for t in args.span_kind), "span-kind"),
        formulation=args.formulation,
        segments_per_span=args.segments_per_span,
        release=args.release,
        **topology,
    )
    from symspiral.core.options import SplineOptions

    options = SplineOptions.parse(options, caller="solve")  # parsed once, passed on as it is
    # per-iteration reports when asked for, or progress on a solve of the general path; a solve the
    # compiled route covers is one call, far below the second after which progress is shown
    callback = monitor if args.verbose or options.fast is None else None
    import warnings

    from symspiral.errors import LoopWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LoopWarning)
        spline = interpolate(pts, options, tol=args.tol, maxiter=args.maxiter, callback=callback,
                             backend=args.backend, polish=True if args.polish else None)
    for w in caught:  # a converged spline that loops: said, one line each, not a Python warning
        if issubclass(w.category, LoopWarning):
            for msg in str(w.message).split("; "):
                print(f"warning: {msg}", file=sys.stderr)
    monitor.close()
    text = spline.to_json()
    with Outputs() as out:  # the plot and the JSON together, or neither
        if args.plot:
            import matplotlib

            matplotlib.use("Agg")
            from symspiral.plot import figure_bytes

            out.add(args.plot, figure_bytes(spline.plot(), args.plot))
        if args.output:
            out.add(args.output, text)
    if not args.output:
        sys.stdout.write(text)
    return 0


