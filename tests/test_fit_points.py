"""The fit's evaluation layer: a radius family's chord near its curvature's pole on a graded mesh
(against mpmath at 30 digits, in a few panels where uniform ones needed thousands), and the data's end
points measured to the nearest point of the curve (against dense samples of it)."""

import mpmath as mp
import numpy as np

import symspiral as ss
from symspiral.codegen.kernels import family_kernels
from symspiral.core.fit_points import _make_state, end_distances


def _lac2_chord(a, b, L, t):
    """The canonical chord of a lac:2 span (ρ² linear in t, ρ(0) = a, ρ(1) = b) to the fraction t, in mpmath
    at 30 digits, integrated in ρ instead of t: dt = 2ρ dρ / (b² − a²) and the heading
    θ = L ∫ dt/ρ = 2L (ρ − a)/(b² − a²) is linear in ρ, so the integrand L (cos θ, sin θ) 2ρ/(b² − a²) is
    smooth, whatever the pole of the curvature at ρ = 0 (which t-panels must resolve)."""
    with mp.workdps(30):
        a, b, L, t = (mp.mpf(float(v)) for v in (a, b, L, t))
        k = b * b - a * a
        r = mp.sign(a) * mp.sqrt(a * a + k * t)
        th = lambda p: 2 * L * (p - a) / k  # noqa: E731
        return [float(mp.quad(lambda p: L * f(th(p)) * 2 * p / k, [a, r])) for f in (mp.cos, mp.sin)]


def test_near_pole_lac_chord_on_a_graded_mesh_matches_mpmath():
    fk = family_kernels("lac:2", "auto")
    # end radii near zero at t = 1 (two spans), at t = 0 (one), and a span far from its pole
    a = np.array([2.75, -0.2107, 1.0e-3, 1.0])
    b = np.array([0.0493, -1.04e-5, 0.8, 2.0])
    L = np.array([0.0807, 0.089, 0.1, 1.0])
    z, dz, P, G = fk._adaptive(a, b, L, np.ones(4), with_jacobian=True)
    assert list(np.sign(G)) == [1, 1, -1, 0]
    assert np.all(P * (np.abs(G) + 1) <= 256)  # (uniform panels: the first two spans reached the cap)
    for i in range(4):
        ex = _lac2_chord(a[i], b[i], L[i], 1.0)
        assert max(abs(ex[c] - z[c, i]) for c in (0, 1)) < 4e-15 * L[i], i
    # points on those spans (the per-point rule on the graded mesh)
    t = np.array([0.3, 0.999, 1.0, 0.02, 0.5])
    idx = np.array([0, 0, 1, 2, 3])
    zp, dzp = fk.chord_points(t, a, b, L, index=idx, derivatives=True)
    for k in range(len(t)):
        ex = _lac2_chord(a[idx[k]], b[idx[k]], L[idx[k]], t[k])
        assert max(abs(ex[c] - zp[c, k]) for c in (0, 1)) < 4e-15 * L[idx[k]], k
    h = 1e-7 * b[0]
    up, dn = b.copy(), b.copy()
    up[0], dn[0] = b[0] + h, b[0] - h
    fd = (fk.chord_points(t[:2], a, up, L, index=idx[:2])[0] - fk.chord_points(t[:2], a, dn, L, index=idx[:2])[0]) / (2 * h)
    assert np.allclose(dzp[:, 1, :2], fd, rtol=1e-6, atol=1e-8)


def test_end_points_measured_to_the_nearest_point_of_the_curve():
    # a quarter circle; the data's last point lies beside the curve near its end (its foot is interior)
    u = np.linspace(0, np.pi / 2, 7)
    sp = ss.interpolate(np.c_[np.cos(u), np.sin(u)], kind="logspiral")
    kappa = 1.0 / np.asarray(sp.rho, float)
    st = _make_state(tuple(sp.families), kappa, np.asarray(sp.ds, float), np.asarray(sp.theta, float),
                     np.asarray(sp.points, float), False)
    # the first point beyond the start, the last inside the arc 0.05 rad before its end
    q = np.array([[1.0 + 2e-3, -1e-3], [0.7, 0.7], [0.0, 0.0]])
    q[-1] = (1 - 3e-3) * np.array([np.cos(np.pi / 2 - 0.05), np.sin(np.pi / 2 - 0.05)])
    to_end = np.hypot(*(q[[0, -1]] - np.asarray(sp.points)[[0, -1]]).T)
    d = end_distances(st, q, np.r_[to_end[0], 0.0, to_end[1]], "auto")
    s = np.linspace(0, sp.length, 200001)
    c = sp.position(s)
    brute = np.array([np.hypot(*(c - p).T).min() for p in q[[0, -1]]])
    assert abs(d[0] - brute[0]) < 1e-9 and abs(d[-1] - brute[1]) < 1e-9  # (samples 8e-6 apart: sagitta 1e-11)
    assert d[-1] < 0.2 * to_end[1]  # 3e-3 from the curve, about 0.05 from its end
    assert d[0] <= to_end[0]


