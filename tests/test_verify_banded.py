"""Banded high-precision verification: band linear algebra, banded Newton vs dense, the norm-wise
banded Krawczyk certificate vs the dense one, Arb vs mpmath intervals, a 200-point spline."""

import dataclasses
import importlib
import json

import numpy as np
import pytest
from mpmath import iv, mp

import symspiral as ss
from conftest import log_spiral
from symspiral.numeric import band_mp as B
from test_verify import CASES, TOL, _ellipse, _perturbed

V = importlib.import_module("symspiral.verify")
I = importlib.import_module("symspiral.interval")
needs_arb = pytest.mark.skipif(not I.have_arb(), reason="python-flint (symspiral[certify]) not installed")
ENGINES = ["mpmath"] + (["arb"] if I.have_arb() else [])


def _spiral_spline(n, b=0.2, span=0.05):
    lam = np.linspace(0.3, 0.3 + span * n, n)
    pts, theta, *_ = log_spiral(b, lam, scale=1.3, rotate=0.7)
    return ss.interpolate(pts, end_tangents=tuple(theta[[0, -1]]), tol=TOL)


def _random_band(n, kl, ku, seed, zero_diag=False):
    rng = np.random.default_rng(seed)
    A = {}
    for i in range(n):
        for j in range(max(0, i - kl), min(n, i + ku + 1)):
            if zero_diag and i == j:
                continue  # forces row exchanges
            A[i, j] = mp.mpf(float(rng.normal()))
    perm = rng.permutation(n)  # scrambled rows and columns: the ordering must find the band again
    return {(int(perm[i]), int(perm[::-1][j])): v for (i, j), v in A.items()}


def _dense_of(A, shape):
    M = mp.zeros(*shape)
    for (i, j), v in A.items():
        M[i, j] = v
    return M


# ---------------------------------------------------------------- band linear algebra
def test_band_lu_matches_dense_lu_with_pivoting():
    n = 40
    with mp.workdps(40):
        A = _random_band(n, 2, 3, seed=1, zero_diag=True)
        b = [mp.mpf(k % 5) - 2 for k in range(n)]
        lu = B.BandLU(A, n)
        assert lu.kl + lu.ku <= 10  # the scrambled band is found again
        x = lu.solve(b)
        ref = mp.lu_solve(_dense_of(A, (n, n)), mp.matrix(b))
        assert max(abs(x[k] - ref[k]) for k in range(n)) < mp.mpf(10) ** -33
        # residual of the band solve itself
        M = _dense_of(A, (n, n))
        res = M * mp.matrix(x) - mp.matrix(b)
        assert max(abs(v) for v in res) < mp.mpf(10) ** -35


def test_band_lu_on_intervals_encloses_the_solution():
    n = 25
    with mp.workdps(30):
        A = _random_band(n, 1, 2, seed=2)
        b = [mp.mpf(1)] * n
        x = B.BandLU(A, n).solve(b)
        iv.prec = mp.prec
        try:
            Ai = {k: iv.mpf(v) for k, v in A.items()}
            xi = B.BandLU(Ai, n, magnitude=lambda t: abs(t.mid)).solve([iv.mpf(v) for v in b])
            assert all(x[k] in xi[k] for k in range(n))
            assert all(xi[k].delta < mp.mpf(10) ** -20 for k in range(n))
        finally:
            iv.prec = 53


def test_singular_band_matrix_raises():
    A = {(0, 0): mp.mpf(1), (0, 1): mp.mpf(2), (1, 0): mp.mpf(2), (1, 1): mp.mpf(4), (2, 2): mp.mpf(1)}
    with pytest.raises(ZeroDivisionError):
        B.BandLU(A, 3)


def test_min_norm_step_is_the_scaled_pseudo_inverse_step():
    m, N = 12, 15
    rng = np.random.default_rng(3)
    with mp.workdps(40):
        J = {}
        for i in range(m):
            for j in range(i, min(N, i + 4)):
                J[i, j] = mp.mpf(float(rng.normal()))
        f = [mp.mpf(float(v)) for v in rng.normal(size=m)]
        d = [mp.mpf(float(v)) for v in rng.uniform(0.5, 2.0, N)]
        step = B.min_norm_step(J, f, (m, N), d)
        A = _dense_of(J, (m, N))
        D = mp.diag(d)
        AD = A * D
        ref = D * (AD.T * mp.lu_solve(AD * AD.T, mp.matrix([-v for v in f])))
        assert max(abs(step[k] - ref[k]) for k in range(N)) < mp.mpf(10) ** -32
        assert max(abs(v) for v in (A * mp.matrix(step) + mp.matrix(f))) < mp.mpf(10) ** -32


