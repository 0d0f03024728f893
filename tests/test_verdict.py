"""The verdict judges the stored file (residual per equation against its rounding level), polishing
gives the correctly rounded solution, and tampered files fail whatever the conditioning."""

import dataclasses
import json

import numpy as np
import pytest
from mpmath import mp

import symspiral as ss
from symspiral.cli import main


def _spiral(n):  # the ill-conditioned log spiral: t in [0, 2.5], r = e^{0.25 t}
    t = np.linspace(0.0, 2.5, n)
    r = np.exp(0.25 * t)
    return np.c_[r * np.cos(t), r * np.sin(t)]


def _random_curve(n, seed):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, n)
    x = t + 0.05 * np.sin(2 * np.pi * t * rng.uniform(1, 2) + rng.uniform(0, 6))
    y = 0.3 * np.sin(2 * np.pi * t * rng.uniform(0.5, 1.5) + rng.uniform(0, 6))
    return np.c_[x, y]


_A = np.linspace(0, 2 * np.pi, 13)[:-1]
_X = np.linspace(0, 4 * np.pi, 400)
HONEST = {
    "log spiral 100": lambda: ss.interpolate(_spiral(100)),
    "log spiral 300": lambda: ss.interpolate(_spiral(300)),
    "sine wave 400": lambda: ss.interpolate(np.c_[_X, np.sin(_X)]),
    "random curve 300": lambda: ss.interpolate(_random_curve(300, 1)),
    "random curve 200": lambda: ss.interpolate(_random_curve(200, 7)),
    "G1 point": lambda: ss.interpolate(_spiral(12), multiplicity=[1] * 5 + [2] + [1] * 6),
    "closed contour": lambda: ss.interpolate(np.c_[3 * np.cos(_A), 1.8 * np.sin(_A)], closed=True),
    "clothoid": lambda: ss.interpolate(_spiral(20), kind="clothoid"),
    "lac": lambda: ss.interpolate(_spiral(10), kind="lac:0.5"),
    "constraint": lambda: ss.interpolate(_spiral(12), constraints=["rho_0 - 1.5*rho_11"], end_tangents="free"),
    "minimum norm": lambda: ss.interpolate(_spiral(30), end_tangents="free"),
    "two segments per span": lambda: ss.interpolate(_spiral(8), segments_per_span=2),
}


@pytest.mark.parametrize("name", list(HONEST))
def test_honest_files_verify_and_certify(name):
    sp = ss.Spline.from_json(HONEST[name]().to_json())  # through the file, as a user has it
    rep = ss.verify(sp, certify=True)
    assert rep.verified and rep.certified, rep.message
    assert rep.backward_error <= rep.bound_factor and rep.worst_equation
    assert rep.failures == ()
    if not rep.square:
        assert "family" in rep.certificate  # which point of the family of solutions is certified


def test_honest_1000_point_spiral_verifies_although_it_agrees_to_few_digits():
    # the default not-a-knot ends: Newton's global stopping rule left a merged span's tangent row at 38
    # times its rounding level at 1,000 points until the engine finished merged ends (ws_finish)
    sp = ss.interpolate(_spiral(1000))
    assert any(c["kind"] == "merge" for c in sp.constraints)
    rep = ss.verify(sp)
    assert rep.verified, rep.message
    assert rep.digits is not None and rep.condition is not None  # information beside the verdict
    # an extra demand of digits is the caller's choice, and fails where the conditioning says so
    assert not ss.verify(sp, min_digits=15.5).verified


def _edit(sp, key, index, rel):
    d = json.loads(sp.to_json())
    if key == "points":
        d[key][index][1] = d[key][index][1] * (1 + rel) if d[key][index][1] else rel
    else:
        d[key][index] *= 1 + rel
    if key == "ds":  # a careful edit keeps the running arclength consistent (else from_dict refuses it)
        s = np.concatenate([[0.0], np.cumsum(d["ds"])])
        d["s"], d["length"] = s.tolist()[: len(d["s"])], float(s[-1])
    return ss.Spline.from_dict(d)


@pytest.mark.parametrize("n", [12, 100])
def test_an_edit_of_1e12_in_any_stored_value_fails(n):
    sp = ss.interpolate(_spiral(n))
    rng = np.random.default_rng(n)
    for key in ("rho", "ds", "theta", "points"):
        for _ in range(4):
            j = int(rng.integers(1, len(getattr(sp, key)) - 1))
            rep = ss.verify(_edit(sp, key, j, 1e-12 * rng.choice([-1, 1])), dps=30)
            assert not rep.verified, (key, j, rep.message)
            assert rep.failures and "do not satisfy" in rep.failures[0]
            assert rep.worst_equation in rep.failures[0]  # the reason names the worst equation


def test_tampered_g1_and_constrained_files_fail():
    g1 = HONEST["G1 point"]()
    for key, j in (("ds", 4), ("ds", 5), ("rho", 5), ("rho", 6), ("theta", 5)):
        assert not ss.verify(_edit(g1, key, j, 1e-12), dps=30).verified, (key, j)
    c = HONEST["constraint"]()
    for key, j in (("rho", 0), ("rho", 11), ("theta", 3)):  # the constrained radii among them
        assert not ss.verify(_edit(c, key, j, 1e-12), dps=30).verified, (key, j)


