"""The papers' figures made again, each from its data points up.

Kuroda, Kuragano, Kubo (1998): Figs. 2–5 and the comparison of the full formulation (eq. (11)) with
the reduced one (θ eliminated through eq. (10)); Katayama, Yoshida, Saito: Fig. 3 (three PH cubics
and their logarithmic curvature graphs) and Table 1.

Each figure is a function ``name(out=None) -> FigureResult``: it solves what the figure shows,
returns the numbers behind it (``result.data``, plain floats and lists, which the tests assert the
papers' observations on) and, when ``out`` is a folder, writes ``name.png`` and ``name.pdf`` there
(or ``name.md`` for the tables).  The layout is the paper's (sec. 4): the curve above, its radius of
curvature against arclength below, knots ticked on the arclength axis and labelled to two decimals
(every knot whose label does not overlap another, and the length), data points as white circles and the centres
of curvature at the data points (points of the evolute) as small black dots.

Neither paper prints its data points.  The point sets are in :data:`POINT_SETS`, each with a note
saying what it was chosen to show; ``paper_figures/data/*.json`` hold the same sets as files
(:func:`write_data`).  :func:`run_all` makes every figure (``symspiral figures --out DIR``).
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

__all__ = [
    "POINT_SETS",
    "FIGURES",
    "FigureResult",
    "points",
    "data_record",
    "write_data",
    "run_all",
    "kuroda_fig2",
    "kuroda_fig3",
    "kuroda_fig4",
    "kuroda_fig5",
    "katayama_fig3",
    "katayama_table1",
    "timing",
    "ph_quintic_lcg",
    "g1_with_cubic_tangents",
    "knot_jumps",
    "knot_labels",
    "direction_changes",
    "linearity_defect",
    "digits_per_iteration",
]

DATA_FORMAT = "symspiral.figure-data/1"

#: The data of every figure: points (or PH configurations) and what they were chosen to show.
POINT_SETS: dict = {
    "kuroda_fig2": {
        "figure": "Kuroda, Kuragano, Kubo 1998, Fig. 2 (and Fig. 4, the timing comparison)",
        "points": [[0.0, 0.0], [2.27, 0.92], [3.89, 3.24], [3.21, 8.62], [2.24, 9.89], [0.52, 11.14],
                   [-1.98, 11.66]],
        "note": (
            "Seven points, rounded to 0.01, of a log-spiral spline whose knot radii rise and then fall, "
            "turning left through about 184 degrees; the third span (points 2 to 3) is long and the fourth "
            "short. The uneven spacing puts the cubic C2 interpolant's worst tangent at the 4th point, so "
            "the G1 spline with the cubic's tangent at every point (b) has its largest radius jump there, "
            "as the paper reports, while the G2 splines (c) and (d) have a piecewise-linear radius with a "
            "single maximum (unimodal). Fig. 4 and the timing comparison use the same points, as the "
            "paper does."),
    },
    "kuroda_fig3": {
        "figure": "Kuroda, Kuragano, Kubo 1998, Fig. 3",
        "points": [[7.52, 1.37], [5.66, 2.83], [2.74, 3.76], [-0.7, 3.98], [-4.0, 3.46], [-6.55, 2.29],
                   [-7.88, 0.69], [-7.73, -1.04]],
        "note": (
            "Eight points, rounded to 0.01, of the ellipse x^2/64 + y^2/16 = 1 at parameter angles 20, 45, "
            "..., 195 degrees. The arc passes an end of the minor axis (largest radius) and an end of the "
            "major axis (smallest radius), so the G2 spline's piecewise-linear radius has one interior "
            "maximum and one interior minimum, both at knots, and its evolute has two cusps of the first "
            "kind, like the ellipse's own evolute at those vertices (the paper: 'also seen in ellipses, "
            "parabolas, hyperbolas')."),
    },
    "kuroda_fig5": {
        "figure": "Kuroda, Kuragano, Kubo 1998, Fig. 5",
        "points": [[10.0, 9.0], [4.9, 5.6], [5.1, 4.6], [6.0, 2.8], [7.5, 0.9], [8.6, -1.0], [9.1, -3.6],
                   [8.7, -6.3]],
        "note": (
            "Eight points, rounded to 0.1, of a bent wire drawn from the upper right: a curve whose "
            "curvature is a positive then a negative half sine wave, the inflection between points 3 and "
            "4 (in the 4th segment, as in the paper), a long first span followed by shorter ones. "
            "kind='auto' makes the 4th span a clothoid; the spline is shorter than the cubic C2 "
            "interpolant (the paper's observation)."),
    },
    "katayama_fig3": {
        "figure": "Katayama, Yoshida, Saito, Fig. 3",
        "panels": {
            "a": {"target_slope": -2.98, "P0": [0.0, 0.0], "V": [0.48234716238305375, -0.1], "P3": [1.0, 0.0]},
            "b": {"target_slope": 0.31, "P0": [0.0, 0.0], "V": [0.44865683727224354, -0.1], "P3": [1.0, 0.0]},
            "c": {"target_slope": 0.73, "P0": [0.0, 0.0], "V": [0.2224196270722595, -0.1], "P3": [1.0, 0.0]},
        },
        "note": (
            "P0=(0,0), P3=(1,0), V=(a,-0.1); a solved by Brent's method so that the least-squares LCG slope "
            "(256 samples uniform in arclength, symspiral.curves.lcg.analyze defaults) equals the target, within a "
            "bracket where the curvature is monotone (one LCG branch). The paper gives neither the points nor "
            "the sampling."),
    },
}

#: Brackets for ``V = (a, -0.1)`` in which each Katayama target slope is solved (curvature monotone).
KATAYAMA_BRACKETS = {"a": (0.47, 0.489), "b": (0.40, 0.47), "c": (0.1, 0.3)}

#: The paper's timing (Kuroda et al. sec. 4): Mathematica, 16 digits, Sun-4/SPARC 10 at 40 MHz.
PAPER_TIMING = {"full": {"iterations": 5, "digits": 5, "seconds": 7.0},
                "reduced": {"iterations": 7, "digits": 6, "seconds": 64.2}}


@dataclass
class FigureResult:
    """What a figure function made: the numbers behind it, the files written, the matplotlib figure."""

    name: str
    data: dict
    files: list = field(default_factory=list)
    figure: object = None
    text: str = ""
    seconds: float = 0.0


# ------------------------------------------------------------------------------------------------ data
def points(name: str) -> np.ndarray:
    """The data points of figure ``name`` as an (n+1, 2) array."""
    return np.array(POINT_SETS[name]["points"], float)


def data_record(name: str) -> dict:
    """The JSON record of figure ``name``'s data (``paper_figures/data/NAME.json``)."""
    rec = {"format": DATA_FORMAT}
    rec.update(POINT_SETS[name])
    return rec


