"""What a generated kernel computes: the flat output entries of named expressions, a derivation's
span-kernel outputs, the generated functions' names.  Shared by the back ends and the kernel
builders (:mod:`symspiral.codegen.kernels`, :mod:`~symspiral.codegen.nested`,
:mod:`~symspiral.codegen.c_backend`, :mod:`~symspiral.codegen.whole_solve`)."""

from __future__ import annotations

__all__ = ["flatten_outputs", "span_outputs", "kernel_name"]


def flatten_outputs(outputs: dict) -> tuple[list, dict]:
    """Flat list of output entries (row-major) and each output's shape per point.

    ``DiracDelta`` terms are dropped: sign(a) of mirrored (positive-only) families is locally
    constant on valid spans (a ≠ 0), so its derivative vanishes there.
    """
    import sympy as sp  # at call time: the kernels load from a warm cache without sympy

    flat, shapes = [], {}
    for name, expr in outputs.items():
        if isinstance(expr, sp.MatrixBase):
            shapes[name] = (expr.shape[0],) if expr.shape[1] == 1 else tuple(expr.shape)
            flat.extend(list(expr))
        else:
            shapes[name] = ()
            flat.append(sp.sympify(expr))
    flat = [e.replace(sp.DiracDelta, lambda *args: sp.Integer(0)) for e in flat]
    return flat, shapes


def span_outputs(d) -> tuple[tuple, dict]:
    """Arguments and named outputs of a derivation's span kernel.

    Closed form: ``(a, b, L, theta_a, theta_b, dx, dy) -> residual (3,), jacobian (3, 5)``.
    Quadrature: ``(t, a, b, L) -> g (2,), dg (2, 3), phi, dphi (3,)``: the integrand L (cos θ, sin θ),
    its derivatives with respect to (a, b, L), the heading θ(t) − θ_a and its derivatives.
    Quadrature heading: ``(t, a, b) -> k, dk (2,)``: the curvature and its (a, b)-derivatives.
    A family's span parameters follow as further arguments (closed form and quadrature).
    """
    import sympy as sp

    S = d.symbols
    P = tuple(S.get("span", ()))  # a family's span parameters: further arguments of every kernel
    if d.method == "closed":
        return tuple(d.args), {"residual": d.residuals, "jacobian": d.jacobian}  # (d.args ends with P)
    if d.method == "quadrature-heading":  # the heading is an integral too: κ and ∂κ/∂(a, b) (codegen.nested)
        k = sp.Matrix([d.curvature])
        dk = k.jacobian(sp.Matrix([S["a"], S["b"]])).T.replace(sp.DiracDelta, lambda *args: sp.Integer(0))
        return (S["t"], S["a"], S["b"]), {"k": d.curvature, "dk": dk}
    abL = sp.Matrix([S["a"], S["b"], S["L"]])
    g = d.integrand
    return (S["t"], S["a"], S["b"], S["L"]) + P, {
        "g": g, "dg": g.jacobian(abL), "phi": d.heading, "dphi": sp.Matrix([d.heading]).jacobian(abL).T,
    }


def kernel_name(key: str, what: str) -> str:
    """The generated function's name for a family ``key`` and kernel ``what`` (``"span"``, ``"curve"``, ...)."""
    return "symspiral_" + "".join(ch if ch.isalnum() else "_" for ch in key) + "_" + what
