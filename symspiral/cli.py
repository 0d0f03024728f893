"""The ``symspiral`` command line.

Exit codes: 0 success, 2 bad input (one ``error: …`` line on stderr), 3 Newton did not converge.
Output files are written atomically: a failed run leaves none behind.
"""

from __future__ import annotations

import argparse
import sys

from .errors import InputError, SymspiralError

__all__ = ["main"]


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


def _angles(text: str):
    if text in ("cubic", "free"):
        return text
    try:
        a, b = (float(x) for x in text.split(","))
        return (a, b)
    except ValueError:
        raise InputError(f"--end-tangents takes cubic, free or A0,AN (radians), not {text!r}") from None


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # usage errors: one line, exit 2
        print(f"error: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


#: modules that add a subcommand: each has ``register(subparsers)`` setting ``func=run(args) -> int``
COMMAND_MODULES = ["symspiral.cli", "symspiral.cli_verify", "symspiral.cli_export", "symspiral.cli_figures",
                   "symspiral.cli_codegen", "symspiral.cli_bench"]


def register(sub) -> None:
    """The ``solve`` subcommand."""
    s = sub.add_parser("solve", help="interpolate points with a log-spiral spline; JSON out")
    s.add_argument("points", help="CSV (x,y per line, optional header) or JSON {\"points\": [...]}, - for stdin")
    s.add_argument("-o", "--output", help="write the spline JSON here (default: stdout)")
    s.add_argument("--end-tangents", default="cubic", help="cubic | free | A0,AN in radians (default cubic)")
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
    s.add_argument("--span-kind", action="append", default=[], metavar="I=FAMILY",
                   help="family of span I (e.g. 3=clothoid, 2=lac:2)")
    s.add_argument("--segments-per-span", type=int, default=1, metavar="K",
                   help="split each span into K equal-arclength segments, merged into one arc by default")
    s.add_argument("--release", action="append", default=[], type=int, metavar="I",
                   help="do not merge the segments of span I (frees K-1 degrees of freedom)")
    s.add_argument("--formulation", default="full", choices=["full", "reduced"],
                   help="full (eq. 11, sparse) or reduced (θ eliminated, dense; for comparison)")
    s.add_argument("--tol", type=float, default=1e-12, help="Newton tolerance (default 1e-12)")
    s.add_argument("--maxiter", type=int, default=50, help="Newton iteration cap (default 50)")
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


def save_figure(fig, path: str) -> None:
    """Save a matplotlib figure atomically, the format from the file's extension."""
    import io

    from .spline import write_atomic

    buf = io.BytesIO()
    fig.savefig(buf, format=path.rsplit(".", 1)[-1].lower() if "." in path else "png", dpi=150)
    write_atomic(path, buf.getvalue())


def _build_parser() -> argparse.ArgumentParser:
    import importlib

    from . import __version__

    p = _Parser(prog="symspiral", description="Fair curves: log-spiral splines derived in sympy.")
    p.add_argument("--version", action="version", version=f"symspiral {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return p


def _solve(args) -> int:
    from .core.solve import interpolate
    from .io import read_points
    from .spline import write_atomic

    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.figure import Figure

        ext = args.plot.rsplit(".", 1)[-1].lower() if "." in args.plot else ""
        supported = Figure().canvas.get_supported_filetypes()
        if ext not in supported:
            raise InputError(f"--plot {args.plot}: use one of the extensions {', '.join(sorted(supported))}")
    from .validate import integer

    integer(args.maxiter, "--maxiter", 1, None)  # the API's maxiter=0 (start only) is no command-line run
    pts = read_points(args.points)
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
        kind=args.kind,
        span_kinds=_unique((_span_kind(t) for t in args.span_kind), "span-kind"),
        formulation=args.formulation,
        segments_per_span=args.segments_per_span,
        release=args.release,
    )
    from .core.fast import fast_options

    # per-iteration reports when asked for, or progress on a solve of the general path; a solve the
    # compiled route covers is one call, far below the second after which progress is shown
    callback = monitor if args.verbose or fast_options(options) is None else None
    spline = interpolate(pts, tol=args.tol, maxiter=args.maxiter, callback=callback, backend=args.backend, **options)
    monitor.close()
    text = spline.to_json()
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        save_figure(spline.plot(), args.plot)
    if args.output:
        write_atomic(args.output, text)
    else:
        sys.stdout.write(text)
    return 0


def main(argv=None) -> int:
    """Entry point of the ``symspiral`` command; returns the exit code."""
    if sys.stdout is None:  # started with standard output closed
        sys.stdout = _Closed()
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
        print(f"error: {_one_line(exc)}", file=sys.stderr)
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
    return " ".join(str(exc).split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
