"""Points of fitted spans and foot points of data on them (:func:`symspiral.fit`'s evaluation layer).

A fit's structure is a :class:`_State`: the unknowns of the interpolation problem (eq. (11) of Kuroda
et al. 1998: knot radii or curvatures, span arclengths, tangent angles) and every knot's position.
:func:`span_points` evaluates spans of any family at fractions t (with ∂z/∂(a, b, L) derived by sympy
from the family's chord), :func:`_evaluate` places them, :func:`_project` finds each data point's foot
point by Newton on its span, moving to a neighbouring span where it leaves its own.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

__all__ = ["span_points", "span_headings"]


# ----------------------------------------------------------------------------- point kernels
@functools.lru_cache(maxsize=None)
def _closed_point_bundle(key: str, backend: str = "numpy"):
    """Derived kernel of a closed-chord family: canonical point z(t), heading, curvature and
    ∂z/∂(a, b, L) at fractions t of spans (a, b, L), by sympy from the family's chord.

    The compiled kernel of a family of the package is found from a warm cache without sympy
    (:mod:`symspiral.codegen.store`): deriving it costs about a second per process, most of a first
    fit's knot moving."""
    name = "symspiral_fit_point_" + "".join(ch if ch.isalnum() else "_" for ch in key)
    stored = _point_store_name(key) if backend == "c" else None
    if stored is not None:
        from ..codegen import store
        from ..codegen.cload import load_c_bundle

        man = store.lookup(stored)
        if man is not None:
            try:
                return load_c_bundle(man["path"], man["name"], man["args"], man["outputs"])
            except (OSError, KeyError, TypeError, AttributeError):
                pass  # a manifest that does not load: derive again
    import sympy as sp

    from ..codegen.bundle import make_bundle
    from ..symbolic import derive

    d = derive(key)
    S = d.symbols
    dz = sp.Matrix(d.chord).jacobian(sp.Matrix([S["a"], S["b"], S["L"]]))
    if d.family.positive_only:
        dz = dz.replace(sp.DiracDelta, lambda *args: sp.Integer(0))
    outs = {"x": d.chord[0], "y": d.chord[1], "heading": d.heading, "curvature": d.curvature, "dz": dz}
    if backend != "c":
        return make_bundle((S["t"], S["a"], S["b"], S["L"]), outs, "numpy", name=name)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # no compiler: numpy, as make_bundle says
        bundle = make_bundle((S["t"], S["a"], S["b"], S["L"]), outs, "c", name=name)
    if stored is not None and getattr(bundle, "backend", "") == "c":
        from ..codegen import store
        from ..numeric.cbuild import _ident

        store.record(stored, {"path": bundle.library, "name": _ident(name), "args": list(bundle.args),
                              "outputs": {k: list(v) for k, v in bundle.outputs.items()}}, [bundle.library])
    return bundle


def _point_store_name(key: str):
    """The store's name of the point kernel of family ``key`` (None for a family the store's fingerprint
    does not cover): the family's own name there, and a digest of this module, which declares the
    kernel's outputs (the store's fingerprint covers the families and the code generator, not this file)."""
    from pathlib import Path

    from ..codegen.kernels import _store_name
    from ..families import get_family
    from ..numeric.cbuild import sha256

    fam = _store_name(get_family(key))
    if fam is None:
        return None
    return f"fit point {fam} {sha256(Path(__file__).read_bytes()).hexdigest()[:16]}"


