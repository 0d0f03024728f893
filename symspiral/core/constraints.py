"""Constraints on the spline's unknowns (Kuroda et al. 1998, sec. 3.2), each a derived equation row.

Every constraint is an instance of a :class:`ConstraintKind`: a sympy expression in a few local
unknowns and parameters, whose gradient sympy derives and whose kernel is generated once per
kind and evaluated vectorized over all instances.  The built-in kinds:

================  ==========================================================  ==================
kind              residual (dimensionless or angle)                           unknowns
================  ==========================================================  ==================
``tangent``       θ_i − A                                                     θ_i
``radius``        ρ/R − 1                                                     one radius at i
``curvature``     ρ κ − 1                                                     one radius at i
``merge``         Δρ_i/Δs_i − Δρ_{i+1}/Δs_{i+1} (one arc over spans i, i+1)    ρ, ρ, ρ, Δs, Δs
``equation``      any sympy expression in the named unknowns                  those it names
================  ==========================================================  ==================

Unknowns are named as in eq. (11): ``rho_0 … rho_K`` (K = k_n of eq. (5); with double knots a point
has two radii), ``ds_0 … ds_{n-1}``, ``theta_0 … theta_n``.  Radii carry the sign of the turning
(positive turning left).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Sequence, Union

import numpy as np

from symspiral.errors import InputError
from symspiral.symbolic.constraint_kinds import KINDS as _KINDS

__all__ = [
    "ConstraintKind",
    "ConstraintRow",
    "Tangent",
    "Radius",
    "Curvature",
    "Merge",
    "EqualLength",
    "Seam",
    "Equation",
    "Layout",
    "row_to_dict",
    "row_from_dict",
]


@dataclass(frozen=True)
class Layout:
    """Where each unknown lives in the vector u of eq. (11), for n spans and multiplicities m.

    ``k[i]`` is eq. (5): span i's radius goes from ``rho_{k_i}`` to ``rho_{k_i + 1}``.
    ``knot_kinds[j]`` is ``"rho"`` or ``"kappa"``: whether knot j's unknown is a radius or (next to
    a clothoid span, which may pass through zero curvature) a curvature; empty means all radii.

    ``tangent_multiplicity`` does for the tangent angles what eq. (4) does for the radii: 2 at a
    corner point (two angles, ``theta_{h_i - 1}`` ending span i − 1 and ``theta_{h_i}`` starting
    span i, h = cumsum − 1); empty means one angle per point.  ``closed``: point n is point 0 again
    (a closed contour; its seam rows are ordinary constraint rows).
    """

    multiplicity: tuple
    knot_kinds: tuple = ()
    free_points: tuple = ()
    tangent_multiplicity: tuple = ()
    closed: bool = False

    def kind(self, j: int) -> str:
        return self.knot_kinds[j] if self.knot_kinds else "rho"

    @functools.cached_property
    def is_kappa(self) -> np.ndarray:
        """Boolean array over knots: whose unknown is a curvature."""
        if not self.knot_kinds:
            return np.zeros(self.K + 1, bool)
        return np.asarray(self.knot_kinds, dtype=object) == "kappa"

    @classmethod
    def for_families(cls, multiplicity, families, free_points=(), tangent_multiplicity=(),
                     closed: bool = False) -> "Layout":
        """The layout of a spline whose span i is of family ``families[i]``: a knot's unknown is a
        curvature when a curvature-declared family (the clothoid) touches it, else a radius."""
        from symspiral.families import curvature_mask

        tm = tuple(int(t) for t in tangent_multiplicity)
        tm = () if all(t == 1 for t in tm) else tm
        plain = cls(tuple(multiplicity))
        kinds = np.full(plain.K + 1, "rho", dtype=object)
        ia, ib = plain.span_radii()
        curv = curvature_mask(families)
        kinds[ia[curv]] = "kappa"
        kinds[ib[curv]] = "kappa"
        if closed and "kappa" in (kinds[0], kinds[-1]):
            # the seam's two knots are one point: one kind, as an inner knot next to a clothoid span has
            # (a radius there would be infinite where the clothoid passes through zero curvature)
            kinds[0] = kinds[-1] = "kappa"
        kinds = kinds.tolist()
        kinds = () if all(k == "rho" for k in kinds) else tuple(kinds)
        return cls(tuple(multiplicity), kinds, tuple(int(i) for i in free_points), tm, bool(closed))

    @functools.cached_property
    def k(self) -> np.ndarray:
        return np.cumsum(self.multiplicity) - 1

    @property
    def n(self) -> int:
        return len(self.multiplicity) - 1

    @property
    def K(self) -> int:
        return int(self.k[-1])

    @functools.cached_property
    def h(self) -> np.ndarray:
        """Tangent-angle knot of each point (the one starting span i; at a corner h_i − 1 ends span i − 1)."""
        if not self.tangent_multiplicity:
            return np.arange(self.n + 1)
        return np.cumsum(self.tangent_multiplicity) - 1

    @property
    def T(self) -> int:
        """Index of the last tangent-angle knot (n without corners)."""
        return int(self.h[-1])

    @property
    def corners(self) -> tuple:
        """Points with two tangent angles."""
        return tuple(int(i) for i, t in enumerate(self.tangent_multiplicity) if t == 2)

    @property
    def size(self) -> int:
        return self.K + 1 + self.n + self.T + 1 + 2 * len(self.free_points)

    def point_xy(self, k):
        """Indices of the x and y unknowns of the k-th free point (``free_points[k]``)."""
        base = self.K + 1 + self.n + self.T + 1
        k = np.asarray(k)
        return base + 2 * k, base + 2 * k + 1

    def rho(self, j):
        return np.asarray(j)

    def ds(self, i):
        return self.K + 1 + np.asarray(i)

    def theta(self, i):
        """Index of the tangent angle at point(s) ``i`` (at a corner: the one starting span i)."""
        i = np.asarray(i)
        if self.tangent_multiplicity:
            i = self.h[i]
        return self.K + 1 + self.n + i

    def theta_knot(self, j):
        """Index of tangent-angle knot ``j`` (0..T)."""
        return self.K + 1 + self.n + np.asarray(j)

    def span_radii(self):
        """Indices (a, b) of each span's start and end radius."""
        a = self.k[:-1]
        return a, a + 1

    def span_thetas(self):
        """Indices (a, b) of each span's start and end tangent angle."""
        a = self.theta(np.arange(self.n))
        return a, a + 1

    def theta_index(self, point: int, side: str | None = None) -> int:
        """Index of the tangent angle at ``point``; ``side`` ('before'/'after') picks one at a corner."""
        if not 0 <= point <= self.n:
            raise InputError(f"point {point} does not exist: points are numbered 0..{self.n}")
        after = int(self.theta(point))
        two = bool(self.tangent_multiplicity) and self.tangent_multiplicity[point] == 2
        if not two:
            return after
        if side is None:
            raise InputError(f"point {point} is a corner with two tangents: say side='before' or side='after'")
        if side not in ("before", "after"):
            raise InputError(f"side must be 'before' or 'after', not {side!r}")
        return after - 1 if side == "before" else after

    def radius_index(self, point: int, side: str | None = None) -> int:
        """Index of the radius at ``point``; ``side`` ('before'/'after') picks one at a double knot."""
        if not 0 <= point <= self.n:
            raise InputError(f"point {point} does not exist: points are numbered 0..{self.n}")
        before = int(self.k[point - 1] + 1) if point > 0 else None
        after = int(self.k[point]) if point < self.n else None
        if side is None:
            if before is not None and after is not None and before != after:
                raise InputError(
                    f"point {point} is a double knot with two radii: say side='before' or side='after'"
                )
            return after if after is not None else before
        if side not in ("before", "after"):
            raise InputError(f"side must be 'before' or 'after', not {side!r}")
        idx = before if side == "before" else after
        if idx is None:
            raise InputError(f"point {point} has no radius {side} it (it is an end point)")
        return idx

    @functools.cached_property
    def names(self) -> list[str]:
        return (
            [f"{self.kind(j)}_{j}" for j in range(self.K + 1)]
            + [f"ds_{i}" for i in range(self.n)]
            + [f"theta_{i}" for i in range(self.T + 1)]
            + [f"{c}_{i}" for i in self.free_points for c in ("x", "y")]
        )


