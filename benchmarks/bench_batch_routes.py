"""Small open splines (4-20 points) of rough data: which route ``interpolate`` takes, and its time.

About 200 sets, seeded: jittered superellipses (``bench_spiro.contour``, open), noisy samples of circles and
ellipses, jittered log spirals, random walks with a turn.  For each set: the spline's ``routes``,
``iterations``, whether the general path ran (``core.solver.build_problem`` called: the Python problem, its
cubic start and, where it solves, its Newton) and a digest of its unknowns; then the CPU time of
``interpolate`` on every set, medians of interleaved repetitions.  ``--against DIR`` runs the same in another
checkout (its symspiral package in DIR), the two processes taking turns repetition by repetition, and
compares the digests set by set.

    python benchmarks/bench_batch_routes.py [--reps 5] [--against DIR] [--out FILE]
"""

from __future__ import annotations

import argparse
import hashlib
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = sys.argv[sys.argv.index("--root") + 1] if "--root" in sys.argv[:-1] else str(HERE.parent)
sys.path.insert(0, str(HERE))
sys.path.insert(0, ROOT)


def superellipse(n: int, rng) -> np.ndarray:
    """n points of |x/300|^2.5 + |y/200|^2.5 = 1 at jittered angles (bench_spiro.contour's curve), an arc."""
    a = 2 * np.pi * (np.arange(n) + rng.uniform(-0.3, 0.3, n)) / n * rng.uniform(0.5, 1.0)
    c, s = np.cos(a), np.sin(a)
    return np.c_[300 * np.sign(c) * np.abs(c) ** 0.8, 200 * np.sign(s) * np.abs(s) ** 0.8]


def make_sets(count: int = 200, seed: int = 7) -> list:
    """``count`` seeded sets of 4-20 points, four kinds in turn: (kind, points)."""
    rng = np.random.default_rng(seed)
    sets = []
    for k in range(count):
        n = int(rng.integers(4, 21))
        kind = ("superellipse", "ellipse", "log spiral", "walk")[k % 4]
        if kind == "superellipse":
            p = superellipse(n, rng)
        elif kind == "ellipse":
            a = np.sort(rng.uniform(0, rng.uniform(2, 5.5), n))
            p = np.c_[rng.uniform(1, 3) * np.cos(a), np.sin(a)] + rng.normal(0, 0.02, (n, 2))
        elif kind == "log spiral":
            a = np.linspace(0, rng.uniform(2, 9), n) + rng.uniform(-0.15, 0.15, n)
            p = np.c_[np.cos(a), np.sin(a)] * np.exp(rng.uniform(0.05, 0.3) * a)[:, None]
        else:
            h = np.cumsum(rng.uniform(0.1, 0.6, n - 1))
            d = np.c_[np.cos(h), np.sin(h)] * rng.uniform(0.5, 1.5, (n - 1, 1))
            p = np.vstack([[0.0, 0.0], np.cumsum(d, axis=0)])
        sets.append((kind, np.ascontiguousarray(p, float)))
    return sets


def run_one(ss, solver, p):
    """interpolate(p): (routes, iterations, general path ran, digest of the unknowns and figures, error)."""
    calls = [0]
    orig = solver.build_problem

    def counted(*a, **k):
        calls[0] += 1
        return orig(*a, **k)

    solver.build_problem = counted
    try:
        s = ss.interpolate(p)
    except Exception as exc:  # noqa: BLE001  (recorded: a set that fails fails on both sides alike)
        return (), 0, calls[0] > 0, type(exc).__name__, type(exc).__name__
    finally:
        solver.build_problem = orig
    h = hashlib.sha256()
    for a in (s.rho, s.ds, s.theta, np.asarray(s.residual_history, float)):
        h.update(np.ascontiguousarray(np.asarray(a, float)).tobytes())
    h.update(repr((tuple(s.routes), int(s.iterations), tuple(s.families))).encode())
    return tuple(s.routes), int(s.iterations), calls[0] > 0, h.hexdigest()[:16], ""


