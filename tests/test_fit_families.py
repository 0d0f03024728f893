"""Fits in every family: the per-span tables of quadrature-chord points (FamilyKernels.chord_points)
against mpmath at 30 digits, finite differences and the per-point rule; a log-aesthetic fit of an exact
ellipse arc and log-spiral fits of a noisy held-out arc and sine (inflecting knots: clothoid spans at the
inflections), each within tol by a brute-force distance."""

import mpmath as mp
import numpy as np
import pytest

import symspiral as ss
from symspiral.codegen.kernels import family_kernels
from test_fit_heldout import brute_distance, noisy_held_out

# the declared radius family of docs/families.md
PROFILE = ss.declare_family(radius="a + (b - a)*t**2")


def _spans(rng, n=6):
    a = rng.uniform(0.5, 3.0, n)
    b = a * rng.uniform(0.3, 3.0, n)
    L = rng.uniform(0.2, 3.0, n)
    b[0], L[0] = 2e-3 * a[0], 0.3  # an end radius near the pole: the partial panel by Gauss
    return a, b, L


def test_chord_points_match_mpmath():
    rng = np.random.default_rng(3)
    a, b, L = _spans(rng)
    fk, fm = family_kernels("lac:2", "auto"), family_kernels("lac:2", "mpmath")
    idx = np.array([0, 1, 2, 3, 4])
    t = np.r_[0.97, rng.uniform(0, 1, 4)]
    z, _ = fk.chord_points(t, a, b, L, index=idx)
    with mp.workdps(20):
        for i in range(len(t)):
            s = idx[i]
            A, B, LL = (mp.mpf(float(v)) for v in (a[s], b[s], L[s]))
            ex = [mp.quad(lambda x: fm._span(x, A, B, LL)["g"][c], [0, t[i]]) for c in (0, 1)]
            err = max(abs(float(ex[c]) - z[c, i]) for c in (0, 1)) / L[s]
            # the near-pole span: as accurate as its chord's panels (accepted there at 1e-10 of a change)
            assert err < (1e-10 if s == 0 else 4e-15), (i, s, err)


@pytest.mark.parametrize("key", ["lac:2", PROFILE.key])
def test_chord_points_derivatives_and_the_per_point_rule(key):
    rng = np.random.default_rng(4)
    a, b, L = _spans(rng)
    fk = family_kernels(key, "auto")
    idx = rng.integers(1, 6, 30)
    t = rng.uniform(0, 1, 30)
    z, dz = fk.chord_points(t, a, b, L, index=idx, derivatives=True)
    z2, dz2 = fk.chord_points(t, a, b, L, index=idx, derivatives=True)  # a kept table: the same numbers
    assert np.array_equal(z, z2) and np.array_equal(dz, dz2)
    zr, dzr = fk._per_point(t, idx, a, b, L, (), True)  # a quadrature per point, as before the tables
    assert np.abs(z - zr).max() < 4e-15 * L.max()
    assert np.abs(dz - dzr).max() < 1e-13 * np.abs(dzr).max()
    for j, base in enumerate((a, b, L)):
        h = 1e-6 * base
        up, dn = base.copy(), base.copy()
        up[idx], dn[idx] = base[idx] + h[idx], base[idx] - h[idx]
        args_up = [up if k == j else v for k, v in enumerate((a, b, L))]
        args_dn = [dn if k == j else v for k, v in enumerate((a, b, L))]
        fd = (fk.chord_points(t, *args_up, index=idx)[0] - fk.chord_points(t, *args_dn, index=idx)[0]) / (2 * h[idx])
        assert np.allclose(dz[:, j], fd, rtol=1e-6, atol=1e-7), j
    if fk.backend == "c" and key == "lac:2":  # back-end parity
        zn, _ = family_kernels(key, "numpy").chord_points(t, a, b, L, index=idx)
        assert np.abs(z - zn).max() < 4e-15 * L.max()


def test_lac_fit_of_an_exact_ellipse_arc_within_tol():
    u = np.linspace(0.2, 1.4, 120)  # (the 600-point arc of the issue: benchmarks/bench_fit_families.py)
    q = np.c_[3 * np.cos(u), np.sin(u)]
    tol = 1e-3 * float(np.hypot(*np.ptp(q, axis=0)))
    res = ss.fit(q, tol, kind="lac", alpha=2.0)
    d, sag = brute_distance(res.spline, q)
    assert res.max_distance <= tol and d <= tol + sag
    assert set(res.spline.families) == {"lac:2"} and not res.spline.warnings


