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
# # 01 · Kuroda et al., Fig. 2: four curves through the same points
#
# (a) the parametric cubic C² interpolant (where Newton starts), (b) the G1 log-spiral spline with (a)'s
# tangent at every point (every interior knot double, eqs. 4–5), (c) the G2 spline with (a)'s end tangents,
# (d) the G2 spline whose first two segments are one spiral arc (`merge=[0]`; it keeps (a)'s tangent at the
# last point only, since the merge is one of the two conditions a G2 spline takes).
#
# The paper prints no points; ours ship with the package (`symspiral.examples`), chosen so that the text's
# observations can be seen — read the note:

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np

import symspiral as ss

p = ss.examples.points("kuroda_fig2")
n = len(p) - 1
print(ss.examples.note("kuroda_fig2"))

# %% [markdown]
# ## Build and solve the four problems
#
# (b) has 4n + 1 equations: 3 per span (eqs. 9–10) and a tangent at each of the n + 1 points; its unknowns are
# 2n radii (one more per double knot), n arclengths and n + 1 angles.  (c) is the default: n + 1 radii,
# n arclengths, n + 1 angles, and the two end tangents of the cubic.  (d) trades the first end tangent for
# the merge of spans 0 and 1.

# %%
cub = ss.cubic_interpolant(p)
th = cub.tangent_angles()
b = ss.interpolate(p, end_tangents="free", tangents={i: float(th[i]) for i in range(n + 1)},
                   multiplicity=[1] + [2] * (n - 1) + [1])
c = ss.interpolate(p, end_tangents="cubic")  # the paper's end condition (the default is not-a-knot)
d = ss.interpolate(p, end_tangents="free", tangents={n: float(th[n])}, merge=[0])
for name, sp in (("b", b), ("c", c), ("d", d)):
    print(f"({name}) {sp.iterations} Newton iterations, residual {sp.residual:.1e}, length {sp.length:.4f}")

# %% [markdown]
# ## Plot: curves above, radius of curvature against arclength below
#
# The cubic's arclength comes from its speed |r'(u)|, integrated span by span.

# %%
u = np.linspace(cub.u[0], cub.u[-1], 2000)
speed = np.hypot(*cub.spline(u, 1).T)
s_cub = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u))])

fig, axes = plt.subplots(2, 4, figsize=(13, 5.5), gridspec_kw={"height_ratios": [3, 1.6]})
q = cub.position(u)
axes[0, 0].plot(q[:, 0], q[:, 1], "k-")
axes[1, 0].plot(s_cub, cub.radius(u), "k-")
axes[0, 0].set_title("(a) cubic C² interpolant", fontsize=9)
for ax0, ax1, (name, sp) in zip(axes[0, 1:], axes[1, 1:], (("b", b), ("c", c), ("d", d))):
    s, xy = sp.sample(48)
    r = sp.radius(s)
    for j in [i for i, m in enumerate(sp.multiplicity) if m == 2]:  # break the graph where ρ jumps
        r[np.argmin(np.abs(s - sp.s[j]))] = np.nan
    ax0.plot(xy[:, 0], xy[:, 1], "k-")
    centres = sp.centres_of_curvature()
    ax0.plot(centres[:, 0], centres[:, 1], "k.", ms=3)
    ax1.plot(s, r, "k-")
    ax1.set_xticks(sp.s)
    ax1.set_xticklabels([f"{v:.2f}" for v in sp.s], fontsize=5)
    ax0.set_title({"b": "(b) G1, (a)'s tangents", "c": "(c) G2, (a)'s end tangents",
                   "d": "(d) G2, segments 1–2 one arc"}[name], fontsize=9)
for ax in axes[0]:
    ax.plot(p[:, 0], p[:, 1], "o", mfc="white", mec="k", ms=5, zorder=5)
    ax.set_aspect("equal", adjustable="datalim")
for ax in axes[1]:
    ax.set_ylim(0, 1.1 * max(np.max(b.rho), np.max(c.rho)))
    ax.set_xlabel("arclength s", fontsize=8)
fig.tight_layout()
plt.show()

# %% [markdown]
# ## The paper's claims, checked
#
# In (b) "the radius is discontinuous at the points, with a large gap at the 4th point"; (c) and (d) are
# "piecewise linear and unimodal".

# %%
ra, rb = b.span_radii()
jumps = np.abs(ra[1:] - rb[:-1])  # radius after minus before, at points 1 … n−1
print("(b) radius jumps at the interior points:", np.round(jumps, 3))
assert np.argmax(jumps) + 1 == 3  # 0-based point 3: the 4th point


def direction_changes(values):
    step = np.sign(np.diff(values))
    return int(np.count_nonzero(step[1:] != step[:-1]))


for name, sp in (("c", c), ("d", d)):
    mid = sp.s[:-1] + 0.5 * sp.ds  # a linear radius: the midpoint value is the mean of the ends
    ra, rb = sp.span_radii()
    defect = np.max(np.abs(sp.radius(mid) - 0.5 * (ra + rb)))
    print(f"({name}) knot radii {np.round(sp.rho, 3)}: {direction_changes(sp.rho)} change of direction, "
          f"midpoint defect from linear {defect:.1e}")
    assert direction_changes(sp.rho) == 1 and defect < 1e-12
ra, rb = d.span_radii()
rate = (rb - ra) / d.ds
print(f"(d) radius rate on segments 1 and 2: {rate[0]:.9f}, {rate[1]:.9f} (one arc)")
assert abs(rate[0] - rate[1]) < 1e-9
