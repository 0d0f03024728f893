"""``interpolate_many`` over many ten-point splines against a Python loop of ``interpolate``; 1 thread against 2.

Medians over interleaved repetitions; each repetition times, in this order: the batch (serial), the loop (on
a subset, scaled to the whole), ``compiled_solve_many`` and the compiled call alone (the floors the batch can
reach), all in CPU time (``time.process_time``); then ``executor="threads"`` with 1 and with 2 workers, and the
compiled call alone on 1 and on 2 threads (the sets halved), in wall time (``time.perf_counter``) and CPU time.
A 2-thread speed-up is the ratio of wall times: it needs the second core free, so the load average is written
with the results.  Also counts the Python function calls of one batch (cProfile), per spline.  Writes
``benchmarks/results/batch.md`` (or ``--out``).

    python benchmarks/bench_batch.py [--count 10000] [--loop 1000] [--reps 5] [--out FILE] [--against DIR]

``--against DIR`` also times another checkout (its symspiral package in DIR) side by side: two processes, one
per checkout, each building the same sets, take turns repetition by repetition (``interpolate_many`` and the
compiled call alone, CPU time), so that both see the same load.
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import os
import pstats
import statistics
import sys
import tempfile
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
# --root DIR: time the symspiral of another checkout (the side-by-side servers of --against)
ROOT = sys.argv[sys.argv.index("--root") + 1] if "--root" in sys.argv[:-1] else str(HERE.parent)
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))  # the frames oracle of the tests
sys.path.insert(0, ROOT)

import symspiral as ss  # noqa: E402
from symspiral.codegen.whole_solve import (_encode, _module_or_reason, compiled_available,  # noqa: E402
                                           compiled_solve_many, solve_packed)
from _frames import frames_stacked  # noqa: E402  (tests/_frames.py: the numpy frames of a stack)
from suite import load_average, machine_line  # noqa: E402


def spiral(n, b, turns):
    a = np.linspace(0.0, turns * 2 * np.pi, n)
    return np.c_[np.cos(a), np.sin(a)] * np.exp(b * a)[:, None]


def cpu(f) -> float:
    t = time.process_time()
    r = f()
    dt = time.process_time() - t
    del r
    return dt


def faults(f) -> int:
    """The minor page faults of ``f()`` (fresh pages of memory touched; counts that do not depend on the load)."""
    import resource

    k = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    r = f()
    k = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - k
    del r
    return k


def wall_cpu(f) -> tuple:
    w, c = time.perf_counter(), time.process_time()
    r = f()
    out = time.perf_counter() - w, time.process_time() - c
    del r
    return out


def per_thread(f, parts, pool) -> tuple:
    """``f(part)`` for each part on its own thread of ``pool`` at once: (wall time, each thread's CPU time)."""
    def job(part):
        t = time.thread_time()
        f(part)
        return time.thread_time() - t

    w = time.perf_counter()
    cpus = list(pool.map(job, parts))
    return time.perf_counter() - w, cpus


# A busy loop (an integer recurrence in registers, no memory traffic) timed on 1 pthread and on 2 at
# once: what two threads of any code can gain here, the machine's own limit for the 2-thread target.
_BUSY_C = r"""
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
static long iters;
static double now(clockid_t c) { struct timespec t; clock_gettime(c, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }
static void *work(void *out) {
    double t = now(CLOCK_THREAD_CPUTIME_ID);
    unsigned long x = 1;
    for (long i = 0; i < iters; ++i) { x = x * 6364136223846793005UL + 1442695040888963407UL; __asm__ volatile("" : "+r"(x)); }
    ((double *)out)[0] = now(CLOCK_THREAD_CPUTIME_ID) - t;
    ((double *)out)[1] = (double)(x & 1);
    return NULL;
}
int main(int argc, char **argv) {
    int k = atoi(argv[1]);
    iters = atol(argv[2]);
    pthread_t th[2];
    double r[2][2];
    double w = now(CLOCK_MONOTONIC);
    for (int i = 0; i < k; ++i) pthread_create(&th[i], 0, work, r[i]);
    for (int i = 0; i < k; ++i) pthread_join(th[i], 0);
    printf("%.6f %.6f %.6f\n", now(CLOCK_MONOTONIC) - w, r[0][0], k > 1 ? r[1][0] : 0.0);
    return 0;
}
"""


def busy_program(folder: str):
    """The busy loop compiled into ``folder``: its path, or None without a C compiler."""
    import subprocess

    from symspiral.numeric.cbuild import find_compiler

    cc = find_compiler()
    if cc is None:
        return None
    src, exe = Path(folder) / "busy.c", Path(folder) / "busy"
    src.write_text(_BUSY_C)
    if subprocess.run([cc, "-O2", "-pthread", str(src), "-o", str(exe)], capture_output=True).returncode:
        return None
    return exe


def busy_pair(exe, iters: int = 200_000_000) -> tuple:
    """The busy loop on 1 thread, then on 2 at once (each ``iters`` steps, about 0.25 s here): (wall on 1,
    wall on 2, CPU of each of the 2)."""
    import subprocess

    w1 = float(subprocess.run([str(exe), "1", str(iters)], capture_output=True, text=True).stdout.split()[0])
    w2, a, b = map(float, subprocess.run([str(exe), "2", str(iters)], capture_output=True, text=True).stdout.split())
    return w1, w2, a, b


def busy_lines(busy) -> list:
    """The results file's paragraph on the busy loop (what two threads can gain on this machine now)."""
    if busy is None:
        return ["The machine's own 2-thread limit was not measured (no C compiler for the busy loop)."]
    b1, b2, ba, bb = busy
    return [f"What the machine gives two threads now: a C busy loop (an integer recurrence in registers, no "
            f"memory traffic), the same work on each of 2 pthreads at once against 1 thread: wall "
            f"{b1 * 1e3:.0f} ms on 1, {b2 * 1e3:.0f} ms on 2 for twice the work, so 2 threads do "
            f"{2 * b1 / b2:.2f}× the work of 1 per second (each thread's CPU {ba * 1e3:.0f} and {bb * 1e3:.0f} ms). "
            "Where that is below 2, the second core is busy with other processes and no code reaches 1.8× here."]


def two_threads_line(two: float, raw2: float, raw_cpu: float, halves_cpu: float, share: float, busy) -> str:
    """The 2-thread target's line: the wall ratios, the threads' own CPU sums, and the machine's limit."""
    limit = 2 * busy[0] / busy[1] if busy else None
    head = f"- 2 threads ≥ 1.8× one (wall): {'met' if two >= 1.8 else 'missed'} ({two:.2f}×; the compiled call alone " \
        f"{raw2:.2f}×)" if share >= 0.9 else f"- 2 threads ≥ 1.8× one (wall): not measured here (the 1-worker run " \
        f"got {share:.0%} of a core: the wall times read {two:.2f}×, the compiled call alone {raw2:.2f}×)"
    tail = f". The threads' own CPU clocks: the compiled call's two halves sum to {raw_cpu:.2f}× the one thread's " \
        f"CPU, the two halves of `interpolate_many` to {halves_cpu:.2f}× (1.00: the threads do not slow each other)"
    if limit is not None:
        tail += f"; the busy loop on 2 threads does {limit:.2f}× the work of 1 in the same run" + \
            (" — the machine's limit now, below the target: the second core was not free." if limit < 1.8 else ".")
    return head + tail


# The compiled call's instructions by part (callgrind: counts that do not depend on the machine's load), from
# the exclusive counts of the module's functions and the libm / libc ones they call; the band LU is inlined
# into ws_step and the series of the logarithm's kernels into ws_span and symspiral_logdiv3.
_CG_PARTS = (
    ("span kernels: the generated residuals and Jacobian, log / (b - a) and its series",
     ("ws_span", "symspiral_logdiv3", "symspiral_poly", "log1p_x")),
    ("span kernels: libm sin, cos, log1p, log", ("sincos", "__sin", "__cos", "log1p", "__log")),
    ("evaluation glue: arguments packed, rows scaled, rounding floor (ws_evaluate)", ("ws_evaluate",)),
    ("band: entries scattered and LU with partial pivoting (ws_step)", ("ws_step",)),
    ("band: zeroed (memset; callgrind counts `rep stosb` per byte)", ("memset",)),
    ("Newton: norms, steps, line search (ws_newton)", ("ws_newton",)),
    ("rounding-level finish (ws_finish, ws_rounding_ratio)", ("ws_finish", "ws_rounding_ratio")),
    ("checks, layout, cubic start (ws_solve_one, ws_gtsv; atan2, hypot, pow)",
     ("ws_solve_one", "ws_gtsv", "atan2", "hypot", "pow")),
)


def callgrind_child(count: int) -> None:
    """``--cg-child``: solve_stack of ``count`` of the sets once (the run callgrind counts)."""
    mod, enc = _module_or_reason("logspiral")[0], _encode("free", None, None, None, [0, 7])
    from symspiral.codegen.whole_solve import solve_stack

    solve_stack(mod, np.stack(make_sets(count)), enc, 1e-12, 50)


def callgrind_counts(root: str, count: int) -> dict | None:
    """Instructions of ``solve_stack`` on ``count`` sets with the symspiral of ``root``: {function: exclusive
    count}, or None without valgrind."""
    import re
    import shutil
    import subprocess

    if shutil.which("valgrind") is None or shutil.which("callgrind_annotate") is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cg.out"
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", "--toggle-collect=ws_py_solve_stack",
               os.path.realpath(sys.executable), str(Path(__file__).resolve()), "--cg-child", "--count", str(count),
               "--root", root]
        if subprocess.run(cmd, capture_output=True, env=env).returncode:
            return None
        text = subprocess.run(["callgrind_annotate", "--threshold=100", str(out)], capture_output=True,
                              text=True).stdout
    counts = {}
    for line in text.splitlines():
        m = re.match(r"^\s*([\d,]+)\s+(?:\([^)]*\)\s+)?(\S.*)$", line)
        if m and ":" in m.group(2):
            fn = m.group(2).split(":", 1)[1].split(" ")[0]
            counts[fn] = counts.get(fn, 0) + int(m.group(1).replace(",", ""))
        elif m and m.group(2).startswith("PROGRAM TOTALS"):
            counts["total"] = int(m.group(1).replace(",", ""))
    return counts


