"""Splines built from intrinsic data (radii at knots, span lengths), consistent to rounding.

No solve: points and headings are chained span by span with the family's generated curve kernel,
so tests can place circular spans, radius extrema and double knots exactly where they want them.
"""

from __future__ import annotations

import numpy as np

from symspiral.codegen.kernels import family_kernels
from symspiral.core.spline import Spline


def build(rho, ds, mult=None, p0=(0.0, 0.0), th0=0.0, family="logspiral") -> Spline:
    ds = np.asarray(ds, float)
    n = len(ds)
    mult = tuple(mult or (1,) * (n + 1))
    k = np.cumsum(mult) - 1
    rho = np.asarray(rho, float)
    pts, th = [np.asarray(p0, float)], [float(th0)]
    curve = family_kernels(family).curve
    for i in range(n):
        out = curve(np.array([1.0]), np.array([rho[k[i]]]), np.array([rho[k[i] + 1]]), np.array([ds[i]]))
        c, s = np.cos(th[-1]), np.sin(th[-1])
        x, y = float(out["x"][0]), float(out["y"][0])
        pts.append(pts[-1] + np.array([c * x - s * y, s * x + c * y]))
        th.append(th[-1] + float(out["heading"][0]))
    return Spline(points=np.array(pts), rho=rho, ds=ds, theta=np.array(th), multiplicity=mult,
                  families=(family,) * n)
