"""What the default not-a-knot ends cost: ``kind="clothoid"`` against the cubic's ends and libspiro, and
``kind="auto"``'s outliers (standalone script; the package does not import it).

1. ``interpolate(p, kind="clothoid")`` (not-a-knot ends: spans 0, 1 and n − 2, n − 1 merged) against
   ``end_tangents="cubic"`` and libspiro's ``run_spiro`` ('{' 'c' … '}', its own ends) on the same points
   (y = sin(x) over two periods) at 10, 100, 1,000 points: CPU time (``time.thread_time``), medians of
   interleaved repetitions (the order rotated every repetition).
2. ``kind="auto"`` on 96 seeded point sets (sines with 1 % noise, unevenly sampled sines, ellipse arcs,
   random walks, cubic polynomials; 60 convex sets: noisy ellipse arcs, unevenly sampled log spirals, a
   convex bump): the default ends against ``end_tangents="cubic"``,
   each pair timed side by side (medians of 3, interleaved); the sets where the default costs more than
   3× the cubic's ends are listed with the route they took.

Run it once per checkout to compare (``PYTHONPATH=<checkout> python benchmarks/bench_nak.py``).

Usage: python benchmarks/bench_nak.py [--quick] [--out benchmarks/results/nak.md]
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import symspiral  # noqa: E402
from bench_pipeline import machine  # noqa: E402


def interleaved(fns: dict, reps: int, inner: int) -> dict:
    """Median CPU time per call of each function, the order rotated every repetition."""
    names = list(fns)
    t = {k: [] for k in names}
    for r in range(reps):
        order = names[r % len(names):] + names[:r % len(names)]
        for k in order:
            f = fns[k]
            t0 = time.thread_time()
            for _ in range(inner):
                f()
            t[k].append((time.thread_time() - t0) / inner)
    return {k: float(np.median(v)) for k, v in t.items()}


def auto_sets() -> list:
    """(name, points) of the 96 seeded sets of part 2."""
    out = []
    for seed in range(6):
        rng = np.random.default_rng(seed)
        n = int(rng.integers(8, 60))
        x = np.linspace(0, 4 * np.pi, n)
        out.append((f"sine, 1 % noise, seed {seed}, {n} points", np.c_[x, np.sin(x) + 0.01 * rng.standard_normal(n)]))
    for seed in range(6):
        rng = np.random.default_rng(10 + seed)
        n = int(rng.integers(8, 60))
        x = np.sort(rng.uniform(0, 10, n))
        out.append((f"sine, uneven x, seed {10 + seed}, {n} points", np.c_[x, np.sin(x)]))
    for seed in range(6):
        rng = np.random.default_rng(20 + seed)
        n = int(rng.integers(6, 40))
        t = np.sort(rng.uniform(0, 2 * np.pi * 0.9, n))
        a = rng.uniform(1.5, 6)
        out.append((f"ellipse arc {a:.1f}:1, seed {20 + seed}, {n} points", np.c_[a * np.cos(t), np.sin(t)]))
    for seed in range(6):
        rng = np.random.default_rng(30 + seed)
        n = int(rng.integers(6, 40))
        out.append((f"random walk, seed {30 + seed}, {n} points", np.cumsum(rng.normal(size=(n, 2)), 0)))
    for seed in range(6):
        rng = np.random.default_rng(40 + seed)
        n = int(rng.integers(6, 40))
        x = np.linspace(-2, 2, n)
        out.append((f"cubic polynomial, seed {40 + seed}, {n} points", np.c_[x, np.polyval(rng.normal(size=4), x)]))
    for seed in range(60):  # convex data (the compiled log-spiral route): noisy ellipse arcs, spiral samples, a bump
        rng = np.random.default_rng(500 + seed)
        n = int(rng.integers(5, 40))
        if seed % 3 == 0:
            t = np.sort(rng.uniform(0, 2 * np.pi * 0.8, n))
            a = rng.uniform(1.5, 8)
            out.append((f"ellipse arc {a:.1f}:1, 0.3 % noise, seed {500 + seed}, {n} points",
                        np.c_[a * np.cos(t), np.sin(t)] + 0.003 * rng.normal(size=(n, 2))))
        elif seed % 3 == 1:
            lam = np.sort(rng.uniform(0, 4 * np.pi, n))
            r = np.exp(0.15 * lam)
            out.append((f"log spiral, uneven, seed {500 + seed}, {n} points", np.c_[r * np.cos(lam), r * np.sin(lam)]))
        else:
            t = np.sort(rng.uniform(0, np.pi, n))
            out.append((f"convex bump, seed {500 + seed}, {n} points", np.c_[np.cos(t), np.sin(t) ** 3 + 0.2 * np.sin(t)]))
    for seed in (103, 124, 100, 101, 102, 104):
        rng = np.random.default_rng(seed)
        n = int(rng.integers(8, 60))
        x = np.linspace(0, 4 * np.pi, n)
        out.append((f"sine, 1 % noise, seed {seed}, {n} points", np.c_[x, np.sin(x) + 0.01 * rng.standard_normal(n)]))
    return out


def _route(p, **kw) -> str:
    try:
        s = symspiral.interpolate(p, kind="auto", **kw)
    except Exception as exc:  # noqa: BLE001
        return type(exc).__name__
    fams = set(s.families)
    fam = "clothoid" if fams == {"clothoid"} else ("log spiral" if fams == {"logspiral"} else "mixed")
    ends = "merged" if s.constraints and s.constraints[0]["kind"] == "merge" else "tangent"
    return f"{fam} spans, {ends} ends, {s.iterations} iterations"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "nak.md"))
    a = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    try:
        from suite import _Spiro

        spiro = _Spiro()
    except OSError as exc:
        spiro = None
        print(f"libspiro not loadable ({exc}): its column is left out", file=sys.stderr)
    with open("/proc/loadavg") as fh:
        load0 = fh.read().split()[:3]
    rows = []
    for npts in (10, 100, 1000):
        x = np.linspace(0.0, 4 * np.pi, npts)
        p = np.c_[x, np.sin(x)]
        nak = symspiral.interpolate(p, kind="clothoid")
        fns = {"not-a-knot": lambda: symspiral.interpolate(p, kind="clothoid"),
               "cubic": lambda: symspiral.interpolate(p, kind="clothoid", end_tangents="cubic")}
        if spiro is not None:
            arr = spiro.points(p)
            fns["libspiro"] = lambda: spiro.solve(arr, npts)
        for f in fns.values():
            for _ in range(3):
                f()
        reps, inner = {10: (31, 20), 100: (21, 10), 1000: (11, 2)}[npts]
        if a.quick:
            reps = max(5, reps // 3)
        t = interleaved(fns, reps, inner)
        rows.append((npts, t, nak.iterations, [c["kind"] for c in nak.constraints][:1]))
        print(npts, {k: f"{v * 1e3:.3f} ms" for k, v in t.items()}, flush=True)
    outliers, ratios = [], []
    sets = auto_sets()
    for name, p in sets:
        fns = {"default": lambda: _route(p), "cubic": lambda: _route(p, end_tangents="cubic")}
        t = interleaved(fns, 3, 1)
        r = t["default"] / t["cubic"]
        ratios.append(r)
        if r > 3:
            outliers.append((name, t, r, _route(p), _route(p, end_tangents="cubic")))
        print(f"{name}: default {t['default'] * 1e3:.1f} ms, cubic {t['cubic'] * 1e3:.1f} ms ({r:.1f}x)", flush=True)
    with open("/proc/loadavg") as fh:
        load1 = fh.read().split()[:3]
    L = ["# The not-a-knot default's cost: kind='clothoid' compiled, kind='auto' outliers", "",
         f"Machine: {machine()}. Load average "
         f"(1, 5, 15 min) before {', '.join(load0)}, after {', '.join(load1)} (shared: read the ratios).", "",
         "CPU time (`time.thread_time`), medians of interleaved repetitions. Points: y = sin(x) over two "
         "periods. *not-a-knot*: `interpolate(p, kind=\"clothoid\")` (the default ends); *cubic*: "
         "`end_tangents=\"cubic\"`; *libspiro*: `run_spiro` + `free_spiro` through ctypes ('{' 'c' … '}').", "",
         "| points | not-a-knot | cubic | libspiro | not-a-knot / cubic | not-a-knot / libspiro | iterations | ends |",
         "|---:|---:|---:|---:|---:|---:|---:|---|"]
    for npts, t, it, ends in rows:
        ls, tn = t.get("libspiro"), t["not-a-knot"]
        lib = "—" if ls is None else f"{ls * 1e3:.3f} ms"
        rel = "—" if ls is None else f"{tn / ls:.2f}×"
        L.append(f"| {npts:,} | {tn * 1e3:.3f} ms | {t['cubic'] * 1e3:.3f} ms | {lib} | {tn / t['cubic']:.2f}× | "
                 f"{rel} | {it} | {ends[0] if ends else '—'} |")
    L += ["", f"`kind=\"auto\"` on {len(sets)} seeded sets (default ends against `end_tangents=\"cubic\"`, each pair "
          f"interleaved, medians of 3): ratio median {np.median(ratios):.2f}×, largest {max(ratios):.1f}×; "
          f"{len(outliers)} set(s) above 3×" + (":" if outliers else "."), ""]
    if outliers:
        L += ["| set | default | cubic | ratio | default's route | cubic's route |", "|---|---:|---:|---:|---|---|"]
        for name, t, r, ra, rb in outliers:
            L.append(f"| {name} | {t['default'] * 1e3:.1f} ms | {t['cubic'] * 1e3:.1f} ms | {r:.1f}× | {ra} | {rb} |")
    Path(a.out).write_text("\n".join(L) + "\n", encoding="utf-8")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
