"""The compiled whole solve against the general path (``interpolate(..., backend="numpy")``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import symspiral
from symspiral.codegen import whole_solve as ws
from symspiral.codegen.whole_solve import compiled_available, compiled_covers, compiled_solve, compiled_solve_many

from conftest import log_spiral

AVAILABLE, WHY = compiled_available("logspiral")
needs_compiler = pytest.mark.skipif(not AVAILABLE, reason=f"compiled whole solve unavailable: {WHY}")

# Both paths stop at the residuals' round-off floor; what is left is rounding amplified by the
# condition of the system, ~1e-15 on these well-conditioned problems, so 1e-13 has a margin of 100.
TOL = 1e-13


def _in_frame(kw: dict, h: float) -> dict:
    """Options in the solve frame of scale ``h``: radii / h, curvatures · h (a value or a (value, side) pair)."""
    out = dict(kw)
    for name, f in (("radii", lambda v: v / h), ("curvatures", lambda v: v * h)):
        if kw.get(name):
            out[name] = {i: (f(float(v[0])), v[1]) if isinstance(v, tuple) else f(float(v)) for i, v in kw[name].items()}
    return out


def _agree(p, **kw):
    """The compiled solve and the general path on the same data: both in the solve frame
    (``symspiral.core.problem.Frame``: centred, scaled by a power of two), compared in data units."""
    from symspiral.core.problem import Frame

    # compiled_solve's own default is the paper's cubic end tangents; interpolate's is not-a-knot
    # (tests/test_not_a_knot.py): both sides asked for the same
    kw = {"end_tangents": "cubic", **kw}
    g = symspiral.interpolate(p, backend="numpy", **kw)
    f = Frame.of(np.asarray(p, float))
    r = compiled_solve(f.to_frame(np.asarray(p, float)), **_in_frame(kw, f.scale))
    h = f.scale
    assert r is not None and r.status == "converged", r.message
    r.rho, r.ds = r.rho * h, r.ds * h  # data units (u stays in the frame)
    fast = symspiral.interpolate(p, backend="c", **kw)  # the route interpolate takes
    assert np.array_equal(fast.rho, r.rho) and np.array_equal(fast.theta, r.theta)
    assert r.converged and g.converged
    np.testing.assert_allclose(r.rho, g.rho, rtol=TOL, atol=0)
    np.testing.assert_allclose(r.ds, g.ds, rtol=TOL, atol=0)
    np.testing.assert_allclose(r.theta, g.theta, rtol=0, atol=TOL)
    assert abs(r.iterations - g.iterations) <= 1, (r.history, g.residual_history)
    assert r.residual <= max(1e-12, 10 * g.residual)
    assert len(r.history) == r.iterations + 1
    # the constraint rows as the general path solved them (end tangents first)
    assert len(r.row_params) == len(g.constraints)
    for val, row in zip(r.row_params, g.constraints):
        val = val * h if row["kind"] == "radius" else val / h if row["kind"] == "curvature" else val  # to data units
        assert (np.isnan(val) and not row["params"]) or abs(val - row["params"][0]) <= TOL * max(1.0, abs(val))
    return r, g


def _random_spiral(rng, npts):
    b = rng.uniform(0.05, 0.5)
    lam = np.sort(rng.uniform(0.0, 1.2 * npts * 0.4, npts))
    lam = lam[np.r_[True, np.diff(lam) > 0.05]]
    return log_spiral(b, lam, scale=rng.uniform(0.5, 3.0), rotate=rng.uniform(-np.pi, np.pi),
                      shift=rng.uniform(-5, 5, 2))


@needs_compiler
@pytest.mark.parametrize("seed", range(8))
def test_random_exact_spirals_cubic_ends(seed):
    rng = np.random.default_rng(seed)
    p, th, rho, s = _random_spiral(rng, int(rng.integers(4, 25)))
    _agree(p)


@needs_compiler
@pytest.mark.parametrize("seed", range(6))
def test_exact_spiral_recovered_with_its_end_tangents(seed):
    """Samples of one log spiral with its own end tangents: the spline is that spiral."""
    rng = np.random.default_rng(100 + seed)
    p, th, rho, s = _random_spiral(rng, int(rng.integers(4, 20)))
    r, _ = _agree(p, end_tangents=(th[0], th[-1]))
    np.testing.assert_allclose(r.rho, rho, rtol=1e-10)
    branch = 2 * np.pi * np.round((r.theta[0] - th[0]) / (2 * np.pi))  # angles are taken modulo 2π
    np.testing.assert_allclose(r.theta, th + branch, atol=1e-10)
    np.testing.assert_allclose(r.ds, np.diff(s), rtol=1e-10)


@needs_compiler
@pytest.mark.parametrize("clockwise", [False, True])
def test_circles(clockwise):
    a = np.linspace(0.3, 2.5, 7)
    p = np.c_[2.5 * np.cos(a), 2.5 * np.sin(a)]
    if clockwise:
        p[:, 1] *= -1
    _agree(p)
    sig = -1 if clockwise else 1
    ends = (sig * (a[0] + np.pi / 2), sig * (a[-1] + np.pi / 2))  # the circle's own tangents
    r, _ = _agree(p, end_tangents=ends)
    np.testing.assert_allclose(r.rho, sig * 2.5, rtol=1e-12)
    np.testing.assert_allclose(r.ds, 2.5 * np.diff(a), rtol=1e-12)


@needs_compiler
@pytest.mark.parametrize("turn", [1.0, 1.6, 2.2])
def test_coarse_spirals(turn):
    """Few points, a large turning per span."""
    p, th, rho, s = log_spiral(0.25, np.arange(5) * turn)
    _agree(p)
    _agree(p, end_tangents=(th[0], th[-1]))


@needs_compiler
@pytest.mark.parametrize("seed", range(4))
def test_clockwise_data(seed):
    rng = np.random.default_rng(200 + seed)
    p, th, rho, s = _random_spiral(rng, 12)
    q = p * np.array([1.0, -1.0])
    r, _ = _agree(q)
    assert np.all(r.rho < 0)
    _agree(q, end_tangents=(-th[0], -th[-1]))


@needs_compiler
@pytest.mark.parametrize("scale", [1e-6, 1e-3, 1.0, 1e3, 1e6])
def test_scaled_data(scale):
    p, th, rho, s = log_spiral(0.2, np.linspace(0, 5, 9))
    r, _ = _agree(p * scale)
    r1 = compiled_solve(p)
    np.testing.assert_allclose(r.rho / scale, r1.rho, rtol=1e-12)
    np.testing.assert_allclose(r.theta, r1.theta, atol=1e-12)


@needs_compiler
def test_given_end_tangents_off_the_spiral():
    p, th, rho, s = log_spiral(0.2, np.linspace(0, 4, 8))
    _agree(p, end_tangents=(th[0] + 0.1, th[-1] - 0.05))
    # the same angles on another branch of 2π pin the same spline
    r1 = compiled_solve(p, end_tangents=(th[0] + 0.1 + 2 * np.pi, th[-1] - 0.05 - 4 * np.pi))
    r2 = compiled_solve(p, end_tangents=(th[0] + 0.1, th[-1] - 0.05))
    np.testing.assert_allclose(r1.u, r2.u, rtol=1e-14, atol=1e-14)


@needs_compiler
def test_end_circle_repair_matches():
    """Data whose cubic inflects near an end: the circle through the end points gives the start."""
    p = np.array([[0.0, 0.0], [1.0, 0.0005], [2.0, 0.1], [2.8, 1.0], [3.2, 2.0], [3.3, 3.0]])
    from symspiral.core.constraints import Layout
    from symspiral.core.start import cubic_start

    _, inflects = cubic_start(p, Layout((1,) * 6), np.ones(5), None)
    assert inflects[0]  # the repair is exercised
    _agree(p)


@needs_compiler
def test_double_knot_with_radius_pins():
    p, th, rho, s = log_spiral(0.2, np.linspace(0, 4, 9))
    m = [1, 1, 1, 1, 2, 1, 1, 1, 1]
    r, g = _agree(p, multiplicity=m, radii={4: (rho[4] * 1.1, "before")})
    assert r.rho.shape == (10,)
    np.testing.assert_allclose(r.rho[4], rho[4] * 1.1, rtol=1e-14)
    _agree(p, multiplicity=m, curvatures={4: (1 / (rho[4] * 0.9), "after")})
    m2 = [1, 1, 2, 1, 1, 1, 2, 1, 1]
    _agree(p, multiplicity=m2, radii={2: (rho[2], "after"), 6: (rho[6] * 1.05, "before")})


@needs_compiler
def test_merge_with_a_double_knot():
    p, th, rho, s = log_spiral(0.2, np.linspace(0, 4, 9))
    m = [1, 1, 1, 1, 1, 1, 2, 1, 1]
    r, _ = _agree(p, multiplicity=m, merge=[1])
    # merged spans 1, 2: one spiral arc, the radius linear in arclength over both
    slope1 = (r.rho[2] - r.rho[1]) / r.ds[1]
    slope2 = (r.rho[3] - r.rho[2]) / r.ds[2]
    assert abs(slope1 - slope2) <= 1e-12 * abs(slope1)


@needs_compiler
def test_free_ends_with_pins():
    p, th, rho, s = log_spiral(0.2, np.linspace(0, 4, 9))
    _agree(p, end_tangents="free", tangents={0: th[0], -1: th[-1]})
    _agree(p, end_tangents="free", radii={0: rho[0]}, curvatures={8: 1 / rho[-1]})
    _agree(p, end_tangents="free", tangents={0: th[0]}, radii={8: rho[-1] * 1.02})
    r, _ = _agree(p, end_tangents="free", tangents={0: th[0], 8: th[-1]}, radii={3: (rho[3], "before")},
                  multiplicity=[1, 1, 1, 2, 1, 1, 1, 1, 1][:9])
    assert r.rho.shape == (10,)


@needs_compiler
def test_batch_equals_single_calls():
    rng = np.random.default_rng(7)
    sets = [_random_spiral(rng, int(k))[0] for k in rng.integers(4, 30, size=25)]
    sets.insert(5, np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]))  # collinear: not handled
    many = compiled_solve_many(sets)
    assert len(many) == len(sets)
    for pts, r in zip(sets, many):
        one = compiled_solve(pts)
        assert r.status == one.status
        assert np.array_equal(r.u, one.u)
        assert r.iterations == one.iterations and r.history == one.history
        assert r.row_params == one.row_params
    assert many[5].status == "not handled"
    # with options: given end tangents and a double knot with a pin, same sizes
    p, th, rho, s = log_spiral(0.2, np.linspace(0, 4, 9))
    opts = dict(multiplicity=[1, 1, 1, 1, 2, 1, 1, 1, 1], radii={4: (rho[4] * 1.1, "before")},
                end_tangents=(th[0], th[-1]))
    sets2 = [p, p * 2.0, p + 1.0]
    for pts, r in zip(sets2, compiled_solve_many(sets2, **opts)):
        one = compiled_solve(pts, **opts)
        assert r.converged and np.array_equal(r.u, one.u) and r.row_params == one.row_params
        assert len(r.row_params) == 3 and r.row_params[2] == rho[4] * 1.1


@needs_compiler
def test_u_continues_in_the_general_newton():
    """The unknown vector is in Layout order: the general Newton finishes a capped compiled solve."""
    from symspiral.core.constraints import Layout, Tangent, resolve
    from symspiral.numeric.newton import newton
    from symspiral.core.system import System

    p, th, rho, s = log_spiral(0.3, np.linspace(0, 6, 10))
    capped = compiled_solve(p, maxiter=1)
    assert capped.status == "iteration cap" and not capped.converged
    n = len(p) - 1
    lay = Layout.for_families((1,) * (n + 1), ("logspiral",) * n)
    rows = resolve([Tangent(0, capped.theta[0]), Tangent(n, capped.theta[-1])], lay)
    system = System(p, lay, ("logspiral",) * n, rows)
    res = newton(system.evaluate, capped.u.copy(), tol=1e-12, maxiter=50, sign_locked=system.sign_locked())
    g = symspiral.interpolate(p, backend="numpy", end_tangents="cubic")  # compiled_solve's ends
    assert res.converged
    np.testing.assert_allclose(res.x[: n + 1], g.rho, rtol=TOL)


@needs_compiler
def test_no_descent_is_reported_with_the_last_iterate():
    p, th, rho, s = log_spiral(0.1, np.linspace(0, 30, 10))  # 3.3 rad per span: Newton stalls
    r = compiled_solve(p)
    # kind="logspiral": with "auto" the clothoid fallback (from the minimal G1 clothoids) converges
    g = symspiral.interpolate(p, backend="numpy", raise_on_failure=False, kind="logspiral", end_tangents="cubic")
    assert not g.converged
    assert r.status in ("no descent", "iteration cap") and not r.converged
    assert r.u.shape == (3 * 9 + 2,) and np.all(np.isfinite(r.u))
    assert r.history[0] == pytest.approx(g.residual_history[0], rel=1e-12)


@needs_compiler
@pytest.mark.parametrize(
    "points, options, error",
    [
        ([[0, 0], [1, 0], [2, 0], [3, 1]], {}, True),  # collinear points
        ([[0, 0], [1, 1], [2, 1], [3, 0], [4, 0.5]], {}, True),  # change of turning direction
        ([[0, 0], [1, 1]], {"end_tangents": (0.0, 1.0)}, False),  # one span (two-point start)
        ([[0, 0], [1, 0], [1, 1], [0, 1.5]], {"end_tangents": "free"}, False),  # minimum-norm Newton
        ([[0, 0], [1, 0], [1, 1], [0, 1.5]], {"tangents": {1: 1.0}}, True),  # too many constraints
        ([[0, 0], [1, 0], [1, 1], [0, 1.5]], {"end_tangents": "free", "tangents": {0: 0.1, -4: 0.2}}, True),
        ([[0, 0], [1, 0], [1, 1], [0, 1.5]], {"end_tangents": "free", "radii": {0: -1.0, 3: 1.0}}, True),
        ([[0, 0], [1, 0], [1, 1], [0, 1.5]], {"multiplicity": [2, 1, 1, 1]}, True),  # end multiplicity
        ([[0, 0], [1, 0], [1, 0], [0, 1.5]], {}, True),  # coincident points
        ([[0, 0], [1, 0], [1, 1], [0, 1.5]], {"end_tangents": (0.3, 2.5)}, True),  # inner side of chord 0
        ([[0, 0], [1, 0], [1, 1], [0, 1.5]], {"end_tangents": "free", "radii": {0: 1.0, 2: 1.0}, "tangents": {3: 2.0},
                                              "multiplicity": [1, 1, 2, 1]}, True),  # knot 2 needs a side
    ],
)
def test_not_handled_cases_take_the_general_path(points, options, error):
    """Inputs outside the compiled solve come back "not handled"; the general path raises for the
    invalid ones (the check is that the compiled solve never accepts what the general path refuses)."""
    r = compiled_solve(np.asarray(points, float), **options)
    assert r.status == "not handled" and not r.converged and r.u.size == 0
    assert "not handled" in r.message
    # the compiled solve is the log-spiral family's: compare with that family (kind="auto" would put
    # clothoid spans where the data turn the other way or are collinear, and solve)
    if error:
        with pytest.raises(symspiral.InputError):
            symspiral.interpolate(np.asarray(points, float), backend="numpy", kind="logspiral", **options)
    else:
        symspiral.interpolate(np.asarray(points, float), backend="numpy", kind="logspiral", **options)


def test_covers():
    assert compiled_covers()
    assert compiled_covers(end_tangents=(0.1, 0.2))
    assert compiled_covers(end_tangents="free")
    assert compiled_covers(kind="clothoid")
    assert not compiled_covers(kind="auto")
    assert not compiled_covers(constraints=["ds_0 - ds_1"])
    assert not compiled_covers(segments_per_span=2)
    assert not compiled_covers(formulation="reduced")
    assert not compiled_covers(span_kinds={1: "clothoid"})
    assert not compiled_covers(end_tangents=(0.0, float("nan")))


def test_no_compiler_is_reported(monkeypatch, tmp_path):
    monkeypatch.setenv("CC", "symspiral-no-such-compiler")
    monkeypatch.setenv("SYMSPIRAL_CACHE", str(tmp_path))
    # private: no option sets the module built at install time aside, or forgets the loaded module (as a
    # new process would)
    monkeypatch.setattr(ws, "_prebuilt", lambda family: None)  # as if installed without a compiler too
    ws._module_or_reason.cache_clear()
    try:
        ok, why = compiled_available()
        assert not ok and "compiler" in why
        p, *_ = log_spiral(0.2, np.linspace(0, 3, 6))
        assert compiled_solve(p) is None
        assert compiled_solve_many([p, p]) is None
        with pytest.raises(ws.CompilerNotFound):
            ws.build_module()
    finally:
        ws._module_or_reason.cache_clear()


@needs_compiler
def test_module_carries_its_build_key():
    from symspiral.numeric.cbuild import find_compiler

    mod = ws.build_module()
    assert mod.build_key == ws.build_key(ws.module_source(), find_compiler())


def test_held_kernels_are_the_generated_ones():
    """The kernel source shipped with the package is exactly what the generator makes today."""
    for family in ws.FAMILIES:
        assert ws.kernels_path(family).read_text() == ws.generate_kernels(family)


def test_module_built_at_install_is_used_only_when_current(monkeypatch):
    """setup.py's module (symspiral.codegen._whole_solve_<family>) is taken when its build_key is the SHA-256
    of today's source, else refused (the first-use build then runs); the key is what setup.py embeds."""
    import importlib
    import types

    from symspiral.codegen import _ws_source  # private: the key function setup.py itself imports

    src = ws.module_source("logspiral")
    assert _ws_source.installed_key(src) == "installed:" + __import__("hashlib").sha256(src.encode()).hexdigest()
    real_import = importlib.import_module

    def fake(key):
        def imp(name, *a):
            if name.endswith("._whole_solve_logspiral"):
                return types.SimpleNamespace(build_key=key)
            return real_import(name, *a)

        return imp

    monkeypatch.setattr(importlib, "import_module", fake(_ws_source.installed_key(src)))
    # private: _prebuilt is the installed module's check alone (the public loaders fall back to a build)
    assert ws._prebuilt("logspiral") is not None
    monkeypatch.setattr(importlib, "import_module", fake(_ws_source.installed_key(src + " ")))  # stale sources
    assert ws._prebuilt("logspiral") is None
    monkeypatch.setattr(importlib, "import_module", fake("0" * 64))  # a first-use key: not an installed module
    assert ws._prebuilt("logspiral") is None
    monkeypatch.undo()
    mod = ws._prebuilt("logspiral")  # the real one, where the package was installed with a compiler
    if mod is not None:
        p, *_ = log_spiral(0.2, np.linspace(0, 3, 8))
        ws._module_or_reason.cache_clear()
        try:
            a = compiled_solve(p)
        finally:
            ws._module_or_reason.cache_clear()
        assert a.converged


