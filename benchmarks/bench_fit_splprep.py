"""symspiral.fit against scipy's splprep: CPU time and fairness side by side, and a held-out sweep.

Usage: python benchmarks/bench_fit_splprep.py [--quick] [--out benchmarks/results/fit_splprep.md]

Part 1, time and fairness: a road-like curve y = sin x + 0.3 sin 2.3x on [0, 10] with Gaussian noise of
1e-3 of its size, 2,000 and 100,000 points, tol = 3σ and 6σ.  Each repeat runs, interleaved in one
process, ``symspiral.fit(points, tol)`` and ``splprep`` with ``s`` bisected until its largest distance
equals the fit's (:func:`symspiral.curves.fairness.splprep_at_distance`), and a plain ``splprep`` with
``s = m σ²`` (its usual setting, its largest distance whatever it is).  CPU time is
``time.process_time``; the median over repeats is reported.  Fairness (curvature extrema, ∫κ² ds) is
measured by one function for all three curves and for the exact curve.

Part 2, held-out sweep: seeded random ellipse arcs (axis ratio 1.5–6), closed superellipses, sines
and log spirals of 150–2,000 points, exact (tol 1e-2 … 1e-5 of the size) and noisy (σ = 1e-3 of the
size, tol = 3σ); for each fit: within tol (the reported distance, and a brute-force check against
dense samples), curvature extrema against the exact curve's, loop warnings, CPU time.
"""

from __future__ import annotations

import argparse
import pathlib
import statistics
import sys
import time
import warnings

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # a checkout used without installing
sys.path.insert(0, str(ROOT / "tests"))  # the held-out generator lives with its tests

import symspiral as ss  # noqa: E402
from symspiral.curves.fairness import (bspline_samples, distances_to_bspline, fairness,  # noqa: E402
                                       fairness_of_samples, splprep_at_distance)


def road(m, rng):
    x = np.linspace(0, 10, m)
    q = np.c_[x, np.sin(x) + 0.3 * np.sin(2.3 * x)]
    size = float(np.hypot(*np.ptp(q, axis=0)))
    return q, size


