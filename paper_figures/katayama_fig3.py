"""Katayama, Yoshida, Saito, Fig. 3: three cubic PH curves with LCG slopes -2.98, 0.31, 0.73.

A thin wrapper: the figure is made by ``figures.katayama_fig3`` (also run by ``make_all.py``).
Usage: ``python paper_figures/katayama_fig3.py [--out DIR]``.
``--write-data`` solves the three configurations again (Brent's method on the fitted slope, see
``figures.katayama_solve``) and rewrites ``data/katayama_fig3.json``.
"""

import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # figures.py beside this script
sys.path.insert(1, str(HERE.parent))  # a checkout used without installing

from figures import script_main  # noqa: E402

if __name__ == "__main__":
    sys.exit(script_main("katayama_fig3", data_dir=HERE / "data"))