@pytest.mark.parametrize("kind,family,seed", [("logspiral", "ellipse", 23), ("logspiral", "sine", 12),
                                              ("lac:2", "sine", 12)])
def test_radius_family_fit_with_clothoid_spans_at_inflections(kind, family, seed):
    q, closed, _, tol = noisy_held_out(seed, family, 150)  # (seed 23: noise that inflects near the arc's start)
    res = ss.fit(q, tol, kind=kind, closed=closed)
    d, sag = brute_distance(res.spline, q)
    assert res.max_distance <= tol and d <= tol + sag
    fams = np.asarray(res.spline.families)
    assert set(fams) == {kind, "clothoid"}  # the family's spans, clothoid spans where the knots inflect
    assert res.fairness["extrema"] <= {"ellipse": 3, "sine": 3}[family]  # (the exact curves: 1 and 3)
    rho = np.asarray(res.spline.rho, float)
    own = np.flatnonzero(fams == kind)
    assert np.all(np.sign(rho[own]) == np.sign(rho[own + 1]))  # its own spans never inflect


class _Stop(Exception):
    pass


def test_the_coarse_start_takes_the_numpy_kernels_a_fit_is_asked_for(monkeypatch):
    # a quadrature family's coarse start interpolates with the compiled kernels (no sympy derivation), but
    # backend="numpy" (fit passes its own backend to _start) is the caller's choice for the start too
    import symspiral.core.solver as solver
    from symspiral.core.fit import _start

    seen = []

    def spy(points, *args, backend="auto", **kw):
        seen.append(backend)
        raise _Stop

    monkeypatch.setattr(solver, "interpolate", spy)
    t = np.linspace(0.2, 2.0, 200)
    q = np.c_[3 * np.cos(t), np.sin(t)]
    for kind, backend, want in (("lac:2", "numpy", "numpy"), ("lac:2", "c", "auto"), ("clothoid", "c", "numpy")):
        seen.clear()
        with pytest.raises(_Stop):
            _start(q, kind, False, None, 3, backend)
        assert seen == [want], (kind, backend, seen)


def _noisy_knots(n: int = 24, seed: int = 12):
    """n knots of a noisy sine (every k-th of 400 noisy points): their polygon inflects where the noise
    does, so a radius family's interpolant needs clothoid spans there."""
    q, _, _, _ = noisy_held_out(seed, "sine", 400)
    return q[np.round(np.linspace(0, len(q) - 1, n)).astype(int)]


def test_mixed_interpolant_is_the_general_paths_spline():
    # started from the clothoid interpolant, Newton reaches the spline the general path reaches from its
    # own start on the same span kinds (where that converges): the same solution, not an approximation
    import warnings

    from symspiral.core.fit_families import inflection_spans, mixed_interpolant

    z = _noisy_knots()
    opts = dict(kind="lac:2", **inflection_spans("lac:2", z, False))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sp = mixed_interpolant(z, "lac:2", opts, "auto")
        assert sp is not None and sp.converged
        ref = ss.interpolate(z, kind="lac:2", span_kinds={i: f for i, f in enumerate(sp.families) if f == "clothoid"})
    assert tuple(ref.families) == tuple(sp.families)
    assert set(opts["span_kinds"]) <= {i for i, f in enumerate(sp.families) if f == "clothoid"}
    np.testing.assert_allclose(sp.points, z, rtol=0, atol=0)
    for name in ("ds", "theta"):
        np.testing.assert_allclose(getattr(sp, name), getattr(ref, name), rtol=0, atol=1e-9)
    np.testing.assert_allclose(1 / sp.rho, 1 / ref.rho, rtol=0, atol=1e-8)
    fams = np.asarray(sp.families)
    own = np.flatnonzero(fams == "lac:2")
    assert len(own) and np.all(np.sign(sp.rho[own]) == np.sign(sp.rho[own + 1]))  # its own spans never inflect


def test_mixed_interpolant_takes_tangents_at_its_ends():
    # a fit's G1 join to a straight piece gives its interpolants tangents at the end points (the line's
    # direction): the clothoid start takes them as its end tangents, and the spline meets them
    import warnings

    from symspiral.core.fit_families import inflection_spans, mixed_interpolant

    z = _noisy_knots()
    a0, a1 = 0.3, -0.2
    opts = dict(kind="lac:2", end_tangents="free", tangents={0: a0, len(z) - 1: a1},
                **inflection_spans("lac:2", z, False))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sp = mixed_interpolant(z, "lac:2", opts, "auto")
    assert sp is not None and sp.converged
    np.testing.assert_allclose([sp.theta[0], sp.theta[-1]], [a0, a1], rtol=0, atol=1e-12)


