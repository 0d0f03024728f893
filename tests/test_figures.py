"""The paper figures: every script runs, and the papers' observations hold on the numbers behind them.

Each ``paper_figures/NAME.py`` is run once (in-process, as ``__main__``) into a temporary folder; the
``FigureResult`` of ``paper_figures/figures.py`` it makes is recorded and the assertions below read its ``data``.
"""

from __future__ import annotations

import json
import math
import pathlib
import runpy
import re
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCRIPTS = ROOT / "paper_figures"
COMMITTED = ROOT / "docs" / "figures"
sys.path.insert(0, str(SCRIPTS))  # the figures' code lives with the figure scripts, not in the package
pytestmark = pytest.mark.xdist_group("figures")  # one worker makes the figures once for all these tests

import figures  # noqa: E402
import make_all  # noqa: E402
EXPECTED_FILES = {
    "kuroda_fig2": ["kuroda_fig2.png", "kuroda_fig2.pdf"],
    "kuroda_fig3": ["kuroda_fig3.png", "kuroda_fig3.pdf"],
    "kuroda_fig4": ["kuroda_fig4.png", "kuroda_fig4.pdf"],
    "kuroda_fig5": ["kuroda_fig5.png", "kuroda_fig5.pdf"],
    "katayama_fig3": ["katayama_fig3.png", "katayama_fig3.pdf"],
    "katayama_table1": ["katayama_table1.md"],
    "timing": ["timing.md"],
    "ph_quintic_lcg": ["ph_quintic_lcg.png", "ph_quintic_lcg.pdf"],
}


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """Run every figure script once; name -> (FigureResult, output folder).

    The figures are kept open (``keep=True``) so that the tests can read their axes; closed at the end.
    """
    import matplotlib
    import matplotlib.pyplot as plt

    matplotlib.use("Agg")
    out = tmp_path_factory.mktemp("figures")
    got = {}
    originals = dict(figures.FIGURES)

    def recording(name):
        def run(*args, **kw):
            res = originals[name](*args, **dict(kw, keep=True))
            got[name] = res
            return res
        return run

    saved_argv = sys.argv
    try:
        for name in originals:
            figures.FIGURES[name] = recording(name)
            sys.argv = [str(SCRIPTS / f"{name}.py"), "--out", str(out)]
            with pytest.raises(SystemExit) as exc:
                runpy.run_path(str(SCRIPTS / f"{name}.py"), run_name="__main__")
            assert exc.value.code == 0, name
    finally:
        sys.argv = saved_argv
        figures.FIGURES.update(originals)
    yield got, out
    plt.close("all")


def test_every_script_runs_and_writes_its_files(made):
    got, out = made
    assert set(got) == set(EXPECTED_FILES)
    for name, files in EXPECTED_FILES.items():
        for f in files:
            path = out / f
            assert path.is_file() and path.stat().st_size > 500, f
    assert (out / "kuroda_fig2.png").read_bytes()[:4] == b"\x89PNG"
    assert (out / "kuroda_fig2.pdf").read_bytes()[:4] == b"%PDF"


def test_one_script_per_figure_and_thin():
    for name in EXPECTED_FILES:
        text = (SCRIPTS / f"{name}.py").read_text()
        assert f'script_main("{name}"' in text
        assert len(text.splitlines()) < 30


def test_data_files_match_the_package(made):
    for name in ("kuroda_fig2", "kuroda_fig3", "kuroda_fig5"):
        rec = json.loads((SCRIPTS / "data" / f"{name}.json").read_text())
        assert rec == figures.data_record(name)
        assert rec["note"] and rec["points"]
    kat = json.loads((SCRIPTS / "data" / "katayama_fig3.json").read_text())
    assert kat["note"]
    for key, panel in figures.POINT_SETS["katayama_fig3"]["panels"].items():
        assert kat["panels"][key]["V"] == panel["V"]


