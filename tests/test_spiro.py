"""Spiro point lists (``symspiral.from_spiro``) on libspiro's six test paths, the exact circle of its
cyclic path, symmetry, bad lists, and — where libspiro loads — the curves against libspiro's own."""


import numpy as np
import pytest

import symspiral as ss
from conftest import libspiro
from symspiral.examples import spiro_path
from symspiral import InputError

# libspiro's tests/call-test.c, path0 … path5 (packaged data: symspiral.examples.spiro_path)
PATHS = {k: spiro_path(k) for k in range(6)}
KINDS = ("auto", "clothoid")


def _xy(cps):
    return np.array([c[:2] for c in cps if c[2] != "z"], float)


def _data_positions(sp):
    keep = [i for i in range(len(sp.points)) if i not in set(sp.free_points)]
    return sp.position(sp.s[keep])


# ----------------------------------------------------------------------------- the six paths
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("k", sorted(PATHS))
def test_call_test_paths_converge_through_the_points(k, kind):
    """Every path converges, including path3 (on which libspiro gives up by design: its G4 'o'
    points carry curvature-derivative conditions; here 'o' is G2 and the solve converges)."""
    cps = PATHS[k]
    sp = ss.from_spiro(cps, kind=kind)
    assert sp.converged and sp.residual <= 1e-10
    assert sp.closed == (cps[0][2] != "{")
    P = _xy(cps)
    got = _data_positions(sp)[: len(P)]
    assert np.abs(got - P).max() <= 1e-9 * np.abs(P).max()
    assert sp.warnings == ()  # no loops reported
    if sp.closed:  # the seam closes: the curve ends where it starts, with the same tangent
        end = sp.position(np.array([sp.length * (1 - 1e-13)]))[0]
        assert np.hypot(*(end - P[0])) <= 1e-7 * np.abs(P).max()
    corners = [i for i, c in enumerate(c for c in cps if c[2] != "z") if c[2] == "v"]
    assert set(corners) <= set(sp.corners)  # 'v' points are corners (path0)
    if k == 5:  # '[' … ']' spans are straight: zero curvature along them
        for i in sp.lines:
            s = sp.s[i] + sp.ds[i] * np.linspace(0.05, 0.95, 7)
            assert np.abs(sp.curvature(s)).max() <= 1e-12


def test_path3_what_symspiral_does():
    """path3 (libspiro: 'will not pass, on purpose'): both kinds converge to curves through the six
    points that turn the same way; the clothoid kind needs many more damped Newton steps."""
    a = ss.from_spiro(PATHS[3], kind="auto")
    c = ss.from_spiro(PATHS[3], kind="clothoid")
    assert a.converged and c.converged
    assert abs((a.theta[-1] - a.theta[0]) - (c.theta[-1] - c.theta[0])) <= 1e-9
    assert abs(a.length - c.length) / a.length < 1e-2  # same shape: lengths within 1 % (measured 2e-4)


# ----------------------------------------------------------------------------- path4: the circle
@pytest.mark.parametrize("kind", KINDS)
def test_path4_is_the_circle(kind):
    sp = ss.from_spiro(PATHS[4], kind=kind)
    s = np.linspace(0.0, sp.length, 20001)
    r = np.hypot(*sp.position(s).T)
    assert np.abs(r - 100.0).max() <= 1e-9
    assert abs(sp.length - 200 * np.pi) <= 1e-9 * 200 * np.pi
    assert np.abs(np.abs(sp.curvature(s)) - 0.01).max() <= 1e-11


def _rot90(xy):
    return np.c_[-xy[:, 1], xy[:, 0]]


@pytest.mark.parametrize("kind", KINDS)
def test_path4_rotation_invariance(kind):
    """Rotating path4's data by 90° maps the data onto themselves (a relabelling): the solution of the
    rotated data is the rotated solution, and its span data are the same."""
    sp = ss.from_spiro(PATHS[4], kind=kind)
    R = _rot90(_xy(PATHS[4]))
    rot = ss.from_spiro([(x, y, "o") for x, y in R], kind=kind)
    s = np.linspace(0.0, sp.length, 401)
    assert np.abs(rot.position(s) - _rot90(sp.position(s))).max() <= 1e-9
    assert np.allclose(rot.ds, sp.ds, rtol=1e-12, atol=0)
    assert np.allclose(rot.knot_values, sp.knot_values, rtol=1e-10, atol=0)


