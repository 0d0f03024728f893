"""OpenDRIVE export and import: exact clothoid spans, clothoid chains within their computed bound,
files written by scenariogeneration and by hand, and the bad-input list."""

import math
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import symspiral as ss
from symspiral.errors import InputError
from symspiral.export.opendrive import read_opendrive, to_opendrive

PTS = np.array([[0.0, 0.0], [40.0, 10.0], [80.0, 30.0], [100.0, 60.0], [105.0, 100.0]])


def geometries(text):
    """(s, x, y, hdg, length, kind, attrs) of every <geometry>, parsed by ElementTree (not our reader)."""
    root = ET.fromstring(text)
    out = []
    for g in root.iter("geometry"):
        (child,) = list(g)
        out.append((g.get("s"), g.get("x"), g.get("y"), g.get("hdg"), g.get("length"), child.tag, dict(child.attrib)))
    return root, out


def element_ends(geoms):
    """End point and heading of every element, by pyclothoids (an independent Fresnel evaluation)."""
    pyclothoids = pytest.importorskip("pyclothoids")
    ends = []
    for _, x, y, h, L, kind, a in geoms:
        x, y, h, L = float(x), float(y), float(h), float(L)
        if kind == "line":
            k0 = k1 = 0.0
        elif kind == "arc":
            k0 = k1 = float(a["curvature"])
        else:
            k0, k1 = float(a["curvStart"]), float(a["curvEnd"])
        c = pyclothoids.Clothoid.StandardParams(x, y, h, k0, (k1 - k0) / L, L)
        ends.append((c.XEnd, c.YEnd, c.ThetaEnd))
    return ends


def check_structure(text, report):
    """s cumulative, road length the sum, elements meeting within 1e-9 m and 1e-12 rad, G2 spirals."""
    root, g = geometries(text)
    s = 0.0
    for row in g:
        assert float(row[0]) == s  # the running sum, exactly
        s = s + float(row[4])
    road = root.find("road")
    assert float(road.get("length")) == s == report.length
    assert road.get("junction") == "-1" and root.find("header") is not None
    ends = element_ends(g)
    for (ex, ey, eh), nxt in zip(ends[:-1], g[1:]):
        assert math.hypot(ex - float(nxt[1]), ey - float(nxt[2])) <= 1e-9
        assert abs(eh - float(nxt[3])) <= 1e-12
    return g, ends


@pytest.mark.parametrize("closed", [False, True])
def test_clothoid_spline_is_written_exactly_and_read_back_exactly(tmp_path, closed):
    a = np.linspace(0, 2 * np.pi, 6)[:-1]
    pts = np.c_[80 * np.cos(a), 50 * np.sin(a)] if closed else PTS
    sp = ss.interpolate(pts, kind="clothoid", closed=closed)
    text, rep = to_opendrive(sp)
    g, ends = check_structure(text, rep)
    assert [row[5] for row in g] == ["spiral"] * sp.n_spans and rep.chains == ()
    # curvEnd of one element is the next one's curvStart: the same double, printed the same
    for a, b in zip(g[:-1], g[1:]):
        assert a[6]["curvEnd"] == b[6]["curvStart"]
    # the file's numbers are the spline's doubles
    k0, k1 = sp.kappa[:-1], sp.kappa[1:]
    for i, row in enumerate(g):
        assert (float(row[1]), float(row[2]), float(row[3]), float(row[4])) == (
            sp.points[i, 0], sp.points[i, 1], sp.theta[i], sp.ds[i])
        assert (float(row[6]["curvStart"]), float(row[6]["curvEnd"])) == (k0[i], k1[i])
    # the last end (pyclothoids) is the spline's last point
    assert math.hypot(ends[-1][0] - sp.points[-1, 0], ends[-1][1] - sp.points[-1, 1]) <= 1e-9
    path = tmp_path / "road.xodr"
    path.write_text(text)
    back = read_opendrive(path)["1"]
    assert np.array_equal(back.points[:-1], sp.points[:-1]) and np.array_equal(back.ds, sp.ds)
    assert np.array_equal(back.kappa, sp.kappa) and np.array_equal(back.theta[:-1], sp.theta[:-1])
    assert back.multiplicity == sp.multiplicity
    assert np.allclose(back.points[-1], sp.points[-1], atol=1e-12 * 100, rtol=0)  # evaluated: to rounding
    assert abs(back.theta[-1] - sp.theta[-1]) <= 1e-13
    s = np.linspace(0, sp.length, 2001)
    assert np.max(np.hypot(*(back.position(s) - sp.position(s)).T)) <= 1e-11


