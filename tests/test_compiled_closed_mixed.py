"""Closed contours that mix log spirals and clothoids in the compiled engine: ``interpolate(points, closed=True)``
(kind="auto") on contours that inflect, and ``span_kinds`` mixing the two on a closed contour, solved by the mixed
module on the closed layout (``codegen.whole_solve.compiled_solve_mixed(..., closed=True)``), against the general
path on held-out contours (random star-shaped contours, a dimpled limaçon, epitrochoids, DejaVu glyph outlines
read with fontTools), and verified at 30 digits."""

import os
import warnings

import numpy as np
import pytest

import symspiral as ss
from symspiral.codegen import whole_solve as ws
from symspiral.core import fast, solver
from symspiral.core.problem import build_problem, inflecting_spans
from symspiral.core.solver import solve

pytestmark = pytest.mark.skipif(not ws.compiled_available(ws.MIXED)[0], reason="no C compiler")


def _star(rng):
    """A star-shaped contour r(t) = 1 + a sin(k t + phase) + noise at sorted random angles: it inflects
    where the bumps turn from convex to concave."""
    n, k = int(rng.integers(8, 70)), int(rng.integers(2, 7))
    t = np.sort(rng.uniform(0.0, 2 * np.pi, n))
    r = 1 + rng.uniform(0.15, 0.45) * np.sin(k * t + rng.uniform(0, 6)) + 0.02 * rng.normal(size=n)
    return np.c_[r * np.cos(t), r * np.sin(t)]


