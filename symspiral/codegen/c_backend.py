"""C kernel back end: sympy's C99 printer with common subexpressions, compiled at first use.

A bundle's flat list of outputs (see :mod:`symspiral.codegen.bundle`) becomes one C function

.. code-block:: c

    void NAME(int64_t rows, int64_t cols,
              const double *x0, int64_t r0, int64_t c0,     /* one triple per argument */
              ...,
              double *out);                                  /* (n_outputs, rows, cols) */

that loops once over a 2-D grid of evaluation points (all spans of a family, or Gauss nodes × spans),
each argument read through its own pair of element strides, so numpy broadcasting costs no copy.
The stable special functions of :mod:`symspiral.symbolic.functions` are C functions in a prelude
with the same series branches and switch points as :mod:`symspiral.numeric.special`, their series
coefficients printed from the very same numpy arrays (``powm1_x`` gets one coefficient table per
constant exponent q, computed at generation time).

The shared library is compiled with the system C compiler (``$CC``, else ``cc``/``gcc``/``clang``)
and cached on disk under a SHA-256 key of the source, the compiler and its flags, in
``$SYMSPIRAL_CACHE`` or the user cache folder (``$XDG_CACHE_HOME/symspiral``, ``~/.cache/symspiral``).
It is loaded with :mod:`ctypes`.  Floating-point contraction is off (``-ffp-contract=off``), so the
kernels round like the numpy ones; the back ends agree to about 1e-15 relative.
"""

from __future__ import annotations

import ctypes
import functools
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import sympy as sp
from sympy.printing.c import C99CodePrinter

from ..numeric import special
from ..special import fresnel
from .cload import _LOADED, CKernelBundle, load_c_bundle
from ..numeric.cbuild import (CFLAGS, CompilerNotFound, cache_dir, compile_library, find_compiler,  # noqa: F401
                              library_key, library_path, trusted_library)

__all__ = [
    "CompilerNotFound",
    "CKernelBundle",
    "cache_dir",
    "c_prelude",
    "find_compiler",
    "generate_c",
    "make_c_bundle",
    "make_c_quadrature",
    "compile_library",
    "write_standalone",
]

_SERIES_TERMS = 64  # as in symspiral.numeric.special


# ----------------------------------------------------------------------------- the prelude
def _c_array(name: str, values) -> str:
    body = ",\n    ".join(", ".join(repr(float(v)) for v in values[i : i + 4]) for i in range(0, len(values), 4))
    return f"static const double {name}[{len(values)}] = {{\n    {body}\n}};\n"


def _horner(table: str, n: int, var: str) -> str:
    """C return statement evaluating the series ``table`` (highest power first, as ``np.polyval``).

    Terms below the double-precision level are skipped: at |x| < 1/16 the n/4 lowest powers and
    at |x| < 1/4 the n/2 lowest already truncate below 2⁻⁶⁴ relative (the full series is for
    |x| < 1/2), which quarters the work near the circle without changing the value beyond rounding.
    The terms kept are summed in four interleaved Horner chains (powers 4k + r in x⁴), so the
    evaluation's latency is a quarter of one chain's; the sum differs from Horner's by rounding.
    """
    return f"return symspiral_poly({table}, {n}, {var});"


@functools.lru_cache(maxsize=1)
def _prelude_digest() -> str:
    """SHA-256 of the prelude: part of every library key, so an edited special function is rebuilt."""
    import hashlib

    return hashlib.sha256(c_prelude().encode()).hexdigest()


