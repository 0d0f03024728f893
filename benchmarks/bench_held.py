"""What the held solves' rounding-level finish and the compiled clothoid solve's G1 retry cost
(standalone script; the package does not import it).

1. A million points, each solve in its own process (one ``interpolate`` after a 100-point warm-up):
   the closed ellipse (``closed=True``), the open 20-turn log spiral with the default not-a-knot ends,
   and the same spiral with ``end_tangents="cubic"`` (``bench_closed.py``'s curves).  CPU time
   (``time.process_time``), this checkout against ``--before ROOT`` (another checkout), the two run
   alternately, the order swapped every repetition; the engine's counts of evaluations and LU solves.
2. ``kind="clothoid"`` with the default ends on 100 seeded random walks
   (``np.cumsum(default_rng(s).normal(size=(n, 2)), 0)``) of 10, 60 and 1,000 points: how many the
   compiled solve brings to convergence (the spline ``interpolate`` returns came from it), how many
   ``interpolate`` solves at all, and its CPU time, for both checkouts.

Usage: python benchmarks/bench_held.py --before ROOT [--reps 3] [--walks 100] [--out benchmarks/results/held.md]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
from suite import load_average, machine_line  # noqa: E402

_HUGE = r'''
import sys, time, warnings, numpy as np, symspiral as ss
warnings.simplefilter("ignore")
n, case = int(sys.argv[1]), sys.argv[2]
closed = case == "closed"
kw = {"end_tangents": "cubic"} if case == "cubic" else {}
def points(n):
    if closed:  # an ellipse, evenly in angle
        a = 2 * np.pi * np.arange(n) / n
        return np.c_[3 * np.cos(a), 2 * np.sin(a)]
    a = np.linspace(0.0, 40 * np.pi, n)  # the log spiral of bench_closed, 20 turns
    return np.c_[np.cos(a), np.sin(a)] * np.exp(0.01 * a)[:, None]
ss.interpolate(points(100), closed=closed, **kw)
p = points(n)
from symspiral.codegen.whole_solve import _module_or_reason
mod = _module_or_reason("logspiral")[0]
mod._phase_times(True)
t = time.process_time()
sp = ss.interpolate(p, closed=closed, **kw)
t = time.process_time() - t
ph = mod._phase_times(False)
print(t, sp.iterations, ph[4], ph[5])
'''

_WALKS = r'''
import sys, time, warnings, numpy as np, symspiral as ss
import symspiral.core.fast as F
warnings.simplefilter("ignore")
n, S = int(sys.argv[1]), int(sys.argv[2])
real = F.interpolate_compiled
last = []
def spy(points, options, tol, maxiter):
    out = real(points, options, tol, maxiter)
    last.append(out[0])
    return out
F.interpolate_compiled = spy
compiled = solved = 0
t = 0.0
for s in range(S):
    p = np.cumsum(np.random.default_rng(s).normal(size=(n, 2)), 0)
    last.clear()
    t0 = time.process_time()
    try:
        sp = ss.interpolate(p, kind="clothoid")
    except Exception:
        sp = None
    t += time.process_time() - t0
    solved += sp is not None
    compiled += sp is not None and any(x is sp for x in last)
print(compiled, solved, t)
'''

CASES = {"closed": "closed ellipse", "open": "open 20-turn log spiral, not-a-knot ends",
         "cubic": "open 20-turn log spiral, cubic ends"}


def run(code: str, root: str, *args) -> list:
    env = dict(os.environ, PYTHONPATH=root, MPLBACKEND="Agg")
    # run in the checkout's folder: ``python -c`` puts the working folder first on sys.path
    out = subprocess.run([sys.executable, "-c", code, *map(str, args)], env=env, capture_output=True, text=True,
                         check=True, cwd=root)
    return out.stdout.split()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", required=True, help="the checkout to compare with (its root folder)")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--walks", type=int, default=100)
    ap.add_argument("--out", default=str(HERE / "results" / "held.md"))
    a = ap.parse_args(argv)
    roots = {"before": str(Path(a.before).resolve()), "after": str(ROOT)}
    load0 = load_average()
    huge = {}
    for r in range(a.reps):
        for case in CASES:
            for name in (list(roots) if r % 2 == 0 else list(roots)[::-1]):
                t, it, ev, lu = run(_HUGE, roots[name], 10**6, case)
                huge.setdefault((case, name), []).append((float(t), int(it), int(ev), int(lu)))
                print(case, name, t, "evaluations", ev, "LU", lu, flush=True)
    walks = {}
    for n in (10, 60, 1000):
        for name in roots:
            c, s, t = run(_WALKS, roots[name], n, a.walks)
            walks[(n, name)] = (int(c), int(s), float(t))
            print("walks", n, name, c, s, t, flush=True)
    L = ["# Held solves finished to rounding level; the compiled clothoid solve's G1 retry", "",
         f"Machine: {machine_line(load0)}. CPU time (`time.process_time`); *before*: {roots['before']}.", "",
         "## A million points (each solve in its own process, before and after alternately)", "",
         "| curve | before | after | after / before | evaluations, LU solves (before → after) |",
         "| --- | ---: | ---: | ---: | --- |"]
    for case, label in CASES.items():
        b, f = huge[(case, "before")], huge[(case, "after")]
        tb, tf = statistics.median(x[0] for x in b), statistics.median(x[0] for x in f)
        L.append(f"| {label} | {tb:.2f} s | {tf:.2f} s | {tf / tb:.2f}× | {b[0][2]}, {b[0][3]} → {f[0][2]}, {f[0][3]} |")
    L += ["", f"Medians of {a.reps}; all runs: " + "; ".join(
        f"{c} {n} " + ", ".join(f"{x[0]:.2f}" for x in huge[(c, n)]) for c in CASES for n in roots) + ".", "",
          f"## `kind=\"clothoid\"`, default ends, {a.walks} seeded random walks", "",
          "| points | solved compiled (before → after) | solved by interpolate | interpolate CPU (before → after) |",
          "| ---: | ---: | ---: | ---: |"]
    for n in (10, 60, 1000):
        b, f = walks[(n, "before")], walks[(n, "after")]
        L.append(f"| {n:,} | {b[0]} → {f[0]} | {b[1]} → {f[1]} | {b[2]:.2f} s → {f[2]:.2f} s |")
    L += ["", f"Load average after: {load_average()}."]
    Path(a.out).write_text("\n".join(L) + "\n")
    print("\n".join(L))


if __name__ == "__main__":
    main()