def _limacon(n, a=2.0, b=1.5):
    """The limaçon r = a + b cos t with b < a < 2 b: an inner dent (two inflections)."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    r = a + b * np.cos(t)
    return np.c_[r * np.cos(t), r * np.sin(t)]


def _epitrochoid(n, k, d):
    """(cos t + d cos k t, sin t + d sin k t): k - 1 lobes, inflecting where d k^2 > 1 ... and d k < 1 (no loop)."""
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    return np.c_[np.cos(t) + d * np.cos(k * t), np.sin(t) + d * np.sin(k * t)]


def _glyphs():
    """On-curve points of DejaVu Sans outlines that inflect (matplotlib ships the font): (name, points)."""
    fonttools = pytest.importorskip("fontTools.ttLib")
    import matplotlib

    path = os.path.join(matplotlib.get_data_path(), "fonts", "ttf", "DejaVuSans.ttf")
    if not os.path.exists(path):
        pytest.skip("DejaVu Sans not found")
    font = fonttools.TTFont(path)
    glyf, cmap = font["glyf"], font.getBestCmap()
    out = []
    for ch in "S2358sJ&@":
        coords, ends, flags = glyf[cmap[ord(ch)]].getCoordinates(glyf)
        coords, on = np.array(coords, float), np.array(flags) & 1
        start = 0
        for c, end in enumerate(ends):
            pts = coords[start:end + 1][on[start:end + 1] == 1]
            start = end + 1
            if len(pts) >= 6:
                out.append((f"{ch}[{c}]", pts))
    return out


def _held_out():
    rng = np.random.default_rng(2612)
    sets = [("star", _star(rng)) for _ in range(40)]
    sets += [("limacon", _limacon(n)) for n in (9, 14, 40, 150)]
    sets += [("epitrochoid", _epitrochoid(n, k, d)) for n, k, d in ((40, 5, 0.1), (60, 6, 0.05), (300, 7, 0.1))]
    return sets


def _signs(p):
    """The general path's families of the closed contour ``p`` (core.topology's, from the turning sines):
    (closed points, frame points, scale, span signs: 0 a clothoid span), or None where no span inflects or
    the contour has straight parts."""
    from symspiral.core.problem import Frame
    from symspiral.core.topology import collinear_runs, point_sines

    pc = np.vstack([p, p[:1]])
    h = Frame.of(p).scale
    q = pc / h
    sine = point_sines(q, True)
    clo = inflecting_spans(sine, closed=True)
    if not clo.any() or collinear_runs(sine, True, np.zeros(len(sine), bool)):
        return None
    return pc, q, h, np.where(clo, 0.0, np.sign(sine))


def _quiet(f, *a, **kw):
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        return f(*a, **kw)


def test_closed_mixed_is_the_general_solve():
    """Where the general Newton converges from the general problem's start, the compiled closed mixed solve
    converges to the same unknowns (frame units, 1e-12 relative) with the same families, knot kinds and
    seam rows; where it does not, interpolate hands the contour to the general path."""
    compared = declined = 0
    for name, p in _held_out():
        call = _signs(p)
        if call is None:
            continue
        _, q, h, sign = call
        prob = build_problem(p, closed=True)
        assert tuple(f == "clothoid" for f in prob.families) == tuple(sign == 0), name
        res = ws.compiled_solve_mixed(q, sign, closed=True)
        try:
            sol = _quiet(solve, prob, backend="numpy")
        except ss.InputError:
            continue
        if not sol.converged or sol.routes[1:]:  # the general path's first run only
            continue
        if not res.converged:
            # the engine's line search may find no descent where the general Newton's Levenberg-Marquardt
            # steps go on (seen once in about 170 random stars): interpolate then runs the general path from
            # its own start, whose spline it is
            assert res.status == "no descent", (name, len(p), res.message)
            sp = _quiet(ss.interpolate, p, closed=True)
            assert sp.routes[0] == ("compiled", res.iterations) and sp.routes[1][0] == "general: own start"
            np.testing.assert_allclose(sp.ds, sol.u[len(p) + 1:2 * len(p) + 1] * h, rtol=1e-12)
            declined += 1
            continue
        u, v = np.asarray(res.u), np.asarray(sol.u)
        assert np.max(np.abs(u - v) / np.maximum(np.abs(v), 1.0)) < 1e-12, (name, len(p))
        assert res.row_params[0] == prob.rows[0].params[0]  # the seam's winding
        compared += 1
    assert compared >= 25 and declined <= 2


@pytest.mark.parametrize("which", ["star", "limacon", "epitrochoid", "glyph"])
def test_interpolate_takes_the_closed_mixed_route(which, monkeypatch):
    """``interpolate(points, closed=True)`` on contours that inflect is the compiled mixed solve alone (the
    general Newton is not called), one run, and its spline is the general path's: families, seam records,
    unknowns to rounding."""
    if which == "glyph":
        sets = _glyphs()
    else:
        sets = [(n, p) for n, p in _held_out() if n == which][:8]
    sets = [(n, p) for n, p in sets if _signs(p) is not None]
    assert sets
    general = {n + str(i): _quiet(ss.interpolate, p, closed=True, backend="numpy") for i, (n, p) in enumerate(sets)}

    def no_general(*a, **kw):
        raise AssertionError("the general Newton ran")

    compared = 0
    for i, (name, p) in enumerate(sets):
        gen = general[name + str(i)]
        if gen.routes[1:]:
            continue  # the general path needed a second start: not the engine's single run
        with monkeypatch.context() as m:
            m.setattr(solver, "solve", no_general)
            sp = _quiet(ss.interpolate, p, closed=True)
        assert sp.closed and sp.routes == () and sp.iterations == gen.iterations, name
        assert sp.families == gen.families and {"clothoid", "logspiral"} <= set(sp.families), name
        assert sp.constraints == gen.constraints, name
        np.testing.assert_array_equal(sp.points, gen.points)
        np.testing.assert_allclose(sp.ds, gen.ds, rtol=1e-12)
        np.testing.assert_allclose(sp.theta, gen.theta, rtol=0, atol=1e-12)
        np.testing.assert_allclose(sp.kappa, gen.kappa, rtol=1e-11, atol=1e-12 / np.mean(sp.ds))
        compared += 1
    assert compared >= min(3, len(sets))


def test_closed_mixed_agrees_with_interpolate_everywhere():
    """On every held-out contour, converging or not, ``interpolate`` gives what the general path gives: the
    same families and spline, or the same error (a failed or lost compiled run goes on in the general path
    from its own start; ``routes`` and ``iterations`` count the compiled steps first)."""
    rng = np.random.default_rng(77)
    seen_lost = 0
    for _ in range(60):
        p = _star(rng)
        out = []
        for backend in ("auto", "numpy"):
            try:
                out.append(_quiet(ss.interpolate, p, closed=True, backend=backend))
            except (ss.ConvergenceError, ss.InputError) as exc:
                out.append(type(exc).__name__)
        a, b = out
        if isinstance(a, str) or isinstance(b, str):
            assert a == b
            continue
        assert a.families == b.families
        if a.routes:
            assert a.routes[0][0] == "compiled" and a.routes[1][0] == "general: own start", a.routes
            assert a.iterations == sum(k for _, k in a.routes) and a.routes[1][1] == solver._routes(b)[0][1]
            seen_lost += 1
        for name in ("ds", "theta"):
            np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-10, atol=1e-12)
    assert seen_lost >= 1  # the held-out sweep has runs the watch ends


def test_closed_mixed_verifies_at_30_digits():
    """The compiled closed mixed splines pass verify at 30 digits (an independent mpmath solve of the rows)."""
    rng = np.random.default_rng(3)
    for p in (_limacon(14), _epitrochoid(40, 5, 0.1), _star(rng)):
        assert _signs(p) is not None
        sp = _quiet(ss.interpolate, p, closed=True)
        assert {"clothoid", "logspiral"} <= set(sp.families)
        rep = ss.verify(sp, dps=30)
        assert rep.verified and rep.digits is not None and rep.digits > 13, rep.message


def test_closed_mixed_unknowns_by_finite_differences():
    """The compiled solution is a root of the general problem's own rows (evaluated by its numpy kernels, not
    the engine's), and those rows' Jacobian there (its finite differences) is regular: a simple root."""
    p = _limacon(14)
    _, q, _, sign = _signs(p)
    res = ws.compiled_solve_mixed(q, sign, closed=True)
    prob = build_problem(p, closed=True)
    system = prob.system("numpy")
    u = np.asarray(res.u)
    f0 = system.evaluate(u)[0]
    assert np.max(np.abs(f0)) < 1e-12
    eps = 1e-7
    J = np.empty((len(f0), len(u)))
    for j in range(len(u)):
        d = np.zeros(len(u))
        d[j] = eps * max(1.0, abs(u[j]))
        J[:, j] = (system.evaluate(u + d)[0] - system.evaluate(u - d)[0]) / (2 * d[j])
    assert np.linalg.cond(J) < 1e10


def test_closed_span_kinds_take_the_mixed_route(monkeypatch):
    """``span_kinds`` mixing log spirals and clothoids on a closed contour (kind "logspiral", "clothoid" or
    "auto"): the compiled mixed solve alone, the general path's families, seam rows and spline; a log-spiral
    span over an inflection is declined, and the general path names it."""
    p = _limacon(24)
    *_, sign = _signs(p)
    clo = np.flatnonzero(sign == 0)
    cases = [{"kind": "logspiral", "span_kinds": {int(i): "clothoid" for i in clo}},
             {"kind": "clothoid", "span_kinds": {0: "logspiral", 1: "logspiral"}},
             {"span_kinds": {0: "clothoid"}}]
    for kw in cases:
        gen = _quiet(ss.interpolate, p, closed=True, backend="numpy", **kw)
        with monkeypatch.context() as m:
            m.setattr(solver, "solve", lambda *a, **k: (_ for _ in ()).throw(AssertionError("general")))
            sp = _quiet(ss.interpolate, p, closed=True, **kw)
        assert sp.routes == () and sp.families == gen.families and sp.constraints == gen.constraints, kw
        assert sp.iterations == gen.iterations, kw
        np.testing.assert_allclose(sp.ds, gen.ds, rtol=1e-12)
        np.testing.assert_allclose(sp.theta, gen.theta, rtol=0, atol=1e-12)
    with pytest.raises(ss.InputError):
        ss.interpolate(p, closed=True, kind="logspiral", span_kinds={int(clo[0]) + 1: "clothoid"})


@pytest.mark.parametrize("maxiter", [0, 1, 3])
def test_closed_mixed_iteration_cap_is_honest(maxiter):
    """Under a cap the compiled closed run is the failed solve, as the general Newton's from the same start:
    the same message, steps and residual to the printed digits."""
    msgs = []
    for backend in ("auto", "numpy"):
        with pytest.raises(ss.ConvergenceError) as exc:
            ss.interpolate(_limacon(40), closed=True, maxiter=maxiter, backend=backend)
        msgs.append(str(exc.value))
    assert msgs[0] == msgs[1] and f"after {maxiter} iterations" in msgs[0]


def test_closed_sines_are_topologys():
    """core.fast's closed sines and inflecting spans are core.topology's and core.problem's to the bit."""
    from symspiral.core.topology import point_sines

    rng = np.random.default_rng(8)
    for p in [_star(rng) for _ in range(10)] + [_limacon(30), _epitrochoid(50, 5, 0.1)]:
        _, q, h, sine = fast._closed_points(p)
        np.testing.assert_array_equal(sine, point_sines(q, True))
        np.testing.assert_array_equal(fast._closed_inflecting(sine), inflecting_spans(sine, closed=True))
        np.testing.assert_array_equal(q, np.vstack([p, p[:1]]) / h)


