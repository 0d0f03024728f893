"""The compiled clothoid solve's second start: the minimal G1 clothoids (Bertolazzi–Frego), the general path's.

Where Newton from the cubic's start does not converge (rough data: random walks), the engine solves
again from the minimal G1 Hermite clothoids through the cubic's tangents (``ws_g1_start``), as
:func:`symspiral.core.start.clothoid_g1_start` starts the general path.  Independent truth: the
general path's own solve (``backend="numpy"``: numpy kernels, scipy's band LU, the numpy G1 fit) and
the verdict in mpmath.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import symspiral as ss
from symspiral.codegen.whole_solve import compiled_available
from symspiral.core.fast import interpolate_compiled
from symspiral.errors import ConvergenceError

pytestmark = pytest.mark.skipif(not compiled_available("clothoid")[0], reason="no compiled clothoid solve here")


def _walk(seed, n):
    return np.cumsum(np.random.default_rng(seed).normal(size=(n, 2)), 0)


def test_rough_walks_are_solved_compiled_and_agree_with_the_general_path():
    """10-point random walks, the default not-a-knot ends (merged end spans): 32 of 100 seeds converge
    compiled (5 from the cubic's start alone); where the general path converges with the same ends, the
    curves agree."""
    solved, agree, compared = 0, 0, 0
    for s in range(30):
        p = _walk(s, 10)
        sp, _ = interpolate_compiled(p, {"kind": "clothoid"}, 1e-12, 50)
        if sp is None:
            continue
        solved += 1
        assert ss.verify(sp).verified
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                g = ss.interpolate(p, kind="clothoid", backend="numpy")
            except ConvergenceError:
                continue
        if [c["kind"] for c in g.constraints] != [c["kind"] for c in sp.constraints]:
            continue  # the general path fell back to other ends
        compared += 1
        scale = float(np.abs(sp.ds).max())
        if np.abs(g.theta - sp.theta).max() <= 1e-8 and np.abs(g.ds - sp.ds).max() <= 1e-8 * scale:
            agree += 1
    assert solved >= 8, solved  # 11 of these 30 (the cubic's start alone: 2)
    assert compared >= 6 and agree >= compared - 1, (agree, compared)  # another branch: loops (interpolate's check)


def test_the_retry_keeps_given_end_tangents():
    """Rough walks with given end tangents (the cubic's, as numbers): solved compiled from the G1 start
    (18 of 20; 9 from the cubic's start alone), the end tangents held on the branch nearest the start."""
    hits = 0
    for s in range(20):
        p = _walk(s, 10)
        th = ss.cubic_interpolant(p).tangent_angles()
        sp, _ = interpolate_compiled(p, {"kind": "clothoid", "end_tangents": (float(th[0]), float(th[-1]))}, 1e-12, 50)
        if sp is None:
            continue
        hits += 1
        for i in (0, -1):
            d = sp.theta[i] - th[i]
            assert abs(d - 2 * np.pi * round(d / (2 * np.pi))) <= 1e-12
        assert ss.verify(sp).verified
    assert hits >= 14, hits
