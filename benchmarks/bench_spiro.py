"""Spiro point lists: symspiral's ``from_spiro`` against libspiro on the same points and types.

Part 1: libspiro's six test paths (``tests/call-test.c`` in its repository, path0 … path5): per path and
solver the time per solve, Newton iterations, bending energy ∫κ² ds, the number of curvature extrema,
the largest curvature jump at G2 points and the largest distance between the curves.
Part 2: closed contours of 10, 100 and 10,000 G2 points (a jittered superellipse): time per span.
Part 3: where a closed solve spends its time (cProfile).

symspiral runs ``from_spiro`` with ``kind="auto"`` and ``kind="clothoid"`` (its default, libspiro's
conditions, is compared in tests/test_spiro.py); libspiro runs ``run_spiro`` + ``free_spiro`` through
ctypes (the binding in ``suite.py``).  Geometry: libspiro's segments are evaluated exactly from their
``spiro_seg`` fields (``_Spiro.sample``); its ``spiro_to_bpath`` Béziers are compared with that too.
CPU time (``time.process_time``), medians of repetitions interleaved across the compared solvers.
Writes ``benchmarks/results/spiro.md`` (or ``--out``).

    python benchmarks/bench_spiro.py [--quick] [--out FILE]
"""

from __future__ import annotations

import cProfile
import io
import pstats
import sys
import time
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import symspiral as ss  # noqa: E402
from symspiral.examples import spiro_note, spiro_path  # noqa: E402
from suite import (Spiro, fmt_t, interleaved, libspiro, machine_line, script_arguments, table_head,  # noqa: E402
                   write_results)  # (one libspiro binding, one timing loop, one table layout)

# libspiro's tests/call-test.c, path0 … path5 (packaged data: symspiral.examples.spiro_path)
PATHS = {k: spiro_path(k) for k in range(6)}
PATH_NOTES = {k: spiro_note(k) for k in range(6)}
# Newton iterations libspiro's own call-test.c notes for its solutions (a VERBOSE build prints them);
# the library does not return the count.
CALLTEST_ITERATIONS = {0: 5, 1: 6, 2: 26, 4: 2}
KINDS = ("auto", "clothoid")


# ----------------------------------------------------------------------------- helpers
# the machine line, the time format and the side-by-side timing loop: one copy, in suite.py
machine, fmt_t, interleaved = machine_line, fmt_t, interleaved


def polyline_distance(q: np.ndarray, P: np.ndarray, closed: bool = False) -> np.ndarray:
    """Distance from each point of ``q`` (k, 2) to the polyline through ``P`` (m, 2)."""
    from scipy.spatial import cKDTree

    if closed:
        P = np.vstack([P, P[:1]])
    _, j = cKDTree(P).query(q)
    best = np.full(len(q), np.inf)
    for off in (-1, 0):
        a = np.clip(j + off, 0, len(P) - 2)
        A, B = P[a], P[a + 1]
        AB = B - A
        t = np.clip(((q - A) * AB).sum(1) / np.maximum((AB * AB).sum(1), 1e-300), 0.0, 1.0)
        best = np.minimum(best, np.hypot(*(q - A - t[:, None] * AB).T))
    return best


def count_extrema(K: list, g2_joint: np.ndarray, closed: bool) -> int:
    """Curvature extrema of a chain of spans: ``K[i]`` the curvature samples of span i (both ends
    included), ``g2_joint[j]`` whether the curve is G2 at the joint before span j (j = 0 the start,
    or the seam of a closed curve).  The chain is cut at the other joints (corners, open ends); in
    each piece the extrema are the sign changes of κ's increments above round-off (a flat run
    between a rise and a fall counts once)."""
    n = len(K)
    scale = max(float(np.max(np.abs(np.concatenate(K)))), 1e-300)
    cuts = [j for j in range(n) if not g2_joint[j]]
    if closed and not cuts:
        order, wrap = list(range(n)), True
    else:
        first = cuts[0] if cuts else 0
        order, wrap = [(first + i) % n for i in range(n)] if closed else list(range(n)), False
    pieces, cur = [], []
    for i in order:
        if cur and not g2_joint[i]:
            pieces.append(cur)
            cur = []
        cur.append(i)
    pieces.append(cur)
    total = 0
    for piece in pieces:
        seq = np.concatenate([K[i] for i in piece])
        d = np.diff(seq)
        sg = np.sign(d[np.abs(d) > 1e-9 * scale])
        if len(sg) == 0:
            continue
        if wrap:
            sg = np.r_[sg, sg[:1]]
        total += int(np.count_nonzero(sg[1:] != sg[:-1]))
    return total


