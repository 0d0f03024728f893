"""High-precision verification at scale: banded vs dense ``symspiral.verify`` (and ``certify=True``).

Log-spiral splines through points of an exact spiral (end tangents given, solved in double
precision to 1e-14, not timed), n = 10, 100, 1,000 points (``--big``: also 10,000 at 50 digits),
at 30, 50 and 100 digits.  Per case: CPU time (``time.process_time``) of ``verify`` and of
``verify(certify=True)``, banded (Arb and mpmath intervals) and — where it finishes in reasonable
time — the dense reference path, the repeats interleaved and the median reported; peak traced
Python memory (``tracemalloc``, one extra untimed run; Arb's own C allocations are not traced) and
the process's peak resident memory after the case (cases run in increasing size).

Usage: python benchmarks/bench_verify_banded.py [--quick] [--big] [--out benchmarks/results]
"""

from __future__ import annotations

import argparse
import datetime as _dt
import math
import os
import resource
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

import symspiral as ss
from symspiral.interval import have_arb

TARGETS = {"verify_1000_s": 5.0, "verify_10000_s": 60.0, "certify_1000_s": 60.0, "verify_exponent": 1.2,
           "certify_exponent": 2.0}


def spiral_spline(n: int):
    """An n-point exact log spiral (radius ratio at most e^10), solved in double precision."""
    span = 0.05
    b = min(0.2, 10.0 / (span * n))
    lam = np.linspace(0.3, 0.3 + span * n, n)
    r = 1.3 * np.exp(b * lam)
    ang = lam + 0.7
    pts = np.c_[r * np.cos(ang), r * np.sin(ang)]
    theta = lam + math.atan2(1.0, b) + 0.7
    return ss.interpolate(pts, end_tangents=(theta[0], theta[-1]), tol=1e-14)


def _cpu(fn):
    t = time.process_time()
    out = fn()
    return time.process_time() - t, out


def run(quick: bool, big: bool) -> dict:
    sizes = [10, 100] if quick else [10, 100, 1000]
    dps_list = [30, 50] if quick else [30, 50, 100]
    dense_max = {30: 20, 50: 40, 100: 10} if not quick else {30: 10, 50: 10}
    rows = []
    cases = [(n, d) for n in sizes for d in dps_list]
    if big and not quick:
        cases.append((10000, 50))
    extra_dense = [] if quick else [(20, 50), (40, 50)]
    cases = sorted(set(cases + extra_dense))
    engines = ["arb", "mpmath"] if have_arb() else ["mpmath"]
    for n, dps in cases:
        sp = spiral_spline(n)
        reps = 3 if n <= 100 else 1
        variants = {"verify banded": lambda: ss.verify(sp, dps=dps, method="banded")}
        for e in engines:
            if n <= 1000 or e == "arb":
                variants[f"certify banded/{e}"] = (lambda e=e: ss.verify(sp, dps=dps, certify=True, engine=e))
        if n <= dense_max.get(dps, 0):
            variants["verify dense"] = lambda: ss.verify(sp, dps=dps, method="dense")
            variants["certify dense"] = lambda: ss.verify(sp, dps=dps, certify=True, method="dense")
        if n not in sizes and (n, dps) in extra_dense:  # dense comparison points only
            variants = {k: v for k, v in variants.items() if "certify banded/mpmath" not in k}
        times: dict = {k: [] for k in variants}
        outs: dict = {}
        for _ in range(reps):  # interleaved
            for k, fn in variants.items():
                t, rep = _cpu(fn)
                times[k].append(t)
                outs[k] = rep
        mem = None
        if n <= 1000:
            tracemalloc.start()
            ss.verify(sp, dps=dps, certify=True, engine=engines[0])
            mem = tracemalloc.get_traced_memory()[1] / 2**20
            tracemalloc.stop()
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        for k in variants:
            rep = outs[k]
            rows.append({"n": n, "dps": dps, "variant": k, "seconds": statistics.median(times[k]), "repeats": reps,
                         "digits": rep.digits, "certified": rep.certified if "certify" in k else None,
                         "box_radius": rep.box_radius, "traced_MiB": mem, "maxrss_MiB": rss})
            print(f"n={n:6d} dps={dps:3d} {k:24s} {statistics.median(times[k]):9.3f} s  digits={rep.digits}"
                  f" certified={rep.certified}", flush=True)
    return {"rows": rows, "engines": engines}


