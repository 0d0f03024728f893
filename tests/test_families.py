"""Segment families declared once: clothoid, log-aesthetic, mixed splines, limits, a peer cross-check."""

import json

import mpmath as mp
import numpy as np
import pytest
import sympy as sp

import symspiral as ss
from symspiral import derive
from symspiral.codegen.kernels import family_kernels
from symspiral.families import Family, get_family
from conftest import log_spiral

FAMILIES = ["logspiral", "clothoid", "lac:2", "lac:0", "lac:0.5", "lac:-1", "lac:1", "lac:1.5"]
rng = np.random.default_rng(5)


@pytest.mark.parametrize("key", FAMILIES)
def test_declared_forms_check_out(key):
    checks = derive(key).verify()
    # 50-digit forms to 1e-20; their double-precision evaluation (``*_double``) to a few ulps
    assert checks and max(v for k, v in checks.items() if not k.endswith("_double")) < 1e-20
    assert max((v for k, v in checks.items() if k.endswith("_double")), default=0.0) < 1e-14


def _spans(key, m, ratios=1.5):
    """Random spans of family ``key``, the same in every run and test order (seeded by the key)."""
    import zlib

    rng = np.random.default_rng(zlib.crc32(f"{key}:{m}:{ratios}".encode()))
    if get_family(key).end_values == "curvature":
        a, b = rng.uniform(-2.5, 2.5, m), rng.uniform(-2.5, 2.5, m)
    else:
        a = rng.uniform(0.3, 3, m) * rng.choice([-1, 1], m)
        # radius ratios from 1/30 to 30: a small end radius makes the integrand steep there
        b = a * 10.0 ** rng.uniform(-ratios, ratios, m)
    return a, b, rng.uniform(0.1, 4.0, m)


@pytest.mark.parametrize("key", [k for k in FAMILIES if derive(k).method == "quadrature"])
def test_quadrature_chord_against_mpmath(key):
    """Gauss–Legendre chord right to 1e-14 relative, against mpmath's adaptive quadrature at 30 digits."""
    a, b, L = _spans(key, 40)
    # spans turning at most 2π: on spans that wind many times the chord is a small difference of
    # large integrals, and no double-precision quadrature keeps 1e-14 relative to it
    turn = np.abs(family_kernels(key).curve(np.ones(40), a, b, L)["heading"])
    keep = np.flatnonzero(turn <= 2 * np.pi)[:12]
    assert len(keep) >= 8
    a, b, L = a[keep], b[keep], L[keep]
    out = family_kernels(key).span(a, b, L, 0.0, 0.0, 0.0, 0.0)["residual"]
    # the reference: the chord L ∫ (cos θ, sin θ) dt of the derived heading θ (its special functions
    # written out), two 30-digit quadratures per span (the mpmath kernel would add its Jacobian's six)
    from symspiral.symbolic.functions import plain

    d = derive(key)
    S = d.symbols
    heading = sp.lambdify((S["t"], S["a"], S["b"], S["L"]), plain(d.heading), "mpmath")
    with mp.workdps(30):
        for i in range(len(keep)):
            ai, bi, Li = mp.mpf(a[i]), mp.mpf(b[i]), mp.mpf(L[i])
            ref = [Li * mp.quad(lambda t, f=f: f(heading(t, ai, bi, Li)), [0, 1]) for f in (mp.cos, mp.sin)]
            ref = np.array([float(ref[0]), float(ref[1])])
            # relative to the span length L = ∫|integrand|: where the span turns a lot the chord is
            # shorter than L and round-off in the sum (~eps·L) dominates any relative-to-|z| measure
            assert np.max(np.abs(out[:2, i] - ref)) <= 1e-14 * max(np.max(np.abs(ref)), L[i])


