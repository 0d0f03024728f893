"""fit on shapes none of the other tests use (benchmarks/sweep_fit_unseen.py found each case): sparse exact
samples of a wavy contour, an airfoil with a sharp trailing edge, points on a straight line; each fit's
largest distance checked against a brute-force one (the data against dense samples of the fitted curve,
the closed polyline wrapping at the seam), and the refusals of noisy data kept."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

import symspiral as ss
from symspiral.core.fit import _why_not_within, corner_points, noise_sigma
from symspiral.errors import ConvergenceError, InputError


def brute(spline, q, closed: bool, per_point: int = 60) -> float:
    """Largest distance of q to the curve: each point's distance to the chords beside its nearest dense
    sample (wrapping at a closed curve's seam), plus the chords' sagitta bound κ h²/8."""
    n = per_point * len(q)
    s = np.linspace(0, spline.length, n + 1)
    c = spline.position(s)
    if closed:
        c = c[:-1]
    _, k = cKDTree(c).query(q)
    nc = len(c)
    best = np.full(len(q), np.inf)
    for a in (k - 1, k):
        a = a % nc if closed else np.clip(a, 0, nc - 2)
        p0, p1 = c[a], c[(a + 1) % nc]
        e = p1 - p0
        t = np.clip(np.einsum("ij,ij->i", q - p0, e) / np.einsum("ij,ij->i", e, e), 0, 1)
        best = np.minimum(best, np.hypot(*(q - p0 - t[:, None] * e).T))
    h = spline.length / n
    return float(best.max()) + float(np.max(np.abs(spline.curvature(s)))) * h * h / 8


def rose(m: int, lobes: int = 7) -> np.ndarray:
    """m points of the closed curve r = 1 + cos(lobes t)/4, evenly spaced in t."""
    t = np.linspace(0, 2 * np.pi, m, endpoint=False)
    r = 1 + 0.25 * np.cos(lobes * t)
    return np.c_[r * np.cos(t), r * np.sin(t)]


def naca2412(m: int) -> np.ndarray:
    """A NACA 2412 section (closed trailing edge: the x⁴ coefficient -0.1036), m points in cosine spacing
    from the trailing edge over the upper surface and back along the lower one: a corner at point 0."""
    u = np.linspace(0, 2 * np.pi, m, endpoint=False)
    x = 0.5 * (1 + np.cos(u))
    yt = 0.6 * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
    yc = np.where(x < 0.4, 0.125 * (0.8 * x - x**2), 0.02 / 0.36 * (0.2 + 0.8 * x - x**2))
    th = np.arctan(np.where(x < 0.4, 0.25 * (0.4 - x), 0.04 / 0.36 * (0.4 - x)))
    up = np.where(np.sin(u) >= 0, 1.0, -1.0)
    return np.c_[x - up * yt * np.sin(th), yc + up * yt * np.cos(th)]


@pytest.mark.parametrize("tol", [2.5e-3, 2.5e-4])
def test_sparse_exact_samples_are_interpolated_not_refused_as_noise(tol):
    """60 exact points of a 7-lobed contour: a clothoid fit within 1e-3 or 1e-4 of the size passes through
    56-60 of them (over a third), which the fit once refused as "tol below the noise"; the data have no
    noise: their third differences grow with the stride), so the spline within tol is returned."""
    q = rose(60)
    assert noise_sigma(q, True) == 0
    res = ss.fit(q, tol, kind="clothoid", closed=True)
    assert res.max_distance <= tol and brute(res.spline, q, True) <= tol * (1 + 1e-6)
    assert res.n_spans > 60 / 3


@pytest.mark.parametrize("rel", [1e-3, 1e-2])
def test_tol_below_the_noise_is_still_refused(rel):
    """The refusal stands on noisy data: a sine with noise σ, fitted within 0.3σ, follows the noise."""
    x = np.linspace(0, 6, 600)
    q = np.c_[x, np.sin(x)]
    sig = rel * float(np.hypot(*np.ptp(q, axis=0)))
    q = q + np.random.default_rng(600).normal(0, sig, q.shape)
    assert noise_sigma(q, False) == pytest.approx(sig, rel=0.2)
    with pytest.raises(ConvergenceError, match="noise") as e:
        ss.fit(q, 0.3 * sig, kind="clothoid")
    res = e.value.result
    assert res is not None and f"{res.max_distance:.3g}" in str(e.value)


def test_noise_sigma_reads_the_third_differences():
    """Δ³ of a curve grows with the stride, Δ³ of noise does not: a cosine's noise is 0 (below 1e-7 of its
    size), the same with noise σ = 1e-4 reads σ within 20 %."""
    a = np.linspace(0, 3, 400)
    q = np.c_[a, np.cos(a)]
    assert noise_sigma(q, False) < 1e-7
    noisy = q + np.random.default_rng(1).normal(0, 1e-4, q.shape)
    assert noise_sigma(noisy, False) == pytest.approx(1e-4, rel=0.2)


def polar(m: int, k: int = 9, a: float = 1 / 3, jitter: float = 0.0, seed: int = 0) -> np.ndarray:
    """m points of r = 1 + a cos(k t), at t evenly spaced or moved by up to ``jitter`` of the step."""
    t = np.linspace(0, 2 * np.pi, m, endpoint=False)
    if jitter:
        t = t + np.random.default_rng(seed).uniform(-jitter, jitter, m) * (2 * np.pi / m)
    r = 1 + a * np.cos(k * t)
    return np.c_[r * np.cos(t), r * np.sin(t)]


@pytest.mark.parametrize("m, sig", [(400, 1e-4), (800, 2e-5)])
def test_noise_below_the_curves_own_differences_is_read(m, sig):
    """Dense samples of a 9-lobed contour with noise below the curve's own Δ³ (h³ c‴ about 1e-3 at 400
    points): the stride ratio of |Δ³|² stays 30-47 there, which once read them as exact; the noise read
    from four strides is within a factor 1.5 of the σ added."""
    q = polar(m) + np.random.default_rng(m).normal(0, sig, (m, 2))
    assert sig / 1.5 < noise_sigma(q, True) < 1.5 * sig


def test_dense_noisy_contour_below_the_noise_is_refused():
    """400 points of the contour with σ = 1e-4 fitted within 3e-5: a spline within it interpolates nearly
    every point and has some 140 curvature extrema (the curve has 18): refused, the fit attached."""
    q = polar(400) + np.random.default_rng(7).normal(0, 1e-4, (400, 2))
    with pytest.raises(ConvergenceError, match="below the noise") as e:
        ss.fit(q, 3e-5, kind="clothoid", closed=True)
    assert e.value.result is not None and e.value.result.max_distance <= 3e-5


@pytest.mark.parametrize("q", [polar(200), polar(60, 7, 0.25), polar(37), polar(25), polar(43, 12, 0.25)]
                         + [polar(m, 7, 0.25, jitter=j) for m in (100, 200) for j in (0.05, 0.2, 0.45)]
                         + [polar(200, jitter=j) for j in (0.05, 0.2, 0.45)],
                         ids=["200", "rose60", "37", "25", "cos12_43"] + [f"rose{m}_j{j}" for m in (100, 200)
                                                                          for j in (0.05, 0.2, 0.45)]
                         + [f"200_j{j}" for j in (0.05, 0.2, 0.45)])
def test_exact_samples_show_no_noise(q):
    """Exact samples, sparse (a few points a lobe) or unevenly spaced (5-45 % of the step): no noise read
    (below 1e-6 of the size; unevenly spaced points move along the curve, not off it)."""
    assert noise_sigma(q, True) < 1e-6


@pytest.mark.parametrize("k, a", [(9, 1 / 3), (12, 0.25), (7, 0.25)])
def test_sparse_exact_samples_show_no_noise(k, a):
    """20-60 exact points of 7-12 lobes (2-8 points a lobe): their differences neither grow with the stride
    nor stay flat: no noise claimed."""
    assert all(noise_sigma(polar(m, k, a), True) == 0 for m in range(20, 61))


@pytest.mark.parametrize("m, k, a", [(25, 9, 1 / 3), (37, 9, 1 / 3), (43, 12, 0.25)])
def test_sparse_exact_samples_fit_at_a_coarse_tol(m, k, a):
    """A few exact points a lobe at tol = 0.03: once refused as noise while tol = 0.01 fitted; the fit is
    returned, within tol, with the curve's own 2k curvature extrema."""
    q = polar(m, k, a)
    res = ss.fit(q, 0.03, kind="clothoid", closed=True)
    assert res.max_distance <= 0.03 and brute(res.spline, q, True) <= 0.03 * (1 + 1e-6)
    assert res.fairness["extrema"] == 2 * k


