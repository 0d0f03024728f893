"""Regressions from benchmarks/sweep_interpolate_unseen.py: shapes and options no other test used.

Each test checks against an independent truth: an exact curve sampled and recovered, libspiro's curve on
the same list (through ctypes), or the same data at unit scale (the solve frame makes the spline of the
data times a factor the spline times that factor).
"""
import numpy as np
import pytest
from scipy.special import fresnel

import symspiral as ss
from symspiral.errors import InputError

from conftest import libspiro


def _clothoid(n, A=1.3, s0=-1.1, s1=1.7):
    """n points of the clothoid κ(s) = s / A² on s ∈ [s0, s1], and κ at the points (exact)."""
    s = np.linspace(s0, s1, n)
    S, C = fresnel(s / (A * np.sqrt(np.pi)))
    return A * np.sqrt(np.pi) * np.c_[C, S], s / A ** 2


def _bezier_s(n):
    P = np.array([[0, 0], [3, 0.2], [-1, 2.8], [2, 3.0]], float)
    t = np.linspace(0, 1, n)
    return np.c_[(1 - t) ** 3, 3 * t * (1 - t) ** 2, 3 * t ** 2 * (1 - t), t ** 3] @ P


def _libspiro_gap(spiro, pts, types, sp, num=64):
    """Largest distance from ``sp`` to libspiro's curve on the same list, over the size."""
    arr = spiro.points(pts, types)
    segs = spiro.run(arr, len(pts))
    assert segs is not None
    _, xy, _, _ = spiro.sample(segs, 512)
    P = np.vstack([xy[i, :-1] for i in range(len(xy))] + [xy[-1, -1:]])
    t = np.arange(num) / num
    q = sp.position((sp.s[:-1, None] + t * sp.ds[:, None]).ravel())
    A, B = P[:-1], P[1:]
    AB = B - A
    tt = np.clip((((q[:, None, :] - A) * AB).sum(-1)) / (AB * AB).sum(1), 0, 1)
    d = np.hypot(*np.moveaxis(q[:, None, :] - A - tt[..., None] * AB, -1, 0)).min(axis=1)
    return float(d.max() / np.ptp(pts, axis=0).max())


@pytest.mark.parametrize("scale", [1e-8, 1e-12, 1.0, 1e8])
def test_tiny_clothoid_verifies(scale):
    """A clothoid sampled at 1e-8 of the unit size: not-a-knot gives it back, and verify accepts it.
    verify had rejected it ('the derived kernels are out of step'): the merge rows, in 1/length², differ
    between mpmath and doubles by their rounding, 1e16 times a chord row's at that scale."""
    p, kappa = _clothoid(11)
    sp = ss.interpolate(p * scale, kind="clothoid")
    assert np.allclose(np.asarray(sp.kappa) * scale, kappa, rtol=0, atol=1e-9 * np.abs(kappa).max())
    rep = ss.verify(sp, dps=30)
    assert rep.verified, rep


def test_verify_still_catches_kernels_out_of_step(monkeypatch):
    """The agreement check per row still rejects a double system a millionth of its terms off."""
    from symspiral.core.system import System

    sp = ss.interpolate(_clothoid(9)[0] * 1e-8, kind="clothoid")
    real = System.evaluate

    def off(self, u, *a, **k):
        out = real(self, u, *a, **k)
        f = np.array(out[0], dtype=float)
        f[0] += 1e-6
        return (f,) + tuple(out[1:])

    monkeypatch.setattr(System, "evaluate", off)
    with pytest.raises(InputError, match="out of step"):
        ss.verify(sp, dps=30)


@pytest.mark.parametrize("scale", [1e-8, 1e-10, 1e8])
def test_spiro_g2_list_scale_matches_libspiro(scale):
    """An open '{ c … c }' list at 1e-8 of the unit size is libspiro's curve (it was 6e-8 of the size off:
    the constant-curvature end rows in 1/length held Newton's stopping floor above the span rows)."""
    spiro = libspiro()
    if spiro is None:
        pytest.skip("libspiro not loadable")
    B = _bezier_s(10) * scale
    ty = "{" + "c" * 8 + "}"
    sp = ss.from_spiro([(x, y, t) for (x, y), t in zip(B, ty)])
    assert _libspiro_gap(spiro, B, ty, sp) <= 1e-9
    t = np.linspace(-np.pi / 2, np.pi / 2, 9)
    G = np.vstack([[[0.0, 0.0]], np.c_[0.2 + 0.5 * np.cos(t), 0.5 + 0.5 * np.sin(t)], [[0.0, 1.0]]]) * scale
    tg = "v" + "c" * (len(G) - 2) + "v"
    sg = ss.from_spiro([(x, y, c) for (x, y), c in zip(G, tg)])
    assert _libspiro_gap(spiro, G, tg, sg) <= 1e-9