# ----------------------------------------------------------------------------- curve measures
def symspiral_measures(sp, num: int = 256) -> dict:
    """Samples and measures of a symspiral spline: per-span curvature samples (ends from the span
    records), dense positions, ∫κ² ds by Gauss–Legendre per span, extrema, jumps at G2 joints."""
    n = sp.n_spans
    recs = sp.segments
    ka = np.array([r["kappa_a"] for r in recs])
    kb = np.array([r["kappa_b"] for r in recs])
    t = np.arange(1, num) / num
    s_in = sp.s[:-1, None] + t * sp.ds[:, None]
    k_in = np.asarray(sp.curvature(s_in.ravel())).reshape(n, num - 1)
    K = [np.r_[ka[i], k_in[i], kb[i]] for i in range(n)]
    g, w = np.polynomial.legendre.leggauss(24)
    sub = 4  # four Gauss panels per span
    tt = ((np.arange(sub)[:, None] + (g[None, :] + 1) / 2) / sub).ravel()
    ww = np.tile(w / 2 / sub, sub)
    kq = np.asarray(sp.curvature((sp.s[:-1, None] + tt * sp.ds[:, None]).ravel())).reshape(n, -1)
    energy = float(np.sum((kq ** 2 * ww).sum(axis=1) * sp.ds))
    corners = set(sp.corners)
    g2 = np.array([(j > 0 or sp.closed) and j not in corners for j in range(n)])
    jumps = [abs(kb[j - 1] - ka[j]) for j in range(n) if g2[j]]
    s_all = np.concatenate([sp.s[:-1, None] + (np.arange(num) / num) * sp.ds[:, None]]).ravel()
    xy = np.asarray(sp.position(np.r_[s_all, sp.length * (1 - 1e-15)]))
    return dict(length=sp.length, energy=energy, extrema=count_extrema(K, g2, sp.closed),
                jump=max(jumps) if jumps else 0.0, kmax=float(np.max(np.abs(np.concatenate(K)))), xy=xy)


def libspiro_measures(segs, closed: bool, num: int = 2048) -> dict:
    """The same measures of libspiro's solved segments (exact geometry from their ``ks``)."""
    s, xy, kap, L = Spiro.sample(segs, num)
    m = len(L)
    ty = segs["ty"]
    g, w = np.polynomial.legendre.leggauss(8)  # θ'(u)² is a polynomial of degree 6: exact
    ks = segs["ks"]
    u = g / 2
    dth = ks[:, 0:1] + u * (ks[:, 1:2] + u * (ks[:, 2:3] / 2 + u * ks[:, 3:4] / 6))
    energy = float(np.sum((dth ** 2 * w / 2).sum(axis=1) / L))
    g2 = np.array([(j > 0 or closed) and ty[j] not in "v{}" for j in range(m)])
    jumps = [abs(kap[j - 1, -1] - kap[j, 0]) for j in range(m) if g2[j]]
    pts = np.vstack([xy[i, :-1] for i in range(m)] + [xy[-1, -1:]])
    k0 = (float(kap[0].min()), float(kap[0].max()))  # curvature range of the first segment
    turning = float(np.sum(ks[:, 0] + ks[:, 2] / 24))  # a segment turns by θ(½) − θ(−½) = k₀ + k₂/24
    return dict(length=float(L.sum()), energy=energy, extrema=count_extrema(list(kap), g2, closed), turning=turning, k0=k0,
                jump=max(jumps) if jumps else 0.0, kmax=float(np.abs(kap).max()), xy=pts)


def bezier_points(bz, num: int = 256) -> np.ndarray:
    out = []
    t = np.linspace(0.0, 1.0, num)[:, None]
    for kind, c in bz:
        if kind == "C":
            out.append((1 - t) ** 3 * c[0] + 3 * (1 - t) ** 2 * t * c[1] + 3 * (1 - t) * t ** 2 * c[2] + t ** 3 * c[3])
        elif kind == "Q":
            out.append((1 - t) ** 2 * c[0] + 2 * (1 - t) * t * c[1] + t ** 2 * c[2])
        elif kind == "L":
            out.append((1 - t) * c[0] + t * c[1])
    return np.vstack(out)


