"""PH quintics: CPU time of the C2 spline solve against the number of points (open and closed, interleaved), of the
four Hermite interpolants, of the monotone-curvature certificate and of a spiral pair.  Medians of ``--repeats``
runs, ``time.process_time``.  Usage: python benchmarks/bench_ph_quintic.py [--repeats 5] [--out DIR]"""

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from symspiral.curves.ph import PHQuintic, certify_monotone, ph_quintic_spline, spiral_pair, spiral_segment


def cpu(f, repeats):
    out = []
    for _ in range(repeats):
        t0 = time.process_time()
        f()
        out.append(time.process_time() - t0)
    return statistics.median(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results"))
    a = ap.parse_args()
    # warm up: derivation and lambdify happen once per process
    ph_quintic_spline([[0, 0], [1, 1], [2, 0]])
    PHQuintic.hermite_all((0, 0), (1, 0), (1, 1), (1, -1))
    lines = ["# PH quintics: CPU time (median of %d, time.process_time)" % a.repeats, "",
             "| points | open spline (s) | iterations | closed spline (s) | iterations |",
             "| --- | --- | --- | --- | --- |"]
    for n in (100, 1000, 10000, 100000):
        T = np.linspace(0, 2 * np.pi, n + 1)
        P = np.c_[np.cos(T) * (1 + 0.2 * np.cos(7 * T)), np.sin(T) * (1 + 0.2 * np.cos(7 * T))]
        Po, Pc = P, P[:-1]
        res_o, res_c = [], []
        for _ in range(a.repeats):       # interleaved: open, closed, open, closed ...
            t0 = time.process_time()
            so = ph_quintic_spline(Po)
            res_o.append(time.process_time() - t0)
            t0 = time.process_time()
            sc = ph_quintic_spline(Pc, closed=True)
            res_c.append(time.process_time() - t0)
        to, tc = statistics.median(res_o), statistics.median(res_c)
        lines.append(f"| {n} | {to:.4f} | {so.iterations} | {tc:.4f} | {sc.iterations} |")
        print(lines[-1], flush=True)
    c = spiral_segment((0, 0), 0, 1, 0.6, 0.5)
    rows = [
        ("PHQuintic.hermite_all (4 curves, rotation indices, energies)",
         cpu(lambda: PHQuintic.hermite_all((0, 0), (3, 1), (3, 1.5), (3, -0.5)), a.repeats)),
        ("certify_monotone, monotone spiral", cpu(lambda: certify_monotone(c), a.repeats)),
        ("certify_monotone, sign change in a 2e-4 stretch",
         cpu(lambda: certify_monotone(PHQuintic((0, 0), (1.0, 1.06056011 - 0.4984923j, 0.62616985 - 0.95345398j))),
             a.repeats)),
        ("spiral_pair, 48 join angles scanned",
         cpu(lambda: spiral_pair((0, 0), (1, 0), 1.0, (3, 1), (1, 0), -1.0), max(1, a.repeats // 2))),
    ]
    lines += ["", "| operation | CPU s |", "| --- | --- |"] + [f"| {k} | {v:.4f} |" for k, v in rows]
    text = "\n".join(lines) + "\n"
    print(text)
    Path(a.out).mkdir(parents=True, exist_ok=True)
    (Path(a.out) / "ph_quintic.md").write_text(text)


if __name__ == "__main__":
    main()
