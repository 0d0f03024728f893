"""Design by the radius graph and by the evolute (symspiral.curves.design)."""

from __future__ import annotations

import json
import pathlib

import mpmath as mp
import numpy as np
import pytest

import symspiral as ss
from symspiral.curves.design import RadiusGraph, from_radius_graph
from symspiral.errors import InputError

DATA = pathlib.Path(__file__).resolve().parents[1] / "paper_figures" / "data"
WAVE = [[0, 0], [1, 0.4], [2, 0.5], [3, 0.2], [4, -0.4], [5, -0.6], [6, -0.4]]


def fig3_points():
    return np.array(json.loads((DATA / "kuroda_fig3.json").read_text())["points"], float)


def size(sp):
    return float(max(np.ptp(sp.points[:, 0]), np.ptp(sp.points[:, 1])))


# ---------------------------------------------------------------------------------- the graph
# Kuroda's Fig. 3 with the paper's end condition (its evolute's two cusps); the edits below hold the end
# tangents that the cubic's rows pin (with the default not-a-knot ends they are solved unknowns)
CASES = {
    "fig3": lambda: ss.interpolate(fig3_points(), end_tangents="cubic"),
    "auto": lambda: ss.interpolate(WAVE, kind="auto", end_tangents="cubic"),
    "clothoid": lambda: ss.interpolate(WAVE, kind="clothoid"),
    "lac": lambda: ss.interpolate(fig3_points(), kind="lac", alpha=0.5),
    "double knot": lambda: ss.interpolate(fig3_points(), point_types={3: "g1"}),
    "corner": lambda: ss.interpolate(fig3_points(), point_types={4: "corner"}),
}


@pytest.mark.parametrize("case", CASES)
def test_round_trip(case):
    sp = CASES[case]()
    g = sp.radius_graph()
    assert isinstance(g, RadiusGraph)
    back = ss.from_radius_graph(g)
    assert np.array_equal(back.knot_values, sp.knot_values) and np.array_equal(back.ds, sp.ds)
    # the points come from integrating the spans: equal to the solved data points to rounding
    assert np.abs(back.points - sp.points).max() <= 1e-13 * size(sp)
    assert np.abs(back.theta - sp.theta).max() <= 1e-13 * (1 + np.abs(sp.theta).max())
    assert back.families == sp.families and back.multiplicity == sp.multiplicity
    assert back.tangent_multiplicity == sp.tangent_multiplicity
    assert ss.verify(back).verified
    g2 = back.radius_graph()
    assert np.array_equal(g2.values, g.values) and np.array_equal(g2.s, g.s)


def test_graph_against_quadrature():
    """A hand-made graph of a log-spiral span, a clothoid span (through an inflection) and a log-spiral
    span, integrated independently: θ(s) = θ0 + ∫κ by hand, p(s) = p0 + ∫(cos θ, sin θ) in mpmath."""
    kinds = ("rho", "kappa", "kappa", "rho")
    g = RadiusGraph(start=np.array([0.3, -0.2]), theta0=0.4, ds=np.array([1.0, 1.5, 0.8]),
                    values=np.array([2.0, 1 / 1.5, -0.5, -1.2]), kinds=kinds, multiplicity=(1, 1, 1, 1),
                    families=("logspiral", "clothoid", "logspiral"))
    sp = from_radius_graph(g)
    rho0, k1, k2, rho3 = 2.0, 1 / 1.5, -0.5, -1.2

    knots = [0, 1.0, 2.5, 3.3]

    def turn(s):  # ∫κ over [0, s]: radius linear on the log spirals, curvature linear on the clothoid
        s = mp.mpf(s)
        k0 = (1.5 - rho0) / 1.0
        out = mp.log(1 + k0 * min(s, 1) / rho0) / k0
        if s > 1:
            t = min(s, 2.5) - 1
            out += k1 * t + (k2 - k1) * t ** 2 / (2 * 1.5)
        if s > 2.5:
            k3 = (rho3 - 1 / k2) / 0.8
            out += mp.log(1 + k3 * (s - 2.5) * k2) / k3
        return out

    def theta(s):
        return 0.4 + turn(s)

    with mp.workdps(30):
        for j, sj in enumerate(knots[1:], 1):
            pieces = [k for k in knots if k < sj] + [sj]
            x = 0.3 + mp.quad(lambda t: mp.cos(theta(t)), pieces)
            y = -0.2 + mp.quad(lambda t: mp.sin(theta(t)), pieces)
            assert abs(sp.points[j, 0] - float(x)) < 1e-13 and abs(sp.points[j, 1] - float(y)) < 1e-13
            assert abs(sp.theta[j] - float(theta(sj))) < 1e-13
    assert ss.verify(sp).verified


