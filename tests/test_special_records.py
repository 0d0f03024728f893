"""Every form of every special-function record against its sympy definition at 50 digits, and the registry.

The truth at each sample is the record's ``definition`` (the defining formula, or for the clothoid
moments the defining integral) lambdified to mpmath and evaluated at 50 digits, or the value the
sympy class takes at the removable singularity itself.  Samples reach 1e-15 from the singularity,
where the formulas lose at most ~30 of the 50 digits to cancellation, so the truth keeps 20.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

mp = pytest.importorskip("mpmath")

from symspiral.codegen.bundle import make_bundle  # noqa: E402
from symspiral.special import registry  # noqa: E402
from symspiral.special.record import SpecialFunction  # noqa: E402
from symspiral.symbolic.functions import function_of  # noqa: E402

RECORDS = registry.records()
IDS = [r.name for r in RECORDS]

try:
    import symengine  # noqa: F401

    HAVE_SE = True
except ImportError:
    HAVE_SE = False
try:
    import flint  # noqa: F401

    HAVE_ARB = True
except ImportError:
    HAVE_ARB = False


def _truth(rec, args) -> list:
    syms = sp.symbols(f"a0:{rec.nargs}")
    f = sp.lambdify(syms, rec.definition(*syms), "mpmath")
    out = []
    with mp.workdps(50):
        for pt in zip(*args):
            lim = rec.limit(*[sp.Float(float(v), 60) for v in pt]) if rec.limit else None
            out.append(mp.mpf(sp.N(lim, 50)) if lim is not None else f(*[mp.mpf(float(v)) for v in pt]))
    return out


_CACHE: dict = {}


def _samples(rec):
    if rec.name not in _CACHE:
        args = tuple(np.asarray(a, float) for a in rec.samples())
        _CACHE[rec.name] = args, _truth(rec, args)
    return _CACHE[rec.name]


def _bound(rec, args, truth):
    t = np.array([float(v) for v in truth])
    return rec.accuracy(*args, t) if rec.accuracy is not None else rec.rel_tol * np.abs(t), t


def _groups(rec, args):
    """Index sets over which the record's constant arguments (``c_constant_args``) are one value."""
    if not rec.c_constant_args:
        return [np.arange(len(args[0]))]
    keys = np.stack([args[i] for i in rec.c_constant_args], axis=1)
    return [np.flatnonzero((keys == k).all(axis=1)) for k in np.unique(keys, axis=0)]


def _numpy(rec, args):
    out = np.empty(len(args[0]))
    for idx in _groups(rec, args):
        call = [float(a[idx[0]]) if i in rec.c_constant_args else a[idx] for i, a in enumerate(args)]
        out[idx] = rec.numpy(*call)
    return out


def test_samples_reach_the_singularity_and_both_sides_of_the_switch():
    for rec in RECORDS:
        args, truth = _samples(rec)
        assert len(args) == rec.nargs and len(args[0]) >= 10, rec.name
        if rec.limit is not None:  # the value at the singularity itself is among the samples
            at = [rec.limit(*[sp.Float(float(v)) for v in pt]) is not None for pt in zip(*args)]
            assert any(at), rec.name


@pytest.mark.parametrize("rec", RECORDS, ids=IDS)
def test_numpy_form(rec):
    args, truth = _samples(rec)
    bound, t = _bound(rec, args, truth)
    got = _numpy(rec, args)
    bad = np.abs(got - t) > bound
    assert not bad.any(), (rec.name, [a[bad][:3] for a in args], got[bad][:3], t[bad][:3])


@pytest.mark.parametrize("rec", RECORDS, ids=IDS)
def test_mpmath_form(rec):
    args, truth = _samples(rec)
    with mp.workdps(50):
        for pt, tv in zip(zip(*args), truth):
            v = rec.mpmath(*[mp.mpf(float(x)) for x in pt])
            assert abs(v - tv) <= mp.mpf(10) ** -18 * max(abs(tv), 1), (rec.name, pt, v, tv)


def _c_forms(rec, args, name):
    """The C form on the samples through a compiled bundle: the generic function, and for records
    with constant arguments also the specialised one of each constant."""
    syms = sp.symbols(f"a0:{rec.nargs}", real=True)
    cls = function_of(rec)
    k = make_bundle(syms, {"y": cls(*syms)}, "c", name=name)
    if k.backend != "c":
        pytest.skip("no C compiler")
    yield k(*args)["y"]
    if rec.c_constant_args:
        out = np.empty(len(args[0]))
        for idx in _groups(rec, args):
            call = [sp.Float(float(args[i][idx[0]])) if i in rec.c_constant_args else s for i, s in enumerate(syms)]
            free = [s for i, s in enumerate(syms) if i not in rec.c_constant_args]
            ks = make_bundle(free, {"y": cls(*call)}, "c", name=name + "_const")
            out[idx] = ks(*[a[idx] for i, a in enumerate(args) if i not in rec.c_constant_args])["y"]
        yield out


