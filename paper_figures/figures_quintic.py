"""The figure that answers Katayama, Yoshida and Saito's closing question for PH quintics (:mod:`symspiral.curves.ph_quintic`).

The paper ends on the cubic's limits and asks how quintic PH curves relate to other curves through the logarithmic
curvature graph.  :func:`ph_quintic_lcg` takes PH quintic spirals with zero curvature at ``t = 0`` (the kind of
segment Walton and Meek pair, :func:`symspiral.curves.ph_quintic.spiral_segment`) on a grid of shapes ``(rho, phi)``, keeps those whose
curvature is *certified* monotone (:func:`symspiral.curves.ph_quintic.certify_monotone`), and measures each LCG: the fitted
slope (which slopes the family reaches) and the spread of the pointwise slope between the 5 % and 95 % quantiles of
arclength (how straight the graph is: 0 for a log-aesthetic curve).  The PH cubics with monotone curvature are
measured the same way, against their closed form :math:`3/4 - (u_0v_1)^2/\\sigma'(t)^2`.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ph_quintic_lcg", "spiral_lcg_table", "cubic_lcg_table"]


def _measure(curve, samples: int) -> dict:
    from symspiral.curves import lcg

    r = lcg.analyze(curve, samples=samples)
    sl = r.slope[np.isfinite(r.slope)]
    lo, hi = np.quantile(sl, [0.05, 0.95])
    return {"fitted": float(r.fitted_slope), "spread": float(hi - lo), "start_slope": float(r.slope[1]),
            "end_slope": float(r.slope[-2]), "branches": len(r.branches)}


def spiral_lcg_table(rhos, phis, samples: int = 192) -> list:
    """LCG measures of the PH quintic spirals ``spiral_segment(0, 0, 1, rho, phi)`` whose curvature is certified
    monotone; one dict per admissible shape (``rho``, ``phi``, ``fitted``, ``spread``, ``start_slope``, ...)."""
    from symspiral.curves.ph_quintic import certify_monotone, spiral_segment

    rows = []
    for phi in phis:
        for rho in rhos:
            if rho > 8 / 7 * math.cos(phi):       # necessary condition at t = 1 (see spiral_segment)
                continue
            c = spiral_segment((0.0, 0.0), 0.0, 1.0, float(rho), float(phi))
            if certify_monotone(c) is not True:
                continue
            rows.append({"rho": float(rho), "phi": float(phi), **_measure(c, samples)})
    return rows


def cubic_lcg_table(u1s, v1s, samples: int = 192) -> list:
    """The same measures for PH cubics ``PHCubic((0, 0), 0, 1, u1, v1)`` with monotone curvature (``t*`` outside
    [0, 1])."""
    from symspiral.curves.ph import PHCubic

    rows = []
    for u1 in u1s:
        for v1 in v1s:
            c = PHCubic((0.0, 0.0), 0.0, 1.0, float(u1), float(v1))
            if 0 <= c.curvature_extremum <= 1:
                continue
            rows.append({"u1": float(u1), "v1": float(v1), **_measure(c, samples)})
    return rows


def ph_quintic_lcg(out=None, *, keep: bool = False):
    """PH quintic spirals and their logarithmic curvature graphs, against the PH cubic's: which LCG slopes each
    family reaches and how straight the graphs are."""
    from symspiral.curves import lcg
    from figures import _finish, _plt
    from symspiral.curves.ph import PHCubic
    from symspiral.curves.ph_quintic import spiral_segment

    plt = _plt()
    rhos = np.linspace(0.1, 1.1, 11)
    phis = np.linspace(0.1, 1.4, 9)
    table = spiral_lcg_table(rhos, phis)
    ctable = cubic_lcg_table(np.linspace(1.05, 4.0, 9), np.linspace(0.1, 2.5, 9))

    fig, ax = plt.subplots(2, 3, figsize=(11.5, 7.0))
    shown = [0.2, 0.5, 0.8, 1.0]
    phi0 = 0.3
    colors = plt.cm.viridis(np.linspace(0, 0.85, len(shown)))
    cub = PHCubic((0.0, 0.0), 0.0, 1.0, 2.0, 0.6)
    for rho, col in zip(shown, colors):
        c = spiral_segment((0.0, 0.0), 0.0, 1.0, rho, phi0)
        p = c.sample(200) / c.length
        ax[0, 0].plot(p[:, 0], p[:, 1], color=col, lw=1.4, label=f"ρ = {rho:g}")
        r = lcg.analyze(c)
        for idx in r.branches:
            ax[0, 1].plot(r.x[idx], r.y[idx], color=col, lw=1.2)
        ok = np.isfinite(r.slope)
        ax[0, 2].plot(r.s[ok] / r.s[-1], r.slope[ok], color=col, lw=1.2, label=f"ρ = {rho:g}")
    pc = cub.sample(200) / cub.length
    ax[0, 0].plot(pc[:, 0], pc[:, 1], "--", color="C3", lw=1.2, label="PH cubic")
    rc = lcg.analyze(cub)
    for idx in rc.branches:
        ax[0, 1].plot(rc.x[idx], rc.y[idx], "--", color="C3", lw=1.2)
    okc = np.isfinite(rc.slope)
    ax[0, 2].plot(rc.s[okc] / rc.s[-1], rc.slope[okc], "--", color="C3", lw=1.2, label="PH cubic (closed form)")
    ax[0, 0].set_aspect("equal", adjustable="datalim")
    ax[0, 0].set_title(f"(a) PH quintic spirals, φ = {phi0:g}, unit length", fontsize=9)
    ax[0, 0].legend(fontsize=7)
    ax[0, 1].set_title("(b) their LCGs", fontsize=9)
    ax[0, 1].set_xlabel(r"$\log|\rho|$", fontsize=8)
    ax[0, 1].set_ylabel(r"$\log|\rho\,ds/d\rho|$", fontsize=8)
    ax[0, 2].axhline(-1, color="0.6", lw=0.7, ls=":")
    ax[0, 2].axhline(0.75, color="0.6", lw=0.7, ls=":")
    ax[0, 2].set_ylim(-2.5, 1.0)
    ax[0, 2].set_title("(c) pointwise LCG slope along the arc", fontsize=9)
    ax[0, 2].set_xlabel("s / L", fontsize=8)
    ax[0, 2].legend(fontsize=7)

    R = np.array([[q["rho"], q["phi"], q["fitted"], q["spread"]] for q in table])
    sc = ax[1, 0].scatter(R[:, 0], R[:, 1], c=R[:, 2], cmap="coolwarm", s=40, vmin=-1.2, vmax=0.75)
    fig.colorbar(sc, ax=ax[1, 0], label="fitted LCG slope")
    ax[1, 0].set_xlabel("ρ", fontsize=8)
    ax[1, 0].set_ylabel("φ", fontsize=8)
    ax[1, 0].set_title("(d) fitted slope, certified monotone shapes", fontsize=9)
    sc = ax[1, 1].scatter(R[:, 0], R[:, 1], c=np.log10(R[:, 3]), cmap="magma", s=40)
    fig.colorbar(sc, ax=ax[1, 1], label="log10 slope spread (5–95 %)")
    ax[1, 1].set_xlabel("ρ", fontsize=8)
    ax[1, 1].set_title("(e) straightness of the LCG", fontsize=9)
    C = np.array([[q["fitted"], q["spread"]] for q in ctable])
    ax[1, 2].scatter(R[:, 2], R[:, 3], s=14, color="C0", label="PH quintic spirals")
    ax[1, 2].scatter(C[:, 0], C[:, 1], s=14, color="C3", marker="x", label="PH cubics (monotone κ)")
    ax[1, 2].set_yscale("log")
    ax[1, 2].set_xlabel("fitted LCG slope", fontsize=8)
    ax[1, 2].set_ylabel("slope spread", fontsize=8)
    ax[1, 2].set_title("(f) reach and straightness: quintic vs cubic", fontsize=9)
    ax[1, 2].legend(fontsize=7)
    for a in ax.ravel():
        a.tick_params(labelsize=7)

    best_q = min(table, key=lambda q: q["spread"])
    best_c = min(ctable, key=lambda q: q["spread"])
    data = {
        "quintic": {"rows": table, "fitted_range": [float(R[:, 2].min()), float(R[:, 2].max())],
                    "straightest": best_q},
        "cubic": {"rows": ctable, "fitted_range": [float(C[:, 0].min()), float(C[:, 0].max())],
                  "straightest": best_c},
    }
    return _finish(fig, out, "ph_quintic_lcg", data, keep)
