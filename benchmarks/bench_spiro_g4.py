"""libspiro's semantics for 'o', '[' and ']' (``symspiral.core.spiro_solve``) against libspiro's ``run_spiro``.

Per list: CPU time (``time.process_time``) of symspiral's solve of libspiro's equations (``spiro_system`` +
``solve_spiro``: the span coefficients) and of libspiro's ``run_spiro`` + ``free_spiro``, interleaved in one
run, best of rounds; Newton steps; the largest distance between the two curves over the list's size (both
integrated exactly from their coefficients).  Then the one-off cost of the default ``from_spiro`` Spline's
first evaluation, whose cubic spans are members of the ``spiro`` family with kernels made on first use.

    python benchmarks/bench_spiro_g4.py [--quick] [--out FILE]
"""

from __future__ import annotations

import argparse
import os
import pathlib
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import symspiral as ss  # noqa: E402
from suite import _Spiro  # noqa: E402
from symspiral.core.spiro_solve import solve_spiro, spiro_system  # noqa: E402
from symspiral.examples import spiro_path  # noqa: E402
from symspiral.spiro import spiro_arguments  # noqa: E402


def _lists(sizes):
    out = {"path1 {oooo}": spiro_path(1), "path2 {oo}": spiro_path(2), "path5 {c[]c[]c[]c}": spiro_path(5)}
    rng = np.random.default_rng(4)
    for n in sizes:
        a = 2 * np.pi * (np.arange(n) + rng.uniform(-0.3, 0.3, n)) / n
        P = np.c_[300 * np.cos(a), 200 * np.sin(a) + 30 * np.cos(3 * a)]
        out[f"closed {n} 'o'"] = [(x, y, "o") for x, y in P]
        ty = ["o" if i % 3 else "c" for i in range(n)]
        for i in range(0, n - 1, 10):  # a straight segment every ten points
            ty[i], ty[i + 1] = "[", "]"
        out[f"closed {n} 'oc[]'"] = [(x, y, t) for (x, y), t in zip(P, ty)]
    return out


def _best(fns, rounds, budget):
    """Best CPU time of each callable, the callables interleaved round by round."""
    best = {k: np.inf for k in fns}
    for _ in range(rounds):
        for k, f in fns.items():
            reps, t0 = 0, time.process_time()
            while True:
                f()
                reps += 1
                dt = time.process_time() - t0
                if dt >= budget:
                    break
            best[k] = min(best[k], dt / reps)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=str(HERE / "results" / "spiro_g4.md"))
    args = ap.parse_args(argv)
    lib = _Spiro()
    sizes = (10, 100) if args.quick else (10, 100, 1000)
    lines = ["| list | symspiral solve (ms) | libspiro run_spiro (ms) | ratio | Newton steps | distance / size |",
             "|---|---:|---:|---:|---:|---:|"]
    for name, cps in _lists(sizes).items():
        pts, opts = spiro_arguments(cps)
        letters = "".join(c[2] for c in cps)[: len(pts)]
        arr = lib.points(pts, letters)

        def ours():
            return solve_spiro(spiro_system(letters, opts["closed"]), pts)

        def theirs():
            lib.solve(arr, len(pts))

        t = _best({"ours": ours, "lib": theirs}, rounds=3, budget=0.05 if args.quick else 0.2)
        sol = ours()
        segs = lib.run(arr, len(pts))
        _, xy1, _, _ = lib.sample(segs, 16, gauss=16)
        _, xy2, _, _ = lib.sample(dict(segs, ks=sol.ks), 16, gauss=16)
        d = np.abs(xy1 - xy2).max() / np.ptp(pts, axis=0).max()
        lines.append(f"| {name} | {1e3 * t['ours']:.3f} | {1e3 * t['lib']:.3f} | {t['ours'] / t['lib']:.2f} | "
                     f"{sol.iterations} | {d:.1e} |")
    # a list not seen before (each point of path1 moved by a fraction of a unit): its cubic spans' kernels are made now
    shift = np.random.default_rng(os.getpid()).uniform(0, 0.5, 6)
    cold = [(x + d, y, t) for (x, y, t), d in zip(spiro_path(1), shift)]
    t0, c0 = time.time(), time.process_time()
    sp = ss.from_spiro(cold)
    sp.position(np.linspace(0, sp.length, 100))
    first = (time.time() - t0, time.process_time() - c0)
    t0 = time.process_time()
    sp.position(np.linspace(0, sp.length, 100))
    again = time.process_time() - t0
    load = os.getloadavg()[0]
    text = "\n".join([
        "# libspiro's 'o', '[', ']' semantics: symspiral's solve against libspiro", "",
        f"CPU time, best of 3 interleaved rounds; load average {load:.1f} on {os.cpu_count()} cores.", "",
        *lines, "",
        f"from_spiro(path1 moved, a list not seen before) and a first evaluation (5 cubic spans, each its own "
        f"`spiro` family member, kernels made on first use): {first[0]:.1f} s wall, {first[1]:.1f} s CPU; "
        f"a second evaluation {1e3 * again:.1f} ms.",
        ""])
    pathlib.Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    pathlib.Path(args.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
