"""CPU time (``time.process_time``) of ``fit`` on the same points near the origin and moved by 1e6, interleaved.

The points are rounded to the grid that the move keeps (``(q + 1e6) - 1e6``), so both fits see the same
numbers up to the exact offset; the best of 3 runs each, alternating which goes first.  Cases from
``sweep_fit_probe.py`` (its ``--case`` arguments).  Run with ``PYTHONPATH`` set to the checkout to measure:

    python benchmarks/bench_fit_offset.py
"""
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
warnings.simplefilter("ignore")
import sweep_fit_probe as P  # noqa: E402
import symspiral as ss  # noqa: E402

print(ss.__file__)
CASES = ["involute:auto:150:0.0001:0.0:False:1.0:0.0:928548624",
         "hypotrochoid:lac:2:150:0.01:0.0:False:1.0:0.0:404949807",
         "parabola:lac:0.5:150:1e-05:0.0:True:1.0:0.0:109768137",
         "lame-3:auto:600:0.001:0.0:True:1.0:0.0:730555604",
         "trochoid:auto:2000:0.001:0.0:True:1.0:0.0:486009045",
         "cardioid:clothoid:600:0.001:0.0:True:1.0:0.0:651370204"]
tot = {0: 0.0, 1: 0.0}
for c in CASES:
    name, kind, m, tr, nz, un, sc, off, seed = P.parse_case(c)
    q, closed, _ = P.sample(name, m, un, np.random.default_rng(seed))
    q = q - np.round(q.min(0) / 2 + q.max(0) / 2)
    q = (q + 1e6) - 1e6
    far = q + 1e6
    assert np.array_equal(far - 1e6, q)
    tol = tr * float(np.hypot(*np.ptp(q, axis=0)))
    t = {0: [], 1: []}; sp = {}
    for rep in range(3):
        for j, pts in ((0, q), (1, far)) if rep % 2 == 0 else ((1, far), (0, q)):
            t0 = time.process_time(); r = ss.fit(pts, tol, kind=kind, closed=closed); t[j].append(time.process_time() - t0)
            sp[j] = r.n_spans
    a, b = min(t[0]), min(t[1]); tot[0] += a; tot[1] += b
    print(f"{c:60s} spans {sp[0]}/{sp[1]}  near {a:.3f} far {b:.3f} far/near {b / a:.2f}")
print(f"sum near {tot[0]:.2f} far {tot[1]:.2f} ratio {tot[1] / tot[0]:.2f}")
