"""Plots in the papers' style (matplotlib imported lazily)."""

from __future__ import annotations

import numpy as np

__all__ = ["plot_spline", "radius_axis", "save_figure"]


def radius_axis(ax, spline, num: int = 64, label_knots: bool = True, **kw):
    """Draw ρ(s) on ``ax`` with knot ticks labelled to two decimals (only the length if crowded)."""
    s, _ = spline.sample(num)
    r = spline.radius(s)
    # a double knot: break the line so the jump shows as a jump
    jumps = [i for i, m in enumerate(spline.multiplicity) if m == 2]
    if jumps:
        knots = spline.s[jumps]
        for k in knots:
            idx = np.searchsorted(s, k)
            s = np.insert(s, idx, np.nan)
            r = np.insert(r, idx, np.nan)
    ax.plot(s, r, color=kw.pop("color", "k"), lw=kw.pop("lw", 1.2), **kw)
    ax.axhline(0.0, color="0.6", lw=0.6)
    for k in spline.s:  # knots marked on the graph as well as on the axis
        ax.axvline(k, color="0.85", lw=0.5, zorder=0)
    if label_knots:
        knots = spline.s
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
        c = spline.centres_of_curvature()
        for p, q in zip(spline.points, c):
            ax0.plot([p[0], q[0]], [p[1], q[1]], color="0.55", lw=0.6)
        ax0.plot(c[:, 0], c[:, 1], "k.", ms=3)
    ax0.plot(spline.points[:, 0], spline.points[:, 1], "o", mfc="white", mec="k", ms=6, zorder=5)
    ax0.set_aspect("equal", adjustable="datalim")
    ax0.set_xticks([])
    ax0.set_yticks([])
    if title:
        ax0.set_title(title)
    radius_axis(ax1, spline, num=num)
    fig.tight_layout()
    return fig


def save_figure(fig, path: str) -> None:
    """Save a matplotlib figure atomically, the format from the file's extension."""
    import io

    from .io import write_atomic

    buf = io.BytesIO()
    fig.savefig(buf, format=path.rsplit(".", 1)[-1].lower() if "." in path else "png", dpi=150)
    write_atomic(path, buf.getvalue())