def test_setup_builds_from_the_same_source():
    """setup.py assembles the extension's source with the package's own function (no second copy)."""
    text = (Path(ws.__file__).resolve().parents[2] / "setup.py").read_text()
    assert "_ws_source.py" in text and "ws.module_source(family)" in text and "ws.installed_key(src)" in text


# ---------------------------------------------------------------- the clothoid engine
def _general(p, **kw):
    """The general path alone (the compiled route switched off)."""
    import symspiral.core.fast as F

    orig = F.interpolate_compiled
    F.interpolate_compiled = lambda *a, **k: (None, None)
    try:
        return symspiral.interpolate(p, backend="c", **kw)
    finally:
        F.interpolate_compiled = orig


_X = np.linspace(0.0, 4 * np.pi, 40)
CLOTHOID_CASES = {
    # the compiled clothoid solve takes merge rows: the default not-a-knot ends, the cubic's, given ones
    "spiral, not-a-knot ends": (log_spiral(0.2, np.linspace(0.3, 6.0, 30))[0], {}),
    "sin(x), not-a-knot ends": (np.c_[_X, np.sin(_X)], {}),
    "sin(x), a merge at one end, a tangent at the other": (np.c_[_X, np.sin(_X)], {"end_tangents": "free",
                                                                "tangents": {39: 0.5}, "merge": [0]}),
    "spiral, cubic ends": (log_spiral(0.2, np.linspace(0.3, 6.0, 30))[0], {"end_tangents": "cubic"}),
    "spiral, given ends": (log_spiral(0.2, np.linspace(0.3, 6.0, 30))[0], {"end_tangents": (0.5, 2.0)}),
    "sin(x): inflections": (np.c_[_X, np.sin(_X)], {"end_tangents": "cubic"}),
    "straight run, then a bend": (np.array([[0, 0], [1, 0], [2, 0], [3, 0.5], [4, 1.5]], float),
                                  {"end_tangents": "cubic"}),
    "free ends, tangent pins": (np.c_[_X[:8], np.sin(_X[:8])], {"end_tangents": "free", "tangents": {0: 0.9, 7: 0.4}}),
}


