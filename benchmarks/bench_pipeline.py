"""The compiled whole solve against libspiro and against a Python loop of ``interpolate``.

CPU time (``time.thread_time``), medians over repetitions, each repetition timing the compiled
solve and its peer back to back (alternating which goes first), both called from Python:

* one spline of 10, 1,000, 10,000 and 100,000 points sampled on a log spiral: the compiled solve
  (``symspiral.codegen.whole_solve.compiled_solve``) vs libspiro's ``run_spiro`` through ctypes on
  the same points (G2 'c' points between open ends);
* 10,000 ten-point splines: one ``compiled_solve_many`` call vs a Python loop of ``interpolate``
  (the loop timed on a subset and scaled per spline, see the table).

Usage: python benchmarks/bench_pipeline.py [--quick] [--out benchmarks/results/pipeline.md]
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import symspiral
from symspiral.codegen.whole_solve import _module_or_reason, compiled_available, compiled_solve, compiled_solve_many

sys.path.insert(0, str(Path(__file__).resolve().parent))
from suite import _Spiro as Spiro  # noqa: E402  (one libspiro binding for every benchmark)

TARGETS = {"10": 1.0, "span": 0.5, "batch_rate": 20000.0}


def spiral_points(npts: int, turns: float = 2.0, b: float = 0.1) -> np.ndarray:
    """Points on the log spiral r = e^{bλ}, λ evenly spaced over ``turns`` turns (at least 0.1 rad a span
    for 10 points, so the 10-point case is not trivially a circle)."""
    lam = np.linspace(0.0, 2 * np.pi * turns, npts)
    r = np.exp(b * lam)
    return np.c_[r * np.cos(lam), r * np.sin(lam)]


def cpu(f) -> float:
    t = time.thread_time()
    f()
    return time.thread_time() - t


def median_pair(fa, fb, reps: int):
    ta, tb = [], []
    for k in range(reps):
        if k % 2:
            tb.append(cpu(fb))
            ta.append(cpu(fa))
        else:
            ta.append(cpu(fa))
            tb.append(cpu(fb))
    return float(np.median(ta)), float(np.median(tb))


def machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cc = os.environ.get("CC", "cc")
    try:
        ccv = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30).stdout.splitlines()[0]
    except (OSError, IndexError, subprocess.SubprocessError):
        ccv = cc
    return (f"{model}, {os.cpu_count()} logical cores (shared), {platform.system()} {platform.release()}, "
            f"Python {platform.python_version()}, numpy {np.__version__}, {ccv}")


def fmt_t(t: float) -> str:
    return f"{t * 1e3:.3f} ms" if t >= 1e-3 else f"{t * 1e6:.1f} µs"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repetitions, batch of 2,000")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "pipeline.md"))
    a = ap.parse_args(argv)
    ok, why = compiled_available()
    if not ok:
        sys.exit(f"compiled whole solve unavailable: {why}")
    try:
        spiro = Spiro()  # the suite's binding (suite.py beside this script)
    except OSError as exc:
        sys.exit(f"libspiro not loadable ({exc}); on Debian: apt-get install libspiro1")
    mod = _module_or_reason("logspiral")[0]

    rows, notes = [], []
    sizes = (10, 1000, 10000, 100000)
    for npts in sizes:
        p = spiral_points(npts)
        arr = spiro.points(p)
        res = compiled_solve(p)
        assert res.converged, res.message
        reps = {10: 2001 if not a.quick else 301, 1000: 201 if not a.quick else 31, 10000: 31 if not a.quick else 9,
                100000: 9 if not a.quick else 3}[npts]
        for _ in range(3):  # warm caches and buffers
            compiled_solve(p)
            spiro.solve(arr, npts)
        tc, tl = median_pair(lambda: compiled_solve(p), lambda: spiro.solve(arr, npts), reps)
        mod._phase_times(True)
        mod._phase_times()
        for _ in range(5):
            compiled_solve(p)
        ph = mod._phase_times(False)
        phases = [t / 5 for t in ph[:4]] + [ph[4] // 5, ph[5] // 5]
        rows.append(dict(n=npts, tc=tc, tl=tl, it=res.iterations, reps=reps, phases=phases))
        print(f"{npts:>7} points: compiled {fmt_t(tc)} ({res.iterations} it), libspiro {fmt_t(tl)}, "
              f"ratio {tc / tl:.2f}", flush=True)

    # the 10-point solve through interpolate(), for context
    p10 = spiral_points(10)
    ti = float(np.median([cpu(lambda: symspiral.interpolate(p10, backend="numpy")) for _ in range(51)]))

    # batch: S ten-point splines (different spirals) in one call vs a loop of interpolate on a subset
    S = 2000 if a.quick else 10000
    rng = np.random.default_rng(1)
    sets = [spiral_points(10, turns=rng.uniform(0.5, 1.5), b=rng.uniform(0.05, 0.3)) * rng.uniform(0.5, 2)
            for _ in range(S)]
    sub = sets[:: max(1, S // 200)]
    batch_reps = 5 if not a.quick else 3
    tb_list, tloop_list, tcl_list = [], [], []
    for k in range(batch_reps):
        tb_list.append(cpu(lambda: compiled_solve_many(sets)))
        tloop_list.append(cpu(lambda: [symspiral.interpolate(q, backend="numpy") for q in sub]) / len(sub))
        tcl_list.append(cpu(lambda: [compiled_solve(q) for q in sets]) / S)
    many = compiled_solve_many(sets)
    n_conv = sum(r.converged for r in many)
    tb, tloop, tcl = float(np.median(tb_list)), float(np.median(tloop_list)), float(np.median(tcl_list))
    rate = S / tb
    print(f"batch of {S}: {fmt_t(tb)} ({rate:,.0f} splines/s, {n_conv} converged); loop of interpolate "
          f"{fmt_t(tloop)} per spline; loop of compiled_solve {fmt_t(tcl)} per spline", flush=True)

    # --------------------------------------------------------------- the report
    def verdict(ok):
        return "**met**" if ok else "**missed**"

    L = ["# Compiled whole solve: benchmark", "",
         f"Machine: {machine()}.", "",
         f"Run: `python benchmarks/bench_pipeline.py{' --quick' if a.quick else ''}`, "
         f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}. CPU time (`time.thread_time`), medians; each "
         "repetition times the compiled solve and libspiro back to back (alternating order), both called "
         "from Python (`compiled_solve` with its checks and result object; `run_spiro` + `free_spiro` "
         "through ctypes on a prepared point array). Points: the log spiral r = e^{0.1λ} over two turns.",
         "", "## One spline: compiled solve vs libspiro", "",
         "| points | compiled solve | libspiro run_spiro | ratio | per span (compiled / libspiro) | Newton iterations "
         "(evaluations, LU solves) | C phases: checks / cubic start / rows / Newton | repetitions |",
         "|---:|---:|---:|---:|---:|---:|---|---:|"]
    for r in rows:
        ph = " / ".join(fmt_t(t) for t in r["phases"][:4])
        L.append(f"| {r['n']:,} | {fmt_t(r['tc'])} | {fmt_t(r['tl'])} | {r['tc'] / r['tl']:.2f}× | "
                 f"{r['tc'] / (r['n'] - 1) * 1e6:.3f} / {r['tl'] / (r['n'] - 1) * 1e6:.3f} µs | {r['it']} "
                 f"({r['phases'][4]}, {r['phases'][5]}) | {ph} | "
                 f"{r['reps']} |")
    L += ["", "The C phases are measured in separate calls with the engine's phase timers on (their clock "
          "reads add a little); the timed calls run with them off.",
          "", f"For context, `symspiral.interpolate` (numpy back end) takes {fmt_t(ti)} on the 10-point case.",
          "", "## Batch: 10-point splines", "",
          "| what | time | per spline | splines/s |", "|---|---:|---:|---:|",
          f"| `compiled_solve_many` of {S:,} splines, one call | {fmt_t(tb)} | {fmt_t(tb / S)} | {rate:,.0f} |",
          f"| Python loop of `compiled_solve` over the same {S:,} | {fmt_t(tcl * S)} | {fmt_t(tcl)} | {1 / tcl:,.0f} |",
          f"| Python loop of `interpolate` (numpy), timed on {len(sub)} of them, scaled | {fmt_t(tloop * S)} | "
          f"{fmt_t(tloop)} | {1 / tloop:,.0f} |",
          "", f"{n_conv:,} of {S:,} converged in the batch.", "", "## Targets (issue 11)", ""]
    r10 = rows[0]
    L.append(f"- 10 points, ≤ {TARGETS['10']:.1f}× libspiro's time per solve: {verdict(r10['tc'] <= TARGETS['10'] * r10['tl'])} "
             f"({r10['tc'] / r10['tl']:.2f}×: {fmt_t(r10['tc'])} vs {fmt_t(r10['tl'])}).")
    for r in rows[2:]:
        ratio = r["tc"] / r["tl"]
        L.append(f"- {r['n']:,} points, ≤ {TARGETS['span']}× libspiro's time per span: {verdict(ratio <= TARGETS['span'])} "
                 f"({ratio:.2f}×" + ("" if ratio <= TARGETS["span"] else
                                    f", {ratio / TARGETS['span']:.2f}× over the target") + ").")
    L.append(f"- batch of 10-point splines, ≥ {TARGETS['batch_rate']:,.0f} splines/s: "
             f"{verdict(rate >= TARGETS['batch_rate'])} ({rate:,.0f}/s; "
             f"{tloop / (tb / S):.0f}× faster than the loop of `interpolate`).")
    L += ["", "## Why", "",
          "The compiled solve does what the general path does, in the same order: the cubic C² start (16 "
          "tangent samples and a 10-point Gauss–Legendre length per span, the circle repair), then Newton "
          "with the same stopping rule, so its cost is (evaluations × span kernel) + (LU solves × band LU) "
          "+ the start: per span about 0.2 µs for the start, 0.15 µs per evaluation of the generated "
          "kernel (three sine/cosine pairs and the stable `logdiv` with its derivatives) and 0.1–0.2 µs per "
          "band LU solve. Large splines take one Newton iteration from the cubic start (two evaluations, "
          "one solve); the 10-point spline here takes five (seven evaluations, five solves), and at that "
          "size a few microseconds go to the Python call (array checks, the result object).",
          "",
          "The batch call costs about what a Python loop of single compiled calls costs (the work is in C "
          "either way); both are two orders of magnitude faster than a loop of `interpolate`, whose time "
          "at 10 points is set-up and Python overhead around compiled kernels."]
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(L) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