def test_user_curvature_rows_at_tiny_scale():
    """The same spline written as interpolate's options (free ends, κ equal at both ends of the end spans,
    rows in 1/length) at 1e-8: libspiro's curve again, and verified.  Newton had stopped at 2e-7 of the
    span rows: the history's contraction estimate, read from rows of different sizes, called the step final."""
    spiro = libspiro()
    B = _bezier_s(10) * 1e-8
    sp = ss.interpolate(B, kind="clothoid", end_tangents="free", constraints=["kappa_1 - kappa_0", "kappa_9 - kappa_8"])
    assert ss.verify(sp, dps=30).verified
    if spiro is not None:
        assert _libspiro_gap(spiro, B, "{" + "c" * 8 + "}", sp) <= 1e-9
    ref = ss.interpolate(B / 1e-8, kind="clothoid", end_tangents="free",
                         constraints=["kappa_1 - kappa_0", "kappa_9 - kappa_8"])
    assert np.allclose(sp.ds / 1e-8, ref.ds, rtol=1e-12, atol=0)


def test_inflection_message_names_the_options_that_take_it():
    """kind='lac:0.5' on an S-curve: the message names the span and span_kinds, which then solves."""
    x = np.linspace(0, 3, 7)
    p = np.c_[x, np.sin(2 * x)]
    with pytest.raises(InputError, match=r"span_kinds=\{3: 'clothoid'\}") as e:
        ss.interpolate(p, kind="lac:0.5")
    assert "log-aesthetic" in str(e.value)
    sp = ss.interpolate(p, kind="lac:0.5", span_kinds={3: "clothoid"})
    assert sp.converged and ss.verify(sp, dps=30).verified
    assert np.allclose(sp.position(sp.s), p, rtol=0, atol=1e-12)


def test_collinear_message_names_kind_auto():
    p = np.c_[np.linspace(0, 1, 6), np.zeros(6)]
    with pytest.raises(InputError, match="kind='auto'"):
        ss.interpolate(p, kind="logspiral")
    sp = ss.interpolate(p)
    assert sp.lines == tuple(range(5)) and np.isclose(sp.length, 1.0, rtol=0, atol=1e-15)


def _road(n_per=6):
    """A line along the x axis, a clothoid from κ = 0 to 1/R, an arc of radius R: exact samples."""
    A, R = 30.0, 50.0
    Ls = A * A / R
    line = np.c_[np.linspace(0, 40, n_per, endpoint=False), np.zeros(n_per)]
    s = np.linspace(0, Ls, n_per, endpoint=False)
    S, C = fresnel(s / (A * np.sqrt(np.pi)))
    cl = A * np.sqrt(np.pi) * np.c_[C, S] + [40, 0]
    S1, C1 = fresnel(Ls / (A * np.sqrt(np.pi)))
    e = A * np.sqrt(np.pi) * np.array([C1, S1]) + [40, 0]
    th = Ls * Ls / (2 * A * A)
    ctr = e + R * np.array([-np.sin(th), np.cos(th)])
    phi = np.linspace(0, 30 / R, n_per, endpoint=False)
    return np.vstack([line, cl, ctr + R * np.c_[np.sin(th + phi), -np.cos(th + phi)]])


@pytest.mark.parametrize("kw", [{}, {"kind": "clothoid", "lines": [0, 1, 2, 3, 4]}])
def test_road_along_an_axis_verifies(kw):
    """A road starting along the x axis: the straight spans are recovered (θ = κ = 0), and verify accepts
    the spline.  It had rejected it: the clothoid joining the straight span stores θ, κ of 1e-30 where
    they are 0, and a tangent row whose terms are that small read a 5e-40 residual as 5e5 u T."""
    p = _road()
    sp = ss.interpolate(p, **kw)
    assert set(range(5)) <= set(sp.lines)
    assert np.abs(sp.theta[:5]).max() <= 1e-15
    rep = ss.verify(sp, dps=50, certify=True)
    assert rep.verified and rep.certified, rep.failures


@pytest.mark.parametrize("delta, ok", [(2e-16, True), (1e-14, False), (1e-9, False)])
def test_axis_tangent_rows_still_judged(delta, ok):
    """The angle floor is one rounding of a radian, no more: on the straight spans (θ = 0 there) a tangent
    moved by one rounding of a radian still verifies, one 45 such roundings off does not (a floor of 1e3
    rad, or none, would fail one of the two)."""
    import dataclasses

    sp = ss.Spline.from_json(ss.interpolate(_road()).to_json())
    th = np.array(sp.theta, float)
    assert th[3] == 0.0
    th[3] += delta
    rep = ss.verify(dataclasses.replace(sp, theta=th), dps=30)
    assert rep.verified is ok, rep.failures