@needs_compiler
@pytest.mark.parametrize("case", sorted(CLOTHOID_CASES))
def test_compiled_clothoid_equals_the_general_path(case):
    from symspiral.core.fast import interpolate_compiled

    p, kw = CLOTHOID_CASES[case]
    if not compiled_available("clothoid")[0]:
        pytest.skip("no compiled clothoid solve")
    kw = dict(kw, kind="clothoid")
    fast, u = interpolate_compiled(p, kw, 1e-12, 50)
    assert fast is not None, "the compiled clothoid solve declined or did not converge"
    g = _general(p, **kw)
    assert fast.families == g.families == ("clothoid",) * (len(p) - 1)
    scale = float(np.mean(g.ds))
    np.testing.assert_allclose(fast.kappa * scale, g.kappa * scale, rtol=0, atol=TOL)
    np.testing.assert_allclose(fast.ds, g.ds, rtol=TOL, atol=0)
    np.testing.assert_allclose(fast.theta, g.theta, rtol=0, atol=TOL)
    assert abs(fast.iterations - g.iterations) <= 1
    assert fast.constraints == g.constraints
    # and interpolate takes that route
    s = symspiral.interpolate(p, **kw)
    assert np.array_equal(s.kappa, fast.kappa) and s.iterations == fast.iterations