def c_prelude() -> str:
    """C source of the stable special functions (static inline, no global state)."""
    k = np.arange(1, _SERIES_TERMS + 1)
    d_log = ((-1.0) ** k * k / (k + 1.0))[::-1]  # as special._D_COEF
    fact = np.cumprod(np.arange(1, _SERIES_TERMS + 3, dtype=float))
    d_exp = (k / fact[k])[::-1]
    return (
        "#include <math.h>\n#include <stdint.h>\n\n"
        + """/* The series sum_j a_j x^j, a_j = c[n - 1 - j], over the terms kept: four interleaved Horner
   chains in x^4 (powers j = 4k + r), joined at the end, a quarter of one chain's latency. */
static inline double symspiral_poly(const double *c, int n, double x) {
    double ax = fabs(x);
    int start = ax < 0.0625 ? n - n / 4 : (ax < 0.25 ? n - n / 2 : 0);
    int m = n - start;
    double x2 = x * x, x4 = x2 * x2;
    double p0 = 0.0, p1 = 0.0, p2 = 0.0, p3 = 0.0;
    for (int k = (m - 1) / 4; k >= 0; --k) {
        int j = 4 * k;
        p0 = p0 * x4 + c[n - 1 - j];
        p1 = p1 * x4 + (j + 1 < m ? c[n - 2 - j] : 0.0);
        p2 = p2 * x4 + (j + 2 < m ? c[n - 3 - j] : 0.0);
        p3 = p3 * x4 + (j + 3 < m ? c[n - 4 - j] : 0.0);
    }
    return (p0 + x * p1) + x2 * (p2 + x * p3);
}
"""
        + _c_array("SYMSPIRAL_DLOG1P_COEF", d_log)
        + _c_array("SYMSPIRAL_DEXPM1_COEF", d_exp)
        + f"""
static inline double log1p_x(double x) {{
    if (fabs(x) < 1e-8) return 1.0 - 0.5 * x + x * x / 3.0;
    return log1p(x) / x;
}}
static inline double dlog1p_x(double x) {{
    if (fabs(x) < 0.5) {{
    {_horner("SYMSPIRAL_DLOG1P_COEF", _SERIES_TERMS, "x")}
    }}
    return (1.0 / (1.0 + x) - log1p(x) / x) / x;
}}
static inline double expm1_x(double y) {{
    if (fabs(y) < 1e-8) return 1.0 + y / 2.0 + y * y / 6.0;
    return expm1(y) / y;
}}
static inline double dexpm1_x(double y) {{
    if (fabs(y) < 0.5) {{
    {_horner("SYMSPIRAL_DEXPM1_COEF", _SERIES_TERMS, "y")}
    }}
    return (exp(y) - expm1(y) / y) / y;
}}
static inline double logdiv(double a, double b) {{
    double r = b / a;
    if (fabs(r - 1.0) < 0.5) return log1p_x((b - a) / a) / a;
    return log(r) / (b - a);
}}
static inline double dlogdiv_a(double a, double b) {{
    double r = b / a;
    if (fabs(r - 1.0) < 0.5) {{
        double x = (b - a) / a;
        return -log1p_x(x) / (a * a) - dlog1p_x(x) * r / (a * a);
    }}
    return (log(r) / (b - a) - 1.0 / a) / (b - a);
}}
static inline double dlogdiv_b(double a, double b) {{
    double r = b / a;
    if (fabs(r - 1.0) < 0.5) return dlog1p_x((b - a) / a) / (a * a);
    return (1.0 / b - log(r) / (b - a)) / (b - a);
}}
/* logdiv, dlogdiv_a, dlogdiv_b at once: the same branches and expressions as the three above */
static inline void symspiral_logdiv3(double a, double b, double *v, double *da, double *db) {{
    double r = b / a;
    if (fabs(r - 1.0) < 0.5) {{
        double x = (b - a) / a;
        double l = log1p_x(x), d = dlog1p_x(x);
        *v = l / a;
        *da = -l / (a * a) - d * r / (a * a);
        *db = d / (a * a);
        return;
    }}
    double lg = log(r);
    *v = lg / (b - a);
    *da = (lg / (b - a) - 1.0 / a) / (b - a);
    *db = (1.0 / b - lg / (b - a)) / (b - a);
}}
""" + fresnel.c_source() + f"""
static inline double symspiral_sign(double x) {{ return (double)((x > 0) - (x < 0)); }}
/* generic-q versions (coefficients on the fly); constant q gets a specialised table below */
static inline double powm1_x(double x, double q) {{
    if (q == 0.0) return log1p_x(x);
    if (fabs(x) < 0.5) {{
        double c[{_SERIES_TERMS + 1}];
        c[0] = 1.0;
        for (int j = 1; j < {_SERIES_TERMS + 1}; ++j) c[j] = c[j - 1] * (q - j) / (j + 1);
        double y = 0.0;
        for (int j = {_SERIES_TERMS}; j >= 0; --j) y = y * x + c[j];
        return y;
    }}
    return expm1(q * log1p(x)) / (q * x);
}}
static inline double dpowm1_x(double x, double q) {{
    if (q == 0.0) return dlog1p_x(x);
    if (fabs(x) < 0.5) {{
        double c[{_SERIES_TERMS + 1}];
        c[0] = 1.0;
        for (int j = 1; j < {_SERIES_TERMS + 1}; ++j) c[j] = c[j - 1] * (q - j) / (j + 1);
        double y = 0.0;
        for (int j = {_SERIES_TERMS}; j >= 1; --j) y = y * x + j * c[j];
        return y;
    }}
    return (exp((q - 1) * log1p(x)) - expm1(q * log1p(x)) / (q * x)) / x;
}}
"""
    )


