"""Loops in converged solutions are reported (symspiral.diagnostics, Spline.warnings)."""

import numpy as np
import pytest

import symspiral as ss
from symspiral.diagnostics import LENGTH_RATIO, loop_warnings, span_turning

# libspiro's test path3 (libspiro does not converge on it by design)
PATH3 = np.array([(233, 144), (341, 138), (386, 72), (443, 141), (467, 231), (377, 333)], float)


def _looping_clothoid_spline():
    """An exact clothoid span turning 3π (κ from 0.2 to 1.0 over L = 14), as a Spline: a loop."""
    from scipy.integrate import quad

    ka, kb, L = 0.2, 1.0, 14.0
    th = lambda t: L * (ka * t + (kb - ka) * t * t / 2)  # noqa: E731
    x = L * quad(lambda t: np.cos(th(t)), 0, 1, limit=200, epsabs=1e-13)[0]
    y = L * quad(lambda t: np.sin(th(t)), 0, 1, limit=200, epsabs=1e-13)[0]
    return ss.Spline(points=np.array([[0.0, 0.0], [x, y]]), rho=np.array([1 / ka, 1 / kb]), kappa=np.array([ka, kb]),
                     ds=np.array([L]), theta=np.array([0.0, th(1.0)]), multiplicity=(1, 1), families=("clothoid",))


def test_a_looping_span_is_reported():
    s = _looping_clothoid_spline()
    w = loop_warnings(s)
    chord = float(np.hypot(*s.points[1]))
    assert s.ds[0] / chord > LENGTH_RATIO and span_turning(s)[0] > 2 * np.pi
    assert len(w) == 1 and "loops" in w[0] and "turns" in w[0]
    assert s.warnings == tuple(w)


def test_path3_with_the_cubic_end_tangents_is_fair():
    """libspiro's path3 with the cubic's end tangents: Newton from the cubic start loops (the iteration
    is ended by the watch) and the continuation from the free-ended solution finds a fair spline with
    the same end tangents, no longer than the free one by much and without loop warnings."""
    s = ss.interpolate(PATH3, kind="clothoid", end_tangents="cubic")  # end tangents of the cubic
    free = ss.interpolate(PATH3, kind="clothoid", end_tangents="free")
    assert s.converged and s.warnings == ()
    assert s.length < 1.1 * free.length
    ratio = s.ds / np.hypot(*np.diff(PATH3, axis=0).T)
    assert np.all(ratio < LENGTH_RATIO) and np.all(span_turning(s) < 2 * np.pi)


def test_path3_free_ended_is_fair():
    s = ss.interpolate(PATH3, kind="clothoid", end_tangents="free")
    assert s.converged and s.warnings == ()
    # and far shorter than the looping solution (length 940) the iteration used to accept
    assert s.length < 0.7 * 940


def test_turning_of_clothoid_spans_is_the_integral_of_abs_curvature():
    s = ss.interpolate(PATH3, kind="clothoid", end_tangents="free")
    a, b = s.span_end_values()
    L = s.ds
    # κ linear on each span: ∫|κ| ds = L(|κa| + |κb|)/2 without a sign change, L(κa² + κb²)/(2|κa − κb|) with one
    exact = np.where(a * b >= 0, L * (np.abs(a) + np.abs(b)) / 2, L * (a * a + b * b) / (2 * np.abs(a - b)))
    assert np.allclose(span_turning(s, samples=256), exact, rtol=1e-4)


def test_thresholds_are_parameters():
    s = ss.interpolate(PATH3, kind="clothoid", end_tangents="free")
    ratio = s.ds / np.hypot(*np.diff(PATH3, axis=0).T)
    w = loop_warnings(s, length_ratio=float(np.median(ratio)), max_turning=np.inf)
    assert len(w) == int(np.sum(ratio > np.median(ratio))) and all("times its chord" in m for m in w)
    w = loop_warnings(s, length_ratio=np.inf, max_turning=1.0)
    assert len(w) == int(np.sum(span_turning(s) > 1.0)) and all("rad" in m for m in w)


def test_a_loop_never_passes_silently():
    """interpolate warns (LoopWarning) on a converged looping spline and stays quiet on fair ones; its
    cheap bound uses the thresholds of symspiral.diagnostics."""
    import warnings

    import pytest

    from symspiral.core import solver
    from symspiral.diagnostics import MAX_TURNING
    from symspiral.errors import LoopWarning

    # private: the solver keeps its own copies of the thresholds (no diagnostics import on the solve path)
    assert (solver._LENGTH_RATIO, solver._MAX_TURNING) == (LENGTH_RATIO, MAX_TURNING)
    with pytest.warns(LoopWarning, match="span 0"):
        # private: interpolate converges to the fair solution of these two points, never to this loop, so
        # only the check interpolate runs on its result (solver._warn_loops) can be handed the loop
        solver._warn_loops(_looping_clothoid_spline())
    with warnings.catch_warnings():  # fair splines: interpolate, which runs the check, stays quiet
        warnings.simplefilter("error")
        ss.interpolate(PATH3, kind="clothoid", end_tangents="free")
        a = np.linspace(0, 3, 12)
        ss.interpolate(np.c_[np.cos(a), np.sin(a)] * np.exp(0.1 * a)[:, None])


def _reversals_loop(p, closed, rel_tol=1e-10):
    """The points where the chords into and out of a point are opposite, one point at a time in plain floats."""
    p = [tuple(map(float, q)) for q in p]
    m = len(p)
    out = []
    for i in range(m) if closed else range(1, m - 1):
        (x0, y0), (x1, y1), (x2, y2) = p[i - 1], p[i], p[(i + 1) % m]
        ax, ay, bx, by = x1 - x0, y1 - y0, x2 - x1, y2 - y1
        cross, dot = ax * by - ay * bx, ax * bx + ay * by
        if dot < 0 and abs(cross) <= rel_tol * (np.hypot(ax, ay) * np.hypot(bx, by)):
            out.append(i)
    return out


@pytest.mark.parametrize("closed", [False, True])
def test_reversals_point_by_point(closed):
    from symspiral.diagnostics import reversals

    rng = np.random.default_rng(5)
    for trial in range(20):
        p = np.cumsum(rng.normal(size=(int(rng.integers(3, 60)), 2)), axis=0)
        for i in rng.integers(1, len(p) - 1, 3):  # the data turn back at point i: exactly, within, beyond the tolerance
            tilt = rng.choice([0.0, 1e-12, 1e-8])
            p[i + 1] = p[i] - (p[i] - p[i - 1]) * rng.uniform(0.5, 2) + tilt * np.array([-1.0, 1.0])
        assert reversals(p, closed) == _reversals_loop(p, closed)
    assert reversals(np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.0]])) == [1]
    assert reversals(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])) == []