def spiro_arrays(spiro, cps):
    cps = [c for c in cps if c[2] != "z"]
    return spiro.points([c[:2] for c in cps], "".join(c[2] for c in cps)), len(cps)


# ----------------------------------------------------------------------------- part 1
def bench_paths(spiro, reps: int) -> list:
    rows = []
    for k, cps in PATHS.items():
        arr, n = spiro_arrays(spiro, cps)
        closed = cps[0][2] != "{"
        segs = spiro.run(arr, n)
        row = dict(path=k, note=PATH_NOTES[k], n=n, closed=closed, sym={})
        fns = {}
        for kind in KINDS:
            sp = ss.from_spiro(cps, kind=kind, raise_on_failure=False)
            row["sym"][kind] = dict(sp=sp, m=symspiral_measures(sp))
            fns[kind] = (lambda kind=kind: ss.from_spiro(cps, kind=kind, raise_on_failure=False))

        fns["libspiro"] = lambda arr=arr, n=n: spiro.solve(arr, n, strict=False)  # timed to fail where it fails
        row["t"] = interleaved(fns, reps)
        if segs is not None:
            lm = libspiro_measures(segs, closed)
            row["lib"] = lm
            bz = spiro.beziers(arr, n)
            row["bez_dev"] = float(polyline_distance(bezier_points(bz), lm["xy"], closed).max())
            for kind in KINDS:
                sm = row["sym"][kind]["m"]
                d1 = polyline_distance(sm["xy"], lm["xy"], closed).max()
                d2 = polyline_distance(lm["xy"], sm["xy"], closed).max()
                sm["dist"], sm["dist_back"] = float(d1), float(d2)
        else:
            row["lib"] = None
        lo, hi = np.min([c[:2] for c in cps if c[2] != "z"], 0), np.max([c[:2] for c in cps if c[2] != "z"], 0)
        row["size"] = float(np.hypot(*(hi - lo)))
        rows.append(row)
        print(f"path{k}: " + ", ".join(f"{a} {fmt_t(b)}" for a, b in row["t"].items()), flush=True)
    # path3 with G2 'c' points in place of 'o': does libspiro solve that?
    cps3c = [(x, y, "c" if t == "o" else t) for x, y, t in PATHS[3]]
    arr, n = spiro_arrays(spiro, cps3c)
    segs = spiro.run(arr, n)
    extra = dict(c_converges=segs is not None)
    if segs is not None:
        lm = libspiro_measures(segs, False)
        sp = ss.from_spiro(cps3c, kind="clothoid")
        sm = symspiral_measures(sp)
        extra.update(lib=lm, dist=float(polyline_distance(sm["xy"], lm["xy"]).max()), sym_len=sp.length)
    rows.append(dict(path="3c", extra=extra))
    return rows


# ----------------------------------------------------------------------------- part 2
def contour(n: int, seed: int = 1, jitter: float = 0.3) -> np.ndarray:
    """n points on the superellipse |x/300|^2.5 + |y/200|^2.5 = 1 at jittered angles, counter-clockwise."""
    rng = np.random.default_rng(seed)
    a = 2 * np.pi * (np.arange(n) + rng.uniform(-jitter, jitter, n)) / n
    c, s = np.cos(a), np.sin(a)
    e = 2 / 2.5
    return np.c_[300 * np.sign(c) * np.abs(c) ** e, 200 * np.sign(s) * np.abs(s) ** e]


