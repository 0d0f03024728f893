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
from symspiral import figures

print(figures.POINT_SETS["kuroda_fig5"]["note"])
res = figures.kuroda_fig5(keep=True)

# %%
D = res.data
print("span families:", D["families"])
print(f"inflection at s = {D['inflection_s'][0]:.3f}")
print(f"length: spline {D['spline_length']:.4f}, cubic {D['cubic_length']:.4f} "
      f"(the spline is {D['cubic_length'] - D['spline_length']:.4f} shorter, as in the paper)")
