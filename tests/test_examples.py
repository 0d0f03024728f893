"""Example data in the package: the same points as the repository's files and the figures' records."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import symspiral as ss
from symspiral import examples
from symspiral.errors import InputError
from symspiral.examples.__main__ import main as examples_main

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "paper_figures"))  # the figures' code lives with the figure scripts
import figures  # noqa: E402


def test_spiral_matches_the_repository_file():
    ref = np.loadtxt(ROOT / "examples" / "spiral.csv", delimiter=",", skiprows=1)
    assert np.array_equal(examples.points("spiral"), ref)


@pytest.mark.parametrize("name", ["kuroda_fig2", "kuroda_fig3", "kuroda_fig5"])
def test_paper_point_sets_match_the_figures(name):
    assert np.array_equal(examples.points(name), figures.points(name))
    assert examples.note(name) == figures.POINT_SETS[name]["note"]
    on_disk = json.loads((ROOT / "paper_figures" / "data" / f"{name}.json").read_text())
    assert json.loads(examples.path(name).read_text()) == on_disk


def test_unknown_example_names_the_known_ones():
    with pytest.raises(InputError, match="spiral, kuroda_fig2"):
        examples.points("nope")


def test_csv_round_trip_and_module_entry(capsys):
    assert np.array_equal(ss.io.parse_points(examples.csv_text("spiral")), examples.points("spiral"))
    assert examples_main(["kuroda_fig3"]) == 0
    assert np.array_equal(ss.io.parse_points(capsys.readouterr().out), figures.points("kuroda_fig3"))
    assert examples_main(["nope"]) == 2
    assert "no example" in capsys.readouterr().err


def test_package_data_is_declared():
    text = (ROOT / "pyproject.toml").read_text()
    assert '"symspiral.examples" = ["data/*.csv", "data/*.json"]' in text
    shipped = {p.name for p in (ROOT / "symspiral" / "examples" / "data").iterdir()}
    assert shipped == {"spiral.csv", "kuroda_fig2.json", "kuroda_fig3.json", "kuroda_fig5.json", "spiro_paths.json"}
