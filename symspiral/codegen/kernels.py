"""Per-family kernels generated from :func:`symspiral.symbolic.derive` (cached per process).

:func:`family_kernels` derives a family's span and curve expressions (:func:`~symspiral.codegen.outputs.span_outputs`),
generates their bundles for a back end (:func:`~symspiral.codegen.bundle.make_bundle`; with the C back
end, the compiled weighted sums of quadrature families too) and wraps them in a
:class:`~symspiral.codegen.evaluation.FamilyKernels`, whose module describes the quadrature; families
with a quadrature heading get :class:`~symspiral.codegen.nested.NestedKernels`.  The package's own
compiled kernels are found from a warm cache without sympy (:mod:`symspiral.codegen.store`).
"""

from __future__ import annotations

import functools

from ..families import Family, get_family
from .evaluation import MAX_PANELS, NODE_BUDGET, FamilyKernels, gauss_nodes, panel_cap_policy
from .outputs import flatten_outputs, kernel_name, span_outputs

__all__ = ["FamilyKernels", "family_kernels", "kernel_groups", "gauss_nodes", "span_outputs", "MAX_PANELS",
           "NODE_BUDGET", "panel_cap_policy"]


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
    if fam.span_values is not None:  # a member: its declaration's kernels, its span values as their default
        base = fam.base
        try:
            reg = get_family(base.key)
        except Exception:  # noqa: BLE001  (an unregistered declaration: keyed by the object itself)
            reg = None
        base = reg if reg == base else base
        return _family_kernels(base.key if _registered(base) else base, backend).bind(fam)
    return _family_kernels(fam.key if _registered(fam) else fam, backend)


def kernel_groups(families, backend: str = "auto"):
    """The spans of a spline grouped by the kernels that evaluate them.

    Members of a family with span parameters (:attr:`~symspiral.families.base.Family.span_params`)
    share their declaration's kernels, so a spline of n such spans is one group, not n.

    Parameters
    ----------
    families : sequence of str
        One family key per span.

    Returns
    -------
    groups : list of (FamilyKernels, ndarray or None)
        Per group its kernels and, for a family with span parameters, their values per span, shape
        (k, n) (meaningful on the group's spans only).
    group : ndarray (n,) of int
        The group of each span.
    """
    fams = tuple(families)
    return _kernel_groups(fams, backend)


@functools.lru_cache(maxsize=32)
def _kernel_groups(fams: tuple, backend: str):
    import numpy as np

    keys, inv = np.unique(np.asarray(fams, dtype=object).astype(str), return_inverse=True)
    where: dict = {}
    gid = np.empty(len(keys), int)
    rows: list = []
    keys_l = keys.tolist()
    slow = _members_by_table(keys_l, backend, where, gid, rows)
    for k in slow:  # the other distinct keys (a registry look-up each)
        key = keys_l[k]
        fam = get_family(key)
        gk = fam.kernel_key if fam.span_values is not None else key
        if gk not in where:
            where[gk] = len(rows)
            rows.append([family_kernels(fam, backend), {}])  # a member's: its declaration's, values passed
        g = where[gk]
        gid[k] = g
        if fam.span_values is not None:
            rows[g][1][k] = fam.span_values
    groups = []
    for kern, vals in rows:
        if not vals:
            groups.append((kern, None))
            continue
        if isinstance(vals, tuple):  # (columns, values (k, m)) from _members_by_table
            cols, v = vals
            table = np.full((v.shape[0], len(keys)), np.nan)
            table[:, cols] = v
        else:
            table = np.full((len(next(iter(vals.values()))), len(keys)), np.nan)
            cols = np.fromiter(vals, int, len(vals))
            table[:, cols] = np.array(list(vals.values()), float).T
        table = table[:, inv]
        table.flags.writeable = False
        groups.append((kern, table))
    group = gid[inv].reshape(-1)
    group.flags.writeable = False
    return groups, group


def _members_by_table(keys: list, backend: str, where: dict, gid, rows: list) -> list:
    """Group the members ``"name:v1,..."`` of each family with span parameters in one parse of their values
    (a Spiro spline's cubic spans are one member each: no registry look-up per span); fills ``where``,
    ``gid``, ``rows`` for them and returns the indices of the other keys, left to the registry."""
    import numpy as np

    parts = [k.partition(":") for k in keys]
    by_base: dict = {}
    for k, (base, colon, _) in enumerate(parts):
        if colon:
            by_base.setdefault(base, []).append(k)
    slow = set(range(len(keys)))
    for base, ks in by_base.items():
        try:
            decl = get_family(base)
        except Exception:  # noqa: BLE001  (not a registered declaration, e.g. "lac:2": the registry's path)
            continue
        if not decl.span_params or decl.span_values is not None or len(ks) < 2:
            continue
        m = len(decl.span_params)
        try:
            v = np.array(",".join(parts[k][2] for k in ks).split(","), float)
        except ValueError:
            continue  # the registry names the bad key
        if v.size != m * len(ks) or not np.all(np.isfinite(v)):
            continue
        first = get_family(keys[ks[0]])  # checks the member as the registry does
        gk = first.kernel_key
        if gk in where:
            continue
        where[gk] = len(rows)
        cols = np.asarray(ks)
        rows.append([family_kernels(first, backend), (cols, v.reshape(len(ks), m).T)])
        gid[cols] = where[gk]
        slow.difference_update(ks)
    return sorted(slow)