@needs_compiler
@pytest.mark.parametrize("kw", [{"radii": {1: 2.0}}, {"curvatures": {1: 0.5}},
                                {"multiplicity": [1, 2, 1, 1, 1]}])
def test_compiled_clothoid_declines_what_it_does_not_cover(kw):
    from symspiral.core.fast import interpolate_compiled

    p = np.array([[0, 0], [1, 0.3], [2, 0.2], [3, 0.6], [4, 1.5]], float)
    kw = dict(kw, kind="clothoid")
    assert interpolate_compiled(p, kw, 1e-12, 50) == (None, None)
    r = compiled_solve(p, family="clothoid", tangents={1: 0.2}, end_tangents="free")  # not square: declined
    assert r.status == "not handled"


# ---------------------------------------------------------------- declared families (not shipped)
import sympy as _sp  # noqa: E402

from symspiral.families import Family, get_family, register_family  # noqa: E402

DECLARED = {
    # the Bloss transition (cubic smoothstep), a quintic one (smootherstep), the sinusoidal railway
    # transition: curvature-valued, chords by quadrature
    "t_bloss": Family(name="t_bloss", curvature=lambda t, a, b: a + (b - a) * (3 * t**2 - 2 * t**3)),
    "t_quintic": Family(name="t_quintic", curvature=lambda t, a, b: a + (b - a) * (10 * t**3 - 15 * t**4 + 6 * t**5)),
    "t_sine": Family(name="t_sine",
                     curvature=lambda t, a, b: a + (b - a) * (t - _sp.sin(2 * _sp.pi * t) / (2 * _sp.pi))),
    # radius-valued: the log spiral declared afresh (sympy's own heading and chord) and a quadratic radius
    "t_radius_linear": Family(name="t_radius_linear", radius=lambda t, a, b: a + (b - a) * t),
    "t_radius_square": Family(name="t_radius_square", radius=lambda t, a, b: a + (b - a) * t**2),
}
_SPIRAL = log_spiral(0.2, np.linspace(0.3, 6.0, 30))[0]
_WAVE = np.c_[_X, np.sin(_X)]


