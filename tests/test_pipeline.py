"""The solver pipeline: build_problem -> Problem -> solve -> Spline, its layering and its frame."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import symspiral as ss
from symspiral.core import Frame, build_problem, solve, solve_many, spline_from_solution
from symspiral.numeric.band import FixedPattern
from symspiral.numeric.newton import SparseStep, newton

ROOT = Path(__file__).resolve().parent.parent


def _spiral(n=9, b=0.25, turn=2.5):
    a = np.linspace(0.0, turn, n)
    return np.c_[np.cos(a), np.sin(a)] * np.exp(b * a)[:, None]


def _run(code: str, **env):
    e = dict(os.environ)
    e.update(env)
    e["PYTHONPATH"] = str(ROOT) + os.pathsep + e.get("PYTHONPATH", "")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=e, timeout=600)


# ---------------------------------------------------------------- the composition
def test_interpolate_is_the_composition():
    p = _spiral()
    prob = build_problem(p, kind="logspiral")
    assert prob.n_equations == prob.n_unknowns  # cubic end tangents make it square
    sol = solve(prob, backend="numpy")
    a = spline_from_solution(sol)
    b = ss.interpolate(p, kind="logspiral", backend="numpy")
    assert sol.converged and a.converged
    assert np.array_equal(a.rho, b.rho) and np.array_equal(a.theta, b.theta) and np.array_equal(a.ds, b.ds)


def test_stacked_solve_equals_single_solves():
    rng = np.random.default_rng(4)
    sets = [_spiral(int(rng.integers(4, 12)), rng.uniform(0.05, 0.4), rng.uniform(1, 4)) * rng.uniform(0.1, 10)
            for _ in range(6)]
    probs = [build_problem(p) for p in sets]
    many = solve_many(probs, backend="numpy")
    for prob, sol in zip(probs, many):
        one = solve(prob, backend="numpy")
        assert sol.converged and one.converged
        np.testing.assert_allclose(sol.u, one.u, rtol=1e-13, atol=1e-13)


def test_curvature_pin_on_a_clothoid_knot():
    """A curvature given at a knot next to a clothoid span is a row κ − K = 0 there."""
    x = np.linspace(0, 2 * np.pi, 9)
    p = np.c_[x, np.sin(x)]
    free = ss.interpolate(p, kind="clothoid", end_tangents="free")
    k4 = float(free.kappa[4]) + 0.05
    sp = ss.interpolate(p, kind="clothoid", end_tangents="free", curvatures={4: k4})
    assert sp.converged
    assert abs(sp.kappa[4] - k4) < 1e-12


# ---------------------------------------------------------------- frame: scale and position
def test_frame_is_a_power_of_two():
    f = Frame.of(np.array([[3.0, -1.0], [7.5, 2.0]]))
    m, e = np.frexp(f.scale)
    assert m == 0.5
    assert np.array_equal(f.to_data(f.to_frame(np.array([[3.0, -1.0]]))), [[3.0, -1.0]])


@settings(max_examples=25, deadline=None)
@given(k=st.integers(-300, 300))
def test_same_spline_at_any_scale(k):
    p = _spiral(8)
    ref = ss.interpolate(p)
    c = 10.0**k
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing may be printed on the way
        sp = ss.interpolate(p * c)
    np.testing.assert_allclose(sp.rho / c, ref.rho, rtol=1e-12)
    np.testing.assert_allclose(sp.ds / c, ref.ds, rtol=1e-12)
    np.testing.assert_allclose(sp.theta, ref.theta, rtol=0, atol=1e-12)


@settings(max_examples=20, deadline=None)
@given(ox=st.floats(-1e9, 1e9), oy=st.floats(-1e9, 1e9))
def test_same_spline_far_from_the_origin(ox, oy):
    p = _spiral(8)
    ref = ss.interpolate(p)
    q = p + [ox, oy]
    sp = ss.interpolate(q)
    # the shifted coordinates are rounded to about eps·|offset|; the spline follows to that level
    tol = 1e-12 + 64 * np.finfo(float).eps * max(abs(ox), abs(oy))
    np.testing.assert_allclose(sp.rho, ref.rho, rtol=tol * 1e3, atol=0)
    np.testing.assert_allclose(sp.theta, ref.theta, atol=tol * 1e3)


def test_points_far_out_are_not_duplicates():
    base = _spiral(6)
    p = base * 0.01 + 1e12
    sp = ss.interpolate(p)
    assert sp.converged


# ---------------------------------------------------------------- linear steps
def test_lapack_band_path_agrees_with_the_compiled_one():
    prob = build_problem(_spiral(30))
    system = prob.system("numpy")
    f, J = system.evaluate(prob.u0)
    pat = system.pattern
    assert pat.band is not None
    x_c = pat.solve(J, -f)
    x_l = pat.solve(J, -f, engine="lapack")
    np.testing.assert_allclose(x_c, x_l, rtol=1e-12, atol=1e-14)
    x_s = __import__("scipy.sparse.linalg", fromlist=["spsolve"]).spsolve(J.tocsc(), -f)
    np.testing.assert_allclose(x_l, x_s, rtol=1e-10, atol=1e-12)
    res_l = newton(system.evaluate, prob.u0, solver=SparseStep(system.column_scale(), engine="lapack"),
                   sign_locked=system.sign_locked())
    res_c = newton(system.evaluate, prob.u0, solver=SparseStep(system.column_scale()),
                   sign_locked=system.sign_locked())
    assert res_l.converged and res_c.converged
    np.testing.assert_allclose(res_l.x, res_c.x, rtol=1e-13, atol=1e-14)


def test_one_band_lu_source_for_both_c_paths():
    """The ctypes band solver and the whole-solve engine compile the same band_lu.h."""
    from symspiral.codegen.whole_solve import module_source
    from symspiral.numeric import band

    src = band.band_lu_source()
    assert "symspiral_band_solve(" in src and "symspiral_band_solve33(" in src
    assert src in band._band_c() and src in module_source("logspiral")
    assert "int ws_band_solve" not in module_source("logspiral")  # no second copy in the engine
    # the 3/3 variant and the general one agree with a dense solve on a random banded matrix
    import ctypes

    from symspiral.numeric.cbuild import CompilerNotFound, compile_library

    try:
        lib = ctypes.CDLL(str(compile_library(band._band_c(), stem="symspiral_band_solve")))
    except (CompilerNotFound, OSError):
        pytest.skip("no C compiler")
    rng = np.random.default_rng(3)
    n, kl, ku = 40, 3, 3
    A = np.zeros((n, n))
    for d in range(-kl, ku + 1):
        A += np.diag(rng.normal(size=n - abs(d)), d)
    rhs = rng.normal(size=n)
    ldab = 2 * kl + ku + 1
    for fname, args in (("symspiral_band_solve", (n, kl, ku)), ("symspiral_band_solve33", (n,))):
        ab = np.zeros((n, ldab))  # column j at ab[j], A(i, j) at ab[j, kl + ku + i - j]
        for j in range(n):
            for i in range(max(0, j - ku), min(n, j + kl + 1)):
                ab[j, kl + ku + i - j] = A[i, j]
        y = rhs.copy()
        f = getattr(lib, fname)
        f.restype = ctypes.c_int
        f.argtypes = [ctypes.c_int64] * len(args) + [ctypes.c_void_p, ctypes.c_void_p]
        assert f(*args, ab.ctypes.data, y.ctypes.data) == 0
        np.testing.assert_allclose(A @ y, rhs, rtol=0, atol=1e-11 * np.abs(rhs).max() * np.linalg.cond(A))


def test_pattern_cache_is_keyed_by_structure():
    a = build_problem(_spiral(12)).system("numpy")
    b = build_problem(_spiral(12, b=0.3)).system("numpy")
    assert a.structure_key() == b.structure_key()
    assert a.pattern is b.pattern
    c = build_problem(_spiral(13)).system("numpy")
    assert c.pattern is not a.pattern
    assert isinstance(a.pattern, FixedPattern)


# ---------------------------------------------------------------- layering
def test_numeric_layer_never_imports_sympy():
    for f in sorted((ROOT / "symspiral" / "numeric").glob("*.py")):
        text = f.read_text()
        assert "import sympy" not in text and "from sympy" not in text, f.name
    out = _run("import sys, importlib, pkgutil, symspiral.numeric as N\n"
               "[importlib.import_module('symspiral.numeric.' + m.name) for m in pkgutil.iter_modules(N.__path__)]\n"
               "print('sympy' in sys.modules)")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_import_loads_no_sympy():
    out = _run("import sys, symspiral\nprint('sympy' in sys.modules)")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_warm_solve_needs_no_sympy(tmp_path):
    from symspiral.numeric.cbuild import find_compiler

    if find_compiler() is None:
        pytest.skip("no C compiler: the numpy kernels are derived in each process")
    code = ("import sys, numpy as np, symspiral as ss\n"
            "a = np.linspace(0, 2, 7)\n"
            "sp = ss.interpolate(np.c_[np.cos(a), np.sin(a)] * np.exp(0.3 * a)[:, None], backend='c',\n"
            "                    merge=[2], end_tangents='free')\n"
            "sp.position(np.linspace(0, sp.length, 5))\n"
            "print(sp.converged, 'sympy' in sys.modules)")
    env = {"SYMSPIRAL_CACHE": str(tmp_path / "cache")}
    first = _run(code, **env)
    assert first.returncode == 0, first.stderr
    assert first.stdout.split() == ["True", "True"]  # cold: derived and compiled
    second = _run(code, **env)
    assert second.returncode == 0, second.stderr
    assert second.stdout.split() == ["True", "False"]  # warm: loaded from the manifest, no sympy


def test_no_compiler_falls_back_to_numpy_with_a_warning(tmp_path):
    code = ("import warnings, numpy as np, symspiral as ss\n"
            "warnings.simplefilter('always')\n"
            "with warnings.catch_warnings(record=True) as w:\n"
            "    a = np.linspace(0, 2, 6)\n"
            "    sp = ss.interpolate(np.c_[np.cos(a), np.sin(a)] * np.exp(0.3 * a)[:, None])\n"
            "print(sp.converged, len(w), 'C compiler' in str(w[0].message) if w else '')")
    # a copy of the package without the modules built at install time (setup.py): no compiled solve to
    # be had without a compiler (an install that built them needs none: the thin path uses them)
    shutil.copytree(ROOT / "symspiral", tmp_path / "symspiral",
                    ignore=shutil.ignore_patterns("*.so", "*.pyd", "__pycache__"))
    e = dict(os.environ, CC="/nonexistent/cc", PYTHONPATH=str(tmp_path), SYMSPIRAL_CACHE=str(tmp_path / "cache"))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=e, timeout=600,
                         cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True", "1", "True"]


# ---------------------------------------------------------------- pins a solution satisfies
def _convex_set(rng):
    n = int(rng.integers(4, 10))
    turns = rng.uniform(0.1, 0.9, n - 1)
    lens = rng.uniform(0.3, 2.0, n - 1)
    h = np.concatenate([[0], np.cumsum(turns)])
    d = np.c_[np.cos(h), np.sin(h)] * np.concatenate([[1.0], lens])[:, None]
    return np.vstack([[0, 0], np.cumsum(d, axis=0)])


def test_pins_of_a_solutions_own_values_are_solved():
    """Pinning a radius, curvature or tangent to its value in the free (minimum-norm) solution — a
    constraint that solution satisfies — converges, on 200 random convex sets (before the
    continuation from the unpinned solution, about 1 in 40 hit the iteration cap)."""
    rng = np.random.default_rng(2024)
    done = 0
    while done < 200:
        p = _convex_set(rng)
        try:
            free = ss.interpolate(p, end_tangents="free", kind="logspiral")  # (auto could fall back to clothoids)
        except ss.ConvergenceError:
            continue
        j = int(rng.integers(0, len(p)))
        what = ("radii", "curvatures", "tangents")[done % 3]
        value = {"radii": free.rho[j], "curvatures": 1.0 / free.rho[j], "tangents": free.theta[j]}[what]
        sp = ss.interpolate(p, end_tangents="free", kind="logspiral", **{what: {j: float(value)}})
        got = {"radii": sp.rho[j], "curvatures": 1.0 / sp.rho[j], "tangents": sp.theta[j]}[what]
        assert sp.converged and abs(got - value) <= 1e-10 * max(1.0, abs(value)), (done, what, j)
        done += 1


def test_a_hopeless_newton_ends_early_and_says_why():
    """3.3 rad of turning per span from the cubic start: no spline is found; the watch ends the
    iteration long before the cap, naming what went wrong (a stall, a collapsing radius, a loop)."""
    lam = np.linspace(0, 30, 10)
    p = np.c_[np.cos(lam), np.sin(lam)] * np.exp(0.1 * lam)[:, None]
    with pytest.raises(ss.ConvergenceError) as err:
        # kind="logspiral": with "auto" the clothoid fallback, started from minimal G1 clothoids, now
        # converges to a spline that turns the other way and loops (with a LoopWarning)
        ss.interpolate(p, maxiter=200, kind="logspiral")
    msg = str(err.value)
    assert any(w in msg for w in ("stalls", "collapses", "looping")), msg
    assert err.value.result.iterations < 200
