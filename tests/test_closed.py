"""Closed contours and point types (corner, G1, straight spans) on the one spline system."""

import numpy as np
import pytest

import symspiral as ss
from symspiral.core.problem import build_problem
from symspiral.families import get_family


def _circle(n, r=2.0, c=(0.3, -1.2), phase=0.4, cw=False, jitter=0.0, seed=0):
    rng = np.random.default_rng(seed)
    a = phase + 2 * np.pi * np.arange(n) / n + jitter * rng.uniform(-1, 1, n) * 2 * np.pi / n
    if cw:
        a = -a
    return np.c_[c[0] + r * np.cos(a), c[1] + r * np.sin(a)]


def _knot_curvatures(sp):
    return sp.kappa if sp.kappa is not None else 1.0 / sp.rho


@pytest.mark.parametrize("kind", ["logspiral", "clothoid", "auto", "lac:2"])
@pytest.mark.parametrize("n, cw, jitter", [(3, False, 0.0), (5, True, 0.3), (12, False, 0.4), (40, True, 0.2)])
def test_points_of_a_circle_give_that_circle(kind, n, cw, jitter):
    r = 2.0 if n != 40 else 1e3
    sp = ss.interpolate(_circle(n, r=r, cw=cw, jitter=jitter, seed=n), closed=True, kind=kind)
    assert sp.closed and np.array_equal(sp.points[0], sp.points[-1])
    sign = -1.0 if cw else 1.0
    np.testing.assert_allclose(_knot_curvatures(sp), sign / r, rtol=1e-10)
    assert sp.length == pytest.approx(2 * np.pi * r, rel=1e-12)
    s = np.linspace(0, sp.length, 301)
    np.testing.assert_allclose(np.hypot(*(sp.position(s) - (0.3, -1.2)).T), r, rtol=1e-10)


def test_the_seam_is_g2_to_round_off_and_arclength_wraps():
    a = np.linspace(0, 2 * np.pi, 13)[:-1] + 0.1
    p = np.c_[3 * np.cos(a), np.sin(a)] + 0.05 * np.c_[np.cos(3 * a), np.sin(2 * a)]
    sp = ss.interpolate(p, closed=True)
    L = sp.length
    th0, th1 = sp.tangent_angle(np.array([0.0, L]))
    assert th1 - th0 == pytest.approx(2 * np.pi, abs=1e-12)
    k = sp.curvature(np.array([0.0, L, 1e-9 * L, L - 1e-9 * L]))
    assert abs(k[0] - k[1]) <= 1e-12 * abs(k[0])
    np.testing.assert_allclose(sp.position(np.array([0.25 * L, 1.25 * L, -0.75 * L])),
                               np.repeat(sp.position(np.array([0.25 * L])), 3, axis=0), atol=1e-12)


def test_symmetric_data_give_a_symmetric_solution():
    a = 2 * np.pi * np.arange(16) / 16
    p = np.c_[3 * np.cos(a), np.sin(a)]  # symmetric in both axes, point 0 on the x axis
    for kind in ("logspiral", "clothoid"):
        sp = ss.interpolate(p, closed=True, kind=kind)
        k = _knot_curvatures(sp)[:16]
        np.testing.assert_allclose(k[1:], k[1:][::-1], rtol=1e-11)  # mirror in the x axis
        np.testing.assert_allclose(k[:8], k[8:], rtol=1e-11)  # half-turn
        np.testing.assert_allclose(sp.ds[:8], sp.ds[8:], rtol=1e-11)


def test_the_seam_can_be_anywhere():
    """Rolling a closed list of points gives the same curve (the seam is not special)."""
    a = np.linspace(0, 2 * np.pi, 10, endpoint=False) + 0.2
    p = np.c_[2 * np.cos(a) + 0.3 * np.cos(2 * a), np.sin(a)]
    base = ss.interpolate(p, closed=True)
    for shift in (1, 4, 7):
        sp = ss.interpolate(np.roll(p, -shift, axis=0), closed=True)
        np.testing.assert_allclose(sp.rho[:-1], np.roll(base.rho[:-1], -shift), rtol=1e-10)
        np.testing.assert_allclose(sp.ds, np.roll(base.ds, -shift), rtol=1e-10)


