"""Families with span parameters (``Family.span_params``): the cubic-curvature family ``spiro`` of libspiro's
'o' spans and families declared from text with ``span_params``.  One derivation and one compiled kernel set
serve every member; the values are checked against mpmath's quadrature of the declared profile at 30 digits,
the Jacobian against finite differences, and a fresh process evaluating a new 'o' list loads no sympy."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import mpmath as mp
import numpy as np
import pytest

import symspiral as ss
from symspiral.codegen.kernels import family_kernels, kernel_groups
from symspiral.errors import InputError
from symspiral.examples import spiro_path
from symspiral.families import declare_family, get_family


def _mp_curve(kappa, antiderivative, t, L):
    """Heading and canonical position at fraction ``t`` of a span of length L with curvature kappa(τ) (τ in
    [0, 1]) by mpmath at 30 digits: the heading L ∫κ by quadrature, checked against the antiderivative given
    (written here by hand), which the position's quadrature L ∫(cos, sin)(L K(τ)) dτ then uses."""
    with mp.workdps(30):
        t, L = mp.mpf(float(t)), mp.mpf(float(L))  # (a numpy float times an mpf would round to double)
        h = L * mp.quad(kappa, [0, t])
        assert abs(h - L * antiderivative(mp.mpf(t))) <= mp.mpf(10) ** -25 * (1 + abs(h))
        x = L * mp.quad(lambda tt: mp.cos(L * antiderivative(tt)), [0, t])
        y = L * mp.quad(lambda tt: mp.sin(L * antiderivative(tt)), [0, t])
        return float(h), float(x), float(y)


def _cubic(a, b, p, q):
    """κ(t) of a cubic span and its antiderivative K(t) = ∫_0^t κ in mpmath numbers: κ = a + (b − a + p)t +
    (q − p)t² − qt³ expanded by hand, K term by term."""
    with mp.workdps(40):  # the coefficients exact to beyond the 30 digits they are used at
        a, b, p, q = (mp.mpf(float(v)) for v in (a, b, p, q))
        ck = [a, b - a + p, q - p, -q]
        cK = [0] + [c / (j + 1) for j, c in enumerate(ck)]
    return (lambda t: mp.polyval(ck[::-1], t)), (lambda t: mp.polyval(cK[::-1], t))


@pytest.mark.parametrize("backend", ["auto", "numpy"])
def test_spiro_members_against_mpmath_in_one_call(backend):
    """Four spans, each with its own p, q, evaluated in one kernel call (p, q as arrays) and as members: both
    equal mpmath's quadrature of κ(t) = a(1 − t) + bt + t(1 − t)(p + qt) to 1e-12 of the span length."""
    rng = np.random.default_rng(11)
    m = 4
    a, b = rng.uniform(-1.5, 1.5, (2, m))
    p, q = rng.uniform(-8, 8, (2, m))
    L = rng.uniform(0.5, 2.0, m)
    t = rng.uniform(0.1, 1.0, m)
    base = family_kernels("spiro", backend)
    out = base.curve(t, a, b, L, p, q)
    for i in range(m):
        h, x, y = _mp_curve(*_cubic(a[i], b[i], p[i], q[i]), t[i], L[i])
        one = family_kernels(f"spiro:{float(p[i])!r},{float(q[i])!r}", backend).curve(t[i : i + 1], a[i], b[i], L[i])
        for got in (out, one):
            assert abs(got["heading"][i if got is out else 0] - h) <= 1e-12 * L[i]
            assert abs(got["x"][i if got is out else 0] - x) <= 1e-12 * L[i]
            assert abs(got["y"][i if got is out else 0] - y) <= 1e-12 * L[i]
        k = out["curvature"][i]
        assert abs(k - float(_cubic(a[i], b[i], p[i], q[i])[0](t[i]))) <= 1e-13 * (1 + abs(k))


def test_members_share_one_kernel_set():
    """Members are bound views of the declaration's kernels: no derivation or bundle of their own."""
    k1 = family_kernels("spiro:0.25,-1.5", "auto")
    k2 = family_kernels("spiro:-3.0,2.0", "auto")
    assert k1._curve is k2._curve and k1._span is k2._span and k1._quad is k2._quad
    assert k1.family.key == "spiro:0.25,-1.5" and k1.bound == (0.25, -1.5)
    sp = ss.from_spiro(spiro_path(1))
    groups, group = kernel_groups(sp.families)
    assert len(set(sp.families)) == sp.n_spans and len(groups) == 1 and not group.any()
    assert groups[0][1].shape == (2, sp.n_spans)


