"""The whole square G2 solve in one compiled call (closed-form families: the log spiral, the clothoid).

One C entry point does what :func:`symspiral.interpolate` does for the common square cases: the
checks of the points, the cubic C² start (not-a-knot, or clamped to given end tangents) with the
circle repair of radii and end tangents (Kuroda et al. 1998, sec. 3.2), the span rows of eqs. (9)–(10)
in the scaled form of :class:`symspiral.system.System`, constraint rows, and damped Newton (eq. (13))
with :func:`symspiral.numeric.newton.newton`'s stopping rule, line search and polish.  Unknowns are
interleaved per point — (ρ of the point's knots, θ_i, Δs_i) — so a span's five unknowns are adjacent
columns and the Jacobian's band is fixed (3 below, 3 above the diagonal without constraints).

The span kernel and the constraint kernels are generated from the derived sympy expressions by
:func:`symspiral.codegen.c_backend.generate_c` and held, as generated, in
``whole_solve_kernels_<family>.c`` (:func:`write_kernels` writes it; a test checks it equals a fresh
generation), so solving needs no sympy.  The engine (``whole_solve_engine.c``) is compiled with the
kernels into a CPython extension module when the package is installed (``setup.py``:
``symspiral.codegen._whole_solve_<family>``, used when its ``build_key`` is the SHA-256 of today's
source) or else at first use, cached on disk like :mod:`symspiral.numeric.cbuild`'s libraries: the
file name carries the SHA-256 key of the source, the compiler, the flags and the Python ABI, and the
module carries that key (``build_key``), checked on load.

The clothoid's engine is the same source compiled with ``WS_CURVATURE_KNOTS``: its knot unknowns are
curvatures (started at the cubic's curvature, no circle repair, no sign kept — a clothoid span may
inflect or be straight, as in the general path), and it takes single knots and tangent pins only.

Inputs it cannot solve exactly as the general path does come back with status ``"not handled"``
(the caller then takes the general path, which also raises the right :class:`~symspiral.errors.InputError`);
a Newton that finds no descent returns its last iterate with status ``"no descent"`` so the caller
continues in the general Newton (which has Levenberg–Marquardt steps).
"""

from __future__ import annotations

import functools
import hashlib
import importlib.machinery
import importlib.util
import os
import subprocess
import sys
import sysconfig
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..numeric.cbuild import CompilerNotFound, _compiler_id, _digest, _record, cache_folder, find_compiler, \
    trusted_library

__all__ = [
    "CompiledResult",
    "CompilerNotFound",
    "FAMILIES",
    "build_module",
    "compiled_available",
    "compiled_covers",
    "compiled_solve",
    "compiled_solve_many",
    "generate_kernels",
    "write_kernels",
]

