"""Sweep of default-route solves that take the compiled engine, each judged by :func:`symspiral.verify`.

Families whose chord is a quadrature (``lac:2``, ``lac:0.5``, ``lac:-1``, a declared quadratic radius
family) and the held log spiral and clothoid with given end tangents or constraints; open and closed,
6-40 points, sizes 1e-2..1e2.  The data are samples of exact curves: log-aesthetic curves
ρ(s)^α = A + B s (heading in closed form, positions by ``scipy.integrate.quad``), some starting just past
the radius root s = −A/B (the curvature nearly blows up in the first span), ellipses (radius b²/a at the
major vertices), parabolas near their vertex and log spirals.  Each solve is recorded with its route
(``"compiled"`` where :func:`symspiral.core.fast.interpolate_compiled` returned the spline, else the
spline's ``routes`` or ``"general"``), whether it converged, and the verdict at 30 digits with its
backward error (``|f_i| / (u T_i)``, bound 4).

    PYTHONPATH=<checkout> python benchmarks/sweep_verify_compiled.py [--out results/sweep_verify_compiled.md]
        [--cases 3,17] [--json out.json]
    python benchmarks/sweep_verify_compiled.py --time /path/to/other/checkout [--repeat 5]

``--time``: CPU time (``time.process_time``) of compiled interpolations in quadrature families at 1,000
points (lac:2 on an ellipse arc and on a lac(2) curve from a small radius, the declared quadratic radius
family, lac:0.5), each in its own subprocess per checkout after a warm-up solve, the two checkouts
alternating run by run.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings

import numpy as np

QUAD = "a + (b - a)*t**2"  # the declared quadratic radius family of docs/families.md


def lac_curve(alpha, r0, r1, n, turn=None):
    """n samples, equally spaced in arclength, of the log-aesthetic curve ρ^α = A + B s, s ∈ [0, S], from
    radius r0 to r1 (positive; S from the turning ``turn`` when given, else 1)."""
    from scipy.integrate import quad

    A = r0 ** alpha
    B1 = r1 ** alpha - A  # B S
    q = 1.0 - 1.0 / alpha  # (alpha not 0 or 1)

    def heading(u):  # θ(u S) / S = ∫_0^u (A + B1 v)^(-1/α) dv
        return ((A + B1 * u) ** q - A ** q) / (B1 * q)

    S = 1.0 if turn is None else turn / abs(heading(1.0))

    def theta(u):
        return S * heading(u)

    us = np.linspace(0, 1, n)
    th = np.array([theta(u) for u in us])
    pts = [np.zeros(2)]
    for k in range(n - 1):
        dx = quad(lambda u: math.cos(theta(u)), us[k], us[k + 1], epsabs=1e-15, epsrel=1e-12, limit=200)[0]
        dy = quad(lambda u: math.sin(theta(u)), us[k], us[k + 1], epsabs=1e-15, epsrel=1e-12, limit=200)[0]
        pts.append(pts[-1] + S * np.array([dx, dy]))
    return np.array(pts), th


def ellipse(a, b, t0, t1, n, closed=False):
    t = np.linspace(t0, t1, n, endpoint=not closed)
    return np.c_[a * np.cos(t), b * np.sin(t)]


def parabola(r, x0, x1, n):
    x = np.linspace(x0, x1, n)
    return np.c_[x, x ** 2 / (2 * r)]


def log_spiral(k, t0, t1, n):
    t = np.linspace(t0, t1, n)
    return np.c_[np.cos(t), np.sin(t)] * np.exp(k * t)[:, None]


def cases():
    """(label, points, options) of the sweep, deterministic."""
    rng = np.random.default_rng(20261221)
    out = []
    quad_key = None

    def size():
        return 10.0 ** rng.uniform(-2, 2)

    def add(label, p, **opts):
        out.append((label, np.asarray(p, float), opts))

    fams = ["lac:2", "lac:0.5", "lac:-1", "quad"]
    for kind in fams:
        for j in range(4):  # lac arcs of modest radius ratio
            alpha = {"lac:2": 2.0, "lac:0.5": 0.5, "lac:-1": -1.0, "quad": 2.0}[kind]
            n = int(rng.integers(6, 41))
            r0, r1 = 1.0, float(np.exp(rng.uniform(0.3, 2.0)))
            p, _ = lac_curve(alpha, r0, r1, n, turn=rng.uniform(0.8, 4.0))
            add(f"{kind} lac({alpha:g}) arc r1/r0={r1:.2g} n={n}", p * size(), kind=kind)
        for j in range(4):  # starting near the radius root: the first span's curvature nearly blows up
            alpha = {"lac:2": 2.0, "lac:0.5": 0.5, "lac:-1": 2.0, "quad": 2.0}[kind]
            n = int(rng.integers(6, 41))
            r0 = 10.0 ** rng.uniform(-3, -1)
            p, _ = lac_curve(alpha, r0, 1.0, n, turn=rng.uniform(1.0, 5.0))
            add(f"{kind} lac({alpha:g}) from r0={r0:.2g} n={n}", p * size(), kind=kind)
        for j in range(3):  # eccentric ellipse arcs through a major vertex, open
            n = int(rng.integers(6, 41))
            e = rng.uniform(2, 6)
            c = rng.uniform(-0.3, 0.3)
            add(f"{kind} ellipse {e:.2g}:1 arc n={n}", ellipse(e, 1, c - 1.2, c + 1.2, n) * size(), kind=kind)
        for j in range(2):  # closed ellipses
            n = int(rng.integers(8, 41))
            e = rng.uniform(1.2, 4)
            add(f"{kind} closed ellipse {e:.2g}:1 n={n}", ellipse(e, 1, 0, 2 * np.pi, n, closed=True) * size(),
                kind=kind, closed=True)
        for j in range(4):  # parabola near its vertex, small radius there (sparse samples)
            n = int(rng.integers(6, 17))
            r = 10.0 ** rng.uniform(-2, -0.5)
            add(f"{kind} parabola r={r:.2g} n={n}", parabola(r, -1 + 0.1 * j, 1 + 0.05 * j, n) * size(), kind=kind)
        for j in range(3):  # given end tangents on a log spiral / ellipse
            n = int(rng.integers(6, 41))
            k = rng.uniform(0.1, 0.5)
            t0, t1 = rng.uniform(0, 1), rng.uniform(2, 5)
            p = log_spiral(k, t0, t1, n)
            ta = t0 + np.pi / 2 + math.atan2(1.0, k) - np.pi / 2
            tb = t1 + np.pi / 2 + math.atan2(1.0, k) - np.pi / 2
            add(f"{kind} log spiral k={k:.2g} given tangents n={n}", p * size(), kind=kind, end_tangents=(ta, tb))
    for kind in ("logspiral", "clothoid"):
        for j in range(6):
            n = int(rng.integers(6, 41))
            k = rng.uniform(0.05, 0.6)
            t0, t1 = rng.uniform(0, 1), rng.uniform(2, 9)
            p = log_spiral(k, t0, t1, n)
            ta = t0 + np.pi / 2 + math.atan2(1.0, k) - np.pi / 2 + rng.normal(0, 0.02)
            tb = t1 + np.pi / 2 + math.atan2(1.0, k) - np.pi / 2 + rng.normal(0, 0.02)
            add(f"{kind} log spiral k={k:.2g} given tangents n={n}", p * size(), kind=kind, end_tangents=(ta, tb))
        for j in range(4):
            n = int(rng.integers(6, 41))
            e = rng.uniform(1.5, 5)
            p = ellipse(e, 1, 0.1, 2.9, n)
            add(f"{kind} ellipse {e:.2g}:1 arc cubic ends n={n}", p * size(), kind=kind, end_tangents="cubic")
        for j in range(8):  # given end tangents: the ellipse's own (j < 3), or off by a few degrees
            n = int(rng.integers(6, 41)) if j < 3 else int(rng.integers(5, 16))
            e = rng.uniform(1.2, 6)
            t0, t1 = (0.1, 2.9) if j < 3 else (rng.uniform(0, 0.5), rng.uniform(1.5, 3.0))
            p = ellipse(e, 1, t0, t1, n)
            ta, tb = (math.atan2(math.cos(t), -e * math.sin(t)) + (rng.normal(0, 0.05) if j >= 3 else 0.0)
                      for t in (t0, t1))
            add(f"{kind} ellipse {e:.2g}:1 given tangents{' (perturbed)' if j >= 3 else ''} n={n}", p * size(),
                kind=kind, end_tangents=(ta, tb))
        for j in range(2):
            n = int(rng.integers(8, 41))
            e = rng.uniform(1.2, 4)
            add(f"{kind} closed ellipse {e:.2g}:1 n={n}", ellipse(e, 1, 0, 2 * np.pi, n, closed=True) * size(),
                kind=kind, closed=True)
    return out


def _route(record):
    import symspiral.core.fast as fast

    real = fast.interpolate_compiled

    def spy(*a, **k):
        r = real(*a, **k)
        record.append(r[0] is not None)
        return r

    fast.interpolate_compiled = spy
    return real


def run_case(label, p, opts):
    import symspiral as ss
    import symspiral.core.fast as fast

    opts = dict(opts)
    if opts.get("kind") == "quad":
        opts["kind"] = ss.declare_family(radius=QUAD).key
    rec: list = []
    real = _route(rec)
    row = {"case": label}
    try:
        t = time.process_time()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = ss.interpolate(p, raise_on_failure=False, **opts)
        row["cpu"] = time.process_time() - t
    except Exception as exc:  # an error is a result of the sweep, named
        fast.interpolate_compiled = real
        row.update(route="error", converged=False, verified=False, ratio=math.nan, note=f"{type(exc).__name__}: {exc}"[:120])
        return row
    fast.interpolate_compiled = real
    if s.routes:
        row["route"] = "+".join(f"{a}:{b}" for a, b in s.routes)
    else:
        row["route"] = "compiled" if rec and rec[-1] else "general"
    row["converged"] = bool(s.converged)
    row["n"] = len(p)
    if not s.converged:
        row.update(verified=False, ratio=math.nan, note="not converged")
        return row
    try:
        v = ss.verify(s, dps=30, raise_on_failure=False)
        row.update(verified=bool(v.verified), ratio=float(v.backward_error), note=str(v.worst_equation))
    except Exception as exc:
        row.update(verified=False, ratio=math.nan, note=f"verify: {type(exc).__name__}: {exc}"[:120])
    return row


TIMED = [  # label, kind, data
    ("lac:2 ellipse 3:1 arc", "lac:2", "ellipse"),
    ("lac:2 lac(2) from r0 = 1e-2", "lac:2", "lac"),
    ("declared quadratic radius, ellipse 3:1 arc", "quad", "ellipse"),
    ("lac:0.5 ellipse 3:1 arc", "lac:0.5", "ellipse"),
]

CHILD = r"""
import json, sys, time, warnings
import numpy as np
sys.path.insert(0, {here!r})
import sweep_verify_compiled as m
import symspiral as ss
kind, data, n = {kind!r}, {data!r}, {n}
if kind == "quad":
    kind = ss.declare_family(radius=m.QUAD).key
