"""Plots in the papers' style (matplotlib imported lazily)."""

from __future__ import annotations

import numpy as np

from .hooks import provide

__all__ = ["plot_spline", "radius_axis", "save_figure", "figure_bytes"]


def radius_axis(ax, spline, num: int = 64, label_knots: bool = True, **kw):
    """Draw ρ(s) on ``ax`` with knot ticks labelled to two decimals (only the length if crowded).

    Corners (``spline.corners``) are marked by a dashed vertical line and a triangle at the top of
    the graph (artists with ``gid="corner"``); straight spans (``spline.lines``, radius ∞, curvature
    0) by a shaded band (``gid="straight"``), the radius graph left out over them.  With straight
    spans the radius axis is limited to the curved part's range, so that the radius growing
    towards a curvature-0 join does not flatten the rest.
    """
    s, _ = spline.sample(num)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = spline.radius(s)
    lines = [int(i) for i in getattr(spline, "lines", ())]
    if lines:
        knots_all = spline.s
        span = np.clip(np.searchsorted(knots_all, s, side="right") - 1, 0, spline.n_spans - 1)
        r = np.where(np.isin(span, lines), np.nan, r)
    # a double knot: break the line so the jump shows as a jump
    jumps = [i for i, m in enumerate(spline.multiplicity) if m == 2]
    if jumps:
        knots = spline.s[jumps]
        for k in knots:
            idx = np.searchsorted(s, k)
            s = np.insert(s, idx, np.nan)
            r = np.insert(r, idx, np.nan)
    r = np.where(np.isfinite(r), r, np.nan)
    ax.plot(s, r, color=kw.pop("color", "k"), lw=kw.pop("lw", 1.2), **kw)
    ax.axhline(0.0, color="0.6", lw=0.6)
    for k in spline.s:  # knots marked on the graph as well as on the axis
        ax.axvline(k, color="0.85", lw=0.5, zorder=0)
    knots = spline.s
    for i in lines:  # a straight span: radius ∞, curvature 0
        ax.axvspan(knots[i], knots[i + 1], color="0.88", lw=0, zorder=0, gid="straight")
    if lines and np.any(np.isfinite(r)):
        a = np.abs(r[np.isfinite(r)])
        top = 1.5 * float(np.percentile(a, 90))
        lo = min(0.0, float(np.nanmin(r))) if np.nanmin(r) > -top else -top
        hi = max(0.0, float(np.nanmax(r))) if np.nanmax(r) < top else top
        if hi > lo:
            ax.set_ylim(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
    corners = list(getattr(spline, "corners", ()))
    if getattr(spline, "closed", False) and 0 in corners:
        corners.append(spline.n_spans)  # the seam's corner at both ends of the graph
    for c in corners:  # a corner: the tangent jumps
        ax.axvline(knots[c], color="k", ls="--", lw=0.8, zorder=1, gid="corner")
        ax.plot([knots[c]], [1.0], "v", color="k", ms=5, transform=ax.get_xaxis_transform(), clip_on=False,
                gid="corner")
    if label_knots:
        crowded = len(knots) > 1 and np.min(np.diff(knots)) < 0.06 * spline.length
        ax.set_xticks(knots if not crowded else [knots[0], knots[-1]])
        ax.set_xticklabels([f"{k:.2f}" for k in (knots if not crowded else [knots[0], knots[-1]])], fontsize=7)
    ax.set_xlabel("arclength s")
    ax.set_ylabel("radius of curvature ρ")
    return ax


def plot_spline(spline, axes=None, *, evolute: bool = True, title=None, num: int = 64):
    """Curve (with data points and centres of curvature) above its radius-of-curvature graph."""
    import matplotlib.pyplot as plt

    if axes is None:
        fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(6, 7), gridspec_kw={"height_ratios": [3, 1.3]})
    else:
        ax0, ax1 = axes
        fig = ax0.figure
    _, xy = spline.sample(num)
    ax0.plot(xy[:, 0], xy[:, 1], "k-", lw=1.4)
    if evolute:
        with np.errstate(invalid="ignore"):
            c = spline.centres_of_curvature()
        size = float(np.max(np.ptp(spline.points, axis=0))) or 1.0
        with np.errstate(invalid="ignore"):  # no centre where the curve is straight (or nearly, at a κ = 0 join)
            ok = np.all(np.isfinite(c), axis=1) & (np.hypot(*(c - spline.points).T) <= 5 * size)
        for p, q in zip(spline.points[ok], c[ok]):
            ax0.plot([p[0], q[0]], [p[1], q[1]], color="0.55", lw=0.6)
        ax0.plot(c[ok, 0], c[ok, 1], "k.", ms=3)
    ax0.plot(spline.points[:, 0], spline.points[:, 1], "o", mfc="white", mec="k", ms=6, zorder=5)
    corners = list(getattr(spline, "corners", ()))
    if corners:  # corner points as white squares
        ax0.plot(spline.points[corners, 0], spline.points[corners, 1], "s", mfc="white", mec="k", ms=6, zorder=6,
                 gid="corner")
    ax0.set_aspect("equal", adjustable="datalim")
    ax0.set_xticks([])
    ax0.set_yticks([])
    if title:
        ax0.set_title(title)
    radius_axis(ax1, spline, num=num)
    fig.tight_layout()
    return fig


def figure_bytes(fig, path: str) -> bytes:
    """The image of a matplotlib figure in the format of ``path``'s extension (PNG without one)."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format=path.rsplit(".", 1)[-1].lower() if "." in path else "png", dpi=150)
    return buf.getvalue()


def save_figure(fig, path: str) -> None:
    """Save a matplotlib figure atomically, the format from the file's extension."""
    from .io import write_atomic

    write_atomic(path, figure_bytes(fig, path))


# Spline.plot (core/spline.py sits below this module); the name looked up at each call
provide("plot_spline", lambda spline, **kw: plot_spline(spline, **kw))
