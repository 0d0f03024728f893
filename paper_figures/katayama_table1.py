"""Katayama, Yoshida, Saito, Table 1: curves and their LCG slopes, written as Markdown.

A thin wrapper: the figure is made by ``symspiral.figures.katayama_table1`` (also run by ``symspiral figures``).
Usage: ``python paper_figures/katayama_table1.py [--out DIR]``.
"""

import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # run from a checkout without installing

from symspiral.figures import script_main  # noqa: E402

if __name__ == "__main__":
    sys.exit(script_main("katayama_table1", data_dir=HERE / "data"))