_HERE = Path(__file__).resolve().parent
#: families with a held kernel source
FAMILIES = ("logspiral", "clothoid")
#: families whose knot unknowns are curvatures (the engine built with WS_CURVATURE_KNOTS)
from ._ws_source import CURVATURE_FAMILIES  # noqa: E402
#: flags of the extension module (contraction off so rounding matches numpy's)
EXT_CFLAGS = ("-O2", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-fno-math-errno")

STATUS = {0: "converged", 1: "iteration cap", 2: "no descent", 3: "singular", 4: "not finite", 5: "not handled"}
REASONS = {
    0: "",
    1: "the points are not finite or two neighbours coincide",
    2: "collinear points or a change of turning direction",
    3: "a given end tangent points to the wrong side of its chord",
    4: "a constraint is out of range, dependent, or of the wrong sign",
    5: "the system is not square (equations != unknowns)",
    6: "the Jacobian is singular at the start",
    7: "multiplicities must be 1 or 2, ends 1",
    8: "fewer than three points, or an unknown vector of the wrong size",
    9: "out of memory",
}
_C_KIND = {"tangent": 0, "radius": 1, "curvature": 2, "merge": 3}
_END = {"cubic": 0, "given": 1, "free": 2}


# ----------------------------------------------------------------------------- generation (sympy)
def generate_kernels(family: str = "logspiral") -> str:
    """C source of the static kernels the engine calls, generated from the derived expressions.

    ``ws_span``: the family's span residuals (3) and Jacobian (3×5) of
    :func:`symspiral.symbolic.derive`; ``ws_c_tangent``, ``ws_c_radius``, ``ws_c_curvature``,
    ``ws_c_merge``, ``ws_c_seam_tangent``, ``ws_c_seam_radius``, ``ws_c_seam_curvature``: value and
    gradient of the constraint
    kinds of :mod:`symspiral.core.constraints`;
    ``WS_GL_X``/``WS_GL_W``: numpy's 10-point Gauss–Legendre rule of :mod:`symspiral.numeric.cubic`.
    """
    import sympy as sp

    from ..core import constraints as C
    from ..families import get_family
    from ..symbolic import derive
    from .bundle import flatten_outputs
    from .c_backend import c_prelude, generate_c
    from .kernels import span_outputs

    fam = get_family(family)
    d = derive(fam)
    if d.method != "closed":
        raise ValueError(f"family {fam.key!r} has no closed-form chord: the whole-solve engine needs one")
    args, outputs = span_outputs(d)
    flat, _ = flatten_outputs(outputs)
    parts = [("ws_span", args, flat)]
    for name, kind in (("ws_c_tangent", C.TANGENT), ("ws_c_radius", C.RADIUS), ("ws_c_curvature", C.CURVATURE),
                       ("ws_c_merge", C.MERGE), ("ws_c_seam_tangent", C.SEAM_TANGENT),
                       ("ws_c_seam_radius", C.SEAM_RADIUS), ("ws_c_seam_curvature", C.SEAM_CURVATURE)):
        grad = sp.Matrix([sp.diff(kind.expr, v) for v in kind.unknowns])
        f, _ = flatten_outputs({"value": kind.expr, "grad": grad})
        parts.append((name, kind.unknowns + kind.params, f))
    prelude = c_prelude()
    out = [f"/* Kernels of the whole solve, family '{fam.key}': generated by "
           "symspiral.codegen.whole_solve.write_kernels. Do not edit. */\n", prelude]
    for name, a, f in parts:
        code = generate_c(a, f, name=name).code
        code = code.replace(prelude, "", 1)
        cut = code.index(f"void {name}_packed(")
        code = code[:cut].replace(f"void {name}(", f"static void {name}(", 1)
        out.append(code)
    x, w = np.polynomial.legendre.leggauss(10)
    out.append("static const double WS_GL_X[10] = {" + ", ".join(repr(float(v)) for v in x) + "};\n")
    out.append("static const double WS_GL_W[10] = {" + ", ".join(repr(float(v)) for v in w) + "};\n")
    return "".join(out)


def kernels_path(family: str = "logspiral") -> Path:
    return _HERE / f"whole_solve_kernels_{family}.c"


def write_kernels(family: str = "logspiral") -> Path:
    """Generate the kernels of ``family`` and write them where the engine's build reads them."""
    path = kernels_path(family)
    path.write_text(generate_kernels(family))
    return path


# ----------------------------------------------------------------------------- building (no sympy)
def module_source(family: str = "logspiral") -> str:
    """The extension module's C source: Python.h, the held kernels, the engine (with the band LU)."""
    if family not in FAMILIES:
        raise ValueError(f"no compiled whole solve for family {family!r} (have: {', '.join(FAMILIES)})")
    from ._ws_source import module_source as assemble

    return assemble(family)


def build_key(source: str, cc: str) -> str:
    """SHA-256 of the source, the compiler's identity, the flags and the Python ABI."""
    parts = [source, _compiler_id(cc), " ".join(EXT_CFLAGS), sysconfig.get_config_var("EXT_SUFFIX") or "",
             sys.platform]
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()


def _load(path: Path, name: str):
    loader = importlib.machinery.ExtensionFileLoader(name, str(path))
    spec = importlib.util.spec_from_file_location(name, str(path), loader=loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


def build_module(family: str = "logspiral"):
    """Compile (or load from the cache) the whole-solve extension module of ``family``.

    Raises
    ------
    CompilerNotFound
        No C compiler, it failed on the source, or a cached module does not carry the expected key.
    """
    cc = find_compiler()
    if cc is None:
        raise CompilerNotFound("no C compiler found (set $CC, or install gcc or clang)")
    src = module_source(family)
    key = build_key(src, cc)
    name = f"_symspiral_whole_{family}"
    suffix = sysconfig.get_config_var("EXT_SUFFIX") or ".so"
    target = cache_folder() / f"{name}_{key[:24]}{suffix}"
    defines = [f"-DWS_BUILD_KEY=\"{key}\"", f"-DWS_MODULE_NAME_STR=\"{name}\"", f"-DWS_INIT_FUNC=PyInit_{name}"]
    if not trusted_library(target):  # missing, or not the file recorded when it was built: build it
        target.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
            c = Path(tmp) / "whole_solve.c"
            c.write_text(src)
            lib = Path(tmp) / ("mod" + suffix)
            cmd = cc.split() + list(EXT_CFLAGS) + defines + ["-I", sysconfig.get_paths()["include"], str(c),
                                                            "-o", str(lib), "-lm"]
            try:
                proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
            except (OSError, subprocess.SubprocessError) as exc:
                raise CompilerNotFound(f"C compiler {cc!r} failed to run: {exc}") from exc
            if proc.returncode != 0 or not lib.exists():
                raise CompilerNotFound(f"C compiler {cc!r} failed on the whole-solve source:\n{proc.stderr[-2000:]}")
            record = Path(tmp) / "mod.sha256"
            record.write_text(_digest(lib) + "\n")
            os.replace(c, target.with_suffix(".c"))
            os.replace(record, _record(target))
            os.replace(lib, target)
    mod = _load(target, name)
    if getattr(mod, "build_key", None) != key:
        raise CompilerNotFound(f"cached module {target} does not carry the expected build key; delete it")
    return mod


def _prebuilt(family: str):
    """The module built when the package was installed (``setup.py``), or None: not built then (no
    compiler at install), or built from other sources than the package's now (its key says so)."""
    from ._ws_source import INSTALLED, installed_key

    try:
        mod = importlib.import_module(f"{__package__}.{INSTALLED.format(family=family)}")
    except ImportError:
        return None
    if getattr(mod, "build_key", None) != installed_key(module_source(family)):
        return None
    return mod


@functools.lru_cache(maxsize=None)
def _module_or_reason(family: str):
    """The compiled module: the one built at install time when it is current, else built (or taken from
    the cache) at first use; or None and why not."""
    try:
        mod = _prebuilt(family)
    except OSError:
        mod = None
    if mod is not None:
        return mod, ""
    try:
        return build_module(family), ""
    except CompilerNotFound as exc:
        return None, str(exc)
    except OSError as exc:  # unreadable cache, a module that does not load
        return None, f"the compiled whole solve could not be loaded: {exc}"


def compiled_available(family: str = "logspiral") -> tuple[bool, str]:
    """Whether the compiled solve of ``family`` can be used here, and if not, why."""
    if family not in FAMILIES:
        return False, f"no compiled whole solve for family {family!r}"
    mod, why = _module_or_reason(family)
    return mod is not None, why


# ----------------------------------------------------------------------------- the Python interface
@dataclass
class CompiledResult:
    """Outcome of a compiled solve.

    ``u`` is the unknown vector in :class:`symspiral.core.constraints.Layout` order (radii, arclengths,
    angles), so the general Newton can continue from it; ``rho``, ``ds``, ``theta`` are views of it.
    ``status`` is one of ``"converged"``, ``"iteration cap"``, ``"no descent"`` (continue in the
    general Newton), ``"singular"``, ``"not finite"``, ``"not handled"`` (take the general path;
    ``u`` is then empty).  ``row_params`` is each constraint row's parameter as solved, in the general
    path's row order: the end tangents (unless ``end_tangents="free"``: the cubic's or the end circles'
    angles, or the given ones, on the branch nearest the start), then the ``tangents`` (on the branch
    nearest the start), ``radii``, ``curvatures`` values, and NaN for each merge.
    """

    u: np.ndarray
    rho: np.ndarray
    ds: np.ndarray
    theta: np.ndarray
    iterations: int
    residual: float
    history: tuple
    converged: bool
    status: str
    message: str = ""
    multiplicity: tuple = field(default=())
    row_params: tuple = field(default=())


def _message(status: int, reason: int, maxiter: int) -> str:
    if status == 0:
        return "converged"
    if status == 1:
        return f"iteration cap ({maxiter}) reached"
    if status == 2:
        return "the line search found no descent: continue in the general Newton (Levenberg–Marquardt)"
    if status == 3:
        return "the Jacobian became singular on the way"
    if status == 4:
        return "residual is not finite"
    return "not handled by the compiled solve: " + REASONS.get(reason, "unknown reason")


_EMPTY = np.empty(0)


def _not_handled(why: str) -> CompiledResult:
    return CompiledResult(_EMPTY, _EMPTY, _EMPTY, _EMPTY, 0, float("nan"), (), False, "not handled",
                          "not handled by the compiled solve: " + why)


def _result(u, n, K1, st, reason, it, hl, res, hist, maxiter, mult, rowpar) -> CompiledResult:
    if st == 5:
        return CompiledResult(_EMPTY, _EMPTY, _EMPTY, _EMPTY, 0, float("nan"), (), False, "not handled",
                              _message(st, reason, maxiter), mult)
    return CompiledResult(u, u[:K1], u[K1:K1 + n], u[K1 + n:], it, res, tuple(hist[:hl].tolist()), st == 0,
                          STATUS[st], _message(st, reason, maxiter), mult, tuple(rowpar.tolist()))


def compiled_covers(*, family="logspiral", kind=None, end_tangents="cubic", constraints=(), span_kinds=None,
                    segments_per_span=1, formulation="full", alpha=None, callback=None, **_ignored) -> bool:
    """Whether the compiled solve covers these options of :func:`symspiral.interpolate` (before looking
    at the data: a covered call can still come back ``"not handled"``, e.g. for a non-square system).

    Covered: the log spiral everywhere, and ``kind="clothoid"`` (single knots and tangent pins; other
    pins come back "not handled"), ``end_tangents`` ``"cubic"``, two angles, or ``"free"`` with
    pins that make the system square; ``tangents``, ``radii``, ``curvatures`` pins, ``merge``,
    ``multiplicity``; not ``constraints=`` (equations), ``span_kinds``, ``segments_per_span > 1``, the
    reduced formulation or a callback.
    """
    fam = kind if kind is not None else family
    if fam not in FAMILIES or alpha is not None or span_kinds or constraints or callback is not None:
        return False
    if segments_per_span != 1 or formulation != "full":
        return False
    if isinstance(end_tangents, str):
        return end_tangents in _END and end_tangents != "given"
    try:
        a0, a1 = (float(v) for v in end_tangents)
    except (TypeError, ValueError):
        return False
    return bool(np.isfinite(a0) and np.isfinite(a1))


def _encode(end_tangents, tangents, radii, curvatures, merge):
    """(end mode, a0, a1, c_int (m, 3) or None, c_val (m,) or None, why-not) in interpolate's row order."""
    if isinstance(end_tangents, str):
        if end_tangents not in ("cubic", "free"):
            return None
        mode, a0, a1 = _END[end_tangents], 0.0, 0.0
    else:
        try:
            a0, a1 = (float(v) for v in end_tangents)
        except (TypeError, ValueError):
            return None
        if not (np.isfinite(a0) and np.isfinite(a1)):
            return None
        mode = 1
    if not (tangents or radii or curvatures or merge):
        return mode, a0, a1, None, None
    ci, cv = [], []
    try:
        for i, a in (tangents or {}).items():
            ci.append((0, int(i), 0))
            cv.append(float(a))
        for kind, values in ((1, radii), (2, curvatures)):
            for i, v in (values or {}).items():
                val, side = (v if isinstance(v, (tuple, list)) else (v, None))
                if side not in (None, "before", "after"):
                    return None
                ci.append((kind, int(i), {None: 0, "before": 1, "after": 2}[side]))
                cv.append(float(val))
        for i in merge:
            ci.append((3, int(i), 0))
            cv.append(0.0)
    except (TypeError, ValueError, AttributeError):
        return None
    return mode, a0, a1, np.array(ci, np.int64).reshape(-1, 3), np.array(cv, float)


def _mult(multiplicity, npts):
    if multiplicity is None:
        return None, npts
    m = np.ascontiguousarray(multiplicity, dtype=np.int64)
    if m.ndim != 1 or len(m) != npts or not np.array_equal(m, np.asarray(multiplicity)):
        return False, 0
    return m, int(m.sum())


def compiled_solve(
    points,
    *,
    family: str = "logspiral",
    end_tangents="cubic",
    tangents: Mapping[int, float] | None = None,
    radii: Mapping[int, float] | None = None,
    curvatures: Mapping[int, float] | None = None,
    merge: Sequence[int] = (),
    multiplicity: Sequence[int] | None = None,
    closed: bool = False,
    tol: float = 1e-12,
    maxiter: int = 50,
) -> CompiledResult | None:
    """The square G2 solve of :func:`symspiral.interpolate` in one compiled call.

    Parameters are those of :func:`symspiral.interpolate` (``family`` is its ``kind``).  A closed
    contour (``closed=True``) takes ``points`` with the last equal to the first and no other
    options: its start is the periodic cubic, its rows the seam's two (``core.constraints.Seam``).

    Returns
    -------
    CompiledResult or None
        None when the compiled module is not available here (no C compiler:
        :func:`compiled_available` says why); a result with ``status == "not handled"`` when these
        inputs need the general path.
    """
    mod = _module_or_reason(family)[0] if family in FAMILIES else None
    if mod is None:
        return None
    try:
        p = np.ascontiguousarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        return _not_handled("points are not an array of numbers")
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 3:
        return _not_handled("points must be an (n+1, 2) array with n >= 2")
    enc = _encode(end_tangents, tangents, radii, curvatures, merge)
    if enc is None:
        return _not_handled("options outside the compiled solve")
    if closed:
        if enc[3] is not None or end_tangents != "cubic" or multiplicity is not None or len(p) < 4 \
                or not np.array_equal(p[0], p[-1]):
            return _not_handled("a closed contour: points[-1] == points[0], no other options")
        enc = (3, 0.0, 0.0, None, None)
    m, K1 = _mult(multiplicity, len(p))
    if m is False:
        return _not_handled("multiplicity needs one integer per point")
    maxiter = int(maxiter)
    if maxiter < 0:
        return _not_handled("maxiter must be >= 0")
    n = len(p) - 1
    u = np.empty(K1 + 2 * n + 1)
    hist = np.empty(maxiter + 1)
    nrow = (0 if enc[0] == 2 else 2) + (0 if enc[4] is None else len(enc[4]))
    rowpar = np.empty(2 + (0 if enc[4] is None else len(enc[4])))
    st, reason, it, hl, res = mod.solve_one(p, m, enc[0], enc[1], enc[2], enc[3], enc[4], float(tol), maxiter,
                                            u, hist, rowpar)
    return _result(u, n, K1, st, reason, it, hl, res, hist, maxiter,
                   tuple(m.tolist()) if m is not None else (), rowpar[:nrow])


def solve_packed(mod, pts: np.ndarray, sizes: np.ndarray, ok: np.ndarray, enc, tol: float, maxiter: int,
                 multiplicity=None) -> dict | None:
    """The compiled batch on packed input: ``pts`` (sum of sizes, 2) the point sets one after another
    (each in its solve frame), ``sizes`` their lengths, ``ok`` which to solve.  Returns the raw outputs
    (``u`` with offsets ``u_off``; ``info`` (S, 4): status, reason, iterations, history length;
    ``resid``, ``hist`` (S, maxiter + 1), ``rowpar``, ``K1``, ``nrow``, ``nc``, ``ok``), or None when
    ``multiplicity`` is not one integer per point.  No per-set Python work."""
    S = len(sizes)
    ok = np.array(ok, bool)
    pt_off = np.zeros(S + 1, np.int64)
    np.cumsum(sizes, out=pt_off[1:])
    pts = np.ascontiguousarray(pts, dtype=np.float64)
    mults = None
    if multiplicity is not None:
        m1 = np.asarray(multiplicity, np.int64)
        if m1.ndim != 1:
            return None
        ok &= sizes == len(m1)
        mults = np.zeros(int(pt_off[-1]), np.int64)
        sel = np.flatnonzero(ok)
        if len(sel):
            idx = (pt_off[sel][:, None] + np.arange(len(m1))).ravel()
            mults[idx] = np.tile(m1, len(sel))
        K1 = np.where(ok, int(m1.sum()), sizes)
    else:
        K1 = sizes
    N = np.where(ok, K1 + 2 * (sizes - 1) + 1, 0)
    u_off = np.zeros(S + 1, np.int64)
    np.cumsum(N, out=u_off[1:])
    mode, a0, a1, ci, cv = enc
    nc = 0 if ci is None else len(ci)
    c_off = np.arange(S + 1, dtype=np.int64) * nc
    c_int = np.tile(ci.ravel(), S) if nc else np.empty(0, np.int64)
    c_val = np.tile(cv, S) if nc else np.empty(0)
    end_mode = np.full(S, mode, np.int64)
    end_val = np.tile(np.array([a0, a1]), S)
    u = np.empty(int(u_off[-1]))
    info = np.empty(4 * S, np.int64)
    resid = np.empty(S)
    hist = np.empty((maxiter + 1) * S)
    rowpar = np.empty(2 * S + nc * S)
    if S:
        mod.solve_many(pts, pt_off, mults, end_mode, end_val, c_off, c_int, c_val, float(tol), int(maxiter), u,
                       u_off, info, resid, hist, rowpar)
    return {"u": u, "u_off": u_off, "info": info.reshape(S, 4), "resid": resid, "hist": hist.reshape(S, maxiter + 1),
            "rowpar": rowpar, "K1": K1, "nrow": (0 if mode == 2 else 2) + nc, "nc": nc, "ok": ok}


def compiled_solve_many(point_sets: Sequence, **options) -> list:
    """:func:`compiled_solve` of every point set (same options for all), in one compiled call.

    Returns a list of :class:`CompiledResult` (``"not handled"`` for a set the compiled solve cannot
    take), or None when the compiled module is not available.
    """
    family = options.pop("family", "logspiral")
    end_tangents = options.pop("end_tangents", "cubic")
    tol = float(options.pop("tol", 1e-12))
    maxiter = int(options.pop("maxiter", 50))
    multiplicity = options.pop("multiplicity", None)
    enc = _encode(end_tangents, options.pop("tangents", None), options.pop("radii", None),
                  options.pop("curvatures", None), options.pop("merge", ()))
    if options:
        raise TypeError(f"compiled_solve_many got unexpected options: {', '.join(options)}")
    mod = _module_or_reason(family)[0] if family in FAMILIES else None
    if mod is None:
        return None
    S = len(point_sets)
    if enc is None or maxiter < 0:
        return [_not_handled("options outside the compiled solve") for _ in range(S)]
    arrays, ok = [], np.ones(S, bool)
    for s, pts in enumerate(point_sets):
        try:
            a = np.asarray(pts, dtype=np.float64)
        except (TypeError, ValueError):
            a = np.empty((0, 2))
        if a.ndim != 2 or a.shape[1] != 2 or len(a) < 3:
            a, ok[s] = np.empty((0, 2)), False
        arrays.append(a)
    sizes = np.fromiter((len(a) for a in arrays), np.int64, S)
    pts = np.concatenate(arrays) if S else np.empty((0, 2))
    raw = solve_packed(mod, pts, sizes, ok, enc, tol, maxiter, multiplicity)
    if raw is None:
        return [_not_handled("multiplicity needs one integer per point") for _ in range(S)]
    u, u_off, info, resid, hist, rowpar, K1, nrow, nc = (raw[k] for k in ("u", "u_off", "info", "resid", "hist",
                                                                          "rowpar", "K1", "nrow", "nc"))
    ok = raw["ok"]
    info = info.tolist()
    resid = resid.tolist()
    mt = tuple(np.asarray(multiplicity).tolist()) if multiplicity is not None else ()
    out = []
    for s in range(S):
        if not ok[s]:
            out.append(_not_handled("points must be an (n+1, 2) array with n >= 2 (and one multiplicity each)"))
            continue
        st, reason, it, hl = info[s]
        q = 2 * s + nc * s
        out.append(_result(u[u_off[s]:u_off[s + 1]], int(sizes[s]) - 1, int(K1[s]), st, reason, it, hl, resid[s],
                           hist[s], maxiter, mt, rowpar[q:q + nrow]))
    return out