def test_unevenly_spaced_exact_samples_are_fitted():
    q = polar(200, jitter=0.45)
    res = ss.fit(q, 1e-4, kind="clothoid", closed=True)
    assert res.max_distance <= 1e-4 and brute(res.spline, q, True) <= 1e-4 * (1 + 1e-6)


@pytest.mark.parametrize("at", [1, 39])
def test_corner_next_to_an_end_is_found(at):
    """A 90° polyline of 41 points with its corner at point 1 or 39: the end turns are no neighbours of
    themselves (once the clipped neighbours hid a corner there)."""
    x = np.arange(41, dtype=float)
    q = np.c_[np.minimum(x, at), np.maximum(x - at, 0)] * 0.1
    got, deg = corner_points(q, False)
    assert got.tolist() == [at] and deg[0] == pytest.approx(90)


def test_noise_is_not_offered_as_corners():
    """A noisy sine (σ = 1e-4 of its size, 3,000 points) turns by more than 25° at points where the noise
    is larger than the spacing; the failed fit's advice names no corners there."""
    x = np.linspace(0, 6, 3000)
    q = np.c_[x, np.sin(x)]
    sig = 1e-4 * float(np.hypot(*np.ptp(q, axis=0)))
    q = q + np.random.default_rng(5).normal(0, sig, q.shape)
    assert len(corner_points(q, False)[0]) > 0  # (the premise: the noise turns the chords)
    hint = _why_not_within(q, 10 * sig, "lac:2", False, 2000)
    assert "corners" not in hint and "noise" not in hint