def test_clothoid_chord_with_much_turning():
    """Large turning (L κ up to 12 rad inside one span) still meets 1e-14 through more panels."""
    a, b, L = np.array([3.0, -3.0, 0.5]), np.array([-3.0, 2.0, 6.0]), np.array([4.0, 4.0, 2.0])
    out = family_kernels("clothoid").span(a, b, L, 0.0, 0.0, 0.0, 0.0)["residual"]
    with mp.workdps(30):
        for i in range(3):
            th = lambda t: L[i] * (a[i] * t + (b[i] - a[i]) * t * t / 2)  # noqa: E731
            X = L[i] * mp.quad(lambda t: mp.cos(th(t)), np.linspace(0, 1, 9).tolist())
            Y = L[i] * mp.quad(lambda t: mp.sin(th(t)), np.linspace(0, 1, 9).tolist())
            assert abs(out[0, i] - X) <= 1e-14 * max(abs(X), abs(Y)) and abs(out[1, i] - Y) <= 1e-14 * max(abs(X), abs(Y))


@pytest.mark.parametrize("key", FAMILIES)
def test_span_jacobian_against_finite_differences(key):
    # moderate radius ratios (1/3 to 3): central differences with h = 1e-6 lose accuracy where a
    # small end radius makes the residuals steep; the derivatives themselves are symbolic
    a, b, L = _spans(key, 15, ratios=0.5)
    th_a, th_b, dx, dy = np.random.default_rng(1).uniform(-3, 3, (4, 15))
    k = family_kernels(key)
    args = [a, b, L, th_a, th_b, dx, dy]
    J = k.span(*args)["jacobian"]
    for j in range(5):
        h = 1e-6 * np.maximum(1.0, np.abs(args[j]))
        up, dn = list(args), list(args)
        up[j], dn[j] = args[j] + h, args[j] - h
        fd = (k.span(*up)["residual"] - k.span(*dn)["residual"]) / (2 * h)
        assert np.allclose(J[:, j], fd, rtol=1e-6, atol=1e-7)


def test_clothoid_tangent_residual_is_corrected_eq22():
    """2 ρ_k ρ_{k+1} × (tangent residual) = −(Δs(ρ_k + ρ_{k+1}) − 2Δθ ρ_k ρ_{k+1}): eq. (22) with radii.

    The OCR text has Δρ_{k+1} Δρ_k in the last term; integrating eq. (19) gives the radii."""
    d = derive("clothoid")
    S = d.symbols
    ra, rb, dth = sp.symbols("rho_k rho_k1 Delta_theta", positive=True)
    r2 = d.residuals[2].subs({S["a"]: 1 / ra, S["b"]: 1 / rb, S["theta_b"]: S["theta_a"] + dth})
    eq22 = S["L"] * (ra + rb) - 2 * dth * ra * rb
    assert sp.simplify(2 * ra * rb * r2 - eq22) == 0


def _clothoid_points(k0, c, s):
    """Exact clothoid κ(s) = k0 + c s from the origin, heading 0: points by mpmath quadrature (30 digits)."""
    with mp.workdps(30):
        th = lambda q: k0 * q + c * q * q / 2  # noqa: E731
        pts = [[float(mp.quad(lambda q: mp.cos(th(q)), [0, si])), float(mp.quad(lambda q: mp.sin(th(q)), [0, si]))] for si in s]
    return np.array(pts), k0 * s + c * s * s / 2, k0 + c * s


@pytest.mark.parametrize("k0,c", [(-0.8, 0.5), (0.3, 0.2), (1.0, -0.6)])
def test_clothoid_recovered_through_an_inflection(k0, c):
    s = np.array([0.0, 0.7, 1.3, 2.2, 3.0, 3.6])
    pts, theta, kappa = _clothoid_points(k0, c, s)
    sp_ = ss.interpolate(pts, kind="clothoid", end_tangents=(theta[0], theta[-1]))
    assert np.allclose(sp_.kappa, kappa, atol=1e-10)
    assert np.allclose(sp_.ds, np.diff(s), rtol=1e-10)
    # curvature finite through the inflection, and linear in arclength
    q = np.linspace(0, sp_.length, 301)
    assert np.all(np.isfinite(sp_.curvature(q)))
    assert np.allclose(sp_.curvature(q), k0 + c * q, atol=1e-9)


def test_circle_involute_is_lac_alpha_2():
    """The circle involute: ρ = Rφ, s = Rφ²/2, so ρ² is linear in s (α = 2); recovered exactly."""
    R, phi = 0.8, np.linspace(1.0, 4.0, 8)
    pts = R * np.c_[np.cos(phi) + phi * np.sin(phi), np.sin(phi) - phi * np.cos(phi)]
    sp_ = ss.interpolate(pts, kind="lac", alpha=2, end_tangents=(phi[0], phi[-1]))
    assert np.allclose(sp_.rho, R * phi, rtol=1e-10)
    assert np.allclose(sp_.ds, np.diff(R * phi**2 / 2), rtol=1e-10)
    assert sp_.segments[0]["family"] == "lac" and sp_.segments[0]["alpha"] == 2.0


