"""fairer_on_clothoid_knots keeps the fairest of the family's interpolants it tries on the clothoid fit's
knots, not the first that is fairer than the family's own fit.

A noisy 2,000-point lac:2 sine (benchmarks/bench_fit_families.py) showed the rule: its clothoid fit had 2
curvature extrema; the interpolant with clothoid spans where the curvature halves along a span was within
tol with 11, the next (4/3) with 6, and the first was kept.  The interpolants here are stand-ins (the rule
is what is tested, cheaply): their extrema and distances are given, the spans the rule makes clothoids
decide which one each try gets.
"""

from types import SimpleNamespace

import numpy as np
import pytest

import symspiral.core.fairness as fairness_module
import symspiral.core.fit_families as FF
import symspiral.core.fit_points as fit_points
from symspiral.core.fit_result import FitResult

N = 12  # spans of the stand-in clothoid fit
TOL = 1.0


def _clothoid_fit(extrema):
    """A clothoid fit's stand-in: knots on an arc (no inflection), curvatures whose ratio along a span is
    0.4 on spans 2 and 7 (clothoids from the factor-2 try on) and 0.6 on span 4 (from the 4/3 try on)."""
    u = np.linspace(0.0, 1.5, N + 1)
    kappa = np.ones(N + 1)
    kappa[3], kappa[8] = 0.4, 0.4  # spans 2 and 3, 7 and 8: ratio 0.4
    kappa[5] = 0.6  # spans 4 and 5: ratio 0.6
    spline = SimpleNamespace(points=np.c_[np.cos(u), np.sin(u)], kappa=kappa, theta=u + np.pi / 2,
                             families=("clothoid",) * N, warnings=())
    return SimpleNamespace(spline=spline, fairness={"extrema": extrema}, local_knots=0, passes=())


def _run(monkeypatch, by_clothoids, clothoid_extrema=2, own_extrema=12):
    """fairer_on_clothoid_knots with stand-in interpolants: ``by_clothoids`` maps the number of clothoid
    spans of a try to (its extrema, its largest distance / tol).  Returns (result, the tries' counts)."""
    tried = []

    def interpolant_state(z, key, opts, backend, closed=False):
        count = len(opts["span_kinds"])
        tried.append(count)
        ext, dist = by_clothoids[count]
        sp = SimpleNamespace(extrema=ext, dist=dist, n_spans=N, families=("lac:2",) * N, warnings=())
        return SimpleNamespace(sp=sp, u=None), sp

    monkeypatch.setattr(FF, "_interpolant_state", interpolant_state)
    monkeypatch.setattr(FF, "_foot_guess", lambda new, q: (None, None))
    monkeypatch.setattr(fit_points, "_project", lambda new, u, q, spans, t, backend, sweeps: (None, None))
    monkeypatch.setattr(fit_points, "_evaluate", lambda new, u, spans, t, backend: {"p": np.zeros((3, 2))})
    monkeypatch.setattr(fit_points, "end_distances", lambda new, q, d, backend: np.full(3, new.sp.dist * TOL))
    monkeypatch.setattr(fairness_module, "fairness", lambda spline, **kw: {"extrema": spline.extrema})
    own = SimpleNamespace(extrema=own_extrema, families=("lac:2", "clothoid"), n_spans=N, warnings=())
    res = FitResult(spline=own, max_distance=0.9, rms_distance=0.5, n_spans=N, iterations=0,
                    distances=np.zeros(3), passes=())
    monkeypatch.setattr(FF, "inflection_spans", lambda key, z, closed: {})
    fit = lambda q, tol, **kw: _clothoid_fit(clothoid_extrema)  # noqa: E731
    out = FF.fairer_on_clothoid_knots(res, np.zeros((3, 2)), TOL, "lac:2", False, None, "auto", fit)
    return out, tried


def test_the_fairest_try_kept(monkeypatch):
    # no clothoid span: over tol; factor 2 (spans 2, 3, 7, 8): 11 extrema; 4/3 (and 4, 5): 6 extrema
    out, tried = _run(monkeypatch, {0: (3, 1.2), 4: (11, 0.9), 6: (6, 0.95)})
    assert tried == [0, 4, 6]
    assert out.spline.extrema == 6  # (the first within tol and fairer than the fit's 12 had 11)


def test_a_try_as_fair_as_the_clothoid_fit_ends_the_search(monkeypatch):
    out, tried = _run(monkeypatch, {0: (3, 1.2), 4: (2, 0.9), 6: (1, 0.95)})
    assert tried == [0, 4] and out.spline.extrema == 2


@pytest.mark.parametrize("extrema", [12, 13])
def test_none_fairer_than_the_fit_itself(monkeypatch, extrema):
    out, tried = _run(monkeypatch, {0: (extrema, 0.9), 4: (extrema, 0.9), 6: (extrema + 1, 0.9)})
    assert tried == [0, 4, 6] and out.spline.extrema == 12  # the fit's own result
