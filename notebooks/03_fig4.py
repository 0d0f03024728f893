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
# `symspiral.associated.eq18_constant`).  In eq. (17) c is read as the string length unwound from the
# evolute's start on the curve's side, so c = ρ0 gives the curve itself and the offset distance is ρ0 − c.

# %%
# %matplotlib inline
import numpy as np

from symspiral import figures

res = figures.kuroda_fig4(keep=True)

# %% [markdown]
# (b) the involute's radius: approximation ρ*(s) and the exact ρ_I(s) shifted by −5; (c) the curve's
# radius; (d) the evolute's radius.  The paper: "the slopes of the radius of corresponding segments are
# equal" — curve and evolute, segment by segment:

# %%
D = res.data
print("curve   dρ/ds per segment:", np.round(D["rates"], 6))
print("evolute dρ/dσ per segment:", np.round(D["evolute_rates"], 6))
print("largest difference:", np.max(np.abs(np.subtract(D["rates"], D["evolute_rates"]))))
A = D["approximation"]
print(f"eq. (18): c = {D['c_eq18']:.4f}; involute approximated by {A['spans']} log-spiral spans within "
      f"{A['max_distance']:.2e} (asked {A['tol']:g}), radius within {A['max_radius_deviation']:.3f}")
for k, o in D["offsets"].items():
    print(f"offset for c = {k} ρ0 (w = {o['w']:+.3f}): drawn as an involute of the evolute, "
          f"{o['max_gap_to_eq16']:.1e} from eq. (16)")
