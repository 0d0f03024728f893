"""A new user's first hour: every case gets a right answer or one clear line in the terms typed."""

import os
import signal
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

import symspiral as ss
from symspiral.errors import InputError, LoopWarning


def run(*args, stdin=None, cwd=None, timeout=300):
    """``python -m symspiral ARGS`` in its own process (the tests that need one; the others take conftest's
    in-process ``cli``, which reports the same exit code, output and error)."""
    return subprocess.run([sys.executable, "-m", "symspiral", *args], input=stdin, capture_output=True, text=True,
                          timeout=timeout, cwd=cwd)


def write_csv(path, pts):
    path.write_text("".join(f"{float(x)!r},{float(y)!r}\n" for x, y in pts))
    return str(path)


def circle_points(m=10):
    t = np.linspace(0.0, 2.0, m)
    return np.c_[np.cos(t), np.sin(t)]


def ellipse_points(m=10):
    t = np.linspace(0.0, 3.0, m)
    return np.c_[6 * np.cos(t), np.sin(t)]


# ---------------------------------------------------------------- the CLI speaks in flags
def test_cli_messages_name_flags_not_keywords(tmp_path, cli):
    path = write_csv(tmp_path / "c.csv", circle_points())
    r = cli("fit", path, "--tol", "1e-3", "--max-spans", "1", "-q")
    assert r.returncode == 2
    assert "--end-tangents A0,A1" in r.stderr and "--max-spans" in r.stderr, r.stderr
    assert "end_tangents" not in r.stderr and "max_spans" not in r.stderr
    r = cli("fit", path, "--tol", "0", "-q")
    assert r.returncode == 2
    assert "--tol" in r.stderr and "tol =" not in r.stderr and "tol=" not in r.stderr, r.stderr


def test_api_messages_keep_keywords():
    with pytest.raises(InputError, match=r"end_tangents=\(a0, a1\)"):
        ss.fit(circle_points(), 1e-3, max_spans=1)


# ---------------------------------------------------------------- overflow and false messages
def test_huge_coordinate_is_named_not_an_internal_error(tmp_path, cli):
    r = cli("solve", write_csv(tmp_path / "big.csv", [(0, 0), (1e308, 1), (2, 0)]))
    assert r.returncode == 2 and "internal error" not in r.stderr
    assert "point 1" in r.stderr and "scale the data down" in r.stderr, r.stderr
    for kind in ("auto", "clothoid"):
        with pytest.raises(InputError, match="point 1 has a coordinate"):
            ss.interpolate([(0, 0), (1e308, 1), (2, 0)], kind=kind)


def test_fit_with_a_huge_tol_is_met(tmp_path, cli):
    pts = circle_points()
    r = cli("fit", write_csv(tmp_path / "c.csv", pts), "--tol", "1e300", "-q")
    assert r.returncode == 0, r.stderr
    sp = ss.Spline.from_json(r.stdout)
    assert np.all(sp.project(pts)[1] <= 1e300)


def test_distinct_points_far_from_the_rest_are_not_called_coincident():
    with pytest.raises(InputError) as info:
        ss.interpolate([(0, 0), (1, 0.5), (2, 0.2), (1e20, 0)])
    msg = str(info.value)
    assert "coincide" not in msg and "point 3" in msg and "mistyped" in msg, msg
    with pytest.raises(InputError, match="coincide"):  # a true duplicate still is
        ss.interpolate([(0, 0), (1, 0.5), (1, 0.5), (2, 0.2)])


def test_turning_back_by_180_degrees_is_warned():
    for kind in ("auto", "clothoid"):
        with pytest.warns(LoopWarning, match="turn back by 180 degrees at point 1"):
            ss.interpolate([(0, 0), (1, 0), (0, 0), (1, 0)], kind=kind)
    with warnings.catch_warnings():
        warnings.simplefilter("error", LoopWarning)
        ss.interpolate([(0, 0), (1, 0.3), (2, 0.1), (3, 0.5)])  # no reversal, no warning


def test_fit_on_few_exact_points_interpolates_them():
    # sparse exact points with a tol finer than any fewer-span curve meets: the interpolant (issue 29),
    # not a complaint about noise
    pts = ellipse_points()
    res = ss.fit(pts, 1e-6)
    assert res.max_distance <= 1e-6
    sp = ss.interpolate(pts)
    assert len(res.spline.ds) <= len(sp.ds)