def serve(count: int) -> None:
    """One side of --against: the records once, then per ``go`` on stdin the CPU time of each set (a line)."""
    import warnings

    warnings.simplefilter("ignore")
    import symspiral as ss
    from symspiral.core import solver

    sets = make_sets(count)
    recs = [run_one(ss, solver, p) for _, p in sets]
    print(repr(recs), flush=True)
    for line in sys.stdin:
        if line.strip() != "go":
            break
        times = []
        for _, p in sets:
            t = time.process_time()
            for _ in range(3):
                try:
                    ss.interpolate(p)
                except Exception:  # noqa: BLE001
                    pass
            times.append((time.process_time() - t) / 3)
        print(" ".join(f"{x:.9f}" for x in times), flush=True)


def interleaved(script: str, args: list, roots: list, reps: int) -> tuple:
    """``script --serve ARGS --root R`` in one process per checkout root, timed in turn: each process first
    prints the repr of its records, then one line of CPU times per "go".  ``(records, times, load before,
    load after)``, ``times[k]`` the repetitions of root k (also used by bench_mixed.py)."""
    import ast

    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["MPLBACKEND"] = "Agg"
    procs = [subprocess.Popen([sys.executable, str(Path(script).resolve()), "--serve", *args, "--root", r],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env) for r in roots]
    recs = [ast.literal_eval(p.stdout.readline()) for p in procs]
    times = [[] for _ in procs]
    load0 = os.getloadavg()
    try:
        for _ in range(reps):
            for k, p in enumerate(procs):
                p.stdin.write("go\n")
                p.stdin.flush()
                times[k].append([float(x) for x in p.stdout.readline().split()])
    finally:
        for p in procs:
            p.stdin.close()
            p.wait()
    return recs, times, load0, os.getloadavg()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=200)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--against", help="another checkout's root, timed side by side")
    ap.add_argument("--label", default=None)
    ap.add_argument("--out", default=None, help="write the summary (markdown) here as well")
    ap.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--root", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.serve:
        serve(a.count)
        return

    roots = [ROOT] + ([a.against] if a.against else [])
    recs, times, load0, load1 = interleaved(__file__, ["--count", str(a.count)], roots, a.reps)
    kinds = [k for k, _ in make_sets(a.count)]
    med = [np.median(np.array(t), axis=0) for t in times]
    names = ["this checkout"] + ([a.label or a.against] if a.against else [])
    lines = [f"{a.count} sets of 4-20 points, {a.reps} interleaved repetitions (each set 3 times a repetition), CPU "
             f"time, medians; load average before {load0[0]:.2f}, {load0[1]:.2f}, after {load1[0]:.2f}, {load1[1]:.2f}.",
             "", "| checkout | kind | sets | general path | not converged | iterations (mean) | time (sum of medians) "
             "| median per set |", "|---|---|---:|---:|---:|---:|---:|---:|"]
    for name, rec, m in zip(names, recs, med):
        for kind in ("superellipse", "ellipse", "log spiral", "walk", "all"):
            idx = [i for i, k in enumerate(kinds) if kind == "all" or k == kind]
            gen = sum(rec[i][2] for i in idx)
            bad = sum(bool(rec[i][4]) for i in idx)
            its = np.mean([rec[i][1] for i in idx])
            lines.append(f"| {name} | {kind} | {len(idx)} | {gen} | {bad} | {its:.2f} | {m[idx].sum() * 1e3:.2f} ms | "
                         f"{np.median(m[idx]) * 1e6:.1f} µs |")
    if a.against:
        same = [i for i in range(a.count) if recs[0][i][3] == recs[1][i][3]]
        diff = [i for i in range(a.count) if i not in same]
        moved = [i for i in range(a.count) if recs[0][i][2] != recs[1][i][2]]
        lines += ["", f"Same unknowns, residual history, routes and iterations to the bit: {len(same)} of {a.count} "
                  f"sets; differing: {diff or 'none'}. Sets whose general path ran on one side only: "
                  f"{len(moved)} ({', '.join(f'{i} {kinds[i]}' for i in moved[:20])}).",
                  f"Time, this checkout / the other: all sets {med[0].sum() / med[1].sum():.3f}×; the sets that "
                  f"moved {med[0][moved].sum() / med[1][moved].sum() if moved else float('nan'):.3f}× "
                  f"({med[0][moved].sum() * 1e3:.2f} ms against {med[1][moved].sum() * 1e3:.2f} ms)."]
        for i in diff[:10]:
            lines.append(f"- set {i} ({kinds[i]}): {recs[0][i][:2]} against {recs[1][i][:2]}")
    text = "\n".join(lines)
    print(text)
    if a.out:
        Path(a.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