def test_lines_arcs_and_spirals_round_trip_through_a_hand_written_file(tmp_path):
    pyclothoids = pytest.importorskip("pyclothoids")
    x1, y1 = 10 + 30 * math.cos(0.25), -5 + 30 * math.sin(0.25)  # the line's end
    # the other elements' starts from pyclothoids, so the file is consistent to rounding
    c = pyclothoids.Clothoid.StandardParams(x1, y1, 0.25, 0.0, 0.025 / 40, 40.0)
    arc = pyclothoids.Clothoid.StandardParams(c.XEnd, c.YEnd, c.ThetaEnd, 0.025, 0.0, 60.0)
    text = f"""<?xml version="1.0" encoding="UTF-8"?>
<OpenDRIVE>
  <header revMajor="1" revMinor="6"/>
  <road length="155.0" id="7" junction="-1">
    <planView>
      <geometry s="0.0" x="10.0" y="-5.0" hdg="0.25" length="30.0"><line/></geometry>
      <geometry s="30.0" x="{x1!r}" y="{y1!r}" hdg="0.25" length="40.0">
        <spiral curvStart="0.0" curvEnd="0.025"/></geometry>
      <geometry s="70.0" x="{c.XEnd!r}" y="{c.YEnd!r}" hdg="{c.ThetaEnd!r}" length="60.0">
        <arc curvature="0.025"/></geometry>
      <geometry s="130.0" x="{arc.XEnd!r}" y="{arc.YEnd!r}" hdg="{arc.ThetaEnd!r}" length="25.0">
        <spiral curvStart="0.025" curvEnd="-0.01"/></geometry>
    </planView>
  </road>
</OpenDRIVE>
"""
    path = tmp_path / "hand.xodr"
    path.write_text(text)
    sp = read_opendrive(path)["7"]
    assert sp.n_spans == 4 and sp.lines == (0,) and sp.multiplicity == (1, 1, 1, 1, 1)
    assert list(sp.kappa) == [0.0, 0.0, 0.025, 0.025, -0.01]
    # the spline's curvature profile is the file's: linear on spirals, constant on the arc
    s = np.array([15.0, 50.0, 100.0, 142.5])
    assert np.allclose(sp.curvature(s), [0.0, 0.0125, 0.025, 0.0075], rtol=0, atol=1e-15)
    out, rep = to_opendrive(sp, name="hand", road_id="7")
    assert [r[5] for r in geometries(out)[1]] == ["line", "spiral", "arc", "spiral"]
    a, b = geometries(text)[1], geometries(out)[1]
    for ra, rb in zip(a, b):  # xodr -> spline -> xodr: the same doubles
        assert [float(v) for v in ra[1:5]] == [float(v) for v in rb[1:5]]
        assert {k: float(v) for k, v in ra[6].items()} == {k: float(v) for k, v in rb[6].items()}
    end = sp.position(np.array([sp.length]))[0]
    last = pyclothoids.Clothoid.StandardParams(arc.XEnd, arc.YEnd, arc.ThetaEnd, 0.025, -0.035 / 25, 25.0)
    assert math.hypot(end[0] - last.XEnd, end[1] - last.YEnd) <= 1e-9


@pytest.mark.parametrize("kind", ["logspiral", "lac:0.5", "lac:2"])
def test_other_families_become_clothoid_chains_within_their_bound(kind, tmp_path):
    sp = ss.interpolate(PTS, kind=kind)
    tol = 1e-6 * sp.length
    text, rep = to_opendrive(sp)
    assert rep.tol == tol and len(rep.chains) == sp.n_spans
    g, _ = check_structure(text, rep)
    assert all(row[5] == "spiral" for row in g)
    for a, b in zip(g[:-1], g[1:]):  # G2 along the whole chain and across the data points
        assert a[6]["curvEnd"] == b[6]["curvStart"]
    assert 0 < rep.max_bound <= tol
    # dense check of the bound: the chain, read back, against the exact spline (global nearest points)
    p = tmp_path / "r.xodr"
    p.write_text(text)
    back = read_opendrive(p)["1"]
    assert abs(back.length - sp.length) <= 1e-9 * sp.length  # the chain's lengths are the exact arclengths
    s = np.linspace(0, back.length, 3001)
    _, d1 = sp.project(back.position(s))  # global nearest points, both ways
    _, d2 = back.project(sp.position(np.linspace(0, sp.length, 3001)))
    assert max(d1.max(), d2.max()) <= rep.max_bound
    # at equal arclength, densely (the bound is stated for that correspondence)
    s = np.linspace(0, back.length, 200001)
    dense = np.max(np.hypot(*(back.position(s) - sp.position(np.minimum(s, sp.length))).T))
    assert dense <= rep.max_bound
    # and the bound is not vacuous: within a factor 10 of what dense sampling finds
    assert rep.max_bound <= 10 * dense
    # the chain's knots are the data points, to rounding
    ks = np.cumsum(np.r_[0.0, sp.ds])
    assert np.max(np.hypot(*(back.position(ks[1:-1]) - sp.points[1:-1]).T)) <= 1e-9


