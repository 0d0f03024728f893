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
# # 06 · Katayama, Yoshida, Saito: cubic PH curves and the logarithmic curvature graph
#
# A cubic Pythagorean-hodograph curve from three points P0, V, P3 (V where the end tangents meet).
# Its LCG — log|ρ| against log|ρ ds/dρ| — is fitted by a line; Fig. 3 shows three curves with slopes
# −2.98, 0.31 and 0.73.  The configurations were found by solving for V on a line parallel to the chord:

# %%
# %matplotlib inline
import numpy as np
import sympy as sp
from IPython.display import Markdown, display

import sys

sys.path.insert(0, "../paper_figures")  # the figures' code lives with the figure scripts
import figures  # noqa: E402
from symspiral.curves import ph  # noqa: E402

print(figures.POINT_SETS["katayama_fig3"]["note"])
res = figures.katayama_fig3(keep=True)
for k, v in res.data.items():
    print(f"({k}) target {v['target_slope']:+.2f}, fitted {v['fitted_slope']:+.6f}, pointwise slope in "
          f"[{v['slope_range'][0]:.3f}, {v['slope_range'][1]:.3f}]")

# %% [markdown]
# ## The closed-form slope and the 0.75 remark
#
# For a cubic PH curve the pointwise LCG slope has a closed form, derived by sympy:

# %%
g = ph.lcg_slope_expression()
g

# %% [markdown]
# It is 3/4 minus a square, so it never exceeds 0.75, and along the curve it obeys
# dg/dX = (3 − 4g)(1 − g)/2, an equation in g alone: the closer the slope is to 0.75 the less it changes,
# i.e. the straighter the LCG — the paper's remark that a cubic PH curve with LCG slope near 0.75 is close
# to a log-aesthetic curve.  Panel (c) shows it: its pointwise slope stays within a narrow band.

# %%
g_sym, rhs = ph.lcg_slope_derivative_in_slope()
print(f"d{g_sym}/dX =", rhs, " (zero at g = 3/4)")
widths = {k: v["slope_range"][1] - v["slope_range"][0] for k, v in res.data.items()}
print("spread of the pointwise slope per panel:", {k: round(w, 3) for k, w in widths.items()})

# %% [markdown]
# ## Table 1
#
# The paper's table of curves and LCG slopes, measured on each curve's own parametric form:

# %%
table = figures.katayama_table1()
display(Markdown(table.text))
