"""Curvature extrema of fits of held-out curves in every kind: how many fits have more than the curve.

Curves from ``tests/test_fit_heldout.held_out`` (ellipse arcs of axis ratio 1.5-6, superellipses, sines,
log spirals b = 0.1-0.3; open and closed), each sampled at 150-2,000 points and fitted in every kind
(``auto``, ``clothoid``, ``logspiral``, ``lac:-1``, ``lac:0.5``, ``lac:2``, declared
``radius = a + (b - a) t²``): exact data at one tol per curve and kind (1e-2 ... 1e-5 of the diagonal,
cycled) and noisy data (σ = 1e-4 or 1e-3 of it, alternating) at tol = 3σ.  The exact curve's extrema come
from its analytic parametrisation on a dense grid (``held_out``); the fit's from
:func:`symspiral.core.fairness.fairness`.  Within tol by the brute-force distance (dense samples of the
fitted curve, ``test_fit_heldout.brute_distance``).

    python benchmarks/sweep_fit_extrema.py --seed 2 [--json OUT.jsonl] [--kinds auto,lac:2]

Run it with ``PYTHONPATH`` set to the checkout to measure; CPU time by ``time.process_time``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))

import symspiral as ss  # noqa: E402
from symspiral.errors import ConvergenceError, InputError  # noqa: E402
from suite import noisy_or_exact  # noqa: E402
from test_fit_heldout import brute_distance, held_out  # noqa: E402

KINDS = ("auto", "clothoid", "logspiral", "lac:-1", "lac:0.5", "lac:2", "declared")
FAMILIES = ("ellipse", "superellipse", "sine", "logspiral")
TOLS = (1e-2, 1e-3, 1e-4, 1e-5)


def cases(seed: int) -> list:
    """(family, kind, m, tol relative to the diagonal or 0, σ relative to it or 0, curve seed) per fit."""
    rng = np.random.default_rng(seed)
    out, i = [], 0
    for fam in FAMILIES:
        for kind in KINDS:
            out.append((fam, kind, int(rng.choice((150, 600, 2000))), TOLS[i % 4], 0.0, int(rng.integers(1 << 30))))
            out.append((fam, kind, int(rng.choice((150, 600, 2000))), 0.0, (1e-4, 1e-3)[i % 2],
                        int(rng.integers(1 << 30))))
            i += 1
    return out


def run(case) -> dict:
    fam, kind, m, tolrel, noise, cseed = case
    rng = np.random.default_rng(cseed)
    q, closed, ext = held_out(rng, fam, m)
    q, tol = noisy_or_exact(q, noise, tolrel, rng)
    k = ss.declare_family(radius="a + (b - a)*t**2").key if kind == "declared" else kind
    rec = dict(family=fam, kind=kind, m=m, tolrel=tolrel, noise=noise, closed=closed, exact=int(ext))
    t0 = time.process_time()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = ss.fit(q, tol, kind=k, closed=closed)
        rec["outcome"] = "ok"
    except (ConvergenceError, InputError) as exc:
        rec["outcome"] = type(exc).__name__
        res = getattr(exc, "result", None)
    rec["cpu"] = time.process_time() - t0
    if res is not None:
        rec["spans"] = int(res.n_spans)
        rec["extrema"] = int(res.fairness["extrema"])
        if closed:
            rec["within"] = bool(res.max_distance <= tol)  # (brute_distance does not wrap at the seam)
        else:
            far, slack = brute_distance(res.spline, q)
            rec["within"] = bool(far - slack <= tol * (1 + 1e-6))
    return rec


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--json", default=None)
    ap.add_argument("--kinds", default=None)
    args = ap.parse_args(argv)
    todo = cases(args.seed)
    if args.kinds:
        keep = set(args.kinds.split(","))
        todo = [c for c in todo if c[1] in keep]
    a = np.linspace(0, 2, 60)
    for kind in KINDS:  # kernels loaded before the first timed fit
        k = ss.declare_family(radius="a + (b - a)*t**2").key if kind == "declared" else kind
        try:
            ss.fit(np.c_[a, 0.3 * np.sin(a)], 1e-3, kind=k)
        except Exception:  # noqa: BLE001
            pass
    out = open(args.json, "w") if args.json else None
    print(f"# symspiral {ss.__file__}")
    print("| family | kind | m | tol / noise | outcome | spans | within tol | extrema (exact) | CPU s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for c in todo:
        r = run(c)
        tn = f"3σ, σ={r['noise']:g}" if r["noise"] else f"{r['tolrel']:g}"
        print(f"| {r['family']} | {r['kind']} | {r['m']} | {tn} | {r['outcome']} | {r.get('spans', '')} "
              f"| {r.get('within', '')} | {r.get('extrema', '')} ({r['exact']}) | {r['cpu']:.2f} |", flush=True)
        if out:
            out.write(json.dumps(r) + "\n")
            out.flush()


if __name__ == "__main__":
    main()
