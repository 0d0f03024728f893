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
# # 07 · A new segment family, through the whole path
#
# A family is declared by its curvature profile on a span, nothing more. This notebook takes one the
# package does not ship — the **sinusoidal transition** of railway design, whose curvature runs from κ_a
# to κ_b along t ∈ [0, 1] as
#
# $$\kappa(t) = \kappa_a + (\kappa_b - \kappa_a)\,\Bigl(t - \frac{\sin 2\pi t}{2\pi}\Bigr),$$
#
# (zero curvature *rate* at both ends of the span) — through every stage: the declaration, the derivation
# and its self-check, an exact curve of the family sampled and recovered, the generated C kernel and the
# compiled solve, verification at 50 digits and the interval certificate.

# %%
# %matplotlib inline
import dataclasses
import time

import numpy as np

import symspiral as ss

fam = ss.declare_family(curvature="a + (b - a)*(t - sin(2*pi*t)/(2*pi))", name="sine-transition")
fam.key, fam.end_values

# %% [markdown]
# The text goes through the same expression whitelist as constraints (it is parsed, never run). A profile
# naming anything but `t`, `a`, `b`, or a name of a built-in family, is refused with a message:

# %%
for bad in ({"curvature": "a + c*t"}, {"curvature": "__import__('os')"}, {"curvature": "a", "name": "clothoid"}):
    try:
        ss.declare_family(**bad)
    except ss.InputError as exc:
        print("refused:", exc)

# %% [markdown]
# ## The derivation, and its self-check
#
# sympy integrates the heading θ(t) − θ_a = L ∫κ dt in closed form. The chord ∫(cos θ, sin θ) has none, so it
# is left to Gauss–Legendre quadrature of the derived integrand (the method says so).

# %%
d = ss.derive(fam)
print("heading by:", d.heading_method, "| chord by:", d.method)
d.heading

# %% [markdown]
# A closed form is used only once it has been checked. It is compared with mpmath's 50-digit quadrature of
# the profile on 24 spans: both turning senses, the exact circle a = b and spans just off it, and opposite
# signs. It is also compared with its own double-precision value. The largest relative discrepancies:

# %%
d.derivation_checks

# %% [markdown]
# ## An exact curve of the family, sampled and recovered
#
# Build a curve of eight sinusoidal-transition spans from its curvature graph: knot curvatures and span
# lengths, integrated forward from a start point and tangent (`ss.from_radius_graph`), with an inflection
# in the middle. Then interpolate its nine knot points with the family and its two end tangents. The
# solution must give back the knot curvatures and lengths to rounding.

# %%
kappa = np.array([0.0, 0.35, 0.6, 0.2, -0.3, -0.5, -0.1, 0.25, 0.4])
ds = np.array([1.0, 1.2, 0.9, 1.1, 1.3, 0.8, 1.0, 1.2])
template = ss.interpolate(np.c_[np.arange(9.0), 0.1 * np.sin(np.arange(9.0))], kind="clothoid").radius_graph()
graph = dataclasses.replace(template, start=np.zeros(2), theta0=0.0, values=kappa, ds=ds,
                            families=(fam.key,) * 8, constraints=())
exact = ss.from_radius_graph(graph)

sp = ss.interpolate(exact.points, kind=fam.key, end_tangents=(exact.theta[0], exact.theta[-1]))
print(f"{sp.iterations} Newton iterations, residual {sp.residual:.1e}")
print(f"knot curvatures recovered to {np.max(np.abs(sp.kappa - kappa)):.1e}, "
      f"span lengths to {np.max(np.abs(sp.ds - ds)):.1e}")
assert np.max(np.abs(sp.kappa - kappa)) < 1e-12 and np.max(np.abs(sp.ds - ds)) < 1e-12

# %%
fig = sp.plot(title="sinusoidal-transition spline through an exact curve of the family")

# %% [markdown]
# Within each span the curvature follows the declared profile: zero slope at both knots, an S in between.
# Finite differences of the solved curve's positions confirm it:

# %%
s = np.linspace(0, sp.length, 4001)[1:-1]
h = 1e-4
p0, p1, p2 = sp.position(s - h), sp.position(s), sp.position(s + h)
d1, d2 = (p2 - p0) / (2 * h), (p2 - 2 * p1 + p0) / h**2
k_fd = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3
print(f"curvature from positions against the profile: {np.max(np.abs(k_fd - sp.curvature(s))):.1e}")

# %% [markdown]
# ## The generated C kernel and the compiled solve
#
# At first use the family's span kernel is generated from the derivation as C (the chord and its Jacobian by
# Gauss–Legendre inside the kernel), compiled with the whole-solve engine the built-in families use, and
# cached on disk under the declaration's fingerprint and the toolkit's version. A warm process needs
# neither sympy nor a compiler to solve with it. The generated integrand at one Gauss node (the heading
# and L(cos θ, sin θ) with their derivatives in a, b and L), which the engine's quadrature loop sums:

# %%
from symspiral.codegen.whole_solve import compiled_available, generate_kernels

print("compiled path:", compiled_available(fam.key))
src = generate_kernels(fam.key)
start = src.index("static inline void ws_node(")
print(src[start:start + 1200])

# %% [markdown]
# The compiled solve against the numpy path (the same equations, per-span kernels vectorized in numpy), on a
# 1,000-point curve, CPU time:

# %%
a = np.linspace(0.0, 6.0, 1000)
wave = np.c_[a, 0.6 * np.sin(a)]


def cpu(**kw):
    t0 = time.process_time()
    out = ss.interpolate(wave, kind=fam.key, **kw)
    return time.process_time() - t0, out


cpu()  # warm both paths up once
cpu(backend="numpy")
t_c, s_c = cpu()
t_np, s_np = cpu(backend="numpy")
print(f"compiled {1e3 * t_c:.1f} ms, numpy {1e3 * t_np:.1f} ms; "
      f"same spline to {np.max(np.abs(s_c.ds - s_np.ds) / s_np.ds):.1e} (relative, lengths)")

# %% [markdown]
# ## Verified at 50 digits, and certified
#
# `ss.verify` evaluates the spline's equations at the stored doubles in mpmath. Here the chord integrals are
# computed in Arb (`acb.integral`) at the working precision. The spline is verified when every equation's
# residual is within its rounding level. The certificate (Krawczyk, in Arb balls) proves that an exact
# solution exists next to the stored values and bounds how far away it is.

# %%
rep = ss.verify(sp, dps=50, certify=True)
print("verified:", rep.verified, "| certified:", rep.certified)
print(rep.message)
assert rep.verified and rep.certified

# %% [markdown]
# ## From the command line
#
# The same family is one option of `symspiral solve`. The spline file records the profile as text, so
# `symspiral verify` rebuilds the family from the file alone, through the same whitelist:

# %%
import pathlib
import subprocess
import sys
import tempfile

tmp = pathlib.Path(tempfile.mkdtemp())
np.savetxt(tmp / "pts.csv", exact.points, delimiter=",")
prof = "a + (b - a)*(t - sin(2*pi*t)/(2*pi))"
run = [sys.executable, "-m", "symspiral"]
out = subprocess.run(run + ["solve", str(tmp / "pts.csv"), "--curvature-profile", prof, "-o", str(tmp / "sp.json")],
                     capture_output=True, text=True)
print(out.returncode, out.stdout.strip()[:300], out.stderr.strip()[:300])
ver = subprocess.run(run + ["verify", str(tmp / "sp.json")], capture_output=True, text=True)
print(ver.returncode, ver.stdout.strip()[:600], ver.stderr.strip()[:300])
