"""C kernel back end: sympy's C99 printer with common subexpressions, compiled at first use.

A bundle's flat list of outputs (see :mod:`symspiral.codegen.bundle`) becomes one C function

.. code-block:: c

    void NAME(int64_t rows, int64_t cols,
              const double *x0, int64_t r0, int64_t c0,     /* one triple per argument */
              ...,
              double *out);                                  /* (n_outputs, rows, cols) */

that loops once over a 2-D grid of evaluation points (all spans of a family, or Gauss nodes × spans),
each argument read through its own pair of element strides, so numpy broadcasting costs no copy.
The stable special functions are C functions in a prelude made from their records
(:mod:`symspiral.special`: the same series branches, switch points and coefficient arrays as the
numpy forms; ``powm1_x`` gets one coefficient table per constant exponent q, computed at
generation time).

The shared library is compiled with the system C compiler (``$CC``, else ``cc``/``gcc``/``clang``)
and cached on disk under a SHA-256 key of the source, the compiler and its flags, in
``$SYMSPIRAL_CACHE`` or the user cache folder (``$XDG_CACHE_HOME/symspiral``, ``~/.cache/symspiral``).
It is loaded with :mod:`ctypes`.  Floating-point contraction is off (``-ffp-contract=off``), so the
kernels round like the numpy ones; the back ends agree to about 1e-15 relative.
"""

from __future__ import annotations

import ctypes
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np
import sympy as sp
from sympy.printing.c import C99CodePrinter

from .cload import _LOADED, CKernelBundle, CQuadratureBundle, load_c_bundle, load_c_quadrature  # noqa: F401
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

# ----------------------------------------------------------------------------- the prelude
_HEAD = """#include <math.h>
#include <stdint.h>

/* The constants sympy's C99 printer names (M_PI, 1/pi as M_1_PI, ...): POSIX, not ISO C99, so
   defined here where <math.h> under -std=c99 leaves them out (values: the nearest doubles). */
#ifndef M_PI
#define M_E 2.718281828459045
#define M_LOG2E 1.4426950408889634
#define M_LOG10E 0.4342944819032518
#define M_LN2 0.6931471805599453
#define M_LN10 2.302585092994046
#define M_PI 3.141592653589793
#define M_PI_2 1.5707963267948966
#define M_PI_4 0.7853981633974483
#define M_1_PI 0.3183098861837907
#define M_2_PI 0.6366197723675814
#define M_2_SQRTPI 1.1283791670955126
#define M_SQRT2 1.4142135623730951
#define M_SQRT1_2 0.7071067811865476
#endif

/* The series sum_j a_j x^j, a_j = c[n - 1 - j], over the terms kept: four interleaved Horner
   chains in x^4 (powers j = 4k + r), joined at the end, a quarter of one chain's latency.
   Terms below the double-precision level are skipped: at |x| < 1/16 the n/4 lowest powers and at
   |x| < 1/4 the n/2 lowest already truncate below 2^-64 relative (the full series is for |x| < 1/2).
   Where the terms kept are a multiple of four (n = 64, every table here) each chain takes a term at
   every step: the same operations without the tests (a twentieth of a 10-point batch's instructions). */
static inline double symspiral_poly(const double *c, int n, double x) {
    double ax = fabs(x);
    int start = ax < 0.0625 ? n - n / 4 : (ax < 0.25 ? n - n / 2 : 0);
    int m = n - start;
    double x2 = x * x, x4 = x2 * x2;
    double p0 = 0.0, p1 = 0.0, p2 = 0.0, p3 = 0.0;
    if ((m & 3) == 0) {
        for (int k = m / 4 - 1; k >= 0; --k) {
            const double *q = c + (n - 4 - 4 * k); /* c[n - 4 - j] .. c[n - 1 - j], j = 4 k */
            p0 = p0 * x4 + q[3];
            p1 = p1 * x4 + q[2];
            p2 = p2 * x4 + q[1];
            p3 = p3 * x4 + q[0];
        }
        return (p0 + x * p1) + x2 * (p2 + x * p3);
    }
    for (int k = (m - 1) / 4; k >= 0; --k) {
        int j = 4 * k;
        p0 = p0 * x4 + c[n - 1 - j];
        p1 = p1 * x4 + (j + 1 < m ? c[n - 2 - j] : 0.0);
        p2 = p2 * x4 + (j + 2 < m ? c[n - 3 - j] : 0.0);
        p3 = p3 * x4 + (j + 3 < m ? c[n - 4 - j] : 0.0);
    }
    return (p0 + x * p1) + x2 * (p2 + x * p3);
}
static inline double symspiral_sign(double x) { return (double)((x > 0) - (x < 0)); }
"""
_PRELUDE_CACHE: dict = {}