def _lac_points(alpha, r0, r1, length, s):
    """A log-aesthetic arc with ρ^α (α ≠ 0) or log ρ (α = 0) linear in s, by mpmath quadrature."""
    with mp.workdps(30):
        if alpha == 0:
            rho = lambda q: r0 * (r1 / r0) ** (q / length)  # noqa: E731
        else:
            rho = lambda q: (r0**alpha + (r1**alpha - r0**alpha) * q / length) ** (1 / mp.mpf(alpha))  # noqa: E731
        th = lambda q: mp.quad(lambda v: 1 / rho(v), [0, q])  # noqa: E731
        # x + iy in one quadrature of e^{iθ}: each nested heading integral evaluated once for both
        z = [mp.quad(lambda q: mp.expj(th(q)), [0, si]) for si in s]
        pts = [[float(zi.real), float(zi.imag)] for zi in z]
        theta = [float(th(si)) for si in s]
        rhos = [float(rho(si)) for si in s]
    return np.array(pts), np.array(theta), np.array(rhos)


@pytest.mark.parametrize("alpha", [0.0, 0.5, -0.5])
def test_lac_single_arc_recovered(alpha):
    s = np.array([0.0, 2.0])
    pts, theta, rho = _lac_points(alpha, 1.0, 2.5, 2.0, s)
    sp_ = ss.interpolate(pts, kind="lac", alpha=alpha, end_tangents=(theta[0], theta[-1]))
    assert np.allclose(sp_.rho, rho, rtol=1e-9) and np.allclose(sp_.ds, [2.0], rtol=1e-10)


def _ellipse(n=8):
    a = np.linspace(0.2, 2.6, n) + 0.1 * np.sin(np.arange(n))
    return np.c_[2.0 * np.cos(a), 1.2 * np.sin(a)]


def test_lac_alpha_1_is_the_log_spiral_and_alpha_minus_1_the_clothoid():
    p = _ellipse()
    # determined end conditions: a minimum-norm solution depends on the unknowns' metric (ρ or κ)
    # (the cubic's, not the default not-a-knot: that merges the log spiral's and the clothoid's end
    # spans, whose merge row is their own arc, and not those of another family such as lac:1)
    for kw in ({"end_tangents": "cubic"}, {"end_tangents": (1.9, 4.0)}):
        ls, l1 = ss.interpolate(p, **kw), ss.interpolate(p, kind="lac", alpha=1, **kw)
        assert np.allclose(ls.rho, l1.rho, rtol=1e-9) and np.allclose(ls.ds, l1.ds, rtol=1e-9)
        cl, lm = ss.interpolate(p, kind="clothoid", **kw), ss.interpolate(p, kind="lac", alpha=-1, **kw)
        assert np.allclose(1 / cl.kappa, lm.rho, rtol=1e-9) and np.allclose(cl.ds, lm.ds, rtol=1e-9)


def test_limits_circle_and_line():
    # clothoid with equal end curvatures is a circular arc; with zero curvature a straight segment
    k = family_kernels("clothoid").curve(np.linspace(0, 1, 5), 0.5, 0.5, 2.0)
    phi = 0.5 * 2.0 * np.linspace(0, 1, 5)
    assert np.allclose(k["x"], np.sin(phi) / 0.5, atol=1e-15) and np.allclose(k["y"], (1 - np.cos(phi)) / 0.5, atol=1e-15)
    line = ss.interpolate(np.c_[np.linspace(0, 3, 5), 0.5 * np.linspace(0, 3, 5)], kind="clothoid")
    assert np.allclose(line.kappa, 0.0, atol=1e-14) and abs(line.length - np.hypot(3, 1.5)) < 1e-12
    # the log spiral at Δρ = 0 and the LAC near it are the circle
    for key in ("logspiral", "lac:2", "lac:0"):
        c = family_kernels(key).curve(np.linspace(0, 1, 5), 2.0, 2.0 * (1 + 1e-12), 1.0)
        assert np.allclose(c["x"], 2 * np.sin(np.linspace(0, 0.5, 5)), atol=1e-11)