# ---------------------------------------------------------------------------------------------- Kuroda
def test_fig2b_radius_jumps_largest_at_the_fourth_point(made):
    b = made[0]["kuroda_fig2"].data["b"]
    jumps = np.array(b["jumps"])
    assert np.all(jumps > 0.05)  # multiplicity 2: the radius jumps at every interior point
    assert b["largest_jump_point"] == 3  # the 4th point
    assert jumps[2] > 3 * np.max(np.delete(jumps, 2))  # a large gap


def test_fig2cd_radius_piecewise_linear_and_unimodal(made):
    d = made[0]["kuroda_fig2"].data
    for key in "cd":
        assert d[key]["linearity_defect"] < 1e-10
        assert d[key]["direction_changes"] == 1
        rho = np.array(d[key]["rho"])
        assert np.all(rho > 0)
        assert 0 < int(np.argmax(rho)) < len(rho) - 1  # one interior maximum
    assert d["d"]["rate_span0"] == pytest.approx(d["d"]["rate_span1"], rel=1e-10)  # segments 1-2 one arc
    assert abs(d["c"]["rate_span0"] - d["c"]["rate_span1"]) > 1e-3  # where (c) is not: the slope changes at knot 1
    assert d["cubic"]["linearity_defect"] > 0.05  # the cubic's is far from piecewise linear


def test_fig3_evolute_has_two_cusps(made):
    d = made[0]["kuroda_fig3"].data
    assert d["n_cusps"] == 2
    assert d["direction_changes"] == 2
    assert d["evolute_length"] == pytest.approx(d["abs_drho_sum"], rel=1e-12)


def test_fig4_equal_radius_slopes_curve_and_evolute(made):
    d = made[0]["kuroda_fig4"].data
    assert np.allclose(d["rates"], d["evolute_rates"], rtol=1e-10, atol=1e-12)
    assert d["approximation"]["max_distance"] <= d["approximation"]["tol"]
    for o in d["offsets"].values():
        assert o["max_gap_to_eq16"] < 1e-9
    assert d["c_eq18"] == pytest.approx(-d["ds"][0] * d["rho"][0] / (d["rho"][1] - d["rho"][0]))


def test_fig5_spline_shorter_than_cubic(made):
    d = made[0]["kuroda_fig5"].data
    assert d["clothoid_spans"] == [3]  # the 4th segment
    assert len(d["inflection_s"]) == 1
    assert d["spline_length"] < d["cubic_length"]
    # the paper: the cubic "bends too sharply around the 3rd segment"; it is where its largest curvature exceeds
    # the spline's the most
    k = d["max_curvature_per_span"]
    assert d["cubic_bends_more_span"] == 2
    assert k["cubic"][2] > 1.05 * k["spline"][2]


def test_timing_table(made):
    res = made[0]["timing"]
    ours = res.data["ours"]
    for form in ("full", "reduced"):
        assert ours[form]["to_5_digits"] is not None and ours[form]["to_6_digits"] is not None
        assert ours[form]["seconds"] > 0
    assert ours["reduced"]["unknowns"] < ours["full"]["unknowns"]
    assert "64.2" in res.text and "| full (eq. 11)" in res.text


# ---------------------------------------------------------------------------------------------- Katayama
def test_katayama_fig3_slopes_within_001(made):
    d = made[0]["katayama_fig3"].data
    for key, target in (("a", -2.98), ("b", 0.31), ("c", 0.73)):
        assert abs(d[key]["fitted_slope"] - target) < 0.01
        assert d[key]["branches"] == 1


def test_katayama_table1(made):
    res = made[0]["katayama_table1"]
    rows = res.data["rows"]
    expected = {"nielsen": 0.0, "log_spiral": 1.0, "circle_involute": 2.0, "clothoid": -1.0, "circle": math.inf}
    assert set(rows) == set(expected)
    for key, slope in expected.items():
        if math.isinf(slope):
            assert math.isinf(rows[key]["fitted_slope"])
        else:
            assert rows[key]["fitted_slope"] == pytest.approx(slope, abs=1e-6)
    assert "±∞" in res.text and "0.75" in res.text