def _registered(fam: Family) -> bool:
    try:
        return get_family(fam.key) is fam
    except Exception:  # noqa: BLE001  (an unregistered user family: keyed by the object itself)
        return False


def _store_name(fam: Family) -> str | None:
    """The store's name of a family's compiled kernels: the key for the package's own registered
    families (the store's fingerprint covers their sources), else the key with the declaration's
    fingerprint (:func:`~symspiral.codegen.whole_solve.declaration_fingerprint`; a variant under a
    registered family's key, e.g. ``clothoid.QUADRATURE``, has its own), or None when it has none."""
    from . import store

    decl = fam.radius or fam.curvature
    if _registered(fam) and store.package_declared(decl) and (fam.heading is None or
                                                               store.package_declared(fam.heading)):
        return f"family {fam.key}"
    from .whole_solve import declaration_fingerprint

    fp = declaration_fingerprint(fam)
    return None if fp is None else f"family {fam.key} {fp}"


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
                quad = None
                if man["method"] != "closed":
                    from .cload import load_c_quadrature

                    q = man["quad"]
                    quad = load_c_quadrature(q["path"], q["name"], q["args"], q["outputs"])
                return FamilyKernels(family=fam, method=man["method"], backend="c", _span=span, _curve=curve,
                                     _quad=quad, n_span=len(fam.span_params))
            except (OSError, KeyError, TypeError, AttributeError):
                pass  # a manifest that does not load: derive again
    from ..symbolic import derive
    from .bundle import make_bundle

    d = derive(fam)
    if d.method == "quadrature-heading":  # the heading is an integral too: nested quadrature
        from .nested import nested_kernels

        return nested_kernels(fam, d, backend)
    S = d.symbols
    cargs = (S["t"], S["a"], S["b"], S["L"]) + tuple(S.get("span", ()))
    sargs, souts = span_outputs(d)
    span = make_bundle(sargs, souts, backend, name=kernel_name(fam.key, "span"))
    if d.method == "closed":
        couts = {"x": d.chord[0], "y": d.chord[1], "heading": d.heading, "radius": d.radius, "curvature": d.curvature}
    else:
        couts = {"heading": d.heading, "radius": d.radius, "curvature": d.curvature}
    curve = make_bundle(cargs, couts, backend, name=kernel_name(fam.key, "curve"))
    quad = None
    if d.method == "quadrature" and getattr(span, "backend", "") == "c":
        quad = _quadrature_bundle(d, kernel_name(fam.key, "quad"))
    if name is not None and span.backend == "c" and curve.backend == "c" and (d.method == "closed" or quad is not None):
        from . import store

        def entry(b, nm):
            return {"path": b.library, "name": nm, "args": list(b.args),
                    "outputs": {k: list(v) for k, v in b.outputs.items()}}

        man = {"method": d.method, "span": entry(span, _c_ident(kernel_name(fam.key, "span"))),
               "curve": entry(curve, _c_ident(kernel_name(fam.key, "curve")))}
        libs = [span.library, curve.library]
        if quad is not None:
            man["quad"] = entry(quad, _c_ident(kernel_name(fam.key, "quad")))
            libs.append(quad.library)
        store.record(name, man, libs)
    return FamilyKernels(family=fam, method=d.method, backend=span.backend, _span=span, _curve=curve, _quad=quad,
                         n_span=len(fam.span_params))


def _c_ident(name: str) -> str:
    from ..numeric.cbuild import _ident

    return _ident(name)


def _quadrature_bundle(d, name):
    """C weighted sums of u·g(s·u) and u·∂g/∂(a, b, L)(s·u) over nodes s (the chord over [0, u])."""
    import sympy as sp

    from .c_backend import CompilerNotFound, make_c_quadrature

    S = d.symbols
    s_, u_ = sp.Symbol("s_node", positive=True), sp.Symbol("u_frac", positive=True)
    _, outs = span_outputs(d)
    sub = {S["t"]: s_ * u_}
    flat, shapes = flatten_outputs({"g": u_ * outs["g"].subs(sub), "dg": u_ * outs["dg"].subs(sub)})
    try:
        return make_c_quadrature((s_, u_, S["a"], S["b"], S["L"]) + tuple(S.get("span", ())), flat, shapes, name=name)
    except CompilerNotFound:
        return None