def test_airfoil_corner_is_named_and_the_advice_works():
    """A radius family (lac:2) has no interpolant through the airfoil's sharp trailing edge; the error
    names that point and its turn, and its advice (the point as a corner) gives a fit within tol."""
    q = naca2412(150)
    tol = 1e-4 * float(np.hypot(*np.ptp(q, axis=0)))
    at, deg = corner_points(q, True)
    assert at.tolist() == [0] and 150 < deg[0] < 180  # the trailing edge: the surfaces meet at ~16°
    with pytest.raises(ConvergenceError, match=r"turn sharply at point 0 \(16\d°\): give it as corners=\[0\]"):
        ss.fit(q, tol, kind="lac:2", closed=True)
    res = ss.fit(q, tol, kind="lac:2", closed=True, corners=[0])
    assert res.max_distance <= tol and brute(res.spline, q, True) <= tol * (1 + 1e-6)


def test_airfoil_corner_in_cli_words(tmp_path, cli):
    q = naca2412(150)
    path = tmp_path / "naca.csv"
    np.savetxt(path, q, delimiter=",")
    tol = 1e-4 * float(np.hypot(*np.ptp(q, axis=0)))
    r = cli("fit", str(path), "--tol", repr(tol), "--kind", "lac:2", "--closed", "-q")
    assert r.returncode == 3
    assert "--corner 0" in r.stderr and "corners=" not in r.stderr and "Traceback" not in r.stderr


def test_smooth_contours_have_no_corners():
    for q, closed in ((rose(600), True), (rose(45, 6), True), (naca2412(600)[5:-5], False)):
        assert len(corner_points(q, closed)[0]) == 0


@pytest.mark.parametrize("kind", ["auto", "clothoid", "logspiral", "lac:2"])
def test_points_on_a_line_fit_one_straight_span(kind):
    """50 points on a straight line: kind="auto"'s interpolant of collinear knots is straight spans joined
    at corners, which once ended the fit in a broadcast ValueError; the fit is the line, one G2 span."""
    q = np.c_[np.linspace(0, 2, 50), np.full(50, 0.5)] @ np.array([[0.6, 0.8], [-0.8, 0.6]])
    res = ss.fit(q, 1e-3, kind=kind)
    assert res.n_spans == 1 and brute(res.spline, q, False) <= 1e-3
    assert np.max(np.abs(res.spline.curvature(np.linspace(0, res.spline.length, 50)))) < 1e-9


def test_nan_count_in_words():
    q = rose(60)
    q[7] = np.nan
    with pytest.raises(InputError, match=r"point 7 is not finite .* 1 of the 60 points is NaN"):
        ss.fit(q, 1e-3, closed=True)
