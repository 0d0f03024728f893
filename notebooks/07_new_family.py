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
# # 07 · Declaring a new segment family
#
# A family is declared by its curvature profile on a span, nothing more; sympy derives the heading, the
# chord (closed form when it finds one, Gauss–Legendre over the derived integrand otherwise), the residuals
# and the Jacobian, and the solver does not know which family it solves.  The log-aesthetic curves (LAC)
# generalize the log spiral: ρ^α linear in arclength, α = 1 the log spiral, α = −1 the clothoid, and α is
# the slope of their logarithmic curvature graph.  Here we declare one with α = 2 (the involute of a circle
# has that LCG slope) and solve Fig. 2's points with it.

# %%
# %matplotlib inline
import inspect

import numpy as np

import symspiral as ss
from symspiral import figures, lcg
from symspiral.families import lac

print(inspect.getsource(lac)[:1800])

# %% [markdown]
# The registry builds the family for a given α; its derivation is inspectable like the log spiral's:

# %%
fam = ss.get_family("lac", alpha=2.0)
d = ss.derive(fam)
print(fam.key, "| chord by", d.method)
d.radius

# %%
d.heading

# %% [markdown]
# Solve with it, and compare with the log-spiral spline on the same points and end tangents:

# %%
p = figures.points("kuroda_fig2")
lac2 = ss.interpolate(p, kind="lac", alpha=2.0)
logs = ss.interpolate(p)
print(f"LAC α=2: {lac2.iterations} iterations, residual {lac2.residual:.1e}, length {lac2.length:.4f}")
print(f"log spiral: {logs.iterations} iterations, length {logs.length:.4f}")
fig = lac2.plot(title="Fig. 2's points, log-aesthetic segments, α = 2")

# %% [markdown]
# Each segment's LCG is a straight line of slope α (within a span; the knots split the graph):

# %%
r = lcg.analyze(lac2)
print("fitted LCG slope:", round(r.fitted_slope, 4), "over", len(r.branches), "branches")
r.plot();