# the 1,000-point cases one test each (six verifications at 1,000 points: one test took 20 s of CPU,
# the longest of the run, on one worker while the other idled at the end)
_TAMPERED_J = dict(zip(("ds", "theta", "points"), (int(j) for j in np.random.default_rng(3).integers(1, 999, 3))))


@pytest.mark.parametrize("case", ["ds", "theta", "points", "rho", "G1 point", "G1 point ds"])
def test_tampered_1000_point_file_fails(case):
    sp = ss.interpolate(_spiral(1000))
    if case in _TAMPERED_J:
        key, j = case, _TAMPERED_J[case]
        assert not ss.verify(_edit(sp, key, j, 1e-12), dps=30).verified, (key, j)
    elif case == "rho":
        # a radius: its 1e-12 edit moves the tangent rows by ~(Δs/ρ)·1e-12 ≈ 1e-15, the rounding level of
        # angles of a few radians (see the README); 1e-11 is caught
        assert not ss.verify(_edit(sp, "rho", 500, 1e-11), dps=30).verified
    else:
        # with a G1 point (multiplicity 2) in the middle: honest verifies, a span length edited fails
        m = [1] * 1000
        m[500] = 2
        g1 = ss.interpolate(_spiral(1000), multiplicity=m)
        if case == "G1 point":
            assert ss.verify(g1, dps=30).verified
        else:
            assert not ss.verify(_edit(g1, "ds", 500, 1e-12), dps=30).verified


@pytest.mark.parametrize("name", ["log spiral 100", "G1 point", "closed contour", "clothoid", "two segments per span"])
def test_polish_gives_the_correctly_rounded_solution(name):
    sp = HONEST[name]()
    q = ss.polish(sp)
    assert np.array_equal(q.points[~np.isin(np.arange(len(q.points)), q.free_points)],
                          sp.points[~np.isin(np.arange(len(sp.points)), sp.free_points)])
    rep = ss.verify(q, dps=50, certify=True)
    assert rep.verified and rep.certified, rep.message
    with mp.workdps(60):  # every unknown within 1 ulp of the 50-digit solution rounded to double
        for nm, stored, exact in zip(rep.unknowns, _unknowns(q, rep), rep.solution):
            rounded = float(exact)
            assert abs(stored - rounded) <= np.spacing(abs(rounded)), (nm, stored, rounded)


def _unknowns(sp, rep):
    import importlib

    V = importlib.import_module("symspiral.verify.verdict")
    return V._unknown_vector(sp)


def test_interpolate_polish_option_and_cli(tmp_path, capsys):
    p = _spiral(50)
    a = ss.interpolate(p, polish=True)
    b = ss.polish(ss.interpolate(p))
    assert np.array_equal(a.rho, b.rho) and np.array_equal(a.theta, b.theta)
    with pytest.raises(ss.InputError, match="polish"):
        ss.interpolate(p, polish="yes")
    src = tmp_path / "p.csv"
    np.savetxt(src, p, delimiter=",")
    out = tmp_path / "s.json"
    assert main(["solve", str(src), "--polish", "-o", str(out)]) == 0
    assert np.array_equal(ss.Spline.from_json(out.read_text()).rho, a.rho)
    capsys.readouterr()
    assert main(["verify", str(out)]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["verified"] and rep["min_digits"] is None and rep["backward_error"] <= rep["bound_factor"]


def _bad_files(sp):
    d = json.loads(sp.to_json())
    out = {}
    e = json.loads(json.dumps(d)); e["kappa"][2] *= 1.01; out["rho against kappa"] = (e, "disagree")
    e = json.loads(json.dumps(d)); e["ds"][1] *= 1.001; out["s against ds"] = (e, "running sum")
    e = json.loads(json.dumps(d)); e["rho"][2] = "nan"; out["non-finite radius"] = (e, "must be a number")
    e = json.loads(json.dumps(d)); e["segments"][0]["family"] = "spline9"; out["unknown family"] = (e, "unknown segment family")
    return out


def test_bad_files_get_a_clear_error_not_a_traceback(tmp_path, capsys):
    sp = ss.interpolate(_spiral(8), kind="clothoid")  # stores both rho and kappa
    for name, (d, words) in _bad_files(sp).items():
        path = tmp_path / "bad.json"
        path.write_text(json.dumps(d))
        assert main(["verify", str(path)]) == 2, name
        err = capsys.readouterr().err
        assert err.startswith("error:") and words in err and "Traceback" not in err, (name, err)
    path = tmp_path / "inf.json"
    path.write_text(sp.to_json().replace(str(json.loads(sp.to_json())["theta"][2]), "Infinity", 1))
    assert main(["verify", str(path)]) == 2
    assert capsys.readouterr().err.startswith("error:")
