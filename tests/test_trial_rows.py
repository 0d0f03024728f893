"""The line search's rows-only trials and the thin entry's pole screen (``whole_solve_engine.c``).

``ws_span_rows`` (generated from ``ws_span``'s statements by ``whole_solve._rows_function``) must give the
same doubles as the full kernel's first three outputs, since ``ws_newton`` judges its short trials by it;
and the thin entry's pole verdict must be ``core.fast._pole_knot``'s on the same failed runs."""

from __future__ import annotations

import numpy as np
import pytest

from symspiral.codegen.whole_solve import _module_or_reason, compiled_available, generate_kernels
from symspiral.core import fast
from symspiral.core.options import POLE_RADIUS, POLE_STEPS

needs_compiled = pytest.mark.skipif(not compiled_available()[0], reason="no compiled whole solve here")


def _arguments(rng, m: int, curvature: bool) -> np.ndarray:
    """(7, m) span arguments: knots (radii, some near 0 as at a pole, or curvatures), lengths, headings, chords."""
    if curvature:
        a, b = rng.normal(0, 3, m), rng.normal(0, 3, m)
    else:
        a = np.exp(rng.uniform(-12, 3, m))
        b = a * np.exp(rng.uniform(-8, 8, m))
        b[::5] = a[::5] * (1 + rng.normal(0, 1e-9, len(b[::5])))  # rho_a ~ rho_b: the log1p branch
    L = np.exp(rng.uniform(-6, 3, m))
    th = rng.uniform(-20, 20, (2, m))
    d = rng.normal(0, 1, (2, m))
    return np.ascontiguousarray(np.vstack([a, b, L, th, d]))


@needs_compiled
@pytest.mark.parametrize("family", ["logspiral", "clothoid"])
def test_rows_kernel_gives_the_full_kernels_residuals_to_the_bit(family):
    mod = _module_or_reason(family)[0]
    rng = np.random.default_rng(7)
    for m in (1, 7, 200):
        X = _arguments(rng, m, family == "clothoid")
        full, rows = np.empty(18 * m), np.full(3 * m, np.nan)
        mod.span(X, full)
        mod.span(X, rows, True)
        assert np.array_equal(full[:3 * m].view(np.uint64), rows.view(np.uint64))


def test_rows_function_keeps_only_lines_of_the_full_kernel():
    src = generate_kernels("logspiral")
    full = src[src.index("static void ws_span("):]
    full = full[:full.index("\n}\n")]
    rows = src[src.index("static void ws_span_rows("):]
    rows = rows[:rows.index("\n}\n")]
    body = [ln for ln in rows.split("\n")[1:]]
    lines = full.split("\n")[1:]
    it = iter(lines)
    assert all(any(ln == x for x in it) for ln in body)  # a subsequence: no new expression
    assert "out[3 * M + o]" not in rows and "out[2 * M + o]" in rows
    assert "WS_SPAN_ROWS" not in generate_kernels("clothoid", rows=False)


def _sets():
    rng = np.random.default_rng(26)
    out = []
    for k in range(160):
        n = int(rng.integers(5, 16))
        t = 2 * np.pi * (np.arange(n) + rng.uniform(-0.4, 0.4, n)) / n
        c, s = np.cos(t), np.sin(t)
        e = 2 / rng.uniform(1.5, 4.0)
        out.append(np.c_[300 * np.sign(c) * np.abs(c) ** e, 200 * np.sign(s) * np.abs(s) ** e])
    for k in range(80):  # log spirals towards their pole
        b, turn, n = rng.uniform(0.1, 1.0), rng.uniform(3, 40), int(rng.integers(5, 20))
        tt = np.linspace(0.0, -turn, n)
        p = np.exp(b * tt)[:, None] * np.c_[np.cos(tt), np.sin(tt)]
        out.append(p[::-1] if k % 2 else p)
    return [np.ascontiguousarray(p, float) for p in out]


@needs_compiled
def test_thin_pole_verdict_is_pole_knot_on_failed_runs():
    mod = _module_or_reason("logspiral")[0]
    failed = poles = 0
    for p in _sets():
        out = np.empty(3 * len(p) + 2)
        r = mod.thin(p, 0, 1e-12, 50, out, True, POLE_RADIUS, POLE_STEPS)
        if r.__class__ is not list:
            continue
        failed += 1
        n = len(p) - 1
        h = fast._frame(p)[1]
        j = fast._pole_knot(out[:n + 1], r[3], p / h, [0, n])
        assert r[4] == (-1 if j is None else j)
        poles += j is not None
        # the same run as without the verdict
        out2 = np.empty_like(out)
        assert mod.thin(p, 0, 1e-12, 50, out2, True) == r[:4] and out2[:3 * n + 2].tobytes() == out[:3 * n + 2].tobytes()
    assert failed >= 20 and poles >= 5


@needs_compiled
def test_thin_pole_verdict_flips_at_the_mean_chord():
    # the verdict's threshold is the end radius over the framed points' mean chord: a radius a hair above
    # |rho_j| / mean says pole, a hair below does not (the framed points are those of the input, not what the
    # solve left in its scratch)
    mod = _module_or_reason("logspiral")[0]
    checked = 0
    for p in _sets()[160:200]:
        out = np.empty(3 * len(p) + 2)
        r = mod.thin(p, 0, 1e-12, 50, out, True, 1e300, POLE_STEPS)
        if r.__class__ is not list or r[4] < 0:
            continue
        n = len(p) - 1
        q = p / fast._frame(p)[1]
        mean = float(np.mean(np.hypot(*np.diff(q, axis=0).T)))
        ratio = abs(float(out[r[4]])) / mean
        if not ratio > 0:
            continue
        above = mod.thin(p, 0, 1e-12, 50, np.empty_like(out), True, ratio * (1 + 1e-9), POLE_STEPS)
        below = mod.thin(p, 0, 1e-12, 50, np.empty_like(out), True, ratio * (1 - 1e-9), POLE_STEPS)
        assert above[4] == r[4] and below[4] == -1
        checked += 1
    assert checked >= 10


@needs_compiled
def test_a_run_not_at_its_pole_keeps_its_log_spirals():
    # a superellipse whose compiled run fails away from any pole: the general route then converges to log
    # spirals (as at 260edf0); a verdict on the band's leftovers had sent it to the clothoid fallback
    import symspiral

    p = _sets()[116]
    mod = _module_or_reason("logspiral")[0]
    r = mod.thin(p, 0, 1e-12, 50, np.empty(3 * len(p) + 2), True, POLE_RADIUS, POLE_STEPS)
    assert r.__class__ is list and r[4] == -1
    sp = symspiral.interpolate(p)
    assert sp.converged and set(sp.families) == {"logspiral"}