def test_graph_bad_input():
    g = ss.interpolate(fig3_points(), end_tangents="cubic").radius_graph()
    from dataclasses import replace

    with pytest.raises(InputError, match="arclength"):
        from_radius_graph(replace(g, ds=np.where(np.arange(g.n_spans) == 2, -1.0, g.ds)))
    with pytest.raises(InputError, match="inflection"):
        from_radius_graph(replace(g, values=np.where(np.arange(len(g.values)) == 3, -2.0, g.values)))
    with pytest.raises(InputError, match="RadiusGraph"):
        from_radius_graph({"start": [0, 0]})
    closed = ss.interpolate([[1, 0], [0, 1], [-1, 0], [0, -1], [1, 0]], closed=True)
    with pytest.raises(InputError, match="closed"):
        closed.radius_graph()


# ---------------------------------------------------------------------------------- edits, ends held
def _null_component(sp, out, edited):
    """‖P_null (D⁻¹ δ)‖ / ‖D⁻¹ δ‖ over the unknowns the edit left free (all but the end tangents and the
    edited one): the part of the scaled change along the null space of the held system's Jacobian at
    the start, found with a dense SVD (independent of the sparse augmented solve)."""
    from symspiral.core.constraints import row_from_dict
    from symspiral.core.system import System, _units

    n = sp.n_spans
    lay = sp.radius_graph().layout(tuple(range(1, n)))
    rows = [row_from_dict(d, lay) for d in sp.constraints if d["kind"] not in ("tangent", "radius")]
    u0 = np.concatenate([sp.knot_values, sp.ds, sp.theta, sp.points[1:-1].ravel()])
    u1 = np.concatenate([out.knot_values, out.ds, out.theta, out.points[1:-1].ravel()])
    D = _units(lay, float(np.mean(sp.ds)))
    held = [int(lay.theta_knot(0)), int(lay.theta_knot(lay.T)), edited]
    J = System(sp.points, lay, sp.families, rows).evaluate(u0)[1].toarray()
    moved = np.flatnonzero(np.abs(u1 - u0) > 0)
    free = np.setdiff1d(np.arange(lay.size), held)
    y = (u1 - u0)[free] / D[free]
    A = J[:, free] * D[free]
    _, sv, vt = np.linalg.svd(A)
    rank = int(np.sum(sv > 1e-12 * sv[0]))
    null = vt[rank:]
    return float(np.linalg.norm(null @ y) / np.linalg.norm(y)), moved


@pytest.mark.parametrize("case", ["fig3", "auto", "double knot"])
def test_with_radius_holds_the_ends(case):
    sp = CASES[case]()
    g = sp.radius_graph()
    j = 3
    rho = (1 / g.values[j] if g.kinds[j] == "kappa" else g.values[j]) * 1.15
    out = sp.with_radius(j, rho)
    assert out.radius_graph().rho[j] == pytest.approx(rho, rel=1e-15)
    assert np.array_equal(out.points[[0, -1]], sp.points[[0, -1]])
    ta, tb = out.span_thetas()
    ta0, tb0 = sp.span_thetas()
    assert abs(ta[0] - ta0[0]) <= 1e-15 and abs(tb[-1] - tb0[-1]) <= 1e-13
    assert np.abs(out.points - sp.points).max() > 1e-3 * size(sp)  # the inner points moved
    # the result is the spline of its own graph: integrating it forward lands on the held end
    fwd = from_radius_graph(out.radius_graph())
    assert np.abs(fwd.points - out.points).max() <= 1e-12 * size(sp)
    rep = ss.verify(out)
    assert rep.verified, rep.message
    # with the start only held, the far end moves: the held edit is a different curve
    free = sp.with_radius(j, rho, hold="start")
    assert np.hypot(*(free.points[-1] - sp.points[-1])) > 1e-3 * size(sp)
    assert ss.verify(free).verified