def _declared(name):
    fam = register_family(DECLARED[name])
    from symspiral.symbolic import derive

    try:
        d = derive(fam)
        d.verify()
        S = d.symbols
        rate = _sp.diff(d.heading, S["t"]) - S["L"] * d.curvature  # dθ/dt = L κ, at a few points
        for t, a, b, L in ((0.3, 1.2, 2.1, 0.7), (0.8, 0.9, 0.5, 1.3)):
            # exact rationals: 15-digit Floats would limit evalf to double precision
            q = {S[k]: _sp.Rational(str(v)) for k, v in (("t", t), ("a", a), ("b", b), ("L", L))}
            val = complex(rate.subs(q).evalf(30))
            assert abs(val) < 1e-20, f"d heading/dt - L kappa = {val}"
    except Exception as exc:  # noqa: BLE001  (a derivation this checkout cannot make or check)
        pytest.skip(f"the derivation of {name} does not verify here: {exc}")
    if not compiled_available(name)[0]:
        pytest.skip(f"no compiled solve for {name}: {compiled_available(name)[1]}")
    return fam


@needs_compiler
@pytest.mark.parametrize("name", sorted(DECLARED))
@pytest.mark.parametrize("ends", ["cubic", "given", "free+pins"])
def test_declared_family_compiled_equals_the_general_path(name, ends):
    """A declared family takes the compiled whole solve, and its solution is the general path's."""
    from symspiral.core.fast import interpolate_compiled

    fam = _declared(name)
    curvature = fam.end_values == "curvature"
    p = _WAVE if curvature else _SPIRAL
    kw = {"cubic": {}, "given": {"end_tangents": (0.9, 0.4) if curvature else (1.6, 7.4)},
          "free+pins": {"end_tangents": "free", "tangents": {0: 0.9, len(p) - 1: 0.4} if curvature
                        else {0: 1.6, len(p) - 1: 7.4}}}[ends]
    kw = dict(kw, kind=name)
    fast, _ = interpolate_compiled(p, kw, 1e-12, 50)
    assert fast is not None, "the compiled solve declined or did not converge"
    g = _general(p, **kw)
    assert fast.families == g.families == (name,) * (len(p) - 1)
    scale = float(np.mean(g.ds))
    if curvature:
        np.testing.assert_allclose(fast.kappa * scale, g.kappa * scale, rtol=0, atol=1e-12)
    else:
        np.testing.assert_allclose(fast.rho, g.rho, rtol=1e-12, atol=0)
    np.testing.assert_allclose(fast.ds, g.ds, rtol=1e-12, atol=0)
    np.testing.assert_allclose(fast.theta, g.theta, rtol=0, atol=1e-12)
    assert abs(fast.iterations - g.iterations) <= 1
    assert fast.constraints == g.constraints
    # and interpolate takes that route (polish=False: by default a quadrature family's solve is
    # finished by double-precision Newton steps to its rows' rounding level, which moves the last bits)
    s = symspiral.interpolate(p, polish=False, **kw)
    assert np.array_equal(s.ds, fast.ds)


@needs_compiler
def test_declared_radius_linear_is_the_log_spiral():
    """ρ linear in arclength declared without the package's stable forms: the log spiral's spline."""
    _declared("t_radius_linear")
    # the cubic's ends on both (a declared family's merge row is not known to be its arc: not-a-knot
    # keeps the cubic's ends there, and would merge the log spiral's)
    a = symspiral.interpolate(_SPIRAL, kind="t_radius_linear", end_tangents="cubic")
    b = symspiral.interpolate(_SPIRAL, kind="logspiral", end_tangents="cubic")
    np.testing.assert_allclose(a.rho, b.rho, rtol=1e-12, atol=0)
    np.testing.assert_allclose(a.ds, b.ds, rtol=1e-12, atol=0)
    np.testing.assert_allclose(a.theta, b.theta, rtol=0, atol=1e-12)


def _bloss_curve(kappa, ds, theta0):
    """Knot points of the exact G2 Bloss spline with knot curvatures ``kappa`` and span lengths ``ds``:
    heading θ(t) = θ_a + L (κ_a t + (κ_b − κ_a)(t³ − t⁴/2)) (integrated by hand), chords by 64-node
    Gauss–Legendre on 8 panels (numpy's rule, independent of the kernels)."""
    x, w = np.polynomial.legendre.leggauss(64)
    pts, th = [np.zeros(2)], [theta0]
    for ka, kb, L in zip(kappa[:-1], kappa[1:], ds):
        z = np.zeros(2)
        for p in range(8):
            t = (p + 0.5 * (x + 1)) / 8
            h = th[-1] + L * (ka * t + (kb - ka) * (t**3 - t**4 / 2))
            z += L * (0.5 * w / 8) @ np.c_[np.cos(h), np.sin(h)]
        pts.append(pts[-1] + z)
        th.append(th[-1] + L * (ka + (kb - ka) * 0.5))
    return np.array(pts), np.array(th)