def write_data(folder, names=None) -> list:
    """Write ``NAME.json`` for the point sets (default: all but Katayama's, whose file carries the solve)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name in names or [k for k in POINT_SETS if k != "katayama_fig3"]:
        path = folder / f"{name}.json"
        _write(path, json.dumps(data_record(name), indent=2) + "\n")
        out.append(path)
    return out


# ------------------------------------------------------------------------------------------------ measures
def g1_with_cubic_tangents(p, **kw):
    """Fig. 2(b): the G1 spline with the cubic C² interpolant's tangent at every point.

    Every interior knot is double (multiplicity 2, eqs. (4)–(5)), which adds one radius unknown per
    interior point; the n+1 tangent constraints make the system square (4n + 1 equations).
    """
    from symspiral.core.solver import interpolate
    from symspiral.numeric.cubic import cubic_interpolant

    p = np.asarray(p, float)
    n = len(p) - 1
    th = cubic_interpolant(p).tangent_angles()
    return interpolate(p, end_tangents="free", tangents={i: float(th[i]) for i in range(n + 1)},
                       multiplicity=[1] + [2] * (n - 1) + [1], **kw)


def knot_jumps(spline) -> np.ndarray:
    """|ρ after − ρ before| at each interior point (zeros where the knot is simple), shape (n−1,)."""
    ra, rb = spline.span_radii()
    return np.abs(ra[1:] - rb[:-1])


def direction_changes(values) -> int:
    """How many times a sequence turns from rising to falling or back (1 for a unimodal sequence)."""
    d = np.sign(np.diff(np.asarray(values, float)))
    d = d[d != 0]
    return int(np.count_nonzero(d[1:] != d[:-1]))


def linearity_defect(spline_or_radius, knots, samples: int = 17) -> float:
    """Largest deviation of ρ(s) from the straight line between its values at consecutive knots,
    relative to max|ρ|: 0 for a piecewise-linear radius (each span sampled inside, ends excluded)."""
    radius = spline_or_radius.radius if hasattr(spline_or_radius, "radius") else spline_or_radius
    knots = np.asarray(knots, float)
    worst, scale = 0.0, 0.0
    t = np.linspace(0.0, 1.0, samples)[1:-1]
    eps = 1e-13 * (knots[-1] - knots[0])
    for a, b in zip(knots[:-1], knots[1:]):
        ra, rb = radius(np.array([a + eps, b - eps]))
        r = radius(a + t * (b - a))
        worst = max(worst, float(np.max(np.abs(r - (ra + t * (rb - ra))))))
        scale = max(scale, float(np.max(np.abs(r))))
    return worst / scale


def digits_per_iteration(iterates) -> list:
    """Correct significant digits of each Newton iterate against the last one: −log10 of
    max|u_k − u*| / max|u*| (capped at 16)."""
    u_star = np.asarray(iterates[-1], float)
    scale = float(np.max(np.abs(u_star)))
    out = []
    for u in iterates:
        err = float(np.max(np.abs(np.asarray(u, float) - u_star))) / scale
        out.append(16.0 if err <= 1e-16 else min(16.0, -np.log10(err)))
    return out


def _first_at(digits, target) -> int | None:
    return next((k for k, d in enumerate(digits) if d >= target), None)


# ------------------------------------------------------------------------------------------------ drawing
def _plt():
    import matplotlib.pyplot as plt

    return plt


def _panels(ncols: int, width: float = 3.4, curve_h: float = 3.4, radius_h: float = 1.6):
    """A figure with ``ncols`` curve axes above and ``ncols`` radius axes below."""
    plt = _plt()
    fig, axes = plt.subplots(2, ncols, figsize=(width * ncols, curve_h + radius_h),
                             gridspec_kw={"height_ratios": [curve_h, radius_h]}, squeeze=False)
    return fig, axes[0], axes[1]


def _curve_axes(ax, title=None):
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title, fontsize=9)


def _data_points(ax, p):
    ax.plot(p[:, 0], p[:, 1], "o", mfc="white", mec="k", ms=5, zorder=5)


def _evolute_points(ax, p, centres, radii_lines: bool = True):
    if radii_lines:
        for a, b in zip(p, centres):
            ax.plot([a[0], b[0]], [a[1], b[1]], color="0.6", lw=0.5)
    ax.plot(centres[:, 0], centres[:, 1], "k.", ms=3, zorder=4)


def knot_ticks(ax, knots, *, label_width: float = 0.3) -> None:
    """Ticks at the knots, each labelled to two decimals where its label does not overlap another.

    The labels are chosen when the figure is drawn, on the axes' final width (:func:`knot_labels`).
    """
    from matplotlib.ticker import FixedLocator, FuncFormatter

    knots = np.asarray(knots, float)

    def label(x, pos):
        width_in = ax.get_position().width * ax.figure.get_figwidth()
        return knot_labels(knots, width_in, label_width)[int(np.argmin(np.abs(knots - x)))]

    ax.xaxis.set_major_locator(FixedLocator(knots))
    ax.xaxis.set_major_formatter(FuncFormatter(label))
    ax.tick_params(axis="x", labelsize=6)


def knot_labels(knots, width_in: float, label_width: float = 0.3) -> list:
    """The tick labels of :func:`knot_ticks` for knots drawn on an axis ``width_in`` inches wide ('' = unlabelled)."""
    knots = np.asarray(knots, float)
    length = float(knots[-1] - knots[0]) or 1.0
    x = (knots - knots[0]) / length * width_in
    keep = [0]
    for j in range(1, len(knots)):
        if x[j] - x[keep[-1]] >= label_width:
            keep.append(j)
    last = len(knots) - 1
    if keep[-1] != last:
        if len(keep) > 1 and x[last] - x[keep[-1]] < label_width:
            keep.pop()
        keep.append(last)
    return [f"{k:.2f}" if j in keep else "" for j, k in enumerate(knots)]


def _radius_graph(ax, s, r, knots, *, color="k", ylim=None, label=None, ticks=True, ylabel="radius of curvature ρ", **kw):
    ax.plot(s, r, color=color, lw=1.1, label=label, **kw)
    ax.axhline(0.0, color="0.7", lw=0.5)
    if ticks:
        knot_ticks(ax, knots)
    ax.tick_params(axis="y", labelsize=6)
    if ylabel:
        ax.set_ylabel(ylabel, fontsize=7)
    if ylim is not None:
        ax.set_ylim(*ylim)


def _spline_radius(ax, spline, num=48, **kw):
    """The spline's ρ(s), broken at double knots so that a jump shows as a jump."""
    s, _ = spline.sample(num)
    r = spline.radius(s)
    for j in [i for i, m in enumerate(spline.multiplicity) if m == 2][::-1]:
        k = np.searchsorted(s, spline.s[j])
        s = np.insert(s, k, np.nan)
        r = np.insert(r, k, np.nan)
    _radius_graph(ax, s, r, spline.s, **kw)


