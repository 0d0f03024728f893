"""Kuroda, Kuragano, Kubo 1998, Fig. 5: an inflection through a clothoid span, against the cubic C2 interpolant.

A thin wrapper: the figure is made by ``figures.kuroda_fig5`` (also run by ``make_all.py``).
Usage: ``python paper_figures/kuroda_fig5.py [--out DIR]``.
"""

import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # figures.py beside this script
sys.path.insert(1, str(HERE.parent))  # a checkout used without installing

from figures import script_main  # noqa: E402

if __name__ == "__main__":
    sys.exit(script_main("kuroda_fig5", data_dir=HERE / "data"))
