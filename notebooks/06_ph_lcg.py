# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 06 · Katayama, Yoshida, Saito: cubic PH curves and the logarithmic curvature graph
#
# A cubic Pythagorean-hodograph curve from three points P0, V, P3 (V where the end tangents meet).
# Its LCG — log|ρ| against log|ρ ds/dρ| — is fitted by a line; Fig. 3 shows three curves with slopes
# −2.98, 0.31 and 0.73.  The configurations were found by solving for V on a line parallel to the chord:

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np
import sympy as sp
from IPython.display import Markdown, display
from scipy.optimize import brentq

from symspiral.curves import lcg, ph

# P0 = (0, 0), P3 = (1, 0), V = (a, -0.1): a solved so that the least-squares LCG slope (lcg.analyze defaults:
# 256 samples uniform in arclength) is the paper's, within a bracket where the curvature is monotone
targets = {"a": (-2.98, (0.47, 0.489)), "b": (0.31, (0.40, 0.47)), "c": (0.73, (0.1, 0.3))}


def curve(a):
    return ph.PHCubic.from_points((0.0, 0.0), (a, -0.1), (1.0, 0.0))


data = {}
fig, axes = plt.subplots(2, 3, figsize=(11, 5.5))
for j, (key, (target, (lo, hi))) in enumerate(targets.items()):
    a = brentq(lambda q: lcg.analyze(curve(q)).fitted_slope - target, lo, hi, xtol=1e-12)
    c = curve(a)
    r = lcg.analyze(c)
    ok = np.isfinite(r.slope)
    data[key] = {"target_slope": target, "V": (a, -0.1), "fitted_slope": float(r.fitted_slope),
                 "slope_range": [float(np.min(r.slope[ok])), float(np.max(r.slope[ok]))]}
    pts, cp = c.sample(200), c.control_points
    axes[0, j].plot(pts[:, 0], pts[:, 1], "k-")
    axes[0, j].plot(cp[:, 0], cp[:, 1], "o--", color="0.6", ms=3, lw=0.7)
    axes[0, j].set_aspect("equal")
    axes[0, j].set_title(f"({key}) V = ({a:.4f}, -0.1)", fontsize=9)
    r.plot(axes[1, j])
fig.tight_layout()
plt.show()
for k, v in data.items():
    print(f"({k}) target {v['target_slope']:+.2f}, fitted {v['fitted_slope']:+.6f}, pointwise slope in "
          f"[{v['slope_range'][0]:.3f}, {v['slope_range'][1]:.3f}]")

# %% [markdown]
# ## The closed-form slope and the 0.75 remark
#
# For a cubic PH curve the pointwise LCG slope has a closed form, derived by sympy:

# %%
g = ph.lcg_slope_expression()
g

# %% [markdown]
# It is 3/4 minus a square, so it never exceeds 0.75, and along the curve it obeys
# dg/dX = (3 − 4g)(1 − g)/2, an equation in g alone: the closer the slope is to 0.75 the less it changes,
# i.e. the straighter the LCG — the paper's remark that a cubic PH curve with LCG slope near 0.75 is close
# to a log-aesthetic curve.  Panel (c) shows it: its pointwise slope stays within a narrow band.

# %%
g_sym, rhs = ph.lcg_slope_derivative_in_slope()
print(f"d{g_sym}/dX =", rhs, " (zero at g = 3/4)")
widths = {k: v["slope_range"][1] - v["slope_range"][0] for k, v in data.items()}
print("spread of the pointwise slope per panel:", {k: round(w, 3) for k, w in widths.items()})

# %% [markdown]
# ## Table 1
#
# The paper's table of curves and LCG slopes, measured on each curve's own parametric form:

# %%
rows = ["| curve | parametric form | t range | paper | measured |", "| --- | --- | --- | --- | --- |"]
for key, (triple, t_range, slope) in lcg.table1_curves().items():
    fitted = lcg.analyze(triple, t_range=t_range).fitted_slope
    shown = lambda v: "±∞" if np.isinf(v) else f"{v:.6g}"  # noqa: E731
    rows.append(f"| {key} | `({sp.sstr(triple[0])}, {sp.sstr(triple[1])})` | {t_range[0]:g}–{t_range[1]:g} | "
                f"{shown(slope)} | {shown(fitted)} |")
display(Markdown("\n".join(rows)))
