"""The evaluation of a family's generated kernels on spans: :class:`FamilyKernels`.

Built by :func:`symspiral.codegen.kernels.family_kernels` (cached per process).

Closed-form families (log spiral): one bundle evaluates the span residuals and the 3×5 Jacobian.
Quadrature families (log-aesthetic, families declared without a closed chord): one bundle evaluates
the derived integrand L (cos θ, sin θ) and its derivatives with respect to (a, b, L) at Gauss–Legendre
nodes; the chord and its Jacobian are the weighted sums, placed by the rotation R(θ_a).  Each span
gets its own number of panels of 16 nodes: one per radian of its heading variation to start, doubled
(for that span only) until its chord changes by less than about 1e-15 relative.  Spans are evaluated
in groups of equal panel count and in chunks of at most ``NODE_BUDGET`` node evaluations, so memory
is bounded whatever the spans; with the C back end the weighted sums run inside the compiled kernel
(no nodes × spans array at all).  A span that would need more than ``MAX_PANELS`` panels is named in
a :class:`~symspiral.errors.ConvergenceError` instead.
"""

from __future__ import annotations

import contextlib
import functools
from dataclasses import dataclass

import numpy as np

from ..families import Family

__all__ = ["FamilyKernels", "gauss_nodes", "place_span", "panel_cap_policy", "MAX_PANELS", "NODE_BUDGET"]

_GL_ORDER = 16
_PANEL_TURN = 1.0  # radians of heading variation per 16-node panel
MAX_PANELS = 4096  # per span; beyond it the span is named in a ConvergenceError
NODE_BUDGET = 1 << 18  # node evaluations per numpy chunk (outputs × budget × 8 bytes ≈ 25 MB)
_RTOL = 2e-16
_LOOSE = 1e-10  # at the cap, a chord changing by less than this (relative) is accepted
_CAP_POLICY = ["raise"]


@contextlib.contextmanager
def panel_cap_policy(policy: str):
    """Within the block, spans past the panel cap get NaN chords (``"nan"``: a Newton trial step far
    out is then rejected by the line search) instead of a :class:`ConvergenceError` (``"raise"``, default)."""
    if policy not in ("raise", "nan"):
        raise ValueError("panel_cap_policy is 'raise' or 'nan'")
    old = _CAP_POLICY[0]
    _CAP_POLICY[0] = policy
    try:
        yield
    finally:
        _CAP_POLICY[0] = old

@functools.lru_cache(maxsize=64)
def gauss_nodes(panels: int, order: int = _GL_ORDER):
    """Composite Gauss–Legendre nodes and weights on [0, 1]: ``panels`` panels of ``order`` nodes."""
    x, w = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(0.0, 1.0, panels + 1)
    h = np.diff(edges)[:, None]
    nodes = (edges[:-1, None] + 0.5 * h * (x + 1.0)).ravel()
    weights = (0.5 * h * w).ravel()
    return nodes, weights



_GRADE_MIN = 4  # grading levels below which a span keeps uniform panels (those converge in a few doublings)
# the deepest level.  Its piece's Gauss node nearest the end lies 2^-40 (1 − x_16)/2 ≈ 4.8e-15 (43 ulps) from
# t = 1.  Deeper, nodes come within a few ulps of t = 1 (past 2^-53 they reach it), where a radius family's
# closed forms cancel: lac's 1 + t (ρ_b^α − ρ_a^α)/ρ_a^α loses ρ_b^α once that is under ε ρ_a^α (ρ_b/ρ_a
# below 6e-6 for α = 3, 1.5e-8 for α = 2), and the derivatives' powers (1 + t x)^(−1/α) came out ±inf or NaN
# beside a finite chord (in the fits of noisy sines in lac:3 and lac:2, 50–260 spans a fit).  The integrand
# is bounded (|g| = L) and the last piece, 2^-40 wide, holds what the doubles do not resolve: measured within
# 4e-15 L of mpmath for ρ_b/ρ_a down to 1e-12, the Jacobian within 2e-15 of its largest entry
# (tests/test_fit_points.py)
_GRADE_MAX = 40


@functools.lru_cache(maxsize=256)
def graded_nodes(panels: int, grade: int, order: int = _GL_ORDER):
    """Composite Gauss–Legendre nodes and weights on [0, 1] on a mesh graded towards one end: pieces
    between the fractions 1 − 2^-j (j = 0 .. |grade|, and 1) when ``grade`` > 0 (towards t = 1), their
    mirror image when ``grade`` < 0, each piece ``panels`` panels of ``order`` nodes; ``grade`` 0 is
    :func:`gauss_nodes`.  For an integrand with a near-singularity just beyond an end (a radius family's
    span whose end radius is near zero, the pole of its curvature): the pieces halve towards it, so each
    piece's distance to the singularity is about its width and a panel's Gauss rule converges
    geometrically, in |grade| + 1 pieces instead of about 2^|grade| uniform panels."""
    if grade == 0:
        return gauss_nodes(panels, order)
    e = _graded_edges(panels, abs(grade))
    x, w = np.polynomial.legendre.leggauss(order)
    width = np.diff(e)[:, None]
    nodes = (e[:-1, None] + 0.5 * width * (x + 1.0)).ravel()
    weights = (0.5 * width * w).ravel()
    if grade < 0:
        nodes, weights = 1.0 - nodes[::-1], weights[::-1]
    nodes, weights = np.ascontiguousarray(nodes), np.ascontiguousarray(weights)
    nodes.flags.writeable = weights.flags.writeable = False
    return nodes, weights


