"""The whole square G2 solve in one compiled call, for the built-in families and any declared one.

One C entry point does what :func:`symspiral.interpolate` does for the common square cases: the
checks of the points, the cubic C² start (not-a-knot, or clamped to given end tangents) with the
circle repair of radii and end tangents (Kuroda et al. 1998, sec. 3.2), the span rows of eqs. (9)–(10)
in the scaled form of :class:`symspiral.system.System`, constraint rows, and damped Newton (eq. (13))
with :func:`symspiral.numeric.newton.newton`'s stopping rule, line search and polish.  Unknowns are
interleaved per point — (ρ of the point's knots, θ_i, Δs_i) — so a span's five unknowns are adjacent
columns and the Jacobian's band is fixed (3 below, 3 above the diagonal without constraints).

The span kernel and the constraint kernels are generated from the derived sympy expressions
(:func:`generate_kernels`): from the closed-form chord where the family has one, else the held
Gauss–Legendre span kernel (``whole_solve_quadrature.h``: for a heading polynomial in t, one rule per
span whose node count an a priori bound from the heading's coefficients picks; else panels per span
until the 16-node error predicted from the 4-, 8- and 16-node rules is below u of the chord) over
generated functions of the integrand and its derivatives.  For the built-in log
spiral and clothoid they are held, as generated, in ``whole_solve_kernels_<family>.c`` with the
special-function prelude in ``whole_solve_prelude.h`` (:func:`write_kernels` writes them; a test
checks they equal a fresh generation), so solving needs no sympy.  The engine
(``whole_solve_engine.c``) is compiled with the kernels into a CPython extension module when the
package is installed (``setup.py``: ``symspiral.codegen._whole_solve_<family>``, used when its
``build_key`` is the SHA-256 of today's source) or else at first use, cached on disk like
:mod:`symspiral.numeric.cbuild`'s libraries: the file name carries the SHA-256 key of the source, the
compiler, the flags and the Python ABI, and the module carries that key (``build_key``), checked on load.

A declared family (any other :class:`~symspiral.families.Family`) gets its kernels generated at
first use and its module recorded in a manifest (:mod:`symspiral.codegen.store`) under the
fingerprint of the package's generating sources (the toolkit's version), the compiler, and
:func:`declaration_fingerprint` (the declaration's bytecode and the values it reads, computed without
sympy); the manifest names the module file with its SHA-256 and its build key (the hash of the
generated source, i.e. of the derived expressions).  A later process loads it without sympy, a
derivation or a compiler.  A family whose heading has no closed form is not compiled
(:class:`NotCompilable`, the general path integrates it).

Curvature-valued families (the clothoid, declared ones) use the engine compiled with
``WS_CURVATURE_KNOTS``: their knot unknowns are curvatures (started at the cubic's curvature, no
circle repair, no sign kept — a span may inflect or be straight, as in the general path), and they
take single knots, tangent pins and merges (the merge row on the knot curvatures: for the clothoid,
whose curvature is linear in arclength, two merged spans are one clothoid, so the default not-a-knot
ends are solved here too).  Radius-valued families take the log spiral's engine: one
turning direction, the circle repair of the start, radius pins, double knots (merges only for the
log spiral).

Inputs it cannot solve exactly as the general path does come back with status ``"not handled"``
(the caller then takes the general path, which also raises the right :class:`~symspiral.errors.InputError`);
a Newton that finds no descent returns its last iterate with status ``"no descent"`` so the caller
continues in the general Newton (which has Levenberg–Marquardt steps).
"""

from __future__ import annotations

import functools
import importlib.machinery
import importlib.util
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..numeric.cbuild import sha256, CompilerNotFound, _compiler_id, _digest, _record, cache_folder, find_compiler, \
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
    "compiled_solve_mixed",
    "curvature_knots",
    "declaration_fingerprint",
    "generate_kernels",
    "generate_mixed_kernels",
    "MIXED",
    "NotCompilable",
    "span_turning",
    "write_kernels",
]

_HERE = Path(__file__).resolve().parent
#: families with a held kernel source
FAMILIES = ("logspiral", "clothoid")
#: families whose knot unknowns are curvatures (the engine built with WS_CURVATURE_KNOTS)
from ._ws_source import CURVATURE_FAMILIES  # noqa: E402
#: flags of the extension module (contraction off so rounding matches numpy's).  -O3, as the install-time
#: build (setup.py: Python's own CFLAGS): its vectorized loops and inlining cut a 10,000-point solve's
#: instructions by 9 % against -O2 (callgrind), results to the bit (no reassociation without -ffast-math);
#: the build takes about 1 s more
EXT_CFLAGS = ("-O3", "-fPIC", "-shared", "-std=c99", "-ffp-contract=off", "-fno-math-errno")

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
class NotCompilable(ValueError):
    """A family the compiled whole solve cannot take (the message says why): the general path solves it."""