# ---------------------------------------------------------------- no file left behind
def test_failed_run_leaves_no_plot(tmp_path, cli, monkeypatch):
    # the command's main in this process (the files a run leaves are the point, not the process)
    path = write_csv(tmp_path / "c.csv", circle_points())
    monkeypatch.chdir(tmp_path)
    r = cli("solve", path, "--plot", "x.png", "-o", "missing_folder/out.json")
    assert r.returncode == 2 and "missing_folder/out.json" in r.stderr
    assert sorted(os.listdir(tmp_path)) == ["c.csv"]
    r = cli("solve", path, "--plot", "x.png", "-o", "out.json")
    assert r.returncode == 0 and sorted(os.listdir(tmp_path)) == ["c.csv", "out.json", "x.png"]


def test_sigterm_removes_temporary_files(tmp_path):
    script = textwrap.dedent(f"""
        import os, signal
        from symspiral.files import Outputs, remove_on_sigterm
        remove_on_sigterm()
        with Outputs() as out:
            out.add({str(tmp_path / 'a.json')!r}, "x" * 1000)
            assert any(n.startswith(".tmp-") for n in os.listdir({str(tmp_path)!r}))
            os.kill(os.getpid(), signal.SIGTERM)
            raise AssertionError("not terminated")
    """)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)  # hang guard
    assert r.returncode == 128 + signal.SIGTERM, r.stderr
    assert os.listdir(tmp_path) == []


# ---------------------------------------------------------------- arclength arguments
@pytest.mark.parametrize("bad", ["1", True, float("nan"), 1e9, -5.0, [0.1, np.inf]])
def test_arclength_arguments_are_validated(bad):
    sp = ss.interpolate([(0, 0), (1, 0.3), (2, 0), (3, 0.4)])
    with pytest.raises(InputError, match="arclength"):
        sp.position(bad)


def test_arclength_at_the_ends_and_within_rounding_is_accepted():
    sp = ss.interpolate([(0, 0), (1, 0.3), (2, 0), (3, 0.4)])
    assert np.allclose(sp.position([0.0, sp.length * (1 + 1e-12)]), [[0, 0], [3, 0.4]])


# ---------------------------------------------------------------- project: the nearest point
def test_project_returns_the_nearest_point_against_dense_brute_force():
    # a fit of an ellipse arc whose first span bends tightly: points just outside its start lie beyond
    # the centre of curvature, where Newton's step alone runs to the span's start
    t = np.linspace(0, np.pi, 25)
    sp = ss.fit(np.c_[6 * np.cos(t), np.sin(t)], 1e-3).spline
    rng = np.random.default_rng(0)
    q = np.vstack([sp.points + rng.normal(scale=0.05, size=sp.points.shape),
                   sp.points[0] + rng.normal(scale=0.1, size=(200, 2)),
                   sp.points[-1] + rng.normal(scale=0.1, size=(200, 2))])
    s, d = sp.project(q)
    s_dense = np.linspace(0, sp.length, 400_001)
    P = sp.position(s_dense)
    # the nearest of the dense points to each query: a k-d tree's exact nearest neighbour, the same minimum
    # as the distances to all 400,001 points (without forming the 425 x 400,001 distances)
    from scipy.spatial import cKDTree

    brute = cKDTree(P).query(q)[0]
    assert np.all(d <= brute + 1e-12), np.max(d - brute)
    assert np.allclose(np.hypot(*(sp.position(s) - q).T), d, rtol=0, atol=1e-12)


# ---------------------------------------------------------------- files read strictly, alike
@pytest.fixture
def spline_file(tmp_path):
    pts = circle_points()
    sp = ss.interpolate(pts, end_tangents="free", tangents={0: 1.6, 9: 3.6})
    path = tmp_path / "t.json"
    path.write_text(sp.to_json())
    return path


@pytest.mark.parametrize("edit, what", [
    (lambda d: d["constraints"][0].update(cols=[999]), "out of range"),
    (lambda d: d["constraints"][0].update(kind="nonsense"), "unknown kind"),
    (lambda d: d.update(colour="red"), "unknown field 'colour'"),
])
def test_export_and_verify_read_spline_files_alike(spline_file, tmp_path, edit, what, cli):
    """(The command's ``main`` in this process: the test is about what the file reader says, not about
    the process; the one-line, no-traceback errors of a real process are tests/test_cli.py's.)"""
    import json

    d = json.loads(spline_file.read_text())
    edit(d)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(d))
    for cmd in (["export", str(bad)], ["verify", str(bad)]):
        r = cli(*cmd)
        assert r.returncode == 2 and what in r.stderr, (cmd, r.stderr)
    assert cli("export", str(spline_file)).returncode == 0


