"""Kernel back ends: C and symengine against numpy (1e-13 relative), special functions in C, the
disk cache, the fallback without a compiler, ``symspiral codegen`` and one quick benchmark run."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings

import numpy as np
import pytest
import sympy as sp

from symspiral.codegen import c_backend
from symspiral.codegen.bundle import make_bundle
from symspiral.codegen.kernels import family_kernels
from symspiral.numeric.newton import FixedPattern, newton_step
from symspiral.symbolic import functions as F

HAVE_CC = c_backend.find_compiler() is not None
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler on this machine")
try:
    import symengine  # noqa: F401

    HAVE_SE = True
except ImportError:
    HAVE_SE = False
needs_se = pytest.mark.skipif(not HAVE_SE, reason="symengine is not installed")

FAMILIES = ["logspiral", "clothoid", "lac:2", "lac:0", "lac:0.5"]
REL = 1e-13


@pytest.fixture(scope="module", autouse=True)
def _cache(tmp_path_factory):
    """Compiled kernels of this module go to a private cache folder."""
    old = os.environ.get("SYMSPIRAL_CACHE")
    os.environ["SYMSPIRAL_CACHE"] = str(tmp_path_factory.mktemp("kcache"))
    yield
    if old is None:
        os.environ.pop("SYMSPIRAL_CACHE", None)
    else:
        os.environ["SYMSPIRAL_CACHE"] = old


def _span_inputs(family, m=300, seed=0):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0.4, 3.0, m)
    b = a * rng.uniform(0.3, 3.0, m)
    b[:40] = a[:40] * (1 + rng.uniform(-1e-6, 1e-6, 40))  # nearly circular spans: the series branches
    b[40:60] = a[40:60] * (1 + rng.uniform(-0.2, 0.2, 20))
    if family == "clothoid":
        b[60:100] = -b[60:100]  # inflections
    else:
        sg = rng.choice([-1.0, 1.0], m)  # spans turning right: negative radii
        a, b = a * sg, b * sg
    L = rng.uniform(0.2, 2.5, m)
    return a, b, L, rng.uniform(-3, 3, m), rng.uniform(-3, 3, m), rng.uniform(-1, 1, m), rng.uniform(-1, 1, m)


def _close(x, y, rel=REL):
    x, y = np.asarray(x), np.asarray(y)
    scale = np.maximum(np.abs(y), 1.0)  # outputs are O(1) quantities (lengths ~ 1, angles)
    return float(np.max(np.abs(x - y) / scale))


@needs_cc
@pytest.mark.parametrize("family", FAMILIES)
def test_c_span_kernels_agree_with_numpy(family):
    args = _span_inputs(family)
    ref = family_kernels(family, "numpy").span(*args)
    out = family_kernels(family, "c").span(*args)
    for k in ref:
        assert _close(out[k], ref[k]) < REL, k


@needs_se
@pytest.mark.parametrize("family", ["logspiral", "clothoid", "lac:2"])
def test_symengine_span_kernels_agree_with_numpy(family):
    args = _span_inputs(family, seed=1)
    ref = family_kernels(family, "numpy").span(*args)
    out = family_kernels(family, "symengine").span(*args)
    for k in ref:
        assert _close(out[k], ref[k]) < REL, k


@needs_cc
def test_c_curve_kernel_and_broadcasting():
    kn, kc = family_kernels("logspiral", "numpy"), family_kernels("logspiral", "c")
    a, b, L = np.array([1.0, 2.0, -1.5]), np.array([1.5, 1.0, -1.5 * (1 + 1e-9)]), np.array([0.5, 2.0, 1.0])
    t = np.linspace(0, 1, 7)[:, None]
    rn, rc = kn.curve(t, a[None], b[None], L[None]), kc.curve(t, a[None], b[None], L[None])
    for k in rn:
        assert rc[k].shape == rn[k].shape
        assert _close(rc[k], rn[k]) < REL, k
    # a scalar argument broadcasts
    one = kc.curve(0.5, a, b, L)
    assert one["x"].shape == (3,)


X_SPECIAL = np.r_[-np.logspace(-14, np.log10(0.95), 120), 0.0, np.logspace(-14, 0.5, 120)]


@needs_cc
def test_c_special_functions_match_numpy_and_mpmath():
    import mpmath as mp

    from symspiral.numeric import special as S

    x, a = sp.symbols("x a")
    q = sp.Rational(1, 3)
    outs = {"log1p_x": F.log1p_x(x), "dlog1p_x": F.dlog1p_x(x), "expm1_x": F.expm1_x(x), "dexpm1_x": F.dexpm1_x(x),
            "powm1_x": F.powm1_x(x, q), "dpowm1_x": F.dpowm1_x(x, q), "powm1_g": F.powm1_x(x, a),
            "dpowm1_g": F.dpowm1_x(x, a), "logdiv": F.logdiv(a, a * (1 + x)), "dlogdiv_a": F.dlogdiv_a(a, a * (1 + x)),
            "dlogdiv_b": F.dlogdiv_b(a, a * (1 + x))}
    bc = make_bundle((x, a), outs, "c")
    av = np.full_like(X_SPECIAL, 0.7)
    oc = bc(X_SPECIAL, av)
    ref = {
        "log1p_x": S.log1p_x(X_SPECIAL), "dlog1p_x": S.dlog1p_x(X_SPECIAL), "expm1_x": S.expm1_x(X_SPECIAL),
        "dexpm1_x": S.dexpm1_x(X_SPECIAL), "powm1_x": S.powm1_x(X_SPECIAL, 1 / 3), "dpowm1_x": S.dpowm1_x(X_SPECIAL, 1 / 3),
        "powm1_g": S.powm1_x(X_SPECIAL, 0.7), "dpowm1_g": S.dpowm1_x(X_SPECIAL, 0.7),
        "logdiv": S.logdiv(av, av * (1 + X_SPECIAL)), "dlogdiv_a": S.dlogdiv_a(av, av * (1 + X_SPECIAL)),
        "dlogdiv_b": S.dlogdiv_b(av, av * (1 + X_SPECIAL)),
    }
    for k, r in ref.items():
        assert np.max(np.abs(oc[k] - r) / np.abs(r)) < REL, k
    # and both against 50-digit values at a few points of each branch
    with mp.workdps(50):
        for xv in (0.0, 3e-9, -2e-5, 0.1, -0.4, 0.49, 0.51, 2.0):
            i = int(np.argmin(np.abs(X_SPECIAL - xv)))
            xx = mp.mpf(float(X_SPECIAL[i]))
            exact = {"log1p_x": S.mp_log1p_x(xx), "dlog1p_x": S.mp_dlog1p_x(xx), "dexpm1_x": S.mp_dexpm1_x(xx),
                     "dpowm1_x": S.mp_dpowm1_x(xx, mp.mpf(1) / 3)}
            for k, e in exact.items():
                # a few ulps: the formula branches lose about 2 eps / |x| to cancellation, like numpy's
                assert abs(oc[k][i] - float(e)) <= 2e-15 * abs(float(e)) + 1e-300, (k, xv)


@needs_se
def test_symengine_special_functions():
    x, a = sp.symbols("x a")
    outs = {"log1p_x": F.log1p_x(x), "dlog1p_x": F.dlog1p_x(x), "expm1_x": F.expm1_x(x), "dexpm1_x": F.dexpm1_x(x),
            "dpowm1_x": F.dpowm1_x(x, sp.Rational(1, 2)), "dlogdiv_a": F.dlogdiv_a(a, a * (1 + x))}
    bn, bs = make_bundle((x, a), outs, "numpy"), make_bundle((x, a), outs, "symengine")
    xs = X_SPECIAL[X_SPECIAL > -0.9]
    av = np.full_like(xs, 1.3)
    on, os_ = bn(xs, av), bs(xs, av)
    for k in on:
        assert np.max(np.abs(os_[k] - on[k]) / np.abs(on[k])) < REL, k


@needs_cc
def test_solutions_agree_across_back_ends():
    import symspiral as ss

    a = np.linspace(0, 2.5 * np.pi, 12)
    r = 1 + 0.25 * a
    p = np.c_[r * np.cos(a), r * np.sin(a)]
    ref = ss.interpolate(p)
    backends = ["c"] + (["symengine"] if HAVE_SE else [])
    for bk in backends:
        sp_ = ss.interpolate(p, backend=bk)
        assert sp_.converged
        np.testing.assert_allclose(sp_.rho, ref.rho, rtol=1e-10)
        np.testing.assert_allclose(sp_.theta, ref.theta, rtol=1e-10, atol=1e-12)
    cl = ss.interpolate(p, kind="clothoid", backend="c")
    cl_ref = ss.interpolate(p, kind="clothoid")
    np.testing.assert_allclose(cl.ds, cl_ref.ds, rtol=1e-10)


@needs_cc
def test_disk_cache_is_reused_and_keyed(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMSPIRAL_CACHE", str(tmp_path))
    x = sp.Symbol("x")
    b1 = make_bundle((x,), {"y": sp.sin(x) * x}, "c", name="cache_probe")
    libs = list(tmp_path.glob("cache_probe_*.so"))
    assert len(libs) == 1 and b1.library == str(libs[0])
    assert "sin(x)" in b1.source
    mtime = libs[0].stat().st_mtime_ns
    b2 = make_bundle((x,), {"y": sp.sin(x) * x}, "c", name="cache_probe")
    assert b2.library == b1.library and libs[0].stat().st_mtime_ns == mtime  # not rebuilt
    make_bundle((x,), {"y": sp.cos(x) * x}, "c", name="cache_probe")  # other expressions: another key
    assert len(list(tmp_path.glob("cache_probe_*.so"))) == 2
    assert c_backend.cache_dir() == tmp_path


def test_no_compiler_warns_and_falls_back(monkeypatch):
    monkeypatch.setattr(c_backend, "find_compiler", lambda: None)
    x = sp.Symbol("x")
    with pytest.warns(RuntimeWarning, match="C kernels unavailable"):
        b = make_bundle((x,), {"y": x**2 + 1}, "c", name="fallback_probe")
    assert b.backend == "numpy"
    assert float(b(np.array([2.0]))["y"][0]) == 5.0


def test_unknown_back_end_is_an_error():
    with pytest.raises(ValueError, match="unknown kernel back end"):
        make_bundle((sp.Symbol("x"),), {"y": sp.Symbol("x")}, "fortran")


def test_fixed_pattern_banded_solve_matches_sparse_lu():
    import scipy.sparse as sps

    rng = np.random.default_rng(3)
    n = 40
    rows, cols = [], []
    for i in range(n):  # a banded pattern with a few duplicate entries, shuffled
        for j in range(max(0, i - 2), min(n, i + 3)):
            rows.append(i)
            cols.append(j)
    rows += [5, 5]
    cols += [5, 6]
    perm = rng.permutation(n)  # columns in scrambled order: the band is found, not given
    rows, cols = np.array(rows), perm[np.array(cols)]
    pat = FixedPattern(rows, cols, (n, n))
    assert pat.band is not None and pat.band["kl"] + pat.band["ku"] <= 8
    data = rng.normal(size=len(rows)) + 3.0 * (rows == np.argsort(perm)[cols])
    J = pat.matrix(data)
    ref = sps.csc_matrix((data, (rows, cols)), shape=(n, n))
    assert abs(J - ref).max() == 0
    f = rng.normal(size=n)
    step = newton_step(J, f)
    np.testing.assert_allclose(ref @ step, -f, atol=1e-11)


@needs_cc
def test_codegen_cli_writes_standalone_pair_that_compiles(tmp_path):
    from symspiral.cli import main

    assert main(["codegen", "logspiral", "-o", str(tmp_path)]) == 0
    c_file = tmp_path / "symspiral_logspiral_span.c"
    h_file = tmp_path / "symspiral_logspiral_span.h"
    assert c_file.exists() and h_file.exists()
    assert "void symspiral_logspiral_span(" in h_file.read_text()
    # embed it: a tiny program calls the kernel on one span and prints the residual
    main_c = tmp_path / "main.c"
    main_c.write_text(
        '#include <stdio.h>\n#include "symspiral_logspiral_span.h"\n'
        "int main(void){double a=1,b=1,L=1,ta=0,tb=1,dx=0,dy=0,out[18];"
        "symspiral_logspiral_span(1,1,&a,0,0,&b,0,0,&L,0,0,&ta,0,0,&tb,0,0,&dx,0,0,&dy,0,0,out);"
        'printf("%.15f %.15f %.15f\\n",out[0],out[1],out[2]);return 0;}\n'
    )
    exe = tmp_path / "demo"
    cc = c_backend.find_compiler()
    subprocess.run(cc.split() + [str(main_c), str(c_file), "-o", str(exe), "-lm"], check=True, capture_output=True)
    vals = [float(v) for v in subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()]
    # unit circle arc of length 1 from heading 0: chord (sin 1, 1 − cos 1), turning 1 = θ_b
    np.testing.assert_allclose(vals, [np.sin(1.0), 1 - np.cos(1.0), 0.0], atol=1e-14)
    assert main(["codegen", "nosuchfamily", "-o", str(tmp_path)]) == 2


def test_bench_quick_smoke(tmp_path):
    """One tiny run of the benchmark suite (correctness of the script only; no timing is asserted)."""
    import pathlib
    import sys

    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "benchmarks"))
    from suite import run_benchmarks

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run_benchmarks("smoke", out=str(tmp_path), parts=tuple("abcd"), echo=lambda m: None)
    md = list(tmp_path.glob("*.md"))
    assert md and "| " in md[0].read_text()


def test_library_key_follows_the_c_prelude(monkeypatch):
    """An edited special function (the C prelude) gets a new library, never the old cached one."""
    import sympy as sp

    from symspiral.codegen import c_backend as cb
    from symspiral.numeric.cbuild import find_compiler

    if find_compiler() is None:
        pytest.skip("no C compiler")
    x = sp.Symbol("x")
    first = cb.make_c_bundle((x,), [x + 1], {"y": ()}, name="prelude_key_probe")
    original = cb.c_prelude
    monkeypatch.setattr(cb, "c_prelude", lambda: original() + "\n/* an edited special function */\n")
    second = cb.make_c_bundle((x,), [x + 1], {"y": ()}, name="prelude_key_probe")  # the digest is not cached
    assert second.library != first.library
    assert "an edited special function" in second.source


def test_a_family_variant_under_a_registered_key_gets_its_own_kernels():
    """clothoid.QUADRATURE shares the key "clothoid": the compiled-kernel store must not hand it the
    registered clothoid's closed-form kernels."""
    from symspiral.codegen.kernels import family_kernels
    from symspiral.families.clothoid import QUADRATURE

    family_kernels("clothoid", "c")  # the registered family's kernels recorded in the store first
    k = family_kernels(QUADRATURE, "c")
    assert k.method == "quadrature" and k.family is QUADRATURE
    assert family_kernels("clothoid", "c").method == "closed"