_CONSTRAINT_KERNELS = (("ws_c_tangent", "tangent"), ("ws_c_radius", "radius"), ("ws_c_curvature", "curvature"),
                       ("ws_c_merge", "merge"), ("ws_c_seam_tangent", "seam_tangent"),
                       ("ws_c_seam_radius", "seam_radius"), ("ws_c_seam_curvature", "seam_curvature"))


def _grid_function(args, flat, name: str) -> str:
    """One static grid function of :func:`~symspiral.codegen.c_backend.generate_c`, without its prelude."""
    from .c_backend import c_prelude, generate_c

    code = generate_c(args, flat, name=name).code.replace(c_prelude(), "", 1)
    cut = code.index(f"void {name}_packed(")
    return code[:cut].replace(f"void {name}(", f"static void {name}(", 1)


def _rows_function(code: str, name: str, rows: int = 3) -> str:
    """The grid function ``name`` of ``code`` (a :func:`_grid_function` text) cut to its first ``rows``
    outputs, as ``<name>_rows``: its statements that those outputs depend on, kept as they are, in their
    order (a dead-code pass over the generated lines, no new expression), so that each kept output is the
    same double the whole function gives.  The engine's line search judges its refused trials by these
    rows alone (``ws_rows`` in ``whole_solve_engine.c``)."""
    import re

    start = code.index(f"static void {name}(")
    text = code[start:code.index("\n}\n", start) + 3]
    head, body = text.split("        const int64_t o = i * cols + j;\n", 1)
    lines = body.split("\n")
    word = re.compile(r"[A-Za-z_][A-Za-z_0-9]*")
    define = re.compile(r"^\s*const double (\w+) = ")
    output = re.compile(r"^\s*out\[(\d+) \* M \+ o\] = ")
    call = re.compile(r"^\s*\w+\((.*)\);$")
    declare = re.compile(r"^\s*double ([\w, ]+);$")
    live, keep = set(), [False] * len(lines)
    for k in range(len(lines) - 1, -1, -1):
        ln = lines[k]
        m = output.match(ln)
        if m:
            keep[k] = int(m.group(1)) < rows
            if keep[k]:
                live.update(word.findall(ln.split("=", 1)[1]))
            continue
        m = define.match(ln)
        if m:
            keep[k] = m.group(1) in live
            if keep[k]:
                live.update(word.findall(ln.split("=", 1)[1]))
            continue
        m = declare.match(ln)
        if m:
            keep[k] = any(v.strip() in live for v in m.group(1).split(","))
            continue
        m = call.match(ln)
        if m and "&" in ln:  # a helper with outputs through pointers: kept whole where one output is used
            outs = re.findall(r"&(\w+)", ln)
            keep[k] = any(v in live for v in outs)
            if keep[k]:
                live.update(outs)
                live.update(word.findall(m.group(1)))
            continue
        keep[k] = True  # the loops' closing braces
    kept = "\n".join(ln for ln, k in zip(lines, keep) if k)
    head = head.replace(f"static void {name}(", f"static void {name}_rows(", 1)
    return (f"/* {name}'s first {rows} outputs alone (whole_solve._rows_function: its statements they use) */\n"
            + head + "        const int64_t o = i * cols + j;\n" + kept)


def _table(name: str, values) -> str:
    return f"static const double {name}[{len(values)}] = {{" + ", ".join(repr(float(v)) for v in values) + "};\n"


