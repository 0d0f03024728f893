"""The verdict, the certificate and polishing at scale: CPU time of ``symspiral.verify``,
``verify(certify=True)`` and ``symspiral.polish`` at 100, 1,000 and 10,000 points.

The data are the ill-conditioned log spiral t in [0, 2.5], r = e^{t/4} (cubic end tangents), solved
in double precision by ``symspiral.interpolate`` (not timed).  Per size the three operations run
interleaved, ``--repeat`` times (median of ``time.process_time``); each row also gives the verdict
(backward error in units of the rounding level, forward digits) and, for polish, the largest
distance of the polished unknowns from the 50-digit solution rounded to doubles, in ulps.  Targets
(issue): verify 1,000 ≤ 10 s, certify 1,000 ≤ 30 s, verify 10,000 ≤ 90 s, polish 10,000 ≤ 10 s.

Usage: python benchmarks/bench_verify_polish.py [--sizes 100,1000,10000] [--repeat 1] [--no-certify-big]
       [--out benchmarks/results]
"""

from __future__ import annotations

import argparse
import datetime as _dt
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # a checkout used without installing

import symspiral as ss  # noqa: E402
from symspiral.interval import have_arb  # noqa: E402

TARGETS = {("verify", 1000): 10.0, ("certify", 1000): 30.0, ("verify", 10000): 90.0, ("polish", 10000): 10.0}


def spiral(n: int) -> np.ndarray:
    t = np.linspace(0.0, 2.5, n)
    r = np.exp(0.25 * t)
    return np.c_[r * np.cos(t), r * np.sin(t)]


def _cpu(fn):
    t0 = time.process_time()
    out = fn()
    return time.process_time() - t0, out


def _ulps(sp, rep) -> float:
    import importlib

    A = importlib.import_module("symspiral.verify.assembly")
    u = A.unknown_vector(sp)
    exact = np.array([float(v) for v in rep.solution])
    return float(np.max(np.abs(u - exact) / np.spacing(np.abs(exact))))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sizes", default="100,1000,10000")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--no-certify-big", action="store_true", help="skip certify at 10,000 points")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results"))
    a = ap.parse_args()
    ss.verify(ss.interpolate(spiral(10)), certify=True)  # kernels generated and imports done, untimed
    rows = []
    for n in (int(s) for s in a.sizes.split(",")):
        sp = ss.interpolate(spiral(n))
        times: dict = {"verify": [], "certify": [], "polish": []}
        for _ in range(a.repeat):
            t, rep = _cpu(lambda: ss.verify(sp))
            times["verify"].append(t)
            if n < 10000 or not a.no_certify_big:
                t, crep = _cpu(lambda: ss.verify(sp, certify=True))
                times["certify"].append(t)
            else:
                crep = None
            t, q = _cpu(lambda: ss.polish(sp))
            times["polish"].append(t)
        qrep = ss.verify(q, dps=50)
        row = {"n": n, **{k: (statistics.median(v) if v else None) for k, v in times.items()},
               "backward": rep.backward_error, "digits": rep.digits, "verified": rep.verified,
               "certified": None if crep is None else crep.certified,
               "polished_backward": qrep.backward_error, "polished_digits": qrep.digits, "ulps": _ulps(q, qrep)}
        rows.append(row)
        print(row, flush=True)
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    fmt = lambda v: "—" if v is None else f"{v:.2f}"  # noqa: E731
    lines = [f"# verify / certify / polish — log spiral t ∈ [0, 2.5], r = e^(t/4) ({stamp})", "",
             "CPU seconds (time.process_time), median of the repeats; dps 50; banded method, "
             f"{'Arb' if have_arb() else 'mpmath'} intervals.", "",
             "| points | verify s | certify s | polish s | verified (backward, u T) | forward digits | certified "
             "| polished: backward, digits, max ulps from the 50-digit solution |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['n']:,} | {fmt(r['verify'])} | {fmt(r['certify'])} | {fmt(r['polish'])} | "
                     f"{r['verified']} ({r['backward']:.2f}) | {r['digits']:.1f} | {r['certified']} | "
                     f"{r['polished_backward']:.2f}, {r['polished_digits']:.1f}, {r['ulps']:.0f} |")
    lines += ["", "Targets: " + ", ".join(f"{k} {n:,} ≤ {v:g} s" for (k, n), v in TARGETS.items()), ""]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "verify-polish-latest.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
