"""Every noisy fit of ``bench_fit_fair.py`` (held-out seeds 7, 11, 23, 31, 37, 41, 43 and the project's own
curves, tol = 3σ) timed with the fair step, this checkout side by side with another.

    python benchmarks/bench_fit_speed.py --against /path/to/other/checkout

One process per seed and checkout, the two checkouts' processes alternating; CPU time
(``time.process_time``) of ``symspiral.fit``.  Prints a markdown table: within tol, no more curvature extrema
than the exact curve, extra extrema summed, the same fit (extrema and spans), CPU summed, the fair step's
CPU, fits over 1 s, the largest; then the fits whose extrema differ.
"""
from __future__ import annotations

import argparse
import collections
import json
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
SEEDS = ("7", "11", "23", "31", "37", "41", "43", "own")


def worker(root: str, seed: str) -> None:
    """The fits of one seed (``own``: the project's curves) under the checkout ``root``, one JSON line each."""
    sys.path[:0] = [root, root + "/benchmarks", root + "/tests"]
    import numpy as np
    import bench_fit_fair as b
    import symspiral as ss

    assert ss.__file__.startswith(root), ss.__file__
    ss.fit(np.c_[np.linspace(0, 3, 200), np.sin(np.linspace(0, 3, 200))], 1e-3)  # kernels loaded first
    cases = list(b.own_cases()) if seed == "own" else list(b.held_out_cases(int(seed), 16))
    for info, q, tol, _clean in cases:
        r = b.one(q, tol, info["closed"], True)
        print(json.dumps(dict(info, **{k: r.get(k) for k in ("ok", "d", "spans", "ext", "cpu", "fair_cpu")})),
              flush=True)


def table(rows: dict) -> str:
    out = ["| set | cases | within tol (this / other) | no more extrema than exact (this / other) | extra extrema "
           "summed (this / other) | same fit (extrema, spans) | CPU s summed (this / other) | fair step CPU s "
           "summed (this / other) | fits over 1 s (this / other) | largest CPU s (this / other) |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    tot, diffs = collections.Counter(), []
    big = [0.0, 0.0]
    for s in SEEDS:
        m, b = rows[("this", s)], rows[("other", s)]
        c = dict(n=len(m), okm=sum(r["ok"] for r in m), okb=sum(r["ok"] for r in b),
                 fm=sum(r["ok"] and r["ext"] <= r["exact"] for r in m),
                 fb=sum(r["ok"] and r["ext"] <= r["exact"] for r in b),
                 em=sum(max(0, r["ext"] - r["exact"]) for r in m), eb=sum(max(0, r["ext"] - r["exact"]) for r in b),
                 same=sum(x["ext"] == y["ext"] and x["spans"] == y["spans"] for x, y in zip(m, b)),
                 om=sum(r["cpu"] > 1 for r in m), ob=sum(r["cpu"] > 1 for r in b))
        cm, cb = sum(r["cpu"] for r in m), sum(r["cpu"] for r in b)
        pm, pb = sum(r["fair_cpu"] for r in m), sum(r["fair_cpu"] for r in b)
        lm, lb = max(r["cpu"] for r in m), max(r["cpu"] for r in b)
        big = [max(big[0], lm), max(big[1], lb)]
        tot.update(c)
        tot.update(dict(cm=cm, cb=cb, pm=pm, pb=pb))
        diffs += [(s, x["family"], x["m"], x["noise"], x["exact"], x["ext"], y["ext"], x["spans"], y["spans"])
                  for x, y in zip(m, b) if x["ext"] != y["ext"]]
        name = "project's own" if s == "own" else f"held-out seed {s}"
        out.append(f"| {name} | {c['n']} | {c['okm']} / {c['okb']} | {c['fm']} / {c['fb']} | {c['em']} / {c['eb']} "
                   f"| {c['same']} of {c['n']} | {cm:.1f} / {cb:.1f} | {pm:.1f} / {pb:.1f} | {c['om']} / {c['ob']} "
                   f"| {lm:.2f} / {lb:.2f} |")
    c = tot
    out.append(f"| **all** | {c['n']} | {c['okm']} / {c['okb']} | {c['fm']} / {c['fb']} | {c['em']} / {c['eb']} | "
               f"{c['same']} of {c['n']} | {c['cm']:.1f} / {c['cb']:.1f} | {c['pm']:.1f} / {c['pb']:.1f} | "
               f"{c['om']} / {c['ob']} | {big[0]:.2f} / {big[1]:.2f} |")
    out += ["", "Fits whose extrema differ (seed, family, points, noise, exact, this, other, spans this, other):"]
    out += [f"- {d}" for d in diffs]
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", required=True, help="the other checkout's root")
    ap.add_argument("--worker", nargs=2, metavar=("ROOT", "SEED"), help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        return worker(*a.worker)
    rows = {}
    for s in SEEDS:
        for who, root in (("this", str(ROOT)), ("other", str(pathlib.Path(a.against).resolve()))):
            env = dict(os.environ, PYTHONPATH=root, MPLBACKEND="Agg")
            proc = subprocess.run([sys.executable, __file__, "--against", root, "--worker", root, s], env=env,
                                  capture_output=True, text=True, check=True)
            rows[(who, s)] = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    print("load average at the end:", ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    print(table(rows))


if __name__ == "__main__":
    main()