def _save(fig, out, name, files):
    if out is None:
        return
    from symspiral.plot import save_figure

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for ext in ("png", "pdf"):
        path = out / f"{name}.{ext}"
        save_figure(fig, str(path))
        files.append(str(path))


def _finish(fig, out, name, data, keep, rect=None):
    files: list = []
    fig.tight_layout(rect=rect)
    _save(fig, out, name, files)
    if not keep:
        _plt().close(fig)
        fig = None
    return FigureResult(name, data, files, fig)


def _cubic_arclength(cub, per_span: int = 64):
    """Dense parameters, arclengths and knot arclengths of the cubic interpolant."""
    u = np.concatenate([np.linspace(a, b, per_span, endpoint=False) for a, b in zip(cub.u[:-1], cub.u[1:])]
                       + [cub.u[-1:]])
    knots = np.concatenate([[0.0], np.cumsum(cub.span_lengths())])
    d1 = cub.spline(u, 1)
    speed = np.hypot(d1[:, 0], d1[:, 1])
    # trapezoid within spans, re-anchored at each knot to the Gauss–Legendre span lengths
    s = np.empty_like(u)
    for i in range(len(cub.u) - 1):
        sel = slice(i * per_span, (i + 1) * per_span + 1)
        uu, vv = u[sel], speed[sel]
        part = np.concatenate([[0.0], np.cumsum(0.5 * (vv[1:] + vv[:-1]) * np.diff(uu))])
        s[sel] = knots[i] + part * (knots[i + 1] - knots[i]) / part[-1]
    return u, s, knots


def _cubic_centres(cub):
    d1 = cub.spline(cub.u, 1)
    t = d1 / np.hypot(d1[:, 0], d1[:, 1])[:, None]
    r = cub.radius(cub.u)
    return cub.position(cub.u) + r[:, None] * np.c_[-t[:, 1], t[:, 0]]


