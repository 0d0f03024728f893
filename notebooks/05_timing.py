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
# # 05 · Full against reduced formulation
#
# Sec. 3.1 of the paper: eliminating θ_1 … θ_n through eq. (10) leaves fewer unknowns, but "the remaining
# equations become complicated and nonlinear, and solving takes longer".  On the Fig. 2 points the paper
# measured, in Mathematica at 16 digits on a 40 MHz SPARC: full, 5 iterations to 5 digits, 7 s; reduced,
# 7 iterations to 6 digits, 64.2 s — about 9 times slower.  Here: `interpolate(..., formulation="full")`
# (eq. 11, sparse Jacobian) against `formulation="reduced"` (θ eliminated, dense), counting Newton steps until
# the iterate has 5 and 6 correct significant digits.

# %%
# %matplotlib inline
import time

import matplotlib.pyplot as plt
import numpy as np

import symspiral as ss

p = ss.examples.points("kuroda_fig2")


def digits(iterates):
    """Correct significant digits of each iterate against the last: −log10(max|u_k − u*| / max|u*|)."""
    u_star = iterates[-1]
    err = [np.max(np.abs(u - u_star)) / np.max(np.abs(u_star)) for u in iterates]
    return [16.0 if e <= 1e-16 else min(16.0, -np.log10(e)) for e in err]


rows = {}
for form in ("full", "reduced"):
    its = []  # the Newton iterate after each step, through interpolate's callback
    sp = ss.interpolate(p, formulation=form, end_tangents="cubic", callback=lambda k, u, r: its.append(np.array(u, float)))
    dig = digits(its)
    times = []
    for _ in range(10):
        t0 = time.perf_counter()
        ss.interpolate(p, formulation=form, end_tangents="cubic")
        times.append(time.perf_counter() - t0)
    rows[form] = dict(unknowns=len(its[0]), digits=dig, seconds=float(np.median(times)),
                      to5=next(k for k, d in enumerate(dig) if d >= 5), to6=next(k for k, d in enumerate(dig) if d >= 6))
    print(f"{form:8s}: {rows[form]['unknowns']:2d} unknowns, 5 digits after {rows[form]['to5']} iterations, "
          f"6 after {rows[form]['to6']}, {sp.iterations} to 1e-12; {1e3 * rows[form]['seconds']:.1f} ms per solve")

# %%
fig, ax = plt.subplots(figsize=(5, 3))
for form in ("full", "reduced"):
    ax.plot(rows[form]["digits"], "o-", label=form)
ax.axhline(5, color="0.7", lw=0.7)
ax.axhline(6, color="0.7", lw=0.7)
ax.set_xlabel("Newton iteration")
ax.set_ylabel("correct digits")
ax.legend()
plt.show()

# %% [markdown]
# Both converge quadratically; the two systems have the same solution (θ eliminated is still there):

# %%
full = ss.interpolate(p, end_tangents="cubic")
reduced = ss.interpolate(p, formulation="reduced", end_tangents="cubic")
print("largest difference in the radii:", np.max(np.abs(full.rho - reduced.rho)))
assert np.allclose(full.rho, reduced.rho, rtol=1e-9)
assert rows["reduced"]["unknowns"] < rows["full"]["unknowns"]
