"""The benchmark suite (``python benchmarks/run_all.py``), measured side by side in one run on this machine.

Four parts (the scripts in ``benchmarks/`` call the same functions):

a. **solves** of a Fig.-2-size (7 points) and a 50-point spline: symspiral per kernel back end,
   ``scipy.optimize.root(method="hybr")`` with a finite-difference Jacobian on the same residuals,
   Raph Levien's Spiro (``libspiro``, ctypes ``run_spiro``, G2 ``'c'`` points) and the ``clothoids``
   package (``ClothoidList().build_G1``) on the same points — different curves, the same job, so
   the comparison is time per span;
b. **scaling** n = 10 … 100,000 (1,000,000 with ``--full``): time, peak traced memory, iterations;
c. **kernel throughput** (spans per second, residual + Jacobian) per back end against a hand-written
   C loop evaluating only the kernel's transcendental calls;
d. **high precision**: :func:`symspiral.verify` time at 30, 50 and 100 digits.

Timings are the best of several repeats (the minimum is the least disturbed by other load).
Results go to ``benchmarks/results/bench-<date>.md`` and ``latest.md`` (a table per part and the
targets met or missed, with ratios) and ``scaling.png``.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import datetime as _dt
import gc
import os
import platform
import sys
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np

__all__ = ["run_benchmarks", "bench_solves", "bench_scaling", "bench_kernels", "bench_verify",
           "spiral_points", "machine_info", "machine_line", "load_average", "fmt_t", "interleaved", "python_calls",
           "Spiro", "libspiro", "script_arguments", "table_head", "table_row", "write_results"]


# ----------------------------------------------------------------------------- helpers
def spiral_points(n_points: int, turns: float = 1.5, b: float = 0.2) -> np.ndarray:
    """``n_points`` points on the log spiral r = e^{bλ}, λ ∈ [0, 2π·turns] (turning left)."""
    lam = np.linspace(0.0, 2 * np.pi * turns, n_points)
    r = np.exp(b * lam)
    return np.c_[r * np.cos(lam), r * np.sin(lam)]


def fig2_points() -> np.ndarray:
    """7 points of the size of Kuroda et al.'s Fig. 2 (a spiral, as ``examples/spiral.csv`` begins)."""
    lam = np.linspace(0.0, 2 * np.pi * 1.0, 7)
    r = 1.0 + 0.35 * lam
    return np.c_[r * np.cos(lam), r * np.sin(lam)]


def noisy_or_exact(q: np.ndarray, noise: float, tolrel: float, rng) -> tuple:
    """The sweeps' data and tol: with ``noise`` (a fraction of the diagonal) normal noise of that σ added and
    tol = 3σ, else the exact points and tol = ``tolrel`` of the diagonal."""
    diag = float(np.hypot(*np.ptp(q, axis=0)))
    if noise:
        return q + rng.normal(0, noise * diag, q.shape), 3 * noise * diag
    return q, tolrel * diag


def best_time(fn, *, budget: float = 0.5, max_repeats: int = 200, min_repeats: int = 3) -> float:
    """Best wall time of ``fn()`` over repeats within about ``budget`` seconds."""
    best = np.inf
    t_start = time.perf_counter()
    k = 0
    while k < min_repeats or (time.perf_counter() - t_start < budget and k < max_repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
        k += 1
    return best


def machine_info(load: bool = True) -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    import scipy

    try:
        load = ", load average %.1f" % os.getloadavg()[0] if load else ""
    except OSError:
        load = ""
    return (f"{cpu}, {os.cpu_count()} cores{load}; {platform.system()} {platform.release()}; "
            f"Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}")


def load_average() -> str:
    """The load average (1, 5, 15 minutes) as "a, b, c", or "unknown"."""
    try:
        return ", ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "unknown"


def machine_line(load_before: str | None = None) -> str:
    """The machine line of a results file: :func:`machine_info` and the C compiler, with the load
    average (1, 5, 15 min) before the run (``load_before``, from :func:`load_average`) and now."""
    import subprocess

    cc = os.environ.get("CC", "cc")
    try:
        ccv = subprocess.run([cc, "--version"], capture_output=True, text=True, timeout=30).stdout.splitlines()[0]
    except (OSError, IndexError, subprocess.SubprocessError):
        ccv = cc
    load = f"load average (1, 5, 15 min) before {load_before}, after {load_average()}" if load_before else \
        f"load average (1, 5, 15 min) {load_average()}"
    return f"{machine_info(load=False)}; {ccv}; {load}"


def fmt_t(t: float) -> str:
    """A time in µs or ms (— where not finite)."""
    if not np.isfinite(t):
        return "—"
    return f"{t * 1e3:.2f} ms" if t >= 1e-3 else f"{t * 1e6:.1f} µs"


def interleaved(fns: dict, reps: int, target: float = 0.004, clock=time.process_time) -> dict:
    """Median CPU time per call of each ``fns[name]()``, side by side: each repetition runs every
    function once in a rotating order, in batches of about ``target`` seconds (the batch size calibrated
    per function); ``clock`` the CPU clock (``time.process_time``, or ``time.thread_time``)."""
    import statistics

    batch = {}
    for name, f in fns.items():
        f()
        t = clock()
        f()
        batch[name] = max(1, int(target / max(clock() - t, 1e-7)))
    times = {name: [] for name in fns}
    names = list(fns)
    for r in range(reps):
        for name in names[r % len(names):] + names[: r % len(names)]:
            f, k = fns[name], batch[name]
            t = clock()
            for _ in range(k):
                f()
            times[name].append((clock() - t) / k)
    return {name: statistics.median(v) for name, v in times.items()}


def python_calls(f) -> int:
    """Python-level calls (Python functions and C functions called from Python) that ``f()`` makes,
    counted with ``sys.setprofile``."""
    n = [0]

    def prof(frame, event, arg):
        if event in ("call", "c_call"):
            n[0] += 1

    sys.setprofile(prof)
    try:
        f()
    finally:
        sys.setprofile(None)
    return n[0] - 1  # the setprofile(None) call itself


# ----------------------------------------------------------------------------- the scripts' command line and tables
def script_arguments(doc: str, results: str, argv=None, quick: str | None = None, flags: dict | None = None):
    """The options every ``bench_*.py`` script takes: ``--quick`` (``quick``: what it leaves out), the
    store-true ``flags`` (``{"--verify": "its help"}``) and ``--out FILE`` (default ``benchmarks/results/<results>``);
    the description is the first line of the script's docstring ``doc``."""
    import argparse

    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help=quick)
    for flag, text in (flags or {}).items():
        ap.add_argument(flag, action="store_true", help=text)
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results" / results))
    return ap.parse_args(argv)