def test_a_growth_that_follows_noise_stops_and_one_on_exact_data_does_not():
    from symspiral.core import fit_grow as G
    from symspiral.core.problem import Frame

    q, _, _, tol = noisy_held_out(41, "ellipse", 600)
    frame = Frame.of(q)
    qf, tf = frame.to_frame(q), tol / frame.scale
    a = G.grow(qf, qf, tf, "clothoid", False, None, "auto", cap=75, stall=3)
    b = G.grow(qf, qf, tf, "clothoid", False, None, "auto", cap=75)
    assert a.max_distance > tf and b.max_distance > tf  # noise followed: neither reaches tol
    assert G._STALL_KNOTS <= len(a.idx) < len(b.idx)
    u = np.linspace(0.2, 2 * np.pi - 0.2, 600)  # exact samples: every round halves the distance or better
    c = np.c_[3 * np.cos(u), np.sin(u)]
    frame = Frame.of(c)
    cf = frame.to_frame(c)
    tc = 1e-4 * float(np.hypot(*np.ptp(cf, axis=0)))
    a = G.grow(cf, cf, tc, "clothoid", False, None, "auto", cap=75, stall=3)
    b = G.grow(cf, cf, tc, "clothoid", False, None, "auto", cap=75)
    assert np.array_equal(a.idx, b.idx) and a.max_distance <= tc
    # a closed superellipse |x|^4 + |y|^4 = 1: exact samples whose distance and points over tol stay up
    # for two rounds (2.5, 1.5, 1.1 tol) before the growth meets tol; stall=2 stopped it there
    v = np.linspace(0, 2 * np.pi, 500, endpoint=False)
    c = np.c_[np.sign(np.cos(v)) * np.abs(np.cos(v)) ** 0.5, np.sign(np.sin(v)) * np.abs(np.sin(v)) ** 0.5]
    frame = Frame.of(c)
    cf = frame.to_frame(c)
    tc = 1e-4 * float(np.hypot(*np.ptp(c, axis=0))) / frame.scale
    a = G.grow(cf, cf, tc, "clothoid", True, None, "auto", cap=62, stall=3)
    b = G.grow(cf, cf, tc, "clothoid", True, None, "auto", cap=62)
    assert np.array_equal(a.idx, b.idx) and a.max_distance <= tc


def test_an_interpolation_error_of_a_subset_names_the_datas_points():
    from symspiral.core.fit_grow import in_data_numbers

    idx = np.array([0, 10, 20, 30, 40])
    assert in_data_numbers("points 1, 2 and 3 are collinear: span 2 cannot", idx, 41, False) == \
        "points 10, 20 and 30 are collinear: span 2 (data points 20 to 30) cannot"
    assert in_data_numbers("between points 4 and 5: span 4", idx, 50, True) == \
        "between points 40 and 0: span 4 (data points 40 to 0)"
    from test_fit_heldout import held_out

    q, _, _ = held_out(np.random.default_rng(0), "sine", 200)
    with pytest.raises(ss.InputError) as err:  # an end tangent the first chord's turning cannot take
        ss.fit(q, 1e-2 * float(np.ptp(q)), kind="logspiral", end_tangents=(0.0, 0.0))
    msg = str(err.value)
    assert "span 0 (data points 0 to " in msg
    last = int(msg.split("span 0 (data points 0 to ")[1].split(")")[0])
    assert 0 < last < len(q) - 1  # a data point inside the data (the subset's knot 1), not the knot number 1
    # a growth on a reduced set of the data (fits above 20,000 points): the data's numbers, not the set's
    from symspiral.core import fit_grow as G
    from symspiral.core.problem import Frame

    sub = np.arange(0, len(q), 3)
    qf = Frame.of(q).to_frame(q)
    with pytest.raises(ss.InputError) as err:
        G.grow(qf[sub], qf[sub], 1e-3, "logspiral", False, (0.0, 0.0), "auto", data_index=(sub, len(q)))
    first = int(str(err.value).split("span 0 (data points 0 to ")[1].split(")")[0])
    assert first % 3 == 0 and first // 3 in G._even(len(sub), 8, False)
