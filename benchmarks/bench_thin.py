"""The thin path of ``interpolate(points)`` against libspiro's ``run_spiro`` on small open splines.

Side by side, interleaved (the order alternates every repetition), CPU time (``time.thread_time``),
medians: ``symspiral.interpolate(p)`` (the thin path: no options), the same call with an option that
takes the general compiled route (``end_tangents="not-a-knot"``, the default's own value: the route
every call took before the thin path), the compiled solve alone on the same rows and libspiro through
ctypes on a prepared point array ('{' 'c' … '}'), on log-spiral samples of 10, 30 and 100 points.
The default end condition is not-a-knot (spans 0, 1 and n − 2, n − 1 merged); libspiro's '{' … '}' ends
are its own (free ends, constant curvature in the end spans).
Python calls per solve are counted with ``sys.setprofile`` (Python and C calls).

Usage: python benchmarks/bench_thin.py [--quick] [--out benchmarks/results/thin.md]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import symspiral  # noqa: E402
from bench_pipeline import spiral_points  # noqa: E402
from suite import (interleaved, libspiro, load_average, machine_line, python_calls as calls,  # noqa: E402
                   script_arguments, table_head, write_results)
from symspiral.codegen.whole_solve import compiled_available, compiled_solve  # noqa: E402

TARGET = 1.0  # interpolate(points) ≤ 1.0× libspiro at 10 points


def main(argv=None):
    a = script_arguments(__doc__, "thin.md", argv, quick="fewer repetitions")
    ok, why = compiled_available()
    if not ok:
        sys.exit(f"compiled whole solve unavailable: {why}")
    spiro = libspiro()
    load0 = load_average()
    rows = []
    for npts in (10, 30, 100):
        p = spiral_points(npts)
        arr = spiro.points(p)
        thin = symspiral.interpolate(p)
        general = symspiral.interpolate(p, end_tangents="not-a-knot")
        same = all(np.array_equal(np.asarray(getattr(thin, k)), np.asarray(getattr(general, k)))
                   for k in ("rho", "ds", "theta"))
        n = npts - 1  # the default's rows in the compiled solve's terms: no end tangents, spans 0, 1 and n-2, n-1 merged
        fns = {"thin": lambda: symspiral.interpolate(p),
               "general": lambda: symspiral.interpolate(p, end_tangents="not-a-knot"),
               "compiled": lambda: compiled_solve(p, end_tangents="free", merge=[0, n - 2]),
               "libspiro": lambda: spiro.solve(arr, npts)}
        for f in fns.values():  # warm
            for _ in range(20):
                f()
        t = interleaved(fns, 11 if a.quick else 41, clock=time.thread_time)
        c = {k: calls(f) for k, f in fns.items() if k != "libspiro"}
        rows.append(dict(n=npts, t=t, c=c, same=same, it=thin.iterations))
        print(f"{npts:>4} points: thin {t['thin'] * 1e6:.1f} µs ({c['thin']} calls), general "
              f"{t['general'] * 1e6:.1f} µs ({c['general']} calls), compiled_solve {t['compiled'] * 1e6:.1f} µs, "
              f"libspiro {t['libspiro'] * 1e6:.1f} µs: thin/libspiro {t['thin'] / t['libspiro']:.2f}", flush=True)
    L = ["# The thin path of interpolate(points) against libspiro", "",
         f"Machine: {machine_line(load0)} (shared by other jobs: ratios side by side are what to read).", "",
         "CPU time (`time.thread_time`), medians of interleaved repetitions (order rotated each time), each "
         "repetition a loop of calls (about 4 ms). Points: the log spiral r = e^{0.1λ} over two turns. *thin*: "
         "`symspiral.interpolate(p)` (not-a-knot ends); *general*: `interpolate(p, end_tangents=\"not-a-knot\")` "
         "(the same spline through the general compiled route, which every call took before the thin path); "
         "*compiled*: `compiled_solve(p, end_tangents=\"free\", merge=[0, n - 2])` alone (the same rows); *libspiro*: `run_spiro` + `free_spiro` through ctypes on a prepared array. Calls: Python "
         "and C function calls per solve (`sys.setprofile`).", "",
         *table_head(["points", "thin", "general", "compiled_solve", "libspiro", "thin / libspiro", "general / libspiro",
                      "calls thin", "calls general", "bit-identical"], "rrrrrrrrrl")]
    for r in rows:
        t, c = r["t"], r["c"]
        L.append(f"| {r['n']} | {t['thin'] * 1e6:.1f} µs | {t['general'] * 1e6:.1f} µs | {t['compiled'] * 1e6:.1f} µs "
                 f"| {t['libspiro'] * 1e6:.1f} µs | {t['thin'] / t['libspiro']:.2f}× | "
                 f"{t['general'] / t['libspiro']:.2f}× | {c['thin']} | {c['general']} | {'yes' if r['same'] else 'NO'} |")
    r10 = rows[0]["t"]
    verdict = "met" if r10["thin"] <= TARGET * r10["libspiro"] else "not met"
    L += ["", f"Target: `interpolate` ≤ {TARGET:.1f}× libspiro at 10 points: **{verdict}** "
          f"({r10['thin'] / r10['libspiro']:.2f}×).", ""]
    write_results(a.out, "\n".join(L) + "\n")


if __name__ == "__main__":
    main()
