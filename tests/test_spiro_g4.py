"""libspiro's semantics for 'o', '[' and ']' (symspiral.core.spiro_solve): the chord integrals against
mpmath at 30 digits, the Jacobian against finite differences, the equation count, and the default
``from_spiro`` curve against libspiro's own (through ctypes, skipped where libspiro does not load) on its
test paths and on seeded random lists mixing every point type, open and closed."""


import numpy as np
import pytest

import symspiral as ss
from conftest import libspiro
from symspiral import ConvergenceError, InputError
from symspiral.core.spiro_solve import _evaluate, solve_spiro, span_dofs, spiro_system, unit_chord
from symspiral.examples import spiro_path
from symspiral.spiro import spiro_arguments


LIB = libspiro()
needs_lib = pytest.mark.skipif(LIB is None, reason="libspiro not loadable (install libspiro-dev)")


def _lib_segs(cps):
    cps = [c for c in cps if c[2] != "z"]
    return LIB.run(LIB.points([c[:2] for c in cps], "".join(c[2] for c in cps)), len(cps))


def _system(cps):
    pts, opts = spiro_arguments(cps)
    letters = "".join(c[2] for c in cps if c[2] != "z")[: len(pts)]
    return spiro_system(letters, opts["closed"]), pts


def _random_list(rng, n, closed):
    """A seeded list of every type: 'c', 'o', 'v' at random, a few '[' ']' pairs, '{' '}' when open."""
    if closed:
        a = 2 * np.pi * (np.arange(n) + rng.uniform(-0.3, 0.3, n)) / n
        P = np.c_[300 * np.cos(a), 200 * np.sin(a) + 30 * np.cos(3 * a)]
    else:
        t = np.linspace(0, 3, n)
        P = np.c_[100 * t, 40 * np.sin(2 * t) + rng.normal(0, 3, n)]
    ty = list(rng.choice(list("ccoov"), n))
    for _ in range(int(rng.integers(1, 3))):
        i = int(rng.integers(0, n - 1))
        ty[i], ty[i + 1] = "[", "]"
    for i in range(n):  # a '[' needs its ']' next, a ']' its '[' before
        if ty[i] == "[" and (i + 1 >= n or ty[i + 1] != "]"):
            ty[i] = "c"
        if ty[i] == "]" and (i == 0 or ty[i - 1] != "["):
            ty[i] = "c"
    if not closed:
        ty[0], ty[-1] = "{", "}"
        ty[1] = "c" if ty[1] == "]" else ty[1]
        ty[-2] = "c" if ty[-2] == "[" else ty[-2]
    return [(float(x), float(y), t) for (x, y), t in zip(P, ty)]


def _random_lists(count, seed=24):
    rng = np.random.default_rng(seed)
    return [_random_list(rng, int(rng.integers(4, 16)), k % 2 == 0) for k in range(count)]


# ----------------------------------------------------------------------------- the span integrals
@pytest.mark.parametrize("ks", [(0.3, -0.2, 0.5, 1.0), (-2.2, -2.8, 21.4, 42.9), (5.7, 2.3, -9.3, 18.5),
                                (12.0, -30.0, 60.0, -90.0), (0.0, 0.0, 0.0, 1e-7)])
def test_unit_chord_against_mpmath(ks):
    """z = ∫_{−½}^{½} e^{iθ(u)} du and ∂z/∂k_j = i ∫ u^{j+1}/(j+1)! e^{iθ} du, against mpmath's quad at
    30 digits."""
    mpmath = pytest.importorskip("mpmath")
    mpmath.mp.dps = 30
    k = [mpmath.mpf(v) for v in ks]

    def th(u):
        return k[0] * u + k[1] * u**2 / 2 + k[2] * u**3 / 6 + k[3] * u**4 / 24

    z, dz = unit_chord(np.array([ks]))
    ref = mpmath.quad(lambda u: mpmath.expj(th(u)), mpmath.linspace(-0.5, 0.5, 9))
    assert abs(complex(ref) - z[0]) <= 1e-15
    for j in range(4):
        f = mpmath.factorial(j + 1)
        dref = mpmath.quad(lambda u: 1j * u ** (j + 1) / f * mpmath.expj(th(u)), mpmath.linspace(-0.5, 0.5, 9))
        assert abs(complex(dref) - dz[0, j]) <= 1e-15


