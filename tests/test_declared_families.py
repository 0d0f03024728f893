"""Families the package does not ship: derived right (against mpmath at 50 digits), solved, read back.

The truth is independent of the derivation: mpmath quadrature of the declared profile at 50 digits,
the profile itself evaluated on a solved spline against curvature from finite differences of its
positions, and the log-spiral family against the same curve declared by its curvature.
"""

from __future__ import annotations

import json
import subprocess
import sys

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

import symspiral as ss
from symspiral import Family, derive
from symspiral.codegen.kernels import family_kernels
from symspiral.errors import InputError
from symspiral.symbolic.poles import check_span_poles

PI = sp.pi

#: (name, end values, profile as text, profile as a callable of (t, a, b) for mpmath)
PROFILES = [
    ("radius-quadratic", "radius", "a + (b - a)*t**2", lambda t, a, b: a + (b - a) * t**2),
    ("railway-sine", "curvature", "a + (b - a)*(t - sin(2*pi*t)/(2*pi))",
     lambda t, a, b: a + (b - a) * (t - mp.sin(2 * mp.pi * t) / (2 * mp.pi))),
    ("bloss-curvature", "curvature", "a + (b - a)*(3*t**2 - 2*t**3)", lambda t, a, b: a + (b - a) * (3 * t**2 - 2 * t**3)),
    ("bloss-radius", "radius", "a + (b - a)*(3*t**2 - 2*t**3)", lambda t, a, b: a + (b - a) * (3 * t**2 - 2 * t**3)),
    ("cubic-radius", "radius", "a + (b - a)*t**3", lambda t, a, b: a + (b - a) * t**3),
    ("exp-curvature", "curvature", "a + (b - a)*(exp(t) - 1)/(E - 1)",
     lambda t, a, b: a + (b - a) * (mp.exp(t) - 1) / (mp.e - 1)),
    ("rational-logspiral", "curvature", "a*b/(b + (a - b)*t)", lambda t, a, b: a * b / (b + (a - b) * t)),
    ("sqrt-radius", "radius", "sqrt(a**2 + (b**2 - a**2)*t)", lambda t, a, b: mp.sqrt(a**2 + (b**2 - a**2) * t)),
]
IDS = [p[0] for p in PROFILES]


def _family(spec):
    name, kind, text, _ = spec
    return ss.declare_family(**{kind: text}, positive_only=name == "sqrt-radius")


def _truth_heading(spec, a, b, L, t):
    name, kind, _, f = spec
    with mp.workdps(50):
        a, b, L, t = (mp.mpf(v) for v in (a, b, L, t))
        if name == "sqrt-radius":  # declared for positive radii: a right turn is the mirror image
            g, sg = f, mp.sign(a)
            f = lambda q, a, b: sg * g(q, abs(a), abs(b))  # noqa: E731
        k = (lambda q: 1 / f(q, a, b)) if kind == "radius" else (lambda q: f(q, a, b))
        return L * mp.quad(k, mp.linspace(0, t, 5))


def _spans(kind, rng, m=12):
    a = rng.uniform(0.4, 2.5, m)
    ratio = np.concatenate([[1.0, 1 + 1e-9, 1 - 1e-7], rng.uniform(0.3, 3.0, m - 3)])
    b = a * ratio
    sign = np.where(np.arange(m) % 2, -1.0, 1.0)
    return a * sign, b * sign, rng.uniform(0.3, 2.5, m)


@pytest.mark.parametrize("spec", PROFILES, ids=IDS)
def test_kernel_heading_equals_mpmath_quadrature_of_the_profile(spec):
    """The heading the kernels use, at both turning senses, the circle and near it, against 50 digits."""
    fam = _family(spec)
    d = derive(fam)
    assert d.heading != 0 and d.heading.has(sp.Symbol("t", positive=True))
    k = family_kernels(fam, "numpy")
    rng = np.random.default_rng(3)
    a, b, L = _spans(fam.end_values, rng)
    for t in (0.37, 1.0):
        got = k.curve(np.full(a.shape, t), a, b, L)["heading"]
        for i in range(len(a)):
            ref = _truth_heading(spec, a[i], b[i], L[i], t)
            assert abs(got[i] - float(ref)) <= 2e-14 * max(1.0, abs(float(ref))), (spec[0], a[i], b[i], L[i], t)


