"""Benchmark part a (solves); see ``suite.py``.  Usage: python benchmarks/bench_solves.py [--quick]"""

import argparse
from pathlib import Path

import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))  # suite.py beside this script
sys.path.insert(1, str(pathlib.Path(__file__).resolve().parents[1]))  # a checkout used without installing

from suite import run_benchmarks  # noqa: E402

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="shorter run (scaling stops at 10,000 points)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results"))
    a = ap.parse_args()
    run_benchmarks("quick" if a.quick else "full", out=a.out, parts=("a",))