def test_a_corner_splits_the_curve_into_independent_pieces():
    x = np.linspace(0, 3, 9)
    p = np.c_[x, np.abs(x - 1.5) ** 1.4 + 0.1 * x]
    sp = ss.interpolate(p, point_types={4: "corner"}, kind="logspiral")
    assert sp.corners == (4,) and len(sp.theta) == len(p) + 1
    left = ss.interpolate(p[:5], kind="logspiral", end_tangents="cubic")  # a corner's sides: each piece cubic's
    right = ss.interpolate(p[4:], kind="logspiral", end_tangents="cubic")
    np.testing.assert_allclose(sp.rho, np.r_[left.rho, right.rho], rtol=1e-10)
    np.testing.assert_allclose(sp.theta, np.r_[left.theta, right.theta], atol=1e-10)
    ta, tb = sp.span_thetas()
    assert tb[3] == pytest.approx(left.theta[-1], abs=1e-10) and ta[4] == pytest.approx(right.theta[0], abs=1e-10)


def test_a_closed_contour_with_a_corner_at_the_seam_is_the_open_loop():
    a = np.linspace(0.3, 2 * np.pi + 0.3, 9)[:-1]
    p = np.c_[2 * np.cos(a), np.sin(a)]
    sp = ss.interpolate(p, closed=True, point_types={0: "corner"}, kind="logspiral")
    assert 0 in sp.corners
    loop = ss.interpolate(np.vstack([p, p[:1]]), kind="logspiral", end_tangents="cubic")  # the piece cubic's ends
    np.testing.assert_allclose(sp.rho, loop.rho, rtol=1e-10)
    np.testing.assert_allclose(sp.ds, loop.ds, rtol=1e-10)


def test_g1_points_are_double_knots():
    x = np.linspace(0, 2, 7)
    p = np.c_[x, 0.3 * x**2 + 0.05 * x**3]
    a = ss.interpolate(p, point_types={3: "g1"}, end_tangents="free")
    b = ss.interpolate(p, multiplicity=[1, 1, 1, 2, 1, 1, 1], end_tangents="free")
    np.testing.assert_allclose(a.rho, b.rho, rtol=1e-12)
    assert a.multiplicity == b.multiplicity == (1, 1, 1, 2, 1, 1, 1)


def _stadium(k=5):
    t = np.linspace(-np.pi / 2, np.pi / 2, k)
    return np.vstack([np.c_[2 + np.cos(t), np.sin(t)], np.c_[-2 - np.cos(t), -np.sin(t)]])


def test_straight_spans_join_clothoids_g2_and_log_spirals_g1():
    p = _stadium()
    sp = ss.interpolate(p, closed=True, lines=[4, 9])  # auto: clothoids in the pieces meeting a line
    assert len(sp.lines) == 2
    k = sp.kappa
    ia, ib = sp.layout.span_radii()
    for i in sp.lines:
        assert abs(k[ia[i]]) < 1e-15 and abs(k[ib[i]]) < 1e-15  # κ = 0 rows, met to round-off
        assert sp.ds[i] == pytest.approx(4.0, rel=1e-14)  # the chord of the straight span
        ta, tb = sp.span_thetas()
        assert ta[i] == pytest.approx(tb[i], abs=1e-15)
    # G2 everywhere: one knot value per point, the curvature continuous along the whole contour
    assert set(sp.multiplicity) == {1}
    eps = 1e-9 * sp.length
    jump = sp.curvature(sp.s[1:-1] + eps) - sp.curvature(sp.s[1:-1] - eps)
    assert np.max(np.abs(jump)) < 1e-6  # the slope of the curvature times 2 eps: no jump
    g1 = ss.interpolate(p, closed=True, lines=[4, 9], kind="logspiral")  # log spirals never reach κ = 0
    # four G1 joins: three double knots and the seam (point 0 ends line 9), which keeps only its tangent row
    assert g1.multiplicity.count(2) == 3 and len(g1.lines) == 2
    kinds = [c["kind"] for c in g1.constraints]
    assert "seam_tangent" in kinds and not any(k in kinds for k in ("seam_radius", "seam_curvature", "seam_mixed"))
    curved = np.abs(g1.rho) < 1e6  # the straight spans' knots have κ = 0 to round-off
    np.testing.assert_allclose(g1.rho[curved], 1.0, rtol=1e-10)  # the half circles, exactly


