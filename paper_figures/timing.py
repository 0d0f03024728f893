"""Kuroda, Kuragano, Kubo 1998, sec. 4: full formulation (eq. 11) against the reduced one, written as Markdown.

A thin wrapper: the figure is made by ``symspiral.figures.timing`` (also run by ``symspiral figures``).
Usage: ``python paper_figures/timing.py [--out DIR]``.
"""

import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # run from a checkout without installing

from symspiral.figures import script_main  # noqa: E402

if __name__ == "__main__":
    sys.exit(script_main("timing", data_dir=HERE / "data"))