# ------------------------------------------------------------------------------------------------ Kuroda
def kuroda_fig2(out=None, *, keep: bool = False) -> FigureResult:
    """Fig. 2: (a) the cubic C² interpolant, (b) the G1 spline with (a)'s tangents at every point,
    (c) the G2 spline with (a)'s end tangents, (d) the G2 spline whose first two segments are one arc.

    (d) keeps the cubic's end tangent at the last point only: merging spans 0 and 1 is a constraint,
    and a G2 spline takes two.
    """
    from symspiral.core.solver import interpolate
    from symspiral.numeric.cubic import cubic_interpolant

    p = points("kuroda_fig2")
    n = len(p) - 1
    cub = cubic_interpolant(p)
    th = cub.tangent_angles()
    b = g1_with_cubic_tangents(p)
    c = interpolate(p, end_tangents="cubic")  # the paper's end condition
    d = interpolate(p, end_tangents="free", tangents={n: float(th[n])}, merge=[0])

    u, s_cub, knots_cub = _cubic_arclength(cub)
    r_cub = cub.radius(u)
    jumps = knot_jumps(b)
    ra, rb = d.span_radii()
    rate_d = (rb - ra) / d.ds
    data = {
        "cubic": {"length": float(knots_cub[-1]), "s": knots_cub.tolist(), "tangents": th.tolist(),
                  "rho_at_points": cub.radius(cub.u).tolist(),
                  "linearity_defect": linearity_defect(lambda q: np.interp(q, s_cub, r_cub), knots_cub)},
        "b": {"rho": b.rho.tolist(), "jumps": jumps.tolist(), "largest_jump_point": int(np.argmax(jumps)) + 1,
              "iterations": b.iterations, "residual": b.residual},
        "c": {"rho": c.rho.tolist(), "ds": c.ds.tolist(), "length": c.length, "iterations": c.iterations,
              "direction_changes": direction_changes(c.rho), "linearity_defect": linearity_defect(c, c.s)},
        "d": {"rho": d.rho.tolist(), "ds": d.ds.tolist(), "length": d.length, "iterations": d.iterations,
              "direction_changes": direction_changes(d.rho), "linearity_defect": linearity_defect(d, d.s),
              "rate_span0": float(rate_d[0]), "rate_span1": float(rate_d[1])},
    }

    fig, top, bottom = _panels(4, width=3.0)
    q = cub.position(u)
    top[0].plot(q[:, 0], q[:, 1], "k-", lw=1.2)
    _evolute_points(top[0], p, _cubic_centres(cub))
    _data_points(top[0], p)
    _curve_axes(top[0], "(a) cubic C² interpolant")
    _radius_graph(bottom[0], s_cub, r_cub, knots_cub)
    titles = {"b": "(b) G1, (a)'s tangents at all points", "c": "(c) G2, (a)'s end tangents",
              "d": "(d) G2, segments 1–2 one arc"}
    for ax0, ax1, (key, sp) in zip(top[1:], bottom[1:], (("b", b), ("c", c), ("d", d))):
        _, xy = sp.sample(48)
        ax0.plot(xy[:, 0], xy[:, 1], "k-", lw=1.2)
        if key == "b":  # the centre of curvature jumps with the radius: both sides
            eps = 1e-9 * sp.length
            before = sp.centres_of_curvature(np.clip(sp.s - eps, 0, sp.length))
            after = sp.centres_of_curvature(np.clip(sp.s + eps, 0, sp.length))
            _evolute_points(ax0, p, before)
            _evolute_points(ax0, p, after)
        else:
            _evolute_points(ax0, p, sp.centres_of_curvature())
        _data_points(ax0, p)
        _curve_axes(ax0, titles[key])
        _spline_radius(ax1, sp)
    lo = min(np.nanmin(r_cub), *(np.min(x.rho) for x in (b, c, d)))
    hi = max(np.nanmax(r_cub), *(np.max(x.rho) for x in (b, c, d)))
    for ax in bottom:
        ax.set_ylim(min(0.0, lo) - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
    # (c) and (d) differ in one place: the slope of ρ(s) changes at knot 1 in (c) and not in (d)
    rc_a, rc_b = c.span_radii()
    rate_c = (rc_b - rc_a) / c.ds
    data["c"]["rate_span0"], data["c"]["rate_span1"] = float(rate_c[0]), float(rate_c[1])
    for ax, own, other in ((bottom[2], (c, rate_c, "(c)"), (d, rate_d, "(d)")),
                           (bottom[3], (d, rate_d, "(d)"), (c, rate_c, "(c)"))):
        ins = ax.inset_axes([0.42, 0.07, 0.55, 0.36])
        for (sp, rate, name), style in ((other, {"color": "0.6", "ls": "--", "lw": 0.8}),
                                        (own, {"color": "k", "lw": 1.1})):
            ins.step(sp.s[:4], np.r_[rate[:3], rate[2]], where="post", label=name, **style)
        ins.axvline(c.s[1], color="C3", lw=0.5, ls=":")
        ins.set_title("dρ/ds, spans 1–3", fontsize=5, pad=1.5)
        ins.tick_params(labelsize=4.5, length=1.5, pad=1)
        ins.set_xticks([])
        ins.legend(fontsize=4.5, frameon=False, loc="lower left", handlelength=1.5)
    for ax, sp, text in ((bottom[2], c, f"slope {rate_c[0]:.3f} → {rate_c[1]:.3f}\nat knot 1"),
                         (bottom[3], d, f"one slope {rate_d[0]:.3f}\nover spans 1–2")):
        ax.plot([sp.s[1]], [sp.rho[1]], "o", mfc="none", mec="C3", ms=6)
        ax.annotate(text, (sp.s[1], sp.rho[1]), xytext=(0.05, 0.93), textcoords="axes fraction", fontsize=6,
                    va="top", color="C3", arrowprops={"arrowstyle": "->", "color": "C3", "lw": 0.7})
    for ax in bottom:
        ax.set_xlabel("arclength s", fontsize=7)
    return _finish(fig, out, "kuroda_fig2", data, keep)


def kuroda_fig3(out=None, *, keep: bool = False) -> FigureResult:
    """Fig. 3: a G2 log-spiral spline with its evolute (two cusps) and the radius drawn at the points."""
    from symspiral.curves.associated import evolute
    from symspiral.core.solver import interpolate

    p = points("kuroda_fig3")
    sp = interpolate(p, end_tangents="cubic")  # the paper's end condition
    ev = evolute(sp)
    cusps = ev.cusps
    data = {"rho": sp.rho.tolist(), "ds": sp.ds.tolist(), "length": sp.length, "iterations": sp.iterations,
            "cusps": [{"knot": int(x.knot), "s": float(x.s), "point": list(map(float, x.point))} for x in cusps],
            "n_cusps": len(cusps), "direction_changes": direction_changes(sp.rho),
            "evolute_length": ev.length, "abs_drho_sum": float(np.sum(np.abs(np.diff(sp.rho))))}

    fig, top, bottom = _panels(1, width=6.0, curve_h=4.2, radius_h=1.8)
    _, xy = sp.sample(64)
    top[0].plot(xy[:, 0], xy[:, 1], "k-", lw=1.3)
    _, exy = ev.sample(64)
    top[0].plot(exy[:, 0], exy[:, 1], "-", color="0.35", lw=0.9)
    _evolute_points(top[0], p, sp.centres_of_curvature())
    for x in cusps:
        top[0].plot(*x.point, "x", color="C3", ms=6)
    _data_points(top[0], p)
    _curve_axes(top[0], "(a) curve, evolute (cusps ×) and the radius at the points")
    _spline_radius(bottom[0], sp)
    bottom[0].set_xlabel("arclength s", fontsize=7)
    bottom[0].set_title("(b) radius of curvature", fontsize=8)
    return _finish(fig, out, "kuroda_fig3", data, keep)


def kuroda_fig4(out=None, *, keep: bool = False, tol: float = 1e-3) -> FigureResult:
    """Fig. 4: the minimum-norm spline on Fig. 2's points (no end conditions) and its associated curves.

    (a) the curve, its evolute (exact, a log-spiral spline), the involute of eq. (15) with the c of
    eq. (18) and its log-spiral approximation, and offsets drawn as involutes of the evolute for the
    string lengths c = 2ρ0, 1.5ρ0, 0.5ρ0 of eq. (17); (b) the involute's radius, approximation and
    exact curve shifted by −5; (c) the curve's radius; (d) the evolute's radius (equal slopes per
    segment).

    Reading of eq. (17): c is the string length unwound from the evolute's start on the curve's side,
    so c = ρ0 draws the curve itself and c gives the offset at distance w = ρ0 − c toward the centres
    of curvature.  Reading of eq. (18): see :func:`symspiral.curves.associated.eq18_constant` (the sign
    printed belongs to r − (c + s)T).
    """
    from symspiral.curves.associated import evolute, involute, offset, offset_via_evolute
    from symspiral.core.solver import interpolate

    p = points("kuroda_fig2")
    sp = interpolate(p, end_tangents="free")
    ev = evolute(sp)
    inv = involute(sp, "eq18")
    approx = inv.approximate(tol)
    ra, rb = sp.span_radii()
    rate = (rb - ra) / sp.ds
    era, erb = ev.span_radii()
    erate = (erb - era) / ev.ds
    s_dense = np.concatenate([np.linspace(a, b, 48, endpoint=False) for a, b in zip(sp.s[:-1], sp.s[1:])]
                             + [sp.s[-1:]])
    rho0 = float(sp.rho[0])
    offsets = {}
    for k in (2.0, 1.5, 0.5):
        w = rho0 - k * rho0
        via = offset_via_evolute(sp, w, s_dense)
        exact = offset(sp, w).position(s_dense)
        offsets[k] = (w, via, float(np.max(np.hypot(*(via - exact).T))))
    # the exact involute's own arclength, for (b)
    speed = inv.speed(s_dense)
    sig = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(s_dense))])
    r_exact = inv.radius(s_dense)
    data = {
        "rho": sp.rho.tolist(), "ds": sp.ds.tolist(), "theta": sp.theta.tolist(), "iterations": sp.iterations,
        "rates": rate.tolist(), "evolute_rates": erate.tolist(),
        "evolute_spans": int(ev.n_spans), "cusps": [int(x.knot) for x in ev.cusps],
        "c_eq18": inv.c, "involute_length": inv.length,
        "approximation": {"spans": int(approx.n_spans), "tol": tol, "max_distance": approx.max_distance,
                          "max_radius_deviation": approx.max_radius_deviation, "length": approx.length},
        "offsets": {str(k): {"w": w, "max_gap_to_eq16": gap} for k, (w, _, gap) in offsets.items()},
    }

    plt = _plt()
    fig = plt.figure(figsize=(10.5, 8.2))
    gs = fig.add_gridspec(2, 3, height_ratios=[3.2, 1.5])
    ax = fig.add_subplot(gs[0, :])
    _, xy = sp.sample(48)
    ax.plot(xy[:, 0], xy[:, 1], "k-", lw=1.5, label="curve")
    _, exy = ev.sample(48)
    ax.plot(exy[:, 0], exy[:, 1], "-", color="C0", lw=1.0, label="evolute (log-spiral spline)")
    ee = sp.centres_of_curvature(s_dense)
    ax.plot(ee[:, 0], ee[:, 1], ":", color="C1", lw=1.6, label="evolute, eq. (14)")
    ix = inv.position(s_dense)
    ax.plot(ix[:, 0], ix[:, 1], "-", color="C2", lw=1.0, label=f"involute, eq. (15), c = {inv.c:.2f}")
    _, axy = approx.sample(48)
    ax.plot(axy[:, 0], axy[:, 1], ":", color="k", lw=1.6, label=f"its log-spiral approximation ({approx.n_spans} spans)")
    for k, (w, via, _) in offsets.items():
        ax.plot(via[:, 0], via[:, 1], "--", lw=0.9, color="C4",
                label="offsets as involutes of the evolute, c = 2, 1.5, 0.5 ρ0" if k == 2.0 else None)
    _evolute_points(ax, p, sp.centres_of_curvature())
    _data_points(ax, p)
    _curve_axes(ax, "(a) log-spiral spline (no end conditions, minimum-norm Newton) and its associated curves")
    ax.legend(fontsize=6, loc="upper left")
    # the involute sets the scale of (a): the curve, its evolute and the eq. (14) overlay again, zoomed in
    zoom = ax.inset_axes([0.565, 0.34, 0.21, 0.62])
    zoom.plot(xy[:, 0], xy[:, 1], "k-", lw=1.5)
    zoom.plot(exy[:, 0], exy[:, 1], "-", color="C0", lw=1.2)
    zoom.plot(ee[:, 0], ee[:, 1], ":", color="C1", lw=2.0)
    _evolute_points(zoom, p, sp.centres_of_curvature())
    _data_points(zoom, p)
    box = np.vstack([xy, exy])
    lo, hi = box.min(axis=0), box.max(axis=0)
    pad = 0.08 * float(np.max(hi - lo))
    zoom.set_xlim(lo[0] - pad, hi[0] + pad)
    zoom.set_ylim(lo[1] - pad, hi[1] + pad)
    zoom.set_aspect("equal", adjustable="box", anchor="NW")
    zoom.set_xticks([])
    zoom.set_yticks([])
    zoom.set_title("curve and evolute, enlarged", fontsize=6, pad=2)
    ax.indicate_inset_zoom(zoom, edgecolor="0.4", lw=0.6)
    axb, axc, axd = (fig.add_subplot(gs[1, j]) for j in range(3))
    sa, _ = approx.sample(48)
    _radius_graph(axb, sa, approx.radius(sa), approx.s, label="ρ*(s), approximation")
    _radius_graph(axb, sig, r_exact - 5.0, approx.s, color="C3", ticks=False, label="ρ_I(s) − 5, exact")
    axb.legend(fontsize=5)
    axb.set_title("(b) radius of the involute", fontsize=8)
    _spline_radius(axc, sp)
    axc.set_title("(c) radius of the curve", fontsize=8)
    _spline_radius(axd, ev)
    axd.set_title("(d) radius of the evolute", fontsize=8)
    for a in (axb, axc, axd):
        a.set_xlabel("arclength", fontsize=7)
    return _finish(fig, out, "kuroda_fig4", data, keep)


