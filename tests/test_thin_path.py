"""The thin path of ``interpolate(points)`` (``core.fast.interpolate_thin``) against the general compiled
route (``core.fast.interpolate_compiled``, which any option takes): the same spline to the last bit, and
the same loop warnings; and ``SplineOptions`` parsed once."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

import symspiral
from symspiral.codegen.whole_solve import compiled_available
from symspiral.core import fast
from symspiral.core.options import OPTION_NAMES, SplineOptions
from symspiral.errors import InputError, LoopWarning

needs_compiled = pytest.mark.skipif(not compiled_available()[0], reason="no compiled whole solve here")


def _point_sets():
    rng = np.random.default_rng(26)
    out = []
    for n in (3, 4, 5, 10, 17, 63, 64, 65, 200):  # both sides of the plain-float screen's bound (64 spans)
        lam = np.linspace(0.0, rng.uniform(1.0, 9.0), n)
        b = rng.uniform(0.05, 0.4)
        r = np.exp(b * lam) * rng.uniform(0.01, 1e4)
        out.append(np.c_[r * np.cos(lam), r * np.sin(lam)] + rng.uniform(-1e3, 1e3, 2))
    a = np.linspace(0, np.pi, 6)
    out.append(np.c_[2 * np.cos(a), 2 * np.sin(a)])  # a circle
    out.append(symspiral.examples.points("spiral"))
    out.append(np.array([[0.0, 0.0], [1.0, 0.3], [2.0, 1.5], [2.5, 3.0], [2.6, 5.0]]))
    out.append(np.array([[0, 0], [3, 1], [5, 4], [6, 8]]))  # integers: read as floats
    return out


def _fields(sp):
    return {f.name: getattr(sp, f.name) for f in dataclasses.fields(sp)}


def _same(a, b):
    fa, fb = _fields(a), _fields(b)
    assert fa.keys() == fb.keys()
    for k in fa:
        x, y = fa[k], fb[k]
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            x, y = np.asarray(x), np.asarray(y)
            assert x.shape == y.shape and x.dtype == y.dtype, k
            assert np.array_equal(x.view(np.uint64) if x.dtype == float else x,
                                  y.view(np.uint64) if y.dtype == float else y), k  # bit for bit
        else:
            assert x == y and type(x) is type(y), k


@needs_compiled
@pytest.mark.parametrize("i", range(len(_point_sets())))
def test_thin_path_is_the_compiled_route_bit_for_bit(i):
    p = _point_sets()[i]
    thin = fast.interpolate_thin(p, "auto", 1e-12, 50)
    assert thin is not None, "the thin path declined an ordinary point set"
    general, _ = fast.interpolate_compiled(p, SplineOptions.parse({"end_tangents": "not-a-knot"}), 1e-12, 50)
    _same(thin[0], general)
    _same(symspiral.interpolate(p), general)
    assert symspiral.interpolate(p).to_dict() == general.to_dict()
    # the spline works as any other: evaluation, its derived arrays
    s = np.linspace(0, general.length, 7)
    assert np.array_equal(thin[0].position(s), general.position(s))


@needs_compiled
def test_thin_path_list_input_and_declines():
    p = _point_sets()[3]
    _same(symspiral.interpolate(p.tolist()), symspiral.interpolate(p))
    assert fast.interpolate_thin(p, "numpy", 1e-12, 50) is None  # another back end: the general path
    assert fast.interpolate_thin(p, "auto", 1e-3 + 0j, 50) is None
    bad = p.copy()
    bad[4, 1] = np.nan
    assert fast.interpolate_thin(bad, "auto", 1e-12, 50) is None
    with pytest.raises(InputError, match="point 4 is not finite"):
        symspiral.interpolate(bad)
    assert fast.interpolate_thin(p[:2], "auto", 1e-12, 50) is None
    inflecting = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0], [3.0, 1.0], [4.0, 0.0]])
    assert fast.interpolate_thin(inflecting, "auto", 1e-12, 50) is None  # kind="auto" puts clothoids there
    assert symspiral.interpolate(inflecting).families != ("logspiral",) * 4


@needs_compiled
def test_thin_path_warns_like_the_general_route():
    # four samples of a log spiral whose spline has a span longer than 2.5 chords
    lam = np.array([2.0990385, 5.07564316, 5.62752687, 7.07998753])
    p = np.c_[np.cos(lam), np.sin(lam)] * np.exp(0.36578440543167284 * lam)[:, None]
    with warnings.catch_warnings(record=True) as w1:
        warnings.simplefilter("always")
        try:
            a = symspiral.interpolate(p)
        except symspiral.ConvergenceError:
            pytest.skip("no spline on these points")
    with warnings.catch_warnings(record=True) as w2:
        warnings.simplefilter("always")
        b = symspiral.interpolate(p, end_tangents="not-a-knot")
    _same(a, b)
    assert [str(x.message) for x in w1 if x.category is LoopWarning] == \
        [str(x.message) for x in w2 if x.category is LoopWarning]
    assert fast.interpolate_thin(p, "auto", 1e-12, 50)[1] is True  # the compiled screen sends it to be measured
    assert any(x.category is LoopWarning for x in w1)


def test_options_parsed_once():
    opts = SplineOptions.parse({"kind": "clothoid", "merge": [1]})
    assert SplineOptions.parse(opts) is opts
    assert SplineOptions.parse({}) is SplineOptions.parse(None)
    assert opts.given() == {"kind": "clothoid", "merge": [1]}
    assert set(opts.as_kwargs()) == set(OPTION_NAMES)
    assert opts.replace(kind="auto").given() == {"merge": [1]}
    assert not opts.auto and SplineOptions.parse({}).auto
    with pytest.raises(dataclasses.FrozenInstanceError):
        opts.kind = "auto"
    with pytest.raises(InputError, match="unknown option.*'knd'"):
        SplineOptions.parse({"knd": "clothoid"})
    with pytest.raises(InputError, match="kind must be a family name"):
        SplineOptions.parse({"kind": 3})
    with pytest.raises(InputError, match="end_tangents must be"):
        SplineOptions.parse({"end_tangents": "cubc"})
    with pytest.raises(InputError, match="closed must be True or False"):
        SplineOptions.parse({"closed": "yes"})
    with pytest.raises(InputError, match="unknown option"):
        symspiral.interpolate([[0, 0], [1, 1], [2, 0]], knd=1)


def test_build_problem_takes_the_options_object():
    p = np.array([[0.0, 0.0], [1.0, 0.3], [2.0, 1.5], [2.5, 3.0], [2.6, 5.0]])
    a = symspiral.build_problem(p, SplineOptions.parse({"kind": "clothoid"}))
    b = symspiral.build_problem(p, kind="clothoid")
    assert a.families == b.families and np.array_equal(a.u0, b.u0)
    assert [r.label for r in a.rows] == [r.label for r in b.rows]


@needs_compiled
def test_the_compiled_loop_screen_flags_what_warn_loops_would():
    # the screen (in the engine's thin entry) against its figures in numpy: a span longer than 2.5 chords
    # or turning by more than 2 pi; it may flag a spline within 1e-12 of a threshold (measured then)
    rng = np.random.default_rng(7)
    flagged = 0
    for _ in range(400):
        lam = np.cumsum(rng.uniform(0.05, 3.5, int(rng.integers(4, 9))))
        p = np.c_[np.cos(lam), np.sin(lam)] * np.exp(rng.uniform(0.02, 0.4) * lam)[:, None]
        r = fast.interpolate_thin(p, "auto", 1e-12, 50)
        if r is None:
            continue
        sp = r[0]
        length = sp.ds / (2.5 * np.hypot(*np.diff(p, axis=0).T))
        turn = np.abs(np.diff(sp.theta)) / (2 * np.pi)
        exact = bool((length > 1).any() or (turn > 1).any())
        near = bool((np.abs(length - 1) < 1e-11).any() or (np.abs(turn - 1) < 1e-11).any())
        assert r[1] == exact or (near and r[1]), (lam, r[1], exact)
        flagged += exact
    assert flagged >= 5  # the sets do reach the thresholds


# ----------------------------------------------------------------------------- open clothoid splines
def _clothoid_sets():
    """Exact curves sampled sparsely and densely (log spirals, sines, S-curves), random walks, three
    points, integers: the thin path's cases and its declines (non-convergence, near-loops)."""
    rng = np.random.default_rng(12)
    out = [p for p in _point_sets()]
    for n in (3, 4, 6, 10, 13, 31, 32, 33, 64, 65):
        x = np.linspace(0, rng.uniform(2, 20), n)
        out.append(np.c_[x, np.sin(x)] * rng.uniform(0.1, 100) + rng.uniform(-50, 50, 2))
        x = np.linspace(-3, 3, n)
        out.append(np.c_[x, np.tanh(x)])
        out.append(np.cumsum(rng.normal(size=(n, 2)), axis=0))
    out.append(_NO_NAK)
    out.append(_TURN_BACK_DECLINED)
    out.append(_TURN_BACK)
    return out