def callgrind_lines(mine: dict | None, other: dict | None, label: str, count: int) -> list:
    """The results' table of the compiled call's instructions per spline by part, this checkout and the other."""
    if mine is None:
        return ["", "(valgrind not found: the compiled call's instructions were not counted.)"]

    def part(c, keys):
        return sum(v for f, v in c.items() if f != "total" and any(k in f for k in keys))

    both = other is not None
    head = "| part | instructions a spline |" + (f" {label} | ratio |" if both else "")
    rows = ["", f"The compiled call's instructions (callgrind, `solve_stack` on {count:,} of the sets, counts that do "
            "not depend on the load), per spline:", "", head, "|---|---:|" + ("---:|---:|" if both else "")]
    def rest(c):  # what no part names (Python's and numpy's functions of the call, the module's others)
        return c["total"] - sum(part(c, keys) for _, keys in _CG_PARTS)

    parts = list(_CG_PARTS) + [("other", "rest"), ("all (the whole call)", None)]
    for name, keys in parts:
        def value(c):
            return c["total"] if keys is None else rest(c) if keys == "rest" else part(c, keys)

        a = value(mine) / count
        line = f"| {name} | {a:,.0f} |"
        if both:
            b = value(other) / count
            line += f" {b:,.0f} | {a / b:.3f} |" if b else " 0 | |"
        rows.append(line)
    return rows