def bench_closed(spiro, sizes, reps_of) -> list:
    rows = []
    for n in sizes:
        p = contour(n)
        cps = [(x, y, "c") for x, y in p]
        arr_c = spiro.points(p, "c" * n)
        arr_o = spiro.points(p, "o" * n)
        sps = {kind: ss.from_spiro(cps, kind=kind) for kind in KINDS}
        fns = {kind: (lambda kind=kind: ss.from_spiro(cps, kind=kind)) for kind in KINDS}
        fns["libspiro c"] = lambda: spiro.solve(arr_c, n)
        fns["libspiro o"] = lambda: spiro.solve(arr_o, n)
        t = interleaved(fns, reps_of(n))
        row = dict(n=n, t=t, it={k: sps[k].iterations for k in KINDS}, fam={k: sorted(set(sps[k].families)) for k in KINDS},
                   warn={k: len(sps[k].warnings) for k in KINDS})
        segs = spiro.run(arr_c, n)  # span lengths against libspiro's 'c' segments (the same spline)
        row["ds_rel"] = float(np.abs(Spiro.sample(segs, 2)[3] / sps["clothoid"].ds - 1).max())
        if n <= 100:  # the same G2 clothoid spline: symspiral's kind="clothoid" against libspiro's 'c' contour
            lm = libspiro_measures(segs, True, num=512)
            sm = symspiral_measures(sps["clothoid"], num=128)
            row["dist"] = float(polyline_distance(sm["xy"], lm["xy"], True).max())
            row["jump"] = (sm["jump"], lm["jump"], sm["kmax"])
        rows.append(row)
        print(f"closed {n}: " + ", ".join(f"{a} {fmt_t(b / n)}/span" for a, b in t.items()), flush=True)
    return rows


def bench_smooth(spiro, sizes, reps: int) -> list:
    """Evenly spaced points of the same superellipse (no jitter): the start is close, few iterations;
    symspiral's default kind (log spirals: the compiled closed solve) against libspiro 'c'."""
    rows = []
    for n in sizes:
        p = contour(n, jitter=0.0)
        cps = [(x, y, "c") for x, y in p]
        arr_c = spiro.points(p, "c" * n)
        sp = ss.from_spiro(cps)
        t = interleaved({"auto": lambda: ss.from_spiro(cps), "libspiro c": lambda: spiro.solve(arr_c, n)}, reps)
        rows.append(dict(n=n, t=t, it=sp.iterations))
        print(f"smooth closed {n}: " + ", ".join(f"{a} {fmt_t(b / n)}/span" for a, b in t.items()), flush=True)
    return rows


def bench_open(spiro, n: int, reps: int) -> dict:
    """Context: the same points as an open list ('{', 'c' …, '}'): ``from_spiro`` (which passes point
    types, so the general route) against ``interpolate(points)`` (the compiled route) and libspiro."""
    p = contour(n)[: n]
    cps = [(x, y, "c") for x, y in p]
    cps[0], cps[-1] = (*p[0], "{"), (*p[-1], "}")
    arr = spiro.points(p)
    fns = {"from_spiro": lambda: ss.from_spiro(cps), "interpolate": lambda: ss.interpolate(p),
           "libspiro": lambda: spiro.solve(arr, n)}
    t = interleaved(fns, reps)
    a, b = ss.from_spiro(cps), ss.interpolate(p)
    return dict(n=n, t=t, same=float(np.abs(a.ds - b.ds).max() / b.ds.max()))


# ----------------------------------------------------------------------------- part 3
def profile_closed(n: int, kind: str, top: int = 14) -> str:
    cps = [(x, y, "c") for x, y in contour(n)]
    ss.from_spiro(cps, kind=kind)
    pr = cProfile.Profile(time.process_time)
    pr.enable()
    for _ in range(2 if n >= 1000 else 50):
        ss.from_spiro(cps, kind=kind)
    pr.disable()
    out = []
    for order, restrict, label in (("cumulative", ("symspiral/", top + 8), "cumulative time, symspiral's functions"),
                                   ("tottime", (top,), "own time, everything")):
        buf = io.StringIO()
        pstats.Stats(pr, stream=buf).sort_stats(order).print_stats(*restrict)
        keep = [ln for ln in buf.getvalue().splitlines() if ln.strip()]
        i0 = next(i for i, ln in enumerate(keep) if ln.strip().startswith("ncalls"))
        head = [ln.strip() for ln in keep[:i0] if "function calls" in ln]
        root = str(HERE.parent) + "/"
        site = str(Path(np.__file__).resolve().parents[1]) + "/"
        out += [f"-- by {label}"] + head + [ln.replace(root, "").replace(site, "") for ln in keep[i0:]]
    return "\n".join(out)


