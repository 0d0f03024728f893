"""Loading compiled kernels (no sympy): the :class:`CKernelBundle` interface over a cached shared library.

:mod:`symspiral.codegen.c_backend` generates and compiles; this module only loads, so a solve from
a warm cache needs neither sympy nor the generator.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["CKernelBundle", "CQuadratureBundle", "load_c_bundle", "load_c_quadrature"]


@dataclass(frozen=True)
class CKernelBundle:
    """A compiled kernel with the :class:`~symspiral.codegen.bundle.KernelBundle` interface.

    Calling it with arrays broadcastable to a common shape of at most two dimensions returns
    ``{name: array of shape outputs[name] + broadcast shape}`` (views into one output block).
    """

    args: tuple
    outputs: dict
    backend: str
    library: str
    _func: object = field(repr=False)
    _sizes: tuple = field(repr=False)

    @property
    def source(self) -> str:
        """The generated C source (kept beside the cached library)."""
        p = Path(self.library).with_suffix(".c")
        return p.read_text() if p.exists() else ""

    def __call__(self, *values):
        arrs = [v if type(v) is np.ndarray and v.dtype == np.float64 else np.asarray(v, dtype=np.float64)
                for v in values]
        shapes = [a.shape for a in arrs]
        bshape = shapes[0] if all(sh == shapes[0] for sh in shapes) else np.broadcast_shapes(*shapes)
        if len(bshape) > 2:
            raise ValueError(f"C kernels take at most 2-D broadcasting, got shape {bshape}")
        rows, cols = (1,) * (2 - len(bshape)) + tuple(bshape)
        out = np.empty((self._sizes[-1], rows, cols))
        meta = [rows, cols]
        for a in arrs:
            # element strides of a on the 2-D grid; a broadcast (length-1 or missing) axis has stride 0
            if a.ndim == 2:
                sr = a.strides[0] // 8 if a.shape[0] != 1 else 0
                sc = a.strides[1] // 8 if a.shape[1] != 1 else 0
            elif a.ndim == 1:
                sr, sc = 0, (a.strides[0] // 8 if a.shape[0] != 1 else 0)
            else:
                sr = sc = 0
            if not a.flags.aligned:
                raise ValueError("C kernels need arrays aligned to 8-byte elements")
            meta += [a.ctypes.data, sr, sc]
        packed = np.array(meta, dtype=np.int64)  # kept alive across the call
        self._func(packed.ctypes.data, out.ctypes.data)
        res, k = {}, 0
        for (name, shape), size in zip(self.outputs.items(), self._sizes[:-1]):
            res[name] = out[k : k + size].reshape(shape + bshape)
            k += size
        return res


    def stacked(self, X: np.ndarray) -> dict:
        """Evaluate on a C-contiguous ``(n_args, m)`` array of argument rows (one pointer, no broadcasting)."""
        nargs, m = X.shape
        base = X.ctypes.data
        meta = np.empty(2 + 3 * nargs, dtype=np.int64)
        meta[0], meta[1] = 1, m
        meta[2::3] = base + 8 * m * np.arange(nargs)
        meta[3::3] = 0
        meta[4::3] = 1
        out = np.empty((self._sizes[-1], m))
        self._func(meta.ctypes.data, out.ctypes.data)
        res, k = {}, 0
        for (name, shape), size in zip(self.outputs.items(), self._sizes[:-1]):
            res[name] = out[k : k + size].reshape(shape + (m,))
            k += size
        return res


_LOADED: dict = {}


def load_c_bundle(path, name: str, args: tuple, shapes: dict) -> CKernelBundle:
    """Load the kernel ``name`` (its ``_packed`` entry point) from the shared library at ``path``."""
    path = str(path)
    lib = _LOADED.get(path)
    if lib is None:
        lib = _LOADED[path] = ctypes.CDLL(path)
    func = getattr(lib, name + "_packed")
    func.restype = None
    func.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    sizes = [int(np.prod(s, dtype=int)) for s in shapes.values()]
    return CKernelBundle(args=tuple(args), outputs={k: tuple(v) for k, v in shapes.items()}, backend="c",
                         library=path, _func=func, _sizes=tuple(sizes) + (sum(sizes),))


@dataclass(frozen=True)
class CQuadratureBundle:
    """A compiled weighted sum: ``(nodes (q,), weights (q,), *span_args (m,)) -> {name: shape + (m,)}``.

    The first argument of the expressions runs over the nodes (row stride 1), the others over the
    spans (column stride 1); each output is Σ_i w_i · expr(node_i, span_j)."""

    args: tuple
    outputs: dict
    library: str
    _func: object = field(repr=False)
    _sizes: tuple = field(repr=False)

    def __call__(self, nodes, weights, *values):
        nodes = np.ascontiguousarray(nodes, dtype=np.float64)
        weights = np.ascontiguousarray(weights, dtype=np.float64)
        arrs = [np.ascontiguousarray(v, dtype=np.float64) for v in values]
        m = arrs[0].shape[0] if arrs else 1
        meta = [len(nodes), m, nodes.ctypes.data, 1, 0]
        for a in arrs:
            meta += [a.ctypes.data, 0, 1 if a.shape and a.shape[0] != 1 else 0]
        packed = np.array(meta, dtype=np.int64)
        out = np.empty((self._sizes[-1], m))
        self._func(packed.ctypes.data, weights.ctypes.data, out.ctypes.data)
        res, k = {}, 0
        for (name, shape), size in zip(self.outputs.items(), self._sizes[:-1]):
            res[name] = out[k : k + size].reshape(shape + (m,))
            k += size
        return res


def load_c_quadrature(path, name: str, args: tuple, shapes: dict) -> CQuadratureBundle:
    """Load the weighted-sum kernel ``name`` (its ``_packed`` entry point) from the library at ``path``."""
    path = str(path)
    lib = _LOADED.get(path)
    if lib is None:
        lib = _LOADED[path] = ctypes.CDLL(path)
    func = getattr(lib, name + "_packed")
    func.restype = None
    func.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    sizes = [int(np.prod(s, dtype=int)) for s in shapes.values()]
    return CQuadratureBundle(args=tuple(args), outputs={k: tuple(v) for k, v in shapes.items()}, library=path,
                             _func=func, _sizes=tuple(sizes) + (sum(sizes),))
