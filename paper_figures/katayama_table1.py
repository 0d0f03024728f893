"""Katayama, Yoshida, Saito, Table 1: curves and their LCG slopes, written as Markdown.

A thin wrapper: the figure is made by ``figures.katayama_table1`` (also run by ``make_all.py``).
Usage: ``python paper_figures/katayama_table1.py [--out DIR]``.
"""

import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # figures.py beside this script
sys.path.insert(1, str(HERE.parent))  # a checkout used without installing

from figures import script_main  # noqa: E402

if __name__ == "__main__":
    sys.exit(script_main("katayama_table1", data_dir=HERE / "data"))
