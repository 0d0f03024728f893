"""Per-family kernels generated from :func:`symspiral.symbolic.derive` (cached per process).

Closed-form families (log spiral): one bundle evaluates the span residuals and the 3×5 Jacobian.
Quadrature families (clothoid, log-aesthetic): one bundle evaluates the derived integrand
L (cos θ, sin θ) and its derivatives with respect to (a, b, L) at Gauss–Legendre nodes, for all
spans at once; the chord and its Jacobian are the weighted sums, placed by the rotation R(θ_a).
The number of panels of 16 nodes is chosen from the spans' largest turning so that the chord is
right to about 1e-15 relative (``tests/test_families.py`` checks it against mpmath quadrature).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ..families import Family, get_family

__all__ = ["FamilyKernels", "family_kernels", "gauss_nodes", "span_outputs"]

_GL_ORDER = 16
_PANEL_TURN = 1.0  # radians of heading variation per 16-node panel


@functools.lru_cache(maxsize=64)
def gauss_nodes(panels: int, order: int = _GL_ORDER):
    """Composite Gauss–Legendre nodes and weights on [0, 1]: ``panels`` panels of ``order`` nodes."""
    x, w = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(0.0, 1.0, panels + 1)
    h = np.diff(edges)[:, None]
    nodes = (edges[:-1, None] + 0.5 * h * (x + 1.0)).ravel()
    weights = (0.5 * h * w).ravel()
    return nodes, weights


@dataclass(frozen=True)
class FamilyKernels:
    """The generated kernels of one family.

    ``span(a, b, L, theta_a, theta_b, dx, dy)`` -> ``{"residual": (3, m), "jacobian": (3, 5, m)}``;
    ``curve(t, a, b, L)`` -> ``{"x", "y", "heading", "radius", "curvature"}`` on the canonical span (start at the
    origin, heading 0), ``t`` in [0, 1].
    """

    family: Family
    method: str
    backend: str
    _span: object
    _curve: object

    # ------------------------------------------------------------------ spans
    def span_stacked(self, X: np.ndarray):
        """:meth:`span` on a C-contiguous (7, m) array of the rows (a, b, L, θ_a, θ_b, dx, dy)."""
        if self.method == "closed" and hasattr(self._span, "stacked"):
            return self._span.stacked(X)
        return self.span(*X)

    def span(self, a, b, L, theta_a, theta_b, dx, dy):
        if self.method == "closed":
            return self._span(a, b, L, theta_a, theta_b, dx, dy)
        if self.backend == "mpmath":
            return self._span_mpmath(a, b, L, theta_a, theta_b, dx, dy)
        a, b, L, theta_a, theta_b, dx, dy = np.broadcast_arrays(
            *(np.asarray(v, float) for v in (a, b, L, theta_a, theta_b, dx, dy))
        )
        z, dz = self._chord_quadrature(a, b, L)
        end = self._span(np.ones(1)[:, None], a[None], b[None], L[None])
        phi1, dphi1 = end["phi"][0], end["dphi"][:, 0]  # (m,), (3, m)
        c, s = np.cos(theta_a), np.sin(theta_a)
        res = np.empty((3,) + a.shape)
        jac = np.zeros((3, 5) + a.shape)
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

    def _chord_quadrature(self, a, b, L, rtol: float = 2e-16):
        """Chord (2, m) and its (a, b, L)-derivatives (2, 3, m) by composite Gauss–Legendre.

        The panel count starts from :meth:`panels` and doubles until the chord changes by less than
        ``rtol`` relative (up to 1024 panels): an end radius far smaller than the other makes the
        integrand steep near that end (the profile's singularity is close), which heading variation
        alone does not show."""
        P = self.panels(a, b, L)

        def at(P):
            nodes, w = gauss_nodes(P)
            q = self._span(nodes[:, None], a[None], b[None], L[None])
            return np.einsum("q,kqm->km", w, q["g"]), np.einsum("q,kjqm->kjm", w, q["dg"])

        z, dz = at(P)
        while P < 1024:
            z2, dz2 = at(2 * P)
            scale = np.maximum(np.abs(z2).max(axis=0), 1e-300)
            done = np.max(np.abs(z2 - z).max(axis=0) / scale) <= rtol * 8
            z, dz, P = z2, dz2, 2 * P
            if done:
                break
        return z, dz

    def _converged_panels(self, a, b, L) -> int:
        """The panel count at which the full-span chords have converged (used for partial chords)."""
        P = self.panels(a, b, L)
        prev = None
        while P <= 1024:
            nodes, w = gauss_nodes(P)
            z = np.einsum("q,kqm->km", w, self._span(nodes[:, None], a[None], b[None], L[None])["g"])
            if prev is not None and np.max(np.abs(z - prev).max(axis=0) / np.maximum(np.abs(z).max(axis=0), 1e-300)) <= 2e-15:
                return P
            prev, P = z, 2 * P
        return 1024

    def panels(self, a, b, L) -> int:
        """Panels of 16 nodes for these spans: one per radian of the largest heading variation."""
        probe = np.linspace(0.0, 1.0, 9)[:, None]
        phi = self._curve_raw(probe, a[None], b[None], L[None])["heading"]
        var = np.nanmax(np.abs(np.diff(phi, axis=0)).sum(axis=0)) if phi.size else 0.0
        if not np.isfinite(var):
            return 1
        return int(min(256, max(1, np.ceil(var / _PANEL_TURN))))

    def _span_mpmath(self, a, b, L, theta_a, theta_b, dx, dy):
        import mpmath as mp

        g = lambda k, tt: self._span(tt, a, b, L)["g"][k]  # noqa: E731
        X = mp.quad(lambda tt: g(0, tt), [0, 1])
        Y = mp.quad(lambda tt: g(1, tt), [0, 1])
        dZ = [[mp.quad(lambda tt: self._span(tt, a, b, L)["dg"][k, j], [0, 1]) for j in range(3)] for k in range(2)]
        end = self._span(mp.mpf(1), a, b, L)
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

    # ------------------------------------------------------------------ evaluation on a span
    def _curve_raw(self, t, a, b, L):
        with np.errstate(divide="ignore"):  # radius 1/κ is infinite at an inflection
            return self._curve(t, a, b, L)

    def curve(self, t, a, b, L):
        """Canonical position, heading and radius at fractions ``t`` of spans (a, b, L)."""
        out = self._curve_raw(t, a, b, L)
        if self.method == "closed":
            return out
        t, a, b, L = np.broadcast_arrays(*(np.asarray(v, float) for v in (t, a, b, L)))
        nodes, w = gauss_nodes(self._converged_panels(a.ravel(), b.ravel(), L.ravel()))
        q = self._span(t[..., None] * nodes, a[..., None], b[..., None], L[..., None])["g"]
        out = dict(out)
        out["x"] = t * (q[0] @ w)
        out["y"] = t * (q[1] @ w)
        return out


def span_outputs(d) -> tuple[tuple, dict]:
    """Arguments and named outputs of a derivation's span kernel.

    Closed form: ``(a, b, L, theta_a, theta_b, dx, dy) -> residual (3,), jacobian (3, 5)``.
    Quadrature: ``(t, a, b, L) -> g (2,), dg (2, 3), phi, dphi (3,)``: the integrand L (cos θ, sin θ),
    its derivatives with respect to (a, b, L), the heading θ(t) − θ_a and its derivatives.
    """
    import sympy as sp

    S = d.symbols
    if d.method == "closed":
        return tuple(d.args), {"residual": d.residuals, "jacobian": d.jacobian}
    abL = sp.Matrix([S["a"], S["b"], S["L"]])
    g = d.integrand
    return (S["t"], S["a"], S["b"], S["L"]), {
        "g": g, "dg": g.jacobian(abL), "phi": d.heading, "dphi": sp.Matrix([d.heading]).jacobian(abL).T,
    }


def _c_name(key: str, what: str) -> str:
    return "symspiral_" + "".join(ch if ch.isalnum() else "_" for ch in key) + "_" + what


def family_kernels(family: Family | str, backend: str = "numpy") -> FamilyKernels:
    """Generate (once per process) the kernels of ``family`` for ``backend``.

    ``backend`` is one of ``"numpy"``, ``"mpmath"``, ``"c"`` (compiled, cached on disk),
    ``"symengine"`` (LLVM) or ``"auto"`` (``"c"`` where a C compiler exists); ``"c"`` and
    ``"symengine"`` fall back to numpy with a warning when unavailable.  Compiled kernels of the
    package's own families are found from a warm cache without sympy
    (:mod:`symspiral.codegen.store`).
    """
    if backend == "auto":
        from ..numeric.cbuild import find_compiler

        backend = "c" if find_compiler() is not None else "numpy"
    fam = get_family(family)
    return _family_kernels(fam.key if _registered(fam) else fam, backend)


def _registered(fam: Family) -> bool:
    try:
        return get_family(fam.key) is fam
    except Exception:  # noqa: BLE001  (an unregistered user family: keyed by the object itself)
        return False


def _store_name(fam: Family) -> str | None:
    from . import store

    decl = fam.radius or fam.curvature
    if not (store.package_declared(decl) and (fam.heading is None or store.package_declared(fam.heading))):
        return None
    return f"family {fam.key}"


@functools.lru_cache(maxsize=None)
def _family_kernels(family, backend: str) -> FamilyKernels:
    fam = get_family(family)
    name = _store_name(fam) if backend == "c" else None
    if name is not None:
        from . import store
        from .cload import load_c_bundle

        man = store.lookup(name)
        if man is not None:
            try:
                span = load_c_bundle(man["span"]["path"], man["span"]["name"], man["span"]["args"],
                                     man["span"]["outputs"])
                curve = load_c_bundle(man["curve"]["path"], man["curve"]["name"], man["curve"]["args"],
                                      man["curve"]["outputs"])
                return FamilyKernels(family=fam, method=man["method"], backend="c", _span=span, _curve=curve)
            except (OSError, KeyError, TypeError, AttributeError):
                pass  # a manifest that does not load: derive again
    from ..symbolic import derive
    from .bundle import make_bundle

    d = derive(fam)
    S = d.symbols
    cargs = (S["t"], S["a"], S["b"], S["L"])
    sargs, souts = span_outputs(d)
    span = make_bundle(sargs, souts, backend, name=_c_name(fam.key, "span"))
    if d.method == "closed":
        couts = {"x": d.chord[0], "y": d.chord[1], "heading": d.heading, "radius": d.radius, "curvature": d.curvature}
    else:
        couts = {"heading": d.heading, "radius": d.radius, "curvature": d.curvature}
    curve = make_bundle(cargs, couts, backend, name=_c_name(fam.key, "curve"))
    if name is not None and span.backend == "c" and curve.backend == "c":
        from . import store

        def entry(b, nm):
            return {"path": b.library, "name": nm, "args": list(b.args),
                    "outputs": {k: list(v) for k, v in b.outputs.items()}}

        store.record(name, {"method": d.method, "span": entry(span, _c_ident(_c_name(fam.key, "span"))),
                            "curve": entry(curve, _c_ident(_c_name(fam.key, "curve")))},
                     [span.library, curve.library])
    return FamilyKernels(family=fam, method=d.method, backend=span.backend, _span=span, _curve=curve)


def _c_ident(name: str) -> str:
    from ..numeric.cbuild import _ident

    return _ident(name)
