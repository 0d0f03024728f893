"""Probe ``fit`` on curves that neither tests/test_fit_heldout.py nor benchmarks/sweep_fit_unseen.py uses.

Curves (each defined once, symbolically where it is smooth, so that its curvature comes from exact
derivatives, not from differences of samples): a cardioid arc away from its cusp, a hypotrochoid without
cusps (closed), one open lobe of the lemniscate of Bernoulli, a cycloid arch without its cusps, a catenary,
a parabola arc, an involute of the circle, a Cornu spiral piece through its inflection and past a turn of
π on both sides, Lamé curves |x|ⁿ + |y|ⁿ = 1 for n = 3, 4, 5 (closed), a rounded rectangle (lines and
quarter circles: the curvature jumps, closed), a quintic Bézier, a C1 chain of three cubic Béziers (the
curvature jumps at the joins), a curtate trochoid, a sum of sines of close frequencies and the damped
spiral r = e^{-0.2t}(2 + sin 3t).

Each case: m points (150 … 2,000), even in the curve's parameter or uneven (increments drawn uniformly with a
largest-to-smallest ratio up to 5), scaled by 1e-3 … 1e4 and moved by 0 or 1e6 in x and y, exact at
tol = 1e-2 … 1e-5 of the diagonal or noisy (σ = 1e-4, 1e-3 of the diagonal) at tol = 3σ; every kind
(``auto``, ``clothoid``, ``logspiral``, ``lac:-1``, ``lac:0.5``, ``lac:2``, declared
``radius = a + (b - a) t²``).

Per fit: the outcome, the reported and the brute-force largest distance (the data against dense samples of
the fitted curve, the nearest chords and their sagitta bound; no foot-point Newton), CPU time
(``time.process_time``), loop warnings, the fit's curvature extrema (sampled densely here, with the
project's counting rule) and the exact curve's (the same rule on 40,001 exact samples).

    python benchmarks/sweep_fit_probe.py [--quick] [--seed 0] [--json OUT.jsonl] [--timeout 60]
        [--only CURVE,...] [--kinds KIND,...] [--case CURVE:KIND:M:TOL:NOISE:UNEVEN:SCALE:OFFSET:SEED]

``--case`` reruns one row: its arguments are printed in the row's last column.  Run it with ``PYTHONPATH``
set to the checkout to measure.
"""

from __future__ import annotations

import argparse
import json
import signal
import time
import traceback
import warnings
from functools import lru_cache

import numpy as np
import sympy as sp

import symspiral as ss
from symspiral.core.fairness import fairness_of_samples
from symspiral.errors import ConvergenceError, InputError
from suite import noisy_or_exact

KINDS = ("auto", "clothoid", "logspiral", "lac:-1", "lac:0.5", "lac:2", "declared")
TOLS = (1e-2, 1e-3, 1e-4, 1e-5)
NOISE = (1e-4, 1e-3)
SIZES = (150, 600, 2000)
SCALES = (1.0, 1e-3, 1e4)
OFFSETS = (0.0, 1e6)
DENSE = 40001

u = sp.Symbol("u")  # not declared real: (c²)^(n/2) then stays smooth, no Abs


# ---------------------------------------------------------------------------------------------------------
# curves: (x(u), y(u)) symbolic, the parameter interval, closed


def _polar(r):
    return r * sp.cos(u), r * sp.sin(u)


def _bezier(P):
    n = len(P) - 1
    bx = sum(sp.binomial(n, i) * (1 - u) ** (n - i) * u ** i * P[i][0] for i in range(n + 1))
    by = sum(sp.binomial(n, i) * (1 - u) ** (n - i) * u ** i * P[i][1] for i in range(n + 1))
    return bx, by


def _lame(n):
    h = sp.Rational(n, 2)  # |c|ⁿ as (c²)^(n/2): derivatives without Abs (no DiracDelta)
    return _polar(((sp.cos(u) ** 2) ** h + (sp.sin(u) ** 2) ** h) ** sp.Rational(-1, n))


