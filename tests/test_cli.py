"""The command line end to end, bad inputs included (exit codes 0, 2, 3; no traceback; no half file).

The tests about the process (``python -m symspiral``: its exit status, a usage error, standard output)
start one; the others call the command's ``main`` in this process (conftest.py's ``cli`` fixture), which
gives the same exit code and outputs without a cold start of Python, numpy and sympy per invocation.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import log_spiral


def run(*args, stdin=None):
    """``python -m symspiral ARGS`` in a process of its own."""
    return subprocess.run([sys.executable, "-m", "symspiral", *args], input=stdin, capture_output=True, text=True, timeout=300)


@pytest.fixture
def csv_file(tmp_path):
    pts, *_ = log_spiral(0.2, np.linspace(0, 3 * np.pi, 10))
    path = tmp_path / "pts.csv"
    path.write_text("x,y\n" + "".join(f"{float(x)!r},{float(y)!r}\n" for x, y in pts))
    return path, pts


def test_solve_csv_to_stdout(csv_file):
    path, pts = csv_file
    r = run("solve", str(path))
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for key in ("points", "multiplicity", "rho", "ds", "theta", "segments", "iterations", "residual", "converged"):
        assert key in d
    assert d["format"] == "symspiral.spline/1" and d["converged"]
    assert np.allclose(d["points"], pts)
    assert [s["family"] for s in d["segments"]] == ["logspiral"] * 9


def test_solve_json_stdin_options_and_outputs(tmp_path, cli):
    pts, theta, rho, s = log_spiral(0.3, np.linspace(0.2, 4.0, 7))
    out, png = tmp_path / "o.json", tmp_path / "o.png"
    src = json.dumps({"points": pts.tolist(), "comment": "ignored"})
    r = cli("solve", "-", "-o", str(out), "--end-tangents", f"{float(theta[0])!r},{float(theta[-1])!r}", "--plot", str(png), stdin=src)
    assert r.returncode == 0, r.stderr
    assert r.stdout == ""
    d = json.loads(out.read_text())
    assert np.allclose(d["rho"], rho, rtol=1e-10)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_solve_constraint_flags(csv_file, cli):
    path, _ = csv_file
    r = cli("solve", str(path), "--end-tangents", "free", "--tangent", "0=1.7", "--merge", "2", "--multiplicity", "1,1,1,1,1,2,1,1,1,1")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert abs(d["theta"][0] - 1.7) < 1e-12 and d["multiplicity"][5] == 2
    rho, ds = np.array(d["rho"]), np.array(d["ds"])
    assert abs((rho[3] - rho[2]) / ds[2] - (rho[4] - rho[3]) / ds[3]) < 1e-9


@pytest.mark.parametrize(
    "content,args,message",
    [
        ("0,0\n", (), "at least 2 points"),
        ("0,0\n1,1\n2,2\n", ("--kind", "logspiral"), "collinear"),  # auto: a straight line
        ("0,0\n1,1\n1,1\n2,0\n", (), "coincide"),
        ("x,y\n0,0\n1,abc\n", (), "line 3"),
        ("0,0\n1,nan\n2,0\n", (), "not finite"),
        ("0,0\n1,1\n2,1\n3,2\n4,2\n", ("--kind", "logspiral"), "clothoid"),  # auto would solve it
        ('{"pts": []}', (), "no \"points\" key"),
        ("0,0\n1,1\n2,1.5\n3,1.6\n", ("--tangent", "1=0.5"), "too many constraints"),
        ("0,0\n1,1\n2,1.5\n3,1.6\n", ("--tangent", "x=1"), "--tangent takes I=VALUE"),
        ("0,0\n1,1\n2,1.5\n3,1.6\n", ("--end-tangents", "up"), "--end-tangents takes"),
        ("0,0\n1,1\n2,1.5\n3,1.6\n", ("--multiplicity", "1,2"), "one entry per point"),
        ("0,0\n1,1\n2,1.5\n3,1.6\n", ("--kind", "spline"), "unknown segment family"),
    ],
)
def test_bad_input_exit_2(tmp_path, content, args, message, cli):
    src = tmp_path / "in.csv"
    src.write_text(content)
    out = tmp_path / "out.json"
    r = cli("solve", str(src), "-o", str(out), *args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], r.stderr
    assert "Traceback" not in r.stderr
    assert not out.exists()


def test_missing_file_exit_2(tmp_path):
    r = run("solve", str(tmp_path / "nope.csv"))
    assert r.returncode == 2 and r.stderr.startswith("error: ") and "no such file" in r.stderr


def test_non_convergence_exit_3_leaves_no_file(csv_file, tmp_path):
    path, _ = csv_file
    out = tmp_path / "never.json"
    r = run("solve", str(path), "--maxiter", "1", "-o", str(out))
    assert r.returncode == 3
    assert "after 1 iterations" in r.stderr and "residual" in r.stderr and "Traceback" not in r.stderr
    assert not out.exists()


def test_usage_error_is_one_line():
    r = run("solve")
    assert r.returncode == 2 and r.stderr.startswith("error: ") and len(r.stderr.strip().splitlines()) == 1


def test_solve_verbose_prints_every_newton_residual(csv_file, cli):
    path, _ = csv_file
    r = cli("solve", str(path), "--verbose")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("iteration ")]
    printed = [float(ln.rsplit(" ", 1)[1]) for ln in lines]
    assert len(printed) == len(d["residual_history"])
    assert np.allclose(printed, d["residual_history"], rtol=1e-3)  # printed to 4 digits
    assert cli("solve", str(path)).stderr == ""  # quiet without it (a fast solve shows no progress)


def test_solve_backends_agree(csv_file, cli):
    path, _ = csv_file
    out = {}
    for b in ("auto", "numpy", "c"):
        r = cli("solve", str(path), "--backend", b)
        assert r.returncode == 0, r.stderr
        out[b] = json.loads(r.stdout)
    for b in ("numpy", "c"):
        assert np.allclose(out[b]["rho"], out["auto"]["rho"], rtol=1e-11)
        assert np.allclose(out[b]["theta"], out["auto"]["theta"], rtol=0, atol=1e-11)
    r = cli("solve", str(path), "--backend", "fortran")
    assert r.returncode == 2 and "invalid choice" in r.stderr and "Traceback" not in r.stderr


def test_solve_monitor_shows_progress_only_after_a_second():
    import io

    from symspiral.cli.solve import SolveMonitor

    t = [0.0]
    buf = io.StringIO()
    mon = SolveMonitor(stream=buf, clock=lambda: t[0], delay=1.0)
    for it, tt in enumerate([0.1, 0.5, 0.9]):
        t[0] = tt
        mon(it, None, 10.0 ** -it)
    assert buf.getvalue() == ""
    for it, tt in enumerate([1.2, 1.5, 2.3, 2.4], start=3):
        t[0] = tt
        mon(it, None, 10.0 ** -it)
    lines = buf.getvalue().splitlines()  # not a terminal: one line per second at most
    assert [ln.split(",")[0] for ln in lines] == ["solving: iteration 3", "solving: iteration 5"]
    mon.close()


def test_declared_family_on_the_command_line(csv_file, tmp_path, cli):
    """--radius-profile solves with a declared family; the file records it, verify and export rebuild it."""
    path, pts = csv_file
    out = tmp_path / "q.json"
    r = cli("solve", str(path), "--radius-profile", "a + (b - a)*t**2", "-o", str(out))
    assert r.returncode == 0, r.stderr
    d = json.loads(out.read_text())
    assert d["converged"] and d["segments"][0]["profile"] == "a + t**2*(-a + b)"
    assert d["segments"][0]["family"].startswith("profile-") and d["segments"][0]["end_values"] == "radius"
    r = cli("verify", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    r = cli("export", str(out), "-o", str(tmp_path / "q.svg"))
    assert r.returncode == 0, r.stderr
    # the log spiral declared by its curvature, fitting points sampled from a log spiral
    r = cli("fit", str(path), "--tol", "1e-4", "--curvature-profile", "a*b/(b + (a - b)*t)", "-q")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["segments"][0]["end_values"] == "curvature"
    r = cli("codegen", "--radius-profile", "a + (b - a)*t**2", "-o", str(tmp_path / "c"))
    assert r.returncode == 0, r.stderr
    assert sorted(p.rsplit(".", 1)[-1] for p in r.stdout.split()) == ["c", "h"]


@pytest.mark.parametrize("args, message", [
    (("--curvature-profile", "__import__('os').system('true')"), "profile .* is refused"),
    (("--radius-profile", "a + c*t"), "names 'c'"),
    (("--radius-profile", "a + t", "--kind", "clothoid"), "keep one"),
])
def test_refused_command_line_profiles(csv_file, args, message, cli):
    import re

    path, _ = csv_file
    r = cli("solve", str(path), *args)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert re.search(message, r.stderr), r.stderr
    r = cli("codegen", *args[:2], "-o", str(path.parent))
    if "--kind" not in args:
        assert r.returncode == 2 and "Traceback" not in r.stderr and re.search(message, r.stderr)
