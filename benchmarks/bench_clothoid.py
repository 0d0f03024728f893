"""Clothoid and quadrature-family benchmarks (standalone script; the package does not import it).

1. ``kind="auto"`` on y = sin(x) with 1 % and 5 % noise at 300, 3,000 and 30,000 points: CPU time,
   peak resident memory and outcome, each solve in its own process under a memory cap and a time limit
   (so a failure is one line, not a lost run).
2. Span-kernel throughput of the clothoid (closed-form chord) and of LAC(α = 2) (quadrature chord),
   C against numpy: CPU time per call, medians of interleaved repeats, on the spans of a solved spline
   and on random spans.
3. A clothoid G2 spline (``kind="clothoid"``) through 10,000 points against libspiro's ``run_spiro`` (its
   Euler spirals are clothoids) on the same points: CPU time per span, medians of interleaved repeats.

Usage: python benchmarks/bench_clothoid.py [--quick] [--out results/clothoid.md]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
CHILD = r"""
import json, resource, sys, time
import numpy as np
import symspiral
assert symspiral.__file__.startswith(sys.argv[5]), symspiral.__file__
limit = int(sys.argv[4])
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
import symspiral as ss
n, noise = int(sys.argv[1]), float(sys.argv[2])
rng = np.random.default_rng(int(sys.argv[3]))
x = np.linspace(0.0, 4 * np.pi, n)
y = np.sin(x) + noise * rng.standard_normal(n)
out = {}
t0 = time.process_time()
try:
    s = ss.interpolate(np.c_[x, y], kind="auto")
    out.update(outcome="converged" if s.converged else "not converged", iterations=int(s.iterations),
               residual=float(s.residual), loops=len(s.warnings) if hasattr(type(s), "warnings") else "n/a",
               clothoid_spans=int(sum(f == "clothoid" for f in s.families)))
except MemoryError as exc:
    out.update(outcome="MemoryError", message=str(exc)[:200])
except Exception as exc:
    out.update(outcome=type(exc).__name__, message=str(exc).splitlines()[0][:200])