def kuroda_fig5(out=None, *, keep: bool = False) -> FigureResult:
    """Fig. 5: data with an inflection: (a) log-spiral spline with a clothoid span, (b) cubic C² interpolant.

    Radius graphs clipped to [−10, 10] (the radius is infinite at the inflection).
    """
    from symspiral.core.solver import interpolate
    from symspiral.numeric.cubic import cubic_interpolant

    p = points("kuroda_fig5")
    sp = interpolate(p, kind="auto", end_tangents="cubic")  # the paper's end condition
    cub = cubic_interpolant(p)
    u, s_cub, knots_cub = _cubic_arclength(cub)
    s, xy = sp.sample(64)
    kap = sp.curvature(s)
    inflections = s[:-1][np.sign(kap[1:]) != np.sign(kap[:-1])]
    data = {"families": list(sp.families), "clothoid_spans": [i for i, f in enumerate(sp.families) if f == "clothoid"],
            "spline_length": sp.length, "cubic_length": float(knots_cub[-1]),
            "inflection_s": inflections.tolist(), "iterations": sp.iterations,
            "kappa": (sp.kappa.tolist() if sp.kappa is not None else (1.0 / sp.rho).tolist())}

    # where each curve bends most, span by span: the cubic bends more than the spline in the 3rd segment
    # (the paper: the cubic "bends too sharply around the 3rd segment")
    q = cub.position(u)
    kc = cub.curvature(u)
    k_sp = [float(np.max(np.abs(kap[(s >= a) & (s <= b)]))) for a, b in zip(sp.s[:-1], sp.s[1:])]
    k_cu = [float(np.max(np.abs(kc[(s_cub >= a) & (s_cub <= b)]))) for a, b in zip(knots_cub[:-1], knots_cub[1:])]
    excess = np.array(k_cu) - np.array(k_sp)
    worst = int(np.argmax(excess))
    data.update({"max_curvature_per_span": {"spline": k_sp, "cubic": k_cu}, "cubic_bends_more_span": worst})

    fig, top, bottom = _panels(2, width=3.6, curve_h=4.6)
    # curvature combs, one scale for both panels: teeth along the outward normal, length ∝ |κ|
    scale = 0.12 * sp.length / max(max(k_sp), max(k_cu))
    d1 = cub.spline(u, 1)
    t_cub = d1 / np.hypot(d1[:, 0], d1[:, 1])[:, None]
    th = sp.tangent_angle(s)
    for ax, pts, tan, kk, kn in ((top[0], xy, np.c_[np.cos(th), np.sin(th)], kap, sp.s),
                                 (top[1], q, t_cub, kc, knots_cub)):
        normal = np.c_[-tan[:, 1], tan[:, 0]]
        tip = pts - scale * kk[:, None] * normal
        for a, b in zip(pts[::2], tip[::2]):
            ax.plot([a[0], b[0]], [a[1], b[1]], color="C0", lw=0.4)
        ax.plot(tip[:, 0], tip[:, 1], color="C0", lw=0.8)
    lo, hi = knots_cub[worst], knots_cub[worst + 1]
    mid = q[np.argmin(np.abs(s_cub - 0.5 * (lo + hi)))]
    top[1].annotate(f"bends more here:\nmax κ {k_cu[worst]:.3f}\n(spline {k_sp[worst]:.3f})", mid,
                    xytext=(0.62, 0.62), textcoords="axes fraction", fontsize=7, color="C3",
                    arrowprops={"arrowstyle": "->", "color": "C3", "lw": 0.8})
    with np.errstate(divide="ignore"):
        r_sp = np.where(np.abs(kap) > 0.1, 1.0 / kap, np.nan)
    top[0].plot(xy[:, 0], xy[:, 1], "k-", lw=1.3)
    _data_points(top[0], p)
    _curve_axes(top[0], f"(a) log-spiral spline, clothoid span 4\nlength {sp.length:.2f}; curvature comb")
    _radius_graph(bottom[0], s, r_sp, sp.s, ylim=(-10, 10))
    with np.errstate(divide="ignore"):
        r_c = np.where(np.abs(kc) > 0.1, 1.0 / kc, np.nan)
    top[1].plot(q[:, 0], q[:, 1], "k-", lw=1.3)
    _data_points(top[1], p)
    _curve_axes(top[1], f"(b) cubic C² interpolant\nlength {knots_cub[-1]:.2f}; curvature comb, same scale")
    _radius_graph(bottom[1], s_cub, r_c, knots_cub, ylim=(-10, 10))
    bottom[1].axvspan(lo, hi, color="C3", alpha=0.08, lw=0)
    for ax in bottom:
        ax.set_xlabel("arclength s", fontsize=7)
    return _finish(fig, out, "kuroda_fig5", data, keep)


