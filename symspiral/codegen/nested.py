"""Kernels of a family whose heading is a quadrature (``derive(f).method == "quadrature-heading"``).

The heading θ(t) = L ∫_0^t κ dτ has no checked closed form, so it is integrated too: at every
node t_q of the chord's composite Gauss–Legendre rule (P panels of 16 nodes on [0, u]) the heading
is L t_q Σ_j w_j κ(t_q s_j), the same P-panel rule on [0, t_q], and its (a, b)-derivatives are the
same sums of ∂κ/∂a, ∂κ/∂b (∂θ/∂L = θ/L).  The generated bundle evaluates only κ and its two
derivatives; the rest is numpy.  Panels are chosen per span as for a quadrature chord (one per
radian of heading variation, doubled until the chord changes by less than about 1e-15 relative), so
refining the chord refines the heading with it; the heading at t = 1 and at curve points is
refined the same way, on its own.  Evaluations grow as (16 P)² per span and are summed in chunks of
at most ``NODE_BUDGET``.
"""

from __future__ import annotations

import numpy as np

from .evaluation import _LOOSE, _RTOL, MAX_PANELS, NODE_BUDGET, FamilyKernels, gauss_nodes, place_span
from .outputs import kernel_name, span_outputs

__all__ = ["NestedKernels", "nested_kernels"]


