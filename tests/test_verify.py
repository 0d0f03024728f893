"""High-precision verification (mpmath Newton) and Krawczyk certificates of solved splines."""

import dataclasses
import importlib
import json
import math

import mpmath
import numpy as np
import pytest
from mpmath import iv, mp

import symspiral as ss
from symspiral.cli import main
from symspiral.interval import have_arb
from conftest import log_spiral

V = importlib.import_module("symspiral.verify")  # the module (``ss.verify`` is the function)


def _ellipse():
    a = np.array([0.0, 0.45, 1.1, 1.6, 2.3, 2.75, 3.3])
    return np.c_[3.0 * np.cos(a), 1.8 * np.sin(a)]


def _spiral_pts(n=6):
    lam = np.linspace(0.3, 0.3 + 2.5, n)
    pts, theta, *_ = log_spiral(0.2, lam, scale=1.3, rotate=0.7)
    return pts, theta


def _perturbed(sp, rel, seed=0):
    """The same spline with every unknown multiplied by (1 ± rel), signs at random."""
    rng = np.random.default_rng(seed)
    sign = lambda k: rng.choice([-1.0, 1.0], k)  # noqa: E731
    return dataclasses.replace(
        sp,
        rho=sp.rho * (1 + rel * sign(len(sp.rho))),
        ds=sp.ds * (1 + rel * sign(len(sp.ds))),
        theta=sp.theta * (1 + rel * sign(len(sp.theta))),
    )


# The solver's default tol=1e-12 may stop one Newton step early (residual 9.8e-13 here, 11.5
# digits); the splines below are solved to its round-off floor (tol=1e-14), as a verification
# reference should be (test_default_tolerance_is_reported_as_it_is checks the default).
TOL = 1e-14


@pytest.fixture(scope="module")
def ellipse_spline():
    return ss.interpolate(_ellipse(), tol=TOL)


# ---------------------------------------------------------------- agreement with the 50-digit solution
CASES = {
    "cubic end tangents": lambda: ss.interpolate(_ellipse(), tol=TOL),
    "exact log spiral": lambda: ss.interpolate(_spiral_pts()[0], end_tangents=tuple(_spiral_pts()[1][[0, -1]]), tol=TOL),
    "circle (log1p_x at 0)": lambda: ss.interpolate(
        2 * np.c_[np.cos(np.linspace(0, 3, 5)), np.sin(np.linspace(0, 3, 5))], tol=TOL),
    "double knot and radius": lambda: ss.interpolate(
        _ellipse(), multiplicity=[1, 1, 1, 2, 1, 1, 1], radii={3: (5.0, "before")}, tol=TOL),
    "user equation": lambda: ss.interpolate(
        _ellipse(), end_tangents="free", tangents={0: 1.6443272281202665}, constraints=["rho_6 - 0.9*rho_0"], tol=TOL),
    "free ends (minimum norm)": lambda: ss.interpolate(_ellipse(), end_tangents="free", tol=TOL),
}


@pytest.mark.parametrize("name", list(CASES))
def test_typical_splines_agree_with_their_50_digit_solution(name):
    sp = CASES[name]()
    rep = ss.verify(sp, dps=50)
    assert rep.converged and rep.verified, rep.message
    assert rep.residual <= 1e-49
    assert rep.digits >= 12, rep.digits_per_unknown
    assert set(rep.digits_per_unknown) == set(sp.layout.names)
    assert rep.square == (name != "free ends (minimum norm)")
    # the recorded constraints are those of the solve: the system rebuilds square where it was square
    assert rep.n_equations == 3 * sp.n_spans + len(sp.constraints)


def test_default_solve_is_polished_to_round_off():
    """The default solve (tol=1e-12) reaches the target at residual 9.8e-13 on these data (about
    11.5 digits) and then polishes with full Newton steps: 14 digits or more, as verified here."""
    sp = ss.interpolate(_ellipse())
    assert sp.residual < 1e-14
    rep = ss.verify(sp, dps=30)
    assert rep.converged and rep.digits >= 14


def test_mpmath_rows_are_the_double_precision_rows(ellipse_spline):
    """The mpmath system evaluates the same rows, scaled the same way, as System (parity)."""
    system = V._system_of(ellipse_spline)
    hp = V._HighPrecisionSystem(system)
    u = V._unknown_vector(ellipse_spline) * 1.001
    f, J = system.evaluate(u)
    with mp.workdps(30):
        fm, Jm = hp.evaluate([mp.mpf(float(x)) for x in u])
    assert np.allclose([float(x) for x in fm], f, rtol=1e-13, atol=1e-14)
    Jd = J.toarray()
    Jmd = np.zeros_like(Jd)
    for (r, c), v in Jm.items():
        Jmd[r, c] = float(v)
    assert np.allclose(Jmd, Jd, rtol=1e-12, atol=1e-13)


