import io
import os
import subprocess
import sys
import warnings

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


#: warnings a fresh ``python -m symspiral`` does not show (Python's default filters)
_NOT_SHOWN = (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning)


@pytest.fixture
def cli(capsys, monkeypatch):
    """``symspiral ARGS`` through the command's ``main`` in this process, as a ``python -m symspiral`` run
    reports it (``subprocess.CompletedProcess``): exit code, standard output and error.

    Warnings that the process would print are part of its standard error here too, so that the
    checks of one-line errors see them; an exception out of ``main`` (a traceback in the process)
    fails the test."""

    def call(*args, stdin=None):
        capsys.readouterr()
        if stdin is not None:
            monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(stdin.encode()), encoding="utf-8"))
        from symspiral.cli import main

        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                code = main(list(args))
            except SystemExit as exc:  # argparse's usage errors
                code = exc.code
        out, err = capsys.readouterr()
        err += "".join(warnings.formatwarning(w.message, w.category, w.filename, w.lineno)
                       for w in caught if not issubclass(w.category, _NOT_SHOWN))
        return subprocess.CompletedProcess(["symspiral", *args], code, out, err)

    return call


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


#: single tests of ten seconds or more (``--durations``) in files not all of whose tests are long, dispatched
#: before everything else (longest first): a long test of an ordinary file otherwise goes out near the end
#: of the run, when the other worker has nothing left to take
LONGEST_TESTS = ("test_verdict.py::test_tampered_1000_point_file_fails",
                 "test_pipeline.py::test_warm_solve_needs_no_sympy",
                 "test_docs.py::test_the_manual_builds_without_warnings",
                 "test_ph_quintic.py::test_hermite_never_raises_on_random_data_and_matches_farouki_neff",
                 "test_certify_declared.py::test_a_profile_with_gamma_is_reported_not_certifiable",
                 "test_pipeline.py::test_pins_of_a_solutions_own_values_are_solved",
                 "test_cache_trust.py::test_whole_solve_module_and_manifests_are_trusted_only_as_built",
                 "test_compiled_solve.py::test_declared_kernels_follow_the_declaration",
                 "test_compiled_solve.py::test_a_declared_family_from_a_warm_cache_needs_no_sympy",
                 "test_verdict.py::test_honest_1000_point_spiral_verifies_although_it_agrees_to_few_digits",
                 "test_fresnel.py::test_mpmath_reference_is_mpmath_quadrature",
                 "test_fit_large.py::test_cli_shows_progress_on_a_terminal_for_a_long_fit",
                 "test_cli.py::test_declared_family_on_the_command_line",
                 "test_first_hour.py::test_hostile_constraint_on_the_command_line_is_one_line",
                 "test_pipeline.py::test_no_compiler_falls_back_to_numpy_with_a_warning")


def pytest_collection_modifyitems(config, items):
    first = {name: i for i, name in enumerate(LONGEST_TESTS)}
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}

    def key(item):
        test = f"{item.path.name}::{getattr(item, 'originalname', item.name)}"
        return (0, first[test]) if test in first else (1, rank.get(item.path.name, len(rank)))

    items.sort(key=key)  # stable: each file keeps its order