def test_an_exact_line_clothoid_curve_is_recovered():
    """A straight line joined G2 to a clothoid κ = s: the sampled exact curve is reproduced."""
    import mpmath as mp

    def clothoid(s):  # x = ∫cos(t²/2), y = ∫sin(t²/2), heading s²/2, curvature s
        return float(mp.quad(lambda t: mp.cos(t * t / 2), [0, s])), float(mp.quad(lambda t: mp.sin(t * t / 2), [0, s]))

    s = np.array([0.5, 1.0, 1.4, 1.8])
    pts = np.array([[-1.0, 0.0], [0.0, 0.0]] + [clothoid(v) for v in s])
    sp = ss.interpolate(pts, kind="clothoid", lines=[0], end_tangents=(0.0, float(s[-1] ** 2 / 2)))
    assert sp.lines == (0,)
    assert sp.length == pytest.approx(1.0 + s[-1], rel=1e-10)
    np.testing.assert_allclose(sp.curvature(sp.s[sp.s > 1.0] ), sp.s[sp.s > 1.0] - 1.0, atol=1e-9)


def test_auto_makes_collinear_runs_straight():
    p = np.array([[0, 0], [1, 0], [2, 0], [3, 0], [4, 1], [4.5, 2.5]], float)
    sp = ss.interpolate(p)
    assert sp.lines[:3] == (0, 1, 2) and np.all(sp.kappa[:6] == 0)
    line = ss.interpolate([[0, 0], [1, 1], [2, 2], [3, 3]])
    assert line.length == pytest.approx(3 * np.sqrt(2), rel=1e-14)
    # three collinear points at an inflection stay curved (a clothoid passes them)
    x = np.linspace(0, 2 * np.pi, 11)
    sine = ss.interpolate(np.c_[x, np.sin(x)])
    assert sine.lines == ()


def test_the_jacobian_of_a_closed_typed_system_matches_finite_differences():
    p = _stadium(4)
    prob = build_problem(p, closed=True, lines=[3], point_types={5: "corner", 1: "g1"})
    sysm = prob.system("numpy")
    u = prob.u0 * (1 + 1e-3 * np.sin(np.arange(len(prob.u0))))
    f, J = sysm.evaluate(u)
    J = J.toarray()
    h = 1e-7
    for j in range(len(u)):
        e = np.zeros_like(u)
        e[j] = h * max(1.0, abs(u[j]))
        fd = (sysm.evaluate(u + e)[0] - sysm.evaluate(u - e)[0]) / (2 * e[j])
        np.testing.assert_allclose(J[:, j], fd, atol=2e-6 * max(1.0, np.abs(fd).max()))


def test_compiled_and_numpy_kernels_agree_on_closed_contours():
    p = _circle(9, jitter=0.3, seed=3) * np.array([2.0, 1.0])
    a = ss.interpolate(p, closed=True, backend="numpy")
    b = ss.interpolate(p, closed=True, backend="auto")
    np.testing.assert_allclose(a.rho, b.rho, rtol=1e-12)


def test_json_round_trip_keeps_closed_corners_and_lines():
    sp = ss.interpolate(_stadium(), closed=True, lines=[4, 9], point_types={2: "corner"})
    back = ss.Spline.from_json(sp.to_json())
    assert back.closed and back.lines == sp.lines and back.corners == sp.corners
    assert back.tangent_multiplicity == sp.tangent_multiplicity
    s = np.linspace(-1, sp.length + 1, 50)
    np.testing.assert_array_equal(back.position(s), sp.position(s))


def test_families_of_a_typed_spline():
    sp = ss.interpolate(_stadium(), closed=True, lines=[4, 9], kind="logspiral")
    assert {sp.families[i] for i in sp.lines} == {get_family("clothoid").key}


@pytest.mark.parametrize("args, message", [
    (dict(points=_circle(2), closed=True), "at least 3"),
    (dict(points=_circle(6), point_types={2: "cusp"}), "unknown point type"),
    (dict(points=_circle(6), point_types={0: "corner"}), "open end"),
    (dict(points=_circle(6), point_types=["g2"] * 5), "one per point"),
    (dict(points=_circle(6), closed=True, end_tangents=(0.0, 1.0)), "no end tangents"),
    (dict(points=_circle(6), lines=[9]), "span 9 does not exist"),
    (dict(points=_circle(6), closed="yes"), "closed must be True or False"),
    (dict(points=np.array([[0, 0], [1, 0], [2, -0.5], [3, -0.6], [4, -0.2]], float), kind="logspiral", lines=[0]),
     "cannot be met by span 1"),
    (dict(points=np.array([[0, 0], [1, 0], [2, 0]], float), closed=True), "collinear"),
])
def test_bad_input_names_the_problem(args, message):
    with pytest.raises(ss.InputError, match=message):
        ss.interpolate(**args)


