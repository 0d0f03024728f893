"""Benchmarks of the solver pipeline beyond the compiled engine (``bench_pipeline.py`` has that one):
import cost, a warm command-line solve, Newton against scipy's hybrid Powell, the batch path against a
Python loop, the Dask executor, and scaling to a million points.

CPU time (``time.process_time``; child processes through ``resource.getrusage``), medians, the
compared things interleaved in one run.  Writes ``benchmarks/results/general.md`` (or ``--out``).

    python benchmarks/bench_general.py [--quick] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))

import symspiral as ss  # noqa: E402
from symspiral.core import build_problem  # noqa: E402


def spiral(n, b=0.08, turns=1.5):
    a = np.linspace(0.0, turns * 2 * np.pi, n)
    return np.c_[np.cos(a), np.sin(a)] * np.exp(b * a)[:, None]


def child_cpu(cmd, env=None) -> tuple[float, float]:
    """CPU seconds (user + system) and wall seconds of one child process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, env=env)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), wall


def cpu(f, repeat=5) -> float:
    ts = []
    for _ in range(repeat):
        t = time.process_time()
        f()
        ts.append(time.process_time() - t)
    return statistics.median(ts)


def bench_import(rounds=7):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    a, b = [], []
    for _ in range(rounds):  # interleaved
        a.append(child_cpu([sys.executable, "-c", "import symspiral"], env)[0])
        b.append(child_cpu([sys.executable, "-c", "import numpy, scipy.linalg"], env)[0])
    ra, rb = statistics.median(a), statistics.median(b)
    return {"symspiral": ra, "numpy+scipy.linalg": rb, "ratio": ra / rb, "target": 1.5}


def bench_cli(rounds=5):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "p.csv"
        np.savetxt(f, spiral(10), delimiter=",", header="x,y", comments="")
        cmd = [sys.executable, "-m", "symspiral", "solve", str(f), "-o", str(Path(tmp) / "s.json")]
        child_cpu(cmd, env)  # warm the kernel cache
        walls = [child_cpu(cmd, env)[1] for _ in range(rounds)]
    return {"wall": statistics.median(walls), "target": 0.5}


def hybr_solver(points):
    """What a user without the toolkit writes: the same residuals, scipy's hybrid Powell with a
    finite-difference Jacobian, from the same start."""
    from scipy.optimize import root

    prob = build_problem(points, kind="logspiral")
    system = prob.system("c")

    def fun(u):
        return system.evaluate(u)[0]

    return lambda: root(fun, prob.u0, method="hybr", options={"xtol": 1e-13})


def bench_hybr(n=50, rounds=5):
    p = spiral(n)
    h = hybr_solver(p)
    ts, th = [], []
    ss.interpolate(p)
    for _ in range(rounds):  # interleaved; 20 solves per round (one is near the timer's resolution)
        t = time.process_time()
        for _ in range(20):
            ss.interpolate(p)
        ts.append((time.process_time() - t) / 20)
        t = time.process_time()
        h()
        th.append(time.process_time() - t)
    a, b = statistics.median(ts), statistics.median(th)
    return {"symspiral": a, "hybr": b, "speedup": b / a, "target": 50}


def bench_batch(count=10000, loop_count=1000):
    rng = np.random.default_rng(1)
    sets = [spiral(10, rng.uniform(0.03, 0.3), rng.uniform(0.5, 1.5)) * rng.uniform(0.5, 2) for _ in range(count)]
    ss.interpolate_many(sets[:50])
    t = time.process_time()
    out = ss.interpolate_many(sets)
    t_batch = time.process_time() - t
    t = time.process_time()
    for p in sets[:loop_count]:
        ss.interpolate(p)
    t_loop = (time.process_time() - t) * count / loop_count
    ok = sum(isinstance(s, ss.Spline) and s.converged for s in out)
    return {"splines": count, "batch": t_batch, "loop (extrapolated)": t_loop, "speedup": t_loop / t_batch,
            "splines_per_s": count / t_batch, "converged": ok, "targets": {"speedup": 10, "splines_per_s": 20000}}