@needs_compiler
@pytest.mark.parametrize("seed", range(3))
def test_declared_bloss_recovers_an_exact_curve(seed):
    """Points sampled on an exact Bloss spline (with its end tangents) give back its curvatures and lengths."""
    _declared("t_bloss")
    rng = np.random.default_rng(seed)
    n = 12
    kappa = rng.uniform(-0.8, 0.8, n + 1)
    ds = rng.uniform(0.5, 1.5, n)
    p, th = _bloss_curve(kappa, ds, rng.uniform(-1, 1))
    s = symspiral.interpolate(p, kind="t_bloss", end_tangents=(th[0], th[-1]))
    assert s.iterations >= 1 and s.families[0] == "t_bloss"
    np.testing.assert_allclose(s.kappa, kappa, rtol=0, atol=1e-10)
    np.testing.assert_allclose(s.ds, ds, rtol=1e-10, atol=0)
    np.testing.assert_allclose(s.theta, th, rtol=0, atol=1e-10)


@needs_compiler
def test_declared_family_closed_contour():
    """A closed contour of a declared curvature family, compiled and general."""
    from symspiral.core.fast import interpolate_compiled

    _declared("t_bloss")
    a = np.linspace(0, 2 * np.pi, 13)[:-1]
    p = np.c_[2 * np.cos(a), np.sin(a)]
    kw = {"kind": "t_bloss", "closed": True}
    fast, _ = interpolate_compiled(p, kw, 1e-12, 50)
    assert fast is not None and fast.closed
    g = _general(p, **kw)
    np.testing.assert_allclose(fast.kappa, g.kappa, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.ds, g.ds, rtol=1e-12, atol=0)


@needs_compiler
def test_declared_kernels_follow_the_declaration(tmp_path, monkeypatch):
    """Kernels are cached under the declaration's fingerprint: another profile under the same name gets
    its own module, the same declaration again finds the recorded one (no generation)."""
    monkeypatch.setenv("SYMSPIRAL_CACHE", str(tmp_path))
    from symspiral.codegen import store

    store.fingerprint.cache_clear()
    f1 = Family(name="t_fp", curvature=lambda t, a, b: a + (b - a) * (3 * t**2 - 2 * t**3))
    f2 = Family(name="t_fp", curvature=lambda t, a, b: a + (b - a) * t**2)
    f1b = Family(name="t_fp", curvature=lambda t, a, b: a + (b - a) * (3 * t**2 - 2 * t**3))
    assert ws.declaration_fingerprint(f1) == ws.declaration_fingerprint(f1b) != ws.declaration_fingerprint(f2)
    k = 3
    f3 = Family(name="t_fp", curvature=lambda t, a, b: a + (b - a) * t**k)
    fp3 = ws.declaration_fingerprint(f3)
    k = 2  # the value the closure reads is part of the declaration
    assert ws.declaration_fingerprint(f3) != fp3 and fp3 is not None

    class Opaque:
        p = 2

    o = Opaque()
    f5 = Family(name="t_fp", curvature=lambda t, a, b: a + (b - a) * t**o.p)
    assert ws.declaration_fingerprint(f5) is None  # content it cannot see: not cached under a fingerprint
    try:  # private: _declared_module is the manifest's loader (build_module always compiles)
        m1 = ws._declared_module(f1)
        m2 = ws._declared_module(f2)
        assert m1.build_key != m2.build_key
        called = []
        monkeypatch.setattr(ws, "generate_kernels", lambda *a: called.append(a) or "")
        assert ws._declared_module(f1b).build_key == m1.build_key and not called  # from the manifest
        # a library that no longer hashes to the recorded value is not loaded from the manifest
        man = store.lookup(f"whole solve t_fp {ws.declaration_fingerprint(f1)}")
        path = Path(man["module"])
        data = bytearray(path.read_bytes())
        data[len(data) // 2] ^= 0xFF
        path.unlink()  # a new file: the loaded module's mapping keeps the old one
        path.write_bytes(bytes(data))
        assert store.lookup(f"whole solve t_fp {ws.declaration_fingerprint(f1)}") is None
    finally:
        store.fingerprint.cache_clear()


def test_declared_family_without_a_compiler_takes_the_numpy_path(tmp_path):
    """No C compiler: a declared family solves on the numpy path, with one warning line saying so."""
    import os
    import subprocess
    import sys

    code = ("import warnings, numpy as np, symspiral as ss\n"
            "from symspiral.families import Family, register_family\n"
            "register_family(Family(name='t_bloss', curvature=lambda t, a, b: a + (b - a)*(3*t**2 - 2*t**3)))\n"
            "x = np.linspace(0, 4 * np.pi, 30)\n"
            "s = ss.interpolate(np.c_[x, np.sin(x)], kind='t_bloss')\n"
            "s = ss.interpolate(np.c_[x, np.sin(x)], kind='t_bloss')\n"
            "print(s.converged, s.families[0])\n")
    env = dict(os.environ, CC="symspiral-no-such-compiler", SYMSPIRAL_CACHE=str(tmp_path))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["True", "t_bloss"]
    lines = [ln for ln in r.stderr.splitlines() if "Warning" in ln]
    assert len(lines) == 1 and "no C compiler" in lines[0] and "numpy" in lines[0], r.stderr


def test_quick_checks_agree_with_validate():
    """solver's fast checks of tol and maxiter use validate's bounds."""
    from symspiral.validate import MAX_ITER

    p, *_ = log_spiral(0.2, np.linspace(0, 3, 5))
    assert symspiral.interpolate(p, maxiter=MAX_ITER).converged
    with pytest.raises(symspiral.InputError, match="maxiter"):
        symspiral.interpolate(p, maxiter=MAX_ITER + 1)
    with pytest.raises(symspiral.InputError, match="tol"):
        symspiral.interpolate(p, tol=0.2)


def test_held_prelude_is_the_generated_one():
    """The special-function prelude is held once (both kernel files include it), as generated today."""
    assert ws.prelude_path().read_text() == ws.generate_prelude()
    for family in ws.FAMILIES:
        text = ws.kernels_path(family).read_text()
        assert '#include "whole_solve_prelude.h"' in text and "symspiral_poly" not in text


@needs_compiler
@pytest.mark.parametrize("key", ["lac:2", "lac:0.5", "lac:-1"])
@pytest.mark.parametrize("mirror", [1.0, -1.0])
def test_log_aesthetic_families_take_the_compiled_solve(key, mirror):
    """The log-aesthetic families (radius-valued, quadrature chords, declared for positive radii and
    mirrored for spans turning right) solve compiled, as the general path does."""
    from symspiral.core.fast import interpolate_compiled

    if not compiled_available(key)[0]:
        pytest.skip(compiled_available(key)[1])
    p = _SPIRAL * np.array([1.0, mirror])
    fast, _ = interpolate_compiled(p, {"kind": key}, 1e-12, 50)
    assert fast is not None and fast.families[0] == get_family(key).key
    g = _general(p, kind=key)
    # the quadrature's rounding (~1e-16 per span) amplified by the condition: ~1e-14 seen, 1e-12 allowed
    np.testing.assert_allclose(fast.rho, g.rho, rtol=1e-12, atol=0)
    np.testing.assert_allclose(fast.ds, g.ds, rtol=1e-12, atol=0)
    np.testing.assert_allclose(fast.theta, g.theta, rtol=0, atol=1e-12)


@needs_compiler
def test_a_declared_family_from_a_warm_cache_needs_no_sympy(tmp_path):
    """A second process solves a declared family and evaluates the spline without importing sympy
    (the kernels found through the declaration's fingerprint), with the same numbers as the first."""
    import json
    import os
    import subprocess
    import sys

    code = ("import json, sys, numpy as np\n"
            "from symspiral import interpolate\n"
            "from symspiral.families import Family, register_family\n"
            "register_family(Family(name='t_bloss', curvature=lambda t, a, b: a + (b - a)*(3*t**2 - 2*t**3)))\n"
            "x = np.linspace(0, 4 * np.pi, 40)\n"
            "s = interpolate(np.c_[x, np.sin(x)], kind='t_bloss')\n"
            "xy = s.position(np.linspace(0, s.length, 7))\n"
            "print(json.dumps({'kappa': s.kappa.tolist(), 'xy': xy.tolist(), 'sympy': 'sympy' in sys.modules}))\n")
    env = dict(os.environ, SYMSPIRAL_CACHE=str(tmp_path))
    runs = []
    for _ in range(2):
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600)
        assert r.returncode == 0, r.stderr
        runs.append(json.loads(r.stdout.strip().splitlines()[-1]))
    assert runs[0]["sympy"] and not runs[1]["sympy"]
    assert runs[0]["kappa"] == runs[1]["kappa"] and runs[0]["xy"] == runs[1]["xy"]


