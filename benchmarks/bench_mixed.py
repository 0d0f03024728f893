"""``interpolate`` on data that inflect: ``kind="auto"`` (log-spiral and clothoid spans) against ``kind="clothoid"``.

A sine ``t, sin t`` over three periods at 100, 1,000 and 10,000 points, and two closed contours that inflect
(a dimpled limaçon r = 2 + 1.5 cos t, an epitrochoid with five lobes) at 20, 200 and 2,000 points
(``closed=True``): the CPU time of one call after a warm-up, medians of interleaved repetitions; ``--against DIR`` runs the same in another checkout (its
symspiral package in DIR), the two processes taking turns repetition by repetition, and reports the
ratios and whether the splines' unknowns agree to the bit.

    python benchmarks/bench_mixed.py [--reps 7] [--against DIR] [--out FILE]
"""

from __future__ import annotations

import argparse
import hashlib
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = sys.argv[sys.argv.index("--root") + 1] if "--root" in sys.argv[:-1] else str(HERE.parent)
sys.path.insert(0, ROOT)

SIZES = (100, 1_000, 10_000)
KINDS = ("auto", "clothoid")
CLOSED_SIZES = (20, 200, 2_000)


def sine(n: int) -> np.ndarray:
    t = np.linspace(0.0, 6 * np.pi, n)
    return np.c_[t, np.sin(t)]


def limacon(n: int) -> np.ndarray:
    """r = 2 + 1.5 cos t: an inner dent, two inflections."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    r = 2 + 1.5 * np.cos(t)
    return np.c_[r * np.cos(t), r * np.sin(t)]


def epitrochoid(n: int) -> np.ndarray:
    """(cos t + 0.1 cos 5t, sin t + 0.1 sin 5t): four lobes, eight inflections."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.c_[np.cos(t) + 0.1 * np.cos(5 * t), np.sin(t) + 0.1 * np.sin(5 * t)]


#: the closed contours: (name, points of n)
CONTOURS = (("limaçon", limacon), ("epitrochoid", epitrochoid))


def _cases() -> list:
    """(label, kind, closed, points) of every timed call, open sines first."""
    out = [(f"{n:,}", kind, False, sine(n)) for n in SIZES for kind in KINDS]
    out += [(f"{name} {n:,}", kind, True, f(n)) for name, f in CONTOURS for n in CLOSED_SIZES for kind in KINDS]
    return out


def serve() -> None:
    """One side of --against: the records once (routes, iterations, families, digest), then per ``go`` on
    stdin the CPU time of one call of each case (a line)."""
    import warnings

    warnings.simplefilter("ignore")
    import symspiral as ss

    cases = _cases()
    recs = []
    for _, kind, closed, p in cases:
        s = ss.interpolate(p, kind=kind, closed=closed)  # also the warm-up
        h = hashlib.sha256()
        for a in (s.rho, s.ds, s.theta):
            h.update(np.ascontiguousarray(np.asarray(a, float)).tobytes())
        recs.append((tuple(s.routes), int(s.iterations), sorted(set(s.families)), h.hexdigest()[:16]))
    print(repr(recs), flush=True)
    for line in sys.stdin:
        if line.strip() != "go":
            break
        times = []
        for _, kind, closed, p in cases:
            reps = max(1, 2_000 // len(p))
            t = time.process_time()
            for _ in range(reps):
                ss.interpolate(p, kind=kind, closed=closed)
            times.append((time.process_time() - t) / reps)
        print(" ".join(f"{x:.9f}" for x in times), flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--against", help="another checkout's root, timed side by side")
    ap.add_argument("--label", default=None)
    ap.add_argument("--out", default=None, help="write the summary (markdown) here as well")
    ap.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--root", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.serve:
        serve()
        return
    from bench_batch_routes import interleaved  # (this folder: the same side-by-side driver)

    roots = [ROOT] + ([a.against] if a.against else [])
    recs, times, load0, load1 = interleaved(__file__, [], roots, a.reps)
    med = [np.median(np.array(t), axis=0) for t in times]
    names = ["this checkout"] + ([a.label or a.against] if a.against else [])
    cases = [(label, kind) for label, kind, _, _ in _cases()]
    head = " | " + " | ".join(f'kind="{k}" ({nm})' for nm in names for k in KINDS)
    rule = "|---:|" + "---:|" * (len(names) * len(KINDS) + (1 if a.against else 0))
    ratio = " | auto: this / other |" if a.against else " |"
    lines = [f"CPU time of one `interpolate` call after a warm-up, medians of {a.reps} interleaved repetitions; "
             f"load average before {load0[0]:.2f}, {load0[1]:.2f}, after {load1[0]:.2f}, {load1[1]:.2f}.", ""]
    closed_labels = [f"{name} {n:,}" for name, _ in CONTOURS for n in CLOSED_SIZES]
    for title, col, labels in (("A sine `t, sin t` over 3 periods (open)", "points", [f"{n:,}" for n in SIZES]),
                               ("Closed contours that inflect (`closed=True`)", "contour, points", closed_labels)):
        lines += [title + ":", "", f"| {col}" + head + ratio, rule]
        for label in labels:
            cells = [f"{med[k][cases.index((label, kind))] * 1e3:.3g} ms" for k in range(len(names)) for kind in KINDS]
            if a.against:
                i = cases.index((label, "auto"))
                cells.append(f"{med[0][i] / med[1][i]:.3f}×")
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        lines.append("")
    for nm, rec in zip(names, recs):
        for (label, kind), r in zip(cases, rec):
            lines.append(f"- {nm}, {label} points, kind=\"{kind}\": families {r[2]}, iterations {r[1]}, routes "
                         f"{list(r[0]) or 'one run'}")
    if a.against:
        same = [c for c, r0, r1 in zip(cases, recs[0], recs[1]) if r0[3] == r1[3]]
        lines.append(f"- unknowns equal to the bit on both sides: {', '.join(f'{n} {k}' for n, k in same) or 'none'}")
    text = "\n".join(lines)
    print(text)
    if a.out:
        Path(a.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