SYMBOLIC = {
    "cardioid": (_polar(1 + sp.cos(u)), -np.pi + 0.4, np.pi - 0.4, False),
    "hypotrochoid": ((2 * sp.cos(u) + 0.6 * sp.cos(2 * u), 2 * sp.sin(u) - 0.6 * sp.sin(2 * u)), 0, 2 * np.pi, True),
    "lemniscate-lobe": ((sp.cos(u) / (1 + sp.sin(u) ** 2), sp.sin(u) * sp.cos(u) / (1 + sp.sin(u) ** 2)),
                        -np.pi / 2 + 0.25, np.pi / 2 - 0.25, False),
    "cycloid-arch": ((u - sp.sin(u), 1 - sp.cos(u)), 0.3, 2 * np.pi - 0.3, False),
    "catenary": ((u, sp.cosh(u)), -2.0, 2.0, False),
    "parabola": ((u, u ** 2 / 2), -2.5, 2.0, False),
    "involute": ((sp.cos(u) + u * sp.sin(u), sp.sin(u) - u * sp.cos(u)), 0.5, 4 * np.pi, False),
    "lame-3": (_lame(3), 0, 2 * np.pi, True),
    "lame-4": (_lame(4), 0, 2 * np.pi, True),
    "lame-5": (_lame(5), 0, 2 * np.pi, True),
    "bezier-quintic": (_bezier([(0, 0), (1, 1.5), (2, -1), (3, 1.8), (4.5, -0.5), (5, 1)]), 0.0, 1.0, False),
    "trochoid": ((u - sp.Rational(1, 2) * sp.sin(u), 1 - sp.Rational(1, 2) * sp.cos(u)), 0.0, 4 * np.pi, False),
    "close-sines": ((u, sp.sin(u) + sp.Rational(4, 5) * sp.sin(sp.Rational(23, 20) * u)), 0.0, 20.0, False),
    "damped-spiral": (_polar(sp.exp(-u / 5) * (2 + sp.sin(3 * u))), 0.0, 4 * np.pi, False),
}


@lru_cache(maxsize=None)
def _compiled(name):
    (x, y), lo, hi, closed = SYMBOLIC[name]
    f = sp.lambdify(u, (x, y), "numpy")
    d1 = sp.lambdify(u, (sp.diff(x, u), sp.diff(y, u)), "numpy")
    d2 = sp.lambdify(u, (sp.diff(x, u, 2), sp.diff(y, u, 2)), "numpy")

    def vec(g, t):
        a, b = g(t)
        return np.c_[np.broadcast_to(a, t.shape), np.broadcast_to(b, t.shape)].astype(float)

    return (lambda t: vec(f, t)), (lambda t: vec(d1, t)), (lambda t: vec(d2, t)), lo, hi, closed


def _symbolic(name, t):
    f, d1, d2, lo, hi, closed = _compiled(name)
    return f(lo + (hi - lo) * t), closed, (lambda tt: _dense_kappa(f, d1, d2, lo + (hi - lo) * tt))


