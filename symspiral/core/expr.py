"""A closed expression language for constraint strings: parsed, never evaluated as Python.

A constraint ``"rho_0 - 2*rho_3"`` given on the command line, to the API or read from a spline file
is parsed by Python's :mod:`ast` (which only builds a tree, it runs nothing) and the tree is walked
against a whitelist; the sympy expression is built node by node from that walk.  The language:

- numbers: integer and decimal literals (``2``, ``0.5``, ``1e-3``), finite, at most
  :data:`MAX_DIGITS` digits;
- names: the unknowns the caller allows (``rho_j``, ``ds_i``, ``theta_i`` …) and the constants
  ``pi`` and ``E``;
- operators ``+ - * / **`` (binary), unary ``-`` and ``+``, parentheses;
- calls of :data:`FUNCTIONS` (``sin cos tan exp log sqrt atan2 abs``; ``Abs`` as sympy prints it)
  with positional arguments.

Everything else — attribute access, subscripts, strings, comparisons, lambdas, comprehensions,
f-strings, starred or keyword arguments, walrus, any other name — is an
:class:`~symspiral.errors.InputError` naming the offending token.  Texts longer than
:data:`MAX_LENGTH` characters or nested deeper than :data:`MAX_DEPTH` are refused before sympy sees
them.  Every number on the way, literal or computed, is bounded in magnitude by
:data:`MAX_MAGNITUDE` before the next operation uses it, and a power of numbers is bounded before
sympy computes it: the digits of its exact value and its magnitude (taken exactly near a base of 1,
not from a float that rounds ``1 + 1e-20`` to 1.0).
"""

from __future__ import annotations

import ast
import math
from typing import Mapping

import sympy as sp

from symspiral.errors import InputError

__all__ = ["parse_expression", "check_expression", "to_text", "FUNCTIONS", "CONSTANTS", "MAX_LENGTH", "MAX_DEPTH",
           "MAX_DIGITS", "MAX_MAGNITUDE"]

#: longest accepted expression text (characters)
MAX_LENGTH = 2000
#: deepest accepted parse tree (nested operators, calls, parentheses)
MAX_DEPTH = 40
#: most digits of a number literal, and of an integer computed from literals
MAX_DIGITS = 400

#: the callable names and their sympy functions, with the number of arguments each takes
FUNCTIONS = {
    "sin": (sp.sin, 1),
    "cos": (sp.cos, 1),
    "tan": (sp.tan, 1),
    "exp": (sp.exp, 1),
    "log": (sp.log, 1),
    "sqrt": (sp.sqrt, 1),
    "atan2": (sp.atan2, 2),
    "abs": (sp.Abs, 1),
    "Abs": (sp.Abs, 1),
}

#: named constants
CONSTANTS = {"pi": sp.pi, "E": sp.E}

_BINOPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_OPERATOR_NAMES = {
    ast.BitXor: "^ (write powers as **)", ast.Mod: "%", ast.FloorDiv: "//", ast.MatMult: "@",
    ast.LShift: "<<", ast.RShift: ">>", ast.BitAnd: "&", ast.BitOr: "|", ast.Invert: "~", ast.Not: "not",
}


def _token(node: ast.AST, text: str) -> str:
    """The source text of ``node`` (shortened), for messages."""
    seg = ast.get_source_segment(text, node) if hasattr(node, "lineno") else None
    seg = seg if seg else type(node).__name__
    return seg if len(seg) <= 40 else seg[:37] + "..."


def _fail(what: str, text: str) -> InputError:
    shown = text if len(text) <= 80 else text[:77] + "..."
    return InputError(
        f"expression {shown!r}: {what}; constraints may use numbers, the unknowns' names, + - * / **, "
        f"parentheses, pi and the functions {', '.join(f for f in FUNCTIONS if f != 'Abs')}"
    )


