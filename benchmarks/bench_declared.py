"""Declared segment families against the built-in clothoid: CPU time, warm and cold, side by side.

Four families the package does not ship, declared in a few lines (``DECLARATIONS`` below): the
Bloss transition κ(t) = a + (b − a)(3t² − 2t³), a quintic one κ(t) = a + (b − a)(10t³ − 15t⁴ + 6t⁵)
(polynomial headings: one Gauss–Legendre rule per span, its order from an a priori bound), the
sinusoidal railway transition κ(t) = a + (b − a)(t − sin(2πt)/(2π)) and a rational one
κ(t) = a + (b − a) t/(2 − t) (headings with sin and log: the adaptive 8/16-node panels), all
curvature-valued with chords by quadrature inside the compiled whole solve, against
``kind="clothoid"`` (closed-form chord) on the same points (y = sin(x), x in [0, 4π]) at 10, 1,000
and 10,000 points.

* warm: one process, every kind solved once first (kernels compiled or loaded), then repeats
  interleaved (kinds and sizes in turn), CPU time (``time.process_time``) per ``interpolate``, medians;
* cold: a fresh child process per solve, the disk cache warm (one child per kind is run first and not
  counted), children interleaved over kinds and sizes; each child reports the CPU time of its first
  ``interpolate`` call (after ``import symspiral`` and the family's declaration) and of a second one;
  the parent reads the child's whole CPU time (user + system, ``resource.getrusage``).

Usage: python benchmarks/bench_declared.py [--quick] [--out results/declared.md]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

#: the declarations, as a user writes them (each child runs only its own kind's)
DECLARATIONS = {
    "clothoid": "",
    "bloss": "from symspiral.families import Family, register_family\n"
             "register_family(Family(name='bloss', curvature=lambda t, a, b: a + (b - a) * (3 * t**2 - 2 * t**3)))\n",
    "quintic": "from symspiral.families import Family, register_family\n"
               "register_family(Family(name='quintic', curvature=lambda t, a, b: "
               "a + (b - a) * (10 * t**3 - 15 * t**4 + 6 * t**5)))\n",
    "sine_transition": "import sympy as sp\nfrom symspiral.families import Family, register_family\n"
                       "register_family(Family(name='sine_transition', curvature=lambda t, a, b: "
                       "a + (b - a) * (t - sp.sin(2 * sp.pi * t) / (2 * sp.pi))))\n",
    "rational": "from symspiral.families import Family, register_family\n"
                "register_family(Family(name='rational', curvature=lambda t, a, b: a + (b - a) * t / (2 - t)))\n",
}
KINDS = tuple(DECLARATIONS)

CHILD = r"""
import json, sys, time
import numpy as np
import symspiral
assert symspiral.__file__.startswith(sys.argv[3]), symspiral.__file__
from symspiral import interpolate
exec(sys.argv[4])
kind, n = sys.argv[1], int(sys.argv[2])
x = np.linspace(0.0, 4 * np.pi, n)
pts = np.c_[x, np.sin(x)]
t0 = time.process_time()
s = interpolate(pts, kind=kind, end_tangents="cubic")
t1 = time.process_time()
interpolate(pts, kind=kind, end_tangents="cubic")
t2 = time.process_time()
print(json.dumps({"first": t1 - t0, "second": t2 - t1, "iterations": int(s.iterations),
                  "derived": "symspiral.symbolic.derive" in sys.modules}))
