"""Katayama, Yoshida, Saito, Fig. 3: three cubic PH curves whose LCGs have fitted slopes -2.98, 0.31 and 0.73.

The paper prints neither the points nor how it fitted the slope.  The configurations here are chosen as follows
and written to ``paper_figures/data/katayama_fig3.json``:

* ``P0 = (0, 0)``, ``P3 = (1, 0)``, and ``V = (a, -0.1)`` on a line parallel to the chord (the curves turn left);
* the LCG is sampled at 256 points uniform in arclength and fitted by least squares (``symspiral.lcg.analyze``
  defaults);
* ``a`` is the root of ``fitted_slope(a) = target`` (Brent's method, ``xtol = 1e-12``) in a bracket where the
  curvature is monotone on the whole curve (the curvature extremum lies before ``t = 0``), so each LCG is a
  single branch: [0.1, 0.3] for 0.73 (the slope peaks near 0.735 at ``a = 0.1``), [0.40, 0.47] for 0.31 and
  [0.47, 0.489] for -2.98.

Run ``python paper_figures/katayama_fig3.py`` to regenerate the data, ``--plot out.png`` to also draw the figure.
"""

from __future__ import annotations

import argparse
import json
import pathlib

from scipy.optimize import brentq

from symspiral import lcg
from symspiral.ph import PHCubic

DATA = pathlib.Path(__file__).with_name("data") / "katayama_fig3.json"
HEIGHT = -0.1
TARGETS = {"a": (-2.98, (0.47, 0.489)), "b": (0.31, (0.40, 0.47)), "c": (0.73, (0.1, 0.3))}


def curve(a: float) -> PHCubic:
    return PHCubic.from_points((0.0, 0.0), (a, HEIGHT), (1.0, 0.0))


def fitted(a: float) -> float:
    return lcg.analyze(curve(a)).fitted_slope


def solve() -> dict:
    panels = {}
    for panel, (target, (lo, hi)) in TARGETS.items():
        a = brentq(lambda q: fitted(q) - target, lo, hi, xtol=1e-12)
        c = curve(a)
        r = lcg.analyze(c)
        panels[panel] = {
            "target_slope": target,
            "P0": [0.0, 0.0], "V": [a, HEIGHT], "P3": [1.0, 0.0],
            "fitted_slope": r.fitted_slope,
            "branches": len(r.branches),
            "curvature_extremum_t": c.curvature_extremum,
            "turning_angle": c.turning_angle,
            "control_points": c.control_points.tolist(),
        }
    return {
        "format": "symspiral.figure-data/1",
        "figure": "Katayama, Yoshida, Saito, Fig. 3",
        "note": (
            "P0=(0,0), P3=(1,0), V=(a,-0.1); a solved by Brent's method so that the least-squares LCG slope "
            "(256 samples uniform in arclength, symspiral.lcg.analyze defaults) equals the target, within a "
            "bracket where the curvature is monotone (one LCG branch). The paper gives neither the points nor "
            "the sampling."),
        "panels": panels,
    }


def plot(data: dict, out: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(11, 6))
    for j, (panel, p) in enumerate(sorted(data["panels"].items())):
        c = PHCubic.from_points(p["P0"], p["V"], p["P3"])
        pts = c.sample(200)
        cp = c.control_points
        ax = axes[0, j]
        ax.plot(pts[:, 0], pts[:, 1], "C0")
        ax.plot(cp[:, 0], cp[:, 1], "o--", color="0.6", ms=3)
        ax.plot(*zip(p["P0"], p["V"], p["P3"]), "s:", color="C1", ms=4)
        ax.set_aspect("equal")
        ax.set_title(f"({panel}) LCG slope {p['target_slope']}")
        lcg.analyze(c).plot(axes[1, j])
    fig.tight_layout()
    fig.savefig(out, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plot", metavar="PNG")
    args = ap.parse_args()
    data = solve()
    DATA.parent.mkdir(parents=True, exist_ok=True)
    DATA.write_text(json.dumps(data, indent=2) + "\n")
    for panel, p in data["panels"].items():
        print(panel, p["target_slope"], "a =", p["V"][0], "fitted", round(p["fitted_slope"], 6))
    if args.plot:
        plot(data, args.plot)


if __name__ == "__main__":
    main()