class ConstraintKind:
    """A constraint equation ``expr(unknowns; params) = 0`` with its derived gradient.

    ``expr`` is a sympy expression in the sympy symbols ``unknowns`` and ``params``; or, for the
    built-in kinds, a function building it from symbols named by the strings ``unknowns`` and
    ``params`` (declared so, this module imports no sympy until a derivation is needed).
    """

    def __init__(self, name: str, expr, unknowns: tuple, params: tuple = (), *, assumptions: dict | None = None):
        self.name = name
        self._expr = expr
        self._unknowns = tuple(unknowns)
        self._params = tuple(params)
        self._assumptions = assumptions or {}
        self._kernels: dict = {}

    def __repr__(self):
        return f"ConstraintKind({self.name!r})"

    @property
    def n_unknowns(self) -> int:
        return len(self._unknowns)

    @property
    def n_params(self) -> int:
        return len(self._params)

    def _symbols(self, names):
        import sympy as sp

        return tuple(sp.Symbol(n, **self._assumptions.get(n, {"real": True})) if isinstance(n, str) else n
                     for n in names)

    @functools.cached_property
    def unknowns(self) -> tuple:
        return self._symbols(self._unknowns)

    @functools.cached_property
    def params(self) -> tuple:
        return self._symbols(self._params)

    @functools.cached_property
    def expr(self):
        return self._expr(*self.unknowns, *self.params) if callable(self._expr) else self._expr

    @property
    def kernel(self):
        return self.kernel_for("numpy")

    def solver_kernel(self, backend: str):
        """The kernel a solve with kernel back end ``backend`` uses: compiled for the built-in kinds
        (cached), numpy for user equations (compiling each would cost more than it saves)."""
        if backend in ("c", "symengine") and not (callable(self._expr) and self.name in _BUILTIN_NAMES):
            backend = "numpy"
        return self.kernel_for(backend)

    def kernel_for(self, backend: str = "numpy"):
        """The kernel of this kind for ``backend`` ("numpy", "mpmath", "c"), generated once per kind.

        Every back end evaluates the same expression and derived gradient.  The compiled kernels of
        the built-in kinds are found from a warm cache without sympy (:mod:`symspiral.codegen.store`).
        """
        if backend in self._kernels:
            return self._kernels[backend]
        store_name = f"constraint {self.name}" if backend == "c" and callable(self._expr) and \
            self.name in _BUILTIN_NAMES else None
        if store_name is not None:
            from symspiral.codegen import store
            from symspiral.codegen.cload import load_c_bundle

            man = store.lookup(store_name)
            if man is not None:
                try:
                    k = load_c_bundle(man["path"], man["name"], man["args"], man["outputs"])
                    self._kernels[backend] = k
                    return k
                except (OSError, KeyError, TypeError, AttributeError):
                    pass
        import sympy as sp

        from symspiral.codegen.bundle import make_bundle

        grad = sp.Matrix([sp.diff(self.expr, v) for v in self.unknowns])
        name = "symspiral_constraint_" + "".join(ch if ch.isalnum() else "_" for ch in self.name)
        k = make_bundle(self.unknowns + self.params, {"value": self.expr, "grad": grad}, backend, name=name)
        if store_name is not None and getattr(k, "backend", "") == "c":
            from symspiral.codegen import store

            store.record(store_name, {"path": k.library, "name": name, "args": list(k.args),
                                      "outputs": {a: list(b) for a, b in k.outputs.items()}}, [k.library])
        self._kernels[backend] = k
        return k


