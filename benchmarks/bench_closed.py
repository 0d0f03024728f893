"""Closed and open contours: symspiral's ``interpolate`` against libspiro's ``run_spiro``, side by side.

Closed: n G2 points of a jittered superellipse (``bench_spiro.contour``) as ``interpolate(p, closed=True,
kind=...)`` for clothoid and log-spiral spans, against the same points as a closed Spiro list of 'c' points
(with clothoid spans, the same G2 spline: the span lengths are compared).  Open: the same points as an open
curve, ``interpolate(p)`` and ``kind="clothoid"`` against '{', 'c' …, '}'.  Time per solve and per span, CPU
time (``time.process_time``), medians of repetitions that run every solver once in a rotating order (calls
batched to about 4 ms).  Then 10⁶ points, open and closed, each in its own process: CPU time of one
``interpolate`` and the process's peak RSS (``resource.getrusage``).  ``--verify``: the 10,000-point closed
splines written to JSON, read back and checked by ``symspiral.verify`` (about 30-90 s of CPU each).
Writes ``benchmarks/results/closed.md`` (or ``--out``).

    python benchmarks/bench_closed.py [--quick] [--verify] [--out FILE] [--base CHECKOUT [--base-label TEXT]]
        [--huge-reps N]

``--base``: the million-point processes of another checkout (e.g. main's) alternating with this one's,
``--huge-reps`` of each (default 1), and their ratio.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE))

import symspiral as ss  # noqa: E402
from bench_pipeline import spiral_points  # noqa: E402
from bench_spiro import contour  # noqa: E402
from suite import (Spiro, fmt_t, interleaved, libspiro, load_average, machine_line, python_calls,  # noqa: E402
                   script_arguments, table_head, table_row, write_results)  # (one binding, one loop, one table)

KINDS = ("clothoid", "logspiral")
TARGET_CLOSED, TARGET_OPEN_10K = 1.0, 0.4


def bench_closed(spiro, n: int, reps: int) -> dict:
    p = contour(n)
    arr = spiro.points(p, "c" * n)
    fns = {k: (lambda k=k: ss.interpolate(p, closed=True, kind=k)) for k in KINDS}
    fns["libspiro"] = lambda: spiro.solve(arr, n)
    t = interleaved(fns, reps)
    sps = {k: ss.interpolate(p, closed=True, kind=k) for k in KINDS}
    # Python calls per solve: the one-call path, and the compiled route it replaced (which an option the
    # thin path does not take still goes: end_tangents="cubic", the same spline)
    thin = {k: (lambda k=k: ss.interpolate(p, closed=True, kind=k)) for k in KINDS}
    before = {k: (lambda k=k: ss.interpolate(p, closed=True, kind=k, end_tangents="cubic")) for k in KINDS}
    for f in (*thin.values(), *before.values()):  # warm: first-call look-ups are not counted
        f()
        f()
    calls = {k: (python_calls(thin[k]), python_calls(before[k])) for k in KINDS}
    L = Spiro.sample(spiro.run(arr, n), 2)[3]  # libspiro's segment lengths: the same G2 clothoid spline
    return dict(n=n, spans=n, t=t, it={k: sps[k].iterations for k in KINDS}, calls=calls,
                ds_rel=float(np.abs(L / sps["clothoid"].ds - 1).max()))


def bench_open(spiro, n: int, reps: int, spiral: bool = False) -> dict:
    p = spiral_points(n) if spiral else contour(n)
    arr = spiro.points(p)
    fns = {"default": lambda: ss.interpolate(p), "clothoid": lambda: ss.interpolate(p, kind="clothoid"),
           "libspiro": lambda: spiro.solve(arr, n)}
    t = interleaved(fns, reps)
    # Python calls per solve: the thin paths, and the compiled route they replace (still taken with
    # end_tangents="not-a-knot" said, the same spline)
    thin = {"default": fns["default"], "clothoid": fns["clothoid"]}
    before = {"default": lambda: ss.interpolate(p, end_tangents="not-a-knot"),
              "clothoid": lambda: ss.interpolate(p, kind="clothoid", end_tangents="not-a-knot")}
    for f in (*thin.values(), *before.values()):  # warm: first-call look-ups are not counted
        f()
        f()
    calls = {k: (python_calls(thin[k]), python_calls(before[k])) for k in thin}
    return dict(n=n, spans=n - 1, t=t, curve="log spiral" if spiral else "superellipse", calls=calls,
                it={"default": ss.interpolate(p).iterations,
                                           "clothoid": ss.interpolate(p, kind="clothoid").iterations},
                fam=sorted(set(ss.interpolate(p).families)))


_HUGE = """
import resource, sys, time, warnings, numpy as np, symspiral as ss
n, closed = int(sys.argv[1]), sys.argv[2] == "closed"
def points(n):
    if closed:  # an ellipse, evenly in angle
        a = 2 * np.pi * np.arange(n) / n
        return np.c_[3 * np.cos(a), 2 * np.sin(a)]
    a = np.linspace(0.0, 40 * np.pi, n)  # the log spiral of bench_general.bench_scaling, 20 turns
    return np.c_[np.cos(a), np.sin(a)] * np.exp(0.01 * a)[:, None]