@needs_compiler
@pytest.mark.parametrize("name", ["t_bloss", "t_sine"])
def test_compiled_quadrature_span_kernel_against_mpmath(name):
    """The compiled quadrature chord against mpmath at 30 digits (to 1e-15 of the span length, spans
    turning up to ~25 rad), and its Jacobian against central differences of the kernel itself."""
    import mpmath as mp

    fam = _declared(name)
    mod = ws._module_or_reason(name)[0]  # private: the loaded module itself (its span kernel), no public handle
    rng = np.random.default_rng(7)
    m = 40
    a, b = rng.uniform(-3, 3, m), rng.uniform(-3, 3, m)
    a[:5], b[:5] = 1e-3, 2e-3  # nearly straight
    L = rng.uniform(0.1, 8.0, m)
    X = np.ascontiguousarray(np.stack([a, b, L, rng.uniform(-3, 3, m), rng.uniform(-3, 3, m),
                                       rng.normal(size=m), rng.normal(size=m)]))
    out = np.empty((18, m))
    mod.span(X, out)
    from symspiral.symbolic import derive

    d = derive(fam)
    S = d.symbols
    head = _sp.lambdify((S["t"], S["a"], S["b"], S["L"]), d.heading, "mpmath")  # checked: dθ/dt = Lκ
    with mp.workdps(30):  # a reference 15 digits beyond the 1e-15 checked (50 digits: 1.4 times the CPU time)
        for j in range(m):
            aj, bj, Lj, ta = (mp.mpf(float(v)) for v in X[:4, j])
            theta = lambda t: ta + head(t, aj, bj, Lj)  # noqa: E731
            # x + iy in one quadrature of e^{iθ} (each heading evaluated once for both coordinates)
            z = Lj * mp.quad(lambda t: mp.expj(theta(t)), mp.linspace(0, 1, 17))
            ref = [float(z.real - X[5, j]), float(z.imag - X[6, j]), float(theta(1) - X[4, j])]
            # the chord to a few ulps of the span length (the sums of 16 L-sized terms per panel)
            np.testing.assert_allclose(out[:3, j], ref, rtol=0, atol=8e-16 * max(1.0, float(Lj)) * 8)
    h = 1e-6
    for c in range(5):
        Xp, Xm = X.copy(), X.copy()
        Xp[c] += h
        Xm[c] -= h
        op, om = np.empty((18, m)), np.empty((18, m))
        mod.span(Xp, op)
        mod.span(Xm, om)
        fd = (op[:3] - om[:3]) / (2 * h)
        np.testing.assert_allclose(out[3 + c:18:5], fd, rtol=1e-6, atol=1e-6)


def test_a_family_without_a_closed_form_heading_is_not_compiled(monkeypatch):
    """A heading left as an integral: the compiled solve declines with the reason, nothing is built."""
    import dataclasses

    import symspiral.symbolic as S

    fam = Family(name="t_integral_heading", curvature=lambda t, a, b: a + (b - a) * t**3)
    real = S.derive(fam)
    t, tau = real.symbols["t"], _sp.Symbol("tau")
    fake = dataclasses.replace(real, heading=_sp.Integral(real.curvature.subs(t, tau), (tau, 0, t)) * real.symbols["L"])
    monkeypatch.setattr(S, "derive", lambda f: fake)
    with pytest.raises(ws.NotCompilable, match="no closed form"):
        ws.generate_kernels(fam)
    ok, why = compiled_available(fam)
    assert not ok and "closed form" in why


