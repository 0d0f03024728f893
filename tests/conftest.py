import os

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")


def libspiro():
    """libspiro through ctypes (benchmarks/suite.py's binding), or None where it cannot be loaded."""
    import pathlib
    import sys

    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "benchmarks"))
    try:
        from suite import _Spiro

        return _Spiro()
    except OSError:
        return None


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


@pytest.fixture(autouse=True)
def _mpmath_precision_kept():
    """mpmath's working precision back to what it was after each test: a test that sets ``mp.dps``
    (rather than ``mp.workdps``) leaves the later tests of its process at its precision otherwise,
    slower and dependent on the order they run in."""
    from mpmath import mp

    dps = mp.dps
    yield
    mp.dps = dps


#: test files whose tests take longest (``--durations``: the browser and figure groups, the high-precision
#: certificates, the command-line and notebook runs in fresh processes), dispatched first: pytest-xdist
#: hands tests out in collection order, so the longest go out while the short ones can still fill the
#: gaps, instead of one worker ending the run alone on a long one
LONGEST_FIRST = ("test_editors_browser.py", "test_figures.py", "test_notebooks.py", "test_certify_declared.py",
                 "test_docs.py", "test_compiled_solve.py", "test_nested_heading_verify.py", "test_quadrature_order.py",
                 "test_batch.py", "test_verdict.py", "test_certify_quad.py", "test_cli.py")


def pytest_collection_modifyitems(config, items):
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: each file keeps its order