def _powm1_specialised(tag: str, q: float) -> str:
    """``powm1_x``/``dpowm1_x`` for one constant q, the series tables printed from numpy's."""
    c = special._pow_coeffs(q)
    d = np.arange(1, len(c)) * c[1:]
    qs = repr(float(q))
    return (
        _c_array(f"SYMSPIRAL_POW_{tag}", c[::-1])
        + _c_array(f"SYMSPIRAL_DPOW_{tag}", d[::-1])
        + f"""static inline double powm1_x_{tag}(double x) {{
    if (fabs(x) < 0.5) {{
    {_horner(f"SYMSPIRAL_POW_{tag}", len(c), "x")}
    }}
    return expm1({qs} * log1p(x)) / ({qs} * x);
}}
static inline double dpowm1_x_{tag}(double x) {{
    if (fabs(x) < 0.5) {{
    {_horner(f"SYMSPIRAL_DPOW_{tag}", len(d), "x")}
    }}
    return (exp(({qs} - 1) * log1p(x)) - expm1({qs} * log1p(x)) / ({qs} * x)) / x;
}}
"""
    )


# ----------------------------------------------------------------------------- printing
class _KernelPrinter(C99CodePrinter):
    """C99 printer: the special functions by name, small integer powers as products, sign()."""

    def __init__(self, pow_tags: dict):
        super().__init__({"user_functions": {}})
        self._pow_tags = pow_tags

    def _print_Function(self, expr):
        name = type(expr).__name__
        if name in ("powm1_x", "dpowm1_x"):
            x, q = expr.args
            if q.is_Number and q != 0:
                return f"{name}_{self._pow_tags[float(q)]}({self._print(x)})"
            return f"{name}({self._print(x)}, {self._print(q)})"
        if name in _SPECIAL_NAMES:
            return f"{name}({', '.join(self._print(a) for a in expr.args)})"
        return super()._print_Function(expr)

    def _print_sign(self, expr):
        return f"symspiral_sign({self._print(expr.args[0])})"

    def _print_Pow(self, expr):
        b, e = expr.as_base_exp()
        if e.is_Integer and 1 <= abs(int(e)) <= 4:
            base = f"({self._print(b)})"
            prod = "*".join([base] * abs(int(e)))
            return f"({prod})" if e > 0 else f"(1.0/({prod}))"
        return super()._print_Pow(expr)

    def _print_Rational(self, expr):
        return f"({float(expr.p)}/{float(expr.q)})"

    def _print_Integer(self, expr):
        return f"{float(expr.p)!r}" if abs(int(expr)) < 2**53 else super()._print_Integer(expr)


def _special_names():
    from ..symbolic.functions import SPECIAL_FUNCTIONS

    return {f.__name__ for f in SPECIAL_FUNCTIONS}


_SPECIAL_NAMES = _special_names()
_LOGDIV3 = ("logdiv", "dlogdiv_a", "dlogdiv_b")
# functions evaluated together by one C call on equal arguments: (names, C function, result prefix)
_FUSED = ((_LOGDIV3, "symspiral_logdiv3", "ld"), (fresnel.FUSED_NAMES, "symspiral_clothoid6", "cm"))