@pytest.mark.parametrize("kind", KINDS)
def test_fourfold_symmetric_contour(kind):
    """A non-circular contour with a 90° symmetry (eight points, every second one pulled in): the span
    lengths and knot curvatures repeat every two spans, and the rotated data give the rotated curve."""
    a = np.arange(8) * np.pi / 4 + 0.1
    r = np.where(np.arange(8) % 2 == 0, 100.0, 80.0)
    P = np.c_[r * np.cos(a), r * np.sin(a)]
    sp = ss.from_spiro([(x, y, "c") for x, y in P], kind=kind)
    assert np.allclose(sp.ds, np.roll(sp.ds, 2), rtol=1e-10, atol=0)
    kap = np.array([seg["kappa_a"] for seg in sp.segments])
    assert np.allclose(kap, np.roll(kap, 2), rtol=1e-9, atol=0)
    assert np.ptp(kap) > 0.1 * np.abs(kap).max()  # not a circle: the symmetry is not trivial
    rot = ss.from_spiro([(x, y, "c") for x, y in _rot90(P)], kind=kind)
    s = np.linspace(0.0, sp.length, 401)
    assert np.abs(rot.position(s) - _rot90(sp.position(s))).max() <= 1e-9


# ----------------------------------------------------------------------------- bad lists
@pytest.mark.parametrize("cps, words", [
    ([(0, 0, "c"), (1, 0, "c"), (1, 1, "x"), (0, 1, "c")], ["control point 2", "'x'"]),
    ([(0, 0, "{"), (1, 0, "c"), (2, 1, "["), (3, 1, "c"), (4, 0, "}")], ["control point 2", "'['", "']'"]),
    ([(0, 0, "{"), (1, 0, "c"), (2, 1, "{"), (3, 1, "c"), (4, 0, "}")], ["control point 2", "'{'"]),
    ([(0, 0, "c"), (1, 0, "c")], ["closed", "at least 3 points", "got 2"]),
    ([(0, 0, "c"), (1, 0, "c"), (0, 0, "z")], ["closed", "at least 3 points", "got 2"]),
    ([(0, 0, "c"), (1, 0, "]"), (1, 1, "c"), (0, 1, "c")], ["control point 1", "']'", "'['"]),
])
def test_bad_spiro_lists_name_the_point(cps, words):
    with pytest.raises(InputError) as exc:
        ss.from_spiro(cps)
    msg = str(exc.value)
    for w in words:
        assert w in msg, msg


# ----------------------------------------------------------------------------- against libspiro
def _polyline_distance(q, P):
    """Distance from each point of q to the polyline P (dense), brute force in chunks."""
    A, B = P[:-1], P[1:]
    AB = B - A
    L2 = np.maximum((AB * AB).sum(1), 1e-300)
    out = np.empty(len(q))
    for i0 in range(0, len(q), 256):
        Q = q[i0:i0 + 256, None, :]
        t = np.clip(((Q - A) * AB).sum(-1) / L2, 0.0, 1.0)
        out[i0:i0 + 256] = np.hypot(*np.moveaxis(Q - A - t[..., None] * AB, -1, 0)).min(axis=1)
    return out


def _lib_curve(spiro, cps, num):
    cps = [c for c in cps if c[2] != "z"]
    arr = spiro.points([c[:2] for c in cps], "".join(c[2] for c in cps))
    segs = spiro.run(arr, len(cps))
    assert segs is not None
    s, xy, kap, L = spiro.sample(segs, num)
    return segs, xy, kap, L


def _sym_samples(sp, num):
    t = np.arange(num) / num
    s = (sp.s[:-1, None] + t * sp.ds[:, None]).ravel()
    return sp.position(s)


# Largest distance from symspiral's kind="clothoid" curve to libspiro's, measured (bench_spiro.py,
# results/spiro.md) and bounded here with a margin.  The curves differ by design: libspiro's 'o' spans are
# cubic-curvature spirals, G4 at 'o' points, with κ' = κ'' = 0 at an open end; symspiral's are clothoids,
# G2, with the cubic interpolant's end tangents.  Measured: path4 1e-8 (both the circle), path1 269 on a
# path of diagonal 839 (libspiro's first span inflects into an S, symspiral's bows out), path2 47 on a
# diagonal of 223 (libspiro's last span loops once round).
LIB_BOUNDS = {4: 1e-6, 1: 300.0, 2: 55.0}


