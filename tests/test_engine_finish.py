"""The rounding-level finish inside the compiled whole solve (``ws_finish`` of the engine).

A declared or quadrature family's compiled solve ends with Newton steps while some row is above its
rounding level ``u T_i`` (the verdict's ``T_i``); the finish from Python (``verify.polish.finish``)
is then not needed.  Independent truth: the residual of the stored doubles evaluated in mpmath
(:func:`symspiral.verify`'s backward error at 30 digits).  The radius-quadratic family on these
8 points is left by Newton's global stopping rule at about 20 times its rows' rounding level, so
the backward-error test fails without the finish.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

import symspiral as ss
from symspiral.codegen.whole_solve import compiled_available, generate_kernels
from symspiral.families import Family

ROOT = Path(__file__).resolve().parents[1]


def _radius_quadratic_heading(t, a, b, L):
    c = b - a
    return L * sp.Piecewise((sp.atan(t * sp.sqrt(c / a)) / (a * sp.sqrt(c / a)), a * c > 0),
                            (sp.atanh(t * sp.sqrt(-c / a)) / (a * sp.sqrt(-c / a)), a * c < 0),
                            (t / a, True))


ss.register_family(Family(name="fin-radius-quadratic", radius=lambda t, a, b: a + (b - a) * t**2,
                          heading=_radius_quadratic_heading, chord_method="quadrature"))
ss.register_family(Family(name="fin-bloss", curvature=lambda t, a, b: a + (b - a) * (3 * t**2 - 2 * t**3)))

_s = np.linspace(0.0, 2.2, 8)
SPIRAL = np.c_[np.cos(_s), np.sin(_s)] * np.exp(0.25 * _s)[:, None]
_x = np.linspace(0.0, 4 * np.pi, 12)
WAVE = np.c_[_x, np.sin(_x)]


def _compiled(name):
    ok, why = compiled_available(name)
    if not ok:
        pytest.skip(f"no compiled solve for {name}: {why}")


@pytest.mark.parametrize("name,pts", [("fin-radius-quadratic", SPIRAL), ("fin-bloss", WAVE), ("lac:0.5", SPIRAL)])
def test_compiled_solve_ends_at_the_rows_rounding_level(name, pts):
    """polish=False: the engine's own iterate, finished inside it, satisfies every row to its
    rounding level in the exact (30-digit) evaluation — below the finish's level 1, well inside the
    verdict's bound 4."""
    _compiled(name)
    from symspiral.core.fast import interpolate_compiled

    fast, _ = interpolate_compiled(pts, {"kind": name}, 1e-12, 50)
    assert fast is not None, "the compiled solve declined"
    spl = ss.interpolate(pts, kind=name, polish=False)
    assert np.array_equal(spl.ds, fast.ds) and np.array_equal(spl.theta, fast.theta)  # the engine's route
    rep = ss.verify(spl, dps=30)
    assert rep.verified, rep.message
    assert rep.backward_error <= 1.0, rep.message


def test_the_default_finish_is_not_repeated_from_python(monkeypatch):
    """interpolate's default (polish=None) takes no step from Python after a compiled solve; a
    general-path solve of the same family still does."""
    _compiled("fin-bloss")
    P = importlib.import_module("symspiral.verify.polish")

    calls = []
    real = P.finish
    monkeypatch.setattr(P, "finish", lambda spline, **kw: calls.append(1) or real(spline, **kw))
    ss.interpolate(WAVE, kind="fin-bloss")
    assert calls == []
    ss.interpolate(WAVE, kind="fin-bloss", backend="numpy")  # the general path: finished from Python
    assert calls == [1]


def test_only_other_families_are_built_with_the_finish():
    """The held log-spiral and clothoid kernels do not define WS_FINISH (their solves are unchanged
    bit for bit); a declared family's generated kernels do."""
    from symspiral.codegen.whole_solve import kernels_path

    for fam in ("logspiral", "clothoid"):
        assert "#define WS_FINISH" not in kernels_path(fam).read_text()
    assert "#define WS_FINISH 1" in generate_kernels("fin-bloss")


def test_a_fresh_process_solves_a_declared_family_without_scipy():
    """The cold first solve of a compiled declared family imports neither scipy (the Python finish's
    sparse step) nor sympy (the kernels come from the disk cache after a first process built them)."""
    _compiled("fin-bloss")
    code = textwrap.dedent("""
        import sys, numpy as np, symspiral as ss
        from symspiral.families import Family, register_family
        register_family(Family(name='fin-bloss', curvature=lambda t, a, b: a + (b - a) * (3 * t**2 - 2 * t**3)))
        x = np.linspace(0.0, 4 * np.pi, 50)
        s = ss.interpolate(np.c_[x, np.sin(x)], kind='fin-bloss')
        assert s.converged
        print('scipy' in sys.modules, 'sympy' in sys.modules)
    """)
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    for _ in range(2):  # the first may build and record the module
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=str(ROOT),
                             timeout=600)
        assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["False", "False"], out.stdout
