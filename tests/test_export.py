"""Rational / polynomial cubic approximation and the SVG, DXF, JSON exports (CLI included)."""

import json
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import symspiral as ss
from symspiral.numeric.projection import project, spline_evaluator
from symspiral.cli import main
from symspiral.export import to_dxf, to_json, to_svg
from symspiral.export.rational import RationalCubic, cubic_approximation, rational_approximation

from _spiral_builders import build

ezdxf = pytest.importorskip("ezdxf")


def distance_to(curve, pts, guess, lo, hi):
    return project(spline_evaluator(curve), pts, guess, lo, hi)[1]


def check_pieces(sp, approx, tol, num=200):
    """Independent dense check: Bézier points projected onto the spline."""
    worst = 0.0
    for p in approx.pieces:
        t = np.linspace(0, 1, num)
        q = p.evaluate(t)
        d = distance_to(sp, q, p.s0 + t * (p.s1 - p.s0), 0.0, sp.length)
        worst = max(worst, d.max())
    assert worst <= 1.02 * tol
    return worst


SPIRALS = {
    # radii at the knots, span lengths: from a circle to fast spirals, both turning directions
    "circle": ([2.0, 2.0, 2.0], [3.0, 4.0]),
    "near-circle-1e-13": ([2.0, 2.0 + 1e-13, 2.0 + 2e-13], [3.0, 4.0]),
    "near-circle-1e-8": ([2.0, 2.0 + 1e-8, 2.0 + 3e-8], [3.0, 4.0]),
    "slow": ([1.0, 1.1, 1.25], [2.0, 2.0]),
    "fast": ([0.2, 2.0, 6.0], [2.0, 3.0]),
    "shrinking": ([5.0, 1.0, 0.3], [4.0, 1.5]),
    "right-turn": ([-1.0, -1.6, -1.2], [2.5, 2.0]),
    "g1-knot": ([1.0, 1.5, 0.8, 1.2], [2.0, 2.0]),
}


@pytest.mark.parametrize("name", list(SPIRALS))
@pytest.mark.parametrize("rational", [True, False], ids=["rational", "polynomial"])
def test_cubics_within_tolerance_on_a_range_of_spirals(name, rational):
    rho, ds = SPIRALS[name]
    mult = (1, 2, 1) if name == "g1-knot" else None
    sp = build(rho, ds, mult)
    for tol in (1e-5, 1e-9):
        a = (rational_approximation if rational else cubic_approximation)(sp, tol)
        assert a.max_deviation <= tol
        check_pieces(sp, a, tol)
        assert np.allclose(a.control_points[0], sp.points[0]) and np.allclose(a.control_points[-1], sp.points[-1])
        assert set(a.joins) <= ({"G2", "G1"})
        if name == "g1-knot":
            assert "G1" in a.joins
        assert np.isfinite(a.max_radius_deviation)
    if rational and name.startswith(("circle", "near-circle")):
        assert a.max_deviation < 1e-11 and a.max_radius_deviation_rel < 1e-9  # circle weights: exact


def test_tighter_tolerance_more_pieces_smaller_error():
    sp = ss.interpolate(np.loadtxt("examples/spiral.csv", delimiter=",", skiprows=1))
    a, b = rational_approximation(sp, 1e-4), rational_approximation(sp, 1e-8)
    assert len(b.pieces) > len(a.pieces) and b.max_deviation < a.max_deviation
    assert b.max_radius_deviation < a.max_radius_deviation
    # rational beats polynomial cubics at the same tolerance
    assert len(b.pieces) <= len(cubic_approximation(sp, 1e-8).pieces)


def test_associated_curves_export(tmp_path):
    # the cubic's end tangents: their spline has a radius maximum, so its evolute a cusp (the default,
    # not-a-knot, gives these samples' log spiral back, whose evolute is a log spiral without one)
    sp = ss.interpolate(np.loadtxt("examples/spiral.csv", delimiter=",", skiprows=1), end_tangents="cubic")
    ev = sp.evolute()
    a = rational_approximation(ev, 1e-7)
    assert a.max_deviation <= 1e-7 and a.joins.count("cusp") == 1  # the evolute's cusp is kept
    off = sp.offset(-0.5)
    b = rational_approximation(off, 1e-7)
    assert b.max_deviation <= 1e-7
    for p in b.pieces:  # independent of the fit: points of each Bézier piece projected onto the exact offset
        _, d = off.project(p.evaluate(np.linspace(0, 1, 50)))
        assert d.max() <= 1.02e-7


def test_bezier_derivatives_against_differences():
    p = RationalCubic(np.array([[0, 0], [1, 0.2], [2, 1.5], [2.5, 3.0]]), np.array([1, 0.7, 1.3, 1]), 0, 1, 0)
    t = np.linspace(0.05, 0.95, 7)
    h = 1e-6
    C, d1, d2 = p.derivatives(t)
    assert np.allclose(d1, (p.evaluate(t + h) - p.evaluate(t - h)) / (2 * h), atol=1e-7)
    assert np.allclose(d2, (p.evaluate(t + 1e-4) - 2 * C + p.evaluate(t - 1e-4)) / 1e-8, atol=1e-4)


