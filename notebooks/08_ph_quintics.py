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
# # 08 · PH quintics: the next step after Katayama, Yoshida and Saito
#
# The cubic PH curve's control polygon is constrained (the paper's eq. 13), so the paper closes by naming quintic
# PH curves, and asks how they relate to other curves through the logarithmic curvature graph (LCG).  A PH quintic is
# r(t) = p0 + ∫ w(t)² dt with w a complex quadratic in Bernstein form.  sympy derives everything from w:

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np
import sympy as sp

from symspiral.curves import lcg
from symspiral.curves.ph import (PHCubic, PHQuintic, certify_monotone, ph_quintic_spline, quintic_derivation, spiral_pair,
                          spiral_segment)

D = quintic_derivation()
print("speed sigma = u^2 + v^2 (degree", sp.Poly(D.sigma, D.t).degree(), ")")
print("x'^2 + y'^2 - sigma^2 =", sp.expand(D.xp**2 + D.yp**2 - D.sigma**2))
print("Hermite: a w1^2 + b w1 + c = 0 with (a, b, c) =", D.hermite)
print("C2 spline equation: ", D.spline_f, "= 0")

# %% [markdown]
# ## First-order Hermite interpolation: four solutions, one good one
#
# End points and end derivatives give four PH quintics.  The designer's choice is the one with the smallest
# absolute rotation index, with ties broken by bending energy; the cubic Hermite curve is drawn dashed.