# ---------------------------------------------------------------- hostile input
@pytest.mark.parametrize("text", ["(1+1/10**20)**(10**300) - 1 + rho_0", "10**400 + rho_0", "exp(10**300) + rho_0",
                                  "(1+pi/10**20)**(10**30) + rho_0", "10**200*10**200 + rho_0"])
def test_hostile_expressions_are_bounded_before_evaluation(text):
    import time

    import sympy as sp

    from symspiral.core.expr import parse_expression

    t0 = time.process_time()
    with pytest.raises(InputError, match="too large|beyond the range"):
        parse_expression(text, {"rho_0": sp.Symbol("rho_0")})
    assert time.process_time() - t0 < 5.0  # refused from a bound, not after computing the number


def test_bounded_expressions_keep_their_exact_value():
    import sympy as sp

    from symspiral.core.expr import parse_expression

    r = sp.Symbol("rho_0")
    assert parse_expression("(3/2)**30 + rho_0", {"rho_0": r}) == sp.Rational(3, 2) ** 30 + r
    assert parse_expression("exp(2)*rho_0 - 10**300", {"rho_0": r}) == sp.exp(2) * r - sp.Integer(10) ** 300


def test_hostile_constraint_on_the_command_line_is_one_line(tmp_path, cli):
    path = write_csv(tmp_path / "c.csv", circle_points())
    for c in ("10**400 + rho_0", "exp(10**300) + rho_0"):
        r = cli("solve", path, "--end-tangents", "free", "--constraint", c)
        assert r.returncode == 2 and "internal error" not in r.stderr and "beyond the range" in r.stderr, r.stderr


def test_hostile_constraint_in_a_spline_file_is_refused_quickly(spline_file, tmp_path, cli):
    import json

    d = json.loads(spline_file.read_text())
    d["constraints"].append({"kind": "equation", "label": "x", "cols": [0], "params": [],
                             "expr": "(1+1/10**20)**(10**300) - 1 + rho_0"})
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(d))
    r = cli("verify", str(bad))
    assert r.returncode == 2 and "too large" in r.stderr, r.stderr


def test_reading_a_file_costs_memory_linear_in_its_size(tmp_path):
    import json
    import tracemalloc

    from symspiral.io import read_text
    from symspiral.validate import load_json

    path = tmp_path / "p.json"
    path.write_text(json.dumps({"points": np.random.default_rng(0).normal(size=(100_000, 2)).tolist()}))
    size = path.stat().st_size
    tracemalloc.start()
    try:
        load_json(read_text(str(path)))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    # the text (twice while decoded), its parse (Python lists of floats: about 3 bytes per byte of this
    # text); a buffer of the size limit (256 MiB) or an int64 per byte in the nesting check is far above
    assert peak < 12 * size, peak / size


def test_input_fifo_is_refused_not_waited_on(tmp_path):
    fifo = tmp_path / "pts.csv"
    os.mkfifo(fifo)
    r = run("solve", str(fifo))
    assert r.returncode == 2 and "FIFO" in r.stderr, r.stderr


def test_names_are_printed_escaped(tmp_path, cli):
    name = str(tmp_path / "a\x1b[31mred.csv")
    r = cli("solve", name)
    assert r.returncode == 2 and "\x1b" not in r.stderr and "\\x1b" in r.stderr, repr(r.stderr)
    r = cli("solve", write_csv(tmp_path / "c.csv", circle_points()), "-o", str(tmp_path / "no\x1bdir" / "o.json"))
    assert r.returncode == 2 and "\x1b" not in r.stderr, repr(r.stderr)


def test_keyword_phrases_become_flags():
    from symspiral.cli import _build_parser
    from symspiral.cli.terms import flag_names, in_flags

    flags = flag_names(_build_parser().commands["solve"])
    cases = {
        "pass end_tangents=(a0, a1) or use end_tangents='free'": "pass --end-tangents A0,A1 or use --end-tangents free",
        "make it point_types={1: 'corner', 2: 'g1'}": "make it --point-type 1=corner --point-type 2=g1",
        "with closed=True, lines=[2, 3]": "with --closed, --line 2 --line 3",
        "see symspiral.interpolate; tol must be positive": "see symspiral solve; --tol must be positive",
        "a span of this kind": "a span of this kind",  # plain English words stay
    }
    for message, said in cases.items():
        assert in_flags(message, flags) == said