out["cpu_s"] = time.process_time() - t0
out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
"""


def solve_case(n: int, noise: float, timeout: float, mem_gb: float, seed: int = 1, root: str | None = None) -> dict:
    """One solve in a child process importing symspiral from ``root`` (default: this checkout)."""
    env = dict(os.environ, PYTHONPATH=str(root or HERE.parent))
    t0 = time.monotonic()
    try:
        p = subprocess.run([sys.executable, "-c", CHILD, str(n), str(noise), str(seed), str(int(mem_gb * 2**30)),
                            str(Path(root or HERE.parent).resolve())],
                           capture_output=True, text=True, timeout=timeout, env=env,
                           cwd=str(root or HERE.parent))  # `python -c` puts the working folder first on sys.path
    except subprocess.TimeoutExpired:
        return {"outcome": f"killed after {timeout:.0f} s wall", "cpu_s": float("nan"), "peak_mb": float("nan")}
    wall = time.monotonic() - t0
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return {"outcome": f"process failed (exit {p.returncode}): {p.stderr.strip().splitlines()[-1:]}",
                "cpu_s": float("nan"), "peak_mb": float("nan"), "wall_s": wall}
    out = json.loads(lines[-1])
    out["wall_s"] = wall
    return out


def _spans_of(kind: str, n: int):
    import symspiral as ss

    x = np.linspace(0.0, 4 * np.pi, n + 1)
    s = ss.interpolate(np.c_[x, np.sin(x)], kind=kind)
    a, b = s.span_end_values()
    th = s.theta
    dp = np.diff(s.points, axis=0)
    return np.ascontiguousarray(np.stack([a, b, s.ds, th[:-1], th[1:], dp[:, 0], dp[:, 1]]))


def _random_spans(kind: str, m: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    if kind == "clothoid":
        a, b = rng.uniform(-2, 2, m), rng.uniform(-2, 2, m)
    else:
        a = rng.uniform(0.5, 3, m)
        b = a * rng.uniform(0.5, 2, m)
    L = rng.uniform(0.1, 2, m)
    return np.ascontiguousarray(np.stack([a, b, L, rng.uniform(-3, 3, m), rng.uniform(-3, 3, m),
                                          rng.normal(size=m), rng.normal(size=m)]))


def kernel_throughput(family, X: np.ndarray, repeats: int) -> dict:
    """Median CPU time per call (numpy, C) of ``span_stacked`` on X, repeats interleaved."""
    from symspiral.codegen.kernels import family_kernels

    ks = {bk: family_kernels(family, bk) for bk in ("numpy", "c")}
    for k in ks.values():
        k.span_stacked(X)  # warm (compilation)
    # alternate two argument sets: the numpy clothoid twins reuse an evaluation on equal arguments,
    # which a repeated identical call would measure instead of the kernel
    X2 = X.copy()
    X2[2] *= 1 + 1e-9
    times = {bk: [] for bk in ks}
    for r in range(repeats):
        for bk, k in ks.items():
            Xr = X if r % 2 == 0 else X2
            t0 = time.thread_time()
            k.span_stacked(Xr)
            times[bk].append(time.thread_time() - t0)
    med = {bk: float(np.median(v)) for bk, v in times.items()}
    m = X.shape[1]
    return {"spans": m, "numpy_us_per_span": 1e6 * med["numpy"] / m, "c_us_per_span": 1e6 * med["c"] / m,
            "speedup": med["numpy"] / med["c"]}


def spiro_comparison(npts: int, repeats: int) -> dict:
    """``interpolate(kind="clothoid")`` against libspiro on ``npts`` points of a log spiral (the points of
    ``bench_pipeline.py``), CPU time medians of interleaved repeats (alternating which goes first)."""
    import symspiral as ss

    sys.path.insert(0, str(HERE))
    from bench_pipeline import median_pair, spiral_points
    from suite import _spiro

    spiro, why = _spiro()
    if spiro is None:
        return {"error": why}
    pts = spiral_points(npts)
    arr = spiro.points(pts)
    sp = ss.interpolate(pts, kind="clothoid")  # warm: kernels, caches
    ours, theirs = median_pair(lambda: ss.interpolate(pts, kind="clothoid"), lambda: spiro.solve(arr, npts), repeats)
    n = npts - 1
    return {"points": npts, "ours_s": ours, "spiro_s": theirs, "ratio": ours / theirs, "iterations": int(sp.iterations),
            "converged": bool(sp.converged), "families": sorted(set(sp.families)),
            "ours_us_span": 1e6 * ours / n, "spiro_us_span": 1e6 * theirs / n}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="300 and 3,000 points only, fewer repeats")
    ap.add_argument("--timeout", type=float, default=120.0, help="wall-clock limit per solve, seconds")
    ap.add_argument("--mem-gb", type=float, default=4.0, help="address-space cap per solve, GB")
    ap.add_argument("--out", default=str(HERE / "results" / "clothoid.md"))
    ap.add_argument("--before", default=None, metavar="ROOT",
                    help="also solve each case with the symspiral checkout at ROOT (e.g. the previous version)")
    ap.add_argument("--solves-only", action="store_true", help="skip the kernel throughput part")
    ap.add_argument("--kernels-only", action="store_true", help="skip the solves")
    a = ap.parse_args(argv)
    sizes = (300, 3000) if a.quick else (300, 3000, 30000)
    lines = ["# Clothoid and quadrature-family benchmarks", "",
             f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.machine()}, "
             f"{os.cpu_count()} cores (shared), Python {platform.python_version()}, numpy {np.__version__}", "",
             "## kind=\"auto\" on y = sin(x), x in [0, 4π], Gaussian noise in y", "",
             f"Each solve in its own process, address space capped at {a.mem_gb:g} GB, {a.timeout:.0f} s wall limit.",
             "Peak memory is the process's maximum resident set (includes the interpreter and imports, ~150 MB); "
             "wall time includes importing and the one-time sympy derivation of the kernels (~7 s).", "",
             "| points | noise | outcome | iterations | clothoid spans | loops reported | CPU s | wall s | peak MB |",
             "| ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
    if a.before:
        lines[-2] = "| version " + lines[-2]
        lines[-1] = "| --- " + lines[-1]
    for n in (() if a.kernels_only else sizes):
        for noise in (0.01, 0.05):
            for label, root in ((("this", None), ("before", a.before)) if a.before else (("", None),)):
                r = solve_case(n, noise, a.timeout, a.mem_gb, root=root)
                outcome = r["outcome"] + (f": {r['message']}" if r.get("message") else "")
                lines.append((f"| {label} " if a.before else "")
                             + f"| {n} | {noise:.0%} | {outcome} | {r.get('iterations', '')} "
                             f"| {r.get('clothoid_spans', '')} | {r.get('loops', '')} | {r['cpu_s']:.2f} "
                             f"| {r.get('wall_s', float('nan')):.1f} | {r['peak_mb']:.0f} |")
                print(lines[-1], flush=True)
    if a.solves_only:
        Path(a.out).write_text("\n".join(lines) + "\n")
        print(f"wrote {a.out}")
        return
    repeats = 5 if a.quick else 15
    lines += ["", "## Span kernels: C against numpy (CPU time per span, median of interleaved repeats)", "",
              "| family (chord) | spans | numpy µs/span | C µs/span | C speed-up |", "| --- | ---: | ---: | ---: | ---: |"]
    cases = [("clothoid (closed form), spans of a clothoid spline through sin(x)", "clothoid", _spans_of("clothoid", 3000)),
             ("clothoid (closed form), random spans, κL up to 4 in size", "clothoid", _random_spans("clothoid", 20000)),
             ("logspiral (closed form, for scale), random spans", "logspiral", _random_spans("logspiral", 20000)),
             ("lac:2 (quadrature), random spans", "lac:2", _random_spans("lac:2", 5000))]
    from symspiral.families.clothoid import QUADRATURE

    cases.append(("clothoid (quadrature, as before), random spans", QUADRATURE, _random_spans("clothoid", 2000)))
    for label, fam, X in cases:
        r = kernel_throughput(fam, X, repeats if "quadrature, as" not in label else 3)
        lines.append(f"| {label} | {r['spans']} | {r['numpy_us_per_span']:.3f} | {r['c_us_per_span']:.3f} "
                     f"| {r['speedup']:.1f}× |")
        print(lines[-1], flush=True)
    lines += ["", "## A clothoid G2 spline of 10,000 points against libspiro (CPU time, median of interleaved repeats)",
              "", "| points | `interpolate(kind=\"clothoid\")` | libspiro `run_spiro` | ratio | per span | target |",
              "| ---: | ---: | ---: | ---: | ---: | --- |"]
    r = spiro_comparison(10000, 5 if a.quick else 11)
    if "error" in r:
        lines.append(f"| 10000 | error: {r['error']} | | | | |")
    else:
        lines.append(f"| {r['points']} | {1e3 * r['ours_s']:.1f} ms ({r['iterations']} iterations) "
                     f"| {1e3 * r['spiro_s']:.1f} ms | {r['ratio']:.2f}× | {r['ours_us_span']:.2f} / "
                     f"{r['spiro_us_span']:.2f} µs | ≤ 1.0×: {'met' if r['ratio'] <= 1.0 else 'missed'} |")
    print(lines[-1], flush=True)
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text("\n".join(lines) + "\n")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
