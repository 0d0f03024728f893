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
# # 04 · Kuroda et al., Fig. 5: an inflection through a clothoid span
#
# A log spiral cannot inflect; a clothoid (curvature linear in arclength, eqs. 19–22) can.  With
# `kind="auto"` the span where the data's turning direction changes becomes a clothoid and the rest stay
# log spirals.  Against it, the cubic C² interpolant.  The radius graphs are clipped to [−10, 10]: the radius
# is infinite at the inflection.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np

import symspiral as ss

p = ss.examples.points("kuroda_fig5")
print(ss.examples.note("kuroda_fig5"))
sp = ss.interpolate(p, kind="auto", end_tangents="cubic")  # the paper's end condition
cub = ss.cubic_interpolant(p)
print("span families:", sp.families)

# %%
s, xy = sp.sample(64)
kap = sp.curvature(s)  # finite through the inflection
u = np.linspace(cub.u[0], cub.u[-1], 2000)
speed = np.hypot(*cub.spline(u, 1).T)
s_cub = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u))])
kc = cub.curvature(u)
fig, axes = plt.subplots(2, 2, figsize=(8, 7), gridspec_kw={"height_ratios": [3, 1.5]})
for col, (pts, sk, k, title) in enumerate(((xy, s, kap, f"(a) spline, length {sp.length:.2f}"),
                                           (cub.position(u), s_cub, kc, f"(b) cubic, length {cub.length:.2f}"))):
    axes[0, col].plot(pts[:, 0], pts[:, 1], "k-")
    axes[0, col].plot(p[:, 0], p[:, 1], "o", mfc="white", mec="k", ms=5, zorder=5)
    axes[0, col].set_aspect("equal", adjustable="datalim")
    axes[0, col].set_title(title, fontsize=9)
    with np.errstate(divide="ignore"):
        axes[1, col].plot(sk, np.where(np.abs(k) > 0.1, 1 / k, np.nan), "k-")
    axes[1, col].set_ylim(-10, 10)
    axes[1, col].axhline(0, color="0.7", lw=0.5)
fig.tight_layout()
plt.show()

# %% [markdown]
# ## The claims, checked
#
# The 4th span (index 3) is the clothoid, the inflection lies inside it, and the spline is shorter than the
# cubic.

# %%
assert sp.families[3] == "clothoid" and sp.families.count("clothoid") == 1
inflection = s[:-1][np.sign(kap[1:]) != np.sign(kap[:-1])]
print(f"inflection at s = {inflection[0]:.3f}, inside span 3: [{sp.s[3]:.3f}, {sp.s[4]:.3f}]")
assert len(inflection) == 1 and sp.s[3] < inflection[0] < sp.s[4]
print(f"length: spline {sp.length:.4f}, cubic {cub.length:.4f}: shorter by {cub.length - sp.length:.4f}")
assert sp.length < cub.length
