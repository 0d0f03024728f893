"""Tests of symspiral.curves.lcg: Table 1, the PH cubic's closed form, splines, and the Fig. 3 configurations."""

from __future__ import annotations

import json
import math
import pathlib

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import quad

from symspiral.curves import lcg
from symspiral.errors import InputError
from symspiral.curves.ph import PHCubic

ROOT = pathlib.Path(__file__).resolve().parents[1]
TABLE1 = lcg.table1_curves()


@pytest.mark.parametrize("name", sorted(TABLE1))
def test_table1_from_parametric_forms(name):
    triple, t_range, expected = TABLE1[name]
    r = lcg.analyze(triple, t_range=t_range, samples=128)
    if math.isinf(expected):
        assert r.kind == "circle" and r.is_circle
        assert r.fitted_slope == math.inf and r.slope_expr == sp.oo
        return
    assert r.kind == "curve" and len(r.branches) == 1 and r.extrema_t.size == 0
    assert abs(r.fitted_slope - expected) < 1e-8
    assert np.allclose(r.slope, expected, atol=1e-8)
    assert sp.simplify(r.slope_expr - expected) == 0
    # the graph really is the line: finite differences of the sampled (x, y)
    fd = np.diff(r.y) / np.diff(r.x)
    assert np.allclose(fd, expected, atol=1e-6)


def test_table1_without_symbolic_slope_and_parameter_sampling():
    triple, t_range, _ = TABLE1["clothoid"]
    r = lcg.analyze(triple, t_range=t_range, samples=64, sampling="parameter", symbolic=False)
    assert r.slope_expr is None and r.sampling == "parameter"
    assert np.allclose(np.diff(r.t), np.diff(r.t)[0])
    assert abs(r.fitted_slope + 1) < 1e-8


def test_arclength_uniform_sampling_of_a_bezier_curve():
    P = np.array([[0, 0], [1, 2], [3, 2.5], [4, 0.5]], float)
    r = lcg.analyze(P, samples=21)
    d = lambda t: np.hypot(*(3 * ((1 - t) ** 2 * (P[1] - P[0]) + 2 * t * (1 - t) * (P[2] - P[1]) + t**2 * (P[3] - P[2]))))
    s = [quad(d, 0, ti, epsabs=1e-13)[0] for ti in r.t]
    assert np.allclose(s, r.s, atol=1e-9)
    assert np.allclose(np.diff(r.s), r.s[-1] / 20)


def test_ph_closed_form_matches_generic_bezier_path():
    c = PHCubic.from_points((0, 0), (1.4, 0.3), (2.0, 1.5))
    r_ph = lcg.analyze(c, samples=101)
    r_bz = lcg.analyze(c.control_points, samples=101)
    assert np.allclose(r_ph.t, r_bz.t, atol=1e-9)
    assert np.allclose(r_ph.x, r_bz.x, atol=1e-10)
    assert np.allclose(r_ph.y, r_bz.y, atol=1e-8)
    assert np.allclose(r_ph.slope, r_bz.slope, rtol=1e-7, atol=1e-8)
    # closed form vs finite differences along the sampled graph (midpoint rule)
    assert r_ph.extrema_t.size == 1 and abs(r_ph.extrema_t[0] - c.curvature_extremum) < 1e-12
    # closed form vs secants of the sampled graph, on a curve with monotone curvature
    m = PHCubic.from_points((0, 0), (0.3, -0.2), (1, 0))
    r_m = lcg.analyze(m, samples=401)
    assert len(r_m.branches) == 1
    mid = m.parameter_at_arclength(0.5 * (r_m.s[1:] + r_m.s[:-1]))
    fd = np.diff(r_m.y) / np.diff(r_m.x)
    assert np.allclose(fd, m.lcg_slope(mid), rtol=1e-4, atol=1e-4)
    assert np.all(r_ph.slope <= 0.75)
    # closed form in sympy: 3/4 - (u0 v1)^2 / sigma'(t)^2 at the curve's own coefficients
    f = sp.lambdify(sp.Symbol("t", real=True), r_ph.slope_expr)
    assert np.allclose([float(f(q)) for q in r_ph.t[::10]], r_ph.slope[::10])


def test_curvature_extremum_splits_the_graph():
    c = PHCubic.from_points((0, 0), (1, 1), (2, 0))      # symmetric: extremum at t = 1/2
    r = lcg.analyze(c, samples=200)
    assert r.extrema_t.size == 1 and abs(r.extrema_t[0] - 0.5) < 1e-12
    assert abs(r.extrema_s[0] - c.length / 2) < 1e-12
    assert len(r.branches) == 2 and np.allclose(r.branch_slopes[0], r.branch_slopes[1])
    # same through the generic path, refined by root finding
    rb = lcg.analyze(c.control_points, samples=200)
    assert rb.extrema_t.size == 1 and abs(rb.extrema_t[0] - 0.5) < 1e-10


def test_inflection_and_straight_line():
    S = np.array([[0, 0], [1, 1], [2, -1], [3, 0]], float)
    r = lcg.analyze(S, samples=101)
    assert r.inflections_t.size == 1 and abs(r.inflections_t[0] - 0.5) < 1e-10
    assert len(r.branches) >= 2
    line = lcg.analyze(np.array([[0, 0], [1, 1], [3, 3]], float))
    assert line.kind == "line" and math.isnan(line.fitted_slope)