def _exponent(rows, variant, dps, n0, n1):
    t = {r["n"]: r["seconds"] for r in rows if r["variant"] == variant and r["dps"] == dps}
    if n0 in t and n1 in t and t[n0] > 0:
        return math.log(t[n1] / t[n0]) / math.log(n1 / n0)
    return None


def report(res: dict, quick: bool) -> str:
    rows = res["rows"]
    lines = ["# High-precision verification at scale (banded vs dense)", "",
             f"{_dt.datetime.now(_dt.timezone.utc):%Y-%m-%d %H:%M} UTC, python {sys.version.split()[0]}, "
             f"{'quick' if quick else 'full'} run; CPU seconds (`process_time`), median of the repeats "
             "(interleaved). Log-spiral splines through points of an exact spiral, end tangents given.", "",
             "| points | dps | variant | CPU s | repeats | digits | certified | box radius | traced MiB | max RSS MiB |",
             "|---:|---:|---|---:|---:|---:|---|---:|---:|---:|"]
    for r in rows:
        cert = "" if r["certified"] is None else ("yes" if r["certified"] else "no")
        box = "" if r["box_radius"] is None else f"{r['box_radius']:.1e}"
        mem = "" if r["traced_MiB"] is None else f"{r['traced_MiB']:.1f}"
        dig = "" if r["digits"] is None else f"{r['digits']:.1f}"
        lines.append(f"| {r['n']} | {r['dps']} | {r['variant']} | {r['seconds']:.3f} | {r['repeats']} | {dig} | "
                     f"{cert} | {box} | {mem} | {r['maxrss_MiB']:.0f} |")
    lines += ["", "## Targets (dps 50)", "", "| target | goal | measured | met |", "|---|---:|---:|---|"]

    def t_of(variant, n, dps=50):
        return next((r["seconds"] for r in rows if r["variant"] == variant and r["n"] == n and r["dps"] == dps), None)

    eng = res["engines"][0]
    checks = [
        ("verify, 1,000 points", TARGETS["verify_1000_s"], t_of("verify banded", 1000), "s"),
        ("verify, 10,000 points", TARGETS["verify_10000_s"], t_of("verify banded", 10000), "s"),
        (f"certify ({eng}), 1,000 points", TARGETS["certify_1000_s"], t_of(f"certify banded/{eng}", 1000), "s"),
        ("verify cost exponent, 100 → 1,000 points", TARGETS["verify_exponent"],
         _exponent(rows, "verify banded", 50, 100, 1000), ""),
        (f"certify ({eng}) cost exponent, 100 → 1,000 points", TARGETS["certify_exponent"],
         _exponent(rows, f"certify banded/{eng}", 50, 100, 1000), ""),
    ]
    for variant in ("verify banded", f"certify banded/{eng}"):
        x = _exponent(rows, variant, 50, 1000, 10000)
        if x is not None:
            label = variant.split()[0] + (f" ({eng})" if "certify" in variant else "")
            checks.append((f"{label} cost exponent, 1,000 → 10,000 points", TARGETS[variant.split()[0] + "_exponent"],
                           x, ""))
    for name, goal, got, unit in checks:
        if got is None:
            lines.append(f"| {name} | ≤ {goal:g}{unit} | not run | — |")
        else:
            lines.append(f"| {name} | ≤ {goal:g}{unit} | {got:.2f}{unit} | {'yes' if got <= goal else 'no'} |")
    lines += ["", "Notes: a `certify` row is the whole `verify(certify=True)` call, so it includes the Newton "
              "iteration of the `verify` row. Rows of 1,000 points and more are single runs. "
              f"Load average at the end of the run: {os.getloadavg()[0]:.1f} (CPU time is reported, but "
              "cores shared with other work also share caches).", ""]
    return "\n".join(lines)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="10 and 100 points at 30 and 50 digits")
    ap.add_argument("--big", action="store_true", help="also 10,000 points at 50 digits (banded, Arb engine)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results"))
    a = ap.parse_args()
    res = run(a.quick, a.big)
    text = report(res, a.quick)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    stamp = f"{_dt.datetime.now(_dt.timezone.utc):%Y%m%d-%H%M%S}"
    name = "verify-banded-latest-quick.md" if a.quick else "verify-banded-latest.md"
    (out / name).write_text(text)
    (out / f"verify-banded-{'quick' if a.quick else 'full'}-{stamp}.md").write_text(text)
    print(text)
