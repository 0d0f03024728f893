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
# # 10 · Design by the radius graph and the evolute, and the editors
#
# Kuroda et al. close (sec. 7) with their next step: designing a curve by its radius-of-curvature graph and
# by its evolute.  `Spline.radius_graph()` is all a spline is made of (start point and tangent, knot
# arclengths, knot radii); `with_radius` / `with_length` edit one knot of it with both ends held, moving
# everything else by minimum-norm Newton steps (eq. 13 with the Moore–Penrose inverse).  `ss.from_evolute`
# unwinds the curve from its evolute through the evolute's cusps.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np

import symspiral as ss

fig3 = ss.examples.points("kuroda_fig3")  # Fig. 3's points: an arc of an ellipse past both vertices
sp = ss.interpolate(fig3)
g = sp.radius_graph()
print("knot arclengths", np.round(g.s, 3))
print("knot radii     ", np.round(g.rho, 3))

# %% [markdown]
# The maximum radius at point 3 raised by 20 %, the ends held, and the same edit integrated forward from the start:

# %%
held = sp.with_radius(3, 1.2 * sp.rho[3])
free = sp.with_radius(3, 1.2 * sp.rho[3], hold="start")
print("end point moved (held):", np.hypot(*(held.points[-1] - sp.points[-1])),
      " (forward):", round(float(np.hypot(*(free.points[-1] - sp.points[-1]))), 3))
print("verified:", ss.verify(held).verified, ss.verify(free).verified)

fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
for c, lab in ((sp, "original"), (held, "with_radius, ends held"), (free, "with_radius, hold='start'")):
    s, q = c.sample(32)
    a.plot(q[:, 0], q[:, 1], label=lab)
    b.plot(s, c.radius(s), label=lab)
a.plot(*sp.points.T, "o", mfc="w", color="k")
a.set_aspect("equal")
a.legend(fontsize=8)
b.set_xlabel("s")
b.set_ylabel("ρ")
plt.show()

# %% [markdown]
# From the evolute back to the curve: the evolute has two cusps (the radius extrema), and unwinding a string of
# the first radius from its start gives the spline again, to rounding.

# %%
E = sp.evolute()
back = ss.from_evolute(E, sp.rho[0])
print([x.kind for x in E.singularities], "largest difference:", float(np.abs(back.points - sp.points).max()))

# moving one knot of the evolute (its branch between cusps re-solved, its ends held) gives a new curve whose
# evolute is exactly the edited one; it is an exact involute, not a log-spiral spline, and .approximate() makes one
from symspiral.curves.design import edit_evolute

j = next(k for k in (4, 5, 2, 1) if k not in {x.knot for x in E.singularities})
E2 = edit_evolute(E, j, E.points[j] + [0.05, 0.05])
C = ss.from_evolute(E2, sp.rho[0])
sig = np.linspace(0, E2.length, 400)
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(*sp.sample(32)[1].T, label="curve")
ax.plot(*E.sample(32)[1].T, lw=0.8, label="its evolute")
ax.plot(*C.position(sig).T, "--", label="involute of the edited evolute")
ax.plot(*E2.sample(32)[1].T, "--", lw=0.8, label="edited evolute")
ax.set_aspect("equal")
ax.legend(fontsize=8)
plt.show()

# %% [markdown]
# Through a corner: a circular arc of the curve is one point of its evolute, where the evolute's heading turns.
# Unwinding turns the string about that point, so an edited evolute with a corner gives a curve with an arc
# about it (a `CorneredInvolute`); `start=` keeps the string on the original curve's side.

# %%
from symspiral.curves.design import RadiusGraph, from_radius_graph

arc = from_radius_graph(RadiusGraph(start=np.zeros(2), theta0=0.1, ds=np.array([1.0, 1.0, 1.2, 0.9, 0.8]),
                                    values=np.array([2.0, 2.5, 3.0, 3.0, 2.7, 2.5]), kinds=("rho",) * 6,
                                    multiplicity=(1,) * 6, families=("logspiral",) * 5))
Ea = arc.evolute()
print([x.kind for x in Ea.singularities], "back:", float(np.abs(ss.from_evolute(Ea, arc.rho[0]).points - arc.points).max()))
Ca = ss.from_evolute(edit_evolute(Ea, 1, Ea.points[1] + [0.03, -0.02]), arc.rho[0], start=arc.points[0])
print(type(Ca).__name__, "arc radius", round(Ca.arcs[0][2], 4), "about", np.round(Ca.arcs[0][1], 4))

# %% [markdown]
# ## The editors (browser widgets)
#
# In JupyterLab, Notebook 7 or VS Code the editors draw in the browser (SVG); the kernel only solves.  Drag the
# points; in the spline editor drag a knot of the radius graph up or down (`with_radius`), a span boundary
# sideways (`with_length`) or a knot of the evolute (`from_evolute`).  Their state is in traitlets, so a script
# drives them as the mouse does:

# %%
from symspiral.editors import PHCubicWidget, PHQuinticWidget, SplineWidget

ph = PHCubicWidget((0, 0), (0.4, -0.5), (1, 0))
ph.set_points(V=(0.4, -0.8))
print(ph.status, "| LCG slope", round(ph.scene["slope"], 4))
ph

# %%
ed = SplineWidget(fig3)
ed.drag_radius(3, 1.1 * ed.spline.rho[3])
print(ed.status, ed.error or "")
ed

# %%
pq = PHQuinticWidget((0, 0), (1, 0), (1, 1), (1, -1))
pq
