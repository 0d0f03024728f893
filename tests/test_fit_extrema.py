"""No more curvature extrema than the curve: exact curves sampled, fitted, and the fit's curvature extrema
counted on a dense evaluation of its curvature against the exact curve's (from the curve's own map).  The
cases are ones whose grown fit left a spurious maximum and minimum next to each other (sparse samples of a
superellipse and of an epitrochoid in ``lac:2``: 12 and 20 extrema at 260edf0 for curves of 8 and 12)."""

import numpy as np
import pytest

import symspiral as ss
from symspiral.core.fairness import fairness
from symspiral.core.fit_extrema import extremum_knots
from test_fit_unseen import brute


def count_extrema(kappa: np.ndarray, closed: bool, rel: float = 1e-6) -> int:
    """Sign changes of the differences of sampled curvatures (changes below ``rel`` of the range ignored)."""
    dk = np.diff(kappa)
    sig = np.sign(dk[np.abs(dk) > rel * (kappa.max() - kappa.min())])
    n = int(np.count_nonzero(sig[1:] != sig[:-1]))
    return n + int(closed and sig.size > 1 and sig[0] != sig[-1])


def exact_extrema(f, lo: float, hi: float, closed: bool) -> int:
    """Curvature extrema of the parametric curve f on [lo, hi] by differences of f on a dense grid."""
    u = np.linspace(lo, hi, 40001)[:-1] if closed else np.linspace(lo, hi, 40001)
    h = 1e-5 * (hi - lo)
    d1 = (f(u + h) - f(u - h)) / (2 * h)
    d2 = (f(u + h) - 2 * f(u) + f(u - h)) / (h * h)
    kap = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3
    return count_extrema(kap, closed)


def fitted_extrema(spline, closed: bool) -> int:
    s = np.union1d(np.linspace(0, spline.length, 50001), spline.s)
    return count_extrema(np.asarray(spline.curvature(s), float), closed)


def superellipse(e: float, r: float):
    return lambda u: np.c_[r * np.sign(np.cos(u)) * np.abs(np.cos(u)) ** (2 / e),
                           np.sign(np.sin(u)) * np.abs(np.sin(u)) ** (2 / e)]


def epitrochoid(u):
    return np.c_[4 * np.cos(u) - 0.4 * np.cos(4 * u), 4 * np.sin(u) - 0.4 * np.sin(4 * u)]


def warped(m: int) -> np.ndarray:
    """m parameters round the circle, denser and sparser in three waves (a monotone warp)."""
    u = np.linspace(0, 2 * np.pi, m, endpoint=False)
    return u + 0.35 * np.sin(3 * u) / 3


CASES = [  # (curve, parameters, kind, tol relative to the diagonal)
    pytest.param(superellipse(4.5, 2.0), np.linspace(0, 2 * np.pi, 150, endpoint=False), "lac:2", 1e-4,
                 id="superellipse-4.5-lac2"),
    pytest.param(superellipse(4.0, 2.0), np.linspace(0, 2 * np.pi, 150, endpoint=False), "lac:2", 1e-4,
                 id="superellipse-4-lac2"),
    pytest.param(epitrochoid, warped(150), "lac:2", 1e-4, id="epitrochoid-uneven-lac2"),
]


@pytest.mark.parametrize("f, u, kind, rel", CASES)
def test_no_more_extrema_than_the_curve(f, u, kind, rel):
    q = f(u)
    tol = rel * float(np.hypot(*np.ptp(q, axis=0)))
    res = ss.fit(q, tol, kind=kind, closed=True)
    exact = exact_extrema(f, 0.0, 2 * np.pi, True)
    assert exact in (8, 12)  # (the curves' own: a superellipse's 4 corners and 4 flats, the lobes' 3 each)
    assert fitted_extrema(res.spline, True) <= exact
    assert brute(res.spline, q, True) <= tol * (1 + 1e-6)
    assert res.max_distance <= tol


def test_extremum_knots_names_every_extremum():
    """extremum_knots finds as many extrema as fairness counts, each at a knot of a clothoid spline (κ linear
    on each span) where the knots' curvatures turn."""
    t = np.linspace(0, 3, 15)
    q = np.c_[t, 0.3 * np.sin(2 * t) + 0.02 * np.cos(9 * t)]
    sp = ss.interpolate(q, kind="clothoid")
    at, kap = extremum_knots(sp, False)
    assert len(at) == fitted_extrema(sp, False) == fairness(sp)["extrema"] > 0
    kn = np.asarray(sp.curvature(np.asarray(sp.s)), float)
    d = np.diff(kn)
    turns = np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1])) + 1  # knots where the knots' curvatures turn
    assert set(turns.tolist()) == set(at.tolist())
    np.testing.assert_allclose(kap, kn[at])


def test_the_pass_keeps_a_fit_as_fair_as_the_curve():
    """An arc of an ellipse (one curvature extremum, at its vertex) fitted in every radius family: the pass
    leaves its one extremum, within tol."""
    u = np.linspace(-1.2, 1.4, 400)
    q = np.c_[3 * np.cos(u), np.sin(u)]
    tol = 1e-4 * float(np.hypot(*np.ptp(q, axis=0)))
    for kind in ("lac:-1", "lac:2", "logspiral"):
        res = ss.fit(q, tol, kind=kind)
        assert fitted_extrema(res.spline, False) <= 1
        assert brute(res.spline, q, False) <= tol * (1 + 1e-6)
