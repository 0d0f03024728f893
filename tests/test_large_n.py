"""The compiled engine's large-n shortcuts give the splines of the plain loops.

The cubic start's tangent angles are the unwrapped angles of the cubic's derivative sampled 16 times per
span; the engine samples a span only where its derivative may leave a half-plane (``ws_span_side``), and
the band and the rounding ratio of the closed-form layouts are built without index arrays.  Independent
truth: the cubic interpolant of :mod:`symspiral.numeric` (scipy's ``CubicSpline`` and ``np.unwrap``), the
general path's solve, and :func:`symspiral.verify`.
"""

from __future__ import annotations

import numpy as np
import pytest

import symspiral as ss
from symspiral.codegen.whole_solve import compiled_available, compiled_solve
from symspiral.core.start import cubic_interpolant

pytestmark = pytest.mark.skipif(not compiled_available()[0], reason="no C compiler: the compiled solve is not built")


def _spiral(n, turns, k):
    a = np.linspace(0.0, 2 * np.pi * turns, n)
    return np.c_[np.cos(a), np.sin(a)] * np.exp(k * a)[:, None]


@pytest.mark.parametrize("n, turns, k", [(41, 5, 0.05), (300, 20, 0.01), (17, 2, 0.2), (2000, 3, 0.1)])
def test_start_angles_are_the_sampled_cubic_unwrapped(n, turns, k):
    """Spans turning 45° to 0.5° each: some cross the derivative's branch cut (the negative x-axis), where
    the unwrap must add a turn, most lie in one half-plane and are not sampled.  A wrong shortcut shows as a
    whole turn (2 pi) at some knot; the angles agree with numpy's to rounding (1e-13 per turn)."""
    p = _spiral(n, turns, k)
    r = compiled_solve(p, end_tangents="cubic", maxiter=0)  # maxiter 0: the start, unsolved
    assert r.status == "iteration cap"
    cub = cubic_interpolant(p, end_tangents=None)
    th = cub.tangent_angles(cub.u)
    assert th[-1] - th[0] == pytest.approx(2 * np.pi * turns, abs=0.5)  # the data's turning, unwrapped
    np.testing.assert_allclose(r.theta, th, rtol=0, atol=1e-13 * turns)


@pytest.mark.parametrize("end_tangents", ["not-a-knot", "cubic"])
def test_open_solve_against_the_general_path(end_tangents):
    """300 points (more than one run of the band's zeroing, 256 spans, and a partial one)."""
    p = _spiral(300, 4, 0.05)
    kw = {} if end_tangents == "not-a-knot" else {"end_tangents": end_tangents}
    fast = ss.interpolate(p, **kw)
    general = ss.interpolate(p, backend="numpy", **kw)
    np.testing.assert_allclose(fast.rho, general.rho, rtol=1e-10)
    np.testing.assert_allclose(fast.theta, general.theta, rtol=0, atol=1e-10)
    np.testing.assert_allclose(fast.ds, general.ds, rtol=1e-10)


@pytest.mark.parametrize("kind", ["logspiral", "clothoid"])
def test_closed_solve_against_the_general_path(kind):
    """A closed contour of 260 points (the zeroed runs end before point n's span, which the general loop
    writes with the seam's rows)."""
    a = 2 * np.pi * np.arange(260) / 260
    p = np.c_[3 * np.cos(a), 2 * np.sin(a)]
    fast = ss.interpolate(p, closed=True, kind=kind)
    general = ss.interpolate(p, closed=True, kind=kind, backend="numpy")
    knots = [sp.kappa if sp.kappa is not None else 1.0 / np.asarray(sp.rho) for sp in (fast, general)]
    np.testing.assert_allclose(knots[0], knots[1], rtol=1e-9)
    np.testing.assert_allclose(fast.theta, general.theta, rtol=0, atol=1e-10)
    np.testing.assert_allclose(fast.ds, general.ds, rtol=1e-10)


@pytest.mark.parametrize("n", [3, 4, 7, 300])
def test_default_end_merge_records_are_the_resolved_rows(n):
    """The thin path's merge records (single knots' Layout.k given to its cache) as the constraint
    module resolves them on a plain Layout."""
    from symspiral.core.constraints import Layout, Merge, resolve, row_to_dict
    from symspiral.core.fast import _merge_records

    ref = tuple(row_to_dict(r) for r in resolve([Merge(0), Merge(n - 2)], Layout((1,) * (n + 1))))
    assert _merge_records(n) == ref
