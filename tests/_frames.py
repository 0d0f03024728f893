"""The solve frames of a stack of point sets in numpy: the oracle of the compiled batch's own framing.

:func:`symspiral.codegen.whole_solve.solve_stack` frames each set in C as
:meth:`Frame.of <symspiral.core.problem.Frame.of>` frames one set; the tests (and ``benchmarks/bench_batch.py``)
frame the same stacks here, with the same floating-point operations, and compare to the bit.
"""

from __future__ import annotations

import numpy as np


def frames_stacked(P: np.ndarray):
    """:meth:`Frame.of <symspiral.core.problem.Frame.of>` of every set of a stack (G, n, 2) at once, the same
    floating-point operations: centres (G, 2), scales (G,), and which sets have a finite, positive extent.

    Each set's least and greatest coordinates by one elementwise ``minimum`` and ``maximum`` per point over
    the stack (n calls on G x 2 arrays, about 5x faster than reducing the short middle axis); both are exact
    and carry a NaN through as ``min`` does, and where a signed zero decides a tie the centre (replaced by 0
    where finite) and the extent (0 either way) are the same."""
    lo = P[:, 0].copy()
    hi = lo.copy()
    for k in range(1, P.shape[1]):
        np.minimum(lo, P[:, k], out=lo)
        np.maximum(hi, P[:, k], out=hi)
    return frames_of_bounds(lo, hi)


def frames_of_bounds(lo: np.ndarray, hi: np.ndarray):
    """:func:`frames_stacked` from each set's least and greatest coordinates (G, 2)."""
    with np.errstate(all="ignore"):
        centre = lo / 2 + hi / 2
        half = hi / 2 - lo / 2
        extent = np.where(half[:, 0] >= half[:, 1], half[:, 0], half[:, 1])  # max() of two floats, as Frame.of
        scale = np.ldexp(1.0, np.frexp(extent)[1] + 1)
        good = np.isfinite(centre).all(axis=1) & ((hi - lo).max(axis=1) > 0)
    centre = np.where(np.isfinite(centre), 0.0, centre)  # no shift, as Frame.of (its comment says why)
    return centre, scale, good
