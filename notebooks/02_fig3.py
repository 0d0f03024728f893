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
# # 02 · Kuroda et al., Fig. 3: a curve and its evolute
#
# The evolute of a log-spiral spline is again a log-spiral spline (eq. 14: each segment's evolute is a rotated
# and scaled copy, with the same radius rate); where the radius has an extremum at a knot it turns back: a
# cusp of the first kind, as on the evolute of an ellipse.  The radius is drawn at the data points.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np

import symspiral as ss

p = ss.examples.points("kuroda_fig3")
print(ss.examples.note("kuroda_fig3"))

# %% [markdown]
# ## Solve, and build the evolute exactly

# %%
sp = ss.interpolate(p, end_tangents="cubic")  # G2, the cubic's end tangents (the paper's)
ev = sp.evolute()       # a log-spiral Spline, cusps listed in ev.singularities
print(f"{sp.iterations} Newton iterations; knot radii {np.round(sp.rho, 3)}")
for x in ev.cusps:
    print(f"cusp at knot {x.knot}: {x.detail}")

# %%
fig, (ax, axr) = plt.subplots(2, 1, figsize=(7, 6.5), gridspec_kw={"height_ratios": [4, 1.6]})
_, xy = sp.sample(64)
_, exy = ev.sample(64)
centres = sp.centres_of_curvature()  # r + ρN at the data points
ax.plot(xy[:, 0], xy[:, 1], "k-", lw=1.3, label="spline")
ax.plot(exy[:, 0], exy[:, 1], "-", color="0.4", lw=0.9, label="evolute")
for a, e in zip(p, centres):
    ax.plot([a[0], e[0]], [a[1], e[1]], color="0.6", lw=0.5)
ax.plot(centres[:, 0], centres[:, 1], "k.", ms=4)
for x in ev.cusps:
    ax.plot(*x.point, "x", color="C3", ms=8)
ax.plot(p[:, 0], p[:, 1], "o", mfc="white", mec="k", ms=6, zorder=5)
ax.set_aspect("equal", adjustable="datalim")
ax.legend(fontsize=8)
s, _ = sp.sample(64)
axr.plot(s, sp.radius(s), "k-")
axr.set_xticks(sp.s)
axr.set_xticklabels([f"{v:.2f}" for v in sp.s], fontsize=6)
axr.set_xlabel("arclength s")
axr.set_ylabel("ρ")
fig.tight_layout()
plt.show()

# %% [markdown]
# ## The claims, checked
#
# Two cusps, at the knots where the piecewise-linear radius has its maximum and its minimum; the evolute's
# length is Σ|Δρ| (it moves along the normal with speed |ρ'|), and each evolute segment has the curve's
# radius rate.

# %%
step = np.sign(np.diff(sp.rho))
extrema = [i + 1 for i in np.flatnonzero(step[1:] != step[:-1])]
print("radius extrema at knots", extrema, "; cusps at knots", [x.knot for x in ev.cusps])
assert [x.knot for x in ev.cusps] == extrema and len(extrema) == 2
print(f"evolute length {ev.length:.12f}, sum |Δρ| {np.sum(np.abs(np.diff(sp.rho))):.12f}")
assert abs(ev.length - np.sum(np.abs(np.diff(sp.rho)))) < 1e-12 * ev.length
ra, rb = sp.span_radii()
era, erb = ev.span_radii()
print("curve rates:  ", np.round((rb - ra) / sp.ds, 6))
print("evolute rates:", np.round((erb - era) / ev.ds, 6))
assert np.allclose((rb - ra) / sp.ds, (erb - era) / ev.ds, rtol=0, atol=1e-12)