def test_span_jacobian_against_finite_differences():
    kern = family_kernels("spiro:1.3,-2.1", "auto")
    X = np.array([0.4, -0.3, 1.7, 0.2, 0.9, 1.1, 0.6])[:, None]
    out = kern.span(*X)
    J = out["jacobian"][:, :, 0]
    h = 1e-6
    for j in range(5):
        e = np.zeros((7, 1))
        e[j] = h
        fd = (kern.span(*(X + e))["residual"] - kern.span(*(X - e))["residual"])[:, 0] / (2 * h)
        assert np.allclose(J[:, j], fd, rtol=0, atol=1e-8), j


def test_new_o_list_in_a_fresh_process_loads_no_sympy(tmp_path):
    """After one list has been evaluated (the kernels on disk), a process that evaluates, writes and reads
    a different 'o' list derives and compiles nothing: sympy is never imported."""
    code = textwrap.dedent("""
        import sys, json
        import numpy as np
        import symspiral as ss
        from symspiral.examples import spiro_path
        shift = float(sys.argv[1])
        cps = [(x + shift * i, y, t) for i, (x, y, t) in enumerate(spiro_path(1))]
        sp = ss.from_spiro(cps)
        P = sp.position(np.linspace(0, sp.length, 50))
        back = ss.Spline.from_json(sp.to_json())
        d = float(np.abs(back.position(np.linspace(0, sp.length, 50)) - P).max())
        print(json.dumps({"sympy": "sympy" in sys.modules, "d": d, "fam": sp.families[1]}))
    """)
    env = dict(os.environ)
    runs = [subprocess.run([sys.executable, "-c", code, str(s)], capture_output=True, text=True, env=env, timeout=600)
            for s in (0.0137, 0.0291)]
    outs = []
    for r in runs:
        assert r.returncode == 0, r.stderr[-2000:]
        outs.append(json.loads(r.stdout.strip().splitlines()[-1]))
    assert outs[0]["fam"] != outs[1]["fam"]  # different members
    assert outs[1]["sympy"] is False
    assert outs[1]["d"] <= 1e-9


def test_spline_records_and_the_earlier_key_form():
    """A spline file records p, q per cubic span; the earlier key form spiro:P,Q,lam reads as the same member."""
    sp = ss.from_spiro(spiro_path(1))
    rec = sp.segments[1]
    assert rec["family"] == "spiro" and set(rec) >= {"p", "q"}
    fam = get_family(sp.families[1])
    assert (rec["p"], rec["q"]) == fam.span_values
    P, Q = rec["p"], rec["q"]
    lam = -np.log(max(abs(P), abs(Q)))
    old = get_family(f"spiro:{float(P * np.exp(lam))!r},{float(Q * np.exp(lam))!r},{float(lam)!r}")
    assert np.allclose(old.span_values, (P, Q), rtol=1e-14, atol=0)
    with pytest.raises(InputError, match="finite"):
        get_family("spiro:nan,1")
    with pytest.raises(InputError, match="span parameters"):
        get_family("spiro:1,x")


def test_declared_family_with_span_parameters():
    """declare_family(span_params=...): one kernel set for members with different values, checked against
    mpmath; a spline of such members solves, records its span parameters and reads back."""
    fam = declare_family(curvature="a*(1 - t) + b*t + c*sin(pi*t)", span_params=("c",), name="bump-test")
    assert fam.span_params == ("c",) and fam.span_values is None
    m1, m2 = get_family("bump-test:0.5"), get_family("bump-test", c=-0.75)
    assert m1.key == "bump-test:0.5" and m2.span_values == (-0.75,)
    k1, k2 = family_kernels(m1, "auto"), family_kernels(m2, "auto")
    assert k1._curve is k2._curve
    for mem, c in ((m1, 0.5), (m2, -0.75)):
        h, x, y = _mp_curve(lambda t: mp.mpf(0.3) * (1 - t) + mp.mpf(0.8) * t + c * mp.sin(mp.pi * t),
                            lambda t: mp.mpf(0.3) * t + (mp.mpf(0.8) - mp.mpf(0.3)) / 2 * t**2 + c * (1 - mp.cos(mp.pi * t)) / mp.pi,
                            0.7, 1.4)
        out = family_kernels(mem, "auto").curve(np.array([0.7]), 0.3, 0.8, 1.4)
        assert abs(out["heading"][0] - h) <= 1e-12 and abs(out["x"][0] - x) <= 1e-12 and abs(out["y"][0] - y) <= 1e-12
    pts = np.array([[0.0, 0.0], [1.0, 0.3], [2.1, 0.2], [3.0, 0.7]])
    sp = ss.interpolate(pts, kind=m1.key)
    assert sp.families == (m1.key,) * 3 and sp.residual < 1e-12
    seg = sp.segments[0]
    assert seg["span_params"] == ["c"] and seg["c"] == 0.5
    back = ss.Spline.from_json(sp.to_json())
    s = np.linspace(0, sp.length, 40)
    assert back.families == sp.families
    assert np.abs(back.position(s) - sp.position(s)).max() <= 1e-12 * sp.length


