"""Curvature extrema of noisy fits at tol = 3σ, with and without the fair step (core/fit_fair.py).

Usage: python benchmarks/bench_fit_fair.py [--seeds 7,11,23] [--cases 16] [--no-own] [--no-bound]
       [--polish STEPS] [--divide ROUNDS] [--only SEED:FAMILY:POINTS,...] [--last-stage]
       [--out benchmarks/results/fit_fair.md]

Held-out noisy curves (tests/test_fit_heldout.py's generator: open ellipse arcs of axis ratio 1.5–6,
closed superellipses, sines, log spirals; 150–2,000 points; Gaussian noise of 1e-4 and 1e-3 of the size),
for several seeds, and the project's own curves of benchmarks/bench_fit.py (a log-aesthetic span, a
clothoid–arc–line road, a closed 2:1 ellipse; 1,000 points).  Each case is fitted twice, interleaved in
one process: ``symspiral.fit(points, 3σ)`` as it is, and with the fair step switched off
(``symspiral.core.fit._FAIR_STEP = False``: the grown fit and its Levenberg–Marquardt moves only).
Reported: within tol (the reported distance and a brute-force one against dense samples), curvature
extrema against the exact curve's (one measure, :func:`symspiral.curves.fairness.fairness_of_samples`),
CPU time (``time.process_time``) of each and the fair step's own share; for every fit with more extrema
than the exact curve, how far the exact curve and the best curve of its curvature pattern are from the
noisy data (:func:`exact_bound`), and whether that search's last curve is first-order stationary
(:func:`first_order`); with ``--polish``, where the linear model still sees a curve within tol, the search
is continued holding every residual (:func:`polish_steps`).  With ``--last-stage`` each case is fitted
three times with the fair step on, interleaved: without its last stage (``fair_extrema(polish_programs=0)``),
with it but its added knots not merged back (``merge_programs=0``), and as it is (:func:`run_last_stage`),
to measure that stage and the merge alone: extrema, spans and CPU time per case.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # a checkout used without installing
sys.path.insert(0, str(ROOT / "tests"))  # the held-out generator lives with its tests
sys.path.insert(0, str(ROOT / "benchmarks"))

import symspiral as ss  # noqa: E402
import symspiral.core.fit as fit_module  # noqa: E402

FAMILIES = ("ellipse", "superellipse", "sine", "logspiral")


def held_out_cases(seed: int, n: int):
    from test_fit_heldout import held_out

    rng = np.random.default_rng(seed)
    for k in range(n):
        fam = FAMILIES[k % 4]
        m = int(rng.integers(150, 2001))
        q, closed, ext = held_out(rng, fam, m)
        size = float(np.hypot(*np.ptp(q, axis=0)))
        rel = (1e-4, 1e-3)[(k // 4) % 2]
        sigma = rel * size
        yield dict(set=f"held-out seed {seed}", family=fam, m=m, noise=rel, closed=closed, exact=ext), \
            q + rng.normal(0, sigma, q.shape), 3 * sigma, q


def own_cases(seed: int = 1, m: int = 1000):
    from bench_fit import case_ellipse, case_lac, case_road

    rng = np.random.default_rng(seed)
    for name, closed, sample, exact in (case_lac(), case_road(), case_ellipse()):
        clean = sample(m)
        size = float(np.hypot(*np.ptp(clean, axis=0)))
        ext = exact()["extrema"]
        for rel in (1e-4, 1e-3):
            sigma = rel * size
            yield dict(set="project's own", family=name, m=m, noise=rel, closed=closed, exact=ext), \
                clean + rng.normal(0, sigma, clean.shape), 3 * sigma, clean


def one(q, tol, closed, fair: bool, options=None) -> dict:
    """One fit (the fair step on or off; ``options``: keywords passed to its ``fair_extrema``), measured."""
    from test_fit_heldout import brute_distance
    import symspiral.core.fit_fair as fit_fair

    from symspiral.core import lp

    fit_module._FAIR_STEP = fair
    spent = [0.0]
    inner, extrema = fit_fair.fair_fit, fit_fair.fair_extrema
    step, solve, proj = fit_fair._step, lp.Dual.solve, fit_fair._projection
    count = dict(steps=0, solves=0, projections=0, iterations=0)

    def timed(*a, **k):  # the fair step's own CPU time
        t0 = time.process_time()
        try:
            return inner(*a, **k)
        finally:
            spent[0] += time.process_time() - t0

    def counted_step(*a, **k):  # linearised steps (a program each, its cutting-plane rounds solved again)
        count["steps"] += 1
        return step(*a, **k)

    def counted_solve(self):  # the programs' solves, every cutting-plane round one, and their iterations
        count["solves"] += 1
        it = self.iterations
        try:
            return solve(self)
        finally:
            count["iterations"] += self.iterations - it

    def counted_projection(*a, **k):  # the least change to a pattern (a small program of its own)
        count["projections"] += 1
        return proj(*a, **k)

    fit_fair.fair_fit, fit_fair._step, lp.Dual.solve, fit_fair._projection = (timed, counted_step, counted_solve,
                                                                               counted_projection)
    if options:
        fit_fair.fair_extrema = lambda *a, **k: extrema(*a, **{**k, **options})
    c = time.process_time()
    try:
        res = ss.fit(q, tol, closed=closed)
    except ss.SymspiralError as exc:
        return dict(ok=False, error=str(exc)[:120], cpu=time.process_time() - c, fair_cpu=spent[0], **count)
    finally:
        fit_module._FAIR_STEP = True
        fit_fair.fair_fit, fit_fair._step, lp.Dual.solve, fit_fair._projection = inner, step, solve, proj
        fit_fair.fair_extrema = extrema
    cpu = time.process_time() - c
    d, sag = brute_distance(res.spline, q)
    return dict(ok=bool(res.max_distance <= tol and d <= tol + sag), d=res.max_distance / tol, spans=res.n_spans,
                ext=res.fairness["extrema"], loops=len(res.spline.warnings), cpu=cpu, fair_cpu=spent[0], **count)


def exact_distances(clean, q, closed) -> np.ndarray:
    """Each noisy point's distance to the exact curve (a cubic spline through the clean points, 40
    samples per point, the nearest of the two chords beside the nearest sample): where the largest is
    within tol the exact curve itself is a curve of its pattern within tol (a witness), else it is none."""
    from scipy.interpolate import CubicSpline
    from scipy.spatial import cKDTree

    u = np.arange(len(clean) + int(closed))
    pts = np.vstack([clean, clean[:1]]) if closed else clean
    dense = CubicSpline(u, pts, bc_type="periodic" if closed else "not-a-knot")(np.linspace(0, u[-1], 40 * len(u)))
    _, k = cKDTree(dense).query(q)
    best = np.full(len(q), np.inf)
    for a in (k - 1, k):
        a = np.clip(a, 0, len(dense) - 2)
        p0, e = dense[a], dense[a + 1] - dense[a]
        t = np.clip(np.einsum("ij,ij->i", q - p0, e) / np.einsum("ij,ij->i", e, e), 0, 1)
        best = np.minimum(best, np.hypot(*(q - p0 - t[:, None] * e).T))
    return best


def exact_bound(clean, q, tol, closed, iterations: int = 25, polish: int = 0, divide: int = 0) -> dict:
    """Why a fit has more extrema than the exact curve: the exact curve's own largest distance to the
    noisy data (against 40 samples per point of a cubic spline through the clean points), and the least
    largest distance reached by clothoid splines with the exact curve's curvature pattern: the clean data
    fitted within tol/100, each span divided in up to 4 (the curve unchanged; to some 240 spans), then linearised minimax steps
    with that pattern held (symspiral.core.fit_fair's linear programs; stopped within tol), the spans of the points
    over 0.9 tol halved where the steps stall (up to three times, at most 400 spans).  A search, not a proof: its
    least distance bounds the least one of the pattern from above only.  Where it ends over tol, its last curve
    is tested to first order (:func:`first_order`), and with ``polish`` > 0, where that test's linear model sees
    a curve within tol, up to ``polish`` more steps are taken by :func:`polish_steps`."""
    from symspiral.core import fit_fair as F
    from symspiral.core import fit_grow as G
    from symspiral.core.problem import Frame

    best = exact_distances(clean, q, closed)
    frame = Frame.of(q)
    qf, cf, tf = frame.to_frame(q), frame.to_frame(clean), tol / frame.scale
    g = G.prune(cf, cf, G.grow(cf, cf, 0.01 * tf, "clothoid", closed, None, "numpy"), 0.01 * tf, "clothoid", closed,
                None, "numpy")
    st = g.state
    sub = max(1, min(4, 240 // st.n))  # spans divided in up to 4, to some 240 (the programs are dense)
    f = np.arange(sub) / sub
    kap = np.append((st.curvature()[:-1, None] * (1 - f) + st.curvature()[1:, None] * f).ravel(), st.curvature()[-1])
    L = np.repeat(st.L() / sub, sub)
    j = np.minimum((g.t * sub).astype(int), sub - 1)
    cur = F._Curve(kap, L, float(st.theta()[0]), st.xy()[0], closed, qf, g.spans * sub + j, g.t * sub - j, "numpy")
    sig = F.patterns(kap, L, closed, 0)[0][0]
    scale = max(float(np.ptp(kap)), 1.0 / float(L.sum()))
    radius, forced, stall, splits = 0.05, np.zeros(len(q), bool), 0, 0
    for _ in range(iterations):
        sol = F._step(cur, F._select(cur, tf, forced), sig, np.zeros(len(cur.kappa)), radius, scale)
        if sol is None:
            radius *= 2
            continue
        try:
            new = F._apply(cur, sol[0], qf, "numpy")
        except ValueError:
            radius *= 0.25
            continue
        forced |= new.d > max(sol[1], 0.7 * tf)
        if new.dmax < cur.dmax:
            stall = 0 if cur.dmax - new.dmax > 0.003 * tf else stall + 1
            cur, radius = new, radius * 2
        else:
            radius, stall = radius * 0.25, stall + 1
        if cur.dmax <= tf:
            break
        if (stall >= 2 or radius < 1e-4) and splits < 3:  # stalled: the spans of the points over 0.9 tol halved
            mask = np.zeros(len(cur.L), bool)
            mask[cur.spans[cur.d > 0.9 * tf]] = True
            if len(cur.L) + int(mask.sum()) <= 400:
                cur, sig = F._split(cur, sig, qf, mask, "numpy")
                splits, stall, radius = splits + 1, 0, max(radius, 0.05)
    out = dict(exact_d=float(best.max() / tol), exact_over=int(np.sum(best > tol)), pattern_d=cur.dmax / tf,
               spans=len(cur.L))
    if cur.dmax > tf:
        out.update(first_order(cur, sig, qf, tf))
        if divide:
            out.update(divided_steps(cur, sig, qf, tf, divide))
        if polish and out["lin"] < 1.0:
            pc, k = polish_steps(cur, sig, qf, tf, polish)
            out.update(polished_d=pc.dmax / tf, polish_steps=k, **_measured(pc, qf, tf, closed))
    return out


def divided_steps(cur, sig, qf, tf, rounds: int) -> dict:
    """Why the search's last curve stays over tol: 20 steps of :func:`polish_steps` from it (holding every
    residual, a trust region and a line search: does the search stop short of its linear model?), then
    ``rounds`` times the spans of the points over 0.9 tol divided in two and 12 steps more (more freedom
    where the pattern binds: does the number of spans hold it?).  Returns the least d/tol and spans after each."""
    from symspiral.core import fit_fair as F

    pc, _ = polish_steps(cur, sig, qf, tf, 20)
    out = dict(held=pc.dmax / tf, divided=[])
    for _ in range(rounds):
        mask = np.zeros(len(pc.L), bool)
        mask[pc.spans[pc.d > 0.9 * tf]] = True
        pc, sig = F._split(pc, sig, qf, mask, "numpy")
        pc, _ = polish_steps(pc, sig, qf, tf, 12)
        out["divided"].append((pc.dmax / tf, len(pc.L)))
    return out


def polish_steps(cur, sig, qf, tf, steps: int):
    """Linearised minimax steps of pattern ``sig`` from ``cur`` holding every residual (no selection, so no
    point comes up unseen), the step halved or quartered when the whole one measures no better, the trust
    region ×1.5 after a kept step and ×0.3 after a refused one; stopped within tol.  Returns (the nearest
    curve reached, steps taken).  Slow (a program of every residual per step): a diagnostic."""
    from symspiral.core import fit_fair as F

    scale = max(float(np.ptp(cur.kappa)), 1.0 / float(cur.L.sum()))
    radius, k = 0.01, 0
    while k < steps and cur.dmax > tf:
        k += 1
        sol = F._step(cur, np.arange(len(cur.r)), sig, np.zeros(len(cur.kappa)), radius, scale)
        if sol is None:
            radius *= 2.0
            continue
        kept = None
        for a in (1.0, 0.5, 0.25):
            try:
                new = F._apply(cur, a * sol[0], qf, "numpy")
            except ValueError:
                continue
            if new.dmax < cur.dmax:
                kept = new
                break
        if kept is None:
            radius *= 0.3
        else:
            cur, radius = kept, radius * 1.5
    return cur, k


def _measured(cur, qf, tf, closed, per_span: int = 400) -> dict:
    """The curve ``cur`` measured apart from the search: curvature extrema of dense samples
    (:func:`symspiral.curves.fairness.fairness_of_samples`) and the largest distance of the data to the
    nearest sample (at or above the true distance), over tol."""
    from scipy.spatial import cKDTree

    from symspiral.core.fit_points import _evaluate
    from symspiral.curves.fairness import fairness_of_samples

    n = len(cur.L)
    sp = np.repeat(np.arange(n), per_span)
    tt = np.tile((np.arange(per_span) + 0.5) / per_span, n)
    ev = _evaluate(cur.state, cur.state.u, sp, tt, backend="numpy")
    s = np.concatenate([[0.0], np.cumsum(cur.L)])[sp] + tt * cur.L[sp]
    d, _ = cKDTree(ev["p"]).query(qf)
    return dict(polished_extrema=fairness_of_samples(s, ev["kappa"], closed=closed)["extrema"],
                polished_brute=float(d.max() / tf))


def _length_columns(cur, sel):
    """e_k · ∂c/∂L_i of the residuals ``sel`` of the curve ``cur`` (each point at its fixed fraction of its
    span), and the held conditions' ∂g/∂L_i (a closed contour's closure), by central differences of the
    chain (step 1e-6 of the span): ((len(sel), n), (k, n))."""
    from symspiral.core import fit_fair as F
    from symspiral.core.fit_points import _evaluate, _make_state

    j = cur.rows[sel]
    cols = np.zeros((len(sel), len(cur.L)))
    held = np.zeros((len(F._held(cur)[0]), len(cur.L)))
    for i in range(len(cur.L)):  # a diagnostic: n chains of n spans
        h = 1e-6 * cur.L[i]
        p, g_ = [], []
        for sgn in (1.0, -1.0):
            L = cur.L.copy()
            L[i] += sgn * h
            g = F._Geom(cur.kappa, L, cur.theta[0], cur.P[0], cur.closed, cur.hold, cur.families)
            g_.append(F._held(g)[0])
            st = _make_state(g.families, g.kappa, g.L, g.theta, g.P, cur.closed)
            p.append(_evaluate(st, st.u, cur.spans[j], cur.t[j], backend="numpy")["p"])
        cols[:, i] = np.einsum("mc,mc->m", cur.e[sel], p[0] - p[1]) / (2 * h)
        held[:, i] = (g_[0] - g_[1]) / (2 * h)
    return cols, held


def _linear_optimum(cur, sig, J, r, extra=None, radius: float = 1.0) -> float:
    """The least largest |r_k − J_k x| (a row per residual component, each bounded alone: a relaxation of an
    end point's length, so never above the fair step's own model) over knot-curvature changes of pattern
    ``sig`` within ``radius`` × the curvature's range, a rigid motion and scale within 0.05, and the
    ``extra`` columns (span lengths, with their held conditions' rows) within half the shortest span; the
    held conditions (a closed contour's closure) linearised as equalities."""
    from symspiral.core import fit_fair as F

    n = len(cur.L)
    res, C = F._held(cur)
    if extra is not None:
        extra, held = extra
        C = np.hstack([C, held])
    A = J if extra is None else np.hstack([J, extra])
    cn = np.maximum(np.abs(A).max(axis=0), 1e-300)
    As = A / cn
    N = A.shape[1]
    D = np.zeros((n, N + 1))  # σ_i (Δκ_i + δκ_{i+1} − δκ_i) ≥ 0
    i = np.arange(n)
    D[i, 5 + i], D[i, 4 + i] = -sig / cn[5 + i], sig / cn[4 + i]
    one = np.ones((len(r), 1))
    A_ub = np.vstack([np.hstack([-As, -one]), np.hstack([As, -one]), D])
    b_ub = np.concatenate([-r, r, sig * np.diff(cur.kappa)])
    scale = max(float(np.ptp(cur.kappa)), 1.0 / float(cur.L.sum()))
    box = np.concatenate([np.full(4, 0.05), np.full(n + 1, radius * scale),
                          np.full(N - n - 5, 0.5 * float(cur.L.min()))]) * cn
    cost = np.zeros(N + 1)
    cost[-1] = 1.0
    A_eq = b_eq = None
    if len(res):
        A_eq, b_eq = np.hstack([C / cn, np.zeros((len(res), 1))]), -res
    z = F._solve_lp(cost, A_ub, b_ub, A_eq, b_eq, np.column_stack([np.append(-box, 0.0), np.append(box, np.inf)]))
    return float("inf") if z is None else float(np.max(np.abs(r - As @ z[:-1])))


def first_order(cur, sig, qf, tf) -> dict:
    """Is the pattern search's last curve (over tol) first-order stationary?  The linear model's least
    largest distance on the residuals the fair step's programs hold, with (a) the knot curvatures, rigid
    motion and scale free (a wide trust region), (b) the span lengths free as well (the knots' positions),
    (c) each extremum of the pattern moved by 1 or 4 spans either way (the curvatures free).  All at or
    above the measured distance: no first-order change of these lowers it (a local statement, not a
    lower bound on the pattern's least distance)."""
    from symspiral.core import fit_fair as F

    sel = F._select(cur, tf, np.zeros(len(qf), bool))
    j = cur.rows[sel]
    J = F._rows(cur, cur.P, cur.spans[j], cur.t[j], cur.c[j], cur.e[sel])[0]
    r = cur.r[sel]
    lin = _linear_optimum(cur, sig, J, r)
    lin_len = _linear_optimum(cur, sig, J, r, _length_columns(cur, sel))
    moved = float("inf")
    n = len(cur.L)
    for k in np.flatnonzero(sig[1:] != sig[:-1]) + 1:  # the extremum between spans k − 1 and k
        for sh in (-4, -1, 1, 4):
            s2 = sig.copy()
            if sh < 0:
                s2[max(k + sh, 0):k] = sig[k]
            else:
                s2[k:min(k + sh, n)] = sig[k - 1]
            if np.count_nonzero(s2[1:] != s2[:-1]) == np.count_nonzero(sig[1:] != sig[:-1]):
                moved = min(moved, _linear_optimum(cur, s2, J, r))
    # the points at the largest distance (within 0.1 %): their number and the sign changes of their residuals
    act = np.flatnonzero(cur.d >= 0.999 * cur.dmax)
    act = act[np.argsort(cur.spans[act] + cur.t[act])]
    sgn = np.sign(cur.r[act])
    return dict(lin=lin / tf, lin_len=lin_len / tf, lin_moved=moved / tf, active=len(act),
                alternations=int(np.count_nonzero(sgn[1:] != sgn[:-1])))


def run(seeds, n, bound: bool = True, own: bool = True, polish: int = 0, only=None, divide: int = 0):
    rows = []
    cases = [c for s in seeds for c in held_out_cases(s, n)] + (list(own_cases()) if own else [])
    for info, q, tol, clean in cases:
        if only and (info["set"].split()[-1], info["family"], str(info["m"])) not in only:
            continue
        a = one(q, tol, info["closed"], True)  # interleaved: with, then without, the fair step
        b = one(q, tol, info["closed"], False)
        row = dict(info, new=a, old=b, exact_d=float(exact_distances(clean, q, info["closed"]).max() / tol))
        if bound and a["ok"] and a["ext"] > info["exact"]:
            row["bound"] = exact_bound(clean, q, tol, info["closed"], polish=polish, divide=divide)
        rows.append(row)
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    return rows


def run_last_stage(seeds, n, own: bool = True, only=None):
    """Each case fitted with the fair step without its last stage, with it but its added knots not merged
    back (``merge_programs=0``), and as it is, interleaved."""
    rows = []
    cases = [c for s in seeds for c in held_out_cases(s, n)] + (list(own_cases()) if own else [])
    for info, q, tol, clean in cases:
        if only and (info["set"].split()[-1], info["family"], str(info["m"])) not in only:
            continue
        a = one(q, tol, info["closed"], True, dict(polish_programs=0))
        u = one(q, tol, info["closed"], True, dict(merge_programs=0))
        b = one(q, tol, info["closed"], True)
        rows.append(dict(info, old=a, unmerged=u, new=b))
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    return rows


def report_last_stage(rows, load) -> str:
    def fair(x, r):
        return x["ok"] and x["ext"] <= r["exact"]

    def cpu(sel, k, part):
        return sum(r[k][part] for r in sel)

    same = [r for r in rows if fair(r["old"], r)]
    out = ["# The fair step's last stage (steps holding every residual, `fit_fair._polish`): without and with it "
           "(benchmarks/bench_fit_fair.py --last-stage)", "",
           f"Machine load average: {load} (2 cores shared). CPU time (`time.process_time`), the three fits of a case "
           "interleaved in one process, all with the fair step: *without* `fair_extrema(polish_programs=0)`, *not "
           "merged* `fair_extrema(merge_programs=0)` (the last stage's added knots kept), *with* as it is.", "",
           "| | without the last stage | with it, not merged back | with it |", "|---|---|---|---|",
           f"| cases within tol | {sum(r['old']['ok'] for r in rows)} of {len(rows)} | "
           f"{sum(r['unmerged']['ok'] for r in rows)} of {len(rows)} | {sum(r['new']['ok'] for r in rows)} of {len(rows)} |",
           f"| no more extrema than the exact curve | {sum(fair(r['old'], r) for r in rows)} | "
           f"{sum(fair(r['unmerged'], r) for r in rows)} | {sum(fair(r['new'], r) for r in rows)} |",
           f"| extrema over the exact curve's, summed | {sum(max(0, r['old']['ext'] - r['exact']) for r in rows)} | "
           f"{sum(max(0, r['unmerged']['ext'] - r['exact']) for r in rows)} | "
           f"{sum(max(0, r['new']['ext'] - r['exact']) for r in rows)} |",
           f"| spans summed | {sum(r['old']['spans'] for r in rows)} | {sum(r['unmerged']['spans'] for r in rows)} | "
           f"{sum(r['new']['spans'] for r in rows)} |",
           f"| CPU s summed, all cases (fair step's own) | {cpu(rows, 'old', 'cpu'):.2f} "
           f"({cpu(rows, 'old', 'fair_cpu'):.2f}) | {cpu(rows, 'unmerged', 'cpu'):.2f} "
           f"({cpu(rows, 'unmerged', 'fair_cpu'):.2f}) | "
           f"{cpu(rows, 'new', 'cpu'):.2f} ({cpu(rows, 'new', 'fair_cpu'):.2f}) |",
           f"| CPU s summed, the {len(same)} cases fair without it (fair step's own) | {cpu(same, 'old', 'cpu'):.2f} "
           f"({cpu(same, 'old', 'fair_cpu'):.2f}) | {cpu(same, 'unmerged', 'cpu'):.2f} "
           f"({cpu(same, 'unmerged', 'fair_cpu'):.2f}) | {cpu(same, 'new', 'cpu'):.2f} "
           f"({cpu(same, 'new', 'fair_cpu'):.2f}) |",
           f"| CPU s largest fit | {max(r['old']['cpu'] for r in rows):.2f} | "
           f"{max(r['unmerged']['cpu'] for r in rows):.2f} | {max(r['new']['cpu'] for r in rows):.2f} |",
           "", "Cases the last stage changed:", "",
           "| set | family | points | noise | exact extrema | without: extrema, spans, d/tol, CPU s | not merged: "
           "extrema, spans, d/tol, CPU s | with: extrema, spans, d/tol, CPU s |", "|---|---|---|---|---|---|---|---|"]

    def cell(x):
        if not x["ok"]:
            return f"NOT within tol: {x.get('error', 'd/tol %.3f' % x.get('d', float('nan')))}"
        return f"{x['ext']}, {x['spans']}, {x['d']:.3f}, {x['cpu']:.2f}"

    def key(x):
        return x.get("ext"), x.get("spans")

    for r in rows:
        if len({key(r["old"]), key(r["unmerged"]), key(r["new"])}) > 1:
            out.append(f"| {r['set']} | {r['family']} | {r['m']} | {r['noise']:g} | {r['exact']} | {cell(r['old'])} | "
                       f"{cell(r['unmerged'])} | {cell(r['new'])} |")
    out += ["", "Every case (extrema, spans, d/tol, CPU s; the fair step's own CPU s):", "",
            "| set | family | points | noise | exact | without | not merged | with |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['set']} | {r['family']} | {r['m']} | {r['noise']:g} | {r['exact']} | {cell(r['old'])}; "
                   f"{r['old']['fair_cpu']:.2f} | {cell(r['unmerged'])}; {r['unmerged']['fair_cpu']:.2f} | "
                   f"{cell(r['new'])}; {r['new']['fair_cpu']:.2f} |")
    return "\n".join(out) + "\n"


def report(rows, load) -> str:
    def fair(r, k):
        return r[k]["ok"] and r[k]["ext"] <= r["exact"]

    out = ["# Noisy fits at tol = 3σ: curvature extrema with and without the fair step (benchmarks/bench_fit_fair.py)", "",
           f"Machine load average: {load} (2 cores shared). CPU time (`time.process_time`), the two fits "
           "of a case interleaved in one process. *fair step*: `symspiral.fit(points, 3σ)`; *without*: the same with "
           "`symspiral.core.fit._FAIR_STEP = False` (the grown fit, its knots moved by Levenberg–Marquardt).", ""]
    out += ["| set | family | noise / size | cases | within tol (with / without) | no more extrema than exact "
            "(with / without) | extrema over the exact curve's, summed (with / without) | CPU s median (with / without) "
            "| CPU s largest (with / without) |", "|---|---|---|---|---|---|---|---|---|"]
    groups = {}
    for r in rows:
        groups.setdefault((r["set"].split(" seed")[0], r["family"], r["noise"]), []).append(r)
    tot = {"n": 0, "okn": 0, "oko": 0, "fn": 0, "fo": 0, "xn": 0, "xo": 0}
    for (st, fam, nz), g in groups.items():
        okn, oko = sum(r["new"]["ok"] for r in g), sum(r["old"]["ok"] for r in g)
        fn, fo = sum(fair(r, "new") for r in g), sum(fair(r, "old") for r in g)
        xn = sum(max(0, r["new"].get("ext", 0) - r["exact"]) for r in g if r["new"]["ok"])
        xo = sum(max(0, r["old"].get("ext", 0) - r["exact"]) for r in g if r["old"]["ok"])
        cn, co = [r["new"]["cpu"] for r in g], [r["old"]["cpu"] for r in g]
        out.append(f"| {st} | {fam} | {nz:g} | {len(g)} | {okn} / {oko} | {fn} / {fo} | {xn} / {xo} | "
                   f"{statistics.median(cn):.2f} / {statistics.median(co):.2f} | {max(cn):.2f} / {max(co):.2f} |")
        for k, v in zip(("n", "okn", "oko", "fn", "fo", "xn", "xo"), (len(g), okn, oko, fn, fo, xn, xo)):
            tot[k] += v
    cn, co = [r["new"]["cpu"] for r in rows], [r["old"]["cpu"] for r in rows]
    share = sum(r["new"].get("fair_cpu", 0.0) for r in rows) / max(sum(cn), 1e-300)
    shares = sorted(r["new"].get("fair_cpu", 0.0) / max(r["new"]["cpu"], 1e-300) for r in rows)
    out.append(f"| **all** | | | {tot['n']} | {tot['okn']} / {tot['oko']} | {tot['fn']} / {tot['fo']} | "
               f"{tot['xn']} / {tot['xo']} | {statistics.median(cn):.2f} / {statistics.median(co):.2f} | "
               f"{max(cn):.2f} / {max(co):.2f} |")
    wit = [r for r in rows if r.get("exact_d", np.inf) <= 1.0]
    out += ["", f"The exact curve itself within tol of the noisy data (`exact_distances`: a curve of its pattern within "
            f"tol is known to exist): {len(wit)} of {len(rows)} cases, of which the fit with the fair step has no more "
            f"extrema than the exact curve in {sum(fair(r, 'new') for r in wit)}; in the other "
            f"{len(rows) - len(wit)} the exact curve is {min((r['exact_d'] for r in rows if r not in wit), default=0):.2f}"
            f"–{max((r['exact_d'] for r in rows if r not in wit), default=0):.2f} × tol from them (no witness)."]
    out += ["", f"The fair step's own CPU time (`symspiral.core.fit_fair.fair_fit`, timed inside the fits above): "
            f"{100 * share:.0f} % of the fits' CPU time summed over all cases; per case median "
            f"{100 * statistics.median(shares):.0f} %, largest {100 * shares[-1]:.0f} %.", ""]
    if rows and "steps" in rows[0]["new"]:
        tot = {k: sum(r["new"].get(k, 0) for r in rows) for k in ("steps", "solves", "projections", "iterations")}
        out += [f"Its linear programs, summed over the cases: {tot['steps']} linearised steps (a program each), "
                f"{tot['solves']} solves (the steps' cutting-plane rounds each one more), {tot['projections']} "
                f"projections onto a pattern, {tot['iterations']} simplex iterations of the steps' programs; per "
                f"case median {statistics.median(r['new'].get('solves', 0) for r in rows):.0f} solves, "
                f"largest {max(r['new'].get('solves', 0) for r in rows)}.", ""]
    over = [r for r in rows if "bound" in r]
    if over:
        out += ["Cases with more extrema than the exact curve: the exact curve's own distance to the noisy data "
                "(`exact_bound`: largest distance / tol, points beyond tol), and the least largest distance a clothoid "
                "spline with the exact curve's curvature pattern reached (the clean data's fit, each span divided in "
                "up to 4, then up to 25 linearised minimax steps with the pattern held, the spans of the points over "
                "0.9 tol halved where the steps stall, stopped within tol). At or below 1 a curve of the exact pattern "
                "within tol exists and the fit missed it; above 1 this search found none. That is a search's result "
                "(an upper bound on the least distance of the pattern), not a proof that none exists: no lower bound "
                "is established here.", "",
                "*First order* (`first_order`, where the search ended over tol): the linear model's least largest "
                "distance at the search's last curve, on the residuals its programs hold, (a) the knot curvatures, "
                "rigid motion and scale free in a wide trust region, (b) the span lengths (knot positions, by "
                "central differences) free too, (c) an extremum of the pattern moved by 1 or 4 spans either way; "
                "then the points at the largest distance (within 0.1 %) and the sign changes of their residuals "
                "along the curve. Where (a)–(c) are at the measured distance the curve is first-order stationary: "
                "no small change of the pattern's curve lowers its distance (a local optimum of the search, still "
                "no lower bound); where they are below 1 the linear model sees a curve within tol that the steps "
                "did not reach (with `--polish`, `polish_steps` continues there holding every residual, and its curve "
                "is measured apart: extrema of dense samples, the data's distance to the nearest sample).", "",
                "| set | family | points | noise | exact extrema | with the fair step | exact curve: d/tol, points over "
                "| exact pattern: least d/tol (spans) | first order: (a), (b), (c) | active points, sign changes |",
                "|---|---|---|---|---|---|---|---|---|---|"]
        for r in over:
            b = r["bound"]
            moved = f"{b['lin_moved']:.4f}" if "lin" in b and np.isfinite(b["lin_moved"]) else "— (no extremum)"
            fo = (f"{b['lin']:.4f}, {b['lin_len']:.4f}, {moved} | {b['active']}, {b['alternations']}"
                  if "lin" in b else "— | —")
            pol = (f"; {b['polished_d']:.5f} after {b['polish_steps']} steps of every residual (measured apart: "
                   f"{b['polished_extrema']} extrema, nearest of dense samples {b['polished_brute']:.5f})"
                   if "polished_d" in b else "")
            if "held" in b:  # divided_steps
                pol += f"; every residual held {b['held']:.5f}" + "".join(
                    f", divided {d:.5f} ({k})" for d, k in b["divided"])
            out.append(f"| {r['set']} | {r['family']} | {r['m']} | {r['noise']:g} | {r['exact']} | {r['new']['ext']} | "
                       f"{b['exact_d']:.3f}, {b['exact_over']} | {b['pattern_d']:.4f} ({b['spans']}){pol} | {fo} |")
    out += ["", "Every case (the exact curve's largest distance to the noisy data; with the fair step, also its programs: "
            "steps / solves / projections):", "",
            "| set | family | points | noise | exact extrema | exact curve: d/tol | with: extrema, spans, d/tol, CPU s | "
            "without: extrema, spans, d/tol, CPU s |", "|---|---|---|---|---|---|---|---|"]

    def cell(x):
        if not x["ok"]:
            return f"NOT within tol: {x.get('error', 'd/tol %.3f' % x.get('d', float('nan')))}"
        lps = f", {x['steps']} / {x['solves']} / {x['projections']}" if x.get("steps") else ""
        return f"{x['ext']}, {x['spans']}, {x['d']:.2f}, {x['cpu']:.2f}{lps}"

    for r in rows:
        out.append(f"| {r['set']} | {r['family']} | {r['m']} | {r['noise']:g} | {r['exact']} | {r['exact_d']:.3f} | "
                   f"{cell(r['new'])} | {cell(r['old'])} |")
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="7,11,23", help="held-out seeds (7 is bench_fit_splprep.py's)")
    ap.add_argument("--cases", type=int, default=16, help="held-out cases per seed")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "fit_fair.md"))
    ap.add_argument("--no-own", action="store_true", help="the held-out cases only")
    ap.add_argument("--no-bound", action="store_true", help="without exact_bound for the fits left with extra extrema")
    ap.add_argument("--polish", type=int, default=0, help="steps of polish_steps where first_order sees tol reachable")
    ap.add_argument("--only", default="", help="cases SEED:FAMILY:POINTS, comma-separated (all when empty)")
    ap.add_argument("--last-stage", action="store_true", help="the fair step without and with its last stage")
    ap.add_argument("--divide", type=int, default=0, help="rounds of divided_steps where the search ends over tol")
    a = ap.parse_args()
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    ss.fit(np.c_[np.linspace(0, 3, 200), np.sin(np.linspace(0, 3, 200))], 1e-3)  # kernels loaded before timing
    only = {tuple(c.split(":")) for c in a.only.split(",") if c}
    seeds = [int(s) for s in a.seeds.split(",")]
    if a.last_stage:
        rows = run_last_stage(seeds, a.cases, own=not a.no_own, only=only)
    else:
        rows = run(seeds, a.cases, bound=not a.no_bound, own=not a.no_own, polish=a.polish, only=only,
                   divide=a.divide)
    load += " at the start; " + ", ".join(f"{x:.2f}" for x in os.getloadavg()) + " at the end"
    text = report_last_stage(rows, load) if a.last_stage else report(rows, load)
    pathlib.Path(a.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
