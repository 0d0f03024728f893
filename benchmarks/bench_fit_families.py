"""Fits in every family, side by side with another checkout of the package (CPU time, interleaved).

Each case runs in its own subprocess per checkout (``PYTHONPATH`` set to it), after a small warm-up fit
of the same family (kernels loaded) and the imports a fit of noisy data makes on first use
(``scipy.interpolate``, ``scipy.optimize``: 0.04-0.1 s of CPU once per process, not fit time), so the
two are timed alike; the checkouts alternate case by case.
Reported: CPU time of the fit (``time.process_time``), spans, largest distance over tol (measured and
brute force: dense samples of the curve, no foot-point Newton), the families of the result, or the
error a checkout ends in.

    python benchmarks/bench_fit_families.py --other /path/to/other/checkout [--out results/fit_families.md]
        [--cases 2,10,12] [--repeat 3] [--no-pairs]

``--cases`` picks rows (1-based, in the order below); ``--repeat`` runs each case that many times, the two
checkouts alternating each time, and reports every run's CPU time (the fits are the same each time);
``--no-pairs`` turns the extremum-pair pass (``symspiral.core.fit._EXTREMUM_PAIRS``) off in both.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

CASES = [
    # name, kind, data, m, seed (exact: tol 1e-3 of the diagonal; noisy: σ = 1e-3 of it, tol = 3σ)
    ("exact ellipse arc (3 cos t, sin t), t in [0.2, 2π − 0.2]", "lac:2", "issue-ellipse", 600, 0),
    ("noisy closed superellipse", "lac:2", "superellipse", 600, 1),
    ("noisy ellipse arc (inflecting noise)", "logspiral", "ellipse", 400, 23),
    ("noisy ellipse arc (inflecting noise)", "logspiral", "ellipse", 400, 31),
    ("noisy sine", "logspiral", "sine", 300, 12),
    ("noisy ellipse arc", "auto", "ellipse", 400, 5),
    ("noisy sine", "auto", "sine", 400, 4),
    ("noisy ellipse arc", "profile", "ellipse", 300, 5),
    ("noisy sine", "profile", "sine", 300, 12),
    ("noisy sine", "lac:2", "sine", 600, 12),
    ("noisy ellipse arc (inflecting noise)", "lac:2", "ellipse", 400, 23),
    ("noisy sine", "lac:2", "sine", 2000, 12),
]

CHILD = r"""
import json, sys, time
import numpy as np
sys.path.insert(0, {tests!r})
import symspiral as ss
from test_fit_heldout import brute_distance, held_out
kind, data, m, seed = {kind!r}, {data!r}, {m}, {seed}
if {no_pairs!r}:  # (--no-pairs: the extremum-pair pass of core/fit_extrema.py off)
    import symspiral.core.fit as _F
    _F._EXTREMUM_PAIRS = False
if kind == "profile":  # the declared radius family of docs/families.md
    kind = ss.declare_family(radius="a + (b - a)*t**2").key
if data == "issue-ellipse":
    u = np.linspace(0.2, 2 * np.pi - 0.2, m)
    q, closed = np.c_[3 * np.cos(u), np.sin(u)], False
    tol = 1e-3 * float(np.hypot(*np.ptp(q, axis=0)))
else:
    rng = np.random.default_rng(seed)
    q, closed, _ = held_out(rng, data, m)
    sig = 1e-3 * float(np.hypot(*np.ptp(q, axis=0)))
    q = q + rng.normal(0, sig, q.shape)
    tol = 3 * sig
try:  # warm-up: kernels of the family loaded
    a = np.linspace(0.2, 1.2, 40)
    ss.fit(np.c_[3 * np.cos(a), np.sin(a)], 1e-3, kind=kind)
except Exception:
    pass
# modules a fit of noisy data imports on first use (the smoothing's spline, the linear programs' fallback),
# which the exact warm-up fit does not reach: imported here, as a long-running process has them
import scipy.interpolate, scipy.optimize  # noqa: E401,F401
t0 = time.process_time()
try:
    res = ss.fit(q, tol, kind=kind, closed=closed)
except Exception as exc:
    print(json.dumps({{"cpu": time.process_time() - t0, "error": f"{{type(exc).__name__}}: {{str(exc)[:90]}}"}}))
    raise SystemExit
cpu = time.process_time() - t0
d, sag = brute_distance(res.spline, q)
assert ss.__file__.startswith({checkout!r}), ss.__file__
print(json.dumps({{"cpu": cpu, "spans": res.n_spans, "max": res.max_distance / tol, "brute": d / tol,
                  "families": sorted(set(res.spline.families)), "extrema": res.fairness["extrema"]}}))
"""


NO_PAIRS = [False]  # --no-pairs


def run(checkout: Path, case) -> dict:
    _, kind, data, m, seed = case
    code = CHILD.format(tests=str(ROOT / "tests"), kind=kind, data=data, m=m, seed=seed, checkout=str(checkout),
                       no_pairs=NO_PAIRS[0])
    env = dict(os.environ, PYTHONPATH=str(checkout), MPLBACKEND="Agg")
    # (run from the checkout: ``python -c`` puts the working folder first on sys.path)
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=str(checkout), capture_output=True, text=True,
                         timeout=1800)
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    return json.loads(lines[-1]) if lines else {"cpu": float("nan"), "error": out.stderr.strip()[-90:]}


def cell(r: dict, runs=None) -> str:
    """One checkout's cell: CPU time (every run's, where repeated), spans, distances, families, extrema."""
    cpu = f"{r['cpu']:.2f}" if not runs or len(runs) == 1 else "/".join(f"{x['cpu']:.2f}" for x in runs)
    if "error" in r:
        return f"{cpu} s: {r['error']}"
    fams = "+".join(f if len(f) < 12 else "profile" for f in r["families"])
    return f"{cpu} s, {r['spans']} spans, {r['max']:.3f} / {r['brute']:.3f} tol, {fams}, {r['extrema']} ext."


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--other", required=True, help="the checkout to compare with (its root folder)")
    ap.add_argument("--label", default="other")
    ap.add_argument("--out", default=None)
    ap.add_argument("--cases", default=None, help="comma-separated row numbers (1-based) to run, default all")
    ap.add_argument("--repeat", type=int, default=1, help="runs of each case per checkout, alternating")
    ap.add_argument("--no-pairs", action="store_true",
                    help="the extremum-pair pass off in both checkouts (symspiral.core.fit._EXTREMUM_PAIRS = False)")
    args = ap.parse_args()
    NO_PAIRS[0] = args.no_pairs
    picked = CASES if args.cases is None else [CASES[int(k) - 1] for k in args.cases.split(",")]
    rows = []
    load0 = os.getloadavg()[0]
    for case in picked:
        mine, other = [], []
        for _ in range(max(1, args.repeat)):  # interleaved, case by case (and run by run)
            mine.append(run(ROOT, case))
            other.append(run(Path(args.other), case))
        rows.append(f"| {case[0]} | {case[3]} | `{case[1]}` | {cell(other[0], other)} | {cell(mine[0], mine)} |")
        print(rows[-1], flush=True)
    head = (f"| case | points | kind | {args.label} | this checkout |\n|---|---|---|---|---|")
    text = head + "\n" + "\n".join(rows) + "\n"
    text += f"\nload average (1 min) {load0:.1f} at the start, {os.getloadavg()[0]:.1f} at the end\n"
    if args.out:
        Path(args.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