def _lac_chord_derivatives(alpha, a, b, L):
    """∂(chord)/∂(a, b, L) (2, 3) of a lac span of positive end radii a, b to t = 1, by mpmath at 40 digits
    (the chord integrated in ρ as in :func:`_lac2_chord`, for slope ``alpha``)."""
    with mp.workdps(40):
        al = mp.mpf(alpha)

        def chord(a, b, L, c):
            A, B = a**al, b**al
            th = lambda p: L * al / ((al - 1) * (B - A)) * (p ** (al - 1) - a ** (al - 1))  # noqa: E731
            f = (mp.cos, mp.sin)[c]
            return mp.quad(lambda p: L * f(th(p)) * al * p ** (al - 1) / (B - A), [a, b])

        x0 = [mp.mpf(float(v)) for v in (a, b, L)]
        out = np.empty((2, 3))
        for j in range(3):
            for c in (0, 1):
                out[c, j] = float(mp.diff(lambda x: chord(*(x if k == j else x0[k] for k in range(3)), c), x0[j]))
        return out


def test_graded_mesh_jacobian_finite_where_the_end_radius_is_below_rounding():
    # ρ_b^α under ε ρ_a^α (lac:3, ρ_b/ρ_a 2e-6; lac:2, 4e-10, spans met in fits of noisy sines): the mesh's
    # deepest nodes stay tens of ulps from t = 1, where the closed forms cancel.  Graded to 2^-54 their
    # chords were right but ∂/∂(a, b) came out -inf and NaN, which the fit's Newton and Levenberg–Marquardt steps
    # then refused (50–260 such spans in a fit)
    for alpha, a, b, L in [(3, 1.02, 1.93e-6, 0.5), (2, 0.0803677387513826, 3.413300616250786e-11, 0.031580162536002966)]:
        fk = family_kernels(f"lac:{alpha}", "auto")
        z, dz, P, G = fk._adaptive(np.array([a]), np.array([b]), np.array([L]), np.ones(1), with_jacobian=True)
        assert G[0] > 0 and np.all(np.isfinite(dz))
        ref = _lac_chord_derivatives(alpha, a, b, L)
        assert np.max(np.abs(dz[:, :, 0] - ref)) < 1e-13 * np.max(np.abs(ref)), (alpha, dz[:, :, 0], ref)
        zp, dzp = fk.chord_points(np.array([0.999999, 1.0]), np.array([a]), np.array([b]), np.array([L]),
                                  index=np.zeros(2, np.int64), derivatives=True)
        assert np.all(np.isfinite(zp)) and np.all(np.isfinite(dzp))


def test_curvature_radius_heading_without_positions_are_the_full_evaluations():
    # a quadrature family's curvature, radius and heading are closed forms: Spline.curvature, radius and
    # tangent_angle skip the chord integrals and give the values of the full evaluation (positions too)
    rng = np.random.default_rng(2)
    t = np.linspace(0.0, 2.5, 9)
    sp = ss.interpolate(np.c_[np.cos(t), 0.6 * np.sin(t)] * (1.0 + 0.1 * t[:, None]), kind="lac:2")
    s = np.sort(rng.uniform(0.0, sp.length, 200))
    x, y, head, rad, curv = sp._eval(s, with_curvature=True)
    assert np.all(np.isfinite(x)) and np.array_equal(sp.curvature(s), curv)
    assert np.array_equal(sp.radius(s), rad) and np.array_equal(sp.tangent_angle(s), head)
    u = np.linspace(0.0, sp.length, 4001)  # the heading's rate is the curvature
    assert np.allclose(np.gradient(sp.tangent_angle(u), u)[1:-1], sp.curvature(u)[1:-1], atol=2e-3)


def test_states_of_one_families_tuple_share_their_structure_as_made_afresh():
    # a state's layout, knot kinds, radius spans and family groups are made once per families tuple and
    # shared (read-only) by every state of it; each equals the structure made from the families afresh
    from symspiral.core.constraints import Layout
    from symspiral.core.fit_points import _structure
    from symspiral.families import curvature_mask

    rng = np.random.default_rng(2)
    fams = ("lac:2", "clothoid", "clothoid", "lac:2", "logspiral", "lac:2")
    n = len(fams)
    kap, L = 0.5 + rng.uniform(0, 1, n + 1), rng.uniform(0.2, 1.0, n)
    a = _make_state(fams, kap, L, np.zeros(n + 1), np.zeros((n + 1, 2)), False)
    b = _make_state(list(fams), 2 * kap, L, np.zeros(n + 1), np.zeros((n + 1, 2)), False)
    assert a.is_kappa is b.is_kappa and a.groups is b.groups and a.layout is b.layout
    lay = Layout.for_families((1,) * (n + 1), fams, tuple(range(n + 1)))
    assert a.layout == lay and np.array_equal(a.is_kappa, lay.is_kappa)
    assert np.array_equal(a.is_kappa, Layout.for_families((1,) * (n + 1), fams).is_kappa)  # (_make_state's)
    assert np.array_equal(a.radius_span, ~np.asarray(curvature_mask(fams)))
    assert [f for f, _ in a.groups] == ["lac:2", "clothoid", "logspiral"]
    for k, (f, mask) in enumerate(a.groups):
        assert np.array_equal(mask, np.array([x == f for x in fams]))
        assert np.array_equal(np.flatnonzero(a.fam_index == k), np.flatnonzero(mask))
    with np.errstate(divide="ignore"):  # the unknowns: curvatures at clothoid knots, radii elsewhere
        assert np.array_equal(a.kv(), np.where(lay.is_kappa, kap, 1.0 / kap))
    for v in (a.is_kappa, a.radius_span, a.fam_index, a.groups[0][1]):
        assert not v.flags.writeable  # shared: no state may change another's
    assert _structure(fams) is _structure(tuple(fams))
