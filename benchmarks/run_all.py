"""The whole benchmark suite in one run (all parts side by side); the suite of ``suite.py``.

Usage: python benchmarks/run_all.py [--quick | --huge]
"""

import argparse
from pathlib import Path

import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))  # suite.py beside this script
sys.path.insert(1, str(pathlib.Path(__file__).resolve().parents[1]))  # a checkout used without installing

from suite import run_benchmarks  # noqa: E402

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true", help="shorter run (scaling stops at 10,000 points)")
    g.add_argument("--huge", action="store_true", help="also n = 1,000,000")
    ap.add_argument("--out", default=None, metavar="DIR",
                    help="results folder (default: a new folder under benchmarks/results, named on stderr)")
    a = ap.parse_args()
    try:
        run_benchmarks("quick" if a.quick else "huge" if a.huge else "full", out=a.out)
    except MemoryError:
        print("error: the benchmark ran out of memory; the parts finished so far are in the results folder",
              file=sys.stderr)
        sys.exit(2)