def test_minimum_norm_step():
    """A small edit changes the unknowns along the row space of the held system only: the component in
    the Jacobian's null space is second order in the edit (the Moore–Penrose step of eq. (13))."""
    sp = ss.interpolate(fig3_points(), end_tangents="cubic")
    comps = []
    for eps in (1e-3, 1e-4):
        out = sp.with_radius(3, sp.rho[3] * (1 + eps))
        comps.append(_null_component(sp, out, 3)[0])
    assert comps[1] < 2e-4 and comps[1] < comps[0] / 5  # shrinks with the edit (first order: none)
    # the same edit with the curve moved otherwise (an arbitrary solution): its null component is O(1)
    other = sp.with_length(2, sp.ds[2] * (1 + 1e-4)).with_radius(3, sp.rho[3] * (1 + 1e-4))
    assert _null_component(sp, other, 3)[0] > 10 * comps[1]


def test_with_length():
    sp = ss.interpolate(fig3_points(), end_tangents="cubic")
    out = sp.with_length(2, sp.ds[2] * 0.9)
    # held to rounding, not to the bit: the result is finished by double-precision Newton steps on its own
    # equations (the pin is one of them) so that every row is at its rounding level (the verdict)
    assert out.ds[2] == pytest.approx(sp.ds[2] * 0.9, rel=4e-16, abs=0)
    assert np.array_equal(out.points[[0, -1]], sp.points[[0, -1]])
    assert ss.verify(out).verified
    fwd = sp.with_length(2, sp.ds[2] * 0.9, hold="start")
    assert np.array_equal(fwd.knot_values, sp.knot_values)
    assert fwd.ds[2] == sp.ds[2] * 0.9 and np.array_equal(np.delete(fwd.ds, 2), np.delete(sp.ds, 2))
    assert ss.verify(fwd).verified


def test_merge_kept():
    """A structural row (Fig. 2(d): two spans one spiral) stays true when a knot is edited."""
    pts = np.array(json.loads((DATA / "kuroda_fig2.json").read_text())["points"])
    th = ss.cubic_interpolant(pts).tangent_angles()
    sp = ss.interpolate(pts, end_tangents="free", tangents={6: float(th[6])}, merge=[0])
    out = sp.with_radius(4, sp.rho[4] * 0.95)
    r = out.rho
    rate = np.diff(r) / out.ds
    assert rate[0] == pytest.approx(rate[1], rel=1e-10)
    assert any(c["kind"] == "merge" for c in out.constraints)
    assert ss.verify(out).verified


def test_large_edit_by_continuation():
    sp = ss.interpolate(fig3_points(), end_tangents="cubic")
    out = sp.with_radius(3, sp.rho[3] * 1.6)
    # held to its row's rounding level (see test_with_length); the large edit takes a few more ulps
    assert out.rho[3] == pytest.approx(sp.rho[3] * 1.6, rel=2e-15, abs=0)
    assert ss.verify(out).verified


def test_edit_bad_input():
    sp = ss.interpolate(fig3_points(), end_tangents="cubic")
    with pytest.raises(InputError, match="wrong sign"):
        sp.with_radius(3, -5.0)
    with pytest.raises(InputError, match="does not exist"):
        sp.with_radius(99, 1.0)
    with pytest.raises(InputError, match="positive"):
        sp.with_length(1, 0.0)
    with pytest.raises(InputError, match="hold"):
        sp.with_radius(3, 10.0, hold="middle")
    # one span: two end tangents, both end points and a radius leave nothing to move
    one = ss.interpolate([[0, 0], [1, 0.3]], end_tangents=(0.5, 0.1))
    with pytest.raises(InputError, match="keeps both end points"):
        one.with_radius(0, one.rho[0] * 1.5)
    assert one.with_radius(0, one.rho[0] * 1.5, hold="start").rho[0] == pytest.approx(one.rho[0] * 1.5)


# ---------------------------------------------------------------------------------- the evolute
def _same_spline(a, b, tol):
    assert a.n_spans == b.n_spans and a.families == b.families
    assert np.abs(a.points - b.points).max() <= tol
    assert np.abs(a.rho - b.rho).max() <= tol and np.abs(a.ds - b.ds).max() <= tol
    assert np.abs(a.theta - b.theta).max() <= tol


