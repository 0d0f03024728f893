"""Fits of curves that no test or benchmark of the project uses, in every kind, as a new user would try them.

Curves (exact samples of known curves, their curvature from the exact parametrisation): a limaçon
r = 1 + 0.5 cos t (closed), an epitrochoid (closed), a Cassini oval of the peanut kind (closed, inflecting),
a NACA 2412 airfoil (closed, sharp trailing edge, cosine spacing), Bézier cubic S curves, an Euler spiral,
logarithmic spirals of growth rates outside the project's 0.1–0.3, a road (line, clothoid, arc, clothoid,
line), the outline of DejaVu Sans' 'O' and 'S' from fontTools (closed; 'S' has corners at its stroke ends),
and curves sampled unevenly (dense and sparse runs).  Kinds: ``auto``, ``clothoid``, ``logspiral``,
``lac:-1``, ``lac:0.5``, ``lac:2`` and the declared family ``radius = a + (b - a) t²``.  Exact data at
tol = 1e-2 … 1e-5 of the diagonal, noisy data (σ = 1e-4 or 1e-3 of it) at tol = 3σ.

Recorded per fit: the outcome (ok / ConvergenceError / InputError / other exception / timeout), the reported
and the brute-force largest distance (dense samples of the fitted curve, no foot-point Newton) over tol,
spans, CPU time (``time.process_time``), loop warnings, the fit's curvature extrema and the exact curve's.

    python benchmarks/sweep_fit_unseen.py [--quick] [--seed 0] [--json OUT.json] [--timeout 120]
        [--only NAME,...] [--kinds auto,clothoid]

Run it with ``PYTHONPATH`` set to the checkout to measure.  ``--quick``: each curve once per kind at one
tolerance (cycled), and the noisy cases for ``auto`` and ``clothoid`` only.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
import traceback
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))

import symspiral as ss  # noqa: E402
from symspiral.core.fairness import fairness_of_samples  # noqa: E402
from symspiral.errors import ConvergenceError, InputError  # noqa: E402

KINDS = ("auto", "clothoid", "logspiral", "lac:-1", "lac:0.5", "lac:2", "declared")
TOLS = (1e-2, 1e-3, 1e-4, 1e-5)
NOISE = (1e-4, 1e-3)


# ---------------------------------------------------------------------------------------------------------
# exact curves: each returns (points, closed, s_dense, kappa_dense) with the exact curvature on a dense grid


def _param(f, u, u_dense, closed):
    """Points f(u) and the curvature of f on u_dense by central differences of the exact map."""
    p = f(u_dense)
    h = 1e-5 * (u_dense[-1] - u_dense[0])
    d1 = (f(u_dense + h) - f(u_dense - h)) / (2 * h)
    d2 = (f(u_dense + h) - 2 * p + f(u_dense - h)) / (h * h)
    kap = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3
    s = np.concatenate([[0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    return f(u), closed, s, kap


def _grid(lo, hi, m, closed, uneven, rng):
    """m parameters in [lo, hi] (without hi on a closed curve): even, or in runs 8× denser and sparser."""
    if not uneven:
        return np.linspace(lo, hi, m, endpoint=not closed)
    runs = rng.integers(4, 9)
    w = np.repeat(rng.permutation(np.resize([1.0, 8.0], runs)), 1)  # density of each run
    cuts = np.sort(rng.uniform(0, 1, runs - 1))
    edges = np.concatenate([[0], cuts, [1]])
    dens = np.repeat(w, 1)
    # the cumulative of a piecewise-constant density, inverted at m even levels
    mass = np.concatenate([[0], np.cumsum(dens * np.diff(edges))])
    lev = np.linspace(0, mass[-1], m, endpoint=not closed)
    x = np.interp(lev, mass, edges)
    return lo + (hi - lo) * x


def limacon(m, rng, uneven=False):
    f = lambda u: (1 + 0.5 * np.cos(u))[:, None] * np.c_[np.cos(u), np.sin(u)]  # noqa: E731
    return _param(f, _grid(0, 2 * np.pi, m, True, uneven, rng), np.linspace(0, 2 * np.pi, 40001)[:-1], True)


def epitrochoid(m, rng, uneven=False):
    R, r, d = 3.0, 1.0, 0.4  # (R + r)/r = 4 lobes; d small enough for no loop and no cusp
    f = lambda u: np.c_[(R + r) * np.cos(u) - d * np.cos((R + r) / r * u),  # noqa: E731
                        (R + r) * np.sin(u) - d * np.sin((R + r) / r * u)]
    return _param(f, _grid(0, 2 * np.pi, m, True, uneven, rng), np.linspace(0, 2 * np.pi, 40001)[:-1], True)


def cassini(m, rng, uneven=False):
    a, c = 1.15, 1.0  # c < a < c √2: a peanut (inflecting) oval

    def f(u):
        r2 = c * c * np.cos(2 * u) + np.sqrt(a ** 4 - c ** 4 * np.sin(2 * u) ** 2)
        return np.sqrt(r2)[:, None] * np.c_[np.cos(u), np.sin(u)]

    return _param(f, _grid(0, 2 * np.pi, m, True, uneven, rng), np.linspace(0, 2 * np.pi, 40001)[:-1], True)


def naca2412(m, rng, uneven=False):
    """NACA 2412 (closed trailing edge variant, coefficient -0.1036), cosine spacing: upper surface from the
    trailing edge to the leading edge, then the lower one back."""
    mc, pc, tc = 0.02, 0.4, 0.12

    def f(u):  # u in [0, 2π): x = (1 + cos u)/2 runs 1 → 0 → 1
        x = 0.5 * (1 + np.cos(u))
        yt = 5 * tc * (0.2969 * np.sqrt(np.abs(x)) - 0.1260 * x - 0.3516 * x ** 2 + 0.2843 * x ** 3
                       - 0.1036 * x ** 4)
        yc = np.where(x < pc, mc / pc ** 2 * (2 * pc * x - x ** 2), mc / (1 - pc) ** 2 * (1 - 2 * pc + 2 * pc * x - x ** 2))
        dyc = np.where(x < pc, 2 * mc / pc ** 2 * (pc - x), 2 * mc / (1 - pc) ** 2 * (pc - x))
        th = np.arctan(dyc)
        sgn = np.where(np.sin(u) >= 0, 1.0, -1.0)  # upper for u in [0, π]
        return np.c_[x - sgn * yt * np.sin(th), yc + sgn * yt * np.cos(th)]

    # the leading edge at u = π is smooth in u (x ~ (u - π)², yt ~ |u - π|); the trailing edge is a corner
    q, closed, _, _ = _param(f, _grid(0, 2 * np.pi, m, True, uneven, rng), np.linspace(0.1, 0.2, 3), True)
    return q, closed, None, None  # its camber's curvature jumps at x = 0.4: extrema not compared


def bezier_s(m, rng, uneven=False):
    P = np.array([[0, 0], [1.2, 0.1], [-0.2, 0.9], [1, 1]]) * [2.0, 1.0] + rng.uniform(-0.05, 0.05, (4, 2))
    f = lambda u: ((1 - u) ** 3)[:, None] * P[0] + (3 * u * (1 - u) ** 2)[:, None] * P[1] \
        + (3 * u ** 2 * (1 - u))[:, None] * P[2] + (u ** 3)[:, None] * P[3]  # noqa: E731
    return _param(f, _grid(0, 1, m, False, uneven, rng), np.linspace(0, 1, 40001), False)


def euler(m, rng, uneven=False):
    """κ(s) = s on s ∈ [0.3, 2.2] (Fresnel integrals, scale √(π/2))."""
    from scipy.special import fresnel

    k = np.sqrt(np.pi)

    def f(u):
        S, C = fresnel(u / k)
        return k * np.c_[C, S]

    lo, hi = 0.3, 2.2
    sd = np.linspace(lo, hi, 40001)
    return f(_grid(lo, hi, m, False, uneven, rng)), False, sd - lo, sd


def logspiral_b(b, turns):
    def make(m, rng, uneven=False):
        f = lambda u: np.exp(b * u)[:, None] * np.c_[np.cos(u), np.sin(u)]  # noqa: E731
        hi = 2 * np.pi * turns
        return _param(f, _grid(0, hi, m, False, uneven, rng), np.linspace(0, hi, 40001), False)
    return make


def road(m, rng, uneven=False):
    """Line 1, clothoid 1 (κ 0 → 0.8), arc 1.2, clothoid 1 (0.8 → 0), line 1: κ piecewise linear in s."""
    L = np.array([1.0, 1.0, 1.2, 1.0, 1.0])
    e = np.concatenate([[0], np.cumsum(L)])
    K = 0.8
    sd = np.linspace(0, e[-1], 400001)
    kap = np.interp(sd, [e[0], e[1], e[2], e[3], e[4], e[5]], [0, 0, K, K, 0, 0])
    th = np.concatenate([[0], np.cumsum(0.5 * (kap[1:] + kap[:-1]) * np.diff(sd))])  # exact: κ is linear
    # position by Simpson on the fine grid: error ~ h^4
    z = np.exp(1j * th)
    h = sd[1] - sd[0]
    pos = np.concatenate([[0], np.cumsum((z[:-1] + z[1:]) * h / 2)])  # trapezoid: error ~ h² L ≈ 1e-11
    s = e[-1] * _grid(0, 1, m, False, uneven, rng)
    x, y = np.interp(s, sd, pos.real), np.interp(s, sd, pos.imag)
    keep = slice(None, None, 10)
    return np.c_[x, y], False, sd[keep], kap[keep]


def glyph(char):
    def make(m, rng, uneven=False):
        """The first contour of the glyph in DejaVu Sans (matplotlib's font), sampled by arclength."""
        from fontTools.pens.recordingPen import DecomposingRecordingPen
        from fontTools.ttLib import TTFont
        import matplotlib

        font = TTFont(Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf")
        gs = font.getGlyphSet()
        pen = DecomposingRecordingPen(gs)
        gs[font.getBestCmap()[ord(char)]].draw(pen)
        segs, cur, start = [], None, None
        for op, args in pen.value:
            if op == "moveTo":
                if segs:
                    break  # the first contour only
                cur = start = np.array(args[0], float)
            elif op == "lineTo":
                segs.append(("l", cur, np.array(args[0], float)))
                cur = segs[-1][2]
            elif op == "qCurveTo":  # TrueType: implied on-curve points between off-curve ones
                pts = [np.array(a, float) for a in args]
                offs, end = pts[:-1], pts[-1]
                for i, c in enumerate(offs):
                    nxt = end if i == len(offs) - 1 else 0.5 * (c + offs[i + 1])
                    segs.append(("q", cur, c, nxt))
                    cur = nxt
            elif op == "closePath":
                if np.hypot(*(cur - start)) > 0:
                    segs.append(("l", cur, start))
        dense = []
        for sg in segs:
            t = np.linspace(0, 1, 400, endpoint=False)[:, None]
            if sg[0] == "l":
                dense.append(sg[1] + t * (sg[2] - sg[1]))
            else:
                dense.append((1 - t) ** 2 * sg[1] + 2 * t * (1 - t) * sg[2] + t ** 2 * sg[3])
        d = np.vstack(dense) / 1000.0
        s = np.concatenate([[0], np.cumsum(np.hypot(*np.diff(np.vstack([d, d[:1]]), axis=0).T))])
        u = _grid(0, s[-1], m, True, uneven, rng)
        q = np.c_[np.interp(u, s, np.r_[d[:, 0], d[0, 0]]), np.interp(u, s, np.r_[d[:, 1], d[0, 1]])]
        return q, True, None, None  # no exact curvature (piecewise quadratic: κ jumps)
    return make


CURVES = {
    "limacon": limacon,
    "epitrochoid": epitrochoid,
    "cassini": cassini,
    "naca2412": naca2412,
    "bezier-S": bezier_s,
    "euler": euler,
    "logspiral-0.03": logspiral_b(0.03, 1.5),
    "logspiral-0.6": logspiral_b(0.6, 1.2),
    "logspiral--0.2": logspiral_b(-0.2, 2.0),
    "road": road,
    "glyph-O": glyph("O"),
    "glyph-S": glyph("S"),
}
SIZES = (150, 600, 2000, 5000)


def exact_extrema(s, kap, closed):
    if s is None:
        return None
    keep = slice(2, -2) if not closed else slice(None)
    return int(fairness_of_samples(s[keep], kap[keep], closed=closed)["extrema"])


def brute(spline, q, closed: bool, per_point: int = 40) -> float:
    """Largest distance of the data to the fitted curve from dense samples (no foot-point Newton): each
    point's distance to the two chords of the polyline beside its nearest sample (a closed curve's polyline
    wraps at the seam), plus the chords' sagitta bound κ h²/8."""
    from scipy.spatial import cKDTree

    n = per_point * len(q)
    s = np.linspace(0, spline.length, n + 1)
    c = spline.position(s)
    if closed:
        c = c[:-1]  # the seam's sample once: chords wrap around
    _, k = cKDTree(c).query(q)
    nc = len(c)
    best = np.full(len(q), np.inf)
    for a in (k - 1, k):  # the chords on both sides of the nearest sample
        a = a % nc if closed else np.clip(a, 0, nc - 2)
        p0, p1 = c[a], c[(a + 1) % nc]
        e = p1 - p0
        t = np.clip(np.einsum("ij,ij->i", q - p0, e) / np.einsum("ij,ij->i", e, e), 0, 1)
        best = np.minimum(best, np.hypot(*(q - p0 - t[:, None] * e).T))
    h = spline.length / n
    kmax = float(np.max(np.abs(spline.curvature(s))))
    return float(best.max()), kmax * h * h / 8


class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout()


def run_case(case, timeout):
    name, kind, m, tolrel, noise, uneven, seed = case
    rng = np.random.default_rng(seed)
    q, closed, s, kap = CURVES[name](m, rng, uneven)
    diag = float(np.hypot(*np.ptp(q, axis=0)))
    if noise:
        sig = noise * diag
        q = q + rng.normal(0, sig, q.shape)
        tol = 3 * sig
    else:
        tol = tolrel * diag
    k = kind
    if kind == "declared":
        k = ss.declare_family(radius="a + (b - a)*t**2").key
    rec = dict(curve=name, kind=kind, m=m, tolrel=tolrel, noise=noise, uneven=uneven, seed=seed, closed=closed,
               exact_extrema=exact_extrema(s, kap, closed))
    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(int(timeout))
    t0 = time.process_time()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = ss.fit(q, tol, kind=k, closed=closed)
        rec["cpu"] = time.process_time() - t0
        signal.alarm(0)
        rec["outcome"] = "ok"
        rec["warnings"] = sorted({type(w.message).__name__ for w in caught})
    except _Timeout:
        rec.update(outcome="timeout", cpu=time.process_time() - t0)
        return rec
    except ConvergenceError as exc:
        signal.alarm(0)
        rec.update(outcome="ConvergenceError", cpu=time.process_time() - t0, message=str(exc)[:300])
        res = getattr(exc, "result", None)
        if res is None:
            return rec
    except InputError as exc:
        signal.alarm(0)
        rec.update(outcome="InputError", cpu=time.process_time() - t0, message=str(exc)[:300])
        return rec
    except Exception as exc:  # noqa: BLE001 (a sweep records every failure)
        signal.alarm(0)
        rec.update(outcome=type(exc).__name__, cpu=time.process_time() - t0,
                   message=(str(exc)[:200] + " | " + traceback.format_exc().splitlines()[-3].strip()))
        return rec
    rec["spans"] = int(res.n_spans)
    rec["lac_clothoid_spans"] = sum(f == "clothoid" for f in getattr(res.spline, "families", ()) or ())
    rec["reported"] = float(res.max_distance) / tol
    try:
        poly, slack = brute(res.spline, q, closed)
        if slack > 0.05 * tol:  # tight corners: the chords' bound is loose at 40 samples per point
            poly, slack = brute(res.spline, q, closed, per_point=400)
        rec["brute"], rec["brute_slack"] = poly / tol, slack / tol
        rec["loops"] = len(res.spline.warnings)
        rec["extrema"] = int(res.fairness["extrema"])
    except Exception as exc:  # noqa: BLE001
        rec["measure_error"] = f"{type(exc).__name__}: {exc}"[:200]
    return rec


def cases(quick: bool, seed: int):
    rng = np.random.default_rng(seed)
    out = []
    i = 0
    for name in CURVES:
        for kind in KINDS:
            tols = (TOLS[i % len(TOLS)],) if quick else TOLS
            i += 1
            for tr in tols:
                m = int(rng.choice(SIZES)) if not quick else int(rng.choice(SIZES[:3]))
                out.append((name, kind, m, tr, 0.0, bool(rng.uniform() < 0.3), int(rng.integers(1 << 30))))
            nkinds = ("auto", "clothoid") if quick else KINDS
            if kind in nkinds:
                for nz in NOISE:
                    m = int(rng.choice(SIZES)) if not quick else int(rng.choice(SIZES[:3]))
                    out.append((name, kind, m, 0.0, nz, False, int(rng.integers(1 << 30))))
    return out


def classify(r):
    """The failure classes of a record (empty: a good fit)."""
    bad = []
    if r["outcome"] != "ok":
        bad.append(r["outcome"])
    if "brute" in r and r["brute"] - r["brute_slack"] > 1 + 1e-6:
        bad.append("over tol")
    if "brute" in r and not (r["brute"] - r["brute_slack"] - 1e-3 <= r["reported"] <= r["brute"] + r["brute_slack"] + 1e-9):
        bad.append("distance misreported")  # the reported distance outside the brute-force bounds
    if r.get("cpu", 0) > 1.0 and r["m"] <= 2000:
        bad.append("slow")
    if r.get("loops"):
        bad.append("loops")
    if (not r["noise"] and r.get("exact_extrema") is not None and r.get("extrema") is not None
            and r["extrema"] > r["exact_extrema"]):
        bad.append("extra extrema")
    return bad


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None, help="write every record here (JSON lines)")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds of wall clock per fit")
    ap.add_argument("--only", default=None, help="comma-separated curve names")
    ap.add_argument("--kinds", default=None, help="comma-separated kinds")
    args = ap.parse_args(argv)
    todo = cases(args.quick, args.seed)
    if args.only:
        keep = set(args.only.split(","))
        todo = [c for c in todo if c[0] in keep]
    if args.kinds:
        keep = set(args.kinds.split(","))
        todo = [c for c in todo if c[1] in keep]
    # warm-up: the kernels of each kind loaded before the first timed fit
    a = np.linspace(0, 2, 60)
    for kind in KINDS:
        k = ss.declare_family(radius="a + (b - a)*t**2").key if kind == "declared" else kind
        try:
            ss.fit(np.c_[a, 0.3 * np.sin(a)], 1e-3, kind=k)
        except Exception:  # noqa: BLE001
            pass
    out = open(args.json, "w") if args.json else None
    print(f"# symspiral {ss.__file__}")
    print("| curve | kind | m | tol / noise | uneven | outcome | spans | reported/tol | brute/tol | CPU s | loops "
          "| extrema (exact) | failure |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    tally = {}
    for c in todo:
        r = run_case(c, args.timeout)
        r["failure"] = classify(r)
        for b in r["failure"] or ["good"]:
            tally[b] = tally.get(b, 0) + 1
        tn = f"3σ, σ={r['noise']:g}" if r["noise"] else f"{r['tolrel']:g}"
        fmt = lambda v: "" if v is None else f"{v:.3g}"  # noqa: E731
        print(f"| {r['curve']} | {r['kind']} | {r['m']} | {tn} | {'yes' if r['uneven'] else ''} | {r['outcome']} "
              f"| {r.get('spans', '')} | {fmt(r.get('reported'))} | {fmt(r.get('brute'))} | {r.get('cpu', 0):.2f} "
              f"| {r.get('loops', '')} | {r.get('extrema', '')} ({r.get('exact_extrema', '')}) "
              f"| {', '.join(r['failure'])} |", flush=True)
        if out:
            out.write(json.dumps(r) + "\n")
            out.flush()
    print()
    print(f"{len(todo)} fits: " + ", ".join(f"{k} {v}" for k, v in sorted(tally.items())))


if __name__ == "__main__":
    main()