def test_jacobian_against_finite_differences():
    cps = spiro_path(5)
    sysm, pts = _system(cps)
    n = sysm.n_spans
    d = np.roll(pts, -1, axis=0)[:n] - pts[:n]
    chord, ang = np.hypot(*d.T), np.arctan2(d[:, 1], d[:, 0])
    bend = np.zeros(len(pts))
    rng = np.random.default_rng(3)
    ks = np.zeros((n, 4))
    span_of = np.repeat(np.arange(n), sysm.dofs)
    slot = np.arange(sysm.n_unknowns) - sysm.col0[span_of]
    x = rng.normal(0, 0.7, sysm.n_unknowns)
    ks[span_of, slot] = x
    f, (v, ri, cj) = _evaluate(sysm, ks, chord, bend, 50.0)
    J = np.zeros((len(f), sysm.n_unknowns))
    np.add.at(J, (ri, cj), v)
    h = 1e-6
    for j in range(sysm.n_unknowns):
        kp, km = ks.copy(), ks.copy()
        kp[span_of[j], slot[j]] += h
        km[span_of[j], slot[j]] -= h
        fp = _evaluate(sysm, kp, chord, bend, 50.0, jac=False)[0]
        fm = _evaluate(sysm, km, chord, bend, 50.0, jac=False)[0]
        fd = (fp - fm) / (2 * h)
        assert np.allclose(J[:, j], fd, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("k, closed_n", [(5, 0), (1, 0), (0, 40), (0, 400)])
def test_compiled_evaluation_is_the_numpy_one(k, closed_n):
    """The compiled residuals and Jacobian entries (core/spiro_c.py) equal the numpy reference to rounding, at
    random coefficients (turns up to ~10 radians a span, so several quadrature pieces), and a solve on the
    numpy path alone gives the same coefficients."""
    from symspiral.core import spiro_c, spiro_solve

    if spiro_c.spiro_eval() is None:
        pytest.skip("no C compiler: only the numpy path exists")
    rng = np.random.default_rng(k + closed_n)
    if closed_n:
        a = 2 * np.pi * (np.arange(closed_n) + rng.uniform(-0.3, 0.3, closed_n)) / closed_n
        cps = [(300 * np.cos(t), 200 * np.sin(t), "oc[]"[i % 4] if i % 4 < 2 else ("[" if i % 4 == 2 else "]"))
               for i, t in enumerate(a)]
    else:
        cps = spiro_path(k)
    sysm, pts = _system(cps)
    n = sysm.n_spans
    d = np.roll(pts, -1, axis=0)[:n] - pts[:n]
    chord = np.hypot(*d.T)
    bend = rng.uniform(-3, 3, len(pts))
    ks = rng.normal(0, 3, (n, 4)) * (sysm.dofs[:, None] > np.arange(4))
    fc, (vc, _, _) = spiro_solve._evaluate(sysm, ks, chord, bend, 50.0)
    fn, (vn, _, _) = spiro_solve._evaluate_numpy(sysm, ks, chord, bend, 50.0)
    assert np.allclose(fc, fn, rtol=0, atol=1e-13 * max(1.0, np.abs(fn).max()))
    assert np.allclose(vc, vn, rtol=0, atol=1e-13 * np.abs(vn).max())
    solved = solve_spiro(sysm, pts)
    real = spiro_c.spiro_eval
    try:
        spiro_c.spiro_eval = lambda: None
        ref = solve_spiro(sysm, pts)
    finally:
        spiro_c.spiro_eval = real
    assert np.allclose(solved.ks, ref.ks, rtol=0, atol=1e-9 * np.abs(ref.ks).max())


# ----------------------------------------------------------------------------- the equations
def test_span_coefficients_by_end_types():
    assert [span_dofs(*p) for p in ("cc", "co", "oc", "{o", "o}", "c[", "]c", "[]", "{c", "c}", "vc", "cv",
                                    "vv", "{v", "v}", "][", "vo", "o[", "]o")] == \
        [2, 4, 4, 4, 4, 4, 4, 0, 1, 1, 1, 1, 0, 0, 0, 4, 4, 4, 4]


def test_every_checked_list_is_square():
    """As many conditions as coefficients for every list the checks accept (spiro_system raises otherwise)."""
    for cps in _random_lists(60, seed=7):
        sysm, _ = _system(cps)
        assert len(sysm.rows) == sysm.n_unknowns


# ----------------------------------------------------------------------------- against libspiro
def _default_vs_libspiro(cps, num=64):
    """Largest distance over the contour's size between the default from_spiro curve and libspiro's (its
    segments integrated exactly from their coefficients), at equal fractions of each span's arclength, and
    the largest difference of span lengths over the size."""
    segs = _lib_segs(cps)
    _, xy, kap, L = LIB.sample(segs, num, gauss=16)
    sp = ss.from_spiro(cps)
    assert sp.n_spans == len(L)
    ours = np.stack([sp.position(sp.s[i] + sp.ds[i] * np.arange(num + 1) / num * (1 - 1e-15))
                     for i in range(sp.n_spans)])
    P = np.array([c[:2] for c in cps if c[2] != "z"], float)
    size = float(np.ptp(P, axis=0).max())
    return np.abs(ours - xy).max() / size, np.abs(sp.ds - L).max() / size, sp


def _libspiro_own_residual(cps):
    """libspiro's solution in our equations: the largest residual its coefficients leave."""
    sysm, pts = _system(cps)
    n = sysm.n_spans
    d = np.roll(pts, -1, axis=0)[:n] - pts[:n]
    chord, ang = np.hypot(*d.T), np.arctan2(d[:, 1], d[:, 0])
    idx = np.arange(len(pts))
    bend = (ang[idx % n] - ang[(idx - 1) % n] + np.pi) % (2 * np.pi) - np.pi
    f = _evaluate(sysm, _lib_segs(cps)["ks"], chord, bend, float(chord.mean()), jac=False)[0]
    return float(np.abs(f).max())


@needs_lib
@pytest.mark.parametrize("k", [1, 5])
def test_test_paths_are_libspiros(k):
    """path1 ({oooo}: G4 'o' points) and path5 (straight '[' ']' segments between 'c' points): libspiro's curve
    to 1e-9 of the size (measured 8e-12 and 3e-12); cubic spans are cubic-curvature families, G4 at 'o'."""
    d, dl, sp = _default_vs_libspiro(spiro_path(k))
    assert d <= 1e-9 and dl <= 1e-9
    assert sp.converged and sp.warnings == ()
    if k == 5:
        for i in sp.lines:  # straight, and the curves beside them meet them with zero curvature
            s = sp.s[i] + sp.ds[i] * np.linspace(0, 1, 7)
            assert np.abs(sp.curvature(s)).max() <= 1e-12


@needs_lib
def test_path2_is_libspiros_to_its_accuracy():
    """path2 ({oo}): several solutions; libspiro's iteration (full steps, each span's turn reduced into
    (−2π, 2π]) is followed and reaches libspiro's, which loops.  libspiro stops with its own equations
    solved to about 4e-9 only (its curvature jumps by that much at an 'o'), so the curves agree to about
    that (measured 6e-9 of the size, span lengths 2e-8): the bound is libspiro's residual times 10."""
    own = _libspiro_own_residual(spiro_path(2))
    assert 1e-10 < own < 1e-8  # libspiro's solution is that far from exact
    d, dl, sp = _default_vs_libspiro(spiro_path(2))
    assert d <= 10 * own and dl <= 10 * own
    assert sp.residual <= 1e-13  # ours is solved to rounding


@needs_lib
def test_path3_fails_as_inlibspiro():
    """path3: libspiro gives up on it by design; libspiro's semantics give up too, with a clear error."""
    assert _lib_segs(spiro_path(3)) is None
    with pytest.raises(ConvergenceError, match="did not converge"):  # libspiro: NULL
        ss.from_spiro(spiro_path(3))


def _polished(sysm, pts, ks, steps=4):
    """Newton steps on our equations from the coefficients ``ks`` (libspiro's), to rounding."""
    from scipy.sparse import csc_matrix
    from scipy.sparse.linalg import spsolve

    n = sysm.n_spans
    d = np.roll(pts, -1, axis=0)[:n] - pts[:n]
    chord, ang = np.hypot(*d.T), np.arctan2(d[:, 1], d[:, 0])
    idx = np.arange(len(pts))
    bend = (ang[idx % n] - ang[(idx - 1) % n] + np.pi) % (2 * np.pi) - np.pi
    span_of = np.repeat(np.arange(n), sysm.dofs)
    slot = np.arange(sysm.n_unknowns) - sysm.col0[span_of]
    ks = ks.copy()
    for _ in range(steps):
        f, (v, ri, cj) = _evaluate(sysm, ks, chord, bend, float(chord.mean()))
        J = csc_matrix((v, (ri, cj)), shape=(sysm.n_unknowns,) * 2)
        ks[span_of, slot] += spsolve(J, -f)
    return ks


@needs_lib
def test_random_lists_solver_is_libspiros():
    """60 seeded random lists (open and closed, 4 to 15 points of every type).  (1) The same solution:
    libspiro's coefficients, polished by Newton on our equations, are ours to 1e-9 (so where a list has
    several solutions, libspiro's is the one found).  (2) The curves agree to 1e-9 of the size (measured:
    58 of 60 below 2e-10), except where libspiro stops with its own equations solved to worse than 1e-9
    (measured: 2 lists, 'cc[]' and 'oc[]', libspiro's residual 6e-9 and 7e-9, distance 3e-9 and 5e-9): there
    the bound is 10 times libspiro's residual, the part of the difference that is libspiro's."""
    checked = 0
    for cps in _random_lists(60):
        segs = _lib_segs(cps)
        sysm, pts = _system(cps)
        name = "".join(c[2] for c in cps)
        if segs is None:  # libspiro does not converge: neither may we claim its curve
            continue
        sol = solve_spiro(sysm, pts)
        assert np.abs(_polished(sysm, pts, segs["ks"]) - sol.ks).max() <= 1e-9 * max(1.0, np.abs(sol.ks).max()), name
        mine = dict(segs, ks=sol.ks)
        _, xy1, _, L1 = LIB.sample(segs, 32, gauss=16)
        _, xy2, _, L2 = LIB.sample(mine, 32, gauss=16)
        size = np.ptp(pts, axis=0).max()
        bound = 1e-9 * size
        own = _libspiro_own_residual(cps)
        if own > 1e-9:
            bound = max(bound, 10 * own * size)
        assert np.abs(xy1 - xy2).max() <= bound, name
        assert np.abs(L1 - L2).max() <= bound, name
        checked += 1
    assert checked >= 55


@needs_lib
@pytest.mark.parametrize("j", range(4))
def test_random_lists_default_spline_is_libspiros(j):
    """from_spiro with its defaults, evaluated as a Spline (cubic spans through their declared family's
    kernels), on four of the random lists."""
    cps = _random_lists(8)[2 * j + (j % 2)]
    d, dl, sp = _default_vs_libspiro(cps, num=16)
    assert d <= 1e-9 and dl <= 1e-9, "".join(c[2] for c in cps)
    P = np.array([c[:2] for c in cps], float)
    assert np.abs(sp.data_points[: len(P)] - P).max() == 0


# ----------------------------------------------------------------------------- the spline
def test_cubic_span_curvature_is_the_coefficients():
    """The cubic family's p, q reproduce the solved span's curvature θ'(u)/L at every t, and 'o' points are
    G4: κ, κ' and κ'' continuous (finite differences of the spline's curvature on both sides)."""
    cps = spiro_path(1)
    sp = ss.from_spiro(cps)
    sysm, pts = _system(cps)
    sol = solve_spiro(sysm, pts)
    L = sol.span_geometry()[0]
    t = np.linspace(0, 1, 11)
    for i in range(sp.n_spans):
        u = t - 0.5
        k0, k1, k2, k3 = sol.ks[i]
        want = (k0 + k1 * u + k2 * u**2 / 2 + k3 * u**3 / 6) / L[i]
        got = sp.curvature(sp.s[i] + sp.ds[i] * t * (1 - 1e-15))
        assert np.allclose(got, want, rtol=0, atol=1e-10 * np.abs(want).max())
    h = 1e-2
    for i in range(1, sp.n_spans):  # the 'o' points
        s0 = sp.s[i]
        left = sp.curvature(s0 - np.array([3, 2, 1]) * h)
        right = sp.curvature(s0 + np.array([1, 2, 3]) * h)
        kl = np.polyfit([-3 * h, -2 * h, -h], left, 2)
        kr = np.polyfit([h, 2 * h, 3 * h], right, 2)
        scale = np.abs(sp.curvature(s0 + np.linspace(-1, 1, 5))).max()
        assert abs(np.polyval(kl, 0) - np.polyval(kr, 0)) <= 1e-6 * scale
        assert abs(kl[1] - kr[1]) <= 1e-3 * scale


def test_cubic_spline_round_trips_through_json():
    sp = ss.from_spiro(spiro_path(5))
    back = ss.Spline.from_json(sp.to_json())
    s = np.linspace(0, sp.length, 101)
    assert np.abs(back.position(s) - sp.position(s)).max() <= 1e-9 * sp.length


def test_options_with_cubic_spans_are_refused():
    with pytest.raises(InputError, match="kind='clothoid'"):
        ss.from_spiro(spiro_path(1), backend="numpy")
    with pytest.raises(InputError, match="coincide"):
        ss.from_spiro([(0, 0, "{"), (1, 0, "o"), (1, 0, "o"), (2, 1, "}")])


@pytest.mark.parametrize("k", [1, 5])
def test_reversed_and_mirrored_lists_give_the_same_curve(k):
    """Without libspiro: the list run backwards ('{' ↔ '}', '[' ↔ ']') is the same curve run backwards, and
    the mirrored list (x → −x) the mirrored curve — conditions written once per end must agree at both."""
    cps = spiro_path(k)
    swap = {"{": "}", "}": "{", "[": "]", "]": "["}
    back = [(x, y, swap.get(t, t)) for x, y, t in cps[::-1]]
    sysm, pts = _system(cps)
    a = solve_spiro(sysm, pts)
    sysb, ptsb = _system(back)
    b = solve_spiro(sysb, ptsb)
    La, Lb = a.span_geometry()[0], b.span_geometry()[0]
    assert np.allclose(La, Lb[::-1], rtol=1e-12, atol=0)
    # a span run backwards, v = −u: θ_r(v) − θ_r(0) = θ(−v) − θ(0): k₀, k₂ change sign, k₁, k₃ keep it
    assert np.allclose(a.ks, b.ks[::-1] * np.array([-1, 1, -1, 1]), rtol=0, atol=1e-9 * np.abs(a.ks).max())
    mirrored = [(-x, y, t) for x, y, t in cps]
    sysm_m, ptsm = _system(mirrored)
    m = solve_spiro(sysm_m, ptsm)
    assert np.allclose(m.ks, -a.ks, rtol=0, atol=1e-9 * np.abs(a.ks).max())


@pytest.mark.parametrize("cps, words", [
    ([(0, 0, "{"), (1, 1, "o"), (2, 1, "["), (3, 0, "o"), (4, 0, "}")], ["control point 2", "'['", "']'"]),
    ([(0, 0, "{"), (1, 1, "o"), (2, 1, "]"), (3, 0, "}")], ["control point 2", "']'", "'['"]),
    ([(0, 0, "o"), (1, 1, "o")], ["closed", "at least 3 points", "got 2"]),
    ([(0, 0, "o"), (1, 1, "o"), (0, 0, "z")], ["closed", "at least 3 points", "got 2"]),
    ([(0, 0, "{"), (1, 1, "o"), (2, 1, "v"), (3, 0, "o")], ["control point 0", "'}'"]),
])
def test_bad_lists_with_cubic_spans_name_the_point(cps, words):
    with pytest.raises(InputError) as exc:
        ss.from_spiro(cps)
    for w in words:
        assert w in str(exc.value), str(exc.value)