def instructions_target(rate: float, cg: dict, other: dict, label: str) -> str:
    """The results' line on issue 26's margin: >= 110,000 splines/s on one core, or >= 10 % fewer instructions
    a spline than the other checkout (callgrind), also without memset's per-byte count of ``rep stosb``."""
    def memset(c):
        return sum(v for f, v in c.items() if f != "total" and "memset" in f)

    ratio = cg["total"] / other["total"]
    bare = (cg["total"] - memset(cg)) / (other["total"] - memset(other))
    met = rate >= 110000 or ratio <= 0.9
    return (f"- ≥ 110,000 splines/s on one core, or ≥ 10% fewer instructions a spline than {label}: "
            f"{'met' if met else 'missed'} ({rate:,.0f}/s; the compiled call {ratio:.3f}× the instructions, "
            f"{bare:.3f}× without memset's per-byte count).")


def make_sets(count: int) -> list:
    """The benchmark's ten-point sets (log spirals of random growth, turn and size; seeded)."""
    rng = np.random.default_rng(1)
    return [spiral(10, rng.uniform(0.03, 0.3), rng.uniform(0.5, 1.5)) * rng.uniform(0.5, 2) for _ in range(count)]


def serve(count: int) -> None:
    """One side of --against: per line ``go`` on stdin, one repetition (``interpolate_many``, the compiled call
    alone; CPU seconds) on stdout."""
    sets = make_sets(count)
    mod, enc = _module_or_reason("logspiral")[0], _encode("free", None, None, None, [0, 7])
    P = np.stack(sets)
    centre, scale, _ = frames_stacked(P)
    Q = (P - centre[:, None, :]) / scale[:, None, None]
    def raw():
        return solve_packed(mod, Q.reshape(-1, 2), np.full(len(Q), 10, np.int64), np.ones(len(Q), bool), enc,
                            1e-12, 50)
    ss.interpolate_many(sets[:50])
    raw()
    print("ready", flush=True)
    for line in sys.stdin:
        if line.strip() != "go":
            break
        print(cpu(lambda: ss.interpolate_many(sets)), cpu(raw), faults(lambda: ss.interpolate_many(sets)), flush=True)


