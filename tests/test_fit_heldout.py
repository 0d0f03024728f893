"""fit on held-out data: randomised (seeded) ellipse arcs, closed superellipses, sines and log spirals,
exact and noisy, each fit's largest distance checked against a brute-force one (the data against
dense samples of the fitted curve), its curvature extrema against the exact curve's; and bad input."""

import numpy as np
import pytest

import symspiral as ss
from symspiral.curves.fairness import fairness_of_samples
from symspiral.errors import ConvergenceError, InputError


def held_out(rng, family, m):
    """m points of a random curve of ``family`` (evenly spaced in its parameter), whether it is closed,
    and the exact curve's curvature extrema (from its analytic curvature on a dense parameter grid)."""
    u_dense = None
    if family == "ellipse":
        r, a0, span = rng.uniform(1.5, 6.0), rng.uniform(0, 2 * np.pi), rng.uniform(1.0, 2 * np.pi - 0.4)
        f = lambda u: np.c_[r * np.cos(u), np.sin(u)]  # noqa: E731
        u, closed = np.linspace(a0, a0 + span, m), False
    elif family == "superellipse":
        e, r = rng.uniform(2.5, 5.0), rng.uniform(1.0, 2.5)
        f = lambda u: np.c_[r * np.sign(np.cos(u)) * np.abs(np.cos(u)) ** (2 / e),  # noqa: E731
                            np.sign(np.sin(u)) * np.abs(np.sin(u)) ** (2 / e)]
        u, closed = np.linspace(0, 2 * np.pi, m, endpoint=False), True
        u_dense = np.linspace(0, 2 * np.pi, 20001)[:-1]
    elif family == "sine":
        amp, per = rng.uniform(0.2, 1.0), rng.uniform(1.0, 3.0)
        f = lambda u: np.c_[u, amp * np.sin(2 * np.pi * u / per)]  # noqa: E731
        u, closed = np.linspace(0, per * rng.uniform(1.0, 2.5), m), False
    else:
        b, turns = rng.uniform(0.1, 0.3), rng.uniform(0.7, 2.0)
        f = lambda u: np.exp(b * u)[:, None] * np.c_[np.cos(u), np.sin(u)]  # noqa: E731
        u, closed = np.linspace(0, 2 * np.pi * turns, m), False
    if u_dense is None:
        u_dense = np.linspace(u[0], u[-1], 20001)
    p = f(u_dense)
    d1 = np.gradient(p, u_dense, axis=0)
    d2 = np.gradient(d1, u_dense, axis=0)
    kap = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3
    s = np.concatenate([[0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
    keep = slice(2, -2) if not closed else slice(None)  # one-sided differences at open ends
    ext = fairness_of_samples(s[keep], kap[keep], closed=closed)["extrema"]
    return f(u), closed, ext



def noisy_held_out(seed: int, family: str, m: int, rel: float = 1e-3):
    """:func:`held_out` of ``seed`` with Gaussian noise σ = ``rel`` of the clean points' diagonal: the noisy
    points, whether closed, the exact curve's curvature extrema, and tol = 3σ."""
    rng = np.random.default_rng(seed)
    q, closed, ext = held_out(rng, family, m)
    sig = rel * float(np.hypot(*np.ptp(q, axis=0)))
    return q + rng.normal(0, sig, q.shape), closed, ext, 3 * sig


def brute_distance(spline, q, per_point: int = 40):
    """Largest distance of the data to the curve by dense samples (no foot-point Newton): each point's
    distance to the polyline of the samples near it, and the bound on that polyline's offset from the
    curve (the sagitta κ h²/8 of a chord h)."""
    from scipy.spatial import cKDTree

    s = np.linspace(0, spline.length, per_point * len(q))
    c = spline.position(s)
    _, k = cKDTree(c).query(q)
    best = np.full(len(q), np.inf)
    for a in (k - 1, k):  # the segments on both sides of the nearest sample
        a = np.clip(a, 0, len(c) - 2)
        p0, p1 = c[a], c[a + 1]
        e = p1 - p0
        t = np.clip(np.einsum("ij,ij->i", q - p0, e) / np.einsum("ij,ij->i", e, e), 0, 1)
        best = np.minimum(best, np.hypot(*(q - p0 - t[:, None] * e).T))
    h = spline.length / (len(s) - 1)
    kmax = float(np.max(np.abs(spline.curvature(s))))
    return float(best.max()), kmax * h * h / 8 + 1e-12 * spline.length


CASES = [(fam, seed) for seed in range(2) for fam in ("ellipse", "superellipse", "sine", "logspiral")]


@pytest.mark.parametrize("family,seed", CASES)
def test_exact_held_out_within_tol_and_fair(family, seed):
    rng = np.random.default_rng(1000 + seed)
    m = int(rng.integers(150, 700))
    q, closed, ext = held_out(rng, family, m)
    size = float(np.hypot(*np.ptp(q, axis=0)))
    tol = size * 10 ** rng.uniform(-5, -2)
    res = ss.fit(q, tol, closed=closed)
    d, sag = brute_distance(res.spline, q)
    assert res.max_distance <= tol
    # the reported distance is measured, never below the true one: an open end's data point is measured
    # to the curve's end point (an upper bound where the point lies beside the curve near its end)
    assert d <= res.max_distance + sag + 1e-9 * tol
    assert d <= tol + sag
    assert not res.spline.warnings, res.spline.warnings
    fr = res.fairness
    assert fr["max_jump"] < 1e-6 * max(1.0, np.max(np.abs(res.spline.curvature(res.spline.s))))
    assert fr["extrema"] <= ext + 2, (fr["extrema"], ext)  # +2: ends of an arc cut at a near-extremum


@pytest.mark.parametrize("family,seed", [(f, s) for s in range(2) for f in ("ellipse", "sine", "superellipse")])
def test_noisy_held_out_within_three_sigma(family, seed):
    rng = np.random.default_rng(2000 + seed)
    m = int(rng.integers(300, 900))
    q, closed, ext = held_out(rng, family, m)
    size = float(np.hypot(*np.ptp(q, axis=0)))
    sig = 1e-3 * size
    q = q + rng.normal(0, sig, q.shape)
    res = ss.fit(q, 3 * sig, closed=closed)
    d, sag = brute_distance(res.spline, q)
    assert res.max_distance <= 3 * sig and d <= 3 * sig + sag
    assert not res.spline.warnings


def test_ten_exact_points_with_a_tiny_tol_are_interpolated():
    a = np.linspace(0, 2.0, 10)
    q = np.c_[np.cos(a), 0.5 * np.sin(a)]
    res = ss.fit(q, 1e-12)
    assert res.max_distance <= 1e-12
    ref = ss.interpolate(q)
    assert res.n_spans <= ref.n_spans


def test_max_spans_error_carries_the_measured_spline():
    x = np.linspace(0, 4 * np.pi, 400)
    with pytest.raises(ConvergenceError) as e:
        ss.fit(np.c_[x, np.sin(x)], 1e-6, kind="clothoid", max_spans=3)
    res = e.value.result
    d, sag = brute_distance(res.spline, np.c_[x, np.sin(x)])
    assert res.n_spans <= 3 and abs(d - res.max_distance) <= sag + 1e-9
    assert f"{res.max_distance:.3g}" in str(e.value)


@pytest.mark.parametrize("tol,match", [(float("nan"), "tol must be finite"), (float("inf"), "tol must be finite"),
                                       (1e-300, "far below what doubles resolve")])
def test_bad_tol(tol, match):
    a = np.linspace(0, 2, 50)
    with pytest.raises(InputError, match=match):
        ss.fit(np.c_[np.cos(a), np.sin(a)], tol)


def test_nan_and_duplicate_runs():
    a = np.linspace(0, 2, 50)
    q = np.c_[np.cos(a), np.sin(a)]
    bad = q.copy()
    bad[7, 1] = np.nan
    with pytest.raises(InputError, match="point 7 is not finite"):
        ss.fit(bad, 1e-3)
    dup = np.vstack([q[:10], np.repeat(q[10:11], 3, axis=0), q[11:]])
    with pytest.raises(InputError, match=r"points 10\.\.12 are 3 copies"):
        ss.fit(dup, 1e-3)


def test_progress_true_is_accepted_and_callables_see_passes():
    a = np.linspace(0, 2, 300)
    seen = []
    ss.fit(np.c_[3 * np.cos(a), np.sin(a)], 1e-4, progress=seen.append)
    assert seen and {"pass", "spans", "max_distance", "within_tol"} <= set(seen[0])
    ss.fit(np.c_[3 * np.cos(a), np.sin(a)], 1e-4, progress=True)
    with pytest.raises(InputError, match="progress must be"):
        ss.fit(np.c_[3 * np.cos(a), np.sin(a)], 1e-4, progress="yes")


def test_straight_piece_joins_a_tangent_arc_g1_and_a_true_corner_stays_one():
    """A line continued by a tangent arc (the data are G1 there): the join is G1, the tangent angle
    continuous to round-off; a half circle closed by its diameter (true corners): corners kept."""
    rng = np.random.default_rng(4)
    line = np.c_[np.linspace(-2, 0, 80, endpoint=False), np.zeros(80)]
    a = np.linspace(0, 1.2, 100)
    q = np.vstack([line, np.c_[np.sin(a), 1 - np.cos(a)]]) + 1e-4 * rng.standard_normal((180, 2))
    res = ss.fit(q, 1e-3, corners=[80], lines=[0])
    assert res.joins == ((80, "g1"),) and res.max_distance <= 1e-3
    sp = res.spline
    ta, tb = sp.span_thetas()
    c = sp.corners[0]
    assert abs(ta[c] - tb[c - 1]) < 1e-9
    assert ss.verify(sp).verified
    t = np.linspace(-np.pi / 2, np.pi / 2, 120)
    d = np.vstack([np.c_[np.cos(t), np.sin(t)], np.c_[np.zeros(38), np.linspace(1, -1, 40)[1:-1]]])
    res = ss.fit(d + 1e-4 * rng.standard_normal(d.shape), 1e-3, closed=True, corners=[0, 119], lines=[1])
    assert res.joins == ((0, "corner"), (119, "corner"))


def test_progress_bar_waits_a_second_then_reports_plain_lines():
    import io

    from symspiral.core.fit import ProgressBar

    now = [0.0]
    out = io.StringIO()  # not a terminal: plain lines, at most one a second
    bar = ProgressBar(stream=out, clock=lambda: now[0])
    info = {"pass": 1, "spans": 5, "max_distance": 2e-3, "within_tol": False}
    bar(info)
    assert out.getvalue() == ""  # a fit under a second shows nothing
    now[0] = 1.5
    bar(dict(info, **{"pass": 2}))
    now[0] = 1.7
    bar(dict(info, **{"pass": 3}))
    lines = out.getvalue().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fit: pass 2, 5 spans, largest distance 0.002 (over tol)")
    bar.close()


def test_cli_bad_points_are_worded_for_the_command_line(tmp_path, cli):
    src = tmp_path / "p.csv"
    a = np.linspace(0, 2, 40)
    rows = [f"{x!r},{y!r}" for x, y in zip(np.cos(a).tolist(), np.sin(a).tolist())]
    rows[5] = "nan,0.5"
    src.write_text("\n".join(rows) + "\n")
    r = cli("fit", str(src), "--tol", "1e-3")
    assert r.returncode == 2 and r.stderr.startswith("error:") and "Traceback" not in r.stderr
    assert "5" in r.stderr