ss.interpolate(points(100), closed=closed)
p = points(n)
t = time.process_time()
sp = ss.interpolate(p, closed=closed)
t = time.process_time() - t
print(t, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, sp.iterations, sp.families[0])
"""


def bench_huge(n: int, closed: bool, root: Path = ROOT) -> dict:
    env = dict(os.environ, PYTHONPATH=str(root))
    # run in the checkout's folder: `python -c` puts the working folder first on sys.path
    r = subprocess.run([sys.executable, "-c", _HUGE, str(n), "closed" if closed else "open"], capture_output=True,
                       text=True, env=env, cwd=str(root), check=True)
    t, mem, its, fam = r.stdout.split()
    return dict(n=n, closed=closed, cpu=float(t), rss=float(mem), it=int(its), fam=fam)


def bench_huge_sides(n: int, base: str | None, reps: int) -> list:
    """10^6 points, open and closed, one process per solve: this checkout's processes and (``base``, another
    checkout) the base's alternating, ``reps`` of each; the medians (CPU, peak RSS) per code and curve."""
    import statistics

    roots = [("this checkout", ROOT)] + ([("base", Path(base).resolve())] if base else [])
    runs = {(name, closed): [] for name, _ in roots for closed in (False, True)}
    for rep in range(reps):
        for name, root in roots if rep % 2 == 0 else roots[::-1]:
            for closed in (False, True):
                runs[name, closed].append(bench_huge(n, closed, root))
    out = []
    for (name, closed), rs in runs.items():
        r = dict(rs[0], code=name, cpu=statistics.median(x["cpu"] for x in rs),
                 rss=statistics.median(x["rss"] for x in rs), lo=min(x["cpu"] for x in rs),
                 hi=max(x["cpu"] for x in rs), reps=len(rs))
        out.append(r)
    return out


def verify_10k() -> list:
    out = []
    p = contour(10000)
    with tempfile.TemporaryDirectory() as tmp:
        for kind in KINDS:
            path = Path(tmp) / f"closed-{kind}.json"
            ss.interpolate(p, closed=True, kind=kind).to_json(path)
            t = time.process_time()
            rep = ss.verify(ss.Spline.from_json(path))
            out.append(dict(kind=kind, verified=rep.verified, cpu=time.process_time() - t,
                            backward=rep.backward_error, worst=rep.worst_equation, digits=rep.digits))
    return out