def test_residual_history_converges_quadratically(ellipse_spline):
    rep = ss.verify(_perturbed(ellipse_spline, 1e-4, seed=1), dps=50)
    h = np.log10(rep.residual_history)
    assert rep.converged and rep.iterations >= 3
    # while above the precision floor, each step roughly doubles the number of correct digits
    steps = [(a, b) for a, b in zip(h[:-1], h[1:]) if b > -45]
    assert len(steps) >= 2
    for a, b in steps:
        assert 1.6 <= b / a <= 2.6, rep.residual_history


def test_perturbed_solution_agrees_to_about_six_digits(ellipse_spline):
    rep = ss.verify(_perturbed(ellipse_spline, 1e-6), dps=40, certify=True)
    assert rep.converged
    assert 5.0 <= rep.digits <= 7.0
    assert all(5.0 <= v <= 7.0 for v in rep.digits_per_unknown.values()), rep.digits_per_unknown
    # the verdict judges the stored values' residual, not their digits: a 1e-6 edit is ~1e10 times
    # the rounding level; the certificate still proves the exact solution nearby, ~6 digits away
    assert not rep.verified and rep.backward_error > 1e8
    assert rep.certified and 5.0 <= rep.certified_digits <= 7.0
    assert any("do not satisfy" in f for f in rep.failures), rep.failures


# ---------------------------------------------------------------- the certificate
def test_certified_box_contains_the_50_digit_solution(ellipse_spline):
    r30 = ss.verify(ellipse_spline, dps=30, certify=True)
    assert r30.certified and r30.verified, r30.message
    assert r30.box_radius is not None and r30.box_radius < 1e-25
    assert r30.certified_digits >= 12
    r50 = ss.verify(ellipse_spline, dps=50)
    with mp.workdps(60):
        for name, a, b in zip(r30.unknowns, r30.solution, r50.solution):
            w = max(abs(b), 1) if name.startswith("theta") else abs(b)
            assert abs(a - b) <= r30.box_radius * w, name


def test_krawczyk_rejects_a_box_without_a_zero(ellipse_spline):
    """A small box beside the solution must fail the inclusion test (soundness, not just success)."""
    system = V._system_of(ellipse_spline)
    hp = V._HighPrecisionSystem(system)
    rep = ss.verify(ellipse_spline, dps=30)
    old = iv.prec
    with mp.workdps(40):
        iv.prec = mp.prec
        try:
            c = [x * (1 + mp.mpf("1e-6")) for x in rep.solution]
            w = V._weights(rep.unknowns, c)
            r, why = V._krawczyk(hp, c, w, [1e-12, 1e-20])
        finally:
            iv.prec = old
    assert r is None and "K(X)" in why


def test_minimum_norm_solution_gets_a_certificate_of_its_point_of_the_family():
    # formerly never certified: now the free directions (the columns a pivoted QR leaves out) are
    # fixed at the high-precision values and the point of the family they select is certified
    sp = ss.interpolate(_ellipse(), end_tangents="free", tol=TOL)
    rep = ss.verify(sp, dps=30, certify=True)
    assert rep.converged and rep.digits >= 12
    assert rep.certified and rep.box_radius is not None
    assert "family" in rep.certificate and "fixed" in rep.certificate
    assert "minimum-norm" in rep.message


