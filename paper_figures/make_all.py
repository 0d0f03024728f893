"""Make every figure and table of the two papers into a folder (``figures.py`` in this folder).

    python paper_figures/make_all.py [--out DIR] [--only NAME]... [--quiet]

Exit codes: 0 done; 2 bad input (an unknown figure name, an unwritable folder), one ``error:`` line.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # figures.py beside this script
sys.path.insert(1, str(HERE.parent))  # a checkout used without installing

__all__ = ["main"]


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


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="make_all.py", description="make the papers' figures (PNG, PDF) and tables "
                                 "(Markdown) into a folder")
    ap.add_argument("--out", default="figures", help="output folder (default: figures)")
    ap.add_argument("--only", action="append", default=[], metavar="NAME",
                    help="make only this figure (repeatable): kuroda_fig2 … kuroda_fig5, katayama_fig3, "
                         "katayama_table1, timing, ph_quintic_lcg")
    ap.add_argument("--quiet", action="store_true", help="no progress output")
    args = ap.parse_args(argv)
    from figures import run_all

    from symspiral.errors import SymspiralError

    try:
        results = run_all(args.out, names=args.only or None, progress=_Progress(args.quiet))
    except SymspiralError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"error: cannot write into {args.out}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    for r in results:
        for path in r.files:
            print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