def generate_kernels(family="logspiral", rows: bool = True) -> str:
    """C source of the static kernels the engine calls, generated from the derived expressions.

    ``ws_span``: the family's span residuals (3) and Jacobian (3×5) of
    :func:`symspiral.symbolic.derive` — generated from the closed-form chord, or, for a family whose
    chord is a quadrature, the held Gauss–Legendre span kernel (``whole_solve_quadrature.h``) over
    the generated node functions ``ws_node`` (the integrand L (cos θ, sin θ) and its derivatives
    with respect to (a, b, L), and θ), ``ws_node_g`` and ``ws_end`` (θ(1) and its derivatives), and
    for a heading polynomial in t ``ws_hcoef`` (its coefficients in s = 2t − 1, for the bound that
    picks one rule's node count per span, :func:`_order_tables`);
    with ``rows`` and a closed-form chord ``ws_span_rows``, ``ws_span``'s three residual rows alone
    (:func:`_rows_function`; ``WS_SPAN_ROWS``: the line search's trials after a refused one);
    ``ws_heading``: θ(t) − θ_a (the loop check's turning);
    ``ws_c_tangent``, ``ws_c_radius``, ``ws_c_curvature``, ``ws_c_merge``, ``ws_c_seam_tangent``,
    ``ws_c_seam_radius``, ``ws_c_seam_curvature``: value and gradient of the constraint kinds of
    :mod:`symspiral.symbolic.constraint_kinds`; ``WS_GL_X``/``WS_GL_W``: numpy's 10-point
    Gauss–Legendre rule of :mod:`symspiral.numeric.cubic`.  The special-function prelude is included
    (``whole_solve_prelude.h``), not repeated.  For every family but the held log spiral and clothoid
    the kernels define ``WS_FINISH``: the engine then ends a converged Newton with its rounding-level
    finish (``ws_finish``: steps while some row is above ``u T_i``, the verdict's rounding level).

    Raises
    ------
    NotCompilable
        The family's heading is not in closed form (a quadrature heading): the general path solves it.
    """
    import sympy as sp

    from ..families import get_family
    from ..symbolic import derive
    from ..symbolic.constraint_kinds import expression
    from ._ws_source import PRELUDE_INCLUDE, QUADRATURE_INCLUDE
    from .bundle import flatten_outputs
    from .c_backend import generate_scalar_functions
    from .outputs import span_outputs

    fam = get_family(family)
    d = derive(fam)
    S = d.symbols
    t, a, b, L = S["t"], S["a"], S["b"], S["L"]
    heading = d.heading
    if heading.has(sp.Integral) or not heading.free_symbols <= {t, a, b, L}:
        raise NotCompilable(f"family {fam.key!r}: its heading has no closed form (the general path integrates it)")
    scalar = [("ws_heading", (t, a, b, L), flatten_outputs({"h": heading})[0])]
    grid = []
    if d.method == "closed":
        args, outputs = span_outputs(d)
        grid.append(("ws_span", args, flatten_outputs(outputs)[0]))
    else:
        abL = sp.Matrix([a, b, L])
        g = d.integrand
        phi1 = heading.subs(t, 1)
        node, _ = flatten_outputs({"g": g, "dg": g.jacobian(abL), "h": heading})
        end, _ = flatten_outputs({"phi": phi1, "dphi": sp.Matrix([phi1]).jacobian(abL).T})
        scalar += [("ws_node", (t, a, b, L), node), ("ws_node_g", (t, a, b, L), flatten_outputs({"g": g})[0]),
                   ("ws_end", (a, b, L), end)]
        coeffs = _heading_coefficients(heading, t)
        if coeffs is not None:  # one rule per span, its order from an a priori bound (whole_solve_quadrature.h)
            scalar.append(("ws_hcoef", (a, b, L), flatten_outputs({"c": sp.Matrix(coeffs)})[0]))
    for name, kind in _CONSTRAINT_KERNELS:
        expr, unknowns, params = expression(kind)
        f, _ = flatten_outputs({"value": expr, "grad": sp.Matrix([sp.diff(expr, v) for v in unknowns])})
        grid.append((name, unknowns + params, f))
    out = [f"/* Kernels of the whole solve, family '{fam.key}' ({d.method} chord): generated by "
           "symspiral.codegen.whole_solve.generate_kernels. Do not edit. */\n", PRELUDE_INCLUDE,
           generate_scalar_functions(scalar), "\n"]
    if fam.key not in FAMILIES:  # the engine's rounding-level finish (ws_finish) for every other family
        out.insert(1, "#define WS_FINISH 1\n")
    out += [_grid_function(a_, f, name) for name, a_, f in grid]
    if rows and d.method == "closed":  # the residual rows alone, for the line search's refused trials (WS_SPAN_ROWS)
        out += ["#define WS_SPAN_ROWS 1\n", _rows_function(out[len(out) - len(grid)], "ws_span")]
    x, w = np.polynomial.legendre.leggauss(10)
    out += [_table("WS_GL_X", x), _table("WS_GL_W", w)]
    if d.method != "closed":
        for n in (16, 8, 4):
            x, w = np.polynomial.legendre.leggauss(n)
            out += [_table(f"WS_Q{n}_X", 0.5 * (x + 1.0)), _table(f"WS_Q{n}_W", 0.5 * w)]
        if coeffs is not None:
            out.append(_order_tables(len(coeffs) - 1))
        out.append(QUADRATURE_INCLUDE)
    return "".join(out)


#: radii of the Bernstein ellipses the a priori quadrature bound tries (whole_solve_quadrature.h)
_BOUND_RHO = (1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0, 32.0, 64.0, 128.0, 256.0, 1024.0, 4096.0)
#: the bound's target: the chord's quadrature error below this fraction of the span length (2^-63,
#: a thousandth of the rows' rounding unit)
_BOUND_EPS = 2.0 ** -63
#: the largest one-rule order; a span whose bound asks for more takes the adaptive panels
_BOUND_MAX_NODES = 16


def _heading_coefficients(heading, t):
    """The coefficients c_0 .. c_m of a heading polynomial in ``t``, in the variable s = 2t − 1
    (``heading = sum_k c_k s^k``, c_k expressions in a, b, L), or None when it is not a polynomial."""
    import sympy as sp

    if not heading.is_polynomial(t):
        return None
    s = sp.Symbol("s_ws", real=True)
    poly = sp.Poly(sp.expand(heading.subs(t, (s + 1) / 2)), s)
    if poly.degree() < 1:
        return None  # a constant heading (the straight segment): the panels' one 16-node rule is exact
    return [sp.factor_terms(c) for c in reversed(poly.all_coeffs())]


