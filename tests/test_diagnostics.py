"""Loops in converged solutions are reported (symspiral.diagnostics, Spline.warnings)."""

import numpy as np

import symspiral as ss
from symspiral.diagnostics import LENGTH_RATIO, loop_warnings, span_turning

# libspiro's test path3 (libspiro does not converge on it by design)
PATH3 = np.array([(233, 144), (341, 138), (386, 72), (443, 141), (467, 231), (377, 333)], float)


def test_path3_with_the_cubic_end_tangents_loops_and_is_reported():
    s = ss.interpolate(PATH3, kind="clothoid")  # end tangents of the cubic (the default)
    assert s.converged
    w = loop_warnings(s)
    named = sorted(int(m.split()[1]) for m in w)
    ratio = s.ds / np.hypot(*np.diff(PATH3, axis=0).T)
    expected = np.flatnonzero((ratio > LENGTH_RATIO) | (span_turning(s) > 2 * np.pi))
    assert named == list(expected) and len(named) >= 1
    assert all("loops" in m and "turns" in m for m in w)
    assert s.warnings == tuple(w)


def test_path3_free_ended_is_fair():
    s = ss.interpolate(PATH3, kind="clothoid", end_tangents="free")
    assert s.converged and s.warnings == ()
    # and it is much shorter than the looping solution
    assert s.length < 0.7 * ss.interpolate(PATH3, kind="clothoid").length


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