def c_prelude() -> str:
    """C source of every registered special function (static inline, no global state).

    The records' C code (:mod:`symspiral.special`), each after the ones it needs, then the fused
    groups' (functions evaluated by one call on equal arguments)."""
    from ..special import registry
    from ..special.record import c_code

    key = registry.version()
    if key not in _PRELUDE_CACHE:
        parts = [_HEAD] + [c_code(r) for r in registry.c_order()] + [c_code(g) for g in registry.fused_groups()]
        _PRELUDE_CACHE.clear()
        _PRELUDE_CACHE[key] = "\n".join(p for p in parts if p)
    return _PRELUDE_CACHE[key]


def _prelude_digest() -> str:
    """SHA-256 of the prelude: part of a library's cache key (a changed record is a new library)."""
    import hashlib

    return hashlib.sha256(c_prelude().encode()).hexdigest()


def _specialisations(flat) -> dict:
    """``{(group, constants): tag}`` for the calls of records with ``c_constant_args`` all numbers."""
    from ..special import registry

    recs = {r.name: r for r in registry.records() if r.c_constant_args and r.c_specialise is not None}
    keys = set()
    for e in flat:
        for f in e.atoms(sp.Function):
            r = recs.get(type(f).__name__)
            if r is None:
                continue
            consts = tuple(f.args[i] for i in r.c_constant_args)
            if all(c.is_Number for c in consts) and not any(c == 0 for c in consts):
                keys.add((r.c_group or r.name, tuple(float(c) for c in consts)))
    tags, per_group = {}, {}
    for g, consts in sorted(keys):
        tags[g, consts] = f"q{per_group.get(g, 0)}"
        per_group[g] = per_group.get(g, 0) + 1
    return tags


# ----------------------------------------------------------------------------- printing
class _KernelPrinter(C99CodePrinter):
    """C99 printer: the special functions by name, small integer powers as products, sign()."""

    def __init__(self, tags: dict):
        super().__init__({"user_functions": {}})
        self._tags = tags
        from ..special import registry

        self._records = {r.name: r for r in registry.records()}

    def _print_Function(self, expr):
        name = type(expr).__name__
        rec = self._records.get(name)
        if rec is None:
            return super()._print_Function(expr)
        if rec.c_constant_args:
            consts = tuple(expr.args[i] for i in rec.c_constant_args)
            if all(c.is_Number for c in consts) and not any(c == 0 for c in consts):
                tag = self._tags[rec.c_group or rec.name, tuple(float(c) for c in consts)]
                rest = [a for i, a in enumerate(expr.args) if i not in rec.c_constant_args]
                return f"{name}_{tag}({', '.join(self._print(a) for a in rest)})"
        return f"{name}({', '.join(self._print(a) for a in expr.args)})"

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


def _fused():
    """Functions evaluated together by one C call on equal arguments: (names, C function, result prefix)."""
    from ..special import registry

    return tuple((g.names, g.c_function, g.prefix) for g in registry.fused_groups())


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
    # one specialised function (series table printed once) per constant argument tuple
    tags = _specialisations(flat)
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
    if reduce_rows:
        out_line = lambda k, code: f"        out[{k} * cols + j] += wt * ({code});"  # noqa: E731
    else:
        out_line = lambda k, code: f"        out[{k} * M + o] = {code};"  # noqa: E731
    _emit_body(lines, reps, reduced, sub, printer, out_line)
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
    extra = _specialised_code(tags)
    comment = "/* Generated by symspiral from sympy-derived expressions. Do not edit. */\n"
    if doc:
        comment += "/* " + doc.replace("*/", "* /") + " */\n"
    outputs_doc = f"/* {len(flat)} outputs, arguments: {', '.join(argnames)} */\n"
    header = (f"#ifndef SYMSPIRAL_{name.upper()}_H\n#define SYMSPIRAL_{name.upper()}_H\n#include <stdint.h>\n"
              + comment + outputs_doc + signature + ";\n#endif\n")
    code = comment + c_prelude() + extra + "\n" + outputs_doc + body + "\n"
    return CSource(name=name, code=code, header=header, args=tuple(argnames), n_outputs=len(flat))