# ---------------------------------------------------------------------------------------------- CLI
def test_make_all(tmp_path, capsys):
    assert make_all.main(["--out", str(tmp_path), "--only", "timing", "--quiet"]) == 0
    assert (tmp_path / "timing.md").is_file()
    assert make_all.main(["--out", str(tmp_path), "--only", "nonsense"]) == 2
    assert "unknown figure" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------- PH quintics
def test_ph_quintic_spirals_lcg_against_the_cubic(made):
    d = made[0]["ph_quintic_lcg"].data
    q, c = d["quintic"], d["cubic"]
    assert len(q["rows"]) > 30
    # every quintic spiral starts as a clothoid: pointwise slope -1 at its zero-curvature end
    assert all(abs(r["start_slope"] + 1) < 0.01 for r in q["rows"])
    # the cubic never exceeds 3/4 (closed form); its straightest graphs sit there
    assert c["fitted_range"][1] <= 0.75 and abs(c["straightest"]["fitted"] - 0.75) < 0.01
    assert c["straightest"]["spread"] < 1e-3
    # the quintic spirals reach slopes from below -1 to above 0, and their straightest graph is the clothoid-like one
    assert q["fitted_range"][0] < -1 and q["fitted_range"][1] > 0
    assert abs(q["straightest"]["fitted"] + 1) < 0.05
    # but none is as straight as a log-aesthetic curve: the graph bends from -1 toward the cubic's 3/4
    assert min(r["spread"] for r in q["rows"]) > 0.1


# ---------------------------------------------------------------------------------------------- legibility
def _radius_axes(fig):
    return [ax for ax in fig.axes if "arclength" in ax.get_xlabel()]


@pytest.mark.parametrize("name", ["kuroda_fig2", "kuroda_fig3", "kuroda_fig4", "kuroda_fig5"])
def test_every_radius_panel_is_labelled_and_its_knot_labels_do_not_overlap(made, name):
    fig = made[0][name].figure
    axes = _radius_axes(fig)
    assert axes, name
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in axes:
        assert ax.get_ylabel(), f"{name}: a radius panel without a y label"
        labels = [lab for lab in ax.get_xticklabels() if lab.get_text()]
        assert len(labels) >= 2 and labels[0].get_text() == f"{ax.get_xticks()[0]:.2f}"
        boxes = [lab.get_window_extent(renderer) for lab in labels]
        assert not any(a.overlaps(b) for a, b in zip(boxes[:-1], boxes[1:])), f"{name}: knot labels overlap"
    # Fig. 3's knots are evenly spread: every one is labelled, as in the paper
    if name == "kuroda_fig3":
        ax = axes[0]
        assert all(lab.get_text() for lab in ax.get_xticklabels())


def test_knot_labels_greedy_and_the_length_always():
    knots = np.array([0.0, 1.0, 1.1, 2.0, 3.0, 3.05])
    labels = figures.knot_labels(knots, width_in=3.05, label_width=0.3)  # one inch per unit of length
    assert labels == ["0.00", "1.00", "", "2.00", "", "3.05"]
    assert figures.knot_labels(np.array([0.0, 1.0, 2.0]), width_in=10.0) == ["0.00", "1.00", "2.00"]


def test_fig4_has_the_zoomed_inset(made):
    fig = made[0]["kuroda_fig4"].figure
    main = fig.axes[0]
    insets = [a for a in main.child_axes]
    assert insets, "Fig. 4(a) has no zoomed inset"
    zx, zy = insets[0].get_xlim(), insets[0].get_ylim()
    mx, my = main.get_xlim(), main.get_ylim()
    assert (zx[1] - zx[0]) < 0.5 * (mx[1] - mx[0]) and (zy[1] - zy[0]) < 0.5 * (my[1] - my[0])