def test_tighter_tolerance_more_pieces_and_the_bound_follows():
    sp = ss.interpolate(PTS, kind="logspiral")
    _, r1 = to_opendrive(sp, tol=1e-3)
    _, r2 = to_opendrive(sp, tol=1e-7)
    assert r1.max_bound <= 1e-3 and r2.max_bound <= 1e-7
    assert sum(c["pieces"] for c in r2.chains) > sum(c["pieces"] for c in r1.chains)


def test_mixed_spline_lines_and_a_g1_knot(tmp_path):
    pts = np.array([[0.0, 0.0], [30.0, 0.0], [60.0, 0.0], [90.0, 20.0], [110.0, 50.0]])
    sp = ss.interpolate(pts)  # collinear start: a straight span, clothoid beside it, log spirals later
    text, rep = to_opendrive(sp)
    g, _ = check_structure(text, rep)
    assert "line" in [r[5] for r in g]
    # a G1 knot: the curvature jumps, so curvEnd != the next curvStart there, and reading gives a double knot
    g1 = ss.interpolate(PTS, kind="clothoid", multiplicity=[1, 1, 2, 1, 1])
    text, rep = to_opendrive(g1)
    g, _ = check_structure(text, rep)
    assert g[1][6]["curvEnd"] != g[2][6]["curvStart"]
    p = tmp_path / "g1.xodr"
    p.write_text(text)
    back = read_opendrive(p)["1"]
    assert back.multiplicity == (1, 1, 2, 1, 1) and np.array_equal(back.kappa, g1.kappa)


def test_scenariogeneration_files_are_read_exactly(tmp_path):
    xodr = pytest.importorskip("scenariogeneration.xodr")
    geoms = [xodr.Line(50), xodr.Spiral(0.0, 0.02, 40), xodr.Arc(0.02, 30), xodr.Spiral(0.02, -0.01, 60), xodr.Line(20)]
    road = xodr.create_road(geoms, id=1, left_lanes=1, right_lanes=1)
    odr = xodr.OpenDrive("sg")
    odr.add_road(road)
    odr.adjust_roads_and_lanes()
    path = tmp_path / "sg.xodr"
    odr.write_xml(str(path))
    sp = read_opendrive(path)["1"]
    assert sp.n_spans == 5 and sp.lines == (0, 4)
    assert list(sp.ds) == [50.0, 40.0, 30.0, 60.0, 20.0]
    # the knots where scenariogeneration (pyclothoids) put each element, and its end point and heading
    _, g = geometries(path.read_text())
    for i, row in enumerate(g):
        assert (sp.points[i, 0], sp.points[i, 1]) == (float(row[1]), float(row[2]))
    pv = road.planview
    assert math.hypot(sp.points[-1, 0] - pv.present_x, sp.points[-1, 1] - pv.present_y) <= 1e-9
    assert abs(sp.theta[-1] - pv.present_h) <= 1e-12
    # curvature linear along each spiral: the file's values at the ends
    assert np.allclose(sp.curvature(np.array([70.0, 105.0, 150.0])), [0.01, 0.02, 0.005], atol=1e-15, rtol=0)
    # and our writer's file is one scenariogeneration's geometry agrees with: same elements back
    text, _ = to_opendrive(sp)
    _, g2 = geometries(text)
    assert [r[5] for r in g2] == [r[5] for r in g]