def _c_ident(name: str) -> str:
    s = re.sub(r"\W", "_", name)
    return s if s and not s[0].isdigit() else "_" + s


@dataclass(frozen=True)
class CSource:
    """Generated C source of one bundle: ``code`` (.c), ``header`` (.h), the function ``name``."""

    name: str
    code: str
    header: str
    args: tuple
    n_outputs: int


def generate_c(args: Sequence[sp.Symbol], flat: Sequence[sp.Expr], name: str = "kernel",
               doc: str = "", reduce_rows: bool = False) -> CSource:
    """C source of a function evaluating the expressions ``flat`` on a 2-D grid of points.

    Parameters
    ----------
    args : sequence of sympy.Symbol
        Arguments in call order; each is passed as ``(pointer, row stride, column stride)``.
    flat : sequence of sympy.Expr
        Outputs; entry k at grid point (i, j) goes to ``out[(k * rows + i) * cols + j]``.
    name : str
        C function name.
    doc : str
        A comment for the header.
    reduce_rows : bool
        Weighted sums over the rows instead of a grid of outputs: the function takes a further
        ``const double *wts`` (one weight per row) and writes ``out[k * cols + j] = Σ_i wts[i] · expr_k(i, j)``
        (quadrature: rows are nodes, columns spans), so no (outputs × nodes × spans) array is formed.
    """
    name = _c_ident(name)
    flat = [sp.sympify(e) for e in flat]
    # one specialised powm1 table per constant exponent
    qs = sorted({float(f.args[1]) for e in flat for f in e.atoms(sp.Function)
                 if type(f).__name__ in ("powm1_x", "dpowm1_x") and f.args[1].is_Number and f.args[1] != 0})
    tags = {q: f"q{i}" for i, q in enumerate(qs)}
    printer = _KernelPrinter(tags)
    symbols = sp.numbered_symbols("w")
    reps, reduced = sp.cse(flat, symbols=symbols, optimizations="basic")
    argnames = [_c_ident(str(a)) for a in args]
    if len(set(argnames)) != len(argnames):
        raise ValueError("argument names collide after conversion to C identifiers")
    sub = {a: sp.Symbol(n) for a, n in zip(args, argnames)}
    params = ",\n    ".join(f"const double *restrict p_{n}, int64_t r_{n}, int64_t c_{n}" for n in argnames)
    wparam = "const double *restrict wts, " if reduce_rows else ""
    signature = f"void {name}(int64_t rows, int64_t cols,\n    {params},\n    {wparam}double *restrict out)"
    lines = [f"{signature}\n{{", "    const int64_t M = rows * cols;"]
    if reduce_rows:
        lines += [f"    for (int64_t q = 0; q < {len(flat)} * cols; ++q) out[q] = 0.0;"]
    lines += ["    for (int64_t i = 0; i < rows; ++i) {", "    for (int64_t j = 0; j < cols; ++j) {"]
    for n in argnames:
        lines.append(f"        const double {n} = p_{n}[i * r_{n} + j * c_{n}];")
    lines.append("        const int64_t o = i * cols + j;" if not reduce_rows else "        const double wt = wts[i];")
    fused: dict = {}  # (group, args) -> symbols of the group's functions on those arguments

    def fuse(expr):
        """Evaluate a fused group (logdiv and its two derivatives; the six clothoid moments) on equal
        arguments in one call: emit the call before the first use and put its results in place."""
        expr = sp.sympify(expr)
        rep = {}
        for g, (names, cname, prefix) in enumerate(_FUSED):
            calls = [f for f in expr.atoms(sp.Function) if type(f).__name__ in names]
            for f in sorted(calls, key=sp.default_sort_key):
                key = (g, f.args)
                if key not in fused:
                    k = len(fused)
                    fused[key] = tuple(sp.Symbol(f"{prefix}{k}_{j}") for j in range(len(names)))
                    vs = fused[key]
                    a = ", ".join(printer.doprint(x.xreplace(sub)) for x in f.args)
                    lines.append(f"        double {', '.join(map(str, vs))};")
                    lines.append(f"        {cname}({a}, {', '.join('&' + str(v) for v in vs)});")
                rep[f] = fused[key][names.index(type(f).__name__)]
        return expr.xreplace(rep) if rep else expr

    for sym, expr in reps:
        expr = fuse(expr)
        lines.append(f"        const double {sym} = {printer.doprint(expr.xreplace(sub))};")
    for k, expr in enumerate(reduced):
        expr = fuse(expr)
        if reduce_rows:
            lines.append(f"        out[{k} * cols + j] += wt * ({printer.doprint(expr.xreplace(sub))});")
        else:
            lines.append(f"        out[{k} * M + o] = {printer.doprint(expr.xreplace(sub))};")
    lines += ["    }", "    }", "}"]
    # the entry point ctypes calls: one pointer to (rows, cols, then pointer, row stride, column
    # stride of each argument), so a call converts two arguments instead of 3 + 3 per argument
    unpack = ", ".join(f"(const double *)(intptr_t)meta[{2 + 3 * k}], meta[{3 + 3 * k}], meta[{4 + 3 * k}]"
                       for k in range(len(argnames)))
    if reduce_rows:
        lines.append(f"void {name}_packed(const int64_t *meta, const double *wts, double *out)\n{{\n"
                     f"    {name}(meta[0], meta[1], {unpack}, wts, out);\n}}")
    else:
        lines.append(f"void {name}_packed(const int64_t *meta, double *out)\n{{\n    {name}(meta[0], meta[1], {unpack}, out);\n}}")
    body = "\n".join(lines)
    extra = "".join(_powm1_specialised(tags[q], q) for q in qs)
    comment = "/* Generated by symspiral from sympy-derived expressions. Do not edit. */\n"
    if doc:
        comment += "/* " + doc.replace("*/", "* /") + " */\n"
    outputs_doc = f"/* {len(flat)} outputs, arguments: {', '.join(argnames)} */\n"
    header = (f"#ifndef SYMSPIRAL_{name.upper()}_H\n#define SYMSPIRAL_{name.upper()}_H\n#include <stdint.h>\n"
              + comment + outputs_doc + signature + ";\n#endif\n")
    code = comment + c_prelude() + extra + "\n" + outputs_doc + body + "\n"
    return CSource(name=name, code=code, header=header, args=tuple(argnames), n_outputs=len(flat))


