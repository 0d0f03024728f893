"""Reversing, splitting and scaling splines with Spiro 'o' spans (members "spiro:p,q" of a family with span
parameters): the maps of p, q are sympy's, and the new spline is the old curve, run backwards, cut or
scaled, at sampled arclengths — on libspiro's test paths and on seeded random lists, open and closed."""

import dataclasses

import numpy as np
import pytest
import sympy as sym

import symspiral as ss
from symspiral import InputError
from symspiral.examples import spiro_path
from symspiral.families import registry
from symspiral.families.base import SpanMaps
from symspiral.families.spiro import FAMILY, derive_span_maps


def _random_list(seed: int, closed: bool) -> list:
    """A seeded list, mostly 'o' points, with a 'c', a corner 'v' and a straight '[' ']' pair."""
    rng = np.random.default_rng(seed)
    n = 7
    if closed:
        a = 2 * np.pi * (np.arange(n) + rng.uniform(-0.25, 0.25, n)) / n
        P = np.c_[300 * np.cos(a), 200 * np.sin(a)]
    else:
        t = np.linspace(0, 3, n)
        P = np.c_[100 * t, 40 * np.sin(2 * t) + rng.normal(0, 4, n)]
    ty = ["o"] * n
    ty[int(rng.integers(1, n - 3))] = "c"
    ty[n - 3], ty[n - 2] = "[", "]"
    if seed % 2:
        ty[2] = "v"
    if not closed:
        ty[0], ty[-1] = "{", "}"
    return [(float(x), float(y), t) for (x, y), t in zip(P, ty)]


LISTS = {f"path{k}": spiro_path(k) for k in (1, 2, 4, 5)}  # path0 has no cubic span, path3 no solution
LISTS.update({"open-a": _random_list(1, False), "open-b": _random_list(2, False),
              "closed-a": _random_list(3, True), "closed-b": _random_list(4, True)})
_SPLINES: dict = {}


def _spline(name):
    if name not in _SPLINES:
        _SPLINES[name] = ss.from_spiro(LISTS[name])
    return _SPLINES[name]


def _arclengths(sp, per_span=9):
    """Arclengths inside every span and at the knots."""
    t = np.linspace(0.0, 1.0, per_span)
    s = (sp.s[:-1, None] + sp.ds[:, None] * t).ravel()
    return np.clip(s, 0.0, sp.length)


def _close(got, want, scale, tol=1e-12):
    err = float(np.max(np.abs(np.asarray(got) - np.asarray(want))))
    assert err <= tol * scale, (err, scale)


def _scales(sp, s):
    return sp.length, float(np.max(np.abs(sp.curvature(s)))) + 1.0 / sp.length


# ------------------------------------------------------------------------------ the maps, from sympy
def test_declared_maps_are_sympys_derivation():
    """The maps spiro declares (plain arithmetic, so they take symbols) are the ones sympy derives by matching
    the coefficients of the transformed profile, and the end values the geometry gives are the derived ones."""
    d = derive_span_maps()
    S = d["symbols"]
    t0, t1, c, a, b, p, q = (S[k] for k in ("t0", "t1", "c", "a", "b", "p", "q"))
    maps = FAMILY.span_maps
    kappa = FAMILY.curvature
    declared = {"reverse": maps.reverse((p, q)), "restrict": maps.restrict(t0, t1, (p, q)),
                "scale": maps.scale(c, (p, q))}
    ends = {"reverse": (-b, -a), "restrict": (kappa(t0, a, b, p, q), kappa(t1, a, b, p, q)), "scale": (a / c, b / c)}
    for op, (p2, q2) in declared.items():
        assert sym.expand(p2 - d[op]["p"]) == 0, op
        assert sym.expand(q2 - d[op]["q"]) == 0, op
        assert sym.expand(ends[op][0] - d[op]["a"]) == 0, op
        assert sym.expand(ends[op][1] - d[op]["b"]) == 0, op


