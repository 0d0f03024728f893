"""Benchmark part b (scaling); see ``suite.py``.  Usage: python benchmarks/bench_scaling.py [--quick]

``--large`` instead measures the large-n targets of issue 26 and writes ``results/scaling.md``: the open
log spiral of ``bench_closed.py`` (20 turns) with the default not-a-knot ends at 10,000 points against
libspiro's ``run_spiro`` ('{' 'c' … '}') per span, CPU time (``time.process_time``), medians of interleaved
repetitions; and at 10⁶ points one ``interpolate`` per process (after a 100-point warm-up: CPU time and
the process's peak RSS), not-a-knot and ``end_tangents="cubic"``, the processes of this checkout and of
``--base`` (another checkout, e.g. the parent commit's worktree) alternating; with ``--base`` the 1,000 and
10,000-point rows too are measured in alternating processes of the two checkouts (``--reps`` each).

    python benchmarks/bench_scaling.py --large [--base /path/to/other/checkout] [--reps 3]
"""

import argparse
import os
import pathlib
import statistics
import subprocess
import sys
from pathlib import Path

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))  # suite.py beside this script
sys.path.insert(1, str(ROOT))  # a checkout used without installing

from suite import run_benchmarks  # noqa: E402

TARGET_10K, TARGET_CPU, TARGET_MB = 0.4, 1.0, 1024.0

# one interpolate of n points of the 20-turn log spiral, in a fresh process: CPU s, peak RSS MB, iterations,
# the engine's Newton steps (band LU solves) and evaluations
_HUGE = """
import resource, sys, time, numpy as np, symspiral as ss
from symspiral.codegen.whole_solve import _module_or_reason
n, ends = int(sys.argv[1]), sys.argv[2]
a = np.linspace(0.0, 40 * np.pi, n)
p = np.c_[np.cos(a), np.sin(a)] * np.exp(0.01 * a)[:, None]
kw = {} if ends == "not-a-knot" else {"end_tangents": ends}
ss.interpolate(p[:100], **kw)
mod = _module_or_reason("logspiral")[0]
mod._phase_times(True)
t = time.process_time()
sp = ss.interpolate(p, **kw)
t = time.process_time() - t
chord = mod._resolves() if hasattr(mod, "_resolves") else 0
ph = mod._phase_times(False)
print(t, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, sp.iterations, ph[5] - chord, ph[4], chord,
      *ph[:4])
"""


def huge(root: Path, n: int, ends: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(root))
    # run in the checkout's folder: `python -c` puts the working folder first on sys.path
    r = subprocess.run([sys.executable, "-c", _HUGE, str(n), ends], capture_output=True, text=True, env=env,
                       cwd=str(root), check=True)
    t, mem, its, lu, ev, chord, *ph = r.stdout.split()
    return dict(cpu=float(t), rss=float(mem), it=int(its), lu=int(lu), ev=int(ev), chord=int(chord),
                ph=[float(v) for v in ph])


# open_10k in a fresh process of the checkout on PYTHONPATH (this folder's suite.py for the timing and libspiro)
_SMALL = """
import json, sys
sys.path.insert(0, sys.argv[1])
import bench_scaling as b
sys.path.remove(str(b.ROOT)) if str(b.ROOT) != sys.argv[2] else None
import symspiral
assert symspiral.__file__.startswith(sys.argv[2]), symspiral.__file__
print(json.dumps({str(k): v for k, v in b.open_10k(int(sys.argv[3])).items()}))
"""


def small_in(root: Path, reps: int) -> dict:
    """:func:`open_10k` in a process of the checkout ``root`` (symspiral and libspiro side by side there)."""
    import json

    env = dict(os.environ, PYTHONPATH=str(root))
    r = subprocess.run([sys.executable, "-c", _SMALL, str(HERE), str(root), str(reps)], capture_output=True,
                       text=True, env=env, cwd=str(root), check=True)
    return {int(k): v for k, v in json.loads(r.stdout.splitlines()[-1]).items()}


def open_10k(reps: int) -> dict:
    import time

    import numpy as np

    import symspiral as ss
    from suite import Spiro, interleaved

    spiro = Spiro()
    out = {}
    for n in (1000, 10_000):
        a = np.linspace(0.0, 40 * np.pi, n)
        p = np.c_[np.cos(a), np.sin(a)] * np.exp(0.01 * a)[:, None]
        arr = spiro.points(p)
        fns = {"symspiral": lambda: ss.interpolate(p), "libspiro": lambda: spiro.solve(arr, n)}
        out[n] = interleaved(fns, reps, clock=time.process_time)
        out[n]["it"] = ss.interpolate(p).iterations
    return out