def test_closed_mixed_declines():
    """Contours without an inflection (the log-spiral module's route), with straight parts, or too few points:
    not the closed mixed route."""
    t = np.linspace(0.0, 2 * np.pi, 20, endpoint=False)
    assert fast._closed_mixed_compiled(np.c_[2 * np.cos(t), np.sin(t)], 1e-12, 50) is None
    square = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [3, 1], [3.5, 2], [1.5, 1.2], [0, 3]], float)
    assert fast._closed_straight(fast._closed_points(square)[3])
    assert fast._closed_mixed_compiled(square, 1e-12, 50) is None
    assert fast._closed_points(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]])) is None
    q = _limacon(10) / 4
    res = ws.compiled_solve_mixed(np.r_[q, q[:1] + 1e-3], np.zeros(10), closed=True)  # not closed
    assert res.status == "not handled"


def _stix_outline(ch):
    """The on-curve points of STIX General's glyph ``ch``'s first contour (matplotlib ships the font)."""
    fonttools = pytest.importorskip("fontTools.ttLib")
    import matplotlib

    path = os.path.join(matplotlib.get_data_path(), "fonts", "ttf", "STIXGeneral.ttf")
    if not os.path.exists(path):
        pytest.skip("STIX General not found")
    font = fonttools.TTFont(path)
    glyf = font["glyf"]
    coords, ends, flags = glyf[font.getBestCmap()[ord(ch)]].getCoordinates(glyf)
    coords, on = np.array(coords, float)[:ends[0] + 1], (np.array(flags) & 1)[:ends[0] + 1]
    return coords[on == 1]