def test_interval_special_functions_enclose_mpmath():
    rng = np.random.default_rng(5)
    with mp.workdps(40):
        iv.prec = mp.prec
        try:
            for lo, hi in [(0, 0), (-1e-30, 1e-30), (1e-9, 2e-9), (-0.1, 0.05), (-0.5, -0.4), (0.3, 3.0), (0.12, 0.13)]:
                X = iv.mpf([lo, hi])
                F, D = V.iv_log1p_x(X), V.iv_dlog1p_x(X)
                for x in np.linspace(lo, hi, 5):
                    x = mp.mpf(x)
                    with mp.workdps(200):  # references without cancellation
                        f = mp.mpf(1) if x == 0 else mp.log1p(x) / x
                        d = mp.mpf(-0.5) if x == 0 else (1 / (1 + x) - mp.log1p(x) / x) / x
                    assert f in F and d in D, (lo, hi, x)
                if lo == hi:
                    assert F.delta < mp.mpf(10) ** -38 and D.delta < mp.mpf(10) ** -38
            assert V.iv_log1p_x(iv.mpf([-1.5, 0.1])).b == mp.inf  # reaches the singularity: no bound
            for ra, rb in [(1.3, 1.3), (1.3, 2.9), (-2.0, -0.5), (0.7, 0.7000001)]:
                A, B = iv.mpf(ra), iv.mpf(rb)
                with mp.workdps(200):
                    a_, b_ = mp.mpf(ra), mp.mpf(rb)
                    g = 1 / a_ if a_ == b_ else mp.log(b_ / a_) / (b_ - a_)
                    ga = -1 / (2 * a_**2) if a_ == b_ else (g - 1 / a_) / (b_ - a_)
                    gb = -1 / (2 * a_**2) if a_ == b_ else (1 / b_ - g) / (b_ - a_)
                assert g in V.iv_logdiv(A, B) and ga in V.iv_dlogdiv_a(A, B) and gb in V.iv_dlogdiv_b(A, B)
        finally:
            iv.prec = 53


# ---------------------------------------------------------------- JSON and the command line
def test_constraints_round_trip_through_json(ellipse_spline):
    sp = ss.interpolate(_ellipse(), multiplicity=[1, 1, 1, 1, 1, 2, 1], end_tangents="free",
                        tangents={0: 1.6443272281202665}, merge=[1], constraints=["rho_6 - 0.9*rho_0"],
                        raise_on_failure=False)
    back = ss.Spline.from_json(sp.to_json())
    assert back.constraints == sp.constraints
    kinds = [c["kind"] for c in back.constraints]
    assert kinds == ["tangent", "merge", "equation"] and back.constraints[2]["expr"]
    old = json.loads(ellipse_spline.to_json())
    del old["constraints"]  # a file written before constraints were recorded still loads
    assert ss.Spline.from_dict(old).constraints == ()


def test_moved_point_is_not_certified(tmp_path, capsys):
    sp = ss.interpolate(_ellipse(), tol=TOL)
    d = json.loads(sp.to_json())
    d["points"][3][1] += 1e-3
    moved = ss.Spline.from_dict(d)
    rep = ss.verify(moved, dps=30, certify=True)
    # the moved point's own solution exists (certified), but the stored values are far from it
    assert not rep.verified and rep.backward_error > 1e8
    assert rep.digits is None or rep.digits < 5
    assert not rep.certified or rep.certified_digits < 5
    path = tmp_path / "moved.json"
    path.write_text(json.dumps(d))
    assert main(["verify", str(path), "--dps", "30", "--certify"]) == 4
    out, err = capsys.readouterr()
    assert json.loads(out)["verified"] is False
    assert err.startswith("error: not verified") and err.count("\n") == 1


def test_cli_solve_then_verify(tmp_path, capsys):
    csv = tmp_path / "pts.csv"
    np.savetxt(csv, _ellipse(), delimiter=",", header="x,y", comments="")
    out_json = tmp_path / "s.json"
    assert main(["solve", str(csv), "-o", str(out_json), "--tol", "1e-14"]) == 0
    capsys.readouterr()
    assert main(["verify", str(out_json), "--dps", "30", "--certify"]) == 0
    out, err = capsys.readouterr()
    rep = json.loads(out)
    for key in ("dps", "iterations", "residual_history", "residual", "digits", "digits_per_unknown",
                "certified", "box_radius"):
        assert key in rep
    assert rep["dps"] == 30 and rep["certified"] is True and rep["digits"] >= 12 and err == ""
    assert len(rep["solution"]["rho_0"].replace("-", "").replace(".", "")) >= 30


@pytest.mark.parametrize("argv", [["verify", "/nonexistent/s.json"], ["verify", "{bad"], ["verify", "X", "--dps", "10"]])
def test_cli_bad_input_exits_2(argv, tmp_path, capsys, ellipse_spline):
    if argv[1] == "X":
        argv = list(argv)
        argv[1] = str(tmp_path / "s.json")
        ellipse_spline.to_json(argv[1])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and err.count("\n") == 1


def test_not_a_spline_json_exits_2(tmp_path, capsys):
    p = tmp_path / "x.json"
    p.write_text('{"points": [[0, 0], [1, 0]]}')
    assert main(["verify", str(p)]) == 2
    p.write_text(json.dumps({**json.loads(ss.interpolate(_ellipse()).to_json()),
                             "constraints": [{"kind": "nonsense", "cols": [0]}]}))
    assert main(["verify", str(p)]) == 2
    assert "unknown kind" in capsys.readouterr().err