def timing(out=None, *, repeats: int = 20, keep: bool = False) -> FigureResult:
    """The paper's comparison (sec. 4): the full formulation of eq. (11) against the reduced one.

    On Fig. 2's points with the cubic's end tangents (Fig. 2(c)): Newton iterations until the iterate
    has 5 and 6 correct significant digits (against the converged solution) and the CPU time of a
    whole solve (median of ``repeats``, the two formulations interleaved), beside the paper's Mathematica
    figures.  Both formulations take the same path, the general Newton with the numpy kernels
    (``backend="numpy"``): the compiled whole solve covers only the full one, and comparing it with the
    general path would measure the path, not the formulation.
    """
    from symspiral.core.solver import interpolate

    p = points("kuroda_fig2")
    forms = ("full", "reduced")
    rows, times = {}, {form: [] for form in forms}
    for form in forms:
        its = []
        sp = interpolate(p, formulation=form, backend="numpy", end_tangents="cubic",
                         callback=lambda k, u, r: its.append(np.array(u, float)))
        digits = digits_per_iteration(its)
        rows[form] = {"iterations": int(sp.iterations), "unknowns": int(len(its[0])),
                      "to_5_digits": _first_at(digits, 5), "to_6_digits": _first_at(digits, 6),
                      "digits": [round(d, 2) for d in digits], "residual": float(sp.residual)}
    for _ in range(repeats):
        for form in forms:
            t0 = time.process_time()
            interpolate(p, formulation=form, backend="numpy", end_tangents="cubic")
            times[form].append(time.process_time() - t0)
    for form in forms:
        rows[form]["seconds"] = float(np.median(times[form]))
    ratio = rows["reduced"]["seconds"] / rows["full"]["seconds"]
    paper_ratio = PAPER_TIMING["reduced"]["seconds"] / PAPER_TIMING["full"]["seconds"]
    data = {"ours": rows, "paper": PAPER_TIMING, "ratio": ratio, "paper_ratio": paper_ratio,
            "repeats": repeats, "backend": "numpy"}
    lines = [
        "# Full vs reduced formulation (Kuroda et al. 1998, sec. 4)",
        "",
        "Fig. 2's points, G2 with the cubic's end tangents. Iterations counted until the Newton iterate has "
        "5 (6) correct significant digits against the converged solution; CPU time of a whole solve (cubic start, "
        f"Newton, spline), median of {repeats}, the two interleaved, both on the same path (the general Newton, "
        "numpy kernels). The paper: Mathematica at 16 digits on a Sun-4/SPARC 10, 40 MHz.",
        "",
        "| formulation | unknowns | iterations to 5 digits | to 6 digits | iterations to 1e-12 | time (ours) | paper |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for form, label in (("full", "full (eq. 11)"), ("reduced", "reduced (θ eliminated)")):
        r, q = rows[form], PAPER_TIMING[form]
        lines.append(f"| {label} | {r['unknowns']} | {r['to_5_digits']} | {r['to_6_digits']} | {r['iterations']} | "
                     f"{1e3 * r['seconds']:.1f} ms | {q['iterations']} iterations to {q['digits']} digits, "
                     f"{q['seconds']:g} s |")
    lines += ["", f"Ratio reduced / full: ours {ratio:.2f}, the paper's {paper_ratio:.2f}.", ""]
    text = "\n".join(lines)
    files = []
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
        path = Path(out) / "timing.md"
        _write(path, text)
        files.append(str(path))
    return FigureResult("timing", data, files, None, text)


# ------------------------------------------------------------------------------------------------ Katayama
def katayama_solve() -> dict:
    """Solve again for Katayama Fig. 3's configurations (Brent's method on the fitted LCG slope)."""
    from scipy.optimize import brentq

    from symspiral.curves import lcg
    from symspiral.curves.ph import PHCubic

    rec = data_record("katayama_fig3")
    panels = {}
    for key, panel in rec["panels"].items():
        lo, hi = KATAYAMA_BRACKETS[key]
        target = panel["target_slope"]
        curve = lambda a: PHCubic.from_points((0.0, 0.0), (a, -0.1), (1.0, 0.0))  # noqa: E731
        a = brentq(lambda q: lcg.analyze(curve(q)).fitted_slope - target, lo, hi, xtol=1e-12)
        c = curve(a)
        r = lcg.analyze(c)
        panels[key] = {"target_slope": target, "P0": [0.0, 0.0], "V": [a, -0.1], "P3": [1.0, 0.0],
                       "fitted_slope": r.fitted_slope, "branches": len(r.branches),
                       "curvature_extremum_t": c.curvature_extremum, "turning_angle": c.turning_angle,
                       "control_points": c.control_points.tolist()}
    rec["panels"] = panels
    return rec


def katayama_fig3(out=None, *, keep: bool = False) -> FigureResult:
    """Katayama Fig. 3: three cubic PH curves from (P0, V, P3) and their LCGs (slopes −2.98, 0.31, 0.73)."""
    from symspiral.curves import lcg
    from symspiral.curves.ph import PHCubic

    panels = POINT_SETS["katayama_fig3"]["panels"]
    fig, top, bottom = _panels(3, width=3.6, curve_h=1.1, radius_h=2.6)
    data = {}
    for j, (key, pan) in enumerate(sorted(panels.items())):
        c = PHCubic.from_points(pan["P0"], pan["V"], pan["P3"])
        r = lcg.analyze(c)
        ok = np.isfinite(r.slope)
        data[key] = {"target_slope": pan["target_slope"], "fitted_slope": float(r.fitted_slope),
                     "branches": len(r.branches), "slope_range": [float(np.min(r.slope[ok])), float(np.max(r.slope[ok]))],
                     "control_points": c.control_points.tolist()}
        pts = c.sample(200)
        cp = c.control_points
        ax = top[j]
        ax.plot(pts[:, 0], pts[:, 1], "k-", lw=1.3, label="PH cubic")
        ax.plot(cp[:, 0], cp[:, 1], "--", color="0.6", lw=0.7)
        ax.plot(cp[1:3, 0], cp[1:3, 1], "o", color="0.45", ms=3.5, label="control points P1, P2")
        ax.plot(*zip(pan["P0"], pan["V"], pan["P3"]), "s:", color="C1", ms=4, lw=0.7, label="P0, V, P3 (input)")
        ax.set_title(f"({key}) LCG slope {pan['target_slope']} (fitted {r.fitted_slope:.3f}), V = "
                     f"({pan['V'][0]:.3f}, {pan['V'][1]:g})", fontsize=8)
        box = np.vstack([pts, cp, [pan["V"]]])
        lo, hi = box.min(axis=0), box.max(axis=0)
        pad = 0.03 * (hi - lo) + np.array([0.0, 0.1 * (hi - lo)[1]])  # room for the markers, no more
        ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
        ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])
        ax.set_aspect("equal", adjustable="box")
        ax.tick_params(labelsize=6)
        r.plot(bottom[j])
        bottom[j].title.set_fontsize(7)
        bottom[j].tick_params(labelsize=6)
    handles, labels = top[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=3, fontsize=7, frameon=False, bbox_to_anchor=(0.5, 1.0))
    return _finish(fig, out, "katayama_fig3", data, keep, rect=(0, 0, 1, 0.93))
    return _finish(fig, out, "katayama_fig3", data, keep)