def large(args) -> None:
    from suite import load_average, machine_line

    load0 = load_average()
    roots = [("this checkout", ROOT)] + ([("base", Path(args.base).resolve())] if args.base else [])
    if args.base:  # each checkout's processes alternating, symspiral and libspiro interleaved in each
        smalls = {name: [] for name, _ in roots}
        for rep in range(args.reps):
            for name, root in (roots if rep % 2 == 0 else roots[::-1]):
                smalls[name].append(small_in(root, args.reps_small))
    else:
        smalls = {"this checkout": [open_10k(args.reps_small)]}
    runs = {(k, e): [] for k, _ in roots for e in ("not-a-knot", "cubic")}
    for rep in range(args.reps):  # alternating: this checkout's processes and the base's under the same load
        order = roots if rep % 2 == 0 else roots[::-1]
        for name, root in order:
            for ends in ("not-a-knot", "cubic"):
                runs[name, ends].append(huge(root, 10**6, ends))
                r = runs[name, ends][-1]
                print(f"{name} {ends}: {r['cpu']:.2f} s, {r['rss']:.0f} MB", flush=True)
    L = ["# Large n: the open log spiral against libspiro, and 10⁶ points", "",
         f"Machine: {machine_line(load0)} (shared: read the ratios, measured side by side).", "",
         "Points: the 20-turn log spiral r = e^{0.01λ} of `bench_closed.py`, open; `interpolate(p)` (the default "
         "not-a-knot ends). CPU time (`time.process_time`).", "",
         "## Per span against libspiro", "",
         f"Medians of {args.reps_small} interleaved repetitions (calls batched to about 4 ms); libspiro: "
         f"`run_spiro` + `free_spiro` through ctypes ('{{' 'c' … '}}'). Target at 10,000 points ≤ {TARGET_10K}× "
         "libspiro per span."
         + (f" Each code in {args.reps} processes, the two codes' alternating: times the medians over them, the "
            "ratio the median of each process's own ratio." if args.base else ""), "",
         "| code | points | symspiral | libspiro | per span: symspiral, libspiro | ratio | iterations |",
         "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    ratio = {}
    for name, runs_s in smalls.items():
        for n in runs_s[0]:
            s = statistics.median(r[n]["symspiral"] for r in runs_s)
            lib = statistics.median(r[n]["libspiro"] for r in runs_s)
            ratio[name, n] = statistics.median(r[n]["symspiral"] / r[n]["libspiro"] for r in runs_s)
            L.append(f"| {name} | {n:,} | {s * 1e3:.2f} ms | {lib * 1e3:.2f} ms | {s / (n - 1) * 1e6:.2f} µs, "
                     f"{lib / (n - 1) * 1e6:.2f} µs | {ratio[name, n]:.2f}× | {runs_s[0][n]['it']} |")
    if args.base:
        L += ["", "Per-span ratio, this checkout / base: " + ", ".join(
            f"{n:,} points {ratio['this checkout', n] / ratio['base', n]:.2f}×" for n in smalls["base"][0]) + "."]
    L += ["", "## 10⁶ points, one solve per process", "",
          f"Medians of {args.reps} processes per row (after a 100-point warm-up in the same process); peak RSS "
          "from `resource.getrusage`; band LU solves, steps with the last step's factors (chord steps, no LU) and "
          "evaluations by the engine's own counters; the engine's CPU time per phase (its own clock: checks and "
          "layout, cubic start, rows and band layout, Newton with the finish), the rest is Python. "
          + (f"*base*: {args.base_label or 'the checkout at `' + args.base + '`'}, its processes alternating with "
             "this checkout's. " if args.base else "")
          + f"Targets (not-a-knot): ≤ {TARGET_CPU:.0f} s, ≤ 1 GB.", "",
          "| code | ends | CPU | peak RSS | iterations | LU solves | chord steps | evaluations "
          "| checks, cubic, rows, Newton | targets |",
          "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- | --- |"]
    for (name, ends), rs in runs.items():
        cpu = statistics.median(r["cpu"] for r in rs)
        rss = statistics.median(r["rss"] for r in rs)
        r0 = rs[0]
        ok = "" if ends != "not-a-knot" else \
            f"time {'met' if cpu <= TARGET_CPU else 'missed'}, memory {'met' if rss <= TARGET_MB else 'missed'}"
        L.append(f"| {name} | {ends} | {cpu:.2f} s ({min(r['cpu'] for r in rs):.2f}–{max(r['cpu'] for r in rs):.2f}) "
                 f"| {rss:.0f} MB | {r0['it']} | {r0['lu']} | {r0['chord']} | {r0['ev']} | "
                 + ", ".join(f"{statistics.median(r['ph'][k] for r in rs):.2f}" for k in range(4)) + f" s | {ok} |")
    if args.base:  # the side-by-side ratio, which the machine's load affects less than the times
        med = {k: statistics.median(r["cpu"] for r in rs) for k, rs in runs.items()}
        L += ["", "CPU time, this checkout / base (medians above): " + ", ".join(
            f"{e} {med['this checkout', e] / med['base', e]:.2f}×" for e in ("not-a-knot", "cubic")) + "."]
    out = Path(args.out)
    out.write_text("\n".join(L) + "\n", encoding="utf-8")
    print("\n".join(L))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter run (scaling stops at 10,000 points)")
    ap.add_argument("--large", action="store_true", help="the large-n targets (results/scaling.md)")
    ap.add_argument("--base", default=None, help="--large: another checkout to run side by side")
    ap.add_argument("--base-label", default=None, help="--large: what --base is, for the results file")
    ap.add_argument("--reps", type=int, default=3, help="--large: processes per 10^6 row")
    ap.add_argument("--reps-small", type=int, default=9, help="--large: repetitions at 1,000 and 10,000 points")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    if a.large:
        a.out = a.out or str(HERE / "results" / "scaling.md")
        large(a)
    else:
        run_benchmarks("quick" if a.quick else "full", out=a.out or str(HERE / "results"), parts=("b",))