def test_band_cholesky_factors_a_banded_spd_matrix():
    n = 30
    with mp.workdps(40):
        A = _random_band(n, 2, 2, seed=4)
        G = I._gram(A, n, mp.mpf(0))
        order = B.symmetric_band_order(G.keys(), n)
        R = B.band_cholesky(G, n, order, mp.sqrt)
        Rd = mp.zeros(n, n)
        for k, row in enumerate(R):
            for j, v in row.items():
                Rd[k, j] = v
        Gd = _dense_of(A, (n, n)).T * _dense_of(A, (n, n))
        P = mp.matrix([[Gd[int(order[i]), int(order[j])] for j in range(n)] for i in range(n)])
        assert mp.mnorm(Rd.T * Rd - P, 1) < mp.mpf(10) ** -33


@pytest.mark.parametrize("engine", ENGINES)
def test_singular_value_bound_is_a_lower_bound(engine):
    n = 30
    with mp.workdps(40):
        A = _random_band(n, 2, 2, seed=5)
        E = I.engine_of(engine)
        old = E.set_prec(mp.prec)
        try:
            sig, why = I.sigma_min_lower_bound({k: E.point(v) for k, v in A.items()}, (n, n), E)
            lo = E.lower(sig)
        finally:
            E.set_prec(old)
        s = mp.svd_r(_dense_of(A, (n, n)), compute_uv=False)
        smin = min(s)
        assert why == "" and 0 < lo <= smin and lo > smin / 4, (lo, smin)
        # σ_min ~ 1e-11: AᵀA is beyond double precision (the mpmath Cholesky path), still a bound
        A3 = {k: (v * mp.mpf("1e-11") if k[1] == 7 else v) for k, v in A.items()}
        old = E.set_prec(mp.prec)
        try:
            sig3, why3 = I.sigma_min_lower_bound({k: E.point(v) for k, v in A3.items()}, (n, n), E)
            lo3 = E.lower(sig3)
        finally:
            E.set_prec(old)
        smin3 = min(mp.svd_r(_dense_of(A3, (n, n)), compute_uv=False))
        assert why3 == "" and 0 < lo3 <= smin3 and lo3 > smin3 / 16, (lo3, smin3)
        # rank deficient: no bound
        A2 = {k: v for k, v in A.items() if k[1] != 3}
        old = E.set_prec(mp.prec)
        try:
            sig2, why2 = I.sigma_min_lower_bound({k: E.point(v) for k, v in A2.items()}, (n, n), E)
        finally:
            E.set_prec(old)
        assert sig2 is None and why2


# ---------------------------------------------------------------- banded vs dense
@pytest.mark.parametrize("name", list(CASES))
def test_banded_and_dense_newton_agree(name):
    sp = CASES[name]()
    rb = ss.verify(sp, dps=40, method="banded")
    rd = ss.verify(sp, dps=40, method="dense")
    assert rb.converged and rd.converged
    assert rb.iterations == rd.iterations
    assert set(rb.digits_per_unknown) == set(rd.digits_per_unknown)
    for k, v in rd.digits_per_unknown.items():
        assert abs(rb.digits_per_unknown[k] - v) <= 0.1, k
    with mp.workdps(50):
        for nm, a, b in zip(rb.unknowns, rb.solution, rd.solution):
            assert abs(a - b) <= mp.mpf(10) ** -38 * max(1, abs(b)), nm


def _verdict_cases():
    ell = ss.interpolate(_ellipse(), tol=TOL)
    d = json.loads(ell.to_json())
    d["points"][3][1] += 1e-3
    return {
        "ellipse": ell,
        "spiral 12": _spiral_spline(12),
        "perturbed 1e-6": _perturbed(ell, 1e-6),
        "moved point": ss.Spline.from_dict(d),
        "minimum norm": ss.interpolate(_ellipse(), end_tangents="free", tol=TOL),
    }