@dataclass(frozen=True)
class ConstraintRow:
    """One equation row: its kind, the unknown indices it touches, its parameters, a label."""

    kind: ConstraintKind
    cols: tuple
    params: tuple
    label: str
    target: str = ""  # 'theta' / 'rho' for rows that pin one unknown (used for initial values)


# the built-in kinds, from their declarations in symspiral.symbolic.constraint_kinds (sympy-free)
def _builtin(name: str) -> ConstraintKind:
    d = _KINDS[name]
    return ConstraintKind(d.name, d.expr, d.unknowns, d.params, assumptions=d.assumptions or None)


TANGENT, RADIUS, CURVATURE = _builtin("tangent"), _builtin("radius"), _builtin("curvature")
RADIUS_K, CURVATURE_K = _builtin("radius_k"), _builtin("curvature_k")
MERGE, EQUAL_LENGTH = _builtin("merge"), _builtin("equal_length")
SEAM_TANGENT, SEAM_RADIUS = _builtin("seam_tangent"), _builtin("seam_radius")
SEAM_CURVATURE, SEAM_MIXED = _builtin("seam_curvature"), _builtin("seam_mixed")
_BUILTIN_NAMES = {"tangent", "radius", "curvature", "radius_k", "curvature_k", "merge", "equal_length",
                  "seam_tangent", "seam_radius", "seam_curvature", "seam_mixed"}