# ------------------------------------------------------------------ files
@pytest.fixture(scope="module")
def spline():
    return ss.interpolate(np.loadtxt("examples/spiral.csv", delimiter=",", skiprows=1))


def test_dxf_read_back_by_ezdxf_within_tolerance(spline, tmp_path):
    tol = 1e-7
    text, approx = to_dxf(spline, tol)
    path = tmp_path / "s.dxf"
    path.write_text(text)
    doc = ezdxf.readfile(str(path))
    ents = list(doc.modelspace().query("SPLINE"))
    assert len(ents) == 1
    bs = ents[0].construction_tool()
    assert bs.is_rational and bs.degree == 3 and bs.count == 3 * len(approx.pieces) + 1
    t = np.linspace(0, bs.max_t, 6001)
    pts = np.array([tuple(v)[:2] for v in bs.points(t)])
    assert np.allclose(pts[[0, -1]], spline.points[[0, -1]], atol=1e-12)
    d = distance_to(spline, pts, t, 0.0, spline.length)  # knot values are the spline's arclengths
    assert d.max() <= tol


def _svg_cubics(text):
    root = ET.fromstring(text)
    d = root.find(".//{http://www.w3.org/2000/svg}path").get("d")
    nums = [float(x) for x in re.findall(r"-?\d+\.?\d*(?:e-?\d+)?", d)]
    assert d.startswith("M ") and d.count("C") == (len(nums) - 2) // 6
    start = np.array(nums[:2])
    out = []
    for j in range(2, len(nums), 6):
        c = np.array(nums[j : j + 6]).reshape(3, 2)
        out.append(np.vstack([start, c]))
        start = c[-1]
    return out


def test_svg_cubics_within_tolerance(spline):
    tol = 1e-6
    text, approx = to_svg(spline, tol)
    cubics = _svg_cubics(text)
    assert len(cubics) == len(approx.pieces)
    t = np.linspace(0, 1, 101)[:, None]
    for cp, p in zip(cubics, approx.pieces):
        B = ((1 - t) ** 3 * cp[0] + 3 * (1 - t) ** 2 * t * cp[1] + 3 * (1 - t) * t**2 * cp[2] + t**3 * cp[3])
        d = distance_to(spline, B, p.s0 + t[:, 0] * (p.s1 - p.s0), 0.0, spline.length)
        assert d.max() <= tol


def test_json_export_is_the_spline(spline):
    back = ss.Spline.from_json(to_json(spline))
    assert np.array_equal(back.rho, spline.rho) and np.array_equal(back.theta, spline.theta)


# ------------------------------------------------------------------ CLI
@pytest.fixture
def spline_file(tmp_path, spline):
    path = tmp_path / "sp.json"
    spline.to_json(path)
    return path


@pytest.mark.parametrize("fmt", ["svg", "dxf", "json"])
def test_cli_export_formats(spline_file, tmp_path, fmt, capsys):
    out = tmp_path / f"o.{fmt}"
    assert main(["export", str(spline_file), "--format", fmt, "--tol", "1e-6", "-o", str(out), "--report"]) == 0
    text = out.read_text()
    if fmt == "svg":
        ET.fromstring(text)
    elif fmt == "dxf":
        assert len(list(ezdxf.readfile(str(out)).modelspace().query("SPLINE"))) == 1
    else:
        assert json.loads(text)["format"] == "symspiral.spline/1"
    err = capsys.readouterr().err
    assert (fmt == "json" and err == "") or "max deviation" in err


@pytest.mark.parametrize(
    "content, args, message",
    [
        (None, [], "cannot read"),
        ("not json", [], "not valid JSON"),
        ('{"format": "other"}', [], "not a symspiral spline"),
        ('{"format": "symspiral.spline/1", "points": [[0, 0], [1, 0]], "rho": [1], "ds": [1], "theta": [0, 1],'
         ' "multiplicity": [1, 1]}', [], '"rho" needs sum(multiplicity) = 2 values'),
        (None, ["--tol", "-1"], "--tol"),
        (None, ["--format", "png"], "invalid choice"),
    ],
)
def test_cli_export_bad_input(tmp_path, spline_file, capsys, content, args, message):
    src = spline_file if content is None and args else tmp_path / "missing.json"
    if content is not None:
        src = tmp_path / "bad.json"
        src.write_text(content)
    out = tmp_path / "o.svg"
    assert run_main(["export", str(src), *args, "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and message in err[0]
    assert not out.exists()


def run_main(argv):
    try:
        return main(argv)
    except SystemExit as exc:  # argparse usage errors
        return exc.code


def test_cli_export_end_to_end_subprocess(tmp_path, spline_file):
    sj, dx = spline_file, tmp_path / "s.dxf"
    r = subprocess.run([sys.executable, "-m", "symspiral", "export", str(sj), "--format", "dxf", "--tol", "1e-6",
                        "-o", str(dx)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert dx.exists() and r.stderr == ""
    r = subprocess.run([sys.executable, "-m", "symspiral", "export", str(tmp_path / "nope.json")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and r.stderr.startswith("error:") and "Traceback" not in r.stderr
