"""Benchmark part d (verify); see ``symspiral.cli_bench``.  Usage: python benchmarks/bench_verify.py [--quick]"""

import argparse
from pathlib import Path

from symspiral.cli_bench import run_benchmarks

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="shorter run (scaling stops at 10,000 points)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results"))
    a = ap.parse_args()
    run_benchmarks("quick" if a.quick else "full", out=a.out, parts=("d",))