if data == "ellipse":
    p = m.ellipse(3.0, 1.0, 0.2, 2.9, n)
else:
    p, _ = m.lac_curve(2.0, 1e-2, 1.0, n, turn=4.0)
ss.interpolate(p[::50], kind=kind)  # warm-up: the module loaded
t = time.process_time()
s = ss.interpolate(p, kind=kind)
cpu = time.process_time() - t
print(json.dumps({{"cpu": cpu, "converged": bool(s.converged), "routes": list(map(list, s.routes))}}))
"""


def time_checkouts(other, repeat, n=1000):
    import os
    import subprocess
    from pathlib import Path

    here = str(Path(__file__).resolve().parent)
    mine = str(Path(__file__).resolve().parent.parent)
    rows = []
    for label, kind, data in TIMED:
        got = {mine: [], other: []}
        for _ in range(repeat):
            for root in (other, mine):
                env = dict(os.environ, PYTHONPATH=root, MPLBACKEND="Agg")
                r = subprocess.run([sys.executable, "-c", CHILD.format(here=here, kind=kind, data=data, n=n)],
                                   capture_output=True, text=True, env=env)
                if r.returncode:
                    raise SystemExit(r.stderr[-2000:])
                got[root].append(json.loads(r.stdout.strip().splitlines()[-1]))
        a = [g["cpu"] for g in got[mine]]
        b = [g["cpu"] for g in got[other]]
        rows.append((label, a, b, got[mine][0]["routes"], got[other][0]["routes"]))
        print(f"{label}: this {np.median(a):.3f} s, other {np.median(b):.3f} s, ratio {np.median(a) / np.median(b):.2f} "
              f"(runs this {', '.join(f'{v:.3f}' for v in a)}; other {', '.join(f'{v:.3f}' for v in b)}); "
              f"routes {got[mine][0]['routes'] or 'compiled'} / {got[other][0]['routes'] or 'compiled'}", flush=True)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="markdown table to write")
    ap.add_argument("--json", help="rows as JSON")
    ap.add_argument("--cases", help="1-based rows, comma-separated")
    ap.add_argument("--title", default="")
    ap.add_argument("--time", metavar="OTHER", help="time 1,000-point compiled solves against this checkout")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    if args.time:
        time_checkouts(args.time, args.repeat)
        return 0
    import symspiral

    all_cases = cases()
    pick = range(len(all_cases)) if not args.cases else [int(c) - 1 for c in args.cases.split(",")]
    rows = []
    t0 = time.process_time()
    for i in pick:
        label, p, opts = all_cases[i]
        r = run_case(label, p, opts)
        r["i"] = i + 1
        rows.append(r)
        print(f"{i + 1:3d} {r['route']:<22} conv={r['converged']!s:<5} verified={r['verified']!s:<5} "
              f"{r['ratio']:9.3g} uT  {label}  {r.get('note', '')}", flush=True)
    comp = [r for r in rows if r["route"] == "compiled"]
    fail = [r for r in rows if not r["verified"]]
    fail_c = [r for r in comp if not r["verified"]]
    summary = (f"{len(rows)} solves from {symspiral.__file__.rsplit('/symspiral/', 1)[0]}: {len(comp)} on the "
               f"compiled route alone; failed verify: {len(fail)} ({len(fail_c)} of them compiled); "
               f"worst compiled ratio {max((r['ratio'] for r in comp), default=0):.3g} u T; "
               f"sweep CPU {time.process_time() - t0:.0f} s")
    print(summary)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"summary": summary, "rows": rows}, fh, indent=1)
    if args.out:
        lines = [f"## {args.title}".rstrip(), "", summary, "",
                 "| # | case | route | converged | verified | u T ratio | worst row / note |", "|---|---|---|---|---|---|---|"]
        for r in rows:
            lines.append(f"| {r['i']} | {r['case']} | {r['route']} | {r['converged']} | {r['verified']} | "
                         f"{r['ratio']:.3g} | {r.get('note', '')} |")
        with open(args.out, "a") as fh:
            fh.write("\n".join(lines) + "\n\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