def span_points(key: str, t, a, b, L, derivatives: bool = False, backend: str = "auto", index=None) -> dict:
    """Canonical points of spans of family ``key`` at fractions ``t``: ``x, y, heading, curvature``
    (arrays (m,)) and, with ``derivatives``, ``dz`` (2, 3, m) = ∂(x, y)/∂(a, b, L).

    ``a, b`` are the spans' end values in the family's terms (radii, or curvatures for the clothoid);
    with ``index`` (m,), ``a, b, L`` are per span and ``index`` names each point's span.  ``backend``
    ``"auto"``: the compiled kernels where a C compiler exists (the fit's own default), else numpy.
    """
    from ..codegen.kernels import family_kernels

    fk = family_kernels(key, backend)
    if index is not None and fk.method == "quadrature" and np.ndim(t) == 1:  # spans as given, one table each
        a, b, L = (np.ascontiguousarray(v, dtype=float) for v in (a, b, L))
        t = np.ascontiguousarray(t, dtype=float)
        per_point = (a[index], b[index], L[index])
    else:
        if index is not None:
            a, b, L = (np.asarray(v, float)[index] for v in (a, b, L))
            index = None
        t, a, b, L = (np.ascontiguousarray(v, dtype=float) for v in np.broadcast_arrays(t, a, b, L))
        per_point = (a, b, L)
    if fk.method == "closed":
        if not derivatives:
            out = fk.curve(t, a, b, L)
            return {k: out[k] for k in ("x", "y", "heading", "curvature")}
        out = _closed_point_bundle(fk.family.key, "c" if fk.backend == "c" else "numpy")(t, a, b, L)
        return {k: out[k] for k in ("x", "y", "heading", "curvature", "dz")}
    # quadrature families: each distinct span tabulated once, then ∫_0^t (FamilyKernels.chord_points)
    z, dz = fk.chord_points(t, a, b, L, index=index, derivatives=derivatives)
    raw = fk._curve_raw(t, *per_point)
    out = {"x": z[0], "y": z[1], "heading": raw["heading"], "curvature": raw["curvature"]}
    if derivatives:
        out["dz"] = dz
    return out


def span_headings(key: str, t, a, b, L, backend: str = "auto") -> np.ndarray:
    """Canonical heading θ(t) − θ_a of spans of family ``key`` at fractions ``t`` (no chord: for a quadrature
    family, a closed form, none of :func:`span_points`' integration)."""
    from ..codegen.kernels import family_kernels

    t, a, b, L = (np.ascontiguousarray(v, dtype=float) for v in np.broadcast_arrays(t, a, b, L))
    fk = family_kernels(key, backend)
    if fk.method != "quadrature":
        return span_points(key, t, a, b, L, backend=backend)["heading"]
    return fk._curve_raw(t, a, b, L)["heading"]  # (its radius infinite at an inflection: no warning there)


def _chord_params(q, closed):
    """The data's cumulative chord lengths (m + 1 for a closed contour: back to the first point)."""
    d = np.hypot(*np.diff(np.vstack([q, q[:1]]) if closed else q, axis=0).T)
    return np.concatenate([[0.0], np.cumsum(d)])


# ----------------------------------------------------------------------------- state
@functools.lru_cache(maxsize=256)
def _structure(families: tuple):
    """What a :class:`_State` reads from its spans' families alone, made once per families tuple (a fit
    makes hundreds of states of one structure): the layout (every knot a free point), whose knots' unknowns
    are curvatures, the radius spans, each family's spans (in order of first appearance) and each span's
    family's number among them.  The arrays are read-only: every state of these families shares them."""
    from ..families import curvature_mask
    from .constraints import Layout

    n = len(families)
    layout = Layout.for_families((1,) * (n + 1), families, tuple(range(n + 1)))
    is_kappa = np.array(layout.is_kappa, bool)
    radius_span = np.array(~np.asarray(curvature_mask(families), bool))
    fam = np.asarray(families, dtype=object)
    keys = list(dict.fromkeys(families))
    groups = [(f, fam == f) for f in keys]
    fam_index = np.array([keys.index(f) for f in families], int)
    for v in (is_kappa, radius_span, fam_index, *(m for _, m in groups)):
        v.flags.writeable = False
    return layout, is_kappa, radius_span, groups, fam_index


