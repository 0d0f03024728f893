"""The compiled solve of closed contours: the bordered band LU (no fold), its Newton step against a dense
solve of the general system's Jacobian, the thin route against the general one, verification in mpmath."""

import dataclasses

import numpy as np
import pytest

import symspiral as ss
from symspiral.codegen.whole_solve import compiled_available, compiled_solve
from symspiral.core import fast
from symspiral.core.problem import build_problem

pytestmark = pytest.mark.skipif(not compiled_available()[0], reason="no C compiler: the compiled solve is not built")


def _contour(n, seed, jitter=0.3, aspect=1.5, power=2.5):
    """n points of a superellipse |x/a|^p + |y|^p = 1 at jittered angles, counter-clockwise."""
    rng = np.random.default_rng(seed)
    a = 2 * np.pi * (np.arange(n) + rng.uniform(-jitter, jitter, n)) / n
    c, s = np.cos(a), np.sin(a)
    e = 2 / power
    return np.c_[aspect * np.sign(c) * np.abs(c) ** e, np.sign(s) * np.abs(s) ** e]


def _module_run(q, kind, maxiter):
    """The compiled closed solve on frame points q (closed: q[-1] == q[0]) stopped after maxiter steps."""
    res = compiled_solve(q, family=kind, closed=True, maxiter=maxiter)
    assert res.status in ("converged", "iteration cap"), res.message
    return res


@pytest.mark.parametrize("kind", ["logspiral", "clothoid"])
@pytest.mark.parametrize("n, seed", [(3, 1), (4, 2), (5, 3), (7, 4), (12, 5), (33, 6)])
def test_a_compiled_newton_step_is_the_dense_solve_of_the_general_jacobian(kind, n, seed):
    # the general path's system (numpy kernels, its own row order and scaling) in the same frame: the
    # step J^-1 f does not depend on the rows' order or scale, only the linear algebra is compared
    p = _contour(n, seed)
    c, h = fast._frame(p)
    q = (p - c) / h
    qc = np.vstack([q, q[:1]])
    x0 = _module_run(qc, kind, 0).u
    x1 = _module_run(qc, kind, 1).u
    prob = build_problem(q, closed=True, kind=kind)
    assert len(prob.u0) == len(x0)
    f, J = prob.system("numpy").evaluate(x0)
    dense = np.linalg.solve(J.toarray(), -f)
    step = x1 - x0
    # the line search takes a fraction alpha of the step (1, 1/2, ..., or less where a radius would
    # change sign): the step's direction and size along it are compared
    alpha = float(step @ dense / (dense @ dense))
    assert 0 < alpha <= 1 + 1e-12
    np.testing.assert_allclose(step, alpha * dense, rtol=0, atol=1e-11 * alpha * np.abs(dense).max())


def _fields_equal(a, b):
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape and np.array_equal(x, y, equal_nan=True), f.name
        else:
            assert type(x) is type(y) and x == y, f.name


@pytest.mark.parametrize("kind", ["logspiral", "clothoid", "auto"])
def test_the_thin_closed_route_gives_the_general_compiled_route_to_the_bit(kind):
    # compiled_solve with its checks and result record, then the spline as the open route builds it
    for n, seed, repeat in [(4, 1, False), (10, 2, True), (57, 3, False), (400, 4, True)]:
        p = _contour(n, seed) * 3.7 + np.array([10.0, -4.0])
        if repeat:
            p = np.vstack([p, p[:1]])
        thin, _ = fast.interpolate_compiled(p, {"closed": True, "kind": kind}, 1e-12, 50)
        opts = fast.fast_options({"closed": True, "kind": kind})
        pp = p[:-1] if repeat else p
        c, h = fast._frame(pp)
        pc = np.vstack([pp, pp[:1]])
        res = compiled_solve((pc - c) / h, tol=1e-12, maxiter=50, **opts)
        _fields_equal(thin, fast._spline(res, pc, h, opts))


def test_the_compiled_routes_frame_is_frame_of():
    from symspiral.core.problem import Frame

    rng = np.random.default_rng(3)
    for _ in range(300):
        p = rng.normal(size=(int(rng.integers(3, 9)), 2)) * 10.0 ** rng.uniform(-300, 300) + rng.normal(size=2)
        if rng.random() < 0.2:
            p[:, int(rng.integers(2))] = p[0, 0]  # a vertical or horizontal line of points
        fr = Frame.of(p) if np.abs(p).max() < 1e307 else None
        if fr is None or not np.ptp(p, axis=0).max() > 0:
            continue
        assert fast._frame_scale(p) == fr.scale and not fr.centre.any()
    for bad in ([[0.0, 1.0], [np.nan, 0.0], [1.0, 1.0]], [[0.0, 1.0], [np.inf, 0.0], [1.0, 1.0]],
                [[1.0, 2.0]] * 3):
        assert fast._frame_scale(np.array(bad)) is None and fast._frame(np.array(bad)) is None
    # an extent no power of two exceeds (Frame.of overflows): declined, the general path names the problem
    huge = np.array([[-1e308, 0.0], [1e308, 0.0], [0.0, 1.0]])
    assert fast._frame_scale(huge) is None
    for closed in (True, False):
        assert fast.interpolate_compiled(huge, {"closed": closed}, 1e-12, 50) == (None, None)
        with pytest.raises(ss.InputError):
            ss.interpolate(huge, closed=closed)