def test_from_evolute_fig3():
    """Kuroda Fig. 3 (two cusps): the curve comes back from its evolute and its first radius."""
    sp = ss.interpolate(fig3_points(), end_tangents="cubic")
    E = sp.evolute()
    assert [x.kind for x in E.singularities] == ["cusp", "cusp"]
    back = ss.from_evolute(E, sp.rho[0])
    assert isinstance(back, ss.Spline)
    _same_spline(back, sp, 1e-10 * size(sp))
    assert ss.verify(back).verified
    # the same from E as a plain spline (its cusps found from its headings, not its records)
    plain = ss.Spline(points=E.points, rho=E.rho, ds=E.ds, theta=E.theta, multiplicity=E.multiplicity,
                      families=E.families)
    _same_spline(ss.from_evolute(plain, sp.rho[0]), sp, 1e-10 * size(sp))


def test_from_evolute_corner():
    """A circular span of the curve is a corner of its evolute; unwinding turns a circular arc there."""
    g = RadiusGraph(start=np.zeros(2), theta0=0.1, ds=np.array([1.0, 1.2, 0.9]), values=np.array([2.0, 3.0, 3.0, 2.5]),
                    kinds=("rho",) * 4, multiplicity=(1,) * 4, families=("logspiral",) * 3)
    sp = from_radius_graph(g)
    E = sp.evolute()
    assert [x.kind for x in E.singularities] == ["corner"] and E.n_spans == 2
    back = ss.from_evolute(E, 2.0)
    _same_spline(back, sp, 1e-12)


def test_longer_string_is_the_offset():
    """Unwinding with the string longer by w gives the offset of the curve at −w (eq. (16), the paper:
    involutes of one evolute are offsets of each other) — not a log-spiral spline, the exact curve."""
    sp = ss.interpolate(fig3_points(), end_tangents="cubic")
    w = 0.4
    inv = ss.from_evolute(sp.evolute(), sp.rho[0] + w)
    assert isinstance(inv, ss.curves.design.EvoluteInvolute)
    off = sp.offset(-w)
    E = sp.evolute()
    sig = np.linspace(0, E.length, 301)
    s = E.s_of_sigma(sig)  # the original's arclength at each σ
    assert np.abs(inv.position(sig) - off.position(s)).max() <= 1e-12 * size(sp)
    # the centre of curvature of the exact involute is on E
    p, th, r, _ = inv.state(sig)
    centre = p + r[:, None] * np.c_[-np.sin(th), np.cos(th)]
    assert np.abs(centre - E.position(sig)).max() <= 1e-12 * size(sp)
    approx = inv.approximate(1e-6)
    assert approx.max_distance <= 1e-6 and ss.verify(approx).verified is not None


def test_edit_evolute_gives_a_fair_curve():
    from symspiral.curves.design import edit_evolute

    sp = ss.interpolate(fig3_points(), end_tangents="cubic")
    E = sp.evolute()
    E2 = edit_evolute(E, 4, E.points[4] + [0.05, 0.05])
    assert np.array_equal(E2.points[4], E.points[4] + [0.05, 0.05])
    for j in (0, 3, 6, 7):  # ends and cusps held
        assert np.abs(E2.points[j] - E.points[j]).max() <= 1e-12 * size(sp)
    C = ss.from_evolute(E2, sp.rho[0])
    sig = np.linspace(0, E2.length, 401)
    p, th, r, speed = C.state(sig)
    centre = p + r[:, None] * np.c_[-np.sin(th), np.cos(th)]
    assert np.abs(centre - E2.position(sig)).max() <= 1e-12 * size(sp)
    assert np.all(speed > 0)  # regular: no cusp
    knots = E2.s[1:-1]
    h = 1e-9 * E2.length
    for f in (C.position, C.tangent_angle, C.radius):  # G2 across E's knots and cusps
        jump = np.abs(f(knots + h) - f(knots - h))
        assert jump.max() <= 1e-6
    with pytest.raises(InputError, match="cusp of E"):
        edit_evolute(E, 3, E.points[3])


def test_from_evolute_bad_input():
    sp = ss.interpolate(fig3_points(), end_tangents="cubic")
    E = sp.evolute()
    with pytest.raises(InputError, match="wrong sign"):
        ss.from_evolute(E, -sp.rho[0])
    with pytest.raises(InputError, match="runs out"):
        ss.from_evolute(sp.reverse().evolute(), -0.1)  # the radius falls by 0.16 on the first span
    with pytest.raises(InputError, match="non-zero"):
        ss.from_evolute(E, 0.0)
    with pytest.raises(InputError, match="log-spiral"):
        ss.from_evolute(ss.interpolate(WAVE, kind="clothoid"), 1.0)
    with pytest.raises(InputError, match="spline for E"):
        ss.from_evolute(E.points, 1.0)