class StandInSpline:
    """A spline-like object: radius linear in arclength on each span (log-spiral spline), given by knots."""

    def __init__(self, s, rho):
        self.s = np.asarray(s, float)
        self.rho_knots = np.asarray(rho, float)
        self.length = float(self.s[-1])

    def radius(self, s):
        return np.interp(s, self.s, self.rho_knots)

    def position(self, s):
        # heading by integrating 1/rho; enough for a stand-in
        s = np.atleast_1d(np.asarray(s, float))
        g = np.linspace(0, self.length, 2001)
        th = np.concatenate([[0], np.cumsum(np.diff(g) / self.radius(g[1:]))])
        x = np.concatenate([[0], np.cumsum(np.diff(g) * np.cos(th[1:]))])
        y = np.concatenate([[0], np.cumsum(np.diff(g) * np.sin(th[1:]))])
        return np.stack([np.interp(s, g, x), np.interp(s, g, y)], axis=-1)


def test_spline_like_object_log_spiral_spans_have_slope_one():
    spl = StandInSpline([0, 1, 2.5, 3], [1.0, 2.0, 3.0, 3.2])
    r = lcg.analyze(spl, samples=120)
    assert r.kind == "curve" and r.extrema_t.size == 0
    assert len(r.branches) == 3          # split at the interior knots, where d(rho)/ds jumps
    assert np.allclose(r.slope, 1.0, atol=1e-6)
    assert np.allclose(r.branch_slopes, 1.0, atol=1e-6)
    assert abs(r.fitted_slope - 1.0) < 1e-6
    assert np.allclose(r.s, np.linspace(0, 3, 120))


def test_spline_like_object_with_radius_minimum_at_a_knot():
    spl = StandInSpline([0, 1, 2], [2.0, 1.0, 3.0])
    r = lcg.analyze(spl, samples=101)
    assert r.extrema_s.size == 1 and r.extrema_s[0] == 1.0
    assert len(r.branches) == 2 and abs(r.fitted_slope - 1) < 1e-6


class StandInClothoid:
    """rho = 1/s on (0.5, 2) -- an arc of a clothoid, LCG slope -1."""

    length = 1.5
    s = np.array([0.0, 1.5])

    def radius(self, s):
        return 1.0 / (np.asarray(s) + 0.5)

    def position(self, s):
        return np.zeros(np.shape(s) + (2,))


def test_spline_like_clothoid():
    r = lcg.analyze(StandInClothoid(), samples=50)
    assert abs(r.fitted_slope + 1) < 1e-5


def _core_interpolate():
    try:
        from symspiral import interpolate
    except Exception:  # pragma: no cover - depends on the core solver being present
        return None
    return interpolate


@pytest.mark.skipif(_core_interpolate() is None, reason="needs the core solver")
def test_log_spiral_spline_from_the_core_has_slope_one():
    spl = _core_interpolate()(np.array([[0, 0], [1, 0.5], [2, 0.6], [3, 0.3]]))
    r = lcg.analyze(spl, samples=150)
    assert len(r.branches) == len(spl.s) - 1
    assert np.allclose(r.branch_slopes, 1.0, atol=1e-6)
    assert abs(r.fitted_slope - 1.0) < 1e-6


def test_fig3_configurations():
    data = json.loads((ROOT / "paper_figures" / "data" / "katayama_fig3.json").read_text())
    seen = []
    for panel, p in data["panels"].items():
        c = PHCubic.from_points(p["P0"], p["V"], p["P3"])
        r = lcg.analyze(c)
        assert abs(r.fitted_slope - p["target_slope"]) < 0.01, panel
        assert len(r.branches) == 1
        assert np.allclose(c.control_points, p["control_points"], atol=1e-12)
        seen.append(p["target_slope"])
    assert sorted(seen) == [-2.98, 0.31, 0.73]


def test_slope_near_075_means_a_straighter_graph():
    """The spread of the pointwise slope shrinks as the fitted slope nears 0.75 (paper, sec. 4)."""
    data = json.loads((ROOT / "paper_figures" / "data" / "katayama_fig3.json").read_text())
    spread = {}
    for p in data["panels"].values():
        r = lcg.analyze(PHCubic.from_points(p["P0"], p["V"], p["P3"]))
        spread[p["target_slope"]] = np.ptp(r.slope)
    assert spread[0.73] < spread[0.31] < spread[-2.98]


def test_errors_and_plot():
    with pytest.raises(InputError, match="t_range"):
        lcg.analyze(TABLE1["log_spiral"][0])
    with pytest.raises(InputError):
        lcg.analyze("not a curve")
    with pytest.raises(InputError, match="sampling"):
        lcg.analyze(np.eye(2) * 3 + 1, sampling="random")
    c = PHCubic.from_points((0, 0), (1, 1), (2, 0))
    ax = lcg.analyze(c).plot()
    assert len(ax.lines) >= 2
    circle = lcg.analyze(TABLE1["circle"][0], t_range=(0, 1))
    assert "±∞" in circle.plot().get_title()