def _number(value, node, text):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _fail(f"{_token(node, text)!r} is not a number", text)
    if isinstance(value, int):
        if value.bit_length() > MAX_DIGITS * 3.33:
            raise _fail(f"the number {_token(node, text)!r} has more than {MAX_DIGITS} digits", text)
        if abs(value) > MAX_MAGNITUDE:
            raise _fail(f"the number {_token(node, text)!r} is beyond the range of doubles (|value| up to "
                        f"{MAX_MAGNITUDE:g})", text)
        return sp.Integer(value)
    if not math.isfinite(value):
        raise _fail(f"the number {_token(node, text)!r} is not finite", text)
    return sp.Float(value, 17)  # the double exactly; printed with 17 digits it reads back the same


def to_text(expr: sp.Expr) -> str:
    """The text of ``expr`` in the language, floats with 17 significant digits so that
    :func:`parse_expression` rebuilds the same doubles (sympy prints 15 by default)."""
    floats = {f: sp.Float(float(f), 17) for f in expr.atoms(sp.Float) if f._prec <= 53}
    return sp.sstr(expr.xreplace(floats) if floats else expr)


#: largest magnitude of a number in an expression, computed or literal: constraints are evaluated
#: in doubles, and a bound is what makes every exact computation on the way a small one
MAX_MAGNITUDE = 1e300
_LOG_MAX = math.log(MAX_MAGNITUDE)


def _log_abs_bound(base: sp.Expr, node, text) -> float:
    """An upper bound of |ln |base|| for a number ``base`` (bounded, non-zero), exact near 1.

    A float of ``base`` rounds ``1 + 1e-20`` to 1.0, whose logarithm is 0: near 1 the bound is
    taken from ``base ∓ 1`` instead, which sympy evaluates to relative precision (|ln(1 + x)| ≤
    2|x| for |x| ≤ 1/2)."""
    v = complex(sp.N(base, 15))
    if not (math.isfinite(v.real) and math.isfinite(v.imag)):
        raise _fail(f"the power {_token(node, text)!r} is not finite", text)
    if abs(v.imag) > 1e-300 * max(1.0, abs(v.real)):
        return abs(math.log(abs(v)))
    near = 1.0 if v.real > 0 else -1.0
    if abs(abs(v.real) - 1.0) > 0.5:
        return abs(math.log(abs(v.real)))
    x = complex(sp.N(base - near, 15))
    if x == 0 and sp.simplify(base - near) != 0:
        raise _fail(f"cannot bound the power {_token(node, text)!r}", text)
    return 2.0 * abs(x)


def _exact_digits(x: sp.Expr) -> float:
    """Decimal digits of the larger of a rational number's numerator and denominator (0 otherwise)."""
    if isinstance(x, sp.Rational):
        return math.log10(max(abs(int(x.p)), int(x.q), 1))
    return 0.0


def _power(base: sp.Expr, expo: sp.Expr, node, text) -> sp.Expr:
    """``base ** expo``, refusing powers of numbers that would be huge (or tiny beyond a double) to compute.

    Both the size of the exact result (a rational to an integer or rational power is computed
    exactly: ``|exponent's numerator| × digits of the base``) and its magnitude (``|exponent| ×
    |ln |base||``, bounded exactly near 1) are bounded before sympy sees the power."""
    if base.is_number and expo.is_number:
        try:
            e = abs(complex(sp.N(expo, 15)))
        except (TypeError, ValueError):
            raise _fail(f"cannot evaluate the power {_token(node, text)!r}", text) from None
        if not math.isfinite(e):
            raise _fail(f"the power {_token(node, text)!r} is not finite", text)
        if base == 0 or base == 1 or base == -1 or expo == 0:
            return sp.Pow(base, expo)
        work = abs(int(expo.p)) * _exact_digits(base) if isinstance(expo, sp.Rational) else 0.0
        if work > MAX_DIGITS:
            raise _fail(f"the power {_token(node, text)!r} is too large to compute exactly (about {work:.3g} "
                        f"digits)", text)
        try:
            growth = e * _log_abs_bound(base, node, text)
        except (TypeError, ValueError):
            raise _fail(f"cannot evaluate the power {_token(node, text)!r}", text) from None
        if growth > _LOG_MAX * (1 + 1e-12):  # |result| may pass MAX_MAGNITUDE, or fall below its inverse
            raise _fail(f"the power {_token(node, text)!r} is beyond the range of doubles (|value| up to "
                        f"{MAX_MAGNITUDE:g})", text)
    elif expo.is_number:
        e = abs(complex(sp.N(expo, 15)))
        if not math.isfinite(e) or e > 1000:
            raise _fail(f"the exponent in {_token(node, text)!r} is too large", text)
    return sp.Pow(base, expo)