def _point(i, layout, what):
    i = int(i)
    if i < 0:
        i += layout.n + 1
    if not 0 <= i <= layout.n:
        raise InputError(f"{what}: point {i} does not exist (points are numbered 0..{layout.n})")
    return i


@dataclass(frozen=True)
class Tangent:
    """Tangent angle ``angle`` (radians) at ``point``; taken modulo 2π on the branch nearest the start."""

    point: int
    angle: float
    side: str | None = None

    def rows(self, layout: Layout):
        i = _point(self.point, layout, "tangent")
        j = layout.theta_index(i, self.side)
        label = f"tangent at point {i}" + (f" ({self.side})" if self.side else "")
        return [ConstraintRow(TANGENT, (j,), (float(self.angle),), label, "theta")]


@dataclass(frozen=True)
class Radius:
    """Signed radius of curvature ``radius`` at ``point`` (``side`` at a double knot)."""

    point: int
    radius: float
    side: str | None = None

    def rows(self, layout: Layout):
        i = _point(self.point, layout, "radius")
        if not np.isfinite(self.radius) or self.radius == 0:
            raise InputError(f"radius at point {i} must be finite and non-zero, not {self.radius}")
        j = layout.radius_index(i, self.side)
        kind = RADIUS if layout.kind(j) == "rho" else RADIUS_K
        return [ConstraintRow(kind, (j,), (float(self.radius),), f"radius at point {i}", "rho")]


@dataclass(frozen=True)
class Curvature:
    """Signed curvature ``curvature`` (= 1/ρ) at ``point``; zero curvature is no log spiral."""

    point: int
    curvature: float
    side: str | None = None

    def rows(self, layout: Layout):
        i = _point(self.point, layout, "curvature")
        j = layout.radius_index(i, self.side)
        if layout.kind(j) == "kappa":
            if not np.isfinite(self.curvature):
                raise InputError(f"curvature at point {i} must be finite, not {self.curvature}")
            return [ConstraintRow(CURVATURE_K, (j,), (float(self.curvature),), f"curvature at point {i}", "rho")]
        if not np.isfinite(self.curvature) or self.curvature == 0:
            raise InputError(
                f"curvature at point {i} must be finite and non-zero (a log spiral never straightens; "
                f"a clothoid span there can), not {self.curvature}"
            )
        return [ConstraintRow(CURVATURE, (j,), (float(self.curvature),), f"curvature at point {i}", "rho")]


@dataclass(frozen=True)
class Merge:
    """Spans ``span`` and ``span + 1`` form one spiral arc: the radius is linear across both (Fig. 2(d))."""

    span: int

    def rows(self, layout: Layout):
        i = int(self.span)
        if not 0 <= i < layout.n - 1:
            raise InputError(f"merge {i}: spans {i} and {i + 1} must both exist (spans are 0..{layout.n - 1})")
        if layout.multiplicity[i + 1] != 1:
            raise InputError(f"merge {i}: point {i + 1} is a double knot; a merged arc needs multiplicity 1 there")
        ka = int(layout.k[i])
        kinds = {layout.kind(j) for j in (ka, ka + 1, ka + 2)}
        if len(kinds) > 1:
            raise InputError(f"merge {i}: spans {i} and {i + 1} are of different families; only like spans merge")
        cols = (ka, ka + 1, ka + 2, int(layout.ds(i)), int(layout.ds(i + 1)))
        return [ConstraintRow(MERGE, cols, (), f"merge of spans {i} and {i + 1}")]


@dataclass(frozen=True)
class EqualLength:
    """Spans ``span`` and ``span + 1`` have equal arclength (segments of one span, sec. 6.2)."""

    span: int

    def rows(self, layout: Layout):
        i = int(self.span)
        if not 0 <= i < layout.n - 1:
            raise InputError(f"equal length {i}: spans {i} and {i + 1} must both exist")
        return [ConstraintRow(EQUAL_LENGTH, (int(layout.ds(i)), int(layout.ds(i + 1))), (),
                              f"equal arclength of segments {i} and {i + 1}")]


