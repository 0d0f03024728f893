"""PH quintic spirals and their logarithmic curvature graphs against the PH cubic's.

The question Katayama, Yoshida and Saito close on: which LCG slopes the quintic PH spirals reach and how straight
their graphs are. A thin wrapper: the figure is made by ``figures.ph_quintic_lcg`` (also run by
``make_all.py``). Usage: ``python paper_figures/ph_quintic_lcg.py [--out DIR]``.
"""

import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # figures.py beside this script
sys.path.insert(1, str(HERE.parent))  # a checkout used without installing

from figures import script_main  # noqa: E402

if __name__ == "__main__":
    sys.exit(script_main("ph_quintic_lcg", data_dir=HERE / "data"))
