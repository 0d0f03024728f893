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

Points on spans (a fit's foot points, distances and rows) come from per-span tables
(:meth:`FamilyKernels.chord_points`): each span's integrand once on its panels, every span's panels in
one flat array, the partial panel by the panel's Legendre series, all spans' nodes of a refinement round
in one kernel call.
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
        kernel evaluation; elsewhere the 16-node Gauss rule on [kh, t], on the panels of the span's
        converged chord (:meth:`_adaptive`).  A span with an end value near a pole has its panels on the
        mesh graded towards that end (:func:`graded_edges`), the point's panel found by bisection.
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
        # every point's panel: uniform spans by its fraction (k = ⌊t p⌋), graded ones by bisection on
        # their panels' lower edges; then all series points in one pass, all partial-panel Gauss in another
        p = table.p[index]
        ok = (t >= 0.0) & (t <= 1.0) & (p > 0)
        sel = np.flatnonzero(ok) if not ok.all() else np.arange(len(t))
        tt, ii, pp = t[sel], index[sel], p[sel]
        uni = table.uniform[ii]
        x = tt * pp
        kp = np.minimum(x.astype(np.int64), pp - 1)
        tau, half, t0 = 2.0 * (x - kp) - 1.0, 0.5 / pp, kp / pp
        pid = table.off[ii] + kp
        if not uni.all():
            gsel = np.flatnonzero(~uni)
            lo, hi = table.off[ii[gsel]], table.off[ii[gsel]] + pp[gsel]  # panels [lo, hi) of each span
            tg = tt[gsel]
            while True:
                wide = hi - lo > 1
                if not wide.any():
                    break
                mid = (lo + hi) // 2
                right = wide & (table.lo[np.minimum(mid, len(table.lo) - 1)] <= tg)
                lo = np.where(right, mid, lo)
                hi = np.where(wide & ~right, mid, hi)
            pid[gsel] = lo
            e0, w = table.lo[lo], table.width[lo]
            t0[gsel], half[gsel] = e0, 0.5 * w
            tau[gsel] = 2.0 * (tg - e0) / w - 1.0
        ser = table.series[ii]
        js = np.flatnonzero(ser)
        for c in range(0, len(js), _POINT_CHUNK):  # the series' integrals on the partial panel
            j = js[c : c + _POINT_CHUNK]
            basis = _integrated_legendre(tau[j])  # (order, m)
            out[:, sel[j]] = table.cum[:o, pid[j]] + half[j] * np.einsum("omn,nm->om", table.C[:o, pid[j]], basis)
        jg = np.flatnonzero(~ser)
        if len(jg):  # Gauss on [t0, t]: the span's own panel rule on a part of one panel
            frac, wt = _unit_gauss()
            for c in range(0, len(jg), _POINT_CHUNK):
                j = jg[c : c + _POINT_CHUNK]
                s_, h = ii[j], tt[j] - t0[j]
                q = self._span(t0[j][None] + h[None] * frac[:, None], a[None, s_], b[None, s_], L[None, s_],
                               *(v[None, s_] for v in span))
                part = np.einsum("q,kqm->km", wt, np.broadcast_to(q["g"], (2, len(frac), len(j)))) * h
                out[:2, sel[j]] = table.cum[:2, pid[j]] + part
                if derivatives:
                    dpart = np.einsum("q,kqm->km", wt, np.broadcast_to(q["dg"], (2, 3, len(frac), len(j))
                                                                       ).reshape(6, len(frac), len(j))) * h
                    out[2:, sel[j]] = table.cum[2:, pid[j]] + dpart
        rest = np.flatnonzero(~ok)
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

    def curve(self, t, a, b, L, *span, positions: bool = True):
        """Canonical position, heading and radius at fractions ``t`` of spans (a, b, L) (and the span
        parameters' values, for a family that has them).  ``positions`` False: heading, radius and
        curvature alone (a quadrature family's closed forms, none of its chord integrals; the same values)."""
        if self.n_span:
            span = self._span_args(span, np.broadcast(t, a, b, L, *span).shape)
        out = self._curve_raw(t, a, b, L, *span)
        if self.method == "closed" or not positions:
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
_SERIES_TRIES = 3  # tries of the series after the first (each on the panels its coefficients predict)
# before the span takes the mesh of its converged chord
_MAX_DOUBLINGS = 6  # doublings of a span's panels one try may predict (64 times as many)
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
    """Per-span integrals of the integrand g and ∂g/∂(a, b, L) on composite Gauss–Legendre panels, every
    span's panels in one flat array (span i's are ``off[i]`` to ``off[i] + p[i]``).

    ``p`` (n,): each span's panel count (0: not tabulated, past the panel cap: the per-point rule);
    ``uniform`` (n,): panels of width 1/p (else a mesh graded towards an end, :func:`graded_edges`);
    ``series`` (n,): the span's Legendre series resolved (else Gauss on the partial panel,
    :meth:`FamilyKernels.chord_points`); ``lo``, ``width`` (N,): each panel's lower edge and width;
    ``cum`` (8, N): the integrals of the rows (g_x, g_y, ∂g_x/∂(a, b, L), ∂g_y/∂(a, b, L)) over the
    span's panels before each; ``C`` (8, N, order): their Legendre coefficients on each panel."""

    off: np.ndarray
    p: np.ndarray
    uniform: np.ndarray
    series: np.ndarray
    lo: np.ndarray
    width: np.ndarray
    cum: np.ndarray
    C: np.ndarray


def _mesh_nodes(P, G, ids):
    """The composite Gauss nodes (Σ 16 p,) of spans ``ids`` on their meshes (P[i] panels, uniform where
    G[i] is 0, else graded: :func:`graded_nodes`), each span's in turn and each panel's 16 contiguous;
    the panels' lower edges and widths (Σ p,) and each span's panel count p (len(ids),)."""
    frac, _ = _unit_gauss()
    key = P[ids] * (4 * _GRADE_MAX) + (G[ids] + 2 * _GRADE_MAX)
    keys, inv = np.unique(key, return_inverse=True)
    inv = np.ravel(inv)
    parts = []  # per distinct mesh: (nodes (q,), lower edges (p,), widths (p,))
    for k in keys.tolist():
        pk, gk = k // (4 * _GRADE_MAX), k % (4 * _GRADE_MAX) - 2 * _GRADE_MAX
        if gk == 0:
            e = np.arange(pk) / pk
            nodes = ((np.arange(pk)[:, None] + frac[None, :]) / pk).ravel()  # (as the uniform panels' own)
            parts.append((nodes, e, np.full(pk, 1.0 / pk)))
        else:
            edges = graded_edges(pk, gk)
            parts.append((graded_nodes(pk, gk)[0], edges[:-1], np.diff(edges)))
    cnt = np.array([len(parts[j][1]) for j in range(len(parts))], np.int64)[inv]
    if len(keys) == 1:
        nodes, lo, width = (np.tile(v, len(ids)) for v in parts[0])
        return nodes, lo, width, cnt
    # spans in their order, each its mesh's arrays: gathered from the meshes' arrays concatenated
    pstart = np.concatenate([[0], np.cumsum([len(v[1]) for v in parts])])
    allo = np.concatenate([v[1] for v in parts])
    allw = np.concatenate([v[2] for v in parts])
    alln = np.concatenate([v[0] for v in parts])
    first = np.repeat(pstart[inv], cnt) + (np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt))
    nidx = (first[:, None] * _GL_ORDER + np.arange(_GL_ORDER)[None, :]).ravel()
    return alln[nidx], allo[first], allw[first], cnt


