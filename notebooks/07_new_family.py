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
# and the Jacobian, and the solver does not know which family it solves.
#
# As an example, declare from scratch a span whose **squared** radius is linear in arclength,
# ρ(t)² = ρ_a² + t(ρ_b² − ρ_a²).  That is the log-aesthetic curve of LCG slope α = 2 (the slope of the
# involute of a circle, Table 1), so the result can be checked against the built-in `kind="lac", alpha=2`.

# %%
# %matplotlib inline
import numpy as np
import sympy as sp

import symspiral as ss
from symspiral.curves import lcg


def radius(t, a, b):
    """ρ(t) on the span: ρ² linear in arclength (a, b the end radii, positive)."""
    return sp.sqrt(a**2 + t * (b**2 - a**2))


fam = ss.register_family(ss.Family(
    name="rho2_linear", radius=radius, chord_method="quadrature", positive_only=True,
    description="radius squared linear in arclength (LAC, alpha = 2)"))
d = ss.derive(fam)
print(fam.key, "| chord by", d.method)
d.radius

# %% [markdown]
# The heading θ(t) − θ_a = L ∫ dt/ρ, derived by sympy (no closed form was declared).  Its general branch
# is 0/0 on the circle (ρ_a = ρ_b); the built-in family declares a stable form through `powm1_x` instead
# (a declared form is checked against this derivation, never trusted):

# %%
sp.simplify(d.heading)

# %% [markdown]
# Solve Fig. 2's points with it, and with the built-in log-aesthetic family of the same slope:

# %%
p = ss.examples.points("kuroda_fig2")
mine = ss.interpolate(p, kind="rho2_linear")
builtin = ss.interpolate(p, kind="lac", alpha=2.0)
logspiral = ss.interpolate(p)
print(f"declared here : {mine.iterations} iterations, residual {mine.residual:.1e}, length {mine.length:.6f}")
print(f"built-in LAC 2: {builtin.iterations} iterations, length {builtin.length:.6f}, "
      f"knot radii agree to {np.max(np.abs(mine.rho - builtin.rho)):.1e}")
print(f"log spiral    : length {logspiral.length:.6f}")
fig = mine.plot(title="Fig. 2's points, ρ² linear in arclength")

# %% [markdown]
# Each segment's logarithmic curvature graph is a straight line of slope 2 (the knots split the graph into
# branches; one slope is fitted to all of them):

# %%
r = lcg.analyze(mine)
print("fitted LCG slope:", round(r.fitted_slope, 6), "over", len(r.branches), "branches")
r.plot();