@dataclass
class _State:
    """One spline structure and its unknowns, in the fit frame.

    ``u`` follows :class:`~symspiral.core.constraints.Layout` with every knot a free point:
    knot values (n+1), arclengths (n), angles (n+1), then x, y of each knot."""

    families: tuple
    u: np.ndarray
    closed: bool = False

    @functools.cached_property
    def _shared(self):
        return _structure(tuple(self.families))

    @property
    def layout(self):
        return self._shared[0]

    @property
    def n(self) -> int:
        return len(self.families)

    def kv(self, u=None):
        return (self.u if u is None else u)[: self.n + 1]

    def L(self, u=None):
        n = self.n
        return (self.u if u is None else u)[n + 1 : 2 * n + 1]

    def theta(self, u=None):
        n = self.n
        return (self.u if u is None else u)[2 * n + 1 : 3 * n + 2]

    def xy(self, u=None):
        n = self.n
        return (self.u if u is None else u)[3 * n + 2 :].reshape(n + 1, 2)

    @property
    def is_kappa(self) -> np.ndarray:
        return self._shared[1]

    @property
    def radius_span(self) -> np.ndarray:
        return self._shared[2]

    def curvature(self, u=None) -> np.ndarray:
        """Signed curvature at each knot."""
        kv = self.kv(u)
        with np.errstate(divide="ignore"):
            return np.where(self.is_kappa, kv, 1.0 / kv)

    def end_values(self, u=None):
        """(a, b) of each span in its family's terms, and whether each was inverted from a κ knot."""
        kv = self.kv(u)
        n = self.n
        ka, kb = kv[:n], kv[1:]
        inv_a = self.radius_span & self.is_kappa[:n]
        inv_b = self.radius_span & self.is_kappa[1:]
        with np.errstate(divide="ignore"):
            a = np.where(inv_a, 1.0 / ka, ka)
            b = np.where(inv_b, 1.0 / kb, kb)
        return a, b, inv_a, inv_b

    @property
    def groups(self):
        return self._shared[3]

    @property
    def fam_index(self) -> np.ndarray:
        return self._shared[4]

    def columns(self, spans):
        """Columns (x, y, θ_a, a, b, L) of each span in ``spans`` (6, m)."""
        n = self.n
        spans = np.asarray(spans)
        return np.stack([3 * n + 2 + 2 * spans, 3 * n + 3 + 2 * spans, 2 * n + 1 + spans, spans, spans + 1,
                         n + 1 + spans])


def _evaluate(state: _State, u, spans, t, derivatives=False, backend="auto"):
    """Points (m, 2), tangent angle, curvature at (span, t) and optionally ∂c/∂(x, y, θ, a, b, L) (m, 2, 6)."""
    a, b, inv_a, inv_b = state.end_values(u)
    L = state.L(u)
    th = state.theta(u)
    P = state.xy(u)
    m = len(spans)
    zx, zy, head, curv = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    dz = np.empty((2, 3, m)) if derivatives else None
    groups = state.groups
    for k, (fam, mask) in enumerate(groups):
        sel = slice(None) if len(groups) == 1 else np.flatnonzero(state.fam_index[spans] == k)
        j = spans[sel]
        if len(groups) == 1:
            out = span_points(fam, t[sel], a, b, L, derivatives, backend, index=j)
        else:  # this family's spans only, each point's span numbered among them
            ids = np.flatnonzero(mask)
            out = span_points(fam, t[sel], a[ids], b[ids], L[ids], derivatives, backend,
                              index=np.cumsum(mask)[j] - 1)
        zx[sel], zy[sel], head[sel], curv[sel] = out["x"], out["y"], out["heading"], out["curvature"]
        if derivatives:
            dz[:, :, sel] = out["dz"]
    c, s = np.cos(th[spans]), np.sin(th[spans])
    px = P[spans, 0] + c * zx - s * zy
    py = P[spans, 1] + s * zx + c * zy
    out = {"p": np.stack([px, py], axis=1), "phi": th[spans] + head, "kappa": curv}
    if derivatives:
        D = np.zeros((m, 2, 6))
        D[:, 0, 0] = 1.0
        D[:, 1, 1] = 1.0
        D[:, 0, 2] = -(s * zx + c * zy)
        D[:, 1, 2] = c * zx - s * zy
        for q in range(3):
            D[:, 0, 3 + q] = c * dz[0, q] - s * dz[1, q]
            D[:, 1, 3 + q] = s * dz[0, q] + c * dz[1, q]
        # a radius family next to a curvature knot: the unknown is κ = 1/a, ∂a/∂κ = −a²
        ia, ib = inv_a[spans], inv_b[spans]
        if ia.any():
            D[ia, :, 3] *= -(a[spans][ia] ** 2)[:, None]
        if ib.any():
            D[ib, :, 4] *= -(b[spans][ib] ** 2)[:, None]
        out["D"] = D
    return out