def _broken(sp, field, edit):
    """``sp`` with one field replaced by ``edit(value)`` (copies: the spline itself is not touched)."""
    value = getattr(sp, field)
    return dataclasses.replace(sp, **{field: edit(value.copy() if isinstance(value, np.ndarray) else value)})


def _put(j, v):
    def edit(a):
        a[j] = v
        return a
    return edit


# (field, edit, what the message must name); the spline: log-spiral spans with a clothoid span at the
# inflection, so knots 1 and 2 are curvature knots (kappa) and knots 0 and 3 radius knots
BROKEN = {
    "NaN radius": ("rho", _put(0, np.nan), r"radius at knot 0 is nan"),
    "infinite radius": ("rho", _put(3, np.inf), r"radius at knot 3 is inf"),
    "NaN rho at a curvature knot": ("rho", _put(1, np.nan), r"rho\[1\] = nan and kappa\[1\] = .* disagree"),
    "infinite rho where kappa is not 0": ("rho", _put(2, np.inf), r"rho\[2\] = inf and kappa\[2\]"),
    "negative radius of a curvature knot": ("rho", lambda r: r * np.r_[1, -1, 1, 1], r"rho\[1\] = .* disagree"),
    "negative radius of a log spiral": ("rho", lambda r: -r, r"opposite signs|disagree"),
    "NaN curvature": ("kappa", _put(2, np.nan), r"kappa\[2\] is nan"),
    "no kappa": ("kappa", lambda k: None, r"no kappa, but knot 1 is a curvature knot"),
    "short rho": ("rho", lambda r: r[:-1], r"do not fit together: .* 3 rho"),
    "short kappa": ("kappa", lambda k: k[:-1], r"do not fit together: .* 3 kappa"),
    "short theta": ("theta", lambda t: t[:-1], r"do not fit together: .* 3 theta"),
    "short ds": ("ds", lambda d: d[:-1], r"do not fit together: 4 points, 2 ds"),
    "a family missing": ("families", lambda f: f[:-1], r"do not fit together: .* 2 segments"),
    "a multiplicity missing": ("multiplicity", lambda m: m[:-1], r"do not fit together: .* 3 multiplicities"),
    "rho of None": ("rho", lambda r: [None] * len(r), r"rho must hold numbers only, not None"),
    "rho of strings": ("rho", lambda r: r.astype(str), r"rho must be numbers"),
    "rho of two columns": ("rho", lambda r: np.c_[r, r], r"rho must be an array of shape \(n,\), not \(4, 2\)"),
    "points of three columns": ("points", lambda p: np.c_[p, p[:, 0]], r"points must be an array of shape \(n, 2\)"),
    "theta of objects": ("theta", lambda t: np.array([object()] * len(t)), r"theta must hold numbers only"),
}


@pytest.fixture(scope="module")
def inflected_spline():
    sp = ss.interpolate(np.array([[0.0, 0.0], [1.0, 0.3], [2.0, 0.1], [3.0, 0.8]]))
    assert sp.families == ("logspiral", "clothoid", "logspiral") and list(sp.layout.is_kappa) == [0, 1, 1, 0]
    return sp


@pytest.mark.parametrize("name", list(BROKEN))
def test_a_broken_spline_is_refused_naming_the_field(name, inflected_spline):
    # verify (and polish, and export through check_spline) refuse a spline whose arrays cannot describe a
    # curve with an InputError naming the field and the entry, before any high-precision arithmetic (a NaN
    # or a None reached mpmath as a TypeError, an inconsistent rho passed unnoticed)
    field, edit, message = BROKEN[name]
    bad = _broken(inflected_spline, field, edit)
    with pytest.raises(ss.InputError, match=message):
        ss.verify(bad, dps=20)
    with pytest.raises(ss.InputError, match=message):
        ss.polish(bad)


def test_the_checks_pass_the_unbroken_spline_and_infinite_radii(inflected_spline):
    # the checks refuse only what is broken: the spline itself passes (its verification is
    # test_every_family_verifies's), and so does a spline whose straight end (three collinear points) has
    # infinite radii (kappa 0), as a list of plain floats too
    from symspiral.validate import check_spline

    check_spline(inflected_spline)
    sp = ss.interpolate(np.array([[0.0, 0.0], [1.0, 0.3], [2.0, 0.1], [3.0, 0.8], [4.0, 0.8], [5.0, 0.8]]))
    assert np.isinf(sp.rho).any() and (sp.kappa[np.isinf(sp.rho)] == 0).all()
    check_spline(sp)
    check_spline(dataclasses.replace(sp, rho=sp.rho.tolist(), ds=sp.ds.tolist()))


