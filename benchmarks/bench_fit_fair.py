"""Curvature extrema of noisy fits at tol = 3σ, with and without the fair step (core/fit_fair.py).

Usage: python benchmarks/bench_fit_fair.py [--seeds 7,11,23] [--cases 16] [--out benchmarks/results/fit_fair.md]

Held-out noisy curves (tests/test_fit_heldout.py's generator: open ellipse arcs of axis ratio 1.5–6,
closed superellipses, sines, log spirals; 150–2,000 points; Gaussian noise of 1e-4 and 1e-3 of the size),
for several seeds, and the project's own curves of benchmarks/bench_fit.py (a log-aesthetic span, a
clothoid–arc–line road, a closed 2:1 ellipse; 1,000 points).  Each case is fitted twice, interleaved in
one process: ``symspiral.fit(points, 3σ)`` as it is, and with the fair step switched off
(``symspiral.core.fit._FAIR_STEP = False``: the grown fit and its Levenberg–Marquardt moves only).
Reported: within tol (the reported distance and a brute-force one against dense samples), curvature
extrema against the exact curve's (one measure, :func:`symspiral.curves.fairness.fairness_of_samples`),
CPU time (``time.process_time``) of each.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # a checkout used without installing
sys.path.insert(0, str(ROOT / "tests"))  # the held-out generator lives with its tests
sys.path.insert(0, str(ROOT / "benchmarks"))

import symspiral as ss  # noqa: E402
import symspiral.core.fit as fit_module  # noqa: E402

FAMILIES = ("ellipse", "superellipse", "sine", "logspiral")


def held_out_cases(seed: int, n: int):
    from test_fit_heldout import held_out

    rng = np.random.default_rng(seed)
    for k in range(n):
        fam = FAMILIES[k % 4]
        m = int(rng.integers(150, 2001))
        q, closed, ext = held_out(rng, fam, m)
        size = float(np.hypot(*np.ptp(q, axis=0)))
        rel = (1e-4, 1e-3)[(k // 4) % 2]
        sigma = rel * size
        yield dict(set=f"held-out seed {seed}", family=fam, m=m, noise=rel, closed=closed, exact=ext), \
            q + rng.normal(0, sigma, q.shape), 3 * sigma


def own_cases(seed: int = 1, m: int = 1000):
    from bench_fit import case_ellipse, case_lac, case_road

    rng = np.random.default_rng(seed)
    for name, closed, sample, exact in (case_lac(), case_road(), case_ellipse()):
        clean = sample(m)
        size = float(np.hypot(*np.ptp(clean, axis=0)))
        ext = exact()["extrema"]
        for rel in (1e-4, 1e-3):
            sigma = rel * size
            yield dict(set="project's own", family=name, m=m, noise=rel, closed=closed, exact=ext), \
                clean + rng.normal(0, sigma, clean.shape), 3 * sigma


def one(q, tol, closed, fair: bool) -> dict:
    from test_fit_heldout import brute_distance

    fit_module._FAIR_STEP = fair
    c = time.process_time()
    try:
        res = ss.fit(q, tol, closed=closed)
    except ss.SymspiralError as exc:
        return dict(ok=False, error=str(exc)[:120], cpu=time.process_time() - c)
    finally:
        fit_module._FAIR_STEP = True
    cpu = time.process_time() - c
    d, sag = brute_distance(res.spline, q)
    return dict(ok=bool(res.max_distance <= tol and d <= tol + sag), d=res.max_distance / tol, spans=res.n_spans,
                ext=res.fairness["extrema"], loops=len(res.spline.warnings), cpu=cpu)


def run(seeds, n):
    rows = []
    cases = [c for s in seeds for c in held_out_cases(s, n)] + list(own_cases())
    for info, q, tol in cases:
        a = one(q, tol, info["closed"], True)  # interleaved: with, then without, the fair step
        b = one(q, tol, info["closed"], False)
        rows.append(dict(info, new=a, old=b))
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    return rows


def report(rows, load) -> str:
    def fair(r, k):
        return r[k]["ok"] and r[k]["ext"] <= r["exact"]

    out = ["# Noisy fits at tol = 3σ: curvature extrema with and without the fair step (benchmarks/bench_fit_fair.py)", "",
           f"Machine load average at the start: {load} (2 cores shared). CPU time (`time.process_time`), the two fits "
           "of a case interleaved in one process. *fair step*: `symspiral.fit(points, 3σ)`; *without*: the same with "
           "`symspiral.core.fit._FAIR_STEP = False` (the grown fit, its knots moved by Levenberg–Marquardt).", ""]
    out += ["| set | family | noise / size | cases | within tol (with / without) | no more extrema than exact "
            "(with / without) | extrema over the exact curve's, summed (with / without) | CPU s median (with / without) "
            "| CPU s largest (with / without) |", "|---|---|---|---|---|---|---|---|---|"]
    groups = {}
    for r in rows:
        groups.setdefault((r["set"].split(" seed")[0], r["family"], r["noise"]), []).append(r)
    tot = {"n": 0, "okn": 0, "oko": 0, "fn": 0, "fo": 0, "xn": 0, "xo": 0}
    for (st, fam, nz), g in groups.items():
        okn, oko = sum(r["new"]["ok"] for r in g), sum(r["old"]["ok"] for r in g)
        fn, fo = sum(fair(r, "new") for r in g), sum(fair(r, "old") for r in g)
        xn = sum(max(0, r["new"].get("ext", 0) - r["exact"]) for r in g if r["new"]["ok"])
        xo = sum(max(0, r["old"].get("ext", 0) - r["exact"]) for r in g if r["old"]["ok"])
        cn, co = [r["new"]["cpu"] for r in g], [r["old"]["cpu"] for r in g]
        out.append(f"| {st} | {fam} | {nz:g} | {len(g)} | {okn} / {oko} | {fn} / {fo} | {xn} / {xo} | "
                   f"{statistics.median(cn):.2f} / {statistics.median(co):.2f} | {max(cn):.2f} / {max(co):.2f} |")
        for k, v in zip(("n", "okn", "oko", "fn", "fo", "xn", "xo"), (len(g), okn, oko, fn, fo, xn, xo)):
            tot[k] += v
    cn, co = [r["new"]["cpu"] for r in rows], [r["old"]["cpu"] for r in rows]
    out.append(f"| **all** | | | {tot['n']} | {tot['okn']} / {tot['oko']} | {tot['fn']} / {tot['fo']} | "
               f"{tot['xn']} / {tot['xo']} | {statistics.median(cn):.2f} / {statistics.median(co):.2f} | "
               f"{max(cn):.2f} / {max(co):.2f} |")
    out += ["", "Every case:", "", "| set | family | points | noise | exact extrema | with: extrema, spans, d/tol, CPU s | "
            "without: extrema, spans, d/tol, CPU s |", "|---|---|---|---|---|---|---|"]

    def cell(x):
        if not x["ok"]:
            return f"NOT within tol: {x.get('error', 'd/tol %.3f' % x.get('d', float('nan')))}"
        return f"{x['ext']}, {x['spans']}, {x['d']:.2f}, {x['cpu']:.2f}"

    for r in rows:
        out.append(f"| {r['set']} | {r['family']} | {r['m']} | {r['noise']:g} | {r['exact']} | {cell(r['new'])} | "
                   f"{cell(r['old'])} |")
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="7,11,23", help="held-out seeds (7 is bench_fit_splprep.py's)")
    ap.add_argument("--cases", type=int, default=16, help="held-out cases per seed")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "fit_fair.md"))
    a = ap.parse_args()
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    ss.fit(np.c_[np.linspace(0, 3, 200), np.sin(np.linspace(0, 3, 200))], 1e-3)  # kernels loaded before timing
    rows = run([int(s) for s in a.seeds.split(",")], a.cases)
    text = report(rows, load)
    pathlib.Path(a.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