def test_from_spiro_errors_name_the_point():
    with pytest.raises(ss.InputError, match="control point 1: unknown Spiro type"):
        ss.from_spiro([(0, 0, "{"), (1, 1, "x"), (2, 0, "}")])
    with pytest.raises(ss.InputError, match="control point 1: '\\['"):
        ss.from_spiro([(0, 0, "{"), (1, 1, "["), (2, 0, "c"), (3, 1, "}")])
    with pytest.raises(ss.InputError, match="control point 2: '\\]'"):
        ss.from_spiro([(0, 0, "{"), (1, 1, "c"), (2, 0, "]"), (3, 1, "}")])
    with pytest.raises(ss.InputError, match="control point 1: '\\{'"):
        ss.from_spiro([(0, 0, "c"), (1, 1, "{"), (2, 0, "c")])


def test_random_closed_contours_converge_with_a_g2_seam():
    """Contours not in this file: random smooth star-shaped outlines, some with corners or G1 points,
    at random scales; every one that is not refused for an inflection in a log-spiral span solves."""
    rng = np.random.default_rng(2024)
    solved = 0
    for _ in range(40):
        n = int(rng.integers(4, 40))
        a = 2 * np.pi * (np.arange(n) + rng.uniform(-0.35, 0.35, n)) / n + rng.uniform(0, 6)
        r = 1 + 0.3 * rng.uniform(-1, 1) * np.cos(2 * a + rng.uniform(0, 6)) + 0.1 * np.sin(3 * a)
        p = np.c_[r * np.cos(a), r * np.sin(a)] * rng.uniform(0.01, 100)
        kind = str(rng.choice(["auto", "clothoid", "logspiral"]))
        types = None
        if rng.uniform() < 0.4:
            types = {int(i): str(rng.choice(["corner", "g1"])) for i in rng.choice(n, size=2, replace=False)}
        try:
            sp = ss.interpolate(p, closed=True, kind=kind, point_types=types)
        except ss.InputError as exc:
            assert kind == "logspiral" and "inflection" in str(exc)
            continue
        solved += 1
        if types is None or 0 not in types:
            k0, k1 = sp.curvature(np.array([0.0, sp.s[-1]]))
            assert abs(k0 - k1) <= 1e-9 * abs(k0)
    assert solved >= 25


def test_random_open_curves_with_corners_g1_points_and_straight_spans_solve():
    rng = np.random.default_rng(11)
    failed = 0
    for _ in range(40):
        n = int(rng.integers(5, 25))
        p = np.c_[np.cumsum(rng.uniform(0.5, 1.5, n)), np.cumsum(rng.normal(0, 0.6, n))]
        kind = str(rng.choice(["auto", "clothoid"]))
        u = rng.uniform(size=n)
        types = {i: ("corner" if u[i] < 0.1 else "g1") for i in range(1, n - 1) if u[i] < 0.15}
        lines = [i for i in range(n - 1) if rng.uniform() < 0.12]
        try:
            sp = ss.interpolate(p, kind=kind, point_types=types or None, lines=lines)
        except ss.ConvergenceError:  # random zigzags: a few admit no fair spline with these breaks
            failed += 1
            continue
        np.testing.assert_allclose(sp.position(sp.s[[i for i in range(len(sp.points)) if i not in sp.free_points]]),
                                   p, atol=1e-9 * np.ptp(p))
        ta, tb = sp.span_thetas()
        for i in sp.lines:
            assert abs(ta[i] - tb[i]) < 1e-12
    assert failed <= 2  # measured: 5 of 200 such random sets fail, 2 of them also without point types


