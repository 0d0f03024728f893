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
# # 03 · Kuroda et al., Fig. 4: no boundary conditions, and the associated curves
#
# On Fig. 2's points, with no end conditions: 3n equations for 3n + 2 unknowns, solved by Newton with the
# minimum-norm (Moore–Penrose) step.  Around it: the evolute (eq. 14, exact as a log-spiral spline), the
# involute of eq. (15) with the c of eq. (18) (its first segment an exact log spiral) and its log-spiral
# approximation, and offsets drawn as involutes of the evolute for c = 2ρ0, 1.5ρ0, 0.5ρ0 (eq. 17).
#
# Sign conventions: eq. (15) is kept as printed, r + (c − s)T; the constant making the first involute
# segment a spiral is then c = −Δs0 ρ0/Δρ0 (the paper prints +, which belongs to r − (c + s)T; see
# `symspiral.curves.associated.eq18_constant`).  In eq. (17) c is read as the string length unwound from the
# evolute's start on the curve's side, so c = ρ0 gives the curve itself and the offset distance is ρ0 − c.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np

import symspiral as ss
from symspiral.curves.associated import offset_via_evolute

p = ss.examples.points("kuroda_fig2")
sp = ss.interpolate(p, end_tangents="free")  # minimum-norm Newton
ev = sp.evolute()
inv = sp.involute("eq18")
approx = inv.approximate(1e-3)  # a G2 log-spiral spline through points of the exact involute
print(f"{sp.iterations} iterations, residual {sp.residual:.1e}; c (eq. 18) = {inv.c:.4f}; "
      f"approximation: {approx.n_spans} spans, {approx.max_distance:.1e} from the involute")

# %% [markdown]
# The offsets: unwinding a string of length c from the evolute (switching branch at its cusps) is the
# offset at w = ρ0 − c; eq. (16) gives the same curve as r + wN directly.

# %%
s = np.linspace(0, sp.length, 600)
rho0 = float(sp.rho[0])
offsets = {}
for k in (2.0, 1.5, 0.5):
    w = rho0 - k * rho0
    offsets[k] = (w, offset_via_evolute(sp, w, s), sp.offset(w).position(s))

fig = plt.figure(figsize=(10.5, 8))
gs = fig.add_gridspec(2, 3, height_ratios=[3.2, 1.5])
ax = fig.add_subplot(gs[0, :])
for curve, style, label in ((sp, "k-", "curve"), (ev, "C0-", "evolute (log-spiral spline)"),
                            (approx, "k:", f"involute's log-spiral approximation ({approx.n_spans} spans)")):
    _, xy = curve.sample(48)
    ax.plot(xy[:, 0], xy[:, 1], style, lw=1.2, label=label)
xi = inv.position(s)
ax.plot(xi[:, 0], xi[:, 1], "C2-", lw=0.9, label=f"involute, eq. (15), c = {inv.c:.2f}")
for k, (w, via, _) in offsets.items():
    ax.plot(via[:, 0], via[:, 1], "--", color="C4", lw=0.9, label="offsets, c = 2, 1.5, 0.5 ρ0" if k == 2 else None)
ax.plot(p[:, 0], p[:, 1], "o", mfc="white", mec="k", ms=5, zorder=5)
ax.set_aspect("equal", adjustable="datalim")
ax.legend(fontsize=7)
axb, axc, axd = (fig.add_subplot(gs[1, j]) for j in range(3))
sa, _ = approx.sample(48)
axb.plot(sa, approx.radius(sa), "k-", label="approximation")
axb.set_title("(b) radius of the involute's approximation", fontsize=8)
for a, curve, title in ((axc, sp, "(c) radius of the curve"), (axd, ev, "(d) radius of the evolute")):
    u, _ = curve.sample(48)
    a.plot(u, curve.radius(u), "k-")
    a.set_title(title, fontsize=8)
fig.tight_layout()
plt.show()

# %% [markdown]
# ## The claims, checked
#
# "The slopes of the radius of corresponding segments are equal" (curve and evolute); the approximation is
# within its tolerance; the offsets drawn from the evolute are eq. (16).

# %%
ra, rb = sp.span_radii()
era, erb = ev.span_radii()
rate, erate = (rb - ra) / sp.ds, (erb - era) / ev.ds
print("curve   dρ/ds per segment:", np.round(rate, 6))
print("evolute dρ/dσ per segment:", np.round(erate, 6))
assert np.allclose(rate, erate, rtol=0, atol=1e-12)
assert approx.max_distance <= 1e-3
for k, (w, via, exact) in offsets.items():
    gap = np.max(np.hypot(*(via - exact).T))
    print(f"c = {k} ρ0 (w = {w:+.3f}): involute of the evolute vs eq. (16): {gap:.1e}")
    assert gap < 1e-10