@pytest.mark.parametrize("k", sorted(LIB_BOUNDS))
def test_clothoid_curve_near_libspiro(k):
    spiro = libspiro()
    if spiro is None:
        pytest.skip("libspiro not loadable")
    segs, xy, kap, L = _lib_curve(spiro, PATHS[k], 4096)
    P = np.vstack([xy[i, :-1] for i in range(len(L))] + [xy[-1, -1:]])
    sp = ss.from_spiro(PATHS[k], kind="clothoid")
    d = _polyline_distance(_sym_samples(sp, 64), P).max()
    assert d <= LIB_BOUNDS[k]
    if k == 4:
        assert abs(L.sum() - sp.length) <= 1e-6 * sp.length
    if k == 2:  # libspiro's path2 turns a full loop more than symspiral's (the 47 above)
        ks = segs["ks"]  # a segment turns by θ(½) − θ(−½) = k₀ + k₂/24
        lib_turn = float(np.sum(ks[:, 0] + ks[:, 2] / 24))
        sym_turn = float(sp.theta[-1] - sp.theta[0])
        assert abs(lib_turn - sym_turn) > 2 * np.pi


def test_closed_g2_contour_is_libspiros():
    """On a closed contour of G2 'c' points libspiro solves the same equations as kind="clothoid"
    (two curvature coefficients per segment: a clothoid; θ and κ continuous at every point): span
    lengths and positions agree at equal arclength to libspiro's integration accuracy."""
    spiro = libspiro()
    if spiro is None:
        pytest.skip("libspiro not loadable")
    a = 2 * np.pi * (np.arange(12) + 0.25 * np.sin(np.arange(12))) / 12
    P = np.c_[300 * np.cos(a), 200 * np.sin(a) + 30 * np.cos(3 * a)]
    cps = [(x, y, "c") for x, y in P]
    sp = ss.from_spiro(cps, kind="clothoid")
    segs, xy, kap, L = _lib_curve(spiro, cps, 32)
    # libspiro's series integration (order 12, 4 steps a segment) is good to ~1e-12 relative here; 1e-9 leaves room
    assert np.allclose(L, sp.ds, rtol=1e-9, atol=0)
    ours = np.stack([sp.position(sp.s[i] + sp.ds[i] * np.arange(33) / 32 * (1 - 1e-15)) for i in range(sp.n_spans)])
    assert np.abs(ours - xy).max() <= 1e-9 * 300
    kap_ours = np.array([[seg["kappa_a"], seg["kappa_b"]] for seg in sp.segments])
    assert np.abs(kap_ours - kap[:, [0, -1]]).max() <= 1e-9 * np.abs(kap).max()


def test_large_closed_contour_no_spurious_loop_warning():
    """10,000 G2 points on a closed contour: no loop reported (the arclength grid's cumulative sum may
    end a few ulps past ``length``, which wraps to the start on a closed curve), the seam turns 2π, and —
    where libspiro loads — the span lengths are libspiro's."""
    n = 10000
    rng = np.random.default_rng(1)
    a = 2 * np.pi * (np.arange(n) + rng.uniform(-0.3, 0.3, n)) / n
    P = np.c_[300 * np.cos(a), 200 * np.sin(a)]
    sp = ss.from_spiro([(x, y, "c") for x, y in P], kind="clothoid")
    assert sp.warnings == ()
    assert abs(sp.theta[-1] - sp.theta[0] - 2 * np.pi) <= 1e-9
    spiro = libspiro()
    if spiro is not None:
        segs = spiro.run(spiro.points(P, "c" * n), n)
        L = spiro.sample(segs, 2)[3]
        assert np.allclose(L, sp.ds, rtol=1e-9, atol=0)


# ----------------------------------------------------------------------------- the default is libspiro's curve
def _size(cps):
    return float(np.ptp(_xy(cps), axis=0).max())