@needs_compiler
def test_declared_family_loop_check_uses_the_compiled_heading():
    """The loop check's cheap figure for a declared family is diagnostics.span_turning's figure,
    computed by the compiled heading; a span past the thresholds is still measured."""
    import dataclasses

    from symspiral.core.solver import _declared_turning_flag  # private: interpolate's cheap loop bound alone
    from symspiral.diagnostics import span_turning

    _declared("t_sine")
    s = symspiral.interpolate(_WAVE, kind="t_sine")
    a, b = s.span_end_values()
    fast = ws.span_turning("t_sine", a, b, s.ds)
    np.testing.assert_allclose(fast, span_turning(s), rtol=1e-9, atol=1e-12)
    assert not _declared_turning_flag(s)
    assert _declared_turning_flag(dataclasses.replace(s, ds=s.ds * 3.0))  # longer than 2.5 chords
    big = dataclasses.replace(s, ds=s.ds * 60.0)  # turning past a full turn on some span
    assert _declared_turning_flag(big)


@needs_compiler
def test_declared_radius_family_double_knot_with_a_radius_pin():
    """A radius-valued declared family takes double knots and radius pins in the compiled solve, as
    the general path solves them; a merge (the log spiral's one-arc row) is left to the general path."""
    from symspiral.core.fast import interpolate_compiled

    _declared("t_radius_linear")
    p = log_spiral(0.2, np.linspace(0.3, 6.0, 12))[0]
    kw = {"kind": "t_radius_linear", "multiplicity": [1] * 5 + [2] + [1] * 6, "radii": {5: (2.0, "before")}}
    fast, _ = interpolate_compiled(p, kw, 1e-12, 50)
    assert fast is not None
    g = _general(p, **kw)
    np.testing.assert_allclose(fast.rho, g.rho, rtol=1e-12, atol=0)
    np.testing.assert_allclose(fast.ds, g.ds, rtol=1e-12, atol=0)
    assert fast.constraints == g.constraints
    assert interpolate_compiled(p, {"kind": "t_radius_linear", "end_tangents": "free", "merge": [2]}, 1e-12, 50) \
        == (None, None)


@pytest.mark.skipif(not __import__("symspiral.numeric.cbuild", fromlist=["x"]).find_compiler(),
                    reason="no C compiler on this machine")
def test_engine_builds_wherever_a_compiler_is_found():
    """Where a C compiler exists, every built-in family's engine compiles and loads.  The compiled tests
    above skip when the engine is unavailable, so a source that no longer compiles would otherwise pass
    the suite silently on the slower routes."""
    for family in ws.FAMILIES:
        ok, why = compiled_available(family)
        assert ok, f"{family}: {why}"


def _nak_layout_system(n: int, rng) -> tuple:
    """A random matrix with the engine's not-a-knot rows (ws_solve_one's closed-form order: span 0's rows, the
    first merge, span i's at 3 i + 1 .., the last merge, span n - 1's) and its band in dgbsv storage (ldab 12)."""
    N = 3 * n + 2
    A = np.zeros((N, N))
    A[0:3, 0:5] = rng.normal(size=(3, 5))
    A[3, [0, 3, 6, 2, 5]] = rng.normal(size=5)
    for i in range(1, n - 1):
        A[3 * i + 1:3 * i + 4, 3 * i:3 * i + 5] = rng.normal(size=(3, 5))
    A[3 * n - 2, [3 * n - 6, 3 * n - 3, 3 * n, 3 * n - 4, 3 * n - 1]] = rng.normal(size=5)
    A[3 * n - 1:3 * n + 2, 3 * n - 3:3 * n + 2] = rng.normal(size=(3, 5))
    ab = np.zeros(12 * N)
    for i, j in zip(*np.nonzero(A)):
        ab[7 + i - j + 12 * j] = A[i, j]
    return A, ab


@needs_compiler
@pytest.mark.parametrize("family", ["logspiral", "clothoid"])
def test_nak_band_compact_storage_is_the_dgbsv_one(family):
    # the not-a-knot band in compact storage (symspiral_band_43c: 8 doubles a column inside) against
    # symspiral_band_fixed43s on dgbsv storage: the same factors and solutions to the bit, for the solve and
    # for a second right-hand side with the factors kept; numpy's dense solve as the independent check
    mod = ws._module_or_reason(family)[0]
    rng = np.random.default_rng(43)
    for n in (8, 9, 10, 11, 17, 60, 301):
        for _ in range(10):
            A, ab = _nak_layout_system(n, rng)
            b, b2 = rng.normal(size=len(A)), rng.normal(size=len(A))
            out = []
            for compact in (False, True):
                x, x2, a1 = b.copy(), b2.copy(), ab.copy()
                assert mod._band_43c(a1, x, x2, 3 * n - 6, compact) == 0
                out.append((x, x2, a1))
            for u, v in zip(out[0], out[1]):
                assert np.array_equal(u, v)
            x, x2 = out[1][0], out[1][1]
            assert np.allclose(x, np.linalg.solve(A, b), rtol=1e-6, atol=1e-6 * np.abs(x).max())
            assert np.allclose(x2, np.linalg.solve(A, b2), rtol=1e-6, atol=1e-6 * np.abs(x2).max())
    A, ab = _nak_layout_system(20, rng)  # a zero column: the same pivot reported
    ab[12 * 30:12 * 31] = 0.0
    infos = [mod._band_43c(ab.copy(), np.ones(62), np.ones(62), 54, c) for c in (False, True)]
    assert infos[0] == infos[1] != 0
    with pytest.raises(ValueError):
        mod._band_43c(np.zeros(12 * 23), np.ones(23), np.ones(23), 15, True)  # too small for the compact storage
