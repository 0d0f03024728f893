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
import matplotlib.pyplot as plt
from IPython.display import Markdown, display

from symspiral import figures

res = figures.timing(repeats=10)
display(Markdown(res.text))

# %%
fig, ax = plt.subplots(figsize=(5, 3))
for form in ("full", "reduced"):
    ax.plot(res.data["ours"][form]["digits"], "o-", label=form)
ax.axhline(5, color="0.7", lw=0.7)
ax.axhline(6, color="0.7", lw=0.7)
ax.set_xlabel("Newton iteration")
ax.set_ylabel("correct digits")
ax.legend()
plt.show()
