r"""OpenDRIVE (ASAM OpenDRIVE 1.6 ``.xodr``) reference lines: write a spline's ``planView``, read one back.

Writing (:func:`to_opendrive`)
------------------------------
The spline becomes the reference line of one road: one ``<geometry s x y hdg length>`` per element,
``s`` the running sum of the lengths and the road's ``length`` their sum (the same running sum, so
``length`` is the last ``s`` plus the last length exactly).  Every number is written with ``repr``, so
a reader gets the very doubles.

* a **clothoid** span (curvature linear in arclength) is one ``<spiral curvStart curvEnd>``, its end
  curvatures the knot curvatures themselves: at a curvature-continuous knot ``curvEnd`` of one element
  is ``curvStart`` of the next, the same double; a circular span is an ``<arc curvature>``, a straight
  one (curvature 0 at both ends, or a span listed in ``lines``) a ``<line>``;
* a span of any other family (log spiral, log-aesthetic curve, a declared family) becomes a **chain
  of clothoids** within the tolerance ``tol`` (default ``1e-6`` of the spline's length), built below.

Corners (a tangent jump) have no place on a road's reference line and are refused.

The clothoid chain of a span and its deviation bound
----------------------------------------------------
Span i of length L, exact curvature κ(s), is cut at s_j = jL/m into m clothoids of lengths
ℓ_j = s_{j+1} − s_j.  The chain's curvature κ̃ is the piecewise linear function through node values
κ̃_j = κ(s_j) + δ_j, with κ̃_0, κ̃_m the knot curvatures (so the chain is G2 with its neighbours) and
the small corrections δ = c_0 φ_0 + c_1 φ_1 + c_2 φ_2, φ_k(t) = t^{k+1}(1 − t), chosen by Newton's
method so that the chain, started at the span's start point and heading, ends at the span's end
point and heading (to rounding).  Every element starts where the previous one ends, as the chain is
integrated, so consecutive elements meet to rounding.

Bound (rigorous up to the curvature estimate M_j).  With the same start point and heading, the two
curves' headings differ by e(s) = ∫_0^s (κ̃ − κ) and their unit tangents by |T̃ − T| = 2|sin(e/2)| ≤ |e|,
so at equal arclength d(s) = |r̃(s) − r(s)| changes by at most ∫|e|.  On piece j the node deviations
d_j, e_j are computed (chain against the family's closed-form kernel), and |κ̃ − κ| ≤ c_j =
max(|δ_j|, |δ_{j+1}|) + ℓ_j² M_j / 8 (the error of linear interpolation, ℓ²/8 · max|κ''|, plus the
interpolated correction), so |e| ≤ max(e_j, e_{j+1}) + min(x, ℓ_j − x) c_j at distance x from a node and

.. math::  d(s) \le \max(d_j, d_{j+1}) + \ell_j \max(e_j, e_{j+1}) + \tfrac14 \ell_j^2 c_j
           \quad\text{on piece } j,

whose largest value over the pieces, plus the worst-case rounding of the chain's running sums
(16 ε m L (1 + max|θ|), so a tolerance near it is refused as needing too many pieces), is the reported
bound B (and max(e_j, e_{j+1}) + ℓ_j c_j / 2 the heading bound).  M_j = max|d²κ/ds²| on the piece is
the largest of κ'' (sympy's derivative of the family's declared profile) at the piece's ends and seven
inner points: exact for log spirals and log-aesthetic curves, whose κ'' is a power of a linear function
and so monotone on a span; for a declared family it is an estimate.  m (at least 4) grows from an
estimate until B ≤ tol; the chains of all spans of one family are built together (padded arrays, one
batched Newton).  The bound is reported (:class:`RoadReport`) and ``symspiral export --report`` prints it.

Reading (:func:`read_opendrive`)
--------------------------------
Each road's ``planView`` becomes a clothoid-family :class:`~symspiral.core.spline.Spline`: exact for
``<line>``, ``<arc>`` and ``<spiral>`` (its points, headings, lengths and knot curvatures are the file's
doubles; only the end point and end heading of the last element are evaluated).  Where one element's
end curvature differs from the next one's start curvature the knot is double (G1); where the heading
jumps, a corner.  ``<poly3>`` and ``<paramPoly3>`` (cubic polynomial geometry, not a spiral) are refused.

The file is untrusted: it is parsed by expat with no DTD at all (a ``<!DOCTYPE>`` or an entity
declaration is refused, so no entity is ever expanded or fetched), and every error names the line.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from xml.parsers import expat

import numpy as np

from symspiral.errors import InputError

__all__ = ["RoadReport", "to_opendrive", "read_opendrive", "road_elements"]


# ------------------------------------------------------------------------------------ clothoids
def _clothoid_ends(k0, k1, ell):
    """Canonical end (x, y, heading change) of clothoids from curvature k0 to k1 over length ell (arrays)."""
    from symspiral.codegen.kernels import family_kernels

    k0, k1, ell = (np.asarray(v, float) for v in (k0, k1, ell))
    out = family_kernels("clothoid").curve(np.ones_like(ell), k0, k1, ell)
    return np.asarray(out["x"], float), np.asarray(out["y"], float), np.asarray(out["heading"], float)


@dataclass(frozen=True)
class _Element:
    kind: str  # "line" | "arc" | "spiral"
    x: float
    y: float
    hdg: float
    length: float
    k0: float
    k1: float
    span: int


@dataclass(frozen=True)
class RoadReport:
    """What :func:`to_opendrive` wrote.

    Attributes
    ----------
    elements : tuple of dict
        One record per ``<geometry>``: ``kind``, ``s``, ``x``, ``y``, ``hdg``, ``length``,
        ``curvStart``, ``curvEnd`` (equal for an arc, 0 for a line) and the source ``span``.
    length : float
        The road length written (the running sum of the element lengths).
    tol : float
        The deviation allowed for the clothoid chains (metres).
    chains : tuple of dict
        One record per converted span: ``span``, ``family``, ``pieces``, ``bound`` (the position
        deviation bound B of the module notes) and ``heading_bound`` (radians).
    max_bound, max_heading_bound : float
        The largest of those bounds (0 when every span was written exactly).
    """

    elements: tuple
    length: float
    tol: float
    chains: tuple
    max_bound: float
    max_heading_bound: float

    def summary(self) -> str:
        kinds = [e["kind"] for e in self.elements]
        exact = len(self.elements) - sum(c["pieces"] for c in self.chains)
        text = (f"xodr: {len(kinds)} elements ({kinds.count('line')} line, {kinds.count('arc')} arc, "
                f"{kinds.count('spiral')} spiral), road length {self.length!r}; {exact} written exactly")
        if self.chains:
            text += (f"; {len(self.chains)} span(s) as clothoid chains of {sum(c['pieces'] for c in self.chains)} "
                     f"pieces, deviation bound {self.max_bound:.3g} m (tol {self.tol:.3g} m), heading bound "
                     f"{self.max_heading_bound:.3g} rad")
        return text


def _knot_curvatures(sp):
    """Per-span start and end curvatures, the knot values themselves (shared by neighbours at a simple knot)."""
    ia, ib = sp.layout.span_radii()
    with np.errstate(divide="ignore"):
        kap = np.asarray(sp.kappa, float) if sp.kappa is not None else np.where(
            np.isinf(sp.rho), 0.0, 1.0 / np.asarray(sp.rho, float))
    return kap[ia], kap[ib]


def _exact_nodes(key: str, t, a, b, L, p0, h0):
    """Exact points (..., 2), headings, curvatures and d²κ/ds² of a family's spans at fractions ``t``
    (shape (n, k); the span data a, b, L, h0 of shape (n,), p0 (n, 2))."""
    from symspiral.codegen.kernels import family_kernels
    from symspiral.curves.geometry import _curvature_rate_kernel

    t = np.asarray(t, float)
    A, B, LL = (np.broadcast_to(np.asarray(v, float)[:, None], t.shape).ravel() for v in (a, b, L))
    out = family_kernels(key).curve(t.ravel(), A, B, LL)
    c, s = np.cos(h0)[:, None], np.sin(h0)[:, None]
    X, Y = np.asarray(out["x"], float).reshape(t.shape), np.asarray(out["y"], float).reshape(t.shape)
    P = np.stack([p0[:, :1] + c * X - s * Y, p0[:, 1:] + s * X + c * Y], axis=-1)
    ddk = np.broadcast_to(np.asarray(_curvature_rate_kernel(key)(t.ravel(), A, B, LL)["ddk"], float), A.shape)
    return (P, h0[:, None] + np.asarray(out["heading"], float).reshape(t.shape),
            np.asarray(out["curvature"], float).reshape(t.shape), ddk.reshape(t.shape))


def _chain_batch(key, m, a, b, L, p0, h0, p1, h1, k0, k1):
    """Clothoid chains of several spans of one family at once, span i cut into m[i] pieces (the arrays are
    padded to the largest count with zero-length pieces): node curvatures, lengths, nodes, headings, and
    the position and heading bounds of the module notes."""
    eps = np.finfo(float).eps
    n, Mx = len(m), int(np.max(m))
    j = np.arange(Mx + 1)
    t = np.minimum(j[None, :] / m[:, None], 1.0)  # (n, Mx+1); t = 1 from the span's end on
    valid = j[None, :-1] < m[:, None]  # real pieces (n, Mx)
    ell = np.diff(L[:, None] * t, axis=1)
    R, H, kex, _ = _exact_nodes(key, t, a, b, L, p0, h0)
    end = j[None, :] >= m[:, None]
    kex[:, 0] = k0
    kex = np.where(end, k1[:, None], kex)
    phi = np.stack([t ** (k + 1) * (1 - t) for k in range(3)], axis=-1)  # (n, Mx+1, 3), zero at both ends
    ell_k = np.where(valid, ell, 1.0)  # (the padding evaluated on unit lengths, then zeroed)

    def chain(c):
        kap = kex + np.einsum("nmk,nk->nm", phi, c)
        kap[:, 0] = k0
        kap = np.where(end, k1[:, None], kap)
        dx, dy, dh = (np.where(valid, v.reshape(n, Mx), 0.0)
                      for v in _clothoid_ends(kap[:, :-1].ravel(), kap[:, 1:].ravel(), ell_k.ravel()))
        h = np.concatenate([h0[:, None], h0[:, None] + np.cumsum(dh, axis=1)], axis=1)
        cs, sn = np.cos(h[:, :-1]), np.sin(h[:, :-1])
        step = np.stack([cs * dx - sn * dy, sn * dx + cs * dy], axis=-1)
        p = np.concatenate([p0[:, None], p0[:, None] + np.cumsum(step, axis=1)], axis=1)
        F = np.stack([p[:, -1, 0] - p1[:, 0], p[:, -1, 1] - p1[:, 1], L * (h[:, -1] - h1)], axis=-1)
        return F, kap, p, h

    c = np.zeros((n, 3))
    F, kap, p, h = chain(c)
    scale = np.maximum(L, np.max(np.abs(p), axis=(1, 2)))
    step_fd = 1e-6 * np.maximum.reduce([np.abs(k0), np.abs(k1), np.max(np.abs(kex), axis=1), 1.0 / L])
    for _ in range(12):  # Newton for all spans, Jacobian by central differences
        J = np.empty((n, 3, 3))
        for k in range(3):
            e = np.zeros((n, 3))
            e[:, k] = step_fd
            J[:, :, k] = (chain(c + e)[0] - chain(c - e)[0]) / (2 * step_fd[:, None])
        c = c + np.linalg.solve(J, -F[..., None])[..., 0]
        F, kap, p, h = chain(c)
        if np.all(np.max(np.abs(F), axis=1) <= 16 * eps * scale):
            break
    # M_j: |κ''| at the piece ends and 7 inner points (see the module notes)
    tq = np.minimum((j[None, :-1, None] + np.linspace(0.0, 1.0, 9)[None, None]) / m[:, None, None], 1.0)
    Mj = np.max(np.abs(_exact_nodes(key, tq.reshape(n, -1), a, b, L, p0, h0)[3].reshape(n, Mx, 9)), axis=2)
    delta = np.abs(kap - kex)
    cj = np.maximum(delta[:, :-1], delta[:, 1:]) + ell**2 * Mj / 8.0  # ≥ |κ̃ − κ| on piece j
    d = np.hypot(p[..., 0] - R[..., 0], p[..., 1] - R[..., 1])  # deviations at the nodes (to rounding)
    e = np.abs(h - H)
    emax = np.maximum(e[:, :-1], e[:, 1:])
    # rounding of the chain's running sums, worst case: m additions of steps within L of the start, and
    # m of heading steps (a heading error η moves the end by at most L η)
    hmax = np.max(np.abs(h), axis=1)
    margin = 16 * eps * (m * L * (1.0 + hmax) + np.max(np.abs(p0), axis=1))
    piece = np.where(valid, np.maximum(d[:, :-1], d[:, 1:]) + ell * emax + 0.25 * ell**2 * cj, 0.0)
    bound = np.max(piece, axis=1) + margin
    heading = np.max(np.where(valid, emax + 0.5 * ell * cj, 0.0), axis=1) + 16 * eps * m * hmax
    return kap, ell, p, h, bound, heading


def _chains(key, a, b, L, p0, h0, p1, h1, k0, k1, tol):
    """Clothoid chains within ``tol`` for spans of one family (arrays over the spans): per span
    ``(kap, ell, p, h, bound, heading_bound)``, the count m the smallest found (at least 4)."""
    n = len(L)
    one = np.ones(n, int)
    tq = (np.arange(8)[:, None] + np.linspace(0.0, 1.0, 9)[None]).ravel() / 8
    M = np.max(np.abs(_exact_nodes(key, np.broadcast_to(tq, (n, tq.size)), a, b, L, p0, h0)[3]), axis=1)
    # start from a tenth of the count the crude estimate B ≈ L² ℓ² M / 16 asks for, then grow
    with np.errstate(divide="ignore", invalid="ignore"):
        m0 = np.ceil(0.1 * L * L * np.sqrt(M / (16.0 * tol)))
    m = np.maximum(4 * one, np.where(np.isfinite(m0), m0, 4)).astype(np.int64)
    out = [None] * n
    todo = np.arange(n)
    for _ in range(40):
        if np.any(m[todo] > 200_000):
            raise InputError(f"a span needs more than 200000 clothoids for tol = {tol:g} m: raise the tolerance")
        sel = todo
        kap, ell, p, h, bound, hb = _chain_batch(key, m[sel], a[sel], b[sel], L[sel], p0[sel], h0[sel], p1[sel],
                                                 h1[sel], k0[sel], k1[sel])
        ok = bound <= tol
        for r in np.flatnonzero(ok):
            i, mi = int(sel[r]), int(m[sel[r]])
            out[i] = (kap[r, :mi + 1], ell[r, :mi], p[r, :mi + 1], h[r, :mi + 1], float(bound[r]), float(hb[r]))
        todo = sel[~ok]
        if not len(todo):
            return out
        grow = np.ceil(m[todo] * np.sqrt(bound[~ok] / tol) * 1.05).astype(np.int64)
        m[todo] = np.maximum(m[todo] + 1, grow)
    raise InputError(f"no clothoid chain within tol = {tol:g} m found for a span: raise the tolerance")


def road_elements(sp, tol: float | None = None):
    """The OpenDRIVE elements of a spline and the chain records: ``(elements, chains)`` (see :func:`to_opendrive`)."""
    from symspiral.families import curvature_mask, get_family

    ta, tb = sp.span_thetas()
    jump = [i for i in range(1, sp.n_spans) if abs(float(tb[i - 1] - ta[i])) > 1e-12]
    if jump:  # (a structural corner where the heading does not jump, e.g. at the end of a line, is fine)
        raise InputError(f"OpenDRIVE reference lines are tangent-continuous: the spline's heading jumps at point(s) "
                         f"{', '.join(map(str, jump))}; split it there and write one road per piece")
    if tol is None:
        tol = 1e-6 * sp.length
    from symspiral.validate import real

    if not 0 < real(tol, "tol") < np.inf:
        raise InputError(f"tol must be a positive distance in metres, not {tol!r}")
    k0s, k1s = _knot_curvatures(sp)
    a_all, b_all = sp.span_end_values()
    clothoid = curvature_mask(sp.families)
    lines = set(int(i) for i in sp.lines)
    kind = np.full(sp.n_spans, "chain", dtype=object)
    for i in range(sp.n_spans):
        k0, k1 = float(k0s[i]), float(k1s[i])
        if i in lines or (k0 == 0.0 and k1 == 0.0 and (clothoid[i] or a_all[i] == b_all[i])):
            kind[i] = "line"
        elif k0 == k1:
            kind[i] = "arc"
        elif get_family(sp.families[i]).key == "clothoid":
            kind[i] = "spiral"
    chain = {}
    fams = np.asarray(sp.families, dtype=object)
    for key in dict.fromkeys(fams[kind == "chain"].tolist()):  # the chains of one family at once
        idx = np.flatnonzero((kind == "chain") & (fams == key))
        res = _chains(key, a_all[idx], b_all[idx], sp.ds[idx], sp.points[idx], ta[idx], sp.points[idx + 1],
                      tb[idx], k0s[idx], k1s[idx], tol)
        chain.update(zip(idx.tolist(), res))
    elements, chains = [], []
    for i in range(sp.n_spans):
        x0, y0 = float(sp.points[i, 0]), float(sp.points[i, 1])
        L, k0, k1 = float(sp.ds[i]), float(k0s[i]), float(k1s[i])
        if kind[i] == "line":
            elements.append(_Element("line", x0, y0, float(ta[i]), L, 0.0, 0.0, i))
        elif kind[i] in ("arc", "spiral"):
            elements.append(_Element(kind[i], x0, y0, float(ta[i]), L, k0, k1, i))
        else:
            kap, ell, p, h, bound, hb = chain[i]
            for j in range(len(ell)):
                elements.append(_Element("spiral", float(p[j, 0]), float(p[j, 1]), float(h[j]), float(ell[j]),
                                         float(kap[j]), float(kap[j + 1]), i))
            chains.append({"span": i, "family": get_family(sp.families[i]).name, "pieces": len(ell),
                           "bound": bound, "heading_bound": hb})
    return elements, chains, float(tol)


def _attr(v) -> str:
    return repr(float(v))


def _escape(s: str) -> str:
    return (s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;"))


def to_opendrive(sp, tol: float | None = None, *, name: str = "symspiral", road_id: str = "1"):
    """OpenDRIVE 1.6 text of a spline as the reference line of one road, and a :class:`RoadReport`.

    Parameters
    ----------
    sp : Spline
        Tangent-continuous (no corners); any families.
    tol : float, optional
        Largest deviation (metres) of the clothoid chains that replace non-clothoid spans; default
        ``1e-6 * sp.length``.  Clothoid, circular and straight spans are written exactly.
    name, road_id : str
        The road's ``name`` and ``id``.

    Returns
    -------
    text : str
    report : RoadReport

    Examples
    --------
    >>> import numpy as np, symspiral as ss
    >>> sp = ss.interpolate([[0, 0], [40, 10], [80, 0], [120, 15]], kind="clothoid")
    >>> text, rep = ss.export.to_opendrive(sp)
    >>> text.count("<spiral"), rep.length == sum(e["length"] for e in rep.elements)
    (3, True)
    """
    from symspiral.core.spline import Spline

    if not isinstance(sp, Spline):
        raise InputError(f"OpenDRIVE export writes a Spline (approximate other curves first); got {type(sp).__name__}")
    for what, v in (("name", name), ("road_id", road_id)):
        if not isinstance(v, str) or not re.fullmatch(r"[\w .:-]{1,64}", v):
            raise InputError(f"{what} must be 1–64 letters, digits, spaces or . : - _, not {v!r}")
    elements, chains, tol = road_elements(sp, tol)
    s = 0.0
    rows, recs = [], []
    for e in elements:
        if e.kind == "line":
            child = "<line/>"
        elif e.kind == "arc":
            child = f'<arc curvature="{_attr(e.k0)}"/>'
        else:
            child = f'<spiral curvStart="{_attr(e.k0)}" curvEnd="{_attr(e.k1)}"/>'
        rows.append(f'      <geometry s="{_attr(s)}" x="{_attr(e.x)}" y="{_attr(e.y)}" hdg="{_attr(e.hdg)}" '
                    f'length="{_attr(e.length)}">\n        {child}\n      </geometry>')
        recs.append({"kind": e.kind, "s": s, "x": e.x, "y": e.y, "hdg": e.hdg, "length": e.length,
                     "curvStart": e.k0, "curvEnd": e.k1, "span": e.span})
        s = s + e.length
    x0, y0, x1, y1 = sp.bounding_box()
    text = (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        "<OpenDRIVE>\n"
        f'  <header revMajor="1" revMinor="6" name="{_escape(name)}" version="1.00" north="{_attr(y1)}" '
        f'south="{_attr(y0)}" east="{_attr(x1)}" west="{_attr(x0)}" vendor="symspiral"/>\n'
        f'  <road name="{_escape(name)}" length="{_attr(s)}" id="{_escape(road_id)}" junction="-1">\n'
        "    <link/>\n"
        "    <planView>\n" + "\n".join(rows) + "\n    </planView>\n"
        "    <elevationProfile/>\n    <lateralProfile/>\n"
        '    <lanes>\n      <laneSection s="0.0">\n        <center>\n'
        '          <lane id="0" type="none" level="false"/>\n        </center>\n      </laneSection>\n    </lanes>\n'
        "  </road>\n</OpenDRIVE>\n"
    )
    mb = max((c["bound"] for c in chains), default=0.0)
    mh = max((c["heading_bound"] for c in chains), default=0.0)
    return text, RoadReport(tuple(recs), s, tol, tuple(chains), mb, mh)


# ------------------------------------------------------------------------------------ reading
@dataclass
class _Node:
    tag: str
    attrs: dict
    line: int
    children: list


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _parse_xml(text: str, name: str) -> _Node:
    """A small tree of the document with line numbers; no DTD, no entities (refused)."""
    parser = expat.ParserCreate(encoding="utf-8")
    root: list = []
    stack: list = []

    def refuse(what):
        def handler(*_):
            raise InputError(f"{name}: line {parser.CurrentLineNumber}: {what} is not allowed in an OpenDRIVE "
                             f"file read here (no DTDs or entities: remove it)")
        return handler

    parser.StartDoctypeDeclHandler = refuse("a <!DOCTYPE> declaration")
    parser.EntityDeclHandler = refuse("an entity declaration")
    parser.UnparsedEntityDeclHandler = refuse("an entity declaration")
    parser.ExternalEntityRefHandler = refuse("an external entity")
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)

    def start(tag, attrs):
        node = _Node(tag, dict(attrs), parser.CurrentLineNumber, [])
        (stack[-1].children if stack else root).append(node)
        stack.append(node)

    def end(tag):
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        parser.Parse(text.encode("utf-8"), True)
    except expat.ExpatError as exc:
        raise InputError(f"{name}: line {exc.lineno}, column {exc.offset + 1}: not well-formed XML "
                         f"({expat.ErrorString(exc.code)})") from None
    return root[0]


def _num(node: _Node, key: str, name: str) -> float:
    v = node.attrs.get(key)
    if v is None:
        raise InputError(f"{name}: line {node.line}: <{node.tag}> needs the attribute {key}")
    v = v.strip()
    if not _NUMBER.fullmatch(v) or not math.isfinite(float(v)):
        raise InputError(f"{name}: line {node.line}: <{node.tag} {key}=\"{v}\"> is not a finite number")
    return float(v)


def _plan_elements(road: _Node, name: str) -> list:
    views = [c for c in road.children if c.tag == "planView"]
    if not views:
        raise InputError(f"{name}: line {road.line}: road {road.attrs.get('id', '?')!r} has no <planView>")
    geoms = [c for c in views[0].children if c.tag == "geometry"]
    if not geoms:
        raise InputError(f"{name}: line {views[0].line}: the <planView> holds no <geometry>")
    out = []
    for g in geoms:
        s = _num(g, "s", name)
        x, y, hdg, L = (_num(g, k, name) for k in ("x", "y", "hdg", "length"))
        if s < 0:
            raise InputError(f"{name}: line {g.line}: <geometry s=\"{g.attrs['s']}\"> is negative")
        if L < 0:
            raise InputError(f"{name}: line {g.line}: <geometry length=\"{g.attrs['length']}\"> is negative: "
                             f"lengths run forward along the road")
        if L == 0:
            raise InputError(f"{name}: line {g.line}: <geometry> of zero length: remove the element")
        kids = [c for c in g.children if c.tag in ("line", "arc", "spiral", "poly3", "paramPoly3")]
        if len(kids) != 1:
            raise InputError(f"{name}: line {g.line}: a <geometry> needs exactly one of <line>, <arc>, <spiral>, "
                             f"found {len(kids)}")
        k = kids[0]
        if k.tag in ("poly3", "paramPoly3"):
            raise InputError(f"{name}: line {k.line}: <{k.tag}> (cubic polynomial geometry) cannot be read as a "
                             f"spiral spline: only <line>, <arc> and <spiral> elements are read exactly; convert "
                             f"the road's reference line to those first")
        if k.tag == "line":
            k0 = k1 = 0.0
        elif k.tag == "arc":
            k0 = k1 = _num(k, "curvature", name)
        else:
            k0, k1 = _num(k, "curvStart", name), _num(k, "curvEnd", name)
        out.append((g.line, k.tag, x, y, hdg, L, k0, k1))
    return out


def _spline_of(elems: list, name: str, gap_tol: float, angle_tol: float):
    from symspiral.core.spline import FORMAT, Spline

    n = len(elems)
    x = np.array([e[2] for e in elems])
    y = np.array([e[3] for e in elems])
    hdg = np.array([e[4] for e in elems])
    L = np.array([e[5] for e in elems])
    k0 = np.array([e[6] for e in elems])
    k1 = np.array([e[7] for e in elems])
    dx, dy, dh = _clothoid_ends(k0, k1, L)
    c, s = np.cos(hdg), np.sin(hdg)
    ex, ey, eh = x + c * dx - s * dy, y + s * dx + c * dy, hdg + dh  # each element's end
    points = [[x[0], y[0]]]
    mult, kappa, theta, tmult = [1], [k0[0]], [hdg[0]], [1]
    turn = 0.0  # unwrapping offset, a multiple of 2π
    for j in range(1, n):
        gap = math.hypot(ex[j - 1] - x[j], ey[j - 1] - y[j])
        if gap > gap_tol:
            raise InputError(f"{name}: line {elems[j][0]}: this <geometry> starts {gap:.3g} m from where the one on "
                             f"line {elems[j - 1][0]} ends (allowed: {gap_tol:g} m): the reference line must be "
                             f"connected")
        points.append([x[j], y[j]])
        h_in = eh[j - 1] + turn
        h_out = hdg[j] + turn
        wrap = 2 * math.pi * round((h_in - h_out) / (2 * math.pi))
        turn += wrap
        h_out += wrap
        corner = abs(h_out - h_in) > angle_tol
        if corner or k1[j - 1] != k0[j]:
            mult.append(2)
            kappa += [k1[j - 1], k0[j]]
        else:
            mult.append(1)
            kappa.append(k0[j])
        if corner:
            tmult.append(2)
            theta += [h_in, h_out]
        else:
            tmult.append(1)
            theta.append(h_out)
    points.append([ex[-1], ey[-1]])
    mult.append(1)
    kappa.append(k1[-1])
    theta.append(eh[-1] + turn)
    tmult.append(1)
    d = {
        "format": FORMAT, "points": points, "multiplicity": mult,
        "rho": [None if k == 0 else 1.0 / k for k in kappa], "kappa": [float(k) for k in kappa],
        "ds": L.tolist(), "theta": [float(t) for t in theta],
        "segments": [{"family": "clothoid"}] * n,
        "lines": [j for j, e in enumerate(elems) if e[1] == "line"],
    }
    if 2 in tmult:
        d["tangent_multiplicity"] = tmult
    return Spline.from_dict(d)


def read_opendrive(path: str | os.PathLike, *, gap_tol: float = 1e-6, angle_tol: float = 1e-9) -> dict:
    """Each road's reference line (``planView``) of an OpenDRIVE file as a clothoid-family Spline.

    Parameters
    ----------
    path : str or path-like
    gap_tol : float
        Largest gap (metres) allowed between one element's end and the next one's start.
    angle_tol : float
        Heading differences at a join up to this (radians) are a smooth join; larger ones a corner.

    Returns
    -------
    dict
        ``{road id: Spline}`` in file order.

    Raises
    ------
    InputError
        Not XML, a DTD or entity, no road or no ``planView``, a negative or zero length, a missing or
        non-numeric attribute, ``<poly3>``/``<paramPoly3>`` geometry, or a gap — each naming the line.
    """
    from symspiral.io import read_text

    name = os.fspath(path)
    root = _parse_xml(read_text(name), name)
    if root.tag != "OpenDRIVE":
        raise InputError(f"{name}: line {root.line}: the root element is <{root.tag}>, not <OpenDRIVE>")
    roads = [c for c in root.children if c.tag == "road"]
    if not roads:
        raise InputError(f"{name}: line {root.line}: the file holds no <road>")
    out = {}
    for r in roads:
        rid = r.attrs.get("id", str(len(out)))
        if rid in out:
            raise InputError(f"{name}: line {r.line}: a second road with id {rid!r}")
        out[rid] = _spline_of(_plan_elements(r, name), name, gap_tol, angle_tol)
    return out