# ----------------------------------------------------------------------------- the operations
@pytest.mark.parametrize("name", sorted(LISTS))
def test_reverse_is_the_curve_run_backwards(name):
    sp = _spline(name)
    r = sp.reverse()
    s = _arclengths(sp)
    L, K = _scales(sp, s)
    assert r.closed == sp.closed and abs(r.length - L) <= 1e-13 * L
    # a knot belongs to the span that starts there: the arclengths inside the spans, off the knots
    s = s[np.abs(s[:, None] - sp.s[None]).min(axis=1) > 1e-9 * L]
    _close(r.position(L - s), sp.position(s), L)
    _close(r.curvature(L - s), -sp.curvature(s), K)
    _close(r.reverse().position(s), sp.position(s), L)
    fams = [f for f in sp.families if f.startswith("spiro:")]
    assert fams


@pytest.mark.parametrize("name", sorted(LISTS))
def test_split_inside_a_cubic_span_and_at_a_knot(name):
    sp = _spline(name)
    L = sp.length
    cubic = [i for i, f in enumerate(sp.families) if f.startswith("spiro:")] or [0]
    i = cubic[len(cubic) // 2]
    inside = float(sp.s[i] + 0.37 * sp.ds[i])
    knot = float(sp.s[1])
    for cut in (inside, knot):
        s = _arclengths(sp)
        _, K = _scales(sp, s)
        if sp.closed:
            o = sp.split(cut)
            assert not o.closed and abs(o.length - L) <= 1e-12 * L
            u = np.linspace(0, L, 97)
            u = u[np.abs(np.mod(cut + u, L)[:, None] - sp.s[None]).min(axis=1) > 1e-9 * L]
            _close(o.position(u), sp.position(np.mod(cut + u, L)), L)
            _close(o.curvature(u), sp.curvature(np.mod(cut + u, L)), K)
            continue
        first, second = sp.split(cut)
        assert abs(first.length - cut) <= 1e-12 * L and abs(second.length - (L - cut)) <= 1e-12 * L
        u = np.linspace(0, cut, 41)
        _close(first.position(u), sp.position(u), L)
        _close(first.curvature(u[:-1]), sp.curvature(u[:-1]), K)
        u = np.linspace(0, L - cut, 41)
        _close(second.position(u), sp.position(cut + u), L)
        _close(second.curvature(u), sp.curvature(cut + u), K)
    if sp.families[i].startswith("spiro:"):  # inside: the cut span is two cubic spans
        got = sp.split(inside) if sp.closed else sp.split(inside)[1]
        assert sum(f.startswith("spiro:") for f in got.families) >= 1


@pytest.mark.parametrize("name", ["path1", "path4", "open-b", "closed-a"])
@pytest.mark.parametrize("mirror", [False, True])
def test_similarity_scales_the_cubic_spans(name, mirror):
    sp = _spline(name)
    lam, phi = 2.5, 0.7
    R = lam * np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
    if mirror:
        R = R @ np.diag([1.0, -1.0])
    M = np.c_[R, [3.0, -4.0]]
    out = sp.transformed(M)
    s = _arclengths(sp)
    s = s[np.abs(s[:, None] - sp.s[None]).min(axis=1) > 1e-9 * sp.length]
    L, K = _scales(sp, s)
    _close(out.position(lam * s), sp.position(s) @ R.T + M[:, 2], lam * L)
    _close(out.curvature(lam * s), (-1.0 if mirror else 1.0) * sp.curvature(s) / lam, K / lam)


def test_operations_round_trip_through_files():
    sp = _spline("closed-b")
    first = _spline("open-a").split(float(_spline("open-a").s[2] + 0.5 * _spline("open-a").ds[2]))[1]
    for out in (sp.reverse(), sp.split(0.3 * sp.length), first, sp.transformed([[0, -2, 1], [2, 0, 0]])):
        back = ss.Spline.from_json(out.to_json())
        assert back.families == out.families
        s = np.linspace(0, out.length, 53)
        assert np.array_equal(back.position(s), out.position(s))


# ----------------------------------------------------------------------------- the refusal stays
@pytest.fixture
def spiro_declared_as(monkeypatch):
    """Register the spiro family with other maps for one test (its kernels are unchanged)."""
    def use(maps):
        monkeypatch.setitem(registry._REGISTRY, "spiro", dataclasses.replace(FAMILY, span_maps=maps))
        registry._member.cache_clear()
    yield use
    monkeypatch.undo()
    registry._member.cache_clear()


def test_a_family_without_maps_is_refused(spiro_declared_as):
    sp = _spline("path1")
    spiro_declared_as(None)
    for op in (sp.reverse, lambda: sp.split(0.41 * sp.length), lambda: sp.transformed([[2, 0, 0], [0, 2, 0]])):
        with pytest.raises(InputError, match=r"declares no (reverse|restrict|scale) map .*sample the curve"):
            op()
    assert sp.split(float(sp.s[2]))  # at a knot no span changes: no map needed
    spiro_declared_as(SpanMaps(reverse=lambda v: (v[0], v[1]), restrict=FAMILY.span_maps.restrict))
    with pytest.raises(InputError, match="reverse map .* does not reproduce its profile"):
        sp.reverse()
    assert len(sp.split(0.41 * sp.length)) == 2


@pytest.mark.parametrize("name", ["path1", "path5", "open-b", "closed-a"])
def test_reverse_is_the_reversed_lists_spline(name):
    """Independent of the maps: the list run backwards ('{' ↔ '}', '[' ↔ ']'; a closed list from point 0),
    solved from scratch, is the reversed spline."""
    cps = [c for c in LISTS[name] if c[2] != "z"]
    swap = {"{": "}", "}": "{", "[": "]", "]": "["}
    order = cps[::-1] if cps[0][2] == "{" else cps[:1] + cps[:0:-1]
    back = ss.from_spiro([(x, y, swap.get(t, t)) for x, y, t in order])
    r = _spline(name).reverse()
    s = np.linspace(0, r.length, 61)[1:-1]
    _close(back.position(s), r.position(s), r.length, 1e-9)
    _close(back.curvature(s), r.curvature(s), _scales(r, s)[1], 1e-8)


def test_declare_family_takes_span_maps_only_with_span_params():
    with pytest.raises(InputError, match="span_maps"):
        ss.declare_family(curvature="a*(1 - t) + b*t", span_maps=FAMILY.span_maps, register=False)
    with pytest.raises(InputError, match="span_maps is a SpanMaps"):
        ss.declare_family(curvature="a*(1 - t) + b*t + c*t*(1 - t)", span_params=("c",), span_maps=len,
                          register=False)


def test_the_maps_applied_are_the_registered_declarations():
    # a same-profile declaration again replaces the maps: the ones checked and the ones applied must be
    # the new declaration's (the kernels were built for the first; applying its wrong map gave a curve
    # 0.23 off)
    prof = "a*(1 - t) + b*t + c*sin(pi*t)"
    pts = np.array([[0, 0], [1, 0.3], [2, 0.1], [3, 0.6]])
    ss.declare_family(curvature=prof, span_params=("c",), name="ops-redeclared", span_maps=SpanMaps(reverse=lambda v: (v[0],)))
    sp = ss.interpolate(pts, kind="ops-redeclared:0.3")
    with pytest.raises(InputError, match="does not reproduce"):
        sp.reverse()
    ss.declare_family(curvature=prof, span_params=("c",), name="ops-redeclared", span_maps=SpanMaps(reverse=lambda v: (-v[0],)))
    r = sp.reverse()
    s = np.linspace(0, float(sp.length), 41)
    assert np.abs(r.position(s) - sp.position(float(sp.length) - s)).max() < 1e-9 * float(sp.length)


def test_fit_in_a_member_evaluates_with_its_values():
    # the fit's point evaluation had called the member's kernels without its span values (a crash);
    # spiro:0,0 is linear curvature, so exact clothoid-like data fit within tol; no values: a clear error
    t = np.linspace(0.2, 2.5, 60)
    q = np.c_[3 * np.cos(t), np.sin(t)]
    r = ss.fit(q, 1e-2, kind="spiro:0,0")
    assert r.max_distance <= 1e-2 and set(r.spline.families) == {"spiro:0.0,0.0"}
    with pytest.raises(InputError, match="need values"):
        ss.fit(q, 1e-2, kind="spiro")