def _arc_between_spirals():
    """Two log spirals (radius 2 → 3), a circular arc (radius 3), two log spirals (3 → 2.5): the radius
    has an extremum over the arc, so the evolute reverses at its corner."""
    g = RadiusGraph(start=np.zeros(2), theta0=0.1, ds=np.array([1.0, 1.0, 1.2, 0.9, 0.8]),
                    values=np.array([2.0, 2.5, 3.0, 3.0, 2.7, 2.5]), kinds=("rho",) * 6, multiplicity=(1,) * 6,
                    families=("logspiral",) * 5)
    return from_radius_graph(g)


def test_from_evolute_through_a_corner_recovers_the_arc():
    sp = _arc_between_spirals()
    E = sp.evolute()
    assert [x.kind for x in E.singularities] == ["corner"] and E.n_spans == 4
    corner = np.asarray(E.singularities[0].point)
    # the arc's centre of curvature is the corner point
    assert np.abs(sp.centres_of_curvature()[2] - corner).max() <= 1e-12 * size(sp)
    _same_spline(ss.from_evolute(E, sp.rho[0]), sp, 1e-10 * size(sp))
    # E as a plain spline (a G0 double knot, no records): the corner found from its headings
    plain = ss.Spline(points=E.points, rho=E.rho, ds=E.ds, theta=E.theta, multiplicity=E.multiplicity,
                      families=E.families)
    _same_spline(ss.from_evolute(plain, sp.rho[0]), sp, 1e-10 * size(sp))
    # σ → s runs over each evolute span's own original span (the arc is not stretched in)
    assert np.allclose(E.s_of_sigma(E.s), [sp.s[0], sp.s[1], sp.s[2], sp.s[4], sp.s[5]], rtol=0, atol=1e-14)
    assert E.s_of_sigma(0.5 * (E.s[1] + E.s[2])) == pytest.approx(0.5 * (sp.s[1] + sp.s[2]), abs=1e-14)


def test_longer_string_through_a_corner_is_the_offset():
    """The involute with the string longer by w, through E's corner, is the exact offset at −w: on E's
    smooth parts σ ↔ s as E records it, on the arc (radius ρ + w about the corner) s advances ρ/(ρ + w)
    per unit of the involute's arclength."""
    from symspiral.curves.design import CorneredInvolute

    sp = _arc_between_spirals()
    E = sp.evolute()
    w = 0.3
    C = ss.from_evolute(E, sp.rho[0] + w)
    assert isinstance(C, CorneredInvolute) and len(C.arcs) == 1
    u = np.linspace(*C.domain, 2001)
    on, k, t, sigma, _ = C._split(u)
    s = np.where(on, sp.s[2] + t * abs(sp.rho[2] / C.arcs[0][2]), E.s_of_sigma(sigma))
    assert on.any() and (~on).any()
    off = sp.offset(-w)
    assert np.abs(C.position(u) - off.position(s)).max() <= 1e-12 * size(sp)
    p, th, r, speed = C.state(u)
    centre = p + r[:, None] * np.c_[-np.sin(th), np.cos(th)]
    assert np.abs(centre[on] - np.asarray(E.singularities[0].point)).max() <= 1e-12 * size(sp)
    assert np.abs(r[on] - (sp.rho[2] + w)).max() <= 1e-12
    # length: the arc's and the smooth parts', against the polygon of dense samples
    dense = C.position(np.linspace(*C.domain, 20001))
    assert C.length == pytest.approx(float(np.sum(np.hypot(*np.diff(dense, axis=0).T))), rel=1e-7)


