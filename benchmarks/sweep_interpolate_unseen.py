"""Interpolation on point sets and options that no test uses: what a new user meets.

Seeded.  Each case is one call of ``interpolate``, ``interpolate_many`` or ``from_spiro`` (or the CLI) on a
shape of its own (limaçons, Cassini ovals, epitrochoids, a NACA airfoil, Bézier S-curves, road-like
line/clothoid/arc sequences, glyph outlines, uneven spacing, nearly collinear runs, tiny and huge scales and
far offsets, 3,000-5,000 points) with options across ``kind``, ``closed``, ``end_tangents``, ``span_kinds``,
point types, Spiro lists, multiplicities and constraints.  Recorded per case: the outcome (ok /
ConvergenceError / InputError / other exception), CPU time, routes, loop warnings, ``verify``'s verdict where
cheap, for closed clothoid G2 contours and Spiro lists the distance to libspiro's curve on the same points
(relative to the size), and for scaled/offset copies the distance to the unscaled solve's curve.

Usage::

    PYTHONPATH=. python benchmarks/sweep_interpolate_unseen.py [--quick] [--json OUT.json]
"""
from __future__ import annotations

import argparse
import json
import resource
import signal
import subprocess
import sys
import tempfile
import time
import traceback
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import symspiral as ss  # noqa: E402
from symspiral.errors import ConvergenceError, InputError, LoopWarning  # noqa: E402


# ----------------------------------------------------------------------------- shapes
def limacon(n, a=1.0, b=1.5, rot=0.3):
    """r = b + a cos t (no inner loop for b > a), closed, n points."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False) + rot
    r = b + a * np.cos(t)
    return np.c_[r * np.cos(t), r * np.sin(t)]


def cassini(n, a=1.1, c=1.0):
    """One Cassini oval (a > c: a single peanut-shaped loop), closed."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False) + 0.1
    r2 = c * c * np.cos(2 * t) + np.sqrt(a ** 4 - c ** 4 * np.sin(2 * t) ** 2)
    r = np.sqrt(r2)
    return np.c_[r * np.cos(t), r * np.sin(t)]


def epitrochoid(n, R=3.0, r=1.0, d=0.5):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    k = (R + r) / r
    return np.c_[(R + r) * np.cos(t) - d * np.cos(k * t), (R + r) * np.sin(t) - d * np.sin(k * t)]


def naca(n, m=0.02, p=0.4, th=0.12):
    """NACA 4-digit airfoil, closed, trailing edge point first (a corner), cosine spacing."""
    beta = np.linspace(0, np.pi, n // 2 + 1)
    x = 0.5 * (1 - np.cos(beta))
    yt = 5 * th * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x ** 2 + 0.2843 * x ** 3 - 0.1036 * x ** 4)
    yt[-1] = 0.0  # closed trailing edge
    yc = np.where(x < p, m / p ** 2 * (2 * p * x - x ** 2), m / (1 - p) ** 2 * (1 - 2 * p + 2 * p * x - x ** 2))
    upper = np.c_[x, yc + yt][::-1]          # TE -> LE
    lower = np.c_[x, yc - yt][1:-1]          # LE -> TE, without both ends
    return np.vstack([upper, lower])