def test_closed_contours_declined_by_the_thin_route_go_on_in_the_general_path():
    # two distinct points close nothing: declined, and the general path names the problem
    two = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    assert fast.interpolate_compiled(two, {"closed": True}, 1e-12, 50) == (None, None)
    with pytest.raises(ss.InputError, match="at least 3 distinct points"):
        ss.interpolate(two, closed=True)
    # a triangle of log spirals does not converge in the compiled Newton: its iterate goes on to the
    # general path (which also fails here, saying why), in the layout of the general system, with the
    # steps it took (the failure counts both routes' steps)
    tri = np.array([[0.0, 0.0], [2.0, 0.1], [0.7, 1.5]])
    spline, it = fast.interpolate_compiled(tri, {"closed": True, "kind": "logspiral"}, 1e-12, 50)
    assert spline is None and len(it.u) == len(build_problem(tri, closed=True, kind="logspiral").u0)
    assert 1 <= it.iterations <= 50 and len(it.history) == it.iterations + 1 and not it.restart
    with pytest.raises(ss.ConvergenceError) as exc:
        ss.interpolate(tri, closed=True, kind="logspiral")
    failed = exc.value.result
    assert failed.routes[0] == ("compiled", it.iterations) and failed.residual_history[:it.iterations + 1] == it.history
    assert failed.iterations == sum(k for _, k in failed.routes) > it.iterations


@pytest.mark.parametrize("kind", ["logspiral", "clothoid"])
def test_a_closed_compiled_spline_read_from_its_file_verifies_in_mpmath(kind, tmp_path):
    # 300 points here (a 10,000-point contour takes about 90 s of CPU: benchmarks/bench_closed.py --verify)
    p = _contour(300, 9) * 250.0
    sp = ss.interpolate(p, closed=True, kind=kind)
    path = tmp_path / "closed.json"
    sp.to_json(path)
    back = ss.Spline.from_json(path)
    report = ss.verify(back)
    assert report.verified, report.message
    assert report.converged and report.digits > 8


def _bits_equal(a, b):
    """Every field of two splines equal to the bit (arrays: dtype, shape and bits; the rest: type and value)."""
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            x, y = np.asarray(x), np.asarray(y)
            assert x.dtype == y.dtype and x.shape == y.shape, f.name
            assert np.array_equal(x.view(np.uint64) if x.dtype == float else x,
                                  y.view(np.uint64) if y.dtype == float else y), f.name
        else:
            assert type(x) is type(y) and x == y, f.name


def _closed_sets():
    out = []
    for i, n in enumerate((3, 4, 5, 9, 10, 17, 64, 129, 136, 300, 1000)):  # both sides of numpy's pairwise blocks
        p = _contour(n, 40 + i) * 10.0 ** (i % 5 - 2) + np.array([3.0, -7.0]) * (i % 3)
        out.append(np.vstack([p, p[:1]]) if i % 2 else p)  # the first point repeated at the end, or not
    return out


@pytest.mark.parametrize("kind", ["logspiral", "clothoid", "auto"])
def test_the_one_call_closed_path_is_the_compiled_route_to_the_bit(kind):
    # interpolate(p, closed=True, kind=...) (one call of the engine's thin entry) against the route it
    # replaces (interpolate_compiled: _closed_compiled, then interpolate's loop screens), and against
    # the general compiled route that an option no thin path takes leads to (end_tangents="cubic")
    import warnings

    solved = 0
    for p in _closed_sets():
        thin = fast.interpolate_thin_closed(p, kind, "auto", 1e-12, 50)
        ref, _ = fast.interpolate_compiled(p, {"closed": True, "kind": kind}, 1e-12, 50)
        if thin is None:  # the triangle of log spirals: no convergence in the compiled Newton on either route
            assert ref is None and len(p) == 3, len(p)
            continue
        solved += 1
        _bits_equal(thin[0], ref)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # these contours do not loop: no warning on either route
            a = ss.interpolate(p, closed=True, kind=kind)
            b = ss.interpolate(p, closed=True, kind=kind, end_tangents="cubic")
        _bits_equal(a, b)
        assert a.to_dict() == b.to_dict()
        assert thin[1] is False
    assert solved >= len(_closed_sets()) - 1
    p = _closed_sets()[4]
    ref = ss.interpolate(p, closed=True, kind=kind, end_tangents="cubic")
    for q in (p.tolist(), np.asfortranarray(p), p.astype(">f8"), p[::1, ::-1][:, ::-1]):  # lists, strides, byte order
        _bits_equal(ss.interpolate(q, closed=True, kind=kind), ref)