def katayama_table1(out=None, *, keep: bool = False) -> FigureResult:
    """Katayama Table 1: curves and their LCG slopes, measured on each curve's own parametric form,
    and the PH cubic's closed-form slope dY/dX = 3/4 − (u0 v1 − u1 v0)²/σ'(t)²."""
    import sympy as sp

    from symspiral.curves import lcg, ph

    names = {"nielsen": "Nielsen's spiral", "log_spiral": "logarithmic spiral",
             "circle_involute": "involute of a circle", "clothoid": "clothoid", "circle": "circle"}
    rows = {}
    for key, (triple, t_range, slope) in lcg.table1_curves().items():
        r = lcg.analyze(triple, t_range=t_range)
        rows[key] = {"name": names.get(key, key), "paper_slope": slope, "fitted_slope": float(r.fitted_slope),
                     "kind": r.kind, "expression": f"({sp.sstr(triple[0])}, {sp.sstr(triple[1])})",
                     "t_range": list(t_range)}
    slope_expr = ph.lcg_slope_expression()
    lines = ["# Katayama, Yoshida, Saito, Table 1: curves and their LCG slopes", "",
             "Measured by `symspiral.curves.lcg.analyze` (256 samples uniform in arclength, least-squares slope).", "",
             "| curve | parametric form | t range | paper | measured |", "| --- | --- | --- | --- | --- |"]
    for r in rows.values():
        paper = "±∞" if np.isinf(r["paper_slope"]) else f"{r['paper_slope']:g}"
        got = "±∞" if np.isinf(r["fitted_slope"]) else f"{r['fitted_slope']:.6f}"
        lines.append(f"| {r['name']} | `{r['expression']}` | {r['t_range'][0]:g}–{r['t_range'][1]:g} | {paper} | {got} |")
    lines += ["", "Cubic PH curve, closed form of the slope (`symspiral.curves.ph.lcg_slope_expression()`):", "",
              f"    dY/dX = {sp.sstr(slope_expr)}", "",
              "It never exceeds 3/4 and satisfies dg/dX = (3 − 4g)(1 − g)/2 in the slope g alone, so the graph "
              "straightens as the slope approaches 0.75: the paper's remark that a cubic PH curve whose LCG "
              "slope is near 0.75 is close to a log-aesthetic curve.", ""]
    text = "\n".join(lines)
    files = []
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
        path = Path(out) / "katayama_table1.md"
        _write(path, text)
        files.append(str(path))
    return FigureResult("katayama_table1", {"rows": rows, "ph_slope": str(slope_expr)}, files, None, text)