def test_banded_certificate_agrees_with_dense_krawczyk():
    # a certificate proves the exact solution of the file's equations (the perturbed and moved files
    # have one too, far from their stored values; the minimum-norm file's point of the family)
    expected = {"ellipse": True, "spiral 12": True, "perturbed 1e-6": True, "moved point": True,
                "minimum norm": True}
    for name, sp in _verdict_cases().items():
        rd = ss.verify(sp, dps=30, certify=True, method="dense")
        reps = [ss.verify(sp, dps=30, certify=True, engine=e) for e in ENGINES]
        assert rd.certified == expected[name], (name, rd.message)
        for rb in reps:
            assert rb.certified == rd.certified and rb.verified == rd.verified, (name, rb.message)
            if rd.certified:
                # both enclosures hold the exact zero: they overlap, and the dense one's centre is in ours
                with mp.workdps(40):
                    for nm, a, b, in zip(rb.unknowns, rb.solution, rd.solution):
                        wj = max(abs(b), 1) if nm.startswith("theta") else abs(b)
                        assert abs(a - b) <= (rb.box_radius + rd.box_radius) * wj, (name, nm)
                assert abs(rb.certified_digits - rd.certified_digits) <= 0.1


@pytest.mark.parametrize("method,engine", [("banded", e) for e in ENGINES] + [("dense", "mpmath")])
def test_banded_krawczyk_rejects_a_box_without_a_zero(method, engine, ellipse_spline):
    """Centred beside the solution, the ball contains no zero: the test must fail (both methods)."""
    hp = V._HighPrecisionSystem(V._system_of(ellipse_spline))
    rep = ss.verify(ellipse_spline, dps=30)
    with mp.workdps(40):
        iv.prec = mp.prec
        try:
            c = [x * (1 + mp.mpf("1e-6")) for x in rep.solution]
            w = V._weights(rep.unknowns, c)
            r, why = V._krawczyk(hp, c, w, [1e-12, 1e-20], method=method, engine=engine)
            # and the same ball around the solution itself passes
            r0, K0 = V._krawczyk(hp, list(rep.solution), V._weights(rep.unknowns, rep.solution), [1e-12],
                                 method=method, engine=engine)
        finally:
            iv.prec = 53
    assert r is None and "K(X)" in why
    exact = ss.verify(ellipse_spline, dps=60).solution  # the zero to 60 digits lies in the enclosure
    with mp.workdps(70):
        assert r0 is not None and all(x in k for x, k in zip(exact, K0))


@pytest.fixture(scope="module")
def ellipse_spline():
    return ss.interpolate(_ellipse(), tol=TOL)


# ---------------------------------------------------------------- engines
@needs_arb
def test_arb_and_mpmath_enclosures_agree_on_the_system():
    sp = _spiral_spline(8)
    hp = V._HighPrecisionSystem(V._system_of(sp))
    u = V._unknown_vector(sp)
    E = I.engine_of("arb")
    with mp.workdps(40):
        iv.prec = mp.prec
        old = E.set_prec(mp.prec)
        try:
            c = [mp.mpf(float(x)) for x in u]
            X_iv = [iv.mpf([x - abs(x) * mp.mpf("1e-9"), x + abs(x) * mp.mpf("1e-9")]) for x in c]
            X_arb = [E.point(x.a).union(E.point(x.b)) for x in X_iv]
            f_iv, J_iv = hp.evaluate(X_iv, "iv")
            f_arb, J_arb = hp.evaluate(X_arb, "arb")
            fm, Jm = hp.evaluate(c)
            for a, b, p in zip(f_iv, f_arb, fm):
                a, b = iv.mpf(a), E.to_iv(b)
                assert p in a and p in b and a.a <= b.b and b.a <= a.b  # both contain f(c), overlap
            assert set(J_iv) == set(J_arb)
            for k in J_iv:
                assert Jm[k] in E.to_iv(E.lift(J_arb[k])) and Jm[k] in iv.mpf(J_iv[k])
        finally:
            E.set_prec(old)
            iv.prec = 53


@needs_arb
def test_arb_special_functions_enclose_mpmath():
    E = I.engine_of("arb")
    old = E.set_prec(140)
    try:
        with mp.workdps(40):
            for lo, hi in [(0, 0), (-1e-30, 1e-30), (1e-9, 2e-9), (-0.1, 0.05), (-0.5, -0.4), (0.3, 3.0)]:
                X = E.point(lo).union(E.point(hi))
                F, D = E.to_iv(I.arb_log1p_x(X)), E.to_iv(I.arb_dlog1p_x(X))
                for x in np.linspace(lo, hi, 5):
                    x = mp.mpf(x)
                    with mp.workdps(200):
                        f = mp.mpf(1) if x == 0 else mp.log1p(x) / x
                        d = mp.mpf(-0.5) if x == 0 else (1 / (1 + x) - mp.log1p(x) / x) / x
                    assert f in F and d in D, (lo, hi, x)
                if lo == hi:
                    assert F.delta < mp.mpf(10) ** -38 and D.delta < mp.mpf(10) ** -38
            assert not I.arb_log1p_x(E.point(-1.5).union(E.point(0.1))).is_finite()
    finally:
        E.set_prec(old)