def _wavy():
    x = np.linspace(0.0, 6.0, 9)
    return np.c_[x, np.sin(x)]


def test_auto_puts_clothoids_at_inflections_and_is_g2():
    p = _wavy()
    sp_ = ss.interpolate(p, kind="auto")
    assert sp_.families[4] == "clothoid" and sp_.families.count("clothoid") == 1
    for k in sp_.s[1:-1]:
        e = 1e-7
        assert np.allclose(sp_.position(k - e), sp_.position(k + e), atol=1e-6)
        assert abs(sp_.tangent_angle(k - e) - sp_.tangent_angle(k + e)) < 1e-6
        assert abs(sp_.curvature(k - e) - sp_.curvature(k + e)) < 1e-5
    assert np.allclose(sp_.position(sp_.s), p, atol=1e-10)
    assert ss.interpolate(p).families == sp_.families  # "auto" is the default
    with pytest.raises(ss.InputError, match="span 4 needs an inflection"):
        ss.interpolate(p, kind="logspiral")  # the paper's pure family keeps its clear error


def test_span_kinds_override_and_json_records_families(tmp_path):
    p = _ellipse()
    sp_ = ss.interpolate(p, span_kinds={2: "clothoid", 5: "lac:2"})
    assert sp_.families[2] == "clothoid" and sp_.families[5] == "lac:2"
    d = json.loads(sp_.to_json())
    assert [s["family"] for s in d["segments"]][2] == "clothoid" and d["segments"][5] == {"span": 5, "family": "lac", "alpha": 2.0}
    back = ss.Spline.from_json(sp_.to_json())
    assert back.families == sp_.families and np.array_equal(back.kappa, sp_.kappa)
    q = np.linspace(0, sp_.length, 50)
    assert np.allclose(back.position(q), sp_.position(q), atol=0)


def test_clothoid_spline_agrees_with_the_clothoids_package():
    """Peer check: feed Bertolazzi–Frego's G1 Hermite builder the points and solved tangents."""
    Clothoids = pytest.importorskip("Clothoids")
    p = _wavy()
    sp_ = ss.interpolate(p, kind="clothoid")
    for i in range(len(p) - 1):
        c = Clothoids.ClothoidCurve("peer")
        c.build_G1(p[i, 0], p[i, 1], sp_.theta[i], p[i + 1, 0], p[i + 1, 1], sp_.theta[i + 1])
        assert abs(c.length() - sp_.ds[i]) < 1e-9
        assert abs(c.kappa(0.0) - sp_.kappa[i]) < 1e-9 and abs(c.kappa(c.length()) - sp_.kappa[i + 1]) < 1e-9


def test_declaring_a_family_from_scratch():
    """The README's example: a family whose curvature is quadratic in arclength, one declaration."""
    fam = Family(name="quadratic-curvature", curvature=lambda t, a, b: a + (b - a) * t**2, chord_method="quadrature")
    ss.register_family(fam)
    d = derive(fam)
    checks = d.verify()
    assert d.method == "quadrature" and checks["heading"] < 1e-20 and checks["heading_double"] < 1e-14
    p = _wavy()
    sp_ = ss.interpolate(p, kind="quadratic-curvature")
    assert sp_.converged and np.allclose(sp_.position(sp_.s), p, atol=1e-10)


def test_bad_family_options():
    with pytest.raises(ss.InputError, match="needs its LCG slope"):
        ss.interpolate(_ellipse(), kind="lac")
    with pytest.raises(ss.InputError, match="span 9 does not exist"):
        ss.interpolate(_ellipse(), span_kinds={9: "clothoid"})
    with pytest.raises(ss.InputError, match="unknown segment family"):
        ss.interpolate(_ellipse(), span_kinds={1: "bezier"})


@pytest.mark.parametrize("kw", [{}, {"kind": "clothoid"}, {"multiplicity": [1, 1, 2, 1, 1, 1, 1, 1], "tangents": {2: "cubic"}},
                                {"kind": "auto"}])
