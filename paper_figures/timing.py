"""Kuroda, Kuragano, Kubo 1998, sec. 4: full formulation (eq. 11) against the reduced one, written as Markdown.

A thin wrapper: the figure is made by ``figures.timing`` (also run by ``make_all.py``).
Usage: ``python paper_figures/timing.py [--out DIR]``.
"""

import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # figures.py beside this script
sys.path.insert(1, str(HERE.parent))  # a checkout used without installing

from figures import script_main  # noqa: E402

if __name__ == "__main__":
    sys.exit(script_main("timing", data_dir=HERE / "data"))