def _bounded(value: sp.Expr, node, text) -> sp.Expr:
    """``value`` when it has a symbol or when, a number, its magnitude is at most MAX_MAGNITUDE."""
    if not value.is_number:
        return value
    try:
        v = complex(sp.N(value, 15))
    except (TypeError, ValueError, OverflowError):
        raise _fail(f"cannot evaluate {_token(node, text)!r}", text) from None
    if not (math.isfinite(v.real) and math.isfinite(v.imag)) or abs(v) > MAX_MAGNITUDE:
        raise _fail(f"{_token(node, text)!r} is beyond the range of doubles (|value| up to {MAX_MAGNITUDE:g})", text)
    return value


def _build(node: ast.AST, text: str, names: Mapping[str, sp.Symbol], depth: int) -> sp.Expr:
    """The sympy expression of ``node``; every numeric value on the way bounded (:func:`_bounded`)."""
    out = _build_node(node, text, names, depth)
    return out if isinstance(node, (ast.Constant, ast.Name)) else _bounded(out, node, text)


def _build_node(node: ast.AST, text: str, names: Mapping[str, sp.Symbol], depth: int) -> sp.Expr:
    if depth > MAX_DEPTH:
        raise _fail(f"nested deeper than {MAX_DEPTH} levels", text)
    if isinstance(node, ast.Constant):
        return _number(node.value, node, text)
    if isinstance(node, ast.Name):
        if node.id in names:
            return names[node.id]
        if node.id in CONSTANTS:
            return CONSTANTS[node.id]
        if node.id in FUNCTIONS:
            raise _fail(f"the function {node.id!r} must be called, e.g. {node.id}(theta_0)", text)
        raise _fail(f"it names {node.id!r}, which is not one of the unknowns nor a constant", text)
    if isinstance(node, ast.UnaryOp):
        if isinstance(node.op, ast.USub):
            return -_build(node.operand, text, names, depth + 1)
        if isinstance(node.op, ast.UAdd):
            return _build(node.operand, text, names, depth + 1)
        op = _OPERATOR_NAMES.get(type(node.op), type(node.op).__name__)
        raise _fail(f"operator {op} is not allowed (in {_token(node, text)!r})", text)
    if isinstance(node, ast.BinOp):
        if type(node.op) not in _BINOPS:
            op = _OPERATOR_NAMES.get(type(node.op), type(node.op).__name__)
            raise _fail(f"operator {op} is not allowed (in {_token(node, text)!r})", text)
        a = _build(node.left, text, names, depth + 1)
        b = _build(node.right, text, names, depth + 1)
        if isinstance(node.op, ast.Add):
            return a + b
        if isinstance(node.op, ast.Sub):
            return a - b
        if isinstance(node.op, ast.Mult):
            return a * b
        if isinstance(node.op, ast.Div):
            if b == 0:
                raise _fail(f"division by zero in {_token(node, text)!r}", text)
            return a / b
        return _power(a, b, node, text)
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            raise _fail(f"{_token(node.func, text)!r} is not one of the allowed functions", text)
        if node.keywords:
            raise _fail(f"keyword arguments are not allowed (in {_token(node, text)!r})", text)
        func, arity = FUNCTIONS[node.func.id]
        if any(isinstance(a, ast.Starred) for a in node.args):
            raise _fail(f"starred arguments are not allowed (in {_token(node, text)!r})", text)
        if len(node.args) != arity:
            raise _fail(f"{node.func.id} takes {arity} argument(s), {_token(node, text)!r} has {len(node.args)}",
                        text)
        args = [_build(a, text, names, depth + 1) for a in node.args]
        if func is sp.exp and args[0].is_number and complex(sp.N(args[0], 15)).real > _LOG_MAX:
            raise _fail(f"{_token(node, text)!r} is beyond the range of doubles (|value| up to "
                        f"{MAX_MAGNITUDE:g})", text)
        return func(*args)
    what = {
        ast.Attribute: "attribute access", ast.Subscript: "subscripts", ast.Lambda: "lambdas",
        ast.ListComp: "comprehensions", ast.SetComp: "comprehensions", ast.DictComp: "comprehensions",
        ast.GeneratorExp: "comprehensions", ast.JoinedStr: "f-strings", ast.NamedExpr: "assignments",
        ast.Compare: "comparisons", ast.BoolOp: "and/or", ast.IfExp: "if-expressions", ast.Starred: "starred arguments",
        ast.Tuple: "tuples", ast.List: "lists", ast.Dict: "dicts", ast.Set: "sets", ast.Await: "await",
        ast.Yield: "yield", ast.YieldFrom: "yield", ast.Slice: "slices",
    }.get(type(node), type(node).__name__)
    raise _fail(f"not allowed: {what} (in {_token(node, text)!r})", text)