def _order_tables(degree: int) -> str:
    """The C tables of the one-rule path for a heading polynomial of ``degree``: the Gauss–Legendre rules
    of 1 .. _BOUND_MAX_NODES nodes on [0, 1] (rule n at n(n − 1)/2) and the ellipses' constants."""
    xs, ws = [], []
    for n in range(1, _BOUND_MAX_NODES + 1):
        x, w = np.polynomial.legendre.leggauss(n)
        xs += list(0.5 * (x + 1.0))
        ws += list(0.5 * w)
    rho = np.array(_BOUND_RHO)
    R = 0.5 * (rho + 1.0 / rho)
    C = np.log(32.0 / 15.0) - np.log(rho ** 2 - 1.0) - np.log(_BOUND_EPS)
    D = 2.0 * np.log(rho)
    return (f"#define WS_HEADING_POLY {degree}\n#define WS_QN_MAX {_BOUND_MAX_NODES}\n"
            f"#define WS_QB_COUNT {len(rho)}\n" + _table("WS_QN_X", xs) + _table("WS_QN_W", ws)
            + _table("WS_QB_R", R) + _table("WS_QB_C", C) + _table("WS_QB_D", D))


#: the held kernels of the mixed solve (kind="auto" on data that inflect): the clothoid's, with the log
#: spiral's span kernel beside them as ``ws_span_ls`` (:func:`generate_mixed_kernels`)
MIXED = "mixed"


def generate_mixed_kernels() -> str:
    """C source of the mixed engine's kernels (``WS_MIXED``): the clothoid's kernels of
    :func:`generate_kernels` (curvature knots, constraint kernels, tables) and the log spiral's span
    residuals and Jacobian, generated from its closed-form chord as ``ws_span_ls``.  The engine then
    evaluates each span with its own family's kernel; a log-spiral span whose knot is a curvature (next
    to a clothoid span) gets the radius 1/κ and its Jacobian column times −ρ², as
    :meth:`symspiral.core.system.System.evaluate` does."""
    from ..families import get_family
    from ..symbolic import derive
    from .bundle import flatten_outputs
    from .outputs import span_outputs

    d = derive(get_family("logspiral"))
    if d.method != "closed":  # the log spiral's chord is closed form (Kuroda et al. eq. (7))
        raise NotCompilable("the log spiral's chord is expected in closed form")
    args, outputs = span_outputs(d)
    ls = _grid_function(args, flatten_outputs(outputs)[0], "ws_span_ls")
    head = ("/* Kernels of the mixed whole solve (clothoid and log-spiral spans): generated by "
            "symspiral.codegen.whole_solve.generate_mixed_kernels. Do not edit. */\n#define WS_MIXED 1\n")
    # the G1 clothoid start's 40-node Gauss-Legendre rule on [0, 1], numpy's as numeric.g1_clothoid takes it
    x, w = np.polynomial.legendre.leggauss(40)
    tables = _table("WS_G1_T", 0.5 * (x + 1.0)) + _table("WS_G1_W", 0.5 * w)
    return head + generate_kernels("clothoid", rows=False) + "\n" + ls + tables  # its own evaluation: no rows kernel


def kernels_path(family: str = "logspiral") -> Path:
    return _HERE / f"whole_solve_kernels_{family}.c"


def prelude_path() -> Path:
    """The held special-function prelude the held kernels include."""
    from ._ws_source import PRELUDE

    return PRELUDE


def generate_prelude() -> str:
    """The text of ``whole_solve_prelude.h``: the special functions' C
    (:func:`~symspiral.codegen.c_backend.c_prelude`)."""
    from .c_backend import c_prelude

    return "/* The special functions of the whole solve's kernels: generated by symspiral.codegen.whole_solve." \
           "write_kernels from symspiral.special. Do not edit. */\n" + c_prelude() + "\n"


def write_kernels(family: str = "logspiral") -> Path:
    """Generate the kernels of the built-in ``family`` (and the shared prelude) and write them where
    the engine's build reads them."""
    path = kernels_path(family)
    path.write_text(generate_mixed_kernels() if family == MIXED else generate_kernels(family))
    prelude_path().write_text(generate_prelude())
    return path


# ----------------------------------------------------------------------------- the declaration's fingerprint
class _NoFingerprint(Exception):
    """A value whose content this fingerprint cannot tell apart from another's."""


_MAX_DEPTH = 4  # functions called from a declaration, followed this deep


