"""The whole benchmark suite in one run (all parts side by side); the suite of ``suite.py``.

Each part's results are written into the results folder as soon as the part finishes
(``partial-<mode>.md``); running out of memory ends the run with one ``error:`` line on stderr naming
the part it was in and the parts already written (exit status 2).

Usage: python benchmarks/run_all.py [--quick | --huge] [--out DIR]
"""

import argparse
import datetime as _dt
import os
import pathlib
import sys

# one BLAS thread: CPU times are taken per thread (time.thread_time), and each extra OpenBLAS thread
# reserves its own buffer (under a tight memory cap OpenBLAS aborts the process instead of raising)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))  # suite.py beside this script
sys.path.insert(1, str(pathlib.Path(__file__).resolve().parents[1]))  # a checkout used without installing

PARTS = {"a": "solves", "b": "scaling", "c": "kernels", "d": "verification"}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true", help="shorter run (scaling stops at 10,000 points)")
    g.add_argument("--huge", action="store_true", help="also n = 1,000,000")
    ap.add_argument("--out", default=None, metavar="DIR",
                    help="results folder (default: a new folder under benchmarks/results, named on stderr)")
    a = ap.parse_args(argv)
    out = pathlib.Path(a.out) if a.out else (pathlib.Path(__file__).resolve().parent / "results"
                                             / _dt.datetime.now().strftime("run-%Y%m%d-%H%M%S"))
    if not a.out:
        print(f"results in {out}", file=sys.stderr)
    done: list = []

    def echo(text: str) -> None:
        key = text[:1]
        if text[1:3] == ". " and key in PARTS and text.endswith("done"):
            done.append(key)
        print(text, flush=True)

    try:
        from suite import run_benchmarks

        run_benchmarks("quick" if a.quick else "huge" if a.huge else "full", out=out, echo=echo)
    except (MemoryError, ImportError, OSError) as exc:
        if not isinstance(exc, MemoryError) and not _out_of_memory(exc):
            raise
        current = next((f"{k}. {v}" for k, v in PARTS.items() if k not in done), "the report")
        finished = ", ".join(f"{k}. {PARTS[k]}" for k in done) or "none"
        print(f"error: out of memory during {current}; parts written to {out}: {finished}", file=sys.stderr)
        return 2
    return 0


def _out_of_memory(exc: BaseException) -> bool:
    """An import or load that failed for want of memory (the loader's messages)."""
    text = str(exc)
    return "failed to map segment" in text or "Cannot allocate memory" in text


if __name__ == "__main__":
    sys.exit(main())