def libspiro() -> "Spiro":
    """libspiro loaded through ctypes, or the script ends with one line saying what to install."""
    lib, why = _spiro()
    if lib is None:
        sys.exit(why)
    return lib


def table_head(columns, align: str) -> list[str]:
    """A Markdown table's header and alignment lines; ``align`` holds one ``l`` (left) or ``r`` (right) per column."""
    if len(align) != len(columns) or set(align) - {"l", "r"}:
        raise ValueError(f"align {align!r}: one 'l' or 'r' for each of the {len(columns)} columns")
    return [table_row(*columns), table_row(*("---:" if a == "r" else "---" for a in align))]


def table_row(*cells) -> str:
    """One Markdown table row of ``cells`` (each as ``str`` gives it)."""
    return "| " + " | ".join(str(c) for c in cells) + " |"


def write_results(path, text: str) -> None:
    """Write a results file (its folder made if missing) and say where."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    print(f"wrote {path}")


def available_backends() -> list[str]:
    from symspiral.codegen.c_backend import find_compiler

    out = ["numpy"]
    if find_compiler() is not None:
        out.append("c")
    try:
        import symengine  # noqa: F401

        out.append("symengine")
    except ImportError:
        pass
    return out


# ----------------------------------------------------------------------------- peers
class _Spiro:
    """libspiro through ctypes: ``run_spiro`` on Spiro control points of any type (``v c o [ ] { }``),
    open (``{`` … ``}``) or closed contours; the solved segments (``spiro_seg``) as arrays, their exact
    geometry, and ``spiro_to_bpath``'s Béziers through a bezctx of Python callbacks.

    Struct layouts follow libspiro's public ``spiro.h`` / ``bezctx.h`` (``spiro_seg`` carries a trailing
    ``l`` since the 0.5 releases; checked in :meth:`run` against the input points).
    """

    def __init__(self):
        name = ctypes.util.find_library("spiro") or "libspiro.so.1"
        self.lib = ctypes.CDLL(name)
        dbl = ctypes.c_double

        class CP(ctypes.Structure):
            _fields_ = [("x", dbl), ("y", dbl), ("ty", ctypes.c_char)]

        class Seg(ctypes.Structure):
            _fields_ = [("x", dbl), ("y", dbl), ("ty", ctypes.c_char), ("bend_th", dbl), ("ks", dbl * 4),
                        ("seg_ch", dbl), ("seg_th", dbl), ("l", dbl)]

        class BezCtx(ctypes.Structure):
            pass

        pb = ctypes.POINTER(BezCtx)
        self._cb_types = dict(
            moveto=ctypes.CFUNCTYPE(None, pb, dbl, dbl, ctypes.c_int),
            lineto=ctypes.CFUNCTYPE(None, pb, dbl, dbl),
            quadto=ctypes.CFUNCTYPE(None, pb, dbl, dbl, dbl, dbl),
            curveto=ctypes.CFUNCTYPE(None, pb, dbl, dbl, dbl, dbl, dbl, dbl),
            mark_knot=ctypes.CFUNCTYPE(None, pb, ctypes.c_int))
        BezCtx._fields_ = list(self._cb_types.items())
        self.CP, self.Seg, self.BezCtx = CP, Seg, BezCtx
        self.lib.run_spiro.restype = ctypes.c_void_p
        self.lib.run_spiro.argtypes = [ctypes.POINTER(CP), ctypes.c_int]
        self.lib.free_spiro.argtypes = [ctypes.c_void_p]
        self.lib.free_spiro.restype = None
        self.lib.spiro_to_bpath.argtypes = [ctypes.c_void_p, ctypes.c_int, pb]
        self.lib.spiro_to_bpath.restype = None

    def points(self, p, types=None):
        """A ``spiro_cp`` array of the points ``p`` (n, 2): ``types`` one letter per point, or None for
        an open curve of G2 points (``{``, ``c`` …, ``}``)."""
        n = len(p)
        arr = (self.CP * n)()
        if types is None:
            types = "{" + "c" * (n - 2) + "}"
        if len(types) != n:
            raise ValueError(f"{len(types)} types for {n} points")
        for i, (x, y) in enumerate(p):
            arr[i].x, arr[i].y, arr[i].ty = float(x), float(y), types[i].encode("ascii")
        return arr

    def solve(self, arr, n, strict: bool = True):
        """``run_spiro`` + ``free_spiro`` (what the timings call); raises when libspiro fails (or,
        with ``strict=False``, returns False: the time to fail is timed too)."""
        s = self.lib.run_spiro(arr, n)
        if not s:
            if strict:
                raise RuntimeError("run_spiro failed")
            return False
        self.lib.free_spiro(s)
        return True

    @staticmethod
    def n_segments(arr, n) -> int:
        return n - 1 if arr[0].ty == b"{" else n

    def run(self, arr, n):
        """The solved segments as arrays (``x, y, ty, bend_th, ks (m, 4), seg_ch, seg_th`` of the m
        segments, m = n − 1 open, n closed; ``x, y`` hold m + 1 entries), or None when libspiro does
        not converge."""
        ptr = self.lib.run_spiro(arr, n)
        if not ptr:
            return None
        m = self.n_segments(arr, n)
        try:
            seg = ctypes.cast(ptr, ctypes.POINTER(self.Seg))
            out = dict(x=np.array([seg[i].x for i in range(m + 1)]), y=np.array([seg[i].y for i in range(m + 1)]),
                       ty="".join(seg[i].ty.decode("latin-1") for i in range(m + 1)),
                       bend_th=np.array([seg[i].bend_th for i in range(m)]),
                       ks=np.array([list(seg[i].ks) for i in range(m)]).reshape(m, 4),
                       seg_ch=np.array([seg[i].seg_ch for i in range(m)]),
                       seg_th=np.array([seg[i].seg_th for i in range(m)]))
        finally:
            self.lib.free_spiro(ptr)
        xin = np.array([[arr[i % n].x, arr[i % n].y] for i in range(m + 1)])
        if not np.allclose(np.c_[out["x"], out["y"]], xin, rtol=0, atol=1e-9 * (1 + np.abs(xin).max())):
            raise RuntimeError("spiro_seg layout does not match this libspiro (segment points differ from the input)")
        return out

    def beziers(self, arr, n):
        """``spiro_to_bpath`` output: a list of ``(kind, array of points)`` with kind ``"M"``, ``"L"``,
        ``"Q"`` or ``"C"`` (each array starts at the previous end point), or None when libspiro fails."""
        ptr = self.lib.run_spiro(arr, n)
        if not ptr:
            return None
        out, cur = [], [None]

        def moveto(bc, x, y, is_open):
            out.append(("M", np.array([[x, y]])))
            cur[0] = (x, y)

        def lineto(bc, x, y):
            out.append(("L", np.array([cur[0], (x, y)])))
            cur[0] = (x, y)

        def quadto(bc, x1, y1, x2, y2):
            out.append(("Q", np.array([cur[0], (x1, y1), (x2, y2)])))
            cur[0] = (x2, y2)

        def curveto(bc, x1, y1, x2, y2, x3, y3):
            out.append(("C", np.array([cur[0], (x1, y1), (x2, y2), (x3, y3)])))
            cur[0] = (x3, y3)

        def mark_knot(bc, k):
            pass

        cbs = dict(moveto=moveto, lineto=lineto, quadto=quadto, curveto=curveto, mark_knot=mark_knot)
        keep = {k: self._cb_types[k](f) for k, f in cbs.items()}  # alive until spiro_to_bpath returns
        ctx = self.BezCtx(**keep)
        try:
            self.lib.spiro_to_bpath(ptr, n, ctypes.byref(ctx))  # n points: n − 1 segments open ('}' last), n closed
        finally:
            self.lib.free_spiro(ptr)
        return out

    @staticmethod
    def sample(segs, num: int = 256, gauss: int = 8):
        """Exact geometry of solved segments: per segment ``num`` + 1 samples of arclength, point and
        curvature, arrays (m, num + 1), (m, num + 1, 2), (m, num + 1), and each segment's length (m,).

        A Spiro segment is, on the unit-length parameter u ∈ [−½, ½], the curve with tangent angle
        θ(u) = k₀u + k₁u²/2 + k₂u³/6 + k₃u⁴/24, scaled and rotated so that its chord is the segment's
        (``seg_ch`` at angle ``seg_th``); its curvature is θ'(u)/L with L = seg_ch / |unit chord|.
        Positions are integrated by composite Gauss–Legendre (``gauss`` nodes per sample interval).
        """
        ks = segs["ks"]
        m = len(ks)
        u = np.linspace(-0.5, 0.5, num + 1)
        g, w = np.polynomial.legendre.leggauss(gauss)
        h = u[1] - u[0]
        un = (u[:-1, None] + 0.5 * h * (g[None, :] + 1)).ravel()  # nodes, (num * gauss,)

        def theta(v):
            return v * (ks[:, 0:1] + v * (ks[:, 1:2] / 2 + v * (ks[:, 2:3] / 6 + v * ks[:, 3:4] / 24)))

        e = np.exp(1j * theta(un[None, :])).reshape(m, num, gauss)
        dz = 0.5 * h * (e * w).sum(axis=2)
        z = np.concatenate([np.zeros((m, 1), complex), np.cumsum(dz, axis=1)], axis=1)  # unit curve, (m, num+1)
        chord = z[:, -1]
        L = segs["seg_ch"] / np.abs(chord)
        rot = np.exp(1j * (segs["seg_th"] - np.angle(chord)))
        p0 = segs["x"][:m] + 1j * segs["y"][:m]
        zz = p0[:, None] + (L * rot)[:, None] * z
        dth = ks[:, 0:1] + u * (ks[:, 1:2] + u * (ks[:, 2:3] / 2 + u * ks[:, 3:4] / 6))
        kappa = dth / L[:, None]
        s = L[:, None] * (u + 0.5)
        return s, np.stack([zz.real, zz.imag], axis=-1), kappa, L


Spiro = _Spiro  # the public name (one libspiro binding for every benchmark)


def _spiro():
    try:
        return _Spiro(), ""
    except OSError as exc:
        return None, f"libspiro not loadable ({exc}); on Debian: apt-get install libspiro1"


def _clothoids():
    try:
        import Clothoids

        return Clothoids, ""
    except ImportError:
        return None, "the clothoids package is not installed (pip install clothoids)"


def _captured_start(points, backend="numpy"):
    """The system and the Newton start ``interpolate`` builds for these points."""
    from symspiral.core.problem import build_problem

    prob = build_problem(points, kind="logspiral")
    return prob.system(backend), prob.u0


def _hybr_solver(points):
    """What a user without the toolkit writes: residuals in numpy, scipy's hybrid Powell with a
    finite-difference Jacobian.  Residual-only kernel (lambdify of the same derived expressions)."""
    from scipy.optimize import root

    from symspiral.codegen.bundle import make_bundle
    from symspiral.symbolic import derive

    system, u0 = _captured_start(points)
    d = derive("logspiral")
    res_k = make_bundle(d.args, {"residual": d.residuals}, "numpy")
    n = system.layout.n
    cols_t, dp, scale = system.span_cols.T, system.dp, system.row_scale

    def fun(u):
        V = u[cols_t]
        f = np.empty(system.n_equations)
        f[: 3 * n] = res_k(*V, dp[:, 0], dp[:, 1])["residual"].T.ravel() * scale
        for kind, idx, cols, params, *_ in system._groups:
            args = [u[cols[:, j]] for j in range(cols.shape[1])] + [params[:, j] for j in range(params.shape[1])]
            f[idx] = kind.kernel(*args)["value"]
        return f

    def solve():
        return root(fun, u0, method="hybr", options={"xtol": 1e-13})

    return solve


# ----------------------------------------------------------------------------- a. solves
def bench_solves(sizes=(7, 50), budget: float = 0.5, backends=None) -> dict:
    """Time per solve and per span of symspiral (each back end) and the peers at each size."""
    import symspiral as ss

    backends = backends or available_backends()
    spiro, spiro_why = _spiro()
    clothoids, cl_why = _clothoids()
    rows = []
    for npts in sizes:
        p = fig2_points() if npts == 7 else spiral_points(npts)
        spans = npts - 1
        for bk in backends:
            sp = ss.interpolate(p, backend=bk)
            t = best_time(lambda: ss.interpolate(p, backend=bk), budget=budget)
            rows.append({"n": npts, "solver": f"symspiral ({bk})", "time": t, "per_span": t / spans,
                         "iterations": sp.iterations, "note": f"residual {sp.residual:.1e}"})
        solve = _hybr_solver(p)
        sol = solve()
        t = best_time(solve, budget=budget, max_repeats=20)
        rows.append({"n": npts, "solver": "scipy root(hybr), FD Jacobian", "time": t, "per_span": t / spans,
                     "iterations": int(sol.nfev), "note": f"{'converged' if sol.success else 'failed'}, "
                                                           f"{sol.nfev} residual evaluations"})
        if spiro is not None:
            arr = spiro.points(p)
            t = best_time(lambda: spiro.solve(arr, npts), budget=budget)
            rows.append({"n": npts, "solver": "libspiro run_spiro (C)", "time": t, "per_span": t / spans,
                         "iterations": None, "note": "G2 Euler-spiral spline"})
        if clothoids is not None:
            x, y = list(p[:, 0]), list(p[:, 1])

            def g1():
                c = clothoids.ClothoidList()
                c.build_G1(x, y)

            t = best_time(g1, budget=budget)
            rows.append({"n": npts, "solver": "Clothoids build_G1 (C++)", "time": t, "per_span": t / spans,
                         "iterations": None, "note": "G1 clothoid spline"})
    return {"rows": rows, "notes": [w for w in (spiro_why, cl_why) if w]}


# ----------------------------------------------------------------------------- b. scaling
def _peak_memory(fn) -> float:
    gc.collect()
    tracemalloc.start()
    try:
        fn()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak


def bench_scaling(sizes=(10, 100, 1000, 10_000, 100_000), backend: str = "c", budget: float = 0.3,
                  peers: bool = True, hybr_max: int = 100) -> dict:
    """Time, peak traced memory and iterations of one solve per size, for symspiral and the peers."""
    import symspiral as ss

    spiro, _ = _spiro() if peers else (None, "")
    clothoids, _ = _clothoids() if peers else (None, "")
    rows = []
    for npts in sizes:
        p = spiral_points(npts)
        spans = npts - 1
        holder = {}

        def solve():
            holder["s"] = ss.interpolate(p, backend=backend)

        t = best_time(solve, budget=budget, max_repeats=50, min_repeats=1 if npts >= 100_000 else 3)
        mem = _peak_memory(solve) if npts <= 100_000 else float("nan")
        s = holder["s"]
        rows.append({"n": npts, "solver": f"symspiral ({backend})", "time": t, "per_span": t / spans,
                     "memory": mem, "iterations": s.iterations})
        if peers and spiro is not None:
            arr = spiro.points(p)
            t = best_time(lambda: spiro.solve(arr, npts), budget=budget, max_repeats=50, min_repeats=1)
            mem = _peak_memory(lambda: spiro.solve(arr, npts))
            rows.append({"n": npts, "solver": "libspiro", "time": t, "per_span": t / spans, "memory": mem,
                         "iterations": None})
        if peers and clothoids is not None:
            x, y = list(p[:, 0]), list(p[:, 1])

            def g1():
                c = clothoids.ClothoidList()
                c.build_G1(x, y)

            t = best_time(g1, budget=budget, max_repeats=50, min_repeats=1)
            rows.append({"n": npts, "solver": "Clothoids G1", "time": t, "per_span": t / spans,
                         "memory": _peak_memory(g1), "iterations": None})
        if peers and npts <= hybr_max:
            solve_h = _hybr_solver(p)
            box = {}
            t = best_time(lambda: box.__setitem__("sol", solve_h()), budget=budget, max_repeats=5, min_repeats=1)
            mem = _peak_memory(solve_h) if npts <= 100 else float("nan")  # one 1,000-point run is ~2 minutes
            rows.append({"n": npts, "solver": "scipy hybr FD", "time": t, "per_span": t / spans,
                         "memory": mem, "iterations": int(box["sol"].nfev)})
    return {"rows": rows}


# ----------------------------------------------------------------------------- c. kernels
_TRANSCENDENTAL = ("log1p", "expm1", "log", "exp", "sin", "cos", "pow")


def _transcendental_counts(source: str) -> dict:
    import re

    body = source[source.rindex("for (int64_t j"):]  # the kernel loop, after the prelude
    counts = {}
    for fn in _TRANSCENDENTAL:
        c = len(re.findall(r"(?<![\w.])" + fn + r"\(", body))
        if c:
            counts[fn] = c
    # the special functions inline one log/log1p each on their usual branch
    for sf, inner in (("symspiral_logdiv3", "log"), ("logdiv", "log"), ("dlogdiv_a", "log"), ("dlogdiv_b", "log"), ("log1p_x", "log1p"),
                      ("dlog1p_x", "log1p"), ("powm1_x", "log1p"), ("expm1_x", "expm1")):
        c = len(re.findall(r"(?<![\w.])" + sf + r"\w*\(", body))
        if c:
            counts[inner] = counts.get(inner, 0) + c
    return counts


def _transcendental_loop(counts: dict):
    """Compile a C loop making exactly these calls per span on varied inputs; returns a timer."""
    from symspiral.codegen.c_backend import compile_library

    calls = []
    for fn, c in counts.items():
        for k in range(c):
            arg = f"(x[i] + {0.013 * (k + 1)!r})"
            calls.append(f"acc += {fn}({arg}, 0.5);" if fn == "pow" else f"acc += {fn}({arg});")
    code = ("#include <math.h>\n#include <stdint.h>\n"
            "void transcendental_loop(int64_t m, const double *x, double *out) {\n"
            "    for (int64_t i = 0; i < m; ++i) {\n        double acc = 0.0;\n        "
            + "\n        ".join(calls) + "\n        out[i] = acc;\n    }\n}\n")
    lib = ctypes.CDLL(str(compile_library(code, stem="transcendental_loop")))
    f = lib.transcendental_loop
    f.restype = None
    f.argtypes = [ctypes.c_int64, ctypes.c_void_p, ctypes.c_void_p]
    return f


def bench_kernels(m: int = 100_000, families=("logspiral", "clothoid"), budget: float = 0.5, backends=None) -> dict:
    """Spans per second of the span kernel (residual + Jacobian) per back end, and the transcendental limit."""
    from symspiral.codegen.kernels import family_kernels

    backends = backends or available_backends()
    rng = np.random.default_rng(0)
    rows = []
    for fam in families:
        a = rng.uniform(0.5, 3.0, m)
        b = a * rng.uniform(0.3, 3.0, m)
        L = rng.uniform(0.2, 2.0, m)
        X = np.ascontiguousarray(np.stack([a, b, L, rng.uniform(-3, 3, m), rng.uniform(-3, 3, m),
                                           rng.uniform(-1, 1, m), rng.uniform(-1, 1, m)]))
        # CPU time, medians of repeats interleaved over the back ends, on two alternating argument sets:
        # the numpy clothoid twins reuse an evaluation on equal arguments, which repeating one call would
        # measure instead of the kernel
        X2 = X.copy()
        X2[2] *= 1 - 1e-9
        ks = {bk: family_kernels(fam, bk) for bk in backends}
        once = 0.0
        for k in ks.values():
            k.span_stacked(X)  # warm (compilation)
            t0 = time.thread_time()
            k.span_stacked(X2)
            once += time.thread_time() - t0
        reps = int(min(30, max(5, budget / max(once, 1e-9))))
        times: dict = {bk: [] for bk in ks}
        # each back end its own two argument sets, used in turn: no call ever finds its arguments in the
        # twins' cache (a back end that fell back to numpy shares numpy's twins)
        own = {}
        for i, bk in enumerate(ks):
            pair = (X.copy(), X.copy())
            pair[0][2] *= 1 + (2 * i + 1) * 1e-9
            pair[1][2] *= 1 + (2 * i + 2) * 1e-9
            own[bk] = pair
        for r in range(reps):
            for bk in (list(ks) if r % 2 == 0 else list(ks)[::-1]):
                t0 = time.thread_time()
                ks[bk].span_stacked(own[bk][r % 2])
                times[bk].append(time.thread_time() - t0)
        for bk in ks:
            t = float(np.median(times[bk]))
            got = getattr(ks[bk], "backend", bk)
            label = bk if got == bk else f"{bk} (unavailable: {got} used)"
            rows.append({"family": fam, "backend": label, "time": t, "rate": m / t})
        if "c" in backends:
            kc = family_kernels(fam, "c")
            counts = _transcendental_counts(kc._span.source)
            if kc.method == "quadrature":  # per span: the nodes of the panels used, plus the end heading
                nodes = 16 * kc.panels(a, b, L) + 1
                counts = {fn: c * nodes for fn, c in counts.items()}
            loop = _transcendental_loop(counts)
            xin = rng.uniform(0.5, 2.0, m)
            out = np.empty(m)
            t = best_time(lambda: loop(m, xin.ctypes.data, out.ctypes.data), budget=budget, max_repeats=30)
            rows.append({"family": fam, "backend": "transcendental limit (C)", "time": t, "rate": m / t,
                         "calls": ", ".join(f"{c}×{fn}" for fn, c in counts.items())})
    return {"rows": rows, "m": m}


# ----------------------------------------------------------------------------- d. verification
def bench_verify(dps_list=(30, 50, 100), npts: int = 7) -> dict:
    import symspiral as ss

    p = fig2_points() if npts == 7 else spiral_points(npts)
    sp = ss.interpolate(p)
    rows = []
    for dps in dps_list:
        t0 = time.perf_counter()
        rep = ss.verify(sp, dps=dps)
        t = time.perf_counter() - t0
        rows.append({"dps": dps, "time": t, "verified": bool(getattr(rep, "verified", False)),
                     "digits": getattr(rep, "digits", None)})
    return {"rows": rows, "n": npts}


# ----------------------------------------------------------------------------- report
def _fmt_t(t: float) -> str:
    if not np.isfinite(t):
        return "–"
    if t < 1e-3:
        return f"{t * 1e6:.1f} µs"
    if t < 1:
        return f"{t * 1e3:.2f} ms"
    return f"{t:.2f} s"


def _fmt_mem(b: float) -> str:
    if not np.isfinite(b):
        return "–"
    return f"{b / 2**20:.1f} MiB" if b >= 2**20 else f"{b / 2**10:.0f} KiB"


def _targets(res: dict) -> list[str]:
    """Met/missed lines for the issue's targets, with ratios."""
    out = []
    solves = res.get("solves", {}).get("rows", [])
    scaling = res.get("scaling", {}).get("rows", [])
    kern = res.get("kernels", {}).get("rows", [])

    def pick(rows, n, prefix):
        c = [r for r in rows if r["n"] == n and r["solver"].startswith(prefix)]
        return min((r["time"] for r in c), default=None)

    def line(ok, text):
        out.append(f"- {'**met**' if ok else '**missed**'}: {text}")

    t_sym50, t_h50 = pick(solves, 50, "symspiral"), pick(solves, 50, "scipy")
    if t_sym50 and t_h50:
        line(t_h50 / t_sym50 >= 20, f"50 points ≥ 20× faster than scipy hybr + FD Jacobian: {t_h50 / t_sym50:.1f}×")
    for n in (10_000, 100_000, 1_000_000):
        ts, tl = pick(scaling, n, "symspiral"), pick(scaling, n, "libspiro")
        if ts and tl:
            line(ts <= tl, f"n = {n:,}: time per span ≤ libspiro's: {ts / (n - 1) * 1e6:.2f} µs vs "
                           f"{tl / (n - 1) * 1e6:.2f} µs (ratio {ts / tl:.2f})")
    ts, tl = pick(scaling, 10, "symspiral"), pick(scaling, 10, "libspiro")
    if ts and tl:
        line(ts <= 5 * tl, f"10 points within 5× of libspiro: {ts / tl:.1f}× ({_fmt_t(ts)} vs {_fmt_t(tl)})")
    t4, t5 = pick(scaling, 10_000, "symspiral"), pick(scaling, 100_000, "symspiral")
    if t4 and t5:
        line(t5 / t4 <= 12, f"time(100,000)/time(10,000) ≤ 12: {t5 / t4:.1f}")
    for fam in dict.fromkeys(r["family"] for r in kern):
        rate = {r["backend"]: r["rate"] for r in kern if r["family"] == fam}
        if "c" in rate and "numpy" in rate:
            line(rate["c"] >= 3 * rate["numpy"], f"{fam}: C kernel ≥ 3× numpy's throughput: {rate['c'] / rate['numpy']:.1f}×")
        lim = rate.get("transcendental limit (C)")
        if "c" in rate and lim:
            line(rate["c"] >= lim / 2, f"{fam}: C kernel within 2× of the transcendental limit: "
                                      f"{lim / rate['c']:.2f}× slower than the limit")
    return out