# ----------------------------------------------------------------------------- foot points
def _project(state: _State, u, q, spans, t, backend, sweeps: int = 4, pin_ends: bool = True):
    """Foot points of the data ``q`` on their spans, moving to a neighbouring span where the foot
    leaves its own; returns updated (spans, t).  Vectorised: a few Newton sweeps, each over the points
    not yet at their foot (a point whose step fell below 1e-13 of the fit frame, whose extent is about
    1, takes that last step and stops; from the previous foot points most stop after one sweep).
    With ``pin_ends`` (the fit's residuals), an open curve's first and last data points are held at the
    curve's ends; without, they are points like the others (:func:`end_distances`)."""
    n = state.n
    L = state.L(u)
    spans, t = spans.copy(), t.copy()
    m = len(spans)
    act = np.arange(m)
    pin_ends = pin_ends and not state.closed
    if pin_ends and m:  # the curve ends at the data's ends: their residuals are both components
        spans[0], t[0], spans[-1], t[-1] = 0, 0.0, n - 1, 1.0
    for _ in range(sweeps):
        sp, tt = spans[act], t[act]
        ev = _evaluate(state, u, sp, tt, backend=backend)
        d = q[act] - ev["p"]
        c, s = np.cos(ev["phi"]), np.sin(ev["phi"])
        dt = d[:, 0] * c + d[:, 1] * s
        dn = -d[:, 0] * s + d[:, 1] * c
        den = 1.0 - ev["kappa"] * dn
        den = np.where(den < 0.2, 0.2, den)  # far on the concave side: a damped step
        tt = tt + dt / den / L[sp]
        # hop to the neighbouring span (one hop per sweep; data move little between iterations)
        hi, lo = tt > 1.0, tt < 0.0
        if state.closed:
            nxt = (sp + 1) % n
            prv = (sp - 1) % n
        else:
            hi &= sp < n - 1
            lo &= sp > 0
            nxt = np.minimum(sp + 1, n - 1)
            prv = np.maximum(sp - 1, 0)
        tt = np.where(hi, (tt - 1.0) * L[sp] / L[nxt], tt)
        sp = np.where(hi, nxt, sp)
        tt = np.where(lo, 1.0 + tt * L[sp] / L[prv], tt)
        sp = np.where(lo, prv, sp)
        # a point already at an open curve's end whose step leads beyond it is clipped back to the same
        # place at every sweep (as are the pinned end points): its foot is final, it stops here
        beyond = np.zeros(len(act), bool)
        if not state.closed:
            old = spans[act] == sp  # (on the span it was evaluated on)
            beyond = old & (((sp == 0) & (t[act] <= 0.0) & (tt < 0.0)) | ((sp == n - 1) & (t[act] >= 1.0) & (tt > 1.0)))
            if pin_ends:
                beyond |= (act == 0) | (act == m - 1)
        spans[act], t[act] = sp, np.clip(tt, 0.0, 1.0)
        if pin_ends:
            spans[0], t[0], spans[-1], t[-1] = 0, 0.0, n - 1, 1.0
        act = act[((np.abs(dt) >= 1e-13) | hi | lo) & ~beyond]
        if not len(act):
            break
    return spans, t


def end_distances(state: _State, q, d, backend, reach: int = 2):
    """``d`` (the data's distances, an open curve's first and last points measured to the curve's ends)
    with those two measured to the nearest point of the curve: Newton from the end and from the middle
    of the ``reach`` spans after it (before it, at the last point), the least |q − c(t)| kept, never more
    than the distance to the end (every one a point of the curve: still an upper bound of the distance,
    equal to it at the foot point; the foot of an end point may be interior, where the data's end lies
    beside the curve rather than beyond its end)."""
    if state.closed or len(q) < 2:
        return d
    n = state.n
    k = min(reach, n - 1)
    sp = np.concatenate([[0], np.arange(1, k + 1), [n - 1], n - 1 - np.arange(1, k + 1)])
    tt = np.concatenate([[0.0], np.full(k, 0.5), [1.0], np.full(k, 0.5)])
    qq = np.repeat(q[[0, -1]], k + 1, axis=0)
    sp, tt = _project(state, state.u, qq, sp, tt, backend, sweeps=12, pin_ends=False)
    e = np.hypot(*(qq - _evaluate(state, state.u, sp, tt, backend=backend)["p"]).T).reshape(2, k + 1).min(axis=1)
    d = np.array(d, float, copy=True)
    d[0], d[-1] = min(d[0], e[0]), min(d[-1], e[1])
    return d


def _make_state(families, kappa, L, theta, P, closed) -> _State:
    # (the knots' kinds do not depend on the free points: the state's own layout's)
    is_kappa = _structure(tuple(families))[1]
    with np.errstate(divide="ignore"):
        kv = np.where(is_kappa, kappa, 1.0 / kappa)
    u = np.concatenate([kv, L, theta, np.asarray(P, float).ravel()])
    return _State(tuple(families), u, closed)