@pytest.mark.parametrize("spec", [p for p in PROFILES if p[0] in ("radius-quadratic", "rational-logspiral",
                                                                 "bloss-curvature", "railway-sine")],
                         ids=["radius-quadratic", "railway-sine", "bloss-curvature", "rational-logspiral"])
def test_closed_heading_at_50_digits(spec):
    """The closed form itself (not its double evaluation) equals the quadrature to 1e-40."""
    fam = _family(spec)
    d = derive(fam)
    assert d.heading_method in ("rational", "elementary", "sympy")
    rng = np.random.default_rng(11)
    for _ in range(6):
        a = float(rng.uniform(0.5, 2.0))
        b = a * float(rng.choice([rng.uniform(0.3, 0.9), rng.uniform(1.2, 3.0)]))
        L, t = float(rng.uniform(0.3, 2.0)), float(rng.uniform(0.1, 1.0))
        with mp.workdps(50):
            S = d.symbols
            vals = {S["a"]: sp.Rational(a), S["b"]: sp.Rational(b), S["L"]: sp.Rational(L), S["t"]: sp.Rational(t)}
            got = ss.symbolic.plain(d.heading.subs(vals)).evalf(50)
            ref = _truth_heading(spec, a, b, L, t)
            assert abs(mp.mpf(str(sp.re(got))) - ref) < mp.mpf(10) ** -40 * max(1, abs(ref))


def test_radius_quadratic_is_arctan_or_atanh_by_the_sign_of_a_b_minus_a():
    """ρ = a + (b − a)t²: no longer heading 0; an arctan for a(b − a) > 0, an artanh for < 0, one form."""
    fam = _family(PROFILES[0])
    d = derive(fam)
    assert d.heading_method == "rational" and "atan_sqrt_x" in str(d.heading)
    k = family_kernels(fam, "numpy")
    for a, b in ((1.0, 3.0), (1.0, 0.4), (-1.0, -3.0), (2.0, 2.0)):
        L = 1.3
        c = b - a
        if a * c > 0:  # L ∫ dτ/(a + cτ²) = L atan(√(c/a))/(a √(c/a))
            exact = L * np.arctan(np.sqrt(c / a)) / (a * np.sqrt(c / a))
        elif a * c < 0:
            exact = L * np.arctanh(np.sqrt(-c / a)) / (a * np.sqrt(-c / a))
        else:
            exact = L / a
        assert np.isclose(k.curve(1.0, a, b, L)["heading"], exact, rtol=1e-14, atol=0)


@pytest.mark.parametrize("kw", [dict(radius="sqrt(a**2 + (b**2 - a**2)*t)", positive_only=True),
                                dict(curvature="a*(b/a)**t", positive_only=True)], ids=["sqrt", "exp"])
def test_powers_and_exponentials_get_stable_closed_headings(kw):
    """√(linear) radius, exponential curvature: powm1_x / expm1_x forms, exact on the circle a = b."""
    fam = ss.declare_family(**kw)
    d = derive(fam)
    assert d.heading_method == "elementary"
    k = family_kernels(fam, "numpy")
    for a in (0.7, -1.9):  # the circle: heading L t / ρ, or L t κ
        rho = a if fam.end_values == "radius" else 1 / a
        for b in (a, a * (1 + 1e-10)):
            got = k.curve(np.array([0.4, 1.0]), a, b, 1.3)["heading"]
            np.testing.assert_allclose(got, 1.3 * np.array([0.4, 1.0]) / rho, rtol=1e-9 if b != a else 1e-15)


