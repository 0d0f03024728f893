"""``interpolate_many`` over many ten-point splines against a Python loop of ``interpolate``.

CPU time (``time.process_time``), medians over interleaved repetitions: each repetition times the
batch, then the loop (on a subset, scaled to the whole), then ``compiled_solve_many`` alone (the
compiled call without building ``Spline`` objects: the floor the batch can reach), in that order.
Also counts the Python function calls of one batch (cProfile), per spline.  Writes
``benchmarks/results/batch.md`` (or ``--out``).

    python benchmarks/bench_batch.py [--count 10000] [--loop 1000] [--reps 5] [--out FILE]
"""

from __future__ import annotations

import argparse
import cProfile
import platform
import pstats
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import symspiral as ss  # noqa: E402
from symspiral.codegen.whole_solve import (_encode, _module_or_reason, compiled_available,  # noqa: E402
                                           compiled_solve_many, solve_packed)
from symspiral.core.fast import _frames_stacked  # noqa: E402


def spiral(n, b, turns):
    a = np.linspace(0.0, turns * 2 * np.pi, n)
    return np.c_[np.cos(a), np.sin(a)] * np.exp(b * a)[:, None]


def cpu(f) -> float:
    t = time.process_time()
    r = f()
    dt = time.process_time() - t
    del r
    return dt


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=10000)
    ap.add_argument("--loop", type=int, default=1000, help="splines in the timed loop (scaled to --count)")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--out", default=str(HERE / "results" / "batch.md"))
    a = ap.parse_args()
    ok, why = compiled_available()
    if not ok:
        sys.exit(f"the compiled whole solve is not available here: {why}")
    rng = np.random.default_rng(1)
    sets = [spiral(10, rng.uniform(0.03, 0.3), rng.uniform(0.5, 1.5)) * rng.uniform(0.5, 2) for _ in range(a.count)]
    sub = sets[: a.loop]
    ss.interpolate_many(sets[:50])  # warm: module built and loaded, buffers allocated
    [ss.interpolate(p) for p in sub[:20]]
    # the compiled call by itself: the framed points packed once, outside the timing
    mod, enc = _module_or_reason("logspiral")[0], _encode("cubic", None, None, None, ())
    P = np.stack(sets)
    centre, scale, _ = _frames_stacked(P)
    Q = ((P - centre[:, None, :]) / scale[:, None, None]).reshape(-1, 2)
    sizes, ok = np.full(len(sets), 10, np.int64), np.ones(len(sets), bool)
    tb, tl, tc, tr = [], [], [], []
    for _ in range(a.reps):
        tb.append(cpu(lambda: ss.interpolate_many(sets)))
        tl.append(cpu(lambda: [ss.interpolate(p) for p in sub]) * a.count / len(sub))
        tc.append(cpu(lambda: compiled_solve_many(sets)))
        tr.append(cpu(lambda: solve_packed(mod, Q, sizes, ok, enc, 1e-12, 50)))
    tb, tl, tc, tr = (statistics.median(v) for v in (tb, tl, tc, tr))
    out = ss.interpolate_many(sets)
    conv = sum(isinstance(s, ss.Spline) and s.converged for s in out)
    prof = cProfile.Profile()
    prof.enable()
    ss.interpolate_many(sets)
    prof.disable()
    calls = pstats.Stats(prof).total_calls
    rate, speed = a.count / tb, tl / tb
    lines = [
        "# `interpolate_many`: batch against a loop", "",
        f"Machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}. Run: `python benchmarks/bench_batch.py --count {a.count} --loop {a.loop} "
        f"--reps {a.reps}`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}. CPU time, medians of "
        f"{a.reps} interleaved repetitions; the loop is timed on {len(sub):,} of the sets and scaled.", "",
        "| what | time for all | per spline | splines/s |", "|---|---:|---:|---:|",
        f"| `interpolate_many` of {a.count:,} ten-point splines | {tb * 1e3:.1f} ms | {tb / a.count * 1e6:.1f} µs | {rate:,.0f} |",
        f"| Python loop of `interpolate` (compiled route each) | {tl * 1e3:.0f} ms | {tl / a.count * 1e6:.1f} µs | {a.count / tl:,.0f} |",
        f"| `compiled_solve_many` (result objects, no `Spline`s) | {tc * 1e3:.1f} ms | {tc / a.count * 1e6:.1f} µs | {a.count / tc:,.0f} |",
        f"| the compiled call alone, on framed and packed points | {tr * 1e3:.1f} ms | {tr / a.count * 1e6:.1f} µs | {a.count / tr:,.0f} |",
        "", f"{conv:,} of {a.count:,} converged. Python function calls in one batch: {calls:,} "
        f"({calls / a.count:.1f} per spline).", "",
        "## Targets (issue 11)", "",
        f"- ≥ 20,000 splines/s: {'met' if rate >= 20000 else 'missed'} ({rate:,.0f}/s).",
        f"- ≥ 10× a loop of `interpolate`: {'met' if speed >= 10 else 'missed'} ({speed:.1f}×).", "",
        "The loop of `interpolate` takes the compiled route itself, so the batch saves only the Python work "
        "around each compiled solve: the compiled call alone (the last row: cubic start and Newton in C) "
        f"bounds the speed-up at {tl / tr:.1f}×, and the batch spends {(tb - tr) / a.count * 1e6:.1f} µs a spline "
        "outside it (reading and framing the points, building the `Spline` and its constraint records).", ""]
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