def bench_dask(count=400):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        return {"skipped": "dask[distributed] is not installed"}
    rng = np.random.default_rng(2)
    sets = [spiral(10, rng.uniform(0.03, 0.3)) for _ in range(count)]
    local = ss.interpolate_many(sets)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        remote = ss.interpolate_many(sets, executor="dask", client=client)
    same = all(np.array_equal(a.rho, b.rho) and np.array_equal(a.theta, b.theta) and np.array_equal(a.ds, b.ds)
               for a, b in zip(local, remote))
    return {"splines": count, "identical": same}


def bench_scaling(sizes=(100_000, 1_000_000)):
    code = ("import resource, sys, time, numpy as np, symspiral as ss\n"
            "n = int(sys.argv[1])\n"
            "a = np.linspace(0.0, 40 * np.pi, n)\n"
            "p = np.c_[np.cos(a), np.sin(a)] * np.exp(0.01 * a)[:, None]\n"
            "ss.interpolate(p[:100])\n"
            "t = time.process_time()\n"
            "sp = ss.interpolate(p)\n"
            "t = time.process_time() - t\n"
            "print(t, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, sp.iterations)\n")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = {}
    for n in sizes:
        r = subprocess.run([sys.executable, "-c", code, str(n)], capture_output=True, text=True, env=env, check=True)
        t, mem, its = r.stdout.split()
        out[n] = {"cpu": float(t), "peak_rss_MB": float(mem), "iterations": int(its)}
    if len(sizes) == 2:
        out["ratio"] = out[sizes[1]]["cpu"] / out[sizes[0]]["cpu"]
        out["targets"] = {"ratio": 11, "peak_rss_MB": 1536}
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    ap.add_argument("--out", default=str(HERE / "results" / "general.md"))
    args = ap.parse_args(argv)
    q = args.quick
    res = {
        "import": bench_import(3 if q else 7),
        "cli": bench_cli(2 if q else 5),
        "hybr": bench_hybr(50, 2 if q else 5),
        "batch": bench_batch(500 if q else 10000, 100 if q else 1000),
        "dask": bench_dask(50 if q else 400),
        "scaling": bench_scaling((10_000, 100_000) if q else (100_000, 1_000_000)),
    }
    lines = [f"# General pipeline benchmarks ({'quick' if q else 'full'} run)", "",
             f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
             f"{platform.system()}; CPU times, medians.", "",
             "```json", json.dumps(res, indent=2, default=str), "```", ""]
    verdicts = []
    r = res["import"]
    verdicts.append(f"- import symspiral / import numpy, scipy.linalg = {r['ratio']:.2f} (target ≤ 1.5): "
                    + ("met" if r["ratio"] <= 1.5 else "missed"))
    r = res["cli"]
    verdicts.append(f"- `symspiral solve` of 10 points, warm cache: {r['wall']:.3f} s wall (target ≤ 0.5 s): "
                    + ("met" if r["wall"] <= 0.5 else "missed"))
    r = res["hybr"]
    verdicts.append(f"- 50 points, speed-up over scipy hybr with a finite-difference Jacobian: {r['speedup']:.0f}× "
                    f"(target ≥ 50×): " + ("met" if r["speedup"] >= 50 else "missed"))
    r = res["batch"]
    verdicts.append(f"- interpolate_many over {r['splines']} ten-point splines: {r['speedup']:.1f}× a loop, "
                    f"{r['splines_per_s']:.0f} splines/s (targets ≥ 10×, ≥ 20,000/s): "
                    + ("met" if r["speedup"] >= 10 and r["splines_per_s"] >= 20000 else "missed"))
    r = res["dask"]
    verdicts.append(f"- Dask executor on a 2-worker LocalCluster: " +
                    (r.get("skipped") or ("identical results" if r["identical"] else "results DIFFER")))
    r = res["scaling"]
    if "ratio" in r:
        big = max(k for k in r if isinstance(k, int))
        verdicts.append(f"- time(1e6)/time(1e5) = {r['ratio']:.1f} (target ≤ 11), peak RSS at 1e6 "
                        f"{r[big]['peak_rss_MB']:.0f} MB (target ≤ 1.5 GB): "
                        + ("met" if r["ratio"] <= 11 and r[big]["peak_rss_MB"] <= 1536 else "missed"))
    lines += ["## Targets", ""] + verdicts + [""]
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(lines))
    print("\n".join(verdicts))


if __name__ == "__main__":
    main()