@pytest.mark.parametrize("rec", RECORDS, ids=IDS)
def test_c_form(rec):
    args, truth = _samples(rec)
    bound, t = _bound(rec, args, truth)
    for got in _c_forms(rec, args, f"rec_{rec.name}"):
        bad = np.abs(got - t) > bound
        assert not bad.any(), (rec.name, [a[bad][:3] for a in args], got[bad][:3], t[bad][:3])


@pytest.mark.skipif(not HAVE_SE, reason="symengine is not installed")
@pytest.mark.parametrize("rec", [r for r in RECORDS if r.symengine is not None],
                         ids=[r.name for r in RECORDS if r.symengine is not None])
def test_symengine_form(rec):
    import symengine as se

    args, truth = _samples(rec)
    bound, t = _bound(rec, args, truth)
    got = np.empty(len(t))
    for idx in _groups(rec, args):
        xs = [se.Symbol(f"a{i}") for i in range(rec.nargs)]
        call = [se.RealDouble(float(args[i][idx[0]])) if i in rec.c_constant_args else x for i, x in enumerate(xs)]
        free = [x for i, x in enumerate(xs) if i not in rec.c_constant_args]
        f = se.Lambdify(free, [rec.symengine(*call)], backend="llvm", real=True)
        for j in idx:
            got[j] = float(np.asarray(f([args[i][j] for i in range(rec.nargs) if i not in rec.c_constant_args])).ravel()[0])
    # symengine has no log1p/expm1: beyond the series (|x| ≥ 1/2) the formulas in log/exp lose a few
    # more ulps than numpy's; measured worst 1.1× the record's bound (dpowm1_x just above x = 1/2), so 2×
    bad = np.abs(got - t) > 2 * bound
    assert not bad.any(), (rec.name, [a[bad][:3] for a in args], got[bad][:3], t[bad][:3])


@pytest.mark.parametrize("rec", [r for r in RECORDS if r.iv is not None], ids=[r.name for r in RECORDS if r.iv is not None])
def test_iv_form_encloses_the_truth(rec):
    from mpmath import iv

    args, truth = _samples(rec)
    old = iv.prec
    try:
        iv.prec = 53
        for pt, tv in zip(zip(*args), truth):
            box = rec.iv(*[iv.mpf(float(x)) for x in pt])  # point intervals
            assert box.a <= tv <= box.b, (rec.name, pt, box, tv)
            wide = rec.iv(*[iv.mpf(sorted([float(x) * (1 - 1e-9), float(x) * (1 + 1e-9)])) if x
                            else iv.mpf([-1e-12, 1e-12]) for x in pt])  # small intervals around the point: contain its value too
            assert wide.a <= tv <= wide.b, (rec.name, pt, wide, tv)
            assert box.delta <= 1e-12 * max(abs(tv), 1), (rec.name, pt, box)  # and are tight
    finally:
        iv.prec = old


@pytest.mark.skipif(not HAVE_ARB, reason="python-flint is not installed")
@pytest.mark.parametrize("rec", [r for r in RECORDS if r.arb is not None], ids=[r.name for r in RECORDS if r.arb is not None])
def test_arb_form_encloses_the_truth(rec):
    import flint

    from symspiral.interval import mpf_to_arb

    args, truth = _samples(rec)
    old = flint.ctx.prec
    try:
        flint.ctx.prec = 53
        for pt, tv in zip(zip(*args), truth):
            ball = rec.arb(*[flint.arb(float(x)) for x in pt])
            assert ball.contains(mpf_to_arb(tv)), (rec.name, pt, ball, tv)
            assert float(ball.rad()) <= 1e-12 * max(abs(float(tv)), 1), (rec.name, pt, ball)
    finally:
        flint.ctx.prec = old


def test_series_coefficients_are_the_definitions_series():
    """The tables the numpy, C and symengine forms sum are the Taylor coefficients of the definition."""
    from symspiral.special import expm1, log1p, powm1

    x = sp.Symbol("x")
    q = sp.Rational(1, 3)
    cases = [(log1p.log1p_coefficients(), registry.get("log1p_x").definition(x)),
             (log1p.dlog1p_coefficients(), registry.get("dlog1p_x").definition(x)),
             (expm1.expm1_coefficients(), registry.get("expm1_x").definition(x)),
             (expm1.dexpm1_coefficients(), registry.get("dexpm1_x").definition(x)),
             (powm1.pow_coefficients(float(q)), registry.get("powm1_x").definition(x, q))]
    for table, d in cases:
        ser = sp.series(d, x, 0, 12).removeO()
        exact = [float(ser.coeff(x, k)) for k in range(12)]
        np.testing.assert_allclose(table[:12], exact, rtol=1e-15, atol=0)


def test_sympy_class_follows_the_record():
    x = sp.Symbol("x")
    for rec in RECORDS:
        cls = function_of(rec)
        assert cls.__name__ == rec.name
        syms = sp.symbols(f"a0:{rec.nargs}")
        if rec.sympy_class is None:
            assert sp.simplify(cls(*syms).rewrite(sp.log) - rec.definition(*syms)) == 0
    lx = function_of(registry.get("log1p_x"))
    assert lx(0) == 1 and sp.diff(lx(x), x) == function_of(registry.get("dlog1p_x"))(x)


