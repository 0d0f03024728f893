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
# # 09 · Fitting noisy data with fair spans
#
# `symspiral.fit(points, tol)` reduces dense or noisy data to a few curvature-defined spans, G2 at every knot,
# within `tol` of every point.  Two cases: a **road alignment** (line – clothoid – arc – clothoid – line)
# surveyed with noise, and a **digitised glyph outline** (a closed contour sampled from Béziers and rounded to a
# pixel grid).  Each fit is drawn with its curvature comb and its curvature graph beside
# `scipy.interpolate.splprep` tuned (bisection on `s`) to the same largest distance.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np

import symspiral as ss
from symspiral.codegen.kernels import family_kernels
from symspiral.core.constraints import Layout
from symspiral.curves.fairness import bspline_samples, fairness_of_samples, splprep_at_distance
from scipy.interpolate import splev


def chain(families, kappa, lengths):
    """The exact spline of spans with knot curvatures ``kappa`` and ``lengths`` (clothoid spans here)."""
    pts, th = [np.zeros(2)], [0.0]
    for i, f in enumerate(families):
        out = family_kernels(f, "numpy").curve(np.ones(1), np.array([kappa[i]]), np.array([kappa[i + 1]]),
                                               np.array([lengths[i]]))
        c, s = np.cos(th[-1]), np.sin(th[-1])
        z = np.array([out["x"][0], out["y"][0]])
        pts.append(pts[-1] + [c * z[0] - s * z[1], s * z[0] + c * z[1]])
        th.append(th[-1] + out["heading"][0])
    kappa = np.asarray(kappa, float)
    with np.errstate(divide="ignore"):
        rho = 1 / kappa
    return ss.Spline(points=np.array(pts), rho=rho, kappa=kappa, ds=np.asarray(lengths, float),
                     theta=np.array(th), multiplicity=(1,) * len(pts), families=tuple(families))


def comb(ax, p, normal_angle, kappa, scale, every=1, **kw):
    """Curvature comb: teeth of length scale·κ along the normal, their tips joined."""
    p, a, k = p[::every], normal_angle[::every], kappa[::every]
    tip = p + scale * k[:, None] * np.c_[-np.sin(a), np.cos(a)]
    for q, t in zip(p, tip):
        ax.plot([q[0], t[0]], [q[1], t[1]], color=kw.get("color", "0.6"), lw=0.5)
    ax.plot(tip[:, 0], tip[:, 1], **kw)


def bspline_geometry(tck, num):
    u = np.linspace(0, 1, num)
    p = np.array(splev(u, tck)).T
    d1 = np.array(splev(u, tck, der=1))
    return p, np.arctan2(d1[1], d1[0])


# %% [markdown]
# ## A surveyed road alignment
#
# 2 m of straight, a 3 m clothoid into an arc of radius 2.5 m, 3 m of arc, a clothoid out and straight again,
# 800 survey points with noise of 1e-3 of the alignment's size, tol = 4σ.

# %%
road = chain(["clothoid"] * 5, [0, 0, 0.4, 0.4, 0, 0], [2.0, 3.0, 3.0, 3.0, 2.0])
rng = np.random.default_rng(7)
clean = road.position(np.linspace(0, road.length, 800))
size = float(np.hypot(*np.ptp(clean, axis=0)))
sigma = 1e-3 * size
pts = clean + rng.normal(0, sigma, clean.shape)
res = ss.fit(pts, 4 * sigma, progress=lambda info: print(info))
tck, u, d_spl, _ = splprep_at_distance(pts, res.max_distance)
print(f"fit: {res.n_spans} spans {sorted(set(res.spline.families))}, largest distance {res.max_distance:.4f}; "
      f"splprep: {len(tck[0])} knots, largest distance {d_spl:.4f}")
assert res.max_distance <= 4 * sigma

# %%
s = np.linspace(0, res.spline.length, 1500)
x, y, th, _, k_fit = res.spline._eval(s, with_curvature=True)
s_b, k_b = bspline_samples(tck, 1500)
p_b, th_b = bspline_geometry(tck, 1500)
s_ex = np.linspace(0, road.length, 1500)
fig, ax = plt.subplots(2, 2, figsize=(12, 7))
for a, (p, t, kk, name) in zip(ax[0], ((np.c_[x, y], th, k_fit, "symspiral.fit"), (p_b, th_b, k_b, "splprep"))):
    a.plot(pts[:, 0], pts[:, 1], ".", ms=1.5, color="0.7")
    a.plot(p[:, 0], p[:, 1], "k", lw=1)
    comb(a, p, t, kk, 2.0, every=10, color="tab:red", lw=0.8)
    a.set_aspect("equal")
    a.set_title(f"{name}: curvature comb")
