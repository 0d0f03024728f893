"""The compiled mixed-family solve: ``interpolate(points)`` (kind="auto") on data that inflect, log-spiral and
clothoid spans in one compiled call (``codegen.whole_solve.compiled_solve_mixed``), against the general path
on held-out inflecting sets (sines, noisy ellipse arcs, S-curves, random walks), and verified at 30 digits."""

import warnings

import numpy as np
import pytest

import symspiral as ss
from symspiral.codegen import whole_solve as ws
from symspiral.core import fast
from symspiral.core.problem import build_problem
from symspiral.core.solver import solve

pytestmark = pytest.mark.skipif(not ws.compiled_available(ws.MIXED)[0], reason="no C compiler")


def _sets(seed: int):
    """Held-out inflecting point sets: (name, points)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(6):
        t = np.sort(rng.uniform(0.0, rng.uniform(4.0, 20.0), rng.integers(6, 40)))
        out.append(("sine", np.c_[t, np.sin(t)]))
    for _ in range(6):
        a = np.sort(rng.uniform(0.0, 1.8 * np.pi, rng.integers(5, 21)))
        out.append(("ellipse", np.c_[2 * np.cos(a), np.sin(a)] + rng.normal(0.0, 0.03, (len(a), 2))))
    for _ in range(4):
        t = np.linspace(-2.0, 2.0, rng.integers(6, 30))
        out.append(("S", np.c_[t, np.tanh(2 * t) + 0.01 * rng.normal(size=len(t))]))
    for _ in range(6):
        out.append(("walk", np.cumsum(rng.normal(size=(rng.integers(5, 40), 2)), axis=0)))
    return out


def _mixed_call(p, end="not-a-knot"):
    """The compiled mixed solve of ``p`` as core.fast routes it: (result, frame scale, signs), or None
    where the data do not inflect."""
    h = fast._frame_scale(p)
    q = p / h
    sign = fast._mixed_spans(q)
    if sign is None:
        return None
    clo = sign == 0
    kap = np.zeros(len(p), bool)
    kap[:-1] |= clo
    kap[1:] |= clo
    ends = (end == "not-a-knot" and clo[0] == clo[1] and kap[0] == kap[2],
            end == "not-a-knot" and clo[-1] == clo[-2] and kap[-1] == kap[-3])
    return ws.compiled_solve_mixed(q, sign, merge_ends=ends), h, sign


@pytest.mark.parametrize("end", ["not-a-knot", "cubic"])
def test_compiled_mixed_is_the_general_solve(end):
    """Where the general Newton converges from the general problem's start, the compiled mixed solve
    converges to the same unknowns (frame units) with the same families and knot kinds."""
    compared = 0
    for name, p in _sets(11):
        call = _mixed_call(p, end)
        if call is None:
            continue
        res, h, sign = call
        prob = build_problem(p, end_tangents=end)
        assert tuple(f == "clothoid" for f in prob.families) == tuple(sign == 0), name
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            sol = solve(prob, backend="numpy")
        if not sol.converged:
            continue
        if not res.converged:
            # rough data (random walks): the engine's line search may find no descent where the general
            # Newton's Levenberg-Marquardt steps go on; interpolate continues there from the compiled iterate
            assert name == "walk" and res.status in ("no descent", "iteration cap"), (name, len(p), res.message)
            with warnings.catch_warnings(), np.errstate(all="ignore"):
                warnings.simplefilter("ignore")
                sp = ss.interpolate(p, end_tangents=end)
            assert sp.routes and sp.routes[0] == ("compiled", res.iterations)
            continue
        u, v = np.asarray(res.u), np.asarray(sol.u)
        assert u.shape == v.shape
        scale = np.maximum(np.abs(v), 1.0)
        assert np.max(np.abs(u - v) / scale) < 1e-10, (name, len(p))
        compared += 1
    assert compared >= 12


def test_interpolate_takes_the_mixed_route():
    """``interpolate(points)`` on a sine returns the compiled mixed solve's spline (its unknowns to the bit),
    log spirals and clothoid spans, one run; its splines match the general path's."""
    t = np.linspace(0.0, 6 * np.pi, 100)
    p = np.c_[t, np.sin(t)]
    sp = ss.interpolate(p)
    res, h, sign = _mixed_call(p)
    assert res.converged
    assert sp.families == tuple("clothoid" if s == 0 else "logspiral" for s in sign)
    assert {"clothoid", "logspiral"} <= set(sp.families)
    assert sp.iterations == res.iterations and sp.routes == ()
    np.testing.assert_array_equal(sp.ds, res.ds * h)
    np.testing.assert_array_equal(sp.theta, res.theta)
    gen = ss.interpolate(p, backend="numpy")
    assert gen.families == sp.families and gen.constraints == sp.constraints
    np.testing.assert_allclose(sp.kappa, gen.kappa, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(sp.ds, gen.ds, rtol=1e-12)
    np.testing.assert_allclose(sp.theta, gen.theta, rtol=0, atol=1e-12)


def test_mixed_one_sided_not_a_knot():
    """One end merged, the other with the cubic's tangent (the last span a log spiral after a clothoid span:
    the merge would join two families): the general path's rows and spline, either way round."""
    t = np.linspace(0.35, 3 * np.pi + 0.4, 25)
    fwd = np.c_[t, np.sin(t)]
    for p, kinds in ((fwd, ["merge", "tangent"]), (fwd[::-1].copy(), ["tangent", "merge"])):
        res, h, sign = _mixed_call(p)
        assert res.converged
        gen = ss.interpolate(p, backend="numpy")
        sp = ss.interpolate(p)
        assert [c["kind"] for c in sp.constraints] == kinds
        assert sp.constraints[kinds.index("tangent")]["params"] == \
            pytest.approx(gen.constraints[kinds.index("tangent")]["params"], abs=1e-14)
        assert [c["cols"] for c in sp.constraints] == [c["cols"] for c in gen.constraints]
        assert sp.families == gen.families and sp.routes == ()
        np.testing.assert_allclose(sp.ds, gen.ds, rtol=1e-12)
        np.testing.assert_allclose(sp.kappa, gen.kappa, rtol=1e-10, atol=1e-12)


def test_mixed_verifies_at_30_digits():
    """The compiled mixed splines pass verify at 30 digits (an independent mpmath solve of the same rows)."""
    rng = np.random.default_rng(5)
    t = np.linspace(0.0, 4 * np.pi, 30)
    a = np.sort(rng.uniform(0.0, 1.8 * np.pi, 12))
    for p in (np.c_[t, np.sin(t)], np.c_[2 * np.cos(a), np.sin(a)] + rng.normal(0.0, 0.03, (12, 2))):
        call = _mixed_call(p)
        assert call is not None
        sp = ss.interpolate(p)
        if call[0].converged:
            assert sp.routes == ()
        rep = ss.verify(sp, dps=30)
        assert rep.verified and rep.digits is not None and rep.digits > 13, rep.message


def test_mixed_kernels_are_current():
    """The held mixed kernels equal a fresh generation from the derived expressions."""
    assert ws.kernels_path(ws.MIXED).read_text() == ws.generate_mixed_kernels()


def test_mixed_declines():
    """Data without an inflection, straight runs, other options: not the mixed route."""
    t = np.linspace(0.0, 1.0, 10)
    assert fast._mixed_spans(np.c_[np.cos(t), np.sin(t)]) is None  # one turning direction
    line = np.c_[np.arange(8.0), np.r_[0.0, 0.0, 0.0, 0.0, 0.5, 0.0, -0.5, 0.0]]
    assert fast._mixed_spans(line / 8) is None  # collinear points: straight spans
    p = np.c_[t * 6, np.sin(t * 6)]
    assert fast._mixed_compiled(p, {"tangents": {2: 0.1}}, 1e-12, 50) is None
    assert fast._mixed_compiled(p, {"end_tangents": (0.0, 0.0)}, 1e-12, 50) is None
    res = ws.compiled_solve_mixed(p[:3] / 8, np.zeros(2))
    assert res.status == "not handled"


@pytest.mark.parametrize("maxiter", [0, 1, 2])
def test_mixed_iteration_cap_is_honest(maxiter):
    """Under a cap the compiled mixed run stops where the general Newton does: the same steps and, to
    the printed digits, the same residual (the general path's start and rows)."""
    from symspiral.errors import ConvergenceError

    t = np.linspace(0.0, 6 * np.pi, 50)
    p = np.c_[t, np.sin(t)]
    msgs = []
    for backend in ("auto", "numpy"):
        with pytest.raises(ConvergenceError) as exc:
            ss.interpolate(p, maxiter=maxiter, backend=backend)
        msgs.append(str(exc.value))
    assert msgs[0] == msgs[1]
    assert f"after {maxiter} iterations" in msgs[0]


def test_span_kinds_take_the_mixed_route():
    """``span_kinds`` mixing log spirals and clothoids (on kind "logspiral", "auto" or "clothoid") are solved by
    the compiled mixed solve: one run, the general path's families, rows and spline."""
    from symspiral.core.options import SplineOptions
    from symspiral.core.problem import _interior_sines, inflecting_spans

    t = np.linspace(0.0, 4 * np.pi, 40)
    p = np.c_[t, np.sin(t)]
    infl = np.flatnonzero(inflecting_spans(_interior_sines(p)))
    cases = [{"kind": "logspiral", "span_kinds": {int(i): "clothoid" for i in infl}},
             {"span_kinds": {5: "clothoid", 6: "clothoid"}},
             {"span_kinds": {3: "clothoid"}, "end_tangents": "cubic"}]
    for kw in cases:
        assert fast._span_kinds_compiled(p, SplineOptions.parse(kw), 1e-12, 50)[0] is not None, kw
        sp = ss.interpolate(p, **kw)
        gen = ss.interpolate(p, backend="numpy", **kw)
        assert sp.routes == () and sp.families == gen.families and sp.constraints == gen.constraints, kw
        assert sp.iterations == gen.iterations, kw
        np.testing.assert_allclose(sp.kappa, gen.kappa, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(sp.ds, gen.ds, rtol=1e-12)
    # a log-spiral span over an inflection: declined, and the general path names it
    with pytest.raises(ss.InputError):
        ss.interpolate(p, kind="logspiral", span_kinds={int(infl[0]) + 1: "clothoid"})


#: a 28-point random walk from a sweep of held-out sets, whose mixed not-a-knot run stalls
_WALK28 = np.array([
    (1.3681716986013837, 1.7769346512604225),
    (0.6735783410514674, 0.5966507394108345),
    (-1.1102671371439499, 1.8853739081353469),
    (-1.2462613680307615, 1.18789699413164),
    (-1.3477013746664503, -1.421011478477563),
    (-3.1243344003506324, -0.5372091916048533),
    (-2.7803018464986713, -0.4391296985125288),
    (-3.8339887569230076, 0.09621535035960183),
    (-2.108083431389016, -1.1810528856095295),
    (-2.1462465600067246, -1.6692366139731751),
    (-1.8386347252172253, -1.708661827468011),
    (-2.039254680368575, -2.6444771742253326),
    (-2.1088399345556867, -3.3127683336798217),
    (-2.3092365136571185, -3.430282111022051),
    (-1.7089409940056908, -4.066599442581276),
    (-2.0863611974430616, -3.048632540810173),
    (-2.3586883930627525, -3.3645967613123466),
    (-1.5484182456550908, -3.146070576404068),
    (-1.5111756217741545, -2.97987509123657),
    (-2.8041959276469055, -2.571671442245974),
    (-1.5303979604433013, -2.0417549978376917),
    (-3.136575021268607, -1.8064947001773577),
    (-4.08929993969422, -2.0798343255396308),
    (-4.005390219603181, -3.316864848259205),
    (-2.713284779435174, -3.4285265068961928),
    (-1.9628783894946045, -2.8350466482553474),
    (-0.6595217181854267, -1.683278273975231),
    (-2.1726819084702798, -1.6784673710107332)])


@pytest.mark.parametrize("name", ["hairpin", "stalling walk"])
def test_mixed_run_watched_as_the_general_newton(name):
    """The general Newton's watch applies to the engine's mixed run: a radius knot that collapses to zero
    (the hairpin's knot 0 went to 6e-14, verified as a spline with a pole) or a stalled residual (the walk's
    compiled run went on to the cap, a continuation took a fresh cap and its cap message blocked the
    fallbacks: a ConvergenceError where the general path interpolates) sends the set to the general path
    from its own start, whose spline it then is; the compiled steps are counted first."""
    p = np.array([[0, 0], [1, 0], [2, 0.1], [1, 0.2], [0, 0.3], [1, 0.4]], float) if name == "hairpin" else _WALK28
    assert len(p) == (6 if name == "hairpin" else 28)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = ss.interpolate(p)
        b = ss.interpolate(p, backend="numpy")
    assert a.families == b.families
    assert a.routes[0][0] == "compiled" and a.routes[1][0] == "general: own start"
    assert a.iterations > b.iterations  # the engine's steps, then the general path's
    for name_ in ("rho", "ds", "theta"):
        np.testing.assert_allclose(getattr(a, name_), getattr(b, name_), rtol=1e-9, atol=1e-12)
    assert np.min(np.abs(a.rho)) > 1e-3