# ----------------------------------------------------------------------------- report
def report(rows, closed_rows, open_row, profiles, quick: bool) -> str:
    L = ["# Spiro point lists: symspiral `from_spiro` against libspiro", "",
         f"Machine: {machine()}; libspiro {_lib_version()} (Debian `libspiro1`), "
         "through ctypes.", "",
         "CPU time (`time.process_time`), medians of "
         f"{'few (--quick)' if quick else 'interleaved'} repetitions, each repetition running every solver once in a "
         "rotating order (calls batched to ~4 ms). symspiral: `symspiral.from_spiro(points, kind=...)`, the whole call "
         "(checks, solve, `Spline`); libspiro: `run_spiro` + `free_spiro` on the same points and type letters "
         "(path0's `z` entry only ends the list: 15 points go to `run_spiro`).", "",
         "## libspiro's six test paths (`tests/call-test.c`)", "",
         "Curve measures: bending energy ∫κ² ds (Gauss–Legendre per span; libspiro's exact from its segments' "
         "curvature polynomials), curvature extrema (sign changes of κ's slope along each G2 piece, pieces cut at "
         "corners and open ends), the largest |Δκ| at G2 points (interior 'c', 'o', '[' and ']' points, and a closed "
         "contour's seam), and the largest distance from symspiral's curve (256 samples a span) to libspiro's "
         "(2,048 samples a segment of its exact spiro curve), with the other direction in brackets. libspiro does not "
         "return its iteration count; the counts its `call-test.c` notes for its solutions are given in brackets.", "",
         *table_head(["path", "solver", "time per solve", "iterations", "length", "∫κ² ds", "κ extrema", "max Δκ at G2",
                      "max distance to libspiro"], "llrrrrrrr")]
    for row in rows:
        if row["path"] == "3c":
            continue
        k = row["path"]
        lab = f"path{k} ({row['note']}; {row['n']} points)"
        for kind in KINDS:
            sp, sm = row["sym"][kind]["sp"], row["sym"][kind]["m"]
            conv = "" if sp.converged else " (not converged)"
            dist = (f"{sm['dist']:.3g} ({sm['dist_back']:.3g}), {sm['dist'] / row['size']:.1e} of the diagonal"
                    if row["lib"] is not None else "—")
            L.append(f"| {lab} | symspiral `{kind}` | {fmt_t(row['t'][kind])} | {sp.iterations}{conv} | "
                     f"{sm['length']:.3f} | {sm['energy']:.5g} | {sm['extrema']} | {sm['jump']:.1e} | {dist} |")
            lab = ""
        lm = row["lib"]
        if lm is None:
            L.append(f"| | libspiro | {fmt_t(row['t']['libspiro'])} (to fail) | — (fails: `run_spiro` returns NULL) "
                     "| — | — | — | — | — |")
        else:
            it = f"not exposed ({CALLTEST_ITERATIONS[k]})" if k in CALLTEST_ITERATIONS else "not exposed"
            L.append(f"| | libspiro | {fmt_t(row['t']['libspiro'])} | {it} | {lm['length']:.3f} | {lm['energy']:.5g} | "
                     f"{lm['extrema']} | {lm['jump']:.1e} | — |")
    r1, r2 = (next(r for r in rows if r["path"] == k) for k in (1, 2))
    L += ["", "symspiral's Δκ at G2 points is 0 by construction (one curvature unknown per G2 knot, shared by both "
          "spans); libspiro's is what its Newton leaves. The large distances on paths 1 and 2 are different "
          "curves, not errors: on path1 libspiro's first segment inflects into an S (κ from "
          f"{r1['lib']['k0'][0]:.2g} to {r1['lib']['k0'][1]:.2g}) where symspiral's first span bows out under the cubic "
          f"interpolant's end tangent; on path2 libspiro's last segment loops (total turning "
          f"{r2['lib']['turning']:.2f} rad against symspiral's {r2['sym']['clothoid']['sp'].theta[-1] - r2['sym']['clothoid']['sp'].theta[0]:.2f}; "
          f"length {r2['lib']['length']:,.0f} against {r2['sym']['clothoid']['m']['length']:,.0f}), which is why the "
          f"distance back from libspiro's curve is {r2['sym']['clothoid']['m']['dist_back']:.0f}.", ""]
    L += ["Path diagonals (bounding box of the points): " +
          ", ".join(f"path{r['path']} {r['size']:.0f}" for r in rows if r["path"] != "3c") + ". "
          "libspiro's own Béziers (`spiro_to_bpath`) lie within " +
          ", ".join(f"{r['bez_dev']:.2g}" for r in rows if r["path"] != "3c" and r.get("lib") is not None) +
          " (paths 0, 1, 2, 4, 5) of its exact curve, so distances are measured to the exact curve.", ""]
    ex = next(r for r in rows if r["path"] == "3c")["extra"]
    r3 = next(r for r in rows if r["path"] == 3)
    L += ["**path3.** libspiro's `run_spiro` returns NULL: its Newton iteration on the four curvature-polynomial "
          "coefficients of each G4 'o' segment does not get below its step-norm threshold within its 60-iteration cap "
          "(call-test.c includes it as the failure case). symspiral's `from_spiro` treats 'o' as G2 and converges: "
          f"`auto` in {r3['sym']['auto']['sp'].iterations} iterations, `clothoid` in "
          f"{r3['sym']['clothoid']['sp'].iterations} (damped Newton from the periodic/cubic start; the 'o' points "
          "add no curvature-derivative rows).", ""]
    if ex["c_converges"]:
        L += [f"With 'c' in place of 'o' libspiro does converge on path3 (length {ex['lib']['length']:.3f}; symspiral "
              f"`clothoid` {ex['sym_len']:.3f}, largest distance {ex['dist']:.3g}): the failure comes from the G4 "
              "points, not from the data.", ""]
    else:
        L += ["With 'c' in place of 'o' libspiro fails on path3 too.", ""]
    L += ["**Why the curves differ.** libspiro's 'o' segments carry a cubic curvature polynomial with κ, κ' and κ'' "
          "continuous (G4); its open ends take κ' = κ'' = 0 next to an 'o' point and a circular arc next to a 'c' "
          "point, and the spans next to its straight segments are 4-parameter spirals. symspiral's spans are log "
          "spirals or clothoids, G2 at 'o' points. On G2 ('c') points away from ends both solve the same G2 "
          "clothoid spline: the closed contours below agree to round-off.", ""]
    # closed
    L += ["## Closed contours (G2 points on a jittered superellipse)", "",
          "The same n points as a closed Spiro list of 'c' points (libspiro also with 'o'); time per span = time per "
          "solve / n. Target: symspiral ≤ 1.0× libspiro's closed solve per span (against the 'c' contour, the same "
          "G2 clothoid spline as symspiral's `clothoid`).", "",
          *table_head(["points", "symspiral `auto`", "symspiral `clothoid`", "libspiro 'c'", "libspiro 'o'",
                       "ratio auto / clothoid to 'c'", "iterations auto / clothoid", "target"], "rrrrrrrl")]
    for r in closed_rows:
        n, t = r["n"], r["t"]
        ra, rc = t["auto"] / t["libspiro c"], t["clothoid"] / t["libspiro c"]
        ok = "met" if min(ra, rc) <= 1.0 else f"missed ({min(ra, rc):.0f}×)"
        L.append(f"| {n:,} | {fmt_t(t['auto'] / n)} | {fmt_t(t['clothoid'] / n)} | {fmt_t(t['libspiro c'] / n)} | "
                 f"{fmt_t(t['libspiro o'] / n)} | {ra:.1f}× / {rc:.1f}× | {r['it']['auto']} / {r['it']['clothoid']} | "
                 f"{ok} |")
    L.append("")
    for r in closed_rows:
        if "dist" in r:
            js, jl, km = r["jump"]
            L.append(f"- {r['n']} points: symspiral `clothoid` and libspiro 'c' are the same curve: largest distance "
                     f"{r['dist']:.1e} (contour size 600 × 400), span lengths equal to {r['ds_rel']:.1e} (relative); "
                     f"largest Δκ at the points {js:.1e} (symspiral) and {jl:.1e} (libspiro), max |κ| {km:.3g}. "
                     f"`auto` picks {', '.join(r['fam']['auto'])} spans.")
        else:
            L.append(f"- {r['n']:,} points: span lengths of symspiral `clothoid` and libspiro 'c' equal to "
                     f"{r['ds_rel']:.1e} (relative).")
    L.append("- Loop warnings on these contours (`Spline.warnings`): " +
             ", ".join(f"{r['n']:,}: {r['warn']['auto']} / {r['warn']['clothoid']}" for r in closed_rows) + ".")
    t = open_row["t"]
    L += ["", f"For comparison, the same {open_row['n']:,} points as an open list ('{{', 'c' …, '}}'): `from_spiro` "
          f"{fmt_t(t['from_spiro'])}, `interpolate(points)` {fmt_t(t['interpolate'])} (the compiled whole solve; the same "
          f"spline, span lengths equal to {open_row['same']:.0e}), libspiro {fmt_t(t['libspiro'])}. Both symspiral calls take the "
          "compiled whole solve (a list of G2 points is the plain system); `from_spiro` adds reading the list."]
    L += ["", "## Where symspiral's closed solve spends its time (cProfile, CPU time)", "",
          "Under the profiler a call takes about 2.5× its unprofiled time; the shares are what matters.", ""]
    for title, txt in profiles:
        L += [f"### {title}", "", "```", txt, "```", ""]
    L += ["## What the profile points to", "",
          "Newton itself is a small share at 10,000 points (one step from the periodic cubic's start, the banded "
          "solve in C): the time goes to Python loops of one iteration per span or point around it.", "",
          "1. `core/topology.build_typed` evaluates the piece's start cubic span by span (`curvature`, "
          "`tangent_angles`, `span_lengths`, each a scipy spline call with its own unwrap); one call per piece "
          "for all its knots gives the same start. The sign loop over radius-family spans (`kind=\"auto\"`) is "
          "another per-span loop.",
          "2. `diagnostics.span_turning` samples 65 headings a span through the full evaluator; for clothoid and "
          "log-spiral spans the turning ∫|κ| ds has a closed form from the end values (κ linear, resp. ρ linear: "
          "ds·|ln(ρ_b/ρ_a)/(ρ_b − ρ_a)|).",
          "3. `spiro.spiro_arguments` checks every coordinate through `validate.real`, formatting its message "
          "string before the check; numbers of the plain types can be taken at once, the message built only on "
          "failure. `core/topology.parse_point_types` is a per-point loop too.",
          "4. The compiled whole solve covers open curves only: a cyclic band solve (the band LU plus a "
          "low-rank correction for the corner blocks) would bring closed G2 contours onto it, and an all-G2 "
          "`point_types` with no lines could count as the default so that open Spiro lists of 'c'/'o' points "
          "take the compiled route (the open-list timing above).", ""]
    return "\n".join(L) + "\n"


