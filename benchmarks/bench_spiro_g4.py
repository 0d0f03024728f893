"""libspiro's semantics for 'o', '[' and ']' (``symspiral.core.spiro_solve``) against libspiro's ``run_spiro``.

Per list: CPU time (``time.process_time``) of symspiral's solve of libspiro's equations (``spiro_system`` +
``solve_spiro``: the span coefficients) and of libspiro's ``run_spiro`` + ``free_spiro``, interleaved in one
run, best of rounds; Newton steps; the largest distance between the two curves over the list's size (both
integrated exactly from their coefficients).  Then the first evaluation of a new list: a fresh process
(the kernel cache warm from an earlier process with a different list) solves a 20-point open 'o' list
with ``from_spiro`` and evaluates it at 200 points; its cubic spans are members ``spiro:p,q`` of one family
whose kernels take p, q as arguments, so nothing is derived or compiled.

    python benchmarks/bench_spiro_g4.py [--quick] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import textwrap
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


_FIRST = textwrap.dedent("""
    import json, sys, time
    c0 = time.process_time()
    import numpy as np
    import symspiral as ss
    c1 = time.process_time()
    rng = np.random.default_rng(int(sys.argv[1]))
    a = np.linspace(0, 1.6 * np.pi, 20)
    P = np.c_[300 * np.cos(a) + rng.uniform(-5, 5, 20), 200 * np.sin(a) + rng.uniform(-5, 5, 20)]
    cps = [(x, y, t) for (x, y), t in zip(P, ["{"] + ["o"] * 18 + ["}"])]
    t0, c2 = time.time(), time.process_time()
    sp = ss.from_spiro(cps)
    sp.position(np.linspace(0, sp.length, 200))
    print(json.dumps({"import_cpu": c1 - c0, "wall": time.time() - t0, "cpu": time.process_time() - c2,
                      "sympy": "sympy" in sys.modules}))
""")


def _first_evaluation(seed: int) -> dict:
    """One fresh process: a new 20-point 'o' list solved and evaluated (after a warm-up process on another list)."""
    env = dict(os.environ, PYTHONPATH=str(HERE.parent) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    for s in (seed + 10_000, seed):  # the first warms the kernel cache with a different list
        out = subprocess.run([sys.executable, "-c", _FIRST, str(s)], capture_output=True, text=True, env=env,
                             check=True, timeout=900)
    return json.loads(out.stdout.strip().splitlines()[-1])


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
    firsts = [_first_evaluation(seed) for seed in (os.getpid(), os.getpid() + 1, os.getpid() + 2)]
    load = os.getloadavg()[0]
    text = "\n".join([
        "# libspiro's 'o', '[', ']' semantics: symspiral's solve against libspiro", "",
        f"CPU time, best of 3 interleaved rounds; load average {load:.1f} on {os.cpu_count()} cores.", "",
        *lines, "",
        "symspiral's solve is one compiled call where a C compiler is found (`symspiral.core.spiro_c`: evaluation, "
        "dense or band LU step, libspiro's stopping rules). With the numpy evaluation, per-list index arrays "
        "rebuilt and SuperLU per step, the same table read 19-51x libspiro at up to 10 points, 9.3-9.5x at 100 and "
        "3.8-4.7x at 1,000 (load 13.6).", "",
        "A new 20-point open 'o' list (19 cubic spans) in a fresh process, kernel cache warm from an earlier "
        "process with a different list: `import symspiral`, `from_spiro`, and 200 positions, three runs:",
        "",
        "| run | import (s CPU) | from_spiro + first evaluation (s wall / s CPU) | sympy imported |",
        "|---|---:|---:|---|",
        *[f"| {i + 1} | {r['import_cpu']:.2f} | {r['wall']:.3f} / {r['cpu']:.3f} | {r['sympy']} |"
          for i, r in enumerate(firsts)],
        "",
        "Before the family took p, q as kernel arguments (each cubic span its own member with its own kernels), the "
        "same measurement gave 20.4 s and 30.5 s wall, 8.3 s CPU (the compiler's own time not counted in CPU).",
        ""])
    pathlib.Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    pathlib.Path(args.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