@functools.lru_cache(maxsize=256)
def _graded_edges(panels: int, grade: int) -> np.ndarray:
    """Panel edges (increasing, from 0 to 1) of the mesh of :func:`graded_nodes` graded towards t = 1
    (``grade`` > 0 levels); the mesh towards t = 0 is its mirror image, 1 − edges[::-1]."""
    h = 0.5 ** np.arange(grade + 1)  # distances of the pieces' edges from the graded end: 1, 1/2, ..., 2^-k
    edges = np.concatenate([1.0 - h, [1.0]])
    sub = np.linspace(0.0, 1.0, panels + 1)
    e = (edges[:-1, None] + np.diff(edges)[:, None] * sub[None, :]).ravel()
    e = np.unique(np.concatenate([e, [1.0]]))
    e.flags.writeable = False
    return e


def graded_edges(panels: int, grade: int) -> np.ndarray:
    """Panel edges (increasing, 0 to 1) of the mesh of :func:`graded_nodes` (``grade`` of either sign):
    each panel's ``order`` nodes of :func:`graded_nodes` lie in it, in order."""
    if grade == 0:
        return np.linspace(0.0, 1.0, panels + 1)
    e = _graded_edges(panels, abs(grade))
    return e if grade > 0 else 1.0 - e[::-1]


def place_span(z, dz, phi1, dphi1, theta_a, theta_b, dx, dy) -> dict:
    """Span residuals (3, m) and Jacobian (3, 5, m) from a canonical chord ``z`` (2, m), its
    (a, b, L)-derivatives ``dz`` (2, 3, m) and the span's turning ``phi1`` (m,), ``dphi1`` (3, m):
    the chord placed by the rotation R(θ_a) (eqs. (9)–(10) in the scaled form of the derivation)."""
    c, s = np.cos(theta_a), np.sin(theta_a)
    shape = np.shape(theta_a)
    res = np.empty((3,) + shape)
    jac = np.zeros((3, 5) + shape)
    res[0] = c * z[0] - s * z[1] - dx
    res[1] = s * z[0] + c * z[1] - dy
    res[2] = theta_a + phi1 - theta_b
    jac[0, :3] = c * dz[0] - s * dz[1]
    jac[1, :3] = s * dz[0] + c * dz[1]
    jac[0, 3] = -s * z[0] - c * z[1]
    jac[1, 3] = c * z[0] - s * z[1]
    jac[2, :3] = dphi1
    jac[2, 3] = 1.0
    jac[2, 4] = -1.0
    return {"residual": res, "jacobian": jac}

