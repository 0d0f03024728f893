import os

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")


def log_spiral(b, lam, scale=1.0, rotate=0.0, shift=(0.0, 0.0)):
    """Exact log spiral r = scale·e^{bλ}: points, tangent angles, radii, arclength from λ[0].

    Radius of curvature ρ = r √(1+b²) and dr/ds = b/√(1+b²) (Kuroda et al. sec. 2), heading
    λ + atan2(1, b); a negative ``scale`` is not used — reflect for clockwise data instead.
    """
    lam = np.asarray(lam, float)
    r = scale * np.exp(b * lam)
    ang = lam + rotate
    pts = np.c_[r * np.cos(ang), r * np.sin(ang)] + np.asarray(shift)
    theta = lam + np.arctan2(1.0, b) + rotate
    rho = r * np.sqrt(1 + b * b)
    s = np.sqrt(1 + b * b) / b * (r - r[0])
    return pts, theta, rho, s


@pytest.fixture
def spiral():
    return log_spiral