# ------------------------------------------------------------------------------------------------ PH quintics
def ph_quintic_lcg(out=None, *, keep: bool = False) -> FigureResult:
    """PH quintic spirals and their LCGs against the PH cubic's: the slopes each family reaches and how straight
    the graphs are (made by :func:`symspiral.figures_quintic.ph_quintic_lcg`)."""
    from figures_quintic import ph_quintic_lcg as make

    return make(out, keep=keep)


# ------------------------------------------------------------------------------------------------ all
#: name -> figure function, in the order ``symspiral figures`` makes them
FIGURES: dict = {
    "kuroda_fig2": kuroda_fig2,
    "kuroda_fig3": kuroda_fig3,
    "kuroda_fig4": kuroda_fig4,
    "kuroda_fig5": kuroda_fig5,
    "katayama_fig3": katayama_fig3,
    "katayama_table1": katayama_table1,
    "timing": timing,
    "ph_quintic_lcg": ph_quintic_lcg,
}


def run_all(out, names=None, progress: Callable | None = None) -> list:
    """Make the figures ``names`` (default all) into folder ``out``; returns the :class:`FigureResult` s.

    ``progress(i, total, name)`` is called before each figure (and with ``name=None`` at the end).
    Matplotlib draws with the non-interactive Agg back end.
    """
    import matplotlib

    matplotlib.use("Agg")
    names = list(names or FIGURES)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        from symspiral.errors import InputError

        raise InputError(f"unknown figure(s) {unknown}; choose from {list(FIGURES)}")
    os.makedirs(out, exist_ok=True)
    results = []
    for i, name in enumerate(names):
        if progress:
            progress(i, len(names), name)
        t0 = time.perf_counter()
        res = FIGURES[name](out)
        res.seconds = time.perf_counter() - t0
        results.append(res)
    if progress:
        progress(len(names), len(names), None)
    return results


def script_main(name: str, argv=None, data_dir=None) -> int:
    """Entry point of ``paper_figures/NAME.py``: ``[--out DIR] [--write-data]``; prints the numbers.

    ``--write-data`` writes the figure's point set to ``data_dir/NAME.json``; for ``katayama_fig3`` it
    solves the configurations again first (:func:`katayama_solve`).
    """
    import argparse

    doc = (FIGURES[name].__doc__ or name).strip().splitlines()
    ap = argparse.ArgumentParser(prog=f"{name}.py", description=doc[0] if doc else name)
    ap.add_argument("--out", default="figures", help="folder for the PNG/PDF or Markdown (default: figures)")
    if data_dir is not None and name in POINT_SETS:
        ap.add_argument("--write-data", action="store_true", help=f"(re)write {name}.json under {data_dir}")
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    if getattr(args, "write_data", False):
        path = Path(data_dir) / f"{name}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        rec = katayama_solve() if name == "katayama_fig3" else data_record(name)
        _write(path, json.dumps(rec, indent=2) + "\n")
        print("wrote", path)
    res = FIGURES[name](args.out)
    print(res.text if res.text else json.dumps(res.data, indent=1, default=float))
    for f in res.files:
        print("wrote", f)
    return 0


def _write(path, text: str) -> None:
    """Write a figure's text file atomically (links written through, FIFOs and devices refused)."""
    from symspiral.io import write_atomic

    write_atomic(path, text)