def _value_fingerprint(v, depth: int) -> str:
    import types

    if v is None or isinstance(v, (bool, int, float, complex, str, bytes)):
        return type(v).__name__ + ":" + repr(v)
    if isinstance(v, (tuple, list, frozenset)):
        items = sorted(v, key=repr) if isinstance(v, frozenset) else v
        return type(v).__name__ + "(" + ",".join(_value_fingerprint(x, depth) for x in items) + ")"
    if isinstance(v, dict):
        return "dict(" + ",".join(_value_fingerprint(k, depth) + ":" + _value_fingerprint(x, depth)
                                  for k, x in sorted(v.items(), key=lambda kv: repr(kv[0]))) + ")"
    if isinstance(v, types.ModuleType):
        return "module " + v.__name__
    if isinstance(v, types.FunctionType):
        if depth >= _MAX_DEPTH:
            raise _NoFingerprint(v)
        return _function_fingerprint(v, depth + 1)
    if isinstance(v, (type, types.BuiltinFunctionType)):
        return f"{type(v).__name__} {getattr(v, '__module__', '')}.{getattr(v, '__qualname__', '')}"
    if hasattr(v, "tobytes") and hasattr(v, "dtype"):  # an array: its bytes, not its (abridged) repr
        return f"array {v.dtype} {getattr(v, 'shape', '')} " + sha256(v.tobytes()).hexdigest()
    mod = type(v).__module__ or ""
    if mod.split(".")[0] in ("sympy", "mpmath", "fractions", "decimal", "numpy"):
        return type(v).__name__ + ":" + repr(v)  # values whose repr is their content
    raise _NoFingerprint(v)


def _code_fingerprint(code, depth: int) -> list:
    import types

    parts = [code.co_code.hex(), repr(code.co_names), repr(code.co_varnames), repr(code.co_freevars)]
    for c in code.co_consts:
        parts.append("(" + "|".join(_code_fingerprint(c, depth)) + ")" if isinstance(c, types.CodeType)
                     else _value_fingerprint(c, depth))
    return parts


def _function_fingerprint(fn, depth: int = 0) -> str:
    """Bytecode, constants, and the values it reads from globals, closures and defaults."""
    import builtins

    code = fn.__code__
    parts = _code_fingerprint(code, depth)
    g = getattr(fn, "__globals__", {})
    for name in code.co_names:  # globals read, and attribute names (``sp.sin``: "sin" is not a global)
        if name in g:
            parts.append(name + "=" + _value_fingerprint(g[name], depth))
        elif hasattr(builtins, name):
            parts.append(name + "=builtin")
    for cell in fn.__closure__ or ():
        try:
            value = cell.cell_contents
        except ValueError:  # an empty cell
            parts.append("empty")
            continue
        parts.append(_value_fingerprint(value, depth))
    parts.append(_value_fingerprint(fn.__defaults__, depth))
    parts.append(_value_fingerprint(fn.__kwdefaults__, depth))
    return "\0".join(parts)


def declaration_fingerprint(fam) -> str | None:
    """SHA-256 of a family's declaration, computed without sympy: its key, end values, options and
    each declared function's bytecode with the values it reads (globals, closures, defaults: numbers,
    strings, containers of them, modules by name, sympy objects by their text, functions followed
    four calls deep), under this Python's version (whose bytecode it is).

    None when a declared form is not a plain Python function or reads a value whose content it
    cannot fingerprint (an object of another kind): its kernels are then generated in each process,
    never taken from a cache under a fingerprint that might stand for another declaration."""
    import types

    parts = [fam.key, fam.end_values, fam.chord_method, repr(fam.positive_only), repr(fam.params),
             sys.version.split()[0]]
    try:
        for attr in ("radius", "curvature", "heading", "chord"):
            fn = getattr(fam, attr)
            if fn is None:
                parts.append(attr + ": none")
            elif isinstance(fn, types.FunctionType):
                parts.append(attr + ": " + _function_fingerprint(fn))
            else:
                return None
    except _NoFingerprint:
        return None
    return sha256("\0\0".join(parts).encode()).hexdigest()


# ----------------------------------------------------------------------------- building (no sympy)
def module_source(family="logspiral") -> str:
    """The extension module's C source: Python.h, the kernels (held for the built-in families,
    generated for a declared one), the engine (with the band LU)."""
    from ._ws_source import assemble, module_source as assemble_held

    if isinstance(family, str) and (family in FAMILIES or family == MIXED):
        return assemble_held(family)
    from ..families import get_family
    from .c_backend import c_prelude

    fam = get_family(family)
    return assemble(generate_kernels(fam), fam.end_values == "curvature", prelude=c_prelude())


def _ext_suffix() -> str:
    """The extension modules' file suffix (sysconfig's EXT_SUFFIX, read without importing sysconfig)."""
    return importlib.machinery.EXTENSION_SUFFIXES[0] if importlib.machinery.EXTENSION_SUFFIXES else ".so"


def build_key(source: str, cc: str) -> str:
    """SHA-256 of the source, the compiler's identity, the flags and the Python ABI."""
    parts = [source, _compiler_id(cc), " ".join(EXT_CFLAGS), _ext_suffix(), sys.platform]
    return sha256("\0".join(parts).encode()).hexdigest()