#: no not-a-knot clothoid spline found: the general path, then the cubic's ends
_NO_NAK = np.c_[np.linspace(0, 6 * np.pi, 10), np.sin(np.linspace(0, 6 * np.pi, 10))]
#: the data turn back at point 2 (the chords into and out of it opposite); the compiled run does not converge
_TURN_BACK_DECLINED = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
#: the data turn back at point 2 too, and the thin path solves it: no span near a loop (lengths up to 2.1
#: chords, turning up to 0.99 of a turn), so the turn-back alone flags it
_TURN_BACK = np.array([[0.0, -1.0], [0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [0.0, 1.0]])


@needs_compiled
@pytest.mark.parametrize("i", range(len(_clothoid_sets())))
def test_thin_clothoid_is_the_compiled_route_bit_for_bit(i):
    p = _clothoid_sets()[i]
    general, it = fast.interpolate_compiled(p, SplineOptions.parse({"kind": "clothoid"}), 1e-12, 50)
    thin = fast.interpolate_thin_clothoid(p, "auto", 1e-12, 50)
    if general is None:  # the compiled run did not converge: declined, and interpolate goes on as it did
        assert thin is None and it is not None
    elif thin is None:  # declined: a span near a loop (interpolate solves again from another start)
        d = np.diff(p, axis=0)
        near = (general.ds > 2.5 * (1 - 2e-12) * np.hypot(d[:, 0], d[:, 1])) | \
            (general.ds * np.maximum(np.abs(general.kappa[:-1]), np.abs(general.kappa[1:])) > 2 * np.pi * (1 - 2e-12))
        assert near.any()
    else:
        _same(thin[0], general)
        assert thin[0].to_dict() == general.to_dict()
    # interpolate, whatever route it took: the spline of the options' route (the thin path switched off)
    with warnings.catch_warnings(record=True) as w1:
        warnings.simplefilter("always")
        try:
            a = symspiral.interpolate(p, kind="clothoid")
        except symspiral.ConvergenceError as e:
            a = str(e)
    with warnings.catch_warnings(record=True) as w2:
        warnings.simplefilter("always")
        try:
            b = symspiral.interpolate(p, SplineOptions.parse({"kind": "clothoid"}))  # no thin path for an object
        except symspiral.ConvergenceError as e:
            b = str(e)
    if isinstance(a, str):
        assert a == b
    else:
        _same(a, b)
    assert [str(x.message) for x in w1] == [str(x.message) for x in w2]


@needs_compiled
def test_thin_clothoid_takes_what_the_route_takes():
    sp = symspiral.interpolate(_NO_NAK, kind="clothoid")
    assert sp.routes[0][0] == "compiled" and sp.routes[-1][0] == "cubic ends"  # declined: the route went on
    q = np.array([[0, 0], [3, 1], [5, 4], [6, 8]])  # integers, and a list
    _same(symspiral.interpolate(q, kind="clothoid"), symspiral.interpolate(q.astype(float), kind="clothoid"))
    _same(symspiral.interpolate(q.tolist(), kind="clothoid"), symspiral.interpolate(q.astype(float), kind="clothoid"))
    assert fast.interpolate_thin_clothoid(q[:2].astype(float), "auto", 1e-12, 50) is None
    assert fast.interpolate_thin_clothoid(q.astype(float), "numpy", 1e-12, 50) is None
    bad = q.astype(float)
    bad[2, 0] = np.inf
    assert fast.interpolate_thin_clothoid(bad, "auto", 1e-12, 50) is None
    with pytest.raises(InputError, match="point 2 is not finite"):
        symspiral.interpolate(bad, kind="clothoid")
    # the data turn back at point 2: declined where the compiled run does not converge, and where the thin
    # path solves it, flagged by the turn-back alone (no span near a loop), so that interpolate measures the
    # spline as the route does (_warn_loops: its turn-back warning)
    assert fast.interpolate_thin_clothoid(_TURN_BACK_DECLINED, "auto", 1e-12, 50) is None
    r = fast.interpolate_thin_clothoid(_TURN_BACK, "auto", 1e-12, 50)
    assert r is not None and r[1] is True
    chord = np.hypot(*np.diff(_TURN_BACK, axis=0).T)
    turns = r[0].ds * np.maximum(np.abs(r[0].kappa[:-1]), np.abs(r[0].kappa[1:])) / (2 * np.pi)
    assert (r[0].ds < 2.4 * chord).all() and (turns < 1).all()  # the loop figures do not flag it
    with pytest.warns(LoopWarning, match="turn back by 180 degrees at point 2"):
        symspiral.interpolate(_TURN_BACK, kind="clothoid")


@needs_compiled
def test_thin_clothoid_python_calls():
    import sys

    p = _clothoid_sets()[20]
    symspiral.interpolate(p, kind="clothoid")
    calls = [0]

    def prof(frame, event, arg):
        calls[0] += event in ("call", "c_call")

    sys.setprofile(prof)
    try:
        symspiral.interpolate(p, kind="clothoid")
    finally:
        sys.setprofile(None)
    assert fast.interpolate_thin_clothoid(p, "auto", 1e-12, 50) is not None
    assert calls[0] < 40  # the compiled route took about 340


@needs_compiled
@pytest.mark.parametrize("kind", [None, "clothoid"])
def test_closed_false_said_takes_the_thin_path(kind, monkeypatch):
    # closed=False is the default: interpolate takes the thin path it takes without it, the same spline
    p = _point_sets()[8]
    kw = {} if kind is None else {"kind": kind}
    plain = symspiral.interpolate(p, **kw)
    name = "interpolate_thin" if kind is None else "interpolate_thin_clothoid"
    seen = []
    thin = getattr(fast, name)
    monkeypatch.setattr(fast, name, lambda *a, **k: seen.append(1) or thin(*a, **k))
    said = symspiral.interpolate(p, closed=False, **kw)
    assert seen == [1]
    _same(said, plain)
    general, _ = fast.interpolate_compiled(p, SplineOptions.parse({"end_tangents": "not-a-knot", **kw}), 1e-12, 50)
    _same(said, general)