def test_reduced_formulation_gives_the_same_spline(kw):
    """Sec. 3.1: eliminating θ_1..θ_n through eq. (10) changes the system, not its solution."""
    p = _ellipse() if kw.get("kind") != "auto" else _wavy()[:8]
    if "tangents" in kw:
        kw = dict(kw, tangents={2: float(ss.cubic_interpolant(p).tangent_angles()[2])})
    full = ss.interpolate(p, end_tangents="cubic", **kw)  # the reduced system keeps the paper's end condition
    red = ss.interpolate(p, formulation="reduced", **kw)
    assert np.allclose(red.rho, full.rho, rtol=1e-9) and np.allclose(red.ds, full.ds, rtol=1e-9)
    assert np.allclose(red.theta, full.theta, atol=1e-9)
    with pytest.raises(ss.InputError, match="formulation"):
        ss.interpolate(p, formulation="sparse")


def test_cli_kinds(tmp_path, cli):
    # through the command's main in this process (conftest's cli: exit code, output and error as a
    # `python -m symspiral` run reports them); test_cli.py runs the command in its own process
    src = tmp_path / "w.csv"
    src.write_text("".join(f"{x!r},{y!r}\n" for x, y in _wavy().tolist()))
    r = cli("solve", str(src), "--kind", "auto")
    assert r.returncode == 0, r.stderr
    assert [s["family"] for s in json.loads(r.stdout)["segments"]][4] == "clothoid"
    r = cli("solve", str(src), "--span-kind", "4=clothoid", "--span-kind", "1=lac:2", "--formulation", "reduced")
    assert r.returncode == 0, r.stderr
    segs = json.loads(r.stdout)["segments"]
    assert segs[4]["family"] == "clothoid" and segs[1] == {"span": 1, "family": "lac", "alpha": 2.0}
    r = cli("solve", str(src), "--kind", "logspiral")  # the paper's pure family ("auto" is the default)
    assert r.returncode == 2 and "span 4 needs an inflection" in r.stderr and "clothoid" in r.stderr
    r = cli("solve", str(src), "--kind", "lac:x")
    assert r.returncode == 2 and r.stderr.startswith("error: ")


@pytest.mark.parametrize("k", [2, 3])
def test_multi_segment_spans_merged_are_the_one_segment_spline(k):
    """Sec. 6.2: k equal-arclength segments per span, merged by default, give the same curve."""
    p = _ellipse()
    one = ss.interpolate(p)
    multi = ss.interpolate(p, segments_per_span=k)
    assert len(multi.points) == k * (len(p) - 1) + 1 and np.allclose(multi.data_points, p)
    assert np.allclose(multi.rho[::k], one.rho, rtol=1e-10)
    assert np.allclose(multi.ds.reshape(-1, k).sum(axis=1), one.ds, rtol=1e-10)
    assert np.allclose(multi.ds.reshape(-1, k), multi.ds.reshape(-1, k)[:, :1], rtol=1e-12)
    q = np.linspace(0, one.length, 200)
    assert np.allclose(multi.position(q), one.position(q), atol=1e-10)
    back = ss.Spline.from_json(multi.to_json())
    assert back.free_points == multi.free_points and np.array_equal(back.points, multi.points)


def test_released_span_takes_a_curvature_extremum():
    p = _ellipse()
    base = ss.interpolate(p, segments_per_span=2)
    # span 3 released: its middle knot (knot 7) gets a radius 25% above the arc's value
    target = 1.25 * base.rho[7]
    sp_ = ss.interpolate(p, segments_per_span=2, release=[3], constraints=[ss.Radius(7, float(target))])
    assert abs(sp_.rho[7] - target) < 1e-12 and sp_.converged
    assert sp_.rho[7] > sp_.rho[6] and sp_.rho[7] > sp_.rho[8]  # an extremum inside data span 3
    assert np.allclose(sp_.position(sp_.s[::2]), p, atol=1e-10)
    free = ss.interpolate(p, segments_per_span=2, release=[3])  # underdetermined: minimum norm
    assert free.converged and free.residual <= 1e-12
    with pytest.raises(ss.InputError, match="needs segments_per_span"):
        ss.interpolate(p, release=[1])
    with pytest.raises(ss.InputError, match="span 9 does not exist"):
        ss.interpolate(p, segments_per_span=2, release=[9])