# ----------------------------------------------------------------------------- compiling
# (sympy-free helpers, shared with the numeric layer's banded solver)
_library_key = library_key
_library_path = library_path


# ----------------------------------------------------------------------------- the bundle


@dataclass(frozen=True)
class CQuadratureBundle:
    """A compiled weighted sum: ``(nodes (q,), weights (q,), *span_args (m,)) -> {name: shape + (m,)}``.

    The first argument of the expressions runs over the nodes (row stride 1), the others over the
    spans (column stride 1); each output is Σ_i w_i · expr(node_i, span_j)."""

    args: tuple
    outputs: dict
    library: str
    _func: object = field(repr=False)
    _sizes: tuple = field(repr=False)

    def __call__(self, nodes, weights, *values):
        nodes = np.ascontiguousarray(nodes, dtype=np.float64)
        weights = np.ascontiguousarray(weights, dtype=np.float64)
        arrs = [np.ascontiguousarray(v, dtype=np.float64) for v in values]
        m = arrs[0].shape[0] if arrs else 1
        meta = [len(nodes), m, nodes.ctypes.data, 1, 0]
        for a in arrs:
            meta += [a.ctypes.data, 0, 1 if a.shape and a.shape[0] != 1 else 0]
        packed = np.array(meta, dtype=np.int64)
        out = np.empty((self._sizes[-1], m))
        self._func(packed.ctypes.data, weights.ctypes.data, out.ctypes.data)
        res, k = {}, 0
        for (name, shape), size in zip(self.outputs.items(), self._sizes[:-1]):
            res[name] = out[k : k + size].reshape(shape + (m,))
            k += size
        return res