class NestedKernels(FamilyKernels):
    """:class:`~symspiral.codegen.evaluation.FamilyKernels` with the heading integrated numerically."""

    # ------------------------------------------------------------------ the heading
    def _kappa(self, t, a, b):
        """κ and ∂κ/∂(a, b) at nodes ``t`` (..., m) of spans (a, b) (broadcast; 2-D calls for C)."""
        t, a, b = np.broadcast_arrays(*(np.asarray(v, float) for v in (t, a, b)))
        shape = t.shape
        flat = [np.ascontiguousarray(v.reshape(-1, shape[-1]) if len(shape) > 1 else v) for v in (t, a, b)]
        out = self._span(*flat)
        return out["k"].reshape(shape), out["dk"].reshape((2,) + shape)

    def _heading_rule(self, u, a, b, L, p):
        """θ(u), ∂θ/∂(a, b, L) (3, m) with the p-panel rule on [0, u] (u, a, b, L of shape (m,))."""
        s, w = gauss_nodes(int(p))
        k, dk = self._kappa(s[:, None] * u[None], a[None], b[None])
        I = np.einsum("q,qm->m", w, np.broadcast_to(k, (len(s),) + u.shape)) * u
        dI = np.einsum("q,jqm->jm", w, np.broadcast_to(dk, (2, len(s)) + u.shape)) * u
        return L * I, np.stack([L * dI[0], L * dI[1], I])

    def heading(self, u, a, b, L):
        """θ(u) − θ_a and its (a, b, L)-derivatives, refined per span until it changes by less than
        about 1e-15 relative (flat arrays of equal length)."""
        u, a, b, L = (np.ascontiguousarray(np.ravel(v), dtype=float) for v in np.broadcast_arrays(u, a, b, L))
        P = self.panels_per_span(a, b, L)
        over = self._check_cap(P, a, b, L, "its heading varies by more than {} radians".format(MAX_PANELS))
        P[over] = 1
        th = np.empty(len(a))
        dth = np.empty((3, len(a)))
        for p in np.unique(P):
            idx = np.flatnonzero(P == p)
            th[idx], dth[:, idx] = self._heading_rule(u[idx], a[idx], b[idx], L[idx], p)
        todo = np.flatnonzero(~over)
        while todo.size:
            P2 = 2 * P[todo]
            t2, d2 = np.empty(todo.size), np.empty((3, todo.size))
            for p in np.unique(P2):
                j = np.flatnonzero(P2 == p)
                k = todo[j]
                t2[j], d2[:, j] = self._heading_rule(u[k], a[k], b[k], L[k], p)
            change = np.abs(t2 - th[todo])
            th[todo], dth[:, todo] = t2, d2
            P[todo] = P2
            ok = ~(change > 8 * _RTOL * np.maximum(np.abs(t2), 1.0))  # radians; NaN spans are not refined
            capped = ~ok & (P2 >= MAX_PANELS)
            if capped.any():  # as the chord: accepted within _LOOSE, else named (or NaN under the "nan" policy)
                bad = capped & (change > _LOOSE * np.maximum(np.abs(t2), 1.0))
                bad = self._check_cap(np.where(bad, MAX_PANELS + 1, 0), a[todo], b[todo], L[todo],
                                      "its heading has not converged on {} panels".format(MAX_PANELS), index=todo)
                th[todo[bad]] = np.nan
                dth[:, todo[bad]] = np.nan
            todo = todo[~ok & ~capped]
        th[over] = np.nan
        dth[:, over] = np.nan
        return th, dth

    def _probe_heading(self, t, a, b, L):
        """Heading at fractions ``t`` (probe grid, shape (k, 1)) for panel estimates: a fixed 4-panel rule."""
        t = np.asarray(t, float)
        a, b, L = (np.ravel(v) for v in (a, b, L))
        out = np.empty((t.shape[0], a.size))
        for i, tt in enumerate(t[:, 0]):
            out[i] = self._heading_rule(np.full(a.size, tt), a, b, L, 4)[0]
        return out

    # ------------------------------------------------------------------ the chord
    def _integrate(self, u, a, b, L, P, with_jacobian):
        m = a.shape[0]
        z = np.empty((2, m))
        dz = np.empty((2, 3, m)) if with_jacobian else None
        for p in np.unique(P):
            idx = np.flatnonzero(P == p)
            s, w = gauss_nodes(int(p))
            n = len(s)
            step = max(1, NODE_BUDGET // (n * n))
            for lo in range(0, len(idx), step):
                j = idx[lo : lo + step]
                uu, aa, bb, LL = u[j], a[j], b[j], L[j]
                tq = s[:, None] * uu[None]  # chord nodes (n, mj)
                ti = tq[:, None, :] * s[None, :, None]  # heading nodes on [0, t_q] (n, n, mj)
                k, dk = self._kappa(ti, aa[None, None], bb[None, None])
                k = np.broadcast_to(k, ti.shape)
                I = np.einsum("j,qjm->qm", w, k) * tq
                th = LL * I
                c, sn = np.cos(th), np.sin(th)
                z[0, j] = np.einsum("q,qm->m", w, LL * c) * uu
                z[1, j] = np.einsum("q,qm->m", w, LL * sn) * uu
                if with_jacobian:
                    dk = np.broadcast_to(dk, (2,) + ti.shape)
                    dth = [LL * np.einsum("j,qjm->qm", w, dk[0]) * tq, LL * np.einsum("j,qjm->qm", w, dk[1]) * tq, I]
                    for r in range(3):
                        gx = -LL * sn * dth[r] + (c if r == 2 else 0.0)
                        gy = LL * c * dth[r] + (sn if r == 2 else 0.0)
                        dz[0, r, j] = np.einsum("q,qm->m", w, gx) * uu
                        dz[1, r, j] = np.einsum("q,qm->m", w, gy) * uu
        return z, dz

    # ------------------------------------------------------------------ spans and curves
    def span(self, a, b, L, theta_a, theta_b, dx, dy):
        if self.backend == "mpmath":
            raise NotImplementedError(f"family {self.family.key!r}: its heading is a quadrature; the mpmath "
                                      "kernels do not integrate it (use the numpy or C kernels)")
        a, b, L, theta_a, theta_b, dx, dy = np.broadcast_arrays(
            *(np.asarray(v, float) for v in (a, b, L, theta_a, theta_b, dx, dy)))
        shape = a.shape
        z, dz = self._chord_quadrature(a, b, L)
        phi1, dphi1 = self.heading(np.ones(shape), a, b, L)
        phi1, dphi1 = phi1.reshape(shape), dphi1.reshape((3,) + shape)
        return place_span(z, dz, phi1, dphi1, theta_a, theta_b, dx, dy)

    def span_stacked(self, X):
        return self.span(*X)

    def _curve_raw(self, t, a, b, L):
        t, a, b, L = np.broadcast_arrays(*(np.asarray(v, float) for v in (t, a, b, L)))
        with np.errstate(divide="ignore"):
            out = dict(self._curve(t, a, b, L))
        out["heading"] = self.heading(t, a, b, L)[0].reshape(t.shape)
        return out

    def panels_per_span(self, a, b, L) -> np.ndarray:
        probe = np.linspace(0.0, 1.0, 9)[:, None]
        phi = self._probe_heading(probe, a, b, L)
        var = np.abs(np.diff(phi, axis=0)).sum(axis=0)
        var = np.where(np.isfinite(var), var, 0.0)
        need = np.maximum(1.0, np.ceil(var / 1.0))
        out = np.ones(np.shape(a), dtype=np.int64)
        big = need > 1
        out[big] = 2 ** np.ceil(np.log2(np.minimum(need[big], 2.0 * MAX_PANELS))).astype(np.int64)
        return out


def nested_kernels(fam, d, backend: str) -> NestedKernels:
    """The kernels of ``fam`` (derivation ``d``, a quadrature heading) for ``backend``."""
    from .bundle import make_bundle

    S = d.symbols
    sargs, souts = span_outputs(d)
    kb = make_bundle(sargs, souts, "numpy" if backend == "mpmath" else backend, name=kernel_name(fam.key, "kappa"))
    cb = make_bundle((S["t"], S["a"], S["b"], S["L"]), {"radius": d.radius, "curvature": d.curvature},
                     "numpy" if backend == "mpmath" else backend, name=kernel_name(fam.key, "curve"))
    return NestedKernels(family=fam, method=d.method, backend=backend if backend == "mpmath" else kb.backend,
                         _span=kb, _curve=cb)