@pytest.mark.parametrize("kw, words", [
    ({"span_params": ("t",)}, ["'t'", "taken"]),
    ({"span_params": ("c", "c")}, ["each name once"]),
    ({"span_params": ("1c",)}, ["identifier"]),
    ({"span_params": ("c",), "params": {"c": 1}}, ["both"]),
])
def test_bad_span_parameters_are_named(kw, words):
    with pytest.raises(InputError) as exc:
        declare_family(curvature="a + (b - a)*t + c*t*(1 - t)", **kw)
    for w in words:
        assert w in str(exc.value), str(exc.value)


def test_member_of_wrong_arity_is_refused():
    declare_family(curvature="a + (b - a)*t + c*t*(1 - t)", span_params=("c",), name="arity-test")
    with pytest.raises(InputError, match="1 span parameters"):
        get_family("arity-test:1,2")


def test_span_parameters_by_keyword_are_taken_by_name():
    """Keywords give a member's span values by name, in any order; unknown or missing names are refused."""
    fam = get_family("spiro")
    names = fam.span_params
    vals = {n: float(i + 2) for i, n in enumerate(names)}
    shuffled = dict(reversed(list(vals.items())))
    assert get_family("spiro", **shuffled).key == get_family("spiro", **vals).key
    assert get_family("spiro", **vals).span_values == tuple(vals[n] for n in names)
    with pytest.raises(InputError, match="unknown: zz"):
        get_family("spiro", zz=1.0, **vals)
    with pytest.raises(InputError, match="missing"):
        get_family("spiro", **{names[0]: 1.0})


def test_spiro_solve_needs_a_step():
    from symspiral.core.spiro_solve import solve_spiro, spiro_system

    with pytest.raises(InputError, match="max_iter"):
        solve_spiro(spiro_system("oooo", True), np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]), max_iter=0)


@pytest.mark.parametrize("name", ["out", "NAN", "sin", "w0", "p_x", "double"])
def test_span_parameter_names_that_c_reserves_are_refused(name):
    """A span parameter becomes an argument of the generated C kernels: a name C or the kernels reserve is
    refused with a clear message (it had made the compile fail and the kernels fall back to numpy)."""
    with pytest.raises(InputError, match="reserved"):
        declare_family(curvature="a + (b - a)*t", span_params=(name,), name=f"reserved-{name.lower()}-test")


def test_kernel_groups_parse_many_members_in_one_pass(monkeypatch):
    """A spline with thousands of distinct members (a Spiro spline's cubic spans) is grouped with one parse of
    the values, not a registry look-up per span; the table equals the members' own values."""
    import symspiral.codegen.kernels as K

    rng = np.random.default_rng(4)
    vals = rng.normal(size=(3000, 2))
    fams = [get_family("spiro", p=float(a), q=float(b)).key for a, b in vals] + ["clothoid"]
    calls = []
    real = K.get_family
    monkeypatch.setattr(K, "get_family", lambda key, **kw: calls.append(key) or real(key, **kw))
    K._kernel_groups.cache_clear()
    groups, group = kernel_groups(fams)
    assert len(calls) < 100  # a few look-ups in all (the kernels' own), against one per member (3,000) before
    g = group[0]
    assert np.all(group[:-1] == g) and group[-1] != g
    assert np.array_equal(groups[g][1][:, :-1], vals.T)
    assert groups[group[-1]][1] is None