def _lib_version() -> str:
    import ctypes

    lib = Spiro().lib
    lib.LibSpiroVersion.restype = ctypes.c_char_p
    return lib.LibSpiroVersion().decode()


def main(argv=None):
    a = script_arguments(__doc__, "spiro.md", argv, quick="few repetitions, contours of 10 and 100 points only")
    spiro = libspiro()
    warnings.simplefilter("ignore")
    rows = bench_paths(spiro, 5 if a.quick else 21)
    sizes = (10, 100) if a.quick else (10, 100, 10000)
    closed_rows = bench_closed(spiro, sizes, lambda n: (3 if a.quick else 15) if n < 10000 else 5)
    open_row = bench_open(spiro, max(sizes), 3 if a.quick else 5)
    smooth = bench_smooth(spiro, (1000,) if a.quick else (1000, 10000, 100000), 3 if a.quick else 5)
    print("open list: " + ", ".join(f"{k} {fmt_t(v)}" for k, v in open_row["t"].items()), flush=True)
    profiles = [(f"{n:,} points, kind=\"{kind}\"", profile_closed(n, kind))
                for n, kind in ((10, "clothoid"), (max(sizes), "clothoid"))]
    text = report(rows, closed_rows, open_row, profiles, a.quick)
    text += "\n## Closed contours without jitter (evenly spaced points of the superellipse)\n\n" + \
        "\n".join(table_head(["points", "symspiral default kind, per span", "libspiro 'c', per span", "ratio",
                              "iterations"], "rrrrr")) + "\n" + "".join(
            f"| {r['n']:,} | {fmt_t(r['t']['auto'] / r['n'])} | {fmt_t(r['t']['libspiro c'] / r['n'])} | "
            f"{r['t']['auto'] / r['t']['libspiro c']:.2f}× | {r['it']} |\n" for r in smooth)
    write_results(a.out, text)


if __name__ == "__main__":
    main()