def bezier_s(n, jitter=0.0, rng=None):
    P = np.array([[0, 0], [3, 0.2], [-1, 2.8], [2, 3.0]], float)
    t = np.linspace(0, 1, n)
    if jitter and rng is not None:
        t[1:-1] += jitter * rng.uniform(-1, 1, n - 2) / n
        t.sort()
    B = np.c_[(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t ** 2 * (1 - t), t ** 3]
    return B @ P


def road(n_per=6):
    """Line, clothoid, arc (R = 50), clothoid back to straight, line: sampled at the pieces' own spacing."""
    from scipy.special import fresnel

    L1, A, Lc = 40.0, 30.0, 30.0          # line, clothoid parameter, arc length
    R = 50.0
    Ls = A * A / R
    pts = [np.c_[np.linspace(0, L1, n_per, endpoint=False), np.zeros(n_per)]]
    s = np.linspace(0, Ls, n_per, endpoint=False)
    S, C = fresnel(s / (A * np.sqrt(np.pi)))
    cl = np.c_[C, S] * A * np.sqrt(np.pi)
    pts.append(cl + [L1, 0])
    end = cl[-1] + [L1, 0] if len(cl) else np.array([L1, 0.0])
    # exact clothoid end point and heading
    S1, C1 = fresnel(Ls / (A * np.sqrt(np.pi)))
    e = np.array([C1, S1]) * A * np.sqrt(np.pi) + [L1, 0]
    th = Ls * Ls / (2 * A * A)
    ctr = e + R * np.array([-np.sin(th), np.cos(th)])
    phi = np.linspace(0, Lc / R, n_per, endpoint=False)
    arc = ctr + R * np.c_[np.sin(th + phi), -np.cos(th + phi)]
    pts.append(arc)
    del end
    return np.vstack(pts)


def glyph_d(n_arc=9):
    """A 'D': the straight stem (corners at both ends) and a half-ellipse bowl."""
    t = np.linspace(-np.pi / 2, np.pi / 2, n_arc)
    bowl = np.c_[0.2 + 0.5 * np.cos(t), 0.5 + 0.5 * np.sin(t)]
    return np.vstack([[[0.0, 0.0]], bowl, [[0.0, 1.0]]])


def uneven(n, rng):
    """sin(x) on [0, 6]: dense runs (spacing 0.01) between sparse ones (0.6)."""
    xs = [0.0]
    while xs[-1] < 6:
        h = 0.01 if int(xs[-1] / 1.5) % 2 else 0.6
        xs.append(xs[-1] + h * (1 + 0.1 * rng.uniform()))
    x = np.array(xs[:n])
    return np.c_[x, np.sin(x)]


def near_collinear(n, bow=1e-7):
    x = np.linspace(0, 1, n)
    return np.c_[x, bow * x * (1 - x)]


def big_spiral(n, turns=4.0, b=0.12):
    lam = np.linspace(0, 2 * np.pi * turns, n)
    r = np.exp(b * lam)
    return np.c_[r * np.cos(lam), r * np.sin(lam)]


def sine_road(n):
    x = np.linspace(0, 400, n)
    return np.c_[x, 12 * np.sin(x / 37) + 5 * np.sin(x / 11)]


# ----------------------------------------------------------------------------- peer
def libspiro_distance(spiro, pts, types, sp, num=64):
    """Largest distance from ``sp`` (sampled) to libspiro's curve on the same Spiro list, over the size."""
    from test_spiro import _polyline_distance  # noqa: WPS433 (the tests' own helpers)

    arr = spiro.points(pts, types)
    segs = spiro.run(arr, len(pts))
    if segs is None:
        return None
    _, xy, _, _ = spiro.sample(segs, 256)
    P = np.vstack([xy[i, :-1] for i in range(len(xy))] + [xy[-1, -1:]])
    t = np.arange(num) / num
    s = (sp.s[:-1, None] + t * sp.ds[:, None]).ravel()
    q = sp.position(s)
    size = float(np.ptp(pts, axis=0).max())
    return float(_polyline_distance(q, P).max() / size)


def curve_distance(a, b, num=32, scale=1.0, offset=0.0):
    """Largest distance between two splines sampled at the same fractions of each span, over the size
    (``a`` first mapped by x -> scale x + offset)."""
    t = np.arange(num + 1) / num
    qa = a.position(np.minimum((a.s[:-1, None] + t * a.ds[:, None]).ravel(), a.length)) * scale + offset
    qb = b.position(np.minimum((b.s[:-1, None] + t * b.ds[:, None]).ravel(), b.length))
    if qa.shape != qb.shape:
        return float("inf")
    size = float(np.ptp(b.points, axis=0).max())
    return float(np.abs(qa - qb).max() / size)


# ----------------------------------------------------------------------------- cases
class Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise Timeout()


def cases(quick: bool):
    rng = np.random.default_rng(20261221)
    C = []

    def add(name, fn, **meta):
        C.append(dict(name=name, fn=fn, **meta))

    # closed shapes under the kinds
    closed_shapes = dict(limacon=limacon(16), limacon_dimpled=limacon(20, a=1.0, b=1.05),
                         cassini=cassini(24), cassini_peanut=cassini(32, a=1.02, c=1.0),
                         epitrochoid=epitrochoid(36))
    for nm, P in closed_shapes.items():
        for kind in ("auto", "clothoid", "logspiral", "lac:0.5"):
            add(f"{nm} closed kind={kind}", lambda P=P, kind=kind: ss.interpolate(P, closed=True, kind=kind),
                pts=P, closed=True, kind=kind, spiro_types="c" * len(P) if kind == "clothoid" else None)
    # airfoil: trailing edge a corner
    A = naca(40)
    add("naca2412 closed corner TE", lambda: ss.interpolate(A, closed=True, point_types={0: "corner"}), pts=A)
    add("naca2412 closed corner TE clothoid",
        lambda: ss.interpolate(A, closed=True, point_types={0: "corner"}, kind="clothoid"), pts=A)
    add("naca2412 spiro v+c", lambda: ss.from_spiro([(x, y, "v" if i == 0 else "c") for i, (x, y) in enumerate(A)]),
        pts=A, spiro_types="v" + "c" * (len(A) - 1))
    # Bézier S-curves (inflect)
    for n in (8, 25):
        B = bezier_s(n, 0.3, rng)
        for kind in ("auto", "clothoid", "lac:0.5", "logspiral"):
            for et in ("not-a-knot", "cubic", "free"):
                add(f"bezier_s n={n} kind={kind} ends={et}",
                    lambda B=B, kind=kind, et=et: ss.interpolate(B, kind=kind, end_tangents=et), pts=B)
        add(f"bezier_s n={n} spiro open", lambda B=B: ss.from_spiro(
            [(x, y, "{" if i == 0 else "}" if i == len(B) - 1 else "c") for i, (x, y) in enumerate(B)]),
            pts=B, spiro_types="{" + "c" * (len(B) - 2) + "}")
        add(f"bezier_s n={n} given end angles", lambda B=B: ss.interpolate(B, end_tangents=(0.1, 0.2), kind="clothoid"), pts=B)
    # road: line, clothoid, arc
    Rd = road()
    add("road auto", lambda: ss.interpolate(Rd), pts=Rd)
    add("road clothoid", lambda: ss.interpolate(Rd, kind="clothoid"), pts=Rd)
    add("road lines 0-4 clothoid", lambda: ss.interpolate(Rd, kind="clothoid", lines=[0, 1, 2, 3, 4]), pts=Rd)
    add("road spiro [ ] then c", lambda: ss.from_spiro(
        [(x, y, "{" if i == 0 else "[" if i == 4 else "]" if i == 5 else "}" if i == len(Rd) - 1 else "c")
         for i, (x, y) in enumerate(Rd)]),
        pts=Rd, spiro_types="{" + "c" * 3 + "[]" + "c" * (len(Rd) - 7) + "}")
    # glyph
    G = glyph_d()
    nG = len(G)
    add("glyph D corners+line", lambda: ss.interpolate(G, closed=True, point_types={0: "corner", nG - 1: "corner"},
                                                         lines=[nG - 1]), pts=G)
    add("glyph D spiro v c v", lambda: ss.from_spiro([(x, y, "v" if i in (0, nG - 1) else "c") for i, (x, y) in enumerate(G)]),
        pts=G, spiro_types="v" + "c" * (nG - 2) + "v")
    add("glyph D spiro o", lambda: ss.from_spiro([(x, y, "v" if i in (0, nG - 1) else "o") for i, (x, y) in enumerate(G)]),
        pts=G, spiro_types="v" + "o" * (nG - 2) + "v")
    add("glyph D clothoid g1 seam", lambda: ss.interpolate(G, closed=True, kind="clothoid", point_types={0: "g1"}), pts=G)
    # uneven
    U = uneven(40, rng)
    for kind in ("auto", "clothoid"):
        add(f"uneven dense/sparse kind={kind}", lambda kind=kind: ss.interpolate(U, kind=kind), pts=U)
    add("uneven multiplicity", lambda: ss.interpolate(U, kind="clothoid",
                                                      multiplicity=[1] + [2 if i == 5 else 1 for i in range(1, len(U) - 1)] + [1]), pts=U)
    # near collinear
    for bow in (1e-3, 1e-7, 1e-12):
        Nc = near_collinear(9, bow)
        for kind in ("auto", "clothoid", "logspiral"):
            add(f"near-collinear bow={bow:g} kind={kind}", lambda Nc=Nc, kind=kind: ss.interpolate(Nc, kind=kind), pts=Nc)
    # spans, constraints
    S = big_spiral(12, turns=1.5, b=0.2)
    add("spiral span_kinds {3: clothoid}", lambda: ss.interpolate(S, span_kinds={3: "clothoid"}), pts=S)
    add("spiral constraint ds_0-ds_1", lambda: ss.interpolate(S, end_tangents="free", constraints=["ds_0 - ds_1"]), pts=S)
    add("spiral radii pin", lambda: ss.interpolate(S, radii={4: float(np.hypot(*S[4])) * 1.02}), pts=S)
    add("spiral tangents pin clothoid", lambda: ss.interpolate(S, tangents={5: 2.0}, kind="clothoid"), pts=S)
    add("spiral segments_per_span=2", lambda: ss.interpolate(S, segments_per_span=2), pts=S)
    add("spiral declared quad-curv", lambda: ss.interpolate(S, kind=_declared()), pts=S)
    add("spiral lac:-0.5", lambda: ss.interpolate(S, kind="lac:-0.5"), pts=S)
    # scale / offset: compared with the unit-scale solve
    for nm, P, kw in (("limacon", limacon(16), dict(closed=True)), ("bezier_s", bezier_s(12), {}),
                      ("spiral", S, {}), ("limacon clothoid", limacon(16), dict(closed=True, kind="clothoid")),
                      ("bezier clothoid", bezier_s(12), dict(kind="clothoid"))):
        for scale, off in ((1e-8, 0.0), (1e8, 0.0), (1.0, 1e6), (1e-3, 1e6)):
            Q = P * scale + off
            add(f"{nm} scale={scale:g} offset={off:g}", lambda Q=Q, kw=kw: ss.interpolate(Q, **kw), pts=Q,
                ref=(P, kw, scale, off))
    # Spiro lists at tiny/huge scale and far offsets, against libspiro on the same list
    Bs, Gs = bezier_s(10), glyph_d()
    for scale, off in ((1e-8, 0.0), (1e8, 0.0), (1.0, 1e6)):
        for nm, P, ty in (("bezier {c}", Bs, "{" + "c" * (len(Bs) - 2) + "}"),
                          ("bezier {o}", Bs, "{" + "o" * (len(Bs) - 2) + "}"),
                          ("glyph v c v", Gs, "v" + "c" * (len(Gs) - 2) + "v")):
            Q = P * scale + off
            add(f"spiro {nm} scale={scale:g} offset={off:g}",
                lambda Q=Q, ty=ty: ss.from_spiro([(x, y, t) for (x, y), t in zip(Q, ty)]), pts=Q, spiro_types=ty)
        Q = Bs * scale + off
        add(f"bezier free ends kappa rows scale={scale:g} offset={off:g}",
            lambda Q=Q: ss.interpolate(Q, kind="clothoid", end_tangents="free",
                                       constraints=["kappa_1 - kappa_0", "kappa_9 - kappa_8"]),
            pts=Q, spiro_types="{" + "c" * (len(Bs) - 2) + "}")
    # many at once
    sets = [bezier_s(8 + k, 0.3, rng) for k in range(6)] + [big_spiral(10 + k, 1.0) for k in range(4)]
    add("interpolate_many mixed", lambda: ss.interpolate_many(sets), many=sets)
    add("interpolate_many closed", lambda: ss.interpolate_many([limacon(12 + k) for k in range(5)], closed=True),
        many=[limacon(12 + k) for k in range(5)], many_kw=dict(closed=True))
    add("interpolate_many clothoid", lambda: ss.interpolate_many(sets, kind="clothoid"), many=sets,
        many_kw=dict(kind="clothoid"))
    # large
    sizes = (3000,) if quick else (3000, 5000)
    for n in sizes:
        Sp = big_spiral(n)
        Sr = sine_road(n)
        Ep = epitrochoid(n)
        add(f"spiral n={n}", lambda Sp=Sp: ss.interpolate(Sp), pts=Sp, big=True)
        add(f"sine road n={n} auto", lambda Sr=Sr: ss.interpolate(Sr), pts=Sr, big=True)
        add(f"sine road n={n} clothoid", lambda Sr=Sr: ss.interpolate(Sr, kind="clothoid"), pts=Sr, big=True)
        add(f"epitrochoid n={n} closed clothoid", lambda Ep=Ep: ss.interpolate(Ep, closed=True, kind="clothoid"),
            pts=Ep, big=True)
    if quick:
        C = [c for i, c in enumerate(C) if i % 2 == 0 or c.get("big") or c.get("ref")]
    return C


_DECL = []


def _declared():
    if not _DECL:
        from symspiral import Family, register_family

        register_family(Family(name="sweep-quadratic-curvature", curvature=lambda t, a, b: a + (b - a) * t ** 2,
                               chord_method="quadrature"))
        _DECL.append("sweep-quadratic-curvature")
    return _DECL[0]


# ----------------------------------------------------------------------------- CLI cases
def cli_cases():
    rows = []
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        G = glyph_d()
        f = d / "glyph.csv"
        f.write_text("x,y,type\n" + "".join(f"{float(x)!r},{float(y)!r},{'v' if i in (0, len(G) - 1) else 'c'}\n"
                                            for i, (x, y) in enumerate(G)))
        f2 = d / "limacon.csv"
        f2.write_text("".join(f"{float(x)!r},{float(y)!r}\n" for x, y in limacon(16)))
        f3 = d / "bad.csv"
        f3.write_text("0,0\n1,1\n1,1\n2,0\n")
        for nm, args in (("cli spiro list", [str(f)]), ("cli closed", [str(f2), "--closed"]),
                         ("cli closed clothoid corner", [str(f2), "--closed", "--kind", "clothoid", "--point-type", "3=corner"]),
                         ("cli duplicate point", [str(f3)]),
                         ("cli lac kind", [str(f2), "--closed", "--kind", "lac:0.5"])):
            t0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            r = subprocess.run([sys.executable, "-m", "symspiral", "solve", *args, "-o", str(d / "out.json")],
                               capture_output=True, text=True, timeout=300)
            t1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t = (t1.ru_utime + t1.ru_stime) - (t0.ru_utime + t0.ru_stime)  # the child's CPU time
            err = [ln for ln in r.stderr.strip().splitlines() if ln.startswith(("error:", "warning:"))]
            rows.append(dict(name=nm, outcome={0: "ok", 2: "InputError", 3: "ConvergenceError"}.get(r.returncode,
                                                                                                       f"exit {r.returncode}"),
                             message=" | ".join(err[-2:])[:300], cpu=t))
    return rows


# ----------------------------------------------------------------------------- run
def run_case(c, spiro, do_verify: bool):
    row = dict(name=c["name"])
    signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(240)
    t0 = time.process_time()
    try:
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            out = c["fn"]()
        row["cpu"] = time.process_time() - t0
        row["loops"] = sum(issubclass(x.category, LoopWarning) for x in w)
        if isinstance(out, list):
            bad = [type(s).__name__ for s in out if not isinstance(s, ss.Spline)]
            row["outcome"] = "ok" if not bad else "errors: " + ",".join(bad)
            # each entry must be interpolate's spline
            dev = 0.0
            for P, s in zip(c["many"], out):
                if isinstance(s, ss.Spline):
                    ref = ss.interpolate(P, **c.get("many_kw", {}))
                    dev = max(dev, curve_distance(ref, s))
            row["vs_interpolate"] = dev
            return row
        sp = out
        row["outcome"] = "ok" if sp.converged else "not converged"
        row["routes"] = str(getattr(sp, "routes", ""))
        row["n_spans"] = sp.n_spans
        if do_verify and not c.get("big") and sp.n_spans <= 60:
            try:
                signal.alarm(120)
                rep = ss.verify(sp, dps=30)
                row["verified"] = bool(rep.verified)
            except Exception as e:  # noqa: BLE001 - a sweep records every failure
                row["verified"] = f"{type(e).__name__}: {str(e)[:120]}"
        if spiro is not None and c.get("spiro_types"):
            row["libspiro"] = libspiro_distance(spiro, c["pts"], c["spiro_types"], sp)
        if c.get("ref"):
            P, kw, scale, off = c["ref"]
            base = ss.interpolate(P, **kw)
            row["vs_unscaled"] = curve_distance(base, sp, scale=scale, offset=off)
    except Timeout:
        row["outcome"], row["cpu"] = "timeout", time.process_time() - t0
    except ConvergenceError as e:
        row["outcome"], row["cpu"], row["message"] = "ConvergenceError", time.process_time() - t0, str(e)[:300]
    except InputError as e:
        row["outcome"], row["cpu"], row["message"] = "InputError", time.process_time() - t0, str(e)[:300]
    except Exception as e:  # noqa: BLE001
        row["outcome"], row["cpu"] = f"{type(e).__name__}", time.process_time() - t0
        row["message"] = str(e)[:300]
        row["traceback"] = traceback.format_exc()[-1500:]
    finally:
        signal.alarm(0)
    return row


def _cell(r: dict) -> str:
    """One case's result in a table cell: outcome, verify's verdict, libspiro and scale figures."""
    out = r.get("outcome", "?")
    if "verified" in r:
        v = r["verified"]
        out += ", verified" if v is True else ", NOT verified" if v is False else ", verify error"
    if r.get("libspiro") is not None:
        out += f", libspiro {r['libspiro']:.1e}"
    if r.get("vs_unscaled") is not None:
        out += f", vs unit scale {r['vs_unscaled']:.1e}"
    return out


def report(before: list, after: list, head: str) -> str:
    """Markdown: outcome counts before and after, and every case whose cell changed."""
    b = {r["name"]: r for r in before}
    lines = [head, "", "| | before | after |", "|---|---|---|"]
    for key in ("ok", "InputError", "ConvergenceError"):
        lines.append(f"| {key} | {sum(r.get('outcome') == key for r in before)} | "
                     f"{sum(r.get('outcome') == key for r in after)} |")
    other = lambda rows: sum(r.get("outcome") not in ("ok", "InputError", "ConvergenceError") for r in rows)  # noqa: E731
    lines.append(f"| other exception / timeout | {other(before)} | {other(after)} |")
    rej = lambda rows: sum(r.get("verified") is not True and "verified" in r for r in rows)  # noqa: E731
    lines.append(f"| verify rejects or fails (of the cases checked) | {rej(before)} | {rej(after)} |")
    lines += ["", "Cases whose result changed:", "", "| case | before | after |", "|---|---|---|"]
    for r in after:
        rb = b.get(r["name"])
        if rb is None:
            lines.append(f"| {r['name']} | (not run) | {_cell(r)} |")
        elif _cell(rb) != _cell(r) or rb.get("message", "")[:60] != r.get("message", "")[:60]:
            lines.append(f"| {r['name']} | {_cell(rb)}{': ' + rb['message'][:90] if rb.get('message') else ''} | "
                         f"{_cell(r)}{': ' + r['message'][:90] if r.get('message') else ''} |")
    bad = [r for r in after if "verified" in r and r["verified"] is not True]
    if bad:
        lines += ["", "verify's rejections after:", ""] + [f"- {r['name']}: {_cell(r)}" for r in bad]
    ratios = [r["cpu"] / b[r["name"]]["cpu"] for r in after
              if r["name"] in b and r.get("cpu") and b[r["name"]].get("cpu") and b[r["name"]]["cpu"] > 2e-3]
    if ratios:
        lines += ["", f"CPU after/before, cases above 2 ms (one run each, not interleaved: a screen for large "
                      f"changes, not a timing): median {np.median(ratios):.2f}, min {min(ratios):.2f}, "
                      f"max {max(ratios):.2f} over {len(ratios)} cases."]
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", default=None)
    ap.add_argument("--no-verify", action="store_true")
    ap.add_argument("--only", default=None, help="substring of case names")
    ap.add_argument("--report", nargs=2, metavar=("BEFORE.json", "AFTER.json"),
                    help="print the markdown comparison of two --json runs")
    args = ap.parse_args(argv)
    if args.report:
        rows = [json.loads(Path(f).read_text()) for f in args.report]
        print(report(rows[0], rows[1], f"Before: {args.report[0]}; after: {args.report[1]}."))
        return rows
    try:
        from suite import _Spiro
        spiro = _Spiro()
    except Exception:  # noqa: BLE001
        spiro = None
    sys.path.insert(0, str(HERE.parent / "tests"))
    rows = []
    for c in cases(args.quick):
        if args.only and args.only not in c["name"]:
            continue
        r = run_case(c, spiro, not args.no_verify)
        rows.append(r)
        extra = {k: v for k, v in r.items() if k not in ("name", "traceback")}
        print(f"{r['name']:<48} " + json.dumps(extra, default=str)[:400], flush=True)
    if not args.only:
        for r in cli_cases():
            rows.append(r)
            print(f"{r['name']:<48} " + json.dumps({k: v for k, v in r.items() if k != 'name'}), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1, default=str))
    return rows


if __name__ == "__main__":
    main()