def test_edited_evolute_with_a_corner():
    """An edited evolute with a corner gives a fair curve: its centres of curvature on E (on the arc, the
    corner point), G2 across the arc's ends, regular; its log-spiral approximation within tol, verified."""
    from symspiral.curves.design import CorneredInvolute, edit_evolute

    sp = _arc_between_spirals()
    E = sp.evolute()
    E2 = edit_evolute(E, 1, E.points[1] + [0.03, -0.02])
    assert np.abs(E2.points[[0, 2, 4]] - E.points[[0, 2, 4]]).max() <= 1e-12 * size(sp)  # ends, corner held
    C = ss.from_evolute(E2, sp.rho[0], start=sp.points[0])
    assert isinstance(C, CorneredInvolute)
    assert np.abs(C.position(np.array([0.0]))[0] - sp.points[0]).max() <= 1e-12 * size(sp)
    assert C.tangent_angle(np.array([0.0]))[0] == pytest.approx(sp.theta[0], abs=1e-12)
    u = np.linspace(*C.domain, 1501)
    on, _, _, sigma, _ = C._split(u)
    p, th, r, speed = C.state(u)
    centre = p + r[:, None] * np.c_[-np.sin(th), np.cos(th)]
    assert np.abs(centre[~on] - E2.position(sigma[~on])).max() <= 1e-12 * size(sp)
    assert np.abs(centre[on] - E2.points[2]).max() <= 1e-12 * size(sp)
    assert np.all(speed > 0)
    h = 1e-9 * C.domain[1]
    ends = np.array([C._at[0], C._at[0] + C._len[0]])
    for f in (C.position, C.tangent_angle, C.radius):
        assert np.abs(f(ends + h) - f(ends - h)).max() <= 1e-6
    ap = C.approximate(1e-6)
    _, d = ap.project(C.position(np.linspace(*C.domain, 3001)))
    assert np.max(d) <= 1e-6 and ss.verify(ap).verified
    # the string side read from E's first span (its radius rate reversed by the edit) is the other
    # involute: it does not start at the curve's start
    other = ss.from_evolute(E2, sp.rho[0])
    assert np.hypot(*(other.position(np.array([0.0]))[0] - sp.points[0])) > 0.1 * size(sp)
    # a string too short for the edited E runs out: a clear message
    with pytest.raises(InputError, match="runs out"):
        ss.from_evolute(E2, 0.3)
    with pytest.raises(InputError, match="start must be a point"):
        ss.from_evolute(E2, sp.rho[0], start="here")


# ---------------------------------------------------------------------------------- crossings
def _brute_crossings(P):
    """Every pair of non-neighbouring segments whose end points lie strictly on opposite sides of the
    other's line (a double loop, exact on integer points)."""
    out = []
    for i in range(len(P) - 1):
        for j in range(i + 2, len(P) - 1):
            p0, p1, q0, q1 = P[i], P[i + 1], P[j], P[j + 1]

            def cr(e, w):
                return e[0] * w[1] - e[1] * w[0]

            if cr(p1 - p0, q0 - p0) * cr(p1 - p0, q1 - p0) < 0 and cr(q1 - q0, p0 - q0) * cr(q1 - q0, p1 - q0) < 0:
                out.append((i, j))
    return out


def test_polyline_crossings_against_a_double_loop():
    from symspiral.curves.evolute import polyline_crossings

    rng = np.random.default_rng(7)
    for trial in range(120):
        n = int(rng.integers(4, 50))
        if trial % 3 == 0:  # integer points: collinear overlaps, touches and shared vertices, exactly
            P = rng.integers(0, 5, size=(n, 2)).astype(float)
        elif trial % 3 == 1:
            P = np.cumsum(rng.normal(size=(n, 2)), axis=0)
        else:
            P = rng.uniform(size=(n, 2)) * [1.0, 1e-3]  # thin: many segments per cell row
        i, j, u, v = polyline_crossings(P)
        assert list(zip(i.tolist(), j.tolist())) == _brute_crossings(P), trial
        assert np.allclose(P[i] + u[:, None] * (P[i + 1] - P[i]), P[j] + v[:, None] * (P[j + 1] - P[j]),
                           rtol=0, atol=1e-12 * max(1.0, np.abs(P).max()))
    # a closed polygon's last segment meets its first at a vertex only; a break (NaN) is no segment
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], float)
    assert len(polyline_crossings(sq)[0]) == 0
    bow = np.array([[0, 0], [1, 1], [1, 0], [0, 1]], float)
    assert polyline_crossings(bow)[0].tolist() == [0]
    i, j, _, _ = polyline_crossings(np.insert(bow, 2, np.nan, axis=0))  # two pieces, crossing each other
    assert i.tolist() == [0] and j.tolist() == [3]


