"""The fixed-width band solves (``numeric/band_lu.h``) and the engine's not-a-knot layout in closed form:
the same numbers as the general band solve and the counting sort, to the bit; the thin paths' second
reading of an array of another dtype."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

import symspiral
from symspiral.codegen.whole_solve import compiled_available, compiled_solve
from symspiral.core import fast
from symspiral.numeric import band

needs_compiled = pytest.mark.skipif(not compiled_available()[0], reason="no compiled whole solve here")


@pytest.fixture(scope="module")
def lib():
    from symspiral.numeric.cbuild import CompilerNotFound, compile_library

    try:
        return ctypes.CDLL(str(compile_library(band._band_c(), stem="symspiral_band_solve")))
    except (CompilerNotFound, OSError):
        pytest.skip("no C compiler")


def _call(lib, name, args, ab, y):
    f = getattr(lib, name)
    f.restype = ctypes.c_int
    f.argtypes = [ctypes.c_int64] * len(args) + [ctypes.c_void_p, ctypes.c_void_p]
    return f(*args, ab.ctypes.data, y.ctypes.data)


def _stored(A, kl, ku):
    """A in dgbsv storage for (kl, ku): column j at ab[j], A(i, j) at ab[j, kl + ku + i - j]."""
    n = len(A)
    ab = np.zeros((n, 2 * kl + ku + 1))
    for j in range(n):
        for i in range(n):
            if A[i, j] != 0.0:
                assert -(kl + ku) <= i - j <= kl, (i, j)
                ab[j, kl + ku + i - j] = A[i, j]
    return ab


def _nak_like(rng, n, kl):
    """A random matrix of the shape symspiral_band_fixed takes: row i's columns from i - kl to
    max(i, kl) + 3 (its first kl rows reach further right, as span 0's first row does)."""
    A = np.zeros((n, n))
    for i in range(n):
        lo, hi = max(0, i - kl), min(n - 1, max(i, kl) + 3)
        cols = np.arange(lo, hi + 1)
        A[i, cols] = rng.normal(size=len(cols)) * (rng.uniform(size=len(cols)) < 0.8)
        A[i, i] += rng.normal()  # pivots both on and below the diagonal
    return A


@pytest.mark.parametrize("kl, fixed", [(3, "symspiral_band_solve33"), (4, "symspiral_band_solve43")])
@pytest.mark.parametrize("n", [5, 8, 9, 40, 301])
def test_fixed_band_solve_is_the_general_one_to_the_bit(lib, kl, fixed, n):
    rng = np.random.default_rng(100 * kl + n)
    A = _nak_like(rng, n, kl)
    rhs = rng.normal(size=n)
    # the general solve needs the true upper band width: kl + 3 for the first rows reaching max(i, kl) + 3
    general = rhs.copy()
    assert _call(lib, "symspiral_band_solve", (n, kl, kl + 3), _stored(A, kl, kl + 3), general) == 0
    y = rhs.copy()
    assert _call(lib, fixed, (n,), _stored(A, kl, 3), y) == 0
    assert np.array_equal(y.view(np.uint64), general.view(np.uint64))  # the same operations on the nonzeros
    x = np.linalg.solve(A, rhs)  # and the solution (independent truth: LAPACK's dense LU)
    np.testing.assert_allclose(y, x, rtol=0, atol=1e-12 * np.linalg.cond(A) * np.abs(x).max())


@pytest.mark.parametrize("n", [6, 40, 301])
def test_kept_factors_solve_another_right_hand_side_to_the_bit(lib, n):
    rng = np.random.default_rng(n)
    A = _nak_like(rng, n, 4)
    r1, r2 = rng.normal(size=n), rng.normal(size=n)
    ab, piv, y1 = _stored(A, 4, 3), np.zeros(n, np.uint8), r1.copy()
    f = lib.symspiral_band_factor43
    f.restype, f.argtypes = ctypes.c_int, [ctypes.c_int64] + [ctypes.c_void_p] * 3
    assert f(n, ab.ctypes.data, y1.ctypes.data, piv.ctypes.data) == 0
    assert piv.max() <= 4 and piv.any()  # rows were swapped
    y2 = r2.copy()
    g = lib.symspiral_band_resolve43
    g.restype, g.argtypes = None, [ctypes.c_int64] + [ctypes.c_void_p] * 3
    g(n, ab.ctypes.data, piv.ctypes.data, y2.ctypes.data)
    fresh = r2.copy()
    assert _call(lib, "symspiral_band_solve43", (n,), _stored(A, 4, 3), fresh) == 0
    assert np.array_equal(y2.view(np.uint64), fresh.view(np.uint64))
    assert np.array_equal(y1.view(np.uint64), _solved(lib, A, r1).view(np.uint64))


def _solved(lib, A, rhs):
    y = rhs.copy()
    assert _call(lib, "symspiral_band_solve43", (len(A),), _stored(A, 4, 3), y) == 0
    return y


@needs_compiled
def test_chord_steps_of_the_finish():
    """The rounding-level finish of a not-a-knot log-spiral spline solves its step with the last Newton
    step's band factors (rows below 1e-10, factors taken below 1e-2): no LU; and the spline verifies
    (symspiral.verify at 50 digits: every row at its rounding level)."""
    from symspiral.codegen.whole_solve import _module_or_reason

    a = np.linspace(0.0, 40 * np.pi, 300)
    p = np.c_[np.cos(a), np.sin(a)] * np.exp(0.01 * a)[:, None]
    mod = _module_or_reason("logspiral")[0]
    mod._phase_times(False)
    sp = symspiral.interpolate(p)
    assert mod._resolves() >= 1
    assert sp.converged and symspiral.verify(sp).verified


def test_fixed_band_solve_reports_a_zero_pivot(lib):
    n = 12
    A = _nak_like(np.random.default_rng(1), n, 4)
    A[:, 5] = 0.0  # a zero column: no pivot at step 5
    y = np.ones(n)
    assert _call(lib, "symspiral_band_solve43", (n,), _stored(A, 4, 3), y) == 6


def _spiral(n, b=0.15, turns=1.5, scale=1.0):
    a = np.linspace(0.0, turns * 2 * np.pi, n)
    return np.c_[np.cos(a), np.sin(a)] * np.exp(b * a)[:, None] * scale


@needs_compiled
@pytest.mark.parametrize("npts", [4, 5, 10, 57, 1000])
def test_not_a_knot_rows_in_closed_form_are_the_counting_sorts(npts):
    """merge=[0, n - 2] takes the closed-form layout (and the 4/3 solve); the same merges listed the other
    way round take the counting sort (the engine recognises only the first order): the same band, the
    same unknowns to the bit."""
    p = _spiral(npts, b=0.1 + npts % 7 * 0.03, turns=1.5 if npts > 5 else 0.6)
    n = npts - 1
    a = compiled_solve(p, end_tangents="free", merge=[0, n - 2])
    b = compiled_solve(p, end_tangents="free", merge=[n - 2, 0])
    assert a.converged and b.converged
    assert np.array_equal(a.u.view(np.uint64), b.u.view(np.uint64))
    assert a.iterations == b.iterations and a.history == b.history


@needs_compiled
def test_thin_paths_read_other_dtypes_once_more():
    """An array the compiled entry cannot read as it is (big-endian, float32, integers) is read as floats
    and solved again (core.fast._thin_again): the spline of the float64 array."""
    p = _spiral(12, scale=40.0).round(3)
    ref = symspiral.interpolate(p)
    for q in (p.astype(">f8"), p.astype(np.float32).astype(float).astype(">f8")):
        sp, _ = fast.interpolate_thin(q, "auto", 1e-12, 50)
        want = symspiral.interpolate(np.asarray(q, float))
        assert np.array_equal(sp.rho, want.rho) and np.array_equal(sp.theta, want.theta)
    sp, _ = fast.interpolate_thin(p.astype(">f8"), "auto", 1e-12, 50)
    assert np.array_equal(sp.ds, ref.ds)
    a = np.linspace(0, 2 * np.pi, 9)[:-1]
    c = np.c_[30 * np.cos(a), 20 * np.sin(a)].round()
    for kind in ("logspiral", "clothoid"):
        want = symspiral.interpolate(c, closed=True, kind=kind)
        for q in (c.astype(np.int64), c.astype(">f8")):
            got = fast.interpolate_thin_closed(q, kind, "auto", 1e-12, 50)
            assert got is not None
            assert np.array_equal(got[0].rho, want.rho) and np.array_equal(got[0].ds, want.ds)