def test_the_one_call_closed_path_declines_and_screens():
    # a contour whose data turn back at a point (a spike): the clothoid spline doubles back there, so
    # the thin path declines (a span near a loop) or flags it; either way interpolate gives what the
    # general compiled route gives, warnings included
    import warnings

    spike = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, 2.0], [1.6, 2.0], [0.0, 2.0]])
    thin = fast.interpolate_thin_closed(spike, "clothoid", "auto", 1e-12, 50)
    assert thin is None or thin[1] is True
    with warnings.catch_warnings(record=True) as w1:
        warnings.simplefilter("always")
        a = ss.interpolate(spike, closed=True, kind="clothoid")
    with warnings.catch_warnings(record=True) as w2:
        warnings.simplefilter("always")
        b = ss.interpolate(spike, closed=True, kind="clothoid", end_tangents="cubic")
    _bits_equal(a, b)
    assert [str(x.message) for x in w1] == [str(x.message) for x in w2] and w1
    # bad input and options the thin path does not take: the general path, which names the problem
    for bad in ([[0.0, 0.0], [1.0, np.nan], [1.0, 1.0], [0.0, 1.0]], [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]]):
        assert fast.interpolate_thin_closed(np.array(bad), "logspiral", "auto", 1e-12, 50) is None
        with pytest.raises(ss.InputError):
            ss.interpolate(bad, closed=True)
    sq = _contour(8, 1)
    assert fast.interpolate_thin_closed(sq, "lac", "auto", 1e-12, 50) is None
    assert fast.interpolate_thin_closed(sq, np.array(["clothoid"]), "auto", 1e-12, 50) is None
    assert fast.interpolate_thin_closed(sq, "clothoid", "numpy", 1e-12, 50) is None
    assert fast.interpolate_thin_closed(sq.ravel(), "clothoid", "auto", 1e-12, 50) is None
    with pytest.raises(ss.InputError, match="closed must be True or False"):
        ss.interpolate(sq, closed="yes")
    _bits_equal(ss.interpolate(sq, closed=True, kind="clothoid", tol=1e-10),
                ss.interpolate(sq, closed=True, kind="clothoid", tol=1e-10, end_tangents="cubic"))


def _closed_layout_system(n, rng):
    """A random matrix of the closed contour's layout (the seam's rows at 0 and 1: columns 0 | 3 n and 1 | 3 n + 1;
    span i's rows at 3 i + 2 .. 3 i + 4, columns 3 i .. 3 i + 4), dense and in ws_step's band storage."""
    N, M = 3 * n + 2, 3 * n
    A = np.zeros((N, N))
    A[0, [0, M]] = rng.normal(size=2)
    A[1, [1, M + 1]] = rng.normal(size=2)
    for i in range(n):
        A[3 * i + 2:3 * i + 5, 3 * i:3 * i + 5] = rng.normal(size=(3, 5))
    ab, bd = np.zeros(M * 11), np.zeros(2 * N)
    for i, j in zip(*np.nonzero(A)):
        if j < M:
            ab[6 + i - j + j * 11] = A[i, j]
        else:
            bd[(j - M) * N + i] = A[i, j]
    return A, ab, bd


@pytest.mark.skipif(not compiled_available()[0], reason="no compiled whole solve here")
@pytest.mark.parametrize("family", ["logspiral", "clothoid"])
def test_closed_band_extents_are_the_full_width(family):
    # the closed solve's LU over its rows' extents (ws_bordered_lu_closed) against the full-width LU: the same
    # doubles, and the system solved (numpy's dense solve as the independent check)
    from symspiral.codegen.whole_solve import _module_or_reason

    mod = _module_or_reason(family)[0]
    rng = np.random.default_rng(31)
    for n in (3, 4, 5, 7, 20, 101):
        for _ in range(20):
            A, ab, bd = _closed_layout_system(n, rng)
            b = rng.normal(size=len(A))
            out = []
            for full in (True, False):
                x, a1, d1 = b.copy(), ab.copy(), bd.copy()
                assert mod._bordered_solve(a1, d1, x, full) == 0
                out.append((x, a1, d1))
            for u, v in zip(out[0], out[1]):
                assert np.array_equal(u, v)
            x = out[1][0]
            assert np.allclose(A @ x, b, rtol=0, atol=1e-9 * np.abs(A).max() * max(1.0, np.abs(x).max()))
            assert np.allclose(x, np.linalg.solve(A, b), rtol=1e-6, atol=1e-6 * np.abs(x).max())
    A, ab, bd = _closed_layout_system(5, rng)  # a zero column: the same pivot reported
    ab[3 * 11:4 * 11] = 0.0  # column 3 (rho_1) in no row
    infos = [mod._bordered_solve(ab.copy(), bd.copy(), np.ones(17), full) for full in (True, False)]
    assert infos[0] == infos[1] != 0