def test_polyline_crossings_of_a_limacon():
    """r = 1/2 + cos t has one crossing, at the pole (t = 2π/3 and 4π/3), found among 100,000 segments."""
    from symspiral.curves.evolute import polyline_crossings

    t = np.linspace(0.0, 2 * np.pi, 100_001)[:-1] + 0.1  # open, no sample at the pole
    r = 0.5 + np.cos(t)
    i, j, u, v = polyline_crossings(np.c_[r * np.cos(t), r * np.sin(t)])
    assert len(i) == 1
    tt = t[i[0]] + u[0] * (t[1] - t[0])
    assert tt == pytest.approx(2 * np.pi / 3, abs=1e-4)
    assert t[j[0]] + v[0] * (t[1] - t[0]) == pytest.approx(4 * np.pi / 3, abs=1e-4)


def _spiral_with_a_spiral_evolute():
    """Radii falling geometrically 3 → 0.8 over 12 log-spiral spans (the curve turns 10 rad): the evolute
    is a spiral whose turns nest, without crossings."""
    n = 12
    g = RadiusGraph(start=np.zeros(2), theta0=0.0, ds=np.full(n, 1.2), values=np.geomspace(3.0, 0.8, n + 1),
                    kinds=("rho",) * (n + 1), multiplicity=(1,) * (n + 1), families=("logspiral",) * n)
    return from_radius_graph(g)


def test_an_edit_that_makes_the_evolute_cross_itself_is_refused():
    from symspiral.curves.design import edit_evolute
    from symspiral.curves.evolute import self_crossings
    from symspiral.curves.geometry import intersections, split

    sp = _spiral_with_a_spiral_evolute()
    E = sp.evolute()
    assert self_crossings(E) == () and self_crossings(ss.interpolate(fig3_points()).evolute()) == ()
    edit_evolute(E, 1, E.points[1] + [0.05, 0.0])  # a small edit: no crossing
    with pytest.raises(InputError, match=r"knot 1 at .* crosses itself at .* move the knot back"):
        edit_evolute(E, 1, E.points[1] + [0.3, 0.0])
    E2 = edit_evolute(E, 1, E.points[1] + [0.3, 0.0], allow_crossing=True)
    found = self_crossings(E2)
    assert found
    # each crossing, independently: E2 cut between its two arclengths, the pieces' meeting point polished
    # by Newton (symspiral.curves.geometry.intersections)
    for s1, s2, xy in found:
        a, b = split(E2, 0.5 * (s1 + s2))
        hits = intersections(a, b)
        cut = a.points[-1]
        pts = hits.points[np.hypot(*(hits.points - cut).T) > 1e-9]
        assert len(pts) and np.hypot(*(pts - xy).T).min() <= 1e-3 * E.length  # sampled chords: sag 1e-4
        assert np.hypot(*(E2.position(np.array([s1]))[0] - E2.position(np.array([s2]))[0])) <= 1e-3 * E.length


def test_self_crossings_of_evolutes_with_cusps_and_swallowtails():
    """Evolutes of perturbed Fig. 3 data (cusps, swallowtails, radii near inflections): each crossing
    reported is a meeting of E's two halves cut between its arclengths, polished by Newton
    (geometry.intersections); the count is the same from 20 times as many samples."""
    from symspiral.curves.evolute import self_crossings
    from symspiral.curves.geometry import intersections, split

    rng = np.random.default_rng(5)
    base = np.array([[7.52, 1.37], [5.66, 2.83], [2.74, 3.76], [-0.7, 3.98], [-4.0, 3.46], [-6.55, 2.29],
                     [-7.88, 0.69], [-7.73, -1.04]])
    seen = 0
    for k in range(16):
        P = base + rng.normal(0, 0.3, base.shape)
        try:
            E = ss.interpolate(P, kind="logspiral").evolute()
        except (InputError, ss.errors.ConvergenceError):
            continue
        found = self_crossings(E)
        assert len(found) == len(self_crossings(E, samples=20 * max(256, 16 * E.n_spans), per_span=160)), k
        for s1, s2, xy in found:
            a, b = split(E, 0.5 * (s1 + s2))
            pts = intersections(a, b).points
            pts = pts[np.hypot(*(pts - a.points[-1]).T) > 1e-9]  # not the cut itself
            assert len(pts) and np.hypot(*(pts - xy).T).min() <= 1e-3 * E.length, (k, s1, s2)
            seen += 1
    assert seen >= 5  # the data do cross: the test tested something