@dataclass(frozen=True)
class FamilyKernels:
    """The generated kernels of one family.

    ``span(a, b, L, theta_a, theta_b, dx, dy)`` -> ``{"residual": (3, m), "jacobian": (3, 5, m)}``;
    ``curve(t, a, b, L)`` -> ``{"x", "y", "heading", "radius", "curvature"}`` on the canonical span (start at the
    origin, heading 0), ``t`` in [0, 1].

    A family with span parameters (:attr:`~symspiral.families.base.Family.span_params`) takes their
    values as further arguments, one array (or number) each, of ``span`` and ``curve``: one set of
    kernels for all its members.  The kernels of a member (:meth:`bind`) use its values by default.
    """

    family: Family
    method: str
    backend: str
    _span: object
    _curve: object
    _quad: object = None  # compiled weighted sums (C back end, quadrature families)
    n_span: int = 0  # span parameters: further kernel arguments
    bound: tuple | None = None  # a member's values of them, used when none are given

    def bind(self, member: Family) -> "FamilyKernels":
        """These kernels, of a family with span parameters, for its ``member``: its values by default."""
        import dataclasses

        return dataclasses.replace(self, family=member, bound=member.span_values)

    def _span_args(self, span, shape) -> tuple:
        """The span parameter values as float arrays of ``shape`` (the bound ones when ``span`` is empty)."""
        if not span:
            if not self.n_span:
                return ()
            if self.bound is None:
                from ..errors import InputError

                raise InputError(f"family {self.family.key!r}: its span parameters "
                                 f"({', '.join(self.family.span_params)}) need values: name a member, "
                                 f"e.g. {self.family.key + ':' + ','.join('0' for _ in self.family.span_params)!r}")
            span = self.bound
        if len(span) != self.n_span:
            raise ValueError(f"family {self.family.key!r}: {self.n_span} span parameter values expected, got {len(span)}")
        return tuple(np.ascontiguousarray(np.broadcast_to(np.asarray(v, float), shape)) for v in span)

    # ------------------------------------------------------------------ spans
    def span_stacked(self, X: np.ndarray):
        """:meth:`span` on a C-contiguous (7, m) array of the rows (a, b, L, θ_a, θ_b, dx, dy)."""
        if self.method == "closed" and hasattr(self._span, "stacked"):
            if self.n_span:
                X = np.ascontiguousarray(np.vstack([X, np.stack(self._span_args((), X.shape[1:]))]))
            return self._span.stacked(X)
        return self.span(*X)

    def span(self, a, b, L, theta_a, theta_b, dx, dy, *span):
        if self.method == "closed":
            if self.n_span:
                span = self._span_args(span, np.broadcast(a, b, L, theta_a, theta_b, dx, dy).shape)
            return self._span(a, b, L, theta_a, theta_b, dx, dy, *span)
        if self.backend == "mpmath":
            return self._span_mpmath(a, b, L, theta_a, theta_b, dx, dy, *(span or self.bound or ()))
        a, b, L, theta_a, theta_b, dx, dy = np.broadcast_arrays(
            *(np.asarray(v, float) for v in (a, b, L, theta_a, theta_b, dx, dy))
        )
        span = self._span_args(span, a.shape)
        z, dz = self._chord_quadrature(a, b, L, span)
        end = self._span(np.ones(1)[:, None], a[None], b[None], L[None], *(v[None] for v in span))
        phi1, dphi1 = end["phi"][0], end["dphi"][:, 0]  # (m,), (3, m)
        return place_span(z, dz, phi1, dphi1, theta_a, theta_b, dx, dy)

    def _chord_quadrature(self, a, b, L, span=()):
        """Chord (2, m) and its (a, b, L)-derivatives (2, 3, m) by composite Gauss–Legendre, panels per span."""
        shape = np.shape(a)
        z, dz, _, _ = self._adaptive(a, b, L, np.ones(shape), with_jacobian=True, span=span)
        return z.reshape((2,) + shape), dz.reshape((2, 3) + shape)

    def _integrate(self, u, a, b, L, P, with_jacobian, span=(), grade=None):
        """∫_0^u g dt (2, m) and optionally ∫_0^u ∂g/∂(a, b, L) dt (2, 3, m), span k on ``P[k]`` panels
        (``span``: the span parameters' values, arrays (m,)), per piece of its graded mesh where
        ``grade[k]`` is not 0 (:func:`graded_nodes`; scaled to [0, u])."""
        m = a.shape[0]
        z = np.empty((2, m))
        dz = np.empty((2, 3, m)) if with_jacobian else None
        if grade is None or not np.any(grade):
            meshes, key = np.unique(P), P
        else:  # one group per (panels, grade) pair
            key = P.astype(np.int64) * (4 * _GRADE_MAX) + (np.asarray(grade, np.int64) + 2 * _GRADE_MAX)
            meshes = np.unique(key)
        for mk in meshes:
            idx = np.flatnonzero(key == mk) if len(P) > 1 else slice(None)
            if key is P:
                nodes, w = gauss_nodes(int(mk))
            else:
                nodes, w = graded_nodes(int(mk) // (4 * _GRADE_MAX), int(mk) % (4 * _GRADE_MAX) - 2 * _GRADE_MAX)
            if self._quad is not None:
                out = self._quad(nodes, w, u[idx], a[idx], b[idx], L[idx], *(v[idx] for v in span))
                z[:, idx] = out["g"]
                if with_jacobian:
                    dz[:, :, idx] = out["dg"]
                continue
            idx = np.arange(m)[idx]
            step = max(1, NODE_BUDGET // len(nodes))
            for lo in range(0, len(idx), step):
                j = idx[lo : lo + step]
                uu = u[j]
                q = self._span(nodes[:, None] * uu[None], a[None, j], b[None, j], L[None, j],
                               *(v[None, j] for v in span))
                z[:, j] = np.einsum("q,kqm->km", w, q["g"]) * uu
                if with_jacobian:
                    dz[:, :, j] = np.einsum("q,kjqm->kjm", w, q["dg"]) * uu
        return z, dz

    def _adaptive(self, a, b, L, u, with_jacobian, span=()):
        """Per-span panel doubling to convergence; returns (z, dz, panels per span)."""
        a, b, L, u, *span = (np.ascontiguousarray(np.ravel(v), dtype=float)
                             for v in np.broadcast_arrays(a, b, L, u, *span))
        P = self.panels_per_span(a, b, L, *span)
        over = self._check_cap(P, a, b, L, "its heading varies by more than {} radians".format(MAX_PANELS))
        P[over] = 1  # NaN policy: not integrated
        G = self.grading(a, b, L, *span)
        kw = {"span": span} if span else {}  # (the nested-heading kernels take no span parameters)
        if G is not None:
            kw["grade"] = G
            P[G != 0] = 1  # (a graded span's pieces halve: one panel each to start, doubled where needed)
        z, dz = self._integrate(u, a, b, L, P, with_jacobian, **kw)
        z[:, over] = np.nan
        if with_jacobian:
            dz[:, :, over] = np.nan
        todo = np.flatnonzero(~over)
        while todo.size:
            P2 = 2 * P[todo]
            kw = {"span": [v[todo] for v in span]} if span else {}
            if G is not None:
                kw["grade"] = G[todo]
            z2, dz2 = self._integrate(u[todo], a[todo], b[todo], L[todo], P2, with_jacobian, **kw)
            # relative to the chord, or to a quarter of the span's length where the chord is shorter (a span
            # turning more than about 2.6 radians: its sums' rounding is of the integrand's size L, not the chord's)
            scale = np.maximum(np.maximum(np.abs(z2).max(axis=0), 0.25 * np.abs(L[todo] * u[todo])), 1e-300)
            change = np.abs(z2 - z[:, todo]).max(axis=0) / scale
            if G is not None:  # a graded mesh's sums are longer: converged at 64 ε of the span's length,
                # their rounding level (a uniform mesh keeps its rule: 8 ε of the chord)
                gr = G[todo] != 0
                change[gr] = np.abs(z2[:, gr] - z[:, todo[gr]]).max(axis=0) / (8.0 * np.abs(L[todo[gr]] * u[todo[gr]]))
            z[:, todo] = z2
            if with_jacobian:
                dz[:, :, todo] = dz2
            P[todo] = P2
            ok = ~(change > 8 * _RTOL)  # NaN spans (a trial step out of the domain) are not refined
            capped = ~ok & (P2 >= MAX_PANELS)
            if capped.any():
                bad = capped & (change > _LOOSE)
                bad = self._check_cap(np.where(bad, MAX_PANELS + 1, 0), a[todo], b[todo], L[todo],
                                      "its chord has not converged on {} panels".format(MAX_PANELS), index=todo)
                z[:, todo[bad]] = np.nan
                if with_jacobian:
                    dz[:, :, todo[bad]] = np.nan
            todo = todo[~ok & ~capped]
        return z, dz, P, (np.zeros(len(a), np.int64) if G is None else G)

    def grading(self, a, b, L, *span):
        """Grading of each span's mesh (:func:`graded_nodes`), or None where every span keeps uniform
        panels: for a family whose end values are radii, integrated here (not the nested-heading kernels),
        a span whose smaller end radius is under a quarter of the larger is graded towards that end by
        the levels j at which |ρ| at the distance 2^-j from that end first comes within twice its value
        there (probed on the curve kernel's radius); below ``_GRADE_MIN`` levels it stays uniform."""
        if (self.family.end_values != "radius" or type(self)._integrate is not FamilyKernels._integrate
                or not len(a)):
            return None
        ra, rb = np.abs(a), np.abs(b)
        with np.errstate(invalid="ignore"):
            cand = np.flatnonzero(np.minimum(ra, rb) < 0.25 * np.maximum(ra, rb))
        if not cand.size:
            return None
        right = rb[cand] < ra[cand]  # the small end at t = 1
        h = 0.5 ** np.arange(1, _GRADE_MAX + 1)[:, None]  # (levels, 1)
        t = np.where(right[None], 1.0 - h, h)
        sp = tuple(np.broadcast_to(np.asarray(v, float), np.shape(a))[cand][None] for v in span)
        with np.errstate(all="ignore"):
            rho = np.abs(self._curve_raw(t, a[cand][None], b[cand][None], L[cand][None], *sp)["radius"])
            end = np.where(right, rb[cand], ra[cand])
            near = rho <= 2.0 * end[None]
        level = np.where(near.any(axis=0), np.argmax(near, axis=0) + 1, _GRADE_MAX)
        level = np.where(np.isfinite(end) & (end > 0) & (level >= _GRADE_MIN), level, 0)
        if not level.any():
            return None
        G = np.zeros(len(a), np.int64)
        G[cand] = np.where(right, level, -level)
        return G

    def _check_cap(self, P, a, b, L, why, index=None) -> np.ndarray:
        """Mask of spans past the cap (NaN policy), or a ConvergenceError naming the first."""
        mask = P > MAX_PANELS
        over = np.flatnonzero(mask)
        if not over.size or _CAP_POLICY[0] == "nan":
            return mask
        from ..errors import ConvergenceError

        k = over[0]
        span = int(index[k]) if index is not None else int(k)
        more = f" (and {over.size - 1} more)" if over.size > 1 else ""
        raise ConvergenceError(
            f"{self.family.key} span {span}{more} (end values {a[k]:.6g}, {b[k]:.6g}, length {L[k]:.6g}): "
            f"the chord quadrature would need more than {MAX_PANELS} panels of {_GL_ORDER} nodes because {why}; "
            "such a span is far from a fair curve — use more points there, another family, or a better start")

    def panels_per_span(self, a, b, L, *span) -> np.ndarray:
        """Starting panels of 16 nodes per span: one per radian of its heading variation, rounded
        up to a power of two (int array; above ``MAX_PANELS`` where the span turns that much)."""
        probe = np.linspace(0.0, 1.0, 9)[:, None]
        span = self._span_args(span, np.shape(a))
        phi = self._curve_raw(probe, a[None], b[None], L[None], *(v[None] for v in span))["heading"]
        var = np.abs(np.diff(phi, axis=0)).sum(axis=0)
        var = np.where(np.isfinite(var), var, 0.0)
        need = np.maximum(1.0, np.ceil(var / _PANEL_TURN))
        out = np.ones(a.shape, dtype=np.int64)
        big = need > 1
        out[big] = 2 ** np.ceil(np.log2(np.minimum(need[big], 2.0 * MAX_PANELS))).astype(np.int64)
        return out

    def panels(self, a, b, L, *span) -> int:
        """Largest starting panel count over these spans (see :meth:`panels_per_span`)."""
        a, b, L, *span = np.broadcast_arrays(np.ravel(a), np.ravel(b), np.ravel(L), *(np.ravel(v) for v in span))
        P = self.panels_per_span(a, b, L, *span)
        return int(P.max()) if P.size else 1

    def _span_mpmath(self, a, b, L, theta_a, theta_b, dx, dy, *span):
        import mpmath as mp

        g = lambda k, tt: self._span(tt, a, b, L, *span)["g"][k]  # noqa: E731
        X = mp.quad(lambda tt: g(0, tt), [0, 1])
        Y = mp.quad(lambda tt: g(1, tt), [0, 1])
        dZ = [[mp.quad(lambda tt: self._span(tt, a, b, L, *span)["dg"][k, j], [0, 1]) for j in range(3)]
              for k in range(2)]
        end = self._span(mp.mpf(1), a, b, L, *span)
        c, s = mp.cos(theta_a), mp.sin(theta_a)
        res = np.array([c * X - s * Y - dx, s * X + c * Y - dy, theta_a + end["phi"] - theta_b], dtype=object)
        jac = np.zeros((3, 5), dtype=object)
        for j in range(3):
            jac[0, j] = c * dZ[0][j] - s * dZ[1][j]
            jac[1, j] = s * dZ[0][j] + c * dZ[1][j]
            jac[2, j] = end["dphi"][j]
        jac[0, 3], jac[1, 3] = -s * X - c * Y, c * X - s * Y
        jac[0, 4] = jac[1, 4] = 0
        jac[2, 3], jac[2, 4] = 1, -1
        return {"residual": res, "jacobian": jac}

    # ------------------------------------------------------------------ points on spans (tables)
    def _tables_apply(self) -> bool:
        """Whether points on these spans come from per-span tables (:meth:`chord_points`): a quadrature
        chord with a closed heading, evaluated in floats."""
        return (self.method == "quadrature" and self.backend != "mpmath"
                and type(self)._integrate is FamilyKernels._integrate)

    def chord_points(self, t, a, b, L, span=(), index=None, derivatives: bool = False):
        r"""Canonical chords ∫_0^t g dτ (2, m) at fractions ``t`` (m,) of spans, and with ``derivatives``
        their (a, b, L)-derivatives (2, 3, m) (else None).

        ``index`` (m,) gives each point's span in the per-span arrays ``a, b, L`` (and ``span``, the span
        parameters' values); without it ``a, b, L`` are per point (the distinct spans found here).
        Each distinct span is tabulated once (:func:`_point_table`): its integrand on composite
        Gauss–Legendre panels and the integrals of the panels before each.  A point t in panel k of P
        (width h) is those panels plus its partial panel [kh, t]: where the span's integrand is resolved
        as Legendre series :math:`\sum_n c_n P_n(\tau)` on its panels,
        :math:`\tfrac{h}{2}\sum_n c_n \int_{-1}^{\tau} P_n` with
        :math:`\int_{-1}^{\tau} P_n = (P_{n+1}(\tau) - P_{n-1}(\tau))/(2n+1)` (n ≥ 1), τ + 1 (n = 0), no
        kernel evaluation; elsewhere (an end value near a pole, where the series converge slowly) the
        16-node Gauss rule on [kh, t], on the panels of the span's converged chord (:meth:`_adaptive`).
        Fractions outside [0, 1] take the per-point rule (:meth:`_integrate` on [0, t])."""
        t = np.ascontiguousarray(np.ravel(t), dtype=float)
        if index is None:
            a, b, L, *span = (np.ravel(v) for v in np.broadcast_arrays(t, a, b, L, *span)[1:])
            spans, inv = np.unique(np.stack([a, b, L, *span]), axis=1, return_inverse=True)
            a, b, L, *span = (np.ascontiguousarray(v) for v in spans)
            index = np.ravel(inv)
        else:
            a, b, L = (np.ascontiguousarray(np.ravel(v), dtype=float) for v in (a, b, L))
            span = [np.ascontiguousarray(np.broadcast_to(np.asarray(v, float), a.shape)) for v in span]
            index = np.ravel(np.asarray(index, np.int64))
        span = tuple(span) if span or not self.n_span else self._span_args((), a.shape)
        if not self._tables_apply() or not len(t):
            return self._per_point(t, index, a, b, L, span, derivatives)
        o = 8 if derivatives else 2
        out = np.empty((o, len(t)))
        table = _point_table(self, a, b, L, span)
        inside = (t >= 0.0) & (t <= 1.0)
        g = np.where(inside, table.group[index], -1)
        whole = len(table.groups) == 1 and inside.all() and bool((table.group >= 0).all())
        for k, (p, C, cum, edges) in enumerate(table.groups):
            sel = np.arange(len(t)) if whole else np.flatnonzero(g == k)
            loc = table.local[index[sel]]
            for lo in range(0, len(sel), _POINT_CHUNK):
                j, li = sel[lo : lo + _POINT_CHUNK], loc[lo : lo + _POINT_CHUNK]
                if edges is None:  # uniform panels of width 1/p
                    x = t[j] * p
                    kp = np.minimum(x.astype(np.int64), p - 1)
                    tau, half, t0 = 2.0 * (x - kp) - 1.0, 0.5 / p, kp / p
                else:  # a graded mesh: panel k between edges[k] and edges[k + 1]
                    kp = np.clip(np.searchsorted(edges, t[j], side="right") - 1, 0, p - 1)
                    t0 = edges[kp]
                    width = edges[kp + 1] - t0
                    tau, half = 2.0 * (t[j] - t0) / width - 1.0, 0.5 * width
                if C is not None:  # the series' integrals on the partial panel
                    basis = _integrated_legendre(tau)  # (order, m)
                    out[:, j] = cum[:o, li, kp] + half * np.einsum("omn,nm->om", C[:o, li, kp], basis)
                    continue
                # Gauss on [t0, t]: the span's own panel rule on a part of one panel
                s = index[j]
                frac, wt = _unit_gauss()
                h = t[j] - t0
                q = self._span(t0[None] + h[None] * frac[:, None], a[None, s], b[None, s], L[None, s],
                               *(v[None, s] for v in span))
                part = np.einsum("q,kqm->km", wt, np.broadcast_to(q["g"], (2, len(frac), len(j)))) * h
                out[:2, j] = cum[:2, li, kp] + part
                if derivatives:
                    dpart = np.einsum("q,kqm->km", wt, np.broadcast_to(q["dg"], (2, 3, len(frac), len(j))
                                                                       ).reshape(6, len(frac), len(j))) * h
                    out[2:, j] = cum[2:, li, kp] + dpart
        rest = np.flatnonzero(g < 0)
        if len(rest):  # the per-point rule: fractions outside [0, 1]; NaN past the panel cap
            z, dz = self._per_point(t[rest], index[rest], a, b, L, span, derivatives)
            out[:2, rest] = z
            if derivatives:
                out[2:, rest] = dz.reshape(6, -1)
        return out[:2], (out[2:].reshape(2, 3, -1) if derivatives else None)

    def _per_point(self, t, index, a, b, L, span, derivatives):
        """The per-point rule: ∫_0^t g on the panels of its span's converged chord (:meth:`_adaptive`)."""
        used, inv = np.unique(index, return_inverse=True)
        sp = tuple(v[used] for v in span)
        kw = {"span": sp} if sp else {}  # (the nested-heading kernels take no span parameters)
        _, _, P, G = self._adaptive(a[used], b[used], L[used], np.ones(len(used)), with_jacobian=False, **kw)
        kw = {"span": tuple(v[index] for v in span)} if span else {}
        if G.any():
            kw["grade"] = G[np.ravel(inv)]
        return self._integrate(t, a[index], b[index], L[index], P[np.ravel(inv)], derivatives, **kw)

    # ------------------------------------------------------------------ evaluation on a span
    def _curve_raw(self, t, a, b, L, *span):
        if self.n_span and not span:  # a member's bound values (the kernel reads every argument array)
            span = self._span_args((), np.broadcast(t, a, b, L).shape)
        with np.errstate(divide="ignore"):  # radius 1/κ is infinite at an inflection
            return self._curve(t, a, b, L, *span)

    def curve(self, t, a, b, L, *span):
        """Canonical position, heading and radius at fractions ``t`` of spans (a, b, L) (and the span
        parameters' values, for a family that has them)."""
        if self.n_span:
            span = self._span_args(span, np.broadcast(t, a, b, L, *span).shape)
        out = self._curve_raw(t, a, b, L, *span)
        if self.method == "closed":
            return out
        t, a, b, L, *span = np.broadcast_arrays(*(np.asarray(v, float) for v in (t, a, b, L, *span)))
        shape = t.shape
        # each distinct span once: its table, or the panels of its converged chord (chord_points)
        z, _ = self.chord_points(t, a, b, L, span=span)
        out = dict(out)
        out["x"] = z[0].reshape(shape)
        out["y"] = z[1].reshape(shape)
        return out


# ----------------------------------------------------------------------------- point tables
_POINT_CHUNK = 1 << 14  # points per einsum chunk (outputs × order × chunk doubles: at most 16 MB)
_TAIL_RTOL = 2e-16  # a panel's series is resolved when its last two coefficients say so (relative to L)
_SERIES_TRIES = 3  # panel doublings tried for the series before the span takes the chord's own panels
_TABLES: dict = {}  # recent tables: the foot-point sweeps and the Jacobian of one iterate share one
_TABLES_KEPT = 4
_TABLE_DOUBLES = 1 << 21  # a larger table (16 MB) is not kept


@functools.lru_cache(maxsize=4)
def _legendre_transform(order: int = _GL_ORDER) -> np.ndarray:
    """(order, order) matrix T: the Legendre coefficients c = T f of the degree order − 1 interpolant of
    values f at the Gauss–Legendre nodes, c_n = (2n + 1)/2 Σ_j w_j P_n(x_j) f_j (exact for degree ≤ order − 1)."""
    x, w = np.polynomial.legendre.leggauss(order)
    V = np.polynomial.legendre.legvander(x, order - 1)  # (j, n) = P_n(x_j)
    n = np.arange(order)
    T = ((2 * n + 1) / 2)[:, None] * (V * w[:, None]).T
    T.flags.writeable = False
    return T


@functools.lru_cache(maxsize=4)
def _unit_gauss(order: int = _GL_ORDER):
    """Gauss–Legendre nodes and weights on [0, 1] (one panel)."""
    x, w = np.polynomial.legendre.leggauss(order)
    out = (0.5 * (x + 1.0), 0.5 * w)
    for v in out:
        v.flags.writeable = False
    return out


def _integrated_legendre(tau: np.ndarray, order: int = _GL_ORDER) -> np.ndarray:
    """∫_{-1}^τ P_n(x) dx for n < order at points ``tau`` (m,): shape (order, m), by the three-term recurrence
    (n + 1) P_{n+1} = (2n + 1) τ P_n − n P_{n−1} and ∫_{-1}^τ P_n = (P_{n+1} − P_{n−1})/(2n + 1)."""
    P = np.empty((order + 1,) + tau.shape)
    P[0] = 1.0
    P[1] = tau
    for n in range(1, order):
        P[n + 1] = ((2 * n + 1) * tau * P[n] - n * P[n - 1]) / (n + 1)
    out = np.empty((order,) + tau.shape)
    out[0] = tau + 1.0
    n = np.arange(1, order)[:, None]
    out[1:] = (P[2:] - P[:-2]) / (2 * n + 1)
    return out


@dataclass(frozen=True)
class _PointTable:
    """Per-span integrals of the integrand g and ∂g/∂(a, b, L) on composite Gauss–Legendre panels.

    ``groups``: per mesh, ``(p, C, cum, edges)``: p panels, uniform (``edges`` None) or of a mesh graded
    towards an end (``edges`` (p + 1,), :func:`graded_edges`); cum (8, k, p) the integrals of the rows (g_x,
    g_y, ∂g_x/∂(a, b, L), ∂g_y/∂(a, b, L)) over the panels before each of the group's k spans' panels, and
    C (8, k, p, order) their Legendre coefficients on each panel, or None where the series are not
    resolved (partial panels by Gauss, :meth:`FamilyKernels.chord_points`); ``group``, ``local`` (n,):
    each span's group (−1: past the panel cap) and place in it."""

    groups: tuple
    group: np.ndarray
    local: np.ndarray


def _node_values(fk: FamilyKernels, ids, P, a, b, L, span):
    """g and ∂g/∂(a, b, L) (8, Σ 16 P) at the composite Gauss nodes of spans ``ids`` on P[ids] panels, one
    kernel call for all; the spans in the order given, each panel's 16 nodes contiguous."""
    cnt = _GL_ORDER * P[ids]
    rep = np.repeat(ids, cnt)
    r = np.arange(rep.size) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    frac, _ = _unit_gauss()
    tn = (r // _GL_ORDER + frac[r % _GL_ORDER]) / P[rep]
    q = fk._span(tn, a[rep], b[rep], L[rep], *(v[rep] for v in span))
    return np.concatenate([np.broadcast_to(q["g"], (2, rep.size)),
                           np.broadcast_to(q["dg"], (2, 3, rep.size)).reshape(6, rep.size)])


def _point_table(fk: FamilyKernels, a, b, L, span) -> _PointTable:
    """The :class:`_PointTable` of spans (a, b, L) (recent ones kept: equal spans are tabulated once).

    Panels start as for the chord (:meth:`FamilyKernels.panels_per_span`) and are doubled, per span, until
    on every panel the last two coefficients of g bound the interpolant's error on a partial panel,
    (|c_14| + |c_15|) h / 16, below 2e-16 L.  A span not resolved after ``_SERIES_TRIES`` doublings takes
    the panels of its converged chord (:meth:`FamilyKernels._adaptive`, which also reports or NaNs a span
    past the panel cap) and Gauss on the partial panel.  A span whose mesh is graded towards an end value
    near a pole (:meth:`FamilyKernels.grading`) is tabulated on the graded mesh of its converged chord:
    the series where that bound holds on each of its panels, else Gauss on the partial panel (a part
    [e_k, t] of panel k lies no nearer the singularity beyond the panel's end, relative to its width,
    than the panel, on which the chord's 16-node rule has converged)."""
    # (the kernels by their bundle, kept alive with the entry, and the member's values; the spans by value)
    key = (id(fk._span), fk.family.key, fk.bound, _CAP_POLICY[0], len(a),
           np.concatenate([a, b, L, *span]).tobytes())
    hit = _TABLES.get(key)
    if hit is not None:
        return hit[0]
    n = len(a)
    P = fk.panels_per_span(a, b, L, *span)
    over = fk._check_cap(P, a, b, L, "its heading varies by more than {} radians".format(MAX_PANELS))
    group = np.full(n, -1, np.int64)
    local = np.zeros(n, np.int64)
    groups: list = []
    T = _legendre_transform()

    def add(ids, p, C, full, series: bool, edges=None):
        """A group: spans ``ids`` on p panels, each panel's integral ``full`` (8, k, p) = h c_0."""
        group[ids] = len(groups)
        local[ids] = np.arange(len(ids))
        groups.append((p, C if series else None, np.cumsum(full, axis=2) - full, edges))

    G = fk.grading(a, b, L, *span)
    graded = np.zeros(n, bool) if G is None else (G != 0) & ~over
    todo = np.flatnonzero(~over & ~graded)
    tries = 0
    with np.errstate(all="ignore"):  # a trial step out of the domain: NaN spans, not refined
        while todo.size:
            todo = todo[np.argsort(P[todo], kind="stable")]  # equal panel counts contiguous
            F = _node_values(fk, todo, P, a, b, L, span)
            again, start = [], 0
            for p in np.unique(P[todo]).tolist():
                ids = todo[P[todo] == p]
                size = len(ids) * p * _GL_ORDER
                block = F[:, start : start + size].reshape(8, len(ids), p, _GL_ORDER)
                start += size
                C = np.einsum("nj,okpj->okpn", T, block)
                err = (np.abs(C[:2, :, :, -2]) + np.abs(C[:2, :, :, -1])).max(axis=(0, 2)) / (16.0 * p)
                ok = ~(err > _TAIL_RTOL * np.abs(L[ids]))  # NaN: done (as the chord quadrature leaves it)
                if ok.any():
                    Ck = np.ascontiguousarray(C[:, ok])
                    add(ids[ok], p, Ck, Ck[..., 0] / p, True)
                again.append(ids[~ok])
            todo = np.concatenate(again)
            tries += 1
            if tries > _SERIES_TRIES and todo.size:
                break
            P[todo] *= 2
        if todo.size:  # the chord's own panels (its convergence rule), Gauss on the partial panel
            todo = np.sort(todo)
            kw = {"span": tuple(v[todo] for v in span)} if span else {}
            _, _, Pc, Gc = fk._adaptive(a[todo], b[todo], L[todo], np.ones(todo.size), with_jacobian=False, **kw)
            todo, Pc = todo[Gc == 0], Pc[Gc == 0]  # (graded: not met here, the grading decided above)
        if todo.size:
            P[todo] = Pc
            todo = todo[np.argsort(Pc, kind="stable")]
            F = _node_values(fk, todo, P, a, b, L, span)
            start = 0
            for p in np.unique(P[todo]).tolist():
                ids = todo[P[todo] == p]
                size = len(ids) * p * _GL_ORDER
                block = F[:, start : start + size].reshape(8, len(ids), p, _GL_ORDER)
                start += size
                add(ids, p, None, np.einsum("j,okpj->okp", T[0], block) / p, False)
        gr = np.flatnonzero(graded)
        if gr.size:  # graded meshes: those of the spans' converged chords
            kw = {"span": tuple(v[gr] for v in span)} if span else {}
            zc, _, Pg, Gg = fk._adaptive(a[gr], b[gr], L[gr], np.ones(gr.size), with_jacobian=False, **kw)
            fine = np.isfinite(zc).all(axis=0) & (Gg != 0)  # (a span NaN'd past the cap: the per-point rule)
            gr, Pg, Gg = gr[fine], Pg[fine], Gg[fine]
            mesh = Pg * (4 * _GRADE_MAX) + (Gg + 2 * _GRADE_MAX)
            for mk in np.unique(mesh).tolist():
                ids = gr[mesh == mk]
                pg, gg = int(mk) // (4 * _GRADE_MAX), int(mk) % (4 * _GRADE_MAX) - 2 * _GRADE_MAX
                nodes, _ = graded_nodes(pg, gg)
                edges = graded_edges(pg, gg)
                p, k = len(edges) - 1, len(ids)
                q = fk._span(nodes[:, None], a[None, ids], b[None, ids], L[None, ids], *(v[None, ids] for v in span))
                F = np.concatenate([np.broadcast_to(q["g"], (2, len(nodes), k)),
                                    np.broadcast_to(q["dg"], (2, 3, len(nodes), k)).reshape(6, len(nodes), k)])
                block = F.reshape(8, p, _GL_ORDER, k).transpose(0, 3, 1, 2)  # (8, k, p, order)
                C = np.einsum("nj,okpj->okpn", T, block)
                h = np.diff(edges)
                err = ((np.abs(C[:2, :, :, -2]) + np.abs(C[:2, :, :, -1])) * h).max(axis=(0, 2)) / 16.0
                ok = ~(err > _TAIL_RTOL * np.abs(L[ids]))
                for sel, series in ((ok, True), (~ok, False)):
                    if sel.any():
                        Ck = np.ascontiguousarray(C[:, sel])
                        add(ids[sel], p, Ck, Ck[..., 0] * h, series, edges)
    table = _PointTable(tuple(groups), group, local)
    if sum(cum.size * (1 + _GL_ORDER * (C is not None)) for _, C, cum, _ in groups) <= _TABLE_DOUBLES:
        if len(_TABLES) >= _TABLES_KEPT:
            _TABLES.pop(next(iter(_TABLES)))
        _TABLES[key] = (table, fk._span)
    return table