def test_cli_verify_of_a_clothoid_file_without_kappa_exits_2(tmp_path, cli, inflected_spline):
    # a file whose curvature knots lost their "kappa" was read with its radii taken for curvatures (a false
    # verdict); now it is bad input: exit 2, one line, no traceback
    d = json.loads(inflected_spline.to_json())
    del d["kappa"]
    (tmp_path / "s.json").write_text(json.dumps(d))
    r = cli("verify", str(tmp_path / "s.json"))
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.startswith("error:") and r.stderr.count("\n") == 1 and "no kappa" in r.stderr


# ---------------------------------------------------------------- families without closed forms
def test_quadrature_families_use_mpmath_quad_without_arb(monkeypatch):
    """Without python-flint a chord left to quadrature is evaluated by mpmath.quad (error estimate
    kept), and has no interval enclosure (tests/test_certify_quad.py: the Arb enclosures).

    The registered clothoid declares its chord in closed form (clothoid moments, mpmath twins); its
    quadrature-chord variant is the quadrature case here."""
    import sys

    from symspiral.families.clothoid import QUADRATURE

    V._span_evaluator.cache_clear()
    monkeypatch.setitem(sys.modules, "flint", None)
    try:
        closed = V._span_evaluator("clothoid", "mp")
        assert not closed.quadrature
        assert "clothoid_cos0" in V._span_evaluator("clothoid", "iv").obstacle  # no iv form: Arb needed
        ev = V._span_evaluator(QUADRATURE, "mp")
        assert ev.quadrature
        with mp.workdps(30):
            ka, kb, L, ta = mp.mpf(0.5), mp.mpf(1.5), mp.mpf(1.2), mp.mpf(0.3)
            V._QUAD.error = 0.0
            out = ev.func(ka, kb, L, ta, mp.mpf(2), mp.mpf(0), mp.mpf(0))
            th = lambda s: ta + L * (ka * s + (kb - ka) * s * s / 2)  # noqa: E731
            assert abs(out[0] - L * mp.quad(lambda s: mp.cos(th(s)), [0, 1])) < mp.mpf(10) ** -28
            assert abs(out[1] - L * mp.quad(lambda s: mp.sin(th(s)), [0, 1])) < mp.mpf(10) ** -28
            assert 0 < V._QUAD.error < 1e-25
            # the closed form gives the same residuals and Jacobian
            ref = closed.func(ka, kb, L, ta, mp.mpf(2), mp.mpf(0), mp.mpf(0))
            assert max(abs(x - y) for x, y in zip(out, ref)) < mp.mpf(10) ** -25
        assert "quadrature" in V._span_evaluator(QUADRATURE, "iv").obstacle
        assert "python-flint" in V._span_evaluator(QUADRATURE, "iv").obstacle
    finally:
        V._span_evaluator.cache_clear()  # the evaluators built without Arb are not kept


@pytest.mark.parametrize("kind", ["clothoid", "lac:2", "lac:0.5", "lac:0"])
def test_every_family_verifies(kind):
    """Every family (mirrored ones included) verifies in mpmath; with python-flint it is certified
    (Arb enclosures of its chord integrals: acb.integral for quadrature families, the clothoid
    moments' records for the clothoid), without it not; mpmath's intervals do not enclose the
    clothoid moments."""
    from symspiral.interval import have_arb

    pts = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 0.6], [3.0, 0.3]])
    sp = ss.interpolate(pts, kind=kind)
    rep = ss.verify(sp, dps=30, certify=True)
    assert rep.converged and rep.digits >= 12 and rep.certified == have_arb(), rep.message
    if kind == "clothoid":
        assert not ss.verify(sp, dps=30, certify=True, engine="mpmath").certified


def test_multi_segment_splines_verify():
    """The inner knots of multi-segment spans are unknowns (free points) of the high-precision system too."""
    pts = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 0.6], [3.0, 0.3]])
    sp = ss.interpolate(pts, segments_per_span=2)
    rep = ss.verify(sp, certify=True)
    assert sp.free_points and rep.verified and rep.digits >= 12, rep.message
    assert {f"x_{i}" for i in sp.free_points} <= set(rep.unknowns)
    moved = sp.points.copy()
    moved[sp.free_points[0], 0] += 1e-9 * sp.length  # one inner knot off the solution
    assert not ss.verify(dataclasses.replace(sp, points=moved)).verified