def test_katayama_fig3_legend_equal_aspect_tight_boxes(made):
    fig = made[0]["katayama_fig3"].figure
    assert fig.legends and {"P0, V, P3 (input)", "control points P1, P2"} <= {t.get_text() for t in fig.legends[0].texts}
    curves = fig.axes[:3]
    for ax, key in zip(curves, "abc"):
        assert ax.get_aspect() == 1.0
        cp = np.array(made[0]["katayama_fig3"].data[key]["control_points"])
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        # the box hugs the curve and its control polygon (no empty two thirds)
        assert (y1 - y0) < 1.5 * (np.ptp(np.r_[cp[:, 1], -0.1, 0.0]))


# ---------------------------------------------------------------------------------------------- committed outputs
_TIMES = re.compile(r"\d+\.\d+ ms|ours \d+\.\d+")


def test_committed_tables_are_current(made):
    """docs/figures/*.md are what the scripts write now: equal text, the timings within a tolerance."""
    out = made[1]
    for name in ("katayama_table1.md", "timing.md"):
        fresh, committed = (out / name).read_text(encoding="utf-8"), (COMMITTED / name).read_text(encoding="utf-8")
        hint = f"docs/figures/{name} is stale: python paper_figures/make_all.py --out docs/figures"
        assert _TIMES.sub("<t>", fresh) == _TIMES.sub("<t>", committed), hint
        if name == "timing.md":
            def times(text):
                return [float(x) for x in re.findall(r"(\d+\.\d+) ms", text)]

            def ratio(text):
                return float(re.search(r"ours (\d+\.\d+)", text).group(1))

            # CPU times on a shared machine: the absolute times within a factor 4, the ratio within a factor 2
            for a, b in zip(times(fresh), times(committed)):
                assert b / 4 < a < 4 * b, hint
            assert ratio(committed) / 2 < ratio(fresh) < 2 * ratio(committed), hint


def _grey(path, block: int = 6):
    import matplotlib.image as mpimg

    img = mpimg.imread(str(path))[..., :3].mean(axis=2)
    h, w = (img.shape[0] // block) * block, (img.shape[1] // block) * block
    return img[:h, :w].reshape(h // block, block, w // block, block).mean(axis=(1, 3))


@pytest.mark.parametrize("name", [f[:-4] for fs in EXPECTED_FILES.values() for f in fs if f.endswith(".png")])
def test_committed_images_are_current(made, name):
    """docs/figures/*.png look like what the scripts draw now: same size, small RMS difference at 1/6 scale."""
    fresh, committed = _grey(made[1] / f"{name}.png"), _grey(COMMITTED / f"{name}.png")
    hint = f"docs/figures/{name}.png is stale: python paper_figures/make_all.py --out docs/figures"
    assert fresh.shape == committed.shape, hint
    rms = float(np.sqrt(np.mean((fresh - committed) ** 2)))
    assert rms < 0.02, f"{hint} (RMS difference {rms:.3f})"


def test_the_image_comparison_sees_a_change(tmp_path):
    import matplotlib.pyplot as plt

    def draw(path, y):
        fig, ax = plt.subplots(figsize=(3, 2))
        ax.plot([0, 1], [0, y], "k-", lw=2)
        ax.set_ylim(0, 1)
        fig.savefig(path, dpi=100)
        plt.close(fig)

    draw(tmp_path / "a.png", 0.2)
    draw(tmp_path / "b.png", 0.2)
    draw(tmp_path / "c.png", 0.9)
    same = np.sqrt(np.mean((_grey(tmp_path / "a.png") - _grey(tmp_path / "b.png")) ** 2))
    other = np.sqrt(np.mean((_grey(tmp_path / "a.png") - _grey(tmp_path / "c.png")) ** 2))
    assert same == 0.0 and other > 0.02