SEAM_LABELS = ("tangent continuity at the seam (point 0 = point n)",
               "curvature continuity at the seam (point 0 = point n)")


@dataclass(frozen=True)
class Seam:
    """The seam of a closed contour: point n is point 0, joined G2 (``"g2"``) or G1 (``"g1"``).

    ``winding`` is the tangent's total turning 2π·w; ``scale`` a length making the curvature row
    dimensionless."""

    continuity: str = "g2"
    winding: float = 2 * np.pi
    scale: float = 1.0

    def rows(self, layout: Layout):
        n, K = layout.n, layout.K
        out = [ConstraintRow(SEAM_TANGENT, (int(layout.theta(0)), int(layout.theta(n))), (float(self.winding),),
                             SEAM_LABELS[0])]
        if self.continuity == "g2":
            ka, kb = layout.kind(0), layout.kind(K)
            label = SEAM_LABELS[1]
            if ka == kb == "rho":
                out.append(ConstraintRow(SEAM_RADIUS, (0, K), (), label))
            elif ka == kb == "kappa":
                out.append(ConstraintRow(SEAM_CURVATURE, (0, K), (float(self.scale),), label))
            else:
                cols = (0, K) if ka == "rho" else (K, 0)
                out.append(ConstraintRow(SEAM_MIXED, cols, (), label))
        return out


@dataclass(frozen=True)
class Equation:
    """A user constraint ``expr = 0`` in the named unknowns (``rho_j``, ``ds_i``, ``theta_i``).

    ``expr`` is a sympy expression or a string in the constraint language of
    :mod:`symspiral.core.expr` (numbers, the unknowns' names, ``+ - * / **``, parentheses, ``pi`` and
    sin cos tan exp log sqrt atan2 abs), e.g. ``"rho_0 - 2*rho_3"`` or ``"ds_0 - ds_1"``.  Strings are
    parsed, never evaluated as Python.  Its Jacobian row is derived by sympy.
    """

    expr: Union[str, Any]

    def rows(self, layout: Layout):
        import sympy as sp

        from symspiral.core.expr import check_expression, parse_expression

        names = layout.names
        syms = {nm: sp.Symbol(nm, real=True) for nm in names}
        hint = (f"use {names[0]}..{names[layout.K]}, ds_0..ds_{layout.n - 1}, theta_0..theta_{layout.n}, "
                f"e.g. 'rho_0 - 2*rho_3' or 'ds_0 - ds_1'")
        if isinstance(self.expr, str):
            try:
                e = parse_expression(self.expr, syms)
            except InputError as exc:
                raise InputError(f"constraint: {exc} ({hint})") from None
        elif isinstance(self.expr, sp.Basic):
            e = check_expression(self.expr, "constraint")
        else:
            raise InputError(f"constraint {self.expr!r}: give a string or a sympy expression ({hint})")
        # accept the user's own Symbols of the same names, whatever their assumptions
        e = e.subs({s: syms[s.name] for s in e.free_symbols if s.name in syms})
        unknown = sorted(s.name for s in e.free_symbols if s.name not in syms)
        if unknown:
            raise InputError(f"constraint {self.expr!r} names {', '.join(unknown)}, which are not unknowns: {hint}")
        used = tuple(sorted((syms[s.name] for s in e.free_symbols), key=lambda s: names.index(s.name)))
        if not used:
            raise InputError(f"constraint {self.expr!r} names no unknown")
        kind = ConstraintKind(f"equation {e}", e, used)
        cols = tuple(names.index(s.name) for s in used)
        return [ConstraintRow(kind, cols, (), f"constraint {str(e)!r}")]


ConstraintLike = Union[Tangent, Radius, Curvature, Merge, Equation]


def _is_sympy(obj) -> bool:
    """A sympy object, told without importing sympy (it is loaded when the object exists)."""
    import sys

    sp = sys.modules.get("sympy")
    return sp is not None and isinstance(obj, sp.Basic)


def as_constraint(c) -> ConstraintLike:
    """Accept a constraint object, or a string/sympy expression meaning :class:`Equation`."""
    if isinstance(c, (Tangent, Radius, Curvature, Merge, EqualLength, Seam, Equation)):
        return c
    if isinstance(c, str) or _is_sympy(c):
        return Equation(c)
    raise InputError(f"not a constraint: {c!r} (use Tangent, Radius, Curvature, Merge, Equation or an expression)")