def _dense_kappa(f, d1, d2, t):
    p, a, b = f(t), d1(t), d2(t)
    speed = np.hypot(*a.T)
    kap = (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]) / speed ** 3
    s = np.concatenate([[0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    return s, kap


def _cornu(t):
    """κ(s) = s for s in [-2.6, 3.2]: tangent turns 3.4 and 5.1 rad (beyond π) on either side of s = 0."""
    from scipy.special import fresnel

    lo, hi, k = -2.6, 3.2, np.sqrt(np.pi)

    def pos(tt):
        S, C = fresnel((lo + (hi - lo) * tt) / k)
        return k * np.c_[C, S]

    def dense(tt):
        sd = lo + (hi - lo) * tt
        return sd - lo, sd

    return pos(t), False, dense


def _rounded_rect(t):
    """A 4 × 2 rectangle with corners rounded at radius 0.5, by arclength from the middle of its lower side
    (closed; the seam on a line)."""
    W, H, R = 4.0, 2.0, 0.5
    a, b = W - 2 * R, H - 2 * R
    q = np.pi * R / 2
    L = np.array([a, q, b, q, a, q, b, q])
    e = np.concatenate([[0], np.cumsum(L)])

    def pos(tt):
        s = (np.asarray(tt) * e[-1] + a / 2) % e[-1]
        out = np.empty((len(s), 2))
        for i in range(8):
            sel = (s >= e[i]) & (s <= e[i + 1]) if i == 7 else (s >= e[i]) & (s < e[i + 1])
            r = s[sel] - e[i]
            ang = np.pi / 2 * (i // 2)  # heading of the i-th side
            side = i // 2
            starts = [(-a / 2, -H / 2), (W / 2, -b / 2), (a / 2, H / 2), (-W / 2, b / 2)]
            x0, y0 = starts[side]
            if i % 2 == 0:
                out[sel] = np.c_[x0 + r * np.cos(ang), y0 + r * np.sin(ang)]
            else:
                x1, y1 = x0 + a * np.cos(ang) * (side % 2 == 0) + b * np.cos(ang) * (side % 2 == 1), \
                    y0 + a * np.sin(ang) * (side % 2 == 0) + b * np.sin(ang) * (side % 2 == 1)
                cx, cy = x1 - R * np.sin(ang), y1 + R * np.cos(ang)  # centre on the left
                phi = ang - np.pi / 2 + r / R
                out[sel] = np.c_[cx + R * np.cos(phi), cy + R * np.sin(phi)]
        return out

    def dense(tt):
        s = (np.asarray(tt) * e[-1] + a / 2) % e[-1]
        idx = np.clip(np.searchsorted(e, s, side="right") - 1, 0, 7)
        return np.asarray(tt) * e[-1], np.where(idx % 2 == 1, 1 / R, 0.0)

    return pos(t), True, dense


def _bezier_chain(t):
    """Three cubic Béziers joined C1 (same tangent vector at the joins; the curvature jumps there)."""
    P = np.array([[0, 0], [1, 1], [2, 1], [3, 0], [4, -1], [5, 0.5], [6, 0.5], [7, 0.5], [8, 1.5], [9, 0]], float)

    def piece(tt, der):
        j = np.minimum((tt * 3).astype(int), 2)
        v = tt * 3 - j
        c = [P[3 * j + i] for i in range(4)]
        if der == 0:
            w = [(1 - v) ** 3, 3 * v * (1 - v) ** 2, 3 * v ** 2 * (1 - v), v ** 3]
        elif der == 1:
            w = [-3 * (1 - v) ** 2, 3 * (1 - v) ** 2 - 6 * v * (1 - v), 6 * v * (1 - v) - 3 * v ** 2, 3 * v ** 2]
        else:
            w = [6 * (1 - v), -12 + 18 * v, 6 - 18 * v, 6 * v]
        return sum(wi[:, None] * ci for wi, ci in zip(w, c))

    def dense(tt):
        return _dense_kappa(lambda x: piece(x, 0), lambda x: piece(x, 1), lambda x: piece(x, 2), tt)

    return piece(np.asarray(t, float), 0), False, dense


CURVES = list(SYMBOLIC) + ["cornu", "rounded-rect", "bezier-chain"]
NUMERIC = {"cornu": _cornu, "rounded-rect": _rounded_rect, "bezier-chain": _bezier_chain}


def grid(m, closed, uneven, rng):
    """m curve parameters in [0, 1] ([0, 1) when closed): even, or with random increments (ratio ≤ 5)."""
    if not uneven:
        return np.linspace(0, 1, m, endpoint=not closed)
    inc = rng.uniform(1, 5, m - 1 + int(closed))
    t = np.concatenate([[0], np.cumsum(inc)]) / inc.sum()
    return t[:-1] if closed else t


def sample(name, m, uneven, rng):
    """(points, closed, exact extrema count) of the unit-size curve."""
    closed = SYMBOLIC[name][3] if name in SYMBOLIC else name == "rounded-rect"
    t = grid(m, closed, uneven, rng)
    q, closed, dense = _symbolic(name, t) if name in SYMBOLIC else NUMERIC[name](t)
    td = np.linspace(0, 1, DENSE)  # closed: the seam's sample at both ends, so a jump there is seen
    s, kap = dense(td)
    ok = np.isfinite(kap)  # 0/0 of the Lamé curves' exact formulae on the axes: that one sample dropped
    s, kap = s[ok], kap[ok]
    return q, closed, int(fairness_of_samples(s, kap, closed=closed)["extrema"])


# ---------------------------------------------------------------------------------------------------------
# measuring


def brute(spline, q, closed, per_point=40):
    """(largest distance, sagitta bound) of the data to the fitted curve from per_point samples per data
    point: each point against the two chords beside its nearest sample; the true distance lies within
    [largest - bound, largest]."""
    from scipy.spatial import cKDTree

    n = per_point * len(q)
    s = np.linspace(0, spline.length, n + 1)
    c = spline.position(s)
    if closed:
        c = c[:-1]
    nc = len(c)
    _, k = cKDTree(c).query(q)
    d = np.full(len(q), np.inf)
    for a in (k - 1, k):
        a = a % nc if closed else np.clip(a, 0, nc - 2)
        p0, e = c[a], c[(a + 1) % nc] - c[a]
        w = np.clip(np.einsum("ij,ij->i", q - p0, e) / np.maximum(np.einsum("ij,ij->i", e, e), 1e-300), 0, 1)
        d = np.minimum(d, np.hypot(*(q - p0 - w[:, None] * e).T))
    h = spline.length / n
    kap = spline.curvature(s)
    return float(d.max()), float(np.max(np.abs(kap))) * h * h / 8, s, kap


class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout()


def run_case(case, timeout):
    name, kind, m, tolrel, noise, uneven, scale, offset, seed = case
    rng = np.random.default_rng(seed)
    q, closed, ext = sample(name, m, uneven, rng)
    q = q * scale + offset
    q, tol = noisy_or_exact(q, noise, tolrel, rng)
    k = ss.declare_family(radius="a + (b - a)*t**2").key if kind == "declared" else kind
    floor = 8 * np.finfo(float).eps * float(np.max(np.abs(q))) / tol  # (the coordinates' rounding, over tol)
    rec = dict(tol=tol, floor=floor, case=":".join(map(str, case)), curve=name, kind=kind, m=m, tolrel=tolrel, noise=noise, uneven=uneven,
               scale=scale, offset=offset, closed=closed, exact_extrema=ext,
               below_doubles=bool(tol < 1e-13 * max(float(np.max(np.abs(q))), float(np.max(np.ptp(q, axis=0))))))
    signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    t0 = time.process_time()
    res = None
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = ss.fit(q, tol, kind=k, closed=closed)
        rec.update(outcome="ok", warnings=sorted({type(w.message).__name__ for w in caught}))
    except _Timeout:
        rec.update(outcome="timeout")
    except ConvergenceError as exc:
        rec.update(outcome="ConvergenceError", message=str(exc)[:400])
        res = getattr(exc, "result", None)
    except InputError as exc:
        rec.update(outcome="InputError", message=str(exc)[:400])
    except Exception as exc:  # noqa: BLE001 (a sweep records every failure)
        rec.update(outcome=type(exc).__name__, message=str(exc)[:200] + " | " + traceback.format_exc().splitlines()[-3].strip())
    finally:
        rec["cpu"] = time.process_time() - t0
        signal.setitimer(signal.ITIMER_REAL, 0)
    if res is None:
        return rec
    rec["spans"] = int(res.n_spans)
    rec["reported"] = float(res.max_distance) / tol
    try:
        d, slack, s, kap = brute(res.spline, q, closed)
        if slack > 0.05 * tol:  # tight bends: refine the samples
            d, slack, _, _ = brute(res.spline, q, closed, per_point=400)
        rec["brute"], rec["slack"] = d / tol, slack / tol
        rec["loops"] = len(res.spline.warnings)
        sd = np.union1d(np.linspace(0, res.spline.length, 20001), res.spline.s)
        rec["extrema"] = int(fairness_of_samples(sd, res.spline.curvature(sd), closed=closed)["extrema"])
    except Exception as exc:  # noqa: BLE001
        rec["measure_error"] = f"{type(exc).__name__}: {exc}"[:200]
    return rec


def classify(r):
    """The failure classes of a record (empty: good)."""
    bad = []
    if r["outcome"] == "InputError" and r["below_doubles"]:
        return []  # documented: tol far below what doubles resolve at the coordinates
    if r["outcome"] != "ok":
        bad.append(r["outcome"])
    if r["outcome"] == "ok" and r["below_doubles"]:
        bad.append("accepted below doubles")
    if "brute" in r:
        if r["brute"] - r["slack"] > 1 + 1e-6 and r["outcome"] == "ok":
            bad.append("over tol")
        if abs(r["reported"] - r["brute"]) > r["slack"] + r.get("floor", 0.0) + 1e-6:  # (sagitta, rounding)
            bad.append("distance misreported")
    if r.get("cpu", 0) > 1.0 and r["m"] <= 2000:
        bad.append("slow")
    if r.get("loops"):
        bad.append("loops")
    if r.get("extrema") is not None and r["extrema"] > r["exact_extrema"]:
        # noisy data: listed apart (a fit within 3σ may follow the noise where the data are sparse)
        bad.append("extra extrema" if not r["noise"] else "extra extrema, noisy (not a failure)")
    return bad


def cases(quick, seed):
    rng = np.random.default_rng(seed)
    out, i = [], 0
    for name in CURVES:
        for kind in KINDS:
            tols = (TOLS[i % len(TOLS)],) if quick else TOLS
            for tr in tols:
                m = int(SIZES[i % 3]) if quick else int(rng.choice(SIZES))
                sc = float(rng.choice(SCALES)) if rng.uniform() < 0.4 else 1.0
                off = 1e6 if rng.uniform() < 0.25 else 0.0
                out.append((name, kind, m, tr, 0.0, i % 2 == 1, sc, off, int(rng.integers(1 << 30))))
                i += 1
            if kind in (("auto", "clothoid") if quick else KINDS):
                for nz in NOISE:
                    m = int(rng.choice(SIZES))
                    out.append((name, kind, m, 0.0, nz, bool(rng.uniform() < 0.5), 1.0, 0.0,
                                int(rng.integers(1 << 30))))
    return out


def parse_case(text):
    f = text.split(":")
    kind = f[1] if not f[1] == "lac" else f[1] + ":" + f.pop(2)
    return (f[0], kind, int(f[2]), float(f[3]), float(f[4]), f[5] == "True", float(f[6]), float(f[7]), int(f[8]))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None, help="write every record here (JSON lines)")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds of wall clock per fit")
    ap.add_argument("--only", default=None, help="comma-separated curve names")
    ap.add_argument("--kinds", default=None, help="comma-separated kinds")
    ap.add_argument("--case", action="append", default=[], help="one row's arguments, as printed")
    ap.add_argument("--tables", default=None, help="only tabulate the records of an earlier --json file")
    args = ap.parse_args(argv)
    if args.tables:
        rows = [json.loads(line) for line in open(args.tables)]
        for r in rows:
            r["failure"] = classify(r)
        return report(rows)
    todo = [parse_case(c) for c in args.case] or cases(args.quick, args.seed)
    if args.only:
        todo = [c for c in todo if c[0] in set(args.only.split(","))]
    if args.kinds:
        todo = [c for c in todo if c[1] in set(args.kinds.split(","))]
    a = np.linspace(0, 2, 60)  # warm-up: each kind's kernels loaded before the first timed fit
    for kind in KINDS:
        try:
            ss.fit(np.c_[a, 0.3 * np.sin(a)], 1e-3,
                   kind=ss.declare_family(radius="a + (b - a)*t**2").key if kind == "declared" else kind)
        except Exception:  # noqa: BLE001
            pass
    out = open(args.json, "w") if args.json else None
    print(f"# symspiral {ss.__file__}")
    rows = []
    for c in todo:
        r = run_case(c, args.timeout)
        r["failure"] = classify(r)
        rows.append(r)
        fmt = lambda v: "" if v is None else f"{v:.3g}"  # noqa: E731
        print(f"{r['outcome']:16s} {r.get('spans', ''):>4} rep {fmt(r.get('reported')):>7} brute {fmt(r.get('brute')):>7} "
              f"cpu {r['cpu']:6.2f} loops {r.get('loops', '')} ext {r.get('extrema', '')}({r['exact_extrema']}) "
              f"[{', '.join(r['failure'])}] --case {r['case']}" + (f"  «{r['message'][:160]}»" if r.get("message") else ""),
              flush=True)
        if out:
            out.write(json.dumps(r) + "\n")
            out.flush()
    report(rows)


def report(rows):
    """A table per outcome class: the tally, then each failing row with its --case arguments."""
    tally = {}
    for r in rows:
        for b in r["failure"] or ["good"]:
            tally.setdefault(b, []).append(r)
    print()
    print(f"{len(rows)} fits: " + ", ".join(f"{k} {len(v)}" for k, v in sorted(tally.items())))
    good = [r for r in rows if not [b for b in r["failure"] if "not a failure" not in b]]
    for lab, sel in (("exact", lambda r: not r["noise"]), ("noisy", lambda r: r["noise"])):
        n = [r for r in rows if sel(r)]
        ok = [r for r in n if r["outcome"] == "ok" and "over tol" not in r["failure"]
              or r["outcome"] == "InputError" and r["below_doubles"]]
        print(f"{lab}: within tol (or the documented InputError) {len(ok)}/{len(n)}; "
              f"no failure at all {len([r for r in good if sel(r)])}/{len(n)}")
    cpu = sorted(r["cpu"] for r in rows if r["outcome"] == "ok")
    if cpu:
        print(f"CPU s per fit (ok): median {cpu[len(cpu) // 2]:.2f}, 90th percentile {cpu[int(0.9 * (len(cpu) - 1))]:.2f}, "
              f"max {cpu[-1]:.2f}, sum {sum(r['cpu'] for r in rows):.1f}")
    for cls, rs in sorted(tally.items()):
        if cls == "good":
            continue
        print(f"\n### {cls} ({len(rs)})\n")
        print("| curve | kind | m | tol / noise | uneven | scale | offset | outcome | spans | reported/tol | brute/tol "
              "| CPU s | extrema (exact) | --case |")
        print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for r in rs:
            tn = f"3σ, σ={r['noise']:g}" if r["noise"] else f"{r['tolrel']:g}"
            fmt = lambda v: "" if v is None else f"{v:.3g}"  # noqa: E731
            print(f"| {r['curve']} | {r['kind']} | {r['m']} | {tn} | {'yes' if r['uneven'] else ''} | {r['scale']:g} "
                  f"| {r['offset']:g} | {r['outcome']} | {r.get('spans', '')} | {fmt(r.get('reported'))} "
                  f"| {fmt(r.get('brute'))} | {r['cpu']:.2f} | {r.get('extrema', '')} ({r['exact_extrema']}) "
                  f"| `{r['case']}` |")


if __name__ == "__main__":
    main()