def report_markdown(res: dict, machine: str, elapsed: float, mode: str) -> str:
    lines = [f"# symspiral benchmarks ({mode})", "",
             f"Run {res['date']} on {machine}; all figures measured in this one run ({elapsed:.0f} s).", ""]
    if "solves" in res:
        lines += ["## a. Solves: time per spline and per span", "",
                  "Different curves, the same job (a fair curve through the points): compare time per span.", "",
                  "| points | solver | time | per span | iterations / evaluations | note |",
                  "| ---: | --- | ---: | ---: | ---: | --- |"]
        for r in res["solves"]["rows"]:
            it = "" if r["iterations"] is None else str(r["iterations"])
            lines.append(f"| {r['n']} | {r['solver']} | {_fmt_t(r['time'])} | {_fmt_t(r['per_span'])} | {it} | {r['note']} |")
        for n in res["solves"].get("notes", []):
            lines.append(f"\n{n}")
        lines.append("")
    if "scaling" in res:
        lines += ["## b. Scaling", "", "| points | solver | time | per span | peak traced memory | iterations |",
                  "| ---: | --- | ---: | ---: | ---: | ---: |"]
        for r in res["scaling"]["rows"]:
            it = "" if r["iterations"] is None else str(r["iterations"])
            lines.append(f"| {r['n']:,} | {r['solver']} | {_fmt_t(r['time'])} | {_fmt_t(r['per_span'])} | "
                         f"{_fmt_mem(r['memory'])} | {it} |")
        lines += ["", "Peak memory is what Python's tracemalloc sees (numpy buffers included; libspiro's and "
                      "Clothoids' C allocations are not traced).", ""]
    if "kernels" in res:
        lines += [f"## c. Kernel throughput ({res['kernels']['m']:,} spans per call, residual + 3×5 Jacobian)", "",
                  "| family | back end | time per call | spans per second | calls per span |",
                  "| --- | --- | ---: | ---: | --- |"]
        for r in res["kernels"]["rows"]:
            lines.append(f"| {r['family']} | {r['backend']} | {_fmt_t(r['time'])} | {r['rate']:.3g} | {r.get('calls', '')} |")
        lines += ["", "Back ends: CPU time, median of repeats interleaved over the back ends, each on its own two "
                      "alternating argument sets (a repeated identical call would let the numpy clothoid twins "
                      "reuse their last evaluation); the transcendental limit: best wall time of a loop of those libm calls.", ""]
    if "verify" in res:
        lines += [f"## d. High precision: `symspiral.verify` of a {res['verify']['n']}-point spline", "",
                  "| dps | time | verified |", "| ---: | ---: | --- |"]
        for r in res["verify"]["rows"]:
            lines.append(f"| {r['dps']} | {_fmt_t(r['time'])} | {r['verified']} |")
        lines.append("")
    tg = _targets(res)
    if tg:
        lines += ["## Targets", ""] + tg + [""]
    return "\n".join(lines)