def test_consumers_read_the_registry():
    """Each consumer's namespace is the registry's: every record, in each form it declares."""
    import importlib

    from symspiral.codegen import bundle, c_backend, symengine_backend

    interval = importlib.import_module("symspiral.interval")
    verify = importlib.import_module("symspiral.verify")  # the module (symspiral.verify is also the function)

    names = registry.names()
    assert set(bundle._numeric_funcs("numpy")) == names == set(bundle._numeric_funcs("mpmath"))
    assert {r.name for r in RECORDS if r.iv} <= set(verify._iv_functions())
    assert {r.name for r in RECORDS if r.arb} == set(interval._arb_functions())
    assert {r.name for r in RECORDS if r.symengine} == set(symengine_backend._rewrites())
    pre = c_backend.c_prelude()
    for r in RECORDS:
        assert f"double {r.name}(" in pre, r.name


# ---------------------------------------------------------------- a new function touches one place
def _toy():
    """sinc(x) = sin(x)/x (1 at 0): the series 1 − x²/6 + x⁴/120 below |x| = 1e-3 (truncation < 2e-17)."""
    def numpy_form(x):
        x = np.asarray(x, float)
        small = np.abs(x) < 1e-3
        safe = np.where(small, 1.0, x)
        x2 = x * x
        return np.where(small, 1.0 - x2 / 6.0 + x2 * x2 / 120.0, np.sin(safe) / safe)

    def mp_form(x):
        x = mp.mpmathify(x)
        return mp.mpf(1) if x == 0 else mp.sin(x) / x

    c = """static inline double toy_sinc(double x) {
    if (fabs(x) < 1e-3) { double x2 = x * x; return 1.0 - x2 / 6.0 + x2 * x2 / 120.0; }
    return sin(x) / x;
}
"""
    xs = np.r_[np.logspace(-15, 1.5, 40), -np.logspace(-15, 1.5, 40), 0.0, 9.99e-4, 1.001e-3]
    return SpecialFunction(name="toy_sinc", nargs=1, definition=lambda x: sp.sin(x) / x, numpy=numpy_form,
                           mpmath=mp_form, c=c, limit=lambda x: 1 if x.is_zero else None, series_limit=1e-3,
                           samples=lambda: (xs,), doc="sin(x)/x")


def test_a_registered_toy_record_gets_numpy_and_c_forms(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMSPIRAL_CACHE", str(tmp_path))
    from symspiral.codegen import c_backend

    before = c_backend.c_prelude()
    toy = _toy()
    x = sp.Symbol("x", real=True)
    with registry.registered(toy):
        f = function_of(toy)
        assert f(0) == 1 and "toy_sinc" in registry.names()
        args, truth = (toy.samples()[0],), None
        truth = _truth(toy, args)
        t = np.array([float(v) for v in truth])
        outs = {"y": f(x) * f(x / 2)}  # inside an expression, as a family would use it
        t2 = t * np.array([float(v) for v in _truth(toy, (args[0] / 2,))])
        kn = make_bundle((x,), outs, "numpy")
        np.testing.assert_allclose(kn(args[0])["y"], t2, rtol=8 * 2.0**-52, atol=0)
        kc = make_bundle((x,), outs, "c", name="toy_probe")
        if kc.backend == "c":
            np.testing.assert_allclose(kc(args[0])["y"], t2, rtol=8 * 2.0**-52, atol=0)
    assert "toy_sinc" not in registry.names() and c_backend.c_prelude() == before


def test_register_refuses_bad_records():
    toy = _toy()
    with pytest.raises(ValueError, match="registered already"):
        registry.register(SpecialFunction(**{**toy.__dict__, "name": "log1p_x"}))
    with pytest.raises(ValueError, match="not an identifier"):
        registry.register(SpecialFunction(**{**toy.__dict__, "name": "a-b"}))
    with pytest.raises(ValueError, match="needs 'nothing_here'"):
        registry.register(SpecialFunction(**{**toy.__dict__, "c_needs": ("nothing_here",)}))
    assert "toy_sinc" not in registry.names()


def test_a_new_file_in_the_package_is_found_without_a_list(monkeypatch):
    """Built-in records come from BUILTIN (in order, the C prelude's order), then any other module of the
    package: a new function's file needs no entry elsewhere."""
    import pkgutil
    import types

    real = pkgutil.iter_modules
    extra = [types.SimpleNamespace(name=n) for n in ("zeta_new", "_helpers", "registry", "record", "aa_new")]
    monkeypatch.setattr(pkgutil, "iter_modules", lambda path=None, prefix="": list(real(path, prefix)) + extra)
    mods = registry._builtin_modules()
    assert mods[:len(registry.BUILTIN)] == registry.BUILTIN
    assert mods[len(registry.BUILTIN):] == ("aa_new", "zeta_new")