def check_expression(expr: sp.Basic, what: str = "expression") -> sp.Expr:
    """Check that a sympy expression uses only the language's vocabulary (so that its printed form
    parses back) and is real and finite; return it."""
    if not isinstance(expr, sp.Expr):
        raise InputError(f"{what} {expr!r} is not a sympy expression (e.g. an equation or a boolean)")
    if expr.has(sp.I, sp.zoo, sp.oo, sp.nan, -sp.oo):
        raise InputError(f"{what} {expr}: complex or infinite values are not allowed")
    allowed = {f for f, _ in FUNCTIONS.values()}
    for f in expr.atoms(sp.Function):
        if f.func not in allowed:
            raise InputError(f"{what} {expr}: the function {f.func.__name__} is not allowed (use "
                             f"{', '.join(n for n in FUNCTIONS if n != 'Abs')})")
    for a in sp.preorder_traversal(expr):
        if not isinstance(a, (sp.Symbol, sp.Number, sp.Add, sp.Mul, sp.Pow, sp.Function, sp.NumberSymbol)):
            raise InputError(f"{what} {expr}: {type(a).__name__} is not part of the constraint language")
    return expr


def parse_expression(text: str, names: Mapping[str, sp.Symbol]) -> sp.Expr:
    """Parse ``text`` into a sympy expression in the symbols ``names`` (name -> Symbol).

    Parameters
    ----------
    text : str
        The expression, e.g. ``"rho_0 - 2*rho_3"`` or ``"sin(theta_1) - 0.5"``.
    names : mapping of str to sympy.Symbol
        The names the expression may use besides ``pi``, ``E`` and the functions.

    Returns
    -------
    sympy.Expr

    Raises
    ------
    InputError
        Anything outside the language (see the module docstring), naming the offending token.
    """
    if not isinstance(text, str):
        raise InputError(f"an expression must be a string, not {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise _fail(f"longer than {MAX_LENGTH} characters ({len(text)})", text)
    if not text.strip():
        raise _fail("it is empty", text)
    bad = next((c for c in text if not (c.isprintable() or c in " \t")), None)
    if bad is not None:
        raise _fail(f"control character {bad!r}", text)
    depth = 0
    for c in text:  # the parser itself recurses on brackets: bound them before it sees them
        depth += c in "([{"
        depth -= c in ")]}"
        if depth > MAX_DEPTH:
            raise _fail(f"nested deeper than {MAX_DEPTH} levels", text)
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        tok = text.strip()[max(0, (exc.offset or 1) - 1):][:20]
        raise _fail(f"not a valid expression near {tok!r}" if tok else "the expression is incomplete", text) \
            from None
    except (ValueError, RecursionError, MemoryError):
        raise _fail("it cannot be parsed", text) from None
    try:
        return check_expression(_build(tree.body, text.strip(), names, 0), "expression")
    except RecursionError:
        raise _fail(f"nested deeper than {MAX_DEPTH} levels", text) from None