def road_exact_fairness():
    x = np.linspace(0, 10, 20001)
    y = np.sin(x) + 0.3 * np.sin(2.3 * x)
    y1 = np.cos(x) + 0.69 * np.cos(2.3 * x)
    y2 = -np.sin(x) - 1.587 * np.sin(2.3 * x)
    k = y2 / (1 + y1**2) ** 1.5
    s = np.concatenate([[0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    return fairness_of_samples(s, k)


TUNED_UP_TO = 20_000  # the bisection on s runs splprep 20 times: beyond this, plain splprep only


def one_round(q, tol, kind="auto", closed=False):
    """fit, splprep at the fit's distance (up to TUNED_UP_TO points), splprep at s = m σ² (σ = tol / factor
    given by the caller)."""
    c = time.process_time()
    res = ss.fit(q, tol, kind=kind, closed=closed)
    t_fit = time.process_time() - c
    if len(q) > TUNED_UP_TO:
        return res, t_fit, None, float("nan")
    c = time.process_time()
    tck, u, d_sp, _ = splprep_at_distance(q, res.max_distance, iterations=20)
    t_tuned = time.process_time() - c
    return res, t_fit, (tck, u, d_sp), t_tuned


def plain_splprep(q, sigma):
    from scipy.interpolate import splprep

    c = time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tck, u = splprep([q[:, 0], q[:, 1]], s=len(q) * sigma**2, quiet=2)
    t = time.process_time() - c
    d = float(distances_to_bspline(tck, q, u).max())
    return tck, d, t


def time_table(sizes, factors, repeats, seed=0, curve="road", kind="auto"):
    """``curve``: the road, or a held-out family of ``tests/test_fit_heldout.py`` (``"sine:101"``: the family
    and the generator's seed; its exact curve's extrema from there, its ∫κ² not known: nan)."""
    rows = []
    closed = False
    exact = road_exact_fairness() if curve == "road" else None
    for m in sizes:
        for f in factors:
            rng = np.random.default_rng(seed)
            if curve == "road":
                clean, size = road(m, rng)
            else:
                from test_fit_heldout import held_out

                fam, _, hseed = curve.partition(":")
                clean, closed, ext = held_out(np.random.default_rng(int(hseed or 0)), fam, m)
                size = float(np.hypot(*np.ptp(clean, axis=0)))
                exact = {"extrema": ext, "bending": float("nan")}
            sigma = 1e-3 * size
            q = clean + rng.normal(0, sigma, clean.shape)
            tol = f * sigma
            ts, tt, tp = [], [], []
            try:
                ss.fit(q, tol, kind=kind, closed=closed) if m > 20000 and f < 4 else None  # (3σ may be refused)
            except ss.SymspiralError as exc:
                c = time.process_time()
                try:
                    ss.fit(q, tol, kind=kind, closed=closed)
                except ss.SymspiralError:
                    pass
                rows.append(dict(m=m, factor=f, error=str(exc)[:160], fit_t=time.process_time() - c))
                print(f"m={m} tol={f}σ: {exc}", file=sys.stderr, flush=True)
                continue
            for _ in range(repeats):  # interleaved: fit, tuned splprep, plain splprep, again
                res, t_fit, tuned, t_tuned = one_round(q, tol, kind, closed)
                ts.append(t_fit)
                tt.append(t_tuned)
                tck_p, d_p, t_p = plain_splprep(q, sigma)
                tp.append(t_p)
            fr = fairness(res.spline, closed=closed)
            if tuned is not None:
                s, k = bspline_samples(tuned[0])
                fs = fairness_of_samples(s, k)
            else:
                fs, tuned = {"extrema": float("nan"), "bending": float("nan")}, (None, None, float("nan"))
            s, k = bspline_samples(tck_p)
            fp = fairness_of_samples(s, k)
            rows.append(dict(m=m, factor=f, curve=curve, kind=kind, spans=res.n_spans, fit_d=res.max_distance / tol, fit_t=statistics.median(ts),
                             fit_ext=fr["extrema"], fit_bend=fr["bending"], sp_d=tuned[2] / tol,
                             sp_t=statistics.median(tt), sp_ext=fs["extrema"], sp_bend=fs["bending"],
                             pl_d=d_p / tol, pl_t=statistics.median(tp), pl_ext=fp["extrema"], pl_bend=fp["bending"],
                             ex_ext=exact["extrema"], ex_bend=exact["bending"]))
            r = rows[-1]
            print(f"m={m} tol={f}σ: fit {r['fit_t']:.3f} s ({r['spans']} spans, d/tol {r['fit_d']:.2f}, "
                  f"{r['fit_ext']} extrema) | splprep tuned {r['sp_t']:.3f} s ({r['sp_ext']} extrema) | "
                  f"splprep s=mσ² {r['pl_t']:.3f} s (d/tol {r['pl_d']:.2f}, {r['pl_ext']} extrema) | exact "
                  f"{r['ex_ext']}", file=sys.stderr, flush=True)
    return rows


def sweep(n_cases, seed=7):
    from test_fit_heldout import brute_distance, held_out
    from symspiral.errors import LoopWarning

    rng = np.random.default_rng(seed)
    fams = ("ellipse", "superellipse", "sine", "logspiral")
    rows = []
    for k in range(n_cases):
        fam = fams[k % 4]
        m = int(rng.integers(150, 2001))
        q, closed, ext = held_out(rng, fam, m)
        size = float(np.hypot(*np.ptp(q, axis=0)))
        noisy = k % 3 == 2
        if noisy:
            sigma = 1e-3 * size
            q = q + rng.normal(0, sigma, q.shape)
            tol = 3 * sigma
        else:
            tol = size * 10 ** rng.uniform(-5, -2)
        row = dict(family=fam, m=m, noisy=noisy, tol=tol / size, exact_ext=ext)
        c = time.process_time()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", LoopWarning)
            try:
                res = ss.fit(q, tol, closed=closed)
                row.update(ok=res.max_distance <= tol, spans=res.n_spans, d=res.max_distance / tol,
                           brute=brute_distance(res.spline, q)[0] / tol, ext=res.fairness["extrema"])
            except ss.SymspiralError as exc:
                row.update(ok=False, error=str(exc)[:100])
        row["cpu"] = time.process_time() - c
        row["loops"] = sum(issubclass(w.category, LoopWarning) for w in caught)
        rows.append(row)
        print(row, file=sys.stderr, flush=True)
    return rows


def report(times, rows, load) -> str:
    out = ["# fit against splprep (benchmarks/bench_fit_splprep.py)", "",
           f"Machine load average at the start: {load}. CPU time (`time.process_time`), median of interleaved "
           "repeats. Road curve y = sin x + 0.3 sin 2.3x, noise σ = 1e-3 of the size. splprep *tuned*: `s` "
           "bisected to the fit's largest distance; *plain*: `s = m σ²`.", "",
           "| points | tol | fit: CPU s | spans | d/tol | extrema | ∫κ² | splprep tuned: CPU s | extrema | ∫κ² | "
           "splprep plain: CPU s | d/tol | extrema | exact: extrema | ∫κ² |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    if any(r["m"] > TUNED_UP_TO for r in times):
        out.insert(3, f"Above {TUNED_UP_TO:,} points splprep is not tuned (its bisection on `s` runs it 20 times): "
                      "nan there.")
        out.insert(4, "")
    for r in times:
        if "error" in r:
            out.append(f"| {r['m']:,} | {r['factor']}σ | {r['fit_t']:.3f} | – | ConvergenceError: {r['error']} "
                       "| | | | | | | | | | |")
            continue
        out.append(f"| {r['m']:,} | {r['factor']}σ | {r['fit_t']:.3f} | {r['spans']} | {r['fit_d']:.2f} | {r['fit_ext']} | "
                   f"{r['fit_bend']:.3f} | {r['sp_t']:.3f} | {r['sp_ext']} | {r['sp_bend']:.3f} | {r['pl_t']:.3f} | "
                   f"{r['pl_d']:.2f} | {r['pl_ext']} | {r['ex_ext']} | {r['ex_bend']:.3f} |")
    if rows:
        ok = [r for r in rows if r["ok"]]
        ex = [r for r in rows if not r["noisy"]]
        no = [r for r in rows if r["noisy"]]
        fair = [r for r in ok if not r["noisy"] and r["ext"] <= r["exact_ext"]]
        out += ["", f"Held-out sweep: {len(rows)} cases; within tol: exact {sum(r['ok'] for r in ex)}/{len(ex)}, "
                f"noisy (3σ) {sum(r['ok'] for r in no)}/{len(no)}; exact cases with no more curvature extrema "
                f"than the exact curve: {len(fair)}/{sum(r['ok'] for r in ex)}; loop warnings: "
                f"{sum(r['loops'] for r in rows)}; CPU s median {statistics.median(r['cpu'] for r in rows):.2f}, "
                f"largest {max(r['cpu'] for r in rows):.2f}.", "",
                "| family | points | noisy | tol/size | within | spans | d/tol | brute/tol | extrema fit / exact | CPU s |",
                "|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            out.append(f"| {r['family']} | {r['m']} | {'yes' if r['noisy'] else 'no'} | {r['tol']:.1e} | "
                       f"{'yes' if r['ok'] else 'NO: ' + r.get('error', '')} | {r.get('spans', '')} | "
                       f"{r.get('d', float('nan')):.2f} | {r.get('brute', float('nan')):.2f} | "
                       f"{r.get('ext', '')} / {r['exact_ext']} | {r['cpu']:.2f} |")
    return "\n".join(out) + "\n"


def main():
    import os

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2,000 points only, one repeat, 12 held-out cases")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "fit_splprep.md"))
    ap.add_argument("--sizes", default=None, help="comma-separated point counts (default 2000,100000)")
    ap.add_argument("--repeats", type=int, default=None, help="interleaved repeats (default 3)")
    ap.add_argument("--cases", type=int, default=None, help="held-out cases (default 48)")
    ap.add_argument("--curve", default="road", help="part 1's curve: road, or FAMILY:SEED of the open held-out curves (ellipse, sine, logspiral)")
    ap.add_argument("--kind", default="auto", help="part 1's span kind")
    a = ap.parse_args()
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    sizes = tuple(int(x) for x in a.sizes.split(",")) if a.sizes else ((2000,) if a.quick else (2000, 100000))
    repeats = a.repeats or (1 if a.quick else 3)
    ss.fit(road(300, None)[0] + 1e-3 * np.sin(np.arange(300))[:, None], 0.05)  # kernels loaded before timing
    times = time_table(sizes, (3, 6), repeats, curve=a.curve, kind=a.kind)
    rows = sweep(a.cases if a.cases is not None else (12 if a.quick else 48)) if a.cases != 0 else []
    text = report(times, rows, load)
    pathlib.Path(a.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