def side_by_side(other: str, count: int, reps: int) -> tuple:
    """Medians of (this checkout's batch, its compiled call, the other's batch, its compiled call), CPU seconds,
    the two processes taking turns; then the page faults of a batch in each."""
    import subprocess

    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    procs = [subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "--serve", "--count", str(count),
                               "--root", root], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
             for root in (ROOT, other)]
    try:
        for p in procs:
            if p.stdout.readline().strip() != "ready":
                raise RuntimeError("a side-by-side process did not start")
        times = [[], [], [], [], [], []]
        for _ in range(reps):
            for k, p in enumerate(procs):
                p.stdin.write("go\n")
                p.stdin.flush()
                b, r, f = map(float, p.stdout.readline().split())
                times[2 * k].append(b)
                times[2 * k + 1].append(r)
                times[4 + k].append(f)
    finally:
        for p in procs:
            p.stdin.close()
            p.wait()
    return tuple(statistics.median(t) for t in times)


def pair_lines(pair, label: str, count: int, reps: int) -> list:
    """The side-by-side table (--against), or nothing."""
    if pair is None:
        return []
    b, r, ob, orr, fb, fo = pair
    return ["", f"Side by side with {label} (two processes taking turns, {reps} repetitions each, CPU time, medians; "
            f"minor page faults of one `interpolate_many`, fresh pages touched: {fb:,.0f} here, {fo:,.0f} there):",
            "", "| what | this checkout | per spline | splines/s | the other | per spline | splines/s | ratio |",
            "|---|---:|---:|---:|---:|---:|---:|---:|",
            f"| `interpolate_many` | {b * 1e3:.1f} ms | {b / count * 1e6:.2f} µs | {count / b:,.0f} | {ob * 1e3:.1f} ms | "
            f"{ob / count * 1e6:.2f} µs | {count / ob:,.0f} | {b / ob:.2f}× |",
            f"| the compiled call alone | {r * 1e3:.1f} ms | {r / count * 1e6:.2f} µs | {count / r:,.0f} | {orr * 1e3:.1f} ms | "
            f"{orr / count * 1e6:.2f} µs | {count / orr:,.0f} | {r / orr:.2f}× |"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=10000)
    ap.add_argument("--loop", type=int, default=1000, help="splines in the timed loop (scaled to --count)")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--out", default=str(HERE / "results" / "batch.md"))
    ap.add_argument("--against", help="another checkout's root, timed side by side")
    ap.add_argument("--label", help="how the results name the other checkout (default: its path)")
    ap.add_argument("--callgrind", type=int, default=1000, help="sets whose compiled call callgrind counts (0: none)")
    ap.add_argument("--serve", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--cg-child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--root", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.serve:
        serve(a.count)
        return
    if a.cg_child:
        callgrind_child(a.count)
        return
    ok, why = compiled_available()
    if not ok:
        sys.exit(f"the compiled whole solve is not available here: {why}")
    sets = make_sets(a.count)
    sub = sets[: a.loop]
    ss.interpolate_many(sets[:50])  # warm: module built and loaded, buffers allocated
    ss.interpolate_many(sets[:50], executor="threads", workers=2)
    [ss.interpolate(p) for p in sub[:20]]
    # the compiled call by itself: the framed points packed once, outside the timing
    # the rows interpolate_many solves by default (not-a-knot: free ends, spans 0, 1 and n-2, n-1 merged)
    mod, enc = _module_or_reason("logspiral")[0], _encode("free", None, None, None, [0, 7])
    P = np.stack(sets)
    centre, scale, _ = frames_stacked(P)
    Q = (P - centre[:, None, :]) / scale[:, None, None]
    half = a.count // 2

    def raw(q):
        return solve_packed(mod, q.reshape(-1, 2), np.full(len(q), 10, np.int64), np.ones(len(q), bool), enc,
                            1e-12, 50)

    pool = ThreadPoolExecutor(2)
    load0, load0s = os.getloadavg(), load_average()
    tb, tl, tc, tr, tg = [], [], [], [], []
    w1, w2, c1, c2, r1, r2 = [], [], [], [], [], []
    pw, pc1, pc2 = [], [], []  # interpolate_many on each half, on two threads at once: wall, CPU of each thread
    rt1, rta, rtb = [], [], []  # the compiled call's thread CPU: on 1 thread; each half's on 2 at once
    busy = ([], [], [], [])  # the busy loop: wall on 1 thread, on 2; CPU of each of the 2
    tmp = tempfile.TemporaryDirectory()
    exe = busy_program(tmp.name)
    for _ in range(a.reps):
        tb.append(cpu(lambda: ss.interpolate_many(sets)))
        tl.append(cpu(lambda: [ss.interpolate(p) for p in sub]) * a.count / len(sub))
        tc.append(cpu(lambda: compiled_solve_many(sets)))
        tr.append(cpu(lambda: raw(Q)))
        gc.disable()  # the same batch with the cyclic garbage collector off: its share
        try:
            tg.append(cpu(lambda: ss.interpolate_many(sets)))
        finally:
            gc.enable()
        gc.collect()  # the collection owed for those objects, outside every timing
        for workers, w, c in ((1, w1, c1), (2, w2, c2)):
            dw, dc = wall_cpu(lambda: ss.interpolate_many(sets, executor="threads", workers=workers))
            w.append(dw)
            c.append(dc)
        dw, (rc,) = per_thread(raw, (Q,), pool)
        r1.append(dw)
        rt1.append(rc)
        dw, (ra, rb) = per_thread(raw, (Q[:half], Q[half:]), pool)
        r2.append(dw)
        rta.append(ra)
        rtb.append(rb)
        if exe is not None:
            for v, x in zip(busy, busy_pair(exe)):
                v.append(x)
        dw, (ca, cb) = per_thread(ss.interpolate_many, (sets[:half], sets[half:]), pool)
        pw.append(dw)
        pc1.append(ca)
        pc2.append(cb)
    pair = side_by_side(a.against, a.count, a.reps) if a.against else None
    cg = callgrind_counts(ROOT, a.callgrind) if a.callgrind else None
    cg_other = callgrind_counts(a.against, a.callgrind) if a.callgrind and a.against and cg else None
    tb, tl, tc, tr, tg, w1, w2, c1, c2, r1, r2, pw, pc1, pc2, rt1, rta, rtb = (
        statistics.median(v) for v in (tb, tl, tc, tr, tg, w1, w2, c1, c2, r1, r2, pw, pc1, pc2, rt1, rta, rtb))
    busy = tuple(statistics.median(v) for v in busy) if busy[0] else None
    tmp.cleanup()
    nfault = statistics.median(faults(lambda: ss.interpolate_many(sets)) for _ in range(3))
    try:  # (a checkout before the chunks longest first: --root of an older one)
        from symspiral.core.batch import _slices
    except ImportError:
        _slices = None
    chunks = [hi - lo for _, lo, hi in _slices([a.count], 2, None)] if _slices else [0, 0]
    out = ss.interpolate_many(sets)
    conv = sum(isinstance(s, ss.Spline) and s.converged for s in out)
    its = Counter(s.iterations for s in out if isinstance(s, ss.Spline))
    its_text = ", ".join(f"{k} on {v:,} sets ({v / a.count:.1%})" for k, v in sorted(its.items()))
    prof = cProfile.Profile()
    prof.enable()
    ss.interpolate_many(sets)
    prof.disable()
    calls = pstats.Stats(prof).total_calls
    # where the compiled call's time goes (CPU per phase, summed over the sets; the engine's own clock)
    mod._phase_times(True)
    ss.interpolate_many(sets)
    resolves = mod._resolves() if hasattr(mod, "_resolves") else 0  # steps with kept band factors (no LU)
    ph = mod._phase_times(False)
    rate, speed, two = a.count / tb, tl / tb, w1 / w2
    cg_evals = 9 * ph[4] / a.count  # span evaluations a spline (9 spans an evaluation)
    if cg:
        core = sum(v for f, v in cg.items() if f != "total" and any(
            k in f for _, keys in _CG_PARTS[:2] + _CG_PARTS[3:4] for k in keys))
        cg_core = core / cg["total"]
    else:
        cg_core = float("nan")
    cg_cut = ""  # what the cut gave, in instructions and in CPU time side by side
    if cg and cg_other and pair:
        cg_cut = (f" (the whole call {cg['total'] / cg_other['total']:.3f}× the other checkout's instructions; "
                  f"its CPU time side by side {pair[1] / pair[3]:.2f}×)")
    lines = [
        "# `interpolate_many`: batch against a loop, 1 thread against 2", "",
        f"Machine: {machine_line(load0s)}. Run: `python benchmarks/bench_batch.py --count "
        f"{a.count} --loop {a.loop} --reps {a.reps}`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}. "
        f"Medians of {a.reps} interleaved repetitions; the loop is timed on {len(sub):,} of the sets and scaled.", "",
        "CPU time, one thread:", "",
        "| what | time for all | per spline | splines/s |", "|---|---:|---:|---:|",
        f"| `interpolate_many` of {a.count:,} ten-point splines | {tb * 1e3:.1f} ms | {tb / a.count * 1e6:.1f} µs | {rate:,.0f} |",
        f"| Python loop of `interpolate` (the thin path each) | {tl * 1e3:.0f} ms | {tl / a.count * 1e6:.1f} µs | {a.count / tl:,.0f} |",
        f"| `compiled_solve_many` (result objects, no `Spline`s) | {tc * 1e3:.1f} ms | {tc / a.count * 1e6:.1f} µs | {a.count / tc:,.0f} |",
        f"| the compiled call alone (the same rows), on framed and packed points | {tr * 1e3:.1f} ms | {tr / a.count * 1e6:.1f} µs | {a.count / tr:,.0f} |",
        *pair_lines(pair, a.label or a.against, a.count, a.reps),
        *(callgrind_lines(cg, cg_other, a.label or a.against or "", a.callgrind) if a.callgrind else []),
        "", "Threads (`executor=\"threads\"`), wall time and the process's CPU time:", "",
        "| what | wall | CPU | splines/s (wall) |", "|---|---:|---:|---:|",
        f"| `interpolate_many`, 1 worker | {w1 * 1e3:.1f} ms | {c1 * 1e3:.1f} ms | {a.count / w1:,.0f} |",
        f"| `interpolate_many`, 2 workers | {w2 * 1e3:.1f} ms | {c2 * 1e3:.1f} ms | {a.count / w2:,.0f} |",
        f"| the compiled call alone, 1 thread | {r1 * 1e3:.1f} ms | {rt1 * 1e3:.1f} ms (its thread) | {a.count / r1:,.0f} |",
        f"| the compiled call alone, 2 threads (half each) | {r2 * 1e3:.1f} ms | {rta * 1e3:.1f} + {rtb * 1e3:.1f} ms (each thread) | {a.count / r2:,.0f} |",
        "", *busy_lines(busy),
        "", "Each half of the sets by a serial `interpolate_many` on its own thread, both at once: the CPU time "
        "each thread used (its own clock, `time.thread_time`) against the one-thread run's. Equal sums mean the "
        "two threads do not slow each other's work (no shared buffers, no allocation contention); the wall time "
        "then depends on the second core being free and on the Python part, which holds the GIL.", "",
        "| what | wall | CPU thread 1 | CPU thread 2 | sum / one thread's CPU |", "|---|---:|---:|---:|---:|",
        f"| halves on 2 threads | {pw * 1e3:.1f} ms | {pc1 * 1e3:.1f} ms | {pc2 * 1e3:.1f} ms | {(pc1 + pc2) / tb:.2f} |",
        "", f"{conv:,} of {a.count:,} converged; the 2-worker results are the serial ones to the last bit "
        "(tests/test_batch.py). Python function calls in one batch: "
        f"{calls:,} ({calls / a.count:.1f} per spline).", "",
        "## Targets (issue 26)", "",
        f"- ≥ 100,000 splines/s on one core: {'met' if rate >= 100000 else 'missed'} ({rate:,.0f}/s; the "
        f"compiled call alone {a.count / tr:,.0f}/s).",
        f"- ≥ 10× a loop of `interpolate`: {'met' if speed >= 10 else 'missed'} ({speed:.1f}×).",
        *([instructions_target(rate, cg, cg_other, a.label or a.against)] if cg and cg_other else []),
        two_threads_line(two, r1 / r2, (rta + rtb) / rt1, (pc1 + pc2) / tb, c1 / w1, busy), "",
        f"Why: the compiled call is most of the time ({tr / tb:.0%} of the batch). Per spline, by the engine's own "
        f"CPU clock: checks and layout {ph[0] / a.count * 1e6:.2f} µs, cubic start {ph[1] / a.count * 1e6:.2f} µs, "
        f"rows and band {ph[2] / a.count * 1e6:.2f} µs, Newton (with the rounding-level finish of the merged ends) "
        f"{ph[3] / a.count * 1e6:.2f} µs, in {ph[4] / a.count:.2f} evaluations and {ph[5] / a.count:.2f} steps "
        f"({(ph[5] - resolves) / a.count:.2f} band LU solves, the others with the last step's factors); Newton "
        f"iterations: {its_text}. None of them is spare (an earlier round's measurements, not redone: from the "
        "cubic start Newton contracts quadratically and the fourth step is the one that meets the tolerance; a "
        "better start saved no step unless far better, a chord step for the fourth cost a fifth evaluation on a "
        "third of the sets). The splines must stay those `interpolate` returns, to the bit, so the iterates "
        "and each operation's order cannot change. Where the instructions go (the table above): the span "
        f"kernels (three sincos and one log or log1p a span, {cg_evals:.0f} span evaluations a spline) and the " +
        (f"band's scatter and LU are {cg_core:.0%} of the call{cg_cut}" if cg_core == cg_core else "band's scatter and LU: counted with --callgrind") + ". The band solve of 29 unknowns is bound "
        "by its chains of dependent operations, not by its instruction count: each back-substitution row ends "
        "in a division the next row waits for, each elimination column in a division and an update the next "
        "column's pivot search waits for (`perf annotate`, measured while this was written: the back "
        "substitution's division alone took 12% of `ws_step`'s samples), and the bit-identity leaves no "
        "reassociation or reciprocal to shorten them. So fewer instructions bought little. Kept: the "
        "not-a-knot layout's band LU with constant trip counts in its first three columns, its last eight "
        "(there j4 = N - 8, so their row and column counts are constants) and its last seven back-substitution "
        "rows, and the residuals' maximum without a branch (`maxsd`): the same operations in the same order, "
        "the splines hashed equal to main's (10,000 batch sets, 800 single ones in four kinds). The memset row "
        "is callgrind's count of `rep stosb`, one per byte of the 2,784-byte band; the processor retires it as "
        "one instruction, so a loop of stores would shrink that row ninefold and not the time (not made). "
        "Measured and not kept: the small systems' band step in row-major storage (the same operations in the "
        "same order, row swaps and updates over adjacent doubles; 11% fewer of `ws_step`'s instructions, the "
        "compiled call 0.97–0.995× in CPU time side by side in one process, within the noise: 160 lines of a "
        "second band step for about 1%), the same with two-wide vector loads (7% fewer instructions, "
        "1.01–1.02×: its loads straddle the last column's stores), and the evaluation's rows, entries and "
        "rounding floor two spans at a time in SSE2 lanes (the same values; 0.6% fewer instructions of the "
        "call for 45 lines). "
        "Ten times a loop of `interpolate`: the loop takes the thin path (one compiled call and the "
        f"`Spline`, {tl / a.count * 1e6:.1f} µs a spline), so 10× it is {10 * a.count / tl:,.0f} splines/s, "
        f"{tl / a.count / 10 * 1e6:.2f} µs a spline, below the {tr / a.count * 1e6:.1f} µs of the compiled "
        "solve alone, which every spline needs in either: the batch saves only the Python work around the "
        f"solve, and the compiled call bounds its speed-up over the loop at {tl / tr:.1f}×; ten times is out of "
        "reach by construction, not by overhead. The batch spends "
        f"{max(tb - tr, 0.0) / a.count * 1e6:.1f} µs a spline outside the compiled call "
        f"({max(tb - tr, 0.0) / tb:.0%} of the batch): the sets checked (float64 arrays of one shape) and "
        "stacked in one pass in C (`stack_points`), framed, solved and scaled to data units in the compiled "
        "call without the GIL (the rows above time the call on points framed beforehand), then one more "
        "compiled call makes the `Spline` objects with six attributes each (the points, the stack's record and "
        "the spline's row in it, the shared multiplicity, families and the constraint records' maker); "
        "`rho`, `ds`, `theta` (row views of the stack's unknowns), `iterations`, `residual` and "
        "`residual_history` are made on their first read from the stack's arrays, the constraint records "
        "too. The collector's pass over the new objects is "
        f"{max(tb - tg, 0.0) / a.count * 1e6:.2f} µs of it (the same batch timed with the collector off). "
        f"Fresh memory: {nfault:,.0f} minor page faults a batch, the median of 3 batches in this process (fresh "
        "pages of the compiled call's outputs and the splines' objects, as the allocator hands them out; about "
        f"1.3 µs a fault on this VM, so {nfault * 1.3e-6 / tb:.1%} of the batch; the count moves between runs and "
        "processes with the allocator's state: measured and not kept, the list's stack in a buffer kept between "
        "calls, 1,728 against 1,338 faults in one process, 1.004× the CPU time). "
        "That Python work holds the GIL; the compiled call does not (each thread's own buffers, no lock). "
        "`executor=\"threads\"` makes the stacks once in the calling thread (options read, sets checked and "
        "stacked), then the threads, the calling one among them, take chunks of a stack in turn, longest first "
        f"(each 1 / workers of the sets left, at least 64: {len(chunks)} chunks of {chunks[0]:,} down to "
        f"{chunks[-2]} sets here, so that the threads end within one short chunk of each other); each chunk is solved "
        "without the GIL and its splines built with it while the other thread solves, and the collector's pass over "
        "the new splines is made by the first thread out of chunks while the other still solves. What stays serial "
        "is the stacking before the first chunk and the last chunk's build.", ""]
    share = c1 / w1
    if share < 0.9:  # the machine's other load: the wall times say nothing about two threads
        lines += [f"The 1-worker run got {share:.0%} of a core (its wall time {w1 / c1:.1f}× its CPU time, "
                        f"load average {load0[0]:.1f} on {os.cpu_count()} CPUs): other processes hold the cores, so "
                        "these wall times cannot show a 2-thread speed-up. That the compiled call runs without the "
                        "GIL is tested (tests/test_batch.py: Python runs on another thread throughout the call); "
                        "rerun this script on an idle machine for the speed-up.", ""]
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