ax[1, 0].plot(s, k_fit, label="fit")
ax[1, 0].plot(s_ex, road.curvature(s_ex), "k--", lw=0.8, label="exact")
ax[1, 0].set(xlabel="s", ylabel="κ", title="curvature: fit against the exact alignment")
ax[1, 0].legend()
ax[1, 1].plot(s_b, k_b, color="tab:orange", lw=0.6, label="splprep")
ax[1, 1].plot(s_ex, road.curvature(s_ex), "k--", lw=0.8, label="exact")
ax[1, 1].set(xlabel="s", ylabel="κ", title="curvature: splprep at the same largest distance")
ax[1, 1].legend()
fig.tight_layout()

# %%
f_fit = res.fairness
f_spl = fairness_of_samples(*bspline_samples(tck, 20000))
print("curvature extrema  fit", f_fit["extrema"], " splprep", f_spl["extrema"], " exact 1 (the arc)")
print("∫κ'² ds            fit", round(f_fit["variation"], 4), " splprep", round(f_spl["variation"], 4))
assert f_fit["extrema"] <= f_spl["extrema"]

# %% [markdown]
# ## A digitised glyph outline
#
# A closed outline of four cubic Béziers (a rounded, slanted "o"), sampled at 600 points and rounded to a grid
# of 1/400 of its size (the digitising noise), fitted as a closed contour.  The fit is returned as the open
# spline whose last knot is its first (same tangent and curvature there).

# %%
B = np.array([[[1.0, 0.0], [1.0, 0.7], [0.55, 1.2], [0.0, 1.2]],
              [[0.0, 1.2], [-0.6, 1.2], [-0.95, 0.6], [-0.95, 0.0]],
              [[-0.95, 0.0], [-0.95, -0.65], [-0.5, -1.1], [0.05, -1.1]],
              [[0.05, -1.1], [0.6, -1.1], [1.0, -0.6], [1.0, 0.0]]])
tt = np.linspace(0, 1, 150, endpoint=False)[:, None]
outline = np.vstack([(1 - tt) ** 3 * b[0] + 3 * (1 - tt) ** 2 * tt * b[1] + 3 * (1 - tt) * tt**2 * b[2] + tt**3 * b[3]
                     for b in B])
grid = np.ptp(outline, axis=0).max() / 400
glyph = np.round(outline / grid) * grid
keep = np.r_[True, np.any(np.diff(glyph, axis=0) != 0, axis=1)]  # rounding may repeat a point
glyph = glyph[keep]
g = ss.fit(glyph, 1.5 * grid, closed=True)
tck_g, _, dg, _ = splprep_at_distance(glyph, g.max_distance, closed=True)
print(f"fit: {g.n_spans} spans, largest distance {g.max_distance:.4f} (grid {grid:.4f}); splprep: "
      f"{len(tck_g[0])} knots, largest distance {dg:.4f}")

# %%
sg = np.linspace(0, g.spline.length, 1500)
xg, yg, thg, _, kg = g.spline._eval(sg, with_curvature=True)
sb, kb = bspline_samples(tck_g, 1500)
pb, thb = bspline_geometry(tck_g, 1500)
fig, ax = plt.subplots(1, 3, figsize=(14, 4.5))
for a, (p, t, kk, name) in zip(ax[:2], ((np.c_[xg, yg], thg, kg, "symspiral.fit"), (pb, thb, kb, "splprep"))):
    a.plot(glyph[:, 0], glyph[:, 1], ".", ms=1.5, color="0.7")
    a.plot(p[:, 0], p[:, 1], "k", lw=1)
    comb(a, p, t, kk, -0.3, every=8, color="tab:red", lw=0.8)  # teeth outward
    a.set_aspect("equal")
    a.set_title(f"{name}: curvature comb")
with np.errstate(divide="ignore"):
    ax[2].plot(sg / sg[-1], 1 / kg, label="fit")
    ax[2].plot(sb / sb[-1], 1 / kb, lw=0.6, label="splprep")
ax[2].set(ylim=(0, 3), xlabel="s / length", ylabel="ρ", title="radius of curvature")
ax[2].legend()
fig.tight_layout()
print("curvature extrema  fit", g.fairness["extrema"], " splprep",
      fairness_of_samples(*bspline_samples(tck_g, 20000), closed=True)["extrema"])