# ------------------------------------------------------------------------------------ bad input
BAD = {
    "not xml": ("<OpenDRIVE>\n<road id='1'>\n<planView>\n</road>", r"line 4.*not well-formed"),
    "no planView": ("<OpenDRIVE>\n  <header/>\n  <road id='1' length='1'>\n  </road>\n</OpenDRIVE>",
                    r"line 3: road '1' has no <planView>"),
    "negative length": ("<OpenDRIVE>\n<road id='1'>\n<planView>\n"
                        "<geometry s='0' x='0' y='0' hdg='0' length='-3'><line/></geometry>\n"
                        "</planView></road></OpenDRIVE>", r"line 4: .*length=\"-3\"> is negative"),
    "paramPoly3": ("<OpenDRIVE>\n<road id='1'>\n<planView>\n<geometry s='0' x='0' y='0' hdg='0' length='3'>\n"
                   "<paramPoly3 aU='0' bU='1' cU='0' dU='0' aV='0' bV='0' cV='0' dV='0'/>\n</geometry>\n"
                   "</planView></road></OpenDRIVE>", r"line 5: <paramPoly3> .*only <line>, <arc> and <spiral>"),
    "poly3": ("<OpenDRIVE>\n<road id='1'>\n<planView>\n<geometry s='0' x='0' y='0' hdg='0' length='3'>\n"
              "<poly3 a='0' b='0' c='0' d='0'/>\n</geometry>\n</planView></road></OpenDRIVE>", r"line 5: <poly3>"),
    "not a number": ("<OpenDRIVE>\n<road id='1'>\n<planView>\n"
                     "<geometry s='0' x='0' y='nan' hdg='0' length='3'><line/></geometry>\n"
                     "</planView></road></OpenDRIVE>", r"line 4: .*y=\"nan\"> is not a finite number"),
    "gap": ("<OpenDRIVE>\n<road id='1'>\n<planView>\n"
            "<geometry s='0' x='0' y='0' hdg='0' length='3'><line/></geometry>\n"
            "<geometry s='3' x='3.5' y='0' hdg='0' length='3'><line/></geometry>\n"
            "</planView></road></OpenDRIVE>", r"line 5: .*starts 0.5 m from where the one on line 4 ends"),
    "entity expansion": ('<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;">]>\n'
                         "<OpenDRIVE>&b;</OpenDRIVE>", r"line 2: a <!DOCTYPE> declaration is not allowed"),
    "external entity": ('<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n'
                        "<OpenDRIVE>&x;</OpenDRIVE>", r"<!DOCTYPE> declaration is not allowed"),
    "no road": ("<OpenDRIVE>\n<header/>\n</OpenDRIVE>", r"line 1: the file holds no <road>"),
    "wrong root": ("<svg/>", r"root element is <svg>"),
    "two children": ("<OpenDRIVE>\n<road id='1'>\n<planView>\n"
                     "<geometry s='0' x='0' y='0' hdg='0' length='3'><line/><arc curvature='1'/></geometry>\n"
                     "</planView></road></OpenDRIVE>", r"line 4: a <geometry> needs exactly one"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_files_get_a_clear_error_with_the_line(tmp_path, case):
    text, pattern = BAD[case]
    p = tmp_path / "bad.xodr"
    p.write_text(text)
    with pytest.raises(InputError, match=pattern):
        read_opendrive(p)


def test_heading_jump_is_a_corner_on_reading_and_refused_on_writing(tmp_path):
    p = tmp_path / "corner.xodr"
    p.write_text("<OpenDRIVE>\n<road id='1'>\n<planView>\n"
                 "<geometry s='0' x='0' y='0' hdg='0' length='3'><line/></geometry>\n"
                 "<geometry s='3' x='3' y='0' hdg='0.5' length='3'><arc curvature='0.1'/></geometry>\n"
                 "</planView></road></OpenDRIVE>")
    sp = read_opendrive(p)["1"]
    assert sp.corners == (1,) and sp.multiplicity == (1, 2, 1)
    assert sp.tangent_angle(np.array([4.5]))[0] == pytest.approx(0.5 + 0.15, abs=1e-15)
    with pytest.raises(InputError, match="heading jumps at point"):
        to_opendrive(sp)


def test_cli_xodr_with_report(tmp_path, cli):
    # through the command's main in this process (conftest's cli: exit code, output and error as a
    # `python -m symspiral` run reports them)
    sp = ss.interpolate(PTS, kind="logspiral")
    src = tmp_path / "sp.json"
    sp.to_json(src)
    out = tmp_path / "road.xodr"
    r = cli("export", str(src), "--format", "xodr", "-o", str(out), "--report")
    assert r.returncode == 0, r.stderr
    m = re.search(r"deviation bound (\S+) m \(tol (\S+) m\)", r.stderr)
    assert m and float(m.group(1)) <= float(m.group(2)) == pytest.approx(1e-6 * sp.length, rel=1e-2)
    assert read_opendrive(out)["1"].length == pytest.approx(sp.length, rel=1e-12)
    r = cli("export", str(src), "--format", "xodr", "--tol", "1e-7", "--report")
    assert r.returncode == 0 and "<OpenDRIVE>" in r.stdout
    assert float(re.search(r"deviation bound (\S+) m", r.stderr).group(1)) <= 1e-7
