"""``symspiral figures --out DIR``: make every figure of the two papers (:mod:`symspiral.figures`)."""

from __future__ import annotations

import sys

__all__ = ["register"]


def register(sub) -> None:
    f = sub.add_parser("figures", help="make the papers' figures (PNG, PDF) and tables (Markdown) into a folder")
    f.add_argument("--out", default="figures", help="output folder (default: figures)")
    f.add_argument("--only", action="append", default=[], metavar="NAME",
                   help="make only this figure (repeatable): kuroda_fig2 … kuroda_fig5, katayama_fig3, "
                        "katayama_table1, timing, ph_quintic_lcg")
    f.add_argument("--quiet", action="store_true", help="no progress output")
    f.set_defaults(func=_run)


class _Progress:
    """tqdm when it is installed, else one printed line per figure (on stderr)."""

    def __init__(self, quiet: bool):
        self.quiet = quiet
        self.bar = None

    def __call__(self, i: int, total: int, name):
        if self.quiet:
            return
        try:
            from tqdm import tqdm
        except ImportError:
            if name is not None:
                print(f"[{i + 1}/{total}] {name}", file=sys.stderr, flush=True)
            return
        if self.bar is None:
            self.bar = tqdm(total=total, unit="figure", file=sys.stderr)
        if i > 0:
            self.bar.update(1)
        if name is None:
            self.bar.close()
        else:
            self.bar.set_description(name)


def _run(args) -> int:
    from .figures import run_all

    results = run_all(args.out, names=args.only or None, progress=_Progress(args.quiet))
    for r in results:
        for path in r.files:
            print(path)
    return 0