def resolve(constraints: Sequence, layout: Layout) -> list[ConstraintRow]:
    """All equation rows of ``constraints``; the same unknown pinned twice is an error naming both."""
    rows = []
    for c in constraints:
        rows.extend(as_constraint(c).rows(layout))
    pinned: dict[tuple, str] = {}
    for r in rows:
        if r.target:
            key = r.cols
            if key in pinned:
                raise InputError(f"dependent constraints: {pinned[key]} and {r.label} fix the same unknown; drop one")
            pinned[key] = r.label
    return rows


# ---------------------------------------------------------------- rows as plain data (spline JSON)
_BUILTIN_KINDS = {k.name: k for k in (TANGENT, RADIUS, CURVATURE, RADIUS_K, CURVATURE_K, MERGE, EQUAL_LENGTH,
                                      SEAM_TANGENT, SEAM_RADIUS, SEAM_CURVATURE, SEAM_MIXED)}


def row_to_dict(row: ConstraintRow) -> dict:
    """Plain-data form of an equation row, as stored in the spline JSON under ``"constraints"``.

    ``{"kind": name, "cols": [unknown indices], "params": [floats], "label": str}``, plus
    ``"target"`` for rows pinning one unknown and ``"expr"`` (the sympy expression as text, in the
    unknown names of eq. (11)) for user equations.  :func:`row_from_dict` rebuilds the row exactly.
    """
    out = {
        "kind": row.kind.name if row.kind.name in _BUILTIN_KINDS else "equation",
        "cols": [int(c) for c in row.cols],
        "params": [float(p) for p in row.params],
        "label": row.label,
    }
    if row.target:
        out["target"] = row.target
    if out["kind"] == "equation":
        from symspiral.core.expr import to_text

        out["expr"] = to_text(row.kind.expr)
    return out


def row_from_dict(d: dict, layout: Layout) -> ConstraintRow:
    """Inverse of :func:`row_to_dict` for a spline of ``layout``; a malformed record raises InputError."""
    from symspiral.validate import integer, real

    if not isinstance(d, dict):
        raise InputError(f"a constraint record is an object, not {type(d).__name__}")
    name, label = d.get("kind"), d.get("label", d.get("kind"))
    if not isinstance(name, str) or not isinstance(label, str):
        raise InputError(f"constraint record {str(d)[:80]}: \"kind\" and \"label\" must be strings")
    if not isinstance(d.get("cols"), list) or not isinstance(d.get("params", []), list) \
            or not isinstance(d.get("target", ""), str):
        raise InputError(f"constraint {label!r}: \"cols\" and \"params\" must be lists, \"target\" a string")
    cols = tuple(integer(c, f"constraint {label!r}: an unknown index") for c in d["cols"])
    params = tuple(real(p, f"constraint {label!r}: a parameter") for p in d.get("params", ()))
    if any(not 0 <= c < layout.size for c in cols):
        raise InputError(f"constraint {label!r}: unknown index out of range 0..{layout.size - 1}")
    if name == "equation":
        if "expr" not in d:
            raise InputError(f"constraint {label!r}: an equation record needs its \"expr\"")
        if not isinstance(d["expr"], str):
            raise InputError(f"constraint {label!r}: \"expr\" must be a string")
        (row,) = Equation(d["expr"]).rows(layout)
        if row.cols != cols:
            raise InputError(f"constraint {label!r}: its expression names unknowns {row.cols}, the record says {cols}")
        return ConstraintRow(row.kind, cols, (), label, str(d.get("target", "")))
    kind = _BUILTIN_KINDS.get(name)
    if kind is None:
        raise InputError(f"constraint {label!r}: unknown kind {name!r} (known: {', '.join(_BUILTIN_KINDS)}, equation)")
    if len(cols) != kind.n_unknowns or len(params) != kind.n_params:  # the counts: no sympy symbols made
        raise InputError(
            f"constraint {label!r}: kind {name!r} takes {kind.n_unknowns} unknown(s) and "
            f"{kind.n_params} parameter(s), the record has {len(cols)} and {len(params)}"
        )
    return ConstraintRow(kind, cols, params, label, str(d.get("target", "")))