def test_the_compiled_solve_takes_closed_contours_and_agrees_with_the_general_path():
    from symspiral.codegen.whole_solve import compiled_available
    from symspiral.core.fast import interpolate_compiled

    if not compiled_available()[0]:
        pytest.skip("no C compiler: the compiled solve is not built")
    rng = np.random.default_rng(8)
    for k in range(12):
        n = int(rng.integers(4, 60))
        a = 2 * np.pi * (np.arange(n) + rng.uniform(-0.3, 0.3, n)) / n
        p = np.c_[(2 + 0.5 * np.cos(a)) * np.cos(a), np.sin(a)] * 10.0 ** rng.uniform(-6, 6)
        if k % 2:
            p = p[::-1]  # clockwise
        kind = ("logspiral", "clothoid")[k % 3 == 2]
        fast, _ = interpolate_compiled(p, {"closed": True, "kind": kind}, 1e-12, 50)
        assert fast is not None and fast.closed
        general = ss.interpolate(p, closed=True, kind=kind, backend="numpy")
        np.testing.assert_allclose(_knot_curvatures(fast), _knot_curvatures(general), rtol=1e-13)
        np.testing.assert_allclose(fast.ds, general.ds, rtol=1e-13)
        np.testing.assert_allclose(fast.theta, general.theta, rtol=0, atol=1e-13)
        assert fast.constraints == general.constraints
    # outside its cover the compiled solve declines and the general path solves
    assert interpolate_compiled(_stadium(), {"closed": True, "lines": [4]}, 1e-12, 50) == (None, None)


def test_interpolate_many_takes_closed_contours():
    sets = [_circle(n, r=1.5, jitter=0.2, seed=n) * np.array([1.5, 1.0]) for n in (5, 8, 13)]
    for kind in ("logspiral", "clothoid"):
        many = ss.interpolate_many(sets, closed=True, kind=kind)
        for sp, p in zip(many, sets):
            one = ss.interpolate(p, closed=True, kind=kind)
            assert sp.closed
            np.testing.assert_allclose(_knot_curvatures(sp), _knot_curvatures(one), rtol=1e-12)