# %%
p0, p1, d0, d1 = np.array([0.0, 0]), np.array([3.0, 1]), np.array([3.0, 1.5]), np.array([3.0, -0.5])
sols = PHQuintic.hermite_all(p0, p1, d0, d1)
good = PHQuintic.hermite(p0, p1, d0, d1)
fig, ax = plt.subplots(1, 4, figsize=(13, 3.2))
t = np.linspace(0, 1, 300)
cubic = np.array([p0, p0 + d0 / 3, p1 - d1 / 3, p1])
B = np.array([(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t**2 * (1 - t), t**3]).T @ cubic
for a, s in zip(ax, sols):
    q = s.curve.position(t)
    a.plot(q[:, 0], q[:, 1], lw=2.2 if s.curve == good else 1.0)
    a.plot(B[:, 0], B[:, 1], "k--", lw=0.7)
    a.set_aspect("equal", adjustable="datalim")
    a.set_title(f"signs {s.signs}: R_abs {s.rotation_index:.2f}, E {s.energy:.3g}", fontsize=8)
plt.show()

# %% [markdown]
# ## C² PH quintic splines, open and closed
#
# Newton with the derived tridiagonal complex Jacobian, started from the C² cubic spline; its branch follows the
# cubic.  The closed one is a curve around an ellipse-like set of points.

# %%
th = np.linspace(0, 2 * np.pi, 11)[:-1]
P = np.c_[2 * np.cos(th), np.sin(th) * (1 + 0.3 * np.cos(2 * th))]
closed = ph_quintic_spline(P, closed=True)
Q = np.c_[np.arange(7.0), np.sin(np.arange(7.0))]
open_ = ph_quintic_spline(Q)
fig, ax = plt.subplots(1, 3, figsize=(13, 3.4))
for a, s, pts in ((ax[0], open_, Q), (ax[1], closed, P)):
    q = s.sample(40)
    a.plot(q[:, 0], q[:, 1])
    a.plot(pts[:, 0], pts[:, 1], "o", mfc="w", color="k", ms=4)
    a.set_aspect("equal", adjustable="datalim")
    a.set_title(f"{'closed' if s.closed else 'open'}: {s.iterations} Newton steps, residual {s.residual:.1e}",
                fontsize=9)
T = np.linspace(0, closed.n_spans, 1000)
ax[2].plot(T, closed.curvature(T))
ax[2].set_title("curvature of the closed spline (continuous: C²)", fontsize=9)
plt.show()

# %% [markdown]
# ## Certified monotone curvature, and what dense sampling misses
#
# The sign of dκ/dt is that of a polynomial M; its Bernstein coefficients are subdivided in exact rationals.

# %%
c = PHQuintic((0, 0), (1.0, 1.06056011 - 0.4984923j, 0.62616985 - 0.95345398j))
k = c.curvature(np.linspace(0, 1, 1001))
print("1,001 samples say increasing:", bool(np.all(np.diff(k) > 0)))
res = certify_monotone(c)
print("certificate:", res if res is True else f"dκ/dt changes sign in [{float(res[0]):.7f}, {float(res[1]):.7f}]")
tt = np.linspace(float(res[0]) - 3e-4, float(res[1]) + 3e-4, 400)
plt.figure(figsize=(5, 2.5))
plt.plot(tt, c.curvature(tt))
plt.title("the stretch the samples miss", fontsize=9)
plt.show()

# %% [markdown]
# ## A G2 pair of PH quintic spirals
#
# Two spirals meeting at zero curvature join points with given tangents and curvatures; both are certified
# monotone.

# %%
pr = spiral_pair((0, 0), (1, 0), 1.0, (3, 1), (1, 0), -1.0)
fig, ax = plt.subplots(1, 2, figsize=(10, 3))
for seg in (pr.first, pr.second):
    q = seg.sample(200)
    ax[0].plot(q[:, 0], q[:, 1])
ax[0].plot(*pr.join, "ko", ms=4)
ax[0].set_aspect("equal", adjustable="datalim")
s = np.concatenate([pr.first.arclength(t), pr.first.length + pr.second.arclength(t)])
kk = np.concatenate([pr.first.curvature(t), pr.second.curvature(t)])
ax[1].plot(s, kk)
ax[1].set_xlabel("s")
ax[1].set_title(f"curvature; join angle {pr.theta_join:.3f}, energy {pr.energy:.3f}", fontsize=9)
plt.show()

# %% [markdown]
# ## The paper's question: the LCG of PH quintic spirals against the cubic's
#
# PH quintic spirals with zero curvature at t = 0 on a grid of shapes (ρ, φ), kept where the curvature is
# *certified* monotone, against the PH cubics with monotone curvature.  For each: the fitted LCG slope (which
# slopes the family reaches) and the spread of the pointwise slope between the 5 % and 95 % quantiles of
# arclength (how straight the graph is: 0 for a log-aesthetic curve).  `paper_figures/make_all.py` draws the
# same measures as `ph_quintic_lcg.png`.

# %%
def measure(curve):
    r = lcg.analyze(curve, samples=192)
    sl = r.slope[np.isfinite(r.slope)]
    lo, hi = np.quantile(sl, [0.05, 0.95])
    return float(r.fitted_slope), float(hi - lo)


quintics = [measure(spiral_segment((0.0, 0.0), 0.0, 1.0, rho, phi))
            for phi in np.linspace(0.1, 1.4, 9) for rho in np.linspace(0.1, 1.1, 11)
            if rho <= 8 / 7 * np.cos(phi)  # necessary at t = 1 (see spiral_segment)
            and certify_monotone(spiral_segment((0.0, 0.0), 0.0, 1.0, rho, phi)) is True]
cubics = [measure(c) for u1 in np.linspace(1.05, 4.0, 9) for v1 in np.linspace(0.1, 2.5, 9)
          for c in [PHCubic((0.0, 0.0), 0.0, 1.0, u1, v1)] if not 0 <= c.curvature_extremum <= 1]
Q, C = np.array(quintics), np.array(cubics)
print("quintic spirals: fitted slopes in", np.round([Q[:, 0].min(), Q[:, 0].max()], 3),
      "; straightest spread", round(Q[:, 1].min(), 4))
print("cubics:          fitted slopes in", np.round([C[:, 0].min(), C[:, 0].max()], 3),
      "; straightest spread", round(C[:, 1].min(), 4))
fig, ax = plt.subplots(figsize=(5.5, 3.5))
ax.scatter(Q[:, 0], Q[:, 1], s=14, label="PH quintic spirals")
ax.scatter(C[:, 0], C[:, 1], s=14, marker="x", color="C3", label="PH cubics (monotone κ)")
ax.set_yscale("log")
ax.set_xlabel("fitted LCG slope")
ax.set_ylabel("slope spread (5–95 %)")
ax.legend(fontsize=8)
plt.show()