"""


def points(n: int) -> np.ndarray:
    x = np.linspace(0.0, 4 * np.pi, n)
    return np.c_[x, np.sin(x)]


def child(kind: str, n: int) -> dict:
    """One cold solve in a fresh process; its own figures and its whole CPU time."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("PYTHONDONTWRITEBYTECODE", None)  # the byte code cached as an installed package has it
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run([sys.executable, "-c", CHILD, kind, str(n), str(ROOT), DECLARATIONS[kind]],
                       capture_output=True, text=True,
                       env=env, cwd=str(ROOT), timeout=900)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise RuntimeError(f"child {kind} {n} failed: {p.stderr.strip()[-2000:]}")
    out = json.loads(p.stdout.strip().splitlines()[-1])
    out["process"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return out


def warm(sizes, repeats: int) -> dict:
    import symspiral as ss

    for code in DECLARATIONS.values():
        exec(code, {})  # noqa: S102  (the script's own declarations)
    data = {n: points(n) for n in sizes}
    from symspiral.codegen.whole_solve import _module_or_reason

    info = {}
    for kind in KINDS:
        mod = _module_or_reason(kind)[0]  # the loaded module: its counters of span evaluations and LU solves
        for n in sizes:
            ss.interpolate(data[n], kind=kind, end_tangents="cubic")  # kernels built or loaded, caches warm
            mod._phase_times(True)
            s = ss.interpolate(data[n], kind=kind, end_tangents="cubic")
            counts = mod._phase_times(False)[4:]
            info[kind, n] = (int(s.iterations), int(counts[0]), int(counts[1]))
    times = {(k, n): [] for k in KINDS for n in sizes}
    for r in range(repeats):
        order = KINDS if r % 2 == 0 else KINDS[::-1]
        for n in sizes:
            for kind in order:
                t = time.process_time()
                ss.interpolate(data[n], kind=kind, end_tangents="cubic")
                times[kind, n].append(time.process_time() - t)
    return {key: (statistics.median(v), info[key]) for key, v in times.items()}


def cold(sizes, rounds: int) -> dict:
    for kind in KINDS:  # the disk cache warm: kernels generated and compiled once, not counted
        child(kind, sizes[0])
    runs = {(k, n): [] for k in KINDS for n in sizes}
    for r in range(rounds):
        order = KINDS if r % 2 == 0 else KINDS[::-1]
        for n in sizes:
            for kind in order:
                runs[kind, n].append(child(kind, n))
    out = {}
    for key, rs in runs.items():
        out[key] = {f: statistics.median(x[f] for x in rs) for f in ("first", "second", "process")}
        out[key]["derived"] = any(x["derived"] for x in rs)
    return out


def machine() -> str:
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = ", load average %.1f" % os.getloadavg()[0] if hasattr(os, "getloadavg") else ""
    return f"{model}, {os.cpu_count()} cores (shared{load}), Python {platform.python_version()}, numpy {np.__version__}"


def fmt(s: float) -> str:
    return f"{1e3 * s:.2f} ms"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--out", default=str(HERE / "results" / "declared.md"))
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    sizes = (10, 1000, 10000)
    reps, rounds = (5, 2) if args.quick else (21, 5)
    w = warm(sizes, reps)
    c = cold(sizes, rounds)
    lines = ["# Declared families against the built-in clothoid", "",
             time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()) + ", " + machine(), "",
             "`python benchmarks/bench_declared.py` — CPU time; warm: medians of "
             f"{reps} interleaved repeats in one process; cold: medians of {rounds} fresh processes per cell, "
             "interleaved, disk cache warm (the kernels loaded as recorded: no derivation, no compiler run).", "",
             "Families (declared in the script, not shipped): `bloss` κ = a + (b − a)(3t² − 2t³); "
             "`quintic` κ = a + (b − a)(10t³ − 15t⁴ + 6t⁵); `sine_transition` κ = a + (b − a)(t − sin(2πt)/(2π)); "
             "`rational` κ = a + (b − a) t/(2 − t). Points: y = sin(x), x ∈ [0, 4π].", "",
             "| points | kind | Newton steps | evaluations / LU solves | warm solve | × clothoid | cold first solve "
             "| cold / warm | cold process (whole child) | derived in the child |",
             "| ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
    for n in sizes:
        base = w["clothoid", n][0]
        for kind in KINDS:
            t, (it, ev, lu) = w[kind, n]
            cc = c[kind, n]
            lines.append(f"| {n:,} | {kind} | {it} | {ev} / {lu} | {fmt(t)} | {t / base:.2f}× | {fmt(cc['first'])} | "
                         f"{cc['first'] / t:.1f}× | {fmt(cc['process'])} | {'yes' if cc['derived'] else 'no'} |")
    lines += ["", "`interpolate` runs with its defaults but the paper's cubic end tangents (`end_tangents=\"cubic\"`), "
              "the same for every kind: a declared family's not-a-knot ends fall back to them, and the clothoid's "
              "compiled solve has no merged ends. Evaluations / LU solves: the span rows and Jacobian evaluated, and "
              "band LU solves, in one solve (Newton, its polish and the finish), from the module's counters.", "",
              "What the declared families' compiled solve does now (measured with the engine's phase timers and "
              "counters, `perf` and cProfile while it was built, 1,000 points): (1) a heading polynomial in t "
              "(`bloss`, `quintic`) takes one Gauss–Legendre rule per span, with the fewest nodes that the bound "
              "of Trefethen's Theorem 19.3 on Bernstein ellipses, evaluated from the heading's coefficients in "
              "2t − 1, proves accurate to 2^-63 of the span (5–7 nodes for `bloss`, 7–9 for `quintic` here) instead "
              "of the adaptive panels' 16 + 8 node evaluations (kept for `sine_transition` and `rational`); the span "
              "kernel over 999 spans of a 1,000-point solution: clothoid 0.08 ms, bloss 0.36 → 0.17 ms, quintic "
              "0.79 → 0.36 ms, sine_transition 0.58–0.60 ms, rational 1.0–1.1 ms. (2) The rounding-level finish is left out when "
              "Newton's last step was a full one (it cut the residual a thousandfold) from r1 with r1³/r0² ≤ 1e-19, "
              "and stops after a step that does not halve the rounding ratio and ends at most 2: before, it took "
              "1–3 steps at every size chasing the double rows' own rounding (ratios 1.24, 1.11, 1.01, 1.52 for "
              "bloss at 1,000 points; 2.5, 1.53, 1.53 at 10,000), each an evaluation and an LU solve. (3) The loop "
              "check's turning (65 heading samples per span, 0.58 ms of a 1,000-point bloss solve) is |θ(1)| where "
              "the coefficients show the heading monotone. Backward errors (`ss.verify`, 30 digits) of bloss and "
              "quintic solves of 10 to 1,000 points on four point sets stay 0.1–1.4 u T_i, as before (0.1–1.6).", "",
              "Before (2026-12-20 19:42, load 0.4–1.5, the same interleaved CPU-time medians over 11 repeats, "
              "1,000 points): bloss 3.12×, quintic 7.70×, sine_transition 5.59×, rational 8.99× the clothoid; "
              "bloss 4 evaluations / 3 LU solves, quintic 6 / 5. The script's own run at 19:14 (load 1.6): bloss "
              "3.08 ms warm, 3.33×, cold first solve 16.41 ms (5.3× warm).", "",
              "Measured and not taken: the clothoid's solution as the start of a declared family's Newton (the linear "
              "member with the same end curvatures) saves a Newton step in 1 of 24 cases (bloss, quintic, "
              "sine_transition on a sine wave, a spiral, a random walk and an ellipse arc of 100 and 1,000 points: "
              "only bloss on the 100-point random walk) and costs a clothoid solve every time. The Jacobian shares "
              "each node's cos/sin with the rows already (one generated function per node).", "",
              "The cold first solve is timed after `from symspiral import interpolate`, which loads the solve's "
              "modules (the Spline, the compiled-solve driver, diagnostics: ~3 ms, moved there from the first "
              "solve; numpy's Gauss–Legendre rule of the cubic, whose `np.polynomial` import cost ~4 ms, is made "
              "at first use); what is left in it is the manifest's look-up (the source fingerprint's stats and "
              "digest memo, the compiler's identity, the module file's SHA-256), loading the compiled module from "
              "the cache and the first call's page faults and first-use caches. The whole child adds the "
              "interpreter's start, `import numpy`, `import symspiral`, that import and the declaration "
              "(`sine_transition`'s imports sympy for `sp.sin`).", ""]
    text = "\n".join(lines)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