def plot_results(res: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    rows = res.get("scaling", {}).get("rows", [])
    for solver in dict.fromkeys(r["solver"] for r in rows):
        rs = [r for r in rows if r["solver"] == solver]
        axes[0].loglog([r["n"] for r in rs], [r["per_span"] * 1e6 for r in rs], "o-", label=solver)
    axes[0].set_xlabel("points")
    axes[0].set_ylabel("µs per span")
    axes[0].set_title("time per span")
    axes[0].legend(fontsize=8)
    axes[0].grid(True, which="both", alpha=0.3)
    kr = res.get("kernels", {}).get("rows", [])
    if kr:
        labels = [f"{r['family']}\n{r['backend'].replace('transcendental limit (C)', 'limit')}" for r in kr]
        axes[1].bar(range(len(kr)), [r["rate"] for r in kr], color="tab:blue")
        axes[1].set_xticks(range(len(kr)))
        axes[1].set_xticklabels(labels, fontsize=7, rotation=45, ha="right")
        axes[1].set_yscale("log")
        axes[1].set_ylabel("spans per second")
        axes[1].set_title("span kernel throughput")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _partial(res, machine, t0, mode, out) -> None:
    """The parts finished so far, written at once (a later part that fails loses nothing)."""
    (out / f"partial-{mode}.md").write_text(report_markdown(res, machine, time.perf_counter() - t0, mode))


def run_benchmarks(mode: str = "full", out: str | os.PathLike | None = None, parts=("a", "b", "c", "d"),
                   echo=print) -> dict:
    """Run the suite; ``mode`` is "full", "quick" (scaling stops at 10,000) or "smoke" (seconds)."""
    t0 = time.perf_counter()
    if out is None:  # a new folder beside this script, named on stderr (never the caller's working folder)
        out = Path(__file__).resolve().parent / "results" / _dt.datetime.now().strftime("run-%Y%m%d-%H%M%S")
        print(f"results in {out}", file=sys.stderr)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    res: dict = {"date": _dt.datetime.now().strftime("%Y-%m-%d %H:%M")}
    machine = machine_info()
    smoke, quick = mode == "smoke", mode in ("quick", "smoke")
    budget = 0.05 if smoke else (0.3 if quick else 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        if "a" in parts:
            res["solves"] = bench_solves(sizes=(7,) if smoke else (7, 50), budget=budget,
                                         backends=["numpy"] if smoke else None)
            echo("a. solves done")
            _partial(res, machine, t0, mode, out)
        if "b" in parts:
            sizes = (10, 100) if smoke else ((10, 100, 1000, 10_000) if quick else
                                             (10, 100, 1000, 10_000, 100_000) + ((1_000_000,) if mode == "huge" else ()))
            res["scaling"] = bench_scaling(sizes=sizes, backend="numpy" if smoke else "c", budget=budget,
                                           peers=not smoke, hybr_max=100 if quick else 1000)
            echo("b. scaling done")
            _partial(res, machine, t0, mode, out)
        if "c" in parts:
            res["kernels"] = bench_kernels(m=2000 if smoke else (20_000 if quick else 100_000), budget=budget,
                                           families=("logspiral",) if smoke else ("logspiral", "clothoid"),
                                           backends=["numpy"] if smoke else None)
            echo("c. kernels done")
            _partial(res, machine, t0, mode, out)
        if "d" in parts and not smoke:
            res["verify"] = bench_verify(dps_list=(30, 50) if quick else (30, 50, 100))
            echo("d. verification done")
            _partial(res, machine, t0, mode, out)
    elapsed = time.perf_counter() - t0
    md = report_markdown(res, machine, elapsed, mode)
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    (out / f"bench-{mode}{'' if tuple(parts) == ('a', 'b', 'c', 'd') else '-' + ''.join(parts)}-{stamp}.md").write_text(md)
    tag = "" if tuple(parts) == ("a", "b", "c", "d") else "-" + "".join(parts)
    (out / ("latest" + ("" if mode == "full" else f"-{mode}") + tag + ".md")).write_text(md)
    if not smoke:
        if "b" in parts:
            try:
                plot_results(res, out / ("scaling.png" if mode == "full" else f"scaling-{mode}.png"))
            except (MemoryError, ImportError, OSError) as exc:  # the tables are written; the figure is extra
                print(f"note: no scaling plot ({type(exc).__name__}: {str(exc)[:120]})", file=sys.stderr)
    echo(md)
    res["markdown"] = md
    return res


def _run(args) -> int:
    mode = "smoke" if args.smoke else "quick" if args.quick else "huge" if args.huge else "full"
    run_benchmarks(mode, out=args.out, parts=tuple(args.parts), echo=lambda m: print(m, file=sys.stdout))
    return 0