def test_bad_method_or_engine_is_an_input_error(ellipse_spline):
    with pytest.raises(ss.InputError, match="method"):
        ss.verify(ellipse_spline, dps=20, method="sparse")
    with pytest.raises(ss.InputError, match="engine"):
        ss.verify(ellipse_spline, dps=20, engine="gpu")


# ---------------------------------------------------------------- a 200-point spline
@pytest.fixture(scope="module")
def spiral_200():
    return _spiral_spline(200)


def test_200_point_spline_is_certified(spiral_200):
    rep = ss.verify(spiral_200, dps=50, certify=True, min_digits=12)
    assert rep.certified and rep.verified, rep.message
    assert rep.n_unknowns == 599 and rep.box_radius < 1e-45
    assert rep.certified_digits >= 12


def test_200_point_file_with_one_radius_off_by_1e_9_is_not_certified(spiral_200, tmp_path):
    d = json.loads(spiral_200.to_json())
    d["rho"][100] *= 1 + 1e-9
    path = tmp_path / "perturbed.json"
    path.write_text(json.dumps(d))
    sp = ss.Spline.from_json(path.read_text())
    rep = ss.verify(sp, dps=50, certify=True, min_digits=12)
    assert not rep.certified and not rep.verified
    # the exact zero is still proved; the stored rho_100 is about 1e-9 away from it
    assert rep.box_radius is not None and 8.5 <= rep.certified_digits <= 9.5, rep.message
    assert rep.digits_per_unknown["rho_100"] == min(rep.digits_per_unknown.values())


def test_cli_selects_method_and_engine(tmp_path, capsys, ellipse_spline):
    from symspiral.cli import main

    path = tmp_path / "s.json"
    ellipse_spline.to_json(str(path))
    out = {}
    for method, engine in [("dense", "mpmath"), ("banded", "mpmath"), ("banded", "auto")]:
        assert main(["verify", str(path), "--dps", "30", "--certify", "--method", method, "--engine", engine]) == 0
        out[method, engine] = json.loads(capsys.readouterr().out)
    assert all(r["certified"] for r in out.values())
    assert out["dense", "mpmath"]["digits_per_unknown"] == out["banded", "mpmath"]["digits_per_unknown"]
    with pytest.raises(SystemExit) as exc:  # a usage error: one line on stderr, exit 2
        main(["verify", str(path), "--method", "sparse"])
    assert exc.value.code == 2 and "--method" in capsys.readouterr().err


# ---------------------------------------------------------------- progress and limits
def test_progress_reports_each_stage_and_newton_step():
    import symspiral as ss

    a = np.linspace(0.0, 3.0, 30)
    sp = ss.interpolate(np.c_[np.cos(a), np.sin(a)] * np.exp(0.2 * a)[:, None])
    seen = []
    rep = ss.verify(sp, dps=40, certify=True, progress=seen.append)
    assert rep.verified and rep.stage == "done"
    assert seen[0].startswith("building") and any(t.startswith("mpmath Newton") for t in seen)
    steps = [t for t in seen if t.startswith("Newton step")]
    assert len(steps) == rep.iterations + 1  # the start and every step taken
    assert any(t.startswith("certificate") for t in seen)


def test_timeout_reports_the_stage_reached(tmp_path, cli):
    import json

    import symspiral as ss

    a = np.linspace(0.0, 3.0, 200)
    sp = ss.interpolate(np.c_[np.cos(a), np.sin(a)] * np.exp(0.2 * a)[:, None])
    rep = ss.verify(sp, dps=50, certify=True, timeout=1e-9)
    assert not rep.verified and rep.stage != "done" and "time limit" in rep.failures[0]
    f = tmp_path / "s.json"
    f.write_text(sp.to_json())
    r = cli("verify", str(f), "--certify", "--timeout", "1e-9", "--progress")  # main in this process
    assert r.returncode == 4
    out = json.loads(r.stdout)
    assert out["stage"] != "done" and not out["verified"]
    errors = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and "time limit" in errors[0]
    assert all(ln.startswith(("verify:", "error:")) for ln in r.stderr.splitlines())
    with pytest.raises(ss.InputError):
        ss.verify(sp, timeout=-1)
