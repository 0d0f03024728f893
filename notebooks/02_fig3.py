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
# The evolute of a log-spiral spline is again a log-spiral spline (each segment's evolute is a rotated and
# scaled copy); where the radius has an extremum at a knot it turns back: a cusp of the first kind, as on
# the evolute of an ellipse.  The radius is drawn at the data points.

# %%
# %matplotlib inline
import numpy as np

from symspiral import figures

print(figures.POINT_SETS["kuroda_fig3"]["note"])
res = figures.kuroda_fig3(keep=True)

# %%
D = res.data
print("knot radii:", np.round(D["rho"], 3))
print("cusps:", D["n_cusps"], "at knots", [c["knot"] for c in D["cusps"]])
print(f"evolute length {D['evolute_length']:.6f} = sum |Δρ| {D['abs_drho_sum']:.6f}")
