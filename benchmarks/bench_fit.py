"""Fair-curve fitting (symspiral.fit): fairness against splprep and the exact curve, and scale.

Usage: python benchmarks/bench_fit.py [--quick] [--out benchmarks/results/fit.md]

Part 1, fairness: three exact curves — a log-aesthetic span (LCG slope α = 2), a clothoid–arc–line road
alignment, an ellipse (closed) — sampled at 1,000 points, with Gaussian noise of 0, 1e-4, 1e-3 and 1e-2
of the curve's size.  Each is fitted (``kind="auto"``, tol = 4 σ, or 1e-4 of the size without noise);
``scipy.interpolate.splprep`` is tuned by bisection on ``s`` to the fit's largest distance; the three
curves' curvature extrema, ∫κ² ds, ∫κ'² ds and largest curvature jump at knots are measured by one
function (:func:`symspiral.curves.fairness.fairness_of_samples`) on dense samples.

Part 2, scale: 1,000 / 10,000 / 100,000 noisy points of the road alignment, each fit in its own process
(CPU time by ``time.process_time``, peak RSS), interleaved over repeats; the median is reported.

Part 3, ``--large``: noisy data at tol = 3σ (σ = 1e-3 of the size), 10,000 / 30,000 / 100,000 points of
held-out curves (seeded ellipse arcs, closed superellipses and sines of ``tests/test_fit_heldout.py``, and
the road curve y = sin x + 0.3 sin 2.3x), each fit in its own process: within tol (reported, and by dense
samples), spans, the knots added locally near the points over tol, curvature extrema, loop warnings, CPU s.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import statistics
import subprocess
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # a checkout used without installing

import symspiral as ss  # noqa: E402
from symspiral.curves.fairness import (bspline_samples, fairness, fairness_of_samples,  # noqa: E402
                                       splprep_at_distance)


# ----------------------------------------------------------------------------- exact curves
def chain(families, kappa, lengths, theta0=0.0):
    """The exact spline of spans ``families`` with knot curvatures ``kappa`` and lengths, from the origin."""
    from symspiral.codegen.kernels import family_kernels
    from symspiral.core.constraints import Layout
    from symspiral.families import get_family

    n = len(families)
    kappa = np.asarray(kappa, float)
    pts, th = [np.zeros(2)], [theta0]
    for i, f in enumerate(families):
        curv = get_family(f).end_values == "curvature"
        a, b = (kappa[i], kappa[i + 1]) if curv else (1 / kappa[i], 1 / kappa[i + 1])
        out = family_kernels(f, "numpy").curve(np.ones(1), np.array([a]), np.array([b]), np.array([lengths[i]]))
        c, s = math.cos(th[-1]), math.sin(th[-1])
        z = np.array([out["x"][0], out["y"][0]])
        pts.append(pts[-1] + np.array([c * z[0] - s * z[1], s * z[0] + c * z[1]]))
        th.append(th[-1] + float(out["heading"][0]))
    lay = Layout.for_families((1,) * (n + 1), tuple(families))
    with np.errstate(divide="ignore"):
        rho = 1 / kappa
    return ss.Spline(points=np.array(pts), rho=rho, kappa=kappa if lay.is_kappa.any() else None,
                     ds=np.asarray(lengths, float), theta=np.array(th), multiplicity=(1,) * (n + 1),
                     families=tuple(families))


def case_lac():
    sp = chain(["lac:2"], [1.0, 1 / 4.0], [6.0])
    return "log-aesthetic α=2", False, lambda m: _on_spline(sp, m), lambda: _exact_spline(sp)


def case_road():
    sp = chain(["clothoid"] * 5, [0, 0, 0.4, 0.4, 0, 0], [2.0, 3.0, 3.0, 3.0, 2.0])
    return "clothoid–arc–line road", False, lambda m: _on_spline(sp, m), lambda: _exact_spline(sp)


def case_ellipse():
    def sample(m):
        a = np.linspace(0, 2 * np.pi, m, endpoint=False)
        return np.c_[2 * np.cos(a), np.sin(a)]

    def exact():
        a = np.linspace(0, 2 * np.pi, 200001)
        p = np.c_[2 * np.cos(a), np.sin(a)]
        k = 2.0 / (4 * np.sin(a) ** 2 + np.cos(a) ** 2) ** 1.5
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
        return fairness_of_samples(s[:-1], k[:-1], closed=True)

    return "ellipse 2:1 (closed)", True, sample, exact


def _on_spline(sp, m):
    return sp.position(np.linspace(0, sp.length, m))


def _exact_spline(sp):
    return fairness(sp, num=200000)


def _size(q):
    return float(np.hypot(*(q.max(axis=0) - q.min(axis=0))))


# ----------------------------------------------------------------------------- part 1
def fairness_table(m=1000, noises=(0.0, 1e-4, 1e-3, 1e-2), seed=1):
    rows = []
    rng = np.random.default_rng(seed)
    for name, closed, sample, exact in (case_lac(), case_road(), case_ellipse()):
        clean = sample(m)
        size = _size(clean)
        ex = exact()
        for noise in noises:
            sigma = noise * size
            q = clean + rng.normal(0.0, sigma, clean.shape) if sigma else clean
            tol = 4 * sigma if sigma else 1e-4 * size
            t0 = time.process_time()
            try:
                res = ss.fit(q, tol, closed=closed)
            except ss.ConvergenceError as exc:
                rows.append(dict(case=name, noise=noise, tol=tol, error=str(exc)))
                continue
            cpu = time.process_time() - t0
            fit_f = res.fairness
            tck, u, dsp, _ = splprep_at_distance(q, res.max_distance, closed=closed)
            s_b, k_b = bspline_samples(tck, 200000)
            if closed:
                s_b, k_b = s_b[:-1], k_b[:-1]
            spl_f = fairness_of_samples(s_b, k_b, closed=closed)
            rows.append(dict(case=name, noise=noise, tol=tol, spans=res.n_spans, dist=res.max_distance, cpu=cpu,
                             families=sorted(set(res.spline.families)), splprep_dist=dsp,
                             splprep_knots=int(len(tck[0])), fit=fit_f, splprep=spl_f, exact=ex))
            print(f"{name} noise {noise:g}: {res.n_spans} spans, dist {res.max_distance:.3g}, extrema "
                  f"fit {fit_f['extrema']} / splprep {spl_f['extrema']} / exact {ex['extrema']}, {cpu:.1f} s",
                  file=sys.stderr, flush=True)
    return rows


# ----------------------------------------------------------------------------- part 2
def one_scale(m: int) -> dict:
    import resource

    _, _, sample, _ = case_road()
    rng = np.random.default_rng(m)
    clean = sample(m)
    sigma = 1e-3 * _size(clean)
    q = clean + rng.normal(0.0, sigma, clean.shape)
    t0 = time.process_time()
    res = ss.fit(q, 6 * sigma)  # the largest of 100,000 normal deviates is about 4.4 σ: tol 6 σ at every size
    cpu = time.process_time() - t0
    return {"m": m, "cpu": cpu, "spans": res.n_spans, "dist": res.max_distance, "iterations": res.iterations,
            "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def scale_table(sizes=(1000, 10000, 100000), repeats=3):
    runs = {m: [] for m in sizes}
    for _ in range(repeats):  # interleaved: each repeat runs every size once
        for m in sizes:
            out = subprocess.run([sys.executable, __file__, "--one", str(m)], capture_output=True, text=True,
                                 check=True, cwd=str(ROOT))
            runs[m].append(json.loads(out.stdout.strip().splitlines()[-1]))
            print(f"scale {m}: {runs[m][-1]['cpu']:.2f} s", file=sys.stderr, flush=True)
    out = []
    for m in sizes:
        r = runs[m]
        out.append({"m": m, "cpu": statistics.median(x["cpu"] for x in r), "rss_mb": max(x["rss_mb"] for x in r),
                    "spans": r[-1]["spans"], "dist": r[-1]["dist"], "iterations": r[-1]["iterations"]})
    return out


# ----------------------------------------------------------------------------- part 3
def one_large(family: str, m: int, seed: int, kind: str = "auto", noisy: bool = True) -> dict:
    import warnings

    sys.path.insert(0, str(ROOT / "tests"))
    from test_fit_heldout import brute_distance, held_out
    from symspiral.errors import LoopWarning

    rng = np.random.default_rng(seed)
    if family == "road":
        x = np.linspace(0, 10, m)
        q, closed, ext = np.c_[x, np.sin(x) + 0.3 * np.sin(2.3 * x)], False, 7
    else:
        q, closed, ext = held_out(rng, family, m)
    sigma = 1e-3 * _size(q)
    if noisy:
        q = q + rng.normal(0.0, sigma, q.shape)
        tol = 3 * sigma
    else:  # exact samples at tol = 1e-4 of the size
        tol = 0.1 * sigma
    row = dict(family=family, m=m, seed=seed, closed=closed, exact_ext=ext, kind=kind, noisy=noisy,
               beyond=int(np.count_nonzero(np.abs(rng.normal(size=m)) > 3)))
    t0 = time.process_time()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LoopWarning)
        try:
            res = ss.fit(q, tol, closed=closed, kind=kind)
            row.update(cpu=time.process_time() - t0, ok=bool(res.max_distance <= tol), spans=res.n_spans,
                       local=res.local_knots, d=res.max_distance / tol, ext=res.fairness["extrema"])
            row["brute"] = brute_distance(res.spline, q, per_point=10)[0] / tol
        except ss.SymspiralError as exc:
            row.update(cpu=time.process_time() - t0, ok=False, error=str(exc)[:120])
    row["loops"] = sum(issubclass(w.category, LoopWarning) for w in caught)
    return row


def large_table(sizes=(10000, 30000, 100000), seeds=(101, 202), families=("road", "ellipse", "superellipse", "sine"),
                kinds=("auto",), data=("noisy",), timeout: float = 120.0):
    """One process per fit, interleaved over seeds, sizes, data, kinds and curves; a fit over ``timeout``
    seconds (wall) is stopped and reported as such."""
    rows = []
    for seed in seeds:
        for m in sizes:
            for dat in data:
                for kind in kinds:
                    for fam in families:
                        cmd = [sys.executable, __file__, "--large-one", fam, str(m), str(seed), kind, dat]
                        try:
                            out = subprocess.run(cmd, capture_output=True, text=True, cwd=str(ROOT), timeout=timeout)
                        except subprocess.TimeoutExpired:
                            rows.append(dict(family=fam, m=m, seed=seed, kind=kind, noisy=dat == "noisy", ok=False,
                                             error=f"stopped after {timeout:.0f} s wall", cpu=float("nan")))
                        else:
                            if out.returncode:
                                rows.append(dict(family=fam, m=m, seed=seed, kind=kind, noisy=dat == "noisy",
                                                 ok=False, error=out.stderr.strip()[-120:], cpu=0.0))
                            else:
                                rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
                        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    return rows


def large_report(rows) -> str:
    lines = ["## Noisy data at tol = 3σ, 10,000 to 100,000 points", "",
             "σ = 1e-3 of the size; each fit in its own process (CPU time). *local knots*: knots added near the "
             "points a smooth fit leaves over tol (`FitResult.local_knots`); *brute/tol*: the largest distance "
             "by dense samples of the curve (10 a point).", "",
             "| curve | kind | data | points | seed | within tol | CPU s | spans | local knots | d/tol | brute/tol | "
             "extrema fit / exact | loops |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        dat = "3σ" if r.get("noisy", True) else "exact 1e-4"
        if "error" in r:
            lines.append(f"| {r['family']} | {r.get('kind', 'auto')} | {dat} | {r['m']:,} | {r['seed']} | NO: "
                         f"{r['error']} | {r['cpu']:.2f} | | | | | | |")
            continue
        lines.append(f"| {r['family']}{' (closed)' if r['closed'] else ''} | {r.get('kind', 'auto')} | {dat} | "
                     f"{r['m']:,} | {r['seed']} | "
                     f"{'yes' if r['ok'] else 'NO'} | {r['cpu']:.2f} | {r['spans']} | {r['local']} | {r['d']:.3f} | "
                     f"{r['brute']:.3f} | {r['ext']} / {r['exact_ext']} | {r['loops']} |")
    ok = sum(bool(r.get("ok")) for r in rows)
    cpus = [r["cpu"] for r in rows if r["cpu"] == r["cpu"]]
    lines += ["", f"Within tol: {ok}/{len(rows)}; largest CPU s {max(cpus, default=float('nan')):.2f}."]
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- report
def report(rows, scale) -> str:
    lines = ["# Fitting: fairness and scale (benchmarks/bench_fit.py)", "",
             "Fit: `symspiral.fit(points, tol)` with `kind=\"auto\"`, 1,000 points, tol = 4σ (1e-4 of the size "
             "without noise). splprep: cubic, `s` bisected until its largest distance equals the fit's. "
             "Measures on 200,000 samples by one function (`symspiral.curves.fairness`): curvature extrema, "
             "∫κ² ds, ∫κ'² ds, largest curvature jump at the knots.", "",
             "| case | noise | tol | spans | largest distance (fit / splprep) | extrema fit / splprep / exact | "
             "∫κ² ds fit / splprep / exact | ∫κ'² ds fit / splprep / exact | jump at knots | CPU s |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    missed = []
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['case']} | {r['noise']:g} | {r['tol']:.2g} | – | {r['error']} | | | | | |")
            missed.append(f"{r['case']}, noise {r['noise']:g}: {r['error']}")
            continue
        f, b, e = r["fit"], r["splprep"], r["exact"]
        lines.append(
            f"| {r['case']} | {r['noise']:g} | {r['tol']:.2g} | {r['spans']} ({', '.join(r['families'])}) | "
            f"{r['dist']:.3g} / {r['splprep_dist']:.3g} | {f['extrema']} / {b['extrema']} / {e['extrema']} | "
            f"{f['bending']:.4g} / {b['bending']:.4g} / {e['bending']:.4g} | "
            f"{f['variation']:.4g} / {b['variation']:.4g} / {e['variation']:.4g} | {f['max_jump']:.1e} | "
            f"{r['cpu']:.1f} |")
        if f["extrema"] > e["extrema"]:
            missed.append(f"{r['case']}, noise {r['noise']:g}: {f['extrema']} curvature extrema against the exact "
                          f"curve's {e['extrema']}")
    lines += ["", "Target: no more curvature extrema than the exact curve on every case.", "",
              "splprep's largest distance is the nearest to the fit's from below that the bisection on `s` finds "
              "(the distance jumps with the knots splprep adds), so splprep is compared at a distance never "
              "larger than the fit's. Where the fit's ∫κ'² ds is below the exact curve's (high noise), the "
              "fairing term has straightened the curvature within tol.", ""]
    if missed:
        lines += ["Missed:", ""] + [f"- {x}" for x in missed]
    else:
        lines += ["Met on every case."]
    if scale:
        lines += ["", "## Scale", "",
                  "Road alignment with noise 1e-3 of its size, tol 6σ (the largest of 100,000 normal deviates is "
                  "about 4.4σ); each size in its own process, medians of "
                  "interleaved repeats (CPU time), peak RSS of the process.", "",
                  "| points | CPU s | peak RSS MB | spans | largest distance | LM iterations |",
                  "| --- | --- | --- | --- | --- | --- |"]
        for s in scale:
            lines.append(f"| {s['m']:,} | {s['cpu']:.2f} | {s['rss_mb']:.0f} | {s['spans']} | {s['dist']:.3g} | "
                         f"{s['iterations']} |")
        by = {s["m"]: s["cpu"] for s in scale}
        if 10000 in by and 100000 in by:
            lines += ["", f"time(100k) / time(10k) = {by[100000] / by[10000]:.2f} (target ≤ 12).", "",
                      "Every step is O(m) in the data count (foot points by vectorised Newton per span, the data "
                      "rows of J^T J by one sparse product); the time also follows the spans and iterations a "
                      "size needs: with more points the largest noise draw comes nearer tol and the fit may "
                      "insert knots for a few outlying points (the reweighting towards the largest distance "
                      "tries first, within 1.5 tol)."]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one repeat of the scale part, sizes up to 10,000")
    ap.add_argument("--no-scale", action="store_true")
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--large-one", nargs="+", help=argparse.SUPPRESS)
    ap.add_argument("--large", action="store_true", help="part 3 only: noisy data at 3σ, 10,000-100,000 points")
    ap.add_argument("--sizes", default="10000,30000,100000", help="part 3's point counts")
    ap.add_argument("--seeds", default="101,202", help="part 3's seeds")
    ap.add_argument("--families", default="road,ellipse,superellipse,sine", help="part 3's curves")
    ap.add_argument("--kinds", default="auto", help="part 3's span kinds (auto, clothoid, logspiral, lac:2)")
    ap.add_argument("--data", default="noisy", help="part 3's data: noisy (tol 3σ), exact (tol 1e-4 of the size)")
    ap.add_argument("--timeout", type=float, default=120.0, help="part 3: wall seconds a fit may run")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "fit.md"))
    a = ap.parse_args()
    if a.one:
        print(json.dumps(one_scale(a.one)))
        sys.exit(0)
    if a.large_one:
        f, m, seed, *rest = a.large_one
        kind, dat = (rest + ["auto", "noisy"][len(rest):])[:2]
        print(json.dumps(one_large(f, int(m), int(seed), kind, dat == "noisy")))
        sys.exit(0)
    if a.large:
        import os

        load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
        rows = large_table(tuple(int(x) for x in a.sizes.split(",")), tuple(int(x) for x in a.seeds.split(",")),
                           tuple(a.families.split(",")), tuple(a.kinds.split(",")), tuple(a.data.split(",")),
                           a.timeout)
        text = large_report(rows) + f"\nLoad average at the start: {load}.\n"
        print(text)
        sys.exit(0)
    rows = fairness_table()
    scale = None
    if not a.no_scale:
        scale = scale_table((1000, 10000) if a.quick else (1000, 10000, 100000), 1 if a.quick else 3)
    text = report(rows, scale)
    from symspiral.io import write_atomic

    write_atomic(a.out, text)
    print(text)
