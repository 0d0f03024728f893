"""The browser editors: kernel CPU time per edit (what crosses the kernel while dragging), interleaved,
medians of ``--repeats``, ``time.process_time``; with ``--browser`` also the drag frame rate, the time
from mouse-up to the final curve and the JS heap growth measured in Chromium (tests/test_editors_browser.py,
whose timings are read back from its artifacts folder): with playwright's mouse (its own event rate bounds
the frames) and with a 60 Hz mouse in the page, and edits in flight 1–4 side by side.

Usage: python benchmarks/bench_editors.py [--repeats 21] [--browser] [--out DIR]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def kernel_times(repeats):
    from symspiral.editors.widgets import PHCubicWidget, PHQuinticWidget, SplineWidget

    ph = PHCubicWidget()
    a = np.linspace(0, 3, 50)
    big = SplineWidget(np.c_[4 * a, np.sin(a) + 0.15 * a ** 2])
    fig3 = SplineWidget([[7.52, 1.37], [5.66, 2.83], [2.74, 3.76], [-0.7, 3.98], [-4.0, 3.46], [-6.55, 2.29],
                         [-7.88, 0.69], [-7.73, -1.04]])
    pq = PHQuinticWidget()
    rho3 = float(fig3.spline.rho[3])
    edits = {
        "PH cubic: move V (PH construction, LCG, comb, offset)":
            lambda k: ph.set_points(V=(0.4, -0.5 - 0.01 * (k % 2))),
        "spline, 50 points: a drag's move (interpolate kind='auto', light scene)":
            lambda k: big.drag_point(25, np.array(big.points[25]) + (0.01 if k % 2 else -0.01), "move"),
        "spline, 50 points: mouse-up (interpolate kind='auto', full scene)":
            lambda k: big.drag_point(25, np.array(big.points[25]) + (0.01 if k % 2 else -0.01), "end"),
        "spline, Fig. 3: radius-graph knot (with_radius, ends held)":
            lambda k: fig3.drag_radius(3, rho3 * (1.02 if k % 2 else 1.0)),
        "PH quintic: move a handle (four interpolants, best, LCG)":
            lambda k: pq.set_handles(H0=(0.2, 0.2 + 0.01 * (k % 2))),
        "PH quintic: mouse-up (certificate of monotone curvature)":
            lambda k: setattr(pq, "released", pq.released + 1),
    }
    for f in edits.values():  # warm up
        f(0)
        f(1)
    out = {name: [] for name in edits}
    for k in range(repeats):  # interleaved
        for name, f in edits.items():
            t0 = time.process_time()
            f(k)
            out[name].append(time.process_time() - t0)
    return {name: statistics.median(v) for name, v in out.items()}


def browser_times():
    art = Path(tempfile.mkdtemp(prefix="symspiral-editors-"))
    env = dict(os.environ, SYMSPIRAL_ARTIFACTS=str(art), PYTHONPATH=str(ROOT), SYMSPIRAL_EDITOR_DEPTH_REPEATS="2")
    subprocess.run([sys.executable, "-m", "pytest", "-q", "-n", "0", "-p", "no:cacheprovider",
                    str(ROOT / "tests" / "test_editors_browser.py"), "-k", "rate"], env=env, check=False)
    f = art / "editor_timings.json"
    return json.loads(f.read_text()) if f.exists() else None


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=21)
    ap.add_argument("--browser", action="store_true")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results"))
    a = ap.parse_args()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines = [f"# Editors: kernel CPU per edit (median of {a.repeats}, time.process_time)", "",
             f"{os.cpu_count()} CPUs, load average {load:.1f} when run (the browser figures are wall clock and "
             "share the CPUs with Chromium, the Jupyter server and the kernel)", "",
             "| edit | CPU ms |", "| --- | --- |"]
    for name, t in kernel_times(a.repeats).items():
        lines.append(f"| {name} | {1e3 * t:.2f} |")
        print(lines[-1], flush=True)
    if a.browser:
        b = browser_times()
        lines += ["", "## In Chromium (JupyterLab, headless; wall clock)", ""]
        if b is None:
            lines.append("not measured (Chromium, playwright or JupyterLab missing)")
        else:
            lines += ["| measure | value |", "| --- | --- |"] + [f"| {k} | {v:.3g} |" for k, v in b.items()]
            lines += ["", "fps: scene redraws while the mouse is down per second; mouse_up_to_final: from pointer-up to the "
                      "redraw of the mouse-up edit's answer.  The 60 Hz mouse dispatches pointer events in the page every "
                      "16 ms; playwright's mouse waits for the page after each move, so its own rate (moves_per_s) bounds "
                      "its frames.  cpu_ms_per_edit_*: CPU of the kernel process and of the Jupyter server "
                      "(/proc), and the page's main-thread task time (Chromium's TaskDuration, wall clock of its "
                      "tasks: under load it includes time the thread waited for a CPU), per edit of the 60 Hz drag.  "
                      "in_flight_N: the same drag with N edits allowed in the kernel at once, interleaved (2 is the "
                      "default)."]
        print("\n".join(lines[-len(b) - 2 if b else -1:]))
    Path(a.out).mkdir(parents=True, exist_ok=True)
    (Path(a.out) / "editors.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