def _load(path: Path, name: str):
    loader = importlib.machinery.ExtensionFileLoader(name, str(path))
    spec = importlib.util.spec_from_file_location(name, str(path), loader=loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


def _module_name(key: str) -> str:
    return "_symspiral_whole_" + "".join(ch if ch.isalnum() else "_" for ch in key)


def _compile_module(src: str, name: str, cc: str):
    """Build ``src`` into the cache (or find it there, trusted) and load it; ``(module, path, key)``."""
    key = build_key(src, cc)
    suffix = _ext_suffix()
    target = cache_folder() / f"{name}_{key[:24]}{suffix}"
    defines = [f"-DWS_BUILD_KEY=\"{key}\"", f"-DWS_MODULE_NAME_STR=\"{name}\"", f"-DWS_INIT_FUNC=PyInit_{name}"]
    if not trusted_library(target):  # missing, or not the file recorded when it was built: build it
        import subprocess
        import sysconfig
        import tempfile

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
    return mod, target, key


def build_module(family="logspiral"):
    """Compile (or load from the cache) the whole-solve extension module of ``family`` (a built-in
    family's key, or any family: its kernels are generated first).

    Raises
    ------
    CompilerNotFound
        No C compiler, it failed on the source, or a cached module does not carry the expected key.
    NotCompilable
        The family's heading has no closed form.
    """
    cc = find_compiler()
    if cc is None:
        raise CompilerNotFound("no C compiler found (set $CC, or install gcc or clang)")
    if isinstance(family, str) and (family in FAMILIES or family == MIXED):
        return _compile_module(module_source(family), f"_symspiral_whole_{family}", cc)[0]
    from ..families import get_family

    fam = get_family(family)
    return _compile_module(module_source(fam), _module_name(fam.key), cc)[0]


def _declared_module(fam):
    """The module of a family without held kernels: from the manifest recorded under its declaration's
    fingerprint (no sympy, no generation), else generated, built and recorded.

    The manifest (:mod:`symspiral.codegen.store`, plain JSON) is found under the package's source
    fingerprint (the toolkit's version), the compiler, and the declaration's fingerprint; it names the
    module file (loaded only when it hashes to the recorded value) and its build key (the SHA-256 of
    the generated source: the derived expressions), which the loaded module must carry."""
    from . import store

    cc = find_compiler()
    if cc is None:
        raise CompilerNotFound("no C compiler found (set $CC, or install gcc or clang)")
    fp = declaration_fingerprint(fam)
    entry = f"whole solve {fam.key} {fp}" if fp is not None else None
    name = _module_name(fam.key)
    if entry is not None:
        man = store.lookup(entry)
        if man is not None:
            try:
                mod = _load(Path(man["module"]), name)
                if getattr(mod, "build_key", None) == man["build_key"]:
                    return mod
            except (OSError, ImportError, KeyError, TypeError):
                pass  # rebuilt below
    mod, target, key = _compile_module(module_source(fam), name, cc)
    if entry is not None:
        store.record(entry, {"module": str(target), "build_key": key, "family": fam.key}, [target])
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


def _family_of(family):
    """The Family declared under ``family`` (a key or a Family), or None."""
    from ..families import Family, get_family

    if isinstance(family, Family):
        return family
    try:
        return get_family(family)
    except Exception:  # noqa: BLE001  (an unknown key: not ours to report; the general path names it)
        return None


#: modules loaded in this process, by family (key of a built-in family, or the Family)
_LOADED: dict = {}


def _module_or_reason(family):
    """The compiled module: the one built at install time when it is current, else built (or taken from
    the cache) at first use; or None and why not."""
    if isinstance(family, str) and (family in FAMILIES or family == MIXED):
        out = _builtin_module_or_reason(family)
        ident = family
    else:
        fam = _family_of(family)
        if fam is None:
            return None, f"no segment family {family!r}"
        if fam.key in FAMILIES and fam is _family_of(fam.key):
            out, ident = _builtin_module_or_reason(fam.key), fam.key
        else:
            out, ident = _declared_module_or_reason(fam), fam
    if out[0] is not None:
        _LOADED[ident] = out[0]
    return out


@functools.lru_cache(maxsize=None)
def _builtin_module_or_reason(family: str):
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


@functools.lru_cache(maxsize=64)
def _declared_module_or_reason(fam):
    try:
        return _declared_module(fam), ""
    except CompilerNotFound as exc:
        return None, str(exc)
    except NotCompilable as exc:
        return None, str(exc)
    except NotImplementedError as exc:  # the derivation cannot take the family: the general path says so
        return None, f"family {fam.key!r} cannot be derived: {exc}"
    except OSError as exc:
        return None, f"the compiled whole solve could not be loaded: {exc}"


def _clear_module_caches() -> None:
    _LOADED.clear()
    _builtin_module_or_reason.cache_clear()
    _declared_module_or_reason.cache_clear()


# forget every module loaded in this process (as functools' cache_clear, which this function had)
_module_or_reason.cache_clear = _clear_module_caches  # type: ignore[attr-defined]


def compiled_available(family="logspiral") -> tuple[bool, str]:
    """Whether the compiled solve of ``family`` (a key or a Family) can be used here, and if not, why."""
    mod, why = _module_or_reason(family)
    return mod is not None, why


def curvature_knots(family) -> bool:
    """Whether the family's knot unknowns are curvatures (the engine built with ``WS_CURVATURE_KNOTS``)."""
    if isinstance(family, str) and family in FAMILIES:
        return family in CURVATURE_FAMILIES
    fam = _family_of(family)
    return fam is not None and fam.end_values == "curvature"


def span_turning(family, a, b, L, samples: int = 64):
    """The heading's total variation over each span (a, b, L arrays), from ``samples + 1`` points of
    the compiled heading; None when the family's compiled module is not loaded in this process (it
    is not built for this)."""
    fam = family if isinstance(family, str) and family in FAMILIES else _family_of(family)
    if fam is not None and not isinstance(fam, str) and fam.key in FAMILIES and fam is _family_of(fam.key):
        fam = fam.key
    mod = _LOADED.get(fam) if fam is not None else None
    if mod is None or not hasattr(mod, "span_turning"):
        return None
    a, b, L = (np.ascontiguousarray(v, dtype=np.float64) for v in (a, b, L))
    out = np.empty(len(a))
    mod.span_turning(a, b, L, int(samples), out)
    return out


def compiled_span(family):
    """The compiled span kernel of ``family`` (a key or a Family; its module loaded, or built once and
    cached as for the compiled solve), or None where there is none: a function of a C-contiguous (7, m)
    array of the rows (a, b, L, θ_a, θ_b, dx, dy) that returns the span residuals (3, m) and their
    Jacobian (3, 5, m), as :meth:`symspiral.codegen.evaluation.FamilyKernels.span_stacked` returns them."""
    mod, _ = _module_or_reason(family)
    if mod is None or not hasattr(mod, "span"):
        return None

    def span(X: np.ndarray):
        out = np.empty((18, X.shape[1]))
        mod.span(X, out)
        return out[:3], out[3:].reshape(3, 5, X.shape[1])  # (the Jacobian's rows: 5 columns each)

    return span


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

    Covered: the log spiral everywhere, and ``kind="clothoid"`` or any other family (a declared one:
    its kernels generated at first use; a curvature-valued family takes single knots, tangent
    pins and merges, other pins come back "not handled"), ``end_tangents`` ``"cubic"``, two angles, or ``"free"`` with
    pins that make the system square; ``tangents``, ``radii``, ``curvatures`` pins, ``merge``,
    ``multiplicity``; not ``constraints=`` (equations), ``span_kinds``, ``segments_per_span > 1``, the
    reduced formulation or a callback.
    """
    fam = kind if kind is not None else family
    if alpha is not None or span_kinds or constraints or callback is not None:
        return False
    if not (isinstance(fam, str) and fam in FAMILIES) and (fam == "auto" or _family_of(fam) is None):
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
    mod = _module_or_reason(family)[0]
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


def solve_stack(mod, P: np.ndarray, enc, tol: float, maxiter: int, multiplicity=None) -> dict | None:
    """The compiled batch on a stack ``P`` (G, n1, 2) of point sets of one length in data units, all with
    the options ``enc`` (:func:`_encode`): each set framed in C as ``core.problem.Frame.of`` frames one
    (the same operations), solved, and where it converged its unknowns written in data units, all in one
    call without the GIL.  Returns ``u`` (G, N): knot values, lengths, angles; ``info`` (G, 4): status,
    reason, iterations, history length (status 5 where a point is not finite or the set has no extent:
    not solved); ``resid`` (G,), ``hist`` (G, maxiter + 1) (a transposed view: the call writes each set's
    history down a column), ``rowpar`` (G, 2 + constraints), ``K1``,
    ``nrow``, ``nc``; or None when ``multiplicity`` is not one integer per point."""
    G, n1 = P.shape[0], P.shape[1]
    m1 = None
    if multiplicity is not None:
        m1 = np.ascontiguousarray(multiplicity, np.int64)
        if m1.ndim != 1 or len(m1) != n1:
            return None
    K1 = int(m1.sum()) if m1 is not None else n1
    N = K1 + 2 * (n1 - 1) + 1
    mode, a0, a1, ci, cv = enc
    nc = 0 if ci is None else len(ci)
    if nc:
        ci, cv = np.ascontiguousarray(ci, np.int64), np.ascontiguousarray(cv, np.float64)
    else:
        ci = cv = None
    u = np.empty((G, N))
    info = np.empty((G, 4), np.int64)
    resid = np.empty(G)
    hist = np.empty((maxiter + 1, G))  # entry k of set s at [k, s]: the pages past the longest history untouched
    rowpar = np.empty((G, 2 + nc))
    if G:
        mod.solve_stack(np.ascontiguousarray(P, dtype=np.float64), m1, int(mode), float(a0), float(a1), ci, cv,
                        float(tol), int(maxiter), u, info, resid, hist, rowpar)
    return {"u": u, "info": info, "resid": resid, "hist": hist.T, "rowpar": rowpar, "K1": K1,
            "nrow": (0 if mode == 2 else 2) + nc, "nc": nc}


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
    mod = _module_or_reason(family)[0]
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


def compiled_solve_mixed(points, sign, *, merge_ends=(False, False), closed: bool = False, tol: float = 1e-12,
                         maxiter: int = 50) -> CompiledResult | None:
    """The square G2 solve of a spline whose spans mix log spirals and clothoids, in one compiled call.

    ``interpolate(points)`` with ``kind="auto"`` on data that inflect (Kuroda et al. 1998, sec. 6.1):
    span i is a log spiral turning ``sign[i]`` (+1 left, −1 right) or, where ``sign[i] == 0``, a clothoid
    (:func:`symspiral.core.problem.span_families`, :func:`~symspiral.core.problem.span_turning`).  The
    unknowns are the general problem's (:meth:`~symspiral.core.constraints.Layout.for_families`: a knot's
    value is a curvature where a clothoid span touches it, else a radius), its start the cubic's with the
    circle repair next to log-spiral spans and the minimal G1 clothoids on the clothoid spans
    (:func:`symspiral.core.start.clothoid_g1_start`), its rows the spans' and, at each end, the merge
    of the two end spans where ``merge_ends`` says so (the not-a-knot end of
    :func:`symspiral.core.problem._not_a_knot_ends`) or else the cubic's end tangent (the end circle's
    where the cubic inflects there).  ``points`` in the solve frame, single knots.

    ``closed``: a closed contour, ``points[n]`` equal to ``points[0]`` (:func:`symspiral.core.topology.build_typed`'s
    problem): the periodic cubic's start, the repair by the circle through each knot's point and its two
    neighbours around the seam, the G1 clothoids with the contour's winding kept, then the start with the
    circles' curvatures at the curvature knots where its residual is smaller
    (:func:`symspiral.core.start.circle_start`); the seam's two rows (:class:`~symspiral.core.constraints.Seam`:
    the tangent's winding, and the radius row where both seam knots are radii, else the curvature row)
    in place of the ends (``merge_ends`` is then ignored).

    Returns
    -------
    CompiledResult or None
        None when the compiled module is not available; ``u`` in the general layout's order, the
        rows' parameters in the engine's order (the end tangents kept, then the merges: NaN; closed,
        the seam's winding and the curvature row's mean chord in the solve frame, or 0 for the radius row).
    """
    mod = _module_or_reason(MIXED)[0]
    if mod is None:
        return None
    p = np.ascontiguousarray(points, dtype=np.float64)
    n = len(p) - 1
    sg = np.ascontiguousarray(sign, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or n < 3 or sg.shape != (n,):
        return _not_handled("points must be an (n+1, 2) array with n >= 3 and one sign per span")
    if closed:
        if not (p[0, 0] == p[-1, 0] and p[0, 1] == p[-1, 1]):
            return _not_handled("a closed contour's points end with its first point")
        u = np.empty(3 * n + 2)
        hist = np.empty(maxiter + 1)
        rowpar = np.empty(2)
        st, reason, it, hl, res = mod.solve_mixed(p, sg, 3, 0, None, None, float(tol), int(maxiter), u, hist, rowpar)
        return _result(u, n, n + 1, st, reason, it, hl, res, hist, int(maxiter), (), rowpar)
    m0, m1 = bool(merge_ends[0]), bool(merge_ends[1])
    merges = [s for s, on in ((0, m0), (n - 2, m1)) if on]
    ci = np.array([(3, s, 0) for s in merges], np.int64).reshape(-1, 3)
    cv = np.zeros(len(merges))
    end_mode = 2 if (m0 and m1) else 0
    skip = 0 if end_mode == 2 else int(m0) + 2 * int(m1)
    maxiter = int(maxiter)
    u = np.empty(3 * n + 2)
    hist = np.empty(maxiter + 1)
    rowpar = np.empty(2 + len(merges))
    st, reason, it, hl, res = mod.solve_mixed(p, sg, end_mode, skip, ci if len(merges) else None,
                                              cv if len(merges) else None, float(tol), maxiter, u, hist, rowpar)
    nrow = (0 if end_mode == 2 else 2 - int(m0) - int(m1)) + len(merges)
    return _result(u, n, n + 1, st, reason, it, hl, res, hist, maxiter, (), rowpar[:nrow])