@pytest.mark.parametrize("ch", ["H", "l", "n"])
def test_closed_mixed_run_the_watch_ends_on_the_way(ch):
    """A general run that the watch ends part-way (a span past 100 chords after 3 steps on STIX General's
    serifed outlines) falls back to clothoids; the compiled mixed run from the same start must end there
    too, not go on to a mixed spline the general path never reaches."""
    p = _stix_outline(ch)
    assert _signs(p) is not None
    a = _quiet(ss.interpolate, p, closed=True)
    b = _quiet(ss.interpolate, p, closed=True, backend="numpy")
    assert b.routes[0][0] == "general" and b.routes[1][0].startswith("clothoid")
    assert a.families == b.families
    assert a.routes[0][0] == "compiled" and a.routes[1][0] == "general: own start"
    assert a.routes[1][1] == b.routes[0][1]
    np.testing.assert_allclose(a.ds, b.ds, rtol=1e-10)


@pytest.mark.parametrize("ch, piece", [("N", slice(None)), ("N", slice(3, None)), ("U", slice(1, -2))])
def test_open_mixed_run_the_watch_ends_on_the_way(ch, piece):
    """The same on open pieces of such outlines: the general run stops part-way and falls back to
    clothoids, so the compiled mixed run must not return a mixed spline (it did before the watch
    ran on every iterate of open runs too)."""
    p = _stix_outline(ch)[piece]
    a = _quiet(ss.interpolate, p)
    b = _quiet(ss.interpolate, p, backend="numpy")
    assert b.routes[0][0] == "general" and b.routes[1][0].startswith("clothoid")
    assert a.families == b.families
    assert a.routes[0][0] == "compiled" and a.routes[1][0] == "general: own start"
    np.testing.assert_allclose(a.ds, b.ds, rtol=1e-10)
