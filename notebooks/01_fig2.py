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
# The paper prints no points; ours (`paper_figures/data/kuroda_fig2.json`) were chosen so that the text's
# observations can be seen — read the note:

# %%
# %matplotlib inline
import numpy as np

from symspiral import figures

print(figures.POINT_SETS["kuroda_fig2"]["note"])
res = figures.kuroda_fig2(keep=True)

# %% [markdown]
# The paper: in (b) "the radius is discontinuous at the points, with a large gap at the 4th point";
# (c) and (d) are "piecewise linear and unimodal".

# %%
D = res.data
print("(b) radius jumps at points 1..n-1:", np.round(D["b"]["jumps"], 3), "-> largest at point",
      D["b"]["largest_jump_point"], "(0-based; the 4th point)")
for k in "cd":
    print(f"({k}) knot radii {np.round(D[k]['rho'], 3)}: direction changes {D[k]['direction_changes']}, "
          f"deviation from piecewise linear {D[k]['linearity_defect']:.1e}")
print(f"(d) radius rate on segments 1 and 2: {D['d']['rate_span0']:.6f}, {D['d']['rate_span1']:.6f} (one arc)")
print(f"(a) the cubic's radius deviates from piecewise linear by {D['cubic']['linearity_defect']:.1%} of its size")