def _coefficients(F: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Legendre coefficients (8, N, order) of the values F (8, N, order) at each panel's Gauss nodes,
    c = T f per panel: matrix products (a tenth of einsum's time here) in blocks of under 1,024 panels,
    which OpenBLAS multiplies in the calling thread (its helper threads spin on after a product, CPU
    time taken from the process and the machine)."""
    C = np.empty_like(F)
    Tt = np.ascontiguousarray(T.T)
    for o in range(F.shape[0]):
        for lo in range(0, F.shape[1], 1000):
            np.matmul(F[o, lo : lo + 1000], Tt, out=C[o, lo : lo + 1000])
    return C


def _doublings(C, tail, width, cnt, first, target) -> np.ndarray:
    """Doublings of each span's panels (per piece on a graded mesh) predicted to bring the tail bound of
    its every panel under ``target`` (per span; at least 1, at most ``_MAX_DOUBLINGS``), from the decay of
    the panels' Legendre coefficients ``C`` (8, N, order) of g: the coefficients of a function analytic
    inside the Bernstein ellipse E_r through its nearest singularity fall like r^-n, r estimated from
    (|c_6| + |c_7|)/(|c_14| + |c_15|) = r^8; that singularity lies x − 1 = (r + 1/r)/2 − 1 half-widths
    beyond the panel, so the s-th part of the panel nearest it has x_s = 1 + s (x − 1) and a tail about
    (r/r_s)^15 / s times the panel's ``tail`` (times its width over 16, as the bound).  A prediction only,
    choosing the next try's panels: a span is resolved where its bound, measured, holds."""
    head = (np.abs(C[:2, :, 6]) + np.abs(C[:2, :, 7])).max(axis=0)
    with np.errstate(all="ignore"):
        r = np.clip((head / tail) ** 0.125, 1.05, 1e3)
        r = np.where(np.isfinite(r), r, 1.05)
        d = 0.5 * (r + 1.0 / r) - 1.0
        ks = np.arange(1, _MAX_DOUBLINGS + 1)[:, None]
        xs = 1.0 + 2.0 ** ks * d[None]
        rs = xs + np.sqrt(xs * xs - 1.0)
        pred = (tail * width / 16.0)[None] * (r / rs) ** 15 / 2.0 ** ks
        need = np.where(pred <= 0.25 * np.repeat(target, cnt)[None], ks, _MAX_DOUBLINGS).min(axis=0)
    return np.maximum.reduceat(need, first)


def _sums_before(x: np.ndarray) -> np.ndarray:
    r"""The sums :math:`S_i = \sum_{j<i} x_j` along the last axis (:math:`S_0 = 0`), compensated: within
    :math:`u |S_i| + \gamma_{i}^2 \sum_{j<i} |x_j|` of the exact sums (u = 2^-53, γ_m = m u / (1 − m u)).

    The running sum :math:`s_i = fl(s_{i-1} + x_i)` (``np.cumsum``, numpy's
    ``np.add.accumulate``: one addition after another) has the exact error :math:`e_i = s_{i-1} + x_i - s_i` of each addition by Knuth's TwoSum (six
    operations, round to nearest); :math:`s_{i-1} + \sum_{m<i} e_m`, the errors' own running sum added,
    is Ogita, Rump and Oishi's Sum2 (SIAM J. Sci. Comput. 26 (2005), Alg. 4.4, bound Prop. 4.5) at every
    prefix.  A plain running sum rounds by up to :math:`\gamma_{i-1} \sum_{j<i}|x_j|`: on a meandering span of
    4,096 panels its chord at t = 1 was 8.2e-15 L off (mpmath at 50 digits), with these sums 1.2e-16 L
    (the panels' own quadrature).  A ±inf or overflowing term makes the sums after it NaN.
    A few passes over the array, no loop over its last axis."""
    out = np.zeros_like(x)
    k = x.shape[-1]
    if k < 2:
        return out
    s = np.cumsum(x[..., :-1], axis=-1)  # s_i, i < k − 1 (S_{i+1} before correction)
    out[..., 1] = s[..., 0]
    if k > 2:
        a, c = s[..., :-1], s[..., 1:]
        bv = c - a
        e = (a - (c - bv)) + (x[..., 1:-1] - bv)  # TwoSum: a + x = c + e exactly
        out[..., 2:] = c + np.cumsum(e, axis=-1)
    return out


def _point_table(fk: FamilyKernels, a, b, L, span) -> _PointTable:
    """The :class:`_PointTable` of spans (a, b, L) (recent ones kept: equal spans are tabulated once).

    Each span's mesh starts as for its chord: uniform panels, one per radian of its heading variation
    (:meth:`FamilyKernels.panels_per_span`), or, where an end value is near a pole, the mesh graded
    towards that end (:meth:`FamilyKernels.grading`) with one panel per piece.  Panels (per piece) are
    doubled, per span, until on every panel the last two coefficients of g bound the interpolant's error
    on a partial panel, (|c_14| + |c_15|) h / 16, below 2e-16 L.  A span not resolved after
    ``_SERIES_TRIES`` doublings takes the mesh of its converged chord (:meth:`FamilyKernels._adaptive`,
    which also reports or NaNs a span past the panel cap) and Gauss on the partial panel: a part [e_k, t]
    of panel k lies no nearer, relative to its width, to a singularity beyond the panel than the panel,
    on which the chord's 16-node rule has converged.  All spans' nodes of a round are evaluated in one
    kernel call, their coefficients in one product; the integrals before each panel are compensated sums
    (:func:`_sums_before`)."""
    # (the kernels by their bundle, kept alive with the entry, and the member's values; the spans by value)
    key = (id(fk._span), fk.family.key, fk.bound, _CAP_POLICY[0], len(a),
           np.concatenate([a, b, L, *span]).tobytes())
    hit = _TABLES.get(key)
    if hit is not None:
        return hit[0]
    n = len(a)
    P = fk.panels_per_span(a, b, L, *span)
    over = fk._check_cap(P, a, b, L, "its heading varies by more than {} radians".format(MAX_PANELS))
    G = fk.grading(a, b, L, *span)
    G = np.zeros(n, np.int64) if G is None else np.where(over, 0, G)
    P[G != 0] = 1  # (a graded span's pieces halve: one panel each to start, doubled where needed)
    T = _legendre_transform()
    done: list = []  # per batch: (spans, panel counts, lo, width, full (8, N), C (8, N, order), series)

    def tabulate(ids, series_only: bool):
        """One kernel call for the spans ``ids`` on their meshes (P, G); the resolved ones (all of them
        unless ``series_only``) recorded; returns the others and the doublings each is predicted to need."""
        if not ids.size:
            return ids, ids
        nodes, lo, width, cnt = _mesh_nodes(P, G, ids)
        rep = np.repeat(ids, cnt * _GL_ORDER)
        q = fk._span(nodes, a[rep], b[rep], L[rep], *(v[rep] for v in span))
        F = np.concatenate([np.broadcast_to(q["g"], (2, rep.size)),
                            np.broadcast_to(q["dg"], (2, 3, rep.size)).reshape(6, rep.size)])
        C = _coefficients(F.reshape(8, -1, _GL_ORDER), T)
        first = np.cumsum(cnt) - cnt
        tl = (np.abs(C[:2, :, -2]) + np.abs(C[:2, :, -1])).max(axis=0)
        err = np.maximum.reduceat(tl * width / 16.0, first)
        target = _TAIL_RTOL * np.abs(L[ids])
        ok = ~(err > target)  # NaN: done (as the chord quadrature leaves it)
        uni = np.repeat(G[ids] == 0, cnt)
        full = np.where(uni, C[..., 0] / np.repeat(P[ids], cnt), C[..., 0] * width)  # h c_0 (uniform: c_0/p)
        keep = np.ones(len(ids), bool) if not series_only else ok
        if keep.any():
            pk = np.repeat(keep, cnt)
            done.append((ids[keep], cnt[keep], lo[pk], width[pk], full[:, pk], C[:, pk], ok[keep]))
        if keep.all():
            return ids[:0], ids[:0]
        return ids[~keep], _doublings(C, tl, width, cnt, first, target)[~keep]

    todo = np.flatnonzero(~over)
    tries = 0
    with np.errstate(all="ignore"):  # a trial step out of the domain: NaN spans, not refined
        stuck = np.zeros(0, np.int64)  # spans whose meshes would pass MAX_PANELS panels: the chord's mesh
        while todo.size:
            todo, k = tabulate(todo, True)
            tries += 1
            if tries > _SERIES_TRIES and todo.size:
                break
            room = np.floor(np.log2(MAX_PANELS / (P[todo] * (np.abs(G[todo]) + 1)))).astype(np.int64)
            stuck = np.concatenate([stuck, todo[room < 1]])
            todo, k, room = todo[room >= 1], k[room >= 1], room[room >= 1]
            P[todo] <<= np.minimum(k, room)
        todo = np.sort(np.concatenate([todo, stuck]))
        if todo.size:  # the meshes of the spans' converged chords (their convergence rule), Gauss on the partial panel
            kw = {"span": tuple(v[todo] for v in span)} if span else {}
            zc, _, Pc, Gc = fk._adaptive(a[todo], b[todo], L[todo], np.ones(todo.size), with_jacobian=False, **kw)
            P[todo], G[todo] = Pc, Gc
            fine = np.isfinite(zc).all(axis=0)  # (a span NaN'd past the cap: the per-point rule)
            tabulate(todo[fine], False)
    # the batches in span order, each span's panels contiguous
    cnt = np.zeros(n, np.int64)
    series = np.zeros(n, bool)
    for ids, c, *_, ok in done:
        cnt[ids], series[ids] = c, ok
    off = np.concatenate([[0], np.cumsum(cnt)])
    N = int(off[-1])
    lo, width = np.empty(N), np.empty(N)
    cum, C = np.empty((8, N)), np.empty((8, N, _GL_ORDER))
    for ids, c, lo_b, w_b, full, C_b, _ in done:
        dest = np.repeat(off[ids], c) + (np.arange(c.sum()) - np.repeat(np.cumsum(c) - c, c))
        lo[dest], width[dest], C[:, dest] = lo_b, w_b, C_b
        src = np.cumsum(c) - c
        for k in np.unique(c).tolist():  # the integrals before each panel, per span (spans of k panels at once)
            w = np.flatnonzero(c == k)
            blk = full[:, (src[w][:, None] + np.arange(k)[None, :])]  # (8, spans, k)
            cum[:, (off[ids[w]][:, None] + np.arange(k)[None, :])] = _sums_before(blk)
    table = _PointTable(off, cnt, G == 0, series, lo, width, cum, C)
    if cum.size * (1 + _GL_ORDER) <= _TABLE_DOUBLES:
        if len(_TABLES) >= _TABLES_KEPT:
            _TABLES.pop(next(iter(_TABLES)))
        _TABLES[key] = (table, fk._span)
    return table