def make_c_quadrature(args: Sequence[sp.Symbol], flat: Sequence[sp.Expr], shapes: dict,
                      name: str = "quadrature") -> CQuadratureBundle:
    """Generate, compile (or fetch) and load a weighted-sum kernel (see :class:`CQuadratureBundle`).

    Raises
    ------
    CompilerNotFound
        When no compiler can build it.
    """
    cc = find_compiler()
    if cc is None:
        raise CompilerNotFound("no C compiler found (set $CC, or install gcc or clang)")
    name = _c_ident(name)
    key_text = "\0".join(["reduce", name, sp.srepr(tuple(args)), sp.srepr(tuple(flat)), _prelude_digest()])
    path = _library_path(name, _library_key(key_text, cc))
    if not path.exists():
        src = generate_c(args, flat, name=name, reduce_rows=True)
        path = compile_library(src.code, stem=name, key_text=key_text)
    lib = _LOADED.get(str(path))
    if lib is None:
        lib = _LOADED[str(path)] = ctypes.CDLL(str(path))
    func = getattr(lib, name + "_packed")
    func.restype = None
    func.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    sizes = [int(np.prod(s, dtype=int)) for s in shapes.values()]
    return CQuadratureBundle(args=tuple(str(a) for a in args), outputs=dict(shapes), library=str(path), _func=func,
                             _sizes=tuple(sizes) + (sum(sizes),))


def make_c_bundle(args: Sequence[sp.Symbol], flat: Sequence[sp.Expr], shapes: dict,
                  name: str = "kernel") -> CKernelBundle:
    """Generate, compile (or fetch from the cache) and load the C kernel of one bundle.

    Raises
    ------
    CompilerNotFound
        When no compiler can build it (the caller falls back to numpy with a warning).
    """
    cc = find_compiler()
    if cc is None:
        raise CompilerNotFound("no C compiler found (set $CC, or install gcc or clang)")
    name = _c_ident(name)
    key_text = "\0".join([name, sp.srepr(tuple(args)), sp.srepr(tuple(flat)), _prelude_digest()])
    path = _library_path(name, _library_key(key_text, cc))
    if not trusted_library(path):  # generate only on a cache miss: printing with CSE takes about a second
        src = generate_c(args, flat, name=name)
        path = compile_library(src.code, stem=name, key_text=key_text)
    return load_c_bundle(path, name, tuple(str(a) for a in args), dict(shapes))


def write_standalone(family: str, folder: str | os.PathLike) -> list[Path]:
    """Write the span kernel of ``family`` as a standalone ``.c``/``.h`` pair into ``folder``.

    The function is ``symspiral_<family>_span``: arguments as the family's derived ``args`` (closed
    form: a, b, L, θ_a, θ_b, dx, dy → residual (3) and Jacobian (3×5, row-major)) or, for
    quadrature families, (t, a, b, L) → integrand, its (a, b, L) derivatives, heading and its
    derivatives; the header documents the output order.  Returns the paths written.
    """
    from ..families import get_family
    from ..symbolic import derive
    from .bundle import flatten_outputs
    from .kernels import span_outputs

    fam = get_family(family)
    d = derive(fam)
    args, outputs = span_outputs(d)
    flat, shapes = flatten_outputs(outputs)
    stem = "symspiral_" + _c_ident(fam.key.replace(":", "_").replace(".", "p").replace("-", "m")) + "_span"
    order = "; ".join(f"{k}{list(s) if s else ''}" for k, s in shapes.items())
    doc = (f"Span kernel of the '{fam.key}' family ({d.method} chord). Outputs in order, row-major: {order}. "
           "Grid point (i, j) of argument x is p_x[i*r_x + j*c_x]; output k at out[(k*rows + i)*cols + j].")
    src = generate_c(args, flat, name=stem, doc=doc)
    folder = Path(folder)
    from ..errors import InputError
    from symspiral.io import write_atomic

    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot write into {folder}: {getattr(exc, 'strerror', None) or exc}") from None
    c_path, h_path = folder / f"{stem}.c", folder / f"{stem}.h"
    write_atomic(c_path, f'#include "{stem}.h"\n' + src.code)  # atomic; links written through, FIFOs refused
    write_atomic(h_path, src.header)
    return [c_path, h_path]