def test_back_ends_are_a_registry():
    """make_bundle dispatches through the registry; a registered back end is used, an unknown one refused."""
    from symspiral.codegen import backends

    assert {"numpy", "mpmath", "c", "symengine"} <= set(backends.backend_names())
    x = sp.Symbol("x")
    seen = []

    def build(args, flat, shapes, name):
        seen.append(name)
        return backends.get_backend("numpy").build(args, flat, shapes, name)

    backends.register_backend(backends.Backend("probe", build, (), "probe kernels"))
    try:
        with pytest.raises(ValueError, match="already registered"):
            backends.register_backend(backends.Backend("probe", build))
        b = make_bundle((x,), {"y": 3 * x}, "probe", name="probe_kernel")
        assert seen == ["probe_kernel"] and float(b(np.array([2.0]))["y"][0]) == 6.0
    finally:
        backends._REGISTRY.pop("probe", None)


def test_codegen_imports_nothing_from_core_or_io():
    """The code generator sits below the core layer and io (it reads symbolic/, families/, special/, numeric/)."""
    import ast
    from pathlib import Path

    folder = Path(c_backend.__file__).resolve().parent
    bad = []
    for f in sorted(folder.glob("*.py")):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom):
                mod = ("." * node.level) + (node.module or "")
                names = [mod] + [f"{mod}.{a.name}" if node.module else mod + a.name for a in node.names]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            for n in names:
                if n.startswith(("..core", "..io", "symspiral.core", "symspiral.io")) or n in ("..", "symspiral"):
                    if n not in ("..", "symspiral") or any(a.name in ("core", "io") for a in node.names):
                        bad.append(f"{f.name}: {n}")
    assert not bad, bad


@needs_cc
def test_a_profile_with_pi_compiles():
    """sympy prints π as M_PI, which ISO C99's <math.h> need not define: the prelude does, so such a
    family's kernels are compiled (not a numpy fallback), and agree with numpy."""
    from symspiral.families import Family

    fam = Family(name="pi_probe", curvature=lambda t, a, b: a + (b - a) * (t - sp.sin(2 * sp.pi * t) / (2 * sp.pi)))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # a fallback would warn
        kc = family_kernels(fam, "c")
    assert kc.backend == "c"
    kn = family_kernels(fam, "numpy")
    t = np.linspace(0, 1, 7)
    a, b, L = np.full(7, 0.3), np.full(7, -0.8), np.full(7, 1.7)
    np.testing.assert_allclose(kc.curve(t, a, b, L)["heading"], kn.curve(t, a, b, L)["heading"], rtol=1e-14, atol=1e-15)
