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
# # 00 · The log-spiral segment, derived
#
# Kuroda, Kuragano and Kubo (1998) declare a span by its radius of curvature, linear in arclength:
# $\rho(t) = \rho_a + t(\rho_b - \rho_a)$, $t = (s - s_i)/\Delta s_i$.  Everything else — the heading
# (eq. 6), the chord (eqs. 7–8), the span residuals (eqs. 9–10) and their Jacobian — is derived by sympy
# from that one line (`symspiral.derive`).  Here we look at the derivation, at the generated kernels,
# and check it against the paper's printed equations.

# %%
import importlib.util

import numpy as np
import sympy as sp
from IPython.display import Math, display

import symspiral as ss
from symspiral.symbolic.functions import plain

d = ss.derive("logspiral")
S = d.symbols
d.radius

# %% [markdown]
# The heading $\theta(t) - \theta_a = L \int_0^t dt/\rho$.  It is kept in terms of `logdiv(a, b)` =
# $\log(b/a)/(b-a)$, which stays finite on the circle ($b \to a$); `plain` spells it out.

# %%
display(Math(r"\theta(t) - \theta_a = " + sp.latex(d.heading)))
display(Math(r"\theta(t) - \theta_a = " + sp.latex(plain(d.heading))))

# %% [markdown]
# The chord on the canonical span (start at the origin, heading 0), the three residuals
# (chord − Δp, heading − θ_b) and their Jacobian with respect to $(\rho_a, \rho_b, L, \theta_a, \theta_b)$:

# %%
tex = d.latex()
display(Math(r"z_x = " + tex["chord_x"]))
display(Math(r"z_y = " + tex["chord_y"]))
display(Math(r"f_\theta = " + tex["residual_2"]))
print("Jacobian shape:", d.jacobian.shape, "  unknowns:", d.unknowns)

# %% [markdown]
# (`d.verify()` checks the declared closed forms against sympy's own integrals and mpmath quadrature at
# 30 digits; it takes some twenty seconds, so it is left to the test suite.)
#
# ## Check against the paper
#
# Eq. (6): $\theta = \theta_i + \frac{\Delta s}{\Delta\rho}\log\left(1 + \frac{\Delta\rho}{\rho_a}t\right)$.
# Eqs. (7)–(8): $r - p_i = \rho_a\frac{\Delta s}{\Delta s^2 + \Delta\rho^2}\{g(\theta) - g(\theta_i)\}$ with
# $g(\theta) = e^{\Delta\rho(\theta - \theta_i)/\Delta s}(\Delta\rho\cos\theta + \Delta s\sin\theta,\ \Delta\rho\sin\theta - \Delta s\cos\theta)$.
# Eq. (10): $\Delta s \log(\rho_b/\rho_a) - \Delta\theta\,\Delta\rho = 0$ is our third residual times Δρ.

# %%
t, a, b, L, tha = S["t"], S["a"], S["b"], S["L"], S["theta_a"]
eq6 = L / (b - a) * sp.log(1 + (b - a) / a * t)
print("d/dt of the derived heading − L/ρ(t):", sp.simplify(sp.diff(plain(d.heading), t) - L / d.radius),
      "; at t = 0:", plain(d.heading).subs(t, 0))


def g(theta):
    dr = b - a
    return sp.exp(dr * (theta - tha) / L) * sp.Matrix([dr * sp.cos(theta) + L * sp.sin(theta),
                                                        dr * sp.sin(theta) - L * sp.cos(theta)])


theta_t = tha + eq6
eq7 = a * L / (L**2 + (b - a) ** 2) * (g(theta_t) - g(tha))
rot = sp.Matrix([[sp.cos(tha), -sp.sin(tha)], [sp.sin(tha), sp.cos(tha)]])
ours = rot * sp.Matrix(plain(sp.Matrix(d.chord)))
rng = np.random.default_rng(0)
worst = 0.0
for _ in range(5):
    vals = {a: rng.uniform(1, 3), b: rng.uniform(3, 6), L: rng.uniform(0.5, 2), tha: rng.uniform(-1, 1),
            t: rng.uniform(0, 1)}
    worst = max(worst, float(max(abs(sp.N((eq7 - ours)[k].subs(vals), 30)) for k in range(2))),
                float(abs(sp.N((eq6 - plain(d.heading)).subs(vals), 30))))
print("eq. (6) − derived heading and eqs. (7)-(8) − derived chord, worst of 5 random spans:", worst)
f10 = L * sp.log(b / a) - (S["theta_b"] - tha) * (b - a)
print("eq. (10) − Δρ · residual 3:", sp.simplify(sp.expand_log(f10 - (b - a) * plain(d.residuals[2]), force=True)))

# %% [markdown]
# ## Generated kernels
#
# The residuals and Jacobian become one numpy function with common subexpressions (sympy `lambdify`),
# vectorized over all spans:

# %%
from symspiral.codegen.kernels import family_kernels

kern = family_kernels("logspiral")
bundle = getattr(kern, "_span", None) or kern.span
print("\n".join(bundle.source.splitlines()[:40]))
print("...", len(bundle.source.splitlines()), "lines")

# %% [markdown]
# And, where the C back end is installed (`symspiral.codegen.c_backend`), the same expressions through
# sympy's C99 printer (the function only; a prelude of stable special functions precedes it):

# %%
if importlib.util.find_spec("symspiral.codegen.c_backend") is not None:
    from symspiral.codegen import c_backend
    from symspiral.codegen.bundle import flatten_outputs
    from symspiral.codegen.kernels import span_outputs

    args, outputs = span_outputs(d)
    flat = flatten_outputs(outputs)[0]
    code = c_backend.generate_c(args, flat, name="logspiral_span").code
    body = code[code.index("void logspiral_span"):].splitlines()
    print("\n".join(body[:40]))
    print("...", len(body), "lines")
else:
    print("symspiral.codegen.c_backend is not available: numpy kernels only")