def test_command_line_closed_contours_point_types_and_spiro_rows(tmp_path, capsys):
    import json

    from symspiral.cli import main

    spiro = tmp_path / "path5.csv"
    spiro.write_text("x,y,type\n0,0,{\n100,100,c\n200,200,[\n300,200,]\n400,150,c\n300,100,[\n200,100,]\n"
                     "150,50,c\n100,0,[\n0,-100,]\n-50,-200,c\n-80,-250,}\n")
    out = tmp_path / "s.json"
    assert main(["solve", str(spiro), "-o", str(out)]) == 0
    d = json.loads(out.read_text())
    assert len(d["lines"]) == 3 and not d.get("closed")
    ring = tmp_path / "ring.csv"
    ring.write_text("".join(f"{np.cos(t)},{np.sin(t)}\n" for t in np.linspace(0, 2 * np.pi, 9)[:-1]))
    assert main(["solve", str(ring), "--closed", "--point-type", "2=corner", "-o", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["closed"] and d["tangent_multiplicity"][2] == 2
    for content, args, message in [
        ("0,0,{\n1,1,q\n2,0,}\n", (), "line 2: unknown Spiro point type 'q'"),
        ("0,0\n1,1,c\n2,0,c\n", (), "line 2: an x,y,type row after 1 x,y row"),
        ("0,0,{\n1,1,[\n2,0,c\n3,1,}\n", (), "control point 1"),
        ("0,0,c\n1,1,c\n2,0,c\n", ("--closed",), "drop --closed"),
        ("1,0\n0,1\n-1,0\n0,-1\n", ("--closed", "--point-type", "1=cusp"), "unknown point type"),
    ]:
        src = tmp_path / "bad.csv"
        src.write_text(content)
        assert main(["solve", str(src), *args, "-o", str(tmp_path / "never.json")]) == 2
        assert message in capsys.readouterr().err
        assert not (tmp_path / "never.json").exists()


def test_segments_per_span_on_closed_contours():
    p = _circle(8, jitter=0.3, seed=4) * np.array([2.0, 1.0])
    one = ss.interpolate(p, closed=True)
    two = ss.interpolate(p, closed=True, segments_per_span=3)  # merged: the same arcs (sec. 6.2)
    assert len(two.ds) == 24 and len(two.free_points) == 16
    s = np.linspace(0, one.length, 97)
    np.testing.assert_allclose(two.position(s * two.length / one.length), one.position(s), atol=1e-12)
    free = ss.interpolate(p, closed=True, segments_per_span=2, release=[0, 3])
    assert free.converged and free.closed
    with pytest.raises(ss.InputError, match="release: span 9"):
        ss.interpolate(p, closed=True, segments_per_span=2, release=[9])


def test_spiro_straight_segment_across_the_seam():
    """A closed list whose last point is '[' and first ']': the closing span is the straight one."""
    t = np.linspace(0.0, np.pi, 7)
    arc = [(float(np.cos(a)), float(np.sin(a)), "c") for a in t]
    cps = [(1.0, 0.0, "]")] + arc[1:-1] + [(-1.0, 0.0, "[")]
    pts, opts = ss.spiro_arguments(cps)
    assert opts["closed"] and opts["lines"] == [len(cps) - 1]
    sp = ss.from_spiro(cps)
    assert sp.closed and sp.lines[-1] == len(sp.ds) - 1
    assert sp.ds[-1] == pytest.approx(2.0, rel=1e-14)  # the diameter


@pytest.mark.parametrize("args, message", [
    (dict(points=_circle(4), closed=True, span_kinds={4: "clothoid"}), "span_kinds: span 4 does not exist"),
    (dict(points=_circle(4), closed=True, span_kinds={-1: "clothoid"}), "span_kinds: span -1 does not exist"),
    (dict(points=_circle(5), closed=True, point_types={1: "g1"}, radii={2: -0.7}), "use 0.7"),
    (dict(points=[(0, 0), (1, 0), (2, 0)], closed=True, kind="clothoid"), "collinear"),
    (dict(points=[(0, 0), (1, 0), (2, 0), (3, 0)], closed=True, lines=[0]), "collinear"),
    (dict(points=_circle(6), closed=True, tangents={0: 0.3}), "make a point 'g1' or a corner"),
])
def test_bad_closed_and_typed_input_is_named(args, message):
    with pytest.raises(ss.InputError, match=message):
        ss.interpolate(**args)


def test_a_repeated_closing_point_takes_its_types_along():
    sq = [(0, 0), (1, 0), (1, 1), (0, 1), (0, 0)]
    a = ss.interpolate(sq, closed=True, point_types=["corner"] * 5, backend="numpy")
    b = ss.interpolate(sq[:-1], closed=True, point_types=["corner"] * 4, backend="numpy")
    assert a.length == b.length == 4.0
    assert ss.from_spiro([(x, y, "v") for x, y in sq]).length == 4.0
    with pytest.raises(ss.InputError, match="repeats"):
        ss.interpolate(sq, closed=True, point_types=["corner", "g2", "g2", "g2", "g2"])
    assert ss.from_spiro([(0, 0, "{"), (1, 0, "}")]).lines == (0,)  # two points: a straight segment


@pytest.mark.parametrize("n, aspect", [(6, 6.0), (10, 6.0), (12, 8.0)])
def test_elongated_closed_clothoid_contours_converge(n, aspect):
    """The periodic cubic's curvature overshoots at the tips of an elongated ellipse; the circles
    through each point and its neighbours start Newton again (libspiro solves these too)."""
    a = 2 * np.pi * np.arange(n) / n
    p = np.c_[aspect * np.cos(a), np.sin(a)]
    for backend in ("auto", "numpy"):
        sp = ss.interpolate(p, closed=True, kind="clothoid", backend=backend)
        k = sp.kappa[: n]
        np.testing.assert_allclose(k[1:], k[1:][::-1], rtol=1e-9)  # the ellipse's symmetry


def test_straight_spans_make_the_same_closed_curve_whatever_the_seam():
    t = np.array([(0, 0), (100, 0), (100, 100)], float)[::-1]
    lengths = [ss.interpolate(np.roll(t, r, 0), closed=True, lines=[(1 + r) % 3]).length for r in range(3)]
    np.testing.assert_allclose(lengths, lengths[0], rtol=1e-12)


def test_auto_falls_back_to_clothoids_where_no_log_spiral_spline_converges():
    p = np.array([[1.146, -0.024], [-0.603, 1.695], [-0.616, -1.681]])  # three points, unevenly spread
    with pytest.raises(ss.ConvergenceError):
        ss.interpolate(p, closed=True, kind="logspiral")
    sp = ss.interpolate(p, closed=True)
    assert sp.converged and set(sp.families) == {get_family("clothoid").key}
    (many,) = ss.interpolate_many([p], closed=True)  # the batch falls back the same way
    np.testing.assert_allclose(many.kappa, sp.kappa, rtol=1e-12)