def _default_vs_libspiro(spiro, cps, num=256):
    """Largest distance, over the contour's size, from the default from_spiro curve to libspiro's (its
    segments evaluated from their curvature coefficients), and the difference of the span lengths."""
    segs, xy, kap, L = _lib_curve(spiro, cps, num)
    sp = ss.from_spiro(cps)
    assert sp.n_spans == len(L)
    # positions at equal fractions of each span's arclength: libspiro's samples are uniform in arclength too
    ours = np.stack([sp.position(sp.s[i] + sp.ds[i] * np.arange(num + 1) / num * (1 - 1e-15))
                     for i in range(sp.n_spans)])
    return np.abs(ours - xy).max() / _size(cps), np.abs(sp.ds - L).max() / _size(cps)


def _contours():
    rng = np.random.default_rng(24)
    out = {}
    for n in (10, 100):
        a = 2 * np.pi * (np.arange(n) + rng.uniform(-0.3, 0.3, n)) / n
        P = np.c_[300 * np.cos(a), 200 * np.sin(a) + 30 * np.cos(3 * a)]
        out[f"closed{n}"] = [(x, y, "c") for x, y in P]
        t = np.linspace(0, 3, n)
        Q = np.c_[100 * t, 40 * np.sin(2 * t) + rng.normal(0, 1, n)]
        out[f"open{n}"] = [(x, y, "{" if i == 0 else ("}" if i == n - 1 else "c")) for i, (x, y) in enumerate(Q)]
    # corners: a closed list of 'v' and 'c' (straight v-v spans, arcs next to the corners), and an open one
    out["corners_open"] = [(0, 0, "{"), (40, 30, "c"), (90, 35, "v"), (140, 0, "c"), (170, -20, "c"), (220, 10, "}")]
    out["path0"] = PATHS[0]
    out["path4"] = PATHS[4]
    return out


CONTOURS = _contours()


@pytest.mark.parametrize("name", sorted(CONTOURS))
def test_default_is_libspiros_curve(name):
    """Without a kind, from_spiro is libspiro's run_spiro: clothoid spans, free end tangents, constant curvature
    on the spans libspiro gives one coefficient ('{'/'v' to 'c', 'c' to 'v'/'}'), straight spans between two of
    '{ v }'.  Agreement to 1e-9 of the contour's size (measured: 6e-14 and below; path4's circle 7e-11)."""
    spiro = libspiro()
    if spiro is None:
        pytest.skip("libspiro not loadable (install libspiro-dev)")
    d, dl = _default_vs_libspiro(spiro, CONTOURS[name])
    assert d <= 1e-9 and dl <= 1e-9


def test_default_open_ends_have_constant_curvature():
    cps = CONTOURS["open10"]
    sp = ss.from_spiro(cps)
    assert abs(sp.kappa[0] - sp.kappa[1]) <= 1e-12 * np.abs(sp.kappa).max()
    assert abs(sp.kappa[-1] - sp.kappa[-2]) <= 1e-12 * np.abs(sp.kappa).max()
    assert set(sp.families) == {"clothoid"}
    old = ss.from_spiro(cps, kind="auto")  # the point types only, with interpolate's defaults, by name
    assert abs(old.kappa[0] - old.kappa[1]) > 1e-6 * np.abs(old.kappa).max()


def test_default_rejects_options_it_sets():
    with pytest.raises(InputError, match="kind='clothoid'"):
        ss.from_spiro(CONTOURS["open10"], end_tangents="cubic")


@pytest.mark.parametrize("k", [1, 2, 5])
def test_explicit_kind_keeps_the_point_types_only(k):
    """By name, kind="clothoid" still reads 'o' as a G2 point and gives clothoid spans (the default has
    cubic-curvature spans there: tests/test_spiro_g4.py); both go through the points."""
    sp = ss.from_spiro(PATHS[k], kind="clothoid")
    assert sp.converged and set(sp.families) == {"clothoid"}
    P = _xy(PATHS[k])
    assert np.abs(_data_positions(sp)[: len(P)] - P).max() <= 1e-9 * np.abs(P).max()
    default = ss.from_spiro(PATHS[k])
    assert {f.split(":")[0] for f in default.families} >= {"spiro"}
    assert np.abs(_data_positions(default)[: len(P)] - P).max() <= 1e-9 * np.abs(P).max()
