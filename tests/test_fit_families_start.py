"""The clothoid fit a radius family's fit runs on inflecting data (``fairer_on_clothoid_knots``) starts
from compiled kernels: the clothoid's numpy kernels (a sympy derivation on first use) are not made."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CHILD = r"""
import json, sys
import numpy as np
sys.path.insert(0, {tests!r})
import symspiral as ss
import symspiral.core.fit_families as F
from test_fit_heldout import brute_distance, held_out
rng = np.random.default_rng(12)
q, closed, _ = held_out(rng, "sine", 300)
sig = 1e-3 * float(np.hypot(*np.ptp(q, axis=0)))
q = q + rng.normal(0, sig, q.shape)
tol = 3 * sig
seen = []
inner = F.ClothoidKnots.__init__  # (the clothoid fit fairer_on_clothoid_knots takes its knots from)
def spy(self, q, tol, key, end_tangents, backend, fit):
    def fit_spy(*a, **k):
        out = fit(*a, **k)
        seen.append((k.get("kind"), "symspiral.codegen.lambdify_backend" in sys.modules,
                     out.max_distance / tol, brute_distance(out.spline, q)[0] / tol))
        return out
    inner(self, q, tol, key, end_tangents, backend, fit_spy)
F.ClothoidKnots.__init__ = spy
res = ss.fit(q, tol, kind="lac:2")
print(json.dumps({{"seen": seen, "max": res.max_distance / tol, "brute": brute_distance(res.spline, q)[0] / tol,
                  "numpy_kernels": "symspiral.codegen.lambdify_backend" in sys.modules}}))
"""


def test_inner_clothoid_fit_is_compiled_and_within_tol():
    import pytest

    from symspiral.numeric.cbuild import find_compiler

    if find_compiler() is None:
        pytest.skip("no C compiler: every fit uses the numpy kernels")
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    out = subprocess.run([sys.executable, "-c", CHILD.format(tests=str(ROOT / "tests"))], env=env, cwd=str(ROOT),
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["seen"] and r["seen"][0][0] == "clothoid", r  # the inflecting sine reaches the clothoid fit
    kind, loaded, reported, brute = r["seen"][0]
    assert not loaded and not r["numpy_kernels"], r  # no numpy kernels derived for it, nor for the lac fit
    assert reported <= 1.0 and brute <= 1.0 + 1e-6, r  # the compiled start's clothoid fit is within tol
    assert r["max"] <= 1.0 and r["brute"] <= 1.0 + 1e-6, r


def test_closed_growth_subset_solved_once_and_equal_to_the_cubic_ends():
    """A closed ``lac:2`` growth subset (the growth interpolates ``closed=True``): the cubic's end tangents give
    the same spline as the default where it solves, to the bit (one problem: SplineOptions.ends_are_cubic); one
    compiled solve where it fails (interpolate does not retry it under the cubic's ends, the same solve again)."""
    import numpy as np
    import pytest

    import symspiral as ss
    import symspiral.core.fast as fast
    from symspiral.core.fit_grow import _even
    from symspiral.core.problem import Frame
    from symspiral.errors import ConvergenceError, InputError

    sys.path.insert(0, str(ROOT / "tests"))
    from test_fit_heldout import held_out

    rng = np.random.default_rng(1)
    q, _, _ = held_out(rng, "superellipse", 600)
    q = q + rng.normal(0, 1e-3 * float(np.hypot(*np.ptp(q, axis=0))), q.shape)
    qf = Frame.of(q).to_frame(q)
    z = qf[_even(len(qf), 8, True)]
    a = ss.interpolate(z, kind="lac:2", closed=True)
    b = ss.interpolate(z, kind="lac:2", closed=True, end_tangents="cubic")
    assert np.array_equal(a.rho, b.rho) and np.array_equal(a.ds, b.ds) and np.array_equal(a.theta, b.theta)
    calls = []
    inner = fast._closed_compiled

    def counted(*args):
        calls.append(len(args[0]))
        return inner(*args)

    fast._closed_compiled = counted
    try:
        with pytest.raises((ConvergenceError, InputError)):  # a flat side's knot: its radius heads for a pole
            ss.interpolate(qf[_even(len(qf), 16, True)], kind="lac:2", closed=True)
    finally:
        fast._closed_compiled = inner
    assert calls == [16], calls