def report(closed, opened, huge, verified, quick: bool, load0: str, huge_base: str | None = None) -> str:
    L = ["# Closed and open contours: symspiral `interpolate` against libspiro `run_spiro`", "",
         f"Machine: {machine_line(load0)}; libspiro through ctypes (Debian `libspiro1`). "
         f"{'Quick run (few repetitions). ' if quick else ''}"
         "CPU time (`time.process_time`), medians of repetitions interleaved across the solvers (each repetition "
         "runs every solver once, in a rotating order, calls batched to about 4 ms); the whole call (checks, "
         "solve, `Spline`, loop check) against `run_spiro` + `free_spiro` on the same points.", "",
         "## Closed contours (G2 points of a jittered superellipse)", "",
         "symspiral: `interpolate(p, closed=True, kind=...)` (one call of the compiled engine's `thin` entry: the "
         "contour framed, solved by a bordered band LU with the seam's two unknowns as border columns, scaled and "
         "screened for loops in C); Python calls per solve counted with `sys.setprofile`, in brackets those of the "
         "compiled route that call took before (still taken with `end_tangents=\"cubic\"`, the same spline); libspiro: the same points as a closed list of 'c' points. "
         f"Target ≤ {TARGET_CLOSED:.1f}× libspiro for both kinds.", "",
         *table_head(["points", "clothoid", "log spiral", "libspiro 'c'", "clothoid / libspiro", "log spiral / libspiro",
                      "iterations clothoid / log spiral", "Python calls clothoid / log spiral (the route before)",
                      "span lengths vs libspiro (clothoid)", "target"], "rrrrrrrrrl")]
    for r in closed:
        t, c = r["t"], r["calls"]
        rc, rl = t["clothoid"] / t["libspiro"], t["logspiral"] / t["libspiro"]
        ok = "met" if max(rc, rl) <= TARGET_CLOSED else "missed"
        L.append(table_row(f"{r['n']:,}", fmt_t(t["clothoid"]), fmt_t(t["logspiral"]), fmt_t(t["libspiro"]),
                           f"{rc:.2f}×", f"{rl:.2f}×", f"{r['it']['clothoid']} / {r['it']['logspiral']}",
                           f"{c['clothoid'][0]} / {c['logspiral'][0]} ({c['clothoid'][1]} / {c['logspiral'][1]})",
                           f"{r['ds_rel']:.1e}", ok))
    L += ["", "## Open curves", "",
          "The same superellipse points, open, and the log spiral r = e^{0.1λ} over two turns of `bench_pipeline.py`. "
          "symspiral: `interpolate(p)` (the default kind, `auto`: its families in the table; not-a-knot ends) and "
          "`kind=\"clothoid\"` (both one call of the engine's `thin` entry where the compiled solve converges; "
          "the default's log-spiral run that heads for a pole goes on to the clothoid's `thin` call); Python calls "
          "per solve counted with `sys.setprofile`, in brackets those of the general compiled route (taken with "
          "`end_tangents=\"not-a-knot\"` said, the same spline; before this thin path `kind=\"clothoid\"` took it, "
          "and the default's pole went through its clothoid solve); "
          "libspiro: '{', 'c' …, '}'. Time per span = time per solve / spans. "
          f"Target at 10,000 points ≤ {TARGET_OPEN_10K}× libspiro per span.", "",
          *table_head(["points", "curve", "default", "clothoid", "libspiro", "default / libspiro", "clothoid / libspiro",
                       "per span: default, libspiro", "iterations default / clothoid",
                       "Python calls default / clothoid (the general compiled route)", "default's families"],
                      "rlrrrrrrrrl")]
    for r in opened:
        t, m, c = r["t"], r["spans"], r["calls"]
        L.append(table_row(f"{r['n']:,}", r["curve"], fmt_t(t["default"]), fmt_t(t["clothoid"]), fmt_t(t["libspiro"]),
                           f"{t['default'] / t['libspiro']:.2f}×", f"{t['clothoid'] / t['libspiro']:.2f}×",
                           f"{fmt_t(t['default'] / m)}, {fmt_t(t['libspiro'] / m)}",
                           f"{r['it']['default']} / {r['it']['clothoid']}",
                           f"{c['default'][0]} / {c['clothoid'][0]} ({c['default'][1]} / {c['clothoid'][1]})",
                           ", ".join(r["fam"])))
    if huge:
        L += ["", "## A million points (each in its own process)", "",
              f"One `interpolate` after a 100-point warm-up; CPU time and the process's peak RSS "
              f"(`resource.getrusage`), medians of {huge[0]['reps']} processes (range in brackets)"
              + (f"; *base*: {huge_base}, its processes alternating with this checkout's" if huge_base else "")
              + ". Targets: ≤ 1 s, ≤ 1 GB.", "",
              *table_head(["code", "points", "curve", "CPU", "peak RSS", "iterations", "targets"], "lrlrrrl")]
        for r in huge:
            ok = "met" if r["cpu"] <= 1.0 and r["rss"] <= 1024 else "missed"
            curve = "closed ellipse" if r["closed"] else "open log spiral, 20 turns"
            L.append(table_row(r["code"], f"{r['n']:,}", f"{curve} ({r['fam']})",
                               f"{r['cpu']:.2f} s ({r['lo']:.2f}–{r['hi']:.2f})", f"{r['rss']:.0f} MB", r["it"], ok))
        if huge_base:
            med = {(r["code"], r["closed"]): r["cpu"] for r in huge}
            L += ["", "CPU time, this checkout / base: " + ", ".join(
                f"{c} {med['this checkout', k] / med['base', k]:.2f}×" for c, k in (("open", False), ("closed", True)))
                + "."]
    if verified:
        L += ["", "## The 10,000-point closed splines in mpmath (`symspiral.verify`, 50 digits)", "",
              *table_head(["kind", "verified", "worst residual (units of u·T; the bound is 4)", "worst equation",
                           "digits", "CPU"], "llrlrr")]
        for v in verified:
            L.append(table_row(v["kind"], v["verified"], f"{v['backward']:.2f}", v["worst"], f"{v['digits']:.1f}",
                               f"{v['cpu']:.0f} s"))
    return "\n".join(L) + "\n"


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    opts = {}
    for key in ("--base", "--base-label", "--huge-reps"):  # valued options of this script alone
        if key in argv:
            i = argv.index(key)
            opts[key] = argv[i + 1]
            del argv[i:i + 2]
    a = script_arguments(__doc__, "closed.md", argv, quick="few repetitions, 10 and 100 points, no million",
                         flags={"--verify": "also verify the 10,000-point closed splines in mpmath"})
    spiro = libspiro()
    warnings.simplefilter("ignore")
    load0 = load_average()
    sizes = (10, 100) if a.quick else (10, 100, 10000)
    reps = (lambda n: 3) if a.quick else (lambda n: 21 if n < 10000 else 7)
    closed, opened = [], []
    for n in sizes:  # closed and open of one size one after the other, under the same load
        closed.append(bench_closed(spiro, n, reps(n)))
        print(f"closed {n}: " + ", ".join(f"{k} {fmt_t(v)}" for k, v in closed[-1]["t"].items()), flush=True)
        for spiral in (False, True):
            opened.append(bench_open(spiro, n, reps(n), spiral))
            print(f"open {opened[-1]['curve']} {n}: " + ", ".join(f"{k} {fmt_t(v)}" for k, v in opened[-1]["t"].items()),
                  flush=True)
    huge = [] if a.quick else bench_huge_sides(10**6, opts.get("--base"), int(opts.get("--huge-reps", 1)))
    for r in huge:
        print(f"10^6 {r['code']} {'closed' if r['closed'] else 'open'}: {r['cpu']:.2f} s, {r['rss']:.0f} MB", flush=True)
    verified = verify_10k() if a.verify else []
    label = (opts.get("--base-label") or f"the checkout at `{opts['--base']}`") if "--base" in opts else None
    write_results(a.out, report(closed, opened, huge, verified, a.quick, load0, label))


if __name__ == "__main__":
    main()