def _emit_body(lines: list, reps, reduced, sub: dict, printer, out_line, indent: str = "        ") -> None:
    """Append the C statements of CSE'd expressions: the common subexpressions, then one line per
    output (``out_line(k, code)``).  The fused groups (logdiv and its two derivatives; the six
    clothoid moments) on equal arguments are evaluated by one call, emitted before the first use."""
    fused: dict = {}  # (group, args) -> symbols of the group's functions on those arguments
    fused_groups = _fused()

    def fuse(expr):
        expr = sp.sympify(expr)
        rep = {}
        for g, (names, cname, prefix) in enumerate(fused_groups):
            calls = [f for f in expr.atoms(sp.Function) if type(f).__name__ in names]
            for f in sorted(calls, key=sp.default_sort_key):
                key = (g, f.args)
                if key not in fused:
                    k = len(fused)
                    fused[key] = tuple(sp.Symbol(f"{prefix}{k}_{j}") for j in range(len(names)))
                    vs = fused[key]
                    a = ", ".join(printer.doprint(x.xreplace(sub)) for x in f.args)
                    lines.append(f"{indent}double {', '.join(map(str, vs))};")
                    lines.append(f"{indent}{cname}({a}, {', '.join('&' + str(v) for v in vs)});")
                rep[f] = fused[key][names.index(type(f).__name__)]
        return expr.xreplace(rep) if rep else expr

    for sym, expr in reps:
        expr = fuse(expr)
        lines.append(f"{indent}const double {sym} = {printer.doprint(expr.xreplace(sub))};")
    for k, expr in enumerate(reduced):
        lines.append(out_line(k, printer.doprint(fuse(expr).xreplace(sub))))


def _specialised_code(tags: dict) -> str:
    """C of the specialised functions (one coefficient table per constant argument tuple)."""
    from ..special import registry

    spec = {}
    for r in registry.records():
        if r.c_specialise is not None:
            spec.setdefault(r.c_group or r.name, r.c_specialise)
    return "".join(spec[g](consts, tag) for (g, consts), tag in tags.items())


def generate_scalar_functions(functions: Sequence[tuple]) -> str:
    """C source of ``static inline`` functions evaluating expressions at one point (no prelude).

    ``functions``: ``(name, args, flat)`` triples; each becomes
    ``static inline void name(double x0, ..., double *restrict out)`` writing ``out[k] = flat[k]``.
    The specialised special functions they call (constant exponents) are emitted once, before them,
    with tags shared by all the functions."""
    flats = [[sp.sympify(e) for e in flat] for _, _, flat in functions]
    tags = _specialisations([e for f in flats for e in f])
    printer = _KernelPrinter(tags)
    parts = [_specialised_code(tags)]
    for (name, args, _), flat in zip(functions, flats):
        argnames = [_c_ident(str(a)) for a in args]
        if len(set(argnames)) != len(argnames):
            raise ValueError("argument names collide after conversion to C identifiers")
        sub = {a: sp.Symbol(n) for a, n in zip(args, argnames)}
        reps, reduced = sp.cse(flat, symbols=sp.numbered_symbols("w"), optimizations="basic")
        params = ", ".join(f"const double {n}" for n in argnames)
        lines = [f"/* {len(flat)} outputs */", f"static inline void {_c_ident(name)}({params}, double *restrict out)",
                 "{"]
        _emit_body(lines, reps, reduced, sub, printer, lambda k, code: f"    out[{k}] = {code};", indent="    ")
        lines.append("}\n")
        parts.append("\n".join(lines))
    return "\n".join(p for p in parts if p)


# ----------------------------------------------------------------------------- compiling
# (sympy-free helpers, shared with the numeric layer's banded solver)
_library_key = library_key
_library_path = library_path


# ----------------------------------------------------------------------------- the bundle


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
    return load_c_quadrature(path, name, tuple(str(a) for a in args), dict(shapes))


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
    from .outputs import flatten_outputs, span_outputs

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
    from ..files import write_atomic

    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (OSError, ValueError) as exc:
        raise InputError(f"cannot write into {folder}: {getattr(exc, 'strerror', None) or exc}") from None
    c_path, h_path = folder / f"{stem}.c", folder / f"{stem}.h"
    write_atomic(c_path, f'#include "{stem}.h"\n' + src.code)  # atomic; links written through, FIFOs refused
    write_atomic(h_path, src.header)
    return [c_path, h_path]