def test_log_spiral_declared_by_its_curvature_gives_the_log_spiral():
    fam = _family(PROFILES[6])
    pts = ss.examples.points("spiral")
    # the cubic's ends on both: not-a-knot merges only families whose merge row is their own arc (the
    # log spiral, the clothoid); a declared family keeps the cubic's end tangents
    s1 = ss.interpolate(pts, kind=fam.key, end_tangents="cubic")
    s0 = ss.interpolate(pts, kind="logspiral", end_tangents="cubic")
    assert s1.converged
    np.testing.assert_allclose(s1.ds, s0.ds, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(s1.rho, s0.rho, rtol=1e-11)
    np.testing.assert_allclose(s1.theta, s0.theta, atol=1e-12)


@pytest.mark.parametrize("spec", [PROFILES[0], PROFILES[3], PROFILES[1]], ids=["radius-quadratic", "bloss-radius",
                                                                              "railway-sine"])
def test_solved_spline_has_the_declared_curvature(spec):
    """Curvature from finite differences of the solved positions equals the declared profile."""
    fam = _family(spec)
    pts = ss.examples.points("spiral")
    spl = ss.interpolate(pts, kind=fam.key)
    assert spl.converged and np.allclose(spl.position(spl.s), pts, atol=1e-9)
    a, b = spl.span_end_values()
    h = 1e-3
    for i in range(0, len(spl.ds), 3):
        s0 = spl.s[i]
        tt = np.linspace(0.1, 0.9, 5)
        s = s0 + tt * spl.ds[i]
        p = [spl.position(s + k * h) for k in (-2, -1, 0, 1, 2)]
        d1 = (p[0] - 8 * p[1] + 8 * p[3] - p[4]) / (12 * h)
        d2 = (-p[0] + 16 * p[1] - 30 * p[2] + 16 * p[3] - p[4]) / (12 * h**2)
        kfd = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(d1[:, 0], d1[:, 1]) ** 3
        prof = np.array([float(spec[3](mp.mpf(x), mp.mpf(float(a[i])), mp.mpf(float(b[i])))) for x in tt])
        want = 1 / prof if fam.end_values == "radius" else prof
        np.testing.assert_allclose(kfd, want, rtol=1e-6, atol=1e-6)


def test_quadrature_heading_span_against_nested_mpmath_and_finite_differences():
    fam = _family(PROFILES[3])  # Bloss radius: 1/cubic, no factor of degree ≤ 2
    d = derive(fam)
    assert d.method == "quadrature-heading" and d.heading.has(sp.Integral)
    k = family_kernels(fam, "numpy")
    a, b, L = np.array([1.0, -2.0, 0.7]), np.array([2.5, -0.6, 0.7]), np.array([1.4, 2.2, 0.9])
    args = [a, b, L, np.array([0.3, -0.2, 1.0]), np.array([0.1, 0.4, 2.0]), np.array([0.2, 0.1, -0.3]),
            np.array([-0.1, 0.5, 0.2])]
    out = k.span(*args)
    for i in range(3):
        with mp.workdps(30):
            rho = lambda q: a[i] + (b[i] - a[i]) * (3 * q**2 - 2 * q**3)  # noqa: E731
            th = lambda q: L[i] * mp.quad(lambda r: 1 / rho(r), [0, q])  # noqa: E731
            # X + iY in one quadrature of e^{iθ}: each nested heading integral evaluated once for both
            Z = L[i] * mp.quad(lambda q: mp.expj(th(q)), [0, 1])
            X, Y = Z.real, Z.imag
            c, s = mp.cos(args[3][i]), mp.sin(args[3][i])
            ref = [c * X - s * Y - args[5][i], s * X + c * Y - args[6][i], args[3][i] + th(1) - args[4][i]]
        assert np.allclose(out["residual"][:, i], [float(v) for v in ref], rtol=0, atol=1e-14)
    J = out["jacobian"]
    for j in range(5):
        hstep = 1e-6 * max(1.0, np.abs(args[j]).max())
        up, dn = list(args), list(args)
        up[j], dn[j] = args[j] + hstep, args[j] - hstep
        fd = (k.span(*up)["residual"] - k.span(*dn)["residual"]) / (2 * hstep)
        assert np.allclose(J[:, j], fd, rtol=1e-6, atol=1e-7), j


def test_a_wrong_declared_heading_is_refused_naming_the_family():
    fam = Family(name="wrong-heading", radius=lambda t, a, b: a + (b - a) * t**2, heading=lambda t, a, b, L: L * t / a)
    with pytest.raises(InputError, match="wrong-heading.*declared heading disagrees"):
        derive(fam)


def test_a_profile_that_cannot_be_checked_is_named():
    fam = Family(name="always-a-pole", curvature=lambda t, a, b: (a + b) / (t - sp.Rational(1, 2)))
    with pytest.raises(InputError, match="always-a-pole.*cannot be checked"):
        derive(fam)


def test_a_profile_naming_other_symbols_is_refused():
    c = sp.Symbol("c")
    with pytest.raises(InputError, match="uses c"):
        derive(Family(name="extra-symbol", radius=lambda t, a, b: a + c * t))
    with pytest.raises(InputError, match="names 'c'"):
        ss.declare_family(radius="a + c*t")
    fam = ss.declare_family(radius="a + (b - a)*t**k", params={"k": 2})
    assert fam.profile == ss.declare_family(radius="a + (b - a)*t**2").profile


@pytest.mark.parametrize("text", ["__import__('os').system('true')", "a.real", "[a, b]", "lambda: 1", "a if b else t",
                                  "open('x')"])
def test_profile_text_is_never_run(text):
    with pytest.raises(InputError, match="profile .* is refused"):
        ss.declare_family(curvature=text)


def test_builtin_names_are_refused():
    for name in ("logspiral", "clothoid", "lac", "auto"):
        with pytest.raises(InputError, match="built-in"):
            ss.register_family(Family(name=name, curvature=lambda t, a, b: a + (b - a) * t))
        with pytest.raises(InputError, match="built-in"):
            ss.declare_family(curvature="a + (b - a)*t", name=name)
    assert ss.get_family("clothoid").citation  # the built-in is untouched


def test_pole_inside_a_span_is_named_vectorized():
    fam = ss.declare_family(curvature="a*b/(b + (a - b)*t)")
    d = derive(fam)
    a = np.array([1.0, 1.0, -2.0, 0.5])
    b = np.array([2.0, -1.0, -1.0, 1e-3])
    assert d.pole_mask(a, b).tolist() == [False, True, False, False]

    class Fake:
        families = (fam.key,) * 4

        def span_end_values(self):
            return a, b

    with pytest.raises(InputError, match=r"span 1: .*pole"):
        check_span_poles(Fake())
    rq = derive(ss.declare_family(radius="a + (b - a)*t**2"))
    assert rq.pole_mask(np.array([1.0, 1.0, 1.0]), np.array([-1.0, 3.0, 0.5])).tolist() == [True, False, False]


def test_spline_file_records_the_profile_and_a_fresh_process_rebuilds_it(tmp_path):
    fam = _family(PROFILES[2])
    pts = ss.examples.points("spiral")
    spl = ss.interpolate(pts, kind=fam.key)
    path = tmp_path / "s.json"
    spl.to_json(path)
    seg = json.loads(path.read_text())["segments"][0]
    assert seg["family"] == fam.key and seg["profile"] == fam.profile and seg["end_values"] == "curvature"
    s = np.linspace(0, spl.length, 17)
    code = (f"import symspiral as ss, numpy as np; sp = ss.Spline.from_json({str(path)!r}); "
            f"print(sp.families[0]); print(np.asarray(sp.position(np.linspace(0, sp.length, 17))).tolist())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    key, pos = out.stdout.strip().splitlines()
    assert key == fam.key
    np.testing.assert_allclose(np.array(json.loads(pos)), spl.position(s), atol=1e-13)


def test_spline_file_with_a_refused_profile_is_an_input_error(tmp_path):
    fam = _family(PROFILES[2])
    d = json.loads(ss.interpolate(ss.examples.points("spiral"), kind=fam.key).to_json())
    for seg in d["segments"]:
        seg["profile"] = "__import__('os').getcwd()"
        seg["family"] = "evil"
    with pytest.raises(InputError, match="refused"):
        ss.Spline.from_dict(d)
