"""libspiro's equations for a Spiro point list, solved by one sparse Newton (numpy and scipy only).

Span model (Levien 2009, *From Spiral to Spline*, ch. 8: "the Spiro spline"): on the unit-length
parameter u ∈ [−½, ½] a span's tangent angle, relative to its value at the middle, is the quartic

    θ(u) = k₀u + k₁u²/2 + k₂u³/6 + k₃u⁴/24,

so its curvature θ'(u)/L is cubic in arclength (L the span's arclength).  The unit curve's chord is
z = ∫_{−½}^{½} e^{iθ(u)} du; the span is that curve scaled by |p_b − p_a| / |z| and rotated so that its
chord is the data chord.  A span has 0, 1, 2 or 4 free coefficients (the others are zero) by the
types of its two end points:

* 4 (curvature cubic) when either end is ``o``, or it starts at ``]`` or ends at ``[``;
* 2 (a clothoid) between two ``c``;
* 1 (a circular arc) from ``{`` / ``v`` to ``c`` and from ``c`` to ``v`` / ``}``;
* 0 (a straight line) otherwise (between ``[`` and ``]``, and between two of ``{ v }``).

The equations, one set a point and one set at each end of a 4-coefficient span:

* continuity of θ at ``c o [ ]``, of the curvature κ at ``c o``, of κ' and κ'' at ``o`` (G4);
* at a ``[`` or ``]`` end of a 4-coefficient span κ = 0: the curve meets the straight line G2;
* at a ``c`` end of a 4-coefficient span κ'' = 0; at a ``{``, ``}`` or ``v`` end κ' = κ'' = 0.

With these, every list has as many equations as unknowns.  The curvature rows are in physical units
(κ, κ', κ'' with respect to arclength, times a constant reference length to the matching power), the
tangent rows are angles taken modulo 2π; the start is every coefficient zero (the polygon) and the
steps are full Newton steps, after each of which a span's turn k₀ is reduced into (−2π, 2π]: libspiro's
iteration, so that among several solutions the one libspiro reaches is found (on its test path2, which
has several, plain Newton from the same start diverges; with the reduction it reaches libspiro's).

Chord integrals: composite Gauss–Legendre, 16 nodes a piece, enough pieces that each spans at most
3 radians of turning (the error bound (3/2)^32/32! · … is below 1e-16 of the chord); checked against
mpmath's quadrature at 30 digits in tests/test_spiro_g4.py.  The Jacobian is exact:
∂z/∂k_j = i ∫ u^{j+1}/(j+1)! e^{iθ} du over the same nodes.  A span that would turn by more than
4096 pieces' worth (12,288 radians) ends the solve as diverged (libspiro's path3 gets there).

Where a C compiler is found, the whole iteration is one compiled call (:mod:`symspiral.core.spiro_c`:
the evaluation, the step by Gaussian elimination with partial pivoting, dense up to 60 unknowns, else on
the Jacobian's band, and the stopping rules); otherwise the same loop runs here in numpy
(:func:`_evaluate_numpy`; LAPACK's band solver through scipy).  The band: columns span by span, a closed
list's spans folded (0, n−1, 1, n−2, …) so that its last span sits next to its first, rows in the order
of their mean column; the widths stay at about twice the open list's (7 and 7 for 'o' points).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from math import factorial

import numpy as np

from ..errors import ConvergenceError, InputError

__all__ = ["SpiroSystem", "spiro_system", "solve_spiro", "span_dofs", "unit_chord"]

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(16)
_TURN_PER_PIECE = 3.0
_MAX_PIECES = 4096
_DENSE_UP_TO = 60

#: 1/j! and the coefficient tables of θ^{(m)}(u) = Σ_j k_j u^{j-m+1}/(j-m+1)!, m = 0..3
_FACT = np.array([factorial(j) for j in range(6)], float)


def span_dofs(ty0: str, ty1: str) -> int:
    """Free coefficients of a span from a point of type ``ty0`` to one of type ``ty1`` (module docstring)."""
    if "o" in (ty0, ty1) or ty0 == "]" or ty1 == "[":
        return 4
    if ty0 == "c" and ty1 == "c":
        return 2
    if (ty0 in "{v[" and ty1 == "c") or (ty0 == "c" and ty1 in "}v]"):
        return 1
    return 0


@functools.lru_cache(maxsize=64)
def _nodes(pieces: int):
    """Composite Gauss–Legendre weights on [−½, ½], ∂θ/∂k_j = u^{j+1}/(j+1)! at the nodes and the two
    stacked as weights, shapes (m,), (4, m) and (m, 5)."""
    h = 1.0 / pieces
    u = (-0.5 + h * (np.arange(pieces)[:, None] + 0.5 * (_GL_NODES[None, :] + 1))).ravel()
    w = np.tile(0.5 * h * _GL_WEIGHTS, pieces)
    pw = np.stack([u ** (j + 1) / _FACT[j + 1] for j in range(4)])
    wpw = np.ascontiguousarray(np.vstack([w, w * pw]).T)  # (m, 5): the weights of z and of ∂z/∂k_j
    w.flags.writeable = pw.flags.writeable = wpw.flags.writeable = False
    return w, pw, wpw


def unit_chord(ks: np.ndarray):
    """Chord z = ∫_{−½}^{½} e^{iθ(u)} du of the unit spans with coefficients ``ks`` (n, 4), and its
    derivatives ∂z/∂k_j, shapes (n,) and (n, 4), complex."""
    ks = np.asarray(ks, float)
    worst = float((np.abs(ks) @ _BOUND).max(initial=0.0))  # max |θ'(u)| on [−½, ½]
    if not worst <= _MAX_PIECES * _TURN_PER_PIECE:  # past the quadrature's reach (or NaN): diverged
        raise ConvergenceError(f"the Spiro equations did not converge: a span's tangent would turn by up to "
                               f"{worst:.3g} radians (the Newton iteration diverged); libspiro also fails on such "
                               f"lists: move a point or change a type")
    pieces = int(min(_MAX_PIECES, max(1, math.ceil(worst / _TURN_PER_PIECE))))
    w, pw, wpw = _nodes(pieces)
    th = ks @ pw
    # (n, 5) real and imaginary parts of ∫ e^{iθ} du and ∫ u^{j+1}/(j+1)! e^{iθ} du (real products: BLAS)
    zr, zi = np.cos(th) @ wpw, np.sin(th) @ wpw
    return zr[:, 0] + 1j * zi[:, 0], zr[:, 1:] * 1j - zi[:, 1:]


def _theta_gradients(u: float) -> np.ndarray:
    """∂θ^{(m)}(u)/∂k_j = u^{j+1-m}/(j+1-m)! (zero for j + 1 < m), shape (4, 4) [m, j]."""
    G = np.zeros((4, 4))
    for m in range(4):
        for j in range(m - 1 if m else 0, 4):
            G[m, j] = u ** (j + 1 - m) / _FACT[j + 1 - m]
    return G


_G_ENDS = {-0.5: _theta_gradients(-0.5), 0.5: _theta_gradients(0.5)}
_G_ENDS_ARR = np.stack([_G_ENDS[-0.5], _G_ENDS[0.5]])  # (2, 4, 4) [end, m, j]
_G_FLAT = np.ascontiguousarray(_G_ENDS_ARR.reshape(8, 4).T)  # ks @ _G_FLAT: θ^{(m)} at both ends, (n, 8)
_ORDERS = np.arange(4.0)
_BOUND = np.array([1.0, 0.5, 0.125, 1 / 48])
_GX, _GW = np.ascontiguousarray(_GL_NODES), np.ascontiguousarray(_GL_WEIGHTS)
_G_C = np.ascontiguousarray(_G_ENDS_ARR).ravel()  # [end, m, j] for the compiled evaluator
_GL_ADDR = (_GX.ctypes.data, _GW.ctypes.data, _G_C.ctypes.data)  # |θ'(u)| ≤ Σ_j |k_j| |u|^j / j! on [−½, ½]


def _theta_derivs(ks: np.ndarray, u: float):
    """θ^{(m)}(u), m = 0..3, shape (n, 4), and their (constant) gradients in k, shape (4, 4) [m, j]."""
    G = _G_ENDS.get(u)
    if G is None:
        G = _theta_gradients(u)
    return ks @ G.T, G


@dataclass(frozen=True, eq=False)
class SpiroSystem:
    """The equations of one Spiro list: spans, their free coefficients and the rows.

    Attributes
    ----------
    letters : str
        One type letter a point (no ``z``, no repeated closing point).
    closed : bool
    dofs : ndarray (n,)
        Free coefficients of each span (0, 1, 2 or 4).
    col0 : ndarray (n,)
        Column of each span's first coefficient.
    rows : ndarray (r, 6)
        One row an equation: span a, end a (0 start, 1 end), order (0 θ, 1 κ, 2 κ', 3 κ''), span b,
        end b, weight of b (1 for a continuity row, 0 for a condition on span a alone); a tangent row
        also subtracts the data chords' turn at the point.
    node : ndarray (r,)
        The point each row belongs to (for messages and the tangent rows' chord turns).
    """

    letters: str
    closed: bool
    dofs: np.ndarray
    col0: np.ndarray
    rows: np.ndarray
    node: np.ndarray

    @property
    def n_spans(self) -> int:
        return len(self.dofs)

    @functools.cached_property
    def jacobian_pattern(self):
        """Row, column, index into dQ and sign of each Jacobian entry (fixed for the list)."""
        return _jacobian_pattern(self)

    @functools.cached_property
    def n_unknowns(self) -> int:
        return int(self.dofs.sum())

    @functools.cached_property
    def gather(self):
        """The residual rows' index arrays into the span end quantities (fixed for the list)."""
        return _gather(self)

    @functools.cached_property
    def c_static(self):
        """The compiled evaluator's fixed arrays (row gathers, tangent-row flags, Jacobian selection and
        signs) and their addresses."""
        g = self.gather
        sel, sign = self.jacobian_pattern[2:]
        theta = np.zeros(len(self.rows), np.int64)
        theta[g.theta] = 1
        keep = tuple(np.ascontiguousarray(a, t) for a, t in (
            (g.ia, np.int64), (g.ib, np.int64), (g.wb, float), (theta, np.int64), (sel, np.int64), (sign, float)))
        return keep, tuple(x.ctypes.data for x in keep)

    @functools.cached_property
    def neighbours(self):
        """Index arrays: each span's end point, and at each point the span leaving and the one arriving."""
        N, n = len(self.letters), self.n_spans
        idx = np.arange(N)
        return (idx[:n] + 1) % N, idx % n, (idx - 1) % n

    @functools.cached_property
    def unknown_slots(self):
        """Each unknown's place in ks (n, 4) flattened, and which unknowns are a span's turn k₀."""
        span_of = np.repeat(np.arange(self.n_spans), self.dofs)
        slot_of = np.arange(self.n_unknowns) - self.col0[span_of]
        return span_of * 4 + slot_of, slot_of == 0

    @functools.cached_property
    def unknown_slots_c(self):
        """:attr:`unknown_slots` as int64 arrays for the compiled iteration."""
        where, first = self.unknown_slots
        return np.ascontiguousarray(where, np.int64), np.ascontiguousarray(first, np.int64)

    @functools.cached_property
    def step_static(self) -> dict:
        """The compiled iteration's fixed int64 arrays and their addresses: unknown slots, the dense
        matrix's flat index, the band's storage index and row and column orders."""
        where, first = self.unknown_slots_c
        keep = [where, first]
        out = {"where": where.ctypes.data, "first": first.ctypes.data}
        if self.n_unknowns <= _DENSE_UP_TO:
            d = np.ascontiguousarray(self.dense_index, np.int64)
            keep.append(d)
            out["dense"] = (d, d.ctypes.data)
        elif self.band is not None:
            newrow, newcol, lo, up, _, row_flat = self.band
            arrs = tuple(np.ascontiguousarray(a, np.int64) for a in (row_flat, newrow, newcol))
            keep += arrs
            out["band"] = (arrs, tuple(a.ctypes.data for a in arrs), lo, up)
        out["keep"] = keep
        return out

    @functools.cached_property
    def dense_index(self):
        """Flat index of each Jacobian entry in the dense (m, m) matrix."""
        ri, cj = self.jacobian_pattern[:2]
        return ri * self.n_unknowns + cj

    @functools.cached_property
    def band(self):
        """Row and column orders that make the Jacobian a narrow band, and its storage indices."""
        return _band(self)


@functools.lru_cache(maxsize=32)
def spiro_system(letters: str, closed: bool) -> SpiroSystem:
    """The span coefficients and equations of a checked Spiro list (:func:`symspiral.spiro.spiro_arguments`);
    built with array operations (no loop over the points) and cached by the type letters.

    Raises
    ------
    InputError
        The list has more or fewer equations than unknowns (cannot happen for a checked list; kept as
        a guard with the counts named).
    """
    N = len(letters)
    n = N if closed else N - 1
    ty = np.frombuffer(letters.encode("ascii"), np.uint8)
    t0, t1 = ty[:n], ty[(np.arange(n) + 1) % N]
    is_ = {c: ord(c) for c in "ocv[]{}"}
    o0, o1 = t0 == is_["o"], t1 == is_["o"]
    cubic = o0 | o1 | (t0 == is_["]"]) | (t1 == is_["["])
    c0, c1 = t0 == ord("c"), t1 == ord("c")
    start_ = np.isin(t0, np.frombuffer(b"{v[", np.uint8))
    end_ = np.isin(t1, np.frombuffer(b"}v]", np.uint8))
    dofs = np.where(cubic, 4, np.where(c0 & c1, 2, np.where((start_ & c1) | (c0 & end_), 1, 0))).astype(int)
    col0 = np.concatenate([[0], np.cumsum(dofs)[:-1]]).astype(int)
    # conditions at the points (span a = the span ending there, b = the one starting there), by order:
    # θ at c o [ ]; κ at c o; κ', κ'' at o
    pts = np.arange(N) if closed else np.arange(1, N - 1)
    tp = ty[pts]
    g2 = (tp == ord("c")) | (tp == ord("o"))
    has = [g2 | (tp == ord("[")) | (tp == ord("]")), g2, tp == ord("o"), tp == ord("o")]
    pp = np.concatenate([pts[h] for h in has])
    po = np.concatenate([np.full(int(h.sum()), o) for o, h in enumerate(has)])
    k = np.lexsort((po, pp))
    pp, po = pp[k], po[k]
    prow = np.stack([(pp - 1) % n, np.ones_like(pp), po, pp % n, np.zeros_like(pp), np.ones_like(pp)], axis=1)
    # conditions at the ends of the cubic spans: κ'' = 0 at c; κ = 0 at [ ]; κ' = κ'' = 0 at { } v
    ends = []
    for e, te in ((0, t0), (1, t1)):
        line = (te == ord("[")) | (te == ord("]"))
        free = np.isin(te, np.frombuffer(b"{}v", np.uint8))
        for o, h in ((1, line), (2, free), (3, free | (te == ord("c")))):
            sp_ = np.flatnonzero(cubic & h)
            ends.append(np.stack([sp_, np.full_like(sp_, e), np.full_like(sp_, o)], axis=1))
    er = np.concatenate(ends)
    er = er[np.lexsort((er[:, 2], er[:, 1], er[:, 0]))]
    erow = np.stack([er[:, 0], er[:, 1], er[:, 2], er[:, 0], er[:, 1], np.zeros(len(er), int)], axis=1)
    rows_a = np.concatenate([prow, erow]).astype(int).reshape(-1, 6)
    node = np.concatenate([pp, np.where(er[:, 1] == 0, er[:, 0], (er[:, 0] + 1) % N)]).astype(int)
    if len(rows_a) != dofs.sum():
        raise InputError(f"this Spiro list gives {len(rows_a)} conditions for {int(dofs.sum())} span coefficients "
                         f"(types {letters!r}): it cannot be solved as libspiro does")
    for a in (dofs, col0, rows_a, node):
        a.flags.writeable = False
    return SpiroSystem(letters, bool(closed), dofs, col0, rows_a, node)


@dataclass(frozen=True)
class SpiroSolution:
    """A solved list: span coefficients ``ks`` (n, 4), data chords (lengths ``chord`` and angles
    ``chord_angle``), and how the solve went."""

    system: SpiroSystem
    ks: np.ndarray
    chord: np.ndarray
    chord_angle: np.ndarray
    iterations: int
    residual: float
    residual_history: tuple

    def span_geometry(self):
        """Per span: arclength L, start heading (absolute, not unwrapped) and the curvature's values
        κ(t) at t = 0, 1/3, 2/3, 1 of the span (t = u + ½), arrays (n,), (n,), (n, 4)."""
        z, _ = unit_chord(self.ks)
        L = self.chord / np.abs(z)
        th0, _ = _theta_derivs(self.ks, -0.5)
        head = self.chord_angle + th0[:, 0] - np.angle(z)
        tt = np.array([0.0, 1 / 3, 2 / 3, 1.0]) - 0.5
        d1 = np.stack([_theta_derivs(self.ks, u)[0][:, 1] for u in tt], axis=1)
        return L, head, d1 / L[:, None]


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def _evaluate(sysm: SpiroSystem, ks: np.ndarray, chord: np.ndarray, bend: np.ndarray, lref: float,
              jac: bool = True, backend: str = "auto"):
    """Residuals (r,) and, when ``jac``, the Jacobian's COO triplets (values, rows, columns): compiled
    (:mod:`symspiral.core.spiro_c`) where a C compiler is found, else (or with ``backend="numpy"``)
    :func:`_evaluate_numpy`."""
    ev = _Evaluator(sysm, chord, bend, lref, backend)
    f, v = ev(np.asarray(ks, float))
    if not jac:
        return f, None
    ri, cj = sysm.jacobian_pattern[:2]
    return f, (v, ri, cj)


class _Evaluator:
    """Residuals and Jacobian values of one list's equations for its chords: ``ev(ks) -> (f, v)``, the
    buffers and the compiled call's arguments made once (a Newton step then costs one C call)."""

    def __init__(self, sysm: SpiroSystem, chord, bend, lref: float, backend: str = "auto", extra: int = 0):
        from .spiro_c import spiro_eval

        self.sysm, self.chord, self.bend, self.lref = sysm, np.ascontiguousarray(chord, float), bend, float(lref)
        self.fn = spiro_eval() if backend == "auto" else None
        if self.fn is None:
            return
        g, a = sysm.c_static
        n, r, nnz = sysm.n_spans, len(sysm.rows), len(g[-1])
        # one buffer for every per-solve array (one address taken, the others by offset), ``extra`` more at its end
        sizes = (4 * n, n, r, r, nnz, 8 * n, 32 * n)
        offs = np.concatenate([[0], np.cumsum(sizes)]).tolist()
        self.buffer = buf = np.zeros(offs[-1] + extra)
        self.address = base = buf.ctypes.data
        self.extra_offset = offs[-1]
        ks, ch, br, self.f, self.v, self.Q, self.dQ = (buf[offs[i]: offs[i + 1]] for i in range(7))
        self.ks = ks.reshape(n, 4)
        ch[:] = self.chord
        np.multiply(sysm.gather.bend_w, bend[sysm.gather.node], out=br)
        ad = [base + 8 * o for o in offs[:7]]
        self.args = (n, ad[0], ad[1], self.lref, _GL_ADDR[0], _GL_ADDR[1], _GL_ADDR[2], _TURN_PER_PIECE, _MAX_PIECES,
                     r, a[0], a[1], a[2], ad[2], a[3], nnz, a[4], a[5], ad[3], ad[4], ad[5], ad[6])

    def __call__(self, ks: np.ndarray):
        if self.fn is None:
            f, (v, _, _) = _evaluate_numpy(self.sysm, ks, self.chord, self.bend, self.lref)
            return f, v
        if ks is not self.ks:
            self.ks[...] = ks
        bad = self.fn(*self.args)
        if bad:
            raise ConvergenceError(f"the Spiro equations did not converge: span {bad - 1}'s tangent would turn by "
                                   f"more than {_MAX_PIECES * _TURN_PER_PIECE:.0f} radians (the Newton iteration "
                                   f"diverged); libspiro also fails on such lists: move a point or change a type")
        return self.f.copy(), self.v


def _evaluate_numpy(sysm: SpiroSystem, ks: np.ndarray, chord: np.ndarray, bend: np.ndarray, lref: float,
                    jac: bool = True):
    """Residuals (r,) and, when ``jac``, the Jacobian's COO triplets (values, rows, columns), in numpy.

    Every end quantity of every span at once: Q[s, end, order] = θ^{(m)}(±½) (order 0: minus the unit
    chord's angle ψ; orders 1-3: times (lref/L)^m, L = chord/|z|) and its k-gradient dQ; the rows
    gather them through the system's fixed index arrays (:attr:`SpiroSystem.gather`)."""
    z, dz = unit_chord(ks)
    n = len(ks)
    c = np.abs(z)
    zc = np.conj(z)[:, None] * dz
    dpsi = zc.imag / (c * c)[:, None]  # (n, 4)
    r = c * (lref / chord)  # lref / L
    dr = zc.real * (lref / (chord * c))[:, None]
    rp = r[:, None] ** _ORDERS  # (n, 4): r^m
    D = (ks @ _G_FLAT).reshape(n, 2, 4)  # θ^{(m)} at both ends
    Q = D * rp[:, None, :]
    Q[:, :, 0] -= np.angle(z)[:, None]
    g = sysm.gather
    Qf = Q.reshape(-1)
    f = Qf[g.ia] - g.wb * Qf[g.ib] - g.bend_w * bend[g.node]
    f[g.theta] = _wrap(f[g.theta])  # a tangent condition holds modulo 2π
    if not jac:
        return f, None
    drp = (_ORDERS * np.concatenate([np.ones((n, 1)), rp[:, :3]], axis=1))[:, :, None] * dr[:, None, :]  # (n, 4, 4)
    dQ = _G_ENDS_ARR[None] * rp[:, None, :, None] + D[:, :, :, None] * drp[:, None, :, :]
    dQ[:, :, 0, :] -= dpsi[:, None, :]
    ri, cj, sel, sign = sysm.jacobian_pattern
    return f, (sign * dQ.reshape(-1)[sel], ri, cj)


@dataclass(frozen=True)
class _Gather:
    """Index arrays of the residual rows into Q (n, 2, 4) flattened: side a, side b and its weight, the
    chord turn's weight and point, which rows are tangent rows."""

    ia: np.ndarray
    ib: np.ndarray
    wb: np.ndarray
    bend_w: np.ndarray
    node: np.ndarray
    theta: np.ndarray


def _gather(sysm: "SpiroSystem") -> _Gather:
    sa, ea, o, sb, eb, wb = sysm.rows.T
    th = o == 0
    return _Gather((sa * 2 + ea) * 4 + o, (sb * 2 + eb) * 4 + o, wb.astype(float), (th * wb).astype(float),
                   sysm.node, np.flatnonzero(th))


def _band(sysm: "SpiroSystem"):
    """The Jacobian as a band matrix: row and column orders, the band's lower and upper widths, and each
    pattern entry's place in LAPACK's band storage (2l + u + 1, m); None when the band is wide.

    Columns go span by span; a closed list's spans are folded (0, n−1, 1, n−2, …), so that its last span,
    which meets the first, is near it and the band stays narrow (twice the open list's width)."""
    ri, cj = sysm.jacobian_pattern[:2]
    m = sysm.n_unknowns
    n = sysm.n_spans
    if sysm.closed:
        fold = np.empty(n, int)
        fold[0::2] = np.arange((n + 1) // 2)
        fold[1::2] = n - 1 - np.arange(n // 2)
        pos = np.empty(n, int)
        pos[fold] = np.arange(n)  # position of each span in the folded order
        span_of = np.repeat(np.arange(n), sysm.dofs)
        slot = np.arange(m) - sysm.col0[span_of]
        newcol = np.lexsort((slot, pos[span_of]))  # old column of each new column
    else:
        newcol = np.arange(m)
    cpos = np.empty(m, int)
    cpos[newcol] = np.arange(m)
    cc = cpos[cj]
    key = np.bincount(ri, cc, minlength=m) / np.maximum(np.bincount(ri, minlength=m), 1)  # mean column
    newrow = np.argsort(key, kind="stable")
    rpos = np.empty(m, int)
    rpos[newrow] = np.arange(m)
    rr = rpos[ri]
    lo, up = int(max(0, (rr - cc).max(initial=0))), int(max(0, (cc - rr).max(initial=0)))
    if lo + up > 48:
        return None
    flat = (lo + up + rr - cc) * m + cc  # LAPACK's band storage (2l + u + 1, m), row-major
    row_flat = rr * (2 * lo + up + 1) + (cc - rr + lo)  # band row i holds columns i − l … i + u + l
    return newrow, newcol, lo, up, flat, row_flat


def _jacobian_pattern(sysm: "SpiroSystem"):
    """The Jacobian's fixed structure: row, column, index into dQ (n, 2, 4, 4) flattened, and sign of
    each entry (two sides a row, four coefficient slots a side; slots beyond a span's dofs dropped)."""
    R = sysm.rows
    sa, ea, o, sb, eb, wb = R.T
    rows_i, cols_j, sel, sign = [], [], [], []
    for s, e, w in ((sa, ea, np.ones(len(R), int)), (sb, eb, -wb)):
        for j in range(4):
            keep = (j < sysm.dofs[s]) & (w != 0)
            rows_i.append(np.flatnonzero(keep))
            cols_j.append(sysm.col0[s[keep]] + j)
            sel.append(((s[keep] * 2 + e[keep]) * 4 + o[keep]) * 4 + j)
            sign.append(w[keep].astype(float))
    return tuple(np.concatenate(x) for x in (rows_i, cols_j, sel, sign))


def _work_size(sysm: SpiroSystem, dense: bool) -> int:
    """Length of the compiled step's work array: the dense matrix, or the band rows (and zero without a band)."""
    m = sysm.n_unknowns
    if dense:
        return m * m
    band = sysm.band
    return 0 if band is None else m * (2 * band[2] + band[3] + 1)


def _solve_compiled(sysm: SpiroSystem, ev: "_Evaluator", dense: bool, tol: float, max_iter: int, chord, ang):
    """:func:`solve_spiro`'s loop as one call of ``symspiral_spiro_newton`` (core/spiro_c.py); the work arrays
    are the tail of the evaluator's buffer, the fixed index arrays the system's (their addresses cached)."""
    import ctypes

    from .spiro_c import spiro_newton

    m = sysm.n_unknowns
    st = sysm.step_static
    work = _work_size(sysm, dense)
    o = ev.extra_offset
    base = ev.address + 8 * o
    x, hist = ev.buffer[o + work + 2 * m: o + work + 3 * m], ev.buffer[o + work + 3 * m:]
    nh = ctypes.c_int(0)
    if dense:
        band, kl, ku, flat, rowof, colof = 0, 0, 0, st["dense"][1], st["dense"][1], st["dense"][1]
    else:
        _, (flat, rowof, colof), kl, ku = st["band"]
        band = 1
    status = spiro_newton()(*ev.args, m, st["where"], st["first"], base + 8 * (work + 2 * m), band, kl, ku, flat,
                            rowof, colof, base, base + 8 * work, base + 8 * (work + m), float(tol), int(max_iter),
                            base + 8 * (work + 3 * m), ctypes.byref(nh))
    hist = tuple(hist[: nh.value].tolist())
    if status == 1:
        raise ConvergenceError(f"the Spiro equations did not converge: singular at Newton step {len(hist) - 1} (types "
                               f"{sysm.letters!r}); libspiro also fails on such lists: move a point or change a type")
    if status == 2:
        raise ConvergenceError(f"the Spiro equations did not converge: a span's tangent would turn by more than "
                               f"{_MAX_PIECES * _TURN_PER_PIECE:.0f} radians (the Newton iteration diverged); libspiro "
                               f"also fails on such lists: move a point or change a type")
    res = hist[-1]
    if not (res <= max(tol, 1e-10)):
        raise ConvergenceError(f"the Spiro equations did not converge in {len(hist)} Newton steps (residual "
                               f"{res:.2g}); libspiro also fails on such lists: move a point or change a type")
    return SpiroSolution(sysm, ev.ks.copy(), chord, ang, len(hist) - 1, res, hist)


def solve_spiro(sysm: SpiroSystem, xy: np.ndarray, tol: float = 1e-13, max_iter: int = 100) -> SpiroSolution:
    """Solve the list's equations for the span coefficients (full Newton steps from the polygon, each
    span's k₀ reduced into (−2π, 2π] after every step; see the module docstring).

    Parameters
    ----------
    sysm : SpiroSystem
    xy : ndarray (N, 2)
        The points (no repeated closing point).
    tol : float
        Stop when the largest residual (radians, or curvature times the mean chord) is below ``tol``.

    Raises
    ------
    ConvergenceError
        No solution found within ``max_iter`` steps (libspiro too gives up on such lists).
    """
    if not (isinstance(max_iter, (int, np.integer)) and max_iter >= 1):
        raise InputError(f"max_iter must be a whole number >= 1 (got {max_iter!r})")
    N = len(xy)
    n = sysm.n_spans
    nxt, cur, prev = sysm.neighbours
    d = xy[nxt] - xy[:n]
    dx, dy = d[:, 0], d[:, 1]
    chord = np.hypot(dx, dy)
    if not chord.all():
        i = int(np.flatnonzero(chord == 0)[0])
        raise InputError(f"control points {i} and {(i + 1) % N} coincide: remove one of them")
    ang = np.arctan2(dy, dx)
    bend = _wrap(ang[cur] - ang[prev])  # chord turn at each point (used at inner points only)
    lref = float(chord.sum()) / n
    m = sysm.n_unknowns
    ks = np.zeros((n, 4))
    hist = []
    if m == 0:
        return SpiroSolution(sysm, ks, chord, ang, 0, 0.0, ())
    where, first = sysm.unknown_slots  # each unknown's place in ks (n, 4) flattened; the turns k₀
    ksf = ks.reshape(-1)
    dense = m <= _DENSE_UP_TO  # small systems: one dense LU costs less than the band's set-up
    band = None if dense else sysm.band
    ev = _Evaluator(sysm, chord, bend, lref, extra=_work_size(sysm, dense) + 3 * m + max(max_iter, 1))
    compiled = ev.fn is not None
    if compiled and (dense or band is not None):  # the whole iteration in one compiled call
        return _solve_compiled(sysm, ev, dense, tol, max_iter, chord, ang)
    if band is not None:
        newrow, newcol, lo, up, flat, row_flat = band
        shape = (2 * lo + up + 1, m)
        from scipy.linalg.lapack import dgbsv
    elif dense:
        flat_dense = sysm.dense_index
    else:
        from scipy.sparse import csc_matrix
        from scipy.sparse.linalg import splu
    if ev.fn is not None:
        ks = ev.ks  # the compiled call reads the coefficients in place
        ksf = ks.reshape(-1)
    ri, cj = sysm.jacobian_pattern[:2]
    x = np.zeros(m)
    for it in range(max_iter):
        ksf[where] = x
        f, v = ev(ks)
        fn = float(np.abs(f).max())
        hist.append(fn)
        if not np.isfinite(fn) or fn <= tol or (len(hist) > 1 and fn < 1e-9 and fn >= 0.5 * hist[-2]):
            break  # converged, at rounding (the last step no longer helps), or diverged
        try:
            if dense:
                J = np.bincount(flat_dense, v, minlength=m * m).reshape(m, m)
                step = np.linalg.solve(J, -f)
            elif band is not None:  # LAPACK's band LU on the reordered rows and columns: O(n)
                ab = np.bincount(flat, v, minlength=shape[0] * m).reshape(shape)
                _, _, y, info = dgbsv(lo, up, ab, -f[newrow], overwrite_ab=True, overwrite_b=True)
                if info != 0:
                    raise RuntimeError
                step = np.empty(m)
                step[newcol] = y
            else:  # a wide band (not met for checked lists): sparse LU
                step = splu(csc_matrix((v, (ri, cj)), shape=(m, m))).solve(-f)
            if not np.all(np.isfinite(step)):
                raise RuntimeError
        except (RuntimeError, np.linalg.LinAlgError):
            raise ConvergenceError(f"the Spiro equations did not converge: singular at Newton step {it} (types "
                                   f"{sysm.letters!r}); libspiro also fails on such lists: move a point or change "
                                   f"a type") from None
        x = x + step
        x[first] = 2.0 * _wrap(0.5 * x[first])  # a span's turn k₀ is kept in (−2π, 2π], as libspiro does
    ksf[where] = x
    res = hist[-1]
    if not (res <= max(tol, 1e-10)):
        raise ConvergenceError(f"the Spiro equations did not converge in {len(hist)} Newton steps (residual "
                               f"{res:.2g}); libspiro also fails on such lists: move a point or change a type")
    return SpiroSolution(sysm, ks.copy(), chord, ang, len(hist) - 1, res, tuple(hist))
